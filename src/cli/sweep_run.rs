//! `rotorsweep run SWEEP.json`: every point of a sweep (or of one shard) as reduced-model
//! ensembles on the GPU or the CPU backend, streamed into a JSON document, or JSON Lines or
//! Parquet with a manifest (`sweeps/README.md`), resumable; `rotorsweep merge`: shards into one
//! dataset.

use super::PrecisionArg;
use clap::{Args, ValueEnum};
use rotorsweep::dataset::format::Format;
use rotorsweep::dataset::job::{run_job, JobOptions};
use rotorsweep::dataset::shard::Shard;
use rotorsweep::engine::Engine;
use rotorsweep::error::{Error, Result};
use rotorsweep::gpu::ensemble::{validated_path, GpuOptions};
use rotorsweep::gpu::GpuContext;
use rotorsweep::reduced::Precision;
use rotorsweep::sweep::Sweep;
use std::path::PathBuf;

/// `--backend` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// The GPU (an error when there is no adapter).
    Gpu,
    /// rayon over the CPU kernel.
    Cpu,
    /// The CPU for now: the GPU kernel has been validated on a software adapter only (slower than
    /// the CPU backend); `--backend gpu` runs it.
    Auto,
}

/// Arguments of `rotorsweep run`.
#[derive(Debug, Args)]
pub struct RunSweepArgs {
    /// The sweep file (JSON; `sweeps/README.md`).
    pub sweep: PathBuf,
    /// Where the ensembles run.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Kernel precision (f32: the GPU's; f64 needs SHADER_F64 on the GPU).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    /// Output file (written complete or not at all; with a shard, `NAME-KKKKK-of-NNNNN.EXT`);
    /// default: stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Record layout (default: jsonl when --out ends in .jsonl, parquet when it ends in .parquet,
    /// else json; parquet needs --out FILE).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Run shard K of N (0-based); default: from SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT in a
    /// Slurm job array, else the whole sweep.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Continue an interrupted run of the same output (kept chunks, the rest recomputed); a
    /// finished output whose manifest matches is left as it is.
    #[arg(long)]
    pub resume: bool,
    /// Points per chunk, the unit of streaming and of --resume (default: 256 on the CPU, 16384 on
    /// the GPU; results do not depend on it).
    #[arg(long)]
    pub chunk_points: Option<i64>,
    /// No progress bar and no summary on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// Invocations per workgroup on the GPU (results do not depend on it).
    #[arg(long, default_value_t = rotorsweep::gpu::shader::DEFAULT_WORKGROUP)]
    pub workgroup: u32,
}

/// The engine a backend choice gives. `gpu`: the adapter of `GpuContext::new` (an error when
/// there is none, or when it runs no validated kernel). `auto`: the CPU backend for now. The GPU
/// kernel is validated bit for bit on lavapipe only, which is slower than the CPU backend on the
/// same cores, and no hardware GPU has run the validation tests yet (docs/GPU.md): until one has,
/// a default run must not silently take an unvalidated path. `--backend gpu` is the explicit
/// choice.
pub fn engine(backend: BackendArg, workgroup: u32) -> Result<Engine> {
    let gpu = |ctx: GpuContext| Engine::Gpu(Box::new(ctx), GpuOptions { workgroup, ..Default::default() });
    match backend {
        BackendArg::Cpu => Ok(Engine::Cpu),
        BackendArg::Gpu => match GpuContext::new()? {
            Some(c) => {
                validated_path(&c).map_err(|e| match e {
                    Error::Gpu(m) => Error::Gpu(format!("--backend gpu: {m}")),
                    other => other,
                })?;
                Ok(gpu(c))
            }
            None => Err(Error::Gpu("--backend gpu: no adapter found (install a Vulkan driver, or use --backend cpu)".into())),
        },
        BackendArg::Auto => Ok(Engine::Cpu),
    }
}

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// One JSON document: header and nested records (positions as `simulate --json`).
    Json,
    /// JSON Lines: one flat record a line for ML, with a `.manifest.json` beside it.
    Jsonl,
    /// Parquet: the flat records as typed columns (fixed-size lists), one row group per chunk,
    /// with a `.manifest.json` beside it and the manifest inside it; needs --out FILE.
    Parquet,
}

/// `rotorsweep run`.
pub fn run(a: &RunSweepArgs) -> Result<()> {
    let sweep = Sweep::from_file(&a.sweep)?;
    if !(1..=1024).contains(&a.workgroup) {
        return Err(Error::invalid("--workgroup", a.workgroup, "must be in 1..=1024"));
    }
    let target = rotorsweep::dataset::destination::classify("--out", a.out.as_deref())?;
    let format = match (a.format, &a.out) {
        (Some(FormatArg::Json), _) => Format::Json,
        (Some(FormatArg::Jsonl), _) => Format::Jsonl,
        (Some(FormatArg::Parquet), _) => Format::Parquet,
        (None, Some(o)) if o.extension().is_some_and(|e| e == "jsonl") => Format::Jsonl,
        (None, Some(o)) if o.extension().is_some_and(|e| e == "parquet") => Format::Parquet,
        (None, _) => Format::Json,
    };
    rotorsweep::dataset::job::refuse_parquet_stream(format, &target)?;
    let shard = match &a.shard {
        Some(s) => Some(Shard::parse(s)?),
        None => Shard::from_slurm(|k| std::env::var(k).ok())?,
    };
    let precision: Precision = a.precision.into();
    let engine = engine(a.backend, a.workgroup)?;
    let range = shard.map(|s| s.range(sweep.len())).unwrap_or(0..sweep.len());
    let which = shard.map(|s| format!(" (shard {}/{}: points {}..{})", s.index, s.count, range.start, range.end)).unwrap_or_default();
    if !a.quiet {
        rotorsweep::note!(
            "{}: {} of {} points{which} on {} ({}), {:?}",
            sweep.spec.name,
            range.len(),
            sweep.len(),
            engine.name(),
            engine.describe(),
            precision
        );
    }
    let chunk_points = match a.chunk_points {
        Some(n) if n < 1 => {
            return Err(Error::invalid("--chunk-points", n, format!("must be in 1..={}", rotorsweep::dataset::job::MAX_CHUNK_POINTS)))
        }
        n => n.map(|n| n as usize),
    };
    let o = JobOptions { format, shard, out: a.out.clone(), resume: a.resume, chunk_points, quiet: a.quiet };
    let s = run_job(&sweep, &engine, precision, &o)?;
    let diverged = s.status_counts.get("diverged").copied().unwrap_or(0);
    let all_diverged = !s.already_complete && s.points > 0 && diverged == s.points;
    if !a.quiet || all_diverged {
        if s.already_complete {
            rotorsweep::note!(
                "{} is complete already (its manifest matches this run): nothing to do",
                s.data.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
            );
        } else {
            rotorsweep::note!(
                "{} points in {:.2} s ({:.0} trajectory-steps/s): {}{}",
                s.points,
                s.wall_s,
                s.steps as f64 / s.wall_s.max(1e-9),
                s.status_counts.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", "),
                s.data.as_ref().map(|p| format!(" -> {}", p.display())).unwrap_or_default()
            );
        }
    }
    if all_diverged {
        // The dataset is written, but holds no result at all: a setting, not data.
        return Err(Error::Flagged(format!(
            "every one of the {} points diverged: the output holds no features (see each record's failure)",
            s.points
        )));
    }
    Ok(())
}

/// Arguments of `rotorsweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard folders, manifests or data files (JSON Lines or Parquet shards of one run).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The merged data file (its manifest is written beside it).
    #[arg(long)]
    pub out: PathBuf,
}

/// `rotorsweep merge`.
pub fn merge(a: &MergeArgs) -> Result<()> {
    let s = rotorsweep::dataset::merge::merge(&a.inputs, &a.out)?;
    rotorsweep::note!(
        "{} shards, {} records -> {}: {}",
        s.shards,
        s.records,
        a.out.display(),
        s.status_counts.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}

/// Arguments of `rotorsweep points`.
#[derive(Debug, Args)]
pub struct PointsArgs {
    /// The sweep file.
    pub sweep: PathBuf,
    /// Only shard K of N (0-based).
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Output file (JSON Lines, written complete or not at all); default: stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `rotorsweep points`: the realised design, one JSON line of parameters and labels per point
/// (the same columns as the dataset's, without results), streamed to standard output, a device
/// or a FIFO, or written atomically to a file under its lock.
pub fn points(a: &PointsArgs) -> Result<()> {
    use rotorsweep::dataset::destination::{classify, lock_path, open_stream, refuse_inputs, OutputLock, Target};
    use std::io::Write;
    let sweep = Sweep::from_file(&a.sweep)?;
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let target = classify("--out", a.out.as_deref())?;
    let range = shard.map(|s| s.range(sweep.len())).unwrap_or(0..sweep.len());
    let slots = sweep.rotor.spec.cracks.len();
    let write = |w: &mut dyn Write| -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(w);
        for id in range.clone() {
            w.write_all(rotorsweep::dataset::records::params_line(id, &sweep.params(id), slots, sweep.splits.of(id)).as_bytes())?;
            w.write_all(b"\n")?;
        }
        w.flush()
    };
    match target {
        Target::Stdout => write(&mut std::io::stdout().lock()).map_err(Error::sink(std::path::Path::new("<stdout>"))),
        Target::Stream(p) => {
            refuse_inputs("--out", &p, std::slice::from_ref(&p), &sweep.inputs)?;
            write(&mut open_stream("--out", &p)?).map_err(Error::sink(&p))
        }
        Target::File(out) => {
            let manifest = rotorsweep::dataset::names::manifest_path(&out);
            let mut outputs = vec![out.clone(), lock_path(&out), manifest];
            outputs.extend(rotorsweep::dataset::names::legacy_manifest_of(&out));
            refuse_inputs("--out", &out, &outputs, &sweep.inputs)?;
            let _lock = OutputLock::acquire("--out", &out, &sweep.inputs)?;
            // A dataset's manifest beside the name no longer describes the file: it goes first.
            rotorsweep::dataset::manifest::remove_manifest(&out)?;
            rotorsweep::atomic::write_atomic_with(&out, |w| write(w), |_| Ok(())).map_err(|e| match e {
                Error::Io { cause, .. } => Error::invalid("--out", out.display(), format!("cannot be written: {cause}")),
                other => other,
            })
        }
    }
}

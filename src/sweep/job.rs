//! One `run` of a sweep (or of one shard of it): chunks of points through a [`Runner`], each
//! chunk's records appended to the partial file and committed to its journal, then the finished
//! file put in place (JSON Lines + manifest, or one JSON document). Memory is bounded by one
//! chunk whatever the sweep's size; the records do not depend on the chunk size.

use super::dataset::{channel_columns, flat_line, header, nested_line};
use super::output::{
    file_hash, manifest, manifest_path, run_key, shard_path, write_atomic, write_atomic_with, Format, Manifest, Partial, Shard,
};
use super::run::{Engine, Runner};
use super::Sweep;
use crate::error::{Error, Result};
use crate::reduced::Precision;
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Default points per chunk on the CPU backend (a chunk is the unit of `--resume`).
pub const CPU_CHUNK_POINTS: usize = 256;
/// Default points per chunk on the GPU backend.
pub const GPU_CHUNK_POINTS: usize = 16_384;
/// Most points per chunk.
pub const MAX_CHUNK_POINTS: usize = 1_000_000;

/// How to run and write.
#[derive(Debug, Clone)]
pub struct JobOptions {
    /// Record layout.
    pub format: Format,
    /// The shard to run (None: the whole sweep).
    pub shard: Option<Shard>,
    /// Output file (the shard's name is derived from it); None: stdout.
    pub out: Option<PathBuf>,
    /// Continue an interrupted run of the same output.
    pub resume: bool,
    /// Points per chunk (None: the backend's default).
    pub chunk_points: Option<usize>,
    /// No progress bar.
    pub quiet: bool,
}

/// What a finished job reports.
#[derive(Debug, Clone)]
pub struct JobSummary {
    /// The data file written (None: stdout).
    pub data: Option<PathBuf>,
    /// Points of this job.
    pub points: usize,
    /// Points per status.
    pub status_counts: std::collections::BTreeMap<String, usize>,
    /// Trajectory steps integrated in this job (resumed parts included).
    pub steps: u64,
    /// Wall time [s] (resumed parts included).
    pub wall_s: f64,
    /// True when the output was already complete (`--resume` of a finished run).
    pub already_complete: bool,
}

fn progress(total: usize, done: usize, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(total as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points  {per_sec}  eta {eta}  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    pb.set_position(done as u64);
    pb
}

/// A finished output that `--resume` may keep: its manifest matches this run and its data hash.
fn complete_already(data: &Path, sweep: &Sweep, backend: &str, precision: Precision, o: &JobOptions) -> bool {
    let m = manifest_path(data);
    let Ok(text) = std::fs::read_to_string(&m) else { return false };
    let Ok(man) = serde_json::from_str::<Manifest>(&text) else { return false };
    let same = man.run.sweep_hash == super::dataset::hash(&sweep.spec)
        && man.run.model_hash == super::dataset::hash(&sweep.rotor.spec)
        && man.run.backend == backend
        && man.run.precision == precision
        && man.format == o.format
        && man.run.shard == o.shard;
    same && file_hash(data).map(|h| h == man.data_hash).unwrap_or(false)
}

/// Run `sweep` (or `o.shard` of it) on `engine` at `precision` and write it as `o` says.
pub fn run_job(sweep: &Sweep, engine: &Engine, precision: Precision, o: &JobOptions) -> Result<JobSummary> {
    let chunk = o.chunk_points.unwrap_or(match engine {
        Engine::Cpu => CPU_CHUNK_POINTS,
        Engine::Gpu(..) => GPU_CHUNK_POINTS,
    });
    if !(1..=MAX_CHUNK_POINTS).contains(&chunk) {
        return Err(Error::invalid("--chunk-points", chunk, format!("must be in 1..={MAX_CHUNK_POINTS}")));
    }
    if o.resume && o.out.is_none() {
        return Err(Error::invalid("--resume", "without --out", "resuming needs an output file (--out)"));
    }
    if o.format == Format::Jsonl && o.out.is_none() && o.shard.is_some() {
        return Err(Error::invalid("--shard", "without --out", "shards are written to files: give --out"));
    }
    let range = o.shard.map(|s| s.range(sweep.len())).unwrap_or(0..sweep.len());
    let (backend, adapter) = (engine.name(), engine.describe());
    let data: PathBuf = match &o.out {
        Some(out) => shard_path(out, o.shard),
        None => std::env::temp_dir().join(format!("rotorsweep-stdout-{}.out", std::process::id())),
    };
    if o.resume && data.exists() && o.format == Format::Jsonl && complete_already(&data, sweep, backend, precision, o) {
        return Ok(JobSummary {
            data: Some(data),
            points: range.len(),
            status_counts: Default::default(),
            steps: 0,
            wall_s: 0.0,
            already_complete: true,
        });
    }
    let key = run_key(sweep, backend, precision, o.format, o.shard);
    let mut partial = Partial::open(&data, &key, o.resume)?;
    let s = &sweep.rotor.spec;
    let columns = channel_columns(s.ambs.len());
    let slots = s.cracks.len();
    let pb = progress(range.len(), partial.journal.done, o.quiet);
    let mut runner = Runner::new(sweep, precision, engine);
    let mut start = range.start + partial.journal.done;
    while start < range.end {
        let end = (start + chunk).min(range.end);
        let ids: Vec<usize> = (start..end).collect();
        let (records, info) = match runner.run(&ids) {
            Ok(x) => x,
            Err(e) => {
                if partial.journal.done == 0 {
                    // Nothing of value yet: leave no file behind.
                    let _ = partial.finish();
                }
                return Err(e);
            }
        };
        let lines: Vec<String> = records
            .par_iter()
            .map(|r| match o.format {
                Format::Jsonl => flat_line(r, slots, &columns, sweep.spec.run.orbit_points),
                Format::Json => nested_line(r),
            })
            .collect();
        let statuses: Vec<&str> = records.iter().map(|r| r.status.as_str()).collect();
        partial.append(&lines, &statuses, info.steps, info.wall_s, info.gpu_s)?;
        pb.inc(ids.len() as u64);
        start = end;
    }
    pb.finish_and_clear();
    let j = partial.journal.clone();
    let summary = |data: Option<PathBuf>| JobSummary {
        data,
        points: range.len(),
        status_counts: super::dataset::status_counts_of(&j.status_counts),
        steps: j.steps,
        wall_s: j.wall_s,
        already_complete: false,
    };
    match (o.format, &o.out) {
        (Format::Jsonl, Some(_)) => {
            let m = manifest(sweep, o.format, &partial.path, o.shard, range.clone(), backend, &adapter, precision, &j)?;
            let m = Manifest { data_file: data.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(), ..m };
            let text = serde_json::to_string_pretty(&m).map_err(|e| Error::Numerical(format!("cannot write the manifest: {e}")))? + "\n";
            write_atomic(&manifest_path(&data), &text)?;
            std::fs::rename(&partial.path, &data).map_err(Error::io(&data))?;
            partial.finish()?;
            Ok(summary(Some(data)))
        }
        (Format::Jsonl, None) => {
            copy_to_stdout(&partial.path, None)?;
            partial.finish()?;
            Ok(summary(None))
        }
        (Format::Json, out) => {
            let h = header(sweep, o.shard, range.clone(), backend, adapter.clone(), precision, &j);
            let head = serde_json::to_string(&h).map_err(|e| Error::Numerical(format!("cannot write JSON: {e}")))?;
            let wrap = (format!("{{\"header\":{head},\n\"records\":[\n"), "]}\n".to_string());
            match out {
                Some(_) => {
                    write_atomic_with(&data, |w| write_json_doc(w, &partial.path, &wrap), |_| Ok(()))?;
                    partial.finish()?;
                    Ok(summary(Some(data)))
                }
                None => {
                    copy_to_stdout(&partial.path, Some(&wrap))?;
                    partial.finish()?;
                    Ok(summary(None))
                }
            }
        }
    }
}

/// The JSON document from the partial file's record lines: `{"header": …, "records": [` the
/// lines joined by commas `]}`, streamed.
fn write_json_doc(w: &mut dyn Write, lines: &Path, wrap: &(String, String)) -> std::io::Result<()> {
    use std::io::BufRead;
    let mut w = std::io::BufWriter::new(w);
    w.write_all(wrap.0.as_bytes())?;
    let r = std::io::BufReader::new(std::fs::File::open(lines)?);
    for (i, line) in r.lines().enumerate() {
        if i > 0 {
            w.write_all(b",\n")?;
        }
        w.write_all(line?.as_bytes())?;
    }
    w.write_all(b"\n")?;
    w.write_all(wrap.1.as_bytes())?;
    w.flush()
}

fn copy_to_stdout(path: &Path, wrap: Option<&(String, String)>) -> Result<()> {
    let stdout = std::io::stdout();
    let mut o = stdout.lock();
    let err = Error::io(Path::new("<stdout>"));
    match wrap {
        Some(w) => write_json_doc(&mut o, path, w).map_err(err),
        None => {
            let mut f = std::fs::File::open(path).map_err(Error::io(path))?;
            std::io::copy(&mut f, &mut o).map(|_| ()).map_err(err)
        }
    }
}

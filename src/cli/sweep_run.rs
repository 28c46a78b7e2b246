//! `rotorsweep run SWEEP.json`: every point of a sweep as reduced-model ensembles on the GPU or
//! the CPU backend, written as one JSON dataset (header + one record per point;
//! `sweeps/README.md`).

use super::PrecisionArg;
use crate::error::{Error, Result};
use crate::gpu::ensemble::{kernel_enabled, GpuOptions, NOT_VALIDATED};
use crate::gpu::GpuContext;
use crate::reduced::Precision;
use crate::sweep::dataset::{header, write_atomic, Dataset};
use crate::sweep::run::{run_points, Engine};
use crate::sweep::Sweep;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// `--backend` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// The GPU (an error when there is no adapter).
    Gpu,
    /// rayon over the CPU kernel.
    Cpu,
    /// The GPU when `ROTORSWEEP_GPU` allows one, an adapter exists and the kernel is enabled
    /// (`ROTORSWEEP_GPU_EXPERIMENTAL=1` while it is not validated), else the CPU.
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
    /// Output file (written complete or not at all); default: stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Invocations per workgroup on the GPU (results do not depend on it).
    #[arg(long, default_value_t = crate::gpu::shader::DEFAULT_WORKGROUP)]
    pub workgroup: u32,
}

/// The engine a backend choice gives.
pub fn engine(backend: BackendArg, workgroup: u32) -> Result<Engine> {
    let gpu = |ctx: GpuContext| Engine::Gpu(Box::new(ctx), GpuOptions { workgroup, ..Default::default() });
    match backend {
        BackendArg::Cpu => Ok(Engine::Cpu),
        BackendArg::Gpu if !kernel_enabled() => Err(Error::Gpu(format!("--backend gpu: {NOT_VALIDATED}"))),
        BackendArg::Gpu => match GpuContext::new()? {
            Some(c) => Ok(gpu(c)),
            None => Err(Error::Gpu("--backend gpu: no adapter found (install a Vulkan driver, or use --backend cpu)".into())),
        },
        BackendArg::Auto if !kernel_enabled() => Ok(Engine::Cpu),
        BackendArg::Auto => Ok(GpuContext::from_policy()?.map(gpu).unwrap_or(Engine::Cpu)),
    }
}

/// `rotorsweep run`.
pub fn run(a: &RunSweepArgs) -> Result<()> {
    let sweep = Sweep::from_file(&a.sweep)?;
    if !(1..=1024).contains(&a.workgroup) {
        return Err(Error::invalid("--workgroup", a.workgroup, "must be in 1..=1024"));
    }
    if let Some(out) = &a.out {
        if out.is_dir() {
            return Err(Error::invalid("--out", out.display(), "is a directory: give a file name"));
        }
    }
    let precision: Precision = a.precision.into();
    let engine = engine(a.backend, a.workgroup)?;
    eprintln!("{}: {} points on {} ({}), {:?}", sweep.spec.name, sweep.len(), engine.name(), engine.describe(), precision);
    let ids: Vec<usize> = (0..sweep.len()).collect();
    let (records, info) = run_points(&sweep, &ids, precision, &engine)?;
    let h = header(&sweep, &records, engine.name(), engine.describe(), precision, info.steps, info.wall_s, info.gpu_s);
    eprintln!(
        "{} points in {:.2} s ({:.0} trajectory-steps/s): {}",
        records.len(),
        info.wall_s,
        info.steps as f64 / info.wall_s.max(1e-9),
        h.status_counts.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ")
    );
    let ds = Dataset { header: h, records };
    let text = serde_json::to_string_pretty(&ds).map_err(|e| Error::Numerical(format!("cannot write JSON: {e}")))? + "\n";
    match &a.out {
        Some(p) => write_atomic(p, &text),
        None => {
            use std::io::Write;
            let mut o = std::io::stdout().lock();
            o.write_all(text.as_bytes()).map_err(Error::io(std::path::Path::new("<stdout>")))
        }
    }
}

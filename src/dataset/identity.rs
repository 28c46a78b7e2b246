//! A run's identity and times as its journal and manifest hold them: the resume key (sweep,
//! model, backend, precision, format, shard, schema and the kernel's sources), so a partial run
//! is continued only by the same run, and the check of a run's wall and GPU times.

use super::format::Format;
use super::format::SCHEMA_VERSION;
use super::hash::hash;
use super::shard::Shard;
use crate::reduced::Precision;
use crate::sweep::spec::Sweep;

/// The most seconds a run's time fields may hold (about 3 000 years): their sums stay finite.
pub const MAX_SECONDS: f64 = 1e11;

/// Check a run's times as a manifest or journal holds them: `wall_s` and `gpu_s` finite, in
/// `0..=MAX_SECONDS` and not `-0`, and `gpu_s` only on the `gpu` backend. The reason, on failure.
pub fn check_times(wall_s: f64, gpu_s: Option<f64>, backend: &str) -> std::result::Result<(), String> {
    let fine = |t: f64| t.is_finite() && (0.0..=MAX_SECONDS).contains(&t) && !t.is_sign_negative();
    if !fine(wall_s) || gpu_s.is_some_and(|g| !fine(g)) {
        return Err(format!("times must be finite, in 0..={MAX_SECONDS:e} s and not -0 (wall_s {wall_s:e} s, gpu_s {gpu_s:?} s)"));
    }
    if gpu_s.is_some() && backend != "gpu" {
        return Err(format!("gpu_s ({gpu_s:?}) is measured on the gpu backend only, this run is {backend}"));
    }
    Ok(())
}

/// The identity of a run, for its journal: sweep, model, backend, precision, format, shard,
/// schema, and the kernel (the hashes of its generated WGSL source and of the CPU mirror's
/// source, `reduced::kernel::MIRROR_SOURCES`), so that a partial run of another kernel version
/// is not continued with this one's records.
pub fn run_key(sweep: &Sweep, backend: &str, precision: Precision, format: Format, shard: Option<Shard>) -> String {
    format!(
        "{}|{}|{backend}|{precision:?}|{format:?}|{:?}|schema{SCHEMA_VERSION}|kernel{}|mirror{}",
        hash(&sweep.spec),
        hash(&sweep.rotor.spec),
        shard.map(|s| (s.index, s.count)),
        hash(&crate::gpu::shader::source(precision, crate::gpu::shader::DEFAULT_WORKGROUP)),
        hash(&crate::reduced::kernel::MIRROR_SOURCES.concat())
    )
}

/// The backend named in a [`run_key`] (its third field).
pub fn key_backend(key: &str) -> &str {
    key.split('|').nth(2).unwrap_or("")
}

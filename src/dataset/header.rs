//! What was run, on what, and how it went: the header of a `--format json` file and the part of a
//! manifest that is not about the data file ([`Header`]), with the dataset layout's version.

use super::format::SCHEMA_VERSION;
use super::hash::hash;
use super::records::status_counts_of;
use crate::model::RotorSpec;
use crate::reduced::Precision;
use crate::sweep::{Sweep, SweepSpec};
use serde::Serialize;
use std::collections::BTreeMap;

/// What was run, on what, and how it went: the header of a `--format json` file, and the part of
/// a JSON Lines manifest that is not about the data file.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct Header {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The rotorsweep version that wrote it.
    pub rotorsweep_version: String,
    /// The sweep's name.
    pub name: String,
    /// The sweep as parsed (defaults filled in).
    pub sweep: SweepSpec,
    /// FNV-1a 64 of the sweep's canonical JSON (`fnv1a64:` + 16 hex digits).
    pub sweep_hash: String,
    /// The model as run (overrides applied).
    pub model: RotorSpec,
    /// FNV-1a 64 of the model's canonical JSON.
    pub model_hash: String,
    /// `gpu` or `cpu`.
    pub backend: String,
    /// The adapter (name, backend, type, driver), or the CPU's threads.
    pub adapter: String,
    /// Kernel precision.
    pub precision: Precision,
    /// Steady-state tolerance the kernel applied [-]: `run.tolerance`, raised in f32 to its
    /// rounding floor of 1e-4 (`docs/REDUCED.md` §4); absent (null) in manifests written before
    /// it was recorded.
    #[serde(default)]
    pub tolerance_applied: Option<f64>,
    /// Points in the sweep.
    pub points: usize,
    /// The shard this file holds (absent: the whole sweep).
    pub shard: Option<crate::dataset::shard::Shard>,
    /// First point id in the file.
    pub first_id: usize,
    /// One past the last point id.
    pub end_id: usize,
    /// Points per status.
    pub status_counts: BTreeMap<String, usize>,
    /// Trajectory steps integrated.
    pub trajectory_steps: u64,
    /// Wall time of the run [s].
    pub wall_s: f64,
    /// GPU time from timestamp queries [s] (null where not measured).
    pub gpu_s: Option<f64>,
}

/// The header of a `--format json` file of `sweep` (the points `range` of `shard`).
#[allow(clippy::too_many_arguments)]
pub fn header(
    sweep: &Sweep,
    shard: Option<crate::dataset::shard::Shard>,
    range: std::ops::Range<usize>,
    backend: &str,
    adapter: String,
    precision: Precision,
    j: &crate::dataset::journal::Journal,
) -> Header {
    Header {
        schema_version: SCHEMA_VERSION,
        rotorsweep_version: env!("CARGO_PKG_VERSION").into(),
        name: sweep.spec.name.clone(),
        sweep: sweep.spec.clone(),
        sweep_hash: hash(&sweep.spec),
        model: sweep.rotor.spec.clone(),
        model_hash: hash(&sweep.rotor.spec),
        backend: backend.to_string(),
        adapter,
        precision,
        tolerance_applied: Some(crate::reduced::run::effective_tolerance(precision, sweep.spec.run.tolerance)),
        points: sweep.len(),
        shard,
        first_id: range.start,
        end_id: range.end,
        status_counts: status_counts_of(&j.status_counts),
        trajectory_steps: j.steps,
        wall_s: j.wall_s,
        gpu_s: j.gpu_s,
    }
}

//! The dataset a sweep run writes: one JSON document, a header (what was run, on what, how long,
//! how many points of each status) and one record per point. Written to a temporary name beside
//! the target and renamed when complete, so an interrupted run never leaves a file that looks
//! finished. `sweeps/README.md` documents every field.

use super::spec::{Params, Sweep, SweepSpec};
use crate::error::{Error, Result};
use crate::model::RotorSpec;
use crate::reduced::Precision;
use crate::report::PositionHarmonics;
use crate::sim::steady::RunStatus;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Version of the dataset layout (bumped on any incompatible change).
pub const SCHEMA_VERSION: u32 = 1;

/// One point's result.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// Point index in the sweep (row-major over its axes, ψ fastest).
    pub id: usize,
    /// The point's parameters (every parameter, swept or not).
    pub params: Params,
    /// `ok`, `not_steady`, `touchdown` or `diverged` (then `positions` is empty).
    pub status: RunStatus,
    /// Revolutions integrated before the record.
    pub revs_to_steady: usize,
    /// Why a diverged run stopped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// AMBs whose journal reached the backup clearance.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub touchdown_bearings: Vec<String>,
    /// Harmonics at the node and at each AMB, exactly as `simulate --json` writes them.
    pub positions: Vec<PositionHarmonics>,
}

/// What was run, on what, and how it went.
#[derive(Debug, Clone, Serialize)]
pub struct Header {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The rotorsweep version that wrote it.
    pub rotorsweep_version: &'static str,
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
    /// Points in the sweep.
    pub points: usize,
    /// Points per status.
    pub status_counts: BTreeMap<String, usize>,
    /// Trajectory steps integrated.
    pub trajectory_steps: u64,
    /// Wall time of the run [s].
    pub wall_s: f64,
    /// GPU time from timestamp queries [s] (null where not measured).
    pub gpu_s: Option<f64>,
}

/// A whole dataset.
#[derive(Debug, Clone, Serialize)]
pub struct Dataset {
    /// The header.
    pub header: Header,
    /// One record per point, in point order.
    pub records: Vec<Record>,
}

/// FNV-1a 64-bit hash of `value`'s JSON (serde_json writes struct fields in declaration order and
/// maps sorted, so the text is canonical for our types).
pub fn hash<T: Serialize>(value: &T) -> String {
    let text = serde_json::to_string(value).unwrap_or_default();
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// Points per status.
pub fn status_counts(records: &[Record]) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for s in [RunStatus::Ok, RunStatus::NotSteady, RunStatus::Touchdown, RunStatus::Diverged] {
        m.insert(s.as_str().to_string(), 0);
    }
    for r in records {
        *m.entry(r.status.as_str().to_string()).or_insert(0) += 1;
    }
    m
}

/// The header of a run of `sweep`.
#[allow(clippy::too_many_arguments)]
pub fn header(
    sweep: &Sweep,
    records: &[Record],
    backend: &str,
    adapter: String,
    precision: Precision,
    steps: u64,
    wall_s: f64,
    gpu_s: Option<f64>,
) -> Header {
    Header {
        schema_version: SCHEMA_VERSION,
        rotorsweep_version: env!("CARGO_PKG_VERSION"),
        name: sweep.spec.name.clone(),
        sweep: sweep.spec.clone(),
        sweep_hash: hash(&sweep.spec),
        model: sweep.rotor.spec.clone(),
        model_hash: hash(&sweep.rotor.spec),
        backend: backend.to_string(),
        adapter,
        precision,
        points: sweep.len(),
        status_counts: status_counts(records),
        trajectory_steps: steps,
        wall_s,
        gpu_s,
    }
}

/// Write `text` to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    let tmp = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let io = Error::io(path);
    std::fs::write(&tmp, text).map_err(&io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

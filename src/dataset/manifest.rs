//! The manifest (dataset card) written beside a data file: the run's [`Header`], the file's
//! format, hash, records, columns and label summary; the run's identity for its journal
//! ([`run_key`]); the checks of a run's times; and the removal of an old manifest when its data
//! file is replaced.

use super::format::Format;
use super::journal::Journal;
use super::names::{legacy_manifest_of, manifest_path};
use super::shard::Shard;
use crate::dataset::columns::{sweep_columns, Column};
use crate::dataset::header::{header, Header};
use crate::error::{Error, Result};
use crate::reduced::Precision;
use crate::sweep::spec::Sweep;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The manifest (dataset card) of a data file: the run's [`Header`] and what is in the file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// What was run, on what, and how it went (its fields sit at the top level of the JSON).
    #[serde(flatten)]
    pub run: Header,
    /// `json`, `jsonl` or `parquet`.
    pub format: Format,
    /// The data file (a name in the manifest's folder).
    pub data_file: String,
    /// FNV-1a 64 of the data file's bytes.
    pub data_hash: String,
    /// Records in the data file.
    pub records: usize,
    /// Seed of a sampled sweep.
    pub seed: Option<u64>,
    /// Sampling method of a sampled sweep.
    pub method: Option<String>,
    /// The columns of a flat record (JSON Lines).
    pub columns: Vec<Column>,
    /// Class and split counts and the range of every label over the file's points (absent in
    /// manifests of schema 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub labels: Option<crate::sweep::labels::LabelSummary>,
}

/// Remove the manifest beside a data file about to be replaced, and its legacy manifest where
/// that names it (the output contract's first install step).
pub fn remove_manifest(data: &Path) -> Result<()> {
    for m in std::iter::once(manifest_path(data)).chain(legacy_manifest_of(data)) {
        if std::fs::symlink_metadata(&m).is_ok() {
            crate::fault::point("unlink");
            std::fs::remove_file(&m).map_err(Error::io(&m))?;
        }
    }
    Ok(())
}

/// The manifest of the finished file `data` whose bytes are the ones journal `j` committed (its
/// `data_hash` is the journal's hash of them; a Parquet file's is set by its writer).
#[allow(clippy::too_many_arguments)]
pub fn manifest(
    sweep: &Sweep,
    format: Format,
    data: &Path,
    shard: Option<Shard>,
    range: std::ops::Range<usize>,
    backend: &str,
    adapter: &str,
    precision: Precision,
    j: &Journal,
) -> Result<Manifest> {
    let sample = sweep.spec.sample.as_ref();
    Ok(Manifest {
        run: header(sweep, shard, range.clone(), backend, adapter.into(), precision, j),
        format,
        data_file: data.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(),
        data_hash: j.hash.clone(),
        records: range.len(),
        seed: sample.map(|x| x.seed),
        method: sample.map(|x| serde_json::to_value(x.method).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()),
        columns: sweep_columns(sweep, precision),
        labels: Some(sweep.label_summary(range)),
    })
}

//! The layout of a dataset file: JSON, JSON Lines or Parquet ([`Format`]), and the version of
//! the layout ([`SCHEMA_VERSION`]), bumped on any incompatible change.

use serde::{Deserialize, Serialize};

/// Record layout of a dataset file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// One JSON document: `{"header": …, "records": [nested records]}`.
    Json,
    /// JSON Lines: one flat record a line, with a `.manifest.json` beside it.
    Jsonl,
    /// Parquet: the flat records as typed columns, one row group per chunk, with a
    /// `.manifest.json` beside it and the manifest inside it ([`super::parquet`]).
    Parquet,
}

/// Version of the dataset layout (bumped on any incompatible change; 4: clean simulator values
/// only under `clean_` names, so a channel without a sensor is `clean_{ch}_…`, issue 40).
pub const SCHEMA_VERSION: u32 = 4;

//! The names beside a data file: its manifest (`NAME.EXT.manifest.json`, and the legacy
//! `NAME.manifest.json` read for one release), its partial file and journal, and the test that
//! tells a writer's hidden companion from a data file.

use crate::atomic::companion;
use std::path::{Path, PathBuf};

/// The manifest beside a data file: its whole name and `.manifest.json` (`data.jsonl` →
/// `data.jsonl.manifest.json`), so `NAME.jsonl`, `NAME.parquet`, `NAME.json` and `NAME` each
/// have their own.
pub fn manifest_path(data: &Path) -> PathBuf {
    let mut name = data.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| "data".into());
    name.push(".manifest.json");
    data.with_file_name(name)
}

/// The manifest name of rotorsweep 0.1.0's first releases, `data.jsonl` → `data.manifest.json`
/// (shared by every extension of one stem): read for one release where its `data_file` names
/// `data`, and removed when `data` is replaced.
pub fn legacy_manifest_path(data: &Path) -> Option<PathBuf> {
    let stem = data.file_stem()?;
    data.extension()?;
    let mut name = stem.to_os_string();
    name.push(".manifest.json");
    Some(data.with_file_name(name))
}

/// The legacy manifest of `data` ([`legacy_manifest_path`]) when one is there and its
/// `data_file` names `data` (another file's legacy manifest is not `data`'s).
pub fn legacy_manifest_of(data: &Path) -> Option<PathBuf> {
    let p = legacy_manifest_path(data)?;
    let text = crate::model::read_bounded(&p).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let name = data.file_name()?.to_str()?;
    (v.get("data_file").and_then(|d| d.as_str()) == Some(name)).then_some(p)
}

/// The partial file and its journal of a data file (hidden names beside it).
pub fn partial_paths(data: &Path) -> (PathBuf, PathBuf) {
    (companion(data, ".partial"), companion(data, ".partial.json"))
}

/// True when the file name `name` is a writer's hidden companion (partial file, journal, lock or
/// temporary) of some output: never a data file.
pub fn is_companion_name(name: &str) -> bool {
    name.starts_with('.')
        && (name.ends_with(".partial") || name.ends_with(".partial.json") || name.ends_with(".lock") || name.contains(".tmp-"))
}

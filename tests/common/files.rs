//! Scratch folders and the files tests write and read there.

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A fresh, empty folder `rotorsweep-PID-TEST-NAME` in the temporary folder, TEST being the
/// running test's name (libtest names each test's thread after it; `::` as `-`): unique to this
/// test binary, this test and `name`, so tests running in parallel never share one. An earlier
/// folder of the same name is removed first.
pub fn scratch(name: &str) -> PathBuf {
    let test = std::thread::current().name().unwrap_or("unnamed").replace("::", "-");
    let d = std::env::temp_dir().join(format!("rotorsweep-{}-{test}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `v` as pretty JSON to `dir/name`; the path.
pub fn write(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p
}

/// A JSON file's value (a manifest, most often).
pub fn manifest(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The manifests in `dir` that describe the data file `data` (named `data` + `.manifest.json`, or
/// the legacy `STEM.manifest.json` read for one release), as JSON, where their `data_file` is it.
pub fn manifests_of(dir: &Path, data: &str) -> Vec<Value> {
    let stem = Path::new(data).file_stem().unwrap().to_string_lossy().to_string();
    [format!("{data}.manifest.json"), format!("{stem}.manifest.json")]
        .iter()
        .map(|n| dir.join(n))
        .filter(|m| m.exists())
        .map(|m| manifest(&m))
        .filter(|m| m["data_file"] == data)
        .collect()
}

/// Every name in `dir` (hidden ones included).
pub fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect()
}

/// The names `v` as a set (to compare with [`names`]).
pub fn set(v: &[&str]) -> BTreeSet<String> {
    v.iter().map(|s| s.to_string()).collect()
}

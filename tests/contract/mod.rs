//! The dataset contract made whole (issue 38): one regression test for each defect a second
//! hostile probe found: merge copies only what it checked, one manifest per data file, no input
//! ever deleted or written through, stdout and stderr failures handled as data, every setting
//! that can fail checked before the first point. Each test failed on the main of 2026-12-22.

use serde_json::{json, Value};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod links;
mod merge;
mod names;
mod paper;
mod parquet;
mod prechecks;
mod streams;

pub fn bin() -> Command {
    Command::new(crate::common::rotorsweep_bin())
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotorsweep-contract-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Eight points of the default rig in well under a second (short transients: the statuses are
/// what they are; the I/O is under test).
pub fn fast() -> Value {
    json!({
        "name": "fast",
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 4, "record_revs": 1},
        "grid": {"psi_deg": {"from": 0, "to": 315, "step": 45}}
    })
}

/// Write `v` as pretty JSON to `dir/name`.
pub fn write(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p
}

/// Run the binary in `dir` with `args` and extra environment variables.
pub fn run_in(dir: &Path, args: &[&str], envs: &[(&str, &str)]) -> Output {
    let mut c = bin();
    c.current_dir(dir).args(args);
    for (k, v) in envs {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// Run and require success.
pub fn ok(dir: &Path, args: &[&str]) -> Output {
    let o = run_in(dir, args, &[]);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Exit code 2, the message naming `what`.
pub fn refused(dir: &Path, args: &[&str], what: &str) -> String {
    let o = run_in(dir, args, &[]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(what), "{args:?} must name {what}: {err}");
    err
}

/// Every name in `dir` (hidden ones included).
pub fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect()
}

/// A JSON file's value.
pub fn json_of(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

//! The kill loop of the writer tests (JSON Lines in tests/output.rs, Parquet in tests/parquet.rs).

use super::{manifest, names, run_in, scratch, set};
use std::path::Path;

/// Kill `rotorsweep ARGS` at every fault point, then `--resume` it and compare.
///
/// `reference` holds the uninterrupted run's output `data` and its manifest; `old` holds the sweep
/// `k.json` and an older output of another run at `data`, described by `data.manifest.json` and a
/// legacy-named `STEM.manifest.json`. For each fault point (`append`, `rename`, `unlink`) and
/// N = 1, 2, … (at most 20), a fresh copy of `old` is run with `args` and `ROTORSWEEP_FAULT=POINT:N`:
/// a run that finishes (past the point's last N, which must be above 1) must have written the
/// reference bytes; a killed one must leave `consistent(dir, data)` true, and then `--resume`
/// (`resume`: the whole command) must succeed with the reference bytes, a manifest agreeing with the
/// reference's on every key of `keys`, and nothing beside `k.json`, `data` and its manifest.
/// Returns the number of runs killed.
pub fn kill_at_every_fault_point(
    reference: &Path,
    old: &Path,
    data: &str,
    args: &[&str],
    resume: &[&str],
    keys: &[&str],
    consistent: fn(&Path, &str) -> Result<(), String>,
) -> usize {
    let want = std::fs::read(reference.join(data)).unwrap();
    let data_manifest = format!("{data}.manifest.json");
    let ref_manifest = manifest(&reference.join(&data_manifest));
    let legacy = format!("{}.manifest.json", Path::new(data).file_stem().unwrap().to_string_lossy());
    let mut killed = 0;
    for point in ["append", "rename", "unlink"] {
        for n in 1..=20 {
            let d = scratch(&format!("kill-{point}-{n}"));
            for f in ["k.json", data, &data_manifest, &legacy] {
                std::fs::copy(old.join(f), d.join(f)).unwrap();
            }
            let fault = format!("{point}:{n}");
            let o = run_in(&d, args, &[("ROTORSWEEP_FAULT", &fault)]);
            if o.status.success() {
                // Past the last such point: the run finished.
                assert_eq!(std::fs::read(d.join(data)).unwrap(), want, "{fault}");
                assert!(n > 1, "{point} is never reached");
                break;
            }
            killed += 1;
            consistent(&d, data).unwrap_or_else(|e| panic!("after a kill at {fault}: {e}"));
            let resumed = run_in(&d, resume, &[]);
            assert!(resumed.status.success(), "{fault}: {}", String::from_utf8_lossy(&resumed.stderr));
            assert_eq!(std::fs::read(d.join(data)).unwrap(), want, "resumed after {fault}");
            let m = manifest(&d.join(&data_manifest));
            for k in keys {
                assert_eq!(m[*k], ref_manifest[*k], "{k} after {fault}");
            }
            assert_eq!(names(&d), set(&["k.json", data, &data_manifest]), "leftovers after {fault} and --resume");
            let _ = std::fs::remove_dir_all(&d);
        }
    }
    killed
}

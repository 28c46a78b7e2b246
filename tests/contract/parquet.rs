//! `--format parquet` for every design (issue 38, defects 7 and 16): a crack-free model (cracks
//! removed by the sweep's overrides, or a model file with an empty crack list), a one-crack
//! model, sensors with and without `clean_columns`, each Parquet file equal to the JSON Lines
//! file of the same run value for value (f64 bit for bit); and a write failure (a file size
//! limit: `EFBIG`) reported as a write error naming the output, not as a parse error, with the
//! partial file kept for `--resume`.

use super::*;
use arrow_array::Array;

/// Two points of `model` (a model file name, or `default`) with `extra` merged into the sweep:
/// short transients, 8-sample orbits, the second point diverged (eccentricity 0.1 m: null
/// features).
fn sweep(model: &str, extra: Value) -> Value {
    let mut s = json!({
        "name": "pq",
        "model": model,
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 4, "record_revs": 1, "orbit_points": 8},
        "grid": {"eccentricity_m": [[1e-5, 0.1], [1e-5]]}
    });
    for (k, v) in extra.as_object().unwrap() {
        s[k] = v.clone();
    }
    s
}

/// The shipped model `name` (sweeps/NAME.json) with its cracks cut to the first `n`.
fn model_with_cracks(dir: &Path, name: &str, n: usize) -> String {
    let mut m = manifest(&crate::common::repo_dir().join("sweeps").join(format!("{name}.json")));
    let cracks: Vec<Value> = m["cracks"].as_array().unwrap().iter().take(n).cloned().collect();
    m["cracks"] = Value::Array(cracks);
    let file = format!("{name}-{n}-cracks.json");
    write(dir, &file, &m);
    file
}

/// Run `s` to JSON Lines and to Parquet in `dir`; the Parquet file holds the JSON Lines records
/// value for value, every column of the manifest (named `tag` in failures). Returns the columns.
fn same_as_json_lines(dir: &Path, tag: &str, s: &Value) -> Vec<Value> {
    write(dir, &format!("{tag}.json"), s);
    let sweep = format!("{tag}.json");
    let (jl, pq) = (format!("{tag}.jsonl"), format!("{tag}.parquet"));
    ok(dir, &["run", &sweep, "--out", &jl, "-q", "--chunk-points", "1"]);
    // The manifest keeps the data file's extension (`NAME.jsonl.manifest.json`), or has the
    // older name without it.
    let named = [format!("{jl}.manifest.json"), format!("{tag}.manifest.json")].map(|n| dir.join(n));
    let found = named.iter().find(|p| p.exists()).expect("a manifest");
    let columns = manifest(found)["columns"].as_array().unwrap().clone();
    let o = run_in(dir, &["run", &sweep, "--out", &pq, "-q", "--chunk-points", "1"], &[]);
    assert!(o.status.success(), "{tag}: --format parquet: {}", String::from_utf8_lossy(&o.stderr));
    let (b, groups, _) = crate::parquet::read(&dir.join(&pq));
    assert_eq!(groups.len(), 2, "{tag}: one row group per chunk");
    assert_eq!(b.iter().map(|b| b.num_rows()).sum::<usize>(), 2, "{tag}");
    for batch in &b {
        assert_eq!(batch.num_columns(), columns.len(), "{tag}");
        for c in &columns {
            let name = c["name"].as_str().unwrap();
            let col = batch.column_by_name(name).unwrap_or_else(|| panic!("{tag}: no column {name}"));
            assert_eq!(col.len(), batch.num_rows(), "{tag}: {name} has every row");
        }
    }
    // Value for value, the schema with units and descriptions (tests/parquet.rs).
    crate::parquet::assert_same_records(&dir.join(&jl), &dir.join(&pq), &columns);
    let names: Vec<&str> = columns.iter().map(|c| c["name"].as_str().unwrap()).collect();
    // With a sensors section the node probe measures node_y; without one it is clean, and so
    // written only under its `clean_` name.
    let orbit = if s.get("sensors").is_some() { "node_y_orbit" } else { "clean_node_y_orbit" };
    assert!(names.contains(&"crack_present") && names.contains(&orbit), "{tag}: {names:?}");
    columns
}

/// Defect 7: a crack-free model (`"overrides": {"cracks": null}`, or a model file with no
/// cracks) computed every point, then failed to write its Parquet file (exit 2, unequal column
/// lengths) and left a partial file that could never be finished; so did no other design.
#[test]
fn every_design_writes_parquet_equal_to_its_json_lines() {
    let d = scratch("parquet-designs");
    let kind = |cols: &[Value], name: &str| cols.iter().find(|c| c["name"] == name).unwrap()["type"].clone();
    // Cracks removed by the sweep's overrides (a JSON merge patch: null removes the key).
    let cols = same_as_json_lines(&d, "free", &sweep("default", json!({"overrides": {"cracks": null}})));
    assert_eq!(kind(&cols, "crack_present"), "list<bool>[0]");
    assert_eq!(kind(&cols, "crack_depth_m"), "list<float>[0]");
    // A model file with an empty crack list (the free rig), with sensors and their clean columns.
    let free = model_with_cracks(&d, "free_rig", 0);
    let cols = same_as_json_lines(&d, "free-file", &sweep(&free, json!({"sensors": {"clean_columns": true}})));
    assert!(cols.iter().any(|c| c["name"] == "clean_node_y_amp"), "clean columns asked for");
    // The torsion (sensors.torsion all 0 by default) is clean: once, under its `clean_` name.
    assert_eq!(cols.iter().filter(|c| c["name"] == "clean_node_torsion_amp").count(), 1);
    assert!(!cols.iter().any(|c| c["name"] == "node_torsion_amp"), "clean torsion under a plain name");
    // One crack, with sensors (measured values only).
    let one = model_with_cracks(&d, "default_rig", 1);
    let cols = same_as_json_lines(&d, "one", &sweep(&one, json!({"sensors": {}})));
    assert_eq!(kind(&cols, "crack_present"), "list<bool>[1]");
    // The default rig's two cracks, clean.
    same_as_json_lines(&d, "two", &sweep("default", json!({})));
    let left: Vec<String> = names(&d).into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(left.is_empty(), "no partial, journal, lock or temporary left: {left:?}");
}

/// Run `args` in `dir` under a file size limit of `blocks` (SIGXFSZ ignored, so a write past
/// the limit fails with EFBIG as on a full disk, and the process goes on to report it).
fn run_limited(dir: &Path, blocks: u64, args: &[&str]) -> Output {
    let bin = crate::common::rotorsweep_bin();
    let script = format!("trap '' XFSZ; ulimit -f {blocks} && exec \"$0\" \"$@\"");
    Command::new("sh").current_dir(dir).arg("-c").arg(script).arg(bin).args(args).output().unwrap()
}

/// Defect 16: a write failure of the Parquet file (a full disk; here a file size limit) was
/// reported as "cannot parse … Parquet", an input error about reading.
#[test]
fn a_failed_parquet_write_is_a_write_error_naming_the_output() {
    let d = scratch("parquet-efbig");
    let mut s = fast();
    s["grid"] = json!({"psi_deg": [0.0, 90.0]});
    write(&d, "s.json", &s);
    ok(&d, &["run", "s.json", "--out", "whole.jsonl", "-q"]);
    ok(&d, &["run", "s.json", "--out", "whole.parquet", "-q"]);
    let (partial, pq) =
        (std::fs::metadata(d.join("whole.jsonl")).unwrap().len(), std::fs::metadata(d.join("whole.parquet")).unwrap().len());
    // A limit above the partial file (the JSON Lines records) and below the Parquet file, in
    // 512-byte blocks (dash) or 1024-byte ones (bash).
    let blocks = partial / 512 + 1;
    assert!(2 * 512 * blocks < pq, "the window: partial {partial} B, Parquet {pq} B");
    let before = names(&d);
    let o = run_limited(&d, blocks, &["run", "s.json", "--out", "o.parquet", "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!err.contains("cannot parse"), "a write failure is not a parse error: {err}");
    assert!(err.contains("o.parquet") && err.contains("cannot write"), "names the output and says it could not be written: {err}");
    assert!(err.contains("File too large") || err.contains("os error 27"), "the cause: {err}");
    // The exit code of every other failed write (the JSON Lines partial file past the limit).
    let jl = run_limited(&d, 1, &["run", "s.json", "--out", "o.jsonl", "-q"]);
    assert_eq!(o.status.code(), jl.status.code(), "{err} / {}", String::from_utf8_lossy(&jl.stderr));
    assert_eq!(o.status.code(), Some(2), "{err}");
    let new: Vec<String> = names(&d).difference(&before).cloned().collect();
    assert!(!new.iter().any(|n| n == "o.parquet" || n.contains("manifest") || n.contains(".tmp-")), "no output, no temporary: {new:?}");
    assert!(new.contains(&".o.parquet.partial".to_string()), "the computed records are kept: {new:?}");
    // With room again, --resume finishes it: the file one uninterrupted run writes.
    ok(&d, &["run", "s.json", "--out", "o.parquet", "-q", "--resume"]);
    assert_eq!(std::fs::read(d.join("o.parquet")).unwrap(), std::fs::read(d.join("whole.parquet")).unwrap());
}

//! Dataset I/O never loses or mixes data (issue 21): no writer overwrites one of its inputs or
//! replaces a device, a FIFO or a folder; bad outputs and settings are refused before anything
//! is computed; one run at a time holds an output; a run killed at any step of its writes leaves
//! either no output or a complete, hash-consistent one, and `--resume` always ends byte-identical
//! to an uninterrupted run; `--resume` and `merge` check every file they are given; a closed
//! pipe ends quietly. One test per defect found, then a generated kill test.

use crate::common::{bin, fast, kill_at_every_fault_point, manifest, names, refused, run_in, scratch, set, write};
use rotorsweep::dataset::hash::file_hash;
use serde_json::{json, Value};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

#[test]
fn no_writer_overwrites_its_inputs() {
    let d = scratch("inputs");
    let sweep = write(&d, "k.json", &fast());
    let before = std::fs::read(&sweep).unwrap();
    std::os::unix::fs::symlink("k.json", d.join("alias.json")).unwrap();
    for args in [
        &["run", "k.json", "--out", "k.json"][..],
        &["run", "k.json", "--out", "k.json", "--format", "jsonl"],
        &["run", "k.json", "--out", "alias.json", "--format", "jsonl"],
        &["run", "k.json", "--out", "./sub/../k.json"],
        &["points", "k.json", "--out", "k.json"],
        &["points", "k.json", "--out", "alias.json"],
    ] {
        refused(&d, args, "`--out`");
    }
    // The sweep's model file, and a manifest name that is the input.
    std::fs::write(d.join("m.json"), rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    let mut with_model = fast();
    with_model["model"] = json!("m.json");
    write(&d, "o.jsonl.manifest.json", &with_model);
    let err = refused(&d, &["run", "o.jsonl.manifest.json", "--out", "m.json"], "`--out`");
    assert!(err.contains("m.json"), "{err}");
    let err = refused(&d, &["run", "o.jsonl.manifest.json", "--out", "o.jsonl"], "`--out`");
    assert!(err.contains("o.jsonl.manifest.json"), "{err}");
    assert_eq!(std::fs::read(&sweep).unwrap(), before, "the sweep file is unchanged");
    assert_eq!(std::fs::read_to_string(d.join("m.json")).unwrap(), rotorsweep::model::DEFAULT_RIG_JSON);
    assert_eq!(names(&d), set(&["k.json", "alias.json", "m.json", "o.jsonl.manifest.json"]), "nothing written");
    // merge: an input shard's data or manifest as --out.
    assert!(run_in(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", "0/2", "-q"], &[]).status.success());
    assert!(run_in(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", "1/2", "-q"], &[]).status.success());
    let shard0 = std::fs::read(d.join("s-00000-of-00002.jsonl")).unwrap();
    refused(&d, &["merge", "s-00000-of-00002.jsonl", "s-00001-of-00002.jsonl", "--out", "s-00000-of-00002.jsonl"], "`--out`");
    assert_eq!(std::fs::read(d.join("s-00000-of-00002.jsonl")).unwrap(), shard0);
}

/// A character device of our own (no /dev node is touched): `mknod` needs root, else `None`.
fn char_device(dir: &Path) -> Option<PathBuf> {
    let p = dir.join("null");
    let ok = Command::new("mknod").arg(&p).args(["c", "1", "3"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    ok.then_some(p)
}

#[test]
fn devices_and_fifos_are_written_through_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let d = scratch("special");
    write(&d, "k.json", &fast());
    let fifo = d.join("pipe");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let expected = run_in(&d, &["run", "k.json", "--format", "jsonl", "-q"], &[]).stdout;
    for args in [&["run", "k.json", "--out", "pipe", "--format", "jsonl", "-q"][..], &["points", "k.json", "--out", "pipe"]] {
        let f = fifo.clone();
        let reader = std::thread::spawn(move || std::fs::read(f).unwrap());
        let o = run_in(&d, args, &[]);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        let got = reader.join().unwrap();
        if args[0] == "run" {
            assert_eq!(got, expected, "the FIFO carries the records as standard output does");
        } else {
            assert_eq!(got.iter().filter(|&&b| b == b'\n').count(), 8);
        }
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo(), "still a FIFO");
    }
    refused(&d, &["run", "k.json", "--out", "pipe", "--resume", "--format", "jsonl"], "--resume");
    refused(&d, &["run", "k.json", "--out", "pipe", "--shard", "0/2", "--format", "jsonl"], "--shard");
    if let Some(dev) = char_device(&d) {
        for args in [&["run", "k.json", "--out", "null", "--format", "jsonl", "-q"][..], &["run", "k.json", "--out", "null", "-q"]] {
            let o = run_in(&d, args, &[]);
            assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
            assert!(std::fs::metadata(&dev).unwrap().file_type().is_char_device(), "still a device");
        }
        assert!(run_in(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", "0/1", "-q"], &[]).status.success());
        let o = run_in(&d, &["merge", "s-00000-of-00001.jsonl", "--out", "null"], &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(std::fs::metadata(&dev).unwrap().file_type().is_char_device());
        assert!(!d.join("null.manifest.json").exists(), "no manifest beside a device");
    }
    let left: BTreeSet<String> = names(&d).into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(left.is_empty(), "no partial file, journal or lock left: {left:?}");
}

#[test]
fn bad_outputs_are_refused_before_computing() {
    let d = scratch("late");
    write(&d, "k.json", &fast());
    std::fs::write(d.join("file.txt"), "x").unwrap();
    std::fs::create_dir(d.join("folder")).unwrap();
    for out in ["newdir/", "o.jsonl/", "missing/o.jsonl", "file.txt/o.jsonl", "folder", "."] {
        let t0 = std::time::Instant::now();
        refused(&d, &["run", "k.json", "--out", out, "-q"], "`--out`");
        refused(&d, &["points", "k.json", "--out", out], "`--out`");
        // The basis alone takes longer than this: nothing was computed.
        assert!(t0.elapsed().as_secs_f64() < 5.0);
    }
    // A folder where the partial file or the manifest would go.
    std::fs::create_dir(d.join(".o.jsonl.partial")).unwrap();
    refused(&d, &["run", "k.json", "--out", "o.jsonl"], ".o.jsonl.partial");
    assert_eq!(names(&d), set(&["k.json", "file.txt", "folder", ".o.jsonl.partial"]));
}

#[test]
fn a_second_run_on_the_same_output_is_refused_while_the_first_writes() {
    let d = scratch("lock");
    let mut slow = fast();
    slow["run"]["min_revs"] = json!(40);
    slow["run"]["max_revs"] = json!(40);
    slow["grid"]["psi_deg"] = json!({"from": 0, "to": 350, "step": 10});
    write(&d, "k.json", &slow);
    let mut first = bin().current_dir(&d).args(["run", "k.json", "--out", "o.jsonl", "-q", "--chunk-points", "4"]).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while !d.join(".o.jsonl.lock").exists() {
        assert!(t0.elapsed().as_secs() < 30, "the first run never took its lock");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let err = refused(&d, &["run", "k.json", "--out", "o.jsonl", "--precision", "f64"], "another run is writing");
    assert!(err.contains(&format!("pid {}", first.id())), "{err}");
    assert!(first.try_wait().unwrap().is_none(), "the first run was still writing when the second was refused");
    refused(&d, &["points", "k.json", "--out", "o.jsonl"], "another run is writing");
    assert!(first.wait().unwrap().success());
    let m = manifest(&d.join("o.jsonl.manifest.json"));
    assert_eq!(m["precision"], "f32");
    assert_eq!(m["data_hash"].as_str().unwrap(), file_hash(&d.join("o.jsonl")).unwrap());
    assert_eq!(names(&d), set(&["k.json", "o.jsonl", "o.jsonl.manifest.json"]));
}

/// Shared by the kill tests: a finished JSON Lines output in `dir` is either absent or its
/// manifest matches its data (hash and record count); so does a legacy-named manifest
/// (`NAME.manifest.json`, read for one release) that names it.
fn consistent(dir: &Path, data: &str) -> Result<(), String> {
    for man in crate::common::manifests_of(dir, data) {
        let p = dir.join(data);
        let hash = file_hash(&p).map_err(|e| format!("manifest without data: {e}"))?;
        let lines = std::fs::read(&p).unwrap().iter().filter(|&&b| b == b'\n').count();
        if man["data_hash"].as_str() != Some(hash.as_str()) || man["records"].as_u64() != Some(lines as u64) {
            return Err(format!("manifest {} / {} records beside data {hash} / {lines} lines", man["data_hash"], man["records"]));
        }
    }
    Ok(())
}

#[test]
fn a_run_killed_at_any_write_leaves_no_output_or_a_whole_one_and_resume_ends_byte_identical() {
    let base = scratch("kill");
    write(&base, "k.json", &fast());
    let args = ["run", "k.json", "--out", "o.jsonl", "-q", "--chunk-points", "2"];
    assert!(run_in(&base, &args, &[]).status.success());
    // An older output of another run at the same name: a kill must never pair its manifest with
    // the new data, or the new manifest with its data.
    let old = scratch("kill-old");
    write(&old, "k.json", &fast());
    assert!(run_in(&old, &["run", "k.json", "--out", "o.jsonl", "-q", "--precision", "f64"], &[]).status.success());
    // ... described twice: by its manifest and by an older release's legacy-named one, which the
    // install removes too (first the manifest, then the legacy one, then the data is renamed in).
    std::fs::copy(old.join("o.jsonl.manifest.json"), old.join("o.manifest.json")).unwrap();
    let resume = ["run", "k.json", "--out", "o.jsonl", "-q", "--resume", "--chunk-points", "3"];
    let keys = ["data_hash", "records", "status_counts", "precision", "sweep_hash"];
    let killed = kill_at_every_fault_point(&base, &old, "o.jsonl", &args, &resume, &keys, consistent);
    // 4 chunk commits; 7 renames (journal 5 times, data, manifest); 3 unlinks (the old manifest,
    // the legacy one, the journal).
    assert_eq!(killed, 4 + 7 + 3);
}

#[test]
fn merge_killed_at_any_write_leaves_no_output_or_a_whole_one() {
    let d = scratch("kill-merge");
    write(&d, "k.json", &fast());
    for k in 0..2 {
        let s = format!("{k}/2");
        assert!(run_in(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", &s, "-q"], &[]).status.success());
    }
    assert!(run_in(&d, &["run", "k.json", "--out", "whole.jsonl", "-q"], &[]).status.success());
    let whole = std::fs::read(d.join("whole.jsonl")).unwrap();
    let shards = ["s-00000-of-00002.jsonl", "s-00001-of-00002.jsonl"];
    // An old, different merged file at the output's name.
    std::fs::copy(d.join(shards[0]), d.join("m.jsonl")).unwrap();
    std::fs::copy(d.join("s-00000-of-00002.jsonl.manifest.json"), d.join("m.jsonl.manifest.json")).unwrap();
    for fault in ["unlink:1", "rename:1", "rename:2"] {
        let o = run_in(&d, &["merge", shards[0], shards[1], "--out", "m.jsonl"], &[("ROTORSWEEP_FAULT", fault)]);
        assert!(!o.status.success(), "{fault} is reached");
        consistent(&d, "m.jsonl").unwrap_or_else(|e| panic!("merge killed at {fault}: {e}"));
        let o = run_in(&d, &["merge", shards[0], shards[1], "--out", "m.jsonl"], &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(std::fs::read(d.join("m.jsonl")).unwrap(), whole);
        consistent(&d, "m.jsonl").unwrap();
        let hidden: Vec<String> = names(&d).into_iter().filter(|n| n.starts_with('.')).collect();
        assert!(hidden.is_empty(), "{fault}: {hidden:?}");
    }
}

#[test]
fn resume_refuses_a_journal_or_partial_file_that_was_changed() {
    let base = scratch("journal");
    write(&base, "k.json", &fast());
    // Killed after 3 of 4 chunks (2 points each): 6 records committed.
    let args = ["run", "k.json", "--out", "o.jsonl", "-q", "--chunk-points", "2"];
    let o = run_in(&base, &args, &[("ROTORSWEEP_FAULT", "append:4")]);
    assert!(!o.status.success());
    let journal = std::fs::read_to_string(base.join(".o.jsonl.partial.json")).unwrap();
    assert!(journal.contains("\"done\":6"), "{journal}");
    let partial = std::fs::read(base.join(".o.jsonl.partial")).unwrap();
    let edits: Vec<(&str, String, Vec<u8>)> = vec![
        ("done 8", journal.replace("\"done\":6", "\"done\":8"), partial.clone()),
        ("done 4", journal.replace("\"done\":6", "\"done\":4"), partial.clone()),
        ("counts", journal.replace("\"status_counts\":{", "\"status_counts\":{\"diverged\":1,"), partial.clone()),
        ("a flipped byte", journal.clone(), {
            let mut p = partial.clone();
            let at = p.iter().position(|&b| b == b'.').unwrap() + 1;
            p[at] = if p[at] == b'1' { b'2' } else { b'1' };
            p
        }),
        ("cut", journal.clone(), partial[..partial.len() / 2].to_vec()),
        ("duplicate key", journal.replacen("{", "{\"done\":6,", 1), partial.clone()),
    ];
    for (what, j, p) in edits {
        let d = scratch(&format!("journal-{}", what.replace(' ', "-")));
        std::fs::copy(base.join("k.json"), d.join("k.json")).unwrap();
        std::fs::write(d.join(".o.jsonl.partial.json"), &j).unwrap();
        std::fs::write(d.join(".o.jsonl.partial"), &p).unwrap();
        let err = refused(&d, &["run", "k.json", "--out", "o.jsonl", "--resume"], "--resume");
        assert!(err.contains(".o.jsonl.partial"), "{what}: names the file: {err}");
        assert_eq!(std::fs::read_to_string(d.join(".o.jsonl.partial.json")).unwrap(), j, "{what}: journal unchanged");
        assert_eq!(std::fs::read(d.join(".o.jsonl.partial")).unwrap(), p, "{what}: partial file unchanged");
        assert!(!d.join("o.jsonl").exists());
    }
    // Untouched, it resumes.
    assert!(run_in(&base, &["run", "k.json", "--out", "o.jsonl", "-q", "--resume"], &[]).status.success());
}

#[test]
fn merge_recounts_and_checks_every_shard_manifest() {
    let d = scratch("merge-trust");
    write(&d, "k.json", &fast());
    for k in 0..2 {
        let s = format!("{k}/2");
        assert!(run_in(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", &s, "-q"], &[]).status.success());
    }
    let m1 = d.join("s-00001-of-00002.jsonl.manifest.json");
    let good = std::fs::read_to_string(&m1).unwrap();
    let v: Value = serde_json::from_str(&good).unwrap();
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut x = v.clone();
        f(&mut x);
        serde_json::to_string_pretty(&x).unwrap()
    };
    let cases: Vec<(&str, String, &str)> = vec![
        ("columns cut", edit(&|x| x["columns"] = json!(x["columns"].as_array().unwrap()[..3].to_vec())), "columns"),
        ("counts edited", edit(&|x| x["status_counts"]["diverged"] = json!(3)), "status"),
        ("sweep edited", edit(&|x| x["sweep"]["name"] = json!("other")), "sweep"),
        ("tolerance edited", edit(&|x| x["tolerance_applied"] = json!(0.5)), "another run"),
        ("duplicate key", good.replacen("{", "{\"records\": 4,", 1), "duplicate key"),
    ];
    for (what, text, named) in cases {
        std::fs::write(&m1, &text).unwrap();
        let err = refused(&d, &["merge", ".", "--out", "m.jsonl"], named);
        assert!(!d.join("m.jsonl").exists() && !d.join("m.jsonl.manifest.json").exists(), "{what}: nothing written ({err})");
    }
    std::fs::write(&m1, &good).unwrap();
    assert!(run_in(&d, &["merge", ".", "--out", "m.jsonl"], &[]).status.success());
}

#[test]
fn settings_fatal_at_some_point_are_refused_before_the_first_naming_the_json_path() {
    let d = scratch("fatal");
    let cases = [
        (json!({"modes": 32}), json!({"speed_rad_s": [18.1, 0.1]}), "run.modes"),
        (json!({"cutoff_hz": 5000.0}), json!({"speed_rad_s": [18.1, 0.1]}), "run.cutoff_hz"),
        (json!({"steps_per_rev": 300}), json!({}), "run.steps_per_rev"),
    ];
    for (run, grid, field) in cases {
        let mut s = fast();
        for (k, v) in run.as_object().unwrap() {
            s["run"][k] = v.clone();
        }
        for (k, v) in grid.as_object().unwrap() {
            s["grid"][k] = v.clone();
        }
        write(&d, "k.json", &s);
        let err = refused(&d, &["run", "k.json", "--out", "o.jsonl"], &format!("`{field}"));
        assert!(!err.contains("--modes") && !err.contains("--cutoff-hz"), "a sweep file names no CLI flag: {err}");
        assert_eq!(names(&d), set(&["k.json"]), "{field}: nothing written");
    }
}

#[test]
fn gains_below_the_amb_stability_bound_are_refused_alike_by_run_and_validate() {
    let d = scratch("gain");
    let mut s = fast();
    s["grid"] = json!({"p_scale": [1.0, 0.5]});
    write(&d, "k.json", &s);
    for cmd in ["run", "validate", "points"] {
        let t0 = std::time::Instant::now();
        let err = refused(&d, &[cmd, "k.json"], "`grid.p_scale[1]`");
        assert!(err.contains("k_i P - k_s"), "{err}");
        assert!(t0.elapsed().as_secs_f64() < 5.0, "{cmd}: refused before computing");
    }
    let mut s = fast();
    s.as_object_mut().unwrap().remove("grid");
    s["sample"] = json!({"method": "random", "count": 4, "seed": 1, "params": {"p_scale": {"uniform": [0.3, 1.0]}}});
    write(&d, "k.json", &s);
    refused(&d, &["run", "k.json"], "`sample.params.p_scale`");
    refused(&d, &["validate", "k.json"], "`sample.params.p_scale`");
    // The floor is the model's own rule (ambs[i].p_gain): at the floor itself the model is valid.
    let rig = rotorsweep::model::Rotor::default_rig();
    let floor = rig.p_scale_floor();
    assert!(floor > 0.5 && floor < 0.7, "default rig: {floor}");
    let mut spec = rig.spec.clone();
    for a in spec.ambs.iter_mut() {
        a.p_gain *= floor * (1.0 + 1e-9);
    }
    assert!(rotorsweep::model::Rotor::new(spec.clone()).is_ok());
    for a in spec.ambs.iter_mut() {
        a.p_gain *= 1.0 - 1e-6;
    }
    assert!(rotorsweep::model::Rotor::new(spec).is_err());
}

/// The values of a grid axis as `points` realises them.
fn axis_values(d: &Path, grid: Value, column: &str) -> Vec<f64> {
    let mut s = fast();
    s["grid"] = grid;
    write(d, "a.json", &s);
    let o = run_in(d, &["points", "a.json"], &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut v: Vec<f64> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| {
            let x: Value = serde_json::from_str(l).unwrap();
            let c = &x[column];
            c.as_f64().unwrap_or_else(|| c[0].as_f64().unwrap())
        })
        .collect();
    v.dedup();
    v
}

#[test]
fn ranges_end_exactly_at_to_and_say_how_many_values_they_would_give() {
    let d = scratch("ranges");
    // Count ranges: the last value is `to` as written (0.10000000000000002 was refused).
    assert_eq!(
        axis_values(&d, json!({"eccentricity_m": [{"from": 0, "to": 0.1, "count": 4}, [1e-5]]}), "eccentricity_m").last(),
        Some(&0.1)
    );
    let rig = rotorsweep::model::Rotor::default_rig();
    let half = 0.5 * rig.element_diameter[rig.spec.cracks[0].element - 1];
    let depths = axis_values(&d, json!({"depth_m": [{"from": 0.001, "to": half, "count": 4}, [0.0176]]}), "crack_depth_m");
    assert_eq!(depths.len(), 4);
    assert_eq!(depths[3], half);
    let ds = axis_values(&d, json!({"d_scale": {"from": 0.1, "to": 10, "count": 14}}), "d_scale");
    assert_eq!((ds.len(), ds[0], ds[13]), (14, 0.1, 10.0));
    // Step ranges: stop within a relative 1e-9 of `to`, and end on it.
    assert_eq!(axis_values(&d, json!({"d_scale": {"from": 0.1, "to": 0.3, "step": 0.1}}), "d_scale"), vec![0.1, 0.2, 0.3]);
    assert_eq!(axis_values(&d, json!({"d_scale": {"from": 0.7, "to": 1.3, "step": 0.2}}), "d_scale").len(), 4);
    // Overflowing counts: the message says how many values and the limit.
    for range in [json!({"from": -1e308, "to": 1e308, "step": 1}), json!({"from": 0, "to": 10, "step": 1e-300})] {
        let mut s = fast();
        s["grid"]["psi_deg"] = range;
        write(&d, "k.json", &s);
        let err = refused(&d, &["run", "k.json"], "`grid.psi_deg.step`");
        assert!(err.contains("values") && err.contains("at most 100000") && !err.contains("= []"), "{err}");
    }
}

#[test]
fn negative_shards_and_samples_are_refused_by_the_program_naming_the_flag() {
    let d = scratch("flags");
    write(&d, "k.json", &fast());
    refused(&d, &["run", "k.json", "--shard", "-1/2"], "`--shard`");
    refused(&d, &["points", "k.json", "--shard", "-1/2"], "`--shard`");
    refused(&d, &["validate", "k.json", "--samples", "-1"], "`--samples`");
    let o = run_in(&d, &["run", "k.json", "--out", "x/o.jsonl"], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`--out`") && !err.contains(".partial"), "an I/O refusal names the flag: {err}");
}

#[test]
fn duplicate_keys_are_refused_in_every_json_input() {
    let d = scratch("dup");
    let rig = rotorsweep::model::DEFAULT_RIG_JSON;
    let dup_model = rig.replacen('{', "{\n  \"speed\": 0.05,", 1);
    std::fs::write(d.join("dup.json"), &dup_model).unwrap();
    refused(&d, &["simulate", "--model", "dup.json"], "duplicate");
    let mut s = fast();
    s["model"] = json!("dup.json");
    write(&d, "k.json", &s);
    let err = refused(&d, &["run", "k.json"], "duplicate key");
    assert!(err.contains("`speed`"), "{err}");
    let text = serde_json::to_string(&fast()).unwrap();
    for (what, t) in [
        ("range", text.replace("\"from\":0", "\"from\":0,\"from\":90")),
        ("overrides", text.replacen('{', "{\"overrides\":{\"gravity\":0.0,\"gravity\":9.81},", 1)),
        ("run", text.replace("\"record_revs\":1", "\"record_revs\":1,\"record_revs\":2")),
    ] {
        std::fs::write(d.join("k.json"), t).unwrap();
        let err = refused(&d, &["points", "k.json"], "duplicate key");
        assert!(err.contains('`'), "{what}: the JSON path is named: {err}");
    }
}

#[test]
fn a_run_whose_every_point_diverged_exits_3_with_the_counts() {
    let d = scratch("exit");
    let mut s = fast();
    s["grid"] = json!({"eccentricity_m": [[0.1], [0.1]]});
    write(&d, "k.json", &s);
    let o = run_in(&d, &["run", "k.json", "--out", "o.jsonl"], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("diverged 1") && err.contains("every one of the 1 points diverged"), "{err}");
    // Written all the same: the records say why.
    let m = manifest(&d.join("o.jsonl.manifest.json"));
    assert_eq!(m["status_counts"]["diverged"], 1);
    // A run with some results exits 0 whatever the other statuses (they are data).
    let mut s = fast();
    s["grid"] = json!({"eccentricity_m": [[1e-5, 0.1], [1e-5]]});
    write(&d, "k.json", &s);
    let o = run_in(&d, &["run", "k.json", "--out", "o.jsonl", "-q"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_closed_pipe_ends_quietly_and_leaves_nothing() {
    let d = scratch("pipe");
    let tmp = d.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    write(&d, "k.json", &fast());
    let mut many = fast();
    many["grid"]["psi_deg"] = json!({"from": 0, "to": 3599, "step": 0.05});
    write(&d, "many.json", &many);
    for args in [
        &["run", "k.json", "-q", "--chunk-points", "1"][..],
        &["run", "k.json", "-q", "--format", "jsonl", "--chunk-points", "1"],
        &["points", "many.json"],
    ] {
        let mut c = bin().current_dir(&d).args(args).env("TMPDIR", &tmp).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let mut head = [0u8; 50];
        use std::io::Read;
        c.stdout.as_mut().unwrap().read_exact(&mut head).unwrap();
        drop(c.stdout.take());
        let o = c.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(o.stderr.is_empty(), "{args:?}: quiet: {}", String::from_utf8_lossy(&o.stderr));
        assert!(names(&tmp).is_empty(), "{args:?}: nothing left in the temp folder: {:?}", names(&tmp));
        assert_eq!(names(&d), set(&["k.json", "many.json", "tmp"]));
    }
}

#[test]
fn probed_aliases_mixed_splits_and_stale_manifests_are_refused_or_cleared() {
    let d = scratch("probe");
    write(&d, "k.json", &fast());
    // Another output's hidden companions, and a manifest name, are never an output.
    for out in [".o.jsonl.lock", ".o.jsonl.partial", ".o.jsonl.partial.json", ".o.jsonl.tmp-1", "o.manifest.json"] {
        refused(&d, &["run", "k.json", "--out", out], "`--out`");
        refused(&d, &["points", "k.json", "--out", out], "`--out`");
    }
    // Shards of two different splits never merge (ids would be lost or repeated).
    for (out, split) in [("s.jsonl", 2), ("t.jsonl", 3)] {
        for k in 0..split {
            let s = format!("{k}/{split}");
            assert!(run_in(&d, &["run", "k.json", "--out", out, "--shard", &s, "-q"], &[]).status.success());
        }
    }
    for pair in [
        ["t-00000-of-00003.jsonl", "s-00001-of-00002.jsonl"],
        ["s-00000-of-00002.jsonl", "t-00001-of-00003.jsonl"],
        ["s-00000-of-00002.jsonl", "t-00002-of-00003.jsonl"],
    ] {
        refused(&d, &["merge", pair[0], pair[1], "--out", "m.jsonl"], "another run");
        assert!(!d.join("m.jsonl").exists());
    }
    // A JSON document or a points file replacing a JSON Lines output takes its manifest along.
    assert!(run_in(&d, &["run", "k.json", "--out", "x.jsonl", "-q"], &[]).status.success());
    assert!(run_in(&d, &["run", "k.json", "--out", "x.jsonl", "--format", "json", "-q"], &[]).status.success());
    assert!(!d.join("x.jsonl.manifest.json").exists(), "no manifest beside data it does not describe");
    assert!(run_in(&d, &["run", "k.json", "--out", "y.jsonl", "-q"], &[]).status.success());
    assert!(run_in(&d, &["points", "k.json", "--out", "y.jsonl"], &[]).status.success());
    assert!(!d.join("y.jsonl.manifest.json").exists());
    // --resume keeps a finished output only when its manifest is the one this run writes.
    assert!(run_in(&d, &["run", "k.json", "--out", "z.jsonl", "-q"], &[]).status.success());
    let good = std::fs::read_to_string(d.join("z.jsonl.manifest.json")).unwrap();
    let mut v: Value = serde_json::from_str(&good).unwrap();
    v["columns"] = json!(v["columns"].as_array().unwrap()[..3].to_vec());
    std::fs::write(d.join("z.jsonl.manifest.json"), serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let o = run_in(&d, &["run", "k.json", "--out", "z.jsonl", "--resume"], &[]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("recomputing"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(manifest(&d.join("z.jsonl.manifest.json"))["columns"], serde_json::from_str::<Value>(&good).unwrap()["columns"]);
    // `--out -` is standard output.
    let o = run_in(&d, &["points", "k.json", "--out", "-"], &[]);
    assert!(o.status.success() && o.stdout.iter().filter(|&&b| b == b'\n').count() == 8 && !d.join("-").exists());
}

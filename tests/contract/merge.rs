//! `merge` copies only what it checked (defect 1), writes standard output for `--out -` (12),
//! recomputes every manifest field from the sweep and model it carries and knows every field
//! (13), and joins shards with hidden names (15).

use super::*;
use rotorsweep::dataset::hash::file_hash;

/// Two shards and the whole run of the fast sweep in `d`, as `NAME.EXT` (`s-0000K-of-00002.EXT`,
/// `whole.EXT`); the shards' names.
fn shards(d: &Path, ext: &str) -> [String; 2] {
    write(d, "k.json", &fast());
    for k in 0..2 {
        ok(d, &["run", "k.json", "--out", &format!("s.{ext}"), "--shard", &format!("{k}/2"), "-q"]);
    }
    ok(d, &["run", "k.json", "--out", &format!("whole.{ext}"), "-q"]);
    [format!("s-00000-of-00002.{ext}"), format!("s-00001-of-00002.{ext}")]
}

/// Run `merge` held at its `merge-checked` pause (every shard checked, nothing copied), call
/// `meanwhile` there, let it go on: its output.
fn merge_with_change(d: &Path, args: &[&str], meanwhile: impl FnOnce()) -> Output {
    use std::os::unix::fs::OpenOptionsExt;
    let fifo = d.join("hold");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let mut child = bin()
        .current_dir(d)
        .args(args)
        .env("ROTORSWEEP_PAUSE", format!("merge-checked:{}", fifo.display()))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // O_NONBLOCK: opening the FIFO's write end succeeds only once merge holds its read end.
    let t0 = std::time::Instant::now();
    let writer = loop {
        match std::fs::OpenOptions::new().write(true).custom_flags(0o4000).open(&fifo) {
            Ok(w) => break w,
            Err(_) => {
                assert!(child.try_wait().unwrap().is_none(), "merge ended before its pause");
                assert!(t0.elapsed().as_secs() < 60, "merge never reached its pause");
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
        }
    };
    meanwhile();
    drop(writer);
    let o = child.wait_with_output().unwrap();
    std::fs::remove_file(&fifo).unwrap();
    o
}

/// Defect 1: a shard changed in place after its check (a rerun writing into it) is refused, and
/// nothing is written; one replaced by another file after its check (a requeued task's rename)
/// is merged as it was checked. JSON Lines and Parquet.
#[test]
fn merge_copies_only_what_it_checked() {
    for ext in ["jsonl", "parquet"] {
        let d = scratch(&format!("merge-race-{ext}"));
        let s = shards(&d, ext);
        let other = d.join("other");
        std::fs::create_dir(&other).unwrap();
        let mut edited = fast();
        edited["name"] = json!("edited");
        edited["run"]["max_revs"] = json!(5);
        write(&other, "k.json", &edited);
        ok(&other, &["run", "k.json", "--out", &format!("s.{ext}"), "--shard", "1/2", "-q"]);
        let out = format!("m.{ext}");
        let args = ["merge", &s[0], &s[1], "--out", &out];
        // In place: the same file, one byte changed.
        let shard1 = d.join(&s[1]);
        let good = std::fs::read(&shard1).unwrap();
        let o = merge_with_change(&d, &args, || {
            use std::io::{Seek, Write};
            let mut f = std::fs::OpenOptions::new().write(true).open(&shard1).unwrap();
            f.seek(std::io::SeekFrom::Start(good.len() as u64 / 2)).unwrap();
            f.write_all(&[good[good.len() / 2] ^ 1]).unwrap();
        });
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{ext}: {err}");
        assert!(err.contains("changed while it was merged") && err.contains(&s[1]), "{ext}: {err}");
        assert!(!d.join(&out).exists() && !d.join(format!("{out}.manifest.json")).exists(), "{ext}: nothing written");
        std::fs::write(&shard1, &good).unwrap();
        // Replaced by the edited sweep's shard: the checked bytes are merged.
        let o = merge_with_change(&d, &args, || {
            std::fs::rename(other.join(format!("s-00001-of-00002.{ext}")), &shard1).unwrap();
            std::fs::rename(other.join(format!("s-00001-of-00002.{ext}.manifest.json")), d.join(format!("{}.manifest.json", s[1])))
                .unwrap();
        });
        assert!(o.status.success(), "{ext}: {}", String::from_utf8_lossy(&o.stderr));
        let m = manifest(&d.join(format!("{out}.manifest.json")));
        assert_eq!(m["name"], "fast", "{ext}");
        assert_eq!(m["data_hash"].as_str().unwrap(), file_hash(&d.join(&out)).unwrap(), "{ext}");
        if ext == "jsonl" {
            assert_eq!(std::fs::read(d.join(&out)).unwrap(), std::fs::read(d.join("whole.jsonl")).unwrap());
        }
        // The edited shard now on disk is another run's: a merge from here refuses it.
        refused(&d, &["merge", &s[0], &s[1], "--out", &format!("again.{ext}")], "another run");
    }
}

/// Defect 12: `merge --out -` writes the merged records to standard output, no file named `-`.
#[test]
fn merge_out_dash_is_standard_output() {
    let d = scratch("merge-stdout");
    let s = shards(&d, "jsonl");
    let o = ok(&d, &["merge", &s[0], &s[1], "--out", "-"]);
    assert_eq!(o.stdout, std::fs::read(d.join("whole.jsonl")).unwrap());
    assert!(!d.join("-").exists() && !d.join("-.manifest.json").exists(), "{:?}", names(&d));
}

/// Defect 13: every shard agreeing on a field is not enough: `name`, `tolerance_applied`,
/// `seed`, `method` and the versions are what the sweep and model make, and a field
/// merge does not know is refused.
#[test]
fn merge_recomputes_every_header_field_and_refuses_unknown_ones() {
    let d = scratch("merge-header");
    let s = shards(&d, "jsonl");
    // (Found under the legacy name too, so the test shows the defect on a binary of before.)
    let named = |data: &str| {
        let m = d.join(format!("{data}.manifest.json"));
        if m.exists() {
            m
        } else {
            d.join(data.replace(".jsonl", ".manifest.json"))
        }
    };
    let manifests = [named(&s[0]), named(&s[1])];
    let good: Vec<String> = manifests.iter().map(|m| std::fs::read_to_string(m).unwrap()).collect();
    let edits: [(&str, Value); 7] = [
        ("name", json!("renamed")),
        ("tolerance_applied", json!(0.5)),
        ("seed", json!(7)),
        ("method", json!("sobol")),
        ("schema_version", json!(2)),
        ("rotorsweep_version", json!("9.9.9")),
        ("extra", json!(1)),
    ];
    for (field, value) in edits {
        for (m, text) in manifests.iter().zip(&good) {
            let mut v: Value = serde_json::from_str(text).unwrap();
            v[field] = value.clone();
            std::fs::write(m, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        }
        let o = run_in(&d, &["merge", &s[0], &s[1], "--out", "m.jsonl"], &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{field}: {err}");
        assert!(err.contains(field), "{field}: names the field: {err}");
        assert!(!d.join("m.jsonl").exists(), "{field}: nothing written");
        for (m, text) in manifests.iter().zip(&good) {
            std::fs::write(m, text).unwrap();
        }
    }
    ok(&d, &["merge", &s[0], &s[1], "--out", "m.jsonl"]);
}

/// Defect 15: shards written with a hidden name (`--out .h.jsonl --shard K/2`) merge.
#[test]
fn shards_with_hidden_names_merge() {
    let d = scratch("merge-hidden");
    write(&d, "k.json", &fast());
    for k in 0..2 {
        ok(&d, &["run", "k.json", "--out", ".h.jsonl", "--shard", &format!("{k}/2"), "-q"]);
    }
    ok(&d, &["run", "k.json", "--out", "whole.jsonl", "-q"]);
    ok(&d, &["merge", ".h-00000-of-00002.jsonl", ".h-00001-of-00002.jsonl", "--out", "h.jsonl"]);
    assert_eq!(std::fs::read(d.join("h.jsonl")).unwrap(), std::fs::read(d.join("whole.jsonl")).unwrap());
    // A folder of them, too.
    let f = d.join("f");
    std::fs::create_dir(&f).unwrap();
    for k in 0..2 {
        let n = format!(".h-0000{k}-of-00002.jsonl");
        std::fs::rename(d.join(&n), f.join(&n)).unwrap();
        std::fs::rename(d.join(format!("{n}.manifest.json")), f.join(format!("{n}.manifest.json"))).unwrap();
    }
    ok(&d, &["merge", "f", "--out", "h2.jsonl"]);
    assert_eq!(std::fs::read(d.join("h2.jsonl")).unwrap(), std::fs::read(d.join("whole.jsonl")).unwrap());
}

/// Found by the probe after the fixes: a data file named on the command line is merged only
/// when its own manifest describes it (not a copy of another shard's), a manifest in a folder
/// only under its data file's name, and an input named like a temporary of the output survives.
#[test]
fn merge_merges_the_files_it_is_given_and_never_deletes_them() {
    let d = scratch("merge-named");
    let s = shards(&d, "jsonl");
    std::fs::copy(d.join(&s[1]), d.join("x.jsonl")).unwrap();
    std::fs::write(d.join("x.jsonl"), b"{\"id\":4}\n").unwrap();
    std::fs::copy(d.join(format!("{}.manifest.json", s[1])), d.join("x.jsonl.manifest.json")).unwrap();
    let err = refused(&d, &["merge", &s[0], "x.jsonl", "--out", "m.jsonl"], "x.jsonl");
    assert!(err.contains("describes another data file"), "{err}");
    // An input named like a dead writer's temporary of the output.
    let tmp = ".m.jsonl.tmp-999999999";
    std::fs::copy(d.join(&s[0]), d.join(tmp)).unwrap();
    std::fs::copy(d.join(format!("{}.manifest.json", s[0])), d.join(format!("{tmp}.manifest.json"))).unwrap();
    refused(&d, &["merge", tmp, &s[1], "--out", "m.jsonl"], "describes another data file");
    assert!(d.join(tmp).exists(), "an input was deleted");
    // A folder holding a shard's manifest under another name: refused, naming it.
    let f = d.join("f");
    std::fs::create_dir(&f).unwrap();
    for n in &s {
        std::fs::copy(d.join(n), f.join(n)).unwrap();
    }
    std::fs::copy(d.join(format!("{}.manifest.json", s[0])), f.join(format!("{}.manifest.json", s[0]))).unwrap();
    std::fs::copy(d.join(format!("{}.manifest.json", s[1])), f.join("other.manifest.json")).unwrap();
    refused(&d, &["merge", "f", "--out", "m.jsonl"], "other.manifest.json");
    assert!(!d.join("m.jsonl").exists());
}

/// Found by the probe after the fixes: a FIFO at a shard's data or manifest name is refused
/// (exit 2), never waited on; a failed merge (a file size limit) leaves the old output and its
/// manifest as they were; numbers equal as values (`0` and `0.0`) are one number.
#[test]
fn merge_refuses_fifos_keeps_the_old_output_on_failure_and_compares_values() {
    let d = scratch("merge-fifo");
    let s = shards(&d, "jsonl");
    ok(&d, &["merge", &s[0], &s[1], "--out", "m.jsonl"]);
    let before = [std::fs::read(d.join("m.jsonl")).unwrap(), std::fs::read(d.join("m.jsonl.manifest.json")).unwrap()];
    let cmd =
        format!("trap '' XFSZ; ulimit -f 2; exec {} merge {} {} --out m.jsonl", crate::common::rotorsweep_bin().display(), s[0], s[1]);
    let o = Command::new("sh").current_dir(&d).args(["-c", &cmd]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!([std::fs::read(d.join("m.jsonl")).unwrap(), std::fs::read(d.join("m.jsonl.manifest.json")).unwrap()], before);
    // Numbers rewritten as a reformatter writes them (0.0 as 0) are the same numbers.
    let m0 = d.join(format!("{}.manifest.json", s[0]));
    let text = std::fs::read_to_string(&m0).unwrap();
    std::fs::write(&m0, text.replace(": 0.0,\n", ": 0,\n").replace(": 0.0\n", ": 0\n")).unwrap();
    assert_ne!(std::fs::read_to_string(&m0).unwrap(), text, "the manifest holds a 0.0");
    ok(&d, &["merge", &s[0], &s[1], "--out", "m2.jsonl"]);
    // A FIFO as a shard's data file, then as its manifest.
    let p1 = d.join(&s[1]);
    std::fs::rename(&p1, d.join("keep")).unwrap();
    assert!(Command::new("mkfifo").arg(&p1).status().unwrap().success());
    let t0 = std::time::Instant::now();
    refused(&d, &["merge", &s[0], &s[1], "--out", "m3.jsonl"], "not a regular file");
    std::fs::remove_file(&p1).unwrap();
    std::fs::rename(d.join("keep"), &p1).unwrap();
    let man1 = d.join(format!("{}.manifest.json", s[1]));
    std::fs::rename(&man1, d.join("keep")).unwrap();
    assert!(Command::new("mkfifo").arg(&man1).status().unwrap().success());
    refused(&d, &["merge", &d.display().to_string(), "--out", "m3.jsonl"], "regular file");
    assert!(t0.elapsed().as_secs() < 30, "waited on a FIFO");
}

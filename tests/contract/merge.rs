//! `merge` copies only what it checked (defect 1), writes standard output for `--out -` (12),
//! recomputes every manifest field from the sweep and model it carries and knows every field
//! (13), and joins shards with hidden names (15).

use super::*;
use rotorsweep::sweep::output::file_hash;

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
        let m = json_of(&d.join(format!("{out}.manifest.json")));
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

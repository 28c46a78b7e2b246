//! One manifest per data file, named from its whole name (defect 2), with legacy names read for
//! one release; names that are not UTF-8 refused up front (3).

use super::*;

/// Defect 2: `NAME.jsonl`, `NAME.parquet`, `NAME.json` and `NAME` each keep their own manifest
/// (`NAME.jsonl.manifest.json`, …): writing one never removes or replaces another's.
#[test]
fn each_data_file_has_its_own_manifest() {
    let d = scratch("names-own");
    write(&d, "s8.json", &fast());
    let mut other = fast();
    other["name"] = json!("other");
    other["grid"] = json!({"psi_deg": {"from": 0, "to": 90, "step": 90}});
    write(&d, "o8.json", &other);
    ok(&d, &["run", "s8.json", "--out", "d.jsonl", "-q"]);
    ok(&d, &["run", "o8.json", "--out", "d.parquet", "-q"]);
    ok(&d, &["run", "s8.json", "--out", "d", "--format", "jsonl", "-q"]);
    let (mj, mp, mn) =
        (manifest(&d.join("d.jsonl.manifest.json")), manifest(&d.join("d.parquet.manifest.json")), manifest(&d.join("d.manifest.json")));
    assert_eq!((mj["data_file"].as_str(), mj["name"].as_str(), mj["records"].as_u64()), (Some("d.jsonl"), Some("fast"), Some(8)));
    assert_eq!((mp["data_file"].as_str(), mp["name"].as_str(), mp["records"].as_u64()), (Some("d.parquet"), Some("other"), Some(2)));
    assert_eq!(mn["data_file"].as_str(), Some("d"));
    // A JSON document and a points file of the stem leave the others' manifests as they are.
    let before = std::fs::read(d.join("d.jsonl.manifest.json")).unwrap();
    ok(&d, &["run", "o8.json", "--out", "d.json", "--format", "json", "-q"]);
    ok(&d, &["points", "o8.json", "--out", "d.txt"]);
    ok(&d, &["run", "s8.json", "--out", "d.jsonl", "--resume", "-q"]);
    assert_eq!(std::fs::read(d.join("d.jsonl.manifest.json")).unwrap(), before);
    assert!(d.join("d.parquet.manifest.json").exists() && d.join("d.manifest.json").exists());
    // Merged outputs of one stem, too.
    for k in 0..2 {
        ok(&d, &["run", "s8.json", "--out", "s.jsonl", "--shard", &format!("{k}/2"), "-q"]);
        ok(&d, &["run", "o8.json", "--out", "s.parquet", "--shard", &format!("{k}/2"), "-q"]);
    }
    ok(&d, &["merge", "s-00000-of-00002.jsonl", "s-00001-of-00002.jsonl", "--out", "m.jsonl"]);
    ok(&d, &["merge", "s-00000-of-00002.parquet", "s-00001-of-00002.parquet", "--out", "m.parquet"]);
    assert_eq!(manifest(&d.join("m.jsonl.manifest.json"))["name"], "fast");
    assert_eq!(manifest(&d.join("m.parquet.manifest.json"))["name"], "other");
}

/// Defect 2, the legacy names: shards whose manifests carry an older release's name
/// (`NAME.manifest.json`) still merge, and replacing a data file removes the legacy manifest
/// that names it, never one that names another file.
#[test]
fn legacy_manifest_names_are_read_and_cleared() {
    let d = scratch("names-legacy");
    write(&d, "k.json", &fast());
    for k in 0..2 {
        ok(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", &format!("{k}/2"), "-q"]);
        let n = format!("s-0000{k}-of-00002");
        std::fs::rename(d.join(format!("{n}.jsonl.manifest.json")), d.join(format!("{n}.manifest.json"))).unwrap();
    }
    ok(&d, &["merge", &d.display().to_string(), "--out", "m.jsonl"]);
    ok(&d, &["merge", "s-00000-of-00002.jsonl", "s-00001-of-00002.jsonl", "--out", "m.jsonl"]);
    ok(&d, &["run", "k.json", "--out", "whole.jsonl", "-q"]);
    assert_eq!(std::fs::read(d.join("m.jsonl")).unwrap(), std::fs::read(d.join("whole.jsonl")).unwrap());
    // A legacy manifest of d.jsonl goes when d.jsonl is replaced; one of d.parquet stays.
    ok(&d, &["run", "k.json", "--out", "d.jsonl", "-q"]);
    std::fs::rename(d.join("d.jsonl.manifest.json"), d.join("d.manifest.json")).unwrap();
    ok(&d, &["run", "k.json", "--out", "d.jsonl", "-q", "--chunk-points", "3"]);
    assert!(!d.join("d.manifest.json").exists() && d.join("d.jsonl.manifest.json").exists());
    ok(&d, &["run", "k.json", "--out", "e.parquet", "-q"]);
    std::fs::rename(d.join("e.parquet.manifest.json"), d.join("e.manifest.json")).unwrap();
    let kept = std::fs::read(d.join("e.manifest.json")).unwrap();
    ok(&d, &["run", "k.json", "--out", "e.jsonl", "-q"]);
    assert_eq!(std::fs::read(d.join("e.manifest.json")).unwrap(), kept, "another file's legacy manifest stays");
}

/// Defect 3: an output name that is not UTF-8 is refused up front, naming `--out`; nothing is
/// written (no lossy manifest or companions).
#[test]
fn non_utf8_output_names_are_refused() {
    use std::os::unix::ffi::OsStrExt;
    let d = scratch("names-utf8");
    write(&d, "k.json", &fast());
    let bad = std::ffi::OsStr::from_bytes(b"d\xff.jsonl");
    for args in [&["run", "k.json", "-q", "--out"][..], &["points", "k.json", "--out"]] {
        let o = bin().current_dir(&d).args(args).arg(bad).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("--out") && err.contains("UTF-8"), "{args:?}: {err}");
    }
    ok(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", "0/1", "-q"]);
    let o = bin().current_dir(&d).args(["merge", "s-00000-of-00001.jsonl", "--out"]).arg(bad).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        names(&d),
        ["k.json", "s-00000-of-00001.jsonl", "s-00000-of-00001.jsonl.manifest.json"].iter().map(|s| s.to_string()).collect()
    );
}

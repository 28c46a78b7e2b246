//! No writer writes through a hard link at its lock or partial file (defect 5), the stale-
//! temporary cleanup never deletes an input (6), and `--resume` refuses the times merge would
//! call damaged (14).

use super::*;
use rotorsweep::dataset::hash::{fnv1a64, fnv_text, FNV_OFFSET};

/// Defect 5: a user's file hard-linked at `.NAME.lock` or `.NAME.partial` keeps its bytes
/// through `run`, `points` and `merge`; a file there that is not a lock is refused.
#[test]
fn hard_links_at_the_lock_or_partial_file_are_never_written_through() {
    let d = scratch("links-hard");
    write(&d, "k.json", &fast());
    let notes = d.join("notes.txt");
    std::fs::write(&notes, "my notes\n").unwrap();
    let cases: [(&str, &[&str]); 4] = [
        (".d.jsonl.lock", &["run", "k.json", "--out", "d.jsonl", "-q"]),
        (".d.jsonl.partial", &["run", "k.json", "--out", "d.jsonl", "-q"]),
        (".p.txt.lock", &["points", "k.json", "--out", "p.txt"]),
        (".m.jsonl.lock", &["merge", "s-00000-of-00001.jsonl", "--out", "m.jsonl"]),
    ];
    ok(&d, &["run", "k.json", "--out", "s.jsonl", "--shard", "0/1", "-q"]);
    for (link, args) in cases {
        std::fs::hard_link(&notes, d.join(link)).unwrap();
        ok(&d, args);
        assert_eq!(std::fs::read_to_string(&notes).unwrap(), "my notes\n", "{link}: written through");
        let _ = std::fs::remove_file(d.join(link));
    }
    // A regular file of one name at the lock's place that holds no lock's text is refused.
    std::fs::write(d.join(".d.jsonl.lock"), "not a lock\n").unwrap();
    refused(&d, &["run", "k.json", "--out", "d.jsonl", "-q"], "--out");
    assert_eq!(std::fs::read_to_string(d.join(".d.jsonl.lock")).unwrap(), "not a lock\n");
}

/// Defect 5: a `cp -al` snapshot of a killed run's folder is not changed by `--resume` in the
/// live folder, which still ends byte-identical to an uninterrupted run.
#[test]
fn resume_leaves_a_hard_linked_snapshot_as_it_was() {
    let base = scratch("links-snapshot");
    write(&base, "k.json", &fast());
    ok(&base, &["run", "k.json", "--out", "whole.jsonl", "-q"]);
    let live = base.join("live");
    std::fs::create_dir(&live).unwrap();
    write(&live, "k.json", &fast());
    let args = ["run", "k.json", "--out", "o.jsonl", "-q", "--chunk-points", "2"];
    assert!(!run_in(&live, &args, &[("ROTORSWEEP_FAULT", "append:3")]).status.success());
    assert!(Command::new("cp").arg("-al").arg(&live).arg(base.join("snap")).status().unwrap().success());
    let snap = base.join("snap");
    let before: Vec<(String, Vec<u8>)> = names(&snap).into_iter().map(|n| (n.clone(), std::fs::read(snap.join(&n)).unwrap())).collect();
    assert!(before.iter().any(|(n, _)| n == ".o.jsonl.partial"), "{:?}", names(&snap));
    ok(&live, &["run", "k.json", "--out", "o.jsonl", "-q", "--resume", "--chunk-points", "2"]);
    assert_eq!(std::fs::read(live.join("o.jsonl")).unwrap(), std::fs::read(base.join("whole.jsonl")).unwrap());
    for (n, bytes) in before {
        assert_eq!(std::fs::read(snap.join(&n)).unwrap(), bytes, "{n} in the snapshot changed");
    }
}

/// Defect 6: an input named like a dead process's temporary of the output
/// (`.NAME.tmp-PID`) is never removed by the output's cleanup; a real stale temporary is.
#[test]
fn the_stale_temporary_cleanup_never_deletes_an_input() {
    let d = scratch("links-cleanup");
    // No PID is this large (Linux's pid_max is at most 2^22): the "writer" is dead.
    let input = ".d.jsonl.tmp-999999999";
    write(&d, input, &fast());
    ok(&d, &["run", input, "--out", "d.jsonl", "-q"]);
    assert!(d.join(input).exists(), "the sweep file was deleted");
    ok(&d, &["points", input, "--out", "d.jsonl"]);
    assert!(d.join(input).exists());
    std::fs::write(d.join(".d.jsonl.manifest.json.tmp-999999998"), "left by a kill").unwrap();
    ok(&d, &["run", input, "--out", "d.jsonl", "-q", "--chunk-points", "3"]);
    assert!(!d.join(".d.jsonl.manifest.json.tmp-999999998").exists(), "a stale temporary is removed");
    assert!(d.join(input).exists());
}

/// The journal text `text` with `from` replaced by `to` and sealed again as the writer seals it
/// (FNV-1a 64 of the text with the seal's value empty): an edit only a determined user makes.
fn resealed(text: &str, from: &str, to: &str) -> String {
    let at = text.find("\"seal\":\"").unwrap() + 8;
    let end = at + text[at..].find('"').unwrap();
    let bare = format!("{}{}", &text[..at], &text[end..]).replacen(from, to, 1);
    assert_ne!(bare, format!("{}{}", &text[..at], &text[end..]), "{from} is in the journal");
    let seal = fnv_text(fnv1a64(FNV_OFFSET, bare.as_bytes()));
    bare.replacen("\"seal\":\"\"", &format!("\"seal\":\"{seal}\""), 1)
}

/// Defect 14: `--resume` refuses a journal whose times merge would call damaged (`gpu_s` on the
/// CPU backend; a time no sum keeps finite), instead of carrying them into the manifest.
#[test]
fn resume_refuses_times_that_merge_would_refuse() {
    let base = scratch("links-times");
    write(&base, "k.json", &fast());
    let args = ["run", "k.json", "--out", "o.jsonl", "-q", "--chunk-points", "2", "--backend", "cpu"];
    assert!(!run_in(&base, &args, &[("ROTORSWEEP_FAULT", "append:2")]).status.success());
    let journal = std::fs::read_to_string(base.join(".o.jsonl.partial.json")).unwrap();
    let at = journal.find("\"wall_s\":").unwrap() + 9;
    let wall = &journal[at..at + journal[at..].find(',').unwrap()];
    let cases = [
        ("gpu_s", resealed(&journal, "\"gpu_s\":null", "\"gpu_s\":1.5")),
        ("wall_s", resealed(&journal, &format!("\"wall_s\":{wall}"), "\"wall_s\":1e300")),
    ];
    for (what, edited) in cases {
        let d = scratch(&format!("links-times-{what}"));
        for n in ["k.json", ".o.jsonl.partial"] {
            std::fs::copy(base.join(n), d.join(n)).unwrap();
        }
        std::fs::write(d.join(".o.jsonl.partial.json"), &edited).unwrap();
        let err =
            refused(&d, &["run", "k.json", "--out", "o.jsonl", "-q", "--resume", "--chunk-points", "2", "--backend", "cpu"], "--resume");
        assert!(err.contains(what), "{what}: {err}");
        assert!(!d.join("o.jsonl").exists());
    }
}

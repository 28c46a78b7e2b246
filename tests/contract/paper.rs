//! `rotorsweep paper --out DIR` (issue 38, defects 4, 9 and 17): the output folder is checked
//! before any case runs — never a symbolic link, never a folder (or stale staging folder) that
//! holds the `--model` file, with or without `--force` — and every error of writing it names
//! `--out` and the user's path, leaving the old folder intact and no staging folder behind.
//! Refusals run with the fastest options, so that a missing check fails quickly too.

use super::*;
use rotorsweep::model::DEFAULT_RIG_JSON;

/// The fastest study options (four cases of one to two revolutions).
const FAST: [&str; 7] = ["--steps-per-rev", "64", "--max-revs", "2", "--record-revs", "1", "--no-plots"];

/// `paper` with the fast options and `args`.
fn paper<'a>(args: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["paper"];
    v.extend_from_slice(args);
    v.extend_from_slice(&FAST);
    v
}

/// An earlier paper output (marker file inside) at `dir/name`, holding `model.json`.
fn earlier_output(dir: &Path, name: &str) -> PathBuf {
    let pp = dir.join(name);
    std::fs::create_dir_all(&pp).unwrap();
    std::fs::write(pp.join(".rotorsweep-output"), "").unwrap();
    std::fs::write(pp.join("model.json"), DEFAULT_RIG_JSON).unwrap();
    pp
}

/// Every file under `dir` with its contents (links as their targets), to check nothing changed.
fn tree(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            if m.file_type().is_symlink() {
                out.push((p.clone(), format!("-> {}", std::fs::read_link(&p).unwrap().display())));
            } else if m.is_dir() {
                out.push((p.clone(), "/".into()));
                stack.push(p);
            } else {
                out.push((p.clone(), std::fs::read_to_string(&p).unwrap_or_default()));
            }
        }
    }
    out.sort();
    out
}

/// Defect 4: `paper --out pp --model pp/model.json` deleted the model when it replaced the old
/// folder (and, with `--force`, a user's folder holding it); also through a symbolic link, a
/// hard link, and a stale staging folder it would clean. Refused before computing, nothing changed.
#[test]
fn paper_never_deletes_its_model_inside_the_output_folder() {
    let d = scratch("paper-inputs");
    earlier_output(&d, "pp");
    let notes = d.join("notes");
    std::fs::create_dir_all(notes.join("sub")).unwrap();
    std::fs::write(notes.join("sub/rig.json"), DEFAULT_RIG_JSON).unwrap();
    std::os::unix::fs::symlink("pp/model.json", d.join("link.json")).unwrap();
    std::fs::hard_link(notes.join("sub/rig.json"), d.join("hard.json")).unwrap();
    let stale = earlier_output(&d, ".qq.old-999999999");
    let before = tree(&d);
    for (out, model, force) in [
        ("pp", "pp/model.json", false),
        ("pp", "pp/model.json", true),
        ("pp", "link.json", true),
        ("notes", "notes/sub/rig.json", true),
        ("notes", "hard.json", true),
        ("qq", ".qq.old-999999999/model.json", false),
    ] {
        let mut args = vec!["--out", out, "--model", model];
        if force {
            args.push("--force");
        }
        let err = refused(&d, &paper(&args), "`--out`");
        assert!(err.contains(model) && err.contains("--model") && err.contains("would be deleted"), "{args:?}: {err}");
        assert_eq!(tree(&d), before, "{args:?}: nothing written or deleted");
    }
    assert!(stale.join("model.json").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

/// Defect 9: `paper --out` a dangling symbolic link failed only after the whole study; a link to
/// a folder was silently replaced by a new folder. Both refused up front, as is a path under a
/// file, the link and everything else left as they were.
#[test]
fn paper_refuses_a_symbolic_link_or_impossible_out_before_computing() {
    let d = scratch("paper-links");
    std::fs::create_dir_all(d.join("real")).unwrap();
    std::fs::write(d.join("real/keep.txt"), "mine").unwrap();
    std::fs::write(d.join("afile"), "x").unwrap();
    std::os::unix::fs::symlink("nowhere", d.join("dangling")).unwrap();
    std::os::unix::fs::symlink("real", d.join("tofolder")).unwrap();
    let before = tree(&d);
    for (out, why) in [
        ("dangling", "symbolic link to nothing"),
        ("tofolder", "symbolic link to a folder"),
        ("dangling/pp", "symbolic link to nothing"),
        ("afile/pp", "not a folder"),
        (".pp.partial-12", "staging folder"),
    ] {
        let err = refused(&d, &paper(&["--out", out, "--force"]), "`--out`");
        assert!(err.contains(out) && err.contains(why), "{out}: {err}");
        assert_eq!(tree(&d), before, "{out}: nothing written, the link kept");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Defect 17: an error writing paper's output named its hidden staging folder
/// (`.pp.partial-PID/summary.json: …`), not `--out`. Now `--out` and the user's path; the old
/// folder stays, the staging folder goes; the stale-folder cleanup removes a killed run's marked
/// staging folder but not a user's folder that only looks like one (no marker).
#[test]
fn paper_write_errors_name_out_and_leave_the_old_folder() {
    let d = scratch("paper-write");
    let pp = earlier_output(&d, "pp");
    std::fs::write(pp.join("old.txt"), "previous run").unwrap();
    let user = d.join(".pp.old-999999999");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("notes.txt"), "mine").unwrap();
    let killed = d.join(".pp.partial-999999998");
    std::fs::create_dir_all(&killed).unwrap();
    std::fs::write(killed.join(".rotorsweep-output"), "").unwrap();
    let before = tree(&pp);
    let mut child = bin().current_dir(&d).args(paper(&["--out", "pp"])).stderr(std::process::Stdio::piped()).spawn().unwrap();
    // Plant a folder where summary.json goes as soon as the staging folder exists (the four
    // cases take far longer than this), so that writing it fails.
    let stage = d.join(format!(".pp.partial-{}", child.id()));
    let t0 = std::time::Instant::now();
    while !stage.join(".rotorsweep-output").exists() {
        assert!(t0.elapsed().as_secs() < 60 && child.try_wait().unwrap().is_none(), "no staging folder appeared");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    std::fs::create_dir(stage.join("summary.json")).unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("`--out` = pp: cannot write summary.json:") && !err.contains(".partial"), "{err}");
    assert!(!stage.exists(), "the staging folder is removed");
    assert_eq!(tree(&pp), before, "the old folder is intact");
    assert!(user.join("notes.txt").is_file(), "a user's folder named like a set-aside folder is kept");
    assert!(!killed.exists(), "a killed run's marked staging folder is removed");
    let _ = std::fs::remove_dir_all(&d);
}

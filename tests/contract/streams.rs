//! The standard streams handled as data (issue 38, defects 10 and 11): a full, closed or
//! broken standard error never makes a command panic (exit code 101) and never changes its exit
//! code; a closed standard output is refused before any work (exit code 1), a full one is a
//! write error (exit code 1), `>/dev/null` stays a quiet success and a reader closing the pipe a
//! quiet exit 0. The streams are set up by `sh -c 'exec "$BIN" … >&-'` and by pipes whose
//! reader is gone; the full and null devices are made in the scratch folder.

use super::*;
use std::process::Stdio;

/// A device node `name` (`c MAJOR MINOR`) in `dir`, or the system's `fallback` where `mknod`
/// is not allowed (not root).
fn device(dir: &Path, name: &str, major: u32, minor: u32, fallback: &str) -> PathBuf {
    let p = dir.join(name);
    if p.exists() {
        return p;
    }
    let made = Command::new("mknod").arg(&p).args(["c", &major.to_string(), &minor.to_string()]).status();
    if made.is_ok_and(|s| s.success()) {
        p
    } else {
        PathBuf::from(fallback)
    }
}

/// A full device (`/dev/full`: every write fails with `ENOSPC`).
fn full(dir: &Path) -> PathBuf {
    device(dir, "full", 1, 7, "/dev/full")
}

/// A null device (`/dev/null`).
fn null(dir: &Path) -> PathBuf {
    device(dir, "null", 1, 3, "/dev/null")
}

/// Run `script` with `sh -c` in `dir`: `$BIN` is the binary, `$FULL` a full device, `$NULL` a
/// null device; stdout and stderr of the shell are captured.
fn sh(dir: &Path, script: &str) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .current_dir(dir)
        .env("BIN", crate::common::rotorsweep_bin())
        .env("FULL", full(dir))
        .env("NULL", null(dir))
        .output()
        .unwrap()
}

/// Run the binary with `args` in `dir`, its stderr a pipe whose reader is gone (every write to
/// it fails with `EPIPE`); stdout is captured.
fn broken_stderr(dir: &Path, args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let mut c = bin();
    c.current_dir(dir).args(args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(writer);
    c.output().unwrap()
}

/// Run the binary with `args` in `dir`, its stdout a pipe whose reader is gone; stderr captured.
fn broken_stdout(dir: &Path, args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let mut c = bin();
    c.current_dir(dir).args(args).stdin(Stdio::null()).stdout(writer).stderr(Stdio::piped());
    c.output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Exit code `code`, no panic anywhere in what came back.
fn exits(o: &Output, code: i32, what: &str) {
    let t = text(o);
    assert!(!t.contains("panicked"), "{what}: a panic: {t}");
    assert_eq!(o.status.code(), Some(code), "{what}: {t}");
}

/// Two JSON Lines shards of the fast sweep in `dir/shards`.
fn shards(dir: &Path) -> PathBuf {
    write(dir, "fast.json", &fast());
    std::fs::create_dir(dir.join("shards")).unwrap();
    for k in ["0/2", "1/2"] {
        ok(dir, &["run", "fast.json", "--backend", "cpu", "--out", "shards/s.jsonl", "--shard", k]);
    }
    dir.join("shards")
}

/// Defect 10: a full stderr (`2>/dev/full`) panicked (101) after merge's output was written and
/// at the start of run; each ends with its own exit code, the output written.
#[test]
fn a_full_stderr_changes_nothing() {
    let d = scratch("streams-full-stderr");
    shards(&d);
    let o = sh(&d, r#"exec "$BIN" merge shards --out merged.jsonl 2>"$FULL""#);
    exits(&o, 0, "merge 2>full");
    assert_eq!(std::fs::read_to_string(d.join("merged.jsonl")).unwrap().lines().count(), 8, "merged records");
    let o = sh(&d, r#"exec "$BIN" run fast.json --backend cpu --out run.jsonl 2>"$FULL""#);
    exits(&o, 0, "run 2>full");
    assert_eq!(std::fs::read_to_string(d.join("run.jsonl")).unwrap().lines().count(), 8, "run records");
    let o = sh(&d, r#"exec "$BIN" points fast.json 2>"$FULL""#);
    exits(&o, 0, "points 2>full");
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 8, "points on stdout");
    // The error message cannot be printed: the exit code still says bad input.
    let o = sh(&d, r#"exec "$BIN" crack-flex --depth-ratio 7 2>"$FULL""#);
    exits(&o, 2, "a refused crack-flex 2>full");
    // A closed stderr (the runtime's /dev/null): the same.
    let o = sh(&d, r#"exec "$BIN" crack-flex --depth-ratio 7 2>&-"#);
    exits(&o, 2, "a refused crack-flex 2>&-");
}

/// Defect 10: a stderr pipe whose reader went away (`2>&1 | true` style) panicked at run's first
/// line; every command ends with its own exit code.
#[test]
fn a_broken_stderr_pipe_changes_nothing() {
    let d = scratch("streams-broken-stderr");
    shards(&d);
    let o = broken_stderr(&d, &["run", "fast.json", "--backend", "cpu", "--out", "run.jsonl"]);
    exits(&o, 0, "run, broken stderr");
    assert_eq!(std::fs::read_to_string(d.join("run.jsonl")).unwrap().lines().count(), 8, "run records");
    let o = broken_stderr(&d, &["merge", "shards", "--out", "merged.jsonl"]);
    exits(&o, 0, "merge, broken stderr");
    assert!(d.join("merged.jsonl").is_file(), "merged");
    let o = broken_stderr(&d, &["run", "fast.json", "--backend", "cpu", "--format", "jsonl"]);
    exits(&o, 0, "run to stdout, broken stderr");
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 8, "records on stdout");
    let o = broken_stderr(&d, &["crack-flex", "--depth-ratio", "7"]);
    exits(&o, 2, "a refused crack-flex, broken stderr");
    let o = broken_stderr(&d, &["no-such-command"]);
    exits(&o, 2, "a usage error, broken stderr");
}

/// Defect 11: a closed stdout (`>&-`) was exit 0 with every record lost; every command whose data
/// or report goes there refuses it before any work (exit 1, saying so), nothing written.
#[test]
fn a_closed_stdout_is_refused_before_any_work() {
    let d = scratch("streams-closed-stdout");
    write(&d, "fast.json", &fast());
    let _devices = (full(&d), null(&d));
    let before = names(&d);
    for cmd in [
        "crack-flex --depth-ratio 0.5",
        "crack-flex --depth-ratio 0.5 --json",
        "modes --json",
        "simulate --json",
        "points fast.json",
        "points fast.json --out -",
        "run fast.json --backend cpu --format jsonl",
        "run fast.json --backend cpu --out -",
        "validate fast.json",
        "paper --out study",
        "--help",
    ] {
        let o = sh(&d, &format!(r#"exec "$BIN" {cmd} >&-"#));
        exits(&o, 1, cmd);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("standard output is closed"), "{cmd}: {err}");
        if cmd.contains("points") || cmd.contains("run") {
            assert!(err.contains("--out FILE"), "{cmd} says what to do: {err}");
        }
        assert_eq!(names(&d), before, "{cmd}: nothing written");
    }
    // A usage error is still a usage error (the command line is read first).
    let o = sh(&d, r#"exec "$BIN" crack-flex --no-such-flag >&-"#);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

/// Defect 11: where the data goes to a file, a closed stdout is no concern (exit 0, written).
#[test]
fn a_closed_stdout_is_fine_when_nothing_goes_there() {
    let d = scratch("streams-closed-stdout-file");
    write(&d, "fast.json", &fast());
    let o = sh(&d, r#"exec "$BIN" run fast.json --backend cpu --out run.jsonl >&-"#);
    exits(&o, 0, "run --out FILE >&-");
    assert_eq!(std::fs::read_to_string(d.join("run.jsonl")).unwrap().lines().count(), 8, "run records");
    let o = sh(&d, r#"exec "$BIN" points fast.json --out p.jsonl >&-"#);
    exits(&o, 0, "points --out FILE >&-");
    assert_eq!(std::fs::read_to_string(d.join("p.jsonl")).unwrap().lines().count(), 8, "points");
}

/// Defect 11: a null device on stdout (`>/dev/null`, write-only) is not a closed stdout: a quiet
/// success.
#[test]
fn a_null_stdout_is_a_quiet_success() {
    let d = scratch("streams-null-stdout");
    write(&d, "fast.json", &fast());
    for cmd in ["crack-flex --depth-ratio 0.5", "points fast.json", "run fast.json --backend cpu --format jsonl --quiet"] {
        let o = sh(&d, &format!(r#"exec "$BIN" {cmd} >"$NULL""#));
        exits(&o, 0, cmd);
        assert!(o.stderr.is_empty(), "{cmd}: quiet: {}", text(&o));
    }
}

/// Defect 11: a full stdout (`>/dev/full`: `ENOSPC`) is a write error, exit 1, whichever writer
/// (a report, points, a streamed run) meets it.
#[test]
fn a_full_stdout_is_a_write_error() {
    let d = scratch("streams-full-stdout");
    write(&d, "fast.json", &fast());
    for cmd in ["crack-flex --depth-ratio 0.5", "points fast.json", "run fast.json --backend cpu --format jsonl --quiet", "--version"] {
        let o = sh(&d, &format!(r#"exec "$BIN" {cmd} >"$FULL""#));
        exits(&o, 1, cmd);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("write error"), "{cmd}: {err}");
    }
}

/// Defect 11's counterpart kept: a reader that closes the pipe (`run … | head`) ends the command
/// quietly, exit 0, nothing on stderr.
#[test]
fn a_reader_closing_the_pipe_is_a_quiet_exit_0() {
    let d = scratch("streams-closed-pipe");
    write(&d, "fast.json", &fast());
    for args in [&["points", "fast.json"][..], &["run", "fast.json", "--backend", "cpu", "--format", "jsonl", "--quiet"], &["modes"]] {
        let o = broken_stdout(&d, args);
        exits(&o, 0, &args.join(" "));
        assert!(o.stderr.is_empty(), "{args:?}: quiet: {}", text(&o));
    }
}

//! The `rotorsweep` binary under test, where the repository is, and running the binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `rotorsweep` binary a test runs: `ROTORSWEEP_BIN` when set (a test binary carried to
/// another machine beside its release binary, as `scripts/gpu-check.sh` does: cargo's path is
/// compiled in and absent there), else the one cargo built with this test binary.
pub fn rotorsweep_bin() -> PathBuf {
    std::env::var_os("ROTORSWEEP_BIN").map_or_else(|| env!("CARGO_BIN_EXE_rotorsweep").into(), Into::into)
}

/// The folder holding the repository's `sweeps/` and `scripts/`: `ROTORSWEEP_REPO` when set (a
/// carried test binary, `scripts/gpu-check.sh`), else the crate's root.
pub fn repo_dir() -> PathBuf {
    std::env::var_os("ROTORSWEEP_REPO").map_or_else(|| env!("CARGO_MANIFEST_DIR").into(), Into::into)
}

/// The repository's `sweeps/` (sweep and model files).
pub fn sweeps_dir() -> PathBuf {
    repo_dir().join("sweeps")
}

/// A command running [`rotorsweep_bin`], with `GALLIVM_PERF=nopt` unless that is set: lavapipe
/// then compiles the GPU kernels without LLVM's optimization passes (minutes faster, the same
/// arithmetic; see tests/gpu.rs). Only Mesa's software drivers read it; anything else ignores it.
pub fn bin() -> Command {
    let mut c = Command::new(rotorsweep_bin());
    if std::env::var_os("GALLIVM_PERF").is_none() {
        c.env("GALLIVM_PERF", "nopt");
    }
    c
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

/// Run in `dir` and require success.
pub fn ok(dir: &Path, args: &[&str]) -> Output {
    let o = run_in(dir, args, &[]);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Run in `dir` and require exit code 2, the message naming `what`; the message.
pub fn refused(dir: &Path, args: &[&str], what: &str) -> String {
    let o = run_in(dir, args, &[]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(what), "{args:?} must name {what}: {err}");
    err
}

//! The one rule that skips the tests needing a GPU adapter or a Slurm installation, decided when
//! they run. Every such test starts with `if crate::common::skip::gpu() { return; }` (or
//! `skip::slurm()`; `scripts/gpu-check.sh` and `scripts/gpu-pack.sh` find the GPU tests by that
//! line). A skipped test passes, and says so in one line written straight to the process's
//! stderr, past libtest's capture, so that it shows in `cargo test`'s output:
//! `SKIPPED gpu::smoke_kernel_matches_cpu: no Vulkan driver manifest … (set ROTORSWEEP_GPU=require to force)`.
//!
//! `ROTORSWEEP_GPU`: `off` skips; `require` runs (a missing adapter then fails the test); `auto`
//! or unset skips on Linux when no Vulkan driver manifest (ICD file) is in the loader's folders
//! and neither `VK_ICD_FILENAMES` nor `VK_DRIVER_FILES` is set, since no adapter can be found then.
//! `ROTORSWEEP_SLURM`: `off` skips; `require` runs (a missing Slurm then fails the test); `auto` or
//! unset skips unless the tests run as root (the test starts the daemons) and `slurmctld`,
//! `slurmd`, `munged` and `sbatch` are on the PATH or in /usr/sbin or /sbin. Any other value of
//! either variable fails the test, naming the variable and its values.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The folders the Vulkan loader reads driver manifests from on Linux.
const ICD_DIRS: [&str; 3] = ["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d"];

/// The programs the Slurm test starts or calls.
const SLURM_TOOLS: [&str; 4] = ["slurmctld", "slurmd", "munged", "sbatch"];

/// Whether this GPU test is skipped here (then said on stderr): `ROTORSWEEP_GPU`.
pub fn gpu() -> bool {
    skip("ROTORSWEEP_GPU", || {
        let has_icd = ICD_DIRS.iter().any(|d| Path::new(d).read_dir().is_ok_and(|mut r| r.next().is_some()));
        let named = std::env::var_os("VK_ICD_FILENAMES").is_some() || std::env::var_os("VK_DRIVER_FILES").is_some();
        (cfg!(target_os = "linux") && !has_icd && !named)
            .then(|| format!("no Vulkan driver manifest (none in {}, no VK_ICD_FILENAMES or VK_DRIVER_FILES)", ICD_DIRS.join(", ")))
    })
}

/// Whether this Slurm test is skipped here (then said on stderr): `ROTORSWEEP_SLURM`.
pub fn slurm() -> bool {
    skip("ROTORSWEEP_SLURM", || {
        let path = std::env::var_os("PATH").unwrap_or_default();
        let dirs: Vec<PathBuf> = std::env::split_paths(&path).chain(["/usr/sbin".into(), "/sbin".into()]).collect();
        let missing: Vec<&str> = SLURM_TOOLS.iter().copied().filter(|t| !dirs.iter().any(|d| d.join(t).is_file())).collect();
        let root = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| s.lines().find(|l| l.starts_with("Uid:")).map(|l| l.split_whitespace().nth(1) == Some("0")))
            .unwrap_or(false);
        match (root, missing.is_empty()) {
            (true, true) => None,
            (false, true) => Some("not root (the test starts the Slurm daemons)".to_string()),
            (root, false) => Some(format!("{}{} not found", if root { "" } else { "not root, " }, missing.join(", "))),
        }
    })
}

/// The rule for the variable `var`: `off` skips, `require` runs, `auto` (or unset, or empty) skips
/// when `absent` names why the thing is missing. A skip is written to stderr with the test's name.
fn skip(var: &str, absent: impl FnOnce() -> Option<String>) -> bool {
    let value = std::env::var_os(var).unwrap_or_default();
    let why = match value.to_str() {
        Some("require") => return false,
        Some("off") => format!("{var}=off"),
        Some("" | "auto") => match absent() {
            Some(why) => why,
            None => return false,
        },
        _ => panic!("{var}={value:?}: must be one of off, auto, require (unset: auto)"),
    };
    let test = std::thread::current().name().unwrap_or("?").to_string();
    // Straight to the process's stderr: libtest captures only the print! and eprint! macros.
    let line = format!("SKIPPED {test}: {why} (set {var}=require to force)\n");
    let _ = std::io::stderr().write_all(line.as_bytes());
    true
}

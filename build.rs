//! Build script: only decides whether GPU and Slurm tests are compiled as ignored (visible skips).
//!
//! `ROTORSWEEP_GPU=off` ignores the GPU tests. `auto` (default) ignores them when this Linux machine
//! has no Vulkan driver manifest (no ICD file), since no adapter can be found then. `require` never
//! ignores them: a missing adapter then fails the test.
//!
//! `ROTORSWEEP_SLURM=off` ignores the Slurm test; `auto` (default) ignores it unless `slurmctld`,
//! `slurmd`, `munged` and `sbatch` are on the PATH and the build runs as root (the test starts the
//! daemons); `require` never ignores it.

use std::path::Path;

fn main() {
    println!("cargo::rerun-if-env-changed=ROTORSWEEP_GPU");
    println!("cargo::rustc-check-cfg=cfg(rotorsweep_gpu_skip)");
    let policy = std::env::var("ROTORSWEEP_GPU").unwrap_or_default();
    let skip = match policy.as_str() {
        "off" => true,
        "require" => false,
        _ => {
            let linux = std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux");
            let dirs = ["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d"];
            for d in dirs {
                println!("cargo::rerun-if-changed={d}");
            }
            let has_icd = dirs.iter().any(|d| Path::new(d).read_dir().map(|mut r| r.next().is_some()).unwrap_or(false));
            linux && !has_icd && std::env::var_os("VK_ICD_FILENAMES").is_none() && std::env::var_os("VK_DRIVER_FILES").is_none()
        }
    };
    if skip {
        println!("cargo::rustc-cfg=rotorsweep_gpu_skip");
    }
    println!("cargo::rerun-if-env-changed=ROTORSWEEP_SLURM");
    println!("cargo::rerun-if-env-changed=PATH");
    println!("cargo::rustc-check-cfg=cfg(rotorsweep_slurm_skip)");
    let slurm_skip = match std::env::var("ROTORSWEEP_SLURM").unwrap_or_default().as_str() {
        "off" => true,
        "require" => false,
        _ => {
            let path = std::env::var_os("PATH").unwrap_or_default();
            let dirs: Vec<_> = std::env::split_paths(&path).chain(["/usr/sbin".into(), "/sbin".into()]).collect();
            let found = |t: &str| dirs.iter().any(|d| d.join(t).is_file());
            let root = std::fs::read_to_string("/proc/self/status")
                .ok()
                .and_then(|s| s.lines().find(|l| l.starts_with("Uid:")).map(|l| l.split_whitespace().nth(1) == Some("0")))
                .unwrap_or(false);
            !(root && ["slurmctld", "slurmd", "munged", "sbatch"].iter().all(|t| found(t)))
        }
    };
    if slurm_skip {
        println!("cargo::rustc-cfg=rotorsweep_slurm_skip");
    }
}

//! Build script: only decides whether GPU tests are compiled as ignored (visible skips).
//!
//! `ROTORSWEEP_GPU=off` ignores them. `auto` (default) ignores them when this Linux machine has no
//! Vulkan driver manifest (no ICD file), since no adapter can be found then. `require` never
//! ignores them: a missing adapter then fails the test.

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
}

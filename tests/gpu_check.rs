//! `scripts/gpu-check.sh --quick`, the one-call hardware check (docs/GPU-CHECK.md), on the
//! binaries under test: this test binary, the `rotorsweep` cargo built with it, and the ensemble
//! bench when one was built beside it (`cargo bench --no-run`; else `--bench none`). Its report
//! must hold every step with its command, exit code and wall time, and every step must pass (on
//! lavapipe in CI). Skipped like the other GPU tests (`ROTORSWEEP_GPU`, tests/common/skip.rs).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The newest `ensemble-<hash>` bench executable in the folder of this test binary, if any.
fn bench_beside(test_bin: &Path) -> Option<PathBuf> {
    let dir = test_bin.parent()?;
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with("ensemble-") && !name.contains('.')
        })
        .filter_map(|e| {
            use std::os::unix::fs::PermissionsExt;
            let m = e.metadata().ok()?;
            let executable = m.is_file() && m.permissions().mode() & 0o111 != 0;
            executable.then_some((m.modified().ok()?, e.path()))
        })
        .collect();
    found.sort();
    found.pop().map(|(_, p)| p)
}

#[test]
fn gpu_check_quick_reports_every_step() {
    if crate::common::skip::gpu() {
        return;
    }
    let test_bin = std::env::current_exe().unwrap();
    let bench = bench_beside(&test_bin);
    let out = std::env::temp_dir().join(format!("rotorsweep-gpu-check-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let script = crate::common::repo_dir().join("scripts/gpu-check.sh");
    let mut cmd = Command::new("bash");
    cmd.arg(&script).arg("--quick").arg("--out").arg(&out);
    cmd.arg("--rotorsweep").arg(crate::common::rotorsweep_bin()).arg("--tests").arg(&test_bin);
    cmd.arg("--bench").arg(bench.as_deref().unwrap_or(Path::new("none")));
    cmd.arg("--repo").arg(crate::common::repo_dir());
    let t = Instant::now();
    let run = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    eprintln!("{stderr}gpu-check --quick: {:.1} s", t.elapsed().as_secs_f64());
    let report = std::fs::read_to_string(out.join("gpu-check-report.md")).unwrap_or_else(|e| panic!("no report ({e}): {stderr}"));
    assert_eq!(run.status.code(), Some(0), "a step failed:\n{report}");
    assert!(report.contains("# rotorsweep GPU check (quick)") && report.contains("- date: "), "{report}");
    let mut steps = vec![
        "environment",
        "adapters",
        "test gpu::smoke_kernel_matches_cpu",
        "test sweep::wgsl_kernel_refuses_unless_asked_for",
        "validate f32",
    ];
    if bench.is_some() {
        steps.push("bench");
    }
    for s in &steps {
        let head = format!("\n## {s}: PASS\n");
        let section = report.split(&head).nth(1).unwrap_or_else(|| panic!("no passing section `{s}`:\n{report}"));
        let section = section.split("\n## ").next().unwrap();
        assert!(
            section.contains("- command: `") && section.contains("- exit code: 0\n") && section.contains("- wall time: "),
            "{s}:\n{section}"
        );
        assert!(report.contains(&format!("\n| {s} | 0 | ")), "`{s}` not in the summary:\n{report}");
    }
    if bench.is_none() {
        assert!(report.contains("| bench | – | – | not run (--bench none) |"), "{report}");
    }
    assert!(report.contains("every step passed"), "{report}");
    assert!(t.elapsed() < Duration::from_secs(240), "the quick check took {:?}", t.elapsed());
    let _ = std::fs::remove_dir_all(&out);
}

//! The binary end to end: JSON output, exit code 2 and a named field on bad input.

use crate::common::{bin, scratch, sweeps_dir};

#[test]
fn modes_json_reports_modes_and_critical_speeds() {
    let out = bin().args(["modes", "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["n_dof"], 330);
    assert_eq!(v["undamped"].as_array().unwrap().len(), 10);
    let d0 = &v["damped"][0];
    for key in ["frequency_hz", "damping_ratio", "kind"] {
        assert!(!d0[key].is_null(), "damped mode lacks {key}");
    }
    let first = v["critical_speeds"][0]["speed_rad_s"].as_f64().unwrap();
    assert!(first > 2.0 * 18.1, "first lateral critical {first} rad/s");
}

#[test]
fn modes_campbell_table() {
    let out = bin().args(["modes", "--json", "--campbell", "0:400:3", "--count", "6"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["campbell"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[2]["speed_rad_s"], 400.0);
    assert_eq!(rows[2]["modes"].as_array().unwrap().len(), 6);
}

#[test]
fn bad_input_exits_2_and_names_the_field() {
    let out = bin().args(["modes", "--campbell", "10:5:3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--campbell"));

    let dir = scratch("bad");
    let path = dir.join("bad.json");
    let mut v: serde_json::Value = serde_json::from_str(rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    v["cracks"][0]["depth"] = 0.05.into();
    std::fs::write(&path, v.to_string()).unwrap();
    let out = bin().args(["modes", "--model"]).arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cracks[0].depth") && err.contains("0.044"), "{err}");

    let out = bin().args(["modes", "--model", "/nonexistent/model.json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin().args(["modes", "--speed", "abc"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn crack_flex_json_has_si_and_dimensionless_matrices() {
    // Reference §4.2 (SI) and §4.1 (dimensionless I55 = 1.8922 at a/D = 0.3), fully open.
    let out = bin().args(["crack-flex", "--depth-ratio", "0.3", "--diameter", "0.02", "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let si = v["si"][3][3].as_f64().unwrap();
    assert!((si - 8.19955e-6).abs() < 1e-5 * 8.19955e-6, "{si}");
    let dl = v["dimensionless"][3][3].as_f64().unwrap();
    assert!((dl - 1.8922).abs() < 1e-4, "{dl}");
    assert_eq!(v["order"][4], "M_eta");
    // Half open on the x < 0 side: even entries halve, c(F_z, M_eta) E'R² = +H34_half = 0.141554.
    let out = bin().args(["crack-flex", "--depth-ratio", "0.3", "--open", "-1:0", "--json"]).output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["dimensionless"][3][3].as_f64().unwrap() - 0.946102).abs() < 2e-5);
    assert!((v["dimensionless"][2][4].as_f64().unwrap() - 0.141554).abs() < 5e-6);
    let out = bin().args(["crack-flex", "--depth-ratio", "0.6"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--depth-ratio"));
    let out = bin().args(["crack-flex", "--depth-ratio", "0.3", "--open", "0.5:0.2"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn crack_table_json_is_the_breathing_cycle() {
    let out = bin().args(["crack-table", "--depth-ratio", "0.3", "--step", "45", "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 9);
    // Reference §7.3 at 45°: x_c/b = 0.6275, k_ξξ = 0.6068, f = 0.9747; 180°: closed.
    assert!((pts[1]["closure_line"].as_f64().unwrap() - 0.6275).abs() < 5e-5);
    assert!((pts[1]["k_xixi"].as_f64().unwrap() - 0.6068).abs() < 5e-5);
    assert!((pts[1]["breathing"].as_f64().unwrap() - 0.9747).abs() < 5e-5);
    assert_eq!(pts[4]["open_fraction"].as_f64().unwrap(), 0.0);
    assert!((v["closure_onset_deg"].as_f64().unwrap() - 23.578).abs() < 1e-3);
}

#[test]
fn simulate_json_reports_harmonics_and_flags() {
    let out = bin()
        .args(["simulate", "--psi", "90", "--depths", "0.0176,0.015", "--steps-per-rev", "256", "--tolerance", "1e-4", "--orbit", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["psi_deg"].as_f64().unwrap() - 90.0).abs() < 1e-9);
    assert_eq!(v["depths_m"][1], 0.015);
    assert_eq!(v["steady"], true);
    assert_eq!(v["stats"]["touchdown"], false);
    let d2 = &v["positions"][0];
    assert_eq!(d2["name"], "D2");
    assert_eq!(d2["horizontal"].as_array().unwrap().len(), 9, "0X..8X");
    for dir in ["horizontal", "vertical", "axial", "torsional"] {
        let a = d2[dir][2]["amplitude"].as_f64().unwrap();
        assert!(a.is_finite() && a > 0.0, "{dir} 2X = {a}");
    }
    assert_eq!(v["positions"][1]["name"], "MB1");
    assert_eq!(d2["orbit"]["y"].as_array().unwrap().len(), 256, "one revolution of samples");
    // Bad input: a depth deeper than D/2 names the flag, the crack and the allowed range (CR2's
    // element 19 of the default rig is 0.0951 m in diameter: at most 0.04755 m).
    let out = bin().args(["simulate", "--depths", "0.0176,0.05"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--depths") && err.contains("depth 2") && err.contains("0.04755"), "{err}");
    // A negative depth is read as a value (not as an unknown flag `-0`) and refused by range.
    let out = bin().args(["simulate", "--depths", "-0.01,0.01"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--depths") && err.contains("-0.01") && err.contains("depth 1"), "{err}");
    let out = bin().args(["simulate", "--steps-per-rev", "500"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--steps-per-rev"));
}

#[test]
fn paper_writes_summary_table_and_pictures() {
    // A short, coarse run (64 steps/rev asked, 256 used; 3 revs, flagged not steady) only to exercise the outputs:
    // written, each case marked `not_steady`, and exit code 3 because the results are flagged.
    // An earlier output (with its marker) is replaced as a whole, and a staging folder left by a
    // killed run (PID 999999999 does not exist; it holds the marker, as every staging folder
    // does) is cleaned up.
    let dir = scratch("paper");
    std::fs::write(dir.join(".rotorsweep-output"), "").unwrap();
    std::fs::write(dir.join("stale.csv"), "old").unwrap();
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let stale = dir.with_file_name(format!(".{name}.partial-999999999"));
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join(".rotorsweep-output"), "").unwrap();
    let out = bin().args(["paper", "--steps-per-rev", "64", "--max-revs", "3", "--record-revs", "1", "--out"]).arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("status not_steady"));
    assert!(!dir.join("stale.csv").exists(), "the old folder is replaced as a whole, never mixed");
    assert!(!stale.exists(), "stale staging folder removed");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let psi: Vec<f64> = v["cases"].as_array().unwrap().iter().map(|c| c["psi_deg"].as_f64().unwrap()).collect();
    assert_eq!(psi, vec![0.0, 90.0, 180.0, 270.0]);
    assert!(v["cases"].as_array().unwrap().iter().all(|c| c["status"] == "not_steady"));
    for f in ["table.txt", "orbit_D2_psi180.png", "orbit_D2_all.svg", "spectrum_D2_torsional.png", "time_D2_axial.svg"] {
        let m = std::fs::metadata(dir.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 500, "{f} is {} bytes", m.len());
    }
    let csv = std::fs::read_to_string(dir.join("timeseries_psi090.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t_s,shaft_angle_rad,D2_y_m,D2_z_m,D2_axial_m,D2_torsion_rad,MB1_y_m,MB1_z_m,MB2_y_m,MB2_z_m");
    // 64 steps/rev requested, raised to 256 by the full order's step rule (10 steps per period of
    // the 66.9 Hz AMB closed-loop mode at 18.1 rad/s, docs/SIMULATION.md): one revolution.
    assert_eq!(lines.count(), 256, "one recorded revolution at 256 samples");
    let png = std::fs::read(dir.join("orbit_D2_psi000.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_reduced_writes_the_full_orders_json_and_compare_reports_deviations() {
    // Same keys as the full order's record (plus `reduced`), control currents at the AMBs.
    let red = bin().args(["simulate", "--reduced", "--tolerance", "1e-5", "--json"]).output().unwrap();
    assert!(red.status.success(), "{}", String::from_utf8_lossy(&red.stderr));
    let r: serde_json::Value = serde_json::from_slice(&red.stdout).unwrap();
    let cmp = bin().args(["compare", "--tolerance", "1e-5", "--json"]).output().unwrap();
    assert!(cmp.status.success(), "{}", String::from_utf8_lossy(&cmp.stderr));
    let c: serde_json::Value = serde_json::from_slice(&cmp.stdout).unwrap();
    let f = &c["full"];
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<std::collections::BTreeSet<_>>();
    // The full order adds its slow modes' periodic orbit, the reduced model its settings.
    let mut fk = keys(f);
    assert!(fk.remove("periodic_orbit"), "{fk:?}");
    fk.insert("reduced".into());
    assert_eq!(keys(&r), fk);
    assert_eq!(r["status"], "ok");
    assert_eq!(r["reduced"]["precision"], "f64");
    assert!(r["positions"][1]["control_current"]["vertical"][1]["amplitude"].as_f64().unwrap() > 0.0);
    // The full order records the same PD command: its MB1 vertical 1X current within the reduced
    // model's 2 % criterion (measured 2026-12-17: 2e-5 apart).
    let (ir, iff) = (
        r["positions"][1]["control_current"]["vertical"][1]["amplitude"].as_f64().unwrap(),
        f["positions"][1]["control_current"]["vertical"][1]["amplitude"].as_f64().unwrap(),
    );
    assert!((ir - iff).abs() <= 0.02 * iff, "MB1 vertical 1X current: reduced {ir} full {iff}");
    // The paper case meets the acceptance criterion (docs/REDUCED.md §5), currents included.
    assert!(c["worst_over_allowance"].as_f64().unwrap() <= 1.0, "{}", c["worst_over_allowance"]);
    // 8 displacement channels (D2 y, z, axial, torsion; MB1, MB2 y, z) and 4 currents, 0X…8X.
    assert_eq!(c["deviations"].as_array().unwrap().len(), 12 * 9);
}

#[test]
fn reduced_options_are_checked() {
    for (args, field) in [
        (vec!["simulate", "--modes", "4"], "--reduced"),
        (vec!["simulate", "--reduced", "--steps-per-rev", "128"], "--steps-per-rev"),
        (vec!["simulate", "--reduced", "--modes", "40"], "--modes"),
        (vec!["simulate", "--reduced", "--cutoff-hz", "-5"], "--cutoff-hz"),
        (vec!["simulate", "--reduced", "--cutoff-hz", "0.1"], "--cutoff-hz"),
        (vec!["simulate", "--reduced", "--crack-iterations", "0"], "--crack-iterations"),
    ] {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(field), "{args:?}: {err}");
    }
}

#[test]
fn validate_checks_a_sweep_point_against_the_reduced_model_and_the_full_order() {
    // `validate` on one point of the smoke sweep, CPU backend in f32: the backend against the CPU
    // f64 reduced model (1X/2X ≤ 1e-3, the f32 mirror's bound), the reduced model against the full
    // order (≤ 1 of its allowance, currents included), all three `ok`; exit 0 when all pass.
    let sweep = sweeps_dir().join("smoke.json");
    let out = bin().args(["validate", "--backend", "cpu", "--samples", "1", "--json"]).arg(&sweep).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["backend"].as_str().unwrap().starts_with("cpu"), "{}", v["backend"]);
    let p = &v["points"][0];
    assert_eq!(p["status"], serde_json::json!(["ok", "ok", "ok"]));
    let (b, r) = (p["backend_worst_1x_2x"].as_f64().unwrap(), p["reduced_worst_over_allowance"].as_f64().unwrap());
    assert!(b > 0.0 && b <= 1e-3, "backend vs reduced {b}");
    assert!(r <= 1.0, "reduced vs full {r} of the allowance");
    let channels: Vec<&str> = p["reduced_vs_full"].as_array().unwrap().iter().map(|d| d["channel"].as_str().unwrap()).collect();
    assert!(channels.contains(&"MB2 current vertical"), "control currents are compared: {channels:?}");
}

#[test]
fn validate_checks_the_points_named_by_ids() {
    // `--ids` picks points of a sweep by id (lists and inclusive ranges); a bad list is refused
    // with exit 2 naming `--ids` and the rule before anything runs, and it cannot be given with
    // `--samples` (clap's conflict, exit 2).
    let sweep = sweeps_dir().join("smoke.json");
    for (ids, why) in [
        ("8", "in 0..8"),
        ("3-1", "A <= B"),
        ("1,1", "twice"),
        ("2,0-3", "twice"),
        ("x", "point ids"),
        ("", "point ids"),
        ("0-7,0-70", "in 0..8"),
    ] {
        let out = bin().args(["validate", "--backend", "cpu", "--ids", ids]).arg(&sweep).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "--ids {ids:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("`--ids`") && err.contains(why), "--ids {ids:?}: {err}");
        assert!(out.stdout.is_empty(), "--ids {ids:?}: nothing computed");
    }
    let out = bin().args(["validate", "--ids", "1", "--samples", "2"]).arg(&sweep).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--samples"));
    let out = bin().args(["validate", "--backend", "cpu", "--ids", "5", "--json"]).arg(&sweep).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 1);
    assert_eq!(points[0]["id"], 5, "the point named, not the first");
    assert_eq!(points[0]["status"], serde_json::json!(["ok", "ok", "ok"]));
}

#[test]
fn validate_never_passes_a_point_where_nothing_was_compared() {
    // 0.1 m of disc unbalance throws a journal onto the magnet in every model (issue 21): no
    // deviation exists, so the worst deviations are null, the text says NOT COMPARED and never
    // "passes", the reasons are named, and the exit is 3.
    let d = scratch("validate-diverged");
    let sweep = d.join("k.json");
    let spec = serde_json::json!({
        "name": "diverged", "run": {"steps_per_rev": 256, "max_revs": 8, "record_revs": 1},
        "grid": {"eccentricity_m": [[0.1], [0.1]]}
    });
    std::fs::write(&sweep, spec.to_string()).unwrap();
    let out = bin().args(["validate", "--backend", "cpu", "--samples", "1", "--json"]).arg(&sweep).output().unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = &v["points"][0];
    assert_eq!(v["precision"], "f32");
    assert!(p["backend_worst_1x_2x"].is_null() && p["reduced_worst_over_allowance"].is_null(), "{p}");
    assert!(p["failures"].as_array().unwrap().iter().any(|f| f.as_str().unwrap().contains("nothing compared")), "{p}");
    let out = bin().args(["validate", "--backend", "cpu", "--samples", "1"]).arg(&sweep).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("NOT COMPARED") && !text.contains("passes") && text.contains("FAIL"), "{text}");
}

#[test]
fn a_free_rotor_runs_in_modes_simulate_and_compare() {
    // `sweeps/free_rig.json` has no axial or torsional support: `modes` names its rigid-body
    // modes (0 Hz, flagged), the full order and the reduced model run it to steady state, and
    // `compare` finds them within the acceptance criterion (docs/REDUCED.md §5).
    let model = sweeps_dir().join("free_rig.json");
    let model = model.to_str().unwrap();
    let out = bin().args(["modes", "--json", "--model", model]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rigid_body_modes"], serde_json::json!(["axial", "torsional"]));
    let u = v["undamped"].as_array().unwrap();
    assert!(u[..2].iter().all(|m| m["rigid_body"] == true && m["frequency_hz"] == 0.0), "{:?}", &u[..2]);
    assert!(u[2..].iter().all(|m| m["rigid_body"] == false && m["frequency_hz"].as_f64().unwrap() > 20.0));
    let text = bin().args(["modes", "--model", model]).output().unwrap();
    assert!(String::from_utf8_lossy(&text.stdout).contains("(rigid body)"));
    let red = bin().args(["simulate", "--reduced", "--tolerance", "1e-5", "--json", "--model", model]).output().unwrap();
    assert!(red.status.success(), "{}", String::from_utf8_lossy(&red.stderr));
    let r: serde_json::Value = serde_json::from_slice(&red.stdout).unwrap();
    assert_eq!(r["status"], "ok");
    assert_eq!(r["reduced"]["rigid_body_modes"], serde_json::json!(["axial", "torsional"]));
    let cmp = bin().args(["compare", "--tolerance", "1e-5", "--json", "--model", model]).output().unwrap();
    assert!(cmp.status.success(), "{}", String::from_utf8_lossy(&cmp.stderr));
    let c: serde_json::Value = serde_json::from_slice(&cmp.stdout).unwrap();
    assert_eq!(c["full"]["status"], "ok");
    assert!(c["worst_over_allowance"].as_f64().unwrap() <= 1.0, "{}", c["worst_over_allowance"]);
}

#[test]
fn compare_refuses_bad_reduced_options_before_the_full_order_and_never_passes_a_diverged_case() {
    // Issue 21: `--modes 0`, `--crack-iterations 0`, `--cutoff-hz -1` were refused only after the
    // full order had run for seconds. Every reduced option is now checked first: exit 2 with the
    // flag named, in well under the ~7 s of the default full-order run (bound 2 s: the binary's
    // start and, for the cutoff below the lowest mode, the reduced basis, 0.15 s measured).
    for (args, flag) in [
        (vec!["--modes", "0"], "--modes"),
        (vec!["--crack-iterations", "0"], "--crack-iterations"),
        (vec!["--cutoff-hz", "-1"], "--cutoff-hz"),
        (vec!["--periodic-starts", "65"], "--periodic-starts"),
        (vec!["--cutoff-hz", "0.1"], "--cutoff-hz"),
    ] {
        let t0 = std::time::Instant::now();
        let out = bin().arg("compare").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing printed on refusal");
        assert!(t0.elapsed().as_secs_f64() < 2.0, "{args:?}: refused after {:?}", t0.elapsed());
    }
    // A case both models stop on (0.1 m eccentricity of D2: a journal reaches the magnet within
    // a revolution): nothing is compared, so nothing passes: `worst_over_allowance` is null,
    // `not_compared` says why, exit 3; the text says so and leaks no Debug formatting.
    let dir = scratch("cmp");
    let path = dir.join("ecc.json");
    let mut v: serde_json::Value = serde_json::from_str(rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    v["discs"][1]["eccentricity"] = 0.1.into();
    std::fs::write(&path, v.to_string()).unwrap();
    let p = path.display().to_string();
    let out = bin().args(["compare", "--model", &p, "--max-revs", "3", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let c: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(c["full"]["status"], "diverged");
    assert!(c["worst_over_allowance"].is_null(), "{}", c["worst_over_allowance"]);
    assert!(c["not_compared"].as_str().unwrap().contains("full order diverged"), "{}", c["not_compared"]);
    assert_eq!(c["deviations"].as_array().unwrap().len(), 0);
    assert!(String::from_utf8_lossy(&out.stderr).contains("nothing compared"));
    let out = bin().args(["compare", "--model", &p, "--max-revs", "3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(3));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("NOT COMPARED") && !text.contains("passes"), "{text}");
    assert!(text.contains("reduced f64") && !text.contains("Some("), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_raises_the_step_for_the_amb_loop_and_refuses_what_65536_steps_cannot_resolve() {
    // Issue 21: `simulate` at 0.5 rad/s with 256 steps per revolution exited 3 "a journal
    // reached the magnet" at step 1 (h = 0.049 s against the 66.9 Hz AMB closed-loop mode). The
    // full order now raises the step (10 per period of that mode) and says so in `step_raised`:
    // one revolution at 16384 steps, flagged only as not steady (one revolution is a transient).
    let dir = scratch("step");
    let mut v: serde_json::Value = serde_json::from_str(rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    v["speed"] = 0.5.into();
    let slow = dir.join("slow.json");
    std::fs::write(&slow, v.to_string()).unwrap();
    let out = bin()
        .args(["simulate", "--steps-per-rev", "256", "--max-revs", "1", "--record-revs", "1", "--json", "--model"])
        .arg(&slow)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["status"], "not_steady", "{}", j["stats"]);
    assert_eq!(j["steps_per_rev"], 16384);
    assert_eq!(j["step_raised"]["requested_steps_per_rev"], 256);
    assert_eq!(j["stats"]["touchdown"], false);
    assert_eq!(j["stats"]["unconverged_steps"], 0);
    // Ten times the P gain at 0.1 rad/s: its AMB mode (422 Hz) would need more than 65536 steps
    // per revolution: exit 2 naming `--steps-per-rev`, before any step (bound 2 s).
    v["speed"] = 0.1.into();
    for a in v["ambs"].as_array_mut().unwrap() {
        a["p_gain"] = (a["p_gain"].as_f64().unwrap() * 10.0).into();
    }
    let stiff = dir.join("stiff.json");
    std::fs::write(&stiff, v.to_string()).unwrap();
    let t0 = std::time::Instant::now();
    let out = bin().args(["simulate", "--steps-per-rev", "256", "--model"]).arg(&stiff).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--steps-per-rev") && err.contains("65536"), "{err}");
    assert!(t0.elapsed().as_secs_f64() < 2.0, "refused after {:?}", t0.elapsed());
    std::fs::remove_dir_all(&dir).unwrap();
}

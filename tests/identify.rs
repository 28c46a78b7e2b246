//! `rotorsweep identify`, tested on measurements from the full-order model (never the reduced
//! model it fits: no inverse crime): a deep crack found at its element and depth, a deep overhang
//! crack found from fits half a turn away, a healthy rotor reported healthy, the unbalance
//! profiling's premise (a healthy rotor's 1X is linear in the complex eccentricity), the 95 %
//! intervals covering the truth over seeded noise draws, the sensors' gain errors and the AMB
//! controllers' gain scales fitted, the χ² quantiles against their table, and bad input refused
//! before any run with nothing written.

use crate::common::{bin, scratch};
use num_complex::Complex64;
use rotorsweep::engine::Engine;
use rotorsweep::identify::fit::chi2_quantile;
use rotorsweep::identify::measured::{Channel, Gains, Measured, Speed, ORDERS};
use rotorsweep::identify::{Candidate, Forward, Prior, PriorSpec};
use rotorsweep::model::Rotor;
use rotorsweep::reduced::Precision;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The default rig with `cracks` (element, a/D, angle [rad]) in place of its own.
fn rig_with(dir: &Path, cracks: &[(usize, f64, f64)]) -> PathBuf {
    let mut v: Value = serde_json::from_str(rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    let rotor = Rotor::default_rig();
    v["cracks"] = cracks
        .iter()
        .enumerate()
        .map(|(i, &(e, a, angle))| {
            json!({"name": format!("CR{}", i + 1), "element": e, "position": 0.01, "depth": a * rotor.element_diameter[e - 1], "angle": angle})
        })
        .collect();
    let p = dir.join("rig.json");
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    p
}

/// A full-order `simulate --json` run of `model` (extra flags `args`) into `dir/full-STEM.json`,
/// STEM the model file's stem (so runs of several models stand side by side).
fn full_order(dir: &Path, model: &Path, args: &[&str]) -> PathBuf {
    let out = bin().arg("simulate").arg("--model").arg(model).args(args).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stem = model.file_stem().and_then(|s| s.to_str()).unwrap();
    let p = dir.join(format!("full-{stem}.json"));
    std::fs::write(&p, &out.stdout).unwrap();
    p
}

fn identify(measured: &Path, args: &[&str]) -> Value {
    let out = bin().arg("identify").arg("--measured").arg(measured).args(args).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn chi2_quantiles_are_the_tabulated_ones() {
    // Upper 5 % critical values of χ² (NIST/SEMATECH e-Handbook of Statistical Methods, table
    // 1.3.6.7.4). Wilson–Hilferty is within 1 % from k = 3 on, 3 % at k = 1.
    for (k, q, tol) in [(1, 3.841, 0.03), (2, 5.991, 0.015), (4, 9.488, 0.01), (10, 18.307, 0.01), (30, 43.773, 0.01), (100, 124.342, 0.01)]
    {
        let x = chi2_quantile(0.95, k);
        assert!((x - q).abs() / q < tol, "k = {k}: {x} against {q}");
    }
}

#[test]
fn healthy_one_x_is_linear_in_the_complex_unbalance() {
    // The unbalance profiling's premise: the unbalance force at angle β is the force at 0 shifted
    // in time by β/Ω, so a time-invariant (healthy) rotor's 1X turns by e^{iβ}, and it scales
    // with the eccentricity. Checked on the reduced model with its nonlinear AMB law.
    let rotor = Rotor::default_rig();
    let prior = Prior::new(&PriorSpec::default(), &rotor).unwrap();
    let channels = ["amb0_y", "amb0_z", "amb1_current_y", "amb1_current_z"]
        .iter()
        .map(|c| Channel {
            column: c.to_string(),
            harmonics: vec![Complex64::new(0.0, 0.0); ORDERS],
            sigma: vec![1.0; ORDERS],
            gain_std: 0.0,
        })
        .collect();
    let m = Measured {
        speeds: vec![Speed { speed_rad_s: 18.1, channels }],
        source: "test".into(),
        noise_added: false,
        left_out: Vec::new(),
        gains: Gains::PerRecord,
        clean_only: Vec::new(),
    };
    let fw = Forward::new(&rotor, &prior, &m, &Engine::Cpu, Precision::F64).unwrap();
    let u = |d: usize, z: Complex64| {
        let mut v = vec![Complex64::new(0.0, 0.0); 2];
        v[d] = z;
        Candidate::new(Vec::new(), v, &prior)
    };
    let beta = 1.1;
    let cands = [
        u(0, Complex64::new(0.0, 0.0)),
        u(0, Complex64::new(5e-6, 0.0)),
        u(0, Complex64::from_polar(5e-6, beta)),
        u(0, Complex64::new(1e-5, 0.0)),
    ];
    let p: Vec<_> = fw.evaluate(&cands).unwrap().into_iter().map(Option::unwrap).collect();
    // The 1X change of every channel from no unbalance, per run.
    let one_x: Vec<Vec<Complex64>> = p.iter().map(|q| q[0].iter().zip(&p[0][0]).map(|(a, b)| a[1] - b[1]).collect()).collect();
    for (c, ((&h1, &h2), &h3)) in one_x[1].iter().zip(&one_x[2]).zip(&one_x[3]).enumerate() {
        let turned = h1 * Complex64::from_polar(1.0, beta);
        // Rounding and the 1e-5 steady-state tolerance: 1e-4 of the 1X.
        assert!((h2 - turned).norm() < 1e-4 * h1.norm(), "channel {c}: {h2} against {turned}");
        assert!((h3 - h1 * 2.0).norm() < 1e-4 * h1.norm(), "channel {c}: not proportional");
    }
}

#[test]
fn identify_finds_a_deep_crack_from_full_order_amb_signals() {
    // One crack of a/D 0.3 between the bearings, 40° from the keyphasor mark, the rig's
    // unbalance; measured by the full order, 1 % of each channel's 1X as noise (seeded); only the
    // AMB probes and coil currents are fitted. The issue's targets: count right, element within
    // ±1, depth within 15 %.
    let dir = scratch("one");
    let model = rig_with(&dir, &[(24, 0.3, 40f64.to_radians())]);
    let full = full_order(&dir, &model, &[]);
    // The prior's elements narrowed to the bearing span (one third of the shaft) to keep the
    // test to a minute: the method is the same, the scans shorter.
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"elements": [10, 32]}"#).unwrap();
    let p = prior.to_str().unwrap();
    let r = identify(
        &full,
        &["--noise", "fraction:0.01", "--add-noise", "7", "--budget", "64", "--starts", "2", "--max-iter", "8", "--prior", p],
    );
    let best = &r["candidates"][0];
    assert_eq!(r["n_cracks"], 1, "{}", serde_json::to_string_pretty(&r["candidates"]).unwrap());
    let g = &best["cracks"][0];
    let e = g["element"].as_i64().unwrap();
    assert!((e - 24).abs() <= 1, "element {e}");
    let depth = g["a_over_d"].as_f64().unwrap();
    assert!((depth - 0.3).abs() / 0.3 < 0.15, "a/D {depth}");
    let angle = g["angle_deg"].as_f64().unwrap();
    assert!((angle - 40.0).abs() < 20.0, "angle {angle}");
    // A fit to the noise: χ²/dof near 1 (the reduced model is within 0.2 % of the full order).
    assert!(best["chi2_per_dof"].as_f64().unwrap() < 2.0, "{}", best["chi2_per_dof"]);
}

#[test]
fn identify_finds_a_deep_overhang_crack_from_half_a_turn_away() {
    // The study's case 5 (docs/IDENTIFY.md): a/D 0.3 at element 44 on the overhang, 300° from the
    // keyphasor mark, at 100 rad/s through the default sensors (4 recorded revolutions here, 16
    // in the study). In this draw the refined starts settle half a turn from the truth (e42 at
    // 120°, χ²/dof 10.5: the even harmonics are unchanged by a half turn, the odd ones flipped
    // and the 1X taken up by the unbalance), which the angle's steps cannot leave, so the search
    // must turn the angles; and the harmonics are steep in depth, so the scan must fit its
    // depths between its runs (in the study's draw e44 scored χ² 2 646 and 6 887 at a/D 0.35 and
    // 0.21, against 154 at 0.30). The prior is narrowed to the overhang (elements 36–54) to keep
    // the test to half a minute.
    let dir = scratch("overhang");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(rig_with(&dir, &[(44, 0.3, 300f64.to_radians())])).unwrap()).unwrap();
    v["speed"] = json!(100.0);
    let model = dir.join("rig100.json");
    std::fs::write(&model, v.to_string()).unwrap();
    let full = full_order(&dir, &model, &[]);
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"elements": [36, 54], "cracks": [1]}"#).unwrap();
    let p = prior.to_str().unwrap();
    let r =
        identify(&full, &["--noise", "sensors", "--add-noise", "5", "--budget", "32", "--starts", "2", "--max-iter", "8", "--prior", p]);
    let best = &r["candidates"][0];
    let g = &best["cracks"][0];
    let e = g["element"].as_i64().unwrap();
    assert!((e - 44).abs() <= 1, "element {e}: {}", serde_json::to_string_pretty(&r["candidates"]).unwrap());
    let depth = g["a_over_d"].as_f64().unwrap();
    assert!((depth - 0.3).abs() / 0.3 < 0.15, "a/D {depth}");
    let angle = g["angle_deg"].as_f64().unwrap();
    assert!((angle + 60.0).abs() < 10.0, "angle {angle} against -60");
    // χ²/dof within about its 99.75 % quantile for 121 degrees of freedom (measured: 0.98).
    assert!(best["chi2_per_dof"].as_f64().unwrap() < 1.4, "{}", best["chi2_per_dof"]);
}

#[test]
fn identify_lists_a_deep_crack_beside_a_bearing_among_its_shallow_equivalents() {
    // The study's case 2 (docs/IDENTIFY.md): a/D 0.3 at element 9, three elements from MB1, where
    // the shaft bends little, measured by the full order at 100 and 250 rad/s through the default
    // sensors (4 revolutions each). Shallow cracks where it bends more (e21–e24 at a/D 0.06–0.08)
    // fit these data better than the truth does, so the answer is not the truth; but the truth
    // must be among the candidates listed within the noise, which needs the scan to reach a/D 0.3
    // at e9 from a fit at a/D 0.06: four times the depth, beyond a family centred on the depth it
    // moved from. The matched families reach it (measured: e9 a/D 0.313, χ² 264.1 against 258.1
    // for the best); the search before 30a8192 listed e11 a/D 0.185 and e12 0.154 nearest.
    let dir = scratch("near-mb1");
    let rig: Value = serde_json::from_str(&std::fs::read_to_string(rig_with(&dir, &[(9, 0.3, 45f64.to_radians())])).unwrap()).unwrap();
    let mut args: Vec<String> = Vec::new();
    for speed in [100.0, 250.0] {
        let mut v = rig.clone();
        v["speed"] = json!(speed);
        let model = dir.join(format!("rig{speed}.json"));
        std::fs::write(&model, v.to_string()).unwrap();
        let full = full_order(&dir, &model, &[]);
        args.extend(["--measured".to_string(), full.display().to_string()]);
    }
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"elements": [5, 24], "cracks": [1]}"#).unwrap();
    let truth = dir.join("truth.json");
    std::fs::write(&truth, r#"[{"cracks": [{"element": 9, "a_over_d": 0.3, "angle_deg": 45}]}]"#).unwrap();
    let search = ["--noise", "sensors", "--add-noise", "7", "--budget", "32", "--starts", "2", "--max-iter", "8"];
    let out = bin()
        .arg("identify")
        .args(&args)
        .args(search)
        .arg("--prior")
        .arg(&prior)
        .arg("--hypotheses")
        .arg(&truth)
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    let listed = r["candidates"].as_array().unwrap();
    let deep = listed.iter().find(|c| {
        let g = &c["cracks"][0];
        (g["element"].as_i64().unwrap() - 9).abs() <= 1 && (g["a_over_d"].as_f64().unwrap() - 0.3).abs() / 0.3 < 0.15
    });
    let table: Vec<String> =
        listed.iter().map(|c| format!("e{} {:.3} {:.1}", c["cracks"][0]["element"], c["cracks"][0]["a_over_d"], c["chi2"])).collect();
    let deep = deep.unwrap_or_else(|| panic!("no candidate at e9 ± 1 with a/D 0.3 ± 15 %: {table:?}"));
    assert_eq!(deep["within_noise"], true, "{table:?}");
    // It is the truth's valley: the truth, refined from where it is given, ends no better.
    let h = r["hypotheses"][0]["chi2"].as_f64().unwrap();
    assert!(deep["chi2"].as_f64().unwrap() <= h + 0.5, "candidate {} against the truth's {h}", deep["chi2"]);
    // The reported spread of the crack over the candidates within the noise holds the truth:
    // an element within one of its own among the elements, and its depth (± 15 %) within the a/D
    // range.
    let spread = &r["spread"][0];
    let elements: Vec<i64> = spread["elements"].as_array().unwrap().iter().map(|e| e.as_i64().unwrap()).collect();
    let (lo, hi) = (spread["a_over_d"][0].as_f64().unwrap(), spread["a_over_d"][1].as_f64().unwrap());
    assert!(elements.iter().any(|e| (e - 9).abs() <= 1) && lo <= 0.3 * 1.15 && hi >= 0.3 * 0.85, "spread {spread} against e9 a/D 0.3");
    // The scan runs within the noise (`valley`): each within the margin of the best (the 95 %
    // quantile of χ² with one crack's and two discs' continuous parameters, 6 of them), in an
    // element no refined candidate within the noise has, and in the spread.
    let margin = chi2_quantile(0.95, 6);
    let refined: Vec<&Value> = listed.iter().filter(|c| c["within_noise"] == true).map(|c| &c["cracks"][0]["element"]).collect();
    let valley = r["valley"].as_array().unwrap();
    // Measured: 11, at e10–e20, a/D 0.073–0.248, 1.0–6.6 above the best.
    assert!(!valley.is_empty(), "no scan run within the noise: the shallow equivalents are a valley");
    for v in valley {
        let e = &v["cracks"][0]["element"];
        assert!(v["delta_chi2"].as_f64().unwrap() <= margin && !refined.contains(&e), "{v} against {refined:?}");
        assert!(elements.contains(&e.as_i64().unwrap()), "{v} not in the spread {spread}");
    }
}

#[test]
fn identify_intervals_cover_the_truth_over_noise_draws() {
    // The issue's coverage check: one full-order measurement (one crack of a/D 0.3 at element 24,
    // 40° from the mark), 20 seeded draws of 1 % noise, each refined with its element given (the
    // truth as a hypothesis; the element is discrete and has no σ). The 95 % intervals
    // (±1.96 σ of the Gauss–Newton covariance) must hold the true a/D and angle in 17…20 of the
    // 20 draws (the issue's 85–100 %): too many misses, the σ are too small; the fit's σ
    // against the draws' spread checks they are not too large either.
    let dir = scratch("coverage");
    let model = rig_with(&dir, &[(24, 0.3, 40f64.to_radians())]);
    let full = full_order(&dir, &model, &[]);
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"cracks": [0]}"#).unwrap();
    let hyp = dir.join("truth.json");
    std::fs::write(&hyp, r#"[{"cracks": [{"element": 24, "a_over_d": 0.3, "angle_deg": 40}]}]"#).unwrap();
    let (p, h) = (prior.to_str().unwrap(), hyp.to_str().unwrap());
    let draws = 20;
    let (mut hit_a, mut hit_g) = (0, 0);
    let (mut est, mut sig) = (Vec::new(), Vec::new());
    let mut first = Value::Null;
    for seed in 0..draws {
        let s = (1000 + seed).to_string();
        let r = identify(&full, &["--noise", "fraction:0.01", "--add-noise", &s, "--prior", p, "--budget", "8", "--hypotheses", h]);
        if seed == 0 {
            first = r.clone();
        }
        let c = &r["hypotheses"][0]["cracks"][0];
        let (a, sa) = (c["a_over_d"].as_f64().unwrap(), c["a_over_d_sigma"].as_f64().expect("a σ at the optimum"));
        let (g, sg) = (c["angle_deg"].as_f64().unwrap(), c["angle_sigma_deg"].as_f64().expect("a σ at the optimum"));
        hit_a += usize::from((a - 0.3).abs() <= 1.96 * sa);
        hit_g += usize::from(((g - 40.0 + 180.0).rem_euclid(360.0) - 180.0).abs() <= 1.96 * sg);
        est.push(a);
        sig.push(sa);
    }
    assert!((17..=20).contains(&hit_a), "a/D: {hit_a} of {draws} intervals hold the truth");
    assert!((17..=20).contains(&hit_g), "angle: {hit_g} of {draws} intervals hold the truth");
    // The σ against the spread of the estimates: with 20 draws the sample standard deviation is
    // within 0.68…1.32 of the true one at 95 % (χ² with 19 dof); a ratio outside 0.6…1.6 means
    // the σ do not describe the scatter.
    let mean = est.iter().sum::<f64>() / draws as f64;
    let spread = (est.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (draws - 1) as f64).sqrt();
    let typical = sig.iter().sum::<f64>() / draws as f64;
    println!("coverage of 95 % intervals: a/D {hit_a}/{draws}, angle {hit_g}/{draws}; σ(a/D) {typical:.2e}, spread {spread:.2e}");
    assert!((0.6..=1.6).contains(&(typical / spread)), "σ(a/D) {typical:.2e} against a spread of {spread:.2e}");
    // The f32 kernel on the same data (the first draw): its rounding and its looser steady-state
    // floor (1e-4, docs/REDUCED.md §4) must move the fit by far less than the noise (1e-2 of the
    // 1X) does. Allowed: 5 % of σ, so the precision moves no answer beyond a twentieth of its
    // error bar (the same comparison on the study's overhang case at 100 rad/s moved a/D by 3e-4
    // σ and the angle by 2e-4 σ).
    let f32 = identify(
        &full,
        &["--noise", "fraction:0.01", "--add-noise", "1000", "--prior", p, "--budget", "8", "--hypotheses", h, "--precision", "f32"],
    );
    let (c32, c64) = (&f32["hypotheses"][0]["cracks"][0], &first["hypotheses"][0]["cracks"][0]);
    for (key, sigma) in [("a_over_d", "a_over_d_sigma"), ("angle_deg", "angle_sigma_deg")] {
        let (x32, x64, s) = (c32[key].as_f64().unwrap(), c64[key].as_f64().unwrap(), c64[sigma].as_f64().unwrap());
        assert!((x32 - x64).abs() < 0.05 * s, "{key}: f32 {x32} against f64 {x64} (σ {s})");
    }
}

#[test]
fn identify_reports_a_healthy_rotor_healthy() {
    // The full order with its crack closed (an intact shaft) at 100 rad/s, measured through the
    // datasets' default sensors (`--noise sensors`: white noise of 3.1e-9 m and 6.3e-5 A per
    // harmonic component, and each channel's gain error, 2 % for a probe and 0.5 % for a current
    // sensor, drawn in): BIC must prefer no crack over the one-crack fits of the noise, and the
    // healthy fit must explain the data to the noise (χ²/dof below about its 99.8 % quantile,
    // 1.4 for 124 degrees of freedom; its median is 1.0).
    let dir = scratch("healthy");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(rig_with(&dir, &[(24, 0.2, 0.0)])).unwrap()).unwrap();
    v["speed"] = json!(100.0);
    let model = dir.join("rig100.json");
    std::fs::write(&model, v.to_string()).unwrap();
    let full = full_order(&dir, &model, &["--crack-mode", "closed"]);
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"elements": [10, 32], "cracks": [0, 1]}"#).unwrap();
    let p = prior.to_str().unwrap();
    let noise = ["--noise", "sensors", "--add-noise", "3"];
    let search = [noise.as_slice(), &["--budget", "32", "--starts", "1", "--max-iter", "6", "--prior", p]].concat();
    let r = identify(&full, &search);
    assert_eq!(r["healthy"], true, "{}", serde_json::to_string_pretty(&r["candidates"]).unwrap());
    let healthy = r["candidates"].as_array().unwrap().iter().find(|c| c["n_cracks"] == 0).unwrap();
    let x2 = healthy["chi2_per_dof"].as_f64().unwrap();
    assert!(x2 < 1.4, "healthy χ²/dof {x2}");
    // Up to two cracks, on a narrow prior to bound the cost: a second crack fits noise only, so
    // the two-crack class's refined starts fit less than half a crack's BIC penalty (3 ln 128 / 2
    // = 7.3) better than one crack, and it skips its half turns and element scans (its best is
    // its best refined start). With `--exhaustive` they run: everything before them is the same
    // (the classes of none and one crack, the two-crack starts), they cost more, and the verdict
    // stays healthy, so the skipped scans would not have changed it.
    let two = dir.join("two.json");
    std::fs::write(&two, r#"{"elements": [12, 15], "cracks": [0, 1, 2]}"#).unwrap();
    let two_search = [noise.as_slice(), &["--budget", "24", "--starts", "1", "--max-iter", "6", "--prior", two.to_str().unwrap()]].concat();
    let gated = identify(&full, &two_search);
    let full_search = identify(&full, &[two_search.as_slice(), &["--exhaustive"]].concat());
    let class = |r: &Value, n: u64| r["classes"].as_array().unwrap().iter().find(|c| c["n_cracks"] == n).unwrap().clone();
    let (g1, g2, e2) = (class(&gated, 1), class(&gated, 2), class(&full_search, 2));
    let chi2 = |c: &Value, k: &str| c[k].as_f64().unwrap();
    let gap = chi2(&g1, "best_chi2") - chi2(&g2, "starts_best_chi2");
    assert!(gap < 1.5 * 128f64.ln(), "two cracks' starts {gap} better than one crack: the gate should not skip");
    assert_eq!((&g2["scanned"], &e2["scanned"]), (&json!(false), &json!(true)), "{g2} / {e2}");
    assert_eq!(chi2(&g2, "best_chi2"), chi2(&g2, "starts_best_chi2"), "{g2}");
    for n in [0, 1] {
        assert_eq!(class(&gated, n), class(&full_search, n));
    }
    assert_eq!(g2["starts_best_chi2"], e2["starts_best_chi2"]);
    assert!(e2["local_trajectories"].as_u64().unwrap() > g2["local_trajectories"].as_u64().unwrap(), "{g2} / {e2}");
    assert_eq!((&gated["healthy"], &full_search["healthy"]), (&json!(true), &json!(true)));
    // The same data fitted as if the gains were exact: the gain errors the sensors drew are then
    // misfit as rotor response (measured: χ²/dof 1.5 against 1.0). Each fitted gain stays
    // within 3.5 of its prior σ (a 1 in 2000 draw).
    let none = dir.join("none.json");
    std::fs::write(&none, r#"{"cracks": [0]}"#).unwrap();
    let fixed = identify(&full, &[noise.as_slice(), &["--gain-std", "0", "--prior", none.to_str().unwrap(), "--budget", "8"]].concat());
    let x2_fixed = fixed["candidates"][0]["chi2_per_dof"].as_f64().unwrap();
    assert!(x2_fixed > x2 + 0.2, "gains fixed: χ²/dof {x2_fixed} against {x2} with them fitted");
    for f in r["fit"].as_array().unwrap() {
        let (g, s) = (f["gain"].as_f64().unwrap(), f["gain_std"].as_f64().unwrap());
        assert!(s > 0.0 && (g - 1.0).abs() <= 3.5 * s, "{}: gain {g} with prior σ {s}", f["column"]);
    }
    // The rig recorded twice at this speed with the same sensors (`--gains shared`: one gain
    // error per channel, drawn and fitted): the healthy fit with one gain per channel explains
    // both records to the noise (χ²/dof below 1.3; its 99.9 % quantile for 252 degrees of freedom
    // is 1.28), which it would not if the draw gave the records their own gains (a 2 % gain
    // difference on a 1X of hundreds of σ), and the two records' fitted gains are one.
    let twice = bin()
        .arg("identify")
        .args(["--measured", full.to_str().unwrap(), "--measured", full.to_str().unwrap(), "--gains", "shared"])
        .args(noise)
        .args(["--prior", none.to_str().unwrap(), "--budget", "8", "--json"])
        .output()
        .unwrap();
    assert!(twice.status.success(), "{}", String::from_utf8_lossy(&twice.stderr));
    let twice: Value = serde_json::from_slice(&twice.stdout).unwrap();
    assert_eq!(twice["gains"], "shared");
    let x2_twice = twice["candidates"][0]["chi2_per_dof"].as_f64().unwrap();
    assert!(x2_twice < 1.3, "shared gains, two records: χ²/dof {x2_twice}");
    let fit = twice["fit"].as_array().unwrap();
    assert_eq!(fit.len(), 16);
    for (a, b) in fit[..8].iter().zip(&fit[8..]) {
        assert_eq!((&a["column"], &a["gain"]), (&b["column"], &b["gain"]));
    }
    // `--channels all` under the sensor model: the disc probe's three channels join the eight
    // AMB ones, and node_torsion, which no sensor models (so it has no noise level), is left out
    // and named; asked for by name, it is refused, naming it.
    let all = identify(&full, &[noise.as_slice(), &["--channels", "all", "--prior", none.to_str().unwrap(), "--budget", "8"]].concat());
    assert_eq!(all["channels"].as_array().unwrap().len(), 11, "{}", all["channels"]);
    assert_eq!(all["channels_left_out"], json!(["node_torsion"]));
    assert_eq!(all["data"], 11 * 16);
    let out = bin().arg("identify").arg("--measured").arg(&full).args(noise).args(["--channels", "amb0_y,node_torsion"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("channels.node_torsion"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn identify_fits_the_amb_gain_scales_the_prior_leaves_open() {
    // An intact rig at 100 rad/s whose AMB controllers run 5 % more P gain and 7 % less D gain
    // than the model's (an amplifier's or a force constant's tolerance), measured by the full
    // order through the default sensors (gain errors drawn in). Fitted with the nominal gains,
    // the controllers' difference is misfit as sensor gain errors and unbalance (measured:
    // χ²/dof 1.54, a probe's gain 5.6 % off against its 2 % prior); with the prior's
    // gain scales open ([0.8, 1.2] each) the fit explains the data to the noise (χ²/dof below
    // 1.4, about the 99.8 % quantile; measured 1.02) and each fitted scale holds the truth
    // within 3 σ (measured: P 1.065 ± 0.011, D 1.01 ± 0.11: at 100 rad/s the D gain's share of
    // the AMB force, D ω against P, is 5 % at 1X, so the data say little about it).
    let dir = scratch("gains");
    let mut v: Value = serde_json::from_str(rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    v["speed"] = json!(100.0);
    for a in v["ambs"].as_array_mut().unwrap() {
        a["p_gain"] = json!(a["p_gain"].as_f64().unwrap() * 1.05);
        a["d_gain"] = json!(a["d_gain"].as_f64().unwrap() * 0.93);
    }
    let model = dir.join("rig-gains.json");
    std::fs::write(&model, v.to_string()).unwrap();
    let full = full_order(&dir, &model, &["--crack-mode", "closed"]);
    let (fixed, open) = (dir.join("fixed.json"), dir.join("open.json"));
    std::fs::write(&fixed, r#"{"cracks": [0]}"#).unwrap();
    std::fs::write(&open, r#"{"cracks": [0], "p_scale": [0.8, 1.2], "d_scale": [0.8, 1.2]}"#).unwrap();
    let run =
        |prior: &Path| identify(&full, &["--noise", "sensors", "--add-noise", "3", "--budget", "8", "--prior", prior.to_str().unwrap()]);
    let (nominal, fitted) = (run(&fixed), run(&open));
    let (a, b) = (&nominal["candidates"][0], &fitted["candidates"][0]);
    let x2 = |c: &Value| c["chi2_per_dof"].as_f64().unwrap();
    assert!(x2(b) < 1.4 && x2(a) > x2(b) + 0.3, "χ²/dof {} with the nominal gains, {} fitted", x2(a), x2(b));
    assert_eq!((&a["p_scale"], &a["p_scale_sigma"]), (&json!(1.0), &Value::Null), "a fixed scale has no σ");
    assert_eq!(fitted["prior"]["p_scale"], json!([0.8, 1.2]));
    for (k, truth, sigma_max) in [("p_scale", 1.05, 0.02), ("d_scale", 0.93, 0.2)] {
        let (x, s) = (b[k].as_f64().unwrap(), b[format!("{k}_sigma")].as_f64().unwrap());
        assert!(s > 0.0 && s < sigma_max && (x - truth).abs() <= 3.0 * s, "{k} {x} ± {s} against {truth}");
    }
    // The dof counts the two scales.
    assert_eq!(b["dof"].as_u64().unwrap() + 2, a["dof"].as_u64().unwrap());
}

#[test]
fn identify_refuses_bad_input_before_running() {
    let dir = scratch("bad");
    let measured = dir.join("m.json");
    let channel = json!({"amplitude": [0.0, 1e-8, 1e-9, 1e-9, 0.0, 0.0, 0.0, 0.0, 0.0], "phase_rad": vec![0.0; 9], "noise_std": 1e-10});
    let doc = json!({"format": "rotorsweep-measured/1", "speeds": [{"speed_rad_s": 18.1, "channels": {"amb0_y": channel}}]});
    std::fs::write(&measured, serde_json::to_string(&doc).unwrap()).unwrap();
    let before = std::fs::read(&measured).unwrap();
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"elements": [0, 70]}"#).unwrap();
    let mut bad_speed = doc.clone();
    bad_speed["speeds"][0]["speed_rad_s"] = json!(-1.0);
    let bad_file = dir.join("bad.json");
    std::fs::write(&bad_file, serde_json::to_string(&bad_speed).unwrap()).unwrap();
    let mut negative_gain = doc.clone();
    negative_gain["speeds"][0]["channels"]["amb0_y"]["gain_std"] = json!(-0.01);
    let bad_gain = dir.join("bad_gain.json");
    std::fs::write(&bad_gain, serde_json::to_string(&negative_gain).unwrap()).unwrap();
    // Two records giving amb0_y two gain priors: they cannot share one gain.
    let mut two_priors = doc.clone();
    let mut second = doc["speeds"][0].clone();
    second["speed_rad_s"] = json!(60.0);
    second["channels"]["amb0_y"]["gain_std"] = json!(0.01);
    two_priors["speeds"].as_array_mut().unwrap().push(second);
    let mixed = dir.join("mixed_gain.json");
    std::fs::write(&mixed, serde_json::to_string(&two_priors).unwrap()).unwrap();
    let reversed = dir.join("reversed.json");
    std::fs::write(&reversed, r#"{"p_scale": [1.2, 0.8]}"#).unwrap();
    let tiny = dir.join("tiny.json");
    std::fs::write(&tiny, r#"{"d_scale": 0.05}"#).unwrap();
    let three = dir.join("three.json");
    std::fs::write(&three, r#"{"p_scale": [0.9, 1.0, 1.1]}"#).unwrap();
    let narrow = dir.join("narrow.json");
    std::fs::write(&narrow, r#"{"p_scale": [1.0, 1.005]}"#).unwrap();
    // Measured files a rig could not have written: a misspelt channel, a key twice, a negative
    // 2X amplitude, 10 phases, a speed beyond the model's bound, two documents as JSON Lines.
    let edit = |name: &str, f: &dyn Fn(&mut Value)| {
        let mut d = doc.clone();
        f(&mut d);
        let p = dir.join(name);
        std::fs::write(&p, serde_json::to_string(&d).unwrap()).unwrap();
        p
    };
    let misspelt = edit("misspelt.json", &|d| d["speeds"][0]["channels"]["AMB0_Y"] = channel.clone());
    let negative = edit("negative.json", &|d| d["speeds"][0]["channels"]["amb0_y"]["amplitude"][2] = json!(-1e-9));
    let phases = edit("phases.json", &|d| d["speeds"][0]["channels"]["amb0_y"]["phase_rad"] = json!(vec![0.0; 10]));
    let fast = edit("fast.json", &|d| d["speeds"][0]["speed_rad_s"] = json!(1e9));
    let twice = dir.join("twice.json");
    let one = serde_json::to_string(&channel).unwrap();
    std::fs::write(&twice, format!(r#"{{"format": "rotorsweep-measured/1", "speeds": [{{"speed_rad_s": 18.1, "channels": {{"amb0_y": {one}, "amb0_y": {one}}}}}]}}"#)).unwrap();
    let lines = dir.join("lines.jsonl");
    std::fs::write(&lines, format!("{}\n{}\n", serde_json::to_string(&doc).unwrap(), serde_json::to_string(&doc).unwrap())).unwrap();
    let (o_svg, o_base) = (dir.join("o.svg"), dir.join("o"));
    // simulate --json documents whose flags or lists were edited: not steady, 2X…8X cut off.
    let sim = |steady: bool, orders: usize| {
        let list: Vec<Value> = (0..orders).map(|k| json!({"order": k, "amplitude": 1e-8, "phase": 0.0})).collect();
        let amb = json!({"horizontal": list, "vertical": list, "control_current": {"horizontal": list, "vertical": list}});
        let node = json!({"horizontal": list, "vertical": list, "axial": list, "torsional": list});
        json!({"speed_rad_s": 18.1, "status": "ok", "steady": steady, "stats": {"touchdown": false, "diverged": false},
               "positions": [node, amb, amb]})
    };
    let unsteady = dir.join("unsteady.json");
    std::fs::write(&unsteady, sim(false, 9).to_string()).unwrap();
    let short = dir.join("short.json");
    let mut cut = sim(true, 9);
    cut["positions"][1]["horizontal"] = json!(sim(true, 2)["positions"][1]["horizontal"]);
    std::fs::write(&short, cut.to_string()).unwrap();
    let no_mb2 = dir.join("no_mb2.json");
    let mut cut_amb = sim(true, 9);
    cut_amb["positions"].as_array_mut().unwrap().pop();
    std::fs::write(&no_mb2, cut_amb.to_string()).unwrap();
    let m = measured.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--measured", no_mb2.to_str().unwrap(), "--noise", "sensors"], "without amb1_y"),
        (vec!["--measured", misspelt.to_str().unwrap()], "speeds[0].channels.AMB0_Y"),
        (vec!["--measured", negative.to_str().unwrap()], "speeds[0].channels.amb0_y.amplitude[2]"),
        (vec!["--measured", phases.to_str().unwrap()], "speeds[0].channels.amb0_y.phase_rad"),
        (vec!["--measured", fast.to_str().unwrap()], "speeds[0].speed_rad_s"),
        (vec!["--measured", twice.to_str().unwrap()], "duplicate key"),
        (vec!["--measured", lines.to_str().unwrap()], "line 1"),
        (vec!["--measured", m, "--measured", m], "--measured"),
        (vec!["--measured", "no-such-file.json"], "--measured"),
        (vec!["--measured", m, "--out", o_svg.to_str().unwrap(), "--plot", o_base.to_str().unwrap()], "--plot"),
        (vec!["--measured", unsteady.to_str().unwrap(), "--noise", "sensors"], "steady"),
        (vec!["--measured", short.to_str().unwrap(), "--noise", "sensors"], "positions[1].horizontal"),
        (vec!["--measured", m, "--prior", reversed.to_str().unwrap()], "prior.p_scale"),
        (vec!["--measured", m, "--prior", tiny.to_str().unwrap()], "prior.d_scale"),
        (vec!["--measured", m, "--prior", narrow.to_str().unwrap()], "prior.p_scale"),
        (vec!["--measured", m, "--prior", three.to_str().unwrap()], "`p_scale`: [0.9,1.0,1.1] is neither a number"),
        (vec!["--measured", mixed.to_str().unwrap(), "--gains", "shared"], "--gains"),
        (vec!["--measured", m, "--gains", "both"], "--gains"),
        (vec!["--measured", m, "--budget", "2"], "--budget"),
        (vec!["--measured", m, "--workgroup", "0"], "--workgroup"),
        (vec!["--measured", m, "--prior", prior.to_str().unwrap()], "prior.elements"),
        (vec!["--measured", bad_file.to_str().unwrap()], "speeds[0].speed_rad_s"),
        (vec!["--measured", m, "--channels", "amb9_y"], "--channels"),
        (vec!["--measured", m, "--out", m], "--out"),
        (vec!["--measured", m, "--noise", "fraction:2"], "--noise"),
        (vec!["--measured", m, "--gain-std", "0.7"], "--gain-std"),
        (vec!["--measured", bad_gain.to_str().unwrap()], "speeds[0].channels.amb0_y.gain_std"),
    ];
    for (args, field) in cases {
        let out = bin().arg("identify").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err} does not name {field}");
    }
    assert_eq!(std::fs::read(&measured).unwrap(), before, "an input was changed");
}

#[test]
fn identify_writes_no_file_through_a_link_planted_at_its_temporary() {
    // `--out o.json` writes `.o.json.tmp-PID` and renames it: a symbolic link planted at that
    // name (the PID is the shell's, which execs the binary) must not lead the report into the
    // input it points to; the link is replaced, the input unchanged, o.json a file of its own.
    let dir = scratch("planted");
    let channel = json!({"amplitude": [0.0, 1e-8, 1e-9, 1e-9, 0.0, 0.0, 0.0, 0.0, 0.0], "phase_rad": vec![0.0; 9], "noise_std": 1e-10});
    let doc = json!({"format": "rotorsweep-measured/1", "speeds": [{"speed_rad_s": 18.1, "channels": {"amb0_y": channel}}]});
    std::fs::write(dir.join("m.json"), doc.to_string()).unwrap();
    std::fs::write(dir.join("p.json"), r#"{"cracks": [0]}"#).unwrap();
    let before = std::fs::read(dir.join("m.json")).unwrap();
    let script = format!(
        "ln -s m.json .o.json.tmp-$$ && exec {} identify --measured m.json --prior p.json --budget 8 --out o.json",
        crate::common::rotorsweep_bin().display()
    );
    let out = std::process::Command::new("bash").arg("-c").arg(&script).current_dir(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(dir.join("m.json")).unwrap(), before, "the input was written through the link");
    let meta = std::fs::symlink_metadata(dir.join("o.json")).unwrap();
    assert!(meta.file_type().is_file(), "o.json is not a regular file");
    let report: Value = serde_json::from_slice(&std::fs::read(dir.join("o.json")).unwrap()).unwrap();
    assert_eq!(report["source"], "measured");
    let left: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!left.iter().any(|n| n.contains(".tmp-")), "a temporary is left: {left:?}");
}

#[test]
fn identify_reads_a_dataset_record_and_the_measured_format_alike() {
    // One record of `run sweeps/smoke.json` (its first rotor), and the same harmonics written
    // in the measured format with the same noise: the same data, so the same healthy fit.
    let dir = scratch("formats");
    let sweep = crate::common::repo_dir().join("sweeps/smoke.json");
    let first_line = |sweep: &std::path::Path, tag: &str| -> (std::path::PathBuf, String) {
        let data = dir.join(format!("{tag}.jsonl"));
        let out = bin().arg("run").arg(sweep).arg("--out").arg(&data).arg("-q").output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let line = std::fs::read_to_string(&data).unwrap().lines().next().unwrap().to_string();
        let rec = dir.join(format!("{tag}-one.jsonl"));
        std::fs::write(&rec, format!("{line}\n")).unwrap();
        (rec, line)
    };
    let refused = |rec: &std::path::Path, args: &[&str], want: &[&str]| {
        let out = bin().arg("identify").arg("--measured").arg(rec).args(["--noise", "fraction:0.01"]).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(want.iter().all(|w| err.contains(w)), "{want:?}: {err}");
    };
    // smoke.json has no sensors section: its records hold clean simulator values only
    // (`clean_` columns), no measurement; refused, naming the line and the column.
    let (bare, _) = first_line(&sweep, "bare");
    refused(&bare, &[], &["line 1: amb0_y_amp", "clean simulator values", "`sensors` section"]);
    // The same sweep with sensors that add next to nothing (1e-12 m, 1e-9 A rms: the data the
    // fit sees are the clean values to f32, far below the 1 % noise assumed), their clean
    // copies beside: the AMB channels are measurements.
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(&sweep).unwrap()).unwrap();
    let tiny = |noise: f64| json!({"noise_rms": noise, "resolution": 0.0, "gain_std": 0.0, "offset_std": 0.0});
    s["sensors"] = json!({"clean_columns": true, "amb_probe": tiny(1e-12), "current": tiny(1e-9)});
    let sensed = dir.join("sensed.json");
    std::fs::write(&sensed, s.to_string()).unwrap();
    let (rec, line) = first_line(&sensed, "sensed");
    // Its torsion (sensors.torsion all 0 by default) is there only as clean values: named, it
    // is refused, naming it.
    refused(&rec, &["--channels", "amb0_y,node_torsion"], &["--channels", "node_torsion", "clean simulator values"]);
    let v: Value = serde_json::from_str(&line).unwrap();
    let mut channels = serde_json::Map::new();
    for col in ["amb0_y", "amb0_z", "amb1_y", "amb1_z", "amb0_current_y", "amb0_current_z", "amb1_current_y", "amb1_current_z"] {
        let amp = v[format!("{col}_amp")].clone();
        let sigma = 0.01 * amp[1].as_f64().unwrap();
        channels.insert(col.into(), json!({"amplitude": amp, "phase_rad": v[format!("{col}_phase")].clone(), "noise_std": sigma}));
    }
    let doc = json!({"format": "rotorsweep-measured/1", "speeds": [{"speed_rad_s": v["speed_rad_s"], "channels": channels}]});
    let file = dir.join("measured.json");
    std::fs::write(&file, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    let prior = dir.join("prior.json");
    std::fs::write(&prior, r#"{"cracks": [0]}"#).unwrap();
    let p = prior.to_str().unwrap();
    let a = identify(&rec, &["--noise", "fraction:0.01", "--prior", p, "--budget", "8"]);
    let b = identify(&file, &["--prior", p, "--budget", "8"]);
    assert_eq!((a["source"].as_str(), b["source"].as_str()), (Some("dataset"), Some("measured")));
    assert_eq!(a["data"], 128);
    let (ca, cb) = (a["candidates"][0]["chi2"].as_f64().unwrap(), b["candidates"][0]["chi2"].as_f64().unwrap());
    // f32 record values (the dataset's storage) read either way: identical inputs, identical fit.
    assert!((ca - cb).abs() <= 1e-9 * ca, "{ca} against {cb}");
    // A two-crack rotor (smoke point 0) is no healthy rotor: the healthy fit is far from the noise.
    assert!(a["candidates"][0]["chi2_per_dof"].as_f64().unwrap() > 5.0);
}

//! Measurement-like datasets: keyphasor-referenced phases (rotating every rotor-fixed angle by θ
//! shifts each kX phase by kθ, amplitudes unchanged), the sensor model against sampling a noisy,
//! quantized signal and taking its DFT (`../shared/reference/measurement-and-identification.md`
//! §2–3), seeded determinism of the noise, healthy records at the documented noise floor, sampled
//! crack angles and snapped speeds, splits stable under sharding, the manifest's label
//! summary equal to what the records hold, and clean simulator values only under `clean_` names.

use crate::common::{bin, manifest, scratch, write};
use rotorsweep::reduced::run::ChannelHarmonics;
use rotorsweep::sensor::{effective_rms, measure, noise_floor, normal, SensorSpec};
use rotorsweep::spectrum::{harmonics, Harmonic};
use std::path::Path;

fn run(args: &[&std::ffi::OsStr]) {
    let out = bin().arg("run").args(args).arg("-q").output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn records(p: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(p).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// The default rig with every rotor-fixed angle (both cracks, both unbalances) turned by `theta`
/// [rad], as a sweep `overrides` patch.
fn rotated(theta: f64, cr2: f64) -> serde_json::Value {
    let m: serde_json::Value = serde_json::from_str(rotorsweep::model::DEFAULT_RIG_JSON).unwrap();
    let mut cracks = m["cracks"].clone();
    cracks[0]["angle"] = (theta).into();
    cracks[1]["angle"] = (cr2 + theta).into();
    let mut discs = m["discs"].clone();
    for (d, beta) in discs.as_array_mut().unwrap().iter_mut().zip([0.4, 2.1]) {
        d["eccentricity_angle"] = (beta + theta).into();
    }
    serde_json::json!({"cracks": cracks, "discs": discs})
}

fn symmetry_case(dir: &Path, name: &str, theta: f64, backend: &str) -> Vec<serde_json::Value> {
    let sweep = serde_json::json!({
        "name": name, "model": "default", "overrides": rotated(theta, 2.0),
        "run": {"steps_per_rev": 256, "tolerance": 1e-9, "min_revs": 160, "max_revs": 400, "record_revs": 1},
        "grid": {"depth_m": [[0.0264], [0.0176]]}
    });
    let f = write(dir, &format!("{name}.json"), &sweep);
    let out = dir.join(format!("{name}.jsonl"));
    run(&[
        f.as_os_str(),
        "--backend".as_ref(),
        backend.as_ref(),
        "--precision".as_ref(),
        "f64".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    records(&out)
}

/// The worst amplitude difference over each channel's largest harmonic, and the worst kX phase
/// difference from k·θ where the harmonic is above 1e-2 of that (a harmonic of relative size r
/// keeps a phase difference ~ε / r from an amplitude-level difference ε).
fn symmetry_error(a: &serde_json::Value, b: &serde_json::Value, theta: f64) -> (f64, f64) {
    let columns: Vec<String> = a.as_object().unwrap().keys().filter(|k| k.ends_with("_amp")).cloned().collect();
    assert!(columns.len() >= 12, "{columns:?}");
    assert!(columns.iter().any(|c| c == "clean_node_torsion_amp"), "the torsion's 0X weight needs its column: {columns:?}");
    let (mut amp, mut phase) = (0.0f64, 0.0f64);
    for c in columns {
        let (aa, ba) = (floats(&a[&c]), floats(&b[&c]));
        let p = c.trim_end_matches("_amp");
        let (ap, bp) = (floats(&a[format!("{p}_phase")]), floats(&b[format!("{p}_phase")]));
        let scale = aa.iter().skip(1).fold(0.0f64, |m, x| m.max(x.abs()));
        for k in 0..9 {
            // The torsion's 0X (a mean twist of 1.7e-10 rad under a 1.7e-8 rad 1X on the
            // default rig) is the one value that keeps 5e-9 of its channel between the two runs
            // (8e-17 rad): counted at a tenth of its weight, so 1e-9 still bounds it at 1e-8.
            // (The sweep has no sensors section: every channel is clean, named `clean_{ch}`.)
            let w = if c == "clean_node_torsion_amp" && k == 0 { 0.1 } else { 1.0 };
            amp = amp.max(w * (aa[k] - ba[k]).abs() / scale);
            if k > 0 && aa[k] > 1e-2 * scale {
                // x(t) = A cos(kΩt + φ): turning the rotor-fixed features by θ is x(t + θ/Ω).
                let d = (bp[k] - ap[k] - k as f64 * theta).rem_euclid(std::f64::consts::TAU);
                phase = phase.max(d.min(std::f64::consts::TAU - d));
            }
        }
    }
    (amp, phase)
}

#[test]
fn turning_every_rotor_fixed_angle_shifts_each_kx_phase_by_k_theta() {
    // The continuous system is exactly symmetric (gravity and the AMBs are fixed in space, the
    // shaft is axisymmetric but for the cracks and unbalances). The integrator samples fixed
    // shaft angles 2πn/256, so a θ of whole steps gives the same instants of the same motion
    // (1e-9 of each channel's largest harmonic, 1e-6 rad; measured 1.4e-8 rad); an off-grid θ
    // adds the time discretization's own error, which depends on where the steps fall in the
    // breathing cycle (measured 4.4e-6 of a channel's largest harmonic and 1.7e-6 rad at θ =
    // 1.234 rad, 256 steps per revolution: bounded here at 1e-5 and 1e-5 rad).
    // 160 revolutions before the first check take the slowest transient (the torsion support
    // mode, ×0.79 per revolution) from the two different starts far below either.
    let dir = scratch("keyphasor");
    let base = symmetry_case(&dir, "base", 0.0, "cpu");
    for (theta, amp_tol, phase_tol) in [(std::f64::consts::TAU * 37.0 / 256.0, 1e-9, 1e-6), (1.234, 1e-5, 1e-5)] {
        let turned = symmetry_case(&dir, &format!("turned{}", (theta * 1e3) as i64), theta, "cpu");
        assert_eq!(base.len(), turned.len());
        for (a, b) in base.iter().zip(&turned) {
            assert_eq!(a["status"], "ok");
            let (amp, phase) = symmetry_error(a, b, theta);
            eprintln!("theta {theta}: amplitudes {amp:.2e} of the channel's largest, phases {phase:.2e} rad");
            assert!(amp <= amp_tol && phase <= phase_tol, "theta {theta}: amplitudes {amp:e}, phases {phase:e} rad");
        }
    }
}

#[test]
fn keyphasor_phases_on_the_gpu_backend_are_the_cpu_mirrors() {
    if crate::common::skip::gpu() {
        return;
    }
    // The GPU kernel is the CPU mirror bit for bit (tests/gpu.rs) on an exact adapter, so the
    // symmetry shown on the CPU holds there: checked here on the turned rotor's records, f32,
    // a short run (lavapipe is slow), byte-identical on both backends.
    let dir = scratch("keyphasor-gpu");
    let theta = std::f64::consts::TAU * 37.0 / 256.0;
    let sweep = serde_json::json!({
        "name": "turned", "model": "default", "overrides": rotated(theta, 2.0),
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 3, "record_revs": 1},
        "grid": {"depth_m": [[0.0264], [0.0176]]}
    });
    let f = write(&dir, "turned.json", &sweep);
    let mut lines = Vec::new();
    for backend in ["cpu", "gpu"] {
        let out = dir.join(format!("{backend}.jsonl"));
        run(&[f.as_os_str(), "--backend".as_ref(), backend.as_ref(), "--out".as_ref(), out.as_os_str()]);
        lines.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(lines[0], lines[1], "the GPU's records of the turned rotor differ from the CPU mirror's");
}

/// A clean channel of the given harmonics (amplitude, phase) and its sampled signal of `m`
/// samples per revolution over `revs` revolutions.
fn channel(h: &[(f64, f64)], m: usize, revs: usize) -> (ChannelHarmonics, Vec<f64>) {
    let sig: Vec<f64> = (0..m * revs)
        .map(|n| {
            let th = std::f64::consts::TAU * n as f64 / m as f64;
            h.iter().enumerate().map(|(k, (a, p))| if k == 0 { *a } else { a * (k as f64 * th + p).cos() }).sum()
        })
        .collect();
    let harm: Vec<Harmonic> = h.iter().enumerate().map(|(k, &(a, p))| Harmonic { order: k, amplitude: a, phase: p }).collect();
    let ptp = sig.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) - sig.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    (ChannelHarmonics { name: "amb0_y".into(), harmonics: harm, peak_to_peak: ptp, orbit: Vec::new() }, sig)
}

struct Stats {
    mean: f64,
    var: f64,
}

fn stats(x: &[f64]) -> Stats {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    Stats { mean, var: x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) }
}

#[test]
fn the_sensor_route_is_statistically_sampling_a_noisy_quantized_signal() {
    // 1X of 1 µm, 2X absent (the noise floor), 3X of 0.05 µm at phase 1 rad, a 20 µm offset; an
    // eddy-current probe's noise with the quantizer dithered (σ = Δ). Route A: the sensor model
    // (analytic harmonics). Route B: per sample, x_n = s_n + σ e_n rounded to Δ, then the DFT
    // (`spectrum::harmonics`, the full order's). 10 000 records each: the standard error of a
    // variance is √(2/n) = 1.4 %, of a mean 1 % of the spread, so 5 % is a 3.5σ test.
    let (m, revs, n) = (64usize, 4usize, 10_000u64);
    let h = [(2e-5, 0.0), (1e-6, 0.3), (0.0, 0.0), (5e-8, 1.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
    let (ch, sig) = channel(&h, m, revs);
    let s = SensorSpec { noise_rms: 3e-8, resolution: 3e-8, gain_std: 0.0, offset_std: 0.0 };
    let (mut ra, mut rb) = (vec![Vec::new(); 7], vec![Vec::new(); 7]);
    let split = |v: &mut [Vec<f64>], hs: &[Harmonic]| {
        for (j, k) in [1usize, 2, 3].iter().enumerate() {
            let z = hs[*k];
            v[2 * j].push(z.amplitude * z.phase.cos());
            v[2 * j + 1].push(z.amplitude * z.phase.sin());
        }
        v[6].push(hs[2].amplitude);
    };
    for id in 0..n {
        let a = measure(&ch, &s, 11, id, 5, m, revs);
        split(&mut ra, &a.harmonics);
        let noisy: Vec<f64> = sig
            .iter()
            .enumerate()
            .map(|(i, x)| ((x + s.noise_rms * normal(99, id, 5, 1 << 30 | i as u64)) / s.resolution).round() * s.resolution)
            .collect();
        split(&mut rb, &harmonics(&noisy, revs, 8));
    }
    let sd = effective_rms(&s) * (2.0 / (m * revs) as f64).sqrt();
    let names = ["1X re", "1X im", "2X re", "2X im", "3X re", "3X im", "2X amplitude"];
    for i in 0..7 {
        let (a, b) = (stats(&ra[i]), stats(&rb[i]));
        assert!((a.mean - b.mean).abs() <= 0.05 * sd, "{}: mean {} vs {} (sd {sd})", names[i], a.mean, b.mean);
        assert!((a.var / b.var - 1.0).abs() <= 0.05, "{}: variance {} vs {}", names[i], a.var, b.var);
        if i < 6 {
            // Both against the analytic variance 2σ_eff²/N.
            assert!((a.var / (sd * sd) - 1.0).abs() <= 0.05, "{}: variance {} vs 2 s^2/N {}", names[i], a.var, sd * sd);
        }
    }
    // The absent 2X's amplitude: Rician at ν = 0 with mean σ_eff √(π/N), the documented floor.
    let floor = noise_floor(&s, m * revs);
    assert!((stats(&ra[6]).mean / floor - 1.0).abs() <= 0.05, "floor {} vs {floor}", stats(&ra[6]).mean);
    // Gain and offset per record: the 0X of record i is (1 + g) m + o + noise.
    let s2 = SensorSpec { noise_rms: 3e-8, resolution: 0.0, gain_std: 0.02, offset_std: 5e-6 };
    let zx: Vec<f64> = (0..n).map(|id| measure(&ch, &s2, 3, id, 1, m, revs).harmonics[0].amplitude).collect();
    let want = (0.02f64 * 2e-5).powi(2) + (5e-6f64).powi(2) + 9e-16 / (m * revs) as f64;
    let st = stats(&zx);
    assert!((st.mean - 2e-5).abs() <= 0.05 * want.sqrt(), "0X mean {}", st.mean);
    assert!((st.var / want - 1.0).abs() <= 0.05, "0X variance {} vs {want}", st.var);
}

#[test]
fn peak_to_peak_and_orbits_are_measured_sample_by_sample() {
    // A clean 1 µm 1X: the measured peak-to-peak grows by the noise's extremes (≈ 2σ√(2 ln M)
    // for M samples when the noise dominates the curvature near the peaks, less here) and never
    // shrinks on average; orbit samples carry the same sample noise (variance σ² + Δ²/12).
    let (m, revs) = (256usize, 4usize);
    let h = [(0.0, 0.0), (1e-6, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
    let (mut ch, _) = channel(&h, m, revs);
    ch.orbit = (0..64).map(|j| 1e-6 * (std::f64::consts::TAU * j as f64 / 64.0).cos()).collect();
    let s = SensorSpec { noise_rms: 1e-7, resolution: 3e-8, gain_std: 0.0, offset_std: 0.0 };
    let (mut ptp, mut orbit_err) = (Vec::new(), Vec::new());
    for id in 0..2000 {
        let out = measure(&ch, &s, 5, id, 4, m, revs);
        ptp.push(out.peak_to_peak - ch.peak_to_peak);
        orbit_err.extend(out.orbit.iter().zip(&ch.orbit).map(|(a, b)| a - b));
    }
    let growth = stats(&ptp).mean;
    assert!(growth > 0.5 * s.noise_rms && growth < 2.0 * s.noise_rms * (2.0 * (m as f64).ln()).sqrt(), "ptp growth {growth}");
    let v = stats(&orbit_err).var;
    let want = effective_rms(&s).powi(2);
    assert!((v / want - 1.0).abs() < 0.05, "orbit sample variance {v} vs {want}");
}

fn sensor_sweep(count: usize, seed: u64, sensor_seed: u64, healthy_only: bool) -> serde_json::Value {
    let classes = if healthy_only {
        serde_json::json!({"healthy": 1.0})
    } else {
        serde_json::json!({"healthy": 0.25, "one_crack": 0.25, "two_cracks": 0.5})
    };
    serde_json::json!({
        "name": "measured", "model": "default",
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 8, "record_revs": 2, "orbit_points": 8},
        "sensors": {"seed": sensor_seed, "clean_columns": true},
        "splits": {"train": 0.6, "validation": 0.2, "test": 0.2},
        "sample": {
            "method": "random", "count": count, "seed": seed, "classes": classes,
            "params": {
                "crack_angle_deg": [{"uniform": [0.0, 360.0]}, {"uniform": [0.0, 360.0]}],
                "a_over_d": [{"uniform": [0.05, 0.3]}, {"uniform": [0.05, 0.3]}],
                "crack_element": [{"integers": [8, 12]}, {"integers": [30, 40]}],
                "eccentricity_angle_deg": [{"uniform": [0.0, 360.0]}, {"uniform": [0.0, 360.0]}],
                "speed_rad_s": {"uniform": [17.0, 20.0]},
                "gravity_scale": {"choice": [0.8, 1.0]}
            }
        }
    })
}

#[test]
fn measured_records_are_seeded_floored_split_and_summarized() {
    let dir = scratch("records");
    let f = write(&dir, "a.json", &sensor_sweep(24, 7, 1, false));
    let (a, b) = (dir.join("a.jsonl"), dir.join("b.jsonl"));
    run(&[f.as_os_str(), "--backend".as_ref(), "cpu".as_ref(), "--out".as_ref(), a.as_os_str()]);
    // Same seed: byte-identical, also as two shards merged.
    run(&[f.as_os_str(), "--backend".as_ref(), "cpu".as_ref(), "--out".as_ref(), b.as_os_str(), "--chunk-points".as_ref(), "5".as_ref()]);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "chunking changed a measured record");
    let sh = dir.join("s.jsonl");
    for k in ["0/2", "1/2"] {
        run(&[f.as_os_str(), "--backend".as_ref(), "cpu".as_ref(), "--out".as_ref(), sh.as_os_str(), "--shard".as_ref(), k.as_ref()]);
    }
    let merged = dir.join("m.jsonl");
    let out = bin()
        .args(["merge", "--out"])
        .arg(&merged)
        .arg(dir.join("s-00000-of-00002.jsonl"))
        .arg(dir.join("s-00001-of-00002.jsonl"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&merged).unwrap(), "shards + merge changed a record or a split");
    let man = |p: &Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let (ma, mm) = (man(&dir.join("a.jsonl.manifest.json")), man(&dir.join("m.jsonl.manifest.json")));
    assert_eq!(ma["labels"], mm["labels"], "merged label summary differs from the unsharded one");
    let recs = records(&a);
    // Another sensor seed: other noise on the same clean values.
    let f2 = write(&dir, "c.json", &sensor_sweep(24, 7, 2, false));
    let c = dir.join("c.jsonl");
    run(&[f2.as_os_str(), "--backend".as_ref(), "cpu".as_ref(), "--out".as_ref(), c.as_os_str()]);
    let other = records(&c);
    for (x, y) in recs.iter().zip(&other) {
        assert_eq!(x["clean_amb0_y_amp"], y["clean_amb0_y_amp"]);
        assert_ne!(x["amb0_y_amp"], y["amb0_y_amp"]);
    }
    // The label summary is what the records hold.
    let labels = &ma["labels"];
    for class in ["healthy", "one_crack", "two_cracks"] {
        let n = recs.iter().filter(|r| r["class"] == class).count();
        assert_eq!(labels["classes"][class], n as u64, "{class}");
    }
    for split in ["train", "validation", "test"] {
        let n = recs.iter().filter(|r| r["split"] == split).count();
        assert_eq!(labels["splits"][split], n as u64, "{split}");
    }
    let range = |name: &str, f: &dyn Fn(&serde_json::Value) -> Option<f64>| {
        let v: Vec<f64> = recs.iter().filter_map(f).collect();
        let r = &labels["ranges"][name];
        assert_eq!(r[0].as_f64().unwrap(), v.iter().copied().fold(f64::INFINITY, f64::min), "{name} min");
        assert_eq!(r[1].as_f64().unwrap(), v.iter().copied().fold(f64::NEG_INFINITY, f64::max), "{name} max");
    };
    range("deepest_a_over_d", &|r| r["deepest_a_over_d"].as_f64());
    range("speed_rad_s", &|r| r["speed_rad_s"].as_f64());
    range("crack_angle_rad[0]", &|r| (r["n_cracks"].as_u64().unwrap() >= 1).then(|| r["crack_angle_rad"][0].as_f64().unwrap()));
    range("crack_element[1]", &|r| (r["n_cracks"].as_u64().unwrap() >= 2).then(|| r["crack_element"][1].as_f64().unwrap()));
    for r in &recs {
        // Targets: the class of n_cracks, the deepest crack's a/D.
        let n = r["n_cracks"].as_u64().unwrap() as usize;
        assert_eq!(r["class"], ["healthy", "one_crack", "two_cracks"][n]);
        let deepest = floats(&r["crack_a_over_d"]).into_iter().fold(0.0, f64::max);
        assert_eq!(r["deepest_a_over_d"].as_f64().unwrap(), deepest);
        // Speed snapped to 17 (1.01)^j; CR2's angle sampled on its own (no ψ in the file).
        let j = (r["speed_rad_s"].as_f64().unwrap() / 17.0).ln() / 1.01f64.ln();
        assert!((j - j.round()).abs() < 1e-9, "speed {} off the basis grid", r["speed_rad_s"]);
        assert!([0.8, 1.0].contains(&r["gravity_scale"].as_f64().unwrap()));
    }
    let speeds: std::collections::BTreeSet<u64> = recs.iter().map(|r| r["speed_rad_s"].as_f64().unwrap().to_bits()).collect();
    assert!(speeds.len() <= 13, "{} bases for a 17..20 rad/s range at 1 %", speeds.len());
    let angles: Vec<f64> = recs.iter().filter(|r| r["n_cracks"] != 0).map(|r| r["crack_angle_rad"][0].as_f64().unwrap()).collect();
    assert!(angles.iter().any(|a| *a > 3.0) && angles.iter().any(|a| *a < 3.0), "CR1 angle not varied: {angles:?}");
}

#[test]
fn healthy_records_show_the_documented_noise_floor() {
    // At these speeds (17…20 rad/s) a healthy rotor's clean AMB 2X and 3X are far below the
    // floor (asserted: under 1e-3 of it; at monte-carlo.json's 500…1000 rad/s they are larger,
    // docs/DATASETS.md § Noise floor); measured, their mean over records is the Rician floor
    // σ_eff √(π/N) of the probe (N = steps per revolution × recorded revolutions). 64 records: the mean of a Rayleigh amplitude has a 6.5 % standard error, so
    // 25 % is a 4σ test.
    let dir = scratch("floor");
    let f = write(&dir, "h.json", &sensor_sweep(64, 3, 4, true));
    let out = dir.join("h.jsonl");
    run(&[f.as_os_str(), "--backend".as_ref(), "cpu".as_ref(), "--out".as_ref(), out.as_os_str()]);
    let recs = records(&out);
    let probe = rotorsweep::sensor::PROBE_DEFAULT;
    let floor = noise_floor(&probe, 256 * 2);
    for k in [2usize, 3] {
        for ch in ["amb0_y", "amb0_z", "amb1_y", "amb1_z"] {
            let clean: f64 = recs.iter().map(|r| r[format!("clean_{ch}_amp")][k].as_f64().unwrap()).fold(0.0, f64::max);
            assert!(clean < 1e-3 * floor, "{ch} {k}X clean {clean} is not far below the floor {floor}");
            let mean = recs.iter().map(|r| r[format!("{ch}_amp")][k].as_f64().unwrap()).sum::<f64>() / recs.len() as f64;
            assert!((mean / floor - 1.0).abs() < 0.25, "{ch} {k}X: mean {mean} vs the floor {floor}");
        }
    }
}

/// The channel columns of a manifest (`{ch}_amp`, `_phase`, `_ptp`, `_orbit`), in order, each
/// checked against the project's rule (issue 40): a column whose description says its values are
/// clean simulator values is named `clean_…`, every `clean_` column says so, and every other
/// channel column is measured by a sensor of the sweep's `sensors` section (its description
/// names it). No other column is clean or named `clean_`.
fn honest_channel_columns(man: &serde_json::Value) -> Vec<String> {
    let mut names = Vec::new();
    for c in man["columns"].as_array().unwrap() {
        let (name, d) = (c["name"].as_str().unwrap(), c["description"].as_str().unwrap());
        let clean = d.contains("clean simulator value");
        if ["_amp", "_phase", "_ptp", "_orbit"].iter().any(|s| name.ends_with(s)) {
            assert_eq!(name.starts_with("clean_"), clean, "{name}: {d}");
            assert!(clean || d.contains("; measured (sensors."), "{name} is neither measured nor clean: {d}");
            names.push(name.to_string());
        } else {
            assert!(!clean && !name.starts_with("clean_"), "{name}: {d}");
        }
    }
    names
}

/// The channel columns of channel prefixes `prefixes`, in order (orbits of the lateral channels:
/// `node_y`, `node_z`, `amb{a}_y`, `amb{a}_z`, with or without `clean_`).
fn feature_columns(prefixes: &[String]) -> Vec<String> {
    let mut v = Vec::new();
    for p in prefixes {
        v.extend(["amp", "phase", "ptp"].map(|s| format!("{p}_{s}")));
        let ch = p.trim_start_matches("clean_");
        if !ch.contains("current") && (ch.ends_with("_y") || ch.ends_with("_z")) {
            v.push(format!("{p}_orbit"));
        }
    }
    v
}

#[test]
fn clean_simulator_values_are_written_only_under_clean_names() {
    // Issue 40: the default torsion sensor is clean (no torsional-vibration sensor is modelled),
    // and its clean simulator value was written as `node_torsion_*` among the measured columns,
    // where alone it tells healthy from cracked rotors. A clean channel is now written only as
    // `clean_{ch}_*`, in its place; a measured one keeps its plain name, and with
    // `clean_columns` its clean copy follows the measured block (a clean channel not twice).
    let dir = scratch("honest");
    let base = serde_json::json!({
        "name": "honest", "model": "default",
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 3, "record_revs": 1, "orbit_points": 8},
        "grid": {"psi_deg": [0.0, 180.0]}
    });
    let case = |tag: &str, sensors: Option<serde_json::Value>, format: &str| -> (Vec<String>, Vec<serde_json::Value>) {
        let mut s = base.clone();
        if let Some(x) = sensors {
            s["sensors"] = x;
        }
        let f = write(&dir, &format!("{tag}.json"), &s);
        let out = dir.join(format!("{tag}.{format}"));
        run(&[f.as_os_str(), "--backend".as_ref(), "cpu".as_ref(), "--out".as_ref(), out.as_os_str()]);
        let man = manifest(&dir.join(format!("{tag}.{format}.manifest.json")));
        let names = honest_channel_columns(&man);
        let all: Vec<&str> = man["columns"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
        if format == "parquet" {
            // The Parquet writer names its fields as the manifest does.
            let (_, _, schema) = crate::parquet::read(&out);
            assert_eq!(schema.fields().iter().map(|f| f.name().as_str()).collect::<Vec<_>>(), all);
            return (names, Vec::new());
        }
        let text = std::fs::read_to_string(&out).unwrap();
        for l in text.lines() {
            crate::dataset::check_schema(l, man["columns"].as_array().unwrap());
            // The line's keys in the manifest's order.
            let mut at = 0;
            for n in &all {
                let key = format!("\"{n}\":");
                at += l[at..].find(&key).unwrap_or_else(|| panic!("{tag}: {n} missing or out of order")) + key.len();
            }
        }
        (names, records(&out))
    };
    let channels = rotorsweep::channels::channel_columns(2);
    let measured: Vec<String> = channels.iter().filter(|c| *c != "node_torsion").cloned().collect();
    let clean = |c: &String| format!("clean_{c}");
    let default_prefixes: Vec<String> = channels.iter().map(|c| if c == "node_torsion" { clean(c) } else { c.clone() }).collect();
    // The default sensors: every channel measured but the torsion, clean in its place.
    let (names, sensed) = case("default", Some(serde_json::json!({})), "jsonl");
    assert_eq!(names, feature_columns(&default_prefixes));
    // No sensors section: every channel clean, in the same order.
    let (names, bare) = case("bare", None, "jsonl");
    assert_eq!(names, feature_columns(&channels.iter().map(clean).collect::<Vec<_>>()));
    // With clean copies: the default block, then the copies of the measured channels only.
    let (names, copies) = case("copies", Some(serde_json::json!({"clean_columns": true})), "jsonl");
    let with_copies: Vec<String> = default_prefixes.iter().cloned().chain(measured.iter().map(clean)).collect();
    assert_eq!(names, feature_columns(&with_copies));
    assert_eq!(names.iter().filter(|n| *n == "clean_node_torsion_amp").count(), 1, "a clean channel twice");
    // The values behind the names: the clean torsion is the same in all three runs, and a clean
    // copy is the clean value of the run without sensors (the measured value is not).
    for ((s, b), c) in sensed.iter().zip(&bare).zip(&copies) {
        for k in ["clean_node_torsion_amp", "clean_node_torsion_phase"] {
            assert_eq!((&s[k], &c[k]), (&b[k], &b[k]), "{k}");
        }
        assert_eq!(c["clean_amb0_y_amp"], b["clean_amb0_y_amp"]);
        assert_ne!(c["amb0_y_amp"], b["clean_amb0_y_amp"]);
    }
    // Parquet, from the same schema.
    case("default-pq", Some(serde_json::json!({})), "parquet");
}

//! Sweep files and `run`: every file in `sweeps/` parses, validates and expands; bad sweep files
//! are refused with the field named, exit code 2 and no output; `run` on `sweeps/smoke.json` end
//! to end on the CPU backend (and on the GPU where there is one), identical on either backend to
//! the same points run one by one through `simulate --reduced` (same kernel, same records).

use crate::common::{bin, scratch, sweeps_dir};
use rotorsweep::sweep::Sweep;
use std::path::Path;

#[test]
fn every_sweep_file_parses_validates_and_expands() {
    let mut n = 0;
    for e in std::fs::read_dir(sweeps_dir()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.extension().is_none_or(|x| x != "json") || name.ends_with("_rig.json") {
            continue; // default_rig.json, free_rig.json: model files
        }
        let s = Sweep::from_file(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!s.is_empty(), "{name}");
        // Every point's rotor is valid, and ids are unique parameter sets.
        let mut seen = std::collections::HashSet::new();
        for id in 0..s.len() {
            let pr = s.params(id);
            s.full_rotor_of(&pr).unwrap_or_else(|e| panic!("{name} point {id}: {e}"));
            assert!(seen.insert(format!("{pr:?}")), "{name}: point {id} repeats {pr:?}");
        }
        n += 1;
    }
    assert!(n >= 2, "smoke.json and paper-psi.json at least");
    let paper = Sweep::from_file(&sweeps_dir().join("paper-psi.json")).unwrap();
    assert_eq!(paper.len(), 36, "psi 0..350 by 10");
    assert_eq!(paper.params(35).psi_deg, Some(350.0));
}

#[test]
fn bad_sweep_files_are_refused_with_the_field_named() {
    let dir = scratch("bad");
    let good: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(sweeps_dir().join("smoke.json")).unwrap()).unwrap();
    let cases: Vec<(&str, serde_json::Value, &str)> = vec![
        ("unknown field", serde_json::json!({"grid": {"psi_deg": [0.0], "bogus": 1}}), "bogus"),
        ("wrong type", serde_json::json!({"run": {"steps_per_rev": "many"}}), "run.steps_per_rev"),
        ("depth too deep", serde_json::json!({"grid": {"depth_m": [[0.05], [0.01]]}}), "grid.depth_m[0][0]"),
        ("zero depth", serde_json::json!({"grid": {"depth_m": [[0.01], [0.0]]}}), "grid.depth_m[1][0]"),
        ("negative gain", serde_json::json!({"grid": {"p_scale": [-1.0]}}), "grid.p_scale[0]"),
        ("negative speed", serde_json::json!({"grid": {"speed_rad_s": {"from": -5.0, "to": 10.0, "count": 3}}}), "grid.speed_rad_s[0]"),
        ("empty axis", serde_json::json!({"grid": {"psi_deg": []}}), "grid.psi_deg"),
        ("range without step", serde_json::json!({"grid": {"psi_deg": {"from": 0.0, "to": 10.0}}}), "grid.psi_deg"),
        ("axes per crack", serde_json::json!({"grid": {"depth_m": [[0.01]]}}), "grid.depth_m"),
        ("record revs", serde_json::json!({"run": {"record_revs": 3}}), "run.record_revs"),
        ("orbit points", serde_json::json!({"run": {"orbit_points": 12}}), "run.orbit_points"),
        ("orbit points too many", serde_json::json!({"run": {"orbit_points": 128}}), "run.orbit_points"),
        ("periodic starts", serde_json::json!({"run": {"periodic_starts": 65}}), "run.periodic_starts"),
        ("model override", serde_json::json!({"overrides": {"speed": -1.0}}), "speed"),
        ("missing model", serde_json::json!({"model": "nowhere.json"}), "model"),
    ];
    for (what, patch, field) in cases {
        let mut v = good.clone();
        for (k, x) in patch.as_object().unwrap() {
            match (v.get_mut(k), x) {
                (Some(serde_json::Value::Object(t)), serde_json::Value::Object(p)) => {
                    for (a, b) in p {
                        t.insert(a.clone(), b.clone());
                    }
                }
                _ => {
                    v[k] = x.clone();
                }
            }
        }
        let path = dir.join("bad.json");
        std::fs::write(&path, v.to_string()).unwrap();
        let out_file = dir.join("out.json");
        let out = bin().args(["run", "--backend", "cpu", "--out"]).arg(&out_file).arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(field), "{what}: the error must name `{field}`: {err}");
        assert!(!out_file.exists(), "{what}: no output file on bad input");
    }
    let out = bin().args(["run", "--backend", "cpu", "/nonexistent/sweep.json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

fn run_smoke(backend: &str, precision: &str, dir: &Path) -> serde_json::Value {
    let out_file = dir.join(format!("smoke-{backend}-{precision}.json"));
    let out = bin()
        .args(["run", "--backend", backend, "--precision", precision, "--out"])
        .arg(&out_file)
        .arg(sweeps_dir().join("smoke.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{backend}: {}", String::from_utf8_lossy(&out.stderr));
    let names: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    assert!(!names.iter().any(|n| n.contains("partial")), "no temporary file left: {names:?}");
    serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap()
}

fn check_smoke(v: &serde_json::Value, backend: &str, precision: &str) {
    let h = &v["header"];
    assert_eq!(h["schema_version"], 4);
    assert_eq!(h["backend"], backend);
    assert_eq!(h["precision"], precision);
    assert_eq!(h["points"], 8);
    assert!(h["sweep_hash"].as_str().unwrap().starts_with("fnv1a64:"));
    assert_eq!(h["status_counts"]["ok"], 8, "{}", h["status_counts"]);
    let recs = v["records"].as_array().unwrap();
    assert_eq!(recs.len(), 8);
    for (i, r) in recs.iter().enumerate() {
        assert_eq!(r["id"], i);
        assert_eq!(r["status"], "ok");
        let pos = r["positions"].as_array().unwrap();
        assert_eq!(pos.len(), 3, "D2, MB1, MB2");
        assert_eq!(pos[0]["horizontal"].as_array().unwrap().len(), 9, "0X..8X");
        // Gravity is carried vertically: each AMB's static (0X) control current is vertical
        // (−0.02 A at MB1, 0.63 A at MB2 on the default rig), the horizontal one ~0.
        for p in &pos[1..] {
            let (v0, h0) = (
                p["control_current"]["vertical"][0]["amplitude"].as_f64().unwrap(),
                p["control_current"]["horizontal"][0]["amplitude"].as_f64().unwrap(),
            );
            assert!(v0.abs() > 1e-3 && v0.abs() > 1e6 * h0.abs(), "point {i} {}: static currents v {v0} h {h0}", p["name"]);
        }
    }
    // Row-major, ψ fastest: ψ, then CR1's depth, then the P gain scale.
    assert_eq!(recs[1]["params"]["psi_deg"], 180.0);
    assert_eq!(recs[2]["params"]["cracks"][0]["depth_m"], 0.0264);
    assert_eq!(recs[4]["params"]["p_scale"], 1.1);
}

#[test]
fn run_smoke_on_the_cpu_backend_matches_simulate_reduced() {
    let dir = scratch("cpu");
    let v = run_smoke("cpu", "f32", &dir);
    check_smoke(&v, "cpu", "f32");
    // `auto` is the CPU backend (even with lavapipe present): the same records.
    let auto = run_smoke("auto", "f32", &dir);
    assert_eq!(auto["header"]["backend"], "cpu");
    assert_eq!(auto["records"], v["records"]);
    // Points 0 and 1 (ψ 0° and 180°, nominal gains) through `simulate --reduced --precision f32`
    // with the sweep's run settings: the same kernel on the same buffers, so the same record to
    // the bit (the values themselves are checked against the full order in tests/reduced.rs).
    for (id, psi) in [(0, "0"), (1, "180")] {
        let out = bin()
            .args([
                "simulate",
                "--reduced",
                "--precision",
                "f32",
                "--json",
                "--psi",
                psi,
                "--steps-per-rev",
                "256",
                "--tolerance",
                "1e-4",
                "--record-revs",
                "2",
                "--max-revs",
                "200",
                "--orbit",
            ])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let mut r = v["records"][id]["positions"].clone();
        // The sweep's 16-sample orbits are every 4th of simulate's 64 (smoke.json: orbit_points 16).
        for (pr, ps) in r.as_array_mut().unwrap().iter_mut().zip(s["positions"].as_array_mut().unwrap()) {
            for ax in ["y", "z"] {
                let every4: Vec<serde_json::Value> = ps["orbit"][ax].as_array().unwrap().iter().step_by(4).cloned().collect();
                assert_eq!(pr["orbit"][ax].as_array().unwrap(), &every4, "point {id} {} orbit {ax}", ps["name"]);
            }
            pr.as_object_mut().unwrap().remove("orbit");
            ps.as_object_mut().unwrap().remove("orbit");
        }
        assert_eq!(r, s["positions"], "sweep point {id} vs simulate --reduced");
        assert_eq!(v["records"][id]["revs_to_steady"], s["revs_to_steady"]);
    }
}

#[test]
fn wgsl_kernel_refuses_unless_asked_for() {
    if crate::common::skip::gpu() {
        return;
    }
    // A wrong result must never look right: the WGSL kernel (the path of adapters that cannot
    // load SPIR-V as it is; forced here with ROTORSWEEP_GPU_SHADER=wgsl) lets the driver contract
    // float operations and is not validated, so `--backend gpu` refuses it (exit 1, nothing
    // written) unless ROTORSWEEP_GPU_EXPERIMENTAL=1. A bad value of the variable is exit 2.
    let dir = scratch("refuse");
    let out_file = dir.join("out.json");
    let run = |shader: &str| {
        bin()
            .env_remove("ROTORSWEEP_GPU_EXPERIMENTAL")
            .env("ROTORSWEEP_GPU_SHADER", shader)
            .args(["run", "--backend", "gpu", "--out"])
            .arg(&out_file)
            .arg(sweeps_dir().join("smoke.json"))
            .output()
            .unwrap()
    };
    let out = run("wgsl");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("not validated") && err.contains("--backend cpu"), "{err}");
    assert!(!out_file.exists());
    let out = run("bogus");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("ROTORSWEEP_GPU_SHADER") && err.contains("exact or wgsl"), "{err}");
    assert!(!out_file.exists());
}

/// Relative deviation of 1X and 2X of the lateral displacement channels (`node_y`, `node_z`,
/// `amb*_y`, `amb*_z`) of two JSON Lines records (largest), with the reduced-model criterion's
/// floor: a harmonic below 5 % of its channel's 1X relative to 1X.
fn worst_1x_2x(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    let mut w: f64 = 0.0;
    for (key, vb) in b.as_object().unwrap() {
        let lateral = key.ends_with("_y_amp") || key.ends_with("_z_amp");
        if !lateral || key.contains("current") {
            continue;
        }
        let amp = |v: &serde_json::Value, k: usize| v[k].as_f64().unwrap();
        let one = amp(vb, 1);
        for k in [1, 2] {
            let (x, y) = (amp(&a[key], k), amp(vb, k));
            let denom = if y < 0.05 * one { one } else { y };
            w = w.max((x - y).abs() / denom);
        }
    }
    w
}

/// `run sweeps/smoke.json --format jsonl` on a backend and precision: the record lines and the
/// manifest.
fn smoke_jsonl(backend: &str, precision: &str, dir: &Path) -> (Vec<String>, serde_json::Value) {
    let out_file = dir.join(format!("smoke-{backend}-{precision}.jsonl"));
    let out = bin()
        .args(["run", "--backend", backend, "--precision", precision, "--format", "jsonl", "--out"])
        .arg(&out_file)
        .arg(sweeps_dir().join("smoke.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{backend} {precision}: {}", String::from_utf8_lossy(&out.stderr));
    let man = dir.join(format!("smoke-{backend}-{precision}.jsonl.manifest.json"));
    let man: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(man).unwrap()).unwrap();
    (std::fs::read_to_string(&out_file).unwrap().lines().map(String::from).collect(), man)
}

#[test]
fn run_smoke_on_the_gpu_backend_matches_the_cpu_backend() {
    if crate::common::skip::gpu() {
        return;
    }
    // `run sweeps/smoke.json --backend gpu --format jsonl` end to end (8 points over ψ, CR1
    // depth and P gain, to steady state, with 16-sample orbits), f32 and f64: on a CPU adapter
    // running the exact-float SPIR-V (lavapipe) the dataset's record lines are the CPU backend's
    // byte for byte (same kernel, same operations, same rounding); on hardware 1X and 2X within
    // 1e-4 of them. Either way 1X and 2X of the lateral channels within 1e-3 of the CPU f64
    // reduced model (the f32 mirror's bound against f64, tests/reduced.rs).
    let dir = scratch("gpu");
    let (g, gm) = smoke_jsonl("gpu", "f32", &dir);
    let (c, _) = smoke_jsonl("cpu", "f32", &dir);
    let (f, _) = smoke_jsonl("cpu", "f64", &dir);
    // The f64 kernel where the adapter has SHADER_F64 (lavapipe has): the same steady states,
    // byte-identical to the CPU f64 backend on lavapipe, 1X/2X within 1e-3 of it elsewhere.
    let f64_adapter = bin().args(["adapters", "--json"]).output().unwrap();
    let adapters: serde_json::Value = serde_json::from_slice(&f64_adapter.stdout).unwrap();
    let has_f64 = adapters.as_array().unwrap().iter().any(|a| a["chosen"] == true && a["f64"] == true);
    let g64 = has_f64.then(|| smoke_jsonl("gpu", "f64", &dir).0);
    assert_eq!(gm["backend"], "gpu");
    assert_eq!(gm["precision"], "f32");
    assert_eq!(gm["status_counts"]["ok"], 8, "{}", gm["status_counts"]);
    assert!(gm["gpu_s"].as_f64().is_some_and(|t| t > 0.0) || gm["gpu_s"].is_null(), "{}", gm["gpu_s"]);
    let adapter = gm["adapter"].as_str().unwrap().to_string();
    let exact = adapter.contains(", Cpu,") && adapter.contains("Vulkan");
    eprintln!("smoke on {adapter}: bit-exact comparison {exact}, GPU time {} s, wall {} s", gm["gpu_s"], gm["wall_s"]);
    assert_eq!((g.len(), c.len(), f.len()), (8, 8, 8));
    for i in 0..8 {
        let (rg, rc, rf): (serde_json::Value, serde_json::Value, serde_json::Value) =
            (serde_json::from_str(&g[i]).unwrap(), serde_json::from_str(&c[i]).unwrap(), serde_json::from_str(&f[i]).unwrap());
        assert_eq!(rg["status"], "ok", "point {i}");
        if exact {
            assert_eq!(g[i], c[i], "point {i}: GPU record differs from the CPU backend's");
        } else {
            let w = worst_1x_2x(&rg, &rc);
            assert!(w <= 1e-4, "point {i}: GPU vs CPU f32 1X/2X off by {w:.2e}");
        }
        let w = worst_1x_2x(&rg, &rf);
        assert!(w <= 1e-3, "point {i}: GPU f32 vs CPU f64 1X/2X off by {w:.2e} (tolerance 1e-3)");
        if let Some(g64) = &g64 {
            if exact {
                assert_eq!(g64[i], f[i], "point {i}: GPU f64 record differs from the CPU f64 backend's");
            } else {
                let w = worst_1x_2x(&serde_json::from_str(&g64[i]).unwrap(), &rf);
                assert!(w <= 1e-3, "point {i}: GPU f64 vs CPU f64 1X/2X off by {w:.2e} (tolerance 1e-3)");
            }
        }
    }
    if g64.is_none() {
        eprintln!("{adapter} has no SHADER_F64: the f64 kernel is not checked here");
    }
}

#[test]
fn adapters_lists_as_json() {
    let out = bin().args(["adapters", "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for a in v.as_array().unwrap() {
        for k in ["name", "backend", "device_type", "f64", "max_storage_buffer_binding_size", "chosen"] {
            assert!(!a[k].is_null(), "adapter lacks {k}: {a}");
        }
    }
}

#[test]
fn cpu_ensemble_results_do_not_depend_on_ensemble_chunk_or_threads() {
    // Six points of paper-psi (ψ 0°…50°), f32 and f64: as one ensemble (chunk 4096, the global
    // rayon pool), each alone (chunk 333, one thread) and through the single-run driver: the same
    // state to the last bit.
    use rotorsweep::reduced::ensemble::Ensemble;
    use rotorsweep::reduced::prepare::CaseOptions;
    use rotorsweep::sweep::run::{basis_at, case_options};
    let s = Sweep::from_file(&sweeps_dir().join("paper-psi.json")).unwrap();
    let ids: Vec<usize> = (0..6).collect();
    let basis = basis_at(&s, s.rotor.spec.speed, 1.0).unwrap();
    let rotors: Vec<_> = ids.iter().map(|&i| s.rotor_of(&s.params(i)).unwrap()).collect();
    let mut base = case_options(&s);
    base.max_revs = 12; // a bounded transient: the comparison is of states, not of steady results
    let opts: Vec<CaseOptions> = vec![base.clone(); ids.len()];
    fn check<T: rotorsweep::reduced::kernel::Real>(
        basis: &rotorsweep::reduced::Basis,
        rotors: &[rotorsweep::model::Rotor],
        opts: &[CaseOptions],
    ) where
        rotorsweep::reduced::kernel::State<T>: bytemuck::Pod,
    {
        let mut all = Ensemble::<T>::new(basis, rotors, opts).unwrap();
        all.advance_cpu(4096);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        for i in 0..rotors.len() {
            let mut one = Ensemble::<T>::new(basis, &rotors[i..i + 1], &opts[i..i + 1]).unwrap();
            pool.install(|| one.advance_cpu(333));
            assert!(
                bytemuck::bytes_of(&one.state[0]) == bytemuck::bytes_of(&all.state[i]),
                "{}: point {i} alone differs from the ensemble",
                T::NAME
            );
            assert_eq!(bytemuck::bytes_of(&one.state_ints[0]), bytemuck::bytes_of(&all.state_ints[i]));
        }
    }
    check::<f32>(&basis, &rotors, &opts);
    check::<f64>(&basis, &rotors, &opts);
}

#[test]
fn run_periodic_starts_zero_turns_the_restarts_off() {
    // `run.periodic_starts`: 0 integrates the smoke points plainly (the slow torsion and axial
    // support modes decay by 0.79 and 0.31 per revolution: ≈ 30 revolutions at tolerance 1e-4),
    // the default 4 restarts them on their periodic orbit (5 revolutions, docs/REDUCED.md §4).
    // Both reach the same steady state: every channel's 1X agrees to 1e-3 (the tolerance is 1e-4
    // of the peak-to-peak per revolution).
    let dir = scratch("periodic_starts");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(sweeps_dir().join("smoke.json")).unwrap()).unwrap();
    v["run"]["periodic_starts"] = serde_json::json!(0);
    let plain = dir.join("plain.json");
    std::fs::write(&plain, v.to_string()).unwrap();
    let run = |sweep: &Path, out: &Path| -> Vec<serde_json::Value> {
        let o = bin().args(["run", "--backend", "cpu", "--format", "jsonl", "--quiet", "--out"]).arg(out).arg(sweep).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
    };
    let a = run(&plain, &dir.join("plain.jsonl"));
    let b = run(&sweeps_dir().join("smoke.json"), &dir.join("restarted.jsonl"));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x["status"].as_str(), y["status"].as_str()), (Some("ok"), Some("ok")));
        let (rx, ry) = (x["revs_to_steady"].as_u64().unwrap(), y["revs_to_steady"].as_u64().unwrap());
        assert!(rx >= 20 && ry <= 8, "revolutions: plain {rx}, restarted {ry}");
        // smoke.json has no sensors section: every channel is clean, named `clean_{ch}`.
        for ch in ["node_y", "node_z", "node_axial", "node_torsion"] {
            let key = format!("{}_amp", rotorsweep::dataset::columns::channel_name(ch, true));
            let (p, q) = (x[&key][1].as_f64().unwrap(), y[&key][1].as_f64().unwrap());
            assert!((p - q).abs() <= 1e-3 * p.abs(), "{ch} 1X: plain {p:e}, restarted {q:e}");
        }
    }
}

//! Hostile input: every refusal is exit code 2 with the field named, nothing panics, runs out of
//! memory or runs without bound, and a result that is wrong is flagged (exit code 3), never
//! printed as if measured. One regression test per item of issue 8, then generated tests over
//! hundreds of mutated model files and CLI values.

use crate::common::{bin, rotorsweep_bin, scratch, sweeps_dir};
use rotorsweep::model::{Rotor, DEFAULT_RIG_JSON};
use serde_json::Value;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Run the binary with a 4 GiB address-space limit and a wall-clock limit (killed beyond it).
fn run_bounded(args: &[String], limit: Duration) -> Output {
    let mut cmd = Command::new("sh");
    cmd.arg("-c").arg("ulimit -v 4194304; exec \"$0\" \"$@\"").arg(rotorsweep_bin()).args(args);
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!("ran past {limit:?}: rotorsweep {}\n{}", args.join(" "), String::from_utf8_lossy(&out.stderr));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn rig() -> Value {
    serde_json::from_str(DEFAULT_RIG_JSON).unwrap()
}

/// Write a model and run `modes` on it; returns (exit code, stderr).
fn modes_on(v: &Value, tag: &str) -> (i32, String) {
    let dir = scratch(tag);
    let path = dir.join("model.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let out = run_bounded(&["modes".into(), "--model".into(), path.display().to_string()], Duration::from_secs(120));
    let _ = std::fs::remove_dir_all(&dir);
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn refused(args: &[&str]) -> String {
    let out = run_bounded(&args.iter().map(|s| s.to_string()).collect::<Vec<_>>(), Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "rotorsweep {}: {err}", args.join(" "));
    assert!(out.stdout.is_empty(), "no output on refusal");
    err
}

#[test]
fn extreme_sections_are_refused_not_panics() {
    // Issue 8: EI overflowed and the 2x2 inverse panicked ("positive definite").
    for (flag, v) in [("--diameter", "1e100"), ("--diameter", "1e200"), ("--diameter", "inf"), ("--youngs-modulus", "1e300")] {
        let err = refused(&["crack-table", "--depth-ratio", "0.2", flag, v]);
        assert!(err.contains(flag) && err.contains("finite and in"), "{err}");
    }
    let err = refused(&["crack-flex", "--depth-ratio", "0.2", "--diameter", "-1"]);
    assert!(err.contains("--diameter") && err.contains("= -1"), "negative values reach the range check: {err}");
    let err = refused(&["modes", "--speed", "1e300"]);
    assert!(err.contains("--speed") && err.contains("100000"), "{err}");
    let err = refused(&["modes", "--campbell", "0:1e300:3"]);
    assert!(err.contains("--campbell"), "{err}");
    let err = refused(&["simulate", "--psi", "1e300"]);
    assert!(err.contains("--psi") && err.contains("3600"), "{err}");
    let err = refused(&["crack-table", "--depth-ratio", "0.2", "--step", "1e-9"]);
    assert!(err.contains("--step") && err.contains("0.1"), "{err}");
}

#[test]
fn sizes_are_bounded_before_allocation() {
    let mut v = rig();
    v["shaft"] = serde_json::json!([{ "elements": 10000, "element_length": 0.0001, "diameter": 0.05 }]);
    let (code, err) = modes_on(&v, "big");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("shaft[0].elements") && err.contains("200"), "{err}");
    // The bound is on the total, not per section.
    let mut v = rig();
    v["shaft"] = serde_json::json!([
        { "elements": 150, "element_length": 0.001, "diameter": 0.05 },
        { "elements": 150, "element_length": 0.001, "diameter": 0.05 }
    ]);
    let (code, err) = modes_on(&v, "big2");
    assert_eq!(code, 2);
    assert!(err.contains("shaft[1].elements") && err.contains("150 before"), "{err}");
    // 65536 x 64 samples of 330 DOFs would be 11 GB.
    let err = refused(&["simulate", "--steps-per-rev", "65536", "--record-revs", "64"]);
    assert!(err.contains("--steps-per-rev x --record-revs") && err.contains("GB"), "{err}");
    let err = refused(&["simulate", "--steps-per-rev", "65536", "--max-revs", "100000"]);
    assert!(err.contains("--max-revs"), "{err}");
    let err = refused(&["simulate", "--steps-per-rev", "500"]);
    assert!(err.contains("--steps-per-rev") && err.contains("power of two"), "flag names, not internal names: {err}");
    let err = refused(&["simulate", "--hht-alpha", "-0.5"]);
    assert!(err.contains("--hht-alpha"), "{err}");
}

#[test]
fn degenerate_rotors_are_refused_with_the_field() {
    // No bearings at all: the rotor used to fall to -4.5e59 m with `diverged: false`.
    let mut v = rig();
    v["ambs"] = serde_json::json!([]);
    let (code, err) = modes_on(&v, "nobearing");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("ambs, linear_bearings") && err.contains("two different nodes"), "{err}");
    // One linear bearing is not enough either (the rotor tilts about it).
    let mut v = rig();
    v["ambs"] = serde_json::json!([]);
    v["linear_bearings"] = serde_json::json!([{ "node": 6, "k_yy": 1e7, "k_zz": 1e7 }]);
    assert_eq!(modes_on(&v, "onebearing").0, 2);
    // Two AMBs on one node: statics reported a journal at -1.7e52 m.
    let mut v = rig();
    v["ambs"][1]["node"] = v["ambs"][0]["node"].clone();
    let (code, err) = modes_on(&v, "twoamb");
    assert_eq!(code, 2);
    assert!(err.contains("ambs[1].node") && err.contains("already carries ambs[0]"), "{err}");
    // Two cracks in one element diverged.
    let mut v = rig();
    v["cracks"][1]["element"] = v["cracks"][0]["element"].clone();
    let (code, err) = modes_on(&v, "twocrack");
    assert_eq!(code, 2);
    assert!(err.contains("cracks[1].element") && err.contains("(1-based)"), "{err}");
    // Physically impossible rotors: exit 2 and the field, not exit 1 "numerical failure".
    for (ptr, val, field) in [
        ("/material/youngs_modulus", 1e300, "material.youngs_modulus"),
        ("/shaft/0/diameter", 1e-300, "shaft[0].diameter"),
        ("/torsional_supports/0/stiffness", 0.5, "torsional_supports"),
        ("/axial_supports/0/stiffness", 0.5, "axial_supports"),
    ] {
        let mut v = rig();
        *v.pointer_mut(ptr).unwrap() = val.into();
        let (code, err) = modes_on(&v, "impossible");
        assert_eq!(code, 2, "{field}: {err}");
        assert!(err.contains(field), "{field}: {err}");
    }
    // A disc of 1e300 kg blames the disc, in a short message (it blamed ambs[0] with 300 digits).
    let mut v = rig();
    v["discs"][0]["mass"] = 1e300.into();
    let (code, err) = modes_on(&v, "heavy");
    assert_eq!(code, 2);
    assert!(err.contains("discs[0].mass") && err.len() < 200, "{err}");
    // A heavy but allowed disc: the bearing that cannot carry it is named, numbers kept short.
    let mut v = rig();
    v["discs"][0]["mass"] = 1e5.into();
    let (code, err) = modes_on(&v, "heavy2");
    assert_eq!(code, 2);
    assert!(err.contains("ambs[0]") && err.contains("discs[].mass") && err.len() < 400, "{err}");
}

#[test]
fn parse_errors_name_the_json_path() {
    let mut v = rig();
    v["ambs"][0]["backup_clearance"] = Value::Null;
    let (code, err) = modes_on(&v, "null");
    assert_eq!(code, 2);
    assert!(err.contains("`ambs[0].backup_clearance`") && err.contains("expected f64"), "{err}");
    let mut v = rig();
    v["cracks"][1]["depht"] = 0.01.into();
    let (code, err) = modes_on(&v, "unknown");
    assert_eq!(code, 2);
    assert!(err.contains("cracks[1]") && err.contains("depht"), "{err}");
}

#[test]
fn a_diverged_run_is_flagged_never_zeros() {
    // 0.1 m of eccentricity on D2 throws the journal into the magnet within a revolution.
    let dir = scratch("diverge");
    let mut v = rig();
    v["discs"][1]["eccentricity"] = 0.1.into();
    let path = dir.join("model.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let p = path.display().to_string();
    let out = bin().args(["simulate", "--model", &p, "--steps-per-rev", "64", "--max-revs", "3", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(3), "a flagged result exits 3");
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["status"], "diverged");
    assert_eq!(j["stats"]["diverged"], true);
    assert!(j["stats"]["failure"].as_str().unwrap().contains("magnet"), "{}", j["stats"]);
    assert_eq!(j["positions"].as_array().unwrap().len(), 0, "no harmonics of a stopped run");
    assert!(String::from_utf8_lossy(&out.stderr).contains("status diverged"));
    let out = bin().args(["simulate", "--model", &p, "--steps-per-rev", "64", "--max-revs", "3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(3));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("DIVERGED") && !text.contains("0.000e0"), "{text}");
    // Too few revolutions to settle: not steady, flagged, harmonics kept with a warning.
    let out = bin().args(["simulate", "--steps-per-rev", "64", "--max-revs", "2", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(3));
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["status"], "not_steady");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unstable_operating_points_are_reported() {
    // Internal (material) damping destabilizes forward whirl above the first forward critical
    // speed once it outweighs the AMB damping: at 10 000 rad/s the default rig has a forward mode
    // with ζ ≈ −0.027, which `modes` used to list silently.
    let out = bin().args(["modes", "--speed", "10000", "--json"]).output().unwrap();
    assert!(out.status.success());
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["stability"]["stable"], false);
    let u = &j["stability"]["unstable_modes"][0];
    assert_eq!(u["kind"], "forward_whirl");
    assert!(u["damping_ratio"].as_f64().unwrap() < 0.0);
    let out = bin().args(["modes", "--speed", "10000"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("UNSTABLE"));
    let out = bin().args(["modes", "--json"]).output().unwrap();
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["stability"]["stable"], true, "the seed paper's 18.1 rad/s is stable");
    // The onset in a Campbell range: stable just below it, unstable just above (library check).
    let r = Rotor::default_rig();
    let rep = rotorsweep::modal::analyze(&r, 0.0, 4, Some(&[0.0, 5000.0, 10000.0])).unwrap();
    let w = rep.instability_onset_rad_s.unwrap().expect("an onset below 10000 rad/s");
    assert!(w > 0.0 && w < 10000.0, "onset {w}");
    assert!(rotorsweep::modal::analyze(&r, 0.99 * w, 4, None).unwrap().stability.stable);
    assert!(!rotorsweep::modal::analyze(&r, 1.01 * w, 4, None).unwrap().stability.stable);
}

#[test]
fn paper_output_folder_is_checked_before_computing() {
    let dir = scratch("paperout");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let t0 = Instant::now();
    let err = refused(&["paper", "--out", &file.display().to_string()]);
    assert!(err.contains("--out") && err.contains("existing file"), "{err}");
    let full = dir.join("full");
    std::fs::create_dir_all(&full).unwrap();
    std::fs::write(full.join("mine.txt"), "user data").unwrap();
    let err = refused(&["paper", "--out", &full.display().to_string()]);
    assert!(err.contains("not empty") && err.contains("--force"), "{err}");
    // Refused before the four simulations (each takes seconds): well under their time.
    assert!(t0.elapsed() < Duration::from_secs(5), "checked before computing");
    assert!(full.join("mine.txt").exists(), "a refused target is untouched");
    let leftovers: Vec<_> =
        std::fs::read_dir(&dir).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with('.')).collect();
    assert!(leftovers.is_empty(), "no staging folder left behind");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn probed_edge_inputs_are_refused_by_field() {
    // Found by a hostile-input probe of the CLI (session of 2026-12-16).
    let dir = scratch("probe");
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    // A second document after the first was silently ignored (it could be the invalid one).
    let two = write("two.json", format!("{DEFAULT_RIG_JSON}\n{{\"name\": 1}}"));
    let err = refused(&["modes", "--model", &two]);
    assert!(err.contains("after the end of the JSON document"), "{err}");
    // Unbounded reads.
    let err = refused(&["modes", "--model", "/dev/zero"]);
    assert!(err.contains("/dev/zero") && err.contains("MiB"), "{err}");
    // Values that passed the ranges but broke the engine (exit 1) or printed NaN in messages.
    for (ptr, val, field) in [
        ("/ambs/0/p_gain", serde_json::json!(4000.0000001), "ambs[0].p_gain"),
        ("/ambs/0/turns", serde_json::json!(1e-200), "ambs[0].turns"),
        ("/ambs/0/nominal_gap", serde_json::json!(1e-300), "ambs[0].nominal_gap"),
        ("/ambs/1/name", serde_json::json!("MB1"), "ambs[1].name"),
        ("/cracks/0/name", serde_json::json!(""), "cracks[0].name"),
        ("/name", serde_json::json!("rig\u{1b}[2J"), "name"),
    ] {
        let mut v = rig();
        *v.pointer_mut(ptr).unwrap() = val;
        let (code, err) = modes_on(&v, "edge");
        assert_eq!(code, 2, "{field}: {err}");
        assert!(err.contains(&format!("`{field}`")) && !err.contains("NaN") && !err.contains('\u{1b}'), "{field}: {err}");
    }
    let mut v = rig();
    v["linear_bearings"] =
        serde_json::json!([{ "node": 6, "k_yy": 1e-300, "k_zz": 1e-300 }, { "node": 34, "k_yy": 1e-300, "k_zz": 1e-300 }]);
    v["ambs"] = serde_json::json!([]);
    let (code, err) = modes_on(&v, "weak");
    assert_eq!(code, 2, "near-zero bearings do not count as supports: {err}");
    let mut v = rig();
    let c = v["cracks"][0].clone();
    v["cracks"] = (1..=9)
        .map(|e| {
            let mut c = c.clone();
            c["element"] = (e + 6).into();
            c["name"] = format!("C{e}").into();
            c
        })
        .collect();
    let (code, err) = modes_on(&v, "manycracks");
    assert_eq!(code, 2);
    assert!(err.contains("`cracks`") && err.contains("at most 8"), "{err}");
    let mut v = rig();
    v["speed"] = 1e-300.into();
    let slow = write("slow.json", v.to_string());
    let err = refused(&["simulate", "--model", &slow]);
    assert!(err.contains("`speed`") && err.contains("0.1 rad/s"), "{err}");
    let mut v = rig();
    v["cracks"] = serde_json::json!([]);
    let nocrack = write("nocrack.json", v.to_string());
    let err = refused(&["paper", "--model", &nocrack, "--out", &dir.join("p").display().to_string()]);
    assert!(err.contains("`cracks`") && !err.contains("--psi"), "{err}");
    let err = refused(&["modes", "--campbell", "-5:10:2"]);
    assert!(err.contains("--campbell") && err.contains("FROM"), "negative FROM reaches the range check: {err}");
    let err = refused(&["modes", "--campbell", "0:400:10000"]);
    assert!(err.contains("500"), "{err}");
    let err = refused(&["modes", "--model", "/nonexistent/m.json"]);
    assert_eq!(err.matches("os error").count(), 1, "the OS message once: {err}");
    // A model without cracks has no ψ: the key is absent, not null; spaces in --depths are fine.
    let out = bin().args(["simulate", "--model", &nocrack, "--steps-per-rev", "64", "--max-revs", "1", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(3), "1 revolution is not steady");
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j.get("psi_deg").is_none());
    assert_no_null(&j, "", &[]);
    let out =
        bin().args(["simulate", "--depths", " 0.01 , 0.012 ", "--steps-per-rev", "64", "--max-revs", "1", "--json"]).output().unwrap();
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["depths_m"], serde_json::json!([0.01, 0.012]));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// Generated inputs.

/// xorshift64*: a fixed, dependency-free stream, so every failure reproduces from its index.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Every JSON pointer to a leaf (number, string, bool, null) of `v`.
fn leaves(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m.iter().for_each(|(k, c)| leaves(c, format!("{at}/{k}"), out)),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| leaves(c, format!("{at}/{i}"), out)),
        _ => out.push(at),
    }
}

fn hostile(rng: &mut Rng, old: &Value) -> Value {
    let x = old.as_f64().unwrap_or(1.0);
    let pool: [Value; 18] = [
        0.into(),
        (-1).into(),
        1e300.into(),
        (-1e300).into(),
        1e-300.into(),
        (x * 10.0).into(),
        (x * 0.1).into(),
        (x * 1e6).into(),
        (x * 1e-6).into(),
        (-x).into(),
        u64::MAX.into(),
        (x + 1.0).into(),
        (x * 3.0).into(),
        Value::Null,
        "1.0".into(),
        true.into(),
        serde_json::json!([]),
        serde_json::json!({}),
    ];
    pool[rng.below(pool.len())].clone()
}

/// One mutation of the default rig: a leaf replaced, a key removed, an unknown key added, or an
/// array entry duplicated.
fn mutate(rng: &mut Rng) -> Value {
    let mut v = rig();
    for _ in 0..1 + rng.below(3) {
        let mut ls = Vec::new();
        leaves(&v, String::new(), &mut ls);
        let ptr = ls[rng.below(ls.len())].clone();
        let (parent, key) = ptr.rsplit_once('/').unwrap();
        match rng.below(10) {
            0 => {
                if let Some(Value::Object(m)) = v.pointer_mut(parent) {
                    m.remove(key);
                }
            }
            1 => {
                if let Some(Value::Object(m)) = v.pointer_mut(parent) {
                    m.insert("unexpected".into(), 1.into());
                }
            }
            2 => {
                let arr = ["/ambs", "/discs", "/cracks", "/shaft", "/axial_supports"][rng.below(5)];
                if let Some(Value::Array(a)) = v.pointer_mut(arr) {
                    if let Some(first) = a.first().cloned() {
                        a.push(first);
                    }
                }
            }
            _ => {
                let old = v.pointer(&ptr).unwrap().clone();
                *v.pointer_mut(&ptr).unwrap() = hostile(rng, &old);
            }
        }
    }
    v
}

/// No non-finite number survives into output: JSON null only where a field is optional.
fn assert_no_null(v: &Value, at: &str, allowed: &[&str]) {
    match v {
        Value::Null => assert!(allowed.iter().any(|k| at.ends_with(k)), "null (a NaN?) at {at}"),
        Value::Object(m) => m.iter().for_each(|(k, c)| assert_no_null(c, &format!("{at}/{k}"), allowed)),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| assert_no_null(c, &format!("{at}/{i}"), allowed)),
        _ => {}
    }
}

#[test]
fn mutated_model_files_are_accepted_or_refused_by_field() {
    // 400 mutations through the library's parse–validate–statics path (what every command runs
    // first), then `modes` end to end on 12 of the accepted ones.
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut accepted, mut refused) = (Vec::new(), 0);
    for case in 0..400 {
        let v = mutate(&mut rng);
        let text = v.to_string();
        let r = std::panic::catch_unwind(|| -> rotorsweep::Result<()> {
            let rotor = Rotor::from_json(&text, "mutated")?;
            let asm = rotorsweep::model::assembly::Assembly::new(&rotor);
            let st = rotorsweep::model::statics::equilibrium(&rotor, &asm)?;
            assert!(st.q.iter().all(|x| x.is_finite()), "case {case}: non-finite statics");
            Ok(())
        });
        match r {
            Err(_) => panic!("case {case} panicked: {text}"),
            Ok(Ok(())) => accepted.push(v),
            Ok(Err(e)) => {
                assert!(e.is_input_error(), "case {case}: not an input error: {e}\n{text}");
                let msg = e.to_string();
                assert!(msg.contains('`') || msg.contains("expected") || msg.contains("missing"), "case {case}: no field named: {msg}");
                refused += 1;
            }
        }
    }
    assert!(refused > 100 && accepted.len() > 20, "the generator exercises both sides: {refused} refused, {} accepted", accepted.len());
    // `modes` time grows steeply with the mesh (5 s at 54 elements): end to end only on meshes
    // near the rig's size.
    let elements = |v: &Value| v["shaft"].as_array().unwrap().iter().map(|s| s["elements"].as_u64().unwrap()).sum::<u64>();
    for (i, v) in accepted.iter().filter(|v| **v != rig() && elements(v) <= 60).take(12).enumerate() {
        let dir = scratch(&format!("mut{i}"));
        let path = dir.join("model.json");
        std::fs::write(&path, v.to_string()).unwrap();
        let out = run_bounded(
            &["modes".into(), "--count".into(), "4".into(), "--json".into(), "--model".into(), path.display().to_string()],
            Duration::from_secs(120),
        );
        let code = out.status.code();
        assert!(matches!(code, Some(0) | Some(2)), "exit {code:?}: {}", String::from_utf8_lossy(&out.stderr));
        if code == Some(0) {
            let j: Value = serde_json::from_slice(&out.stdout).unwrap();
            assert_no_null(&j, "", &[]);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn generated_cli_values_exit_0_or_2_with_the_flag_named() {
    let values =
        ["0", "-0", "-1", "1e-300", "1e300", "inf", "-inf", "nan", "NaN", "abc", "", "0.3", "1", "0.5", "2", "1e9", "-0.2", "1e-3"];
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let flags: [(&str, &[&str]); 2] = [
        (
            "crack-flex",
            &["--depth-ratio", "--diameter", "--youngs-modulus", "--poisson-ratio", "--kappa", "--mode3-factor", "--c44-factor"],
        ),
        ("crack-table", &["--depth-ratio", "--diameter", "--youngs-modulus", "--poisson-ratio", "--element-length"]),
    ];
    let mut n_ok = 0;
    for case in 0..240 {
        let (cmd, fl) = flags[case % 2];
        let mut args: Vec<String> = vec![cmd.into(), "--json".into(), "--depth-ratio".into(), "0.25".into()];
        if cmd == "crack-table" {
            args.extend(["--step".into(), "45".into()]);
        }
        for _ in 0..1 + rng.below(2) {
            args.push(fl[rng.below(fl.len())].into());
            args.push(values[rng.below(values.len())].into());
        }
        if case % 7 == 0 {
            args.push("--open".into());
            args.push(["-1:0", "0.5:0.2", "-2:1", "a:b", "0:1:2", "-0.5:0.5"][rng.below(6)].into());
            if cmd == "crack-table" {
                args.truncate(args.len() - 2);
            }
        }
        let out = run_bounded(&args, Duration::from_secs(60));
        let err = String::from_utf8_lossy(&out.stderr);
        match out.status.code() {
            Some(0) => {
                n_ok += 1;
                let j: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"));
                assert_no_null(&j, "", &[]);
            }
            Some(2) => assert!(err.contains("--") && (err.contains('`') || err.contains('\'')), "{args:?}: refusal names no flag: {err}"),
            c => panic!("{args:?}: exit {c:?}: {err}"),
        }
    }
    assert!(n_ok > 20, "some generated values are valid: {n_ok}");
}

#[test]
fn a_sweep_point_stopped_at_the_magnet_names_its_touchdown_bearing() {
    // Issue 21: `"grid": {"eccentricity_m": [[0.1], [0.1]]}` gave a `diverged` record ("a journal
    // reached the magnet") with `touchdown: [false, false]`; the full order names MB2. The kernel
    // now flags the AMB whose journal is at the magnet: the record says `[false, true]`.
    let dir = scratch("ecc-sweep");
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(sweeps_dir().join("smoke.json")).unwrap()).unwrap();
    s["grid"] = serde_json::json!({"eccentricity_m": [[0.1], [0.1]]});
    let sweep = dir.join("ecc.json");
    std::fs::write(&sweep, s.to_string()).unwrap();
    let out_path = dir.join("ecc.jsonl");
    let out = run_bounded(
        &[
            "run".into(),
            sweep.display().to_string(),
            "--backend".into(),
            "cpu".into(),
            "--format".into(),
            "jsonl".into(),
            "--out".into(),
            out_path.display().to_string(),
        ],
        Duration::from_secs(120),
    );
    // Exit 0 or 3 (a flagged point): the exit rule for `run` is being settled in the same issue.
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&out_path).unwrap();
    let rec: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(rec["status"], "diverged", "{rec}");
    assert_eq!(rec["touchdown"], serde_json::json!([false, true]), "{rec}");
    let _ = std::fs::remove_dir_all(&dir);
}

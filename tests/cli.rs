//! The binary end to end: JSON output, exit code 2 and a named field on bad input.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsweep"))
}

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

    let dir = std::env::temp_dir().join(format!("rotorsweep-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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

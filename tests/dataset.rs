//! Sampled sweeps and datasets: the designs' defining properties (permutation, Latin strata,
//! Sobol' nets, primitive polynomials, the normal quantile), counter-based draws, class
//! proportions and crack-site labels; JSON Lines records against the manifest's schema; bad
//! sample sections and shards refused (field named, exit 2, no output); byte-identical records for
//! any chunk size, shard split and thread count; merge round trip and its refusals; SIGKILL then
//! `--resume`.

use crate::common::{bin, scratch, sweeps_dir, write};
use rotorsweep::draws::{
    normal_cdf, normal_quantile, owen_scramble, permute, sobol_bits, sobol_directions, Design, Distribution, Method, JOE_KUO, SOBOL_DIMS,
};
use rotorsweep::sweep::Sweep;
use std::path::Path;

/// A small sampled sweep that runs in well under a second per point: short transients (most
/// points end `not_steady`, which is what the record says), all three classes, every sampled
/// parameter.
fn tiny(count: usize, max_revs: usize) -> serde_json::Value {
    serde_json::json!({
        "name": "tiny",
        "model": "default",
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": max_revs, "record_revs": 1},
        "sample": {
            "method": "lhs", "count": count, "seed": 7,
            "classes": {"healthy": 0.25, "one_crack": 0.25, "two_cracks": 0.5},
            "params": {
                "psi_deg": {"uniform": [0.0, 360.0]},
                "a_over_d": [{"uniform": [0.05, 0.3]}, {"uniform": [0.05, 0.3]}],
                "crack_element": [{"integers": [8, 12]}, {"integers": [8, 12]}],
                "crack_position": [{"uniform": [0.0, 1.0]}, {"uniform": [0.0, 1.0]}],
                "eccentricity_m": [{"log_uniform": [2e-6, 2e-5]}, {"log_uniform": [2e-6, 2e-5]}],
                "eccentricity_angle_deg": [{"uniform": [0.0, 360.0]}, {"uniform": [0.0, 360.0]}],
                "p_scale": {"normal": {"mean": 1.0, "std": 0.1, "min": 0.7, "max": 1.3}},
                "d_scale": {"choice": [0.9, 1.0, 1.1]}
            }
        }
    })
}

fn run_ok(args: &[&str], envs: &[(&str, &str)]) {
    let mut c = bin();
    c.args(args).arg("-q");
    for (k, v) in envs {
        c.env(k, v);
    }
    let out = c.output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn kensler_permute_is_a_bijection() {
    for len in [1u32, 2, 3, 7, 64, 100, 1000, 4097] {
        for key in [0u32, 1, 0xdeadbeef, 12345] {
            let mut seen = vec![false; len as usize];
            for i in 0..len {
                let j = permute(i, len, key) as usize;
                assert!(j < len as usize && !seen[j], "len {len} key {key}: {i} -> {j} repeats");
                seen[j] = true;
            }
        }
    }
}

#[test]
fn latin_hypercube_has_one_sample_per_stratum() {
    // McKay et al. (1979): each of the n strata of every dimension holds exactly one sample.
    for n in [1u32, 5, 97, 512] {
        let d = Design::new(Method::Lhs, 42, n, 6);
        for dim in 0..6 {
            let mut cells: Vec<u32> = (0..n).map(|i| (d.unit(i, dim) * n as f64).floor() as u32).collect();
            cells.sort_unstable();
            assert_eq!(cells, (0..n).collect::<Vec<_>>(), "n {n} dim {dim}");
        }
    }
}

/// Primitive over GF(2): x has order 2^s − 1 modulo p(x) = x^s + a_1 x^{s−1} + … + a_{s−1} x + 1.
fn primitive(s: u32, a: u32) -> bool {
    let p: u32 = (1 << s) | (a << 1) | 1;
    let order = (1u32 << s) - 1;
    let mut x: u32 = 1;
    for k in 1..=order {
        x <<= 1;
        if x & (1 << s) != 0 {
            x ^= p;
        }
        if x == 1 {
            return k == order;
        }
    }
    false
}

#[test]
fn sobol_direction_numbers_are_valid_and_form_nets() {
    // Joe & Kuo's table: primitive polynomials, m_k odd and < 2^k (Bratley & Fox 1988, §2).
    for (d, (s, a, m)) in JOE_KUO.iter().enumerate() {
        assert!(primitive(*s, *a), "dimension {}: x^{s} with a = {a} is not primitive", d + 2);
        assert_eq!(m.len(), *s as usize);
        for (k, &mk) in m.iter().enumerate() {
            assert!(mk % 2 == 1 && mk < (1 << (k + 1)), "dimension {}: m_{} = {mk}", d + 2, k + 1);
        }
    }
    // The first points of dimensions 1 and 2 (direct, not Gray-code, order): 0, 1/2, 1/4, 3/4
    // and 0, 1/2, 3/4, 1/4 (Sobol' 1967; Bratley & Fox 1988, table 1).
    let (v0, v1) = (sobol_directions(0), sobol_directions(1));
    let f = |b: u32| b as f64 / 4294967296.0;
    assert_eq!((0..4).map(|i| f(sobol_bits(i, &v0))).collect::<Vec<_>>(), vec![0.0, 0.5, 0.25, 0.75]);
    assert_eq!((0..4).map(|i| f(sobol_bits(i, &v1))).collect::<Vec<_>>(), vec![0.0, 0.5, 0.75, 0.25]);
    // 2^m points: every dimension is stratified into 2^m cells, and dimensions 1–2 form a
    // (0, m, 2)-net (every elementary box of area 2^-m holds one point), unscrambled and with
    // Owen scrambling (which preserves nets, Owen 1995).
    let m = 8u32;
    let n = 1u32 << m;
    for seed in [None, Some(99u64)] {
        let pts: Vec<Vec<f64>> = match seed {
            None => (0..n).map(|i| (0..SOBOL_DIMS).map(|d| f(sobol_bits(i, &sobol_directions(d)))).collect()).collect(),
            Some(s) => {
                let d = Design::new(Method::Sobol, s, n, SOBOL_DIMS);
                (0..n).map(|i| (0..SOBOL_DIMS).map(|k| d.unit(i, k)).collect()).collect()
            }
        };
        for d in 0..SOBOL_DIMS {
            let mut cells: Vec<u32> = pts.iter().map(|p| (p[d] * n as f64).floor() as u32).collect();
            cells.sort_unstable();
            assert_eq!(cells, (0..n).collect::<Vec<_>>(), "seed {seed:?} dimension {d}");
        }
        for a in 0..=m {
            let mut boxes: Vec<u32> = pts
                .iter()
                .map(|p| (((p[0] * (1u32 << a) as f64).floor() as u32) << (m - a)) | (p[1] * (1u32 << (m - a)) as f64).floor() as u32)
                .collect();
            boxes.sort_unstable();
            boxes.dedup();
            assert_eq!(boxes.len(), n as usize, "seed {seed:?}: boxes 2^-{a} x 2^-{}", m - a);
        }
    }
    // Owen scrambling is a bijection on 32-bit values of a block: the 256 first indices map
    // onto 256 distinct values.
    let mut v: Vec<u32> = (0..256u32).map(|i| owen_scramble(i, 7)).collect();
    v.sort_unstable();
    v.dedup();
    assert_eq!(v.len(), 256);
}

#[test]
fn distributions_map_the_unit_interval_as_stated() {
    // Φ⁻¹(0.975) = 1.959963984540054, Φ⁻¹(0.5) = 0, Φ(1) = 0.8413447460685429 (Abramowitz &
    // Stegun table 26.1); Acklam's quantile 1.2e-9 relative, the erfc fit 1.2e-7.
    assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 3e-9);
    assert!(normal_quantile(0.5).abs() < 1e-12);
    assert!((normal_quantile(1e-6) + 4.753424308822899).abs() < 1e-7);
    assert!((normal_cdf(1.0) - 0.8413447460685429).abs() < 2e-7);
    let lu = Distribution::LogUniform([1e-6, 1e-4]);
    assert!((lu.at(0.5) - 1e-5).abs() < 1e-18, "log-uniform median sqrt(ab)");
    let n = Distribution::Normal { mean: 1.0, std: 0.1, min: 0.7, max: 1.3 };
    assert!((n.at(0.5) - 1.0).abs() < 1e-9, "symmetric truncation keeps the median at the mean");
    // Truncated at ±3σ (Φ(−3) = 0.0013498980316301): u = (Φ(1) − Φ(−3)) / (1 − 2 Φ(−3)) is x = μ + σ.
    assert!((n.at((0.8413447460685429 - 0.0013498980316301) / (1.0 - 2.0 * 0.0013498980316301)) - 1.1).abs() < 1e-5);
    let i = Distribution::Integers([3, 5]);
    assert_eq!([0.0, 0.33, 0.34, 0.67, 0.999].map(|u| i.at(u)), [3.0, 3.0, 4.0, 5.0, 5.0]);
    assert_eq!(Distribution::Choice(vec![0.9, 1.1]).at(0.75), 1.1);
}

#[test]
fn sampled_sweeps_label_classes_and_crack_sites() {
    let dir = scratch("labels");
    let mut v = tiny(200, 6);
    v["sample"]["classes"] = serde_json::json!({"healthy": 0.2, "one_crack": 0.3, "two_cracks": 0.5});
    let s = Sweep::from_file(&write(&dir, "s.json", &v)).unwrap();
    assert_eq!(s.len(), 200);
    let mut counts = [0usize; 3];
    for id in 0..s.len() {
        let p = s.params(id);
        assert_eq!(p, s.params(id), "a pure function of (seed, id)");
        counts[p.n_cracks] += 1;
        assert_eq!(p.cracks.len(), p.n_cracks);
        assert_eq!(p.psi_deg.is_some(), p.n_cracks == 2);
        for c in &p.cracks {
            assert!((8..=12).contains(&c.element), "{c:?}");
            assert!((0.05..=0.3).contains(&c.a_over_d), "{c:?}");
            // The default rig's elements are 0.02 m: z = 0.02 (e − 1) + position.
            assert!((c.z_m - (0.02 * (c.element - 1) as f64 + c.position_m)).abs() < 1e-12 && c.position_m <= 0.02);
        }
        if p.n_cracks == 2 {
            assert_ne!(p.cracks[0].element, p.cracks[1].element, "one crack per element");
            let psi = p.psi_deg.unwrap().to_radians();
            assert!((p.cracks[1].angle_rad - p.cracks[0].angle_rad - psi).abs() < 1e-12);
        }
        s.full_rotor_of(&p).unwrap_or_else(|e| panic!("point {id}: {e}"));
    }
    // The class is one LHS dimension: its proportions are met to one sample per stratum edge.
    assert!(counts[0].abs_diff(40) <= 1 && counts[1].abs_diff(60) <= 1 && counts[2].abs_diff(100) <= 1, "{counts:?}");
    // The other designs give valid points too; Sobol' with 2^m points stratifies the classes as
    // well (one dimension of a (0, m, 1)-net), random only on average.
    for method in ["random", "sobol"] {
        v["sample"]["method"] = serde_json::json!(method);
        v["sample"]["count"] = serde_json::json!(256);
        let s = Sweep::from_file(&write(&dir, "m.json", &v)).unwrap();
        let mut counts = [0usize; 3];
        for id in 0..s.len() {
            let p = s.params(id);
            counts[p.n_cracks] += 1;
            assert!((0.7..=1.3).contains(&p.p_scale) && [0.9, 1.0, 1.1].contains(&p.d_scale), "{method} {p:?}");
            s.full_rotor_of(&p).unwrap_or_else(|e| panic!("{method} point {id}: {e}"));
        }
        if method == "sobol" {
            assert!(counts[0].abs_diff(51) <= 1 && counts[1].abs_diff(77) <= 1, "{method}: {counts:?}");
        } else {
            assert!(counts.iter().all(|&c| c > 25), "{method}: {counts:?}");
        }
    }
}

#[test]
fn a_sweep_of_ten_million_points_runs_one_shard_without_expanding() {
    // Points are computed from their id alone, so one 10-point shard of a 10^7-point LHS design
    // runs in about the time of its 10 points (the design is never held in memory).
    let dir = scratch("huge");
    let sweep = write(&dir, "huge.json", &tiny(10_000_000, 4));
    let t0 = std::time::Instant::now();
    let out = dir.join("h.jsonl");
    let o = bin().args(["run", "--backend", "cpu", "-q", "--shard", "370370/1000000", "--out"]).arg(&out).arg(&sweep).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "--quiet: nothing on stderr");
    let text = std::fs::read_to_string(dir.join("h-0370370-of-1000000.jsonl")).unwrap();
    let ids: Vec<u64> = text.lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["id"].as_u64().unwrap()).collect();
    // ⌊K·n/N⌋ for K = 370370, 370371: 3703700..3703710.
    assert_eq!(ids, (3703700..3703710).collect::<Vec<u64>>());
    assert!(t0.elapsed().as_secs() < 60, "took {:?}", t0.elapsed());
}

/// The columns a flat record has, from the manifest, checked against one parsed line.
pub(crate) fn check_schema(line: &str, columns: &[serde_json::Value]) {
    let r: serde_json::Value = serde_json::from_str(line).unwrap();
    let o = r.as_object().unwrap();
    let names: Vec<&str> = columns.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(o.keys().map(String::as_str).collect::<Vec<_>>().len(), names.len(), "{line}");
    let diverged = r["status"] == "diverged";
    for c in columns {
        let (name, kind) = (c["name"].as_str().unwrap(), c["type"].as_str().unwrap());
        let v = &r[name];
        assert!(o.contains_key(name), "missing {name}");
        if diverged && (name.ends_with("_amp") || name.ends_with("_phase") || name.ends_with("_ptp") || name.ends_with("_orbit")) {
            assert!(v.is_null(), "{name}: a diverged record has null features");
            continue;
        }
        let elem_ok = |k: &str, x: &serde_json::Value| match k {
            "float" | "float32" => x.is_f64(), // written with a fraction or an exponent, never as an integer
            "int" => x.is_i64() || x.is_u64(),
            "bool" => x.is_boolean(),
            "string" => x.is_string(),
            _ => false,
        };
        if let Some(rest) = kind.strip_prefix("list<") {
            let (k, n) = rest.split_once(">[").unwrap();
            let n: usize = n.trim_end_matches(']').parse().unwrap();
            let a = v.as_array().unwrap_or_else(|| panic!("{name} must be a list: {v}"));
            assert_eq!(a.len(), n, "{name}: fixed length");
            assert!(a.iter().all(|x| elem_ok(k, x)), "{name}: {kind}: {v}");
        } else {
            assert!(elem_ok(kind, v), "{name}: {kind}: {v}");
        }
    }
}

#[test]
fn jsonl_records_are_identical_for_any_chunk_shard_and_thread_count() {
    let dir = scratch("determinism");
    let sweep = write(&dir, "tiny.json", &tiny(7, 6));
    let sw = sweep.to_str().unwrap();
    let p = |n: &str| dir.join(n).to_string_lossy().to_string();
    run_ok(&["run", sw, "--backend", "cpu", "--out", &p("all.jsonl")], &[]);
    run_ok(&["run", sw, "--backend", "cpu", "--out", &p("chunk1.jsonl"), "--chunk-points", "1"], &[("RAYON_NUM_THREADS", "1")]);
    run_ok(&["run", sw, "--backend", "cpu", "--out", &p("chunk3.jsonl"), "--chunk-points", "3"], &[]);
    std::fs::create_dir_all(dir.join("shards")).unwrap();
    let sh = |n: &str| dir.join("shards").join(n).to_string_lossy().to_string();
    run_ok(&["run", sw, "--backend", "cpu", "--out", &sh("part.jsonl"), "--shard", "0/3"], &[]);
    run_ok(&["run", sw, "--backend", "cpu", "--out", &sh("part.jsonl"), "--shard", "1/3"], &[("RAYON_NUM_THREADS", "1")]);
    // Shard 2 from Slurm's array variables (task ids 5..7 of an array started at 5).
    run_ok(
        &["run", sw, "--backend", "cpu", "--out", &sh("part.jsonl")],
        &[("SLURM_ARRAY_TASK_ID", "7"), ("SLURM_ARRAY_TASK_MIN", "5"), ("SLURM_ARRAY_TASK_COUNT", "3")],
    );
    let out = bin().args(["merge", &p("shards"), "--out", &p("merged.jsonl")]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let all = std::fs::read(p("all.jsonl")).unwrap();
    for other in ["chunk1.jsonl", "chunk3.jsonl", "merged.jsonl"] {
        assert!(std::fs::read(p(other)).unwrap() == all, "{other} differs from the single run");
    }
    // The manifest describes the file; every line follows its schema.
    let man: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("all.jsonl.manifest.json")).unwrap()).unwrap();
    let merged: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("merged.jsonl.manifest.json")).unwrap()).unwrap();
    for k in [
        "schema_version",
        "sweep_hash",
        "model_hash",
        "records",
        "points",
        "status_counts",
        "columns",
        "seed",
        "data_hash",
        "backend",
        "precision",
    ] {
        assert_eq!(man[k], merged[k], "manifest field {k}: merged vs single run");
    }
    assert_eq!(man["records"], 7);
    assert_eq!(man["seed"], 7);
    assert_eq!(man["method"], "lhs");
    let text = String::from_utf8(all).unwrap();
    let columns = man["columns"].as_array().unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7);
    let mut statuses = std::collections::BTreeMap::new();
    for (i, l) in lines.iter().enumerate() {
        check_schema(l, columns);
        let r: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(r["id"], i);
        *statuses.entry(r["status"].as_str().unwrap().to_string()).or_insert(0usize) += 1;
    }
    for (k, v) in man["status_counts"].as_object().unwrap() {
        assert_eq!(statuses.get(k).copied().unwrap_or(0), v.as_u64().unwrap() as usize, "status {k}");
    }
    // `points` writes the realised design: the records' parameter columns, line for line.
    let o = bin().args(["points", sw, "--out", &p("points.jsonl")]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pts = std::fs::read_to_string(p("points.jsonl")).unwrap();
    assert_eq!(pts.lines().count(), 7);
    for (pl, rl) in pts.lines().zip(&lines) {
        let (pv, rv): (serde_json::Value, serde_json::Value) = (serde_json::from_str(pl).unwrap(), serde_json::from_str(rl).unwrap());
        for (k, v) in pv.as_object().unwrap() {
            assert_eq!(&rv[k], v, "column {k}");
        }
        assert_eq!(pv.as_object().unwrap().len(), 19, "id, split + 17 parameter and target columns");
    }
    // No temporary or partial file left anywhere.
    for d in [dir.clone(), dir.join("shards")] {
        for e in std::fs::read_dir(d).unwrap() {
            let n = e.unwrap().file_name().to_string_lossy().to_string();
            assert!(!n.starts_with('.'), "left behind: {n}");
        }
    }
}

#[test]
fn merge_refuses_missing_duplicate_foreign_and_damaged_shards() {
    let dir = scratch("merge");
    let sweep = write(&dir, "tiny.json", &tiny(4, 4));
    let mut other = tiny(4, 4);
    other["sample"]["seed"] = serde_json::json!(8);
    let other = write(&dir, "other.json", &other);
    let d = |n: &str| dir.join(n).to_string_lossy().to_string();
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::create_dir_all(dir.join("b")).unwrap();
    for k in 0..2 {
        run_ok(&["run", sweep.to_str().unwrap(), "--backend", "cpu", "--out", &d("a/x.jsonl"), "--shard", &format!("{k}/2")], &[]);
    }
    run_ok(&["run", other.to_str().unwrap(), "--backend", "cpu", "--out", &d("b/x.jsonl"), "--shard", "1/2"], &[]);
    let merge = |inputs: &[String], out: &str| bin().arg("merge").args(inputs).args(["--out", out]).output().unwrap();
    let refused = |inputs: &[String], what: &str, needle: &str| {
        let o = merge(inputs, &d("m.jsonl"));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(needle), "{what}: `{needle}` in: {err}");
        assert!(!dir.join("m.jsonl").exists(), "{what}: no output");
    };
    let s0 = d("a/x-00000-of-00002.jsonl");
    let s1 = d("a/x-00001-of-00002.jsonl");
    refused(std::slice::from_ref(&s0), "missing shard", "shards missing: [1]");
    refused(&[s0.clone(), d("b/x-00001-of-00002.jsonl")], "foreign shard", "belongs to another run");
    std::fs::copy(d("a/x-00000-of-00002.jsonl.manifest.json"), d("b/copy.manifest.json")).unwrap();
    std::fs::copy(&s0, d("b/x-00000-of-00002.jsonl")).unwrap();
    refused(&[s0.clone(), s1.clone(), d("b/copy.manifest.json")], "duplicate shard", "given twice");
    // A truncated shard.
    let text = std::fs::read_to_string(&s1).unwrap();
    std::fs::write(&s1, &text[..text.len() / 2]).unwrap();
    refused(&[d("a")], "truncated shard", "data_hash");
    std::fs::write(&s1, text).unwrap();
    // --out must not be an input, nor a manifest.
    for bad_out in [d("a/x-00000-of-00002.jsonl.manifest.json"), s0.clone()] {
        let o = merge(&[d("a")], &bad_out);
        assert_eq!(o.status.code(), Some(2), "{bad_out}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
    }
    // A damaged manifest (shard index out of range) is refused, not a panic.
    let mpath = d("a/x-00001-of-00002.jsonl.manifest.json");
    let good_m = std::fs::read_to_string(&mpath).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&good_m).unwrap();
    m["shard"]["index"] = serde_json::json!(9);
    std::fs::write(&mpath, m.to_string()).unwrap();
    refused(&[d("a")], "damaged manifest", "damaged manifest");
    std::fs::write(&mpath, good_m).unwrap();
    let o = merge(&[d("a")], &d("m.jsonl"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn shards_cover_the_sweep_and_come_from_slurm_variables() {
    use rotorsweep::dataset::shard::{shard_path, Shard};
    // Disjoint, contiguous, covering, for any count (also more shards than points).
    for (len, n) in [(7usize, 3usize), (4, 8), (1000, 7), (1001, 64)] {
        let mut next = 0;
        for k in 0..n {
            let r = Shard::new(k, n, "t").unwrap().range(len);
            assert_eq!(r.start, next, "len {len} shard {k}/{n}");
            next = r.end;
        }
        assert_eq!(next, len);
    }
    let env = |vars: &'static [(&'static str, &'static str)]| move |k: &str| vars.iter().find(|(a, _)| *a == k).map(|(_, v)| v.to_string());
    assert_eq!(Shard::from_slurm(env(&[])).unwrap(), None);
    assert_eq!(
        Shard::from_slurm(env(&[("SLURM_ARRAY_TASK_ID", "7"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_MIN", "5")])).unwrap(),
        Some(Shard { index: 2, count: 3 })
    );
    // --array=0-10:5 → tasks 0, 5, 10.
    const STEPPED: &[(&str, &str)] =
        &[("SLURM_ARRAY_TASK_ID", "10"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_STEP", "5")];
    assert_eq!(Shard::from_slurm(env(STEPPED)).unwrap(), Some(Shard { index: 2, count: 3 }));
    assert!(Shard::from_slurm(env(&[("SLURM_ARRAY_TASK_ID", "3")])).is_err(), "an ID without a COUNT");
    assert!(Shard::from_slurm(env(&[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "3")])).is_err());
    // Names sort in shard order at any count.
    let p = Path::new("out/train.jsonl");
    assert_eq!(shard_path(p, Some(Shard { index: 3, count: 8 })), Path::new("out/train-00003-of-00008.jsonl"));
    assert_eq!(shard_path(p, Some(Shard { index: 99_999, count: 200_000 })), Path::new("out/train-099999-of-200000.jsonl"));
}

#[test]
fn bad_sample_sections_and_shards_are_refused_with_the_field_named() {
    let dir = scratch("bad");
    let cases: Vec<(&str, serde_json::Value, &str)> = vec![
        ("unknown field", serde_json::json!({"params": {"bogus": 1}}), "bogus"),
        ("wrong type", serde_json::json!({"count": "many"}), "sample.count"),
        ("zero count", serde_json::json!({"count": 0}), "sample.count"),
        (
            "depth <= 0",
            serde_json::json!({"params": {"a_over_d": [{"uniform": [0.0, 0.2]}, {"uniform": [0.1, 0.2]}]}}),
            "sample.params.a_over_d[0]",
        ),
        (
            "a/D > 0.5",
            serde_json::json!({"params": {"a_over_d": [{"uniform": [0.1, 0.2]}, {"uniform": [0.1, 0.6]}]}}),
            "sample.params.a_over_d[1]",
        ),
        (
            "depth_m too deep",
            serde_json::json!({"params": {"a_over_d": null, "depth_m": [{"uniform": [0.01, 0.05]}, {"uniform": [0.01, 0.02]}]}}),
            "sample.params.depth_m[0]",
        ),
        (
            "element out of range",
            serde_json::json!({"params": {"crack_element": [{"integers": [8, 99]}, {"integers": [8, 12]}]}}),
            "sample.params.crack_element[0]",
        ),
        (
            "element zero",
            serde_json::json!({"params": {"crack_element": [{"integers": [8, 12]}, {"integers": [0, 3]}]}}),
            "sample.params.crack_element[1]",
        ),
        (
            "element not integers",
            serde_json::json!({"params": {"crack_element": [{"uniform": [8.0, 12.0]}, {"integers": [8, 12]}]}}),
            "sample.params.crack_element[0]",
        ),
        (
            "shared element",
            serde_json::json!({"params": {"crack_element": [{"integers": [9, 9]}, {"integers": [9, 9]}]}}),
            "sample.params.crack_element[1]",
        ),
        ("negative gain", serde_json::json!({"params": {"p_scale": {"uniform": [-1.0, 1.0]}}}), "sample.params.p_scale"),
        ("negative speed", serde_json::json!({"params": {"speed_rad_s": {"uniform": [-5.0, 10.0]}}}), "sample.params.speed_rad_s"),
        ("empty choice", serde_json::json!({"params": {"d_scale": {"choice": []}}}), "sample.params.d_scale"),
        (
            "log-uniform from 0",
            serde_json::json!({"params": {"eccentricity_m": [{"log_uniform": [0.0, 1e-5]}, {"uniform": [0.0, 1e-5]}]}}),
            "sample.params.eccentricity_m[0]",
        ),
        (
            "one entry per disc",
            serde_json::json!({"params": {"eccentricity_m": [{"uniform": [0.0, 1e-5]}]}}),
            "sample.params.eccentricity_m",
        ),
        ("classes not summing to 1", serde_json::json!({"classes": {"healthy": 0.5, "one_crack": 0.3}}), "sample.classes"),
        ("negative class", serde_json::json!({"classes": {"healthy": -0.5, "one_crack": 1.5}}), "sample.classes.healthy"),
        ("unknown method", serde_json::json!({"method": "halton"}), "sample.method"),
    ];
    for (what, patch, field) in cases {
        let mut v = tiny(4, 4);
        for (k, x) in patch.as_object().unwrap() {
            match (v["sample"].get_mut(k), x) {
                (Some(serde_json::Value::Object(t)), serde_json::Value::Object(p)) => {
                    for (a, b) in p {
                        if b.is_null() {
                            t.remove(a);
                        } else {
                            t.insert(a.clone(), b.clone());
                        }
                    }
                }
                _ => v["sample"][k] = x.clone(),
            }
        }
        let path = write(&dir, "bad.json", &v);
        let out_file = dir.join("out.jsonl");
        let out = bin().args(["run", "--backend", "cpu", "--out"]).arg(&out_file).arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(field), "{what}: the error must name `{field}`: {err}");
        assert!(!out_file.exists() && !dir.join("out.jsonl.manifest.json").exists(), "{what}: no output file on bad input");
    }
    // Grid and sample together; shards out of range; bad Slurm variables.
    let mut both = tiny(4, 4);
    both["grid"] = serde_json::json!({"psi_deg": [0.0]});
    let good = write(&dir, "good.json", &tiny(4, 4));
    let bothp = write(&dir, "both.json", &both);
    let o = dir.join("o.jsonl");
    type Case<'a> = (Vec<String>, Vec<(&'a str, &'a str)>, &'a str);
    let runs: Vec<Case> = vec![
        (vec![bothp.to_string_lossy().into()], vec![], "sample"),
        (vec![good.to_string_lossy().into(), "--shard".into(), "3/3".into()], vec![], "--shard"),
        (vec![good.to_string_lossy().into(), "--shard".into(), "1/0".into()], vec![], "--shard"),
        (vec![good.to_string_lossy().into(), "--shard".into(), "x".into()], vec![], "--shard"),
        (vec![good.to_string_lossy().into()], vec![("SLURM_ARRAY_TASK_ID", "4"), ("SLURM_ARRAY_TASK_COUNT", "4")], "SLURM_ARRAY_TASK_ID"),
        (vec![good.to_string_lossy().into()], vec![("SLURM_ARRAY_TASK_ID", "one"), ("SLURM_ARRAY_TASK_COUNT", "4")], "SLURM_ARRAY_TASK_ID"),
        (vec![good.to_string_lossy().into(), "--chunk-points".into(), "0".into()], vec![], "--chunk-points"),
    ];
    for (args, envs, field) in runs {
        let mut c = bin();
        c.args(["run", "--backend", "cpu", "--out"]).arg(&o).args(&args);
        for (k, v) in envs {
            c.env(k, v);
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: `{field}` in {err}");
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|n| n.starts_with('o'))
            .collect();
        assert!(left.is_empty(), "{args:?}: no output: {left:?}");
    }
}

#[test]
fn a_killed_run_leaves_no_finished_file_and_resume_completes_it_byte_identical() {
    let dir = scratch("resume");
    // Every point held for 24 revolutions: since the periodic restarts a point of `tiny` takes a
    // few, and the run could end before the kill.
    let mut v = tiny(8, 24);
    v["run"]["min_revs"] = 24.into();
    let sweep = write(&dir, "tiny.json", &v);
    let sw = sweep.to_string_lossy().to_string();
    let p = |n: &str| dir.join(n).to_string_lossy().to_string();
    run_ok(&["run", &sw, "--backend", "cpu", "--out", &p("whole.jsonl")], &[]);
    let journal = dir.join(".cut.jsonl.partial.json");
    let mut child = bin().args(["run", &sw, "--backend", "cpu", "-q", "--chunk-points", "1", "--out", &p("cut.jsonl")]).spawn().unwrap();
    let t0 = std::time::Instant::now();
    loop {
        let done = std::fs::read_to_string(&journal)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|j| j["done"].as_u64());
        if done.is_some_and(|d| d >= 2) {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        assert!(t0.elapsed().as_secs() < 120, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !dir.join("cut.jsonl").exists() && !dir.join("cut.jsonl.manifest.json").exists(),
        "a killed run leaves no finished-looking file"
    );
    assert!(dir.join(".cut.jsonl.partial").exists());
    run_ok(&["run", &sw, "--backend", "cpu", "--chunk-points", "1", "--resume", "--out", &p("cut.jsonl")], &[]);
    assert!(std::fs::read(p("cut.jsonl")).unwrap() == std::fs::read(p("whole.jsonl")).unwrap(), "resumed run differs");
    assert!(!journal.exists() && !dir.join(".cut.jsonl.partial").exists());
    // A resumed run of a finished output changes nothing.
    let before = std::fs::read(p("cut.jsonl.manifest.json")).unwrap();
    let out = bin().args(["run", &sw, "--backend", "cpu", "--resume", "--out", &p("cut.jsonl")]).output().unwrap();
    assert!(out.status.success() && String::from_utf8_lossy(&out.stderr).contains("complete already"));
    assert_eq!(std::fs::read(p("cut.jsonl.manifest.json")).unwrap(), before);
    // A partial file cut shorter than its journal is refused, not padded.
    let mut c2 = bin().args(["run", &sw, "--backend", "cpu", "-q", "--chunk-points", "1", "--out", &p("cut2.jsonl")]).spawn().unwrap();
    let j2 = dir.join(".cut2.jsonl.partial.json");
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&j2).is_ok_and(|t| t.contains("\"done\":2")) {
        assert!(c2.try_wait().unwrap().is_none() && t0.elapsed().as_secs() < 120, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    c2.kill().unwrap();
    c2.wait().unwrap();
    let part = dir.join(".cut2.jsonl.partial");
    let len = std::fs::metadata(&part).unwrap().len();
    std::fs::OpenOptions::new().write(true).open(&part).unwrap().set_len(len / 3).unwrap();
    let out = bin().args(["run", &sw, "--backend", "cpu", "--resume", "--out", &p("cut2.jsonl")]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!dir.join("cut2.jsonl").exists());
    // A journal of another run is refused, not silently mixed in.
    let mut other = tiny(8, 24);
    other["sample"]["seed"] = serde_json::json!(9);
    let other = write(&dir, "other.json", &other);
    std::fs::write(dir.join(".x.jsonl.partial"), "").unwrap();
    let key_of_tiny =
        serde_json::json!({"run_key": "another", "done": 0, "bytes": 0, "steps": 0, "wall_s": 0.0, "gpu_s": null, "status_counts": {}});
    std::fs::write(dir.join(".x.jsonl.partial.json"), key_of_tiny.to_string()).unwrap();
    let out = bin().args(["run", other.to_str().unwrap(), "--backend", "cpu", "--resume", "--out", &p("x.jsonl")]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!dir.join("x.jsonl").exists());
}

#[test]
fn smoke_runs_end_to_end_as_json_lines() {
    let dir = scratch("smoke");
    let out = dir.join("smoke.jsonl");
    let o = bin()
        .args(["run", "--backend", "cpu", "--format", "jsonl", "--out"])
        .arg(&out)
        .arg(sweeps_dir().join("smoke.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let man: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("smoke.jsonl.manifest.json")).unwrap()).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 8);
    for l in text.lines() {
        check_schema(l, man["columns"].as_array().unwrap());
        let r: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(r["status"], "ok");
        assert_eq!(r["n_cracks"], 2);
        assert_eq!(r["crack_element"], serde_json::json!([42, 19]), "the default rig's CR1 and CR2");
    }
    assert_eq!(man["status_counts"]["ok"], 8);
    assert_eq!(man["backend"], "cpu");
    // smoke.json asks for 16-sample orbits of the lateral channels (node y, z; AMB sensors y, z),
    // and has no sensors section: every channel is clean, so named `clean_{ch}`.
    let orbit_columns: Vec<&str> =
        man["columns"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).filter(|n| n.ends_with("_orbit")).collect();
    assert_eq!(
        orbit_columns,
        [
            "clean_node_y_orbit",
            "clean_node_z_orbit",
            "clean_amb0_y_orbit",
            "clean_amb0_z_orbit",
            "clean_amb1_y_orbit",
            "clean_amb1_z_orbit"
        ]
    );
    for l in text.lines() {
        let r: serde_json::Value = serde_json::from_str(l).unwrap();
        for c in &orbit_columns {
            let ch = c.trim_end_matches("_orbit");
            let o: Vec<f64> = r[*c].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            let (mean, ptp, a0) =
                (o.iter().sum::<f64>() / 16.0, r[format!("{ch}_ptp")].as_f64().unwrap(), r[format!("{ch}_amp")][0].as_f64().unwrap());
            let (hi, lo) = (o.iter().cloned().fold(f64::MIN, f64::max), o.iter().cloned().fold(f64::MAX, f64::min));
            // The samples are 16 of the last recorded revolution's, whose extremes give ptp.
            assert!(hi - lo <= ptp * (1.0 + 1e-9), "{c}: orbit span {} > ptp {ptp}", hi - lo);
            // A 1X-dominated orbit sampled 16 times a revolution spans ≥ cos(π/16) = 0.98 of it.
            assert!(hi - lo >= 0.9 * ptp, "{c}: orbit span {} ≪ ptp {ptp}", hi - lo);
            // 16 equally spaced samples average out 1X…15X exactly: their mean is A_0 (the
            // static offset plus 0X), to the steady-state change between revolutions.
            assert!((mean - a0).abs() <= 1e-3 * ptp, "{c}: orbit mean {mean} vs A_0 {a0} (ptp {ptp})");
        }
    }
}

#[test]
fn every_rotor_fixed_angle_is_written_in_one_turn() {
    // Angles are labels an ML user bins and regresses: every `crack_angle_rad` of a present crack
    // and every `eccentricity_angle_rad` lies in [0, 2π) (the shipped monte-carlo set draws CR1
    // over a turn and adds ψ over another, which passed 2π before it was wrapped), and CR2 − CR1
    // is still ψ modulo a turn (to rounding).
    let out = bin().arg("points").arg(sweeps_dir().join("monte-carlo.json")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let tau = std::f64::consts::TAU;
    let mut two = 0;
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let f = |k: &str| -> Vec<f64> { r[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
        let present: Vec<bool> = r["crack_present"].as_array().unwrap().iter().map(|x| x.as_bool().unwrap()).collect();
        let angles = f("crack_angle_rad");
        for (a, p) in angles.iter().zip(&present) {
            assert!(!p || (0.0..tau).contains(a), "id {}: crack angle {a}", r["id"]);
        }
        for a in f("eccentricity_angle_rad") {
            assert!((0.0..tau).contains(&a), "id {}: unbalance angle {a}", r["id"]);
        }
        if r["n_cracks"] == 2 {
            two += 1;
            let psi = r["psi_deg"].as_f64().unwrap();
            let d = (angles[1] - angles[0]).rem_euclid(tau).to_degrees();
            let off = (d - psi).abs().min(360.0 - (d - psi).abs());
            assert!(off < 1e-9, "id {}: CR2 - CR1 = {d} deg against psi {psi}", r["id"]);
        }
    }
    assert!(two > 100, "the set has two-crack points ({two})");
}

//! The dataset a sweep run writes: a header or manifest (what was run, on what, how long, how many
//! points of each status) and one record per point, either nested as `simulate --json` writes
//! positions (`--format json`) or flat for ML ([`flat_line`], `--format jsonl`: fixed-length
//! arrays, floats always floats, never NaN). `sweeps/README.md` documents every field.

use super::spec::{Params, Sweep, SweepSpec};
use crate::model::RotorSpec;
use crate::reduced::Precision;
use crate::report::PositionHarmonics;
use crate::sim::steady::RunStatus;
use serde::Serialize;
use std::collections::BTreeMap;

/// Version of the dataset layout (bumped on any incompatible change).
pub const SCHEMA_VERSION: u32 = 3;

/// Harmonic orders in a record (0X…8X).
pub const ORDERS: usize = crate::reduced::kernel::HARMONICS;

/// One channel's features in a flat record.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelFeatures {
    /// Amplitudes A_0…A_8 (A_0 is the mean: the static offset).
    pub amp: [f64; ORDERS],
    /// Phases φ_0…φ_8 [rad] of A_k cos(kΩt + φ_k).
    pub phase: [f64; ORDERS],
    /// Peak-to-peak value over the last recorded revolution.
    pub ptp: f64,
    /// Decimated orbit (`run.orbit_points` samples from shaft angle 0) of a lateral channel;
    /// empty for the others or when no orbits are asked for.
    pub orbit: Vec<f64>,
}

/// True for the channels that carry a decimated orbit: the lateral displacements (`node_y`,
/// `node_z`, `amb{a}_y`, `amb{a}_z`), not axial, torsion or control currents.
pub fn has_orbit(column: &str) -> bool {
    !column.contains("current") && column != "node_axial" && column != "node_torsion"
}

/// One point's result.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// Point index in the sweep (row-major over its axes, ψ fastest).
    pub id: usize,
    /// The point's parameters (every parameter, swept or not).
    pub params: Params,
    /// `ok`, `not_steady`, `touchdown` or `diverged` (then `positions` is empty).
    pub status: RunStatus,
    /// Revolutions integrated before the record.
    pub revs_to_steady: usize,
    /// Why a diverged run stopped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// AMBs whose journal reached the backup clearance.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub touchdown_bearings: Vec<String>,
    /// Harmonics at the node and at each AMB, exactly as `simulate --json` writes them.
    pub positions: Vec<PositionHarmonics>,
    /// The flat features of every channel ([`channel_columns`] order; empty when diverged): what
    /// the sensors report when the sweep has a sensor model, else the clean values.
    #[serde(skip)]
    pub channels: Vec<ChannelFeatures>,
    /// The clean simulator values beside measured ones (`sensors.clean_columns`; else empty).
    #[serde(skip)]
    pub clean: Vec<ChannelFeatures>,
    /// Touchdown flag of each AMB (model order).
    #[serde(skip)]
    pub touchdown: Vec<bool>,
}

/// What was run, on what, and how it went: the header of a `--format json` file, and the part of
/// a JSON Lines manifest that is not about the data file.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct Header {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The rotorsweep version that wrote it.
    pub rotorsweep_version: String,
    /// The sweep's name.
    pub name: String,
    /// The sweep as parsed (defaults filled in).
    pub sweep: SweepSpec,
    /// FNV-1a 64 of the sweep's canonical JSON (`fnv1a64:` + 16 hex digits).
    pub sweep_hash: String,
    /// The model as run (overrides applied).
    pub model: RotorSpec,
    /// FNV-1a 64 of the model's canonical JSON.
    pub model_hash: String,
    /// `gpu` or `cpu`.
    pub backend: String,
    /// The adapter (name, backend, type, driver), or the CPU's threads.
    pub adapter: String,
    /// Kernel precision.
    pub precision: Precision,
    /// Steady-state tolerance the kernel applied [-]: `run.tolerance`, raised in f32 to its
    /// rounding floor of 1e-4 (`docs/REDUCED.md` §4); absent (null) in manifests written before
    /// it was recorded.
    #[serde(default)]
    pub tolerance_applied: Option<f64>,
    /// Points in the sweep.
    pub points: usize,
    /// The shard this file holds (absent: the whole sweep).
    pub shard: Option<super::output::Shard>,
    /// First point id in the file.
    pub first_id: usize,
    /// One past the last point id.
    pub end_id: usize,
    /// Points per status.
    pub status_counts: BTreeMap<String, usize>,
    /// Trajectory steps integrated.
    pub trajectory_steps: u64,
    /// Wall time of the run [s].
    pub wall_s: f64,
    /// GPU time from timestamp queries [s] (null where not measured).
    pub gpu_s: Option<f64>,
}

/// FNV-1a 64-bit hash of `value`'s JSON (serde_json writes struct fields in declaration order and
/// maps sorted, so the text is canonical for our types).
pub fn hash<T: Serialize>(value: &T) -> String {
    let text = serde_json::to_string(value).unwrap_or_default();
    fnv_text(fnv1a64(FNV_OFFSET, text.as_bytes()))
}

/// FNV-1a 64 offset basis (the hash of nothing).
pub const FNV_OFFSET: u64 = 0xcbf29ce484222325;

/// FNV-1a 64 of `bytes`, continuing from `h` (start at [`FNV_OFFSET`]; feed a stream in pieces).
pub fn fnv1a64(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// The written form of a hash: `fnv1a64:` + 16 hex digits.
pub fn fnv_text(h: u64) -> String {
    format!("fnv1a64:{h:016x}")
}

/// Points per status (every status present, 0 where none).
pub fn status_counts(records: &[Record]) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for r in records {
        *m.entry(r.status.as_str().to_string()).or_insert(0) += 1;
    }
    status_counts_of(&m)
}

/// `counts` with every status present (0 where none).
pub fn status_counts_of(counts: &BTreeMap<String, usize>) -> BTreeMap<String, usize> {
    let mut m = counts.clone();
    for s in [RunStatus::Ok, RunStatus::NotSteady, RunStatus::Touchdown, RunStatus::Diverged] {
        m.entry(s.as_str().to_string()).or_insert(0);
    }
    m
}

/// The header of a `--format json` file of `sweep` (the points `range` of `shard`).
#[allow(clippy::too_many_arguments)]
pub fn header(
    sweep: &Sweep,
    shard: Option<super::output::Shard>,
    range: std::ops::Range<usize>,
    backend: &str,
    adapter: String,
    precision: Precision,
    j: &super::output::Journal,
) -> Header {
    Header {
        schema_version: SCHEMA_VERSION,
        rotorsweep_version: env!("CARGO_PKG_VERSION").into(),
        name: sweep.spec.name.clone(),
        sweep: sweep.spec.clone(),
        sweep_hash: hash(&sweep.spec),
        model: sweep.rotor.spec.clone(),
        model_hash: hash(&sweep.rotor.spec),
        backend: backend.to_string(),
        adapter,
        precision,
        tolerance_applied: Some(crate::reduced::run::effective_tolerance(precision, sweep.spec.run.tolerance)),
        points: sweep.len(),
        shard,
        first_id: range.start,
        end_id: range.end,
        status_counts: status_counts_of(&j.status_counts),
        trajectory_steps: j.steps,
        wall_s: j.wall_s,
        gpu_s: j.gpu_s,
    }
}

/// Column prefixes of the channels of a flat record, in order: the node's `node_y`, `node_z`,
/// `node_axial`, `node_torsion`; each AMB a's `amb{a}_y`, `amb{a}_z` (sensor displacement), then
/// each AMB's `amb{a}_current_y`, `amb{a}_current_z` (control current), a 0-based as in the
/// model's `ambs`.
pub fn channel_columns(n_ambs: usize) -> Vec<String> {
    let mut c: Vec<String> = ["node_y", "node_z", "node_axial", "node_torsion"].iter().map(|s| s.to_string()).collect();
    for a in 0..n_ambs {
        c.push(format!("amb{a}_y"));
        c.push(format!("amb{a}_z"));
    }
    for a in 0..n_ambs {
        c.push(format!("amb{a}_current_y"));
        c.push(format!("amb{a}_current_z"));
    }
    c
}

/// Unit of a channel column prefix.
pub fn channel_unit(column: &str) -> &'static str {
    if column.contains("current") {
        "A"
    } else if column == "node_torsion" {
        "rad"
    } else {
        "m"
    }
}

fn push_f64(out: &mut String, x: f64) {
    // serde_json writes finite floats with a fraction or exponent ("1.0", "1e-5"), never as an
    // integer; non-finite values never reach here (a record with one is `diverged`).
    out.push_str(&serde_json::to_string(&x).unwrap_or_else(|_| "0.0".into()));
}

fn push_key(out: &mut String, k: &str) {
    out.push('"');
    out.push_str(k);
    out.push_str("\":");
}

fn push_arr<T>(out: &mut String, v: &[T], f: impl Fn(&mut String, &T)) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        f(out, x);
    }
    out.push(']');
}

/// The parameters and labels of a point, as flat columns (from `n_cracks` to `gravity_scale`).
fn push_params(o: &mut String, p: &Params, n_crack_slots: usize) {
    push_key(o, "n_cracks");
    o.push_str(&p.n_cracks.to_string());
    o.push(',');
    push_key(o, "class");
    o.push_str(&serde_json::to_string(super::labels::class_of(p)).unwrap_or_default());
    o.push(',');
    push_key(o, "deepest_a_over_d");
    push_f64(o, super::labels::deepest_a_over_d(p));
    o.push(',');
    push_key(o, "psi_deg");
    push_f64(o, p.psi_deg.unwrap_or(0.0));
    let slot = |k: usize| p.cracks.get(k);
    let slots: Vec<usize> = (0..n_crack_slots).collect();
    o.push(',');
    push_key(o, "crack_present");
    push_arr(o, &slots, |o, &k| o.push_str(if slot(k).is_some() { "true" } else { "false" }));
    o.push(',');
    push_key(o, "crack_element");
    push_arr(o, &slots, |o, &k| o.push_str(&slot(k).map(|c| c.element as i64).unwrap_or(-1).to_string()));
    type Field = fn(&super::spec::CrackParams) -> f64;
    let fields: [(&str, Field); 5] = [
        ("crack_position_m", |c| c.position_m),
        ("crack_z_m", |c| c.z_m),
        ("crack_depth_m", |c| c.depth_m),
        ("crack_a_over_d", |c| c.a_over_d),
        ("crack_angle_rad", |c| c.angle_rad),
    ];
    for (name, f) in fields {
        o.push(',');
        push_key(o, name);
        push_arr(o, &slots, |o, &k| push_f64(o, slot(k).map(f).unwrap_or(0.0)));
    }
    o.push(',');
    push_key(o, "eccentricity_m");
    push_arr(o, &p.eccentricity_m, |o, x| push_f64(o, *x));
    o.push(',');
    push_key(o, "eccentricity_angle_rad");
    push_arr(o, &p.eccentricity_angle_rad, |o, x| push_f64(o, *x));
    for (k, v) in [("p_scale", p.p_scale), ("d_scale", p.d_scale), ("speed_rad_s", p.speed_rad_s), ("gravity_scale", p.gravity_scale)] {
        o.push(',');
        push_key(o, k);
        push_f64(o, v);
    }
}

fn push_split(o: &mut String, split: &str) {
    push_key(o, "split");
    o.push_str(&serde_json::to_string(split).unwrap_or_default());
    o.push(',');
}

/// A point's parameters as one JSON Lines line (`rotorsweep points`: the realised design).
pub fn params_line(id: usize, p: &Params, n_crack_slots: usize, split: &str) -> String {
    let mut o = String::with_capacity(512);
    o.push('{');
    push_key(&mut o, "id");
    o.push_str(&id.to_string());
    o.push(',');
    push_split(&mut o, split);
    push_params(&mut o, p, n_crack_slots);
    o.push('}');
    o
}

/// What a flat line holds beyond the record: the crack slots, the channel columns, the orbit
/// samples, the split, the precision of the features, and whether clean columns follow.
pub struct LineShape<'a> {
    /// Crack slots (the model's cracks).
    pub slots: usize,
    /// Channel column prefixes ([`channel_columns`]).
    pub columns: &'a [String],
    /// Orbit samples per revolution (0: none).
    pub orbit_points: usize,
    /// Features in f32 (written in shortest round-trip f32 form).
    pub f32: bool,
    /// `clean_` columns follow the measured ones.
    pub clean: bool,
}

fn push_real(out: &mut String, x: f64, f32: bool) {
    if f32 {
        // Shortest text that reads back as the same f32 (serde_json's f32 form), never an integer.
        out.push_str(&serde_json::to_string(&(x as f32)).unwrap_or_else(|_| "0.0".into()));
    } else {
        push_f64(out, x);
    }
}

fn push_features(o: &mut String, prefix: &str, feats: &[ChannelFeatures], shape: &LineShape) {
    for (i, c) in shape.columns.iter().enumerate() {
        let f = feats.get(i);
        for (suffix, which) in [("amp", 0), ("phase", 1)] {
            o.push(',');
            push_key(o, &format!("{prefix}{c}_{suffix}"));
            match f {
                Some(f) => push_arr(o, if which == 0 { &f.amp } else { &f.phase }, |o, x| push_real(o, *x, shape.f32)),
                None => o.push_str("null"),
            }
        }
        o.push(',');
        push_key(o, &format!("{prefix}{c}_ptp"));
        match f {
            Some(f) => push_real(o, f.ptp, shape.f32),
            None => o.push_str("null"),
        }
        if shape.orbit_points > 0 && has_orbit(c) {
            o.push(',');
            push_key(o, &format!("{prefix}{c}_orbit"));
            match f {
                Some(f) if f.orbit.len() == shape.orbit_points => push_arr(o, &f.orbit, |o, x| push_real(o, *x, shape.f32)),
                _ => o.push_str("null"),
            }
        }
    }
}

/// A record as one JSON Lines line (no newline): flat, with fixed-length arrays (crack slots =
/// the model's cracks, one entry per disc, 9 harmonics per channel), in the manifest's column
/// order, and typed as pandas, polars and `datasets` read them without glue. Absent cracks:
/// `crack_present` false, element −1, every other crack field 0.0. Diverged records carry `null`
/// features (never NaN, never zeros). `sweeps/README.md` has the schema.
pub fn flat_line(r: &Record, split: &str, shape: &LineShape) -> String {
    let mut o = String::with_capacity(4096);
    let p = &r.params;
    o.push('{');
    push_key(&mut o, "id");
    o.push_str(&r.id.to_string());
    o.push(',');
    push_split(&mut o, split);
    push_key(&mut o, "status");
    o.push_str(&serde_json::to_string(r.status.as_str()).unwrap_or_default());
    o.push(',');
    push_key(&mut o, "revs_to_steady");
    o.push_str(&r.revs_to_steady.to_string());
    o.push(',');
    push_key(&mut o, "failure");
    o.push_str(&serde_json::to_string(r.failure.as_deref().unwrap_or("")).unwrap_or_default());
    o.push(',');
    push_key(&mut o, "touchdown");
    push_arr(&mut o, &r.touchdown, |o, b| o.push_str(if *b { "true" } else { "false" }));
    o.push(',');
    push_params(&mut o, p, shape.slots);
    push_features(&mut o, "", &r.channels, shape);
    if shape.clean {
        push_features(&mut o, "clean_", &r.clean, shape);
    }
    o.push('}');
    o
}

/// Two flat lines of point `id` of `sweep` with features of `precision`, made without running
/// it: every channel's features present (zeros; orbits of `run.orbit_points` samples, `clean_`
/// columns where `sensors.clean_columns` asks for them), then the same point diverged (null
/// features). They have the shape of every line the run writes (`--format parquet` converts
/// them before the first point, so a column its writer cannot hold is found before any work).
pub fn probe_lines(sweep: &Sweep, id: usize, precision: Precision) -> Vec<String> {
    let s = &sweep.rotor.spec;
    let columns = channel_columns(s.ambs.len());
    let points = sweep.spec.run.orbit_points;
    let clean = sweep.sensors.as_ref().is_some_and(|x| x.clean_columns);
    let shape = LineShape { slots: s.cracks.len(), columns: &columns, orbit_points: points, f32: precision == Precision::F32, clean };
    let zero = |c: &String| ChannelFeatures {
        amp: [0.0; ORDERS],
        phase: [0.0; ORDERS],
        ptp: 0.0,
        orbit: if points > 0 && has_orbit(c) { vec![0.0; points] } else { Vec::new() },
    };
    let feats: Vec<ChannelFeatures> = columns.iter().map(zero).collect();
    let ok = Record {
        id,
        params: sweep.params(id),
        status: RunStatus::Ok,
        revs_to_steady: 0,
        failure: None,
        touchdown_bearings: Vec::new(),
        positions: Vec::new(),
        clean: if clean { feats.clone() } else { Vec::new() },
        channels: feats,
        touchdown: vec![false; s.ambs.len()],
    };
    let diverged = Record { id: id + 1, status: RunStatus::Diverged, channels: Vec::new(), clean: Vec::new(), ..ok.clone() };
    [ok, diverged].iter().map(|r| flat_line(r, sweep.splits.of(id), &shape)).collect()
}

/// A record as one compact JSON line of `--format json` (the nested record).
pub fn nested_line(r: &Record) -> String {
    serde_json::to_string(r).unwrap_or_default()
}

/// One column of a flat record, for the manifest.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Column {
    /// Name.
    pub name: String,
    /// `int`, `float` (f64), `float32`, `bool`, `string`, `list<float>[n]`, `list<float32>[n]`,
    /// `list<int>[n]`, `list<bool>[n]` (fixed length n).
    #[serde(rename = "type")]
    pub kind: String,
    /// SI unit (`-` for none).
    pub unit: String,
    /// What it is.
    pub description: String,
}

/// Where channel column `col` is measured, in words: node number, component name, axis.
pub fn channel_location(col: &str, model: &RotorSpec, node: usize) -> String {
    let node_name = model.discs.iter().find(|d| d.node == node).map(|d| format!(" ({})", d.name)).unwrap_or_default();
    let axis = |c: &str| if c.ends_with("_y") { "y (horizontal)" } else { "z (vertical, gravity along -z)" };
    match col {
        "node_y" | "node_z" => format!("lateral displacement at node {node}{node_name} (run.node), along {}", axis(col)),
        "node_axial" => format!("axial displacement at node {node}{node_name} (run.node), along x"),
        "node_torsion" => format!("torsional deflection at node {node}{node_name} (run.node), about x, relative to the rigid rotation"),
        _ => {
            let a: usize = col.trim_start_matches("amb").split('_').next().and_then(|x| x.parse().ok()).unwrap_or(0);
            let (name, n) = model.ambs.get(a).map(|b| (b.name.as_str(), b.node)).unwrap_or(("?", 0));
            if col.contains("current") {
                format!("control current of AMB {name} (ambs[{a}], node {n}), {} axis", axis(col))
            } else {
                format!("journal displacement at AMB {name} (ambs[{a}], node {n}) as its position sensor sees it, along {}", axis(col))
            }
        }
    }
}

/// What the values of channel `col` are: measured by its sensor (settings named) or clean.
fn channel_source(col: &str, sensors: Option<&super::sensor::Sensors>, unit: &str) -> String {
    match sensors.map(|s| (s.of(col), super::sensor::kind_of(col))) {
        Some((k, kind)) if *k != super::sensor::CLEAN => format!(
            "measured (sensors.{kind}: noise {} {unit} rms, step {} {unit}, gain sd {}, offset sd {} {unit})",
            k.noise_rms, k.resolution, k.gain_std, k.offset_std
        ),
        Some((_, kind)) => format!("clean simulator value (sensors.{kind} is all 0)"),
        None => "clean simulator value (no sensors section)".into(),
    }
}

/// The columns of the flat records of a sweep `spec` on `model`, node channels at `node`, with
/// features of `precision` (manifest order = line order).
pub fn flat_columns(spec: &SweepSpec, model: &RotorSpec, node: usize, precision: Precision) -> Vec<Column> {
    let (nc, nd, na, orbit_points) = (model.cracks.len(), model.discs.len(), model.ambs.len(), spec.run.orbit_points);
    let seed = spec.sample.as_ref().map(|s| s.seed).unwrap_or(0);
    let sensors = spec.sensors.as_ref().and_then(|s| super::sensor::Sensors::new(s, seed).ok());
    let c = |name: &str, kind: String, unit: &str, d: &str| Column { name: name.into(), kind, unit: unit.into(), description: d.into() };
    let real = if precision == Precision::F32 { "float32" } else { "float" };
    let lf = |n: usize| format!("list<{real}>[{n}]");
    let mut v = vec![
        c("id", "int".into(), "-", "point index in the sweep"),
        c("split", "string".into(), "-", "train | validation | test: a hash of (splits seed, id), fractions in the sweep's splits"),
        c("status", "string".into(), "-", "ok | not_steady | touchdown | diverged"),
        c("revs_to_steady", "int".into(), "rev", "revolutions integrated before the record"),
        c("failure", "string".into(), "-", "why a diverged run stopped (empty otherwise)"),
        c("touchdown", format!("list<bool>[{na}]"), "-", "journal reached the backup clearance, per AMB"),
    ];
    v.extend(param_columns(nc, nd));
    let clean = sensors.as_ref().is_some_and(|s| s.clean_columns);
    for (prefix, src) in [("", sensors.as_ref()), ("clean_", None)] {
        if prefix == "clean_" && !clean {
            continue;
        }
        for col in channel_columns(na) {
            let u = channel_unit(&col);
            let whr = format!("{}; {}", channel_location(&col, model, node), channel_source(&col, src, u));
            v.push(c(
                &format!("{prefix}{col}_amp"),
                lf(ORDERS),
                u,
                &format!("amplitudes A_0..A_8 of A_k cos(k w t + phi_k), t = 0 at the keyphasor; A_0 is the mean (static offset); null when diverged; {whr}"),
            ));
            v.push(c(
                &format!("{prefix}{col}_phase"),
                lf(ORDERS),
                "rad",
                &format!("phases phi_0..phi_8 from the keyphasor; null when diverged; {whr}"),
            ));
            v.push(c(
                &format!("{prefix}{col}_ptp"),
                real.into(),
                u,
                &format!("peak-to-peak over the last recorded revolution (orbit size); null when diverged; {whr}"),
            ));
            if orbit_points > 0 && has_orbit(&col) {
                v.push(c(
                    &format!("{prefix}{col}_orbit"),
                    lf(orbit_points),
                    u,
                    &format!("decimated orbit: the value (static offset included) at shaft angles 2 pi j / n from the keyphasor, j = 0..n-1, over the last recorded revolution; null when diverged; {whr}"),
                ));
            }
        }
    }
    v
}

/// The parameter and label columns (from `n_cracks` to `gravity_scale`) of a model with `nc`
/// crack slots and `nd` discs.
pub fn param_columns(nc: usize, nd: usize) -> Vec<Column> {
    let c = |name: &str, kind: String, unit: &str, d: &str| Column { name: name.into(), kind, unit: unit.into(), description: d.into() };
    let lf = |n: usize| format!("list<float>[{n}]");
    vec![
        c("n_cracks", "int".into(), "-", "cracks in this rotor (0 healthy, 1, 2)"),
        c("class", "string".into(), "-", "target: healthy | one_crack | two_cracks"),
        c("deepest_a_over_d", "float".into(), "-", "target: the deepest crack's depth over its element's diameter (0.0 when healthy)"),
        c("psi_deg", "float".into(), "deg", "angle of CR2 from CR1 in the direction of rotation (0.0 when n_cracks < 2)"),
        c("crack_present", format!("list<bool>[{nc}]"), "-", "crack slot k holds a crack"),
        c("crack_element", format!("list<int>[{nc}]"), "-", "element of crack k, 1-based (-1 when absent)"),
        c("crack_position_m", lf(nc), "m", "crack section from the element's first node (0.0 when absent)"),
        c("crack_z_m", lf(nc), "m", "axial coordinate of the crack section from node 0 (0.0 when absent)"),
        c("crack_depth_m", lf(nc), "m", "crack depth a (0.0 when absent)"),
        c("crack_a_over_d", lf(nc), "-", "depth over the element's diameter (0.0 when absent)"),
        c(
            "crack_angle_rad",
            lf(nc),
            "rad",
            "rotor-fixed angle of the crack's mouth from the keyphasor mark, in the direction of rotation (0.0 when absent)",
        ),
        c("eccentricity_m", lf(nd), "m", "unbalance eccentricity of each disc"),
        c("eccentricity_angle_rad", lf(nd), "rad", "rotor-fixed angle of each disc's unbalance from the keyphasor mark"),
        c("p_scale", "float".into(), "-", "scale of every AMB's P gain"),
        c("d_scale", "float".into(), "-", "scale of every AMB's D gain"),
        c("speed_rad_s", "float".into(), "rad/s", "shaft speed"),
        c("gravity_scale", "float".into(), "-", "static load: gravity along -z as a multiple of the model's gravity"),
    ]
}

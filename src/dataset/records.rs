//! The records of a dataset: one per point, either nested as `simulate --json` writes positions
//! (`--format json`) or flat for ML ([`flat_line`], `--format jsonl`: fixed-length arrays,
//! floats always floats, never NaN), and the points' status counts. `sweeps/README.md`
//! documents every field; [`super::columns`] lists the flat columns.

use super::columns::{written_channels, WrittenChannel};
use crate::channels::{channel_columns, has_orbit};
use crate::reduced::Precision;
use crate::sim::steady::RunStatus;
use crate::sweep::point::Params;
use crate::sweep::record::{ChannelFeatures, Record, ORDERS};
use crate::sweep::spec::Sweep;
use std::collections::BTreeMap;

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
    o.push_str(&serde_json::to_string(crate::sweep::labels::class_of(p)).unwrap_or_default());
    o.push(',');
    push_key(o, "deepest_a_over_d");
    push_f64(o, crate::sweep::labels::deepest_a_over_d(p));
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
    type Field = fn(&crate::sweep::point::CrackParams) -> f64;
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

/// What a flat line holds beyond the record: the crack slots, the channels as they are written
/// ([`written_channels`]: names, and which feature list each reads), the orbit samples and the
/// precision of the features.
pub struct LineShape {
    /// Crack slots (the model's cracks).
    pub slots: usize,
    /// The written channels, in column order ([`written_channels`]).
    pub channels: Vec<WrittenChannel>,
    /// Orbit samples per revolution (0: none).
    pub orbit_points: usize,
    /// Features in f32 (written in shortest round-trip f32 form).
    pub f32: bool,
}

impl LineShape {
    /// The shape of the flat lines of `sweep` with features of `precision`: the same channels,
    /// names and order as its manifest's columns (`super::columns::sweep_columns`).
    pub fn of(sweep: &Sweep, precision: Precision) -> Self {
        let s = &sweep.rotor.spec;
        LineShape {
            slots: s.cracks.len(),
            channels: written_channels(s.ambs.len(), sweep.sensors.as_ref()),
            orbit_points: sweep.spec.run.orbit_points,
            f32: precision == Precision::F32,
        }
    }
}

fn push_real(out: &mut String, x: f64, f32: bool) {
    if f32 {
        // Shortest text that reads back as the same f32 (serde_json's f32 form), never an integer.
        out.push_str(&serde_json::to_string(&(x as f32)).unwrap_or_else(|_| "0.0".into()));
    } else {
        push_f64(out, x);
    }
}

/// The channel columns of record `r`: each written channel's features from the record's
/// channel values, or for a clean copy from its clean values (null when the list lacks it: a
/// diverged record).
fn push_features(o: &mut String, r: &Record, shape: &LineShape) {
    for w in &shape.channels {
        let f = if w.copy { r.clean.get(w.index) } else { r.channels.get(w.index) };
        let name = &w.name;
        for (suffix, which) in [("amp", 0), ("phase", 1)] {
            o.push(',');
            push_key(o, &format!("{name}_{suffix}"));
            match f {
                Some(f) => push_arr(o, if which == 0 { &f.amp } else { &f.phase }, |o, x| push_real(o, *x, shape.f32)),
                None => o.push_str("null"),
            }
        }
        o.push(',');
        push_key(o, &format!("{name}_ptp"));
        match f {
            Some(f) => push_real(o, f.ptp, shape.f32),
            None => o.push_str("null"),
        }
        if shape.orbit_points > 0 && has_orbit(&w.channel) {
            o.push(',');
            push_key(o, &format!("{name}_orbit"));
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
    push_features(&mut o, r, shape);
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
    let shape = LineShape::of(sweep, precision);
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

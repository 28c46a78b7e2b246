//! Targets and splits of a dataset: the ready target columns (`class`, `deepest_a_over_d`), the
//! `split` column (train / validation / test by a hash of (seed, id), so it is stable under
//! sharding, resume and merge), and the manifest's label summary (class and split counts, the
//! range of every label) — a pure function of the sweep and the ids, so shards combine exactly.

use crate::draws::uniform;
use crate::error::{Error, Result};
use crate::sweep::point::Params;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `splits` section: the fractions of the points in each split (summing to 1).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SplitsSpec {
    /// Training fraction.
    pub train: f64,
    /// Validation fraction.
    pub validation: f64,
    /// Test fraction.
    pub test: f64,
    /// Seed of the assignment (default: `sample.seed`, or 0 for a grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// Fractions when the sweep file gives none: 80 / 10 / 10.
pub const DEFAULT_SPLITS: SplitsSpec = SplitsSpec { train: 0.8, validation: 0.1, test: 0.1, seed: None };

/// Stream of the split draws (apart from the design's and the sensors').
const SPLIT_STREAM: u64 = 0x5b11_7000;

/// Validated splits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Splits {
    /// Cumulative fractions (train, train + validation).
    cum: [f64; 2],
    /// Seed.
    seed: u64,
}

impl Splits {
    /// Validate `spec` (`default_seed`: the sample's seed).
    pub fn new(spec: &SplitsSpec, default_seed: u64) -> Result<Self> {
        for (f, v) in [("train", spec.train), ("validation", spec.validation), ("test", spec.test)] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(Error::invalid(format!("splits.{f}"), v, "must be a fraction in [0, 1]"));
            }
        }
        let sum = spec.train + spec.validation + spec.test;
        if (sum - 1.0).abs() > 1e-9 {
            return Err(Error::invalid("splits", sum, "the fractions must sum to 1"));
        }
        Ok(Splits { cum: [spec.train / sum, (spec.train + spec.validation) / sum], seed: spec.seed.unwrap_or(default_seed) })
    }

    /// The split of point `id`: `train`, `validation` or `test`.
    pub fn of(&self, id: usize) -> &'static str {
        let u = uniform(self.seed, SPLIT_STREAM, id as u64);
        if u < self.cum[0] {
            "train"
        } else if u < self.cum[1] {
            "validation"
        } else {
            "test"
        }
    }
}

/// The class of a point: `healthy`, `one_crack` or `two_cracks`.
pub fn class_of(p: &Params) -> &'static str {
    match p.n_cracks {
        0 => "healthy",
        1 => "one_crack",
        _ => "two_cracks",
    }
}

/// The deepest crack's a/D (0 for a healthy rotor).
pub fn deepest_a_over_d(p: &Params) -> f64 {
    p.cracks.iter().map(|c| c.a_over_d).fold(0.0, f64::max)
}

/// The numeric labels of a point by name (crack fields of present cracks only, `name[k]`).
pub fn numeric_labels(p: &Params) -> Vec<(String, f64)> {
    let mut v = vec![("n_cracks".to_string(), p.n_cracks as f64), ("deepest_a_over_d".to_string(), deepest_a_over_d(p))];
    if let Some(psi) = p.psi_deg {
        v.push(("psi_deg".into(), psi));
    }
    for (k, c) in p.cracks.iter().enumerate() {
        for (n, x) in [
            ("crack_element", c.element as f64),
            ("crack_position_m", c.position_m),
            ("crack_z_m", c.z_m),
            ("crack_depth_m", c.depth_m),
            ("crack_a_over_d", c.a_over_d),
            ("crack_angle_rad", c.angle_rad),
        ] {
            v.push((format!("{n}[{k}]"), x));
        }
    }
    for (d, (&e, &a)) in p.eccentricity_m.iter().zip(&p.eccentricity_angle_rad).enumerate() {
        v.push((format!("eccentricity_m[{d}]"), e));
        v.push((format!("eccentricity_angle_rad[{d}]"), a));
    }
    for (n, x) in [("p_scale", p.p_scale), ("d_scale", p.d_scale), ("speed_rad_s", p.speed_rad_s), ("gravity_scale", p.gravity_scale)] {
        v.push((n.into(), x));
    }
    v
}

/// The manifest's label summary: what the records' labels hold.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LabelSummary {
    /// Points per class (every class present, 0 where none).
    pub classes: BTreeMap<String, usize>,
    /// Points per split (every split present).
    pub splits: BTreeMap<String, usize>,
    /// [min, max] of every numeric label over the points that have it.
    pub ranges: BTreeMap<String, [f64; 2]>,
}

impl LabelSummary {
    /// An empty summary with every class and split at 0.
    pub fn new() -> Self {
        let mut s = LabelSummary::default();
        for c in ["healthy", "one_crack", "two_cracks"] {
            s.classes.insert(c.into(), 0);
        }
        for c in ["train", "validation", "test"] {
            s.splits.insert(c.into(), 0);
        }
        s
    }

    /// Count a point with parameters `p` in split `split`.
    pub fn add(&mut self, p: &Params, split: &str) {
        *self.classes.entry(class_of(p).into()).or_insert(0) += 1;
        *self.splits.entry(split.into()).or_insert(0) += 1;
        for (n, x) in numeric_labels(p) {
            let r = self.ranges.entry(n).or_insert([x, x]);
            r[0] = r[0].min(x);
            r[1] = r[1].max(x);
        }
    }

    /// Join another file's summary (counts add, ranges widen): exact, so shards merge to the
    /// unsharded summary.
    pub fn join(&mut self, other: &LabelSummary) {
        for (k, v) in &other.classes {
            *self.classes.entry(k.clone()).or_insert(0) += v;
        }
        for (k, v) in &other.splits {
            *self.splits.entry(k.clone()).or_insert(0) += v;
        }
        for (k, r) in &other.ranges {
            let e = self.ranges.entry(k.clone()).or_insert(*r);
            e[0] = e[0].min(r[0]);
            e[1] = e[1].max(r[1]);
        }
    }
}

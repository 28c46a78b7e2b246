//! What `identify` searches (`--prior PRIOR.json`): the crack counts, the elements, the depths
//! and angles, the bound on the disc unbalance, and the AMB gain scales (fixed, or a range the
//! local stage fits them in). Every field has a default that covers the model's shaft
//! (`docs/IDENTIFY.md` § "Prior").

use crate::error::{Error, Result};
use crate::model::Rotor;
use serde::{Deserialize, Serialize};

/// The prior as written (every field optional).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorSpec {
    /// Crack counts to consider, any of 0, 1, 2 (default all three).
    pub cracks: Option<Vec<usize>>,
    /// First and last element a crack may be in, 1-based, inclusive (default the whole shaft).
    pub elements: Option<[usize; 2]>,
    /// Where in its element a crack sits, as a fraction of the element length [-] (default 0.5:
    /// AMB harmonics cannot place a crack within one 20 mm element; the error is a half element).
    pub position: Option<f64>,
    /// Range of the relative depth a/D [-] (default 0.05…0.4: shallower cracks leave harmonics
    /// below any sensor's noise on the default rig, deeper ones are past the strip model's
    /// validated range).
    pub a_over_d: Option<[f64; 2]>,
    /// Largest disc eccentricity [m] the local stage may reach (default 1e-4, 0.1 mm).
    pub eccentricity_max_m: Option<f64>,
    /// P gain scale of every AMB [-]: a number (fixed) or [lo, hi] (fitted; default 1, the
    /// controller's nominal gains).
    pub p_scale: Option<ScaleSpec>,
    /// D gain scale of every AMB [-], as `p_scale`.
    pub d_scale: Option<ScaleSpec>,
}

/// An AMB gain scale as written: fixed, or a range to fit it in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScaleSpec {
    /// Known [-].
    Fixed(f64),
    /// [lo, hi] [-]: fitted by the local stage, from the middle.
    Range([f64; 2]),
}

impl<'de> Deserialize<'de> for ScaleSpec {
    /// A number, or a list of two numbers; anything else is refused saying so (an untagged
    /// enum's error names neither form).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        let list: Option<Vec<f64>> = v.as_array().and_then(|l| l.iter().map(serde_json::Value::as_f64).collect());
        match (v.as_f64(), list.as_deref()) {
            (Some(x), _) => Ok(ScaleSpec::Fixed(x)),
            (None, Some(&[lo, hi])) => Ok(ScaleSpec::Range([lo, hi])),
            _ => Err(serde::de::Error::custom(format!(
                "{v} is neither a number (the scale, fixed) nor [lo, hi] (the range it is fitted in)"
            ))),
        }
    }
}

/// The narrowest range a gain scale may be fitted in [-]: 1 %, five finite-difference steps;
/// a gain known better than that is fixed.
pub const MIN_SCALE_RANGE: f64 = 0.01;

/// The AMB gain scales (P, D) of a candidate: index 0 the P gains', 1 the D gains'.
pub const SCALE_NAMES: [&str; 2] = ["p_scale", "d_scale"];

/// A validated prior.
#[derive(Debug, Clone, Serialize)]
pub struct Prior {
    /// Crack counts considered, ascending.
    pub cracks: Vec<usize>,
    /// Element range, 1-based inclusive.
    pub elements: [usize; 2],
    /// Position in the element as a fraction of its length [-].
    pub position: f64,
    /// a/D range [-].
    pub a_over_d: [f64; 2],
    /// Largest eccentricity [m].
    pub eccentricity_max_m: f64,
    /// Range [lo, hi] of the P gain scale [-]: lo = hi where it is fixed.
    pub p_scale: [f64; 2],
    /// Range of the D gain scale [-], as `p_scale`.
    pub d_scale: [f64; 2],
}

fn bad(field: &str, value: impl ToString, why: String) -> Error {
    Error::invalid(format!("prior.{field}"), value, why)
}

impl Prior {
    /// Validate `spec` against `rotor` (the elements must exist; a/D within the crack model's).
    pub fn new(spec: &PriorSpec, rotor: &Rotor) -> Result<Prior> {
        let n = rotor.n_elements();
        let mut cracks = spec.cracks.clone().unwrap_or_else(|| vec![0, 1, 2]);
        cracks.sort_unstable();
        cracks.dedup();
        if cracks.is_empty() || cracks.iter().any(|&c| c > 2) {
            return Err(bad("cracks", format!("{cracks:?}"), "must list crack counts among 0, 1, 2".into()));
        }
        let elements = spec.elements.unwrap_or([1, n]);
        if !(elements[0] >= 1 && elements[0] <= elements[1] && elements[1] <= n) {
            return Err(bad(
                "elements",
                format!("{elements:?}"),
                format!("must be [first, last] with 1 <= first <= last <= {n} (the model's elements)"),
            ));
        }
        if cracks.contains(&2) && elements[1] == elements[0] {
            return Err(bad("elements", format!("{elements:?}"), "two cracks need two elements (one crack per element)".into()));
        }
        let position = spec.position.unwrap_or(0.5);
        if !(position > 0.0 && position < 1.0) {
            return Err(bad("position", position, "must be in (0, 1) (a fraction of the element length)".into()));
        }
        let a_over_d = spec.a_over_d.unwrap_or([0.05, 0.4]);
        if !(a_over_d[0] > 0.0 && a_over_d[0] < a_over_d[1] && a_over_d[1] <= 0.5) {
            return Err(bad("a_over_d", format!("{a_over_d:?}"), "must be [lo, hi] with 0 < lo < hi <= 0.5".into()));
        }
        let eccentricity_max_m = spec.eccentricity_max_m.unwrap_or(1e-4);
        if !(eccentricity_max_m > 0.0 && eccentricity_max_m <= 1e-2) {
            return Err(bad("eccentricity_max_m", eccentricity_max_m, "must be in (0, 0.01] m".into()));
        }
        // The reduced model takes scales in [0.1, 10]; the P scale must also keep every AMB's
        // closed-loop stiffness positive (the rotor's floor).
        let floors = [rotor.p_scale_floor().max(0.1), 0.1];
        let mut scales = [[1.0; 2]; 2];
        for (k, spec) in [spec.p_scale, spec.d_scale].into_iter().enumerate() {
            let (field, lo) = (SCALE_NAMES[k], floors[k]);
            let r = match spec {
                None => [1.0, 1.0],
                Some(ScaleSpec::Fixed(x)) => [x, x],
                Some(ScaleSpec::Range(r)) => {
                    // Narrower than this, the finite-difference steps (0.2 % of a gain) reach
                    // both bounds and the Jacobian's column is clamped.
                    if r[1] - r[0] < MIN_SCALE_RANGE {
                        return Err(bad(
                            field,
                            format!("{r:?}"),
                            format!("a range must be [lo, hi] with hi - lo >= {MIN_SCALE_RANGE} (a number fixes the scale)"),
                        ));
                    }
                    r
                }
            };
            if !(r[0] >= lo && r[1] <= 10.0) {
                let v = if r[0] == r[1] { r[0].to_string() } else { format!("{r:?}") };
                return Err(bad(field, v, format!("must lie in [{lo:.6}, 10] (a scale of the nominal gain; below {lo:.6} the reduced model or the AMBs cannot hold the rotor)")));
            }
            scales[k] = r;
        }
        Ok(Prior { cracks, elements, position, a_over_d, eccentricity_max_m, p_scale: scales[0], d_scale: scales[1] })
    }

    /// `u` [m] scaled down to the largest eccentricity where it is beyond it.
    pub fn clamp_eccentricity(&self, u: num_complex::Complex64) -> num_complex::Complex64 {
        if u.norm() > self.eccentricity_max_m {
            u / u.norm() * self.eccentricity_max_m
        } else {
            u
        }
    }

    /// The gain scales a candidate starts from: the middle of each range (the value where fixed).
    pub fn scale_start(&self) -> [f64; 2] {
        [0, 1].map(|k| 0.5 * (self.scale_range(k)[0] + self.scale_range(k)[1]))
    }

    /// The range of gain scale `k` ([`SCALE_NAMES`]).
    pub fn scale_range(&self, k: usize) -> [f64; 2] {
        [self.p_scale, self.d_scale][k]
    }

    /// The gain scales fitted (indices into [`SCALE_NAMES`]): those given as a range.
    pub fn fitted_scales(&self) -> Vec<usize> {
        (0..2).filter(|&k| self.scale_range(k)[0] < self.scale_range(k)[1]).collect()
    }

    /// Elements in the range.
    pub fn element_count(&self) -> usize {
        self.elements[1] - self.elements[0] + 1
    }
}

//! What `identify` searches (`--prior PRIOR.json`): the crack counts, the elements, the depths
//! and angles, and the bound on the disc unbalance; the AMB gain scales are fixed values. Every
//! field has a default that covers the model's shaft (`docs/IDENTIFY.md` § "Prior").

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
    /// P gain scale of every AMB [-] (fixed; default 1).
    pub p_scale: Option<f64>,
    /// D gain scale of every AMB [-] (fixed; default 1).
    pub d_scale: Option<f64>,
}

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
    /// P gain scale [-].
    pub p_scale: f64,
    /// D gain scale [-].
    pub d_scale: f64,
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
        let floor = rotor.p_scale_floor();
        let p_scale = spec.p_scale.unwrap_or(1.0);
        if !(p_scale > floor && p_scale <= 10.0) {
            return Err(bad("p_scale", p_scale, format!("must be in ({floor:.3}, 10] (below the floor the AMBs cannot hold the rotor)")));
        }
        let d_scale = spec.d_scale.unwrap_or(1.0);
        if !(d_scale > 0.0 && d_scale <= 10.0) {
            return Err(bad("d_scale", d_scale, "must be in (0, 10]".into()));
        }
        Ok(Prior { cracks, elements, position, a_over_d, eccentricity_max_m, p_scale, d_scale })
    }

    /// `u` [m] scaled down to the largest eccentricity where it is beyond it.
    pub fn clamp_eccentricity(&self, u: num_complex::Complex64) -> num_complex::Complex64 {
        if u.norm() > self.eccentricity_max_m {
            u / u.norm() * self.eccentricity_max_m
        } else {
            u
        }
    }

    /// Elements in the range.
    pub fn element_count(&self) -> usize {
        self.elements[1] - self.elements[0] + 1
    }
}

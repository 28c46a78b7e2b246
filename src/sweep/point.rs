//! One point of a sweep: every parameter of one rotor to run ([`Params`], [`CrackParams`]), as
//! the grid or the sampled design makes it and as the record carries it; with the value checks
//! both designs share.

use crate::error::{Error, Result};
use crate::model::Rotor;
use serde::Serialize;

/// Most points one sweep file may expand to (runs stream: memory does not grow with the count).
pub const MAX_POINTS: usize = 1_000_000_000;

/// One crack of a point (labels for crack-detection datasets).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrackParams {
    /// Element number, 1-based (element e joins nodes e−1 and e).
    pub element: usize,
    /// Distance of the crack section from the element's first node [m].
    pub position_m: f64,
    /// Axial coordinate of the crack section from node 0 [m].
    pub z_m: f64,
    /// Depth a [m].
    pub depth_m: f64,
    /// a/D with D the element's diameter [-].
    pub a_over_d: f64,
    /// Rotor-fixed angle of the crack's mouth from the keyphasor mark [rad], in [0, 2π) (CR2:
    /// CR1's + ψ, wrapped).
    pub angle_rad: f64,
}

/// One point's parameters (every parameter, swept or not: a flat record for datasets).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Params {
    /// Cracks in this point's rotor (0: healthy, 1, 2).
    pub n_cracks: usize,
    /// ψ [deg] (absent for points with fewer than two cracks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<f64>,
    /// The cracks, CR1 first.
    pub cracks: Vec<CrackParams>,
    /// Disc eccentricities [m].
    pub eccentricity_m: Vec<f64>,
    /// Disc eccentricity angles [rad] (rotor-fixed, from the keyphasor mark), in [0, 2π).
    pub eccentricity_angle_rad: Vec<f64>,
    /// P gain scale [-].
    pub p_scale: f64,
    /// D gain scale [-].
    pub d_scale: f64,
    /// Speed [rad/s].
    pub speed_rad_s: f64,
    /// Static load: gravity as a multiple of the model's [-].
    pub gravity_scale: f64,
}

impl Params {
    /// Crack depths [m].
    pub fn depth_m(&self) -> Vec<f64> {
        self.cracks.iter().map(|c| c.depth_m).collect()
    }

    /// This point's rotor on `base`, the sweep's model: its speed, gravity scale, cracks (ψ,
    /// depths, angles, places) and unbalance applied; the gain scales are applied by the caller
    /// (the reduced model scales them per trajectory).
    pub fn rotor(&self, base: &Rotor) -> Result<Rotor> {
        let mut spec = base.spec.clone();
        spec.speed = self.speed_rad_s;
        spec.gravity *= self.gravity_scale;
        spec.cracks.truncate(self.n_cracks);
        for (c, cp) in spec.cracks.iter_mut().zip(&self.cracks) {
            c.element = cp.element;
            c.position = cp.position_m;
            c.depth = cp.depth_m;
            c.angle = cp.angle_rad;
        }
        for ((disc, &e), &a) in spec.discs.iter_mut().zip(&self.eccentricity_m).zip(&self.eccentricity_angle_rad) {
            disc.eccentricity = e;
            disc.eccentricity_angle = a;
        }
        Rotor::new(spec)
    }

    /// This point's rotor with the gain scales applied to its AMBs (the full order's input).
    pub fn full_rotor(&self, base: &Rotor) -> Result<Rotor> {
        let mut spec = self.rotor(base)?.spec;
        for a in spec.ambs.iter_mut() {
            a.p_gain *= self.p_scale;
            a.d_gain *= self.d_scale;
        }
        Rotor::new(spec)
    }
}

pub(crate) fn bad(field: &str, value: impl ToString, allowed: impl Into<String>) -> Error {
    Error::invalid(field, value, allowed)
}

pub(crate) fn check_range(field: &str, vals: &[f64], lo: f64, hi: f64, open_lo: bool, unit: &str) -> Result<()> {
    for (i, &x) in vals.iter().enumerate() {
        let ok = if open_lo { x > lo } else { x >= lo } && x <= hi;
        if !ok {
            let l = if open_lo { "(" } else { "[" };
            return Err(bad(&format!("{field}[{i}]"), x, format!("must be in {l}{lo}, {hi}] {unit}")));
        }
    }
    Ok(())
}

/// Why a P-gain scale below `floor` ([`Rotor::p_scale_floor`]) is refused.
pub(crate) fn p_scale_rule(floor: f64) -> String {
    format!(
        "must be >= {floor:.6}: below it an AMB's closed-loop stiffness k_i P - k_s is not clearly positive (the rule of ambs[i].p_gain), so the rotor falls onto the magnet"
    )
}

/// The labels of crack `k` of `rotor` with its depth, angle (wrapped into [0, 2π)), element and
/// position replaced.
pub fn crack_params(rotor: &Rotor, element: usize, position_m: f64, depth_m: f64, angle_rad: f64) -> CrackParams {
    let d = rotor.element_diameter[element - 1];
    let angle_rad = wrap_angle(angle_rad);
    CrackParams { element, position_m, z_m: rotor.node_x[element - 1] + position_m, depth_m, a_over_d: depth_m / d, angle_rad }
}

/// A rotor-fixed angle [rad] wrapped into [0, 2π): the same place on the shaft, one way of
/// writing it (CR1 + ψ and drawn angles can pass a whole turn). An angle already in the range is
/// returned bit for bit.
pub fn wrap_angle(rad: f64) -> f64 {
    let w = rad.rem_euclid(std::f64::consts::TAU);
    // rem_euclid rounds a tiny negative angle up to 2π itself.
    if w >= std::f64::consts::TAU {
        0.0
    } else {
        w
    }
}

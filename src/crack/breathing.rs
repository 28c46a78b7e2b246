//! The breathing cycle of one crack under a constant moment rotating relative to it (reference
//! §7.2–7.3): for each angle φ between the moment and the crack's opening axis, the open part of
//! the crack (closure line), its open area fraction, and the 2×2 rotational (bending) stiffness of a
//! cracked Euler–Bernoulli element of length l relative to the intact EI/l.

use super::closure::{open_intervals, rotating_moment};
use super::flexibility::{q, CrackSection};
use crate::error::{Error, Result};
use nalgebra::Matrix2;
use serde::Serialize;

/// One point of the breathing cycle.
#[derive(Debug, Clone, Serialize)]
pub struct BreathingPoint {
    /// Angle φ of the moment relative to the crack [deg] (0: crack fully open).
    pub angle_deg: f64,
    /// Open intervals of the crack edge in units of the half-width b, x/b ∈ [−1, 1].
    pub open_intervals: Vec<(f64, f64)>,
    /// Closure-line position x_c/b when there is exactly one (partial) open interval (absent from
    /// JSON otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closure_line: Option<f64>,
    /// Open fraction of the crack edge (length of the open intervals / 2b) [-].
    pub open_fraction: f64,
    /// Open fraction of the crack area [-].
    pub open_area_fraction: f64,
    /// Rotational stiffness about ξ, in units of EI/l [-].
    pub k_xixi: f64,
    /// Rotational stiffness about η, in units of EI/l [-].
    pub k_etaeta: f64,
    /// Cross stiffness ξ–η, in units of EI/l [-].
    pub k_xieta: f64,
    /// Breathing function f = (1 − k_ξξ)/(1 − k_ξξ(open)) [-].
    pub breathing: f64,
    /// Cosine (Mayes) model (1 + cos φ)/2 for comparison [-].
    pub cosine_model: f64,
    /// Switching (Gasch) model: 1 for |φ| < 90°, else 0 [-].
    pub switching_model: f64,
}

/// Rotational stiffness block (units of EI/l) for a crack flexibility c (SI) and element length l.
fn rotational_block(sec: &CrackSection, c: &super::flexibility::Mat6, l: f64) -> Result<Matrix2<f64>> {
    let ei = sec.e * std::f64::consts::PI * sec.radius.powi(4) / 4.0;
    let f = Matrix2::new(l / ei + c[(q::MXI, q::MXI)], c[(q::MXI, q::META)], c[(q::META, q::MXI)], l / ei + c[(q::META, q::META)]);
    // The flexibility is positive definite for every section within the model limits; outside
    // them (EI overflowing to infinity, say) this is a numerical failure, never a panic.
    f.try_inverse()
        .map(|k| k * (l / ei))
        .filter(|k| k.iter().all(|v| v.is_finite()))
        .ok_or_else(|| Error::Numerical(format!("cracked-element flexibility is singular (EI = {ei:e} N m^2, l = {l} m)")))
}

/// The breathing cycle at the given angles [deg] for an element of length `l` [m].
pub fn cycle(sec: &CrackSection, l: f64, angles_deg: &[f64]) -> Result<Vec<BreathingPoint>> {
    let b = sec.half_width();
    let k_open = rotational_block(sec, &sec.flexibility_open(), l)?;
    angles_deg
        .iter()
        .map(|&deg| {
            let phi = deg.to_radians();
            let open = open_intervals(sec, &rotating_moment(1.0, phi));
            let c = sec.flexibility(&open);
            let k = rotational_block(sec, &c, l)?;
            let u: Vec<(f64, f64)> = open.iter().map(|&(a, c)| (a / b, c / b)).collect();
            let closure_line = match u.as_slice() {
                [(a, c)] if *a <= -1.0 + 1e-12 && *c < 1.0 - 1e-12 => Some(*c),
                [(a, c)] if *a > -1.0 + 1e-12 && *c >= 1.0 - 1e-12 => Some(*a),
                _ => None,
            };
            let wrapped = deg.rem_euclid(360.0);
            let dist = wrapped.min(360.0 - wrapped);
            Ok(BreathingPoint {
                angle_deg: deg,
                open_fraction: u.iter().map(|(a, c)| c - a).sum::<f64>() / 2.0 + 0.0,
                open_area_fraction: sec.open_area_fraction(&open) + 0.0,
                open_intervals: u.clone(),
                closure_line,
                k_xixi: k[(0, 0)],
                k_etaeta: k[(1, 1)],
                k_xieta: k[(0, 1)],
                breathing: (1.0 - k[(0, 0)]) / (1.0 - k_open[(0, 0)]),
                cosine_model: 0.5 * (1.0 + phi.cos()),
                switching_model: if dist < 90.0 { 1.0 } else { 0.0 },
            })
        })
        .collect()
}

//! The crack closure line (CCL): which strips of the crack are open, from the internal forces at
//! the crack section (reference §7.1, after Jun et al. 1992 and Darpe, Gupta & Chawla 2004).
//!
//! At the tip of strip x (α = α̃(x)) the total mode-I SIF is
//! K_I(x) = √(πα̃) [(F_z/(πR²) − 4 M_η x/(πR⁴)) F1(s̃) + 4 M_ξ r(x)/(πR⁴) F2(s̃)], s̃ = α̃/h.
//! Only its sign matters (K_I > 0 open). The open set is any union of intervals; the sign changes
//! are bracketed on a grid of [`SAMPLES`] points in θ (x = b sin θ) and located by bisection to
//! rounding, not read off the grid.

use super::flexibility::CrackSection;
use super::tada::{f1, f2};
use std::f64::consts::{FRAC_PI_2, PI};

/// Grid points used to bracket the sign changes of K_I along the crack edge.
pub const SAMPLES: usize = 181;

/// Mode-I generalized forces at the crack section, crack frame: axial force F_z [N], moments
/// M_ξ, M_η [N·m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeIForces {
    /// Axial force F_z [N] (tension positive).
    pub f_z: f64,
    /// Moment about ξ [N·m] (positive opens the crack).
    pub m_xi: f64,
    /// Moment about η [N·m].
    pub m_eta: f64,
}

/// K_I(x)/√(πα̃) at the tip of strip x [Pa]: its sign decides open (> 0) or closed.
pub fn tip_sif_sign(sec: &CrackSection, f: &ModeIForces, x: f64) -> f64 {
    let rr = sec.radius;
    let r = (rr * rr - x * x).max(0.0).sqrt();
    let s = sec.strip_depth(x) / (2.0 * r).max(f64::MIN_POSITIVE);
    (f.f_z / (PI * rr * rr) - 4.0 * f.m_eta * x / (PI * rr.powi(4))) * f1(s) + 4.0 * f.m_xi * r / (PI * rr.powi(4)) * f2(s)
}

/// The open part of the crack edge as disjoint intervals of x ⊂ [−b, b], sorted.
pub fn open_intervals(sec: &CrackSection, f: &ModeIForces) -> Vec<(f64, f64)> {
    open_intervals_sampled(sec, f, SAMPLES)
}

/// As [`open_intervals`] with `samples` bracketing points (≥ 3).
pub fn open_intervals_sampled(sec: &CrackSection, f: &ModeIForces, samples: usize) -> Vec<(f64, f64)> {
    let samples = samples.max(3);
    let b = sec.half_width();
    let g = |th: f64| tip_sif_sign(sec, f, b * th.sin());
    let th: Vec<f64> = (0..samples).map(|k| -FRAC_PI_2 + PI * k as f64 / (samples - 1) as f64).collect();
    let open: Vec<bool> = th.iter().map(|&t| g(t) > 0.0).collect();
    let mut out = Vec::new();
    let mut start = if open[0] { Some(-FRAC_PI_2) } else { None };
    for k in 0..samples - 1 {
        if open[k] != open[k + 1] {
            // Bisection on [th_k, th_k+1] to rounding.
            let (mut lo, mut hi) = (th[k], th[k + 1]);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (g(mid) > 0.0) == open[k] {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let root = 0.5 * (lo + hi);
            if open[k] {
                out.push((start.take().unwrap_or(-FRAC_PI_2), root));
            } else {
                start = Some(root);
            }
        }
    }
    if let Some(s) = start {
        out.push((s, FRAC_PI_2));
    }
    out.into_iter().map(|(a, c)| (b * a.sin(), b * c.sin())).collect()
}

/// The forces of the reference's breathing oracle (§7.2): a constant moment M0 rotating relative
/// to the crack, M_ξ = M0 cos φ, M_η = M0 sin φ, F_z = 0 (φ = 0: crack fully open).
pub fn rotating_moment(m0: f64, phi: f64) -> ModeIForces {
    ModeIForces { f_z: 0.0, m_xi: m0 * phi.cos(), m_eta: m0 * phi.sin() }
}

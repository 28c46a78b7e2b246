//! Closure-line tables: what makes C_crack of any open interval an O(1) look-up.
//!
//! For one depth, the cumulative strip integrals G(θ) = ∫_{−π/2}^{θ} w̄(θ') dθ' (x = b sin θ, w̄
//! the dimensionless strip density c̄ = c E' Rⁿ) are tabulated at [`POSITIONS`] closure-line
//! positions θ_k, uniformly in θ, together with their exact derivatives w̄(θ_k); between nodes
//! G is interpolated by cubic Hermite polynomials. C_crack(open = [x1, x2]) = G(θ2) − G(θ1).
//! [`DepthTables`] holds such tables on a grid of depth ratios and interpolates between depths by
//! 4-point Lagrange polynomials, so an ensemble with continuously varying depths can share them.
//! Interpolation errors measured in the tests are stated in `docs/CRACK.md`.

use super::flexibility::{CrackConstants, CrackSection, Mat6};
use crate::error::{Error, Result};
use std::f64::consts::{FRAC_PI_2, PI};

/// Closure-line positions per table (1° steps in θ).
pub const POSITIONS: usize = 181;

/// Table of one crack depth (dimensionless, independent of E and R).
#[derive(Debug, Clone)]
pub struct CrackTable {
    /// Depth ratio a/D.
    pub depth_ratio: f64,
    /// Poisson's ratio the table was built for.
    pub nu: f64,
    /// Constants the table was built with.
    pub constants: CrackConstants,
    /// Cumulative dimensionless flexibility at θ_k.
    pub cumulative: Vec<Mat6>,
    /// Its θ-derivative at θ_k.
    pub density: Vec<Mat6>,
}

fn theta(k: usize) -> f64 {
    -FRAC_PI_2 + PI * k as f64 / (POSITIONS - 1) as f64
}

/// A section of unit radius and unit E' with the given depth ratio (dimensionless tables).
pub fn unit_section(depth_ratio: f64, nu: f64, constants: CrackConstants) -> CrackSection {
    CrackSection { radius: 1.0, depth: 2.0 * depth_ratio, e: 1.0 - nu * nu, nu, constants }
}

impl CrackTable {
    /// Build the table for depth ratio a/D ∈ [0, 0.5].
    pub fn new(depth_ratio: f64, nu: f64, constants: CrackConstants) -> Self {
        if depth_ratio <= 0.0 {
            return CrackTable {
                depth_ratio,
                nu,
                constants,
                cumulative: vec![Mat6::zeros(); POSITIONS],
                density: vec![Mat6::zeros(); POSITIONS],
            };
        }
        let sec = unit_section(depth_ratio, nu, constants);
        let b = sec.half_width();
        let density: Vec<Mat6> = (0..POSITIONS).map(|k| sec.strip_density(b * theta(k).sin()) * (b * theta(k).cos())).collect();
        let mut cumulative = vec![Mat6::zeros(); POSITIONS];
        for k in 1..POSITIONS {
            cumulative[k] = cumulative[k - 1] + sec.flexibility_interval(b * theta(k - 1).sin(), b * theta(k).sin());
        }
        CrackTable { depth_ratio, nu, constants, cumulative, density }
    }

    /// Cumulative dimensionless flexibility G at closure-line position θ ∈ [−π/2, π/2].
    pub fn cumulative_at(&self, th: f64) -> Mat6 {
        hermite(&self.cumulative, &self.density, th)
    }

    /// Dimensionless C̄ of the open interval [x1/b, x2/b] (edge positions normalized by b).
    pub fn flexibility(&self, u1: f64, u2: f64) -> Mat6 {
        let (t1, t2) = (u1.clamp(-1.0, 1.0).asin(), u2.clamp(-1.0, 1.0).asin());
        if t2 <= t1 {
            return Mat6::zeros();
        }
        self.cumulative_at(t2) - self.cumulative_at(t1)
    }
}

/// Cubic Hermite interpolation of G with exact derivatives on the uniform θ grid.
fn hermite(g: &[Mat6], w: &[Mat6], th: f64) -> Mat6 {
    let h = PI / (POSITIONS - 1) as f64;
    let u = ((th + FRAC_PI_2) / h).clamp(0.0, (POSITIONS - 1) as f64);
    let k = (u.floor() as usize).min(POSITIONS - 2);
    let t = u - k as f64;
    let (h00, h10, h01, h11) =
        (2.0 * t.powi(3) - 3.0 * t * t + 1.0, t.powi(3) - 2.0 * t * t + t, -2.0 * t.powi(3) + 3.0 * t * t, t.powi(3) - t * t);
    g[k] * h00 + w[k] * (h10 * h) + g[k + 1] * h01 + w[k + 1] * (h11 * h)
}

/// Leading small-depth behaviour of every dimensionless entry: C̄ ∝ ā² b̄ (ā = a/R = 2 a/D,
/// b̄ = sqrt(ā(2 − ā))) times a function that is smooth (analytic) in ā. Interpolating
/// C̄/(ā² b̄) instead of C̄ removes the square-root behaviour near a = 0.
pub fn depth_scale(depth_ratio: f64) -> f64 {
    let a = 2.0 * depth_ratio;
    a * a * (a * (2.0 - a)).sqrt()
}

/// Tables on a grid of depth ratios Δ, 2Δ, …, 0.5, interpolated in depth by 4-point Lagrange
/// polynomials of C̄/(ā² b̄) (see `depth_scale`); below Δ the same cubic extrapolates that smooth
/// ratio toward a = 0.
#[derive(Debug, Clone)]
pub struct DepthTables {
    /// Grid spacing Δ of a/D.
    pub step: f64,
    /// One table per grid depth Δ, 2Δ, …, 0.5.
    pub tables: Vec<CrackTable>,
}

impl DepthTables {
    /// Build tables for a/D = step, 2 step, …, 0.5 (`step` must divide 0.5 into at least 4 steps).
    pub fn new(step: f64, nu: f64, constants: CrackConstants) -> Result<Self> {
        let n = (0.5 / step).round() as usize;
        if !(step > 0.0 && n >= 4 && ((n as f64) * step - 0.5).abs() < 1e-12) {
            return Err(Error::invalid("depth table step", step, "must divide 0.5 into at least 4 steps"));
        }
        let tables = (1..=n).map(|i| CrackTable::new(i as f64 * step, nu, constants)).collect();
        Ok(DepthTables { step, tables })
    }

    /// Lagrange weights of the 4 grid depths around a/D (first index into `tables`).
    pub fn weights(&self, depth_ratio: f64) -> (usize, [f64; 4]) {
        grid_weights(self.step, self.tables.len(), depth_ratio)
    }

    /// Dimensionless C̄ of the open interval [u1, u2] (x/b) for any a/D ∈ (0, 0.5].
    pub fn flexibility(&self, depth_ratio: f64, u1: f64, u2: f64) -> Mat6 {
        let (k0, w) = self.weights(depth_ratio);
        let g: Mat6 = (0..4)
            .map(|i| {
                let t = &self.tables[k0 + i];
                t.flexibility(u1, u2) * (w[i] / depth_scale(t.depth_ratio))
            })
            .sum();
        g * depth_scale(depth_ratio)
    }
}

/// Lagrange weights of the 4 grid depths around a/D on the grid Δ, 2Δ, …, nΔ (index of the first,
/// 0-based: grid index k holds depth (k + 1) Δ), for [`DepthTables`] and the reduced model's kernel.
pub fn grid_weights(step: f64, n: usize, depth_ratio: f64) -> (usize, [f64; 4]) {
    // Table k holds depth (k + 1) Δ.
    let u = depth_ratio / step - 1.0;
    let k0 = (u.floor() as isize - 1).clamp(0, n as isize - 4) as usize;
    let mut w = [0.0; 4];
    for (i, wi) in w.iter_mut().enumerate() {
        let mut p = 1.0;
        for j in 0..4 {
            if j != i {
                p *= (u - (k0 + j) as f64) / (i as f64 - j as f64);
            }
        }
        *wi = p;
    }
    (k0, w)
}

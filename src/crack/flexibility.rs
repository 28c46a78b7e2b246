//! Local flexibility of a transverse surface crack (Papadopoulos & Dimarogonas strip model).
//!
//! Strips of width dx parallel to η at ξ = x ∈ [−b, b], b = sqrt(a(2R − a)); strip height
//! h(x) = 2 r(x), r(x) = sqrt(R² − x²); local depth α̃(x) = r(x) − (R − a). Per unit generalized
//! force (Q = [F_ξ, F_η, F_z, M_ξ, M_η, M_z]) the SIFs of a strip at running depth α are
//! K = g · Q with (reference §3.1)
//!
//! - g_I   = √(πα) [F1(s) (0, 0, 1/(πR²), 0, −4x/(πR⁴), 0) + F2(s) (0, 0, 0, 4 r/(πR⁴), 0, 0)]
//! - g_II  = √(πα) F_II(s)  (0, κ/(πR²), 0, 0, 0, 2x/(πR⁴))
//! - g_III = √(πα) F_III(s) (κ/(πR²), 0, 0, 0, 0, −2r/(πR⁴))
//!
//! with s = α/h(x). Castigliano on U = ∫∫ (K_I² + K_II² + m K_III²)/E' dα dx gives every entry and
//! every sign from one expression (reference (★)):
//! C = (2/E') ∫_open ∫_0^α̃ [g_I g_Iᵀ + g_II g_IIᵀ + m g_III g_IIIᵀ] dα dx.
//! Because the x-dependence factors out, the inner α-integral reduces to five scalar integrals
//! ∫ α F1², ∫ α F1 F2, ∫ α F2², ∫ α F_II², ∫ α F_III² per strip.
//!
//! Outer integrals are taken in θ with x = b sin θ (removes the square-root end behaviour of r(x)
//! for a half-depth crack), composite Gauss–Legendre.

use super::tada::{f1, f2, f_ii, f_iii};
use crate::quadrature::{gauss_legendre_01, integrate};
use nalgebra::SMatrix;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// 6×6 matrix in the order [F_ξ, F_η, F_z, M_ξ, M_η, M_z].
pub type Mat6 = SMatrix<f64, 6, 6>;

/// Indices into Q.
pub mod q {
    /// Shear along the crack edge (mode III).
    pub const FXI: usize = 0;
    /// Shear normal to the crack edge (mode II).
    pub const FETA: usize = 1;
    /// Axial force.
    pub const FZ: usize = 2;
    /// Bending moment about ξ (opens the crack when positive).
    pub const MXI: usize = 3;
    /// Bending moment about η.
    pub const META: usize = 4;
    /// Torque.
    pub const MZ: usize = 5;
}

pub use crate::model::CrackConstants;

/// A cracked cross-section: geometry, material and constants.
#[derive(Debug, Clone, Copy)]
pub struct CrackSection {
    /// Shaft radius R [m].
    pub radius: f64,
    /// Crack depth a [m], 0 < a ≤ R.
    pub depth: f64,
    /// Young's modulus E [Pa].
    pub e: f64,
    /// Poisson's ratio ν [-].
    pub nu: f64,
    /// Open constants.
    pub constants: CrackConstants,
}

/// The five inner (α) integrals of one strip, ∫_0^α̃ α F_k F_l dα [m²].
#[derive(Debug, Clone, Copy, Default)]
struct Inner {
    f11: f64,
    f12: f64,
    f22: f64,
    fii: f64,
    fiii: f64,
}

const INNER_POINTS: usize = 32;
const OUTER_POINTS: usize = 10;

fn inner_rule() -> &'static [(f64, f64)] {
    static R: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    R.get_or_init(|| gauss_legendre_01(INNER_POINTS))
}

fn outer_rule() -> &'static [(f64, f64)] {
    static R: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    R.get_or_init(|| gauss_legendre_01(OUTER_POINTS))
}

impl CrackSection {
    /// Plane-strain modulus E' = E/(1 − ν²) [Pa].
    pub fn e_prime(&self) -> f64 {
        self.e / (1.0 - self.nu * self.nu)
    }

    /// Mode-III factor m.
    pub fn mode3(&self) -> f64 {
        self.constants.mode3_factor.unwrap_or(1.0 + self.nu)
    }

    /// Half-width b of the crack edge [m].
    pub fn half_width(&self) -> f64 {
        (self.depth * (2.0 * self.radius - self.depth)).sqrt()
    }

    /// Local crack depth α̃(x) of the strip at x [m] (≥ 0).
    pub fn strip_depth(&self, x: f64) -> f64 {
        ((self.radius * self.radius - x * x).max(0.0).sqrt() - (self.radius - self.depth)).max(0.0)
    }

    fn inner(&self, x: f64) -> Inner {
        let r = (self.radius * self.radius - x * x).max(0.0).sqrt();
        let h = 2.0 * r;
        let at = self.strip_depth(x);
        let mut acc = Inner::default();
        if at <= 0.0 {
            return acc;
        }
        for &(t, w) in inner_rule() {
            let al = at * t;
            let s = al / h;
            let (a1, a2, a3, a4) = (f1(s), f2(s), f_ii(s), f_iii(s));
            let ww = w * al;
            acc.f11 += ww * a1 * a1;
            acc.f12 += ww * a1 * a2;
            acc.f22 += ww * a2 * a2;
            acc.fii += ww * a3 * a3;
            acc.fiii += ww * a4 * a4;
        }
        let scale = at;
        acc.f11 *= scale;
        acc.f12 *= scale;
        acc.f22 *= scale;
        acc.fii *= scale;
        acc.fiii *= scale;
        acc
    }

    /// The strip density w(x) = (2/E') ∫_0^α̃ [g_I g_Iᵀ + g_II g_IIᵀ + m g_III g_IIIᵀ] dα, so that
    /// C = ∫_open w(x) dx [flexibility per m of crack edge].
    pub fn strip_density(&self, x: f64) -> Mat6 {
        use q::*;
        let rr = self.radius;
        let r = (rr * rr - x * x).max(0.0).sqrt();
        let inn = self.inner(x);
        let (k, m) = (self.constants.kappa, self.mode3());
        let a0 = 1.0 / (PI * rr * rr);
        let b0 = 1.0 / (PI * rr.powi(4));
        // Mode I: u1 (F1 part), u2 (F2 part).
        let mut u1 = [0.0; 6];
        u1[FZ] = a0;
        u1[META] = -4.0 * x * b0;
        let mut u2 = [0.0; 6];
        u2[MXI] = 4.0 * r * b0;
        let mut v = [0.0; 6];
        v[FETA] = k * a0;
        v[MZ] = 2.0 * x * b0;
        let mut t = [0.0; 6];
        t[FXI] = k * a0;
        t[MZ] = -2.0 * r * b0;
        let mut c = Mat6::zeros();
        for i in 0..6 {
            for j in 0..6 {
                c[(i, j)] = inn.f11 * u1[i] * u1[j]
                    + inn.f12 * (u1[i] * u2[j] + u2[i] * u1[j])
                    + inn.f22 * u2[i] * u2[j]
                    + inn.fii * v[i] * v[j]
                    + m * inn.fiii * t[i] * t[j];
            }
        }
        c[(META, META)] *= self.constants.c44_factor;
        // (√(πα))² = π α: the π is applied here, the α is inside the inner integrals.
        c * (2.0 * PI / self.e_prime())
    }

    /// The θ range (x = b sin θ) of the edge interval [x1, x2] and its number of 3.75° panels;
    /// `None` for an empty interval. Shared by every integral along the crack edge.
    fn edge_panels(&self, x1: f64, x2: f64) -> Option<(f64, f64, usize)> {
        let b = self.half_width();
        let (t1, t2) = ((x1 / b).clamp(-1.0, 1.0).asin(), (x2 / b).clamp(-1.0, 1.0).asin());
        (t2 > t1).then(|| (t1, t2, ((t2 - t1) / (PI / 48.0)).ceil().max(1.0) as usize))
    }

    /// Integral of the strip density over x ∈ [x1, x2] ⊂ [−b, b] [m/N, 1/N, rad/(N·m)].
    pub fn flexibility_interval(&self, x1: f64, x2: f64) -> Mat6 {
        let b = self.half_width();
        let Some((t1, t2, segments)) = self.edge_panels(x1, x2) else { return Mat6::zeros() };
        let mut out = Mat6::zeros();
        let h = (t2 - t1) / segments as f64;
        for kseg in 0..segments {
            let t0 = t1 + h * kseg as f64;
            for &(s, w) in outer_rule() {
                let th = t0 + h * s;
                out += self.strip_density(b * th.sin()) * (w * h * b * th.cos());
            }
        }
        out
    }

    /// C_crack of an open region given as a union of disjoint intervals of x [m].
    pub fn flexibility(&self, open: &[(f64, f64)]) -> Mat6 {
        open.iter().map(|&(a, b)| self.flexibility_interval(a, b)).sum()
    }

    /// C_crack of the fully open crack.
    pub fn flexibility_open(&self) -> Mat6 {
        let b = self.half_width();
        self.flexibility_interval(-b, b)
    }

    /// Dimensionless form c̄ = c · E' · R^n (n = 1 force–force, 2 force–moment, 3 moment–moment),
    /// the normalisation of the reference's §3.5 and of the public ROSS table.
    pub fn dimensionless(&self, c: &Mat6) -> Mat6 {
        Mat6::from_fn(|i, j| c[(i, j)] * self.e_prime() * self.radius.powi(1 + (i >= 3) as i32 + (j >= 3) as i32))
    }

    /// Open area fraction of the crack for an open region (area ∫ α̃ dx over open / total).
    pub fn open_area_fraction(&self, open: &[(f64, f64)]) -> f64 {
        let b = self.half_width();
        let rule = outer_rule();
        let area = |x1: f64, x2: f64| match self.edge_panels(x1, x2) {
            None => 0.0,
            Some((t1, t2, seg)) => integrate(rule, t1, t2, seg, |th| self.strip_depth(b * th.sin()) * b * th.cos()),
        };
        open.iter().map(|&(a, c)| area(a, c)).sum::<f64>() / area(-b, b)
    }
}

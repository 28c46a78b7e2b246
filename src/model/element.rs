//! The Euler–Bernoulli shaft element: 2 nodes, 6 DOFs each (order of [`super::dof`]), 12×12.
//!
//! All matrices come from one set of shape functions integrated by 5-point Gauss–Legendre
//! quadrature (exact for the polynomial degrees involved), so that no entry is typed by hand:
//! cubic Hermite interpolation of the two bending deflections, linear interpolation of the axial
//! displacement and the torsion angle. The kinematic links are θ_z = +v', θ_y = −w'.
//!
//! - mass: translational ρA, rotary inertia ρI of the cross-section, torsional ρJ (consistent);
//! - stiffness: bending EI in both planes, axial EA, torsion GJ;
//! - gyroscopic: distributed polar inertia ρJ = 2ρI, `G` such that the equation reads
//!   `M q̈ + ω G q̇ + …` (G skew-symmetric);
//! - circulatory matrix of material damping: `K_C = η_V · K_bend · 𝒥` (see [`circulatory`]).

use super::dof::{TX, TY, TZ, UX, UY, UZ};
use nalgebra::{SMatrix, SVector};

/// 12×12 element matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;
/// 12-vector of element DOFs or loads.
pub type Vec12 = SVector<f64, 12>;

/// Cross-section and material data of one element.
#[derive(Debug, Clone, Copy)]
pub struct ElementData {
    /// Length L [m].
    pub length: f64,
    /// Outer diameter D [m] (solid).
    pub diameter: f64,
    /// Young's modulus E [Pa].
    pub e: f64,
    /// Shear modulus G [Pa].
    pub g: f64,
    /// Density ρ [kg/m³].
    pub rho: f64,
}

impl ElementData {
    /// Area πD²/4 [m²].
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.diameter.powi(2) / 4.0
    }
    /// Second moment of area πD⁴/64 [m⁴].
    pub fn inertia(&self) -> f64 {
        std::f64::consts::PI * self.diameter.powi(4) / 64.0
    }
    /// Polar second moment πD⁴/32 [m⁴].
    pub fn polar(&self) -> f64 {
        2.0 * self.inertia()
    }
}

/// Gauss–Legendre 5-point rule on [0, 1]: (abscissa, weight).
const GAUSS5: [(f64, f64); 5] = [
    (0.046_910_077_030_668_004, 0.118_463_442_528_094_54),
    (0.230_765_344_947_158_45, 0.239_314_335_249_683_23),
    (0.5, 0.284_444_444_444_444_45),
    (0.769_234_655_052_841_6, 0.239_314_335_249_683_23),
    (0.953_089_922_969_332, 0.118_463_442_528_094_54),
];

/// The interpolation vectors of every field at local coordinate s ∈ [0, 1] (x = sL):
/// value rows such that field(x) = Nᵀ q_e.
struct Fields {
    v: Vec12,
    v2: Vec12,
    w: Vec12,
    w2: Vec12,
    ty: Vec12,
    tz: Vec12,
    u: Vec12,
    u1: Vec12,
    phi: Vec12,
    phi1: Vec12,
}

fn fields(s: f64, l: f64) -> Fields {
    // Cubic Hermite: H1 = 1 − 3s² + 2s³, H2 = L(s − 2s² + s³), H3 = 3s² − 2s³, H4 = L(s³ − s²).
    let h =
        [1.0 - 3.0 * s * s + 2.0 * s.powi(3), l * (s - 2.0 * s * s + s.powi(3)), 3.0 * s * s - 2.0 * s.powi(3), l * (s.powi(3) - s * s)];
    let h1 = [(-6.0 * s + 6.0 * s * s) / l, 1.0 - 4.0 * s + 3.0 * s * s, (6.0 * s - 6.0 * s * s) / l, 3.0 * s * s - 2.0 * s];
    let h2 = [(-6.0 + 12.0 * s) / (l * l), (-4.0 + 6.0 * s) / l, (6.0 - 12.0 * s) / (l * l), (6.0 * s - 2.0) / l];
    let mut f = Fields {
        v: Vec12::zeros(),
        v2: Vec12::zeros(),
        w: Vec12::zeros(),
        w2: Vec12::zeros(),
        ty: Vec12::zeros(),
        tz: Vec12::zeros(),
        u: Vec12::zeros(),
        u1: Vec12::zeros(),
        phi: Vec12::zeros(),
        phi1: Vec12::zeros(),
    };
    for (node, base) in [(0usize, 0usize), (1, 6)] {
        let (ht, hr) = (2 * node, 2 * node + 1);
        // v-plane: v = H u_y + H θ_z.
        f.v[base + UY] = h[ht];
        f.v[base + TZ] = h[hr];
        f.v2[base + UY] = h2[ht];
        f.v2[base + TZ] = h2[hr];
        f.tz[base + UY] = h1[ht];
        f.tz[base + TZ] = h1[hr];
        // w-plane: w = H u_z + H (−θ_y); θ_y = −w'.
        f.w[base + UZ] = h[ht];
        f.w[base + TY] = -h[hr];
        f.w2[base + UZ] = h2[ht];
        f.w2[base + TY] = -h2[hr];
        f.ty[base + UZ] = -h1[ht];
        f.ty[base + TY] = h1[hr];
        let (n, dn) = if node == 0 { (1.0 - s, -1.0 / l) } else { (s, 1.0 / l) };
        f.u[base + UX] = n;
        f.u1[base + UX] = dn;
        f.phi[base + TX] = n;
        f.phi1[base + TX] = dn;
    }
    f
}

fn integrate(l: f64, mut integrand: impl FnMut(&Fields) -> Mat12) -> Mat12 {
    let mut m = Mat12::zeros();
    for (s, w) in GAUSS5 {
        m += integrand(&fields(s, l)) * (w * l);
    }
    m
}

fn outer(a: &Vec12, b: &Vec12) -> Mat12 {
    a * b.transpose()
}

/// Consistent mass matrix with rotary inertia [kg, kg·m, kg·m²].
pub fn mass(d: &ElementData) -> Mat12 {
    let (ra, ri, rj) = (d.rho * d.area(), d.rho * d.inertia(), d.rho * d.polar());
    integrate(d.length, |f| {
        (outer(&f.v, &f.v) + outer(&f.w, &f.w) + outer(&f.u, &f.u)) * ra
            + (outer(&f.ty, &f.ty) + outer(&f.tz, &f.tz)) * ri
            + outer(&f.phi, &f.phi) * rj
    })
}

/// Bending part of the stiffness (both planes) [N/m, N, N·m].
pub fn stiffness_bending(d: &ElementData) -> Mat12 {
    let ei = d.e * d.inertia();
    integrate(d.length, |f| (outer(&f.v2, &f.v2) + outer(&f.w2, &f.w2)) * ei)
}

/// Full stiffness: bending + axial EA + torsion GJ.
pub fn stiffness(d: &ElementData) -> Mat12 {
    let (ea, gj) = (d.e * d.area(), d.g * d.polar());
    stiffness_bending(d) + integrate(d.length, |f| outer(&f.u1, &f.u1) * ea + outer(&f.phi1, &f.phi1) * gj)
}

/// Gyroscopic matrix G (equation term ω G q̇), skew-symmetric [kg·m²/rad per rad/s].
///
/// Per unit length the spinning shaft has polar inertia ρJ; the gyroscopic moments are
/// m_y = ρJ ω θ̇_z, m_z = −ρJ ω θ̇_y (the same law as a disc, [`super::disc`]).
pub fn gyroscopic(d: &ElementData) -> Mat12 {
    let rj = d.rho * d.polar();
    integrate(d.length, |f| (outer(&f.ty, &f.tz) - outer(&f.tz, &f.ty)) * rj)
}

/// The rotation-pair operator 𝒥 on the 12 element DOFs: (𝒥q)_y = q_z, (𝒥q)_z = −q_y for both
/// the displacement pair (u_y, u_z) and the rotation pair (θ_y, θ_z).
pub fn pair_rotation() -> Mat12 {
    let mut j = Mat12::zeros();
    for base in [0, 6] {
        j[(base + UY, base + UZ)] = 1.0;
        j[(base + UZ, base + UY)] = -1.0;
        j[(base + TY, base + TZ)] = 1.0;
        j[(base + TZ, base + TY)] = -1.0;
    }
    j
}

/// Circulatory matrix of material damping, `K_C = η_V K_bend 𝒥` (term ω K_C q).
///
/// Derivation: in the rotating frame the Kelvin–Voigt damping force is −η_V K q̇_rot. With
/// q_rot = R(ωt) q and Rᵀ dR/dφ = 𝒥 for every pair, the fixed-frame force is
/// −η_V K q̇ − ω η_V K 𝒥 q (K commutes with R for an axisymmetric shaft). Axial and torsional
/// motion are unaffected by the rotation, so only the bending part enters. K_C is skew-symmetric.
pub fn circulatory(d: &ElementData, eta_v: f64) -> Mat12 {
    stiffness_bending(d) * pair_rotation() * eta_v
}

/// Consistent nodal loads of a uniform distributed force per unit length (q_y, q_z, q_x) [N/m].
pub fn distributed_load(d: &ElementData, q_y: f64, q_z: f64, q_x: f64) -> Vec12 {
    let mut f = Vec12::zeros();
    for (s, w) in GAUSS5 {
        let fl = fields(s, d.length);
        f += (fl.v * q_y + fl.w * q_z + fl.u * q_x) * (w * d.length);
    }
    f
}

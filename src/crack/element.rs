//! The cracked 12×12 shaft element (reference §6), Euler–Bernoulli.
//!
//! In the crack frame (ξ, η, z) with node order [u_ξ, u_η, u_z, θ_ξ, θ_η, θ_z]:
//! total flexibility of the element clamped at node i and loaded at node j,
//! C = C0 + Sᵀ C_crack S, where C0 is the intact cantilever flexibility and S maps the node-j
//! forces Q to the crack-section forces for a crack at distance d from node j
//! (M_ξ,crack = M_ξ − d F_η, M_η,crack = M_η + d F_ξ; d = 0 is the literature's S = I).
//! K_rot = T C⁻¹ Tᵀ with the equilibrium matrix T (12×6). It is then written in our DOF order
//! (ξ ↔ y, η ↔ z, z ↔ x at crack angle 0) and rotated to the fixed frame by the crack angle φ:
//! K_fixed = Rᵀ K_rot R, with R the per-node rotation fixed → crack frame of both (y, z) pairs.
//! The crack's η axis points along (−sin φ, cos φ) in (y, z): +z at φ = 0.

use super::flexibility::Mat6;
use crate::error::{Error, Result};
use crate::model::dof::{TX, TY, TZ, UX, UY, UZ};
use crate::model::element::{ElementData, Mat12, Vec12};
use nalgebra::SMatrix;

/// Our local DOF index of each crack-frame index [u_ξ, u_η, u_z, θ_ξ, θ_η, θ_z].
pub const FRAME_TO_DOF: [usize; 6] = [UY, UZ, UX, TY, TZ, TX];

/// Intact cantilever flexibility C0 (Euler–Bernoulli) in the crack-frame order.
pub fn cantilever_flexibility(d: &ElementData) -> Mat6 {
    let (l, ei, ea, gj) = (d.length, d.e * d.inertia(), d.e * d.area(), d.g * d.polar());
    let mut c = Mat6::zeros();
    c[(0, 0)] = l.powi(3) / (3.0 * ei);
    c[(1, 1)] = l.powi(3) / (3.0 * ei);
    c[(0, 4)] = l * l / (2.0 * ei);
    c[(4, 0)] = l * l / (2.0 * ei);
    c[(1, 3)] = -l * l / (2.0 * ei);
    c[(3, 1)] = -l * l / (2.0 * ei);
    c[(3, 3)] = l / ei;
    c[(4, 4)] = l / ei;
    c[(2, 2)] = l / ea;
    c[(5, 5)] = l / gj;
    c
}

/// S: node-j forces → crack-section forces, crack at distance `d` from node j [m].
pub fn section_map(d: f64) -> Mat6 {
    let mut s = Mat6::identity();
    s[(3, 1)] = -d;
    s[(4, 0)] = d;
    s
}

/// Equilibrium matrix T (12×6): nodal forces [f_i; f_j] = T Q.
pub fn equilibrium_matrix(l: f64) -> SMatrix<f64, 12, 6> {
    let mut t = SMatrix::<f64, 12, 6>::zeros();
    for k in 0..6 {
        t[(k, k)] = -1.0;
        t[(6 + k, k)] = 1.0;
    }
    t[(3, 1)] = l;
    t[(4, 0)] = -l;
    t
}

/// Element index (our DOF order) of each crack-frame element index, for both nodes.
pub fn frame_index() -> [usize; 12] {
    std::array::from_fn(|f| 6 * (f / 6) + FRAME_TO_DOF[f % 6])
}

/// A cracked element with its crack flexibility, in the crack frame.
#[derive(Debug, Clone)]
pub struct CrackedElement {
    /// Total flexibility C = C0 + Sᵀ C_crack S (crack-frame order).
    pub flexibility: Mat6,
    /// Its inverse.
    pub stiffness_q: Mat6,
    /// S.
    pub section: Mat6,
    /// T.
    pub t: SMatrix<f64, 12, 6>,
}

impl CrackedElement {
    /// Element `d` with crack flexibility `c_crack` (SI, crack-frame order) at distance
    /// `dist_from_j` [m] from node j.
    /// A numerical error (never a panic) if the flexibility cannot be inverted, which does not
    /// happen for elements within the model limits (C0 is positive definite, Sᵀ C_crack S
    /// positive semi-definite).
    pub fn new(d: &ElementData, c_crack: &Mat6, dist_from_j: f64) -> Result<Self> {
        let s = section_map(dist_from_j);
        let c = cantilever_flexibility(d) + s.transpose() * c_crack * s;
        let k = c
            .try_inverse()
            .filter(|k| k.iter().all(|v| v.is_finite()))
            .ok_or_else(|| Error::Numerical("cracked-element flexibility is singular or not finite".into()))?;
        Ok(CrackedElement { flexibility: c, stiffness_q: k, section: s, t: equilibrium_matrix(d.length) })
    }

    /// Stiffness in our DOF order, crack frame (crack angle 0).
    pub fn stiffness_rotating(&self) -> Mat12 {
        let kf = self.t * self.stiffness_q * self.t.transpose();
        let map = frame_index();
        let mut k = Mat12::zeros();
        for i in 0..12 {
            for j in 0..12 {
                k[(map[i], map[j])] = kf[(i, j)];
            }
        }
        k
    }

    /// Crack-section forces Q_crack = S C⁻¹ Tᵀ q from element displacements `q_rot` (our DOF
    /// order, crack frame), in crack-frame order [F_ξ, F_η, F_z, M_ξ, M_η, M_z].
    pub fn section_forces(&self, q_rot: &Vec12) -> nalgebra::SVector<f64, 6> {
        let map = frame_index();
        let qf = nalgebra::SVector::<f64, 12>::from_fn(|f, _| q_rot[map[f]]);
        self.section * self.stiffness_q * self.t.transpose() * qf
    }
}

/// Per-node rotation fixed → crack frame by angle φ, on (u_y, u_z) and (θ_y, θ_z).
pub fn rotation(phi: f64) -> Mat12 {
    let (c, s) = (phi.cos(), phi.sin());
    let mut r = Mat12::identity();
    for base in [0, 6] {
        for (a, b) in [(UY, UZ), (TY, TZ)] {
            r[(base + a, base + a)] = c;
            r[(base + a, base + b)] = s;
            r[(base + b, base + a)] = -s;
            r[(base + b, base + b)] = c;
        }
    }
    r
}

/// K_fixed = Rᵀ K_rot R.
pub fn to_fixed(k_rot: &Mat12, phi: f64) -> Mat12 {
    let r = rotation(phi);
    r.transpose() * k_rot * r
}

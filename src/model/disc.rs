//! Rigid axisymmetric disc at a node: mass m on the three translations, diametral inertia I_d on
//! the two tilts, polar inertia I_p on the torsion, and the gyroscopic coupling of the tilts.
//!
//! For small tilts the spin axis is n ≈ (1, θ_z, −θ_y), so the spin angular momentum I_p ω n
//! changes at I_p ω (0, θ̇_z, −θ̇_y); the moment equations are I_d θ̈_y + I_p ω θ̇_z = M_y and
//! I_d θ̈_z − I_p ω θ̇_y = M_z, hence G[θ_y, θ_z] = +I_p, G[θ_z, θ_y] = −I_p.

use super::dof::{TX, TY, TZ, UX, UY, UZ};
use nalgebra::SMatrix;

/// 6×6 nodal matrix.
pub type Mat6 = SMatrix<f64, 6, 6>;

/// Nodal mass matrix of a disc [kg, kg·m²].
pub fn mass(m: f64, i_p: f64, i_d: f64) -> Mat6 {
    let mut a = Mat6::zeros();
    a[(UY, UY)] = m;
    a[(UZ, UZ)] = m;
    a[(UX, UX)] = m;
    a[(TY, TY)] = i_d;
    a[(TZ, TZ)] = i_d;
    a[(TX, TX)] = i_p;
    a
}

/// Nodal gyroscopic matrix of a disc (term ω G q̇).
pub fn gyroscopic(i_p: f64) -> Mat6 {
    let mut g = Mat6::zeros();
    g[(TY, TZ)] = i_p;
    g[(TZ, TY)] = -i_p;
    g
}

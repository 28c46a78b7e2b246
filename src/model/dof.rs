//! The DOF map. Node n owns global DOFs `6n .. 6n+6` in the order of the seed paper's generalized
//! forces: shear y, shear z, moment about y, moment about z, axial force, torsion, i.e.
//! `[u_y, u_z, θ_y, θ_z, u_x, θ_x]`. Rotations are right-handed about the fixed axes, so for
//! bending θ_z = +du_y/dx and θ_y = −du_z/dx.

/// DOFs per node.
pub const DOF_PER_NODE: usize = 6;
/// Lateral displacement along y (horizontal) [m].
pub const UY: usize = 0;
/// Lateral displacement along z (vertical, up) [m].
pub const UZ: usize = 1;
/// Rotation about y [rad] (θ_y = −du_z/dx).
pub const TY: usize = 2;
/// Rotation about z [rad] (θ_z = +du_y/dx).
pub const TZ: usize = 3;
/// Axial displacement along x [m].
pub const UX: usize = 4;
/// Torsional rotation about x [rad], relative to the rigid rotation ωt.
pub const TX: usize = 5;

/// Global index of local DOF `local` at `node`.
pub fn index(node: usize, local: usize) -> usize {
    DOF_PER_NODE * node + local
}

/// The motion group a DOF belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// u_y and θ_z (bending in the horizontal x–y plane).
    LateralY,
    /// u_z and θ_y (bending in the vertical x–z plane).
    LateralZ,
    /// u_x.
    Axial,
    /// θ_x.
    Torsional,
}

/// Group of a global DOF index.
pub fn group(global: usize) -> Group {
    match global % DOF_PER_NODE {
        UY | TZ => Group::LateralY,
        UZ | TY => Group::LateralZ,
        UX => Group::Axial,
        _ => Group::Torsional,
    }
}

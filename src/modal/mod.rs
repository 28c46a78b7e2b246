//! Modal analysis of the (uncracked) rotor: undamped modes, damped complex modes at a speed with
//! the AMBs linearized at the gravity operating point, Campbell table and critical speeds.
//!
//! Accuracy. The FE eigenproblem spans many orders of magnitude (rigid-body modes near 1 rad/s,
//! the highest axial and bending modes of 20 mm elements near 1e7 rad/s), so a backward-stable
//! eigensolver alone loses about 1e-6 relative accuracy on the low modes. Every reported mode is
//! therefore computed in two stages: (1) a dense eigensolver on the Jacobi-scaled problem (and the
//! balanced state matrix for damped modes) for all eigenvalues of each decoupled DOF block, then
//! (2) inverse iteration on the unscaled problem with the first eigenvalue as shift, and the
//! eigenvalue taken from the inverse-iteration quotient σ + 1/μ, whose error is a small fraction of
//! the already small shift error. Tests check the refined values against an independent Sturm
//! sequence count.

pub mod blocks;
pub mod campbell;
pub mod damped;
pub mod report;
pub mod undamped;

pub use campbell::{campbell, critical_speeds, CampbellRow, CriticalSpeed};
pub use damped::{damped_modes, DampedMode};
pub use report::{analyze, AmbStatic, ModalReport};
pub use undamped::{undamped_modes, undamped_modes_constrained, UndampedMode};

use crate::model::dof::{group, Group, TY, TZ, UY, UZ};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

/// What a mode mostly is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Lateral, (nearly) planar, mostly horizontal (y).
    LateralY,
    /// Lateral, (nearly) planar, mostly vertical (z).
    LateralZ,
    /// Lateral, whirling in the direction of rotation.
    ForwardWhirl,
    /// Lateral, whirling against the direction of rotation.
    BackwardWhirl,
    /// Axial.
    Axial,
    /// Torsional.
    Torsional,
}

impl ModeKind {
    /// True for the four lateral kinds.
    pub fn is_lateral(self) -> bool {
        matches!(self, ModeKind::LateralY | ModeKind::LateralZ | ModeKind::ForwardWhirl | ModeKind::BackwardWhirl)
    }

    /// Short label for tables.
    pub fn label(self) -> &'static str {
        match self {
            ModeKind::LateralY => "lateral y",
            ModeKind::LateralZ => "lateral z",
            ModeKind::ForwardWhirl => "forward",
            ModeKind::BackwardWhirl => "backward",
            ModeKind::Axial => "axial",
            ModeKind::Torsional => "torsional",
        }
    }
}

/// |whirl ratio| above which a lateral mode is labelled forward/backward rather than planar.
pub const WHIRL_LABEL_THRESHOLD: f64 = 0.5;

/// Classify a complex mode shape: returns the kind and the whirl ratio
/// (|f|² − |b|²)/(|f|² + |b|²) ∈ [−1, 1] of its lateral part (+1: circular forward whirl).
///
/// With time dependence e^{iωt}, the complex amplitudes (a_y, a_z) of a displacement pair give
/// y + i z = ½(a_y + i a_z) e^{iωt} + ½(conj(a_y) + i conj(a_z)) e^{−iωt}: forward amplitude
/// |a_y + i a_z|/2, backward |a_y − i a_z|/2. Both pairs (u_y, u_z) and (θ_y, θ_z) count,
/// weighted by the mass-matrix diagonal.
pub fn classify(m: &DMatrix<f64>, shape: &[Complex64]) -> (ModeKind, f64) {
    let n = shape.len();
    let mut e = [0.0; 4];
    for (i, s) in shape.iter().enumerate() {
        let w = m[(i, i)] * s.norm_sqr();
        e[match group(i) {
            Group::LateralY => 0,
            Group::LateralZ => 1,
            Group::Axial => 2,
            Group::Torsional => 3,
        }] += w;
    }
    let (mut fw, mut bw) = (0.0, 0.0);
    for node in 0..n / 6 {
        for (a, b) in [(UY, UZ), (TY, TZ)] {
            let (ia, ib) = (6 * node + a, 6 * node + b);
            let w = 0.5 * (m[(ia, ia)] + m[(ib, ib)]);
            let i = Complex64::i();
            fw += w * (shape[ia] + i * shape[ib]).norm_sqr();
            bw += w * (shape[ia] - i * shape[ib]).norm_sqr();
        }
    }
    let whirl = if fw + bw > 0.0 { (fw - bw) / (fw + bw) } else { 0.0 };
    let lat = e[0] + e[1];
    let kind = if e[2] > lat && e[2] >= e[3] {
        ModeKind::Axial
    } else if e[3] > lat && e[3] > e[2] {
        ModeKind::Torsional
    } else if whirl >= WHIRL_LABEL_THRESHOLD {
        ModeKind::ForwardWhirl
    } else if whirl <= -WHIRL_LABEL_THRESHOLD {
        ModeKind::BackwardWhirl
    } else if e[0] >= e[1] {
        ModeKind::LateralY
    } else {
        ModeKind::LateralZ
    };
    (kind, whirl)
}

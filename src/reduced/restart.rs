//! The periodic restart of the slow modes (`kernel::periodic_start`), host side: which modes are
//! slow ([`slow_modes`]) and each trajectory's restart matrices ([`restart_matrices`]), from the RK4
//! map over one revolution of the slow modes' own equations. `docs/REDUCED.md` §4 has the method
//! and its measurements.

use super::basis::Basis;
use super::kernel;
use crate::sim::restart::{pick_slow, revolution_map, state_matrix};
use nalgebra::DMatrix;
use std::f64::consts::TAU;

/// The slow modes of `basis` (`kernel::periodic_start`): modes that decay by less than
/// e^−[`SLOW_DECAY_PER_REV`] per revolution on their own (ζ ω_n T_rev = Cd_mm T_rev / 2), the
/// slowest `kernel::MAX_SLOW` of them, in mode order. A mode whose own RK4 map over a revolution
/// Φ_m (of η̈ + Cd_mm η̇ + Kd_mm η = 0) keeps an eigenvalue λ within `MIN_RESTART_GAP` of 1 (|1 − λ| < 1e-3: it neither
/// decays nor turns in a revolution) is left out: its periodic orbit is ill-determined.
pub fn slow_modes(basis: &Basis) -> Vec<usize> {
    let diag: Vec<(f64, f64)> = (0..basis.n_modes()).map(|m| (basis.kd[(m, m)], basis.cd[(m, m)])).collect();
    pick_slow(&diag, TAU / basis.omega, basis.h, basis.steps_per_rev, kernel::MAX_SLOW)
}

/// The restart matrices of the slow modes `slow` for one trajectory (`kernel::Traj::restart`):
/// M1 = (I − Φ)⁻¹ and M2 = M1 Φ, row-major, over x = (η_0, η̇_0, η_1, η̇_1, …), with Φ the RK4 map
/// over a revolution of the slow modes' coupled equations η̈_S + Cd' η̇_S + Kd' η_S = 0. Kd', Cd'
/// are the basis's Kd, Cd on the slow modes plus the trajectory's AMB gain change: the basis holds
/// the AMBs linearized with the nominal gains, and an axis whose gains are scaled adds the
/// stiffness ΔK = k_i ΔP and the damping ΔC = k_i ΔD at its journal (`gains`: per axis its global
/// DOF, ΔK [N/m], ΔC [N·s/m]), in the modes Ψ_aᵀ ΔK Φ_a. The residual flexibility's share of the
/// journal motion is left out (first order in the fixed-point iteration, as the cracks are). When
/// I − Φ has no usable inverse the restart is the identity (M1 = I, M2 = 0: no change).
pub fn restart_matrices(basis: &Basis, slow: &[usize], gains: &[(usize, f64, f64)]) -> Vec<f64> {
    let ns = slow.len();
    let n = 2 * ns;
    let (mut kd, mut cd) = (DMatrix::zeros(ns, ns), DMatrix::zeros(ns, ns));
    for (i, &mi) in slow.iter().enumerate() {
        for (j, &mj) in slow.iter().enumerate() {
            let (mut k, mut c) = (basis.kd[(mi, mj)], basis.cd[(mi, mj)]);
            for &(dof, dk, dc) in gains {
                let coupling = basis.psi_basis[(dof, mi)] * basis.phi[(dof, mj)];
                k += dk * coupling;
                c += dc * coupling;
            }
            (kd[(i, j)], cd[(i, j)]) = (k, c);
        }
    }
    let a = state_matrix(&kd, &cd);
    let phi = revolution_map(&a, basis.h, basis.steps_per_rev);
    let (m1, m2) = match (DMatrix::identity(n, n) - &phi).try_inverse() {
        Some(m1) if m1.iter().all(|x| x.is_finite()) => {
            let m2 = &m1 * &phi;
            (m1, m2)
        }
        _ => (DMatrix::identity(n, n), DMatrix::zeros(n, n)),
    };
    let mut out = Vec::with_capacity(2 * n * n);
    for m in [&m1, &m2] {
        out.extend((0..n * n).map(|x| m[(x / n, x % n)]));
    }
    out
}

//! The periodic restart of the slow modes (`kernel::periodic_start`), host side: which modes are
//! slow ([`slow_modes`]) and each trajectory's restart matrices ([`restart_matrices`]), from the RK4
//! map over one revolution of the slow modes' own equations. `docs/REDUCED.md` §4 has the method
//! and its measurements.

use super::basis::Basis;
use super::kernel;
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::TAU;

/// A mode is slow when it decays by less than e^−3 per revolution (ζ ω_n T_rev < 3): it would
/// carry the start's error for more than a few revolutions.
pub const SLOW_DECAY_PER_REV: f64 = 3.0;

/// Smallest distance |1 − λ| of a slow mode's one-revolution eigenvalues λ from 1: the periodic
/// orbit (I − Φ)⁻¹ p amplifies the forcing's error by 1/|1 − λ| (a mode that neither decays nor
/// turns in a revolution has no well-determined orbit). The rig's torsion mode at 1000 rad/s has
/// |1 − λ| ≈ ω_n T_rev = 0.0087.
pub const MIN_RESTART_GAP: f64 = 1e-3;

/// The slow modes of `basis` (`kernel::periodic_start`): modes that decay by less than
/// e^−[`SLOW_DECAY_PER_REV`] per revolution on their own (ζ ω_n T_rev = Cd_mm T_rev / 2), the
/// slowest `kernel::MAX_SLOW` of them, in mode order. A mode whose own RK4 map over a revolution
/// Φ_m (of η̈ + Cd_mm η̇ + Kd_mm η = 0) leaves I − Φ_m near singular (det < 1e-3: it neither
/// decays nor turns in a revolution) is left out: its periodic orbit is ill-determined.
pub fn slow_modes(basis: &Basis) -> Vec<usize> {
    let t_rev = TAU / basis.omega;
    let mut slow: Vec<(f64, usize)> = (0..basis.n_modes())
        .filter_map(|m| {
            let (kk, cc) = (basis.kd[(m, m)], basis.cd[(m, m)]);
            let decay = 0.5 * cc * t_rev;
            let own = rk4_revolution(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -kk, -cc]), basis.h, basis.steps_per_rev);
            // The eigenvalues λ of the 2 × 2 map: (I − Φ_m)⁻¹ amplifies by 1/|1 − λ|.
            let (tr, det) = (own[(0, 0)] + own[(1, 1)], own.determinant());
            let root = Complex64::new(tr * tr - 4.0 * det, 0.0).sqrt();
            let gap = [(tr + root) / 2.0, (tr - root) / 2.0].iter().map(|l| (1.0 - l).norm()).fold(f64::INFINITY, f64::min);
            (kk > 0.0 && decay < SLOW_DECAY_PER_REV && gap >= MIN_RESTART_GAP).then_some((decay, m))
        })
        .collect();
    slow.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut modes: Vec<usize> = slow.into_iter().take(kernel::MAX_SLOW).map(|(_, m)| m).collect();
    modes.sort_unstable();
    modes
}

/// Φ = R(hA)^N, the RK4 map over one revolution of ẋ = A x (N = `steps` a power of two, as the
/// kernel's steps per revolution are; R(z) = 1 + z + z²/2 + z³/6 + z⁴/24).
fn rk4_revolution(a: &DMatrix<f64>, h: f64, steps: usize) -> DMatrix<f64> {
    let z = a * h;
    let z2 = &z * &z;
    let mut phi = DMatrix::identity(a.nrows(), a.ncols()) + &z + &z2 / 2.0 + &z2 * &z / 6.0 + &z2 * &z2 / 24.0;
    let mut n = 1;
    while n < steps {
        phi = &phi * &phi;
        n *= 2;
    }
    phi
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
    let mut a = DMatrix::zeros(n, n);
    for (i, &mi) in slow.iter().enumerate() {
        a[(2 * i, 2 * i + 1)] = 1.0;
        for (j, &mj) in slow.iter().enumerate() {
            let (mut k, mut c) = (basis.kd[(mi, mj)], basis.cd[(mi, mj)]);
            for &(dof, dk, dc) in gains {
                let coupling = basis.psi_basis[(dof, mi)] * basis.phi[(dof, mj)];
                k += dk * coupling;
                c += dc * coupling;
            }
            a[(2 * i + 1, 2 * j)] = -k;
            a[(2 * i + 1, 2 * j + 1)] = -c;
        }
    }
    let phi = rk4_revolution(&a, basis.h, basis.steps_per_rev);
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

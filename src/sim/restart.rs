//! The slow modes of the full order and their periodic orbit: which modes of the linearized rotor
//! carry a start error for many revolutions ([`SlowModes::new`]), their map over a revolution
//! measured by trial revolutions ([`SlowModes::monodromy`]), and how far the state still is from
//! their periodic orbit at the end of a revolution ([`SlowModes::remaining`]), the jump of the
//! restart onto it. `docs/SIMULATION.md` § "Periodic orbits of the slow modes" has the method and
//! its measurements.
//!
//! Over one revolution the slow modes' state s = (η_0, η̇_0, η_1, η̇_1, …) goes s(T) ≈ J s(0) + p,
//! p the forcing of everything else. Its periodic orbit s* = J s* + p lies at
//! s* − s(T) = (I − J)⁻¹ J (s(T) − s(0)) = M2 Δs from the revolution's end: the sum Σ_{k≥1} Jᵏ Δs
//! of the drifts still to come, so M2 Δs is both the restart's jump (a Newton step of shooting on
//! the slow coordinates) and what a revolution-to-revolution criterion misses. The reduced model
//! restarts its slow modes the same way on its own exact linear map (`reduced::restart`); the
//! constants and the map of a linear system are shared.

use super::integrator::{FullOrder, Snapshot};
use crate::error::Result;
use crate::modal::undamped::undamped_modes;
use crate::model::assembly::{Assembly, LinearSystem};
use crate::model::statics::StaticState;
use crate::model::Rotor;
use nalgebra::{DMatrix, DVector};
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

/// Most slow modes of the full order (the slowest first): at 1000 rad/s the default rig has 12
/// (torsion and axial support modes, the four rigid-body modes on the AMBs, the bending and
/// elastic torsion modes up to 1 kHz, which still keep e^−1.0…e^−2.6 of an error per revolution).
pub const MAX_SLOW: usize = 16;

/// Undamped modes searched for slow ones: on the default rig the lowest 32 reach 5.5 kHz, and
/// the highest slow mode at 1000 rad/s is the 1018 Hz torsion mode (the next ones, 1.2–1.3 kHz,
/// lose e^−3.9 to e^−4.4 per revolution).
pub const SEARCHED_MODES: usize = 32;

/// Transient revolutions of the full order that may end with a periodic restart of its slow
/// modes, by default: the first ones in a row, each only when the revolution is not steady (a
/// converged run stops restarting by itself). Measured on the default rig with its cracks and
/// with a/D 0.3 both (`docs/SIMULATION.md`): steady after 7–9 revolutions at 500 rad/s, 14 at
/// 750 and 23–25 at 1000, where the restarts contract by about 0.45 each; 64 (the most) leaves
/// a margin there and costs nothing where fewer are needed. The reduced model has its own
/// default (`reduced::prepare::DEFAULT_PERIODIC_STARTS`).
pub const FULL_ORDER_PERIODIC_STARTS: usize = 64;

/// Most periodic restarts a run may ask for.
pub const MAX_PERIODIC_STARTS: usize = 64;

/// Φ = R(hA)^N, the RK4 map over one revolution of ẋ = A x (N = `steps` a power of two; R(z) =
/// 1 + z + z²/2 + z³/6 + z⁴/24). It is the reduced model's own discrete map, and for the full
/// order (HHT-α) e^{AT} to O((h ω)⁴) per step: at 512 steps per revolution the slowest modes'
/// h ω ≤ 0.03.
pub fn revolution_map(a: &DMatrix<f64>, h: f64, steps: usize) -> DMatrix<f64> {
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

/// Distance min |1 − λ| of the eigenvalues λ of a 2 × 2 revolution map from 1.
fn gap_from_one(phi: &DMatrix<f64>) -> f64 {
    let (tr, det) = (phi[(0, 0)] + phi[(1, 1)], phi.determinant());
    let root = Complex64::new(tr * tr - 4.0 * det, 0.0).sqrt();
    [(tr + root) / 2.0, (tr - root) / 2.0].iter().map(|l| (1.0 - l).norm()).fold(f64::INFINITY, f64::min)
}

/// The slow ones among modes given by their diagonal stiffness and damping (K_mm, C_mm) per
/// unit modal mass, integrated at step `h` and `steps` per revolution of `t_rev` [s]: those with
/// K_mm > 0 that decay by less than e^−[`SLOW_DECAY_PER_REV`] per revolution on their own
/// (C_mm T / 2) and whose own revolution map keeps |1 − λ| ≥ [`MIN_RESTART_GAP`]; the slowest
/// `max`, in mode order. One rule for the full order and the reduced model.
pub fn pick_slow(modes: &[(f64, f64)], t_rev: f64, h: f64, steps: usize, max: usize) -> Vec<usize> {
    let mut slow: Vec<(f64, usize)> = modes
        .iter()
        .enumerate()
        .filter_map(|(m, &(kk, cc))| {
            let decay = 0.5 * cc * t_rev;
            let slow_enough = kk > 0.0 && decay < SLOW_DECAY_PER_REV;
            // The eigenvalues λ of the 2 × 2 map: (I − Φ_m)⁻¹ amplifies by 1/|1 − λ|.
            let gap = || gap_from_one(&revolution_map(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -kk, -cc]), h, steps));
            (slow_enough && gap() >= MIN_RESTART_GAP).then_some((decay, m))
        })
        .collect();
    slow.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut chosen: Vec<usize> = slow.into_iter().take(max).map(|(_, m)| m).collect();
    chosen.sort_unstable();
    chosen
}

/// A = [[0, I], [−K, −C]] of η̈ + C η̇ + K η = 0 over (η_0, η̇_0, η_1, η̇_1, …).
pub fn state_matrix(k: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let ns = k.nrows();
    let mut a = DMatrix::zeros(2 * ns, 2 * ns);
    for i in 0..ns {
        a[(2 * i, 2 * i + 1)] = 1.0;
        for j in 0..ns {
            a[(2 * i + 1, 2 * j)] = -k[(i, j)];
            a[(2 * i + 1, 2 * j + 1)] = -c[(i, j)];
        }
    }
    a
}

/// M2 = (I − J)⁻¹ J of a revolution map J: `None` when an eigenvalue of J lies within
/// [`MIN_RESTART_GAP`] of 1 (the orbit would amplify the forcing's error by more than 1/gap, and
/// a rounding-level change would read as a drift) or I − J has no finite inverse.
fn orbit_map(j: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let gap = j.clone().complex_eigenvalues().iter().map(|l| (1.0 - l).norm()).fold(f64::INFINITY, f64::min);
    // NaN (a non-finite J) fails too.
    if gap.is_nan() || gap < MIN_RESTART_GAP {
        return None;
    }
    let m1 = (DMatrix::identity(j.nrows(), j.ncols()) - j).try_inverse().filter(|m| m.iter().all(|x| x.is_finite()))?;
    Some(m1 * j)
}

/// The slow modes of one full-order run and their revolution map.
#[derive(Debug, Clone)]
pub struct SlowModes {
    /// Mass-normalized shapes, one column per slow mode (n_dof × s).
    shapes: DMatrix<f64>,
    /// Projection onto their coordinates, Φᵀ M (s × n_dof).
    projection: DMatrix<f64>,
    /// Undamped natural frequencies ω_n [rad/s].
    omega: Vec<f64>,
    /// M2 = (I − J)⁻¹ J over s = (η_0, η̇_0, η_1, η̇_1, …), J the map of a revolution: the
    /// linear one of the slow modes' own equations at first, the measured monodromy once
    /// [`Self::monodromy`] has taken it.
    m2: DMatrix<f64>,
    /// M2 comes from a measured monodromy.
    measured: bool,
}

/// Relative size of a trial revolution's move in [`SlowModes::monodromy`]: ε_η = 1e-6 of the
/// largest slow coordinate at the start (on the default rig the gravity sag's, ~2e-4 m·√kg, so
/// ε ≈ 2e-10 m·√kg: 2e-4 of the vibration, linear to 1e-4 in the crack's breathing, and 1e6
/// above the f64 rounding of the coordinates), ε_η̇ = ω_n ε_η.
pub const MONODROMY_STEP: f64 = 1e-6;

impl SlowModes {
    /// The slow modes of `rotor` at its speed, integrated at step `h` [s] and `steps` per
    /// revolution: among the lowest [`SEARCHED_MODES`] undamped modes of the uncracked rotor
    /// with the AMBs linearized at the operating point `st`, those with ζ ω_n T < 3 (C_mm T / 2)
    /// whose own map keeps |1 − λ| ≥ [`MIN_RESTART_GAP`], the slowest [`MAX_SLOW`]; coupled
    /// through the projected K_L and C_L (gyroscopic, circulatory and AMB terms included). Empty
    /// when none is slow or the coupled I − Φ has no usable inverse.
    pub fn new(rotor: &Rotor, asm: &Assembly, st: &StaticState, h: f64, steps: usize) -> Result<Self> {
        let sys = LinearSystem::new(rotor, asm, rotor.spec.speed, &st.ambs);
        let t_rev = TAU / rotor.spec.speed;
        let modes = undamped_modes(&sys.m, &sys.k, SEARCHED_MODES)?;
        let diag: Vec<(f64, f64)> = modes
            .iter()
            .map(|m| if m.rigid_body { (0.0, 0.0) } else { (m.shape.dot(&(&sys.k * &m.shape)), m.shape.dot(&(&sys.c * &m.shape))) })
            .collect();
        let chosen = pick_slow(&diag, t_rev, h, steps, MAX_SLOW);
        let none = SlowModes {
            shapes: DMatrix::zeros(sys.m.nrows(), 0),
            projection: DMatrix::zeros(0, sys.m.nrows()),
            omega: vec![],
            m2: DMatrix::zeros(0, 0),
            measured: false,
        };
        if chosen.is_empty() {
            return Ok(none);
        }
        let shapes = DMatrix::from_columns(&chosen.iter().map(|&i| modes[i].shape.clone()).collect::<Vec<_>>());
        let (kd, cd) = (shapes.transpose() * &sys.k * &shapes, shapes.transpose() * &sys.c * &shapes);
        let ns = chosen.len();
        let a = state_matrix(&kd, &cd);
        let Some(m2) = orbit_map(&revolution_map(&a, h, steps)) else {
            return Ok(none);
        };
        Ok(SlowModes {
            projection: shapes.transpose() * &sys.m,
            omega: (0..ns).map(|i| kd[(i, i)].sqrt()).collect(),
            shapes,
            m2,
            measured: false,
        })
    }

    /// Measure the monodromy J of the slow coordinates over the revolution of `sim` that began
    /// at `start` and ended with slow state `end`, the run's state now: one trial revolution
    /// per coordinate j, from `start` with that coordinate moved by ε_j ([`MONODROMY_STEP`]),
    /// and one with no move through the same path ([`FullOrder::shift`], whose crack settle is
    /// the steps' own), J e_j = (s_j(T) − s_0(T)) / ε_j. It holds what the linear map of
    /// [`Self::new`] leaves out: the cracks' stiffness turning with the shaft, the AMB law's
    /// curvature, and the coupling to the other modes through gyroscopic, circulatory and AMB
    /// terms, which at 750 rad/s made restarts on the linear map grow (`docs/SIMULATION.md`).
    /// The run is put back where it was. Returns the trial revolutions integrated; M2 = (I −
    /// J)⁻¹ J is taken when every trial ran and J passes [`orbit_map`] (else M2 is kept).
    pub fn monodromy(&mut self, sim: &mut FullOrder, start: &Snapshot, end: &DVector<f64>) -> Result<usize> {
        let n = 2 * self.len();
        let now = sim.snapshot();
        sim.restore(start);
        let s0 = self.state(&sim.x, &sim.v);
        // The coordinates' size at either end of the revolution: a rotor without a static load
        // starts at rest, and its motion sets the scale.
        let scale = (0..self.len()).map(|i| s0[2 * i].abs().max(end[2 * i].abs())).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        let mut ends = Vec::with_capacity(n + 1);
        for c in 0..=n {
            let mut e = DVector::zeros(n);
            if c < n {
                e[c] = MONODROMY_STEP * scale * if c % 2 == 0 { 1.0 } else { self.omega[c / 2] };
            }
            sim.restore(start);
            let (dx, dv) = self.motion(&e);
            let ran = sim.shift(&dx, &dv).is_ok() && (0..sim.steps_per_rev).all(|_| sim.advance());
            if !ran {
                sim.restore(&now);
                return Ok(c + 1);
            }
            ends.push((self.state(&sim.x, &sim.v), e.iter().copied().fold(0.0, f64::max)));
        }
        sim.restore(&now);
        let base = &ends[n].0;
        let j = DMatrix::from_fn(n, n, |r, c| (ends[c].0[r] - base[r]) / ends[c].1);
        if let Some(m2) = orbit_map(&j) {
            self.m2 = m2;
            self.measured = true;
        }
        Ok(n + 1)
    }

    /// True when M2 comes from a measured monodromy ([`Self::monodromy`]).
    pub fn measured(&self) -> bool {
        self.measured
    }

    /// Number of slow modes.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// True when no mode is slow (nothing to restart, no drift to predict).
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Undamped natural frequencies of the slow modes [Hz].
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega.iter().map(|w| w / TAU).collect()
    }

    /// The slow modes' state (η_0, η̇_0, η_1, η̇_1, …) of displacements `x` and velocities `v`.
    pub fn state(&self, x: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
        let (eta, rate) = (&self.projection * x, &self.projection * v);
        DVector::from_fn(2 * self.len(), |r, _| if r % 2 == 0 { eta[r / 2] } else { rate[r / 2] })
    }

    /// How far the periodic orbit lies from `end`, the state at the end of a revolution that
    /// began at `start`: M2 (end − start), in the layout of [`Self::state`].
    pub fn remaining(&self, start: &DVector<f64>, end: &DVector<f64>) -> DVector<f64> {
        &self.m2 * (end - start)
    }

    /// The displacement and velocity changes of a slow-mode state change `delta`.
    pub fn motion(&self, delta: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let ns = self.len();
        let eta = DVector::from_fn(ns, |i, _| delta[2 * i]);
        let rate = DVector::from_fn(ns, |i, _| delta[2 * i + 1]);
        (&self.shapes * eta, &self.shapes * rate)
    }

    /// A bound of the motion at global DOF `dof` of a free slow-mode state `delta`: each mode's
    /// amplitude √(Δη² + (Δη̇/ω_n)²) times its shape there, summed (what the drift still to come
    /// can move that direction by, at any time of the revolution).
    pub fn bound_at(&self, delta: &DVector<f64>, dof: usize) -> f64 {
        (0..self.len()).map(|i| self.shapes[(dof, i)].abs() * delta[2 * i].hypot(delta[2 * i + 1] / self.omega[i])).sum()
    }

    /// Size of a restart's jump, Σ |Δη| + |Δη̇| / Ω over the slow modes (`speed` Ω [rad/s]), the
    /// restarts' guard: it must shrink while the fixed-point iteration converges.
    pub fn jump(&self, delta: &DVector<f64>, speed: f64) -> f64 {
        (0..self.len()).map(|i| delta[2 * i].abs() + delta[2 * i + 1].abs() / speed).sum()
    }
}

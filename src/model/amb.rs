//! Radial active magnetic bearing: force law, PD current control, linearization.
//!
//! Each bearing has two opposed electromagnet pairs, one on y and one on z. Per axis (reference
//! `crack-mechanics.md` §10.1, after Schweitzer & Maslen, "Magnetic Bearings"):
//!
//! F = k_m [ (i0 + i_c)² / (s0 − x)² − (i0 − i_c)² / (s0 + x)² ],  k_m = μ0 N² A cos α / 4,
//!
//! where x is the journal displacement toward the magnet fed with i0 + i_c (the `+y` or `+z`
//! magnet). The PD controller with collocated sensor gives i_c = i_static − (P x + D ẋ); coil
//! currents i0 ± i_c are limited to 0…i_max. At x = 0, i_c = i_c0 the law linearizes to
//! F ≈ F0 + k_i (i_c − i_c0) + k_s x with k_i = 4 k_m i0 / s0² and k_s = 4 k_m (i0² + i_c0²) / s0³.

use super::spec::AmbSpec;

/// Vacuum permeability μ0 [H/m] (the pre-2019 exact value; the CODATA 2018 value differs by 5e-10).
pub const MU0: f64 = 4.0e-7 * std::f64::consts::PI;

/// The force law of one axis of an AMB.
#[derive(Debug, Clone, Copy)]
pub struct AmbLaw {
    /// k_m = μ0 N² A cos α / 4 [N·m²/A²].
    pub k_m: f64,
    /// Nominal gap s0 [m].
    pub s0: f64,
    /// Bias current i0 [A].
    pub i0: f64,
    /// Coil current upper limit [A].
    pub i_max: f64,
    /// P gain [A/m].
    pub p: f64,
    /// D gain [A·s/m].
    pub d: f64,
}

/// Linearized bearing coefficients at an operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbLinear {
    /// Current stiffness k_i = ∂F/∂i_c [N/A].
    pub k_i: f64,
    /// Negative (open-loop) position stiffness k_s = ∂F/∂x [N/m] (F grows toward the magnet).
    pub k_s: f64,
    /// Closed-loop stiffness k_i P − k_s [N/m].
    pub k_eff: f64,
    /// Closed-loop damping k_i D [N·s/m].
    pub c_eff: f64,
}

impl AmbLaw {
    /// Build from the spec.
    pub fn new(a: &AmbSpec) -> Self {
        AmbLaw {
            k_m: MU0 * a.turns * a.turns * a.pole_area * a.pole_angle.cos() / 4.0,
            s0: a.nominal_gap,
            i0: a.bias_current,
            i_max: a.max_coil_current,
            p: a.p_gain,
            d: a.d_gain,
        }
    }

    /// Force [N] on the journal along +axis for displacement `x` [m] and control current `i_c` [A],
    /// with the coil currents i0 ± i_c clipped to 0…i_max.
    pub fn force(&self, x: f64, i_c: f64) -> f64 {
        let ip = (self.i0 + i_c).clamp(0.0, self.i_max);
        let im = (self.i0 - i_c).clamp(0.0, self.i_max);
        self.k_m * (ip * ip / (self.s0 - x).powi(2) - im * im / (self.s0 + x).powi(2))
    }

    /// Control current of the PD law, i_static − (P x + D ẋ) [A] (not yet saturated).
    pub fn control_current(&self, x: f64, xdot: f64, i_static: f64) -> f64 {
        i_static - (self.p * x + self.d * xdot)
    }

    /// Static control current that produces force `f` [N] with the journal centred: at x = 0 the law
    /// is exactly linear in i_c, F = k_i i_c.
    pub fn static_current(&self, f: f64) -> f64 {
        f / (4.0 * self.k_m * self.i0 / (self.s0 * self.s0))
    }

    /// Linearize at x = 0 with static control current `i_c0` [A].
    pub fn linearize(&self, i_c0: f64) -> AmbLinear {
        let k_i = 4.0 * self.k_m * self.i0 / (self.s0 * self.s0);
        let k_s = 4.0 * self.k_m * (self.i0 * self.i0 + i_c0 * i_c0) / self.s0.powi(3);
        AmbLinear { k_i, k_s, k_eff: k_i * self.p - k_s, c_eff: k_i * self.d }
    }
}

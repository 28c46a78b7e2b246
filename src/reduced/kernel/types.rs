//! The host-shared structs of the reduced-model kernel: twin of `shaders/reduced/types.wgsl`,
//! whose structs are these field for field (checked against naga's layout in the tests), with the
//! index helpers of the kept flexibility entries both sides share. The shared buffer's offsets,
//! the bindings and [`Control`] are in `layout.rs` (their WGSL is generated from there).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;

pub fn clamp_to<T: Real>(x: T, lo: T, hi: T) -> T {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// The mode group of Q index i ([`FLEX_ENTRIES`]): 0 for {F_z, M_ξ, M_η} (2, 3, 4), 1 for
/// {F_ξ, F_η, M_z} (0, 1, 5).
#[inline(always)]
pub const fn mode_group(i: usize) -> usize {
    (i < 2 || i == 5) as usize
}

/// Q index of member a (0…2, ascending) of mode group g.
#[inline(always)]
pub const fn group_member(g: usize, a: usize) -> usize {
    if g == 0 {
        2 + a
    } else {
        a + 3 * (a / 2)
    }
}

/// [`flex_entry`] of every pair of Q indices in one mode group (the others' unused), formed at
/// compile time: the hot loops look the index up instead of computing it.
const FLEX_INDEX: [[u8; 6]; 6] = {
    let mut t = [[0u8; 6]; 6];
    let mut i = 0;
    while i < 6 {
        let mut j = 0;
        while j < 6 {
            if mode_group(i) == mode_group(j) {
                let g = mode_group(i);
                let (pi, pj) = if g == 0 { (i - 2, j - 2) } else { (if i < 2 { i } else { 2 }, if j < 2 { j } else { 2 }) };
                let (a, b) = if pi <= pj { (pi, pj) } else { (pj, pi) };
                t[i][j] = (6 * g + a * (7 - a) / 2 + (b - a)) as u8;
            }
            j += 1;
        }
        i += 1;
    }
    t
};

/// Index of entry (i, j) of C_crack in its kept storage ([`FLEX_ENTRIES`]; i and j of one mode
/// group): 6 g + the upper-triangle index of their places in the group.
#[inline(always)]
pub fn flex_entry(i: usize, j: usize) -> usize {
    FLEX_INDEX[i][j] as usize
}

/// Sizes and offsets into the shared buffer (all `u32`; binding 0, read-only storage, on the GPU).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Layout {
    /// Kept modes.
    pub nm: u32,
    /// Cracks (0…2).
    pub ncr: u32,
    /// AMBs.
    pub na: u32,
    /// Discs.
    pub nd: u32,
    /// Displacement channels (4 + 2 na).
    pub nout: u32,
    /// Steps per revolution N.
    pub steps_per_rev: u32,
    /// Iterations of the local-force loop per stage.
    pub iterations: u32,
    /// 1: cracks always fully open; 0: breathing.
    pub open_mode: u32,
    /// Revolutions always integrated before the steady-state check.
    pub min_revs: u32,
    /// Revolutions before recording at the latest.
    pub max_revs: u32,
    /// Recorded revolutions.
    pub record_revs: u32,
    /// M_r⁻¹K_r (nm × nm, row-major).
    pub o_kd: u32,
    /// M_r⁻¹C_r.
    pub o_cd: u32,
    /// cos(2π j / 2N), j = 0…2N−1 (half steps).
    pub o_cos: u32,
    /// sin(2π j / 2N).
    pub o_sin: u32,
    /// sin θ_k at the closure-line nodes θ_k = −π/2 + π k/60.
    pub o_csin: u32,
    /// Start of each crack's block (see [`Layout::crack`]).
    pub o_crack: [u32; MAX_CRACKS],
    /// W^{ab}_{cd}: ((c ncr + d) 9 + 3a + b) 36 + 6i + j.
    pub o_w: u32,
    /// AMB axes (stride [`Layout::axis_stride`]).
    pub o_axis: u32,
    /// Disc axes: Ψ rows (stride nm).
    pub o_disc: u32,
    /// Ψᵀ C_L G at the disc axes (nm × 2nd): damping of the residual unbalance response.
    pub o_du: u32,
    /// Output channels (stride [`Layout::out_stride`]).
    pub o_out: u32,
    /// Depth table slots (stride [`SLOT`]).
    pub o_tab: u32,
    /// Steps between two samples of the decimated orbit (N / [`ORBIT_POINTS`]).
    pub orbit_every: u32,
    /// Slow modes restarted on their periodic response ([`periodic_start`]): how many.
    pub n_slow: u32,
    /// Revolutions at whose end they are restarted (the first `slow_revs`; 0: never).
    pub slow_revs: u32,
    /// Their mode indices (their restart matrices are per trajectory: [`Traj::restart`]).
    pub slow: [u32; MAX_SLOW],
    /// V^{ab}_{cd} = B_cᵀ P_a (G C_L G)_{cd} P_bᵀ B_d, laid out as W: the damping lag of the
    /// residual motion in the section forces (`docs/REDUCED.md` §3).
    pub o_v: u32,
    /// Padding to a multiple of 16 bytes.
    pub _pad: [u32; 4],
}

/// Per-trajectory data of one crack.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct TrajCrack<T> {
    /// cos α (rotor-fixed crack angle).
    pub ca: T,
    /// sin α.
    pub sa: T,
    /// Depth-interpolation weights of the 4 table slots (with the small-depth scaling).
    pub w: [T; 4],
    /// Dimensionless → SI factors 1/(E'R), 1/(E'R²), 1/(E'R³) (force–force, mixed, moment–moment).
    pub si_factors: [T; 3],
    /// Half-width b of the crack edge [m].
    pub b: T,
    /// R²/4 [m²] (weight of F_z in the K_I sign).
    pub r2q: T,
    /// ρ(θ_k) = r(x) F2/F1 at the closure nodes [m] (K_I sign: F_z R²/4 − M_η x + M_ξ ρ).
    pub rho: [T; CLOSURE_NODES],
}

/// Per-trajectory data of one disc's unbalance.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct TrajDisc<T> {
    /// m ε ω² [N].
    pub u: T,
    /// cos β (eccentricity angle).
    pub cb: T,
    /// sin β.
    pub sb: T,
}

/// Per-trajectory data of one AMB axis (exact force law relative to the static point).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct TrajAxis<T> {
    /// Static journal position x_s [m].
    pub xs: T,
    /// (P − P_nominal) x_s [A].
    pub dpx: T,
    /// P gain [A/m] of this trajectory.
    pub p: T,
    /// D gain [A·s/m].
    pub d: T,
    /// i0 + i_s (unclamped upper coil current at the static point) [A].
    pub up: T,
    /// i0 − i_s [A].
    pub um: T,
    /// Nominal gap s0 [m].
    pub s0: T,
    /// k_m [N·m²/A²].
    pub km: T,
    /// Coil current limit [A].
    pub imax: T,
    /// Nominal closed-loop stiffness k_eff [N/m] (in the modes; subtracted).
    pub keff: T,
    /// Nominal closed-loop damping c_eff [N·s/m].
    pub ceff: T,
    /// Static control current i_s = i_c0 − P_nominal x_s [A].
    pub ics: T,
}

/// Per-trajectory parameters.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Traj<T> {
    /// Time step h [s].
    pub h: T,
    /// Speed ω [rad/s].
    pub omega: T,
    /// Steady-state tolerance [-].
    pub tol: T,
    /// Cracks.
    pub crack: [TrajCrack<T>; MAX_CRACKS],
    /// Discs.
    pub disc: [TrajDisc<T>; MAX_DISCS],
    /// AMB axes.
    pub axis: [TrajAxis<T>; MAX_AXES],
    /// Backup clearance of each AMB [m].
    pub clearance: [T; MAX_AMBS],
    /// The slow modes' restart matrices with this trajectory's gains ([`periodic_start`]): M1
    /// then M2, each 2 n_slow × 2 n_slow row-major over the states (η_0, η̇_0, η_1, η̇_1, …) of
    /// [`Layout::slow`]'s modes.
    pub restart: [T; RESTART_FLOATS],
}

/// Integer per-trajectory parameters.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TrajInts {
    /// Depth table slot of each crack's 4 interpolation depths.
    pub slots: [[u32; 4]; MAX_CRACKS],
}

/// Per-trajectory state.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct State<T> {
    /// Modal coordinates η.
    pub eta: [T; MM],
    /// Modal velocities.
    pub v: [T; MM],
    /// AMB force corrections Δf [N] (warm start).
    pub df: [T; MAX_AXES],
    /// Crack openings δ (crack frame) [m, rad] (warm start).
    pub delta: [[T; 6]; MAX_CRACKS],
    /// Their rates δ̇ at the last stage [m/s, rad/s].
    pub ddelta: [[T; 6]; MAX_CRACKS],
    /// Section forces Q (crack frame) of the last stage.
    pub q: [[T; 6]; MAX_CRACKS],
    /// C_crack of the current open part, SI, kept entries ([`flex_entry`]).
    pub cf: [[T; FLEX_ENTRIES]; MAX_CRACKS],
    /// Open intervals in table coordinates τ ∈ [0, 180] (two at most).
    pub open: [[T; 4]; MAX_CRACKS],
    /// Revolution-to-revolution change at the last check per displacement channel.
    pub chg: [T; MAX_OUT],
    /// Current revolution's cos/sin sums per channel and harmonic: [c0, s0, c1, s1, …].
    pub cur: [[T; 2 * HARMONICS]; MAX_CHANNELS],
    /// Previous revolution's sums.
    pub prev: [[T; 2 * HARMONICS]; MAX_CHANNELS],
    /// Recorded sums.
    pub rec: [[T; 2 * HARMONICS]; MAX_CHANNELS],
    /// Current revolution's minimum per channel.
    pub mn: [T; MAX_CHANNELS],
    /// Maximum.
    pub mx: [T; MAX_CHANNELS],
    /// Decimated orbit: each displacement channel at the steps j · `orbit_every` of the last
    /// recorded revolution, j = 0…[`ORBIT_POINTS`]−1 (measured from the static equilibrium).
    pub orbit: [[T; ORBIT_POINTS]; MAX_OUT],
    /// Each slow mode's (η, η̇) at the start of the revolution ([`periodic_start`]).
    pub slow_start: [[T; 2]; MAX_SLOW],
    /// Opening rates δ̇ at the first stage of the current step (of the last step before that
    /// stage) [m/s, rad/s]: the reference of δ̈ in the rate of the damping lag ([`stage`]).
    pub rate_ref: [[T; 6]; MAX_CRACKS],
    /// Openings δ at the same stage [m, rad]: the reference of δ̇ in the damping lag.
    pub delta_ref: [[T; 6]; MAX_CRACKS],
    /// The last periodic restart's jump (`end_revolution`'s guard).
    pub restart_jump: T,
}

/// Integer per-trajectory state.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StateInts {
    /// Steps taken.
    pub steps: u32,
    /// Step within the current revolution.
    pub s: u32,
    /// [`PHASE_TRANSIENT`], [`PHASE_RECORD`] or [`PHASE_DONE`].
    pub phase: u32,
    /// Revolutions integrated before recording.
    pub revs: u32,
    /// Recorded revolutions so far.
    pub recorded: u32,
    /// 1 when the tolerance was met.
    pub steady: u32,
    /// [`FLAG_DIVERGED`] | touchdown bits.
    pub flags: u32,
    /// Failure code ([`FAIL_NONFINITE`], …).
    pub fail_code: u32,
    /// Step of the failure.
    pub fail_step: u32,
    /// Stages whose open part still changed in the last iteration.
    pub unconverged: u32,
    /// Stages in which an open part changed.
    pub updates: u32,
    /// Closure lines with more than two open intervals (merged).
    pub overflow: u32,
    /// Open intervals per crack.
    pub nint: [u32; MAX_CRACKS],
    /// Padding.
    pub _pad: [u32; 2],
}

// SAFETY: `Traj<T>` and `State<T>` are `#[repr(C)]` and, for T = f32 or f64, made of T and
// arrays and structs of T only: no padding, every bit pattern valid. They are uploaded to the GPU
// as they are (`shaders/reduced/types.wgsl` declares the same layout; checked against naga).
macro_rules! pod {
    ($($t:ty),*) => {$(
        unsafe impl bytemuck::Zeroable for $t {}
        unsafe impl bytemuck::Pod for $t {}
    )*};
}
pod!(
    Traj<f32>,
    Traj<f64>,
    State<f32>,
    State<f64>,
    TrajCrack<f32>,
    TrajCrack<f64>,
    TrajDisc<f32>,
    TrajDisc<f64>,
    TrajAxis<f32>,
    TrajAxis<f64>
);

impl<T: Real> State<T> {
    /// All zeros.
    pub fn zero() -> Self {
        State {
            eta: [T::ZERO; MM],
            v: [T::ZERO; MM],
            df: [T::ZERO; MAX_AXES],
            delta: [[T::ZERO; 6]; MAX_CRACKS],
            ddelta: [[T::ZERO; 6]; MAX_CRACKS],
            q: [[T::ZERO; 6]; MAX_CRACKS],
            cf: [[T::ZERO; FLEX_ENTRIES]; MAX_CRACKS],
            open: [[T::ZERO; 4]; MAX_CRACKS],
            chg: [T::ZERO; MAX_OUT],
            cur: [[T::ZERO; 2 * HARMONICS]; MAX_CHANNELS],
            prev: [[T::ZERO; 2 * HARMONICS]; MAX_CHANNELS],
            rec: [[T::ZERO; 2 * HARMONICS]; MAX_CHANNELS],
            mn: [T::ZERO; MAX_CHANNELS],
            mx: [T::ZERO; MAX_CHANNELS],
            orbit: [[T::ZERO; ORBIT_POINTS]; MAX_OUT],
            slow_start: [[T::ZERO; 2]; MAX_SLOW],
            rate_ref: [[T::ZERO; 6]; MAX_CRACKS],
            delta_ref: [[T::ZERO; 6]; MAX_CRACKS],
            restart_jump: T::ZERO,
        }
    }
}

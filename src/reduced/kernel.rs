//! One step of the reduced model, written loop for loop as the WGSL kernel will be: flat
//! buffers with fixed maximum sizes, no allocation, no nalgebra, generic over the precision
//! ([`Real`]: `f32` is the shader's twin, `f64` the reduced model's reference).
//!
//! Buffers (what the GPU uploads as they are):
//! - `shared: &[T]` with offsets in [`Layout`] (all `u32`): modal matrices, angle tables, per
//!   crack its operators B, H and basis rows, the crack–crack coupling W^{ab}, per AMB axis, disc
//!   axis and output channel their basis rows, and the closure-line tables of the depths in use;
//! - per trajectory: parameters [`Traj`] + [`TrajInts`], state [`State`] + [`StateInts`].
//!
//! Per RK4 stage ([`stage`]): unbalance forces from the angle tables; the cracks' rigid-body
//! inputs u0 = q_s + Φ_c η + G_cU f_U; the coupling E_cd = W_cd(φ_c, φ_d) − δ_cd H_c; then a
//! fixed number of iterations of: AMB corrections Δf from the exact force law, section forces Q
//! from (I − E C) Q = Bᵀ R (u0 + G_cA Δf), crack openings δ = C Q and forces g = Rᵀ B δ, the
//! closure line from the sign of K_I and C of the open part from the tables. The modal
//! acceleration follows. Derivation: `docs/REDUCED.md`.

// Index loops on purpose: the code mirrors the WGSL kernel loop for loop. Negated comparisons on
// purpose: `!(x > 0)` is also true for NaN, which must take the failure branch.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use crate::crack::table::POSITIONS;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Most modes (from the basis).
pub const MM: usize = super::basis::MAX_MODES;
/// Most cracks per trajectory in the kernel.
pub const MAX_CRACKS: usize = 2;
/// Most AMBs.
pub const MAX_AMBS: usize = 2;
/// Most AMB axes (y, z per AMB).
pub const MAX_AXES: usize = 2 * MAX_AMBS;
/// Most discs with unbalance.
pub const MAX_DISCS: usize = 4;
/// Displacement channels: node y, z, axial, torsion, then each AMB y, z.
pub const MAX_OUT: usize = 4 + MAX_AXES;
/// All channels: the displacement channels, then each AMB's control current y, z.
pub const MAX_CHANNELS: usize = MAX_OUT + MAX_AXES;
/// Harmonics 0X…8X.
pub const HARMONICS: usize = 9;
/// Samples of the decimated orbit per revolution: every displacement channel at shaft angles
/// 2π j / 64, j = 0…63, over the last recorded revolution. 64 resolves the orbit's shape up to
/// 31X (every harmonic the runs record is ≤ 8X) at 2 kB per trajectory in f32; steps per
/// revolution are ≥ 64 and powers of two, so the samples fall on steps.
pub const ORBIT_POINTS: usize = 64;
/// Most slow modes restarted on their periodic response ([`periodic_start`]).
pub const MAX_SLOW: usize = 4;
/// Closure-line nodes (bracketing grid, 3° in θ, as the full order's 61 samples).
pub const CLOSURE_NODES: usize = 61;
/// Table nodes per closure-line node interval (181 table positions = 60 × 3 + 1).
pub const TABLE_PER_NODE: usize = (POSITIONS - 1) / (CLOSURE_NODES - 1);
/// Unique entries of a symmetric 6×6.
pub const SYM: usize = 21;
/// Floats per depth table slot: cumulative G and density w at every table position.
pub const SLOT: usize = 2 * POSITIONS * SYM;
/// Illinois steps of a closure-line root inside its 3° bracket (to ~1e-12 of the bracket on the
/// smooth interpolant: measured in the tests).
pub const ROOT_STEPS: usize = 10;

/// A journal beyond this fraction of the nominal air gap stops the run ([`FAIL_GAP`]).
pub const GAP_FRACTION: f64 = 0.999;
/// Floor of a channel's peak-to-peak in the steady-state check (a channel that does not move).
pub const TINY: f64 = 1e-30;
/// `dt_ref` of a stage without a reference rate (the initial settle): the δ̈ term of the damping
/// lag's rate vanishes.
pub const NO_RATE_REFERENCE: f64 = 1e30;

/// Phase of a trajectory.
pub const PHASE_TRANSIENT: u32 = 0;
/// Recording the harmonics.
pub const PHASE_RECORD: u32 = 1;
/// Finished (recorded, or stopped).
pub const PHASE_DONE: u32 = 2;

/// Flag bit: the run diverged (stopped).
pub const FLAG_DIVERGED: u32 = 1;
/// Flag bit of AMB `a`'s touchdown: `FLAG_TOUCHDOWN << a`.
pub const FLAG_TOUCHDOWN: u32 = 2;

/// Failure code: non-finite state.
pub const FAIL_NONFINITE: u32 = 1;
/// Failure code: a journal at the magnet (|x| ≥ 0.999 s0).
pub const FAIL_GAP: u32 = 2;
/// Failure code: singular crack system.
pub const FAIL_SINGULAR: u32 = 3;
/// Failure code: the device cut the kernel's loops short (never set by this mirror). Mesa's
/// llvmpipe (lavapipe) gives all the loops of one shader invocation 65535 passes in all
/// (`LP_MAX_TGSI_LOOP_ITERATIONS`, one shared counter) and then silently ends every loop after
/// its current pass; [`loops_complete`] at the end of [`advance`] detects it.
pub const FAIL_LOOP_LIMIT: u32 = 4;

/// The floating-point type of a kernel instance.
pub trait Real:
    Copy
    + PartialOrd
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Send
    + Sync
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// "f32" or "f64".
    const NAME: &'static str;
    /// A closure-line end that moved by at most this much (table units τ, 1° each) keeps the
    /// crack's flexibility: 1e-8° in f64; 1e-4° in f32 (several ulps of τ ≈ 100).
    const CLOSE_TOL: Self;
    /// Smallest steady-state tolerance this precision honours (a requested one below it is
    /// raised to it): 0 in f64; 1e-4 in f32, where the revolution-to-revolution change of the
    /// torsion (and axial) channels has a rounding floor of 1e-5…3e-5 on the default rig (9e-7
    /// before the damping lag's reference openings carried rounding from step to step): their
    /// slow support modes lose 4.6e-4 of an error per step, so f32 rounding of ≈ ε/4.6e-4 ≈ 1.3e-4
    /// of their amplitude is never damped out (`docs/REDUCED.md` §4).
    const STEADY_FLOOR: f64;
    /// Floor of a channel's own motion in the steady-state check, relative to the largest
    /// displacement channel's peak-to-peak (`end_revolution`): a channel below it (one no load
    /// drives, e.g. axial and torsion without gravity at ψ = 90°) carries only the rounding of the
    /// shared modal state, and its change is judged against the largest channel's peak-to-peak
    /// instead of its own. 1e-12 in f64, 1e-6 in f32: measured rounding of such channels on the
    /// default rig without gravity at ψ = 90° is 1e-19 (f64) and 3e-12 (f32) of the largest
    /// channel, ≥ 1e6 below the floors; the smallest channel a load drives on the default rig
    /// (the journals at 0.5 rad/s) is 3e-5 of it, above both (`docs/REDUCED.md` §4).
    const MOTION_FLOOR: f64;
    /// From f64 (rounded to nearest).
    fn of(x: f64) -> Self;
    /// To f64 (exact).
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// Largest integer ≤ x.
    fn floor(self) -> Self;
    /// Finite (not NaN or ±∞).
    fn finite(self) -> bool;
}

macro_rules! real {
    ($t:ty, $name:literal, $tol:literal, $floor:literal, $motion:literal) => {
        impl Real for $t {
            const CLOSE_TOL: Self = $tol;
            const STEADY_FLOOR: f64 = $floor;
            const MOTION_FLOOR: f64 = $motion;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const NAME: &'static str = $name;
            fn of(x: f64) -> Self {
                x as $t
            }
            fn to_f64(self) -> f64 {
                self as f64
            }
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            fn floor(self) -> Self {
                <$t>::floor(self)
            }
            fn finite(self) -> bool {
                <$t>::is_finite(self)
            }
        }
    };
}
real!(f32, "f32", 0.0, 1e-4, 1e-6);
real!(f64, "f64", 0.0, 0.0, 1e-12);

fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Index of entry (i, j) of a symmetric 6×6 in its 21-entry upper-triangle storage.
pub fn sym(i: usize, j: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    i * (13 - i) / 2 + (j - i)
}

/// Sizes and offsets into the shared buffer (all `u32`, one uniform on the GPU).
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
    /// Their mode indices.
    pub slow: [u32; MAX_SLOW],
    /// Their restart matrices M1, M2 (8 per slow mode, row-major: M1 then M2).
    pub o_slow: u32,
    /// V^{ab}_{cd} = B_cᵀ P_a (G C_L G)_{cd} P_bᵀ B_d, laid out as W: the damping lag of the
    /// residual motion in the section forces (`docs/REDUCED.md` §3).
    pub o_v: u32,
    /// Padding to a multiple of 16 bytes.
    pub _pad: [u32; 2],
}

/// Offsets inside one crack's block. Every crack coupling is precomputed in f64 through the
/// rotation R(φ) = P0 + cos φ P1 + sin φ P2 (index a = 0, 1, 2 below), so that the kernel never
/// forms element-DOF differences (the near-rigid torsion mode of a soft drive differs by 3e-7
/// across an element: f32 would lose it).
#[derive(Debug, Clone, Copy)]
pub struct CrackOffsets {
    /// Bᵀ P_a Φ_c (3 × 6 × nm): section forces from modal coordinates.
    pub y: usize,
    /// Bᵀ P_a q_s,c (3 × 6): from the static equilibrium.
    pub ys: usize,
    /// Bᵀ P_a G_cU (3 × 6 × 2nd): from the unbalance forces.
    pub yu: usize,
    /// Bᵀ P_a G_cA (3 × 6 × 2na): from the AMB corrections.
    pub ya: usize,
    /// Ψ_cᵀ P_aᵀ B (3 × nm × 6): modal force of the opening δ.
    pub pm: usize,
    /// (Ψᵀ C_L G)_c P_aᵀ B (3 × nm × 6): damping of the residual motion caused by δ.
    pub pd: usize,
    /// H (6 × 6).
    pub h: usize,
}

/// Offsets inside one AMB axis's block.
#[derive(Debug, Clone, Copy)]
pub struct AxisOffsets {
    /// Φ row (nm).
    pub phi: usize,
    /// Ψ row (nm).
    pub psi: usize,
    /// G row × disc axes (2nd).
    pub gu: usize,
    /// G row × AMB axes (2na).
    pub ga: usize,
    /// G row × crack k's L_c P_aᵀ B (per crack 3 × 6).
    pub gc: usize,
    /// (G C_L G) row × crack k's L_c P_aᵀ B (per crack 3 × 6): the damping lag of the residual.
    pub gl: usize,
}

/// Offsets inside one output channel's block.
#[derive(Debug, Clone, Copy)]
pub struct OutOffsets {
    /// Φ row (nm).
    pub phi: usize,
    /// G row × disc axes.
    pub gu: usize,
    /// G row × AMB axes.
    pub ga: usize,
    /// G row × crack k's L_c P_aᵀ B (per crack 3 × 6).
    pub gc: usize,
    /// (G C_L G) row × crack k's L_c P_aᵀ B (per crack 3 × 6): the damping lag of the residual.
    pub gl: usize,
}

impl Layout {
    /// Floats of one crack block.
    pub fn crack_stride(&self) -> usize {
        let (nm, nu, nx) = (self.nm as usize, 2 * self.nd as usize, 2 * self.na as usize);
        54 * nm + 18 + 18 * nu + 18 * nx + 36
    }
    /// Offsets of crack `k`.
    pub fn crack(&self, k: usize) -> CrackOffsets {
        let (nm, nu, nx) = (self.nm as usize, 2 * self.nd as usize, 2 * self.na as usize);
        let y = self.o_crack[k] as usize;
        let ys = y + 18 * nm;
        let yu = ys + 18;
        let ya = yu + 18 * nu;
        let pm = ya + 18 * nx;
        let pd = pm + 18 * nm;
        CrackOffsets { y, ys, yu, ya, pm, pd, h: pd + 18 * nm }
    }
    /// Floats of one AMB axis block.
    pub fn axis_stride(&self) -> usize {
        2 * self.nm as usize + 2 * self.nd as usize + 2 * self.na as usize + 36 * self.ncr as usize
    }
    /// Offsets of AMB axis `a` (2 × AMB + 0 for y, + 1 for z).
    pub fn axis(&self, a: usize) -> AxisOffsets {
        let (nm, nd, na) = (self.nm as usize, self.nd as usize, self.na as usize);
        let o = self.o_axis as usize + a * self.axis_stride();
        let gc = o + 2 * nm + 2 * nd + 2 * na;
        AxisOffsets { phi: o, psi: o + nm, gu: o + 2 * nm, ga: o + 2 * nm + 2 * nd, gc, gl: gc + 18 * self.ncr as usize }
    }
    /// Floats of one output block.
    pub fn out_stride(&self) -> usize {
        self.nm as usize + 2 * self.nd as usize + 2 * self.na as usize + 36 * self.ncr as usize
    }
    /// Offsets of output channel `o`.
    pub fn out(&self, o: usize) -> OutOffsets {
        let (nm, nd, na) = (self.nm as usize, self.nd as usize, self.na as usize);
        let b = self.o_out as usize + o * self.out_stride();
        let gc = b + nm + 2 * nd + 2 * na;
        OutOffsets { phi: b, gu: b + nm, ga: b + nm + 2 * nd, gc, gl: gc + 18 * self.ncr as usize }
    }
    /// Offset of W^{ab}_{cd}.
    pub fn w(&self, c: usize, d: usize, a: usize, b: usize) -> usize {
        self.o_w as usize + (((c * self.ncr as usize + d) * 9) + 3 * a + b) * 36
    }
    /// Offset of V^{ab}_{cd} (the same layout as W).
    pub fn v(&self, c: usize, d: usize, a: usize, b: usize) -> usize {
        self.o_v as usize + (((c * self.ncr as usize + d) * 9) + 3 * a + b) * 36
    }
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
    pub si: [T; 3],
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
    /// C_crack of the current open part, SI, symmetric storage.
    pub cf: [[T; SYM]; MAX_CRACKS],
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
            cf: [[T::ZERO; SYM]; MAX_CRACKS],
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
        }
    }
}

/// Exact AMB force law of one axis relative to the static point, without cancellation:
/// returns (Δf, i_c): the correction f_AMB(x_s + p, ṗ) − f_AMB(x_s, 0) + k_eff p + c_eff ṗ [N]
/// (what the nominal linear law in the modes misses) and the control-current change i_c − i_s [A]
/// (the static current i_s is added on the host in f64: in f32 it would swamp the change).
/// With F = k_m (A² − B²), A = i₊/(s0 − x), B = i₋/(s0 + x), A − A_s is formed from the current
/// change and p directly (no difference of two large forces).
pub fn amb_axis<T: Real>(a: &TrajAxis<T>, p: T, pdot: T) -> (T, T) {
    let x = a.xs + p;
    let dip = -a.dpx - a.p * p - a.d * pdot;
    let lo = T::ZERO;
    let ups = clamp(a.up, lo, a.imax);
    let ums = clamp(a.um, lo, a.imax);
    let up = a.up + dip;
    let um = a.um - dip;
    let in_p = a.up >= lo && a.up <= a.imax && up >= lo && up <= a.imax;
    let in_m = a.um >= lo && a.um <= a.imax && um >= lo && um <= a.imax;
    let dp = if in_p { dip } else { clamp(up, lo, a.imax) - ups };
    let dm = if in_m { -dip } else { clamp(um, lo, a.imax) - ums };
    let ip = ups + dp;
    let im = ums + dm;
    let gp = a.s0 - x;
    let gps = a.s0 - a.xs;
    let gm = a.s0 + x;
    let gms = a.s0 + a.xs;
    let aa = ip / gp;
    let aas = ups / gps;
    let da = (dp * gps + ups * p) / (gp * gps);
    let bb = im / gm;
    let bbs = ums / gms;
    let db = (dm * gms - ums * p) / (gm * gms);
    let df = a.km * (da * (aa + aas) - db * (bb + bbs)) + a.keff * p + a.ceff * pdot;
    (df, dip)
}

/// Lagrange weights at local coordinate t ∈ [0, 3] on 4 unit-spaced nodes.
fn lagrange4<T: Real>(t: T) -> [T; 4] {
    let one = T::ONE;
    let two = T::of(2.0);
    let three = T::of(3.0);
    let six = T::of(6.0);
    [
        -((t - one) * (t - two) * (t - three)) / six,
        t * (t - two) * (t - three) / two,
        -(t * (t - one) * (t - three)) / two,
        t * (t - one) * (t - two) / six,
    ]
}

/// Sign function of K_I at closure-grid coordinate u ∈ [0, 60] (interpolated between nodes;
/// exact at the nodes): F_z R²/4 − M_η b sin θ + M_ξ ρ(θ).
fn kin_sign<T: Real>(tc: &TrajCrack<T>, csin: &[T], fz: T, mxi: T, meta: T, k: usize, u: T) -> T {
    let j0 = if k == 0 { 0 } else { (k - 1).min(CLOSURE_NODES - 4) };
    let l = lagrange4(u - T::of(j0 as f64));
    let mut sn = T::ZERO;
    let mut rho = T::ZERO;
    for i in 0..4 {
        sn += l[i] * csin[j0 + i];
        rho += l[i] * tc.rho[j0 + i];
    }
    fz * tc.r2q - meta * tc.b * sn + mxi * rho
}

/// The open part of a crack from its section forces Q: at most two intervals in table
/// coordinates τ ∈ [0, 180] (τ = 3u); returns (count, ends, overflowed).
pub fn closure_line<T: Real>(tc: &TrajCrack<T>, csin: &[T], q: &[T; 6]) -> (u32, [T; 4], bool) {
    let (fz, mxi, meta) = (q[2], q[3], q[4]);
    let node = |k: usize| fz * tc.r2q - meta * tc.b * csin[k] + mxi * tc.rho[k] > T::ZERO;
    let mut ends = [T::ZERO; 4];
    let mut n = 0u32;
    let mut overflow = false;
    let mut open = node(0);
    let mut start = T::ZERO;
    let tpn = T::of(TABLE_PER_NODE as f64);
    let half = T::of(0.5);
    for k in 0..CLOSURE_NODES - 1 {
        let next = node(k + 1);
        if next != open {
            // Illinois (modified regula falsi) on the bracket [k, k + 1]: superlinear, and the
            // bracket never opens (the interpolant is exact at the nodes).
            let mut lo = T::of(k as f64);
            let mut hi = T::of((k + 1) as f64);
            let mut flo = kin_sign(tc, csin, fz, mxi, meta, k, lo);
            let mut fhi = kin_sign(tc, csin, fz, mxi, meta, k, hi);
            let mut side = 0i32;
            let mut root = half * (lo + hi);
            for _ in 0..ROOT_STEPS {
                let den = fhi - flo;
                let mut x = if den != T::ZERO { hi - fhi * (hi - lo) / den } else { half * (lo + hi) };
                if !(x > lo && x < hi) {
                    x = half * (lo + hi);
                }
                let fx = kin_sign(tc, csin, fz, mxi, meta, k, x);
                root = x;
                if fx == T::ZERO {
                    break;
                }
                if (fx > T::ZERO) == (flo > T::ZERO) {
                    lo = x;
                    flo = fx;
                    if side == -1 {
                        fhi *= half;
                    }
                    side = -1;
                } else {
                    hi = x;
                    fhi = fx;
                    if side == 1 {
                        flo *= half;
                    }
                    side = 1;
                }
            }
            if open {
                // An interval ends.
                if n < 2 {
                    ends[2 * n as usize] = start * tpn;
                    ends[2 * n as usize + 1] = root * tpn;
                    n += 1;
                } else {
                    ends[3] = root * tpn;
                    overflow = true;
                }
            } else {
                start = root;
            }
            open = next;
        }
    }
    if open {
        let last = T::of((CLOSURE_NODES - 1) as f64);
        if n < 2 {
            ends[2 * n as usize] = start * tpn;
            ends[2 * n as usize + 1] = last * tpn;
            n += 1;
        } else {
            ends[3] = last * tpn;
            overflow = true;
        }
    }
    (n, ends, overflow)
}

/// Add `sign` × the depth-interpolated table value at τ to `acc`, with the cubic Hermite basis
/// (or its τ-derivative, `slope`) on the cell of τ: the one look-up behind [`crack_flexibility`]
/// and [`crack_flexibility_slope`].
#[allow(clippy::too_many_arguments)]
fn table_accumulate<T: Real>(
    lay: &Layout,
    sh: &[T],
    tc: &TrajCrack<T>,
    slots: &[u32; 4],
    tau: T,
    sign: T,
    slope: bool,
    acc: &mut [T; SYM],
) {
    let hth = T::of(std::f64::consts::PI / (POSITIONS - 1) as f64);
    let (one, two, three, four, six) = (T::ONE, T::of(2.0), T::of(3.0), T::of(4.0), T::of(6.0));
    let f = tau.floor();
    let mut k = if f < T::ZERO { 0 } else { f.to_f64() as usize };
    if k > POSITIONS - 2 {
        k = POSITIONS - 2;
    }
    let t = tau - T::of(k as f64);
    let t2 = t * t;
    let t3 = t2 * t;
    let (h00, h10, h01, h11) = if slope {
        (six * t2 - six * t, (three * t2 - four * t + one) * hth, six * t - six * t2, (three * t2 - two * t) * hth)
    } else {
        (two * t3 - three * t2 + one, (t3 - two * t2 + t) * hth, three * t2 - two * t3, (t3 - t2) * hth)
    };
    for q in 0..4 {
        let base = lay.o_tab as usize + slots[q] as usize * SLOT;
        let wq = tc.w[q] * sign;
        let g0 = base + k * SYM;
        let g1 = g0 + SYM;
        let d0 = base + POSITIONS * SYM + k * SYM;
        let d1 = d0 + SYM;
        for e in 0..SYM {
            acc[e] += wq * (h00 * sh[g0 + e] + h10 * sh[d0 + e] + h01 * sh[g1 + e] + h11 * sh[d1 + e]);
        }
    }
}

/// Dimensionless → SI, entry by entry (force–force, mixed, moment–moment factors).
fn to_si<T: Real>(tc: &TrajCrack<T>, acc: &mut [T; SYM]) {
    for i in 0..6 {
        for j in i..6 {
            let cat = (i >= 3) as usize + (j >= 3) as usize;
            acc[sym(i, j)] *= tc.si[cat];
        }
    }
}

/// C_crack [SI, symmetric storage] of the open intervals from the depth tables (cubic Hermite
/// in θ, 4-point Lagrange across depth with the small-depth scaling folded into the weights).
pub fn crack_flexibility<T: Real>(lay: &Layout, sh: &[T], tc: &TrajCrack<T>, slots: &[u32; 4], n: u32, ends: &[T; 4]) -> [T; SYM] {
    let mut acc = [T::ZERO; SYM];
    for p in 0..n as usize {
        table_accumulate(lay, sh, tc, slots, ends[2 * p + 1], T::ONE, false, &mut acc);
        table_accumulate(lay, sh, tc, slots, ends[2 * p], -T::ONE, false, &mut acc);
    }
    to_si(tc, &mut acc);
    acc
}

/// dC_crack/dτ [SI per table unit] at table coordinate τ: the derivative of the Hermite
/// interpolant of the cumulative tables (what [`crack_flexibility`] differentiates to).
pub fn crack_flexibility_slope<T: Real>(lay: &Layout, sh: &[T], tc: &TrajCrack<T>, slots: &[u32; 4], tau: T) -> [T; SYM] {
    let mut acc = [T::ZERO; SYM];
    table_accumulate(lay, sh, tc, slots, tau, T::ONE, true, &mut acc);
    to_si(tc, &mut acc);
    acc
}

/// Derivatives of the 4-point Lagrange weights at local coordinate t.
fn lagrange4_slope<T: Real>(t: T) -> [T; 4] {
    let (one, two, three, six) = (T::ONE, T::of(2.0), T::of(3.0), T::of(6.0));
    let p = |a: T, b: T, c: T| (t - a) * (t - b) + (t - a) * (t - c) + (t - b) * (t - c);
    [-p(one, two, three) / six, p(T::ZERO, two, three) / two, -p(T::ZERO, one, three) / two, p(T::ZERO, one, two) / six]
}

/// Motion of a closure-line end: at the root u (closure-grid coordinate) of the K_I sign
/// function S, returns (∂S/∂Q, ∂S/∂u), so that u̇ = −(∂S/∂Q · Q̇)/(∂S/∂u).
fn closure_gradient<T: Real>(tc: &TrajCrack<T>, csin: &[T], q: &[T; 6], u: T) -> ([T; 6], T) {
    let f = u.floor();
    let k = if f < T::ZERO { 0 } else { (f.to_f64() as usize).min(CLOSURE_NODES - 2) };
    let j0 = if k == 0 { 0 } else { (k - 1).min(CLOSURE_NODES - 4) };
    let tt = u - T::of(j0 as f64);
    let l = lagrange4(tt);
    let ld = lagrange4_slope(tt);
    let (mut sn, mut rho, mut snd, mut rhod) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
    for i in 0..4 {
        sn += l[i] * csin[j0 + i];
        rho += l[i] * tc.rho[j0 + i];
        snd += ld[i] * csin[j0 + i];
        rhod += ld[i] * tc.rho[j0 + i];
    }
    ([T::ZERO, T::ZERO, tc.r2q, rho, -(tc.b * sn), T::ZERO], q[3] * rhod - q[4] * tc.b * snd)
}

/// LU factorization with partial pivoting of A (n ≤ 12, row stride 12) in place; false when
/// singular.
fn lu_factor<T: Real>(a: &mut [T; 144], piv: &mut [usize; 12], n: usize) -> bool {
    for col in 0..n {
        let mut p = col;
        let mut best = a[col * 12 + col].abs();
        for r in col + 1..n {
            let v = a[r * 12 + col].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > T::ZERO) {
            return false;
        }
        piv[col] = p;
        if p != col {
            for c in 0..n {
                a.swap(col * 12 + c, p * 12 + c);
            }
        }
        let d = a[col * 12 + col];
        for r in col + 1..n {
            let f = a[r * 12 + col] / d;
            a[r * 12 + col] = f;
            for c in col + 1..n {
                let v = a[col * 12 + c];
                a[r * 12 + c] -= f * v;
            }
        }
    }
    true
}

/// Solve with the factors of [`lu_factor`], in place: every row swap first (the factors are of
/// P A, P the product of all swaps, since `lu_factor` swaps whole rows), then L and U. (Until
/// 2026-12-17 each swap was interleaved with the elimination of its column, which is wrong as soon
/// as a pivot is taken below the diagonal after the first column: the deep-crack cases with 17
/// modes came out 30 % off, docs/REDUCED.md §6.)
fn lu_solve<T: Real>(a: &[T; 144], piv: &[usize; 12], b: &mut [T; 12], n: usize) {
    for col in 0..n {
        b.swap(col, piv[col]);
    }
    for col in 0..n {
        let v = b[col];
        for r in col + 1..n {
            b[r] -= a[r * 12 + col] * v;
        }
    }
    for r in (0..n).rev() {
        let mut x = b[r];
        for c in r + 1..n {
            x -= a[r * 12 + c] * b[c];
        }
        b[r] = x / a[r * 12 + r];
    }
}

/// What a stage evaluation may also produce: the channel values at this state (stage 1 of a step).
pub struct Sample<T> {
    /// Channel values: displacement channels (relative to q_s) [m, rad], then control-current
    /// changes from the static currents [A].
    pub values: [T; MAX_CHANNELS],
    /// Absolute journal positions of each AMB axis [m].
    pub journal: [T; MAX_AXES],
}

/// Velocity of AMB axis `a` caused by the openings (the residual motion G Ḟ of the cracks).
fn axis_residual_velocity<T: Real>(
    lay: &Layout,
    sh: &[T],
    st: &State<T>,
    a: usize,
    t: &[[T; 3]; MAX_CRACKS],
    td: &[[T; 3]; MAX_CRACKS],
) -> T {
    let o = lay.axis(a);
    let mut v = T::ZERO;
    for k in 0..lay.ncr as usize {
        for r in 0..3 {
            let base = o.gc + 18 * k + 6 * r;
            let (mut d0, mut d1) = (T::ZERO, T::ZERO);
            for i in 0..6 {
                d0 += sh[base + i] * st.delta[k][i];
                d1 += sh[base + i] * st.ddelta[k][i];
            }
            v += td[k][r] * d0 + t[k][r] * d1;
        }
    }
    v
}

/// Position of AMB axis `a` (relative to x_s) with the current corrections and openings, and
/// the damping lag of the residual motion they cause, −(G C_L G) d/dt(Rᵀ B δ).
fn axis_position<T: Real>(
    lay: &Layout,
    sh: &[T],
    st: &State<T>,
    x0: T,
    a: usize,
    t: &[[T; 3]; MAX_CRACKS],
    td: &[[T; 3]; MAX_CRACKS],
) -> T {
    let o = lay.axis(a);
    let mut x = x0;
    for b in 0..2 * lay.na as usize {
        x += sh[o.ga + b] * st.df[b];
    }
    for k in 0..lay.ncr as usize {
        for r in 0..3 {
            let base = o.gc + 18 * k + 6 * r;
            let lag = o.gl + 18 * k + 6 * r;
            let (mut dot, mut l0, mut l1) = (T::ZERO, T::ZERO, T::ZERO);
            for i in 0..6 {
                dot += sh[base + i] * st.delta[k][i];
                l0 += sh[lag + i] * st.delta[k][i];
                l1 += sh[lag + i] * st.ddelta[k][i];
            }
            x += t[k][r] * dot - (td[k][r] * l0 + t[k][r] * l1);
        }
    }
    x
}

/// One stage: the local forces at (η, v) and shaft-angle index `j` (of 2N), then the modal
/// acceleration. `iterations` iterations of the local loop (more at the initial settle).
#[allow(clippy::too_many_arguments)]
pub fn stage<T: Real>(
    lay: &Layout,
    sh: &[T],
    tp: &Traj<T>,
    ti: &TrajInts,
    st: &mut State<T>,
    si: &mut StateInts,
    eta: &[T; MM],
    v: &[T; MM],
    j: usize,
    dt_ref: T,
    iterations: usize,
    sample: Option<&mut Sample<T>>,
) -> [T; MM] {
    let (nm, ncr, nd, nx, nout) = (lay.nm as usize, lay.ncr as usize, lay.nd as usize, 2 * lay.na as usize, lay.nout as usize);
    let nu = 2 * nd;
    let c = sh[lay.o_cos as usize + j];
    let s = sh[lay.o_sin as usize + j];
    let w = tp.omega;
    // Unbalance: f_y = −mεω² sin(θ + β), f_z = mεω² cos(θ + β), and their time derivatives.
    let mut fu = [T::ZERO; 2 * MAX_DISCS];
    let mut dfu = [T::ZERO; 2 * MAX_DISCS];
    for d in 0..nd {
        let td = &tp.disc[d];
        let cb = c * td.cb - s * td.sb;
        let sb = s * td.cb + c * td.sb;
        fu[2 * d] = -(td.u * sb);
        fu[2 * d + 1] = td.u * cb;
        dfu[2 * d] = -(w * td.u * cb);
        dfu[2 * d + 1] = -(w * td.u * sb);
    }
    // Rotation coefficients t = (1, cos φ_k, sin φ_k) of each crack frame, φ_k = θ + α_k, and
    // their rates.
    let mut t = [[T::ZERO; 3]; MAX_CRACKS];
    let mut td = [[T::ZERO; 3]; MAX_CRACKS];
    for k in 0..ncr {
        let ck = c * tp.crack[k].ca - s * tp.crack[k].sa;
        let sk = s * tp.crack[k].ca + c * tp.crack[k].sa;
        t[k] = [T::ONE, ck, sk];
        td[k] = [T::ZERO, -(w * sk), w * ck];
    }
    // Per crack and rotation part: z_a = Bᵀ P_a (q_s + Φ_c η + G_cU f_U), zd_a = Bᵀ P_a (Φ_c v + G_cU ḟ_U).
    let mut z = [[[T::ZERO; 6]; 3]; MAX_CRACKS];
    let mut zd = [[[T::ZERO; 6]; 3]; MAX_CRACKS];
    for k in 0..ncr {
        let o = lay.crack(k);
        for r in 0..3 {
            for i in 0..6 {
                let row = 6 * r + i;
                let mut acc = sh[o.ys + row];
                let mut accd = T::ZERO;
                for m in 0..nm {
                    let y = sh[o.y + row * nm + m];
                    acc += y * eta[m];
                    accd += y * v[m];
                }
                for u in 0..nu {
                    let y = sh[o.yu + row * nu + u];
                    acc += y * fu[u];
                    accd += y * dfu[u];
                }
                z[k][r][i] = acc;
                zd[k][r][i] = accd;
            }
        }
    }
    // AMB axes: modal + unbalance part of position and velocity.
    let mut x0 = [T::ZERO; MAX_AXES];
    let mut va = [T::ZERO; MAX_AXES];
    for a in 0..nx {
        let o = lay.axis(a);
        let mut x = T::ZERO;
        let mut xd = T::ZERO;
        for m in 0..nm {
            x += sh[o.phi + m] * eta[m];
            xd += sh[o.phi + m] * v[m];
        }
        for u in 0..nu {
            x += sh[o.gu + u] * fu[u];
            xd += sh[o.gu + u] * dfu[u];
        }
        x0[a] = x;
        va[a] = xd;
    }
    // Coupling E_kl = W_kl(φ_k, φ_l) − δ_kl H_k and its rate.
    let mut e = [[T::ZERO; 36]; MAX_CRACKS * MAX_CRACKS];
    let mut ed = [[T::ZERO; 36]; MAX_CRACKS * MAX_CRACKS];
    for k in 0..ncr {
        for l in 0..ncr {
            let blk = k * MAX_CRACKS + l;
            for a in 0..3 {
                for b in 0..3 {
                    let coef = t[k][a] * t[l][b];
                    let cd = td[k][a] * t[l][b] + t[k][a] * td[l][b];
                    let o = lay.w(k, l, a, b);
                    for x in 0..36 {
                        e[blk][x] += coef * sh[o + x];
                        ed[blk][x] += cd * sh[o + x];
                    }
                }
            }
            if k == l {
                let h = lay.crack(k).h;
                for x in 0..36 {
                    e[blk][x] -= sh[h + x];
                }
            }
        }
    }
    // Damping lag of the residual motion in the section forces (docs/REDUCED.md §3):
    // Q_lag = −Σ_ab t_a V^{ab} (ṫ_b δ + t_b δ̇). In the local loop δ̇ is the backward difference
    // (δ − δ_ref)/dt_ref to the opening at the step's first stage (`State::delta_ref`), taken
    // implicitly: V_tṫ + V_tt/dt_ref joins E (el), V_tt δ_ref/dt_ref the right-hand side (the
    // rates of the rate equation below peak where a closure line appears: fed back into Q they
    // kept f32 runs from repeating). Its own rate enters the rate equation below:
    // Q̇_lag = −[(2 V_tṫ + V_ṫt) δ̇ + (V_ṫṫ + V_tẗ) δ + V_tt δ̈] (V_xy = Σ_ab x_a y_b V^{ab}), the δ
    // and δ̇ parts into E (→ E − 2V_tṫ − V_ṫt) and Ė (→ Ė − V_ṫṫ − V_tẗ); δ̈ is the backward
    // difference (δ̇ − δ̇_ref)/dt_ref to the rate at the step's first stage (`State::rate_ref`),
    // taken implicitly: −V_tt/dt_ref joins E, V_tt δ̇_ref/dt_ref the right-hand side (stable for
    // any lag, however deep the crack).
    let w2 = w * w;
    let inv_dt = T::ONE / dt_ref;
    let mut el = e;
    let mut lagq = [T::ZERO; 12];
    let mut lagr = [T::ZERO; 12];
    for k in 0..ncr {
        for l in 0..ncr {
            let blk = k * MAX_CRACKS + l;
            let mut vt = [T::ZERO; 36];
            for a in 0..3 {
                for b in 0..3 {
                    let tt = t[k][a] * t[l][b];
                    let tdt = t[k][a] * td[l][b];
                    let rate = tdt + tdt + td[k][a] * t[l][b] + tt * inv_dt;
                    let tdd = if b == 0 { T::ZERO } else { w2 * tt };
                    let acc2 = td[k][a] * td[l][b] - tdd;
                    let o = lay.v(k, l, a, b);
                    for x in 0..36 {
                        let val = sh[o + x];
                        vt[x] += tt * val;
                        el[blk][x] -= (tdt + tt * inv_dt) * val;
                        e[blk][x] -= rate * val;
                        ed[blk][x] -= acc2 * val;
                    }
                }
            }
            for i in 0..6 {
                let (mut aq, mut ar) = (T::ZERO, T::ZERO);
                for m in 0..6 {
                    aq += vt[i * 6 + m] * st.delta_ref[l][m];
                    ar += vt[i * 6 + m] * st.rate_ref[l][m];
                }
                lagq[6 * k + i] += aq * inv_dt;
                lagr[6 * k + i] += ar * inv_dt;
            }
        }
    }
    let n6 = 6 * ncr;
    let mut changed_last = false;
    let mut am = [T::ZERO; 144];
    let mut piv = [0usize; 12];
    let mut cused = [[T::ZERO; SYM]; MAX_CRACKS];
    let mut oused = [[T::ZERO; 4]; MAX_CRACKS];
    let mut nused = [0u32; MAX_CRACKS];
    let mut solved = false;
    let mut factored = false;
    for _it in 0..iterations {
        // 1. AMB corrections from the current openings and corrections (Jacobi).
        // The openings' velocity at the journals is that of the previous stage here (δ̇ follows
        // the loop) and refreshed before the modal forces below.
        let mut dfn = [T::ZERO; MAX_AXES];
        for a in 0..nx {
            let x = axis_position(lay, sh, st, x0[a], a, &t, &td);
            let v = va[a] + axis_residual_velocity(lay, sh, st, a, &t, &td);
            dfn[a] = amb_axis(&tp.axis[a], x, v).0;
        }
        st.df = dfn;
        if ncr == 0 {
            continue;
        }
        // 2. Rigid section forces y = Σ_a t_a (z_a + Bᵀ P_a G_cA Δf).
        let mut y = [T::ZERO; 12];
        for k in 0..ncr {
            let o = lay.crack(k);
            for i in 0..6 {
                let mut acc = T::ZERO;
                for r in 0..3 {
                    let mut zr = z[k][r][i];
                    for b in 0..nx {
                        zr += sh[o.ya + (6 * r + i) * nx + b] * st.df[b];
                    }
                    acc += t[k][r] * zr;
                }
                y[6 * k + i] = acc + lagq[6 * k + i];
            }
        }
        // 3. (I − E C) Q = y (refactored only when an open part changed).
        let mut qv = y;
        if factored {
            lu_solve(&am, &piv, &mut qv, n6);
        } else {
            for k in 0..ncr {
                cused[k] = st.cf[k];
                oused[k] = st.open[k];
                nused[k] = si.nint[k];
                for l in 0..ncr {
                    let blk = &el[k * MAX_CRACKS + l];
                    let cl = &st.cf[l];
                    for i in 0..6 {
                        for jj in 0..6 {
                            let mut acc = T::ZERO;
                            for m in 0..6 {
                                acc += blk[i * 6 + m] * cl[sym(m, jj)];
                            }
                            let diag = if k == l && i == jj { T::ONE } else { T::ZERO };
                            am[(6 * k + i) * 12 + 6 * l + jj] = diag - acc;
                        }
                    }
                }
            }
            if !lu_factor(&mut am, &mut piv, n6) {
                si.flags |= FLAG_DIVERGED;
                if si.fail_code == 0 {
                    si.fail_code = FAIL_SINGULAR;
                    si.fail_step = si.steps;
                }
                solved = false;
                break;
            }
            factored = true;
            lu_solve(&am, &piv, &mut qv, n6);
        }
        solved = true;
        // 4. δ = C Q.
        for k in 0..ncr {
            for i in 0..6 {
                let mut acc = T::ZERO;
                for m in 0..6 {
                    acc += st.cf[k][sym(i, m)] * qv[6 * k + m];
                }
                st.delta[k][i] = acc;
                st.q[k][i] = qv[6 * k + i];
            }
        }
        // 5. Closure lines and the flexibility of the new open parts.
        changed_last = false;
        if lay.open_mode == 0 {
            let csin = &sh[lay.o_csin as usize..lay.o_csin as usize + CLOSURE_NODES];
            for k in 0..ncr {
                let (n, ends, over) = closure_line(&tp.crack[k], csin, &st.q[k]);
                if over {
                    si.overflow += 1;
                }
                let mut moved = n != si.nint[k];
                for x in 0..4 {
                    if !((ends[x] - st.open[k][x]).abs() <= T::CLOSE_TOL) {
                        moved = true;
                    }
                }
                if moved {
                    si.nint[k] = n;
                    st.open[k] = ends;
                    st.cf[k] = crack_flexibility(lay, sh, &tp.crack[k], &ti.slots[k], n, &ends);
                    changed_last = true;
                    factored = false;
                }
            }
        }
    }
    if changed_last {
        si.unconverged += 1;
    }
    // Rates of the openings: Q̇ = ẏ + Ė δ + E δ̇ and δ̇ = C Q̇ + Ċ Q, where Ċ comes from the
    // motion of the closure-line ends, τ̇ = −3 (∂S/∂Q · Q̇)/(∂S/∂u): δ̇ = C_eff Q̇ with
    // C_eff = C + Σ_ends ±(dC/dτ Q) ⊗ (−3 ∂S/∂Q / ∂S/∂u), then (I − E C_eff) Q̇ = ẏ + Ė δ.
    if solved {
        let mut ceff = [[T::ZERO; 36]; MAX_CRACKS];
        let csin = &sh[lay.o_csin as usize..lay.o_csin as usize + CLOSURE_NODES];
        let top = T::of((POSITIONS - 1) as f64);
        let third = T::ONE / T::of(TABLE_PER_NODE as f64);
        for k in 0..ncr {
            for i in 0..6 {
                for jj in 0..6 {
                    ceff[k][i * 6 + jj] = cused[k][sym(i, jj)];
                }
            }
            if lay.open_mode == 0 {
                for end in 0..2 * nused[k] as usize {
                    let tau = oused[k][end];
                    if !(tau > T::ZERO && tau < top) {
                        continue;
                    }
                    let (grad, su) = closure_gradient(&tp.crack[k], csin, &st.q[k], tau * third);
                    if !(su.abs() > T::ZERO) {
                        continue;
                    }
                    let slope = crack_flexibility_slope(lay, sh, &tp.crack[k], &ti.slots[k], tau);
                    let sign = if end % 2 == 1 { T::ONE } else { -T::ONE };
                    let scale = -T::of(TABLE_PER_NODE as f64) / su * sign;
                    for i in 0..6 {
                        let mut cq = T::ZERO;
                        for m in 0..6 {
                            cq += slope[sym(i, m)] * st.q[k][m];
                        }
                        for jj in 0..6 {
                            ceff[k][i * 6 + jj] += cq * scale * grad[jj];
                        }
                    }
                }
            }
        }
        let mut rhs = [T::ZERO; 12];
        for k in 0..ncr {
            let o = lay.crack(k);
            for i in 0..6 {
                let mut acc = T::ZERO;
                for r in 0..3 {
                    let mut zr = z[k][r][i];
                    for b in 0..nx {
                        zr += sh[o.ya + (6 * r + i) * nx + b] * st.df[b];
                    }
                    acc += td[k][r] * zr + t[k][r] * zd[k][r][i];
                }
                for l in 0..ncr {
                    let blk = &ed[k * MAX_CRACKS + l];
                    for m in 0..6 {
                        acc += blk[i * 6 + m] * st.delta[l][m];
                    }
                }
                rhs[6 * k + i] = acc + lagr[6 * k + i];
            }
            for l in 0..ncr {
                let blk = &e[k * MAX_CRACKS + l];
                for i in 0..6 {
                    for jj in 0..6 {
                        let mut acc = T::ZERO;
                        for m in 0..6 {
                            acc += blk[i * 6 + m] * ceff[l][m * 6 + jj];
                        }
                        let diag = if k == l && i == jj { T::ONE } else { T::ZERO };
                        am[(6 * k + i) * 12 + 6 * l + jj] = diag - acc;
                    }
                }
            }
        }
        if lu_factor(&mut am, &mut piv, n6) {
            lu_solve(&am, &piv, &mut rhs, n6);
        } else {
            rhs = [T::ZERO; 12];
        }
        for k in 0..ncr {
            for i in 0..6 {
                let mut acc = T::ZERO;
                for m in 0..6 {
                    acc += ceff[k][i * 6 + m] * rhs[6 * k + m];
                }
                st.ddelta[k][i] = acc;
            }
        }
    }
    // AMB corrections with the fresh opening rates.
    if ncr > 0 {
        let mut dfn = [T::ZERO; MAX_AXES];
        for a in 0..nx {
            let x = axis_position(lay, sh, st, x0[a], a, &t, &td);
            let v = va[a] + axis_residual_velocity(lay, sh, st, a, &t, &td);
            dfn[a] = amb_axis(&tp.axis[a], x, v).0;
        }
        st.df = dfn;
    }
    // Modal acceleration: −Kd η − Cd v + Ψᵀ (f_U + Δf + Σ Rᵀ B δ) − Ψᵀ C_L G (ḟ_U + Σ d/dt Rᵀ B δ).
    let mut acc = [T::ZERO; MM];
    for m in 0..nm {
        let mut a = T::ZERO;
        for n in 0..nm {
            a -= sh[lay.o_kd as usize + m * nm + n] * eta[n] + sh[lay.o_cd as usize + m * nm + n] * v[n];
        }
        for u in 0..nu {
            a += sh[lay.o_disc as usize + u * nm + m] * fu[u] - sh[lay.o_du as usize + m * nu + u] * dfu[u];
        }
        for b in 0..nx {
            a += sh[lay.axis(b).psi + m] * st.df[b];
        }
        for k in 0..ncr {
            let o = lay.crack(k);
            for r in 0..3 {
                let row = 6 * (r * nm + m);
                let mut pm = T::ZERO;
                let mut pd = T::ZERO;
                let mut pdd = T::ZERO;
                for i in 0..6 {
                    pm += sh[o.pm + row + i] * st.delta[k][i];
                    pd += sh[o.pd + row + i] * st.delta[k][i];
                    pdd += sh[o.pd + row + i] * st.ddelta[k][i];
                }
                a += t[k][r] * pm - (td[k][r] * pd + t[k][r] * pdd);
            }
        }
        acc[m] = a;
    }
    if let Some(out) = sample {
        for o in 0..nout {
            let oo = lay.out(o);
            let mut x = T::ZERO;
            for m in 0..nm {
                x += sh[oo.phi + m] * eta[m];
            }
            for u in 0..nu {
                x += sh[oo.gu + u] * fu[u];
            }
            for b in 0..nx {
                x += sh[oo.ga + b] * st.df[b];
            }
            for k in 0..ncr {
                for r in 0..3 {
                    let base = oo.gc + 18 * k + 6 * r;
                    let lag = oo.gl + 18 * k + 6 * r;
                    let (mut dot, mut l0, mut l1) = (T::ZERO, T::ZERO, T::ZERO);
                    for i in 0..6 {
                        dot += sh[base + i] * st.delta[k][i];
                        l0 += sh[lag + i] * st.delta[k][i];
                        l1 += sh[lag + i] * st.ddelta[k][i];
                    }
                    x += t[k][r] * dot - (td[k][r] * l0 + t[k][r] * l1);
                }
            }
            out.values[o] = x;
        }
        for a in 0..nx {
            // Position with the final forces; the current of the PD law there.
            let x = axis_position(lay, sh, st, x0[a], a, &t, &td);
            let v = va[a] + axis_residual_velocity(lay, sh, st, a, &t, &td);
            out.values[nout + a] = amb_axis(&tp.axis[a], x, v).1;
            out.journal[a] = tp.axis[a].xs + x;
        }
    }
    acc
}

/// Add one sample (the state at the start of step `s` of the revolution) to the sums.
fn accumulate<T: Real>(lay: &Layout, sh: &[T], st: &mut State<T>, s: usize, values: &[T; MAX_CHANNELS]) {
    let nch = lay.nout as usize + 2 * lay.na as usize;
    let n2 = 2 * lay.steps_per_rev as usize;
    for ch in 0..nch {
        let x = values[ch];
        if s == 0 {
            st.mn[ch] = x;
            st.mx[ch] = x;
        } else {
            if x < st.mn[ch] {
                st.mn[ch] = x;
            }
            if x > st.mx[ch] {
                st.mx[ch] = x;
            }
        }
        for k in 0..HARMONICS {
            let idx = (2 * k * s) % n2;
            st.cur[ch][2 * k] += x * sh[lay.o_cos as usize + idx];
            st.cur[ch][2 * k + 1] += x * sh[lay.o_sin as usize + idx];
        }
    }
}

/// Decimated orbit: while recording, every `orbit_every`-th sample of each displacement channel
/// (step `s` of the revolution), so the last recorded revolution's samples remain.
fn record_orbit<T: Real>(lay: &Layout, st: &mut State<T>, si: &StateInts, s: usize, values: &[T; MAX_CHANNELS]) {
    let every = lay.orbit_every as usize;
    if si.phase != PHASE_RECORD || every == 0 || !s.is_multiple_of(every) {
        return;
    }
    let j = s / every;
    for ch in 0..lay.nout as usize {
        st.orbit[ch][j] = values[ch];
    }
}

/// Restart each slow mode on its periodic orbit (`docs/REDUCED.md` §4): a weakly damped mode
/// that the bearings do not act on (the rig's 0.22 Hz torsion and 5.4 Hz axial support modes)
/// carries the start's error for tens of revolutions, while the fast modes settle in one or two.
/// Over a revolution the slow mode's state x = (η_m, η̇_m) evolves by the RK4 map of its own
/// η̈ + Cd_mm η̇ + Kd_mm η = g, x(T) = Φ x(0) + p, with g (everything else: cracks, unbalance,
/// the other modes) independent of x to first order; the periodic orbit is then
/// x* = (I − Φ)⁻¹ p = M1 x(T) − M2 x(0), M1 = (I − Φ)⁻¹, M2 = M1 Φ (2 × 2 each, from the host in
/// f64: Φ is the N-th power of the RK4 step matrix, so x* is the discrete map's own orbit, every
/// harmonic of g included). x(0) is the state kept at the revolution's start.
fn periodic_start<T: Real>(lay: &Layout, sh: &[T], st: &mut State<T>) {
    for i in 0..lay.n_slow as usize {
        let m = lay.slow[i] as usize;
        let o = lay.o_slow as usize + 8 * i;
        let (e1, v1) = (st.eta[m], st.v[m]);
        let (e0, v0) = (st.slow_start[i][0], st.slow_start[i][1]);
        st.eta[m] = sh[o] * e1 + sh[o + 1] * v1 - (sh[o + 4] * e0 + sh[o + 5] * v0);
        st.v[m] = sh[o + 2] * e1 + sh[o + 3] * v1 - (sh[o + 6] * e0 + sh[o + 7] * v0);
    }
}

/// Keep each slow mode's state at the start of a revolution that ends with a [`periodic_start`].
fn keep_slow_start<T: Real>(lay: &Layout, st: &mut State<T>, si: &StateInts) {
    if si.phase != PHASE_TRANSIENT || si.revs >= lay.slow_revs {
        return;
    }
    for i in 0..lay.n_slow as usize {
        let m = lay.slow[i] as usize;
        st.slow_start[i] = [st.eta[m], st.v[m]];
    }
}

/// End of a revolution: steady-state check (transient) or recording; then the sums restart.
/// The first `slow_revs` transient revolutions end with a [`periodic_start`] and no check.
fn end_revolution<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, st: &mut State<T>, si: &mut StateInts) {
    let nch = lay.nout as usize + 2 * lay.na as usize;
    let nout = lay.nout as usize;
    let n = T::of(lay.steps_per_rev as f64);
    if si.phase == PHASE_TRANSIENT {
        si.revs += 1;
        let restart = si.revs <= lay.slow_revs && lay.n_slow > 0;
        if restart {
            periodic_start(lay, sh, st);
        }
        if si.revs >= 2 && !restart {
            let mut all = true;
            // The scale of the rotor's motion: the largest displacement channel's peak-to-peak.
            // A channel that moves less than MOTION_FLOOR of it is judged against it (its own
            // peak-to-peak is rounding noise, and so would be its relative change).
            let mut big = T::ZERO;
            for ch in 0..nout {
                let p = st.mx[ch] - st.mn[ch];
                if p > big {
                    big = p;
                }
            }
            let motion_floor = T::of(T::MOTION_FLOOR) * big;
            for ch in 0..nout {
                // Σ_k |ΔX_k| bounds max_t |Δx(t)| of the band-limited change; over peak-to-peak.
                let mut d = (st.cur[ch][0] - st.prev[ch][0]).abs() / n;
                for k in 1..HARMONICS {
                    let dc = st.cur[ch][2 * k] - st.prev[ch][2 * k];
                    let ds = st.cur[ch][2 * k + 1] - st.prev[ch][2 * k + 1];
                    d += T::of(2.0) * (dc * dc + ds * ds).sqrt() / n;
                }
                let mut ptp = st.mx[ch] - st.mn[ch];
                if ptp < motion_floor {
                    ptp = big;
                }
                let tiny = T::of(TINY);
                if ptp < tiny {
                    ptp = tiny;
                }
                let chg = d / ptp;
                st.chg[ch] = chg;
                if !(chg <= tp.tol) {
                    all = false;
                }
            }
            if all && si.revs >= lay.min_revs {
                si.steady = 1;
                si.phase = PHASE_RECORD;
            }
        }
        if si.phase == PHASE_TRANSIENT && si.revs >= lay.max_revs {
            si.phase = PHASE_RECORD;
        }
    } else if si.phase == PHASE_RECORD {
        for ch in 0..nch {
            for x in 0..2 * HARMONICS {
                st.rec[ch][x] += st.cur[ch][x];
            }
        }
        si.recorded += 1;
        if si.recorded >= lay.record_revs {
            si.phase = PHASE_DONE;
        }
    }
    for ch in 0..nch {
        st.prev[ch] = st.cur[ch];
        st.cur[ch] = [T::ZERO; 2 * HARMONICS];
    }
}

fn fail(si: &mut StateInts, code: u32) {
    si.flags |= FLAG_DIVERGED;
    if si.fail_code == 0 {
        si.fail_code = code;
        si.fail_step = si.steps;
    }
    si.phase = PHASE_DONE;
}

/// Settle the local forces at the initial state (before the first step): `iterations`
/// iterations of the local loop at shaft angle 0.
pub fn settle<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, ti: &TrajInts, st: &mut State<T>, si: &mut StateInts, iterations: usize) {
    let (eta, v) = (st.eta, st.v);
    stage(lay, sh, tp, ti, st, si, &eta, &v, 0, T::of(NO_RATE_REFERENCE), iterations, None);
    st.rate_ref = st.ddelta;
    st.delta_ref = st.delta;
    si.unconverged = 0;
    si.updates = 0;
}

/// True when a loop of `nm + 1` passes ran all of them. On a device whose loops share one budget
/// of passes that ends every loop early once spent (llvmpipe: [`FAIL_LOOP_LIMIT`]), a complete
/// last loop proves that every loop before it was complete; the mirror's always are.
pub fn loops_complete(nm: usize) -> bool {
    let mut passes = 0;
    for m in 0..=nm {
        passes = m + 1;
    }
    passes == nm + 1
}

/// Advance a trajectory by at most `n_steps` RK4 steps (fewer when it finishes). The four
/// stages run as one loop (one call site of [`stage`]: the WGSL twin stays a quarter the size
/// for the shader compilers); stage i is evaluated at (η + c_i h v_{i−1}, v + c_i h a_{i−1}),
/// c = (0, ½, ½, 1), shaft-angle half-steps (0, 1, 1, 2). Every exit of the step loop is a
/// `break` to the final [`loops_complete`] check (as in the WGSL twin).
pub fn advance<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, ti: &TrajInts, st: &mut State<T>, si: &mut StateInts, n_steps: u32) {
    let nm = lay.nm as usize;
    let n = lay.steps_per_rev as usize;
    let it = lay.iterations as usize;
    let h = tp.h;
    let hh = T::of(0.5) * h;
    let h6 = h / T::of(6.0);
    let two = T::of(2.0);
    'steps: for _ in 0..n_steps {
        if si.phase == PHASE_DONE {
            break;
        }
        let s = si.s as usize;
        if s == 0 {
            keep_slow_start(lay, st, si);
        }
        let j = 2 * s;
        let eta = st.eta;
        let v = st.v;
        let opens = (si.nint, st.open);
        // Stage velocities and accelerations.
        let mut vs = [[T::ZERO; MM]; 4];
        let mut acc = [[T::ZERO; MM]; 4];
        for i in 0..4 {
            let mut e = eta;
            let mut vv = v;
            if i > 0 {
                let c = if i == 3 { h } else { hh };
                for m in 0..nm {
                    e[m] = eta[m] + c * vs[i - 1][m];
                    vv[m] = v[m] + c * acc[i - 1][m];
                }
            }
            let ji = if i == 0 {
                j
            } else if i == 3 {
                (j + 2) % (2 * n)
            } else {
                j + 1
            };
            let mut smp = Sample { values: [T::ZERO; MAX_CHANNELS], journal: [T::ZERO; MAX_AXES] };
            // Time since the reference rate (`State::rate_ref`): the last step's first stage for
            // stage 0, this step's first stage for the others.
            let dt_ref = if i == 1 || i == 2 { hh } else { h };
            acc[i] = stage(lay, sh, tp, ti, st, si, &e, &vv, ji, dt_ref, it, if i == 0 { Some(&mut smp) } else { None });
            vs[i] = vv;
            if i == 0 {
                // Journal checks on the sample: touchdown of every AMB first, then the gap. A
                // journal at the magnet is beyond its backup clearance (clearance < nominal gap,
                // validated), so the AMB(s) at the magnet are flagged as touched down before the
                // run stops: the record names them (a step can carry a journal from inside the
                // clearance to the magnet, and the stop used to leave every flag false).
                for a in 0..lay.na as usize {
                    let (y, z) = (smp.journal[2 * a], smp.journal[2 * a + 1]);
                    let lim = T::of(GAP_FRACTION) * tp.axis[2 * a].s0;
                    // False for NaN: a non-finite journal is a divergence, not a touchdown.
                    let at_magnet = y.abs() >= lim || z.abs() >= lim;
                    if at_magnet || (y * y + z * z).sqrt() >= tp.clearance[a] {
                        si.flags |= FLAG_TOUCHDOWN << a;
                    }
                }
                for a in 0..lay.na as usize {
                    let (y, z) = (smp.journal[2 * a], smp.journal[2 * a + 1]);
                    let lim = T::of(GAP_FRACTION) * tp.axis[2 * a].s0;
                    if !(y.abs() < lim && z.abs() < lim) {
                        fail(si, FAIL_GAP);
                        break 'steps;
                    }
                }
                accumulate(lay, sh, st, s, &smp.values);
                record_orbit(lay, st, si, s, &smp.values);
                st.rate_ref = st.ddelta;
                st.delta_ref = st.delta;
            }
        }
        let mut ok = true;
        for m in 0..nm {
            st.eta[m] = eta[m] + h6 * (vs[0][m] + two * vs[1][m] + two * vs[2][m] + vs[3][m]);
            st.v[m] = v[m] + h6 * (acc[0][m] + two * acc[1][m] + two * acc[2][m] + acc[3][m]);
            ok = ok && st.eta[m].finite() && st.v[m].finite();
        }
        if (si.nint, st.open) != opens {
            si.updates += 1;
        }
        if !ok || si.flags & FLAG_DIVERGED != 0 {
            fail(si, FAIL_NONFINITE);
            break;
        }
        si.steps += 1;
        si.s += 1;
        if si.s as usize == n {
            si.s = 0;
            end_revolution(lay, sh, tp, st, si);
        }
    }
    if !loops_complete(nm) {
        si.flags |= FLAG_DIVERGED;
        si.fail_code = FAIL_LOOP_LIMIT;
        si.fail_step = si.steps;
        si.phase = PHASE_DONE;
    }
}

/// Floating-point operations of one RK4 step of a trajectory (multiply-add = 2), counted from the
/// loops of [`stage`] and [`advance`] for this layout, with every closure line moving in every
/// iteration (two open-interval ends per crack) and two roots per crack: the figure the
/// benchmarks hold the measured rate against.
pub fn flops_per_step(lay: &Layout) -> u64 {
    let (nm, ncr, nd, nx, nout) = (lay.nm as u64, lay.ncr as u64, lay.nd as u64, 2 * lay.na as u64, lay.nout as u64);
    let nu = 2 * nd;
    let it = lay.iterations as u64;
    let n6 = 6 * ncr;
    let lu = 2 * n6 * n6 * n6 / 3 + 2 * n6 * n6;
    let flex = 2 * 4 * SYM as u64 * 9 + SYM as u64;
    let closure = CLOSURE_NODES as u64 * 5 + 2 * ROOT_STEPS as u64 * 40;
    // AMB axis: position (Δf, openings, the two damping-lag dots) and residual velocity.
    let amb = nx * (2 * nx + 4 * 18 * ncr + 40);
    let fixed = nd * 10
        + ncr * 18 * (nm + nu) * 4
        + nx * (nm + nu) * 4
        + ncr * ncr * 9 * 36 * 4
        + ncr * ncr * (9 * 36 * 8 + 36 * 4)
        + ncr * (36 + 2 * (flex + 72 + 60))
        + ncr * ncr * 36 * 12
        + lu
        + ncr * 6 * 3 * (2 * nx + 4)
        + ncr * 72
        + amb
        + nm * (4 * nm + 3 * nu + 2 * nx + ncr * 3 * 36);
    let per_iteration = amb + ncr * 6 * 3 * (2 * nx + 2) + ncr * ncr * 36 * 12 + lu + ncr * 72 + ncr * (closure + 2 * flex);
    let stage = fixed + it * per_iteration;
    4 * stage + nout * (nm + nu + nx + 3 * 18 * ncr) * 2 + amb + (nout + nx) * HARMONICS as u64 * 4 + nm * 20
}

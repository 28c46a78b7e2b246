//! One step of the reduced model, written loop for loop as the WGSL kernel is: flat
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
//!
//! One Rust file per WGSL file of `shaders/reduced/`, in the order they are concatenated, each
//! function beside its same-named twin (a device-less test checks that the names agree):
//! `types.rs` (the host-shared structs), `amb.rs`, `closure.rs`, `flex.rs`, `linalg.rs`, then one
//! stage in three files: `frame.rs` (its angle part), `local.rs` (the local forces), `stage.rs`
//! (the modal acceleration, the outputs, the stage); `advance.rs`. This file and `layout.rs` hold
//! what the generated WGSL prelude is written from (`src/gpu/shader.rs`): here the sizes, codes and
//! constants, and [`Real`] (the prelude's `alias R` and `finite`); there the shared buffer's block
//! tables, the bindings and `Control`. `cost.rs` counts the flops of the loops.
//!
//! Index loops on purpose: the code mirrors the WGSL kernel loop for loop. Negated comparisons on
//! purpose: `!(x > 0)` is also true for NaN, which must take the failure branch.

mod advance;
mod amb;
mod closure;
mod cost;
mod flex;
mod frame;
mod layout;
mod linalg;
mod local;
mod stage;
mod types;

pub use advance::*;
pub use amb::*;
pub use closure::*;
pub use cost::*;
pub use flex::*;
pub use frame::*;
pub use layout::*;
pub use linalg::*;
pub use local::*;
pub use stage::*;
pub use types::*;

use crate::crack::table::POSITIONS;

/// The mirror's own source, every file of this module: a run's resume key hashes it with the
/// generated WGSL (the resume key of a dataset's journal), so that a change of the Rust mirror alone (the CPU
/// backend's kernel) does not continue a partial run made with the old one.
pub const MIRROR_SOURCES: [&str; 12] = [
    include_str!("mod.rs"),
    include_str!("types.rs"),
    include_str!("layout.rs"),
    include_str!("amb.rs"),
    include_str!("closure.rs"),
    include_str!("flex.rs"),
    include_str!("linalg.rs"),
    include_str!("frame.rs"),
    include_str!("local.rs"),
    include_str!("stage.rs"),
    include_str!("advance.rs"),
    include_str!("cost.rs"),
];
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
/// Crack pairs (k, l) of the coupling blocks, k MAX_CRACKS + l.
pub const MAX_PAIRS: usize = MAX_CRACKS * MAX_CRACKS;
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
/// Most slow modes restarted on their periodic response ([`periodic_start`]): every mode of the
/// default rig's basis (8) can be slow at a few hundred rad/s, where a revolution is short against
/// the lateral rigid-body modes' decay on the AMBs.
pub const MAX_SLOW: usize = 8;
/// Floats of a trajectory's restart matrices M1 and M2 ([`periodic_start`]): two square blocks of
/// the slow modes' states (η, η̇), at most [`SLOW_STATES`] on a side.
pub const RESTART_FLOATS: usize = 2 * SLOW_STATES * SLOW_STATES;
/// Most states (η, η̇) of the slow modes.
pub const SLOW_STATES: usize = 2 * MAX_SLOW;
/// Closure-line nodes (bracketing grid, 3° in θ, as the full order's 61 samples).
pub const CLOSURE_NODES: usize = 61;
/// Table nodes per closure-line node interval (181 table positions = 60 × 3 + 1).
pub const TABLE_PER_NODE: usize = (POSITIONS - 1) / (CLOSURE_NODES - 1);
/// Kept entries of C_crack (crack frame): cross-mode products never appear in the strain energy
/// (`docs/CRACK.md`, from the crack-mechanics reference §3.4), so C is two symmetric 3×3 blocks,
/// the mode-I group {F_z, M_ξ, M_η} (Q indices 2, 3, 4) and the shear/torsion group {F_ξ, F_η,
/// M_z} (0, 1, 5), 6 entries each ([`flex_entry`]). The other 9 of the 21 are identically zero
/// (so is c(F_ξ, F_η), kept to keep the blocks whole); `crack::table`'s tests check it.
pub const FLEX_ENTRIES: usize = 12;
/// Floats per depth table slot: cumulative G and density w at every table position.
pub const SLOT: usize = 2 * POSITIONS * FLEX_ENTRIES;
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
/// Flag bit set when the periodic restarts stopped for a trajectory (`end_revolution`: two
/// restarts in a row jumped farther than the one before each); not a failure.
pub const FLAG_RESTARTS_OFF: u32 = 1 << 16;
/// Flag bit of a periodic restart that jumped farther than the one before it (`end_revolution`).
pub const FLAG_RESTART_GREW: u32 = 1 << 17;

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
    /// crack's flexibility and the factors of the compatibility system: 0 in both precisions, so
    /// every move of an end, however small, refreshes them (the open part never lags the closure
    /// line the iteration found).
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

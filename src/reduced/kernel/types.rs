//! The host-shared structs of the reduced-model kernel and the layout of its shared buffer: twin of
//! `shaders/reduced/types.wgsl`, whose structs are these field for field (checked against naga's
//! layout in the tests) and whose offset functions and bindings are generated from here
//! (`src/gpu/shader.rs`).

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
    pub psi_basis: usize,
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

/// A number of floats linear in the layout's counts: `nm`·nm + `nu`·2nd + `nx`·2na + `ncr`·ncr +
/// `one` (nu: disc axes, nx: AMB axes). The block tables below are the one source of the shared
/// buffer's layout: [`Layout`]'s offsets evaluate them, and the WGSL prelude's offset functions
/// (`crack_y`, `axis_phi`, `w_at`, …) are written from them by `src/gpu/shader.rs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Floats {
    /// Per kept mode.
    pub nm: u32,
    /// Per disc axis (2 per disc).
    pub nu: u32,
    /// Per AMB axis (2 per AMB).
    pub nx: u32,
    /// Per crack.
    pub ncr: u32,
    /// Constant.
    pub one: u32,
}

impl Floats {
    /// `nm`·nm + `nu`·nu + `nx`·nx + `ncr`·ncr + `one`.
    pub const fn new(nm: u32, nu: u32, nx: u32, ncr: u32, one: u32) -> Self {
        Floats { nm, nu, nx, ncr, one }
    }
    /// The sum of two sizes.
    pub const fn plus(self, o: Floats) -> Self {
        Floats::new(self.nm + o.nm, self.nu + o.nu, self.nx + o.nx, self.ncr + o.ncr, self.one + o.one)
    }
    /// Its value for `lay`.
    pub fn eval(self, lay: &Layout) -> usize {
        let (nm, nu, nx, ncr) = (lay.nm as usize, 2 * lay.nd as usize, 2 * lay.na as usize, lay.ncr as usize);
        self.nm as usize * nm + self.nu as usize * nu + self.nx as usize * nx + self.ncr as usize * ncr + self.one as usize
    }
    /// Offset of each part inside its block (the sizes of the parts before it).
    pub fn offsets<const N: usize>(block: &[(&str, Floats); N]) -> [Floats; N] {
        let mut out = [Floats::new(0, 0, 0, 0, 0); N];
        for i in 1..N {
            out[i] = out[i - 1].plus(block[i - 1].1);
        }
        out
    }
    /// Size of a block (all its parts).
    pub fn size<const N: usize>(block: &[(&str, Floats); N]) -> Floats {
        Floats::offsets(block)[N - 1].plus(block[N - 1].1)
    }
    /// The same as a WGSL `u32` expression of the bound `lay`.
    pub fn wgsl(self) -> String {
        let terms = [(self.nm, "lay.nm"), (self.nu, "2u * lay.nd"), (self.nx, "2u * lay.na"), (self.ncr, "lay.ncr"), (self.one, "")];
        let parts: Vec<String> = terms
            .iter()
            .filter(|(c, _)| *c != 0)
            .map(|&(c, v)| if v.is_empty() { format!("{c}u") } else { format!("{c}u * {v}") })
            .collect();
        if parts.is_empty() {
            "0u".into()
        } else {
            format!("({})", parts.join(" + "))
        }
    }
}

/// The parts of one crack's block in order, with their sizes ([`CrackOffsets`] names them).
pub const CRACK_BLOCK: [(&str, Floats); 7] = [
    ("y", Floats::new(18, 0, 0, 0, 0)),
    ("ys", Floats::new(0, 0, 0, 0, 18)),
    ("yu", Floats::new(0, 18, 0, 0, 0)),
    ("ya", Floats::new(0, 0, 18, 0, 0)),
    ("pm", Floats::new(18, 0, 0, 0, 0)),
    ("pd", Floats::new(18, 0, 0, 0, 0)),
    ("h", Floats::new(0, 0, 0, 0, 36)),
];

/// The parts of one AMB axis's block ([`AxisOffsets`]).
pub const AXIS_BLOCK: [(&str, Floats); 6] = [
    ("phi", Floats::new(1, 0, 0, 0, 0)),
    ("psi_basis", Floats::new(1, 0, 0, 0, 0)),
    ("gu", Floats::new(0, 1, 0, 0, 0)),
    ("ga", Floats::new(0, 0, 1, 0, 0)),
    ("gc", Floats::new(0, 0, 0, 18, 0)),
    ("gl", Floats::new(0, 0, 0, 18, 0)),
];

/// The parts of one output channel's block ([`OutOffsets`]).
pub const OUT_BLOCK: [(&str, Floats); 5] = [
    ("phi", Floats::new(1, 0, 0, 0, 0)),
    ("gu", Floats::new(0, 1, 0, 0, 0)),
    ("ga", Floats::new(0, 0, 1, 0, 0)),
    ("gc", Floats::new(0, 0, 0, 18, 0)),
    ("gl", Floats::new(0, 0, 0, 18, 0)),
];

/// Strides of the crack-pair blocks W^{ab}_{cd} and V^{ab}_{cd} (6 × 6 each) in their indices
/// c, d (cracks) and a, b (rotation parts): ((c ncr + d) 9 + 3a + b) 36.
pub const PAIR_STRIDES: [(&str, Floats); 4] = [
    ("c", Floats::new(0, 0, 0, 9 * 36, 0)),
    ("d", Floats::new(0, 0, 0, 0, 9 * 36)),
    ("a", Floats::new(0, 0, 0, 0, 3 * 36)),
    ("b", Floats::new(0, 0, 0, 0, 36)),
];

impl Layout {
    fn parts<const N: usize>(&self, block: &[(&str, Floats); N], base: usize) -> [usize; N] {
        Floats::offsets(block).map(|f| base + f.eval(self))
    }
    /// Floats of one crack block.
    pub fn crack_stride(&self) -> usize {
        Floats::size(&CRACK_BLOCK).eval(self)
    }
    /// Offsets of crack `k`.
    pub fn crack(&self, k: usize) -> CrackOffsets {
        let [y, ys, yu, ya, pm, pd, h] = self.parts(&CRACK_BLOCK, self.o_crack[k] as usize);
        CrackOffsets { y, ys, yu, ya, pm, pd, h }
    }
    /// Floats of one AMB axis block.
    pub fn axis_stride(&self) -> usize {
        Floats::size(&AXIS_BLOCK).eval(self)
    }
    /// Offsets of AMB axis `a` (2 × AMB + 0 for y, + 1 for z).
    pub fn axis(&self, a: usize) -> AxisOffsets {
        let [phi, psi_basis, gu, ga, gc, gl] = self.parts(&AXIS_BLOCK, self.o_axis as usize + a * self.axis_stride());
        AxisOffsets { phi, psi_basis, gu, ga, gc, gl }
    }
    /// Floats of one output block.
    pub fn out_stride(&self) -> usize {
        Floats::size(&OUT_BLOCK).eval(self)
    }
    /// Offsets of output channel `o`.
    pub fn out(&self, o: usize) -> OutOffsets {
        let [phi, gu, ga, gc, gl] = self.parts(&OUT_BLOCK, self.o_out as usize + o * self.out_stride());
        OutOffsets { phi, gu, ga, gc, gl }
    }
    fn pair(&self, base: u32, idx: [usize; 4]) -> usize {
        let mut o = base as usize;
        for (i, (_, s)) in idx.iter().zip(PAIR_STRIDES) {
            o += i * s.eval(self);
        }
        o
    }
    /// Offset of W^{ab}_{cd}.
    pub fn w(&self, c: usize, d: usize, a: usize, b: usize) -> usize {
        self.pair(self.o_w, [c, d, a, b])
    }
    /// Offset of V^{ab}_{cd} (the same layout as W).
    pub fn v(&self, c: usize, d: usize, a: usize, b: usize) -> usize {
        self.pair(self.o_v, [c, d, a, b])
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

/// One dispatch's control (binding 6, a uniform): trajectories `first .. first + count` of the
/// bound buffers advance `n_steps` steps each; `row` invocations per row of the 2-D dispatch grid
/// (x groups × workgroup size). The WGSL struct is written from [`CONTROL_FIELDS`].
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Control {
    /// First trajectory of the dispatch.
    pub first: u32,
    /// Trajectories in the dispatch.
    pub count: u32,
    /// Steps per trajectory.
    pub n_steps: u32,
    /// Invocations per row of the grid.
    pub row: u32,
}

/// [`Control`]'s fields in order (all `u32`).
pub const CONTROL_FIELDS: [&str; 4] = ["first", "count", "n_steps", "row"];

/// How the kernel accesses a binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Read-only storage.
    Read,
    /// Read-write storage.
    ReadWrite,
    /// Uniform.
    Uniform,
}

/// One binding of group 0; its index is its place in [`BINDINGS`].
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    /// The WGSL variable.
    pub name: &'static str,
    /// Its WGSL type (`R` is the kernel precision).
    pub ty: &'static str,
    /// How the kernel accesses it.
    pub access: Access,
    /// Bytes of a fixed-size binding (its type's size); `None` for runtime-sized arrays.
    pub bytes: Option<usize>,
}

/// The kernel's bindings, group 0, in binding order: the one source of the WGSL declarations
/// (written into the prelude by `src/gpu/shader.rs`) and of the GPU backend's bind-group layout
/// and bind groups (`src/gpu/ensemble.rs`).
pub const BINDINGS: [Binding; 7] = [
    Binding { name: "lay", ty: "Layout", access: Access::Read, bytes: Some(std::mem::size_of::<Layout>()) },
    Binding { name: "sh", ty: "array<R>", access: Access::Read, bytes: None },
    Binding { name: "traj", ty: "array<Traj>", access: Access::Read, bytes: None },
    Binding { name: "tints", ty: "array<TrajInts>", access: Access::Read, bytes: None },
    Binding { name: "st", ty: "array<State>", access: Access::ReadWrite, bytes: None },
    Binding { name: "si", ty: "array<StateInts>", access: Access::ReadWrite, bytes: None },
    Binding { name: "ctl", ty: "Control", access: Access::Uniform, bytes: Some(std::mem::size_of::<Control>()) },
];

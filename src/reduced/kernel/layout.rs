//! The layout of the kernel's shared buffer and its bindings: no WGSL twin, its WGSL is generated
//! from here into the prelude by `src/gpu/shader.rs` (like `cost.rs`, nothing of it is a twin's
//! function). The block tables ([`CRACK_BLOCK`], [`AXIS_BLOCK`], [`OUT_BLOCK`], [`PAIR_STRIDES`])
//! are the one source of the offsets: [`Layout`]'s methods evaluate them and the prelude's offset
//! functions (`crack_y`, `axis_phi`, `out_gc`, `w_at`, …) are written from them
//! (`generated_offsets_are_the_layouts` checks the two agree); [`BINDINGS`] declares group 0 for
//! the prelude and the GPU backend's bind groups; [`Control`] is one dispatch's uniform, its WGSL
//! struct written from [`CONTROL_FIELDS`].

#![allow(clippy::needless_range_loop)]
use super::*;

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

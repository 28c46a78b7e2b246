//! From a basis and a rotor to the kernel's flat buffers (host side, f64, then rounded to the
//! kernel's precision): the crack operators B and H of each cracked element, the crack–crack
//! couplings W^{ab}, the basis rows the kernel reads, the closure-line tables of the depths in
//! use, the per-trajectory parameters, and the initial state (the linear steady state of the
//! uncracked reduced model, then the local forces settled at t = 0). The slow modes' restart
//! matrices come from `restart.rs` (re-exported here).

use super::basis::Basis;
use super::kernel::{
    self, Layout, Real, State, StateInts, Traj, TrajAxis, TrajCrack, TrajDisc, TrajInts, CLOSURE_NODES, MAX_AMBS, MAX_CRACKS, MAX_DISCS,
    ORBIT_POINTS, RESTART_FLOATS,
};
use super::restart::{restart_matrices, slow_modes};
use crate::crack::element::{cantilever_flexibility, equilibrium_matrix, frame_index, section_map};
use crate::crack::table::{depth_scale, grid_weights, CrackTable, POSITIONS};
use crate::crack::tada::{f1, f2};
use crate::error::{Error, Result};
use crate::model::assembly::element_data;
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::Rotor;
use crate::sim::crack::{rotor_section, CrackMode};
use nalgebra::{DMatrix, SMatrix};
use num_complex::Complex64;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Depth grid of the closure-line tables (a/D step; 40 tables to 0.5, built only where used).
/// Interpolation error 7e-5 relative (`docs/CRACK.md`).
pub const DEPTH_STEP: f64 = 0.0125;

/// Local-force iterations per stage: warm-started from the previous stage, 3 are enough for
/// 1X–4X to 1e-5 of the converged loop on the paper's cases (`docs/REDUCED.md`, measured).
pub const DEFAULT_ITERATIONS: usize = 2;

/// Transient revolutions that may end with a periodic restart of the slow modes
/// (`kernel::periodic_start`), the first ones in a row, each only when the revolution is not
/// steady: the restarts are a fixed-point iteration (each one's forcing was sampled along the
/// trajectory the previous one started, and the first also carries the fast modes' start
/// transient), so a converged run stops restarting by itself. Measured on the default rig
/// (tolerance 1e-6, revolutions to steady state): 6 at 18.1 and 100 rad/s, 11 at 500, 18 at
/// 1000, where the iteration contracts slowest (`docs/REDUCED.md` §4): 16 leaves a margin. At
/// most `sim::restart::MAX_PERIODIC_STARTS`, the full order's limit too.
pub const DEFAULT_PERIODIC_STARTS: usize = 16;

/// Iterations of the initial settle at t = 0 (cold start from a fully open crack).
pub const SETTLE_ITERATIONS: usize = 30;

/// Per-trajectory settings of a reduced run.
#[derive(Debug, Clone)]
pub struct CaseOptions {
    /// Crack behaviour.
    pub crack_mode: CrackMode,
    /// Local-force iterations per stage.
    pub iterations: usize,
    /// Steady-state tolerance [-].
    pub tolerance: f64,
    /// Revolutions always integrated.
    pub min_revs: usize,
    /// Revolutions before recording at the latest.
    pub max_revs: usize,
    /// Recorded revolutions.
    pub record_revs: usize,
    /// Scale of every AMB's P gain relative to the basis's (nominal) gains [-].
    pub p_scale: f64,
    /// Scale of every AMB's D gain [-].
    pub d_scale: f64,
    /// Node of the node channels.
    pub node: usize,
    /// Transient revolutions ending with a periodic restart of the slow modes (0: none).
    pub periodic_starts: usize,
}

/// The crack operators of a cracked element (reference-model §1): B = T C0⁻¹ Sᵀ (12 × 6, rows in
/// our element DOF order, columns crack-frame forces) and H = S C0⁻¹ Sᵀ (6 × 6).
pub fn crack_operators(rotor: &Rotor, k: usize) -> (SMatrix<f64, 12, 6>, SMatrix<f64, 6, 6>) {
    let c = &rotor.spec.cracks[k];
    let d = element_data(rotor, c.element - 1);
    let c0inv = cantilever_flexibility(&d).try_inverse().expect("the intact cantilever flexibility is positive definite");
    let s = section_map(d.length - c.position);
    let t = equilibrium_matrix(d.length);
    let bf = t * c0inv * s.transpose();
    let h = s * c0inv * s.transpose();
    let map = frame_index();
    let mut b = SMatrix::<f64, 12, 6>::zeros();
    for f in 0..12 {
        for j in 0..6 {
            b[(map[f], j)] = bf[(f, j)];
        }
    }
    (b, 0.5 * (h + h.transpose()))
}

/// P_a of R(φ) = P0 + cos φ P1 + sin φ P2 on the 12 element DOFs.
pub fn rotation_parts() -> [SMatrix<f64, 12, 12>; 3] {
    let mut p = [SMatrix::<f64, 12, 12>::zeros(); 3];
    for base in [0, 6] {
        for (a, b) in [(UY, UZ), (2, 3)] {
            p[1][(base + a, base + a)] = 1.0;
            p[1][(base + b, base + b)] = 1.0;
            p[2][(base + a, base + b)] = 1.0;
            p[2][(base + b, base + a)] = -1.0;
        }
        p[0][(base + UX, base + UX)] = 1.0;
        p[0][(base + TX, base + TX)] = 1.0;
    }
    p
}

/// Names and DOFs of the displacement channels (node y, z, axial, torsion; each AMB y, z) and the
/// current channels (each AMB y, z).
pub fn channels(rotor: &Rotor, node: usize) -> (Vec<(String, usize)>, Vec<String>) {
    let name = rotor.node_name(node);
    let mut d = vec![
        (format!("{name} y"), index(node, UY)),
        (format!("{name} z"), index(node, UZ)),
        (format!("{name} axial"), index(node, UX)),
        (format!("{name} torsion"), index(node, TX)),
    ];
    let mut c = Vec::new();
    for a in &rotor.spec.ambs {
        d.push((format!("{} y", a.name), index(a.node, UY)));
        d.push((format!("{} z", a.name), index(a.node, UZ)));
        c.push(format!("{} current y", a.name));
        c.push(format!("{} current z", a.name));
    }
    (d, c)
}

/// The kernel's buffers for one trajectory.
#[derive(Debug, Clone)]
pub struct Prepared<T: Real> {
    /// Sizes and offsets.
    pub layout: Layout,
    /// Shared data.
    pub shared: Vec<T>,
    /// Parameters.
    pub traj: Traj<T>,
    /// Integer parameters.
    pub ints: TrajInts,
    /// Initial state.
    pub state: State<T>,
    /// Initial integer state.
    pub state_ints: StateInts,
    /// Displacement channels (name, DOF).
    pub outputs: Vec<(String, usize)>,
    /// Current channels.
    pub currents: Vec<String>,
    /// q_s at the displacement channels [m, rad] (added to 0X).
    pub qs_out: Vec<f64>,
    /// Static control current i_s of each AMB axis [A] (added to the current channels' 0X).
    pub ic_static: Vec<f64>,
}

fn check_counts(rotor: &Rotor, ncr: usize) -> Result<()> {
    let s = &rotor.spec;
    if ncr > MAX_CRACKS {
        return Err(Error::invalid(
            "cracks",
            ncr,
            format!("the reduced model handles at most {MAX_CRACKS} cracks (the full order any number)"),
        ));
    }
    if s.ambs.len() > MAX_AMBS {
        return Err(Error::invalid("ambs", s.ambs.len(), format!("the reduced model handles at most {MAX_AMBS} AMBs")));
    }
    if s.discs.len() > MAX_DISCS {
        return Err(Error::invalid("discs", s.discs.len(), format!("the reduced model handles at most {MAX_DISCS} discs")));
    }
    Ok(())
}

impl<T: Real> TrajCrack<T> {
    fn zero() -> Self {
        TrajCrack {
            ca: T::ONE,
            sa: T::ZERO,
            w: [T::ZERO; 4],
            si_factors: [T::ZERO; 3],
            b: T::ZERO,
            r2q: T::ZERO,
            rho: [T::ZERO; CLOSURE_NODES],
        }
    }
}

/// The data every trajectory of an ensemble shares (one rotor geometry at one speed): the layout,
/// the shared buffer in f64 (rounded to the kernel precision by [`Shared::cast`]), the depth-grid
/// index of each table slot, the channels and the static offsets.
#[derive(Debug, Clone)]
pub struct Shared {
    /// Sizes and offsets.
    pub layout: Layout,
    /// Shared data in f64.
    pub data: Vec<f64>,
    /// Depth-grid index of each table slot (depth (g + 1) · DEPTH_STEP a/D).
    pub grid: Vec<usize>,
    /// Displacement channels (name, DOF).
    pub outputs: Vec<(String, usize)>,
    /// Current channels.
    pub currents: Vec<String>,
    /// q_s at the displacement channels [m, rad] (added to 0X).
    pub qs_out: Vec<f64>,
    /// Static control current i_s of each AMB axis [A] (added to the current channels' 0X).
    pub ic_static: Vec<f64>,
}

impl Shared {
    /// The shared buffer in the kernel's precision.
    pub fn cast<T: Real>(&self) -> Vec<T> {
        self.data.iter().map(|&v| T::of(v)).collect()
    }
}

fn grid_n() -> usize {
    (0.5 / DEPTH_STEP).round() as usize
}

/// Depth-grid indices (sorted, unique) of the tables the cracks of `rotor` interpolate between.
pub fn grid_of(rotor: &Rotor, opt: &CaseOptions) -> Vec<usize> {
    let ncr = if opt.crack_mode == CrackMode::Closed { 0 } else { rotor.spec.cracks.len().min(MAX_CRACKS) };
    let mut g: Vec<usize> = (0..ncr)
        .flat_map(|k| {
            let ratio = rotor.spec.cracks[k].depth / (2.0 * rotor_section(rotor, k).radius);
            let k0 = grid_weights(DEPTH_STEP, grid_n(), ratio).0;
            k0..k0 + 4
        })
        .collect();
    g.sort_unstable();
    g.dedup();
    g
}

fn check_options(rotor: &Rotor, opt: &CaseOptions) -> Result<usize> {
    let ncr = if opt.crack_mode == CrackMode::Closed { 0 } else { rotor.spec.cracks.len() };
    check_counts(rotor, ncr)?;
    if opt.node >= rotor.n_nodes() {
        return Err(Error::invalid("--node", opt.node, format!("must be a node index in 0..={}", rotor.n_nodes() - 1)));
    }
    if !(1..=64).contains(&opt.iterations) {
        return Err(Error::invalid("--crack-iterations", opt.iterations, "must be in 1..=64"));
    }
    if opt.periodic_starts > crate::sim::restart::MAX_PERIODIC_STARTS {
        return Err(Error::invalid(
            "--periodic-starts",
            opt.periodic_starts,
            format!("must be in 0..={}", crate::sim::restart::MAX_PERIODIC_STARTS),
        ));
    }
    for (name, v) in [("p_scale", opt.p_scale), ("d_scale", opt.d_scale)] {
        if !(v.is_finite() && (0.1..=10.0).contains(&v)) {
            return Err(Error::invalid(name, v, "must be in [0.1, 10] (a scale of the nominal gain)"));
        }
    }
    Ok(ncr)
}

/// Build the kernel buffers for `rotor` on `basis` (built for the same rotor, possibly with
/// other crack, unbalance or gain settings: those are per trajectory).
pub fn prepare<T: Real>(basis: &Basis, rotor: &Rotor, opt: &CaseOptions) -> Result<Prepared<T>> {
    let sh = shared(basis, rotor, opt, &grid_of(rotor, opt))?;
    let shared_t = sh.cast::<T>();
    let (traj, ints, state, state_ints) = point(basis, rotor, opt, &sh, &shared_t)?;
    Ok(Prepared {
        layout: sh.layout,
        shared: shared_t,
        traj,
        ints,
        state,
        state_ints,
        outputs: sh.outputs,
        currents: sh.currents,
        qs_out: sh.qs_out,
        ic_static: sh.ic_static,
    })
}

/// The shared data of `rotor`'s geometry on `basis`, with the closure-line tables of the depth-grid
/// indices `grid` (every depth the ensemble's trajectories need: [`grid_of`]). Cracks (element,
/// position, count), discs and AMBs come from `rotor`; depths, angles, eccentricities and gain
/// scales are per trajectory ([`point`]). The buffer is written in layout order: the modal tables,
/// each crack's block, the couplings W and V, the AMB axes, discs and outputs, the tables.
pub fn shared(basis: &Basis, rotor: &Rotor, opt: &CaseOptions, grid: &[usize]) -> Result<Shared> {
    let ncr = check_options(rotor, opt)?;
    let qs = &basis.statics.q;
    let (outputs, currents) = channels(rotor, opt.node);
    let blocks = Blocks::new(basis, rotor, ncr);
    let mut lay = layout_counts(basis, rotor, opt, ncr, outputs.len());
    let mut sh: Vec<f64> = Vec::new();
    modal_tables(&mut sh, &mut lay, basis);
    blocks.cracks(&mut sh, &mut lay);
    blocks.couplings(&mut sh, &mut lay);
    blocks.rows(&mut sh, &mut lay, &outputs);
    closure_tables(&mut sh, &mut lay, rotor, grid);
    let ic_static = static_currents(basis, rotor, &blocks.axis_dofs);
    let qs_out = outputs.iter().map(|(_, d)| qs[*d]).collect();
    Ok(Shared { layout: lay, data: sh, grid: grid.to_vec(), outputs, currents, qs_out, ic_static })
}

/// Where the next part of the shared buffer starts.
fn mark(sh: &[f64]) -> u32 {
    sh.len() as u32
}

/// The layout's counts and run settings, and the slow modes ([`slow_modes`]); the offsets follow
/// as the buffer is written.
fn layout_counts(basis: &Basis, rotor: &Rotor, opt: &CaseOptions, ncr: usize, nout: usize) -> Layout {
    let spec = &rotor.spec;
    let (nm, na, nd) = (basis.n_modes(), spec.ambs.len(), spec.discs.len());
    let n = basis.steps_per_rev;
    let mut lay = Layout {
        nm: nm as u32,
        ncr: ncr as u32,
        na: na as u32,
        nd: nd as u32,
        nout: nout as u32,
        steps_per_rev: n as u32,
        iterations: opt.iterations as u32,
        open_mode: (opt.crack_mode == CrackMode::Open) as u32,
        min_revs: opt.min_revs as u32,
        max_revs: opt.max_revs as u32,
        record_revs: opt.record_revs as u32,
        orbit_every: (n / ORBIT_POINTS) as u32,
        ..Default::default()
    };
    let slow = slow_modes(basis);
    for (i, m) in slow.iter().enumerate() {
        lay.slow[i] = *m as u32;
    }
    lay.n_slow = slow.len() as u32;
    lay.slow_revs = opt.periodic_starts as u32;
    lay
}

/// M_r⁻¹K_r and M_r⁻¹C_r, the half-step angle tables and sin θ at the closure-line nodes.
fn modal_tables(sh: &mut Vec<f64>, lay: &mut Layout, basis: &Basis) {
    let nm = basis.n_modes();
    let n = basis.steps_per_rev;
    lay.o_kd = mark(sh);
    sh.extend((0..nm * nm).map(|x| basis.kd[(x / nm, x % nm)]));
    lay.o_cd = mark(sh);
    sh.extend((0..nm * nm).map(|x| basis.cd[(x / nm, x % nm)]));
    lay.o_cos = mark(sh);
    sh.extend((0..2 * n).map(|j| (TAU * j as f64 / (2 * n) as f64).cos()));
    lay.o_sin = mark(sh);
    sh.extend((0..2 * n).map(|j| (TAU * j as f64 / (2 * n) as f64).sin()));
    lay.o_csin = mark(sh);
    sh.extend((0..CLOSURE_NODES).map(|k| (-FRAC_PI_2 + PI * k as f64 / (CLOSURE_NODES - 1) as f64).sin()));
}

/// What the crack, coupling and row blocks of the shared buffer are formed from: the basis, the
/// rotation parts P_a, each crack's operators (B, H), the global DOFs of the cracked elements,
/// the AMB axes and the disc axes, and G C_L G at the crack DOFs' columns.
struct Blocks<'a> {
    basis: &'a Basis,
    parts: [SMatrix<f64, 12, 12>; 3],
    ops: Vec<(SMatrix<f64, 12, 6>, SMatrix<f64, 6, 6>)>,
    crack_dofs: Vec<[usize; 12]>,
    axis_dofs: Vec<usize>,
    disc_dofs: Vec<usize>,
    /// G C_L G at the crack DOFs' columns (n_dof × 12 ncr): the first-order damping lag of the
    /// residual motion, r = G F − G C_L G Ḟ (`docs/REDUCED.md` §3).
    gcg: DMatrix<f64>,
}

impl<'a> Blocks<'a> {
    fn new(basis: &'a Basis, rotor: &Rotor, ncr: usize) -> Self {
        let spec = &rotor.spec;
        let g = &basis.g;
        let crack_dofs: Vec<[usize; 12]> = (0..ncr).map(|k| std::array::from_fn(|i| 6 * (spec.cracks[k].element - 1) + i)).collect();
        let axis_dofs: Vec<usize> = spec.ambs.iter().flat_map(|a| [index(a.node, UY), index(a.node, UZ)]).collect();
        let disc_dofs: Vec<usize> = spec.discs.iter().flat_map(|d| [index(d.node, UY), index(d.node, UZ)]).collect();
        let ops: Vec<_> = (0..ncr).map(|k| crack_operators(rotor, k)).collect();
        let cdofs: Vec<usize> = crack_dofs.iter().flatten().copied().collect();
        let g_cols = DMatrix::from_fn(g.nrows(), cdofs.len(), |i, j| g[(i, cdofs[j])]);
        let gcg = g * (&basis.c_l * &g_cols);
        Blocks { basis, parts: rotation_parts(), ops, crack_dofs, axis_dofs, disc_dofs, gcg }
    }

    /// L_cᵀ x P_aᵀ B for one row x of G (or G C_L G) at crack k's element DOFs, `x(i)`: 3 × 6.
    fn through(&self, k: usize, x: &dyn Fn(usize) -> f64) -> Vec<f64> {
        let mut out = Vec::new();
        for pa in &self.parts {
            let pb = pa.transpose() * self.ops[k].0;
            for jj in 0..6 {
                out.push((0..12).map(|i| x(i) * pb[(i, jj)]).sum());
            }
        }
        out
    }

    /// B_kᵀ P_a X_kl P_bᵀ B_l for every crack pair and pair of rotation parts, X_kl the 12×12
    /// block `x(k, l, i, j)` at the two elements' DOFs (W from G, V from G C_L G). With `fold`, a
    /// diagonal pair's nine blocks are stored as the five that `kernel::coupling` weighs by 1,
    /// cos φ, sin φ, cos 2φ, sin 2φ (t_a t_b with t = (1, cos φ, sin φ)): D0 = W00 + (W11 +
    /// W22)/2, D1 = W01 + W10, D2 = W02 + W20, D3 = (W11 − W22)/2, D4 = (W12 + W21)/2 in the
    /// slots (0, 0), (0, 1), (0, 2), (1, 0), (1, 1), the other four zero.
    fn pair_blocks(&self, sh: &mut Vec<f64>, fold: bool, x: &dyn Fn(usize, usize, usize, usize) -> f64) {
        let (parts, ops) = (&self.parts, &self.ops);
        let ncr = ops.len();
        for k in 0..ncr {
            for l in 0..ncr {
                let xkl = SMatrix::<f64, 12, 12>::from_fn(|i, j| x(k, l, i, j));
                let mut blocks = Vec::with_capacity(9);
                for pa in parts {
                    for pb in parts {
                        blocks.push(ops[k].0.transpose() * pa * xkl * pb.transpose() * ops[l].0);
                    }
                }
                if fold && k == l {
                    let w = |a: usize, b: usize| blocks[3 * a + b];
                    let z = SMatrix::<f64, 6, 6>::zeros();
                    blocks = vec![
                        w(0, 0) + (w(1, 1) + w(2, 2)) * 0.5,
                        w(0, 1) + w(1, 0),
                        w(0, 2) + w(2, 0),
                        (w(1, 1) - w(2, 2)) * 0.5,
                        (w(1, 2) + w(2, 1)) * 0.5,
                        z,
                        z,
                        z,
                        z,
                    ];
                }
                for w in &blocks {
                    sh.extend((0..36).map(|x| w[(x / 6, x % 6)]));
                }
            }
        }
    }

    /// Each crack's block ([`kernel::CRACK_BLOCK`]): Bᵀ P_a X for X = Φ_c, q_s, G_cU, G_cA, then
    /// Ψ_cᵀ P_aᵀ B, (Ψᵀ C_L G)_c P_aᵀ B and H.
    fn cracks(&self, sh: &mut Vec<f64>, lay: &mut Layout) {
        let basis = self.basis;
        let (g, qs) = (&basis.g, &basis.statics.q);
        let (nm, na, nd) = (basis.n_modes(), self.axis_dofs.len() / 2, self.disc_dofs.len() / 2);
        let (disc_dofs, axis_dofs) = (&self.disc_dofs, &self.axis_dofs);
        for k in 0..self.ops.len() {
            lay.o_crack[k] = mark(sh);
            let (b, h) = &self.ops[k];
            let dofs = &self.crack_dofs[k];
            let bt: Vec<SMatrix<f64, 6, 12>> = self.parts.iter().map(|pa| b.transpose() * pa).collect();
            // Bᵀ P_a X for X = Φ_c, q_s, G_cU, G_cA (12-row blocks at the element DOFs).
            let left = |sh: &mut Vec<f64>, cols: usize, x: &dyn Fn(usize, usize) -> f64| {
                for m in &bt {
                    for i in 0..6 {
                        for c in 0..cols {
                            sh.push((0..12).map(|r| m[(i, r)] * x(dofs[r], c)).sum());
                        }
                    }
                }
            };
            left(sh, nm, &|d, m| basis.phi[(d, m)]);
            left(sh, 1, &|d, _| qs[d]);
            left(sh, 2 * nd, &|d, u| g[(d, disc_dofs[u])]);
            left(sh, 2 * na, &|d, a| g[(d, axis_dofs[a])]);
            // Ψ_cᵀ P_aᵀ B and (Ψᵀ C_L G)_c P_aᵀ B (nm × 6 each).
            for src in [&basis.psi_basis.transpose(), &basis.psi_basis_cg] {
                for pa in &self.parts {
                    let pb = pa.transpose() * b;
                    for m in 0..nm {
                        for jj in 0..6 {
                            sh.push((0..12).map(|i| src[(m, dofs[i])] * pb[(i, jj)]).sum());
                        }
                    }
                }
            }
            sh.extend((0..36).map(|x| h[(x / 6, x % 6)]));
            debug_assert_eq!(sh.len() - lay.o_crack[k] as usize, lay.crack_stride());
        }
    }

    /// The crack–crack couplings W (from G, diagonal pairs folded) and V (from G C_L G).
    fn couplings(&self, sh: &mut Vec<f64>, lay: &mut Layout) {
        let (g, gcg, crack_dofs) = (&self.basis.g, &self.gcg, &self.crack_dofs);
        lay.o_w = mark(sh);
        self.pair_blocks(sh, true, &|k, l, i, j| g[(crack_dofs[k][i], crack_dofs[l][j])]);
        lay.o_v = mark(sh);
        self.pair_blocks(sh, false, &|k, l, i, j| gcg[(crack_dofs[k][i], 12 * l + j)]);
    }

    /// The basis rows of the AMB axes ([`kernel::AXIS_BLOCK`]), the disc axes (Ψ rows, then
    /// Ψᵀ C_L G at the disc axes) and the output channels ([`kernel::OUT_BLOCK`]).
    fn rows(&self, sh: &mut Vec<f64>, lay: &mut Layout, outputs: &[(String, usize)]) {
        let basis = self.basis;
        let (g, gcg, crack_dofs) = (&basis.g, &self.gcg, &self.crack_dofs);
        let (disc_dofs, axis_dofs) = (&self.disc_dofs, &self.axis_dofs);
        let (nm, ncr) = (basis.n_modes(), self.ops.len());
        lay.o_axis = mark(sh);
        for &da in axis_dofs {
            sh.extend((0..nm).map(|m| basis.phi[(da, m)]));
            sh.extend((0..nm).map(|m| basis.psi_basis[(da, m)]));
            sh.extend(disc_dofs.iter().map(|&u| g[(da, u)]));
            sh.extend(axis_dofs.iter().map(|&b| g[(da, b)]));
            for k in 0..ncr {
                sh.extend(self.through(k, &|i| g[(da, crack_dofs[k][i])]));
            }
            for k in 0..ncr {
                sh.extend(self.through(k, &|i| gcg[(da, 12 * k + i)]));
            }
        }
        lay.o_disc = mark(sh);
        for &du in disc_dofs {
            sh.extend((0..nm).map(|m| basis.psi_basis[(du, m)]));
        }
        lay.o_du = mark(sh);
        for m in 0..nm {
            sh.extend(disc_dofs.iter().map(|&u| basis.psi_basis_cg[(m, u)]));
        }
        lay.o_out = mark(sh);
        for (_, d) in outputs {
            sh.extend((0..nm).map(|m| basis.phi[(*d, m)]));
            sh.extend(disc_dofs.iter().map(|&u| g[(*d, u)]));
            sh.extend(axis_dofs.iter().map(|&b| g[(*d, b)]));
            for k in 0..ncr {
                sh.extend(self.through(k, &|i| g[(*d, crack_dofs[k][i])]));
            }
            for k in 0..ncr {
                sh.extend(self.through(k, &|i| gcg[(*d, 12 * k + i)]));
            }
        }
    }
}

/// Closure-line tables of the grid depths in use: per depth, the cumulative table G and its
/// density w at every table position, the kept entries (`kernel::FLEX_ENTRIES`) in
/// `kernel::flex_entry` order.
fn closure_tables(sh: &mut Vec<f64>, lay: &mut Layout, rotor: &Rotor, grid: &[usize]) {
    let spec = &rotor.spec;
    lay.o_tab = mark(sh);
    let nu = spec.material.poisson_ratio;
    for &gi in grid {
        let t = CrackTable::new((gi + 1) as f64 * DEPTH_STEP, nu, spec.crack_constants);
        for mats in [&t.cumulative, &t.density] {
            for m in mats.iter().take(POSITIONS) {
                // The kept entries (`kernel::FLEX_ENTRIES`), in `kernel::flex_entry` order.
                for g in 0..2 {
                    for x in 0..3 {
                        for y in x..3 {
                            sh.push(m[(kernel::group_member(g, x), kernel::group_member(g, y))]);
                        }
                    }
                }
            }
        }
    }
}

/// The static control current i_s = i_c0 − P x_s of each AMB axis (`axis_dofs`: their global
/// DOFs, y and z per AMB).
fn static_currents(basis: &Basis, rotor: &Rotor, axis_dofs: &[usize]) -> Vec<f64> {
    let st = &basis.statics;
    let qs = &st.q;
    let mut ic_static = Vec::new();
    for (i, _) in rotor.spec.ambs.iter().enumerate() {
        for ax in 0..2 {
            let ic0 = [st.current_y[i], st.current_z[i]][ax];
            ic_static.push(ic0 - basis.laws[i].p * qs[axis_dofs[2 * i + ax]]);
        }
    }
    ic_static
}

/// Per-trajectory parameters and initial state of `rotor` (its crack depths and angles, disc
/// unbalance, `opt`'s gain scales and tolerance) on the shared data `sh` (`shared_t` = `sh` in
/// the kernel precision): the linear steady state of the uncracked reduced model, then the local
/// forces settled at t = 0.
pub fn point<T: Real>(
    basis: &Basis,
    rotor: &Rotor,
    opt: &CaseOptions,
    sh: &Shared,
    shared_t: &[T],
) -> Result<(Traj<T>, TrajInts, State<T>, StateInts)> {
    let ncr = check_options(rotor, opt)?;
    let lay = sh.layout;
    if ncr != lay.ncr as usize {
        return Err(Error::invalid("cracks", ncr, format!("every point of an ensemble needs the same crack count ({})", lay.ncr)));
    }
    let spec = &rotor.spec;
    let (nm, na, nd) = (basis.n_modes(), spec.ambs.len(), spec.discs.len());
    if na != lay.na as usize || nd != lay.nd as usize || nm != lay.nm as usize {
        return Err(Error::invalid("model", spec.name.clone(), "every point of an ensemble needs the same discs, AMBs and basis"));
    }
    let axis_dofs: Vec<usize> = spec.ambs.iter().flat_map(|a| [index(a.node, UY), index(a.node, UZ)]).collect();
    let (traj, ints) = trajectory(basis, rotor, opt, sh, &axis_dofs)?;
    let (state, state_ints) = initial_state(basis, rotor, &lay, shared_t, &traj, &ints)?;
    Ok((traj, ints, state, state_ints))
}

/// The parameters of one trajectory ([`point`]): its cracks (angles, depth-interpolation weights
/// and table slots in `sh`'s grid, the K_I sign's geometry), disc unbalance, AMB axes with `opt`'s
/// gain scales (`axis_dofs`: their global DOFs), and the slow modes' restart matrices.
fn trajectory<T: Real>(basis: &Basis, rotor: &Rotor, opt: &CaseOptions, sh: &Shared, axis_dofs: &[usize]) -> Result<(Traj<T>, TrajInts)> {
    let lay = sh.layout;
    let spec = &rotor.spec;
    let (ncr, na) = (lay.ncr as usize, spec.ambs.len());
    let qs = &basis.statics.q;
    let mut ints = TrajInts::default();
    let mut traj = Traj {
        h: T::of(basis.h),
        omega: T::of(basis.omega),
        tol: T::of(opt.tolerance.max(T::STEADY_FLOOR)),
        crack: [TrajCrack::zero(); MAX_CRACKS],
        disc: [TrajDisc { u: T::ZERO, cb: T::ONE, sb: T::ZERO }; MAX_DISCS],
        axis: [TrajAxis {
            xs: T::ZERO,
            dpx: T::ZERO,
            p: T::ZERO,
            d: T::ZERO,
            up: T::ZERO,
            um: T::ZERO,
            s0: T::ONE,
            km: T::ZERO,
            imax: T::ZERO,
            keff: T::ZERO,
            ceff: T::ZERO,
            ics: T::ZERO,
        }; 2 * MAX_AMBS],
        clearance: [T::ZERO; MAX_AMBS],
        restart: [T::ZERO; RESTART_FLOATS],
    };
    for k in 0..ncr {
        let c = &spec.cracks[k];
        let sec = rotor_section(rotor, k);
        let ratio = c.depth / (2.0 * sec.radius);
        let (k0, w) = grid_weights(DEPTH_STEP, grid_n(), ratio);
        for q in 0..4 {
            let slot = sh.grid.iter().position(|&g| g == k0 + q).ok_or_else(|| {
                Error::invalid(format!("cracks[{k}].depth"), c.depth, "needs a depth table the ensemble's shared data lacks")
            })?;
            ints.slots[k][q] = slot as u32;
        }
        let tc = &mut traj.crack[k];
        tc.ca = T::of(c.angle.cos());
        tc.sa = T::of(c.angle.sin());
        for (q, (tw, wq)) in tc.w.iter_mut().zip(w).enumerate() {
            let dq = (k0 + q + 1) as f64 * DEPTH_STEP;
            *tw = T::of(wq * depth_scale(ratio) / depth_scale(dq));
        }
        let (ep, r) = (sec.e_prime(), sec.radius);
        tc.si_factors = [T::of(1.0 / (ep * r)), T::of(1.0 / (ep * r * r)), T::of(1.0 / (ep * r.powi(3)))];
        let b = sec.half_width();
        tc.b = T::of(b);
        tc.r2q = T::of(r * r / 4.0);
        for kk in 0..CLOSURE_NODES {
            let x = b * (-FRAC_PI_2 + PI * kk as f64 / (CLOSURE_NODES - 1) as f64).sin();
            let rr = (r * r - x * x).max(0.0).sqrt();
            let s = sec.strip_depth(x) / (2.0 * rr).max(f64::MIN_POSITIVE);
            tc.rho[kk] = T::of(rr * f2(s) / f1(s));
        }
    }
    for (d, disc) in spec.discs.iter().enumerate() {
        traj.disc[d] = TrajDisc {
            u: T::of(disc.mass * disc.eccentricity * basis.omega * basis.omega),
            cb: T::of(disc.eccentricity_angle.cos()),
            sb: T::of(disc.eccentricity_angle.sin()),
        };
    }
    let st = &basis.statics;
    for (i, a) in spec.ambs.iter().enumerate() {
        let law = &basis.laws[i];
        let lins = [st.ambs[i].0, st.ambs[i].1];
        for ax in 0..2 {
            let xs = qs[axis_dofs[2 * i + ax]];
            let ics = sh.ic_static[2 * i + ax];
            let p = law.p * opt.p_scale;
            traj.axis[2 * i + ax] = TrajAxis {
                xs: T::of(xs),
                dpx: T::of((p - law.p) * xs),
                p: T::of(p),
                d: T::of(law.d * opt.d_scale),
                up: T::of(law.i0 + ics),
                um: T::of(law.i0 - ics),
                s0: T::of(law.s0),
                km: T::of(law.k_m),
                imax: T::of(law.i_max),
                keff: T::of(lins[ax].k_eff),
                ceff: T::of(lins[ax].c_eff),
                ics: T::of(ics),
            };
        }
        traj.clearance[i] = T::of(a.backup_clearance);
    }
    let gains: Vec<(usize, f64, f64)> = (0..2 * na)
        .map(|x| {
            let (law, lin) = (&basis.laws[x / 2], if x % 2 == 0 { st.ambs[x / 2].0 } else { st.ambs[x / 2].1 });
            (axis_dofs[x], lin.k_i * law.p * (opt.p_scale - 1.0), lin.k_i * law.d * (opt.d_scale - 1.0))
        })
        .collect();
    let slow: Vec<usize> = lay.slow[..lay.n_slow as usize].iter().map(|&m| m as usize).collect();
    for (r, x) in traj.restart.iter_mut().zip(restart_matrices(basis, &slow, &gains)) {
        *r = T::of(x);
    }
    Ok((traj, ints))
}

/// The initial state of a trajectory ([`point`]): the linear steady unbalance response of the
/// uncracked reduced model, (Kd − ω² I + iω Cd) H = Ψᵀ F̂, η = Re H, η̇ = Re(iω H), every crack
/// fully open, then the local forces settled at t = 0 (`kernel::settle`).
fn initial_state<T: Real>(
    basis: &Basis,
    rotor: &Rotor,
    lay: &Layout,
    shared_t: &[T],
    traj: &Traj<T>,
    ints: &TrajInts,
) -> Result<(State<T>, StateInts)> {
    let spec = &rotor.spec;
    let (nm, ncr) = (lay.nm as usize, lay.ncr as usize);
    let w = basis.omega;
    let a = DMatrix::from_fn(nm, nm, |i, j| Complex64::new(basis.kd[(i, j)] - if i == j { w * w } else { 0.0 }, w * basis.cd[(i, j)]));
    let mut f = nalgebra::DVector::from_element(nm, Complex64::new(0.0, 0.0));
    for d in &spec.discs {
        let amp = Complex64::from_polar(d.mass * d.eccentricity * w * w, d.eccentricity_angle);
        for m in 0..nm {
            f[m] += basis.psi_basis[(index(d.node, UY), m)] * Complex64::i() * amp + basis.psi_basis[(index(d.node, UZ), m)] * amp;
        }
    }
    let hres =
        a.lu().solve(&f).ok_or_else(|| Error::Numerical("reduced model: singular modal dynamic stiffness at the running speed".into()))?;
    let mut state = State::<T>::zero();
    for m in 0..nm {
        state.eta[m] = T::of(hres[m].re);
        state.v[m] = T::of(-w * hres[m].im);
    }
    let mut state_ints = StateInts::default();
    for k in 0..ncr {
        state_ints.nint[k] = 1;
        state.open[k] = [T::ZERO, T::of((POSITIONS - 1) as f64), T::ZERO, T::ZERO];
        state.cf[k] =
            kernel::crack_flexibility(lay, shared_t, &traj.crack[k], &ints.slots[k], &mut kernel::Segments::empty(), k, 1, &state.open[k]);
    }
    kernel::settle(lay, shared_t, traj, ints, &mut state, &mut state_ints, SETTLE_ITERATIONS);
    Ok((state, state_ints))
}

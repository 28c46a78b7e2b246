//! One RK4 stage of the reduced model, in named steps: twin of `shaders/reduced/stage.wgsl`,
//! function for function (derivation: `docs/REDUCED.md`).
//!
//! On the angle part of its [`Frame`] ([`angle_frame`], `frame.rs`), [`stage`] runs
//! [`rigid_inputs`], [`local_loop`] (AMB corrections, section forces, the compatibility system,
//! openings, closure lines) and [`opening_rates`] (`local.rs`), the AMB corrections with the fresh
//! rates, [`rotated_rates`], [`modal_acceleration`] and, at a step's first stage, [`outputs`].

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;

/// What a stage evaluation may also produce: the channel values at this state (stage 1 of a step).
pub struct Sample<T> {
    /// Channel values: displacement channels (relative to q_s) [m, rad], then control-current
    /// changes from the static currents [A].
    pub values: [T; MAX_CHANNELS],
    /// Absolute journal positions of each AMB axis [m].
    pub journal: [T; MAX_AXES],
}

/// Refresh `Frame::wr`, the rate of each crack's rotated opening, w_kr = ṫ_r δ_k + t_r δ̇_k
/// (t_0 = 1, ṫ_0 = 0: w_k0 = δ̇_k), from the current openings and rates.
pub fn rotated_rates<T: Real>(lay: &Layout, st: &State<T>, fr: &mut Frame<T>) {
    for k in 0..lay.ncr as usize {
        fr.wr[k][0] = st.ddelta[k];
        for r in 1..3 {
            for i in 0..6 {
                fr.wr[k][r][i] = fr.td[k][r] * st.delta[k][i] + fr.t[k][r] * st.ddelta[k][i];
            }
        }
    }
}

/// `x` plus the motion the openings cause at a point with the rows `gc` (G × L_c P_aᵀ B) and `gl`
/// ((G C_L G) × L_c P_aᵀ B) per crack and rotation part: Σ t_a (g_a · δ) − l_a · w_a, the
/// residual motion and its damping lag, −(G C_L G) d/dt(Rᵀ B δ) (w: [`rotated_rates`]).
pub fn add_openings<T: Real>(lay: &Layout, sh: &[T], st: &State<T>, fr: &Frame<T>, gc: usize, gl: usize, x: T) -> T {
    let mut x = x;
    for k in 0..lay.ncr as usize {
        for r in 0..3 {
            let base = gc + 18 * k + 6 * r;
            let lag = gl + 18 * k + 6 * r;
            let (mut dot, mut l) = (T::ZERO, T::ZERO);
            for i in 0..6 {
                dot += sh[base + i] * st.delta[k][i];
                l += sh[lag + i] * fr.wr[k][r][i];
            }
            x += fr.t[k][r] * dot - l;
        }
    }
    x
}

/// Step 8, the modal acceleration: −Kd η − Cd v + Ψᵀ (f_U + Δf + Σ Rᵀ B δ) − Ψᵀ C_L G (ḟ_U +
/// Σ d/dt Rᵀ B δ).
pub fn modal_acceleration<T: Real>(lay: &Layout, sh: &[T], st: &State<T>, fr: &Frame<T>, eta: &[T; MM], v: &[T; MM]) -> [T; MM] {
    let (nm, nu, nx) = (lay.nm as usize, 2 * lay.nd as usize, 2 * lay.na as usize);
    let mut acc = [T::ZERO; MM];
    // Offsets looked up once, not per mode.
    let psi_rows: [usize; MAX_AXES] = std::array::from_fn(|b| if b < nx { lay.axis(b).psi_basis } else { 0 });
    let cracks: [CrackOffsets; MAX_CRACKS] = std::array::from_fn(|k| lay.crack(k));
    for m in 0..nm {
        let mut a = T::ZERO;
        for n in 0..nm {
            a -= sh[lay.o_kd as usize + m * nm + n] * eta[n] + sh[lay.o_cd as usize + m * nm + n] * v[n];
        }
        for u in 0..nu {
            a += sh[lay.o_disc as usize + u * nm + m] * fr.fu[u] - sh[lay.o_du as usize + m * nu + u] * fr.dfu[u];
        }
        for b in 0..nx {
            a += sh[psi_rows[b] + m] * st.df[b];
        }
        for k in 0..lay.ncr as usize {
            let o = &cracks[k];
            for r in 0..3 {
                let row = 6 * (r * nm + m);
                let mut pm = T::ZERO;
                let mut pd = T::ZERO;
                for i in 0..6 {
                    pm += sh[o.pm + row + i] * st.delta[k][i];
                    pd += sh[o.pd + row + i] * fr.wr[k][r][i];
                }
                a += fr.t[k][r] * pm - pd;
            }
        }
        acc[m] = a;
    }
    acc
}

/// Step 9, the outputs at a step's first stage: every displacement channel, every control-current
/// change (the PD law at the final forces) and the absolute journal positions.
pub fn outputs<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, st: &State<T>, fr: &Frame<T>, eta: &[T; MM], out: &mut Sample<T>) {
    let (nm, nu, nx, nout) = (lay.nm as usize, 2 * lay.nd as usize, 2 * lay.na as usize, lay.nout as usize);
    for o in 0..nout {
        let oo = lay.out(o);
        let mut x = T::ZERO;
        for m in 0..nm {
            x += sh[oo.phi + m] * eta[m];
        }
        for u in 0..nu {
            x += sh[oo.gu + u] * fr.fu[u];
        }
        for b in 0..nx {
            x += sh[oo.ga + b] * st.df[b];
        }
        out.values[o] = add_openings(lay, sh, st, fr, oo.gc, oo.gl, x);
    }
    for a in 0..nx {
        let x = axis_position(lay, sh, st, fr, a);
        let v = fr.va[a] + axis_residual_velocity(lay, st, fr, a);
        out.values[nout + a] = amb_axis(&tp.axis[a], x, v).1;
        out.journal[a] = tp.axis[a].xs + x;
    }
}

/// One stage: the local forces at (η, v) with the angle part of `fr` ([`angle_frame`]), then
/// the modal acceleration. `iterations` iterations of the local loop (more at the initial
/// settle). Writes only the stage's own part of `fr` (rigid inputs, the open part used); `seg`
/// keeps the table segments of the closure-line ends (`flex.rs`).
#[allow(clippy::too_many_arguments)]
pub fn stage<T: Real>(
    lay: &Layout,
    sh: &[T],
    tp: &Traj<T>,
    ti: &TrajInts,
    st: &mut State<T>,
    si: &mut StateInts,
    fr: &mut Frame<T>,
    seg: &mut Segments<T>,
    eta: &[T; MM],
    v: &[T; MM],
    iterations: usize,
    sample: Option<&mut Sample<T>>,
) -> [T; MM] {
    rigid_inputs(lay, sh, fr, eta, v);
    let mut am = [T::ZERO; 144];
    let mut piv = [0usize; 12];
    if local_loop(lay, sh, tp, ti, st, si, fr, seg, iterations, &mut am, &mut piv) {
        opening_rates(lay, sh, tp, ti, st, fr, seg, &mut am, &mut piv);
    }
    if lay.ncr > 0 {
        amb_corrections(lay, sh, tp, st, fr);
    }
    rotated_rates(lay, st, fr);
    let acc = modal_acceleration(lay, sh, st, fr, eta, v);
    if let Some(out) = sample {
        outputs(lay, sh, tp, st, fr, eta, out);
    }
    acc
}

//! The angle part of an RK4 stage, in named steps: twin of `shaders/reduced/frame.wgsl`, function
//! for function (derivation: `docs/REDUCED.md`).
//!
//! [`angle_frame`] runs [`unbalance`], [`rotations`], [`amb_rows`], [`coupling`] (with
//! [`coupling_diagonal`]) and [`damping_lag`]: the part of a stage's [`Frame`] that stages at the
//! same shaft angle share. The stage's own steps read it: `local.rs` (the local forces) and
//! `stage.rs` (the modal acceleration, the outputs and [`stage`] itself).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;

/// What the steps of one stage share: written by the first five steps (and the open part used by
/// the local loop), read by the rest.
#[derive(Clone, Copy)]
pub struct Frame<T> {
    /// Unbalance forces at the disc axes f_U [N].
    pub fu: [T; 2 * MAX_DISCS],
    /// Their rates ḟ_U [N/s].
    pub dfu: [T; 2 * MAX_DISCS],
    /// Rotation coefficients t = (1, cos φ_k, sin φ_k) of each crack frame, φ_k = θ + α_k.
    pub t: [[T; 3]; MAX_CRACKS],
    /// Their rates ṫ [1/s].
    pub td: [[T; 3]; MAX_CRACKS],
    /// Per crack and rotation part a: z_a = Bᵀ P_a (q_s + Φ_c η + G_cU f_U) [N, N·m].
    pub z: [[[T; 6]; 3]; MAX_CRACKS],
    /// Their rates zd_a = Bᵀ P_a (Φ_c v + G_cU ḟ_U).
    pub zd: [[[T; 6]; 3]; MAX_CRACKS],
    /// The rigid section forces z_a + Bᵀ P_a G_cA Δf of the last [`section_forces`]: the opening
    /// rates' (the same Δf).
    pub zr: [[[T; 6]; 3]; MAX_CRACKS],
    /// Modal + unbalance part of each AMB axis's position (relative to x_s) [m].
    pub x0: [T; MAX_AXES],
    /// Its velocity [m/s].
    pub va: [T; MAX_AXES],
    /// Per AMB axis and crack, the rows of the openings' part of the axis position and velocity
    /// at this angle, [xd, xv, vd, vv] ([`amb_rows`]).
    pub amb: [[[[T; 6]; 4]; MAX_CRACKS]; MAX_AXES],
    /// Coupling E_kl per crack pair (k MAX_CRACKS + l), with the damping lag of the rates.
    pub e: [[T; 36]; MAX_PAIRS],
    /// Its rate Ė_kl.
    pub ed: [[T; 36]; MAX_PAIRS],
    /// E_kl of the section forces, with their implicit damping lag.
    pub el: [[T; 36]; MAX_PAIRS],
    /// Right-hand side of the implicit damping lag in the section forces.
    pub lagq: [T; 12],
    /// The same in their rates.
    pub lagr: [T; 12],
    /// The rate of each crack's rotated opening w_kr = ṫ_r δ_k + t_r δ̇_k ([`rotated_rates`]):
    /// refreshed at the end of a stage, read by the modal acceleration and the outputs.
    pub wr: [[[T; 6]; 3]; MAX_CRACKS],
    /// C of the open part the last factorization used, per crack (kept entries, SI).
    pub cused: [[T; FLEX_ENTRIES]; MAX_CRACKS],
    /// Its open intervals (table coordinates τ).
    pub oused: [[T; 4]; MAX_CRACKS],
    /// Their count.
    pub nused: [u32; MAX_CRACKS],
}

impl<T: Real> Frame<T> {
    /// All zeros.
    pub fn zero() -> Self {
        Frame {
            fu: [T::ZERO; 2 * MAX_DISCS],
            dfu: [T::ZERO; 2 * MAX_DISCS],
            t: [[T::ZERO; 3]; MAX_CRACKS],
            td: [[T::ZERO; 3]; MAX_CRACKS],
            z: [[[T::ZERO; 6]; 3]; MAX_CRACKS],
            zd: [[[T::ZERO; 6]; 3]; MAX_CRACKS],
            zr: [[[T::ZERO; 6]; 3]; MAX_CRACKS],
            x0: [T::ZERO; MAX_AXES],
            va: [T::ZERO; MAX_AXES],
            amb: [[[[T::ZERO; 6]; 4]; MAX_CRACKS]; MAX_AXES],
            e: [[T::ZERO; 36]; MAX_PAIRS],
            ed: [[T::ZERO; 36]; MAX_PAIRS],
            el: [[T::ZERO; 36]; MAX_PAIRS],
            lagq: [T::ZERO; 12],
            lagr: [T::ZERO; 12],
            cused: [[T::ZERO; FLEX_ENTRIES]; MAX_CRACKS],
            wr: [[[T::ZERO; 6]; 3]; MAX_CRACKS],
            oused: [[T::ZERO; 4]; MAX_CRACKS],
            nused: [0; MAX_CRACKS],
        }
    }
}

/// Step 1, unbalance at shaft-angle index `j`: f_y = −mεω² sin(θ + β), f_z = mεω² cos(θ + β),
/// and their time derivatives.
pub fn unbalance<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, j: usize, fr: &mut Frame<T>) {
    let c = sh[lay.o_cos as usize + j];
    let s = sh[lay.o_sin as usize + j];
    let w = tp.omega;
    for d in 0..lay.nd as usize {
        let td = &tp.disc[d];
        let cb = c * td.cb - s * td.sb;
        let sb = s * td.cb + c * td.sb;
        fr.fu[2 * d] = -(td.u * sb);
        fr.fu[2 * d + 1] = td.u * cb;
        fr.dfu[2 * d] = -(w * td.u * cb);
        fr.dfu[2 * d + 1] = -(w * td.u * sb);
    }
}

/// Step 2, rotations: t = (1, cos φ_k, sin φ_k) of each crack frame, φ_k = θ + α_k, and ṫ.
pub fn rotations<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, j: usize, fr: &mut Frame<T>) {
    let c = sh[lay.o_cos as usize + j];
    let s = sh[lay.o_sin as usize + j];
    let w = tp.omega;
    for k in 0..lay.ncr as usize {
        let ck = c * tp.crack[k].ca - s * tp.crack[k].sa;
        let sk = s * tp.crack[k].ca + c * tp.crack[k].sa;
        fr.t[k] = [T::ONE, ck, sk];
        fr.td[k] = [T::ZERO, -(w * sk), w * ck];
    }
}

/// Step 2b, the openings' rows of each AMB axis at this angle (rows g_r, l_r: the axis's `gc`,
/// `gl` per crack and rotation part; t_0 = 1, ṫ_0 = 0). With w_r = ṫ_r δ + t_r δ̇ the position's
/// Σ_r t_r g_r · δ − l_r · w_r is xd · δ − xv · δ̇ (xd = Σ_r t_r g_r − ṫ_r l_r, xv = Σ_r t_r l_r)
/// and the velocity's Σ_r g_r · w_r is vd · δ + vv · δ̇ (vd = Σ_r ṫ_r g_r, vv = Σ_r t_r g_r):
/// formed twice per step, they make each of the twelve AMB updates per step four dot products
/// per axis and crack instead of nine.
pub fn amb_rows<T: Real>(lay: &Layout, sh: &[T], fr: &mut Frame<T>) {
    for a in 0..2 * lay.na as usize {
        let o = lay.axis(a);
        for k in 0..lay.ncr as usize {
            let (t, td) = (fr.t[k], fr.td[k]);
            for i in 0..6 {
                let g = |r: usize| sh[o.gc + 18 * k + 6 * r + i];
                let l = |r: usize| sh[o.gl + 18 * k + 6 * r + i];
                let vv = g(0) + t[1] * g(1) + t[2] * g(2);
                fr.amb[a][k][0][i] = vv - (td[1] * l(1) + td[2] * l(2));
                fr.amb[a][k][1][i] = l(0) + t[1] * l(1) + t[2] * l(2);
                fr.amb[a][k][2][i] = td[1] * g(1) + td[2] * g(2);
                fr.amb[a][k][3][i] = vv;
            }
        }
    }
}

/// Step 4, coupling: E_kl = W_kl(φ_k, φ_l) − δ_kl H_k and its rate Ė_kl. A diagonal pair
/// (φ_k = φ_l = φ) is the five blocks the host folded its nine into ([`coupling_diagonal`]); the
/// others sum all nine. (W_lk^{ba} is not (W_kl^{ab})ᵀ: G = K_L⁻¹ − Φ K_r⁻¹ Φᵀ holds the
/// circulatory term ω K_C of material damping, so G is not symmetric; mirroring it moved 1X by
/// 3e-4.)
pub fn coupling<T: Real>(lay: &Layout, sh: &[T], fr: &mut Frame<T>) {
    let ncr = lay.ncr as usize;
    for k in 0..ncr {
        for l in 0..ncr {
            let blk = k * MAX_CRACKS + l;
            if k != l {
                for a in 0..3 {
                    for b in 0..3 {
                        let coef = fr.t[k][a] * fr.t[l][b];
                        let cd = fr.td[k][a] * fr.t[l][b] + fr.t[k][a] * fr.td[l][b];
                        let o = lay.w(k, l, a, b);
                        for x in 0..36 {
                            fr.e[blk][x] += coef * sh[o + x];
                            fr.ed[blk][x] += cd * sh[o + x];
                        }
                    }
                }
            } else {
                coupling_diagonal(lay, sh, fr, k);
                let h = lay.crack(k).h;
                for x in 0..36 {
                    fr.e[blk][x] -= sh[h + x];
                }
            }
        }
    }
}

/// E_kk and Ė_kk from the host's five blocks D0…D4 (`prepare`: t_a t_b W^{ab} with t = (1, c, s)
/// is D0 + c D1 + s D2 + (c² − s²) D3 + 2cs D4): 5 + 4 block terms instead of 9 + 9.
pub fn coupling_diagonal<T: Real>(lay: &Layout, sh: &[T], fr: &mut Frame<T>, k: usize) {
    let blk = k * MAX_CRACKS + k;
    let (c, s, dc, ds) = (fr.t[k][1], fr.t[k][2], fr.td[k][1], fr.td[k][2]);
    let two = T::of(2.0);
    let coef = [T::ONE, c, s, c * c - s * s, two * c * s];
    let rate = [T::ZERO, dc, ds, two * (c * dc - s * ds), two * (dc * s + c * ds)];
    for n in 0..5 {
        let o = lay.w(k, k, n / 3, n % 3);
        for x in 0..36 {
            fr.e[blk][x] += coef[n] * sh[o + x];
        }
        if n > 0 {
            for x in 0..36 {
                fr.ed[blk][x] += rate[n] * sh[o + x];
            }
        }
    }
}

/// Step 5, the damping lag of the residual motion in the section forces (`docs/REDUCED.md` §3):
/// Q_lag = −Σ_ab t_a V^{ab} (ṫ_b δ + t_b δ̇). In the local loop δ̇ is the backward difference
/// (δ − δ_ref)/dt_ref to the opening at the step's first stage (`State::delta_ref`), taken
/// implicitly: V_tṫ + V_tt/dt_ref joins E (`el`), V_tt δ_ref/dt_ref the right-hand side (the
/// rates of the rate equation peak where a closure line appears: fed back into Q they kept f32
/// runs from repeating). Its own rate enters the rate equation: Q̇_lag = −[(2 V_tṫ + V_ṫt) δ̇ +
/// (V_ṫṫ + V_tẗ) δ + V_tt δ̈] (V_xy = Σ_ab x_a y_b V^{ab}), the δ and δ̇ parts into E
/// (→ E − 2V_tṫ − V_ṫt) and Ė (→ Ė − V_ṫṫ − V_tẗ); δ̈ is the backward difference
/// (δ̇ − δ̇_ref)/dt_ref to the rate at the step's first stage (`State::rate_ref`), taken
/// implicitly: −V_tt/dt_ref joins E, V_tt δ̇_ref/dt_ref the right-hand side (stable for any lag,
/// however deep the crack).
pub fn damping_lag<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, st: &State<T>, fr: &mut Frame<T>, dt_ref: T) {
    let ncr = lay.ncr as usize;
    let w = tp.omega;
    let w2 = w * w;
    let inv_dt = T::ONE / dt_ref;
    fr.el = fr.e;
    for k in 0..ncr {
        for l in 0..ncr {
            let blk = k * MAX_CRACKS + l;
            let mut vt = [T::ZERO; 36];
            for a in 0..3 {
                for b in 0..3 {
                    let tt = fr.t[k][a] * fr.t[l][b];
                    let tdt = fr.t[k][a] * fr.td[l][b];
                    let rate = tdt + tdt + fr.td[k][a] * fr.t[l][b] + tt * inv_dt;
                    let tdd = if b == 0 { T::ZERO } else { w2 * tt };
                    let acc2 = fr.td[k][a] * fr.td[l][b] - tdd;
                    let lc = tdt + tt * inv_dt;
                    let o = lay.v(k, l, a, b);
                    for x in 0..36 {
                        let val = sh[o + x];
                        vt[x] += tt * val;
                        fr.el[blk][x] -= lc * val;
                        fr.e[blk][x] -= rate * val;
                        fr.ed[blk][x] -= acc2 * val;
                    }
                }
            }
            for i in 0..6 {
                let (mut aq, mut ar) = (T::ZERO, T::ZERO);
                for m in 0..6 {
                    aq += vt[i * 6 + m] * st.delta_ref[l][m];
                    ar += vt[i * 6 + m] * st.rate_ref[l][m];
                }
                fr.lagq[6 * k + i] += aq * inv_dt;
                fr.lagr[6 * k + i] += ar * inv_dt;
            }
        }
    }
}

/// The part of a stage's [`Frame`] that depends on the shaft-angle index `j`, `dt_ref` and the
/// references `State::delta_ref`, `rate_ref` only (steps 1, 2, 2b, 4, 5): stages with the same
/// three share it (the RK4 step's stages 2 and 3 at j + 1, and its stage 4 with the next step's
/// stage 1 at j + 2: the references change only after a step's first stage), so [`advance`]
/// computes it twice per step instead of four times; the values are the same either way.
pub fn angle_frame<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, st: &State<T>, j: usize, dt_ref: T, fr: &mut Frame<T>) {
    *fr = Frame::zero();
    unbalance(lay, sh, tp, j, fr);
    rotations(lay, sh, tp, j, fr);
    amb_rows(lay, sh, fr);
    coupling(lay, sh, fr);
    damping_lag(lay, sh, tp, st, fr, dt_ref);
}

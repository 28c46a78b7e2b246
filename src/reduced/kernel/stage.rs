//! One RK4 stage of the reduced model, in named steps: twin of `shaders/reduced/stage.wgsl`,
//! function for function (derivation: `docs/REDUCED.md`).
//!
//! [`angle_frame`] runs [`unbalance`], [`rotations`], [`amb_rows`], [`coupling`] (with
//! [`coupling_diagonal`]) and [`damping_lag`] (the part of a stage's [`Frame`] that stages at the
//! same shaft angle share); [`stage`] then runs
//! [`rigid_inputs`], [`local_loop`] (AMB corrections,
//! section forces, the compatibility system, openings, closure lines), [`opening_rates`], the AMB
//! corrections with the fresh rates, [`rotated_rates`], [`modal_acceleration`] and, at a step's first stage,
//! [`outputs`].

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;
use crate::crack::table::POSITIONS;

/// What a stage evaluation may also produce: the channel values at this state (stage 1 of a step).
pub struct Sample<T> {
    /// Channel values: displacement channels (relative to q_s) [m, rad], then control-current
    /// changes from the static currents [A].
    pub values: [T; MAX_CHANNELS],
    /// Absolute journal positions of each AMB axis [m].
    pub journal: [T; MAX_AXES],
}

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

/// Σ_i row_i x_i over a crack's six openings (or rates).
#[inline(always)]
pub fn dot6<T: Real>(row: &[T; 6], x: &[T; 6]) -> T {
    let mut d = row[0] * x[0];
    for i in 1..6 {
        d += row[i] * x[i];
    }
    d
}

/// Velocity of AMB axis `a` caused by the openings (the residual motion G Ḟ of the cracks),
/// Σ_r g_r · w_r = vd · δ + vv · δ̇ ([`amb_rows`]).
pub fn axis_residual_velocity<T: Real>(lay: &Layout, st: &State<T>, fr: &Frame<T>, a: usize) -> T {
    let mut v = T::ZERO;
    for k in 0..lay.ncr as usize {
        v += dot6(&fr.amb[a][k][2], &st.delta[k]) + dot6(&fr.amb[a][k][3], &st.ddelta[k]);
    }
    v
}

/// Position of AMB axis `a` (relative to x_s) with the current corrections and openings: the
/// openings' part Σ_r t_r g_r · δ − l_r · w_r = xd · δ − xv · δ̇ ([`amb_rows`]).
pub fn axis_position<T: Real>(lay: &Layout, sh: &[T], st: &State<T>, fr: &Frame<T>, a: usize) -> T {
    let o = lay.axis(a);
    let mut x = fr.x0[a];
    for b in 0..2 * lay.na as usize {
        x += sh[o.ga + b] * st.df[b];
    }
    for k in 0..lay.ncr as usize {
        x += dot6(&fr.amb[a][k][0], &st.delta[k]) - dot6(&fr.amb[a][k][1], &st.ddelta[k]);
    }
    x
}

/// AMB corrections Δf of every axis at the current openings and corrections (Jacobi: every
/// axis from the corrections before this call).
pub fn amb_corrections<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, st: &mut State<T>, fr: &mut Frame<T>) {
    let mut dfn = [T::ZERO; MAX_AXES];
    for a in 0..2 * lay.na as usize {
        let x = axis_position(lay, sh, st, fr, a);
        let v = fr.va[a] + axis_residual_velocity(lay, st, fr, a);
        dfn[a] = amb_axis(&tp.axis[a], x, v).0;
    }
    st.df = dfn;
}

/// A singular crack system stops the run (the first failure's code and step are kept).
pub fn fail_singular(si: &mut StateInts) {
    si.flags |= FLAG_DIVERGED;
    if si.fail_code == 0 {
        si.fail_code = FAIL_SINGULAR;
        si.fail_step = si.steps;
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

/// Step 3, rigid inputs at (η, v): per crack and rotation part z_a = Bᵀ P_a (q_s + Φ_c η +
/// G_cU f_U) and zd_a = Bᵀ P_a (Φ_c v + G_cU ḟ_U); per AMB axis the modal + unbalance part of
/// its position and velocity.
pub fn rigid_inputs<T: Real>(lay: &Layout, sh: &[T], fr: &mut Frame<T>, eta: &[T; MM], v: &[T; MM]) {
    let (nm, nu) = (lay.nm as usize, 2 * lay.nd as usize);
    for k in 0..lay.ncr as usize {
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
                    acc += y * fr.fu[u];
                    accd += y * fr.dfu[u];
                }
                fr.z[k][r][i] = acc;
                fr.zd[k][r][i] = accd;
            }
        }
    }
    for a in 0..2 * lay.na as usize {
        let o = lay.axis(a);
        let mut x = T::ZERO;
        let mut xd = T::ZERO;
        for m in 0..nm {
            x += sh[o.phi + m] * eta[m];
            xd += sh[o.phi + m] * v[m];
        }
        for u in 0..nu {
            x += sh[o.gu + u] * fr.fu[u];
            xd += sh[o.gu + u] * fr.dfu[u];
        }
        fr.x0[a] = x;
        fr.va[a] = xd;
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

/// Rigid section force component i of crack k's rotation part r with the current AMB
/// corrections: z_r,i + (Bᵀ P_r G_cA Δf)_i; `ya` is the crack's `CrackOffsets::ya` (looked up
/// once per crack by the callers: this runs 18 times per crack and call).
#[allow(clippy::too_many_arguments)]
pub fn rigid_section<T: Real>(lay: &Layout, sh: &[T], st: &State<T>, fr: &Frame<T>, ya: usize, k: usize, r: usize, i: usize) -> T {
    let nx = 2 * lay.na as usize;
    let mut zr = fr.z[k][r][i];
    for b in 0..nx {
        zr += sh[ya + (6 * r + i) * nx + b] * st.df[b];
    }
    zr
}

/// The right-hand side of the section forces: y = Σ_a t_a (z_a + Bᵀ P_a G_cA Δf) + the lag's;
/// the rigid section forces kept in `Frame::zr`.
pub fn section_forces<T: Real>(lay: &Layout, sh: &[T], st: &State<T>, fr: &mut Frame<T>) -> [T; 12] {
    let mut y = [T::ZERO; 12];
    for k in 0..lay.ncr as usize {
        let ya = lay.crack(k).ya;
        for i in 0..6 {
            let mut acc = T::ZERO;
            for r in 0..3 {
                let zr = rigid_section(lay, sh, st, fr, ya, k, r, i);
                fr.zr[k][r][i] = zr;
                acc += fr.t[k][r] * zr;
            }
            y[6 * k + i] = acc + fr.lagq[6 * k + i];
        }
    }
    y
}

/// The compatibility matrix I − E C of the current open parts into `am` (row stride 12); the
/// open parts are kept as the ones used (`Frame::cused`, `oused`, `nused`). Column j of C is
/// non-zero in j's mode group only ([`FLEX_ENTRIES`]): three multiply-adds per entry.
pub fn compatibility<T: Real>(lay: &Layout, st: &State<T>, si: &StateInts, fr: &mut Frame<T>, am: &mut [T; 144]) {
    let ncr = lay.ncr as usize;
    for k in 0..ncr {
        fr.cused[k] = st.cf[k];
        fr.oused[k] = st.open[k];
        fr.nused[k] = si.nint[k];
        for l in 0..ncr {
            let blk = &fr.el[k * MAX_CRACKS + l];
            let cl = &st.cf[l];
            for i in 0..6 {
                for jj in 0..6 {
                    // From the first product, not from zero (a compiler may fold 0 + x to x,
                    // which differs for x = −0: the GPU twin would then differ in a zero's sign).
                    let g = mode_group(jj);
                    let m0 = group_member(g, 0);
                    let mut acc = blk[i * 6 + m0] * cl[flex_entry(m0, jj)];
                    for a in 1..3 {
                        let m = group_member(g, a);
                        acc += blk[i * 6 + m] * cl[flex_entry(m, jj)];
                    }
                    let diag = if k == l && i == jj { T::ONE } else { T::ZERO };
                    am[(6 * k + i) * 12 + 6 * l + jj] = diag - acc;
                }
            }
        }
    }
}

/// The openings δ = C Q (row i of C: i's mode group) and the section forces Q of the solution
/// `qv`.
pub fn openings<T: Real>(lay: &Layout, st: &mut State<T>, qv: &[T; 12]) {
    for k in 0..lay.ncr as usize {
        for i in 0..6 {
            let g = mode_group(i);
            let m0 = group_member(g, 0);
            let mut acc = st.cf[k][flex_entry(i, m0)] * qv[6 * k + m0];
            for a in 1..3 {
                let m = group_member(g, a);
                acc += st.cf[k][flex_entry(i, m)] * qv[6 * k + m];
            }
            st.delta[k][i] = acc;
            st.q[k][i] = qv[6 * k + i];
        }
    }
}

/// Closure lines from the section forces and the flexibility of every open part that moved;
/// true when one did.
#[allow(clippy::too_many_arguments)]
pub fn open_parts<T: Real>(
    lay: &Layout,
    sh: &[T],
    tp: &Traj<T>,
    ti: &TrajInts,
    st: &mut State<T>,
    si: &mut StateInts,
    seg: &mut Segments<T>,
) -> bool {
    let mut changed = false;
    let csin = &sh[lay.o_csin as usize..lay.o_csin as usize + CLOSURE_NODES];
    for k in 0..lay.ncr as usize {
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
            st.cf[k] = crack_flexibility(lay, sh, &tp.crack[k], &ti.slots[k], seg, k, n, &ends);
            changed = true;
        }
    }
    changed
}

/// Step 6, the local loop: `iterations` iterations of AMB corrections, section forces from
/// (I − E C) Q = y (refactored only when an open part changed), openings δ = C Q and the
/// closure lines with the flexibility of the new open parts. Returns whether Q was solved (false:
/// a singular system stopped the run). `am`, `piv` keep the last factors.
#[allow(clippy::too_many_arguments)]
pub fn local_loop<T: Real>(
    lay: &Layout,
    sh: &[T],
    tp: &Traj<T>,
    ti: &TrajInts,
    st: &mut State<T>,
    si: &mut StateInts,
    fr: &mut Frame<T>,
    seg: &mut Segments<T>,
    iterations: usize,
    am: &mut [T; 144],
    piv: &mut [usize; 12],
) -> bool {
    let n6 = 6 * lay.ncr as usize;
    let mut changed_last = false;
    let mut solved = false;
    let mut factored = false;
    for _it in 0..iterations {
        // The openings' velocity at the journals is that of the previous stage here (δ̇ follows
        // the loop) and refreshed before the modal forces.
        amb_corrections(lay, sh, tp, st, fr);
        if lay.ncr == 0 {
            continue;
        }
        let mut qv = section_forces(lay, sh, st, fr);
        if factored {
            lu_solve(am, piv, &mut qv, n6);
        } else {
            compatibility(lay, st, si, fr, am);
            if !lu_factor(am, piv, n6) {
                fail_singular(si);
                solved = false;
                break;
            }
            factored = true;
            lu_solve(am, piv, &mut qv, n6);
        }
        solved = true;
        openings(lay, st, &qv);
        changed_last = false;
        if lay.open_mode == 0 && open_parts(lay, sh, tp, ti, st, si, seg) {
            changed_last = true;
            factored = false;
        }
    }
    if changed_last {
        si.unconverged += 1;
    }
    solved
}

/// C_eff of crack k: C of the open part used plus the motion of its closure-line ends,
/// τ̇ = −3 (∂S/∂Q · Q̇)/(∂S/∂u): C_eff = C + Σ_ends ±(dC/dτ Q) ⊗ (−3 ∂S/∂Q / ∂S/∂u) (row-major).
/// ∂S/∂Q is non-zero in the mode-I group only (S is K_I's sign function), so the ends' terms
/// fill the mode-I columns ([`ceff_row`]).
#[allow(clippy::too_many_arguments)]
pub fn effective_flexibility<T: Real>(
    lay: &Layout,
    sh: &[T],
    tp: &Traj<T>,
    ti: &TrajInts,
    st: &State<T>,
    fr: &Frame<T>,
    seg: &mut Segments<T>,
    k: usize,
) -> [T; 36] {
    let mut ceff = [T::ZERO; 36];
    let csin = &sh[lay.o_csin as usize..lay.o_csin as usize + CLOSURE_NODES];
    let top = T::of((POSITIONS - 1) as f64);
    let third = T::ONE / T::of(TABLE_PER_NODE as f64);
    for i in 0..6 {
        for jj in 0..6 {
            if mode_group(i) == mode_group(jj) {
                ceff[i * 6 + jj] = fr.cused[k][flex_entry(i, jj)];
            }
        }
    }
    if lay.open_mode != 0 {
        return ceff;
    }
    for end in 0..2 * fr.nused[k] as usize {
        let tau = fr.oused[k][end];
        if !(tau > T::ZERO && tau < top) {
            continue;
        }
        let (grad, su) = closure_gradient(&tp.crack[k], csin, &st.q[k], tau * third);
        if !(su.abs() > T::ZERO) {
            continue;
        }
        let slope = crack_flexibility_slope(lay, sh, &tp.crack[k], &ti.slots[k], seg, k, end, tau);
        let sign = if end % 2 == 1 { T::ONE } else { -T::ONE };
        let scale = -T::of(TABLE_PER_NODE as f64) / su * sign;
        for i in 0..6 {
            let g = mode_group(i);
            let m0 = group_member(g, 0);
            let mut cq = slope[flex_entry(i, m0)] * st.q[k][m0];
            for a in 1..3 {
                let m = group_member(g, a);
                cq += slope[flex_entry(i, m)] * st.q[k][m];
            }
            for a in 0..3 {
                let jj = group_member(0, a);
                ceff[i * 6 + jj] += cq * scale * grad[jj];
            }
        }
    }
    ceff
}

/// How many rows of column j of C_eff ([`effective_flexibility`]) can be non-zero: all six in a
/// mode-I column, the column's group (three) in the others.
#[inline(always)]
pub fn ceff_rows(j: usize) -> usize {
    if mode_group(j) == 0 {
        6
    } else {
        3
    }
}

/// Row a (ascending) of those of column j of C_eff ([`ceff_rows`]).
#[inline(always)]
pub fn ceff_row(j: usize, a: usize) -> usize {
    if mode_group(j) == 0 {
        a
    } else {
        group_member(1, a)
    }
}

/// Step 7, the opening rates: Q̇ = ẏ + Ė δ + E δ̇ and δ̇ = C Q̇ + Ċ Q = C_eff Q̇
/// ([`effective_flexibility`]), so (I − E C_eff) Q̇ = ẏ + Ė δ; δ̇ = C_eff Q̇ into `State::ddelta`
/// (zero rates when that system is singular).
#[allow(clippy::too_many_arguments)]
pub fn opening_rates<T: Real>(
    lay: &Layout,
    sh: &[T],
    tp: &Traj<T>,
    ti: &TrajInts,
    st: &mut State<T>,
    fr: &Frame<T>,
    seg: &mut Segments<T>,
    am: &mut [T; 144],
    piv: &mut [usize; 12],
) {
    let ncr = lay.ncr as usize;
    let mut ceff = [[T::ZERO; 36]; MAX_CRACKS];
    for k in 0..ncr {
        ceff[k] = effective_flexibility(lay, sh, tp, ti, st, fr, seg, k);
    }
    let mut rhs = [T::ZERO; 12];
    for k in 0..ncr {
        for i in 0..6 {
            let mut acc = T::ZERO;
            for r in 0..3 {
                let zr = fr.zr[k][r][i];
                acc += fr.td[k][r] * zr + fr.t[k][r] * fr.zd[k][r][i];
            }
            for l in 0..ncr {
                let blk = &fr.ed[k * MAX_CRACKS + l];
                for m in 0..6 {
                    acc += blk[i * 6 + m] * st.delta[l][m];
                }
            }
            rhs[6 * k + i] = acc + fr.lagr[6 * k + i];
        }
        for l in 0..ncr {
            let blk = &fr.e[k * MAX_CRACKS + l];
            for i in 0..6 {
                for jj in 0..6 {
                    let m0 = ceff_row(jj, 0);
                    let mut acc = blk[i * 6 + m0] * ceff[l][m0 * 6 + jj];
                    for a in 1..ceff_rows(jj) {
                        let m = ceff_row(jj, a);
                        acc += blk[i * 6 + m] * ceff[l][m * 6 + jj];
                    }
                    let diag = if k == l && i == jj { T::ONE } else { T::ZERO };
                    am[(6 * k + i) * 12 + 6 * l + jj] = diag - acc;
                }
            }
        }
    }
    let n6 = 6 * ncr;
    if lu_factor(am, piv, n6) {
        lu_solve(am, piv, &mut rhs, n6);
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

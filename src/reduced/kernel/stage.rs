//! One RK4 stage of the reduced model, in named steps: twin of `shaders/reduced/stage.wgsl`,
//! function for function (derivation: `docs/REDUCED.md`).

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

/// Velocity of AMB axis `a` caused by the openings (the residual motion G Ḟ of the cracks).
pub fn axis_residual_velocity<T: Real>(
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
pub fn axis_position<T: Real>(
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

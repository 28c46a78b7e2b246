//! The local forces of an RK4 stage, in named steps: twin of `shaders/reduced/local.wgsl`,
//! function for function (derivation: `docs/REDUCED.md`).
//!
//! [`rigid_inputs`], then [`local_loop`] (AMB corrections, section forces, the compatibility
//! system, openings, closure lines) and [`opening_rates`] (with [`effective_flexibility`]), on the
//! angle part of the stage's [`Frame`] (`frame.rs`). First the AMB position and corrections at the
//! current openings ([`axis_position`], [`amb_corrections`]), which the loop and the stage's
//! outputs (`stage.rs`) share.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;
use crate::crack::table::POSITIONS;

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

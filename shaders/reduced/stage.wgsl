// One RK4 stage of the reduced model, in named steps: twin of `src/reduced/kernel/stage.rs`,
// function for function (each step's derivation is in the twin's doc; docs/REDUCED.md).

// Channel values at this state (stage 1 of a step): displacement channels, then control-current
// changes; the absolute journal positions.
struct Sample { values: array<R, MAX_CHANNELS>, journal: array<R, MAX_AXES> }

// What the steps of one stage share (Frame in stage.rs).
struct Frame {
    fu: array<R, MAX_DISC_AXES>,
    dfu: array<R, MAX_DISC_AXES>,
    t: array<array<R, 3>, MAX_CRACKS>,
    td: array<array<R, 3>, MAX_CRACKS>,
    z: array<array<array<R, 6>, 3>, MAX_CRACKS>,
    zd: array<array<array<R, 6>, 3>, MAX_CRACKS>,
    zr: array<array<array<R, 6>, 3>, MAX_CRACKS>,
    x0: array<R, MAX_AXES>,
    va: array<R, MAX_AXES>,
    amb: array<array<array<array<R, 6>, 4>, MAX_CRACKS>, MAX_AXES>,
    e: array<array<R, 36>, MAX_PAIRS>,
    ed: array<array<R, 36>, MAX_PAIRS>,
    el: array<array<R, 36>, MAX_PAIRS>,
    lagq: array<R, 12>,
    lagr: array<R, 12>,
    wr: array<array<array<R, 6>, 3>, MAX_CRACKS>,
    cused: array<array<R, FLEX_ENTRIES>, MAX_CRACKS>,
    oused: array<array<R, 4>, MAX_CRACKS>,
    nused: array<u32, MAX_CRACKS>,
}

// Refresh the rate of each crack's rotated opening, w_kr = ṫ_r δ_k + t_r δ̇_k.
fn rotated_rates(t: u32, fr: ptr<function, Frame>) {
    for (var k = 0u; k < lay.ncr; k++) {
        (*fr).wr[k][0] = st[t].ddelta[k];
        for (var r = 1u; r < 3u; r++) {
            for (var i = 0u; i < 6u; i++) {
                (*fr).wr[k][r][i] = (*fr).td[k][r] * st[t].delta[k][i] + (*fr).t[k][r] * st[t].ddelta[k][i];
            }
        }
    }
}

// x plus the motion the openings cause at a point with the rows gc and gl.
fn add_openings(t: u32, fr: ptr<function, Frame>, gc: u32, gl: u32, x_in: R) -> R {
    var x = x_in;
    for (var k = 0u; k < lay.ncr; k++) {
        for (var r = 0u; r < 3u; r++) {
            let base = gc + 18u * k + 6u * r;
            let lag = gl + 18u * k + 6u * r;
            var dot = R(0.0);
            var l = R(0.0);
            for (var i = 0u; i < 6u; i++) {
                dot += sh[base + i] * st[t].delta[k][i];
                l += sh[lag + i] * (*fr).wr[k][r][i];
            }
            x += (*fr).t[k][r] * dot - l;
        }
    }
    return x;
}

fn dot6(row: array<R, 6>, x: array<R, 6>) -> R {
    var d = row[0] * x[0];
    for (var i = 1u; i < 6u; i++) {
        d += row[i] * x[i];
    }
    return d;
}

// vd · δ + vv · δ̇ per crack (amb_rows).
fn axis_residual_velocity(t: u32, fr: ptr<function, Frame>, a: u32) -> R {
    var v = R(0.0);
    for (var k = 0u; k < lay.ncr; k++) {
        v += dot6((*fr).amb[a][k][2], st[t].delta[k]) + dot6((*fr).amb[a][k][3], st[t].ddelta[k]);
    }
    return v;
}

// x0 + G_A Δf + xd · δ − xv · δ̇ per crack (amb_rows).
fn axis_position(t: u32, fr: ptr<function, Frame>, a: u32) -> R {
    var x = (*fr).x0[a];
    let ga = axis_ga(a);
    for (var b = 0u; b < 2u * lay.na; b++) {
        x += sh[ga + b] * st[t].df[b];
    }
    for (var k = 0u; k < lay.ncr; k++) {
        x += dot6((*fr).amb[a][k][0], st[t].delta[k]) - dot6((*fr).amb[a][k][1], st[t].ddelta[k]);
    }
    return x;
}

// AMB corrections Δf of every axis at the current openings and corrections (Jacobi).
fn amb_corrections(t: u32, fr: ptr<function, Frame>) {
    var dfn: array<R, MAX_AXES>;
    for (var a = 0u; a < 2u * lay.na; a++) {
        let x = axis_position(t, fr, a);
        let v = (*fr).va[a] + axis_residual_velocity(t, fr, a);
        dfn[a] = amb_axis(t, a, x, v).df;
    }
    st[t].df = dfn;
}

fn fail_singular(t: u32) {
    si[t].flags |= FLAG_DIVERGED;
    if (si[t].fail_code == 0u) {
        si[t].fail_code = FAIL_SINGULAR;
        si[t].fail_step = si[t].steps;
    }
}

// Step 1: unbalance forces and their rates.
fn unbalance(t: u32, j: u32, fr: ptr<function, Frame>) {
    let c = sh[lay.o_cos + j];
    let s = sh[lay.o_sin + j];
    let w = traj[t].omega;
    for (var d = 0u; d < lay.nd; d++) {
        let td = traj[t].disc[d];
        let cb = c * td.cb - s * td.sb;
        let sb = s * td.cb + c * td.sb;
        (*fr).fu[2u * d] = -(td.u * sb);
        (*fr).fu[2u * d + 1u] = td.u * cb;
        (*fr).dfu[2u * d] = -(w * td.u * cb);
        (*fr).dfu[2u * d + 1u] = -(w * td.u * sb);
    }
}

// Step 2: rotation coefficients of each crack frame and their rates.
fn rotations(t: u32, j: u32, fr: ptr<function, Frame>) {
    let c = sh[lay.o_cos + j];
    let s = sh[lay.o_sin + j];
    let w = traj[t].omega;
    for (var k = 0u; k < lay.ncr; k++) {
        let ca = traj[t].crack[k].ca;
        let sa = traj[t].crack[k].sa;
        let ck = c * ca - s * sa;
        let sk = s * ca + c * sa;
        (*fr).t[k] = array<R, 3>(R(1.0), ck, sk);
        (*fr).td[k] = array<R, 3>(R(0.0), -(w * sk), w * ck);
    }
}

// Step 2b: the openings' rows [xd, xv, vd, vv] of each AMB axis at this angle (see the twin).
fn amb_rows(fr: ptr<function, Frame>) {
    for (var a = 0u; a < 2u * lay.na; a++) {
        let gc = axis_gc(a);
        let gl = axis_gl(a);
        for (var k = 0u; k < lay.ncr; k++) {
            let t1 = (*fr).t[k][1];
            let t2 = (*fr).t[k][2];
            let d1 = (*fr).td[k][1];
            let d2 = (*fr).td[k][2];
            for (var i = 0u; i < 6u; i++) {
                let g0 = sh[gc + 18u * k + i];
                let g1 = sh[gc + 18u * k + 6u + i];
                let g2 = sh[gc + 18u * k + 12u + i];
                let l0 = sh[gl + 18u * k + i];
                let l1 = sh[gl + 18u * k + 6u + i];
                let l2 = sh[gl + 18u * k + 12u + i];
                let vv = g0 + t1 * g1 + t2 * g2;
                (*fr).amb[a][k][0][i] = vv - (d1 * l1 + d2 * l2);
                (*fr).amb[a][k][1][i] = l0 + t1 * l1 + t2 * l2;
                (*fr).amb[a][k][2][i] = d1 * g1 + d2 * g2;
                (*fr).amb[a][k][3][i] = vv;
            }
        }
    }
}

// Step 3: rigid inputs of the cracks and the AMB axes at (η, v).
fn rigid_inputs(fr: ptr<function, Frame>, eta: ptr<function, array<R, MM>>, v: ptr<function, array<R, MM>>) {
    let nm = lay.nm;
    let nu = 2u * lay.nd;
    for (var k = 0u; k < lay.ncr; k++) {
        let oy = crack_y(k);
        let oys = crack_ys(k);
        let oyu = crack_yu(k);
        for (var r = 0u; r < 3u; r++) {
            for (var i = 0u; i < 6u; i++) {
                let row = 6u * r + i;
                var acc = sh[oys + row];
                var accd = R(0.0);
                for (var m = 0u; m < nm; m++) {
                    let y = sh[oy + row * nm + m];
                    acc += y * (*eta)[m];
                    accd += y * (*v)[m];
                }
                for (var u = 0u; u < nu; u++) {
                    let y = sh[oyu + row * nu + u];
                    acc += y * (*fr).fu[u];
                    accd += y * (*fr).dfu[u];
                }
                (*fr).z[k][r][i] = acc;
                (*fr).zd[k][r][i] = accd;
            }
        }
    }
    for (var a = 0u; a < 2u * lay.na; a++) {
        let ophi = axis_phi(a);
        let ogu = axis_gu(a);
        var x = R(0.0);
        var xd = R(0.0);
        for (var m = 0u; m < nm; m++) {
            x += sh[ophi + m] * (*eta)[m];
            xd += sh[ophi + m] * (*v)[m];
        }
        for (var u = 0u; u < nu; u++) {
            x += sh[ogu + u] * (*fr).fu[u];
            xd += sh[ogu + u] * (*fr).dfu[u];
        }
        (*fr).x0[a] = x;
        (*fr).va[a] = xd;
    }
}

// Step 4: coupling E = W(φ_k, φ_l) − δ_kl H and its rate.
fn coupling(fr: ptr<function, Frame>) {
    let ncr = lay.ncr;
    for (var k = 0u; k < ncr; k++) {
        for (var l = 0u; l < ncr; l++) {
            let blk = k * MAX_CRACKS + l;
            if (k != l) {
                for (var a = 0u; a < 3u; a++) {
                    for (var b = 0u; b < 3u; b++) {
                        let coef = (*fr).t[k][a] * (*fr).t[l][b];
                        let cd = (*fr).td[k][a] * (*fr).t[l][b] + (*fr).t[k][a] * (*fr).td[l][b];
                        let o = w_at(k, l, a, b);
                        for (var x = 0u; x < 36u; x++) {
                            (*fr).e[blk][x] += coef * sh[o + x];
                            (*fr).ed[blk][x] += cd * sh[o + x];
                        }
                    }
                }
            } else {
                coupling_diagonal(fr, k);
                let h = crack_h(k);
                for (var x = 0u; x < 36u; x++) {
                    (*fr).e[blk][x] -= sh[h + x];
                }
            }
        }
    }
}

// E_kk and Ė_kk from the host's five blocks D0…D4 (see the twin).
fn coupling_diagonal(fr: ptr<function, Frame>, k: u32) {
    let blk = k * MAX_CRACKS + k;
    let c = (*fr).t[k][1];
    let s = (*fr).t[k][2];
    let dc = (*fr).td[k][1];
    let ds = (*fr).td[k][2];
    let two = R(2.0);
    var coef = array<R, 5>(R(1.0), c, s, c * c - s * s, two * c * s);
    var rate = array<R, 5>(R(0.0), dc, ds, two * (c * dc - s * ds), two * (dc * s + c * ds));
    for (var n = 0u; n < 5u; n++) {
        let o = w_at(k, k, n / 3u, n % 3u);
        for (var x = 0u; x < 36u; x++) {
            (*fr).e[blk][x] += coef[n] * sh[o + x];
        }
        if (n > 0u) {
            for (var x = 0u; x < 36u; x++) {
                (*fr).ed[blk][x] += rate[n] * sh[o + x];
            }
        }
    }
}

// Step 5: the damping lag of the residual motion (implicit in δ̇ and δ̈; see the twin).
fn damping_lag(t: u32, fr: ptr<function, Frame>, dt_ref: R) {
    let ncr = lay.ncr;
    let w = traj[t].omega;
    let w2 = w * w;
    let inv_dt = R(1.0) / dt_ref;
    (*fr).el = (*fr).e;
    for (var k = 0u; k < ncr; k++) {
        for (var l = 0u; l < ncr; l++) {
            let blk = k * MAX_CRACKS + l;
            var vt: array<R, 36>;
            for (var a = 0u; a < 3u; a++) {
                for (var b = 0u; b < 3u; b++) {
                    let tt = (*fr).t[k][a] * (*fr).t[l][b];
                    let tdt = (*fr).t[k][a] * (*fr).td[l][b];
                    let rate = tdt + tdt + (*fr).td[k][a] * (*fr).t[l][b] + tt * inv_dt;
                    var tdd = R(0.0);
                    if (b != 0u) {
                        tdd = w2 * tt;
                    }
                    let acc2 = (*fr).td[k][a] * (*fr).td[l][b] - tdd;
                    let lc = tdt + tt * inv_dt;
                    let o = v_at(k, l, a, b);
                    for (var x = 0u; x < 36u; x++) {
                        let val = sh[o + x];
                        vt[x] += tt * val;
                        (*fr).el[blk][x] -= lc * val;
                        (*fr).e[blk][x] -= rate * val;
                        (*fr).ed[blk][x] -= acc2 * val;
                    }
                }
            }
            for (var i = 0u; i < 6u; i++) {
                var aq = R(0.0);
                var ar = R(0.0);
                for (var m = 0u; m < 6u; m++) {
                    aq += vt[i * 6u + m] * st[t].delta_ref[l][m];
                    ar += vt[i * 6u + m] * st[t].rate_ref[l][m];
                }
                (*fr).lagq[6u * k + i] += aq * inv_dt;
                (*fr).lagr[6u * k + i] += ar * inv_dt;
            }
        }
    }
}

// Rigid section force component i of crack k's rotation part r with the current corrections.
fn rigid_section(t: u32, fr: ptr<function, Frame>, k: u32, r: u32, i: u32) -> R {
    let nx = 2u * lay.na;
    let oya = crack_ya(k);
    var zr = (*fr).z[k][r][i];
    for (var b = 0u; b < nx; b++) {
        zr += sh[oya + (6u * r + i) * nx + b] * st[t].df[b];
    }
    return zr;
}

fn section_forces(t: u32, fr: ptr<function, Frame>) -> array<R, 12> {
    var y: array<R, 12>;
    for (var k = 0u; k < lay.ncr; k++) {
        for (var i = 0u; i < 6u; i++) {
            var acc = R(0.0);
            for (var r = 0u; r < 3u; r++) {
                let zr = rigid_section(t, fr, k, r, i);
                (*fr).zr[k][r][i] = zr;
                acc += (*fr).t[k][r] * zr;
            }
            y[6u * k + i] = acc + (*fr).lagq[6u * k + i];
        }
    }
    return y;
}

// I − E C of the current open parts into am; the open parts kept as the ones used.
fn compatibility(t: u32, fr: ptr<function, Frame>, am: ptr<function, array<R, 144>>) {
    let ncr = lay.ncr;
    for (var k = 0u; k < ncr; k++) {
        (*fr).cused[k] = st[t].cf[k];
        (*fr).oused[k] = st[t].open[k];
        (*fr).nused[k] = si[t].nint[k];
        for (var l = 0u; l < ncr; l++) {
            let blk = k * MAX_CRACKS + l;
            for (var i = 0u; i < 6u; i++) {
                for (var jj = 0u; jj < 6u; jj++) {
                    let g = mode_group(jj);
                    let m0 = group_member(g, 0u);
                    var acc = (*fr).el[blk][i * 6u + m0] * st[t].cf[l][flex_entry(m0, jj)];
                    for (var a = 1u; a < 3u; a++) {
                        let m = group_member(g, a);
                        acc += (*fr).el[blk][i * 6u + m] * st[t].cf[l][flex_entry(m, jj)];
                    }
                    var diag = R(0.0);
                    if (k == l && i == jj) {
                        diag = R(1.0);
                    }
                    (*am)[(6u * k + i) * 12u + 6u * l + jj] = diag - acc;
                }
            }
        }
    }
}

// δ = C Q and Q of the solution qv.
fn openings(t: u32, qv: ptr<function, array<R, 12>>) {
    for (var k = 0u; k < lay.ncr; k++) {
        for (var i = 0u; i < 6u; i++) {
            let g = mode_group(i);
            let m0 = group_member(g, 0u);
            var acc = st[t].cf[k][flex_entry(i, m0)] * (*qv)[6u * k + m0];
            for (var a = 1u; a < 3u; a++) {
                let m = group_member(g, a);
                acc += st[t].cf[k][flex_entry(i, m)] * (*qv)[6u * k + m];
            }
            st[t].delta[k][i] = acc;
            st[t].q[k][i] = (*qv)[6u * k + i];
        }
    }
}

// Closure lines and the flexibility of every open part that moved; true when one did.
fn open_parts(t: u32, seg: ptr<function, Segments>) -> bool {
    var changed = false;
    for (var k = 0u; k < lay.ncr; k++) {
        let cl = closure_line(t, k, st[t].q[k]);
        if (cl.overflow) {
            si[t].overflow += 1u;
        }
        var moved = cl.n != si[t].nint[k];
        for (var x = 0u; x < 4u; x++) {
            if (!(abs(cl.ends[x] - st[t].open[k][x]) <= CLOSE_TOL)) {
                moved = true;
            }
        }
        if (moved) {
            si[t].nint[k] = cl.n;
            st[t].open[k] = cl.ends;
            st[t].cf[k] = crack_flexibility(t, seg, k, cl.n, cl.ends);
            changed = true;
        }
    }
    return changed;
}

// Step 6: the local loop; true when Q was solved (false: singular, the run stops).
fn local_loop(t: u32, fr: ptr<function, Frame>, seg: ptr<function, Segments>, iterations: u32, am: ptr<function, array<R, 144>>,
              piv: ptr<function, array<u32, 12>>) -> bool {
    let n6 = 6u * lay.ncr;
    var changed_last = false;
    var solved = false;
    var factored = false;
    for (var it = 0u; it < iterations; it++) {
        amb_corrections(t, fr);
        if (lay.ncr == 0u) {
            continue;
        }
        var qv = section_forces(t, fr);
        if (factored) {
            lu_solve(am, piv, &qv, n6);
        } else {
            compatibility(t, fr, am);
            if (!lu_factor(am, piv, n6)) {
                fail_singular(t);
                solved = false;
                break;
            }
            factored = true;
            lu_solve(am, piv, &qv, n6);
        }
        solved = true;
        openings(t, &qv);
        changed_last = false;
        if (lay.open_mode == 0u && open_parts(t, seg)) {
            changed_last = true;
            factored = false;
        }
    }
    if (changed_last) {
        si[t].unconverged += 1u;
    }
    return solved;
}

// C_eff of crack k: C of the open part used plus the motion of its closure-line ends.
fn effective_flexibility(t: u32, fr: ptr<function, Frame>, seg: ptr<function, Segments>, k: u32) -> array<R, 36> {
    var ceff: array<R, 36>;
    let top = R(POSITIONS - 1u);
    let third = R(1.0) / R(TABLE_PER_NODE);
    for (var i = 0u; i < 6u; i++) {
        for (var jj = 0u; jj < 6u; jj++) {
            if (mode_group(i) == mode_group(jj)) {
                ceff[i * 6u + jj] = (*fr).cused[k][flex_entry(i, jj)];
            }
        }
    }
    if (lay.open_mode != 0u) {
        return ceff;
    }
    for (var end = 0u; end < 2u * (*fr).nused[k]; end++) {
        let tau = (*fr).oused[k][end];
        if (!(tau > R(0.0) && tau < top)) {
            continue;
        }
        let gr = closure_gradient(t, k, st[t].q[k], tau * third);
        if (!(abs(gr.su) > R(0.0))) {
            continue;
        }
        let slope = crack_flexibility_slope(t, seg, k, end, tau);
        var sign = -R(1.0);
        if (end % 2u == 1u) {
            sign = R(1.0);
        }
        let scale = -R(TABLE_PER_NODE) / gr.su * sign;
        for (var i = 0u; i < 6u; i++) {
            let g = mode_group(i);
            let m0 = group_member(g, 0u);
            var cq = slope[flex_entry(i, m0)] * st[t].q[k][m0];
            for (var a = 1u; a < 3u; a++) {
                let m = group_member(g, a);
                cq += slope[flex_entry(i, m)] * st[t].q[k][m];
            }
            for (var a = 0u; a < 3u; a++) {
                let jj = group_member(0u, a);
                ceff[i * 6u + jj] += cq * scale * gr.g[jj];
            }
        }
    }
    return ceff;
}

// Rows of column j of C_eff that can be non-zero: six in a mode-I column, three in the others.
fn ceff_rows(j: u32) -> u32 {
    if (mode_group(j) == 0u) {
        return 6u;
    }
    return 3u;
}

// Row a (ascending) of those of column j of C_eff.
fn ceff_row(j: u32, a: u32) -> u32 {
    if (mode_group(j) == 0u) {
        return a;
    }
    return group_member(1u, a);
}

// Step 7: the opening rates from (I − E C_eff) Q̇ = ẏ + Ė δ.
fn opening_rates(t: u32, fr: ptr<function, Frame>, seg: ptr<function, Segments>, am: ptr<function, array<R, 144>>, piv: ptr<function, array<u32, 12>>) {
    let ncr = lay.ncr;
    var ceff: array<array<R, 36>, MAX_CRACKS>;
    for (var k = 0u; k < ncr; k++) {
        ceff[k] = effective_flexibility(t, fr, seg, k);
    }
    var rhs: array<R, 12>;
    for (var k = 0u; k < ncr; k++) {
        for (var i = 0u; i < 6u; i++) {
            var acc = R(0.0);
            for (var r = 0u; r < 3u; r++) {
                let zr = (*fr).zr[k][r][i];
                acc += (*fr).td[k][r] * zr + (*fr).t[k][r] * (*fr).zd[k][r][i];
            }
            for (var l = 0u; l < ncr; l++) {
                let blk = k * MAX_CRACKS + l;
                for (var m = 0u; m < 6u; m++) {
                    acc += (*fr).ed[blk][i * 6u + m] * st[t].delta[l][m];
                }
            }
            rhs[6u * k + i] = acc + (*fr).lagr[6u * k + i];
        }
        for (var l = 0u; l < ncr; l++) {
            let blk = k * MAX_CRACKS + l;
            for (var i = 0u; i < 6u; i++) {
                for (var jj = 0u; jj < 6u; jj++) {
                    let m0 = ceff_row(jj, 0u);
                    var acc = (*fr).e[blk][i * 6u + m0] * ceff[l][m0 * 6u + jj];
                    for (var a = 1u; a < ceff_rows(jj); a++) {
                        let m = ceff_row(jj, a);
                        acc += (*fr).e[blk][i * 6u + m] * ceff[l][m * 6u + jj];
                    }
                    var diag = R(0.0);
                    if (k == l && i == jj) {
                        diag = R(1.0);
                    }
                    (*am)[(6u * k + i) * 12u + 6u * l + jj] = diag - acc;
                }
            }
        }
    }
    let n6 = 6u * ncr;
    if (lu_factor(am, piv, n6)) {
        lu_solve(am, piv, &rhs, n6);
    } else {
        rhs = array<R, 12>();
    }
    for (var k = 0u; k < ncr; k++) {
        for (var i = 0u; i < 6u; i++) {
            var acc = R(0.0);
            for (var m = 0u; m < 6u; m++) {
                acc += ceff[k][i * 6u + m] * rhs[6u * k + m];
            }
            st[t].ddelta[k][i] = acc;
        }
    }
}

// Step 8: the modal acceleration.
fn modal_acceleration(t: u32, fr: ptr<function, Frame>, eta: ptr<function, array<R, MM>>, v: ptr<function, array<R, MM>>) -> array<R, MM> {
    let nm = lay.nm;
    let nu = 2u * lay.nd;
    let nx = 2u * lay.na;
    var accel: array<R, MM>;
    for (var m = 0u; m < nm; m++) {
        var a = R(0.0);
        for (var n = 0u; n < nm; n++) {
            a -= sh[lay.o_kd + m * nm + n] * (*eta)[n] + sh[lay.o_cd + m * nm + n] * (*v)[n];
        }
        for (var u = 0u; u < nu; u++) {
            a += sh[lay.o_disc + u * nm + m] * (*fr).fu[u] - sh[lay.o_du + m * nu + u] * (*fr).dfu[u];
        }
        for (var b = 0u; b < nx; b++) {
            a += sh[axis_psi_basis(b) + m] * st[t].df[b];
        }
        for (var k = 0u; k < lay.ncr; k++) {
            let opm = crack_pm(k);
            let opd = crack_pd(k);
            for (var r = 0u; r < 3u; r++) {
                let row = 6u * (r * nm + m);
                var pm = R(0.0);
                var pd = R(0.0);
                for (var i = 0u; i < 6u; i++) {
                    pm += sh[opm + row + i] * st[t].delta[k][i];
                    pd += sh[opd + row + i] * (*fr).wr[k][r][i];
                }
                a += (*fr).t[k][r] * pm - pd;
            }
        }
        accel[m] = a;
    }
    return accel;
}

// Step 9: the outputs at a step's first stage.
fn outputs(t: u32, fr: ptr<function, Frame>, eta: ptr<function, array<R, MM>>, smp: ptr<function, Sample>) {
    let nm = lay.nm;
    let nu = 2u * lay.nd;
    let nx = 2u * lay.na;
    let nout = lay.nout;
    for (var o = 0u; o < nout; o++) {
        let ophi = out_phi(o);
        let ogu = out_gu(o);
        let oga = out_ga(o);
        var x = R(0.0);
        for (var m = 0u; m < nm; m++) {
            x += sh[ophi + m] * (*eta)[m];
        }
        for (var u = 0u; u < nu; u++) {
            x += sh[ogu + u] * (*fr).fu[u];
        }
        for (var b = 0u; b < nx; b++) {
            x += sh[oga + b] * st[t].df[b];
        }
        (*smp).values[o] = add_openings(t, fr, out_gc(o), out_gl(o), x);
    }
    for (var a = 0u; a < nx; a++) {
        let x = axis_position(t, fr, a);
        let vv = (*fr).va[a] + axis_residual_velocity(t, fr, a);
        (*smp).values[nout + a] = amb_axis(t, a, x, vv).dip;
        (*smp).journal[a] = traj[t].axis[a].xs + x;
    }
}

// The angle part of a stage's frame (steps 1, 2, 2b, 4, 5): shared by stages at the same shaft angle,
// dt_ref and references (see the twin).
fn angle_frame(t: u32, j: u32, dt_ref: R, fr: ptr<function, Frame>) {
    *fr = Frame();
    unbalance(t, j, fr);
    rotations(t, j, fr);
    amb_rows(fr);
    coupling(fr);
    damping_lag(t, fr, dt_ref);
}

fn stage(t: u32, fr: ptr<function, Frame>, seg: ptr<function, Segments>, eta: ptr<function, array<R, MM>>, v: ptr<function, array<R, MM>>, iterations: u32,
         want: bool, smp: ptr<function, Sample>) -> array<R, MM> {
    rigid_inputs(fr, eta, v);
    var am: array<R, 144>;
    var piv: array<u32, 12>;
    if (local_loop(t, fr, seg, iterations, &am, &piv)) {
        opening_rates(t, fr, seg, &am, &piv);
    }
    if (lay.ncr > 0u) {
        amb_corrections(t, fr);
    }
    rotated_rates(t, fr);
    let accel = modal_acceleration(t, fr, eta, v);
    if (want) {
        outputs(t, fr, eta, smp);
    }
    return accel;
}

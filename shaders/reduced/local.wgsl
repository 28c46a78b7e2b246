// The local forces of an RK4 stage, in named steps: twin of `src/reduced/kernel/local.rs`,
// function for function (each step's derivation is in the twin's doc; docs/REDUCED.md).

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

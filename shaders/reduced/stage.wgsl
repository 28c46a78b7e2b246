// One RK4 stage of the reduced model: mirror of `stage`, `axis_position` and
// `axis_residual_velocity` in `src/reduced/kernel.rs` (derivation: docs/REDUCED.md).

// Channel values at this state (stage 1 of a step): displacement channels, then control-current
// changes; the absolute journal positions.
struct Sample { values: array<R, MAX_CHANNELS>, journal: array<R, MAX_AXES> }

// Rotation coefficients (1, cos φ_k, sin φ_k) of each crack frame and their rates.
struct Rot { t: array<array<R, 3>, MAX_CRACKS>, td: array<array<R, 3>, MAX_CRACKS> }

fn axis_residual_velocity(t: u32, a: u32, rot: ptr<function, Rot>) -> R {
    let o = axis_gc(a);
    var v = R(0.0);
    for (var k = 0u; k < lay.ncr; k++) {
        for (var r = 0u; r < 3u; r++) {
            let base = o + 18u * k + 6u * r;
            var d0 = R(0.0);
            var d1 = R(0.0);
            for (var i = 0u; i < 6u; i++) {
                d0 += sh[base + i] * st[t].delta[k][i];
                d1 += sh[base + i] * st[t].ddelta[k][i];
            }
            v += (*rot).td[k][r] * d0 + (*rot).t[k][r] * d1;
        }
    }
    return v;
}

fn axis_position(t: u32, x0: R, a: u32, rot: ptr<function, Rot>) -> R {
    var x = x0;
    let ga = axis_ga(a);
    for (var b = 0u; b < 2u * lay.na; b++) {
        x += sh[ga + b] * st[t].df[b];
    }
    let gc = axis_gc(a);
    let gl = axis_gl(a);
    for (var k = 0u; k < lay.ncr; k++) {
        for (var r = 0u; r < 3u; r++) {
            let base = gc + 18u * k + 6u * r;
            let lag = gl + 18u * k + 6u * r;
            var dot = R(0.0);
            var l0 = R(0.0);
            var l1 = R(0.0);
            for (var i = 0u; i < 6u; i++) {
                dot += sh[base + i] * st[t].delta[k][i];
                l0 += sh[lag + i] * st[t].delta[k][i];
                l1 += sh[lag + i] * st[t].ddelta[k][i];
            }
            x += (*rot).t[k][r] * dot - ((*rot).td[k][r] * l0 + (*rot).t[k][r] * l1);
        }
    }
    return x;
}

// AMB corrections Δf of every axis at the current openings and corrections (Jacobi).
fn amb_corrections(t: u32, x0: ptr<function, array<R, MAX_AXES>>, va: ptr<function, array<R, MAX_AXES>>, rot: ptr<function, Rot>) {
    var dfn: array<R, MAX_AXES>;
    for (var a = 0u; a < 2u * lay.na; a++) {
        let x = axis_position(t, (*x0)[a], a, rot);
        let v = (*va)[a] + axis_residual_velocity(t, a, rot);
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

fn stage(t: u32, eta: ptr<function, array<R, MM>>, v: ptr<function, array<R, MM>>, j: u32, dt_ref: R, iterations: u32,
         want: bool, smp: ptr<function, Sample>) -> array<R, MM> {
    let nm = lay.nm;
    let ncr = lay.ncr;
    let nd = lay.nd;
    let nx = 2u * lay.na;
    let nout = lay.nout;
    let nu = 2u * nd;
    let c = sh[lay.o_cos + j];
    let s = sh[lay.o_sin + j];
    let w = traj[t].omega;
    var fu: array<R, MAX_DISC_AXES>;
    var dfu: array<R, MAX_DISC_AXES>;
    for (var d = 0u; d < nd; d++) {
        let td = traj[t].disc[d];
        let cb = c * td.cb - s * td.sb;
        let sb = s * td.cb + c * td.sb;
        fu[2u * d] = -(td.u * sb);
        fu[2u * d + 1u] = td.u * cb;
        dfu[2u * d] = -(w * td.u * cb);
        dfu[2u * d + 1u] = -(w * td.u * sb);
    }
    var rot: Rot;
    for (var k = 0u; k < ncr; k++) {
        let ca = traj[t].crack[k].ca;
        let sa = traj[t].crack[k].sa;
        let ck = c * ca - s * sa;
        let sk = s * ca + c * sa;
        rot.t[k] = array<R, 3>(R(1.0), ck, sk);
        rot.td[k] = array<R, 3>(R(0.0), -(w * sk), w * ck);
    }
    var z: array<array<array<R, 6>, 3>, MAX_CRACKS>;
    var zd: array<array<array<R, 6>, 3>, MAX_CRACKS>;
    for (var k = 0u; k < ncr; k++) {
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
                    acc += y * fu[u];
                    accd += y * dfu[u];
                }
                z[k][r][i] = acc;
                zd[k][r][i] = accd;
            }
        }
    }
    var x0: array<R, MAX_AXES>;
    var va: array<R, MAX_AXES>;
    for (var a = 0u; a < nx; a++) {
        let ophi = axis_phi(a);
        let ogu = axis_gu(a);
        var x = R(0.0);
        var xd = R(0.0);
        for (var m = 0u; m < nm; m++) {
            x += sh[ophi + m] * (*eta)[m];
            xd += sh[ophi + m] * (*v)[m];
        }
        for (var u = 0u; u < nu; u++) {
            x += sh[ogu + u] * fu[u];
            xd += sh[ogu + u] * dfu[u];
        }
        x0[a] = x;
        va[a] = xd;
    }
    var e: array<array<R, 36>, MAX_PAIRS>;
    var ed: array<array<R, 36>, MAX_PAIRS>;
    for (var k = 0u; k < ncr; k++) {
        for (var l = 0u; l < ncr; l++) {
            let blk = k * MAX_CRACKS + l;
            for (var a = 0u; a < 3u; a++) {
                for (var b = 0u; b < 3u; b++) {
                    let coef = rot.t[k][a] * rot.t[l][b];
                    let cd = rot.td[k][a] * rot.t[l][b] + rot.t[k][a] * rot.td[l][b];
                    let o = w_at(k, l, a, b);
                    for (var x = 0u; x < 36u; x++) {
                        e[blk][x] += coef * sh[o + x];
                        ed[blk][x] += cd * sh[o + x];
                    }
                }
            }
            if (k == l) {
                let h = crack_h(k);
                for (var x = 0u; x < 36u; x++) {
                    e[blk][x] -= sh[h + x];
                }
            }
        }
    }
    // Damping lag of the residual motion in the section forces (see `stage` in kernel.rs).
    let w2 = w * w;
    let inv_dt = R(1.0) / dt_ref;
    var el = e;
    var lagq: array<R, 12>;
    var lagr: array<R, 12>;
    for (var k = 0u; k < ncr; k++) {
        for (var l = 0u; l < ncr; l++) {
            let blk = k * MAX_CRACKS + l;
            var vt: array<R, 36>;
            for (var a = 0u; a < 3u; a++) {
                for (var b = 0u; b < 3u; b++) {
                    let tt = rot.t[k][a] * rot.t[l][b];
                    let tdt = rot.t[k][a] * rot.td[l][b];
                    let rate = tdt + tdt + rot.td[k][a] * rot.t[l][b] + tt * inv_dt;
                    var tdd = R(0.0);
                    if (b != 0u) {
                        tdd = w2 * tt;
                    }
                    let acc2 = rot.td[k][a] * rot.td[l][b] - tdd;
                    let o = v_at(k, l, a, b);
                    for (var x = 0u; x < 36u; x++) {
                        let val = sh[o + x];
                        vt[x] += tt * val;
                        el[blk][x] -= (tdt + tt * inv_dt) * val;
                        e[blk][x] -= rate * val;
                        ed[blk][x] -= acc2 * val;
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
                lagq[6u * k + i] += aq * inv_dt;
                lagr[6u * k + i] += ar * inv_dt;
            }
        }
    }
    let n6 = 6u * ncr;
    var changed_last = false;
    var am: array<R, 144>;
    var piv: array<u32, 12>;
    var cused: array<array<R, SYM>, MAX_CRACKS>;
    var oused: array<array<R, 4>, MAX_CRACKS>;
    var nused: array<u32, MAX_CRACKS>;
    var solved = false;
    var factored = false;
    for (var it = 0u; it < iterations; it++) {
        // 1. AMB corrections (Jacobi).
        amb_corrections(t, &x0, &va, &rot);
        if (ncr == 0u) {
            continue;
        }
        // 2. Rigid section forces.
        var y: array<R, 12>;
        for (var k = 0u; k < ncr; k++) {
            let oya = crack_ya(k);
            for (var i = 0u; i < 6u; i++) {
                var acc = R(0.0);
                for (var r = 0u; r < 3u; r++) {
                    var zr = z[k][r][i];
                    for (var b = 0u; b < nx; b++) {
                        zr += sh[oya + (6u * r + i) * nx + b] * st[t].df[b];
                    }
                    acc += rot.t[k][r] * zr;
                }
                y[6u * k + i] = acc + lagq[6u * k + i];
            }
        }
        // 3. (I − E C) Q = y.
        var qv = y;
        if (factored) {
            lu_solve(&am, &piv, &qv, n6);
        } else {
            for (var k = 0u; k < ncr; k++) {
                cused[k] = st[t].cf[k];
                oused[k] = st[t].open[k];
                nused[k] = si[t].nint[k];
                for (var l = 0u; l < ncr; l++) {
                    let blk = k * MAX_CRACKS + l;
                    for (var i = 0u; i < 6u; i++) {
                        for (var jj = 0u; jj < 6u; jj++) {
                            var acc = R(0.0);
                            for (var m = 0u; m < 6u; m++) {
                                acc += el[blk][i * 6u + m] * st[t].cf[l][sym(m, jj)];
                            }
                            var diag = R(0.0);
                            if (k == l && i == jj) {
                                diag = R(1.0);
                            }
                            am[(6u * k + i) * 12u + 6u * l + jj] = diag - acc;
                        }
                    }
                }
            }
            if (!lu_factor(&am, &piv, n6)) {
                fail_singular(t);
                solved = false;
                break;
            }
            factored = true;
            lu_solve(&am, &piv, &qv, n6);
        }
        solved = true;
        // 4. δ = C Q.
        for (var k = 0u; k < ncr; k++) {
            for (var i = 0u; i < 6u; i++) {
                var acc = R(0.0);
                for (var m = 0u; m < 6u; m++) {
                    acc += st[t].cf[k][sym(i, m)] * qv[6u * k + m];
                }
                st[t].delta[k][i] = acc;
                st[t].q[k][i] = qv[6u * k + i];
            }
        }
        // 5. Closure lines and the flexibility of the new open parts.
        changed_last = false;
        if (lay.open_mode == 0u) {
            for (var k = 0u; k < ncr; k++) {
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
                    st[t].cf[k] = crack_flexibility(t, k, cl.n, cl.ends);
                    changed_last = true;
                    factored = false;
                }
            }
        }
    }
    if (changed_last) {
        si[t].unconverged += 1u;
    }
    // Rates of the openings (with the closure-line end motion).
    if (solved) {
        var ceff: array<array<R, 36>, MAX_CRACKS>;
        let top = R(POSITIONS - 1u);
        let third = R(1.0) / R(TABLE_PER_NODE);
        for (var k = 0u; k < ncr; k++) {
            for (var i = 0u; i < 6u; i++) {
                for (var jj = 0u; jj < 6u; jj++) {
                    ceff[k][i * 6u + jj] = cused[k][sym(i, jj)];
                }
            }
            if (lay.open_mode == 0u) {
                for (var end = 0u; end < 2u * nused[k]; end++) {
                    let tau = oused[k][end];
                    if (!(tau > R(0.0) && tau < top)) {
                        continue;
                    }
                    let gr = closure_gradient(t, k, st[t].q[k], tau * third);
                    if (!(abs(gr.su) > R(0.0))) {
                        continue;
                    }
                    let slope = crack_flexibility_slope(t, k, tau);
                    var sign = -R(1.0);
                    if (end % 2u == 1u) {
                        sign = R(1.0);
                    }
                    let scale = -R(TABLE_PER_NODE) / gr.su * sign;
                    for (var i = 0u; i < 6u; i++) {
                        var cq = R(0.0);
                        for (var m = 0u; m < 6u; m++) {
                            cq += slope[sym(i, m)] * st[t].q[k][m];
                        }
                        for (var jj = 0u; jj < 6u; jj++) {
                            ceff[k][i * 6u + jj] += cq * scale * gr.g[jj];
                        }
                    }
                }
            }
        }
        var rhs: array<R, 12>;
        for (var k = 0u; k < ncr; k++) {
            let oya = crack_ya(k);
            for (var i = 0u; i < 6u; i++) {
                var acc = R(0.0);
                for (var r = 0u; r < 3u; r++) {
                    var zr = z[k][r][i];
                    for (var b = 0u; b < nx; b++) {
                        zr += sh[oya + (6u * r + i) * nx + b] * st[t].df[b];
                    }
                    acc += rot.td[k][r] * zr + rot.t[k][r] * zd[k][r][i];
                }
                for (var l = 0u; l < ncr; l++) {
                    let blk = k * MAX_CRACKS + l;
                    for (var m = 0u; m < 6u; m++) {
                        acc += ed[blk][i * 6u + m] * st[t].delta[l][m];
                    }
                }
                rhs[6u * k + i] = acc + lagr[6u * k + i];
            }
            for (var l = 0u; l < ncr; l++) {
                let blk = k * MAX_CRACKS + l;
                for (var i = 0u; i < 6u; i++) {
                    for (var jj = 0u; jj < 6u; jj++) {
                        var acc = R(0.0);
                        for (var m = 0u; m < 6u; m++) {
                            acc += e[blk][i * 6u + m] * ceff[l][m * 6u + jj];
                        }
                        var diag = R(0.0);
                        if (k == l && i == jj) {
                            diag = R(1.0);
                        }
                        am[(6u * k + i) * 12u + 6u * l + jj] = diag - acc;
                    }
                }
            }
        }
        if (lu_factor(&am, &piv, n6)) {
            lu_solve(&am, &piv, &rhs, n6);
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
    // AMB corrections with the fresh opening rates.
    if (ncr > 0u) {
        amb_corrections(t, &x0, &va, &rot);
    }
    // Modal acceleration.
    var accel: array<R, MM>;
    for (var m = 0u; m < nm; m++) {
        var a = R(0.0);
        for (var n = 0u; n < nm; n++) {
            a -= sh[lay.o_kd + m * nm + n] * (*eta)[n] + sh[lay.o_cd + m * nm + n] * (*v)[n];
        }
        for (var u = 0u; u < nu; u++) {
            a += sh[lay.o_disc + u * nm + m] * fu[u] - sh[lay.o_du + m * nu + u] * dfu[u];
        }
        for (var b = 0u; b < nx; b++) {
            a += sh[axis_psi(b) + m] * st[t].df[b];
        }
        for (var k = 0u; k < ncr; k++) {
            let opm = crack_pm(k);
            let opd = crack_pd(k);
            for (var r = 0u; r < 3u; r++) {
                let row = 6u * (r * nm + m);
                var pm = R(0.0);
                var pd = R(0.0);
                var pdd = R(0.0);
                for (var i = 0u; i < 6u; i++) {
                    pm += sh[opm + row + i] * st[t].delta[k][i];
                    pd += sh[opd + row + i] * st[t].delta[k][i];
                    pdd += sh[opd + row + i] * st[t].ddelta[k][i];
                }
                a += rot.t[k][r] * pm - (rot.td[k][r] * pd + rot.t[k][r] * pdd);
            }
        }
        accel[m] = a;
    }
    if (want) {
        for (var o = 0u; o < nout; o++) {
            let ophi = out_phi(o);
            let ogu = out_gu(o);
            let oga = out_ga(o);
            let ogc = out_gc(o);
            let ogl = out_gl(o);
            var x = R(0.0);
            for (var m = 0u; m < nm; m++) {
                x += sh[ophi + m] * (*eta)[m];
            }
            for (var u = 0u; u < nu; u++) {
                x += sh[ogu + u] * fu[u];
            }
            for (var b = 0u; b < nx; b++) {
                x += sh[oga + b] * st[t].df[b];
            }
            for (var k = 0u; k < ncr; k++) {
                for (var r = 0u; r < 3u; r++) {
                    let base = ogc + 18u * k + 6u * r;
                    let lag = ogl + 18u * k + 6u * r;
                    var dot = R(0.0);
                    var l0 = R(0.0);
                    var l1 = R(0.0);
                    for (var i = 0u; i < 6u; i++) {
                        dot += sh[base + i] * st[t].delta[k][i];
                        l0 += sh[lag + i] * st[t].delta[k][i];
                        l1 += sh[lag + i] * st[t].ddelta[k][i];
                    }
                    x += rot.t[k][r] * dot - (rot.td[k][r] * l0 + rot.t[k][r] * l1);
                }
            }
            (*smp).values[o] = x;
        }
        for (var a = 0u; a < nx; a++) {
            let x = axis_position(t, x0[a], a, &rot);
            let vv = va[a] + axis_residual_velocity(t, a, &rot);
            (*smp).values[nout + a] = amb_axis(t, a, x, vv).dip;
            (*smp).journal[a] = traj[t].axis[a].xs + x;
        }
    }
    return accel;
}

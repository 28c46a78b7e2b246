// The angle part of an RK4 stage, in named steps: twin of `src/reduced/kernel/frame.rs`, function
// for function (each step's derivation is in the twin's doc; docs/REDUCED.md).

// What the steps of one stage share (Frame in frame.rs).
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

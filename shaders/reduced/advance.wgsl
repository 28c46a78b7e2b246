// The RK4 step, online harmonics, the slow modes' periodic restart and the steady-state check:
// twin of `src/reduced/kernel/advance.rs` (its host-only `settle` excepted: the initial settle
// runs on the host before upload); the entry point `advance_main` runs one invocation per
// trajectory for `ctl.n_steps` steps (fewer when it finishes).

fn accumulate(t: u32, s: u32, values: ptr<function, array<R, MAX_CHANNELS>>) {
    let nch = lay.nout + 2u * lay.na;
    let n2 = 2u * lay.steps_per_rev;
    for (var ch = 0u; ch < nch; ch++) {
        let x = (*values)[ch];
        if (s == 0u) {
            st[t].mn[ch] = x;
            st[t].mx[ch] = x;
        } else {
            if (x < st[t].mn[ch]) {
                st[t].mn[ch] = x;
            }
            if (x > st[t].mx[ch]) {
                st[t].mx[ch] = x;
            }
        }
        for (var k = 0u; k < HARMONICS; k++) {
            let idx = (2u * k * s) % n2;
            st[t].cur[ch][2u * k] += x * sh[lay.o_cos + idx];
            st[t].cur[ch][2u * k + 1u] += x * sh[lay.o_sin + idx];
        }
    }
}

fn record_orbit(t: u32, s: u32, values: ptr<function, array<R, MAX_CHANNELS>>) {
    let every = lay.orbit_every;
    if (si[t].phase != PHASE_RECORD || every == 0u || s % every != 0u) {
        return;
    }
    let j = s / every;
    for (var ch = 0u; ch < lay.nout; ch++) {
        st[t].orbit[ch][j] = (*values)[ch];
    }
}

fn periodic_start(t: u32) -> R {
    let n = 2u * lay.n_slow;
    var x1: array<R, SLOW_STATES>;
    for (var i = 0u; i < lay.n_slow; i++) {
        let m = lay.slow[i];
        x1[2u * i] = st[t].eta[m];
        x1[2u * i + 1u] = st[t].v[m];
    }
    let m2 = n * n;
    var jump = R(0.0);
    for (var i = 0u; i < lay.n_slow; i++) {
        let m = lay.slow[i];
        for (var r = 0u; r < 2u; r++) {
            let row = (2u * i + r) * n;
            var a = traj[t].restart[row] * x1[0];
            var b = traj[t].restart[m2 + row] * st[t].slow_start[0][0];
            for (var c = 1u; c < n; c++) {
                a += traj[t].restart[row + c] * x1[c];
                b += traj[t].restart[m2 + row + c] * st[t].slow_start[c / 2u][c % 2u];
            }
            let x = a - b;
            if (r == 0u) {
                st[t].eta[m] = x;
                jump += abs(x - x1[2u * i]);
            } else {
                st[t].v[m] = x;
                jump += abs(x - x1[2u * i + 1u]) / traj[t].omega;
            }
        }
    }
    return jump;
}

fn restarting(t: u32) -> bool {
    return lay.n_slow > 0u && si[t].revs <= lay.slow_revs && (si[t].flags & FLAG_RESTARTS_OFF) == 0u;
}

fn keep_slow_start(t: u32) {
    if (si[t].phase != PHASE_TRANSIENT || si[t].revs >= lay.slow_revs || (si[t].flags & FLAG_RESTARTS_OFF) != 0u) {
        return;
    }
    for (var i = 0u; i < lay.n_slow; i++) {
        let m = lay.slow[i];
        st[t].slow_start[i] = array<R, 2>(st[t].eta[m], st[t].v[m]);
    }
}

fn end_revolution(t: u32) {
    let nch = lay.nout + 2u * lay.na;
    let nout = lay.nout;
    let n = R(lay.steps_per_rev);
    if (si[t].phase == PHASE_TRANSIENT) {
        si[t].revs += 1u;
        if (si[t].revs >= 2u) {
            var all = true;
            // The largest displacement channel's peak-to-peak; a channel below MOTION_FLOOR of it
            // is judged against it (src/reduced/kernel/mod.rs, Real::MOTION_FLOOR).
            var big = R(0.0);
            for (var ch = 0u; ch < nout; ch++) {
                let p = st[t].mx[ch] - st[t].mn[ch];
                if (p > big) {
                    big = p;
                }
            }
            let motion_floor = MOTION_FLOOR * big;
            for (var ch = 0u; ch < nout; ch++) {
                var d = abs(st[t].cur[ch][0] - st[t].prev[ch][0]) / n;
                for (var k = 1u; k < HARMONICS; k++) {
                    let dc = st[t].cur[ch][2u * k] - st[t].prev[ch][2u * k];
                    let ds = st[t].cur[ch][2u * k + 1u] - st[t].prev[ch][2u * k + 1u];
                    d += R(2.0) * sqrt(dc * dc + ds * ds) / n;
                }
                var ptp = st[t].mx[ch] - st[t].mn[ch];
                if (ptp < motion_floor) {
                    ptp = big;
                }
                let tiny = TINY;
                if (ptp < tiny) {
                    ptp = tiny;
                }
                let chg = d / ptp;
                st[t].chg[ch] = chg;
                if (!(chg <= traj[t].tol)) {
                    all = false;
                }
            }
            if (all && si[t].revs >= lay.min_revs) {
                si[t].steady = 1u;
                si[t].phase = PHASE_RECORD;
            }
        }
        if (si[t].phase == PHASE_TRANSIENT && restarting(t)) {
            let jump = periodic_start(t);
            if (si[t].revs >= 2u && !(jump <= st[t].restart_jump)) {
                if ((si[t].flags & FLAG_RESTART_GREW) != 0u) {
                    si[t].flags |= FLAG_RESTARTS_OFF;
                } else {
                    si[t].flags |= FLAG_RESTART_GREW;
                }
            } else {
                si[t].flags &= ~FLAG_RESTART_GREW;
            }
            st[t].restart_jump = jump;
        }
        if (si[t].phase == PHASE_TRANSIENT && si[t].revs >= lay.max_revs) {
            si[t].phase = PHASE_RECORD;
        }
    } else if (si[t].phase == PHASE_RECORD) {
        for (var ch = 0u; ch < nch; ch++) {
            for (var x = 0u; x < H2; x++) {
                st[t].rec[ch][x] += st[t].cur[ch][x];
            }
        }
        si[t].recorded += 1u;
        if (si[t].recorded >= lay.record_revs) {
            si[t].phase = PHASE_DONE;
        }
    }
    for (var ch = 0u; ch < nch; ch++) {
        st[t].prev[ch] = st[t].cur[ch];
        st[t].cur[ch] = array<R, H2>();
    }
}

fn fail(t: u32, code: u32) {
    si[t].flags |= FLAG_DIVERGED;
    if (si[t].fail_code == 0u) {
        si[t].fail_code = code;
        si[t].fail_step = si[t].steps;
    }
    si[t].phase = PHASE_DONE;
}

// True when a loop of nm + 1 passes ran all of them (llvmpipe ends every loop early once the
// invocation's 65535 loop passes are spent: a complete last loop proves that every loop before it
// was complete; see FAIL_LOOP_LIMIT in src/reduced/kernel/mod.rs).
fn loops_complete(nm: u32) -> bool {
    var passes = 0u;
    for (var m = 0u; m <= nm; m++) {
        passes = m + 1u;
    }
    return passes == nm + 1u;
}

fn advance(t: u32, n_steps: u32) {
    let nm = lay.nm;
    let n = lay.steps_per_rev;
    let it = lay.iterations;
    let h = traj[t].h;
    let hh = R(0.5) * h;
    let h6 = h / R(6.0);
    let two = R(2.0);
    // No `return` inside the loops (a flag and `break`s instead): every exit of the step loop
    // reaches the final loops_complete check.
    var stop = false;
    // The angle part of the frame and its key (shaft-angle index, half step): see angle_frame.
    var fr: Frame;
    var fr_j = 0xffffffffu;
    var fr_half = false;
    var seg: Segments;
    for (var step = 0u; step < n_steps; step++) {
        if (si[t].phase == PHASE_DONE) {
            break;
        }
        let s = si[t].s;
        if (s == 0u) {
            keep_slow_start(t);
        }
        let j = 2u * s;
        let eta = st[t].eta;
        let v = st[t].v;
        let nint0 = si[t].nint;
        let open0 = st[t].open;
        var vs: array<array<R, MM>, 4>;
        var acc: array<array<R, MM>, 4>;
        for (var i = 0u; i < 4u; i++) {
            var e = eta;
            var vv = v;
            if (i > 0u) {
                var c = hh;
                if (i == 3u) {
                    c = h;
                }
                for (var m = 0u; m < nm; m++) {
                    e[m] = eta[m] + c * vs[i - 1u][m];
                    vv[m] = v[m] + c * acc[i - 1u][m];
                }
            }
            var ji = j + 1u;
            if (i == 0u) {
                ji = j;
            } else if (i == 3u) {
                ji = (j + 2u) % (2u * n);
            }
            var smp: Sample;
            // Time since the reference rate (State::rate_ref).
            let half = i == 1u || i == 2u;
            var dt_ref = h;
            if (half) {
                dt_ref = hh;
            }
            if (fr_j != ji || fr_half != half) {
                angle_frame(t, ji, dt_ref, &fr);
                fr_j = ji;
                fr_half = half;
            }
            acc[i] = stage(t, &fr, &seg, &e, &vv, it, i == 0u, &smp);
            vs[i] = vv;
            if (i == 0u) {
                // Touchdown of every AMB first (a journal at the magnet is beyond its backup
                // clearance), then the gap (src/reduced/kernel/advance.rs).
                for (var a = 0u; a < lay.na; a++) {
                    let y = smp.journal[2u * a];
                    let z = smp.journal[2u * a + 1u];
                    let lim = GAP_FRACTION * traj[t].axis[2u * a].s0;
                    let at_magnet = abs(y) >= lim || abs(z) >= lim;
                    if (at_magnet || sqrt(y * y + z * z) >= traj[t].clearance[a]) {
                        si[t].flags |= FLAG_TOUCHDOWN << a;
                    }
                }
                for (var a = 0u; a < lay.na; a++) {
                    let y = smp.journal[2u * a];
                    let z = smp.journal[2u * a + 1u];
                    let lim = GAP_FRACTION * traj[t].axis[2u * a].s0;
                    if (!(abs(y) < lim && abs(z) < lim)) {
                        fail(t, FAIL_GAP);
                        stop = true;
                        break;
                    }
                }
                if (stop) {
                    break;
                }
                // A copy: naga 30's SPIR-V writer fails on a pointer to a member of a local struct.
                var vals = smp.values;
                accumulate(t, s, &vals);
                record_orbit(t, s, &vals);
                st[t].rate_ref = st[t].ddelta;
                st[t].delta_ref = st[t].delta;
                // New references: the next frame is computed afresh.
                fr_j = 0xffffffffu;
            }
        }
        if (stop) {
            break;
        }
        var ok = true;
        for (var m = 0u; m < nm; m++) {
            let en = eta[m] + h6 * (vs[0][m] + two * vs[1][m] + two * vs[2][m] + vs[3][m]);
            let vn = v[m] + h6 * (acc[0][m] + two * acc[1][m] + two * acc[2][m] + acc[3][m]);
            st[t].eta[m] = en;
            st[t].v[m] = vn;
            ok = ok && finite(en) && finite(vn);
        }
        var same = true;
        for (var k = 0u; k < MAX_CRACKS; k++) {
            if (si[t].nint[k] != nint0[k]) {
                same = false;
            }
            for (var x = 0u; x < 4u; x++) {
                if (st[t].open[k][x] != open0[k][x]) {
                    same = false;
                }
            }
        }
        if (!same) {
            si[t].updates += 1u;
        }
        if (!ok || (si[t].flags & FLAG_DIVERGED) != 0u) {
            fail(t, FAIL_NONFINITE);
            break;
        }
        si[t].steps += 1u;
        si[t].s += 1u;
        if (si[t].s == n) {
            si[t].s = 0u;
            end_revolution(t);
        }
    }
    if (!loops_complete(nm)) {
        si[t].flags |= FLAG_DIVERGED;
        si[t].fail_code = FAIL_LOOP_LIMIT;
        si[t].fail_step = si[t].steps;
        si[t].phase = PHASE_DONE;
    }
}

@compute @workgroup_size(WORKGROUP)
fn advance_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * ctl.row + gid.x;
    if (i >= ctl.count) {
        return;
    }
    advance(ctl.first + i, ctl.n_steps);
}

//! The RK4 step, the online harmonics, the slow modes' periodic restart and the steady-state check:
//! twin of `shaders/reduced/advance.wgsl` (and of its entry point's loop), plus the host-only
//! initial settle.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;

/// Add one sample (the state at the start of step `s` of the revolution) to the sums.
pub fn accumulate<T: Real>(lay: &Layout, sh: &[T], st: &mut State<T>, s: usize, values: &[T; MAX_CHANNELS]) {
    let nch = lay.nout as usize + 2 * lay.na as usize;
    let n2 = 2 * lay.steps_per_rev as usize;
    for ch in 0..nch {
        let x = values[ch];
        if s == 0 {
            st.mn[ch] = x;
            st.mx[ch] = x;
        } else {
            if x < st.mn[ch] {
                st.mn[ch] = x;
            }
            if x > st.mx[ch] {
                st.mx[ch] = x;
            }
        }
        for k in 0..HARMONICS {
            let idx = (2 * k * s) % n2;
            st.cur[ch][2 * k] += x * sh[lay.o_cos as usize + idx];
            st.cur[ch][2 * k + 1] += x * sh[lay.o_sin as usize + idx];
        }
    }
}

/// Decimated orbit: while recording, every `orbit_every`-th sample of each displacement channel
/// (step `s` of the revolution), so the last recorded revolution's samples remain.
pub fn record_orbit<T: Real>(lay: &Layout, st: &mut State<T>, si: &StateInts, s: usize, values: &[T; MAX_CHANNELS]) {
    let every = lay.orbit_every as usize;
    if si.phase != PHASE_RECORD || every == 0 || !s.is_multiple_of(every) {
        return;
    }
    let j = s / every;
    for ch in 0..lay.nout as usize {
        st.orbit[ch][j] = values[ch];
    }
}

/// Restart the slow modes on their periodic orbit (`docs/REDUCED.md` §4): a mode that decays by
/// less than e^−3 per revolution carries the start's error for many revolutions (the rig's 0.22 Hz
/// torsion and 5.4 Hz axial support modes at any speed; its lateral rigid-body modes on the AMBs,
/// ζω ≈ 13/s, above about 100 rad/s). Over a revolution the slow modes' state
/// x = (η_0, η̇_0, η_1, η̇_1, …) evolves by the RK4 map of their coupled linear equations with this
/// trajectory's AMB gains, x(T) = Φ x(0) + p, with p (the cracks, unbalance, the AMB law's
/// nonlinearity, the other modes) independent of x to first order; the periodic orbit is
/// x* = (I − Φ)⁻¹ p = M1 x(T) − M2 x(0), M1 = (I − Φ)⁻¹, M2 = M1 Φ (from the host in f64,
/// [`Traj::restart`]: Φ is the N-th power of the RK4 step matrix, so x* is the discrete map's own
/// orbit, every harmonic of p included). x(0) is the state kept at the revolution's start.
/// Returns the size of the jump, Σ |Δη| + |Δη̇|/ω over the slow modes (the restarts' guard in
/// [`end_revolution`]).
pub fn periodic_start<T: Real>(lay: &Layout, tp: &Traj<T>, st: &mut State<T>) -> T {
    let n = 2 * lay.n_slow as usize;
    let mut x1 = [T::ZERO; SLOW_STATES];
    for i in 0..lay.n_slow as usize {
        let m = lay.slow[i] as usize;
        x1[2 * i] = st.eta[m];
        x1[2 * i + 1] = st.v[m];
    }
    let m2 = n * n;
    let mut jump = T::ZERO;
    for i in 0..lay.n_slow as usize {
        let m = lay.slow[i] as usize;
        for r in 0..2 {
            let row = (2 * i + r) * n;
            let mut a = tp.restart[row] * x1[0];
            let mut b = tp.restart[m2 + row] * st.slow_start[0][0];
            for c in 1..n {
                a += tp.restart[row + c] * x1[c];
                b += tp.restart[m2 + row + c] * st.slow_start[c / 2][c % 2];
            }
            let x = a - b;
            if r == 0 {
                st.eta[m] = x;
                jump += (x - x1[2 * i]).abs();
            } else {
                st.v[m] = x;
                jump += (x - x1[2 * i + 1]).abs() / tp.omega;
            }
        }
    }
    jump
}

/// True when the transient revolution that ends now (`si.revs` of them so far) may end with a
/// [`periodic_start`].
#[inline]
pub fn restarting(lay: &Layout, si: &StateInts) -> bool {
    lay.n_slow > 0 && si.revs <= lay.slow_revs && si.flags & FLAG_RESTARTS_OFF == 0
}

/// Keep each slow mode's state at the start of a revolution that ends with a [`periodic_start`].
pub fn keep_slow_start<T: Real>(lay: &Layout, st: &mut State<T>, si: &StateInts) {
    if si.phase != PHASE_TRANSIENT || si.revs >= lay.slow_revs || si.flags & FLAG_RESTARTS_OFF != 0 {
        return;
    }
    for i in 0..lay.n_slow as usize {
        let m = lay.slow[i] as usize;
        st.slow_start[i] = [st.eta[m], st.v[m]];
    }
}

/// End of a revolution: steady-state check (transient) or recording; then the sums restart.
/// A transient revolution that is not steady ends with a [`periodic_start`] while it is one of
/// the first `slow_revs` and the restarts have not been stopped: they stop for good when the
/// restart's jump has grown in two restarts in a row (the fixed-point iteration of the restarts
/// does not contract for this trajectory; one growth alone is allowed, since an iteration over
/// modes of different periods may converge without shrinking every time).
pub fn end_revolution<T: Real>(lay: &Layout, tp: &Traj<T>, st: &mut State<T>, si: &mut StateInts) {
    let nch = lay.nout as usize + 2 * lay.na as usize;
    let nout = lay.nout as usize;
    let n = T::of(lay.steps_per_rev as f64);
    if si.phase == PHASE_TRANSIENT {
        si.revs += 1;
        if si.revs >= 2 {
            let mut all = true;
            // The scale of the rotor's motion: the largest displacement channel's peak-to-peak.
            // A channel that moves less than MOTION_FLOOR of it is judged against it (its own
            // peak-to-peak is rounding noise, and so would be its relative change).
            let mut big = T::ZERO;
            for ch in 0..nout {
                let p = st.mx[ch] - st.mn[ch];
                if p > big {
                    big = p;
                }
            }
            let motion_floor = T::of(T::MOTION_FLOOR) * big;
            for ch in 0..nout {
                // Σ_k |ΔX_k| bounds max_t |Δx(t)| of the band-limited change; over peak-to-peak.
                let mut d = (st.cur[ch][0] - st.prev[ch][0]).abs() / n;
                for k in 1..HARMONICS {
                    let dc = st.cur[ch][2 * k] - st.prev[ch][2 * k];
                    let ds = st.cur[ch][2 * k + 1] - st.prev[ch][2 * k + 1];
                    d += T::of(2.0) * (dc * dc + ds * ds).sqrt() / n;
                }
                let mut ptp = st.mx[ch] - st.mn[ch];
                if ptp < motion_floor {
                    ptp = big;
                }
                let tiny = T::of(TINY);
                if ptp < tiny {
                    ptp = tiny;
                }
                let chg = d / ptp;
                st.chg[ch] = chg;
                if !(chg <= tp.tol) {
                    all = false;
                }
            }
            if all && si.revs >= lay.min_revs {
                si.steady = 1;
                si.phase = PHASE_RECORD;
            }
        }
        if si.phase == PHASE_TRANSIENT && restarting(lay, si) {
            let jump = periodic_start(lay, tp, st);
            if si.revs >= 2 && !(jump <= st.restart_jump) {
                si.flags |= if si.flags & FLAG_RESTART_GREW != 0 { FLAG_RESTARTS_OFF } else { FLAG_RESTART_GREW };
            } else {
                si.flags &= !FLAG_RESTART_GREW;
            }
            st.restart_jump = jump;
        }
        if si.phase == PHASE_TRANSIENT && si.revs >= lay.max_revs {
            si.phase = PHASE_RECORD;
        }
    } else if si.phase == PHASE_RECORD {
        for ch in 0..nch {
            for x in 0..2 * HARMONICS {
                st.rec[ch][x] += st.cur[ch][x];
            }
        }
        si.recorded += 1;
        if si.recorded >= lay.record_revs {
            si.phase = PHASE_DONE;
        }
    }
    for ch in 0..nch {
        st.prev[ch] = st.cur[ch];
        st.cur[ch] = [T::ZERO; 2 * HARMONICS];
    }
}

pub fn fail(si: &mut StateInts, code: u32) {
    si.flags |= FLAG_DIVERGED;
    if si.fail_code == 0 {
        si.fail_code = code;
        si.fail_step = si.steps;
    }
    si.phase = PHASE_DONE;
}

/// Settle the local forces at the initial state (before the first step): `iterations`
/// iterations of the local loop at shaft angle 0.
pub fn settle<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, ti: &TrajInts, st: &mut State<T>, si: &mut StateInts, iterations: usize) {
    let (eta, v) = (st.eta, st.v);
    let mut fr = Frame::zero();
    let mut seg = Segments::empty();
    angle_frame(lay, sh, tp, st, 0, T::of(NO_RATE_REFERENCE), &mut fr);
    stage(lay, sh, tp, ti, st, si, &mut fr, &mut seg, &eta, &v, iterations, None);
    st.rate_ref = st.ddelta;
    st.delta_ref = st.delta;
    si.unconverged = 0;
    si.updates = 0;
}

/// True when a loop of `nm + 1` passes ran all of them. On a device whose loops share one budget
/// of passes that ends every loop early once spent (llvmpipe: [`FAIL_LOOP_LIMIT`]), a complete
/// last loop proves that every loop before it was complete; the mirror's always are.
pub fn loops_complete(nm: usize) -> bool {
    let mut passes = 0;
    for m in 0..=nm {
        passes = m + 1;
    }
    passes == nm + 1
}

/// Advance a trajectory by at most `n_steps` RK4 steps (fewer when it finishes). The four
/// stages run as one loop (one call site of [`stage`]: the WGSL twin stays a quarter the size
/// for the shader compilers); stage i is evaluated at (η + c_i h v_{i−1}, v + c_i h a_{i−1}),
/// c = (0, ½, ½, 1), shaft-angle half-steps (0, 1, 1, 2). Every exit of the step loop is a
/// `break` to the final [`loops_complete`] check (as in the WGSL twin). The angle part of the
/// stage frame is computed twice per step ([`angle_frame`]).
pub fn advance<T: Real>(lay: &Layout, sh: &[T], tp: &Traj<T>, ti: &TrajInts, st: &mut State<T>, si: &mut StateInts, n_steps: u32) {
    let nm = lay.nm as usize;
    let n = lay.steps_per_rev as usize;
    let it = lay.iterations as usize;
    let h = tp.h;
    let hh = T::of(0.5) * h;
    let h6 = h / T::of(6.0);
    let two = T::of(2.0);
    // The angle part of the frame and its key (shaft-angle index, half step): see `angle_frame`.
    let mut fr = Frame::zero();
    let mut fr_key = (usize::MAX, false);
    let mut seg = Segments::empty();
    'steps: for _ in 0..n_steps {
        if si.phase == PHASE_DONE {
            break;
        }
        let s = si.s as usize;
        if s == 0 {
            keep_slow_start(lay, st, si);
        }
        let j = 2 * s;
        let eta = st.eta;
        let v = st.v;
        let opens = (si.nint, st.open);
        // Stage velocities and accelerations.
        let mut vs = [[T::ZERO; MM]; 4];
        let mut acc = [[T::ZERO; MM]; 4];
        for i in 0..4 {
            let mut e = eta;
            let mut vv = v;
            if i > 0 {
                let c = if i == 3 { h } else { hh };
                for m in 0..nm {
                    e[m] = eta[m] + c * vs[i - 1][m];
                    vv[m] = v[m] + c * acc[i - 1][m];
                }
            }
            let ji = if i == 0 {
                j
            } else if i == 3 {
                (j + 2) % (2 * n)
            } else {
                j + 1
            };
            let mut smp = Sample { values: [T::ZERO; MAX_CHANNELS], journal: [T::ZERO; MAX_AXES] };
            // Time since the reference rate (`State::rate_ref`): the last step's first stage for
            // stage 0, this step's first stage for the others.
            let half = i == 1 || i == 2;
            let dt_ref = if half { hh } else { h };
            if fr_key != (ji, half) {
                angle_frame(lay, sh, tp, st, ji, dt_ref, &mut fr);
                fr_key = (ji, half);
            }
            acc[i] = stage(lay, sh, tp, ti, st, si, &mut fr, &mut seg, &e, &vv, it, if i == 0 { Some(&mut smp) } else { None });
            vs[i] = vv;
            if i == 0 {
                // Journal checks on the sample: touchdown of every AMB first, then the gap. A
                // journal at the magnet is beyond its backup clearance (clearance < nominal gap,
                // validated), so the AMB(s) at the magnet are flagged as touched down before the
                // run stops: the record names them (a step can carry a journal from inside the
                // clearance to the magnet, and the stop used to leave every flag false).
                for a in 0..lay.na as usize {
                    let (y, z) = (smp.journal[2 * a], smp.journal[2 * a + 1]);
                    let lim = T::of(GAP_FRACTION) * tp.axis[2 * a].s0;
                    // False for NaN: a non-finite journal is a divergence, not a touchdown.
                    let at_magnet = y.abs() >= lim || z.abs() >= lim;
                    if at_magnet || (y * y + z * z).sqrt() >= tp.clearance[a] {
                        si.flags |= FLAG_TOUCHDOWN << a;
                    }
                }
                for a in 0..lay.na as usize {
                    let (y, z) = (smp.journal[2 * a], smp.journal[2 * a + 1]);
                    let lim = T::of(GAP_FRACTION) * tp.axis[2 * a].s0;
                    if !(y.abs() < lim && z.abs() < lim) {
                        fail(si, FAIL_GAP);
                        break 'steps;
                    }
                }
                accumulate(lay, sh, st, s, &smp.values);
                record_orbit(lay, st, si, s, &smp.values);
                st.rate_ref = st.ddelta;
                st.delta_ref = st.delta;
                // New references: the next frame is computed afresh.
                fr_key = (usize::MAX, false);
            }
        }
        let mut ok = true;
        for m in 0..nm {
            st.eta[m] = eta[m] + h6 * (vs[0][m] + two * vs[1][m] + two * vs[2][m] + vs[3][m]);
            st.v[m] = v[m] + h6 * (acc[0][m] + two * acc[1][m] + two * acc[2][m] + acc[3][m]);
            ok = ok && st.eta[m].finite() && st.v[m].finite();
        }
        if (si.nint, st.open) != opens {
            si.updates += 1;
        }
        if !ok || si.flags & FLAG_DIVERGED != 0 {
            fail(si, FAIL_NONFINITE);
            break;
        }
        si.steps += 1;
        si.s += 1;
        if si.s as usize == n {
            si.s = 0;
            end_revolution(lay, tp, st, si);
        }
    }
    if !loops_complete(nm) {
        si.flags |= FLAG_DIVERGED;
        si.fail_code = FAIL_LOOP_LIMIT;
        si.fail_step = si.steps;
        si.phase = PHASE_DONE;
    }
}

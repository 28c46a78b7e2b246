// Host-shared structs of the reduced-model kernel: twin of `src/reduced/kernel/types.rs`. Every
// struct mirrors a `#[repr(C)]` type there field for field (checked against naga's layout in
// the tests); the bindings, `Control` and the offset functions (`crack_y`, `axis_phi`, `out_gc`,
// `w_at`, …) are generated into the prelude (`src/gpu/shader.rs`) from the Rust definitions of
// `src/reduced/kernel/layout.rs`; `R` is f32 or f64 (the prelude's alias); every member is a
// scalar or an array of scalars, so the layouts agree (no vec3).

struct Layout {
    nm: u32, ncr: u32, na: u32, nd: u32, nout: u32, steps_per_rev: u32, iterations: u32,
    open_mode: u32, min_revs: u32, max_revs: u32, record_revs: u32,
    o_kd: u32, o_cd: u32, o_cos: u32, o_sin: u32, o_csin: u32, o_crack: array<u32, MAX_CRACKS>,
    o_w: u32, o_axis: u32, o_disc: u32, o_du: u32, o_out: u32, o_tab: u32, orbit_every: u32,
    n_slow: u32, slow_revs: u32, slow: array<u32, MAX_SLOW>, o_v: u32, pad: array<u32, 4>,
}

struct TrajCrack { ca: R, sa: R, w: array<R, 4>, si_factors: array<R, 3>, b: R, r2q: R, rho: array<R, CLOSURE_NODES> }

struct TrajDisc { u: R, cb: R, sb: R }

struct TrajAxis { xs: R, dpx: R, p: R, d: R, up: R, um: R, s0: R, km: R, imax: R, keff: R, ceff: R, ics: R }

struct Traj {
    h: R, omega: R, tol: R,
    crack: array<TrajCrack, MAX_CRACKS>,
    disc: array<TrajDisc, MAX_DISCS>,
    axis: array<TrajAxis, MAX_AXES>,
    clearance: array<R, MAX_AMBS>,
    restart: array<R, RESTART_FLOATS>,
}

struct TrajInts { slots: array<array<u32, 4>, MAX_CRACKS> }

struct State {
    eta: array<R, MM>,
    v: array<R, MM>,
    df: array<R, MAX_AXES>,
    delta: array<array<R, 6>, MAX_CRACKS>,
    ddelta: array<array<R, 6>, MAX_CRACKS>,
    q: array<array<R, 6>, MAX_CRACKS>,
    cf: array<array<R, FLEX_ENTRIES>, MAX_CRACKS>,
    open: array<array<R, 4>, MAX_CRACKS>,
    chg: array<R, MAX_OUT>,
    cur: array<array<R, H2>, MAX_CHANNELS>,
    prev: array<array<R, H2>, MAX_CHANNELS>,
    rec: array<array<R, H2>, MAX_CHANNELS>,
    mn: array<R, MAX_CHANNELS>,
    mx: array<R, MAX_CHANNELS>,
    orbit: array<array<R, ORBIT_POINTS>, MAX_OUT>,
    slow_start: array<array<R, 2>, MAX_SLOW>,
    rate_ref: array<array<R, 6>, MAX_CRACKS>,
    delta_ref: array<array<R, 6>, MAX_CRACKS>,
    restart_jump: R,
}

struct StateInts {
    steps: u32, s: u32, phase: u32, revs: u32, recorded: u32, steady: u32, flags: u32,
    fail_code: u32, fail_step: u32, unconverged: u32, updates: u32, overflow: u32,
    nint: array<u32, MAX_CRACKS>, pad: array<u32, 2>,
}

fn clamp_to(x: R, lo: R, hi: R) -> R {
    if (x < lo) {
        return lo;
    } else if (x > hi) {
        return hi;
    }
    return x;
}

// The mode group of Q index i: 0 for {F_z, M_ξ, M_η} (2, 3, 4), 1 for {F_ξ, F_η, M_z} (0, 1, 5).
fn mode_group(i: u32) -> u32 {
    return u32(i < 2u || i == 5u);
}

// Q index of member a (0…2, ascending) of mode group g.
fn group_member(g: u32, a: u32) -> u32 {
    if (g == 0u) {
        return 2u + a;
    }
    return a + 3u * (a / 2u);
}

// Index of entry (i, j) of C_crack in its kept storage (i and j of one mode group).
fn flex_entry(i: u32, j: u32) -> u32 {
    let g = mode_group(i);
    var pi = min(i, 2u);
    var pj = min(j, 2u);
    if (g == 0u) {
        pi = i - 2u;
        pj = j - 2u;
    }
    let a = min(pi, pj);
    let b = max(pi, pj);
    return 6u * g + a * (7u - a) / 2u + (b - a);
}

// Host-shared structs and bindings of the reduced-model kernel. Every struct mirrors a
// `#[repr(C)]` type of `src/reduced/kernel.rs` field for field (checked against naga's layout in
// the tests); `R` is f32 or f64 (the prelude written by `src/gpu/shader.rs`), every member is a
// scalar or an array of scalars, so the layouts agree (no vec3).

struct Layout {
    nm: u32, ncr: u32, na: u32, nd: u32, nout: u32, steps_per_rev: u32, iterations: u32,
    open_mode: u32, min_revs: u32, max_revs: u32, record_revs: u32,
    o_kd: u32, o_cd: u32, o_cos: u32, o_sin: u32, o_csin: u32, o_crack: array<u32, 2>,
    o_w: u32, o_axis: u32, o_disc: u32, o_du: u32, o_out: u32, o_tab: u32, orbit_every: u32,
    n_slow: u32, slow_revs: u32, slow: array<u32, MAX_SLOW>, o_slow: u32, o_v: u32, pad: array<u32, 2>,
}

struct TrajCrack { ca: R, sa: R, w: array<R, 4>, si: array<R, 3>, b: R, r2q: R, rho: array<R, CLOSURE_NODES> }

struct TrajDisc { u: R, cb: R, sb: R }

struct TrajAxis { xs: R, dpx: R, p: R, d: R, up: R, um: R, s0: R, km: R, imax: R, keff: R, ceff: R, ics: R }

struct Traj {
    h: R, omega: R, tol: R,
    crack: array<TrajCrack, MAX_CRACKS>,
    disc: array<TrajDisc, MAX_DISCS>,
    axis: array<TrajAxis, MAX_AXES>,
    clearance: array<R, MAX_AMBS>,
}

struct TrajInts { slots: array<array<u32, 4>, MAX_CRACKS> }

struct State {
    eta: array<R, MM>,
    v: array<R, MM>,
    df: array<R, MAX_AXES>,
    delta: array<array<R, 6>, MAX_CRACKS>,
    ddelta: array<array<R, 6>, MAX_CRACKS>,
    q: array<array<R, 6>, MAX_CRACKS>,
    cf: array<array<R, SYM>, MAX_CRACKS>,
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
}

struct StateInts {
    steps: u32, s: u32, phase: u32, revs: u32, recorded: u32, steady: u32, flags: u32,
    fail_code: u32, fail_step: u32, unconverged: u32, updates: u32, overflow: u32,
    nint: array<u32, MAX_CRACKS>, pad: array<u32, 2>,
}

// One dispatch: trajectories first .. first + count of the bound buffers, `n_steps` steps each;
// `row` invocations per row of the 2-D grid (x groups × workgroup size).
struct Control { first: u32, count: u32, n_steps: u32, row: u32 }

@group(0) @binding(0) var<storage, read> lay: Layout;
@group(0) @binding(1) var<storage, read> sh: array<R>;
@group(0) @binding(2) var<storage, read> traj: array<Traj>;
@group(0) @binding(3) var<storage, read> tints: array<TrajInts>;
@group(0) @binding(4) var<storage, read_write> st: array<State>;
@group(0) @binding(5) var<storage, read_write> si: array<StateInts>;
@group(0) @binding(6) var<uniform> ctl: Control;

fn clampr(x: R, lo: R, hi: R) -> R {
    if (x < lo) {
        return lo;
    } else if (x > hi) {
        return hi;
    }
    return x;
}

// Index of entry (i, j) of a symmetric 6×6 in its 21-entry upper-triangle storage.
fn sym(i: u32, j: u32) -> u32 {
    var a = i;
    var b = j;
    if (a > b) {
        a = j;
        b = i;
    }
    return a * (13u - a) / 2u + (b - a);
}

// Offsets of crack k's block (Layout::crack).
fn crack_y(k: u32) -> u32 { return lay.o_crack[k]; }
fn crack_ys(k: u32) -> u32 { return crack_y(k) + 18u * lay.nm; }
fn crack_yu(k: u32) -> u32 { return crack_ys(k) + 18u; }
fn crack_ya(k: u32) -> u32 { return crack_yu(k) + 18u * (2u * lay.nd); }
fn crack_pm(k: u32) -> u32 { return crack_ya(k) + 18u * (2u * lay.na); }
fn crack_pd(k: u32) -> u32 { return crack_pm(k) + 18u * lay.nm; }
fn crack_h(k: u32) -> u32 { return crack_pd(k) + 18u * lay.nm; }

// Offsets of AMB axis a's block (Layout::axis).
fn axis_stride() -> u32 { return 2u * lay.nm + 2u * lay.nd + 2u * lay.na + 36u * lay.ncr; }
fn axis_phi(a: u32) -> u32 { return lay.o_axis + a * axis_stride(); }
fn axis_psi(a: u32) -> u32 { return axis_phi(a) + lay.nm; }
fn axis_gu(a: u32) -> u32 { return axis_phi(a) + 2u * lay.nm; }
fn axis_ga(a: u32) -> u32 { return axis_phi(a) + 2u * lay.nm + 2u * lay.nd; }
fn axis_gc(a: u32) -> u32 { return axis_phi(a) + 2u * lay.nm + 2u * lay.nd + 2u * lay.na; }
fn axis_gl(a: u32) -> u32 { return axis_gc(a) + 18u * lay.ncr; }

// Offsets of output channel o's block (Layout::out).
fn out_stride() -> u32 { return lay.nm + 2u * lay.nd + 2u * lay.na + 36u * lay.ncr; }
fn out_phi(o: u32) -> u32 { return lay.o_out + o * out_stride(); }
fn out_gu(o: u32) -> u32 { return out_phi(o) + lay.nm; }
fn out_ga(o: u32) -> u32 { return out_phi(o) + lay.nm + 2u * lay.nd; }
fn out_gc(o: u32) -> u32 { return out_phi(o) + lay.nm + 2u * lay.nd + 2u * lay.na; }
fn out_gl(o: u32) -> u32 { return out_gc(o) + 18u * lay.ncr; }

// Offset of W^{ab}_{cd} (Layout::w).
fn w_at(c: u32, d: u32, a: u32, b: u32) -> u32 {
    return lay.o_w + (((c * lay.ncr + d) * 9u) + 3u * a + b) * 36u;
}

// Offset of V^{ab}_{cd} (Layout::v, the same layout as W).
fn v_at(c: u32, d: u32, a: u32, b: u32) -> u32 {
    return lay.o_v + (((c * lay.ncr + d) * 9u) + 3u * a + b) * 36u;
}

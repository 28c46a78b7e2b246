//! The counted cost of one step ([`flops_per_step`], by part [`step_cost`]): no WGSL twin, it
//! counts the loops of `stage.rs`, `flex.rs` and `advance.rs` (which the WGSL twins repeat loop
//! for loop).

use super::*;

/// Floating-point operations of one RK4 step of a trajectory (multiply-add = 2), by part of the
/// stage, counted from the loops for this layout: the figure the benchmarks hold the measured
/// rate against. Assumed: every closure line moves in every iteration (two open-interval ends
/// per crack, two roots each, the flexibility refreshed); the angle part of the frame is
/// computed twice per step (`angle_frame`: the steady state of `advance`, a call's first step
/// aside); each closure-line end leaves its table cell once per step (its segment recomputed;
/// measured on the default rig: 1.2 per step for its four ends, `docs/PERFORMANCE.md`).
pub fn step_cost(lay: &Layout) -> Vec<(&'static str, u64)> {
    let (nm, ncr, nd, nx, nout) = (lay.nm as u64, lay.ncr as u64, lay.nd as u64, 2 * lay.na as u64, lay.nout as u64);
    let nu = 2 * nd;
    let it = lay.iterations as u64;
    let sym = SYM as u64;
    let n6 = 6 * ncr;
    // LU factors and one solve of the n6 × n6 compatibility system (an upper bound).
    let lu = 2 * n6 * n6 * n6 / 3 + 2 * n6 * n6;
    // One end's Hermite look-up in its kept segment (basis 22, 4 multiply-adds per entry); a
    // segment's depth interpolation (4 slots × 4 values × SYM multiply-adds).
    let lookup = 22 + 8 * sym;
    let segment = 4 * 4 * sym * 2;
    // AMB corrections: the rotated rates, then per axis its position (Δf, openings: two dots per
    // crack and part), residual velocity (one dot) and the force law (≈ 42).
    let amb = ncr * 36 + nx * (2 * nx + 120 * ncr + 42);
    // Unbalance, rotations, W (E, Ė: 2 multiply-adds per entry and part), V (4 per entry and
    // part) and the lag's right-hand sides, per crack pair.
    let angle = nd * 14 + ncr * 9 + ncr * 36 + ncr * ncr * (9 * (4 + 36 * 4) + 9 * (12 + 36 * 8) + 168);
    let rigid = ncr * 18 * (nm + nu) * 4 + nx * (nm + nu) * 4;
    let iteration = amb + ncr * 6 * (3 * (2 * nx + 2) + 1) + ncr * ncr * 36 * 13 + lu + ncr * 72;
    // Closure line: the node scan (6 per node), two roots (the bracket's two cubics and end
    // values 36, 10 Illinois steps of 30), the move check, and the flexibility of the new open
    // part (two look-ups, SI factors).
    let closure = CLOSURE_NODES as u64 * 6 + 2 * (36 + ROOT_STEPS as u64 * 30) + 12;
    let open_parts = ncr * (closure + 2 * lookup + sym);
    // Opening rates: C_eff (per end: closure gradient 96, slope look-up, the rank-one update
    // 180), the right-hand side, I − E C_eff, its LU, δ̇ = C_eff Q̇.
    let ceff = 2 * (96 + lookup + sym + 3 + 180);
    let rates = ncr * ceff + ncr * 6 * (3 * (2 * nx + 4) + 12 * ncr + 1) + ncr * ncr * 36 * 13 + lu + ncr * 72;
    let modal = amb + nm * (4 * nm + 4 * nu + 2 * nx + 81 * ncr);
    let outputs = nout * (2 * nm + 2 * nu + 2 * nx + 81 * ncr) + amb;
    vec![
        ("angle frame (unbalance, rotations, W, V)", 2 * angle),
        ("rigid inputs", 4 * rigid),
        ("local loop: AMB, section forces, I - E C, LU, openings", 4 * it * iteration),
        ("local loop: closure lines and flexibility", 4 * it * open_parts),
        ("table segments (one per end and step)", ncr * 2 * segment),
        ("opening rates", 4 * rates),
        ("AMB corrections and modal acceleration", 4 * modal),
        ("outputs, harmonics, RK4 update", outputs + (nout + nx) * HARMONICS as u64 * 4 + nm * 32),
    ]
}

/// Floating-point operations of one RK4 step of a trajectory: the sum of [`step_cost`].
pub fn flops_per_step(lay: &Layout) -> u64 {
    step_cost(lay).iter().map(|p| p.1).sum()
}

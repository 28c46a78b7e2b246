//! The counted cost of one step ([`flops_per_step`]): no WGSL twin, it counts the loops of
//! `stage.rs` and `advance.rs` (which the WGSL twins repeat loop for loop).

use super::*;

/// Floating-point operations of one RK4 step of a trajectory (multiply-add = 2), counted from the
/// loops of [`stage`] and [`advance`] for this layout, with every closure line moving in every
/// iteration (two open-interval ends per crack) and two roots per crack: the figure the
pub fn flops_per_step(lay: &Layout) -> u64 {
    let (nm, ncr, nd, nx, nout) = (lay.nm as u64, lay.ncr as u64, lay.nd as u64, 2 * lay.na as u64, lay.nout as u64);
    let nu = 2 * nd;
    let it = lay.iterations as u64;
    let n6 = 6 * ncr;
    let lu = 2 * n6 * n6 * n6 / 3 + 2 * n6 * n6;
    let flex = 2 * 4 * SYM as u64 * 9 + SYM as u64;
    let closure = CLOSURE_NODES as u64 * 5 + 2 * ROOT_STEPS as u64 * 40;
    // AMB axis: position (Δf, openings, the two damping-lag dots) and residual velocity.
    let amb = nx * (2 * nx + 4 * 18 * ncr + 40);
    let fixed = nd * 10
        + ncr * 18 * (nm + nu) * 4
        + nx * (nm + nu) * 4
        + ncr * ncr * 9 * 36 * 4
        + ncr * ncr * (9 * 36 * 8 + 36 * 4)
        + ncr * (36 + 2 * (flex + 72 + 60))
        + ncr * ncr * 36 * 12
        + lu
        + ncr * 6 * 3 * (2 * nx + 4)
        + ncr * 72
        + amb
        + nm * (4 * nm + 3 * nu + 2 * nx + ncr * 3 * 36);
    let per_iteration = amb + ncr * 6 * 3 * (2 * nx + 2) + ncr * ncr * 36 * 12 + lu + ncr * 72 + ncr * (closure + 2 * flex);
    let stage = fixed + it * per_iteration;
    4 * stage + nout * (nm + nu + nx + 3 * 18 * ncr) * 2 + amb + (nout + nx) * HARMONICS as u64 * 4 + nm * 20
}

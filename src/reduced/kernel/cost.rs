//! The counted cost of one step ([`flops_per_step`], by part [`step_cost`]): no WGSL twin, it
//! counts the loops of `frame.rs`, `local.rs`, `stage.rs`, `closure.rs`, `flex.rs` and
//! `advance.rs` (which the WGSL twins repeat loop for loop), with the data-dependent branches at
//! the frequencies of [`Branches`].

use super::*;

/// How often the data-dependent branches of the kernel run. A closure line needs a root only
/// where K_I changes sign, an open part is re-read from the tables only when it moved, C_eff has
/// a term per closure-line end inside the crack, the local loop refactors I − E C only after an
/// open part changed, and a table segment is recomputed only when an end leaves its cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Branches {
    /// Roots per closure-line evaluation (two at most counted: one interval, two ends inside).
    pub roots: f64,
    /// Open parts re-read from the tables (C of the new part) per closure-line evaluation.
    pub refreshes: f64,
    /// Closure-line ends inside the crack per crack and stage (C_eff's terms).
    pub ends: f64,
    /// Factorizations of I − E C per stage in the local loop (at most one per iteration).
    pub refactors: f64,
    /// Table segments recomputed per step, all cracks.
    pub segments: f64,
}

impl Branches {
    /// Every branch taken as often as the loops allow (two roots and ends per crack, a refresh
    /// per evaluation, a refactoring per iteration, one segment per end and step).
    pub fn worst(lay: &Layout) -> Self {
        Branches { roots: 2.0, refreshes: 1.0, ends: 2.0, refactors: lay.iterations as f64, segments: 2.0 * lay.ncr as f64 }
    }

    /// Measured on the default rig: `run sweeps/paper-psi.json` (all 36 ψ, f64, 512 steps per
    /// revolution, 165 897 steps) with the branches counted, 2026-12-18: a breathing crack is
    /// partly open (one closure line, one root) in 58 % of the evaluations and fully open or
    /// closed in the rest; 1.82 refactorings per stage (1.59 at ψ = 0°, 2.0 at 90°).
    pub const DEFAULT_RIG: Branches = Branches { roots: 0.579, refreshes: 0.579, ends: 0.579, refactors: 1.824, segments: 1.218 };
}

/// Floating-point operations of one RK4 step of a trajectory (multiply-add = 2), by part of the
/// stage, counted from the loops for this layout with the branches at the frequencies `br`. The
/// angle part of the frame ([`angle_frame`]: unbalance, rotations, the AMB rows, W, V) is
/// computed twice per step (the steady state of `advance`, a call's first step aside).
pub fn step_cost(lay: &Layout, br: &Branches) -> Vec<(&'static str, u64)> {
    let (nm, ncr, nd, nx, nout) = (lay.nm as f64, lay.ncr as f64, lay.nd as f64, 2.0 * lay.na as f64, lay.nout as f64);
    let nu = 2.0 * nd;
    let it = lay.iterations as f64;
    let nc = FLEX_ENTRIES as f64;
    let n6 = 6.0 * ncr;
    // LU factors, one solve, of the n6 × n6 compatibility system (an upper bound).
    let (factor, solve) = (2.0 * n6 * n6 * n6 / 3.0, 2.0 * n6 * n6);
    // One end's Hermite look-up in its kept segment (basis 22, 4 multiply-adds per kept entry of
    // C); a segment's depth interpolation (4 slots × 4 values × the kept entries).
    let lookup = 22.0 + 8.0 * nc;
    let segment = 4.0 * 4.0 * nc * 2.0;
    // AMB corrections: per axis its corrections' part (2 nx), per crack the openings' position
    // and velocity (four dot products of 6 and their sums, 48), the force law (≈ 43).
    let amb = nx * (2.0 * nx + 48.0 * ncr + 43.0);
    let rotated = ncr * 36.0;
    // Unbalance, rotations, the AMB rows (15 per axis, crack and entry), W (E, Ė: 2
    // multiply-adds per entry and part; a diagonal pair 5 + 4 folded blocks and 10 for their
    // weights), V (4 per entry and part), the lag's right-hand sides.
    let angle = nd * 14.0
        + ncr * 9.0
        + ncr * 36.0
        + nx * ncr * 6.0 * 15.0
        + ncr * (10.0 + 9.0 * 36.0 * 2.0)
        + (ncr * ncr - ncr) * 9.0 * (4.0 + 36.0 * 4.0)
        + ncr * ncr * (9.0 * (12.0 + 36.0 * 8.0) + 168.0);
    let rigid = ncr * 18.0 * (nm + nu) * 4.0 + nx * (nm + nu) * 4.0;
    // Per iteration: AMB, the section forces, one solve, δ = C Q (3 products per entry); per
    // refactoring I − E C (3 products per entry: C's columns are their mode group's) and the LU.
    let iteration = amb + ncr * 6.0 * (3.0 * (2.0 * nx + 2.0) + 1.0) + solve + ncr * 30.0;
    let refactor = ncr * ncr * 36.0 * 6.0 + factor;
    // A closure line: the node scan (2 products, then 4 per node), the move check; per root the
    // bracket's two cubics and end values (36) and 10 Illinois steps of 28; per refresh the
    // flexibility of the new open part (two look-ups, SI factors).
    let closure =
        2.0 + CLOSURE_NODES as f64 * 4.0 + 12.0 + br.roots * (36.0 + ROOT_STEPS as f64 * 28.0) + br.refreshes * (2.0 * lookup + nc);
    // Opening rates: per end inside the crack the closure gradient (96), the slope look-up and
    // its SI factors, the rank-one update (dC/dτ Q by groups 30, into the three mode-I columns
    // 54); the right-hand side; I − E C_eff (6 products per entry of a mode-I column, 3 in the
    // others); its LU and solve; δ̇ = C_eff Q̇.
    let end = 96.0 + lookup + nc + 3.0 + 84.0;
    let rates = ncr * br.ends * end
        + ncr * 6.0 * (12.0 + 12.0 * ncr + 1.0)
        + ncr * ncr * (18.0 * 11.0 + 18.0 * 5.0 + 36.0)
        + factor
        + solve
        + ncr * 72.0;
    let modal = amb + rotated + nm * (4.0 * nm + 4.0 * nu + 2.0 * nx + 81.0 * ncr);
    let outputs = nout * (2.0 * nm + 2.0 * nu + 2.0 * nx + 81.0 * ncr) + amb;
    let parts = [
        ("angle frame (unbalance, rotations, AMB rows, W, V)", 2.0 * angle),
        ("rigid inputs", 4.0 * rigid),
        ("local loop: AMB, section forces, I - E C, LU, openings", 4.0 * (it * iteration + br.refactors * refactor)),
        ("local loop: closure lines and flexibility", 4.0 * it * ncr * closure),
        ("table segments", br.segments * segment),
        ("opening rates", 4.0 * rates),
        ("AMB corrections and modal acceleration", 4.0 * modal),
        ("outputs, harmonics, RK4 update", outputs + (nout + nx) * HARMONICS as f64 * 4.0 + nm * 32.0),
    ];
    parts.iter().map(|&(name, f)| (name, f.round() as u64)).collect()
}

/// Floating-point operations of one RK4 step of a trajectory with the branches at the default
/// rig's measured frequencies ([`Branches::DEFAULT_RIG`]): the figure the benchmarks hold the
/// measured rate against.
pub fn flops_per_step(lay: &Layout) -> u64 {
    step_cost(lay, &Branches::DEFAULT_RIG).iter().map(|p| p.1).sum()
}

/// The same with every branch taken ([`Branches::worst`]): an upper bound.
pub fn flops_per_step_worst(lay: &Layout) -> u64 {
    step_cost(lay, &Branches::worst(lay)).iter().map(|p| p.1).sum()
}

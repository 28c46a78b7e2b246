//! C_crack of the open part from the depth tables: twin of `shaders/reduced/flex.wgsl`.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;
use crate::crack::table::POSITIONS;

/// (or its τ-derivative, `slope`) on the cell of τ: the one look-up behind [`crack_flexibility`]
/// and [`crack_flexibility_slope`].
#[allow(clippy::too_many_arguments)]
pub fn table_accumulate<T: Real>(
    lay: &Layout,
    sh: &[T],
    tc: &TrajCrack<T>,
    slots: &[u32; 4],
    tau: T,
    sign: T,
    slope: bool,
    acc: &mut [T; SYM],
) {
    let hth = T::of(std::f64::consts::PI / (POSITIONS - 1) as f64);
    let (one, two, three, four, six) = (T::ONE, T::of(2.0), T::of(3.0), T::of(4.0), T::of(6.0));
    let f = tau.floor();
    let mut k = if f < T::ZERO { 0 } else { f.to_f64() as usize };
    if k > POSITIONS - 2 {
        k = POSITIONS - 2;
    }
    let t = tau - T::of(k as f64);
    let t2 = t * t;
    let t3 = t2 * t;
    let (h00, h10, h01, h11) = if slope {
        (six * t2 - six * t, (three * t2 - four * t + one) * hth, six * t - six * t2, (three * t2 - two * t) * hth)
    } else {
        (two * t3 - three * t2 + one, (t3 - two * t2 + t) * hth, three * t2 - two * t3, (t3 - t2) * hth)
    };
    for q in 0..4 {
        let base = lay.o_tab as usize + slots[q] as usize * SLOT;
        let wq = tc.w[q] * sign;
        let g0 = base + k * SYM;
        let g1 = g0 + SYM;
        let d0 = base + POSITIONS * SYM + k * SYM;
        let d1 = d0 + SYM;
        for e in 0..SYM {
            acc[e] += wq * (h00 * sh[g0 + e] + h10 * sh[d0 + e] + h01 * sh[g1 + e] + h11 * sh[d1 + e]);
        }
    }
}

/// Dimensionless → SI, entry by entry (force–force, mixed, moment–moment factors).
pub fn to_si<T: Real>(tc: &TrajCrack<T>, acc: &mut [T; SYM]) {
    for i in 0..6 {
        for j in i..6 {
            let cat = (i >= 3) as usize + (j >= 3) as usize;
            acc[sym(i, j)] *= tc.si_factors[cat];
        }
    }
}

/// C_crack [SI, symmetric storage] of the open intervals from the depth tables (cubic Hermite
/// in θ, 4-point Lagrange across depth with the small-depth scaling folded into the weights).
pub fn crack_flexibility<T: Real>(lay: &Layout, sh: &[T], tc: &TrajCrack<T>, slots: &[u32; 4], n: u32, ends: &[T; 4]) -> [T; SYM] {
    let mut acc = [T::ZERO; SYM];
    for p in 0..n as usize {
        table_accumulate(lay, sh, tc, slots, ends[2 * p + 1], T::ONE, false, &mut acc);
        table_accumulate(lay, sh, tc, slots, ends[2 * p], -T::ONE, false, &mut acc);
    }
    to_si(tc, &mut acc);
    acc
}

/// dC_crack/dτ [SI per table unit] at table coordinate τ: the derivative of the Hermite
/// interpolant of the cumulative tables (what [`crack_flexibility`] differentiates to).
pub fn crack_flexibility_slope<T: Real>(lay: &Layout, sh: &[T], tc: &TrajCrack<T>, slots: &[u32; 4], tau: T) -> [T; SYM] {
    let mut acc = [T::ZERO; SYM];
    table_accumulate(lay, sh, tc, slots, tau, T::ONE, true, &mut acc);
    to_si(tc, &mut acc);
    acc
}

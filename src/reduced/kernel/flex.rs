//! C_crack of the open part from the depth tables: twin of `shaders/reduced/flex.wgsl`.
//!
//! A look-up at table coordinate τ is a cubic Hermite interpolant in θ on the cell of τ of the
//! depth-interpolated cumulative table G and its density w (4-point Lagrange across depth, the
//! small-depth scaling folded into the weights). The depth interpolation of a cell, its
//! [`table_segment`], is kept per crack and closure-line end in [`Segments`] and recomputed only
//! when the end leaves its cell (the ends move ~0.35° per half step on the default rig, a cell is
//! 1°): the values are the same whether kept or recomputed, only the cost differs.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;
use crate::crack::table::POSITIONS;

/// Floats of one table segment: G and w at both ends of a cell, [G_k, w_k, G_k+1, w_k+1] × the kept
/// entries of C ([`FLEX_ENTRIES`]).
pub const SEGMENT: usize = 4 * FLEX_ENTRIES;

/// The kept table segments: per crack and end slot (the four ends of `State::open`), the
/// segment of the cell the end was last looked up in. Local to one `advance` call (recomputed
/// at its start): nothing of it is state.
#[derive(Debug, Clone, Copy)]
pub struct Segments<T> {
    /// The segments.
    pub vals: [[[T; SEGMENT]; 4]; MAX_CRACKS],
    /// Their cells + 1 (0: none kept).
    pub cell: [[u32; 4]; MAX_CRACKS],
}

impl<T: Real> Segments<T> {
    /// None kept.
    pub fn empty() -> Self {
        Segments { vals: [[[T::ZERO; SEGMENT]; 4]; MAX_CRACKS], cell: [[0; 4]; MAX_CRACKS] }
    }
}

/// The cell k of table coordinate τ (clamped to the table, 0…POSITIONS − 2).
pub fn table_cell<T: Real>(tau: T) -> usize {
    let f = tau.floor();
    let k = if f < T::ZERO { 0 } else { f.to_f64() as usize };
    k.min(POSITIONS - 2)
}

/// The depth-interpolated segment of cell k: each of G_k, w_k, G_k+1, w_k+1 is Σ_q w_q × the
/// table of depth slot q.
pub fn table_segment<T: Real>(lay: &Layout, sh: &[T], tc: &TrajCrack<T>, slots: &[u32; 4], k: usize) -> [T; SEGMENT] {
    let mut seg = [T::ZERO; SEGMENT];
    for q in 0..4 {
        let base = lay.o_tab as usize + slots[q] as usize * SLOT;
        let n = FLEX_ENTRIES;
        let at = [base + k * n, base + POSITIONS * n + k * n, base + (k + 1) * n, base + POSITIONS * n + (k + 1) * n];
        for p in 0..4 {
            for e in 0..FLEX_ENTRIES {
                seg[p * FLEX_ENTRIES + e] += tc.w[q] * sh[at[p] + e];
            }
        }
    }
    seg
}

/// Keep the segment of the cell of τ for crack `c`'s end slot `x` (computed only when τ left the
/// kept one's cell).
#[allow(clippy::too_many_arguments)]
pub fn keep_segment<T: Real>(
    lay: &Layout,
    sh: &[T],
    tc: &TrajCrack<T>,
    slots: &[u32; 4],
    seg: &mut Segments<T>,
    c: usize,
    x: usize,
    tau: T,
) {
    let k = table_cell(tau);
    if seg.cell[c][x] != k as u32 + 1 {
        seg.vals[c][x] = table_segment(lay, sh, tc, slots, k);
        seg.cell[c][x] = k as u32 + 1;
    }
}

/// Add `sign` × the Hermite interpolant at τ of the kept segment of crack `c`'s end slot `x`, or
/// its τ-derivative (`slope`), to `acc`.
#[allow(clippy::too_many_arguments)]
pub fn segment_accumulate<T: Real>(seg: &Segments<T>, c: usize, x: usize, tau: T, sign: T, slope: bool, acc: &mut [T; FLEX_ENTRIES]) {
    let hth = T::of(std::f64::consts::PI / (POSITIONS - 1) as f64);
    let (one, two, three, four, six) = (T::ONE, T::of(2.0), T::of(3.0), T::of(4.0), T::of(6.0));
    let t = tau - T::of(table_cell(tau) as f64);
    let t2 = t * t;
    let t3 = t2 * t;
    let (h00, h10, h01, h11) = if slope {
        (six * t2 - six * t, (three * t2 - four * t + one) * hth, six * t - six * t2, (three * t2 - two * t) * hth)
    } else {
        (two * t3 - three * t2 + one, (t3 - two * t2 + t) * hth, three * t2 - two * t3, (t3 - t2) * hth)
    };
    let (a, b, cc, d) = (sign * h00, sign * h10, sign * h01, sign * h11);
    let v = &seg.vals[c][x];
    let n = FLEX_ENTRIES;
    for e in 0..n {
        acc[e] += a * v[e] + b * v[n + e] + cc * v[2 * n + e] + d * v[3 * n + e];
    }
}

/// Dimensionless → SI, entry by entry (force–force, mixed, moment–moment factors).
pub fn to_si<T: Real>(tc: &TrajCrack<T>, acc: &mut [T; FLEX_ENTRIES]) {
    for g in 0..2 {
        for a in 0..3 {
            for b in a..3 {
                let (i, j) = (group_member(g, a), group_member(g, b));
                let cat = (i >= 3) as usize + (j >= 3) as usize;
                acc[flex_entry(i, j)] *= tc.si_factors[cat];
            }
        }
    }
}

/// C_crack [SI, kept entries] of crack `c`'s open intervals `ends` (n of them): G(end) −
/// G(start) per interval.
#[allow(clippy::too_many_arguments)]
pub fn crack_flexibility<T: Real>(
    lay: &Layout,
    sh: &[T],
    tc: &TrajCrack<T>,
    slots: &[u32; 4],
    seg: &mut Segments<T>,
    c: usize,
    n: u32,
    ends: &[T; 4],
) -> [T; FLEX_ENTRIES] {
    let mut acc = [T::ZERO; FLEX_ENTRIES];
    for p in 0..n as usize {
        for (x, sign) in [(2 * p + 1, T::ONE), (2 * p, -T::ONE)] {
            keep_segment(lay, sh, tc, slots, seg, c, x, ends[x]);
            segment_accumulate(seg, c, x, ends[x], sign, false, &mut acc);
        }
    }
    to_si(tc, &mut acc);
    acc
}

/// dC_crack/dτ [SI per table unit] at crack `c`'s end `x`, τ: the derivative of the Hermite
/// interpolant of the cumulative tables (what [`crack_flexibility`] differentiates to).
#[allow(clippy::too_many_arguments)]
pub fn crack_flexibility_slope<T: Real>(
    lay: &Layout,
    sh: &[T],
    tc: &TrajCrack<T>,
    slots: &[u32; 4],
    seg: &mut Segments<T>,
    c: usize,
    x: usize,
    tau: T,
) -> [T; FLEX_ENTRIES] {
    let mut acc = [T::ZERO; FLEX_ENTRIES];
    keep_segment(lay, sh, tc, slots, seg, c, x, tau);
    segment_accumulate(seg, c, x, tau, T::ONE, true, &mut acc);
    to_si(tc, &mut acc);
    acc
}

//! Small dense algebra: LU with partial pivoting of the crack compatibility system (n ≤ 12, row
//! stride 12): twin of `shaders/reduced/linalg.wgsl`.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;

/// LU factorization with partial pivoting of A (n ≤ 12, row stride 12) in place, U's diagonal
/// kept as its reciprocals (one division per column instead of one per entry of L, and none in
/// [`lu_solve`]); false when singular.
pub fn lu_factor<T: Real>(a: &mut [T; 144], piv: &mut [usize; 12], n: usize) -> bool {
    for col in 0..n {
        let mut p = col;
        let mut best = a[col * 12 + col].abs();
        for r in col + 1..n {
            let v = a[r * 12 + col].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > T::ZERO) {
            return false;
        }
        piv[col] = p;
        if p != col {
            for c in 0..n {
                a.swap(col * 12 + c, p * 12 + c);
            }
        }
        let inv = T::ONE / a[col * 12 + col];
        a[col * 12 + col] = inv;
        for r in col + 1..n {
            let f = a[r * 12 + col] * inv;
            a[r * 12 + col] = f;
            for c in col + 1..n {
                let v = a[col * 12 + c];
                a[r * 12 + c] -= f * v;
            }
        }
    }
    true
}

/// Solve with the factors of [`lu_factor`], in place: every row swap first (the factors are of
/// P A, P the product of all swaps, since `lu_factor` swaps whole rows), then L and U. (Until
/// 2026-12-17 each swap was interleaved with the elimination of its column, which is wrong as soon
/// as a pivot is taken below the diagonal after the first column: the deep-crack cases with 17
/// modes came out 30 % off, docs/REDUCED.md §6.)
pub fn lu_solve<T: Real>(a: &[T; 144], piv: &[usize; 12], b: &mut [T; 12], n: usize) {
    for col in 0..n {
        b.swap(col, piv[col]);
    }
    for col in 0..n {
        let v = b[col];
        for r in col + 1..n {
            b[r] -= a[r * 12 + col] * v;
        }
    }
    for r in (0..n).rev() {
        let mut x = b[r];
        for c in r + 1..n {
            x -= a[r * 12 + c] * b[c];
        }
        b[r] = x * a[r * 12 + r];
    }
}

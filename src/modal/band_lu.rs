//! LU factorization with partial pivoting of a complex matrix whose non-zeros lie within a band,
//! for the shifted solves of inverse iteration: (K + σC + σ²M) is banded (FE numbering, half
//! bandwidth 7–11 within a DOF block) but indefinite and nearly singular by design, so it needs
//! pivoting. As LAPACK's `zgbtrf`: pivots are searched among the `hb` rows below the diagonal, and
//! the rows of U then reach `2 hb` past the diagonal. The work is O(n hb²) instead of O(n³), which
//! is what makes `modes` on fine meshes (hundreds of elements) take seconds, not minutes. Storage
//! stays dense (n² complex numbers; 64 MB at 2000 DOFs per block).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// LU factors P A = L U of a banded matrix.
#[derive(Debug, Clone)]
pub struct BandLu {
    lu: DMatrix<Complex64>,
    piv: Vec<usize>,
    hb: usize,
}

/// Largest |i − j| of a non-zero entry.
pub fn half_bandwidth(a: &DMatrix<Complex64>) -> usize {
    let mut hb = 0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, j)] != Complex64::new(0.0, 0.0) {
                hb = hb.max(i.abs_diff(j));
            }
        }
    }
    hb
}

impl BandLu {
    /// Factor `a` (square, half-bandwidth `hb`). Returns `None` for an exactly singular pivot
    /// column or non-finite entries.
    pub fn new(mut a: DMatrix<Complex64>, hb: usize) -> Option<Self> {
        let n = a.nrows();
        let mut piv = vec![0; n];
        for k in 0..n {
            let last_row = (k + hb).min(n - 1);
            let last_col = (k + 2 * hb).min(n - 1);
            let p = (k..=last_row).max_by(|&i, &j| a[(i, k)].norm().total_cmp(&a[(j, k)].norm()))?;
            piv[k] = p;
            let d = a[(p, k)];
            if !(d.norm().is_finite() && d.norm() > 0.0) {
                return None;
            }
            if p != k {
                for j in k..=last_col {
                    a.swap((k, j), (p, j));
                }
            }
            for i in k + 1..=last_row {
                let l = a[(i, k)] / d;
                a[(i, k)] = l;
                if l != Complex64::new(0.0, 0.0) {
                    for j in k + 1..=last_col {
                        let u = a[(k, j)];
                        a[(i, j)] -= l * u;
                    }
                }
            }
        }
        Some(BandLu { lu: a, piv, hb })
    }

    /// Solve A x = b.
    pub fn solve(&self, b: &DVector<Complex64>) -> DVector<Complex64> {
        let n = self.lu.nrows();
        let mut x = b.clone();
        for k in 0..n {
            x.swap_rows(k, self.piv[k]);
            let xk = x[k];
            for i in k + 1..=(k + self.hb).min(n - 1) {
                x[i] -= self.lu[(i, k)] * xk;
            }
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for j in i + 1..=(i + 2 * self.hb).min(n - 1) {
                s -= self.lu[(i, j)] * x[j];
            }
            x[i] = s / self.lu[(i, i)];
        }
        x
    }
}

//! Banded matrices and their LU factorization without pivoting.
//!
//! The FE DOF numbering makes every system matrix banded with half-bandwidth 11 (an element couples
//! DOFs 6e … 6e + 11). The time integrator's effective matrix M/(βh²) + (1 + α)(K + γ/(βh) C) is
//! dominated by its symmetric positive definite part (the skew gyroscopic and circulatory parts are
//! orders of magnitude smaller), so LU without pivoting is stable; a zero or non-finite pivot is
//! reported as an error instead of being divided by.
#![allow(clippy::needless_range_loop)] // band index arithmetic reads clearer with explicit ranges

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Dot product with four independent accumulators (breaks the add latency chain; the summation
/// order is fixed, so results are deterministic).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
    let mut k = 0;
    while k + 4 <= n {
        s0 += a[k] * b[k];
        s1 += a[k + 1] * b[k + 1];
        s2 += a[k + 2] * b[k + 2];
        s3 += a[k + 3] * b[k + 3];
        k += 4;
    }
    while k < n {
        s0 += a[k] * b[k];
        k += 1;
    }
    (s0 + s1) + (s2 + s3)
}

/// A square banded matrix stored by rows: `data[i * w + (j + hb - i)]` holds A[i, j] for
/// |i − j| ≤ hb, w = 2 hb + 1.
#[derive(Debug, Clone)]
pub struct Banded {
    /// Order n.
    pub n: usize,
    /// Half-bandwidth.
    pub hb: usize,
    data: Vec<f64>,
}

impl Banded {
    /// Extract the band of a dense matrix; errors if an entry outside the band is non-zero.
    pub fn from_dense(a: &DMatrix<f64>, hb: usize) -> Result<Self> {
        let n = a.nrows();
        let w = 2 * hb + 1;
        let mut data = vec![0.0; n * w];
        for i in 0..n {
            for j in 0..n {
                let v = a[(i, j)];
                if i.abs_diff(j) <= hb {
                    data[i * w + (j + hb - i)] = v;
                } else if v != 0.0 {
                    return Err(Error::Numerical(format!("matrix entry ({i}, {j}) lies outside the half-bandwidth {hb}")));
                }
            }
        }
        Ok(Banded { n, hb, data })
    }

    /// Half-bandwidth of a dense matrix (largest |i − j| of a non-zero entry).
    pub fn bandwidth(a: &DMatrix<f64>) -> usize {
        let mut hb = 0;
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                if a[(i, j)] != 0.0 {
                    hb = hb.max(i.abs_diff(j));
                }
            }
        }
        hb
    }

    /// y = A x.
    pub fn mul(&self, x: &DVector<f64>) -> DVector<f64> {
        let mut y = DVector::zeros(self.n);
        self.mul_add(x.as_slice(), y.as_mut_slice(), 1.0);
        y
    }

    /// y += s A x (row-slice loops that the compiler vectorizes).
    pub fn mul_add(&self, x: &[f64], y: &mut [f64], s: f64) {
        let (n, hb) = (self.n, self.hb);
        let w = 2 * hb + 1;
        for (i, yi) in y.iter_mut().enumerate().take(n) {
            let lo = i.saturating_sub(hb);
            let hi = (i + hb).min(n - 1);
            let row = &self.data[i * w + (lo + hb - i)..=i * w + (hi + hb - i)];
            let acc = dot(row, &x[lo..=hi]);
            *yi += s * acc;
        }
    }

    /// LU factorization (Doolittle, no pivoting), in place in a copy.
    pub fn lu(&self) -> Result<BandedLu> {
        let (n, hb) = (self.n, self.hb);
        let w = 2 * hb + 1;
        let mut d = self.data.clone();
        for k in 0..n {
            let piv = d[k * w + hb];
            if !(piv.is_finite() && piv != 0.0) {
                return Err(Error::Numerical(format!("zero or non-finite pivot {piv} at row {k} of the banded LU")));
            }
            let iend = (k + hb).min(n - 1);
            for i in k + 1..=iend {
                let lik = d[i * w + (k + hb - i)] / piv;
                d[i * w + (k + hb - i)] = lik;
                if lik != 0.0 {
                    for j in k + 1..=iend {
                        d[i * w + (j + hb - i)] -= lik * d[k * w + (j + hb - k)];
                    }
                }
            }
        }
        Ok(BandedLu { n, hb, data: d })
    }
}

/// LU factors of a banded matrix (unit lower L and upper U in the band).
#[derive(Debug, Clone)]
pub struct BandedLu {
    n: usize,
    hb: usize,
    data: Vec<f64>,
}

impl BandedLu {
    /// Solve A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let (n, hb) = (self.n, self.hb);
        let w = 2 * hb + 1;
        for i in 0..n {
            let lo = i.saturating_sub(hb);
            let row = &self.data[i * w + (lo + hb - i)..i * w + hb];
            let s = dot(row, &b[lo..i]);
            b[i] -= s;
        }
        for i in (0..n).rev() {
            let hi = (i + hb).min(n - 1);
            let row = &self.data[i * w + hb + 1..=i * w + (hi + hb - i)];
            let s = dot(row, &b[i + 1..=hi]);
            b[i] = (b[i] - s) / self.data[i * w + hb];
        }
    }

    /// Solve A x = b.
    pub fn solve(&self, b: &DVector<f64>) -> DVector<f64> {
        let mut x = b.clone();
        self.solve_in_place(x.as_mut_slice());
        x
    }
}

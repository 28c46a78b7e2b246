//! Undamped natural frequencies and mode shapes: K φ = ω² M φ, symmetric K and M.

use super::blocks::{blocks, sub};
use super::{classify, ModeKind};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use num_complex::Complex64;

/// One undamped mode (serialized without its shape).
#[derive(Debug, Clone, serde::Serialize)]
pub struct UndampedMode {
    /// Natural angular frequency ω [rad/s] (0 for a rigid-body mode).
    #[serde(rename = "omega_rad_s")]
    pub omega: f64,
    /// Natural frequency ω/2π [Hz].
    pub frequency_hz: f64,
    /// Dominant motion.
    pub kind: ModeKind,
    /// A rigid-body mode (ω = 0 to rounding: K φ = 0), e.g. the axial or torsional drift of a rotor
    /// without an axial or torsional support.
    pub rigid_body: bool,
    /// Mass-normalized shape (φᵀ M φ = 1), all DOFs.
    #[serde(skip)]
    pub shape: DVector<f64>,
}

/// A refined eigenvalue is a rigid-body mode (exactly 0) when it is below this many units of its
/// own rounding level ε·|φ|ᵀ|K||φ| / φᵀMφ: the computed λ of a mode with K φ = 0 is of that
/// order, while an elastic mode is many orders above it.
const RIGID_ULPS: f64 = 1e3;

/// Refine an eigenpair of K φ = λ M φ by inverse iteration with fixed shift σ0 and return
/// (σ0 + 1/μ, φ): for y = (K − σ0 M)⁻¹ M φ ≈ φ / (λ − σ0), μ = φᵀ M y / φᵀ M φ.
fn refine(k: &DMatrix<f64>, m: &DMatrix<f64>, sigma0: f64, phi0: &DVector<f64>) -> (f64, DVector<f64>) {
    let mut sigma = sigma0;
    let mut phi = phi0.clone();
    for _stage in 0..2 {
        let lu = (k - m * sigma).lu();
        let mut est = sigma;
        for _ in 0..3 {
            let mphi = m * &phi;
            let Some(y) = lu.solve(&mphi) else { return (sigma, phi) };
            let mu = phi.dot(&(m * &y)) / phi.dot(&mphi);
            if !mu.is_finite() || mu == 0.0 {
                return (sigma, phi);
            }
            est = sigma + 1.0 / mu;
            phi = &y / y.norm();
        }
        sigma = est;
    }
    let norm = phi.dot(&(m * &phi)).sqrt();
    (sigma, phi / norm)
}

/// The lowest `count` eigenpairs of the symmetric problem K φ = λ M φ from a dense symmetric
/// eigensolver on the Jacobi-scaled, Cholesky-reduced matrix L⁻¹ K̃ L⁻ᵀ (K̃ = D K D, M̃ = D M D,
/// D = diag(M)^(−1/2), M̃ = L Lᵀ): eigenvalues ascending and the mass-normalized vectors as columns.
/// Unrefined: accurate to about ε·λ_max absolutely.
pub(super) fn scaled_symmetric_eigen(m: &DMatrix<f64>, k: &DMatrix<f64>, count: usize) -> Result<(Vec<f64>, DMatrix<f64>)> {
    let n = m.nrows();
    let d = DVector::from_fn(n, |i, _| 1.0 / m[(i, i)].sqrt());
    let ms = DMatrix::from_fn(n, n, |i, j| m[(i, j)] * d[i] * d[j]);
    let ks = DMatrix::from_fn(n, n, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]) * d[i] * d[j]);
    let l = ms.cholesky().ok_or_else(|| Error::Numerical("mass matrix is not positive definite".into()))?.l();
    let x = l.solve_lower_triangular(&ks).ok_or_else(|| Error::Numerical("singular mass factor".into()))?;
    let a = l.solve_lower_triangular(&x.transpose()).ok_or_else(|| Error::Numerical("singular mass factor".into()))?;
    let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    order.truncate(count.min(n));
    let y = DMatrix::from_fn(n, order.len(), |i, j| eig.eigenvectors[(i, order[j])]);
    let xs = l.transpose().solve_upper_triangular(&y).ok_or_else(|| Error::Numerical("singular mass factor".into()))?;
    let phi = DMatrix::from_fn(n, order.len(), |i, j| xs[(i, j)] * d[i]);
    Ok((order.iter().map(|&i| eig.eigenvalues[i]).collect(), phi))
}

/// The lowest `count` undamped modes of (M, K), sorted by frequency.
pub fn undamped_modes(m: &DMatrix<f64>, k: &DMatrix<f64>, count: usize) -> Result<Vec<UndampedMode>> {
    undamped_modes_constrained(m, k, &[], count)
}

/// As [`undamped_modes`] with the global DOFs in `fixed` held at zero (Dirichlet conditions);
/// shapes keep the full DOF layout, with zeros at the fixed DOFs.
pub fn undamped_modes_constrained(m: &DMatrix<f64>, k: &DMatrix<f64>, fixed: &[usize], count: usize) -> Result<Vec<UndampedMode>> {
    let n = m.nrows();
    let mut modes = Vec::new();
    let all = blocks(&[m, k]);
    for idx in all.into_iter().map(|b| b.into_iter().filter(|i| !fixed.contains(i)).collect::<Vec<_>>()).filter(|b| !b.is_empty()) {
        let (mb, kb) = (sub(m, &idx), sub(k, &idx));
        let (lams, phis) = scaled_symmetric_eigen(&mb, &kb, count)?;
        for (j0, &lam) in lams.iter().enumerate() {
            let (lam, phi_b) = refine(&kb, &mb, lam, &phis.column(j0).into_owned());
            let abs_quad: f64 =
                (0..idx.len()).map(|i| (0..idx.len()).map(|j| kb[(i, j)].abs() * phi_b[j].abs()).sum::<f64>() * phi_b[i].abs()).sum();
            let rigid_body = lam.abs() <= RIGID_ULPS * f64::EPSILON * abs_quad;
            let lam = if rigid_body { 0.0 } else { lam };
            let mut shape = DVector::zeros(n);
            for (j, &g) in idx.iter().enumerate() {
                shape[g] = phi_b[j];
            }
            let cshape: Vec<Complex64> = shape.iter().map(|&v| Complex64::new(v, 0.0)).collect();
            let (kind, _) = classify(m, &cshape);
            let omega = lam.max(0.0).sqrt();
            modes.push(UndampedMode { omega, frequency_hz: omega / (2.0 * std::f64::consts::PI), kind, rigid_body, shape });
        }
    }
    modes.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    modes.truncate(count);
    Ok(modes)
}

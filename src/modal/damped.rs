//! Damped complex modes of M q̈ + C q̇ + K q = 0 (C and K need not be symmetric: gyroscopic and
//! circulatory terms, AMB damping). Eigenvalues λ = −ζ ω_n ± i ω_n sqrt(1 − ζ²). The rigid-body
//! modes of a free rotor (λ = 0, not oscillatory) are not in the list; the modal report names them.

use super::blocks::{blocks, sub};
use super::{classify, ModeKind};
use crate::error::{Error, Result};
use crate::model::assembly::LinearSystem;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// One damped mode (eigenvalue in the upper half plane). Serialized as it appears in the `modes`
/// JSON: the eigenvalue as `eigenvalue_re` [1/s] and `eigenvalue_im` [rad/s], the shape omitted.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DampedMode {
    /// Eigenvalue λ [1/s].
    #[serde(flatten, serialize_with = "eigenvalue_parts")]
    pub eigenvalue: Complex64,
    /// Damped natural frequency Im λ / 2π [Hz].
    pub frequency_hz: f64,
    /// Undamped-equivalent natural frequency |λ| / 2π [Hz].
    pub natural_frequency_hz: f64,
    /// Damping ratio −Re λ / |λ| [-] (negative: unstable).
    pub damping_ratio: f64,
    /// Dominant motion (forward/backward whirl for lateral modes that whirl).
    pub kind: ModeKind,
    /// Whirl ratio in [−1, 1], see [`super::classify`].
    #[serde(rename = "whirl_ratio")]
    pub whirl: f64,
    /// Complex displacement shape, all DOFs, unit Euclidean norm, largest entry real.
    #[serde(skip)]
    pub shape: Vec<Complex64>,
}

fn eigenvalue_parts<S: serde::Serializer>(l: &Complex64, s: S) -> std::result::Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(2))?;
    m.serialize_entry("eigenvalue_re", &l.re)?;
    m.serialize_entry("eigenvalue_im", &l.im)?;
    m.end()
}

impl DampedMode {
    fn new(m: &DMatrix<f64>, lambda: Complex64, shape: Vec<Complex64>) -> Self {
        let (kind, whirl) = classify(m, &shape);
        let two_pi = 2.0 * std::f64::consts::PI;
        DampedMode {
            eigenvalue: lambda,
            frequency_hz: lambda.im / two_pi,
            natural_frequency_hz: lambda.norm() / two_pi,
            damping_ratio: -lambda.re / lambda.norm(),
            kind,
            whirl,
            shape,
        }
    }
}

type CMat = DMatrix<Complex64>;

fn cplx(m: &DMatrix<f64>) -> CMat {
    m.map(|v| Complex64::new(v, 0.0))
}

/// Refine an eigenpair of the quadratic problem (λ²M + λC + K) x = 0 by inverse iteration on its
/// first-order form z = (x, λx) with a fixed shift σ: (A − σI) z_new = z_old is solved through
/// (K + σC + σ²M) x_new = −M w₂ − (C + σM) w₁, v_new = w₁ + σ x_new. The eigenvalue is
/// σ + 1/μ with μ = z_oldᴴ z_new / z_oldᴴ z_old. Two shift stages, three iterations each.
pub fn refine(sys: &LinearSystem, lambda0: Complex64, x0: &DVector<Complex64>) -> (Complex64, DVector<Complex64>) {
    let (m, c, k) = (cplx(&sys.m), cplx(&sys.c), cplx(&sys.k));
    let mut sigma = lambda0;
    let mut x = x0.clone();
    let mut v = x0 * lambda0;
    for _stage in 0..2 {
        let p = &k + &c * sigma + &m * (sigma * sigma);
        let lu = p.lu();
        let cm = &c + &m * sigma;
        let mut est = sigma;
        for _ in 0..3 {
            let rhs = -(&m * &v) - &cm * &x;
            let Some(xn) = lu.solve(&rhs) else { return (sigma, x) };
            let vn = &x + &xn * sigma;
            let num = x.dotc(&xn) + v.dotc(&vn);
            let den = x.dotc(&x) + v.dotc(&v);
            let mu = num / den;
            if !(mu.re.is_finite() && mu.im.is_finite()) || mu.norm() == 0.0 {
                return (sigma, x);
            }
            est = sigma + Complex64::new(1.0, 0.0) / mu;
            let nrm = (xn.norm_squared() + vn.norm_squared()).sqrt();
            x = xn / Complex64::new(nrm, 0.0);
            v = vn / Complex64::new(nrm, 0.0);
        }
        sigma = est;
    }
    (sigma, x)
}

/// Normalize a shape: unit norm, largest entry real positive.
fn normalize(x: &DVector<Complex64>) -> Vec<Complex64> {
    let imax = x.iter().enumerate().max_by(|a, b| a.1.norm().total_cmp(&b.1.norm())).map(|p| p.0).unwrap_or(0);
    let ph = x[imax] / x[imax].norm();
    let nrm = x.norm();
    x.iter().map(|v| v / ph / nrm).collect()
}

/// Approximate eigenvalues (Im ≥ 0) of one block from a modal reduction: the lowest `n_basis`
/// undamped modes of (M, sym K) span the space, and the reduced first-order problem, whose spectrum
/// is limited to those modes, is solved densely. A full-order state matrix would have eigenvalue
/// condition numbers of order ω_max/|λ| for the low modes (1e7 and more for fine meshes); the
/// reduced one stays well conditioned. The guesses are then refined on the full problem.
/// `rigid` (block rows of the rigid-body modes, mass-normalized; no columns for a supported
/// block) is deflated: the modes along it are dropped from the basis and the rest made
/// mass-orthogonal to it. A rigid-body mode is a double eigenvalue 0 without an eigenvector pair
/// (a Jordan block), which the dense solver would turn into a spurious pair ±√(ε λ_max) i.
fn block_guesses(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>, rigid: &DMatrix<f64>, n_basis: usize) -> Result<Vec<Complex64>> {
    let (_, phi) = super::undamped::scaled_symmetric_eigen(m, k, n_basis + rigid.ncols())?;
    let phi = if rigid.ncols() == 0 {
        phi
    } else {
        let along = rigid.transpose() * m * &phi;
        let cols: Vec<usize> = (0..phi.ncols()).filter(|&j| along.column(j).amax() < 0.5).collect();
        let elastic = DMatrix::from_fn(phi.nrows(), cols.len(), |i, j| phi[(i, cols[j])]);
        &elastic - rigid * (rigid.transpose() * m * &elastic)
    };
    let nb = phi.ncols();
    let (mr, cr, kr) = (phi.transpose() * m * &phi, phi.transpose() * c * &phi, phi.transpose() * k * &phi);
    let chol = mr.cholesky().ok_or_else(|| Error::Numerical("reduced mass matrix is not positive definite".into()))?;
    let mk = chol.solve(&kr);
    let mc = chol.solve(&cr);
    let alpha = kr.diagonal().amax().abs().sqrt().max(1e-300);
    let mut s = DMatrix::zeros(2 * nb, 2 * nb);
    for i in 0..nb {
        s[(i, nb + i)] = alpha;
        for j in 0..nb {
            s[(nb + i, j)] = -mk[(i, j)] / alpha;
            s[(nb + i, nb + j)] = -mc[(i, j)];
        }
    }
    Ok(s.complex_eigenvalues().iter().copied().filter(|l| l.im > 0.0).collect())
}

/// The lowest `count` oscillatory damped modes (Im λ > 0), lowest by natural frequency |λ|, sorted
/// by damped frequency. Overdamped (real) eigenvalues are not listed; the highest FE modes, which
/// material damping η_V·K_SH makes nearly critically damped (ζ ≈ η_V ω / 2), fall out by |λ|.
pub fn damped_modes(sys: &LinearSystem, count: usize) -> Result<Vec<DampedMode>> {
    let n = sys.m.nrows();
    let mut out = Vec::new();
    for idx in blocks(&[&sys.m, &sys.c, &sys.k]) {
        let (mb, cb, kb) = (sub(&sys.m, &idx), sub(&sys.c, &idx), sub(&sys.k, &idx));
        let rows = DMatrix::from_fn(idx.len(), sys.rigid.ncols(), |i, j| sys.rigid[(idx[i], j)]);
        let in_block: Vec<usize> = (0..rows.ncols()).filter(|&j| rows.column(j).amax() > 0.0).collect();
        let rb = DMatrix::from_fn(idx.len(), in_block.len(), |i, j| rows[(i, in_block[j])]);
        let mut ev = block_guesses(&mb, &cb, &kb, &rb, 3 * count + 20)?;
        ev.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        let bsys = LinearSystem { m: mb, c: cb, k: kb, rigid: rb };
        for (j, lam0) in ev.into_iter().take(count).enumerate() {
            // Deterministic, generic start vector.
            let x0 = DVector::from_fn(idx.len(), |i, _| Complex64::new(1.0 + 0.37 * ((i * 7 + j) % 11) as f64, 0.1 * (i % 5) as f64));
            let (lam, xb) = refine(&bsys, lam0, &x0);
            // Keep the refined value only if it stayed near the eigenvalue it started from (the
            // guesses carry the truncation error of the reduced basis, well below 5 %).
            let lam = if (lam - lam0).norm() <= 0.05 * lam0.norm() { lam } else { lam0 };
            let mut x = DVector::zeros(n);
            for (i, &g) in idx.iter().enumerate() {
                x[g] = xb[i];
            }
            out.push(DampedMode::new(&sys.m, lam, normalize(&x)));
        }
    }
    out.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
    out.truncate(count);
    out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(out)
}

/// Follow one mode to a new system (e.g. another speed) from a known eigenpair, without a dense
/// eigensolve: inverse iteration shifted at the old eigenvalue.
pub fn track(sys: &LinearSystem, mode: &DampedMode) -> DampedMode {
    let x0 = DVector::from_vec(mode.shape.clone());
    let (lam, x) = refine(sys, mode.eigenvalue, &x0);
    DampedMode::new(&sys.m, lam, normalize(&x))
}

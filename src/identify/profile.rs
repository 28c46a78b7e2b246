//! The unbalance profiling of `identify`'s search: a healthy rotor's 1X is linear in each disc's
//! complex eccentricity u = e e^{iβ} (a time shift of the unbalance force turns the response's
//! phase by β), so X_1X(u + Δu) ≈ X_1X(u) + Σ_d H_d Δu_d with H_d the healthy model's response to
//! a unit u at disc d. A candidate is run once; the Δu that best fits the 1X residual is then
//! solved in closed form and its χ² is the candidate's score ([`Problem::score`]). The local
//! stage fits u with the rest.

use super::fit::{chi2, refine, residuals, residuals_and_gains, Fit};
use super::forward::{Candidate, Forward, Prediction};
use super::measured::Measured;
use super::prior::Prior;
use crate::error::Result;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Unbalance of the sensitivity runs [m] (the response is linear in it: any size works that
/// keeps the journals far from their clearance).
pub const U_REF: f64 = 1e-5;

/// The linearized unbalance sensitivity: each disc's 1X response per unit complex u, every
/// speed and channel.
pub struct Sensitivity {
    /// H[s][c][d]: the 1X at speed s, channel c per unit u at disc d [channel unit / m].
    h: Vec<Vec<Vec<Complex64>>>,
}

/// Rounds of the unbalance profiling: each a linear solve for Δu at the channels' current
/// gains, then the gains profiled anew on the moved 1X (one round is exact when no gain is
/// fitted; the gains move by a few percent, so three leave Δu converged to well below its σ).
const PROFILE_ROUNDS: usize = 3;

impl Sensitivity {
    /// From the healthy runs: `p0` with no unbalance, `pd[d]` with u_d = [`U_REF`].
    pub fn new(p0: &Prediction, pd: &[Prediction]) -> Self {
        let h = (0..p0.len())
            .map(|s| (0..p0[s].len()).map(|c| pd.iter().map(|p| (p[s][c][1] - p0[s][c][1]) / U_REF).collect()).collect())
            .collect();
        Sensitivity { h }
    }

    /// The Δu (per disc) that best fits `m` when the 1X of prediction `p` moves by Σ_d H_d Δu_d,
    /// the channels' gains profiled out ([`PROFILE_ROUNDS`]), and the χ² left.
    pub fn profile(&self, m: &Measured, p: &Prediction) -> (Vec<Complex64>, f64) {
        let nd = self.h.first().and_then(|s| s.first()).map_or(0, Vec::len);
        let mut du = vec![Complex64::new(0.0, 0.0); nd];
        let mut q = p.clone();
        for _ in 0..PROFILE_ROUNDS {
            let (r, g) = residuals_and_gains(m, &q);
            // r + B δ over the 1X rows, B = g H / σ: Re δ multiplies it, Im δ multiplies i g H / σ.
            let mut b = DMatrix::zeros(r.len(), 2 * nd);
            let mut row = 0;
            for (s, sp) in m.speeds.iter().enumerate() {
                for (c, ch) in sp.channels.iter().enumerate() {
                    for (d, h) in self.h[s][c].iter().enumerate() {
                        let w = h * g[s][c] / ch.sigma[1];
                        b[(row, 2 * d)] = w.re;
                        b[(row + 1, 2 * d)] = w.im;
                        b[(row, 2 * d + 1)] = -w.im;
                        b[(row + 1, 2 * d + 1)] = w.re;
                    }
                    row += 2 * (super::measured::ORDERS - 1);
                }
            }
            let a = b.transpose() * &b;
            let rhs = -(b.transpose() * DVector::from_column_slice(&r));
            let Some(step) = a.cholesky().map(|c| c.solve(&rhs)) else { break };
            for (d, u) in du.iter_mut().enumerate() {
                let dd = Complex64::new(step[2 * d], step[2 * d + 1]);
                *u += dd;
                for (s, qs) in q.iter_mut().enumerate() {
                    for (c, qc) in qs.iter_mut().enumerate() {
                        qc[1] += self.h[s][c][d] * dd;
                    }
                }
            }
        }
        (du, chi2(&residuals(m, &q)))
    }
}

/// A candidate run once and scored with its unbalance profiled out.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The candidate, its unbalance moved by the profiled Δu.
    pub candidate: Candidate,
    /// The profiled χ².
    pub chi2: f64,
}

/// `c` with its unbalance set to `u + du` per disc, each clamped to the prior's eccentricity bound.
pub fn with_unbalance(mut c: Candidate, u: &[Complex64], du: &[Complex64], prior: &Prior) -> Candidate {
    c.unbalance = u.iter().zip(du).map(|(a, b)| prior.clamp_eccentricity(a + b)).collect();
    c
}

/// What every run of the search is scored against: the forward model, the measurement, the
/// unbalance sensitivity and the prior.
pub struct Problem<'a> {
    /// The forward model (the ensemble engine).
    pub fw: &'a Forward<'a>,
    /// The measured harmonics.
    pub m: &'a Measured,
    /// The healthy model's unbalance sensitivity.
    pub sens: &'a Sensitivity,
    /// The prior searched.
    pub prior: &'a Prior,
}

impl Problem<'_> {
    /// Score candidates: run them, profile the unbalance; sorted best first, and the count that
    /// diverged or touched down.
    pub fn score(&self, cands: Vec<Candidate>) -> Result<(Vec<Scored>, usize)> {
        let preds = self.fw.evaluate(&cands)?;
        Ok(ranked(self.score_runs(cands, &preds)))
    }

    /// Score candidates already run (`preds[i]` is `cands[i]`'s, `None` where it failed): each
    /// unbalance profiled, in the candidates' order (`None` where the run failed).
    pub fn score_runs(&self, cands: Vec<Candidate>, preds: &[Option<Prediction>]) -> Vec<Option<Scored>> {
        cands
            .into_iter()
            .zip(preds)
            .map(|(c, p)| {
                p.as_ref().map(|p| {
                    let (du, x2) = self.sens.profile(self.m, p);
                    let u = c.unbalance.clone();
                    Scored { candidate: with_unbalance(c, &u, &du, self.prior), chi2: x2 }
                })
            })
            .collect()
    }

    /// Refine `start` in its continuous parameters, its elements kept ([`refine`]).
    pub fn refine(&self, start: &Candidate, max_iter: usize) -> Result<Option<Fit>> {
        refine(self.fw, self.m, self.prior, start, max_iter)
    }
}

/// The scored runs best first, and the count that failed.
pub fn ranked(runs: Vec<Option<Scored>>) -> (Vec<Scored>, usize) {
    let failed = runs.iter().filter(|r| r.is_none()).count();
    let mut out: Vec<Scored> = runs.into_iter().flatten().collect();
    out.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    (out, failed)
}

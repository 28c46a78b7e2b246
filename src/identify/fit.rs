//! The misfit and the local fit of `identify`: noise-weighted residuals of the complex harmonics,
//! a Levenberg–Marquardt refinement of a candidate's continuous parameters (depths, angles,
//! unbalance, the AMB gain scales where the prior fits them) with finite-difference Jacobians run as one batch of trajectories, and the
//! Gauss–Newton covariance at the optimum.
//!
//! Misfit (`docs/IDENTIFY.md` § "Misfit"): r = (Re, Im)(g X_model − X_measured)/σ for every
//! channel, order 1…8 and speed, with g the channel's sensor gain (one per record, or one per
//! channel shared by the records: `Gains`; profiled out in closed form against its prior
//! N(1, s²), whose term (g − 1)/s joins r; g = 1 when s = 0); χ² = Σ r². With
//! independent Gaussian noise of the stated σ, χ² at the truth is χ²-distributed with as many
//! degrees of freedom as data.

use super::forward::{Candidate, Forward, Prediction};
use super::measured::{Channel, Gains, Measured, ORDERS};
use super::prior::Prior;
use crate::error::Result;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// The gain g of one channel that best explains its measured harmonics by g × the model's, with
/// its prior N(1, s²) (s = `gain_std`, the sensor's calibration error): it minimizes
/// Σ_k |g P_k − X_k|²/σ_k² + (g − 1)²/s² over the fitted orders, in closed form. 1 when the
/// gain is known (s = 0).
pub fn channel_gain(c: &Channel, p: &[Complex64; ORDERS]) -> f64 {
    joint_gain(c.gain_std, [(c, p)])
}

/// The gain g shared by records of one channel (`(channel, prediction)` per record, prior std
/// `s`): it minimizes Σ_records Σ_k |g P_k − X_k|²/σ_k² + (g − 1)²/s², in closed form; 1 when
/// s = 0.
fn joint_gain<'a>(s: f64, records: impl IntoIterator<Item = (&'a Channel, &'a [Complex64; ORDERS])>) -> f64 {
    if s <= 0.0 {
        return 1.0;
    }
    let w = 1.0 / (s * s);
    let (mut num, mut den) = (w, w);
    for (c, p) in records {
        for ((p, x), s) in p.iter().zip(&c.harmonics).zip(&c.sigma).take(ORDERS).skip(1) {
            num += (p.conj() * x).re / (s * s);
            den += p.norm_sqr() / (s * s);
        }
    }
    num / den
}

/// The profiled gain of every channel per speed, `[s][c]`: each record's own
/// ([`channel_gain`]), or with [`Gains::Shared`] one per column over the records that hold it.
pub fn gains(m: &Measured, p: &Prediction) -> Vec<Vec<f64>> {
    let per_record =
        || m.speeds.iter().zip(p).map(|(s, ps)| s.channels.iter().zip(ps).map(|(c, pc)| channel_gain(c, pc)).collect()).collect();
    if m.gains == Gains::PerRecord {
        return per_record();
    }
    let index = m.column_index();
    let shared: Vec<f64> = m
        .column_firsts()
        .iter()
        .enumerate()
        .map(|(i, &(fs, fc))| {
            let records: Vec<(&Channel, &[Complex64; ORDERS])> = m
                .speeds
                .iter()
                .zip(p)
                .zip(&index)
                .flat_map(|((s, ps), row)| s.channels.iter().zip(ps).zip(row).filter(|(_, &j)| j == i).map(|(x, _)| x))
                .collect();
            joint_gain(m.speeds[fs].channels[fc].gain_std, records)
        })
        .collect();
    index.iter().map(|row| row.iter().map(|&i| shared[i]).collect()).collect()
}

/// The weighted residuals of a prediction, the channels' gains profiled out: first
/// (Re, Im)(g P_k − X_k)/σ_k per speed, channel and order 1…8 ([`Measured::data_count`] of
/// them), then (g − 1)/s per fitted gain ([`Measured::gain_priors`]: its prior).
pub fn residuals(m: &Measured, p: &Prediction) -> Vec<f64> {
    residuals_and_gains(m, p).0
}

/// [`residuals`], and the profiled gain of every channel per speed ([`gains`]).
pub fn residuals_and_gains(m: &Measured, p: &Prediction) -> (Vec<f64>, Vec<Vec<f64>>) {
    let g = gains(m, p);
    let mut r = Vec::with_capacity(m.residual_count());
    for ((s, ps), gs) in m.speeds.iter().zip(p).zip(&g) {
        for ((c, pc), &g) in s.channels.iter().zip(ps).zip(gs) {
            for ((p, x), s) in pc.iter().zip(&c.harmonics).zip(&c.sigma).take(ORDERS).skip(1) {
                let d = p * g - x;
                r.push(d.re / s);
                r.push(d.im / s);
            }
        }
    }
    for (s, c) in m.gain_priors() {
        r.push((g[s][c] - 1.0) / m.speeds[s].channels[c].gain_std);
    }
    (r, g)
}

/// χ² of residuals.
pub fn chi2(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// The continuous parameters of a candidate, scaled to order one: per crack a/D / 0.01 and its
/// angle / 0.05 rad, per disc Re u and Im u / 1e-7 m, then each fitted AMB gain scale / 0.01
/// (the scales set the finite-difference steps: [`STEP`] of each).
#[derive(Debug, Clone)]
pub struct Packing {
    /// Cracks.
    pub cracks: usize,
    /// Discs.
    pub discs: usize,
    /// The gain scales fitted ([`Prior::fitted_scales`]: indices into `prior::SCALE_NAMES`).
    pub scales: Vec<usize>,
}

/// Scale of a/D, of a crack angle [rad], of an unbalance component [m] and of a gain scale [-].
pub const SCALES: [f64; 4] = [0.01, 0.05, 1e-7, 0.01];

/// Finite-difference step in scaled units: 0.002 in a/D, 0.6° in angle, 5e-8 m of unbalance,
/// 0.2 % of a gain; large against the runs' steady-state tolerance (1e-5 of peak-to-peak), small
/// against the curvature of the response in depth.
pub const STEP: f64 = 0.2;

impl Packing {
    /// The parameters of `c` under `prior`.
    pub fn new(c: &Candidate, prior: &Prior) -> Self {
        Packing { cracks: c.cracks.len(), discs: c.unbalance.len(), scales: prior.fitted_scales() }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        2 * self.cracks + 2 * self.discs + self.scales.len()
    }

    /// True when there is none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of the first gain scale's parameter.
    pub fn first_scale(&self) -> usize {
        2 * self.cracks + 2 * self.discs
    }

    /// The scale of parameter j.
    pub fn scale(&self, j: usize) -> f64 {
        if j < 2 * self.cracks {
            SCALES[j % 2]
        } else if j < self.first_scale() {
            SCALES[2]
        } else {
            SCALES[3]
        }
    }

    /// The upper bound of parameter j (unscaled), where it has one: an a/D's, a gain scale's.
    pub fn upper(&self, j: usize, prior: &Prior) -> Option<f64> {
        if j < 2 * self.cracks {
            j.is_multiple_of(2).then_some(prior.a_over_d[1])
        } else if j < self.first_scale() {
            None
        } else {
            Some(prior.scale_range(self.scales[j - self.first_scale()])[1])
        }
    }

    /// Scaled parameters of `c`.
    pub fn pack(&self, c: &Candidate) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.len());
        for g in &c.cracks {
            x.push(g.a_over_d / SCALES[0]);
            x.push(g.angle / SCALES[1]);
        }
        for u in &c.unbalance {
            x.push(u.re / SCALES[2]);
            x.push(u.im / SCALES[2]);
        }
        for &k in &self.scales {
            x.push(c.scales[k] / SCALES[3]);
        }
        x
    }

    /// `template` with the parameters `x` (a/D and gain scales clamped to the prior's ranges,
    /// unbalance to its largest eccentricity, angles wrapped to (−π, π]).
    pub fn unpack(&self, template: &Candidate, x: &[f64], prior: &Prior) -> Candidate {
        let mut c = template.clone();
        for (i, g) in c.cracks.iter_mut().enumerate() {
            g.a_over_d = (x[2 * i] * SCALES[0]).clamp(prior.a_over_d[0], prior.a_over_d[1]);
            g.angle = wrap(x[2 * i + 1] * SCALES[1]);
        }
        for (d, u) in c.unbalance.iter_mut().enumerate() {
            let j = 2 * self.cracks + 2 * d;
            let v = Complex64::new(x[j], x[j + 1]) * SCALES[2];
            *u = prior.clamp_eccentricity(v);
        }
        for (i, &k) in self.scales.iter().enumerate() {
            let [lo, hi] = prior.scale_range(k);
            c.scales[k] = (x[self.first_scale() + i] * SCALES[3]).clamp(lo, hi);
        }
        c
    }
}

/// An angle wrapped to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a - t * (a / t).round();
    if w <= -std::f64::consts::PI {
        w + t
    } else {
        w
    }
}

/// A refined candidate.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The candidate at the optimum.
    pub candidate: Candidate,
    /// Its prediction.
    pub prediction: Prediction,
    /// χ².
    pub chi2: f64,
    /// Covariance of the scaled parameters (Gauss–Newton, (JᵀJ)⁻¹ with the weighted Jacobian,
    /// scaled by χ²/dof where that exceeds 1), when JᵀJ is invertible.
    pub covariance: Option<DMatrix<f64>>,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
}

/// The weighted Jacobian at `x` (scaled parameters) of `template` with residuals `r0`, by
/// forward differences run as one batch.
fn jacobian(
    fw: &Forward,
    m: &Measured,
    prior: &Prior,
    pk: &Packing,
    template: &Candidate,
    x: &[f64],
    r0: &[f64],
) -> Result<Option<DMatrix<f64>>> {
    // Each parameter's step; an a/D or gain scale at its upper bound steps down, so the
    // difference is not clamped to zero.
    let steps: Vec<f64> =
        (0..pk.len()).map(|j| if pk.upper(j, prior).is_none_or(|hi| (x[j] + STEP) * pk.scale(j) <= hi) { STEP } else { -STEP }).collect();
    let cands: Vec<Candidate> = steps
        .iter()
        .enumerate()
        .map(|(j, h)| {
            let mut xj = x.to_vec();
            xj[j] += h;
            pk.unpack(template, &xj, prior)
        })
        .collect();
    let preds = fw.evaluate(&cands)?;
    let mut jm = DMatrix::zeros(r0.len(), pk.len());
    for (j, (p, h)) in preds.iter().zip(&steps).enumerate() {
        let Some(p) = p else { return Ok(None) };
        for (i, (a, b)) in residuals(m, p).iter().zip(r0).enumerate() {
            jm[(i, j)] = (a - b) / h;
        }
    }
    Ok(Some(jm))
}

/// The χ² decrease below which Levenberg–Marquardt stops: 0.1, against a χ² that changes by
/// (Δx/σ)² when a parameter moves by Δx (so a parameter is within 0.3 σ of the optimum).
pub const CONVERGED_CHI2: f64 = 0.1;

/// Covariance of the scaled parameters from the weighted Jacobian `j` at χ² `chi2`, with `data`
/// measured values (the gains' prior rows of `j` are not data: each pays for its gain).
pub fn covariance(j: &DMatrix<f64>, chi2: f64, data: usize) -> Option<DMatrix<f64>> {
    let dof = data.saturating_sub(j.ncols()).max(1) as f64;
    let a = j.transpose() * j;
    a.try_inverse().map(|c| c * (chi2 / dof).max(1.0))
}

/// Levenberg–Marquardt from `start` (its elements fixed), at most `max_iter` iterations: each
/// iteration one Jacobian batch and one batch of three damped steps (λ/10, λ, 10λ).
pub fn refine(fw: &Forward, m: &Measured, prior: &Prior, start: &Candidate, max_iter: usize) -> Result<Option<Fit>> {
    let pk = Packing::new(start, prior);
    let Some(Some(mut pred)) = fw.evaluate(std::slice::from_ref(start))?.pop() else { return Ok(None) };
    let mut x = pk.pack(start);
    let mut cand = start.clone();
    let mut r = residuals(m, &pred);
    let mut best = chi2(&r);
    let mut lambda = 1e-2;
    let mut iterations = 0;
    let mut last_j = None;
    for _ in 0..max_iter {
        let Some(j) = jacobian(fw, m, prior, &pk, &cand, &x, &r)? else { break };
        iterations += 1;
        let a = j.transpose() * &j;
        let g = j.transpose() * DVector::from_column_slice(&r);
        let trials: Vec<(f64, Vec<f64>)> = [0.1, 1.0, 10.0]
            .iter()
            .filter_map(|&f| {
                let l = lambda * f;
                let mut d = a.clone();
                for i in 0..pk.len() {
                    d[(i, i)] += l * a[(i, i)].max(1e-12);
                }
                let step = d.cholesky()?.solve(&(-&g));
                Some((l, x.iter().zip(step.iter()).map(|(a, b)| a + b).collect()))
            })
            .collect();
        let cands: Vec<Candidate> = trials.iter().map(|(_, xt)| pk.unpack(&cand, xt, prior)).collect();
        let preds = fw.evaluate(&cands)?;
        let mut accepted = None;
        for (((l, _), c), p) in trials.iter().zip(&cands).zip(preds) {
            if let Some(p) = p {
                let rt = residuals(m, &p);
                let ct = chi2(&rt);
                if ct < best && accepted.as_ref().is_none_or(|(_, _, _, _, b): &(f64, Candidate, Prediction, Vec<f64>, f64)| ct < *b) {
                    accepted = Some((*l, c.clone(), p, rt, ct));
                }
            }
        }
        last_j = Some(j);
        match accepted {
            Some((l, c, p, rt, ct)) => {
                let gain = best - ct;
                lambda = (l / 3.0).max(1e-6);
                x = pk.pack(&c);
                cand = c;
                pred = p;
                r = rt;
                best = ct;
                last_j = None;
                // A χ² change below 0.1 moves no parameter by more than a third of its σ.
                if gain < CONVERGED_CHI2 {
                    break;
                }
            }
            None => {
                lambda *= 100.0;
                if lambda > 1e4 {
                    break;
                }
            }
        }
    }
    let j = match last_j {
        Some(j) => Some(j),
        None => jacobian(fw, m, prior, &pk, &cand, &x, &r)?,
    };
    let covariance = j.as_ref().and_then(|j| covariance(j, best, m.data_count()));
    Ok(Some(Fit { candidate: cand, prediction: pred, chi2: best, covariance, iterations }))
}

/// The parameters a fit with `cracks` cracks, `discs` discs' unbalance and `scales` fitted AMB
/// gain scales is charged for: 3 per crack (element, a/D, angle; the element counted as one) +
/// 2 per disc (Re u, Im u) + 1 per gain scale.
pub fn parameters(cracks: usize, discs: usize, scales: usize) -> usize {
    3 * cracks + 2 * discs + scales
}

/// The Bayesian information criterion of such a fit to `data` measured values: χ² + k ln n, k its
/// [`parameters`].
pub fn bic(chi2: f64, cracks: usize, discs: usize, scales: usize, data: usize) -> f64 {
    chi2 + parameters(cracks, discs, scales) as f64 * (data as f64).ln()
}

/// How much worse in χ² than the best fit of its crack count a fit may be and still not be told
/// from it by the noise: the 95 % quantile of χ² with the count's continuous parameters (per
/// crack a/D and angle, per disc Re u and Im u, each fitted gain scale), the likelihood-ratio
/// region of the best fit.
pub fn noise_margin(cracks: usize, discs: usize, scales: usize) -> f64 {
    chi2_quantile(0.95, 2 * cracks + 2 * discs + scales)
}

/// The upper `p` quantile of the χ² distribution with `k` degrees of freedom (Wilson–Hilferty:
/// relative error below 1 % for k ≥ 3, and below 3 % at k = 1 for p = 0.95).
pub fn chi2_quantile(p: f64, k: usize) -> f64 {
    let k = k.max(1) as f64;
    let z = crate::draws::normal_quantile(p);
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::measured::Speed;
    use crate::identify::prior::{PriorSpec, ScaleSpec};

    #[test]
    fn a_fitted_gain_scale_packs_after_the_unbalance_and_stays_in_its_range() {
        // The P scale open in [0.9, 1.1], the D scale fixed at 0.95: one scale parameter, after
        // the two discs' four unbalance components; it starts at the middle, 1.0, unpacks
        // clamped to its range, and steps down at its upper bound.
        let rotor = crate::model::Rotor::default_rig();
        let spec = PriorSpec { p_scale: Some(ScaleSpec::Range([0.9, 1.1])), d_scale: Some(ScaleSpec::Fixed(0.95)), ..Default::default() };
        let prior = Prior::new(&spec, &rotor).unwrap();
        assert_eq!((prior.fitted_scales(), prior.scale_start()), (vec![0], [1.0, 0.95]));
        let c = Candidate::new(Vec::new(), vec![Complex64::new(1e-6, -2e-6); 2], &prior);
        let pk = Packing::new(&c, &prior);
        assert_eq!((pk.len(), pk.first_scale()), (5, 4));
        let mut x = pk.pack(&c);
        assert!((x[4] - 100.0).abs() < 1e-12 && pk.unpack(&c, &x, &prior).scales == c.scales, "{x:?}");
        x[4] = 1.3 / SCALES[3];
        let far = pk.unpack(&c, &x, &prior);
        assert_eq!(far.scales, [1.1, 0.95]);
        assert_eq!(pk.upper(4, &prior), Some(1.1));
        assert_eq!(pk.upper(0, &prior), None, "an unbalance component has no bound");
    }

    #[test]
    fn a_shared_gain_is_the_weighted_least_squares_one() {
        // One channel at two speeds, measured exactly g_s × the model's P (P = 1 + i in every
        // order, σ = 0.01, prior σ s = 0.02): per record the gain is (w + g_s S)/(w + S), with
        // w = 1/s², S = Σ_k |P_k|²/σ² = 8 × 2 / 1e-4; shared, (w + g_1 S + g_2 S)/(w + 2S), the
        // closed forms of the two least-squares problems.
        let p = [Complex64::new(1.0, 1.0); ORDERS];
        let rec = |w: f64, g: f64| Speed {
            speed_rad_s: w,
            channels: vec![Channel {
                column: "amb0_y".into(),
                harmonics: p.iter().map(|x| x * g).collect(),
                sigma: vec![0.01; ORDERS],
                gain_std: 0.02,
            }],
        };
        let mut m = Measured {
            speeds: vec![rec(100.0, 1.03), rec(250.0, 0.99)],
            source: "test".into(),
            noise_added: false,
            left_out: Vec::new(),
            gains: Gains::PerRecord,
            clean_only: Vec::new(),
        };
        let pred: Prediction = vec![vec![p]; 2];
        let (w, s) = (1.0 / 0.02f64.powi(2), 8.0 * 2.0 / 1e-4);
        let g = gains(&m, &pred);
        assert!((g[0][0] - (w + 1.03 * s) / (w + s)).abs() < 1e-12 && (g[1][0] - (w + 0.99 * s) / (w + s)).abs() < 1e-12, "{g:?}");
        m.gains = Gains::Shared;
        let g = gains(&m, &pred);
        let joint = (w + 1.03 * s + 0.99 * s) / (w + 2.0 * s);
        assert!((g[0][0] - joint).abs() < 1e-12 && g[1][0] == g[0][0], "{g:?} against {joint}");
        // The residuals: 2 × 8 per record, and one prior term for the one shared gain.
        let (r, _) = residuals_and_gains(&m, &pred);
        assert_eq!(r.len(), 2 * 16 + 1);
        assert!((r[32] - (joint - 1.0) / 0.02).abs() < 1e-12);
    }
}

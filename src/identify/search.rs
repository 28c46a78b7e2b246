//! The search of `identify`: the healthy fit, a global stage per crack count (Owen-scrambled
//! Sobol' candidates over the prior, each scored with the disc unbalance profiled out), a local
//! stage (Levenberg–Marquardt from the best distinct element sets, then a scan of every
//! crack over the other elements, refined where it fits better), and the choice between 0, 1 and 2 cracks by the Bayesian information criterion.
//!
//! Unbalance profiling: a healthy rotor's 1X is linear in each disc's complex eccentricity
//! u = e e^{iβ} (a time shift of the unbalance force turns the response's phase by β), so
//! X_1X(u + Δu) ≈ X_1X(u) + Σ_d H_d Δu_d with H_d the healthy model's response to a unit u at
//! disc d. A candidate is run once; the Δu that best fits the 1X residual is then solved in
//! closed form and its χ² is the candidate's score. The local stage fits u with the rest.

use super::fit::{chi2, refine, residuals, residuals_and_gains, Fit};
use super::forward::{Candidate, CrackGuess, Forward, Prediction};
use super::measured::Measured;
use super::prior::Prior;
use crate::error::{Error, Result};
use crate::sweep::sample::{Design, Method};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use std::f64::consts::TAU;
use std::time::Instant;

/// Search settings.
#[derive(Debug, Clone)]
pub struct Options {
    /// Global candidates over all crack counts (split 1 : 2 between one and two cracks).
    pub budget: usize,
    /// Seed of the Sobol' scrambling.
    pub seed: u64,
    /// Distinct element sets refined per crack count.
    pub starts: usize,
    /// Levenberg–Marquardt iterations per refinement.
    pub max_iter: usize,
    /// Configurations to test besides the search (`--hypotheses`): each refined in its
    /// continuous parameters from where it is given, its elements kept.
    pub hypotheses: Vec<Candidate>,
}

/// Unbalance of the sensitivity runs [m] (the response is linear in it: any size works that
/// keeps the journals far from their clearance).
const U_REF: f64 = 1e-5;

/// The linearized unbalance sensitivity: each disc's 1X response per unit complex u, every
/// speed and channel.
pub struct Sensitivity {
    /// H[s][c][d]: the 1X at speed s, channel c per unit u at disc d [channel unit / m].
    h: Vec<Vec<Vec<Complex64>>>,
}

/// One-crack fits that seed the two-crack starts (`second_crack`), best first.
const ONE_CRACK_SEEDS: usize = 2;

/// Rounds of the unbalance profiling: each a linear solve for Δu at the channels' current
/// gains, then the gains profiled anew on the moved 1X (one round is exact when no gain is
/// fitted; the gains move by a few percent, so three leave Δu converged to well below its σ).
const PROFILE_ROUNDS: usize = 3;

impl Sensitivity {
    /// From the healthy runs: `p0` with no unbalance, `pd[d]` with u_d = [`U_REF`].
    fn new(p0: &Prediction, pd: &[Prediction]) -> Self {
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

/// A scored global candidate.
#[derive(Debug, Clone)]
struct Scored {
    candidate: Candidate,
    chi2: f64,
}

/// What one crack count gave.
#[derive(Debug, Clone)]
pub struct Class {
    /// Crack count.
    pub cracks: usize,
    /// Global candidates run.
    pub global: usize,
    /// Global candidates that diverged or touched down (scored as no fit).
    pub failed: usize,
    /// Best profiled χ² of the global stage.
    pub global_best_chi2: f64,
    /// The refined candidates, best first.
    pub fits: Vec<Fit>,
}

/// The search's outcome.
#[derive(Debug, Clone)]
pub struct Search {
    /// Per crack count considered.
    pub classes: Vec<Class>,
    /// The refined hypotheses, in the order given (`None`: a run diverged).
    pub hypotheses: Vec<Option<Fit>>,
    /// Wall time of the healthy fit and sensitivity [s].
    pub healthy_s: f64,
    /// Wall time of the global stage [s].
    pub global_s: f64,
    /// Wall time of the local stage [s].
    pub local_s: f64,
}

fn with_unbalance(mut c: Candidate, u: &[Complex64], du: &[Complex64], prior: &Prior) -> Candidate {
    c.unbalance = u.iter().zip(du).map(|(a, b)| prior.clamp_eccentricity(a + b)).collect();
    c
}

/// The Sobol' candidates of one crack count (`count` of them), unbalance `u`.
fn design(prior: &Prior, cracks: usize, count: usize, seed: u64, u: &[Complex64]) -> Vec<Candidate> {
    let d = Design::new(Method::Sobol, seed.wrapping_add(cracks as u64), count as u32, 3 * cracks);
    let ne = prior.element_count();
    let a = prior.a_over_d;
    (0..count as u32)
        .map(|i| {
            let mut gs: Vec<CrackGuess> = Vec::new();
            let mut taken: Vec<usize> = Vec::new();
            for k in 0..cracks {
                // The k-th crack's element among those not taken yet.
                let free = ne - taken.len();
                let mut slot = ((d.unit(i, 3 * k) * free as f64) as usize).min(free - 1);
                let mut e = prior.elements[0];
                loop {
                    if !taken.contains(&e) {
                        if slot == 0 {
                            break;
                        }
                        slot -= 1;
                    }
                    e += 1;
                }
                taken.push(e);
                gs.push(CrackGuess {
                    element: e,
                    a_over_d: a[0] + (a[1] - a[0]) * d.unit(i, 3 * k + 1),
                    angle: super::fit::wrap(TAU * d.unit(i, 3 * k + 2)),
                });
            }
            gs.sort_by_key(|g| g.element);
            Candidate { cracks: gs, unbalance: u.to_vec() }
        })
        .collect()
}

/// Score candidates: run them, profile the unbalance; sorted best first.
fn score(fw: &Forward, m: &Measured, sens: &Sensitivity, prior: &Prior, cands: Vec<Candidate>) -> Result<(Vec<Scored>, usize)> {
    let preds = fw.evaluate(&cands)?;
    let mut failed = 0;
    let mut out = Vec::new();
    for (c, p) in cands.into_iter().zip(preds) {
        match p {
            Some(p) => {
                let (du, x2) = sens.profile(m, &p);
                let u = c.unbalance.clone();
                out.push(Scored { candidate: with_unbalance(c, &u, &du, prior), chi2: x2 });
            }
            None => failed += 1,
        }
    }
    out.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    Ok((out, failed))
}

/// The best candidate per distinct element set, at most `n`.
fn distinct(scored: &[Scored], n: usize) -> Vec<Candidate> {
    let mut seen: Vec<Vec<usize>> = Vec::new();
    let mut out = Vec::new();
    for s in scored {
        let key: Vec<usize> = s.candidate.cracks.iter().map(|g| g.element).collect();
        if !seen.contains(&key) {
            seen.push(key);
            out.push(s.candidate.clone());
            if out.len() == n {
                break;
            }
        }
    }
    out
}

/// The element scan around a refined candidate: each crack in turn moved to every other free
/// element of the prior, at its depth scaled by 0.6, 1 and 1.6 (a crack farther from the
/// bending moment's peak needs more depth for the same harmonics), the other cracks kept.
fn scan(c: &Candidate, prior: &Prior) -> Vec<Candidate> {
    let mut out = Vec::new();
    for i in 0..c.cracks.len() {
        for e in prior.elements[0]..=prior.elements[1] {
            if c.cracks.iter().any(|g| g.element == e) {
                continue;
            }
            for f in [0.6, 1.0, 1.6] {
                let mut v = c.clone();
                v.cracks[i].element = e;
                v.cracks[i].a_over_d = (c.cracks[i].a_over_d * f).clamp(prior.a_over_d[0], prior.a_over_d[1]);
                v.cracks.sort_by_key(|g| g.element);
                out.push(v);
            }
        }
    }
    out
}

/// Refine the best fit's neighbourhood in the elements: scan ([`scan`]), refine the best
/// `o.starts` element sets of the scan not refined yet (the scan's depth grid is coarse, so a
/// set that scores worse than the best may still refine better), and repeat while that improves
/// the best (at most `rounds` times).
fn improve_elements(
    fw: &Forward,
    m: &Measured,
    sens: &Sensitivity,
    prior: &Prior,
    fits: &mut Vec<Fit>,
    o: &Options,
    rounds: usize,
) -> Result<()> {
    for _ in 0..rounds {
        fits.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
        let Some(best) = fits.first().cloned() else { return Ok(()) };
        let (near, _) = score(fw, m, sens, prior, scan(&best.candidate, prior))?;
        let fresh: Vec<Scored> = near.into_iter().filter(|c| !fits.iter().any(|f| same_elements(&f.candidate, &c.candidate))).collect();
        let mut improved = false;
        for start in distinct(&fresh, o.starts) {
            if let Some(f) = refine(fw, m, prior, &start, o.max_iter)? {
                improved |= f.chi2 < best.chi2;
                fits.push(f);
            }
        }
        if !improved {
            break;
        }
    }
    fits.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    Ok(())
}

/// True when two candidates have their cracks in the same elements.
fn same_elements(a: &Candidate, b: &Candidate) -> bool {
    a.cracks.iter().map(|g| g.element).eq(b.cracks.iter().map(|g| g.element))
}

/// Two-crack starts from a one-crack fit `c1`: a second crack in every other element of the
/// prior, at a/D 0.1, 0.2 and 0.3 (clamped to the prior), its angle the first's plus 0°, 90°,
/// 180° and 270°.
fn second_crack(c1: &Candidate, prior: &Prior) -> Vec<Candidate> {
    let mut out = Vec::new();
    let g0 = &c1.cracks[0];
    for e in prior.elements[0]..=prior.elements[1] {
        if e == g0.element {
            continue;
        }
        for a in [0.1, 0.2, 0.3] {
            for da in [0.0, 0.5, 1.0, 1.5].map(|f| f * std::f64::consts::PI) {
                let mut v = c1.clone();
                let a_over_d = f64::clamp(a, prior.a_over_d[0], prior.a_over_d[1]);
                v.cracks.push(CrackGuess { element: e, a_over_d, angle: super::fit::wrap(g0.angle + da) });
                v.cracks.sort_by_key(|g| g.element);
                out.push(v);
            }
        }
    }
    out
}

/// Run the search on `measured` within `prior`.
pub fn search(fw: &Forward, m: &Measured, prior: &Prior, nd: usize, o: &Options) -> Result<Search> {
    let t0 = Instant::now();
    // The healthy runs: no unbalance, then a unit unbalance at each disc.
    let mut runs = vec![Candidate { cracks: Vec::new(), unbalance: vec![Complex64::new(0.0, 0.0); nd] }];
    for d in 0..nd {
        let mut c = runs[0].clone();
        c.unbalance[d] = Complex64::new(U_REF, 0.0);
        runs.push(c);
    }
    let preds = fw.evaluate(&runs)?;
    let preds: Vec<Prediction> = preds.into_iter().collect::<Option<Vec<_>>>().ok_or_else(|| {
        Error::Numerical("the healthy model diverged at the measured speed: nothing to compare the measurement with".into())
    })?;
    let sens = Sensitivity::new(&preds[0], &preds[1..]);
    let (u_hat, _) = sens.profile(m, &preds[0]);
    let zero = vec![Complex64::new(0.0, 0.0); nd];
    let healthy = with_unbalance(runs[0].clone(), &zero, &u_hat, prior);
    let mut classes = Vec::new();
    if prior.cracks.contains(&0) {
        let fits = refine(fw, m, prior, &healthy, o.max_iter)?.into_iter().collect();
        classes.push(Class { cracks: 0, global: 0, failed: 0, global_best_chi2: f64::NAN, fits });
    }
    let healthy_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let counts: Vec<usize> = prior.cracks.iter().copied().filter(|&c| c > 0).collect();
    let weight: usize = counts.iter().sum();
    let mut scored = Vec::new();
    for &n in &counts {
        let count = (o.budget * n / weight.max(1)).max(1);
        let (s, failed) = score(fw, m, &sens, prior, design(prior, n, count, o.seed, &u_hat))?;
        scored.push((n, count, failed, s));
    }
    let global_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let mut one_crack: Vec<Candidate> = Vec::new();
    for (n, count, failed, s) in scored {
        let mut starts = distinct(&s, o.starts);
        if n == 2 {
            // A second crack added to each of the best [`ONE_CRACK_SEEDS`] one-crack fits (in
            // distinct elements), anywhere: cracks that are small against the shaft add their
            // harmonics nearly linearly, so a good single crack is often one of the two; but the
            // best single crack may stand in for both from beside them (two cracks four elements
            // apart fitted best by one crack five elements beyond the deeper, with the next best
            // between them). Twice as many of these starts are refined per seed as from the
            // global design.
            for c1 in &one_crack {
                let (added, _) = score(fw, m, &sens, prior, second_crack(c1, prior))?;
                for c in distinct(&added, 2 * o.starts) {
                    if !starts.iter().any(|x| same_elements(x, &c)) {
                        starts.push(c);
                    }
                }
            }
        }
        let mut fits: Vec<Fit> = Vec::new();
        for start in starts {
            fits.extend(refine(fw, m, prior, &start, o.max_iter)?);
        }
        improve_elements(fw, m, &sens, prior, &mut fits, o, 3)?;
        if n == 1 {
            one_crack = fits.iter().take(ONE_CRACK_SEEDS).map(|f| f.candidate.clone()).collect();
        }
        let global_best_chi2 = s.first().map_or(f64::INFINITY, |x| x.chi2);
        classes.push(Class { cracks: n, global: count, failed, global_best_chi2, fits });
    }
    let mut hypotheses = Vec::new();
    for h in &o.hypotheses {
        let start = with_unbalance(h.clone(), &zero, &u_hat, prior);
        hypotheses.push(refine(fw, m, prior, &start, o.max_iter)?);
    }
    Ok(Search { classes, hypotheses, healthy_s, global_s, local_s: t2.elapsed().as_secs_f64() })
}

//! The search of `identify`: the healthy fit, a global stage per crack count (Owen-scrambled
//! Sobol' candidates over the prior, each scored with the disc unbalance profiled out), a local
//! stage (Levenberg–Marquardt from the best distinct element sets, then the best fit's crack
//! angles turned half a turn and a scan of every crack over the other elements, each refined
//! where it fits better: [`super::scan`], [`super::family`]; for two cracks only where the
//! refined starts beat one crack by half a crack's BIC penalty: [`worth_scanning`]), and the choice between 0, 1 and 2
//! cracks by the Bayesian information criterion. Every global and scan candidate is scored with the disc
//! unbalance profiled out ([`super::profile`]).

use super::family::{run_families, strength, Reference};
use super::fit::{bic, chi2, noise_margin, residuals, Fit};
use super::forward::{Candidate, CrackGuess, Forward, Prediction};
use super::measured::Measured;
use super::prior::Prior;
use super::profile::{ranked, with_unbalance, Problem, Scored, Sensitivity, U_REF};
use super::scan::{scan, second_crack};
use crate::draws::{Design, Method};
use crate::error::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::{PI, TAU};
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
    /// Run the half turns and element scans in every crack class, even one whose refined
    /// starts leave it needing more than half a crack's BIC penalty from them ([`worth_scanning`]).
    pub exhaustive: bool,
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
    /// Runs of the local stage's scans, half turns and two-crack starts that diverged or
    /// touched down (left out of the ranking; refinements count their own failures as no step).
    pub scan_failed: usize,
    /// Best profiled χ² of the global stage.
    pub global_best_chi2: f64,
    /// Best χ² of the refined starts, before the half turns and the element scans
    /// (`improve_elements`): what those then gained (NaN where no start refined).
    pub starts_best_chi2: f64,
    /// Trajectories of the class's local stage (its starts, refinements, turns and scans).
    pub local_runs: u64,
    /// Whether the half turns and element scans ran ([`worth_scanning`]).
    pub scanned: bool,
    /// The refined candidates, best first.
    pub fits: Vec<Fit>,
    /// The element scans' runs within the noise of the best fit that no refined fit within the
    /// noise shares its elements with ([`valley`]), best first: run as scored, not refined.
    pub valley: Vec<Scored>,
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
            Candidate::new(gs, u.to_vec(), prior)
        })
        .collect()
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

/// Refine the best fit's neighbourhood: first the cracks' angles of the fits within the noise
/// of the best turned half a turn ([`turn_within_noise`]), then the best fit's elements:
/// scan ([`scan`]), refine the best `o.starts` element sets of the scan not refined yet (a scan
/// run is not refined in its angle or unbalance, so a set that scores worse than the best may
/// still refine better), and repeat while that moves the best to a start not scanned yet (other
/// elements, or an angle [`SAME_ANGLE`] or more away; at most `rounds` times). The runs that
/// failed. Why a new start and not any lower χ²: a refinement that ends in the best's own
/// valley, a little lower, has the same scan; scanning it again cost a round of about a
/// thousand runs for nothing.
/// Every scan run scored joins `seen` ([`valley`] reads it).
fn improve_elements(pb: &Problem, fits: &mut Vec<Fit>, seen: &mut Vec<Scored>, o: &Options, rounds: usize) -> Result<usize> {
    let mut turned: Vec<Candidate> = Vec::new();
    let mut scanned: Vec<Candidate> = Vec::new();
    let mut failed = 0;
    for _ in 0..rounds {
        fits.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
        failed += turn_within_noise(pb, &mut turned, fits, o)?;
        let Some(best) = fits.first().cloned() else { return Ok(failed) };
        if scanned.iter().any(|s| same_start(s, &best.candidate)) {
            break;
        }
        scanned.push(best.candidate.clone());
        let refs = references(pb, &best)?;
        failed += refs.iter().filter(|r| r.is_none()).count();
        let (near, f) = run_families(pb, &scan(&best.candidate, pb.prior), &refs, 2 * o.starts)?;
        failed += f;
        seen.extend(near.iter().cloned());
        let fresh: Vec<Scored> = near.into_iter().filter(|c| !fits.iter().any(|f| same_elements(&f.candidate, &c.candidate))).collect();
        let mut moved = false;
        for start in distinct(&fresh, o.starts) {
            if let Some(f) = pb.refine(&start, o.max_iter)? {
                moved |= f.chi2 < best.chi2;
                fits.push(f);
            }
        }
        if !moved {
            break;
        }
    }
    fits.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    Ok(failed)
}

/// The references the scan around `best` is matched against ([`Reference`]): per crack, `best`
/// without it, run once (`None` where that run failed), and the crack's signature strength in
/// `best`.
fn references(pb: &Problem, best: &Fit) -> Result<Vec<Option<Reference>>> {
    let without: Vec<Candidate> = (0..best.candidate.cracks.len())
        .map(|i| {
            let mut c = best.candidate.clone();
            c.cracks.remove(i);
            c
        })
        .collect();
    let preds = pb.fw.evaluate(&without)?;
    Ok(preds.into_iter().map(|p| p.map(|w| Reference { strength: strength(pb.m, &best.prediction, &w), without: w })).collect())
}

/// Turn half a turn the cracks of the fits in `fits` (best first) within the noise of the best
/// ([`noise_margin`]), each turned fit replacing its original where it refines better; `fits`
/// is left sorted, best first. Every fit's variants ([`half_turns`]) not in `turned` (the
/// starts already turned or refined) run as one batch; then per fit, in the fits' order, the
/// fit joins `turned` and its best-scoring variant not in `turned` is its turn, and joins it. The best's turn is refined always; the others' are refined where they
/// score within the noise of the best before refinement, the best 2 × `o.starts` of them (the
/// bound on the cost: a two-crack class at one speed holds tens of fits within the noise; how
/// often a variant scored outside the noise would refine into it is not measured).
/// The runs of the batch that failed. Why the others and not the best only: the fits within the noise are as
/// good as the best, so any may be the truth half a turn off (the study's crack beside MB1 at
/// two speeds: the scan reached its element and depth at −139°, half a turn from the truth's
/// 45°, behind a fit on the overhang that the truth beats). Why one batch: one crack has one
/// variant, and a batch of one trajectory keeps all cores but one idle.
fn turn_within_noise(pb: &Problem, turned: &mut Vec<Candidate>, fits: &mut [Fit], o: &Options) -> Result<usize> {
    let Some(best) = fits.first() else { return Ok(0) };
    let limit = best.chi2 + noise_margin(best.candidate.cracks.len(), best.candidate.unbalance.len(), pb.prior.fitted_scales().len());
    let near: Vec<usize> = (0..fits.len()).filter(|&i| fits[i].chi2 <= limit).collect();
    // Every variant not turned before this call, run at once (a superset of what the choices
    // below take: they also skip the starts this call adds to `turned`).
    let mut owner: Vec<usize> = Vec::new();
    let mut runs: Vec<Candidate> = Vec::new();
    for &i in &near {
        for v in half_turns(&fits[i].candidate).into_iter().filter(|v| !turned.iter().any(|t| same_start(t, v))) {
            owner.push(i);
            runs.push(v);
        }
    }
    let preds = pb.fw.evaluate(&runs)?;
    let scored = pb.score_runs(runs, &preds);
    let failed = scored.iter().filter(|s| s.is_none()).count();
    let scored: Vec<(usize, Scored)> = owner.into_iter().zip(scored).filter_map(|(i, s)| Some((i, s?))).collect();
    let mut own: Option<Scored> = None;
    let mut others: Vec<(usize, Scored)> = Vec::new();
    // Per fit in order: the fit joins `turned`, then its best variant not in `turned` is its turn.
    for &i in &near {
        let c = &fits[i].candidate;
        if !turned.iter().any(|t| same_start(t, c)) {
            turned.push(c.clone());
        }
        let pick = scored
            .iter()
            .filter(|(j, s)| *j == i && !turned.iter().any(|t| same_start(t, &s.candidate)))
            .min_by(|a, b| a.1.chi2.total_cmp(&b.1.chi2))
            .map(|(_, s)| s.clone());
        let Some(t) = pick else { continue };
        turned.push(t.candidate.clone());
        if i == 0 {
            own = Some(t);
        } else if t.chi2 <= limit {
            others.push((i, t));
        }
    }
    others.sort_by(|a, b| a.1.chi2.total_cmp(&b.1.chi2));
    others.truncate(2 * o.starts);
    for (i, start) in own.map(|t| (0, t)).into_iter().chain(others) {
        if let Some(t) = pb.refine(&start.candidate, o.max_iter)?.filter(|t| t.chi2 < fits[i].chi2) {
            fits[i] = t;
        }
    }
    fits.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    Ok(failed)
}

/// Two starts' angles closer than this are the same start [rad]: a refinement from either ends
/// in the same valley (the angle's σ at the study's noise is below 0.01 rad; its valleys are half
/// a turn, π, apart).
const SAME_ANGLE: f64 = 0.5;

/// The fit `c` with some of its cracks' angles turned by π: every nonempty subset of its
/// cracks turned, one variant each. Why: turning a crack half a turn shifts its breathing by
/// half a revolution, which leaves its even harmonics (2X, the strongest) as they are and flips
/// the sign of its odd ones, and the unbalance takes up much of the flipped 1X; so a fit can
/// settle half a turn from the truth, a local minimum that the angle's steps do not leave (the
/// study's overhang crack: χ² 4 992 at 120°, 216 turned to −60° at the same element, 154 at the
/// truth).
fn half_turns(c: &Candidate) -> Vec<Candidate> {
    (1..1usize << c.cracks.len())
        .map(|mask| {
            let mut v = c.clone();
            for (i, g) in v.cracks.iter_mut().enumerate() {
                if mask & (1 << i) != 0 {
                    g.angle = super::fit::wrap(g.angle + PI);
                }
            }
            v
        })
        .collect()
}

/// True when two candidates have their cracks in the same elements at angles within
/// [`SAME_ANGLE`].
fn same_start(a: &Candidate, b: &Candidate) -> bool {
    same_elements(a, b) && a.cracks.iter().zip(&b.cracks).all(|(x, y)| super::fit::wrap(x.angle - y.angle).abs() < SAME_ANGLE)
}

/// True when two candidates have their cracks in the same elements.
fn same_elements(a: &Candidate, b: &Candidate) -> bool {
    a.cracks.iter().map(|g| g.element).eq(b.cracks.iter().map(|g| g.element))
}

/// The fraction of a crack's BIC penalty (3 ln n, [`bic`]: 14.6 at n = 128) by which a class of
/// two or more cracks must fit better than the best of one crack fewer, after its starts are
/// refined, for its half turns and element scans to run ([`worth_scanning`]).
pub const SCAN_GATE: f64 = 0.5;

/// Whether the half turns and element scans of the class of `cracks` cracks are worth their cost:
/// always for one crack (cheap, and its fits seed the two-crack starts); for more, when its best
/// refined start (χ² `starts_best`) fits better than the best of one crack fewer (`lower`) by at
/// least [`SCAN_GATE`] of a crack's BIC penalty (7.3 at n = 128), and always where the prior
/// has no class of one crack fewer. Why: the class is chosen only where it beats the lower one
/// by the whole penalty, so below the gate the scans would have to gain more than half of it.
/// Where the data show no second crack, the two-crack class was 65–84 % of a case's trajectories
/// in the study at 100 rad/s, its starts beat one crack by 0.9–3.3 and its scans gained 0–2.1 in
/// χ² (docs/IDENTIFY.md, the study at 100 rad/s).
fn worth_scanning(cracks: usize, starts_best: f64, lower: Option<f64>, data: usize) -> bool {
    let penalty = bic(0.0, 1, 0, 0, data);
    cracks < 2 || lower.is_none_or(|l| l - starts_best >= SCAN_GATE * penalty)
}

/// The scan runs (`seen`) that lie within the noise of the best of `fits` ([`noise_margin`]):
/// the element sets the data cannot tell from the best that the refinement did not reach. Each
/// element set once (its best run), none that a refined fit within the noise has; each is run
/// once more as it was scored (the scan's χ² profiles the unbalance by its linear sensitivity,
/// a prediction) and kept where that run is within the noise, so every listed χ² is a run's.
/// Why: the scan moves each crack to every element at its matched depth, so it sees the whole
/// valley of a position–depth trade, while only the best `--starts` element sets are refined;
/// the spread of the refined fits alone had holes in the valley (the study's case 8 at
/// 100 rad/s: its span crack at e12–e13, e21–e25, e31 and e40, not e15, the truth's element,
/// although the truth refined as a hypothesis is within the noise). A set that a refined fit
/// holds outside the noise may be listed: that refinement started elsewhere in it. The scores
/// profile the unbalance with the sensitivity of the healthy runs, at the prior's starting gain
/// scales, so where the scales are fitted the pre-selection is approximate; the reruns are not.
/// Also the reruns that failed.
fn valley(pb: &Problem, fits: &[Fit], mut seen: Vec<Scored>) -> Result<(Vec<Scored>, usize)> {
    let Some(best) = fits.first() else { return Ok((Vec::new(), 0)) };
    let limit = best.chi2 + noise_margin(best.candidate.cracks.len(), best.candidate.unbalance.len(), pb.prior.fitted_scales().len());
    seen.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    let mut picked: Vec<Candidate> = Vec::new();
    for s in seen.into_iter().take_while(|s| s.chi2 <= limit) {
        let known = |c: &Candidate| same_elements(c, &s.candidate);
        if !fits.iter().any(|f| f.chi2 <= limit && known(&f.candidate)) && !picked.iter().any(known) {
            picked.push(s.candidate);
        }
    }
    let preds = pb.fw.evaluate(&picked)?;
    let failed = preds.iter().filter(|p| p.is_none()).count();
    let runs = picked.into_iter().zip(preds).filter_map(|(c, p)| {
        let x2 = chi2(&residuals(pb.m, &p?));
        (x2 <= limit).then_some(Scored { candidate: c, chi2: x2 })
    });
    Ok((ranked(runs.map(Some).collect()).0, failed))
}

/// One-crack fits that seed the two-crack starts ([`second_crack`]), best first.
const ONE_CRACK_SEEDS: usize = 2;

/// Run the search on `measured` within `prior`.
pub fn search(fw: &Forward, m: &Measured, prior: &Prior, nd: usize, o: &Options) -> Result<Search> {
    let t0 = Instant::now();
    // The healthy runs: no unbalance, then a unit unbalance at each disc.
    let mut runs = vec![Candidate::new(Vec::new(), vec![Complex64::new(0.0, 0.0); nd], prior)];
    for d in 0..nd {
        let mut c = runs[0].clone();
        c.unbalance[d] = Complex64::new(U_REF, 0.0);
        runs.push(c);
    }
    let preds = fw.evaluate(&runs)?;
    let runs_before = fw.counts().0;
    let preds: Vec<Prediction> = preds.into_iter().collect::<Option<Vec<_>>>().ok_or_else(|| {
        Error::Numerical("the healthy model diverged at the measured speed: nothing to compare the measurement with".into())
    })?;
    let sens = Sensitivity::new(&preds[0], &preds[1..]);
    let (u_hat, _) = sens.profile(m, &preds[0]);
    let pb = Problem { fw, m, sens: &sens, prior };
    let zero = vec![Complex64::new(0.0, 0.0); nd];
    let healthy = with_unbalance(runs[0].clone(), &zero, &u_hat, prior);
    let mut classes = Vec::new();
    if prior.cracks.contains(&0) {
        let fits: Vec<Fit> = pb.refine(&healthy, o.max_iter)?.into_iter().collect();
        let starts_best_chi2 = fits.first().map_or(f64::NAN, |f| f.chi2);
        let local_runs = fw.counts().0 - runs_before;
        classes.push(Class {
            cracks: 0,
            global: 0,
            failed: 0,
            scan_failed: 0,
            global_best_chi2: f64::NAN,
            starts_best_chi2,
            local_runs,
            scanned: false,
            fits,
            valley: Vec::new(),
        });
    }
    let healthy_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let counts: Vec<usize> = prior.cracks.iter().copied().filter(|&c| c > 0).collect();
    let weight: usize = counts.iter().sum();
    let mut scored = Vec::new();
    for &n in &counts {
        let count = (o.budget * n / weight.max(1)).max(1);
        let (s, failed) = pb.score(design(prior, n, count, o.seed, &u_hat))?;
        scored.push((n, count, failed, s));
    }
    let global_s = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let mut one_crack: Vec<Candidate> = Vec::new();
    for (n, count, failed, s) in scored {
        let runs0 = fw.counts().0;
        let mut starts = distinct(&s, o.starts);
        let mut scan_failed = 0;
        if n == 2 {
            // A second crack added to each of the best [`ONE_CRACK_SEEDS`] one-crack fits (in
            // distinct elements), anywhere: cracks that are small against the shaft add their
            // harmonics nearly linearly, so a good single crack is often one of the two; but the
            // best single crack may stand in for both from beside them (two cracks four elements
            // apart fitted best by one crack five elements beyond the deeper, with the next best
            // between them). Twice as many of these starts are refined per seed as from the
            // global design.
            for c1 in &one_crack {
                let (added, f) = run_families(&pb, &second_crack(c1, prior), &[], 2 * o.starts)?;
                scan_failed += f;
                for c in distinct(&added, 2 * o.starts) {
                    if !starts.iter().any(|x| same_elements(x, &c)) {
                        starts.push(c);
                    }
                }
            }
        }
        let mut fits: Vec<Fit> = Vec::new();
        for start in starts {
            fits.extend(pb.refine(&start, o.max_iter)?);
        }
        fits.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
        let starts_best_chi2 = fits.first().map_or(f64::NAN, |f| f.chi2);
        let lower = classes.iter().find(|c| c.cracks + 1 == n).and_then(|c| c.fits.first()).map(|f| f.chi2);
        let scanned = o.exhaustive || worth_scanning(n, starts_best_chi2, lower, m.data_count());
        let mut seen = Vec::new();
        if scanned {
            scan_failed += improve_elements(&pb, &mut fits, &mut seen, o, 3)?;
        }
        let (valley, f) = valley(&pb, &fits, seen)?;
        scan_failed += f;
        if n == 1 {
            one_crack = fits.iter().take(ONE_CRACK_SEEDS).map(|f| f.candidate.clone()).collect();
        }
        let global_best_chi2 = s.first().map_or(f64::INFINITY, |x| x.chi2);
        let local_runs = fw.counts().0 - runs0;
        classes.push(Class {
            cracks: n,
            global: count,
            failed,
            scan_failed,
            global_best_chi2,
            starts_best_chi2,
            local_runs,
            scanned,
            fits,
            valley,
        });
    }
    let mut hypotheses = Vec::new();
    for h in &o.hypotheses {
        let start = with_unbalance(h.clone(), &zero, &u_hat, prior);
        hypotheses.push(pb.refine(&start, o.max_iter)?);
    }
    Ok(Search { classes, hypotheses, healthy_s, global_s, local_s: t2.elapsed().as_secs_f64() })
}

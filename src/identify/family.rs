//! Depth families of `identify`'s search: candidates that differ in one crack's depth only, run
//! at three depths, with the depth between fitted by interpolating the harmonics. The element
//! scan of the local stage and the two-crack starts ([`super::scan`]) are built of them.
//!
//! Why: a crack's harmonics grow steeply with its depth (the crack's flexibility grows about as
//! (a/D)² for a shallow crack and faster beyond: crack-mechanics §3), so χ² along the depth is a
//! narrow valley, narrower the farther the crack is from the bending moment's peak. On the
//! study's overhang case (e44, a/D 0.30, 100 rad/s) the element scored χ² 2 646 at a/D 0.35 and
//! 6 887 at 0.21, while at the true depth it refines to 154: a depth grid affordable per element
//! steps over the valley and the element is never refined. The harmonics themselves are smooth
//! in ln(a/D), so a quadratic through three runs predicts them between (and a little beyond:
//! [`REACH`]); the unbalance is profiled at each interpolated depth ([`Sensitivity::profile`])
//! and the families best by the predicted χ² are run once more at their predicted depth, so
//! every score that ranks a start is a run's.
//!
//! A family moved from a crack elsewhere is also **matched** ([`Reference`]): a crack where the
//! shaft bends little needs a much deeper crack for the same harmonics than one where it bends
//! much (beside MB1 at 100 rad/s, e9 at a/D 0.3 and e18 at 0.075 give the same AMB signals), so a
//! family centred on the depth it moved from can miss its valley by a factor of four. Its runs
//! give the strength of its signature against the depth; where that strength reaches the moved
//! crack's own outside the family's reach, a second family is run there.

use super::forward::{Candidate, Prediction};
use super::measured::{Measured, ORDERS};
use super::prior::Prior;
use super::profile::{ranked, Problem, Scored};
use crate::error::Result;
use num_complex::Complex64;

/// Candidates equal but for one crack's depth.
#[derive(Debug, Clone)]
pub struct Family {
    /// The candidate; its crack `crack` takes each depth in turn.
    base: Candidate,
    /// Index of the varied crack in `base.cracks`.
    crack: usize,
    /// The run depths a/D, ascending (one, or three for interpolation).
    depths: Vec<f64>,
    /// The index of its [`Reference`] in those given to [`run_families`], where it is matched.
    reference: Option<usize>,
}

/// What a family moved from another crack is matched against: the candidate without the moved
/// crack, run, and the moved crack's signature strength ([`strength`]) in the fit it moved from.
pub struct Reference {
    /// The prediction without the moved crack (the other cracks and the unbalance kept).
    pub without: Prediction,
    /// The moved crack's signature strength [-].
    pub strength: f64,
}

/// The strength of a crack's signature: the noise-weighted norm of what prediction `p` adds to
/// `q` in 2X…8X (the orders that a crack makes and the unbalance does not),
/// √(Σ |p_k − q_k|² / σ_k²) over speeds, channels and k ≥ 2 [-].
pub fn strength(m: &Measured, p: &Prediction, q: &Prediction) -> f64 {
    let mut s = 0.0;
    for (sp, (ps, qs)) in m.speeds.iter().zip(p.iter().zip(q)) {
        for (ch, (pc, qc)) in sp.channels.iter().zip(ps.iter().zip(qs)) {
            for k in 2..ORDERS {
                s += (pc[k] - qc[k]).norm_sqr() / (ch.sigma[k] * ch.sigma[k]);
            }
        }
    }
    s.sqrt()
}

/// Least growth of a family's signature strength with depth, d ln s / d ln(a/D), for a matched
/// depth to be read off it: a crack's flexibility grows about as (a/D)² or faster (crack-mechanics
/// §3), so a slower growth means the runs' differences are settling noise, not the crack.
const MIN_SLOPE: f64 = 0.5;

/// The depth at which the line through (ln a_j, ln s_j), fitted by least squares, reaches
/// `target`; `None` where it grows slower than [`MIN_SLOPE`] or a strength is not positive.
fn matched_depth(a: &[f64], s: &[f64], target: f64) -> Option<f64> {
    if target <= 0.0 || s.iter().any(|&s| s.is_nan() || s <= 0.0) {
        return None;
    }
    let n = a.len() as f64;
    let x: Vec<f64> = a.iter().map(|a| a.ln()).collect();
    let y: Vec<f64> = s.iter().map(|s| s.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = x.iter().map(|x| (x - mx) * (x - mx)).sum();
    let slope = sxy / sxx;
    (slope >= MIN_SLOPE).then(|| (mx + (target.ln() - my) / slope).exp())
}

/// Points of the interpolated depth line per family (in ln a/D across the interpolation range).
const LINE_POINTS: usize = 41;

/// How far beyond its outer run depths a family's quadratic is followed, as a factor on a/D: a
/// valley just outside the runs (a crack much deeper or shallower than the one it moved from)
/// is still found, and no farther, where a quadratic in ln(a/D) has nothing to stand on. Every
/// predicted depth is run before it ranks anything.
const REACH: f64 = 1.5;

impl Family {
    /// `base` with its crack in `element` varied around depth `a` (see [`depths`]).
    pub fn new(mut base: Candidate, element: usize, a: f64, prior: &Prior) -> Family {
        base.cracks.sort_by_key(|g| g.element);
        let crack = base.cracks.iter().position(|g| g.element == element).expect("the varied crack is in the candidate");
        Family { base, crack, depths: depths(a, prior.a_over_d[0], prior.a_over_d[1]), reference: None }
    }

    /// The family matched against reference `r` (see [`Reference`]).
    pub fn matched(self, r: usize) -> Family {
        Family { reference: Some(r), ..self }
    }

    /// The same candidate's family around depth `a`, not matched again.
    fn recentred(&self, a: f64, prior: &Prior) -> Family {
        Family { base: self.base.clone(), crack: self.crack, depths: depths(a, prior.a_over_d[0], prior.a_over_d[1]), reference: None }
    }

    fn member(&self, a: f64) -> Candidate {
        let mut c = self.base.clone();
        c.cracks[self.crack].a_over_d = a;
        c
    }
}

/// Priors narrower than this ratio hi/lo are run at one depth, their middle: nodes closer than
/// that would make the quadratic's weights amplify the runs' settling noise.
const NARROWEST: f64 = 1.05;

/// Three run depths around `a`: a × 0.6, 1 and 1.6, the centre moved so that all three lie in
/// the prior [lo, hi] where it is that wide, else lo, √(lo hi) and hi; one depth, √(lo hi),
/// where the prior is narrower than [`NARROWEST`].
fn depths(a: f64, lo: f64, hi: f64) -> Vec<f64> {
    if hi < lo * NARROWEST {
        return vec![(lo * hi).sqrt()];
    }
    if lo / 0.6 <= hi / 1.6 {
        let c = a.max(lo / 0.6).min(hi / 1.6);
        vec![(0.6 * c).max(lo), c, (1.6 * c).min(hi)]
    } else {
        vec![lo, (lo * hi).sqrt(), hi]
    }
}

/// The Lagrange weights at `t` of the polynomial through nodes `x` (degree `x.len() - 1`).
fn lagrange(x: &[f64], t: f64) -> Vec<f64> {
    (0..x.len())
        .map(|i| {
            let others = || (0..x.len()).filter(move |&j| j != i);
            others().map(|j| t - x[j]).product::<f64>() / others().map(|j| x[i] - x[j]).product::<f64>()
        })
        .collect()
}

/// Σ_j w_j p_j, harmonic by harmonic.
fn blend(p: &[&Prediction], w: &[f64]) -> Prediction {
    (0..p[0].len())
        .map(|s| {
            (0..p[0][s].len())
                .map(|c| {
                    let mut h = [Complex64::new(0.0, 0.0); ORDERS];
                    for (k, hk) in h.iter_mut().enumerate() {
                        *hk = p.iter().zip(w).map(|(p, w)| p[s][c][k] * w).sum();
                    }
                    h
                })
                .collect()
        })
        .collect()
}

/// The depth of least profiled χ² on the polynomial in ln(a/D) through a family's runs (depths
/// `a`, ascending, predictions `p`), and that χ²: on a quadratic through three runs, within the
/// prior and [`REACH`] of the outer runs; on the line through two (a family whose third run
/// failed, most often its deepest touching down), between them only, where a line has no
/// curvature to stand on beyond.
fn line_minimum(pb: &Problem, a: &[f64], p: &[&Prediction]) -> (f64, f64) {
    let x: Vec<f64> = a.iter().map(|a| a.ln()).collect();
    let reach = if a.len() == 3 { REACH } else { 1.0 };
    let lo = (a[0] / reach).max(pb.prior.a_over_d[0]).ln();
    let hi = (a[a.len() - 1] * reach).min(pb.prior.a_over_d[1]).ln();
    let mut best = (a[0], f64::INFINITY);
    for i in 0..LINE_POINTS {
        let t = lo + (hi - lo) * i as f64 / (LINE_POINTS - 1) as f64;
        let (_, x2) = pb.sens.profile(pb.m, &blend(p, &lagrange(&x, t)));
        if x2 < best.1 {
            best = (t.exp(), x2);
        }
    }
    best
}

/// Run `families` and score every member; then for each family of three runs (or two, where
/// one failed) find the depth of least predicted χ² ([`line_minimum`]). A matched family whose
/// signature strength reaches its reference's at a depth beyond its reach ([`matched_depth`],
/// within the prior) is run again around that depth, and interpolated alike. The `verify`
/// families best by the predicted χ², of those whose predicted χ² is below their runs' (else a
/// run is as good), are run and scored at their predicted depth. Every scored candidate, best
/// first; and the count of runs that diverged or touched down.
pub fn run_families(pb: &Problem, families: &[Family], refs: &[Option<Reference>], verify: usize) -> Result<(Vec<Scored>, usize)> {
    let Pass { mut runs, mut lines, again } = run_lines(pb, families, refs)?;
    let more = run_lines(pb, &again, &[])?;
    runs.extend(more.runs);
    lines.extend(more.lines);
    lines.sort_by(|x, y| x.1.total_cmp(&y.1));
    let picked: Vec<Candidate> = lines.into_iter().take(verify).map(|(c, _)| c).collect();
    let preds = pb.fw.evaluate(&picked)?;
    runs.extend(pb.score_runs(picked, &preds));
    Ok(ranked(runs))
}

/// A candidate at a family's predicted depth, and its predicted χ².
type Line = (Candidate, f64);

/// What one pass of [`run_families`] gives.
struct Pass {
    /// Every member run and scored, in order (`None` where it failed).
    runs: Vec<Option<Scored>>,
    /// The lines that predict better than their runs.
    lines: Vec<Line>,
    /// The matched families to run again around their matched depth.
    again: Vec<Family>,
}

/// One pass of [`run_families`] over `families`.
fn run_lines(pb: &Problem, families: &[Family], refs: &[Option<Reference>]) -> Result<Pass> {
    let members: Vec<Candidate> = families.iter().flat_map(|f| f.depths.iter().map(|&a| f.member(a))).collect();
    let preds = pb.fw.evaluate(&members)?;
    let runs = pb.score_runs(members, &preds);
    let (mut lines, mut again) = (Vec::new(), Vec::new());
    let mut at = 0;
    for f in families {
        let n = f.depths.len();
        let (p, r) = (&preds[at..at + n], &runs[at..at + n]);
        at += n;
        let (a, p): (Vec<f64>, Vec<&Prediction>) = f.depths.iter().zip(p).filter_map(|(&a, p)| p.as_ref().map(|p| (a, p))).unzip();
        if n < 3 || a.len() < 2 {
            continue;
        }
        let (best_a, x2) = line_minimum(pb, &a, &p);
        if x2 < r.iter().flatten().map(|s| s.chi2).fold(f64::INFINITY, f64::min) {
            lines.push((f.member(best_a), x2));
        }
        if let Some(rf) = f.reference.and_then(|i| refs.get(i)).and_then(Option::as_ref) {
            let s: Vec<f64> = p.iter().map(|p| strength(pb.m, p, &rf.without)).collect();
            let prior = pb.prior.a_over_d;
            if let Some(am) = matched_depth(&a, &s, rf.strength).map(|x| x.clamp(prior[0], prior[1])) {
                if am < f.depths[0] / REACH || am > f.depths[2] * REACH {
                    again.push(f.recentred(am, pb.prior));
                }
            }
        }
    }
    Ok(Pass { runs, lines, again })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights reproduce a polynomial of their degree exactly (Lagrange interpolation is
    /// exact for the polynomials of its degree: a quadratic through three nodes, a line through
    /// two) and sum to one.
    #[test]
    fn lagrange_weights_reproduce_their_polynomials() {
        let x = [0.3_f64.ln(), 0.5_f64.ln(), 0.8_f64.ln()];
        let q = |t: f64| 2.0 - 3.0 * t + 0.7 * t * t;
        let l = |t: f64| 2.0 - 3.0 * t;
        for t in [-2.0, -0.9, -0.5, 0.1] {
            for (nodes, f) in [(&x[..], &q as &dyn Fn(f64) -> f64), (&x[..2], &l), (&x[1..], &l)] {
                let w = lagrange(nodes, t);
                let v: f64 = w.iter().zip(nodes).map(|(w, x)| w * f(*x)).sum();
                assert!((v - f(t)).abs() < 1e-12, "{v} vs {}", f(t));
                assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            }
        }
    }

    /// On a power law s = k a^p (a crack's signature against its depth) the matched depth is
    /// exact; a strength that does not grow gives none.
    #[test]
    fn matched_depth_is_exact_on_a_power_law() {
        let a = [0.045, 0.075, 0.12];
        let s: Vec<f64> = a.iter().map(|a: &f64| 3.0 * a.powf(2.5)).collect();
        let target = 3.0 * 0.3_f64.powf(2.5);
        let m = matched_depth(&a, &s, target).unwrap();
        assert!((m - 0.3).abs() < 1e-12, "{m}");
        assert!(matched_depth(&a[..2], &s[..2], target).is_some_and(|m| (m - 0.3).abs() < 1e-12));
        assert_eq!(matched_depth(&a, &[1.0, 1.01, 1.02], 5.0), None);
        assert_eq!(matched_depth(&a, &[1.0, 0.0, 2.0], 5.0), None);
    }

    /// The run depths lie in the prior, ascending, and keep the 0.6 : 1 : 1.6 spacing where the
    /// prior is wide enough; a prior too narrow for three is run at its middle.
    #[test]
    fn depths_stay_in_the_prior() {
        // (0.12, 0.32) and (0.06, 0.16): lo / 0.6 and hi / 1.6 equal but for rounding.
        for (a, lo, hi) in [(0.35, 0.05, 0.4), (0.02, 0.05, 0.4), (0.2, 0.05, 0.4), (0.2, 0.15, 0.25), (0.2, 0.12, 0.32), (0.1, 0.06, 0.16)]
        {
            let d = depths(a, lo, hi);
            assert_eq!(d.len(), 3);
            assert!(d[0] >= lo * (1.0 - 1e-12) && d[2] <= hi * (1.0 + 1e-12), "{d:?} outside [{lo}, {hi}]");
            assert!(d[0] < d[1] && d[1] < d[2]);
        }
        assert_eq!(depths(0.2, 0.05, 0.4), vec![0.6 * 0.2, 0.2, 1.6 * 0.2]);
        assert_eq!(depths(0.3, 0.3, 0.301), vec![(0.3_f64 * 0.301).sqrt()]);
    }
}

//! The answer of `identify` as people and programs read it: the ranked candidates (crack count,
//! per crack element, position, depth, angle with their standard deviations, ψ, the disc
//! unbalance, the AMB gain scales, χ², BIC), the choice of crack count, the candidates the noise cannot tell from the
//! best, and the measured against fitted harmonics of the chosen one.

use super::fit::{bic, noise_margin, parameters, Fit, Packing};
use super::forward::{CrackGuess, Forward};
use super::measured::{Gains, Measured, ORDERS};
use super::prior::Prior;
use super::search::Search;
use serde::Serialize;

/// One crack of a reported candidate (σ: one standard deviation from the Gauss–Newton
/// covariance; absent where it could not be formed).
#[derive(Debug, Clone, Serialize)]
pub struct CrackOut {
    /// Element, 1-based.
    pub element: usize,
    /// Distance from the element's first node [m] (the prior's, not fitted).
    pub position_m: f64,
    /// Axial position from the shaft's first node [m].
    pub z_m: f64,
    /// Depth [m].
    pub depth_m: f64,
    /// σ of the depth [m].
    pub depth_sigma_m: Option<f64>,
    /// Relative depth a/D [-].
    pub a_over_d: f64,
    /// σ of a/D [-].
    pub a_over_d_sigma: Option<f64>,
    /// Angle of the mouth from the keyphasor mark, rotor-fixed, in the direction of rotation [deg].
    pub angle_deg: f64,
    /// σ of the angle [deg].
    pub angle_sigma_deg: Option<f64>,
}

/// One disc's unbalance.
#[derive(Debug, Clone, Serialize)]
pub struct UnbalanceOut {
    /// Disc name.
    pub disc: String,
    /// Eccentricity [m].
    pub eccentricity_m: f64,
    /// Its angle from the keyphasor mark [deg].
    pub angle_deg: f64,
    /// σ of each of the eccentricity's two components [m] (the larger).
    pub sigma_m: Option<f64>,
}

/// A reported candidate.
#[derive(Debug, Clone, Serialize)]
pub struct CandidateOut {
    /// Rank by BIC (1: best).
    pub rank: usize,
    /// Crack count.
    pub n_cracks: usize,
    /// Cracks, ascending element.
    pub cracks: Vec<CrackOut>,
    /// ψ = angle of the second crack − the first's [deg], (−180, 180] (two cracks only).
    pub psi_deg: Option<f64>,
    /// σ of ψ [deg].
    pub psi_sigma_deg: Option<f64>,
    /// Disc unbalance.
    pub unbalance: Vec<UnbalanceOut>,
    /// Scale of every AMB's P gain [-] (the prior's value where it is fixed).
    pub p_scale: f64,
    /// σ of the P gain scale [-] (null where it is fixed or the covariance could not be formed).
    pub p_scale_sigma: Option<f64>,
    /// Scale of every AMB's D gain [-].
    pub d_scale: f64,
    /// σ of the D gain scale [-].
    pub d_scale_sigma: Option<f64>,
    /// χ² of the misfit.
    pub chi2: f64,
    /// Degrees of freedom: data − free parameters (the element of each crack counted as one).
    pub dof: usize,
    /// χ² / dof (about 1 when the fit explains the data to the noise).
    pub chi2_per_dof: f64,
    /// BIC = χ² + k ln n (k free parameters, n data).
    pub bic: f64,
    /// BIC − the best's.
    pub delta_bic: f64,
    /// True when the noise cannot tell it from the best: the same crack count and χ² within the
    /// 95 % quantile of χ² with that count's continuous parameters, or another count within a
    /// BIC difference of 2.
    pub within_noise: bool,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// An element scan's run within the noise of the best of its crack count that no refined
/// candidate within the noise shares its elements with (not refined: no σ, and refining could
/// only lower its χ²).
#[derive(Debug, Clone, Serialize)]
pub struct ValleyOut {
    /// Crack count.
    pub n_cracks: usize,
    /// Cracks, ascending element (σ absent).
    pub cracks: Vec<CrackOut>,
    /// χ² of the run.
    pub chi2: f64,
    /// χ² − the best refined candidate's of the same count (within the noise margin).
    pub delta_chi2: f64,
}

/// Where the candidates within the noise of the chosen crack count put one of its cracks (the
/// i-th in ascending element of each, which is also the pairing with the best's cracks that
/// moves them least in z: on a line the sorted pairing minimizes any convex distance): the element is discrete and has no σ, so this is its
/// uncertainty, and the depth's across elements (a deeper crack where the shaft bends less
/// gives the same AMB harmonics: docs/IDENTIFY.md, "What AMB signals alone cannot tell apart").
#[derive(Debug, Clone, Serialize)]
pub struct CrackSpread {
    /// The elements, 1-based, ascending, each once.
    pub elements: Vec<usize>,
    /// Lowest and highest axial position from the shaft's first node [m].
    pub z_m: [f64; 2],
    /// Lowest and highest relative depth a/D [-].
    pub a_over_d: [f64; 2],
}

/// The spread of each crack of the chosen count `n` over the candidates within the noise and
/// the scan runs within it (`valley`, [`ValleyOut`]) ([`CrackSpread`]); empty when `n` is 0
/// (the best candidate is always within the noise, so every crack of the chosen count has one).
fn spread(candidates: &[CandidateOut], valley: &[ValleyOut], n: usize) -> Vec<CrackSpread> {
    let near: Vec<&[CrackOut]> = candidates
        .iter()
        .filter(|c| c.within_noise && c.n_cracks == n)
        .map(|c| c.cracks.as_slice())
        .chain(valley.iter().filter(|v| v.n_cracks == n).map(|v| v.cracks.as_slice()))
        .collect();
    let bounds = |xs: Vec<f64>| xs.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |r, &x| [r[0].min(x), r[1].max(x)]);
    (0..n)
        .map(|i| {
            let mut elements: Vec<usize> = near.iter().map(|c| c[i].element).collect();
            elements.sort_unstable();
            elements.dedup();
            CrackSpread {
                elements,
                z_m: bounds(near.iter().map(|c| c[i].z_m).collect()),
                a_over_d: bounds(near.iter().map(|c| c[i].a_over_d).collect()),
            }
        })
        .collect()
}

/// Elements as runs: `[9, 14, 15, 16, 46]` as "e9, e14–e16, e46".
fn element_runs(es: &[usize]) -> String {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &e in es {
        match runs.last_mut() {
            Some(r) if r.1 + 1 == e => r.1 = e,
            _ => runs.push((e, e)),
        }
    }
    runs.iter().map(|&(a, b)| if a == b { format!("e{a}") } else { format!("e{a}–e{b}") }).collect::<Vec<_>>().join(", ")
}

/// One crack count's summary.
#[derive(Debug, Clone, Serialize)]
pub struct ClassOut {
    /// Crack count.
    pub n_cracks: usize,
    /// Global candidates run.
    pub global_candidates: usize,
    /// Global candidates that diverged or touched down.
    pub global_failed: usize,
    /// Runs of the local stage's scans, half turns and two-crack starts that diverged or
    /// touched down.
    pub scan_failed: usize,
    /// Best profiled χ² of the global stage.
    pub global_best_chi2: Option<f64>,
    /// Best χ² of the refined starts, before the half turns and the element scans.
    pub starts_best_chi2: Option<f64>,
    /// Best χ² after refinement.
    pub best_chi2: Option<f64>,
    /// Best BIC.
    pub best_bic: Option<f64>,
    /// Trajectories of the class's local stage (its starts' refinements, the half turns, the
    /// element scans and their refinements; for two cracks also the second-crack starts).
    pub local_trajectories: u64,
    /// Whether the half turns and element scans ran: false for the healthy class, and for a
    /// class of two cracks whose refined starts fit less than half a crack's BIC penalty better
    /// than one crack (unless `--exhaustive`).
    pub scanned: bool,
}

/// Measured against fitted harmonics of one channel at one speed (the chosen candidate).
#[derive(Debug, Clone, Serialize)]
pub struct ChannelFit {
    /// The record (`--measured` speed entry) it belongs to, 1-based in the order read.
    pub record: usize,
    /// Speed [rad/s].
    pub speed_rad_s: f64,
    /// Column.
    pub column: String,
    /// Measured amplitudes 1X…8X [channel units].
    pub measured_amp: Vec<f64>,
    /// Fitted amplitudes 1X…8X: the model's × the fitted `gain`.
    pub fitted_amp: Vec<f64>,
    /// Measured phases 1X…8X [rad, keyphasor].
    pub measured_phase: Vec<f64>,
    /// Fitted phases.
    pub fitted_phase: Vec<f64>,
    /// σ of Re and Im of 1X…8X.
    pub sigma: Vec<f64>,
    /// The sensor gain fitted to this channel (1 + its gain error) [-]; 1 when the gain is known.
    pub gain: f64,
    /// The gain error's prior standard deviation (`gain_std`) [-]; 0: known.
    pub gain_std: f64,
}

/// The whole answer.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Where the measurement came from.
    pub source: String,
    /// Whether `--add-noise` drew the noise into it.
    pub noise_added: bool,
    /// Speeds [rad/s].
    pub speeds_rad_s: Vec<f64>,
    /// Channels fitted.
    pub channels: Vec<String>,
    /// Channels `--channels all` left out because a fitted harmonic has no noise level (no
    /// sensor model for it, as `node_torsion` of a simulate document under `--noise sensors`, or
    /// a zero 1X under `--noise fraction:F`) or because the dataset records hold them only as
    /// clean simulator values (`clean_` columns, as `clean_node_torsion_…` under the default
    /// sensors); empty otherwise.
    pub channels_left_out: Vec<String>,
    /// Real data fitted.
    pub data: usize,
    /// How the sensors' gain errors were fitted across the records: `per-record` or `shared`
    /// (`--gains`).
    pub gains: Gains,
    /// The prior searched.
    pub prior: Prior,
    /// Backend and precision.
    pub backend: String,
    /// Kernel precision.
    pub precision: String,
    /// Crack count chosen (lowest BIC).
    pub n_cracks: usize,
    /// True when the chosen count is 0.
    pub healthy: bool,
    /// Per crack count.
    pub classes: Vec<ClassOut>,
    /// Every refined candidate, by BIC.
    pub candidates: Vec<CandidateOut>,
    /// The element scans' runs within the noise, per crack count, best first ([`ValleyOut`]).
    pub valley: Vec<ValleyOut>,
    /// Per crack of the chosen count, where the candidates and scan runs within the noise put it.
    pub spread: Vec<CrackSpread>,
    /// The `--hypotheses`, refined (rank 0; BIC and χ² comparable with the candidates'; `None`
    /// where a run diverged).
    pub hypotheses: Vec<Option<CandidateOut>>,
    /// The chosen candidate's harmonics against the measured ones.
    pub fit: Vec<ChannelFit>,
    /// Trajectories run.
    pub trajectories: u64,
    /// Trajectory steps.
    pub trajectory_steps: u64,
    /// Wall time of the healthy runs, the global and the local stage, and in all [s].
    pub wall_s: [f64; 4],
}

/// Crack `g` as reported, with the σ of its a/D and angle [rad] where they were formed.
fn crack_out(fw: &Forward, g: &CrackGuess, rotor: &crate::model::Rotor, a_sd: Option<f64>, angle_sd: Option<f64>) -> CrackOut {
    CrackOut {
        element: g.element,
        position_m: fw.crack_z(g) - rotor.node_x[g.element - 1],
        z_m: fw.crack_z(g),
        depth_m: fw.depth_m(g),
        depth_sigma_m: a_sd.map(|s| s * rotor.element_diameter[g.element - 1]),
        a_over_d: g.a_over_d,
        a_over_d_sigma: a_sd,
        angle_deg: g.angle.to_degrees(),
        angle_sigma_deg: angle_sd.map(f64::to_degrees),
    }
}

fn candidate_out(fw: &Forward, f: &Fit, prior: &Prior, rotor: &crate::model::Rotor, n: usize) -> CandidateOut {
    let c = &f.candidate;
    let pk = Packing::new(c, prior);
    let sd = |j: usize| f.covariance.as_ref().map(|cv| cv[(j, j)].max(0.0).sqrt() * pk.scale(j));
    let cracks = c.cracks.iter().enumerate().map(|(i, g)| crack_out(fw, g, rotor, sd(2 * i), sd(2 * i + 1))).collect();
    let (psi_deg, psi_sigma_deg) = if c.cracks.len() == 2 {
        let psi = super::fit::wrap(c.cracks[1].angle - c.cracks[0].angle).to_degrees();
        let s = f.covariance.as_ref().map(|cv| {
            let v = cv[(1, 1)] + cv[(3, 3)] - 2.0 * cv[(1, 3)];
            (v.max(0.0).sqrt() * pk.scale(1)).to_degrees()
        });
        (Some(psi), s)
    } else {
        (None, None)
    };
    let unbalance = c
        .unbalance
        .iter()
        .zip(&rotor.spec.discs)
        .enumerate()
        .map(|(d, (u, disc))| {
            let j = 2 * c.cracks.len() + 2 * d;
            UnbalanceOut {
                disc: disc.name.clone(),
                eccentricity_m: u.norm(),
                angle_deg: u.arg().to_degrees(),
                sigma_m: sd(j).zip(sd(j + 1)).map(|(a, b)| a.max(b)),
            }
        })
        .collect();
    let scale_sigma = |k: usize| pk.scales.iter().position(|&x| x == k).and_then(|i| sd(pk.first_scale() + i));
    let ns = pk.scales.len();
    let dof = n.saturating_sub(parameters(c.cracks.len(), c.unbalance.len(), ns)).max(1);
    CandidateOut {
        rank: 0,
        n_cracks: c.cracks.len(),
        cracks,
        psi_deg,
        psi_sigma_deg,
        unbalance,
        p_scale: c.scales[0],
        p_scale_sigma: scale_sigma(0),
        d_scale: c.scales[1],
        d_scale_sigma: scale_sigma(1),
        chi2: f.chi2,
        dof,
        chi2_per_dof: f.chi2 / dof as f64,
        bic: bic(f.chi2, c.cracks.len(), c.unbalance.len(), ns, n),
        delta_bic: 0.0,
        within_noise: false,
        iterations: f.iterations,
    }
}

/// The report of a search.
#[allow(clippy::too_many_arguments)]
pub fn report(
    fw: &Forward,
    m: &Measured,
    prior: &Prior,
    rotor: &crate::model::Rotor,
    s: &Search,
    backend: &str,
    precision: &str,
    total_s: f64,
) -> Report {
    let n = m.data_count();
    let mut all: Vec<(CandidateOut, &Fit)> = Vec::new();
    for cl in &s.classes {
        for f in &cl.fits {
            all.push((candidate_out(fw, f, prior, rotor, n), f));
        }
    }
    all.sort_by(|a, b| a.0.bic.total_cmp(&b.0.bic));
    let (best_bic, best_chi2, best_n) = all.first().map_or((f64::NAN, f64::NAN, 0), |(c, _)| (c.bic, c.chi2, c.n_cracks));
    for (i, (c, _)) in all.iter_mut().enumerate() {
        c.rank = i + 1;
        c.delta_bic = c.bic - best_bic;
        let margin = noise_margin(c.n_cracks, rotor.spec.discs.len(), prior.fitted_scales().len());
        c.within_noise = if c.n_cracks == best_n { c.chi2 - best_chi2 <= margin } else { c.delta_bic < 2.0 };
    }
    let fit = all.first().map_or(Vec::new(), |(_, f)| {
        let mut out = Vec::new();
        let gains = super::fit::gains(m, &f.prediction);
        for (record, ((sp, ps), gs)) in m.speeds.iter().zip(&f.prediction).zip(&gains).enumerate() {
            for ((ch, pc), &g) in sp.channels.iter().zip(ps).zip(gs) {
                out.push(ChannelFit {
                    record: record + 1,
                    speed_rad_s: sp.speed_rad_s,
                    column: ch.column.clone(),
                    measured_amp: (1..ORDERS).map(|k| ch.harmonics[k].norm()).collect(),
                    fitted_amp: (1..ORDERS).map(|k| g * pc[k].norm()).collect(),
                    measured_phase: (1..ORDERS).map(|k| ch.harmonics[k].arg()).collect(),
                    fitted_phase: (1..ORDERS).map(|k| pc[k].arg()).collect(),
                    sigma: ch.sigma[1..].to_vec(),
                    gain: g,
                    gain_std: ch.gain_std,
                });
            }
        }
        out
    });
    let classes = s
        .classes
        .iter()
        .map(|cl| {
            let mine: Vec<&CandidateOut> = all.iter().map(|x| &x.0).filter(|c| c.n_cracks == cl.cracks).collect();
            ClassOut {
                n_cracks: cl.cracks,
                global_candidates: cl.global,
                global_failed: cl.failed,
                scan_failed: cl.scan_failed,
                global_best_chi2: cl.global_best_chi2.is_finite().then_some(cl.global_best_chi2),
                starts_best_chi2: cl.starts_best_chi2.is_finite().then_some(cl.starts_best_chi2),
                best_chi2: mine.iter().map(|c| c.chi2).min_by(f64::total_cmp),
                best_bic: mine.iter().map(|c| c.bic).min_by(f64::total_cmp),
                local_trajectories: cl.local_runs,
                scanned: cl.scanned,
            }
        })
        .collect();
    let hypotheses = s
        .hypotheses
        .iter()
        .map(|h| {
            h.as_ref().map(|f| {
                let mut c = candidate_out(fw, f, prior, rotor, n);
                c.delta_bic = c.bic - best_bic;
                c
            })
        })
        .collect();
    let valley: Vec<ValleyOut> = s
        .classes
        .iter()
        .flat_map(|cl| {
            let best = cl.fits.first().map_or(f64::NAN, |f| f.chi2);
            cl.valley.iter().map(move |v| ValleyOut {
                n_cracks: cl.cracks,
                cracks: v.candidate.cracks.iter().map(|g| crack_out(fw, g, rotor, None, None)).collect(),
                chi2: v.chi2,
                delta_chi2: v.chi2 - best,
            })
        })
        .collect();
    let (runs, steps) = fw.counts();
    let candidates: Vec<CandidateOut> = all.into_iter().map(|x| x.0).collect();
    Report {
        hypotheses,
        source: m.source.clone(),
        noise_added: m.noise_added,
        speeds_rad_s: m.speeds.iter().map(|s| s.speed_rad_s).collect(),
        channels: m.speeds[0].channels.iter().map(|c| c.column.clone()).collect(),
        channels_left_out: m.left_out.clone(),
        data: n,
        gains: m.gains,
        prior: prior.clone(),
        backend: backend.into(),
        precision: precision.into(),
        n_cracks: best_n,
        healthy: best_n == 0,
        classes,
        spread: spread(&candidates, &valley, best_n),
        valley,
        candidates,
        fit,
        trajectories: runs,
        trajectory_steps: steps,
        wall_s: [s.healthy_s, s.global_s, s.local_s, total_s],
    }
}

fn sig(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map_or("-".into(), |v| format!("± {}", f(v)))
}

/// The report as text.
pub fn render(r: &Report) -> String {
    let mut s = String::new();
    let verdict = if r.healthy { "healthy (no crack)".to_string() } else { format!("{} crack(s)", r.n_cracks) };
    s.push_str(&format!(
        "identify: {} data ({} channels at {:?} rad/s, from a {} input{}), {} backend, {}\n",
        r.data,
        r.channels.len(),
        r.speeds_rad_s,
        r.source,
        if r.noise_added { ", noise drawn in" } else { "" },
        r.backend,
        r.precision
    ));
    if !r.channels_left_out.is_empty() {
        s.push_str(&format!("left out (no noise level, or clean values only): {}\n", r.channels_left_out.join(", ")));
    }
    s.push_str(&format!("verdict: {verdict} (lowest BIC)\n\n"));
    s.push_str("count  global  failed  scan failed  local runs  scans    starts chi2  best chi2   best BIC\n");
    for c in &r.classes {
        let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.1}"));
        s.push_str(&format!(
            "{:>5}  {:>6}  {:>6}  {:>11}  {:>10}  {:<7}  {:>11}  {:>9}  {:>9}\n",
            c.n_cracks,
            c.global_candidates,
            c.global_failed,
            c.scan_failed,
            c.local_trajectories,
            if c.n_cracks == 0 {
                "-"
            } else if c.scanned {
                "yes"
            } else {
                "skipped"
            },
            f(c.starts_best_chi2),
            f(c.best_chi2),
            f(c.best_bic)
        ));
    }
    s.push_str("\nrank  cracks  chi2/dof  dBIC   within noise  cracks (element, z, depth, a/D, angle)  psi  unbalance\n");
    for c in r.candidates.iter().take(12) {
        let cr: Vec<String> = c
            .cracks
            .iter()
            .map(|g| {
                format!(
                    "e{} z={:.3} m a={:.2} mm {} (a/D {:.3}) {:.0}° {}",
                    g.element,
                    g.z_m,
                    g.depth_m * 1e3,
                    sig(g.depth_sigma_m, |v| format!("{:.2} mm", v * 1e3)),
                    g.a_over_d,
                    g.angle_deg,
                    sig(g.angle_sigma_deg, |v| format!("{v:.1}°"))
                )
            })
            .collect();
        let psi = c.psi_deg.map_or("-".into(), |p| format!("{p:.0}° {}", sig(c.psi_sigma_deg, |v| format!("{v:.0}°"))));
        let mut ub: Vec<String> =
            c.unbalance.iter().map(|u| format!("{} {:.2} µm at {:.0}°", u.disc, u.eccentricity_m * 1e6, u.angle_deg)).collect();
        // The gain scales where the prior fits them.
        for k in r.prior.fitted_scales() {
            let (name, x, sd) = [("P", c.p_scale, c.p_scale_sigma), ("D", c.d_scale, c.d_scale_sigma)][k];
            ub.push(format!("{name} gains ×{x:.4} {}", sig(sd, |v| format!("{v:.4}"))));
        }
        s.push_str(&format!(
            "{:>4}  {:>6}  {:>8.2}  {:>5.1}  {:>12}  {}  {}  {}\n",
            c.rank,
            c.n_cracks,
            c.chi2_per_dof,
            c.delta_bic,
            if c.within_noise { "yes" } else { "no" },
            if cr.is_empty() { "none".to_string() } else { cr.join("; ") },
            psi,
            ub.join(", ")
        ));
    }
    for (i, sp) in r.spread.iter().enumerate() {
        s.push_str(&format!(
            "within the noise, crack {} of {}: {} (z {:.3}–{:.3} m), a/D {:.3}–{:.3}\n",
            i + 1,
            r.spread.len(),
            element_runs(&sp.elements),
            sp.z_m[0],
            sp.z_m[1],
            sp.a_over_d[0],
            sp.a_over_d[1]
        ));
    }
    let valley: Vec<String> = r
        .valley
        .iter()
        .filter(|v| v.n_cracks == r.n_cracks)
        .map(|v| {
            let cr: Vec<String> = v.cracks.iter().map(|g| format!("e{} a/D {:.3}", g.element, g.a_over_d)).collect();
            format!("{} (+{:.1})", cr.join(" + "), v.delta_chi2)
        })
        .collect();
    if !valley.is_empty() {
        let more = if valley.len() > 8 { format!(", and {} more", valley.len() - 8) } else { String::new() };
        s.push_str(&format!(
            "of those, scan runs within the noise, not refined (chi2 above the best): {}{more}\n",
            valley.iter().take(8).cloned().collect::<Vec<_>>().join(", ")
        ));
    }
    // One gain per column when shared; per record each labelled with its record (1-based) and
    // speed where there are several.
    let shared = r.gains == Gains::Shared;
    let records = r.speeds_rad_s.len();
    let mut labels: Vec<String> = Vec::new();
    let mut fitted: Vec<String> = Vec::new();
    for f in r.fit.iter().filter(|f| f.gain_std > 0.0) {
        let label = if shared || records == 1 {
            f.column.clone()
        } else {
            format!("{} (record {}, {:.1} rad/s)", f.column, f.record, f.speed_rad_s)
        };
        if !labels.contains(&label) {
            fitted.push(format!("{label} {:+.2} %", (f.gain - 1.0) * 100.0));
            labels.push(label);
        }
    }
    if !fitted.is_empty() {
        s.push_str(&format!("sensor gain errors fitted (best candidate): {}\n", fitted.join(", ")));
    }
    for (i, h) in r.hypotheses.iter().enumerate() {
        match h {
            Some(c) => s.push_str(&format!("hypothesis {}: chi2/dof {:.2}, dBIC {:.1}\n", i + 1, c.chi2_per_dof, c.delta_bic)),
            None => s.push_str(&format!("hypothesis {}: diverged\n", i + 1)),
        }
    }
    s.push_str(&format!(
        "\n{} trajectories, {} steps; wall {:.1} s (healthy {:.1}, global {:.1}, local {:.1})\n",
        r.trajectories, r.trajectory_steps, r.wall_s[3], r.wall_s[0], r.wall_s[1], r.wall_s[2]
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::element_runs;

    #[test]
    fn element_runs_join_consecutive_elements() {
        assert_eq!(element_runs(&[9, 14, 15, 16, 46]), "e9, e14–e16, e46");
        assert_eq!(element_runs(&[3]), "e3");
        assert_eq!(element_runs(&[3, 4]), "e3–e4");
    }
}

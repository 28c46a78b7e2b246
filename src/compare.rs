//! The reduced model against the full order on one case: the deviation of every channel and
//! harmonic and the reduced model's acceptance criterion ([`allowance`], `docs/REDUCED.md`: 1X–4X
//! within 2 %, or within 0.1 % of the channel's 1X where the harmonic is below 5 % of 1X; the mean
//! 0X within 2 % of itself or 0.1 % of the channel's 1X, whichever is larger); the document
//! `compare` writes ([`Comparison`]), and the deviations `validate` reports per point
//! ([`position_deviations`]).

use crate::error::{Error, Result};
use crate::model::Rotor;
use crate::reduced::ReducedOptions;
use crate::report::{run_case, run_reduced_case_on, CaseReport, PositionHarmonics};
use crate::sim::steady::{RunStatus, SteadyOptions};
use crate::spectrum::Harmonic;
use serde::Serialize;

/// Deviation of one harmonic of one channel.
#[derive(Debug, Clone, Serialize)]
pub struct Deviation {
    /// Channel (position and direction).
    pub channel: String,
    /// Harmonic order k (kX).
    pub order: usize,
    /// Full-order amplitude [m, rad].
    pub full: f64,
    /// Reduced amplitude.
    pub reduced: f64,
    /// |reduced − full| / full [-].
    pub relative: f64,
    /// |reduced − full| / (the channel's full-order 1X) [-].
    pub relative_to_1x: f64,
    /// Within the acceptance criterion (0X–4X only; absent for 5X–8X).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub within: Option<bool>,
}

/// The result of `compare`.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Full-order case.
    pub full: CaseReport,
    /// Reduced case.
    pub reduced: CaseReport,
    /// Every channel and harmonic 0X…8X.
    pub deviations: Vec<Deviation>,
    /// Largest deviation over the allowance on 0X–4X (≤ 1 passes the criterion); `null` when
    /// nothing was compared (either side diverged: a stopped run has no harmonics).
    pub worst_over_allowance: Option<f64>,
    /// Why nothing was compared, when nothing was (then the command exits 3); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_compared: Option<String>,
    /// Full-order wall time over reduced wall time [-].
    pub speedup: f64,
}

fn channels(p: &PositionHarmonics) -> Vec<(String, &Vec<Harmonic>)> {
    let mut v = vec![(format!("{} horizontal", p.name), &p.horizontal), (format!("{} vertical", p.name), &p.vertical)];
    if let Some(a) = &p.axial {
        v.push((format!("{} axial", p.name), a));
    }
    if let Some(t) = &p.torsional {
        v.push((format!("{} torsion", p.name), t));
    }
    if let Some(c) = &p.control_current {
        v.push((format!("{} current horizontal", p.name), &c.horizontal));
        v.push((format!("{} current vertical", p.name), &c.vertical));
    }
    v
}

/// The larger of two deviations, NaN if either is (`f64::max` drops a NaN): a non-finite
/// deviation must fail a check, not pass it.
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Highest harmonic order the acceptance criterion judges.
pub const JUDGED_ORDERS: usize = 4;

/// The allowance of the reduced model's harmonic `order` of full-order amplitude `full` on a
/// channel of full-order 1X `a1` (`None` above 4X): for 1X–4X 2 % of the harmonic, or 0.1 % of
/// 1X where the harmonic is below 5 % of 1X; for 0X, the mean (signed: a static offset or twist),
/// the larger of 2 % of |0X| and 0.1 % of 1X, so that a mean far below the vibration is judged
/// on the vibration's scale.
pub fn allowance(order: usize, full: f64, a1: f64) -> Option<f64> {
    match order {
        0 => Some((0.02 * full.abs()).max(1e-3 * a1)),
        k if k <= JUDGED_ORDERS => Some(if full < 0.05 * a1 { 1e-3 * a1 } else { 0.02 * full }),
        _ => None,
    }
}

/// The deviations between two reports of the same case, and the worst ratio to the allowance.
pub fn deviations(full: &CaseReport, reduced: &CaseReport) -> (Vec<Deviation>, f64) {
    position_deviations(&full.positions, &reduced.positions)
}

/// The deviations of the positions `reduced` from the reference `full` (every channel, 0X…8X),
/// and the worst ratio to the reduced-model allowance on 0X–4X ([`allowance`]).
pub fn position_deviations(full: &[PositionHarmonics], reduced: &[PositionHarmonics]) -> (Vec<Deviation>, f64) {
    let mut out = Vec::new();
    let mut worst: f64 = 0.0;
    for (pf, pr) in full.iter().zip(reduced) {
        for ((name, hf), (_, hr)) in channels(pf).into_iter().zip(channels(pr)) {
            let a1 = hf[1].amplitude;
            for (f, r) in hf.iter().zip(hr.iter()) {
                let d = (r.amplitude - f.amplitude).abs();
                let within = allowance(f.order, f.amplitude, a1).map(|allow| {
                    // Both exactly zero (a healthy rotor's axial and torsion channels: no load
                    // drives them) is exact agreement, not 0/0.
                    worst = nan_max(worst, if d == 0.0 { 0.0 } else { d / allow });
                    d <= allow
                });
                out.push(Deviation {
                    channel: name.clone(),
                    order: f.order,
                    full: f.amplitude,
                    reduced: r.amplitude,
                    relative: d / f.amplitude.abs().max(f64::MIN_POSITIVE),
                    relative_to_1x: d / a1.abs().max(f64::MIN_POSITIVE),
                    within,
                });
            }
        }
    }
    (out, worst)
}

/// Why two reports cannot be compared, if they cannot: a side that diverged has no harmonics
/// (its `positions` are empty), and an empty deviation list compares nothing. `None` when there
/// is something to compare.
pub fn not_compared(full: &CaseReport, reduced: &CaseReport, deviations: &[Deviation]) -> Option<String> {
    let why = |side: &str, r: &CaseReport| {
        format!("the {side} diverged ({}): it has no harmonics", r.stats.failure.as_deref().unwrap_or("stopped"))
    };
    match (full.status == RunStatus::Diverged, reduced.status == RunStatus::Diverged) {
        (true, true) => Some(format!("{}; {}", why("full order", full), why("reduced model", reduced))),
        (true, false) => Some(why("full order", full)),
        (false, true) => Some(why("reduced model", reduced)),
        (false, false) if deviations.is_empty() => Some("no channel of the two runs could be compared".into()),
        _ => None,
    }
}

/// Text form of a comparison: the two runs, a table of every deviation, the verdict.
pub fn render_comparison(c: &Comparison) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: full order {:.2} s ({} revs, {}), reduced {} {:.2} s ({} revs, {}, {} modes): {:.1}x faster",
        c.full.model,
        c.full.wall_s,
        c.full.revs_to_steady,
        c.full.status.as_str(),
        c.reduced.reduced.as_ref().map(|r| r.precision.as_str()).unwrap_or("-"),
        c.reduced.wall_s,
        c.reduced.revs_to_steady,
        c.reduced.status.as_str(),
        c.reduced.reduced.as_ref().map(|r| r.mode_frequencies_hz.len()).unwrap_or(0),
        c.speedup
    );
    if !c.deviations.is_empty() {
        let _ = writeln!(s, "{:>22} {:>3} {:>11} {:>11} {:>10} {:>10}  criterion", "channel", "kX", "full", "reduced", "rel", "rel to 1X");
    }
    for d in &c.deviations {
        let _ = writeln!(
            s,
            "{:>22} {:>3} {:>11.4e} {:>11.4e} {:>10.2e} {:>10.2e}  {}",
            d.channel,
            d.order,
            d.full,
            d.reduced,
            d.relative,
            d.relative_to_1x,
            match d.within {
                Some(true) => "ok",
                Some(false) => "OUTSIDE",
                None => "",
            }
        );
    }
    match (c.not_compared.as_deref(), c.worst_over_allowance) {
        (None, Some(w)) => {
            let verdict = if w <= 1.0 { "passes" } else { "FAILS" };
            let _ = writeln!(s, "worst deviation on 0X-4X: {w:.3} of the allowance (<= 1 passes): {verdict}");
        }
        (why, _) => {
            let _ = writeln!(s, "NOT COMPARED: {}; no deviation, no pass", why.unwrap_or("nothing to compare"));
        }
    }
    s
}

impl Comparison {
    /// Run the case `rotor` on both models side by side (`opt` and `node` for the full order,
    /// `ro` for the reduced model, at the same node) and compare them. Every refusal comes
    /// before the full order's seconds of work: the reduced basis (a cutoff that keeps no mode,
    /// modes that need more than the largest step count) and its run settings are checked
    /// first.
    pub fn run(rotor: &Rotor, opt: &SteadyOptions, node: usize, ro: &ReducedOptions) -> Result<Comparison> {
        let t0 = std::time::Instant::now();
        let basis = crate::reduced::basis::build(rotor, ro.steps_per_rev, ro.truncation)?;
        crate::reduced::run::check_case(&basis, &ro.case)?;
        let (full, reduced) = std::thread::scope(|s| {
            let f = s.spawn(|| run_case(rotor, opt, node));
            let r = run_reduced_case_on(rotor, &basis, ro, t0);
            (f.join().map_err(|_| Error::Numerical("the full-order run panicked".into())), r)
        });
        let (full, _) = full??;
        let (reduced, _) = reduced?;
        let (deviations, worst) = deviations(&full, &reduced);
        let not_compared = not_compared(&full, &reduced, &deviations);
        let speedup = full.wall_s / reduced.wall_s.max(1e-9);
        let worst_over_allowance = if not_compared.is_none() { Some(worst) } else { None };
        Ok(Comparison { full, reduced, deviations, worst_over_allowance, not_compared, speedup })
    }

    /// `Err(Error::Flagged)` (exit code 3) when nothing was compared, either run is flagged
    /// ([`CaseReport::flag`]), or a deviation is outside the allowance (or NaN): a failed check,
    /// not a pass, as `validate` says it.
    pub fn flag(&self) -> Result<()> {
        if let Some(why) = &self.not_compared {
            return Err(Error::Flagged(format!("nothing compared: {why}")));
        }
        self.full.flag()?;
        self.reduced.flag()?;
        match self.worst_over_allowance {
            Some(w) if w <= 1.0 => Ok(()),
            w => Err(Error::Flagged(format!(
                "the reduced model is outside its allowance on 0X-4X: worst {} of the allowance (<= 1 passes)",
                w.map(|w| format!("{w:.3}")).unwrap_or("NaN".into())
            ))),
        }
    }
}

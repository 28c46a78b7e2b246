//! `rotorsweep compare`: the same case on the full order and on the reduced model, and the
//! deviation of every channel and harmonic (the reduced model's acceptance criterion of
//! `docs/REDUCED.md`: 1X–4X within 2 %, or within 0.1 % of the channel's 1X where the harmonic is
//! below 5 % of 1X).

use super::simulate::{configure, run_case, run_reduced_case, CaseReport, PositionHarmonics, ReducedArgs, RunArgs};
use super::{emit, load_model};
use crate::error::{Error, Result};
use crate::spectrum::Harmonic;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `rotorsweep compare` (those of `simulate`, less `--reduced` and `--orbit`).
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Model file (JSON); default: the embedded seed-paper rig.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Angle ψ of CR2 from CR1 [deg], positive in the direction of rotation.
    #[arg(long, allow_hyphen_values = true)]
    pub psi: Option<f64>,
    /// Crack depths A1,A2,... [m], one per crack of the model, comma-separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = super::simulate::parse_f64_trimmed)]
    pub depths: Option<Vec<f64>>,
    /// Node for the node harmonics (default: the last disc, D2).
    #[arg(long)]
    pub node: Option<usize>,
    /// Run options (both models).
    #[command(flatten)]
    pub run: RunArgs,
    /// Reduced-model options.
    #[command(flatten)]
    pub model_reduction: ReducedArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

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
    /// Within the acceptance criterion (1X–4X only; absent for 0X and 5X–8X).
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
    /// Largest deviation over the allowance on 1X–4X (≤ 1 passes the criterion).
    pub worst_over_allowance: f64,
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

/// The deviations between two reports of the same case, and the worst ratio to the allowance.
pub fn deviations(full: &CaseReport, reduced: &CaseReport) -> (Vec<Deviation>, f64) {
    position_deviations(&full.positions, &reduced.positions)
}

/// The deviations of the positions `reduced` from the reference `full` (every channel, 0X…8X),
/// and the worst ratio to the reduced-model allowance on 1X–4X.
pub fn position_deviations(full: &[PositionHarmonics], reduced: &[PositionHarmonics]) -> (Vec<Deviation>, f64) {
    let mut out = Vec::new();
    let mut worst: f64 = 0.0;
    for (pf, pr) in full.iter().zip(reduced) {
        for ((name, hf), (_, hr)) in channels(pf).into_iter().zip(channels(pr)) {
            let a1 = hf[1].amplitude;
            for (f, r) in hf.iter().zip(hr.iter()) {
                let d = (r.amplitude - f.amplitude).abs();
                let within = (1..=4).contains(&f.order).then(|| {
                    let allow = if f.amplitude < 0.05 * a1 { 1e-3 * a1 } else { 0.02 * f.amplitude };
                    worst = nan_max(worst, d / allow);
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

fn render(c: &Comparison) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: full order {:.2} s ({} revs, {}), reduced {:?} {:.2} s ({} revs, {}, {} modes): {:.1}x faster",
        c.full.model,
        c.full.wall_s,
        c.full.revs_to_steady,
        c.full.status.as_str(),
        c.reduced.reduced.as_ref().map(|r| r.precision),
        c.reduced.wall_s,
        c.reduced.revs_to_steady,
        c.reduced.status.as_str(),
        c.reduced.reduced.as_ref().map(|r| r.mode_frequencies_hz.len()).unwrap_or(0),
        c.speedup
    );
    let _ = writeln!(s, "{:>22} {:>3} {:>11} {:>11} {:>10} {:>10}  criterion", "channel", "kX", "full", "reduced", "rel", "rel to 1X");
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
    let _ = writeln!(s, "worst deviation on 1X-4X: {:.3} of the allowance (<= 1 passes)", c.worst_over_allowance);
    s
}

/// `rotorsweep compare`.
pub fn run(a: &CompareArgs) -> Result<()> {
    let base = load_model(&a.model)?;
    let rotor = configure(&base, a.psi, a.depths.as_deref())?;
    let opt = a.run.options(base.n_dof())?;
    let node = a.node.unwrap_or_else(|| rotor.response_point().1);
    let ro = a.model_reduction.options(&opt, node)?;
    let (full, reduced) = std::thread::scope(|s| {
        let f = s.spawn(|| run_case(&rotor, &opt, node));
        let r = run_reduced_case(&rotor, &ro);
        (f.join().map_err(|_| Error::Numerical("the full-order run panicked".into())), r)
    });
    let (full, _) = full??;
    let (reduced, _) = reduced?;
    let (deviations, worst) = deviations(&full, &reduced);
    let speedup = full.wall_s / reduced.wall_s.max(1e-9);
    let c = Comparison { full, reduced, deviations, worst_over_allowance: worst, speedup };
    emit(a.json, &c, render)?;
    c.full.flag()?;
    c.reduced.flag()
}

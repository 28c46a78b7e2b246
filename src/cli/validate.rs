//! `rotorsweep validate SWEEP.json`: a few points of a sweep on the chosen backend (`--backend
//! gpu` for the GPU; `auto` is the CPU for now), on the CPU f64 reduced model and on the full order, and the deviations per channel
//! and harmonic: the backend against the CPU reduced model (the same model: they agree to the
//! precision's rounding), and the CPU reduced model against the full order (the reduced model's
//! acceptance criterion, `docs/REDUCED.md`).

use super::compare::{nan_max, position_deviations, Deviation};
use super::emit;
use super::simulate::{run_case, PrecisionArg};
use super::sweep_run::{engine, BackendArg};
use crate::error::{Error, Result};
use crate::reduced::Precision;
use crate::sim::steady::SteadyOptions;
use crate::sweep::run::{run_points, Engine};
use crate::sweep::{Params, Sweep};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `rotorsweep validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The sweep file.
    pub sweep: PathBuf,
    /// Points checked, spread evenly over the sweep (the full order takes ~15 s each).
    #[arg(long, default_value_t = 3)]
    pub samples: i64,
    /// Backend under test.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Its precision.
    #[arg(long, value_enum, default_value_t = PrecisionArg::F32)]
    pub precision: PrecisionArg,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// One checked point.
#[derive(Debug, Serialize)]
pub struct PointCheck {
    /// Point index.
    pub id: usize,
    /// Its parameters.
    pub params: Params,
    /// Status on the backend, the CPU f64 reduced model and the full order.
    pub status: [String; 3],
    /// Backend vs CPU f64 reduced: every channel and harmonic.
    pub backend_vs_reduced: Vec<Deviation>,
    /// Largest relative deviation of 1X and 2X (harmonics below 5 % of 1X relative to 1X).
    pub backend_worst_1x_2x: f64,
    /// CPU f64 reduced vs full order.
    pub reduced_vs_full: Vec<Deviation>,
    /// Worst deviation over the reduced model's allowance on 1X–4X (≤ 1 passes).
    pub reduced_worst_over_allowance: f64,
}

/// The result of `validate`.
#[derive(Debug, Serialize)]
pub struct Validation {
    /// Backend and adapter under test.
    pub backend: String,
    /// Its precision.
    pub precision: Precision,
    /// The points.
    pub points: Vec<PointCheck>,
}

fn one_x_floor(d: &[Deviation]) -> f64 {
    // 1X and 2X: relative, or relative to the channel's 1X where the harmonic is below 5 % of it.
    d.iter()
        .filter(|x| x.order == 1 || x.order == 2)
        .map(|x| {
            if x.relative_to_1x == 0.0 {
                return 0.0;
            }
            // The channel's 1X: |Δ| / relative_to_1x, with |Δ| = relative × full.
            let one = x.relative * x.full / x.relative_to_1x;
            if x.full < 0.05 * one {
                x.relative_to_1x
            } else {
                x.relative
            }
        })
        .fold(0.0, nan_max)
}

/// `rotorsweep validate`.
pub fn run(a: &ValidateArgs) -> Result<()> {
    let sweep = Sweep::from_file(&a.sweep)?;
    let n = sweep.len();
    if !(1..=64).contains(&a.samples) {
        return Err(Error::invalid("--samples", a.samples, "must be in 1..=64"));
    }
    let k = (a.samples as usize).min(n);
    let ids: Vec<usize> = if k == 1 { vec![0] } else { (0..k).map(|i| i * (n - 1) / (k - 1)).collect() };
    let precision: Precision = a.precision.into();
    let eng = engine(a.backend, crate::gpu::shader::DEFAULT_WORKGROUP)?;
    let backend = format!("{} ({})", eng.name(), eng.describe());
    eprintln!("validating {k} of {n} points on {backend}, {precision:?}, against the CPU f64 reduced model and the full order");
    let (under_test, _) = run_points(&sweep, &ids, precision, &eng)?;
    let (reduced, _) = run_points(&sweep, &ids, Precision::F64, &Engine::Cpu)?;
    let r = &sweep.spec.run;
    let mut o = SteadyOptions::default();
    o.step.crack_mode = r.crack_mode;
    o.step.steps_per_rev = r.steps_per_rev.next_power_of_two();
    o.tolerance = r.tolerance;
    o.min_revs = r.min_revs;
    o.max_revs = r.max_revs;
    o.record_revs = r.record_revs;
    let mut points = Vec::new();
    for ((&id, t), red) in ids.iter().zip(&under_test).zip(&reduced) {
        let p = sweep.params(id);
        let rotor = sweep.full_rotor_of(&p)?;
        let (full, _) = run_case(&rotor, &o, sweep.node)?;
        let (bd, _) = position_deviations(&red.positions, &t.positions);
        let (rd, rw) = position_deviations(&full.positions, &red.positions);
        points.push(PointCheck {
            id,
            params: p,
            status: [t.status.as_str().into(), red.status.as_str().into(), full.status.as_str().into()],
            backend_worst_1x_2x: one_x_floor(&bd),
            backend_vs_reduced: bd,
            reduced_vs_full: rd,
            reduced_worst_over_allowance: rw,
        });
    }
    let v = Validation { backend, precision, points };
    emit(a.json, &v, render)?;
    // A failed check must not look like a pass: exit 3 (flagged) after the report.
    let failed: Vec<String> = v
        .points
        .iter()
        .filter(|p| {
            // NaN fails too: it compares as neither ≤ nor >.
            let within = |x: f64, limit: f64| x.partial_cmp(&limit).is_some_and(|o| o.is_le());
            // A point where nothing could be compared (every run diverged) is no pass either.
            p.status[0] != p.status[1]
                || p.status[1] != p.status[2]
                || p.backend_vs_reduced.is_empty()
                || p.reduced_vs_full.is_empty()
                || !within(p.backend_worst_1x_2x, BACKEND_TOLERANCE)
                || !within(p.reduced_worst_over_allowance, 1.0)
        })
        .map(|p| p.id.to_string())
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Flagged(format!(
            "validation failed at point(s) {}: statuses differ, nothing to compare (diverged), the backend is off the CPU f64 reduced model by more than {BACKEND_TOLERANCE:e} on 1X/2X of a channel, or the reduced model is outside its allowance against the full order",
            failed.join(", ")
        )))
    }
}

/// Largest 1X/2X deviation of the backend from the CPU f64 reduced model that passes: the f32
/// mirror's bound against f64 (`tests/reduced.rs`, issue 9).
const BACKEND_TOLERANCE: f64 = 1e-3;

fn render(v: &Validation) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "backend {} ({:?}) vs CPU f64 reduced vs full order", v.backend, v.precision);
    for p in &v.points {
        let _ = writeln!(
            s,
            "\npoint {} {}: status {} / {} / {}; backend vs reduced: worst 1X/2X {:.2e}; reduced vs full: {:.3} of the allowance (<= 1 passes)",
            p.id,
            serde_json::to_string(&p.params).unwrap_or_default(),
            p.status[0], p.status[1], p.status[2], p.backend_worst_1x_2x, p.reduced_worst_over_allowance
        );
        let _ = writeln!(
            s,
            "{:>22} {:>3} {:>11} {:>11} {:>11} {:>10} {:>10}",
            "channel", "kX", "full", "reduced", "backend", "red/full", "back/red"
        );
        for (r, b) in p.reduced_vs_full.iter().zip(&p.backend_vs_reduced) {
            let _ = writeln!(
                s,
                "{:>22} {:>3} {:>11.4e} {:>11.4e} {:>11.4e} {:>10.2e} {:>10.2e}",
                r.channel, r.order, r.full, r.reduced, b.reduced, r.relative, b.relative
            );
        }
    }
    s
}

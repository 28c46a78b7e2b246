//! `rotorsweep validate SWEEP.json`: a few points of a sweep on the chosen backend (`--backend
//! gpu` for the GPU; `auto` is the CPU for now), on the CPU f64 reduced model and on the full order, and the deviations per channel
//! and harmonic: the backend against the CPU reduced model (the same model: they agree to the
//! precision's rounding), and the CPU reduced model against the full order (the reduced model's
//! acceptance criterion, `docs/REDUCED.md`).

use super::emit;
use super::simulate::PrecisionArg;
use super::sweep_run::{engine, BackendArg};
use clap::Args;
use rotorsweep::compare::{nan_max, position_deviations, Deviation};
use rotorsweep::engine::Engine;
use rotorsweep::error::{Error, Result};
use rotorsweep::reduced::Precision;
use rotorsweep::report::run_case;
use rotorsweep::sim::steady::SteadyOptions;
use rotorsweep::sweep::run::run_points;
use rotorsweep::sweep::{Params, Sweep};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `rotorsweep validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The sweep file.
    pub sweep: PathBuf,
    /// Points checked, spread evenly over the sweep (the full order takes 2–10 s each at 18.1–1000 rad/s).
    #[arg(long, default_value_t = 3)]
    pub samples: i64,
    /// The points to check instead, by id: a comma-separated list of ids and inclusive ranges
    /// (`0,7,100-103`), at most 64 points, in the order given.
    #[arg(long, conflicts_with = "samples")]
    pub ids: Option<String>,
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
    /// Largest relative deviation of 1X and 2X (harmonics below 5 % of 1X relative to 1X); null
    /// when nothing was compared (either run diverged).
    pub backend_worst_1x_2x: Option<f64>,
    /// CPU f64 reduced vs full order.
    pub reduced_vs_full: Vec<Deviation>,
    /// Worst deviation over the reduced model's allowance on 0X–4X (≤ 1 passes); null when
    /// nothing was compared (either run diverged).
    pub reduced_worst_over_allowance: Option<f64>,
    /// Why the point fails (empty: it passes).
    pub failures: Vec<String>,
}

/// The result of `validate`.
#[derive(Debug, Serialize)]
pub struct Validation {
    /// Backend and adapter under test.
    pub backend: String,
    /// Its precision (`f32` or `f64`).
    pub precision: String,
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

/// Most points one `validate` checks.
const MAX_POINTS: usize = 64;

/// The point ids of `--ids` (`0,7,100-103`: ids and inclusive ranges) in a sweep of `n` points,
/// in the order given: each in `0..n`, none twice, at most [`MAX_POINTS`].
fn point_ids(list: &str, n: usize) -> Result<Vec<usize>> {
    let bad = |part: &str, why: String| Error::invalid("--ids", part, why);
    let id = |part: &str, t: &str| -> Result<usize> {
        let v: usize =
            t.trim().parse().map_err(|_| bad(part, "must be point ids (integers >= 0) or ranges A-B, comma-separated".into()))?;
        if v >= n {
            return Err(bad(part, format!("must be point ids in 0..{n} (the sweep has {n} points)")));
        }
        Ok(v)
    };
    let mut ids: Vec<usize> = Vec::new();
    for part in list.split(',') {
        let (lo, hi) = match part.split_once('-') {
            Some((a, b)) => (id(part, a)?, id(part, b)?),
            None => (id(part, part)?, id(part, part)?),
        };
        if lo > hi {
            return Err(bad(part, "a range A-B must have A <= B".into()));
        }
        if ids.len() + (hi - lo + 1) > MAX_POINTS {
            return Err(bad(list, format!("at most {MAX_POINTS} points (the full order takes 2–10 s each at 18.1–1000 rad/s)")));
        }
        for v in lo..=hi {
            if ids.contains(&v) {
                return Err(bad(part, format!("names point {v} twice")));
            }
            ids.push(v);
        }
    }
    Ok(ids)
}

/// `rotorsweep validate`.
pub fn run(a: &ValidateArgs) -> Result<()> {
    let sweep = Sweep::from_file(&a.sweep)?;
    // The simulator is validated, not the sensors: every run here reports the clean values.
    let mut sweep = sweep;
    sweep.sensors = None;
    let n = sweep.len();
    let ids = match &a.ids {
        Some(list) => point_ids(list, n)?,
        None => {
            if !(1..=MAX_POINTS as i64).contains(&a.samples) {
                return Err(Error::invalid("--samples", a.samples, format!("must be in 1..={MAX_POINTS}")));
            }
            let k = (a.samples as usize).min(n);
            if k == 1 {
                vec![0]
            } else {
                (0..k).map(|i| i * (n - 1) / (k - 1)).collect()
            }
        }
    };
    let k = ids.len();
    let precision: Precision = a.precision.into();
    let eng = engine(a.backend, rotorsweep::gpu::shader::DEFAULT_WORKGROUP)?;
    let backend = format!("{} ({})", eng.name(), eng.describe());
    rotorsweep::note!("validating {k} of {n} points on {backend}, {precision:?}, against the CPU f64 reduced model and the full order");
    let r = &sweep.spec.run;
    let mut o = SteadyOptions::default();
    o.step.crack_mode = r.crack_mode;
    o.step.steps_per_rev = r.steps_per_rev.next_power_of_two();
    o.tolerance = r.tolerance;
    o.min_revs = r.min_revs;
    o.max_revs = r.max_revs;
    o.record_revs = r.record_revs;
    // The sweep's own checks first, named by their JSON paths as `run` makes them (every basis
    // setting of the sweep, not only the points checked here: a gravity scale that saturates an
    // AMB is `grid.gravity_scale[j]`, not the model's AMB).
    rotorsweep::sweep::run::Runner::new(&sweep, Precision::F64, &Engine::Cpu).precheck()?;
    // Every full-order refusal before any run (the step rule and the record size of each point).
    let rotors = ids.iter().map(|&id| full_order_checked(&sweep, id, &o)).collect::<Result<Vec<_>>>()?;
    let (under_test, _) = run_points(&sweep, &ids, precision, &eng)?;
    let (reduced, _) = run_points(&sweep, &ids, Precision::F64, &Engine::Cpu)?;
    let mut points = Vec::new();
    for (((&id, t), red), rotor) in ids.iter().zip(&under_test).zip(&reduced).zip(&rotors) {
        let (full, _) = run_case(rotor, &o, sweep.node)?;
        let (bd, _) = position_deviations(&red.positions, &t.positions);
        let (rd, rw) = position_deviations(&full.positions, &red.positions);
        let status: [String; 3] = [t.status.as_str().into(), red.status.as_str().into(), full.status.as_str().into()];
        let backend_worst = (!bd.is_empty()).then(|| one_x_floor(&bd));
        let reduced_worst = (!rd.is_empty()).then_some(rw);
        let failures = failures(&status, backend_worst, reduced_worst);
        points.push(PointCheck {
            id,
            params: sweep.params(id),
            status,
            backend_worst_1x_2x: backend_worst,
            backend_vs_reduced: bd,
            reduced_vs_full: rd,
            reduced_worst_over_allowance: reduced_worst,
            failures,
        });
    }
    let v = Validation { backend, precision: precision_name(precision).into(), points };
    emit(a.json, &v, render)?;
    // A failed check must not look like a pass: exit 3 (flagged) after the report.
    let failed: Vec<String> =
        v.points.iter().filter(|p| !p.failures.is_empty()).map(|p| format!("{} ({})", p.id, p.failures.join("; "))).collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Flagged(format!("validation failed at point(s) {}", failed.join(", "))))
    }
}

fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    }
}

/// The full-order rotor of point `id`, after the checks the full order makes before it runs
/// (the step rule, the record's size), named in the sweep file's terms.
fn full_order_checked(sweep: &Sweep, id: usize, o: &SteadyOptions) -> Result<rotorsweep::model::Rotor> {
    let rotor = sweep.full_rotor_of(&sweep.params(id))?;
    let asm = rotorsweep::model::assembly::Assembly::new(&rotor);
    let st = rotorsweep::model::statics::equilibrium(&rotor, &asm)?;
    let rule = rotorsweep::sim::steady::step_rule(&rotor, &asm, &st, o.step.steps_per_rev).map_err(|e| match e {
        Error::Invalid { value, allowed, .. } => {
            Error::Invalid { field: "run.steps_per_rev".into(), value, allowed: format!("{allowed} (validate's full order at point {id})") }
        }
        other => other,
    })?;
    let bytes = rotorsweep::sim::steady::record_bytes(rotor.n_dof(), rule.steps_per_rev, o.record_revs);
    if bytes > rotorsweep::sim::steady::MAX_RECORD_BYTES {
        return Err(Error::invalid(
            "run.record_revs",
            o.record_revs,
            format!(
                "validate's full order at point {id} would record {:.2} GB at {} steps per revolution",
                bytes as f64 / 1e9,
                rule.steps_per_rev
            ),
        ));
    }
    Ok(rotor)
}

/// Why a point fails: each reason that applies, in words.
fn failures(status: &[String; 3], backend: Option<f64>, reduced: Option<f64>) -> Vec<String> {
    // NaN fails too: it compares as neither ≤ nor >.
    let within = |x: f64, limit: f64| x.partial_cmp(&limit).is_some_and(|o| o.is_le());
    let mut f = Vec::new();
    if status[0] != status[1] || status[1] != status[2] {
        f.push(format!("statuses differ: backend {}, reduced {}, full order {}", status[0], status[1], status[2]));
    }
    match backend {
        None => f.push("backend vs reduced: nothing compared (a run diverged)".into()),
        Some(b) if !within(b, BACKEND_TOLERANCE) => {
            f.push(format!("backend off the CPU f64 reduced model by {b:.2e} on 1X/2X (> {BACKEND_TOLERANCE:e})"))
        }
        _ => {}
    }
    match reduced {
        None => f.push("reduced vs full order: nothing compared (a run diverged)".into()),
        Some(r) if !within(r, 1.0) => f.push(format!("reduced model at {r:.3} of its allowance against the full order (> 1)")),
        _ => {}
    }
    f
}

/// Largest 1X/2X deviation of the backend from the CPU f64 reduced model that passes: the f32
/// mirror's bound against f64 (`tests/reduced.rs`, issue 9).
const BACKEND_TOLERANCE: f64 = 1e-3;

fn render(v: &Validation) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "backend {} ({}) vs CPU f64 reduced vs full order", v.backend, v.precision);
    for p in &v.points {
        let worst = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map(f).unwrap_or_else(|| "NOT COMPARED (a run diverged)".into());
        let _ = writeln!(
            s,
            "\npoint {} {}: status {} / {} / {}; backend vs reduced: {}; reduced vs full: {}",
            p.id,
            serde_json::to_string(&p.params).unwrap_or_default(),
            p.status[0],
            p.status[1],
            p.status[2],
            worst(p.backend_worst_1x_2x, &|b| format!("worst 1X/2X {b:.2e} (<= {BACKEND_TOLERANCE:e} passes)")),
            worst(p.reduced_worst_over_allowance, &|r| format!("{r:.3} of the allowance (<= 1 passes)")),
        );
        let _ = writeln!(s, "{}", if p.failures.is_empty() { "  PASS".to_string() } else { format!("  FAIL: {}", p.failures.join("; ")) });
        for (name, rows, a, b) in [
            ("reduced vs full order", &p.reduced_vs_full, "full", "reduced"),
            ("backend vs reduced", &p.backend_vs_reduced, "reduced", "backend"),
        ] {
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(s, "  {name}:\n{:>22} {:>3} {:>11} {:>11} {:>10}", "channel", "kX", a, b, "relative");
            for d in rows.iter() {
                let _ = writeln!(s, "{:>22} {:>3} {:>11.4e} {:>11.4e} {:>10.2e}", d.channel, d.order, d.full, d.reduced, d.relative);
            }
        }
    }
    s
}

//! `rotorsweep simulate`: one full-order steady-state run, with the harmonics 0X…8X of the
//! horizontal, vertical, axial and torsional motion at a node (default D2) and at both AMB sensors.

use super::{emit, load_model};
use crate::error::{Error, Result};
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::{limits, Rotor};
use crate::reduced::prepare::CaseOptions;
use crate::reduced::{Precision, ReducedOptions, ReducedRun, Truncation};
pub use crate::report::{psi_of, reduced_positions, ControlCurrent, Orbit, PositionHarmonics};
use crate::sim::crack::CrackMode;
use crate::sim::integrator::RunStats;
use crate::sim::steady::{self, RunStatus, SteadyOptions, SteadyRun};
use crate::spectrum::{harmonics, Harmonic};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// The phase convention written with every case.
pub const PHASE_ORIGIN: &str =
    "t = 0 at the first recorded sample, a whole revolution: shaft angle 0, CR1's mouth and the unbalance toward +z; x(t) = sum A_k cos(k w t + phase_k)";

/// Highest harmonic order reported.
pub const MAX_ORDER: usize = 8;

/// `--crack-mode` values: the CLI's names for [`CrackMode`] (clap stays in `cli`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CrackModeArg {
    /// Open part from the sign of the mode-I SIF along the front (crack closure line).
    Breathing,
    /// Always fully open (a gaping crack).
    Open,
    /// Ignored (intact shaft).
    Closed,
}

impl From<CrackModeArg> for CrackMode {
    fn from(a: CrackModeArg) -> Self {
        match a {
            CrackModeArg::Breathing => CrackMode::Breathing,
            CrackModeArg::Open => CrackMode::Open,
            CrackModeArg::Closed => CrackMode::Closed,
        }
    }
}

/// Run options shared by `simulate` and `paper`.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Crack behaviour.
    #[arg(long, value_enum, default_value_t = CrackModeArg::Breathing)]
    pub crack_mode: CrackModeArg,
    /// Time steps per revolution (power of two, 64…65536; 512 ⇒ 0.70° per step). The full order
    /// raises it to 10 steps per period of the fastest AMB closed-loop mode (66.9 Hz on the
    /// default rig: at least 256 at 18.1 rad/s, 16384 at 0.5 rad/s; docs/SIMULATION.md).
    #[arg(long, default_value_t = 512)]
    pub steps_per_rev: usize,
    /// Recorded revolutions (power of two, 1…64).
    #[arg(long, default_value_t = 4)]
    pub record_revs: usize,
    /// Steady-state tolerance: revolution-to-revolution change over peak-to-peak, every monitored direction.
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
    /// Maximum revolutions before recording (the run is flagged not steady beyond it).
    #[arg(long, default_value_t = 600)]
    pub max_revs: usize,
    /// HHT-α parameter in [−1/3, 0].
    #[arg(long, default_value_t = -0.05, allow_hyphen_values = true)]
    pub hht_alpha: f64,
}

impl RunArgs {
    /// Steady-state options for a rotor of `n_dof` DOFs, checked with the flags' names.
    pub fn options(&self, n_dof: usize) -> Result<SteadyOptions> {
        let n = self.steps_per_rev;
        if !(n.is_power_of_two() && (64..=65536).contains(&n)) {
            return Err(Error::invalid("--steps-per-rev", n, "must be a power of two in 64..=65536"));
        }
        let r = self.record_revs;
        if !(r.is_power_of_two() && (1..=64).contains(&r)) {
            return Err(Error::invalid("--record-revs", r, "must be a power of two in 1..=64"));
        }
        let bytes = steady::record_bytes(n_dof, n, r);
        if bytes > steady::MAX_RECORD_BYTES {
            return Err(Error::invalid(
                "--steps-per-rev x --record-revs",
                format!("{n} x {r}"),
                format!(
                    "the recorded time series of all {n_dof} DOFs would take {:.2} GB, more than the {:.2} GB allowed: lower either",
                    bytes as f64 / 1e9,
                    steady::MAX_RECORD_BYTES as f64 / 1e9
                ),
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(Error::invalid("--tolerance", limits::num(self.tolerance), "must be in (0, 1)"));
        }
        if !(1..=100_000).contains(&self.max_revs) {
            return Err(Error::invalid("--max-revs", self.max_revs, "must be in 1..=100000"));
        }
        if n.saturating_mul(self.max_revs) > steady::MAX_STEPS {
            return Err(Error::invalid(
                "--steps-per-rev x --max-revs",
                format!("{n} x {}", self.max_revs),
                format!("must be at most {} steps (about an hour of the full-order model)", steady::MAX_STEPS),
            ));
        }
        if !(-1.0 / 3.0..=0.0).contains(&self.hht_alpha) {
            return Err(Error::invalid("--hht-alpha", limits::num(self.hht_alpha), "must be in [-1/3, 0]"));
        }
        let mut o = SteadyOptions::default();
        o.step.crack_mode = self.crack_mode.into();
        o.step.steps_per_rev = n;
        o.step.alpha = self.hht_alpha;
        o.record_revs = r;
        o.tolerance = self.tolerance;
        o.max_revs = self.max_revs;
        Ok(o)
    }
}

/// Arguments of `rotorsweep simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Model file (JSON); default: the embedded seed-paper rig.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Angle ψ of CR2 from CR1 [deg], positive in the direction of rotation.
    #[arg(long, allow_hyphen_values = true)]
    pub psi: Option<f64>,
    /// Crack depths A1,A2,... [m], one per crack of the model, comma-separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = parse_f64_trimmed)]
    pub depths: Option<Vec<f64>>,
    /// Node for the node harmonics (default: the last disc, D2).
    #[arg(long)]
    pub node: Option<usize>,
    /// Run options.
    #[command(flatten)]
    pub run: RunArgs,
    /// Run the reduced (modal) model instead of the full order (same JSON; `docs/REDUCED.md`).
    #[arg(long)]
    pub reduced: bool,
    /// Reduced-model options.
    #[command(flatten)]
    pub model_reduction: ReducedArgs,
    /// Include one revolution of the orbit of every position in the JSON (every step of the full
    /// order; 64 samples, every N/64-th step, with `--reduced`).
    #[arg(long)]
    pub orbit: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `--precision` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrecisionArg {
    /// Single precision: the CPU mirror of the WGSL kernel.
    F32,
    /// Double precision: the reduced model's reference.
    F64,
}

impl From<PrecisionArg> for Precision {
    fn from(a: PrecisionArg) -> Self {
        match a {
            PrecisionArg::F32 => Precision::F32,
            PrecisionArg::F64 => Precision::F64,
        }
    }
}

/// Options of the reduced model (`simulate --reduced`, `compare`).
#[derive(Debug, Args, Clone)]
pub struct ReducedArgs {
    /// Precision of the reduced model's kernel.
    #[arg(long, value_enum)]
    pub precision: Option<PrecisionArg>,
    /// Keep the lowest N undamped modes (1…32); default: every mode the step integrates stably.
    #[arg(long, conflicts_with = "cutoff_hz")]
    pub modes: Option<usize>,
    /// Keep the modes up to this frequency [Hz]; the step is refined if they need it.
    #[arg(long, allow_hyphen_values = true)]
    pub cutoff_hz: Option<f64>,
    /// Local-force iterations per RK4 stage (1…64; default 2, enough: docs/REDUCED.md).
    #[arg(long)]
    pub crack_iterations: Option<usize>,
    /// Transient revolutions that may end with a restart of the slow modes on their periodic
    /// response (0…64; default 16; 0: off, the plain transient: docs/REDUCED.md §4).
    #[arg(long)]
    pub periodic_starts: Option<usize>,
}

impl ReducedArgs {
    fn given(&self) -> bool {
        self.precision.is_some()
            || self.modes.is_some()
            || self.cutoff_hz.is_some()
            || self.crack_iterations.is_some()
            || self.periodic_starts.is_some()
    }

    /// The reduced-model options for run settings `o` at `node`.
    pub fn options(&self, o: &SteadyOptions, node: usize) -> Result<ReducedOptions> {
        let n = o.step.steps_per_rev;
        if n < crate::reduced::basis::MIN_STEPS_PER_REV {
            return Err(Error::invalid(
                "--steps-per-rev",
                n,
                format!("the reduced model needs at least {} steps per revolution", crate::reduced::basis::MIN_STEPS_PER_REV),
            ));
        }
        // Every reduced option is checked here, before any computation (the basis, the full
        // order of `compare`): a refusal after seconds of work is a late refusal. The ranges are
        // those the basis and the kernel enforce (`reduced::basis`, `reduced::prepare`).
        if let Some(m) = self.modes {
            let max = crate::reduced::basis::MAX_MODES;
            if !(1..=max).contains(&m) {
                return Err(Error::invalid("--modes", m, format!("must be in 1..={max}")));
            }
        }
        if let Some(f) = self.cutoff_hz {
            if !(f.is_finite() && f > 0.0 && f <= 1e6) {
                return Err(Error::invalid("--cutoff-hz", limits::num(f), "must be in (0, 1e6] Hz"));
            }
        }
        if let Some(k) = self.crack_iterations {
            if !(1..=64).contains(&k) {
                return Err(Error::invalid("--crack-iterations", k, "must be in 1..=64"));
            }
        }
        if let Some(p) = self.periodic_starts {
            let max = crate::reduced::prepare::MAX_PERIODIC_STARTS;
            if p > max {
                return Err(Error::invalid("--periodic-starts", p, format!("must be in 0..={max}")));
            }
        }
        let truncation = match (self.modes, self.cutoff_hz) {
            (Some(m), _) => Truncation::Modes(m),
            (None, Some(f)) => Truncation::CutoffHz(f),
            (None, None) => Truncation::StepLimit,
        };
        Ok(ReducedOptions {
            steps_per_rev: n,
            truncation,
            precision: match self.precision.unwrap_or(PrecisionArg::F64) {
                PrecisionArg::F32 => Precision::F32,
                PrecisionArg::F64 => Precision::F64,
            },
            case: CaseOptions {
                crack_mode: o.step.crack_mode,
                iterations: self.crack_iterations.unwrap_or(crate::reduced::prepare::DEFAULT_ITERATIONS),
                tolerance: o.tolerance,
                min_revs: o.min_revs,
                max_revs: o.max_revs,
                record_revs: o.record_revs,
                p_scale: 1.0,
                d_scale: 1.0,
                node,
                periodic_starts: self.periodic_starts.unwrap_or(crate::reduced::prepare::DEFAULT_PERIODIC_STARTS),
            },
            chunk: crate::reduced::run::DEFAULT_CHUNK,
        })
    }
}

/// What the reduced model adds to a case's record.
#[derive(Debug, Clone, Serialize)]
pub struct ReducedInfo {
    /// Kernel precision.
    pub precision: Precision,
    /// Undamped frequencies of the kept modes [Hz].
    pub mode_frequencies_hz: Vec<f64>,
    /// A free rotor's rigid-body modes (`axial`, `torsional`), left out of the basis: no load of
    /// the model acts along them, so they stay at rest (as in the full order). Empty otherwise.
    pub rigid_body_modes: Vec<crate::model::rigid::RigidKind>,
    /// Steady-state tolerance applied [-]: the requested one, raised in f32 to its rounding
    /// floor of 1e-4 (`docs/REDUCED.md` §4).
    pub tolerance: f64,
    /// Local-force iterations per RK4 stage.
    pub iterations_per_stage: usize,
    /// Closure lines with more than two open intervals (merged).
    pub closure_overflows: u64,
    /// Wall time of the integration alone [s].
    pub integrate_s: f64,
}

/// A float with surrounding spaces allowed (`--depths " 0.01 , 0.01 "`).
pub fn parse_f64_trimmed(s: &str) -> std::result::Result<f64, String> {
    s.trim().parse().map_err(|_| format!("{s:?} is not a number (depths in m, comma-separated)"))
}

/// The last recorded revolution at `node` (the reduced model's decimated orbit is of the last
/// recorded revolution too).
fn orbit(run: &SteadyRun, node: usize) -> Orbit {
    let (n, revs) = (run.samples_per_rev, run.revs.max(1));
    let last = (revs - 1) * n..revs * n;
    Orbit { y: signal(run, index(node, UY))[last.clone()].to_vec(), z: signal(run, index(node, UZ))[last].to_vec() }
}

/// Add the one-revolution orbits to every position of a report.
pub fn add_orbits(report: &mut CaseReport, run: &SteadyRun) {
    for p in &mut report.positions {
        p.orbit = Some(orbit(run, p.node));
    }
}

/// The result of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseReport {
    /// Model name.
    pub model: String,
    /// ψ [deg] in [0, 360) (angle of the second crack from the first); absent unless the model
    /// has two cracks or more.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<f64>,
    /// Crack depths [m].
    pub depths_m: Vec<f64>,
    /// Crack mode.
    pub crack_mode: CrackMode,
    /// Speed [rad/s].
    pub speed_rad_s: f64,
    /// Time step [s].
    pub time_step_s: f64,
    /// Steps per revolution (= samples per revolution of the record).
    pub steps_per_rev: usize,
    /// The full order's step rule, present only when it raised the requested steps per
    /// revolution (to resolve the fastest AMB closed-loop mode, `docs/SIMULATION.md`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_raised: Option<crate::sim::steady::StepRule>,
    /// Recorded revolutions.
    pub record_revs: usize,
    /// Revolutions integrated before the record.
    pub revs_to_steady: usize,
    /// What the result is worth: `ok`, `not_steady`, `touchdown` or `diverged` (then
    /// `positions` is empty: a stopped run has no record).
    pub status: RunStatus,
    /// Steady-state tolerance met.
    pub steady: bool,
    /// Last revolution-to-revolution change per monitored direction [-].
    pub last_change: Vec<(String, f64)>,
    /// Iteration counters and flags (touchdown, divergence).
    pub stats: RunStats,
    /// Mean Newton/crack iterations per step.
    pub mean_iterations: f64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Phase convention.
    pub phase_origin: &'static str,
    /// Harmonics at the node and at the AMB sensors (empty when the run diverged).
    pub positions: Vec<PositionHarmonics>,
    /// The reduced model's settings (reduced runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduced: Option<ReducedInfo>,
}

impl CaseReport {
    /// `Err(Error::Flagged)` (exit code 3) unless the status is `ok`.
    pub fn flag(&self) -> Result<()> {
        match self.status {
            RunStatus::Ok => Ok(()),
            st => Err(Error::Flagged(format!(
                "{} (psi = {}): status {}{}{}",
                self.model,
                self.psi_deg.map(|p| format!("{p:.1} deg")).unwrap_or("-".into()),
                st.as_str(),
                self.stats.failure.as_deref().map(|f| format!(", {f}")).unwrap_or_default(),
                if self.stats.touchdown { format!(", touchdown at {}", self.stats.touchdown_bearings.join(", ")) } else { String::new() },
            ))),
        }
    }
}

/// Apply `--psi` and `--depths` to a rotor (re-validated).
pub fn configure(rotor: &Rotor, psi_deg: Option<f64>, depths: Option<&[f64]>) -> Result<Rotor> {
    let mut spec = rotor.spec.clone();
    if let Some(psi) = psi_deg {
        crate::model::psi::check("--psi", psi)?;
        if spec.cracks.len() < 2 {
            return Err(Error::invalid("--psi", psi, format!("needs a model with two cracks (this one has {})", spec.cracks.len())));
        }
        spec.cracks[1].angle = crate::model::psi::cr2_angle(spec.cracks[0].angle, psi);
    }
    if let Some(d) = depths {
        if d.len() != spec.cracks.len() {
            return Err(Error::invalid("--depths", format!("{d:?}"), format!("must list one depth [m] per crack ({})", spec.cracks.len())));
        }
        for (k, (c, &a)) in spec.cracks.iter_mut().zip(d).enumerate() {
            let half = 0.5 * rotor.element_diameter[c.element - 1];
            if !(a.is_finite() && a > 0.0 && a <= half) {
                return Err(Error::invalid(
                    "--depths",
                    a,
                    format!(
                        "depth {} (crack {}, element {} (1-based)) must be in (0, {half}] m (half the shaft diameter)",
                        k + 1,
                        c.name,
                        c.element
                    ),
                ));
            }
            c.depth = a;
        }
    }
    Rotor::new(spec)
}

fn signal(run: &SteadyRun, dof: usize) -> Vec<f64> {
    run.record.row(dof).iter().copied().collect()
}

/// Harmonics at `node` (with axial and torsion) and at every AMB.
pub fn positions(rotor: &Rotor, run: &SteadyRun, node: usize) -> Vec<PositionHarmonics> {
    let h = |d: usize| harmonics(&signal(run, d), run.revs, MAX_ORDER);
    let name = rotor.node_name(node);
    let mut out = vec![PositionHarmonics {
        name,
        node,
        horizontal: h(index(node, UY)),
        vertical: h(index(node, UZ)),
        axial: Some(h(index(node, UX))),
        torsional: Some(h(index(node, TX))),
        control_current: None,
        orbit: None,
    }];
    let current = |row: usize| -> Vec<Harmonic> {
        let s: Vec<f64> = run.currents.row(row).iter().copied().collect();
        harmonics(&s, run.revs, MAX_ORDER)
    };
    for (i, a) in rotor.spec.ambs.iter().enumerate() {
        out.push(PositionHarmonics {
            name: a.name.clone(),
            node: a.node,
            horizontal: h(index(a.node, UY)),
            vertical: h(index(a.node, UZ)),
            axial: None,
            torsional: None,
            control_current: Some(ControlCurrent { horizontal: current(2 * i), vertical: current(2 * i + 1) }),
            orbit: None,
        });
    }
    out
}

/// Run one case and summarize it.
pub fn run_case(rotor: &Rotor, opt: &SteadyOptions, node: usize) -> Result<(CaseReport, SteadyRun)> {
    if node >= rotor.n_nodes() {
        return Err(Error::invalid("--node", node, format!("must be a node index in 0..={}", rotor.n_nodes() - 1)));
    }
    let run = steady::run(rotor, opt)?;
    let psi = psi_of(rotor);
    let report = CaseReport {
        model: rotor.spec.name.clone(),
        psi_deg: psi,
        depths_m: rotor.spec.cracks.iter().map(|c| c.depth).collect(),
        crack_mode: opt.step.crack_mode,
        speed_rad_s: rotor.spec.speed,
        time_step_s: run.dt,
        steps_per_rev: run.samples_per_rev,
        step_raised: (run.step_rule.steps_per_rev != run.step_rule.requested_steps_per_rev).then(|| run.step_rule.clone()),
        record_revs: run.revs,
        revs_to_steady: run.revs_to_steady,
        status: run.status(),
        steady: run.steady,
        last_change: run.last_change.clone(),
        stats: run.stats.clone(),
        mean_iterations: run.stats.iterations as f64 / run.stats.steps.max(1) as f64,
        wall_s: run.wall_s,
        phase_origin: PHASE_ORIGIN,
        positions: if run.status() == RunStatus::Diverged { Vec::new() } else { positions(rotor, &run, node) },
        reduced: None,
    };
    Ok((report, run))
}

/// Run one case on the reduced model and summarize it in the full order's format.
pub fn run_reduced_case(rotor: &Rotor, opt: &ReducedOptions) -> Result<(CaseReport, ReducedRun)> {
    let run = crate::reduced::run::run(rotor, opt)?;
    Ok((reduced_report(rotor, opt.case.crack_mode, opt.case.node, &run), run))
}

/// As [`run_reduced_case`] on a basis built beforehand (`compare` builds it first, so that a
/// refusal of the basis, e.g. a `--cutoff-hz` below the lowest mode, comes before the full
/// order); `t0` is when the basis build started (the reported wall time includes it).
pub fn run_reduced_case_on(
    rotor: &Rotor,
    basis: &crate::reduced::Basis,
    opt: &ReducedOptions,
    t0: std::time::Instant,
) -> Result<(CaseReport, ReducedRun)> {
    let run = crate::reduced::run::run_on(rotor, basis, opt, t0)?;
    Ok((reduced_report(rotor, opt.case.crack_mode, opt.case.node, &run), run))
}

/// A reduced run summarized in the full order's format.
pub fn reduced_report(rotor: &Rotor, crack_mode: CrackMode, node: usize, run: &ReducedRun) -> CaseReport {
    CaseReport {
        model: rotor.spec.name.clone(),
        psi_deg: psi_of(rotor),
        depths_m: rotor.spec.cracks.iter().map(|c| c.depth).collect(),
        crack_mode,
        speed_rad_s: rotor.spec.speed,
        time_step_s: run.h,
        steps_per_rev: run.steps_per_rev,
        step_raised: None,
        record_revs: run.record_revs,
        revs_to_steady: run.revs_to_steady,
        status: run.status(),
        steady: run.steady,
        last_change: run.last_change.clone(),
        stats: run.stats.clone(),
        mean_iterations: run.stats.iterations as f64 / run.stats.steps.max(1) as f64,
        wall_s: run.wall_s,
        phase_origin: PHASE_ORIGIN,
        positions: reduced_positions(rotor, node, run),
        reduced: Some(ReducedInfo {
            precision: run.precision,
            mode_frequencies_hz: run.frequencies_hz.clone(),
            rigid_body_modes: run.rigid_body_modes.clone(),
            tolerance: run.tolerance,
            iterations_per_stage: run.iterations,
            closure_overflows: run.overflow,
            integrate_s: run.integrate_s,
        }),
    }
}

/// Text table of one case.
pub fn render_case(r: &CaseReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: psi = {}, depths {:?} m, {:?} cracks, {} steps/rev (h = {:.3e} s); steady after {} revs ({}), {} steps, {:.2} iterations/step (max {}), wall {:.2} s{}{}",
        r.model,
        r.psi_deg.map(|p| format!("{p:.1} deg")).unwrap_or("-".into()),
        r.depths_m,
        r.crack_mode,
        r.steps_per_rev,
        r.time_step_s,
        r.revs_to_steady,
        match (r.steady, &r.reduced) {
            (true, Some(info)) => format!("tolerance {:e} met", info.tolerance),
            (true, None) => "tolerance met".to_string(),
            _ => "NOT steady".to_string(),
        },
        r.stats.steps,
        r.mean_iterations,
        r.stats.max_iterations_in_step,
        r.wall_s,
        if r.stats.touchdown { format!(", TOUCHDOWN at {}", r.stats.touchdown_bearings.join(", ")) } else { String::new() },
        if r.stats.diverged { ", DIVERGED" } else { "" },
    );
    if let Some(rule) = &r.step_raised {
        let _ = writeln!(
            s,
            "steps per revolution raised from {} to {}: 10 steps per period of the fastest AMB closed-loop mode ({:.1} Hz)",
            rule.requested_steps_per_rev,
            rule.steps_per_rev,
            rule.amb_mode_hz.unwrap_or(0.0)
        );
    }
    if r.positions.is_empty() {
        let _ = writeln!(s, "no harmonics: the run DIVERGED ({})", r.stats.failure.as_deref().unwrap_or("stopped"));
        return s;
    }
    if r.status != RunStatus::Ok {
        let _ = writeln!(s, "WARNING: status {}: these harmonics are not those of a valid steady state", r.status.as_str());
    }
    let _ = writeln!(s, "harmonic amplitudes (0X = mean) [m, rad]:");
    let hdr: Vec<String> = (0..=MAX_ORDER).map(|k| format!("{:>10}", format!("{k}X"))).collect();
    let _ = writeln!(s, "{:>18} {}", "", hdr.join(""));
    for p in &r.positions {
        let mut rows = vec![("horizontal", &p.horizontal), ("vertical", &p.vertical)];
        if let Some(a) = &p.axial {
            rows.push(("axial", a));
        }
        if let Some(t) = &p.torsional {
            rows.push(("torsion", t));
        }
        for (label, hs) in rows {
            let v: Vec<String> = hs.iter().map(|h| format!("{:>10.3e}", h.amplitude)).collect();
            let _ = writeln!(s, "{:>18} {}", format!("{} {label}", p.name), v.join(""));
        }
    }
    s
}

/// `rotorsweep simulate`.
pub fn run(a: &SimulateArgs) -> Result<()> {
    let base = load_model(&a.model)?;
    let rotor = configure(&base, a.psi, a.depths.as_deref())?;
    let opt = a.run.options(base.n_dof())?;
    let node = a.node.unwrap_or_else(|| rotor.response_point().1);
    if a.reduced {
        let ro = a.model_reduction.options(&opt, node)?;
        let (mut report, run) = run_reduced_case(&rotor, &ro)?;
        if a.orbit {
            // The reduced model keeps a decimated orbit: 64 samples of the last recorded revolution.
            let orbits: Vec<Vec<f64>> = run.displacement.iter().map(|c| c.orbit.clone()).collect();
            crate::report::add_reduced_orbits(&mut report.positions, &orbits);
        }
        emit(a.json, &report, render_case)?;
        return report.flag();
    }
    if a.model_reduction.given() {
        return Err(Error::invalid(
            "--precision, --modes, --cutoff-hz, --crack-iterations",
            "without --reduced",
            "apply to the reduced model only: add --reduced",
        ));
    }
    let (mut report, run) = run_case(&rotor, &opt, node)?;
    if a.orbit {
        add_orbits(&mut report, &run);
    }
    emit(a.json, &report, render_case)?;
    report.flag()
}

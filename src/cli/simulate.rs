//! `rotorsweep simulate`: one full-order steady-state run, with the harmonics 0X…8X of the
//! horizontal, vertical, axial and torsional motion at a node (default D2) and at both AMB sensors.
//! The arguments and their conversion into run options; the case and its document are the
//! library's ([`rotorsweep::report`]).

use super::{emit, load_model};
use clap::Args;
use rotorsweep::error::{Error, Result};
use rotorsweep::model::limits;
use rotorsweep::reduced::prepare::CaseOptions;
use rotorsweep::reduced::{Precision, ReducedOptions, Truncation};
use rotorsweep::report::{configure, render_case, run_case, run_reduced_case};
use rotorsweep::sim::crack::CrackMode;
use rotorsweep::sim::steady::{self, SteadyOptions};
use std::path::PathBuf;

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
    /// Steady-state tolerance: revolution-to-revolution change over peak-to-peak, every monitored
    /// direction (the full order also the slow modes' drift still to come, docs/SIMULATION.md).
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
    /// Maximum revolutions before recording (the run is flagged not steady beyond it).
    #[arg(long, default_value_t = 600)]
    pub max_revs: usize,
    /// HHT-α parameter in [−1/3, 0].
    #[arg(long, default_value_t = -0.05, allow_hyphen_values = true)]
    pub hht_alpha: f64,
    /// Transient revolutions that may end with a restart of the slow modes on their periodic
    /// orbit (0…64; 0: off, the plain transient); default 64 on the full order
    /// (docs/SIMULATION.md), 16 on the reduced model (docs/REDUCED.md §4).
    #[arg(long)]
    pub periodic_starts: Option<usize>,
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
        let max = rotorsweep::sim::restart::MAX_PERIODIC_STARTS;
        if let Some(p) = self.periodic_starts.filter(|p| *p > max) {
            return Err(Error::invalid("--periodic-starts", p, format!("must be in 0..={max}")));
        }
        let mut o = SteadyOptions {
            periodic_starts: self.periodic_starts.unwrap_or(rotorsweep::sim::restart::FULL_ORDER_PERIODIC_STARTS),
            ..Default::default()
        };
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
}

impl ReducedArgs {
    fn given(&self) -> bool {
        self.precision.is_some() || self.modes.is_some() || self.cutoff_hz.is_some() || self.crack_iterations.is_some()
    }

    /// The reduced-model options for run settings `o` at `node`, with `--periodic-starts` as
    /// given (`None`: the reduced model's default).
    pub fn options(&self, o: &SteadyOptions, node: usize, periodic_starts: Option<usize>) -> Result<ReducedOptions> {
        let n = o.step.steps_per_rev;
        if n < rotorsweep::reduced::basis::MIN_STEPS_PER_REV {
            return Err(Error::invalid(
                "--steps-per-rev",
                n,
                format!("the reduced model needs at least {} steps per revolution", rotorsweep::reduced::basis::MIN_STEPS_PER_REV),
            ));
        }
        // Every reduced option is checked here, before any computation (the basis, the full
        // order of `compare`): a refusal after seconds of work is a late refusal. The ranges are
        // those the basis and the kernel enforce (`reduced::basis`, `reduced::prepare`).
        if let Some(m) = self.modes {
            let max = rotorsweep::reduced::basis::MAX_MODES;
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
                iterations: self.crack_iterations.unwrap_or(rotorsweep::reduced::prepare::DEFAULT_ITERATIONS),
                tolerance: o.tolerance,
                min_revs: o.min_revs,
                max_revs: o.max_revs,
                record_revs: o.record_revs,
                p_scale: 1.0,
                d_scale: 1.0,
                node,
                periodic_starts: periodic_starts.unwrap_or(rotorsweep::reduced::prepare::DEFAULT_PERIODIC_STARTS),
            },
            chunk: rotorsweep::reduced::run::DEFAULT_CHUNK,
        })
    }
}

/// A float with surrounding spaces allowed (`--depths " 0.01 , 0.01 "`).
pub fn parse_f64_trimmed(s: &str) -> std::result::Result<f64, String> {
    s.trim().parse().map_err(|_| format!("{s:?} is not a number (depths in m, comma-separated)"))
}

/// `rotorsweep simulate`.
pub fn run(a: &SimulateArgs) -> Result<()> {
    let base = load_model(&a.model)?;
    let rotor = configure(&base, a.psi, a.depths.as_deref())?;
    let opt = a.run.options(base.n_dof())?;
    let node = a.node.unwrap_or_else(|| rotor.response_point().1);
    if a.reduced {
        let ro = a.model_reduction.options(&opt, node, a.run.periodic_starts)?;
        let (mut report, run) = run_reduced_case(&rotor, &ro)?;
        if a.orbit {
            report.add_reduced_orbits(&run);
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
        report.add_orbits(&run);
    }
    emit(a.json, &report, render_case)?;
    report.flag()
}

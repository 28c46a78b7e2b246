//! The subcommands behind the `rotorsweep` binary (argument definitions with clap, then the work).
//! The binary only parses, calls [`run`] and maps errors to exit codes (2 for bad input). A
//! command whose data or report goes to standard output refuses a closed one before any work.

pub mod adapters;
pub mod compare;
pub mod crack;
pub mod identify;
pub mod modes;
pub mod paper;
pub mod simulate;
pub mod sweep_run;
pub mod validate;

pub use simulate::PrecisionArg;

use clap::{Parser, Subcommand};
use rotorsweep::error::{Error, Result};
use rotorsweep::model::Rotor;
use std::path::PathBuf;

/// Rotors with breathing cracks on active magnetic bearings.
#[derive(Debug, Parser)]
#[command(name = "rotorsweep", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Modal analysis: undamped modes, damped modes at a speed, critical speeds, Campbell table.
    #[command(allow_negative_numbers = true)]
    Modes(modes::ModesArgs),
    /// The 6×6 local flexibility of a crack (SI and dimensionless), fully or partly open.
    #[command(allow_negative_numbers = true)]
    CrackFlex(crack::FlexArgs),
    /// The breathing cycle of a crack under a rotating constant moment.
    #[command(allow_negative_numbers = true)]
    CrackTable(crack::TableArgs),
    /// One full-order steady-state run with harmonics at a node and at the AMB sensors.
    #[command(allow_negative_numbers = true)]
    Simulate(simulate::SimulateArgs),
    /// The same case on the full order and the reduced model: deviation per channel and harmonic.
    #[command(allow_negative_numbers = true)]
    Compare(compare::CompareArgs),
    /// Run every point of a sweep file (or one shard) as reduced-model ensembles (GPU or CPU) into a dataset.
    #[command(allow_negative_numbers = true)]
    Run(sweep_run::RunSweepArgs),
    /// Join the JSON Lines or Parquet shards of one sweep into one dataset and its manifest.
    #[command(allow_negative_numbers = true)]
    Merge(sweep_run::MergeArgs),
    /// The points of a sweep (parameters and labels, JSON Lines) without running them.
    #[command(allow_negative_numbers = true)]
    Points(sweep_run::PointsArgs),
    /// A few points of a sweep on the backend, the CPU f64 reduced model and the full order: deviations.
    #[command(allow_negative_numbers = true)]
    Validate(validate::ValidateArgs),
    /// Find the cracks from measured AMB harmonics: global ensemble search, local refinement, BIC choice of 0, 1 or 2 cracks.
    #[command(allow_negative_numbers = true)]
    Identify(identify::IdentifyArgs),
    /// List the GPU adapters wgpu finds and the one `run` would use.
    Adapters(adapters::AdaptersArgs),
    /// The seed paper's study on the default rig (ψ = 0°, 90°, 180°, 270°): summary, table, pictures.
    #[command(allow_negative_numbers = true)]
    Paper(paper::PaperArgs),
}

/// Run a parsed command line, writing results to stdout.
pub fn run(cli: Cli) -> Result<()> {
    if let Some(hint) = stdout_hint(&cli.command) {
        rotorsweep::stdio::require_stdout(hint)?;
    }
    match cli.command {
        Command::Modes(a) => modes::run(&a),
        Command::CrackFlex(a) => crack::run_flex(&a),
        Command::CrackTable(a) => crack::run_table(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Paper(a) => paper::run(&a),
        Command::Run(a) => sweep_run::run(&a),
        Command::Merge(a) => sweep_run::merge(&a),
        Command::Points(a) => sweep_run::points(&a),
        Command::Validate(a) => validate::run(&a),
        Command::Identify(a) => identify::run(&a),
        Command::Adapters(a) => adapters::run(&a),
    }
}

/// What to say when standard output is closed, for a command that writes its data or its report
/// there (None: it writes nothing to standard output, e.g. `run --out FILE`).
fn stdout_hint(c: &Command) -> Option<&'static str> {
    let stdout = |out: Option<&std::path::Path>| out.is_none_or(|o| o.as_os_str() == "-");
    let out_file = "give --out FILE";
    let redirect = "redirect it to a file, or to /dev/null to discard it";
    match c {
        Command::Run(a) => stdout(a.out.as_deref()).then_some(out_file),
        Command::Points(a) => stdout(a.out.as_deref()).then_some(out_file),
        Command::Merge(a) => stdout(Some(&a.out)).then_some(out_file),
        Command::Identify(a) if stdout(a.out.as_deref()) => Some(out_file),
        // identify --out FILE and paper print a report there once the data is written.
        Command::Identify(_) | Command::Paper(_) => Some("the report is printed there: redirect it to /dev/null to discard it"),
        Command::Modes(_)
        | Command::CrackFlex(_)
        | Command::CrackTable(_)
        | Command::Simulate(_)
        | Command::Compare(_)
        | Command::Validate(_)
        | Command::Adapters(_) => Some(redirect),
    }
}

/// Load `--model FILE`, or the embedded default rig.
pub fn load_model(path: &Option<PathBuf>) -> Result<Rotor> {
    match path {
        Some(p) => Rotor::from_file(p),
        None => Ok(Rotor::default_rig()),
    }
}

/// Print `value` as pretty JSON (`--json`) or as the text `render` makes of it: the one output
/// branch of every subcommand.
pub fn emit<T: serde::Serialize>(json: bool, value: &T, render: impl FnOnce(&T) -> String) -> Result<()> {
    if json {
        let text = serde_json::to_string_pretty(value).map_err(|e| Error::Numerical(format!("cannot write JSON: {e}")))?;
        print_stdout(&(text + "\n"))
    } else {
        print_stdout(&render(value))
    }
}

/// Write `text` to standard output ([`rotorsweep::stdio::write_stdout`]): a reader that closed the
/// pipe (`… | head`) ends the command quietly ([`Error::Closed`]), a closed standard output or
/// another write error (`>/dev/full`) is exit code 1, never a panic.
pub fn print_stdout(text: &str) -> Result<()> {
    rotorsweep::stdio::write_stdout(text.as_bytes())
}

/// `FROM:TO:N`: N equally spaced speeds from FROM to TO [rad/s] (a clap value parser).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedRange {
    /// First speed [rad/s], >= 0.
    pub from: f64,
    /// Last speed [rad/s], > FROM.
    pub to: f64,
    /// Number of speeds, 2..=500 (each costs a damped modal analysis, up to seconds).
    pub n: usize,
}

impl SpeedRange {
    /// Parse and check `FROM:TO:N`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let bad = || "must be FROM:TO:N with 0 <= FROM < TO <= 1e5 (rad/s) and 2 <= N <= 500, e.g. 0:400:41".to_string();
        let p: Vec<&str> = s.split(':').map(str::trim).collect();
        let [from, to, n] = p.as_slice() else { return Err(bad()) };
        let (from, to, n): (f64, f64, usize) =
            (from.parse().map_err(|_| bad())?, to.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if !(from >= 0.0 && to > from && rotorsweep::model::limits::SPEED.contains(to) && (2..=500).contains(&n)) {
            return Err(bad());
        }
        Ok(SpeedRange { from, to, n })
    }

    /// The speeds [rad/s].
    pub fn speeds(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.from + (self.to - self.from) * i as f64 / (self.n - 1) as f64).collect()
    }
}

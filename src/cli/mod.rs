//! The subcommands behind the `rotorsweep` binary (argument definitions with clap, then the work).
//! The binary only parses, calls [`run`] and maps errors to exit codes (2 for bad input).

pub mod crack;
pub mod modes;
pub mod paper;
pub mod simulate;

use crate::error::{Error, Result};
use crate::model::Rotor;
use clap::{Parser, Subcommand};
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
    Modes(modes::ModesArgs),
    /// The 6×6 local flexibility of a crack (SI and dimensionless), fully or partly open.
    CrackFlex(crack::FlexArgs),
    /// The breathing cycle of a crack under a rotating constant moment.
    CrackTable(crack::TableArgs),
    /// One full-order steady-state run with harmonics at a node and at the AMB sensors.
    Simulate(simulate::SimulateArgs),
    /// The seed paper's study on the default rig (ψ = 0°, 90°, 180°, 270°): summary, table, pictures.
    Paper(paper::PaperArgs),
}

/// Run a parsed command line, writing results to stdout.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Modes(a) => modes::run(&a),
        Command::CrackFlex(a) => crack::run_flex(&a),
        Command::CrackTable(a) => crack::run_table(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Paper(a) => paper::run(&a),
    }
}

/// Load `--model FILE`, or the embedded default rig.
pub fn load_model(path: &Option<PathBuf>) -> Result<Rotor> {
    match path {
        Some(p) => Rotor::from_file(p),
        None => Ok(Rotor::default_rig()),
    }
}

/// Parse `FROM:TO:N` (two floats and a count ≥ 2) for the option named `field`.
pub fn parse_range(field: &str, s: &str) -> Result<(f64, f64, usize)> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || Error::invalid(field, s, "must be FROM:TO:N with 0 <= FROM < TO (rad/s) and 2 <= N <= 10000");
    if parts.len() != 3 {
        return Err(bad());
    }
    let from: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let to: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    let n: usize = parts[2].trim().parse().map_err(|_| bad())?;
    if !(from.is_finite() && to.is_finite() && from >= 0.0 && to > from && (2..=10000).contains(&n)) {
        return Err(bad());
    }
    Ok((from, to, n))
}

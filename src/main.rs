//! The `rotorsweep` binary: parse the command line, run, map errors to exit codes (2 for bad
//! input, 3 for a written but flagged result, 0 quietly when the reader closes the output pipe, 1 for failures of the engine).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = rotorsweep::cli::Cli::parse();
    match rotorsweep::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // `rotorsweep run … | head`: the reader has what it wanted; say nothing.
        Err(rotorsweep::error::Error::Closed) => ExitCode::SUCCESS,
        Err(e) => {
            let code = e.exit_code();
            eprintln!("error: {:#}", anyhow::Error::new(e));
            ExitCode::from(code)
        }
    }
}

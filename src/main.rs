//! The `rotorsweep` binary: parse the command line, run, map errors to exit codes
//! (2 for bad input, 1 for failures of the engine).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = rotorsweep::cli::Cli::parse();
    match rotorsweep::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = if e.is_input_error() { 2 } else { 1 };
            eprintln!("error: {:#}", anyhow::Error::new(e));
            ExitCode::from(code)
        }
    }
}

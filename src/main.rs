//! The `rotorsweep` binary: parse the command line, run, map errors to exit codes (2 for bad
//! input, 3 for a written but flagged result, 1 for failures of the engine).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = rotorsweep::cli::Cli::parse();
    match rotorsweep::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = e.exit_code();
            eprintln!("error: {:#}", anyhow::Error::new(e));
            ExitCode::from(code)
        }
    }
}

//! The `rotorsweep` binary: parse the command line, run, map errors to exit codes (2 for bad
//! input, 3 for a written but flagged result, 0 quietly when the reader closes the output pipe,
//! 1 for failures of the engine, a write error on an output stream or a closed standard output).
//! Nothing here panics on the standard streams: the error message goes through
//! [`rotorsweep::note!`], and when even it cannot be printed the exit code still says the error.

mod cli;

use clap::Parser;
use rotorsweep::error::Error;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e),
    }
}

/// The exit code of `e`, its message on standard error (`rotorsweep … | head`, the reader having
/// what it wanted, says nothing).
fn fail(e: Error) -> ExitCode {
    if matches!(e, Error::Closed) {
        return ExitCode::SUCCESS;
    }
    let code = e.exit_code();
    rotorsweep::note!("error: {:#}", anyhow::Error::new(e));
    ExitCode::from(code)
}

/// What clap's own exit would do (usage errors on stderr, exit code 2; `--help`, `--version`
/// on stdout, exit code 0), with stdout's failures handled as for every result: a closed
/// standard output or a write error is exit code 1, a closed pipe a quiet 0.
fn clap_exit(e: &clap::Error) -> ExitCode {
    let code = ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
    if e.use_stderr() {
        let _ = e.print();
        return code;
    }
    let printed = rotorsweep::stdio::require_stdout("redirect it to a file, or to /dev/null to discard it").and_then(|_| {
        use std::io::Write;
        let stdout = std::path::Path::new(rotorsweep::stdio::STDOUT);
        e.print().and_then(|_| std::io::stdout().lock().flush()).map_err(Error::sink(stdout))
    });
    match printed {
        Ok(()) => code,
        Err(e) => fail(e),
    }
}

//! The library's error type. Input errors name the offending field and the allowed range; the
//! binary maps them to exit code 2 ([`Error::exit_code`] has every code).

use std::path::PathBuf;

/// Everything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A model or sweep file, or a CLI value, is outside its allowed range.
    #[error("invalid input: `{field}` = {value}: {allowed}")]
    Invalid {
        /// Dotted path of the field, e.g. `ambs[0].p_gain`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What is allowed, e.g. `must be > 0 m`.
        allowed: String,
    },
    /// A file could not be parsed (syntax or an unknown/missing field).
    #[error("cannot parse {what}: {message}")]
    Parse {
        /// What was being parsed (a path or "embedded default rig").
        what: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {cause}")]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error (shown in the message, not chained, so it is printed once).
        cause: std::io::Error,
    },
    /// A numerical procedure failed (singular matrix, no convergence).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// No GPU adapter, or a device error.
    #[error("gpu: {0}")]
    Gpu(String),
    /// A run completed but its result is flagged (diverged, touched down, not steady): the output
    /// was written with the flag, and the exit status must say so.
    #[error("result flagged: {0}")]
    Flagged(String),
    /// The reader of the output stream closed it (`run … | head`): the command ends quietly,
    /// exit code 0, nothing left behind.
    #[error("the output stream was closed by its reader")]
    Closed,
    /// Writing an output stream (standard output, a device, a FIFO) failed for another reason
    /// than its reader closing it (a full device: `ENOSPC`; an I/O error): exit code 1, as
    /// coreutils' "write error".
    #[error("write error on {}: {cause}", path.display())]
    Write {
        /// The stream (`<stdout>` or the path given).
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// Standard output is closed (`>&-`) where the command's data or report goes: refused before
    /// any computation, exit code 1 (nothing could be written).
    #[error("standard output is closed: nothing can be written ({hint})")]
    StdoutClosed {
        /// What to do instead, e.g. `give --out FILE`.
        hint: String,
    },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Error::Invalid { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }

    /// `map_err` adapter for an I/O failure on `path`: `.map_err(Error::io(path))`.
    pub fn io(path: &std::path::Path) -> impl Fn(std::io::Error) -> Self + '_ {
        move |cause| Error::Io { path: path.to_path_buf(), cause }
    }

    /// `map_err` adapter for a write to an output stream named `what` (`<stdout>`, a device): a
    /// closed pipe is [`Error::Closed`], anything else a write error on `what` ([`Error::Write`],
    /// exit code 1).
    pub fn sink(what: &std::path::Path) -> impl Fn(std::io::Error) -> Self + '_ {
        move |cause| {
            if cause.kind() == std::io::ErrorKind::BrokenPipe {
                Error::Closed
            } else {
                Error::Write { path: what.to_path_buf(), cause }
            }
        }
    }

    /// True when the error is the user's input (exit code 2), not a failure of the engine.
    pub fn is_input_error(&self) -> bool {
        matches!(self, Error::Invalid { .. } | Error::Parse { .. } | Error::Io { .. })
    }

    /// The process exit code for this error: 2 bad input (a value, a file that cannot be parsed,
    /// read or written), 3 a flagged result (written, but diverged, touched down or not steady),
    /// 0 an output stream closed by its reader (`… | head`), 1 a failure of the engine, a write
    /// error on an output stream ([`Error::Write`]) or a closed standard output
    /// ([`Error::StdoutClosed`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            e if e.is_input_error() => 2,
            Error::Flagged(_) => 3,
            Error::Closed => 0,
            _ => 1,
        }
    }
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;

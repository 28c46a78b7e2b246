//! The standard streams, handled as data. Diagnostics go to standard error through [`note`] (the
//! [`note!`](crate::note) macro), which never panics: a full device or a closed pipe on stderr
//! loses the line, and a line that could not be printed is not a failure of the command.
//! Results go to standard output through [`write_stdout`]: a reader that closed the pipe ends the
//! command quietly ([`Error::Closed`], exit code 0), any other write error is exit code 1
//! ([`Error::Write`]), and a closed standard output ([`stdout_closed`]) is refused before any
//! computation ([`require_stdout`], [`Error::StdoutClosed`], exit code 1).
//!
//! A closed descriptor is not visible as such: the Rust runtime reopens a closed fd 0, 1 or 2 as
//! `/dev/null` (read-write) before `main`, so writes to it "succeed" and every record would be
//! lost. That substitute is told from a user's `>/dev/null` by its access mode: the shell opens
//! `>/dev/null` write-only. Nothing here changes how `SIGPIPE` is handled (the runtime ignores
//! it, so a closed pipe is the write error `EPIPE`).

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Write one line of diagnostics (`args` and a newline) to standard error in one write; a
/// failure (a full device, a closed pipe) is ignored.
pub fn note(args: std::fmt::Arguments) {
    let line = format!("{args}\n");
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}

/// `note!("…", args)`: [`note`] with `format!` arguments, for every diagnostic on standard
/// error (never `eprintln!`, which panics when stderr cannot be written).
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {
        $crate::stdio::note(format_args!($($arg)*))
    };
}

/// True when standard output is closed: fd 1 is not open, or it is the runtime's substitute for
/// a closed fd 1 (the character device 1:3, `/dev/null`, opened read-write; a shell's
/// `>/dev/null` is write-only and is not closed). Computed once: fd 1 does not change.
/// Limitation: a user's read-write `1<>/dev/null` looks the same and counts as closed.
pub fn stdout_closed() -> bool {
    static CLOSED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *CLOSED.get_or_init(|| {
        use std::os::fd::AsFd;
        let Ok(fd) = std::io::stdout().as_fd().try_clone_to_owned() else { return true };
        is_runtime_null(std::fs::File::from(fd), 1)
    })
}

/// True when `f` (a duplicate of descriptor `fd`) is `/dev/null` opened read-write.
#[cfg(target_os = "linux")]
fn is_runtime_null(f: std::fs::File, fd: i32) -> bool {
    use std::os::unix::fs::{FileTypeExt, MetadataExt};
    let Ok(m) = f.metadata() else { return false };
    // Linux's dev_t: major in bits 8..20 and 32..64, minor in bits 0..8 and 20..64.
    let rdev = m.rdev();
    let (major, minor) = (((rdev >> 8) & 0xfff) | ((rdev >> 32) & !0xfff), (rdev & 0xff) | ((rdev >> 12) & !0xff));
    if !m.file_type().is_char_device() || (major, minor) != (1, 3) {
        return false;
    }
    access_mode(fd) == Some(2)
}

/// Elsewhere only a descriptor that is not open at all counts as closed.
#[cfg(not(target_os = "linux"))]
fn is_runtime_null(_: std::fs::File, _: i32) -> bool {
    false
}

/// The access mode of descriptor `fd` (`flags & O_ACCMODE`: 0 read, 1 write, 2 read-write) from
/// `/proc/self/fdinfo/FD`; None when it cannot be read.
#[cfg(target_os = "linux")]
fn access_mode(fd: i32) -> Option<u32> {
    let text = std::fs::read_to_string(format!("/proc/self/fdinfo/{fd}")).ok()?;
    let flags = text.lines().find_map(|l| l.strip_prefix("flags:"))?.trim();
    u32::from_str_radix(flags, 8).ok().map(|f| f & 3)
}

/// Refuse a closed standard output ([`stdout_closed`]) before any work, for a command whose
/// data or report goes there: [`Error::StdoutClosed`] (exit code 1), `hint` saying what to do
/// instead (e.g. `give --out FILE`).
pub fn require_stdout(hint: &str) -> Result<()> {
    if stdout_closed() {
        return Err(Error::StdoutClosed { hint: hint.to_string() });
    }
    Ok(())
}

/// The name standard output is given in messages.
pub const STDOUT: &str = "<stdout>";

/// Write `bytes` to standard output and flush: a closed standard output is
/// [`Error::StdoutClosed`], a reader that closed the pipe [`Error::Closed`], any other failure
/// [`Error::Write`] (all without a panic).
pub fn write_stdout(bytes: &[u8]) -> Result<()> {
    require_stdout("redirect it to a file, or to /dev/null to discard it")?;
    let mut o = std::io::stdout().lock();
    o.write_all(bytes).and_then(|_| o.flush()).map_err(Error::sink(Path::new(STDOUT)))
}

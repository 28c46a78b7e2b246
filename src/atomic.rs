//! Atomic writes: a file is written to a temporary name beside it, synced and renamed over its
//! name, so a reader sees the old file or the new one, never a part; a kill leaves at most the
//! hidden temporary, which the next lock holder of the output removes. Used by every writer of
//! the crate (datasets, reports, pictures).

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A hidden companion of `data`: `.NAME` + `suffix` beside it (from the name's raw bytes).
pub fn companion(data: &Path, suffix: &str) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(data.file_name().unwrap_or("out".as_ref()));
    name.push(suffix);
    data.with_file_name(name)
}

/// Write `path` atomically: `fill` writes a temporary file `.NAME.tmp-PID` in the same folder
/// (buffered), which is synced and renamed to `path`; on any error the temporary file is removed
/// and `path` is untouched. `before_rename` runs between the sync and the rename. A kill leaves
/// at most the temporary file, which the next lock holder of the output removes.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    before_rename: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let tmp = temporary_path(path);
    let io = Error::io(path);
    let write = || -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(create_temporary(&tmp)?);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()
    };
    let done = write().map_err(&io).and_then(|_| before_rename(&tmp)).and_then(|_| rename_into(&tmp, path));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// The temporary file of this process for an atomic write of `path`: `.NAME.tmp-PID` beside it
/// (removed by the next lock holder of the output when the process died).
pub fn temporary_path(path: &Path) -> PathBuf {
    companion(path, &format!(".tmp-{}", std::process::id()))
}

/// Create the temporary `tmp` ([`temporary_path`]) as a new file: never through a link or into
/// an existing file planted at its name (`O_EXCL`). A name left at it (this process's PID, so
/// no live writer's) is unlinked first: a link goes, not its target.
pub fn create_temporary(tmp: &Path) -> std::io::Result<std::fs::File> {
    let open = || std::fs::OpenOptions::new().write(true).create_new(true).open(tmp);
    match open() {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(tmp)?;
            open()
        }
        r => r,
    }
}

/// Rename `from` onto `to` (same folder) and sync the folder, so the new name survives a crash.
pub fn rename_into(from: &Path, to: &Path) -> Result<()> {
    crate::fault::point("rename");
    std::fs::rename(from, to).map_err(Error::io(to))?;
    let dir = to.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Write `text` to `path` atomically ([`write_atomic_with`]).
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(text.as_bytes()), |_| Ok(()))
}

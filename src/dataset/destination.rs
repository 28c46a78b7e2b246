//! Where a writer's output goes, checked before anything is computed: a regular file (written
//! through a hidden partial file and renamed into place), a stream (standard output, a character
//! device such as `/dev/null`, or a FIFO: written through, never renamed or replaced, no
//! manifest), never a folder, a block device or a socket, and never one of the command's own
//! inputs (same resolved path, or same device and inode). A file target is held by an exclusive
//! lock for the whole run, so two runs on one output cannot mix, and the lock holder removes the
//! temporaries that killed runs left behind. The output contract is in `sweeps/README.md`.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// What `--out` names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// Standard output (no `--out`).
    Stdout,
    /// A character device or a FIFO: opened for writing as it is (no create, no truncate, no
    /// rename), like standard output.
    Stream(PathBuf),
    /// A regular file, existing or not (its folder exists).
    File(PathBuf),
}

impl Target {
    /// True for standard output, a device or a FIFO (written through, no manifest, no resume).
    pub fn is_stream(&self) -> bool {
        !matches!(self, Target::File(_))
    }
}

/// The longest output file name [bytes]: 255 (Linux's `NAME_MAX`) less the longest companion's
/// additions, `.` + `.manifest.json` + `.tmp-` + a PID of up to 10 digits, with room to spare.
pub const MAX_NAME: usize = 215;

/// Classify `out` (given as `flag`) and check it can be written, before any work: a path ending
/// in `/` names a folder and is refused, as is an existing folder, block device or socket, and a
/// file whose folder does not exist or is not a folder.
pub fn classify(flag: &str, out: Option<&Path>) -> Result<Target> {
    let Some(out) = out.filter(|o| o.as_os_str() != "-") else { return Ok(Target::Stdout) };
    let shown = out.display().to_string();
    let text = out.as_os_str().to_string_lossy();
    if text.is_empty() {
        return Err(Error::invalid(flag, "\"\"", "must name a file"));
    }
    if out.to_str().is_none() {
        return Err(Error::invalid(
            flag,
            &shown,
            "is not valid UTF-8: a dataset's manifest names its data file in JSON text, so give a UTF-8 file name",
        ));
    }
    let name = out.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    if crate::dataset::names::is_companion_name(&name) {
        return Err(Error::invalid(flag, &shown, "is a writer's hidden partial file, journal, lock or temporary: give a data file name"));
    }
    if name.len() > MAX_NAME {
        return Err(Error::invalid(
            flag,
            &shown,
            format!("its file name is {} bytes: at most {MAX_NAME} (its companions, up to .NAME.manifest.json.tmp-PID, must fit the 255 bytes a file name may have)", name.len()),
        ));
    }
    if name.ends_with(".manifest.json") {
        return Err(Error::invalid(flag, &shown, "names a manifest (written beside a data file): give the data file's name (NAME.jsonl)"));
    }
    if text.ends_with('/') || text.ends_with("/.") || text.ends_with("/..") || text == "." || text == ".." {
        return Err(Error::invalid(flag, &shown, "names a folder: give a file name (e.g. data.jsonl)"));
    }
    match std::fs::metadata(out) {
        Ok(m) => {
            use std::os::unix::fs::FileTypeExt;
            let t = m.file_type();
            if t.is_dir() {
                Err(Error::invalid(flag, &shown, "is a folder: give a file name"))
            } else if t.is_file() {
                Ok(Target::File(out.to_path_buf()))
            } else if t.is_char_device() || t.is_fifo() {
                Ok(Target::Stream(out.to_path_buf()))
            } else {
                Err(Error::invalid(flag, &shown, "is a block device or a socket: give a regular file, a FIFO or a character device"))
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if std::fs::symlink_metadata(out).is_ok() {
                return Err(Error::invalid(flag, &shown, "is a symbolic link to nothing: give a file name"));
            }
            let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            match std::fs::metadata(parent) {
                Ok(m) if m.is_dir() => Ok(Target::File(out.to_path_buf())),
                Ok(_) => Err(Error::invalid(flag, &shown, format!("its folder {} is not a folder", parent.display()))),
                Err(_) => Err(Error::invalid(flag, &shown, format!("its folder {} does not exist", parent.display()))),
            }
        }
        Err(e) => Err(Error::invalid(flag, &shown, format!("cannot be inspected: {e}"))),
    }
}

/// The identity of a path: its resolved absolute path (the folder resolved where the file does
/// not exist yet) and, where it exists, its device and inode.
fn identity(p: &Path) -> (Option<PathBuf>, Option<(u64, u64)>) {
    use std::os::unix::fs::MetadataExt;
    let id = std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    let resolved = std::fs::canonicalize(p).ok().or_else(|| {
        let parent = p.parent().filter(|x| !x.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::canonicalize(parent).ok().zip(p.file_name()).map(|(d, n)| d.join(n))
    });
    (resolved, id)
}

/// True when `a` and `b` are the same file (same resolved path, or same device and inode).
pub fn same_file(a: &Path, b: &Path) -> bool {
    let (pa, ia) = identity(a);
    let (pb, ib) = identity(b);
    (pa.is_some() && pa == pb) || (ia.is_some() && ia == ib)
}

/// Refuse (`flag`, exit 2) when any of `outputs` (every file the writer would create or replace:
/// data, manifest, partial file, journal) is one of `inputs` (every file the command reads).
pub fn refuse_inputs(flag: &str, shown: &Path, outputs: &[PathBuf], inputs: &[PathBuf]) -> Result<()> {
    for o in outputs {
        for i in inputs {
            if same_file(o, i) {
                let what = if o.as_path() == shown { String::new() } else { format!(" (it would write {})", o.display()) };
                return Err(Error::invalid(
                    flag,
                    shown.display(),
                    format!("would overwrite the input {}{what}: give another output name", i.display()),
                ));
            }
        }
    }
    Ok(())
}

/// Open a stream target (a character device or a FIFO) as it is: no create, no truncate.
pub fn open_stream(flag: &str, p: &Path) -> Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .open(p)
        .map_err(|e| Error::invalid(flag, p.display(), format!("cannot be opened for writing: {e}")))
}

/// The lock file of an output: `.NAME.lock` beside it.
pub fn lock_path(data: &Path) -> PathBuf {
    crate::atomic::companion(data, ".lock")
}

/// An exclusive lock on an output file, held while a run writes it (and its manifest, partial
/// file and journal). Released, and the lock file removed, when dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    file: Option<std::fs::File>,
}

/// True when `text` is what a lock file holds: nothing, or the PID of its holder and a newline.
fn is_lock_text(text: &str) -> bool {
    let t = text.strip_suffix('\n').unwrap_or(text);
    t.is_empty() || (t.len() <= 10 && t.bytes().all(|b| b.is_ascii_digit()))
}

impl OutputLock {
    /// Take the lock of `data` (given as `flag`), or refuse (exit 2) naming the run that holds it.
    /// The lock file is never written through: a symbolic link there is refused, a hard link
    /// (`cp -al`) is unlinked and the lock taken on a fresh file, and a file that does not hold
    /// a lock's text (empty or a PID) is refused. The holder then removes the temporaries that
    /// dead writers of `data` left, except any of `inputs`.
    pub fn acquire(flag: &str, data: &Path, inputs: &[PathBuf]) -> Result<OutputLock> {
        use std::io::{Read, Seek, Write};
        use std::os::unix::fs::MetadataExt;
        let path = lock_path(data);
        let cannot = |e: std::io::Error| {
            Error::invalid(flag, data.display(), format!("cannot create its lock file {} in its folder: {e}", path.display()))
        };
        let foreign = |why: &str| {
            Error::invalid(flag, data.display(), format!("its lock file {} {why}: it is not rotorsweep's; remove it", path.display()))
        };
        // A holder removes the lock file on release: a lock taken on a file that is no longer
        // the one at `path` is retaken on the new one.
        for _ in 0..100 {
            if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.is_file()) {
                return Err(foreign("is not a regular file (a link, folder or device)"));
            }
            let mut f = std::fs::OpenOptions::new().create(true).truncate(false).read(true).write(true).open(&path).map_err(cannot)?;
            match f.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut pid = String::new();
                    let _ = f.read_to_string(&mut pid);
                    let pid = pid.trim();
                    let who = if pid.is_empty() || !is_lock_text(pid) { String::new() } else { format!(", pid {pid}") };
                    return Err(Error::invalid(
                        flag,
                        data.display(),
                        format!("another run is writing it{who} (lock {}): wait for it to finish, or write elsewhere", path.display()),
                    ));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(cannot(e)),
            }
            let here = f.metadata().map_err(cannot)?;
            match std::fs::symlink_metadata(&path) {
                Ok(m) if m.dev() == here.dev() && m.ino() == here.ino() => {
                    if here.nlink() > 1 {
                        // Another name shares this file: only ours goes, then a fresh file.
                        std::fs::remove_file(&path).map_err(cannot)?;
                        continue;
                    }
                    let mut text = String::new();
                    if here.len() > 64 || f.read_to_string(&mut text).is_err() || !is_lock_text(&text) {
                        return Err(foreign("holds something else than a lock (nothing or a PID)"));
                    }
                    f.set_len(0).and_then(|_| f.rewind()).and_then(|_| writeln!(f, "{}", std::process::id())).map_err(cannot)?;
                    remove_stale_temporaries(data, inputs);
                    return Ok(OutputLock { path, file: Some(f) });
                }
                _ => continue,
            }
        }
        Err(Error::invalid(flag, data.display(), format!("its lock file {} keeps being replaced", path.display())))
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still held, so no other run can hold a lock on the old file and think it
        // is the current one (it rechecks the inode).
        let _ = std::fs::remove_file(&self.path);
        drop(self.file.take());
    }
}

/// True when process `pid` is alive (Linux: `/proc/PID` exists).
fn alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// Remove the temporaries (`.NAME.tmp-PID`) of dead processes for `data`, its manifest, its
/// partial file and its journal: left by a kill during an atomic write. Called by the lock
/// holder, so no live writer of these names exists besides itself. Only what can be nothing but
/// such a temporary goes: a regular file of one name (not a link, not hard-linked elsewhere),
/// its PID's process gone, and none of the command's `inputs`.
fn remove_stale_temporaries(data: &Path, inputs: &[PathBuf]) {
    use std::os::unix::fs::MetadataExt;
    let (partial, journal) = crate::dataset::names::partial_paths(data);
    let names: Vec<String> = [data.to_path_buf(), crate::dataset::names::manifest_path(data), partial, journal]
        .iter()
        .filter_map(|p| p.file_name().map(|n| format!(".{}.tmp-", n.to_string_lossy())))
        .collect();
    let dir = data.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        for prefix in &names {
            let Some(pid) = name.strip_prefix(prefix.as_str()).and_then(|p| p.parse::<u32>().ok()) else { continue };
            let single = std::fs::symlink_metadata(e.path()).is_ok_and(|m| m.is_file() && m.nlink() == 1);
            if !alive(pid) && single && !inputs.iter().any(|i| same_file(i, &e.path())) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

//! An output folder written all at once ([`StagedDir`], the folder of `paper --out`): the run
//! writes into a fresh hidden sibling folder (`.NAME.partial-PID`), which replaces the target by
//! rename only when everything is written. An interrupted run (even SIGKILL) therefore never
//! leaves a target that mixes new and old files or looks finished; its staging folder is removed
//! by the next run (its PID is gone). The target is checked before any computation: an existing
//! file, a symbolic link (a rename would replace the link, not the folder it names), a mount
//! point, a path under a file, or a non-empty folder without `--force` is refused at once (exit
//! code 2), unless the folder is an earlier output of rotorsweep (it holds the marker file
//! [`MARKER`]), which is replaced as a whole. Nothing the command reads is ever deleted: a
//! target, or a stale staging folder, whose tree holds one of the inputs (by path, through
//! links, or by device and inode) is refused. Every error of writing the output names the flag
//! and the user's path, never the hidden staging folder.

use crate::error::{Error, Result};
use std::ffi::{OsStr, OsString};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Marker file written into every output folder: such a folder may be replaced without `--force`,
/// and a stale staging folder is removed only when it holds it.
pub const MARKER: &str = ".rotorsweep-output";

/// A file the command reads: the flag that names it and its path as given.
pub type Input<'a> = (&'a str, &'a Path);

/// A staged output folder.
#[derive(Debug)]
pub struct StagedDir {
    flag: String,
    /// The user's spelling of the target, for messages.
    shown: String,
    /// The target as `parent/name` (no trailing slash: a rename must not resolve a link).
    target: PathBuf,
    name: OsString,
    force: bool,
    inputs: Vec<(String, PathBuf)>,
    stage: PathBuf,
    /// True while the staging folder is ours and not yet renamed into place (removed on drop).
    staged: bool,
}

/// Whether process `pid` is alive (Linux: /proc; elsewhere assume it is, and keep its folder).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// `.NAME` + `suffix`, from the raw bytes of `name` (a name that is not UTF-8 keeps its bytes).
fn hidden(name: &OsStr, suffix: &str) -> OsString {
    let mut s = OsString::from(".");
    s.push(name);
    s.push(suffix);
    s
}

/// The PID of a staging (`.NAME.partial-PID`) or set-aside (`.NAME.old-PID`) folder name of
/// `name`, written exactly as this module writes it (decimal, no sign, no leading zero).
fn staging_pid(name: &OsStr, entry: &OsStr) -> Option<u32> {
    [".partial-", ".old-"].iter().find_map(|k| {
        let prefix = hidden(name, k);
        let rest = entry.as_bytes().strip_prefix(prefix.as_bytes())?;
        let rest = std::str::from_utf8(rest).ok()?;
        let pid: u32 = rest.parse().ok()?;
        (rest.bytes().all(|b| b.is_ascii_digit()) && pid.to_string() == rest).then_some(pid)
    })
}

/// True when the name looks like a staging or set-aside folder of some other name
/// (`.X.partial-PID`, `.X.old-PID`): such a target would be removed by a later run into `X`.
fn is_staging_name(name: &OsStr) -> bool {
    let Some(rest) = name.as_bytes().strip_prefix(b".") else { return false };
    [&b".partial-"[..], &b".old-"[..]].iter().any(|k| {
        (1..rest.len()).any(|i| rest[i..].starts_with(k) && rest.len() > i + k.len() && rest[i + k.len()..].iter().all(u8::is_ascii_digit))
    })
}

/// An input's identities: the path as named (its folder resolved, the last component kept, so a
/// link inside a folder counts where it lies), the file it resolves to, and its device and inode.
struct Identity {
    flag: String,
    given: PathBuf,
    named: Option<PathBuf>,
    resolved: Option<PathBuf>,
    id: Option<(u64, u64)>,
}

fn identity(flag: &str, p: &Path) -> Identity {
    let parent = p.parent().filter(|x| !x.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let named = std::fs::canonicalize(parent).ok().zip(p.file_name()).map(|(d, n)| d.join(n));
    Identity {
        flag: flag.to_string(),
        given: p.to_path_buf(),
        named,
        resolved: std::fs::canonicalize(p).ok(),
        id: std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino())),
    }
}

impl StagedDir {
    /// Check `target` (the value of `flag`) against what it may replace and against `inputs`,
    /// clean the stale staging folders beside it and create a fresh staging folder; all before
    /// any computation. Every refusal is [`Error::Invalid`] naming `flag` (exit code 2).
    pub fn prepare(flag: &str, target: &Path, force: bool, inputs: &[Input]) -> Result<Self> {
        let shown = target.display().to_string();
        let bad = |why: String| Error::invalid(flag, &shown, why);
        if target.as_os_str().is_empty() {
            return Err(Error::invalid(flag, "\"\"", "must name a folder"));
        }
        let name = target.file_name().map(OsStr::to_os_string).ok_or_else(|| bad("must name a folder (not `.`, `..` or a root)".into()))?;
        if is_staging_name(&name) {
            return Err(bad(
                "is named like the hidden staging folder of another output (.NAME.partial-PID, .NAME.old-PID): give another name".into(),
            ));
        }
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        check_parent(&parent).map_err(bad)?;
        let mut dir = StagedDir {
            flag: flag.to_string(),
            shown: shown.clone(),
            target: parent.join(&name),
            stage: parent.join(hidden(&name, &format!(".partial-{}", std::process::id()))),
            name,
            force,
            inputs: inputs.iter().map(|(f, p)| (f.to_string(), p.to_path_buf())).collect(),
            staged: false,
        };
        dir.check_target()?;
        let stale = dir.stale_folders()?;
        std::fs::create_dir_all(&parent).map_err(|e| bad(format!("cannot create its folder {}: {e}", parent.display())))?;
        for s in &stale {
            let _ = std::fs::remove_dir_all(s);
        }
        std::fs::create_dir(&dir.stage).map_err(|e| bad(format!("cannot create its staging folder beside it: {e}")))?;
        dir.staged = true;
        let marker = dir.stage.join(MARKER);
        std::fs::write(&marker, "written by rotorsweep; the next run into this folder replaces it as a whole\n")
            .map_err(|e| bad(format!("cannot write {MARKER}: {e}")))?;
        Ok(dir)
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// An error of writing into the staging folder, named by the flag and the user's path (`--out`
    /// = pp: cannot write summary.json: …) instead of the hidden staging folder; other errors as
    /// they are.
    pub fn named(&self, e: Error) -> Error {
        match e {
            Error::Io { path, cause } => {
                let what = path.strip_prefix(&self.stage).map(Path::to_path_buf).unwrap_or(path);
                Error::invalid(&self.flag, &self.shown, format!("cannot write {}: {cause}", what.display()))
            }
            e => e,
        }
    }

    /// Write `bytes` to `rel` in the staging folder ([`StagedDir::named`] errors).
    pub fn write(&self, rel: &str, bytes: &[u8]) -> Result<()> {
        let p = self.stage.join(rel);
        std::fs::write(&p, bytes).map_err(Error::io(&p)).map_err(|e| self.named(e))
    }

    /// Move the staged folder to the target: one rename when the target does not exist; else the
    /// old target is first renamed aside (`.NAME.old-PID`, removed afterwards), so the target is
    /// always either the complete old set, absent, or the complete new set. The target is checked
    /// again first (it may have changed during the run): an input moved into it meanwhile is
    /// refused, and on any error the old target stays and the staging folder is removed.
    pub fn commit(mut self) -> Result<()> {
        self.check_target()?;
        let bad = |what: &str, e: std::io::Error| Error::invalid(&self.flag, &self.shown, format!("cannot {what}: {e}"));
        if std::fs::symlink_metadata(&self.target).is_ok() {
            let old = self.target.with_file_name(hidden(&self.name, &format!(".old-{}", std::process::id())));
            std::fs::rename(&self.target, &old).map_err(|e| bad("move the old folder aside", e))?;
            if let Err(e) = std::fs::rename(&self.stage, &self.target) {
                let _ = std::fs::rename(&old, &self.target);
                return Err(bad("move the new folder into place", e));
            }
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.stage, &self.target).map_err(|e| bad("move the new folder into place", e))?;
        }
        self.staged = false;
        Ok(())
    }

    fn refuse(&self, why: String) -> Error {
        Error::invalid(&self.flag, &self.shown, why)
    }

    /// The target is absent, or a folder (not a link, not a mount point) that may be replaced and
    /// holds no input.
    fn check_target(&self) -> Result<()> {
        let t = &self.target;
        let m = match std::fs::symlink_metadata(t) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(self.refuse(format!("cannot be inspected: {e}"))),
        };
        if m.file_type().is_symlink() {
            let to = std::fs::read_link(t).map(|l| l.display().to_string()).unwrap_or_default();
            let what = match std::fs::metadata(t) {
                Err(_) => "a symbolic link to nothing",
                Ok(m) if m.is_dir() => "a symbolic link to a folder",
                Ok(_) => "a symbolic link",
            };
            return Err(self.refuse(format!(
                "is {what} (-> {to}): the folder is replaced by a rename, which would replace the link, not what it names; give the folder's own path or a new name"
            )));
        }
        if m.is_file() {
            return Err(self.refuse("is an existing file; must be a folder (new, empty, or any with --force)".into()));
        }
        if !m.is_dir() {
            return Err(self.refuse("is a device, FIFO or socket; must be a folder (new, empty, or any with --force)".into()));
        }
        let parent = t.parent().unwrap_or(Path::new("."));
        if std::fs::metadata(parent).map(|p| p.dev() != m.dev()).unwrap_or(false) {
            return Err(self.refuse("is a mount point: it cannot be replaced by a rename; name a folder inside it".into()));
        }
        self.holds_no_input(t, "the folder it replaces")?;
        let marked = std::fs::symlink_metadata(t.join(MARKER)).map(|m| m.is_file()).unwrap_or(false);
        let empty = std::fs::read_dir(t).map_err(|e| self.refuse(format!("cannot be read: {e}")))?.next().is_none();
        if !self.force && !marked && !empty {
            return Err(self.refuse(
                "is a folder that is not empty and not an earlier rotorsweep output; use --force to replace it, or name a new folder"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Refuse when the tree at `root` (`what`, to be deleted) holds one of the inputs: the path
    /// named or the file it resolves to lies in it, or a file in it has the input's device and
    /// inode (a hard link). Links inside the tree are not followed (a deletion removes the link).
    fn holds_no_input(&self, root: &Path, what: &str) -> Result<()> {
        if self.inputs.is_empty() {
            return Ok(());
        }
        let ids: Vec<Identity> = self.inputs.iter().map(|(f, p)| identity(f, p)).collect();
        let canon = std::fs::canonicalize(root).map_err(|e| self.refuse(format!("{what} cannot be resolved: {e}")))?;
        let refuse = |i: &Identity, link: Option<&Path>| {
            let link = link.map(|l| format!(" (a hard link to it: {})", l.display())).unwrap_or_default();
            self.refuse(format!(
                "{what} holds the input {} ({}){link}, which would be deleted with it: move the input out of it or name another folder (--force never deletes an input)",
                i.given.display(),
                i.flag
            ))
        };
        for i in &ids {
            if [&i.named, &i.resolved].iter().any(|p| p.as_ref().is_some_and(|p| p.starts_with(&canon))) {
                return Err(refuse(i, None));
            }
        }
        let mut stack = vec![root.to_path_buf()];
        while let Some(d) = stack.pop() {
            let entries = std::fs::read_dir(&d)
                .map_err(|e| self.refuse(format!("{} cannot be read to check it holds no input: {e}", d.display())))?;
            for e in entries {
                let e = e.map_err(|e| self.refuse(format!("{} cannot be read to check it holds no input: {e}", d.display())))?;
                let m = std::fs::symlink_metadata(e.path())
                    .map_err(|x| self.refuse(format!("{} cannot be inspected: {x}", e.path().display())))?;
                if let Some(i) = ids.iter().find(|i| i.id == Some((m.dev(), m.ino()))) {
                    return Err(refuse(i, Some(&e.path())));
                }
                if m.is_dir() {
                    stack.push(e.path());
                }
            }
        }
        Ok(())
    }

    /// The stale staging and set-aside folders beside the target that may be removed: named by
    /// this module, real folders holding the marker, of a dead process (or this process's own
    /// PID, reused), and holding no input (else refused). One in the way of this run's own names
    /// that is not removable is refused; other unprovable ones are left alone.
    fn stale_folders(&self) -> Result<Vec<PathBuf>> {
        let parent = self.target.parent().unwrap_or(Path::new("."));
        let Ok(entries) = std::fs::read_dir(parent) else { return Ok(Vec::new()) };
        let ours = [self.stage.file_name().map(OsStr::to_os_string), Some(hidden(&self.name, &format!(".old-{}", std::process::id())))];
        let mut stale = Vec::new();
        for e in entries.flatten() {
            let entry = e.file_name();
            let Some(pid) = staging_pid(&self.name, &entry) else { continue };
            let mine = ours.iter().any(|o| o.as_deref() == Some(entry.as_os_str()));
            let real = e.file_type().map(|t| t.is_dir()).unwrap_or(false);
            let marked = std::fs::symlink_metadata(e.path().join(MARKER)).map(|m| m.is_file()).unwrap_or(false);
            if real && marked && (mine || !alive(pid)) {
                self.holds_no_input(&e.path(), &format!("the stale staging folder {} a killed run left", e.path().display()))?;
                stale.push(e.path());
            } else if mine {
                return Err(self.refuse(format!(
                    "{} is in the way of its staging folder and was not made by rotorsweep: move it",
                    e.path().display()
                )));
            }
        }
        Ok(stale)
    }
}

/// The nearest existing folder above the target must be a folder (the rest is created).
fn check_parent(parent: &Path) -> std::result::Result<(), String> {
    for a in parent.ancestors().filter(|a| !a.as_os_str().is_empty()) {
        match std::fs::metadata(a) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => return Err(format!("{} is not a folder", a.display())),
            Err(e) if matches!(e.kind(), std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory) => {
                if e.kind() == std::io::ErrorKind::NotFound && std::fs::symlink_metadata(a).is_ok() {
                    return Err(format!("{} is a symbolic link to nothing", a.display()));
                }
            }
            Err(e) => return Err(format!("{} cannot be inspected: {e}", a.display())),
        }
    }
    Ok(())
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if self.staged {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

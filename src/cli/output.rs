//! An output folder written all at once: the run writes into a fresh hidden sibling folder
//! (`.NAME.partial-PID`), which replaces the target by rename only when everything is written.
//! An interrupted run (even SIGKILL) therefore never leaves a target that mixes new and old files
//! or looks finished; its staging folder is removed by the next run (its PID is gone). The target
//! is checked before any computation: an existing file, or a non-empty folder without `--force`,
//! is refused at once (exit code 2), unless the folder is an earlier output of rotorsweep (it
//! holds the marker file [`MARKER`]), which is replaced as a whole.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Marker file written into every output folder: such a folder may be replaced without `--force`.
pub const MARKER: &str = ".rotorsweep-output";

/// A staged output folder.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    stage: PathBuf,
    committed: bool,
}

/// Whether process `pid` is alive (Linux: /proc; elsewhere assume it is, and keep its folder).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

impl StagedDir {
    /// Check `target` (the value of `flag`), clean stale staging folders beside it and create a
    /// fresh staging folder.
    pub fn prepare(flag: &str, target: &Path, force: bool) -> Result<Self> {
        let shown = target.display().to_string();
        if target.exists() && !target.is_dir() {
            return Err(Error::invalid(flag, &shown, "is an existing file; must be a folder (new, empty, or any with --force)"));
        }
        if target.is_dir()
            && !force
            && !target.join(MARKER).is_file()
            && std::fs::read_dir(target).map_err(Error::io(target))?.next().is_some()
        {
            return Err(Error::invalid(
                flag,
                &shown,
                "is a folder that is not empty and not an earlier rotorsweep output; use --force to replace it, or name a new folder",
            ));
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| Error::invalid(flag, &shown, "must name a folder (not `.`, `..` or a root)"))?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(Error::io(&parent))?;
        for e in std::fs::read_dir(&parent).map_err(Error::io(&parent))?.flatten() {
            let f = e.file_name().to_string_lossy().into_owned();
            let pid = [format!(".{name}.partial-"), format!(".{name}.old-")]
                .iter()
                .find_map(|p| f.strip_prefix(p.as_str()).and_then(|r| r.parse::<u32>().ok()));
            if let Some(pid) = pid {
                if pid == std::process::id() || !alive(pid) {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let stage = parent.join(format!(".{name}.partial-{}", std::process::id()));
        std::fs::create_dir(&stage).map_err(Error::io(&stage))?;
        let marker = stage.join(MARKER);
        std::fs::write(&marker, "written by rotorsweep; the next run into this folder replaces it as a whole\n")
            .map_err(Error::io(&marker))?;
        Ok(StagedDir { target: target.to_path_buf(), stage, committed: false })
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// Move the staged folder to the target: one rename when the target does not exist; else the
    /// old target is first renamed aside (`.NAME.old-PID`, removed afterwards), so the target is
    /// always either the complete old set, absent, or the complete new set.
    pub fn commit(mut self) -> Result<()> {
        if self.target.exists() {
            let name = self.target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let old = self.stage.with_file_name(format!(".{name}.old-{}", std::process::id()));
            std::fs::rename(&self.target, &old).map_err(Error::io(&self.target))?;
            if let Err(e) = std::fs::rename(&self.stage, &self.target) {
                let _ = std::fs::rename(&old, &self.target);
                return Err(Error::io(&self.target)(e));
            }
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.stage, &self.target).map_err(Error::io(&self.target))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

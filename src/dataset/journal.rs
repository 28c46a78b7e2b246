//! The partial file of a run being written and its journal: each finished chunk's records are
//! appended to `.NAME.partial` and synced, then committed to `.NAME.partial.json`, which says
//! which run they belong to, how many records and bytes are committed, and the FNV-1a 64 hash of
//! those bytes; the journal seals itself with a hash of its own fields. `--resume` trusts neither
//! file: it checks the seal, the run, and re-reads the committed bytes (length, hash, one line a
//! record, consecutive ids from the shard's first, the status counts) before it keeps any of them.

use crate::atomic::write_atomic;
use crate::dataset::hash::{fnv1a64, fnv_text, FNV_OFFSET};
use crate::dataset::names::partial_paths;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{BufRead, Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The seal field with an empty value, as serde writes it.
const SEAL_EMPTY: &str = "\"seal\":\"\"";

/// What a run needs to know to resume: which run the partial file belongs to, how far it got.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Journal {
    /// Identity of the run: sweep and model hashes, backend, precision, format, shard, kernel.
    pub run_key: String,
    /// Id of the first point (the shard's first).
    pub first_id: usize,
    /// Points completed (from `first_id`).
    pub done: usize,
    /// Bytes of the partial file that hold those points' lines.
    pub bytes: u64,
    /// FNV-1a 64 of those bytes (`fnv1a64:` + 16 hex digits).
    pub hash: String,
    /// Trajectory steps so far.
    pub steps: u64,
    /// Wall time so far [s].
    pub wall_s: f64,
    /// GPU time so far [s].
    pub gpu_s: Option<f64>,
    /// Points per status so far.
    pub status_counts: BTreeMap<String, usize>,
    /// FNV-1a 64 of the journal's JSON text with this field's value empty: an edited journal is
    /// refused.
    #[serde(default)]
    pub seal: String,
}

impl Journal {
    /// The journal of a run `run_key` starting at point `first_id` with nothing committed.
    pub fn new(run_key: &str, first_id: usize) -> Journal {
        Journal {
            run_key: run_key.to_string(),
            first_id,
            done: 0,
            bytes: 0,
            hash: fnv_text(FNV_OFFSET),
            steps: 0,
            wall_s: 0.0,
            gpu_s: None,
            status_counts: BTreeMap::new(),
            seal: String::new(),
        }
    }

    /// Count a chunk of `statuses.len()` records in `bytes` bytes that took `steps` trajectory
    /// steps, `wall_s` and `gpu_s` (the hash is the caller's).
    pub fn tally(&mut self, bytes: u64, statuses: &[&str], steps: u64, wall_s: f64, gpu_s: Option<f64>) {
        self.done += statuses.len();
        self.bytes += bytes;
        self.steps += steps;
        self.wall_s += wall_s;
        if let Some(g) = gpu_s {
            *self.gpu_s.get_or_insert(0.0) += g;
        }
        for s in statuses {
            *self.status_counts.entry(s.to_string()).or_insert(0) += 1;
        }
    }

    /// The journal's JSON, sealed: the seal is the hash of this text with the seal's value empty
    /// (computed on the text, not on parsed numbers, which need not round-trip to the last bit).
    fn sealed_text(&self) -> String {
        let bare = serde_json::to_string(&Journal { seal: String::new(), ..self.clone() }).unwrap_or_default();
        let seal = fnv_text(fnv1a64(FNV_OFFSET, bare.as_bytes()));
        bare.replacen(SEAL_EMPTY, &format!("\"seal\":\"{seal}\""), 1)
    }

    /// True when `text` (a journal as written) carries the seal of its own other fields.
    fn seal_holds(text: &str) -> bool {
        let Some(at) = text.rfind("\"seal\":\"") else { return false };
        let rest = &text[at + SEAL_EMPTY.len() - 1..];
        let Some(end) = rest.find('"') else { return false };
        let bare = format!("{}{SEAL_EMPTY}{}", &text[..at], &rest[end + 1..]);
        rest[..end] == fnv_text(fnv1a64(FNV_OFFSET, bare.as_bytes()))
    }

    /// Read and check the journal at `path` of the run `key`: parsed strictly (no unknown or
    /// duplicate fields), sealed, and of this run. Refusals name `--resume` and the file.
    pub fn read(path: &Path, key: &str) -> Result<Journal> {
        let bad = |why: String| {
            Error::invalid("--resume", path.display(), format!("{why}: delete it and the partial file, or run without --resume"))
        };
        let text = crate::model::read_bounded(path)?;
        let j: Journal =
            crate::model::parse_json(&text, &path.display().to_string()).map_err(|e| bad(format!("the journal is damaged ({e})")))?;
        if !Journal::seal_holds(text.trim_end()) {
            return Err(bad("the journal was changed after it was written (its seal does not match its fields)".into()));
        }
        if j.run_key != key {
            return Err(bad(
                "the partial run there belongs to another sweep, model, backend, precision, format, shard or kernel version".into()
            ));
        }
        // The times a resumed run carries into its manifest pass merge's check of them.
        super::identity::check_times(j.wall_s, j.gpu_s, super::identity::key_backend(key))
            .map_err(|why| bad(format!("the journal's {why}")))?;
        Ok(j)
    }

    /// Check that the first `self.bytes` bytes of `path` are exactly the committed records:
    /// length, hash, one line a record with ids `first_id…first_id + done − 1`, and the status
    /// counts. Returns the hash state of those bytes (to continue it).
    pub fn verify(&self, path: &Path) -> Result<u64> {
        let bad =
            |why: String| Error::invalid("--resume", path.display(), format!("{why}: delete it and its journal, or run without --resume"));
        let file = std::fs::File::open(path).map_err(Error::io(path))?;
        let len = file.metadata().map_err(Error::io(path))?.len();
        if len < self.bytes {
            return Err(bad(format!("the file ({len} bytes) is shorter than the {} bytes its journal commits", self.bytes)));
        }
        let mut r = std::io::BufReader::new(file.take(self.bytes));
        let (mut h, mut n, mut line) = (FNV_OFFSET, 0usize, Vec::new());
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        loop {
            line.clear();
            if r.read_until(b'\n', &mut line).map_err(Error::io(path))? == 0 {
                break;
            }
            h = fnv1a64(h, &line);
            if line.last() != Some(&b'\n') {
                return Err(bad(format!("the committed bytes end inside a record (after {n} whole records)")));
            }
            let (id, status) = record_head(&line).ok_or_else(|| bad(format!("committed record {n} is not a record line")))?;
            if id != self.first_id + n {
                return Err(bad(format!("committed record {n} has id {id}, expected {}", self.first_id + n)));
            }
            *counts.entry(status).or_insert(0) += 1;
            n += 1;
        }
        if n != self.done {
            return Err(bad(format!("the committed bytes hold {n} records, its journal says {}", self.done)));
        }
        if fnv_text(h) != self.hash {
            return Err(bad("the committed bytes do not match the hash in its journal (changed after they were written)".into()));
        }
        let nonzero = |m: &BTreeMap<String, usize>| m.iter().filter(|(_, &v)| v > 0).map(|(k, v)| (k.clone(), *v)).collect::<Vec<_>>();
        if nonzero(&counts) != nonzero(&self.status_counts) {
            return Err(bad(format!("the records' statuses {counts:?} differ from its journal's {:?}", self.status_counts)));
        }
        Ok(h)
    }
}

/// The id and status of a record line (flat or nested: both start with `{"id":N` and carry a
/// top-level `"status"` string).
pub fn record_head(line: &[u8]) -> Option<(usize, String)> {
    #[derive(Deserialize)]
    struct Head {
        id: usize,
        status: String,
    }
    let h: Head = serde_json::from_slice(line).ok()?;
    Some((h.id, h.status))
}

/// The partial data file of a run being written, chunk by chunk, with its journal.
pub struct Partial {
    /// The partial data file.
    pub path: PathBuf,
    /// Its journal.
    pub journal_path: PathBuf,
    file: std::fs::File,
    /// Where the run stands.
    pub journal: Journal,
    /// FNV-1a 64 state of the committed bytes.
    state: u64,
}

impl Partial {
    /// Open the partial file of `data` for run `key` from point `first_id`: continued from its
    /// journal when `resume` (after [`Journal::read`] and [`Journal::verify`]; bytes past the
    /// last committed chunk are cut), else started empty. Never written through: a fresh run
    /// unlinks whatever is at the partial file's name and creates a new file, and a continued
    /// partial file that shares its data with another name (a hard link, `cp -al`) is first
    /// copied to a file of its own. The caller holds the output's lock.
    pub fn open(data: &Path, key: &str, first_id: usize, resume: bool) -> Result<Partial> {
        let (path, journal_path) = partial_paths(data);
        let mut journal = Journal::new(key, first_id);
        let mut state = FNV_OFFSET;
        if resume && journal_path.exists() && path.exists() {
            let j = Journal::read(&journal_path, key)?;
            if j.first_id != first_id {
                return Err(Error::invalid(
                    "--resume",
                    journal_path.display(),
                    format!("starts at point {}, this run at {first_id}", j.first_id),
                ));
            }
            state = j.verify(&path)?;
            journal = j;
        }
        let cannot = |e: std::io::Error| {
            Error::invalid("--out", data.display(), format!("cannot write the partial file {} in its folder: {e}", path.display()))
        };
        let file = if journal.done > 0 { own_copy(&path, journal.bytes).map_err(cannot)? } else { fresh(&path).map_err(cannot)? };
        file.set_len(journal.bytes).map_err(cannot)?;
        let mut p = Partial { path, journal_path, file, journal, state };
        p.file.seek(std::io::SeekFrom::Start(p.journal.bytes)).map_err(Error::io(&p.path))?;
        // Written now even when continued: a stale journal of another run is replaced before the
        // first append, and a folder that takes no new file fails before any work.
        p.save().map_err(|e| match e {
            Error::Io { cause, path } => {
                Error::invalid("--out", data.display(), format!("cannot write the journal {}: {cause}", path.display()))
            }
            other => other,
        })?;
        Ok(p)
    }

    fn save(&mut self) -> Result<()> {
        write_atomic(&self.journal_path, &self.journal.sealed_text())
    }

    /// Append a completed chunk's lines (each without its newline) and commit it to the journal:
    /// data synced first, then the journal replaced, so a kill at any moment leaves a journal
    /// that points at whole chunks only.
    pub fn append(&mut self, lines: &[String], statuses: &[&str], steps: u64, wall_s: f64, gpu_s: Option<f64>) -> Result<()> {
        let mut buf = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
        for l in lines {
            buf.push_str(l);
            buf.push('\n');
        }
        self.file.write_all(buf.as_bytes()).map_err(Error::io(&self.path))?;
        self.file.sync_data().map_err(Error::io(&self.path))?;
        crate::fault::point("append");
        self.state = fnv1a64(self.state, buf.as_bytes());
        self.journal.tally(buf.len() as u64, statuses, steps, wall_s, gpu_s);
        self.journal.hash = fnv_text(self.state);
        self.save()
    }

    /// Remove the partial file (if still there) and then the journal.
    pub fn finish(self) -> Result<()> {
        drop(self.file);
        let _ = std::fs::remove_file(&self.path);
        crate::fault::point("unlink");
        std::fs::remove_file(&self.journal_path).map_err(Error::io(&self.journal_path))
    }
}

/// A new, empty file at `path`: whatever is there is unlinked first (a link or a hard-linked
/// file loses only this name), then the file is created exclusively.
fn fresh(path: &Path) -> std::io::Result<std::fs::File> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    std::fs::OpenOptions::new().read(true).write(true).create_new(true).open(path)
}

/// The partial file at `path` opened for appending after its first `bytes` bytes, as a file no
/// other name shares: a regular file of one link is opened as it is; one with more links (or
/// anything else) has its first `bytes` bytes copied into a fresh temporary renamed onto `path`.
fn own_copy(path: &Path, bytes: u64) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::MetadataExt;
    let meta = std::fs::symlink_metadata(path)?;
    if meta.is_file() && meta.nlink() == 1 {
        return std::fs::OpenOptions::new().read(true).write(true).open(path);
    }
    let tmp = crate::atomic::temporary_path(path);
    let mut out = crate::atomic::create_temporary(&tmp)?;
    let copied = std::fs::File::open(path).and_then(|src| std::io::copy(&mut src.take(bytes), &mut out));
    let done = copied.and_then(|_| out.sync_all()).and_then(|_| std::fs::rename(&tmp, path));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done?;
    std::fs::OpenOptions::new().read(true).write(true).open(path)
}

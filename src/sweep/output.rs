//! Writing a sweep run: shards (`--shard K/N` or Slurm's array variables), file names that a glob
//! loads, chunked streaming (the host holds one chunk of records), a partial file and its journal
//! so an interrupted run never leaves a finished-looking file and `--resume` completes it
//! byte-identical, and the manifest written beside the data.

use super::dataset::{flat_columns, fnv1a64, fnv_text, hash, header, Column, Header, FNV_OFFSET, SCHEMA_VERSION};
use super::spec::Sweep;
use crate::error::{Error, Result};
use crate::reduced::Precision;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Record layout of a dataset file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// One JSON document: `{"header": …, "records": [nested records]}`.
    Json,
    /// JSON Lines: one flat record a line, with a `.manifest.json` beside it.
    Jsonl,
}

/// Shard K of N: points `K·len/N … (K+1)·len/N` (contiguous, disjoint, covering the sweep).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Shard index, 0-based.
    pub index: usize,
    /// Shard count.
    pub count: usize,
}

/// Most shards a sweep may be split into.
pub const MAX_SHARDS: usize = 1_000_000;

impl Shard {
    /// Parse `K/N` (0 ≤ K < N).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = |why: &str| Error::invalid("--shard", text, why.to_string());
        let (k, n) = text.split_once('/').ok_or_else(|| bad("must be K/N, e.g. 0/8"))?;
        let k: usize = k.trim().parse().map_err(|_| bad("K must be an integer >= 0"))?;
        let n: usize = n.trim().parse().map_err(|_| bad("N must be an integer >= 1"))?;
        Shard::new(k, n, "--shard")
    }

    /// Shard `index` of `count`, checked (`field` names the source in errors).
    pub fn new(index: usize, count: usize, field: &str) -> Result<Shard> {
        if !(1..=MAX_SHARDS).contains(&count) {
            return Err(Error::invalid(field, format!("{index}/{count}"), format!("the shard count must be in 1..={MAX_SHARDS}")));
        }
        if index >= count {
            return Err(Error::invalid(
                field,
                format!("{index}/{count}"),
                format!("the shard index must be in 0..{count} (0-based, K < N)"),
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard of this Slurm array task: `SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`; `None` outside a job array.
    pub fn from_slurm(env: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>> {
        let (id, count) = match (env("SLURM_ARRAY_TASK_ID"), env("SLURM_ARRAY_TASK_COUNT")) {
            (Some(id), Some(count)) => (id, count),
            (None, _) => return Ok(None),
            (Some(id), None) => {
                return Err(Error::invalid(
                    "SLURM_ARRAY_TASK_COUNT",
                    format!("unset (SLURM_ARRAY_TASK_ID = {id})"),
                    "must be set with SLURM_ARRAY_TASK_ID (Slurm sets both in a job array): or give --shard K/N",
                ))
            }
        };
        let num = |name: &str, v: &str| -> Result<usize> {
            v.trim().parse().map_err(|_| Error::invalid(name, v, "must be a non-negative integer (set by Slurm)"))
        };
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let count = num("SLURM_ARRAY_TASK_COUNT", &count)?;
        let min = match env("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        if id < min {
            return Err(Error::invalid("SLURM_ARRAY_TASK_ID", id, format!("must be >= SLURM_ARRAY_TASK_MIN ({min})")));
        }
        // A stepped array (--array=0-10:5) numbers its tasks min, min + step, …
        let step = match env("SLURM_ARRAY_TASK_STEP") {
            Some(s) => num("SLURM_ARRAY_TASK_STEP", &s)?.max(1),
            None => 1,
        };
        if (id - min) % step != 0 {
            return Err(Error::invalid(
                "SLURM_ARRAY_TASK_ID",
                id,
                format!("must be SLURM_ARRAY_TASK_MIN ({min}) + k x SLURM_ARRAY_TASK_STEP ({step})"),
            ));
        }
        Shard::new((id - min) / step, count, "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT").map(Some)
    }

    /// The points of this shard of a sweep of `len` points.
    pub fn range(&self, len: usize) -> std::ops::Range<usize> {
        let at = |k: usize| ((k as u128 * len as u128) / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

/// The data file of `out` for `shard`: `data.jsonl` → `data-00003-of-00008.jsonl` (the
/// Hugging Face naming, so `data-*.jsonl` loads every shard).
pub fn shard_path(out: &Path, shard: Option<Shard>) -> PathBuf {
    let Some(s) = shard else { return out.to_path_buf() };
    let stem = out.file_stem().map(|x| x.to_string_lossy().to_string()).unwrap_or_else(|| "data".into());
    // Five digits (the Hub's convention) up to 99 999 shards, more beyond: one width per run, so
    // the names sort in shard order.
    let w = s.count.to_string().len().max(5);
    let name = match out.extension() {
        Some(e) => format!("{stem}-{:0w$}-of-{:0w$}.{}", s.index, s.count, e.to_string_lossy()),
        None => format!("{stem}-{:0w$}-of-{:0w$}", s.index, s.count),
    };
    out.with_file_name(name)
}

/// The manifest beside a data file: `data.jsonl` → `data.manifest.json`.
pub fn manifest_path(data: &Path) -> PathBuf {
    let stem = data.file_stem().map(|x| x.to_string_lossy().to_string()).unwrap_or_else(|| "data".into());
    data.with_file_name(format!("{stem}.manifest.json"))
}

/// The partial file and its journal of a data file (hidden names beside it).
pub fn partial_paths(data: &Path) -> (PathBuf, PathBuf) {
    let name = data.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    (data.with_file_name(format!(".{name}.partial")), data.with_file_name(format!(".{name}.partial.json")))
}

/// What a run needs to know to resume: which run the partial file belongs to, how far it got.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Journal {
    /// Identity of the run: sweep and model hashes, backend, precision, format, shard.
    pub run_key: String,
    /// Points completed (from the shard's first point).
    pub done: usize,
    /// Bytes of the partial file that hold those points' lines.
    pub bytes: u64,
    /// Trajectory steps so far.
    pub steps: u64,
    /// Wall time so far [s].
    pub wall_s: f64,
    /// GPU time so far [s].
    pub gpu_s: Option<f64>,
    /// Points per status so far.
    pub status_counts: BTreeMap<String, usize>,
}

/// The manifest (dataset card) of a data file: the run's [`Header`] and what is in the file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// What was run, on what, and how it went (its fields sit at the top level of the JSON).
    #[serde(flatten)]
    pub run: Header,
    /// `json` or `jsonl`.
    pub format: Format,
    /// The data file (a name in the manifest's folder).
    pub data_file: String,
    /// FNV-1a 64 of the data file's bytes.
    pub data_hash: String,
    /// Records in the data file.
    pub records: usize,
    /// Seed of a sampled sweep.
    pub seed: Option<u64>,
    /// Sampling method of a sampled sweep.
    pub method: Option<String>,
    /// The columns of a flat record (JSON Lines).
    pub columns: Vec<Column>,
}

/// The identity of a run, for its journal: sweep, model, backend, precision, format, shard,
/// schema, and the kernel (the hash of its WGSL source, the CPU mirror's twin), so that a partial
/// run of another kernel version is not continued with this one's records.
pub fn run_key(sweep: &Sweep, backend: &str, precision: Precision, format: Format, shard: Option<Shard>) -> String {
    format!(
        "{}|{}|{backend}|{precision:?}|{format:?}|{:?}|schema{SCHEMA_VERSION}|kernel{}",
        hash(&sweep.spec),
        hash(&sweep.rotor.spec),
        shard.map(|s| (s.index, s.count)),
        hash(&crate::gpu::shader::source(precision, crate::gpu::shader::DEFAULT_WORKGROUP))
    )
}

/// FNV-1a 64 of a file's bytes, streamed.
pub fn file_hash(path: &Path) -> Result<String> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(Error::io(path))?;
    let mut h = FNV_OFFSET;
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(Error::io(path))?;
        if n == 0 {
            break;
        }
        h = fnv1a64(h, &buf[..n]);
    }
    Ok(fnv_text(h))
}

/// Write `path` atomically: `fill` writes a temporary file in the same folder (buffered), which
/// is synced and renamed to `path`; on any error the temporary file is removed and `path` is
/// untouched. `before_rename` runs between the sync and the rename (e.g. to write a manifest
/// first, so that a data file never appears without its manifest).
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    before_rename: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let io = Error::io(path);
    let write = || -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()
    };
    let done = write().map_err(&io).and_then(|_| before_rename(&tmp)).and_then(|_| std::fs::rename(&tmp, path).map_err(&io));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// Write `text` to `path` atomically ([`write_atomic_with`]).
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(text.as_bytes()), |_| Ok(()))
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
}

impl Partial {
    /// Open the partial file of `data`: continued from its journal when `resume` and the journal
    /// belongs to `key` (the file cut back to the last completed chunk), else started empty.
    pub fn open(data: &Path, key: &str, resume: bool) -> Result<Partial> {
        let (path, journal_path) = partial_paths(data);
        let fresh =
            Journal { run_key: key.to_string(), done: 0, bytes: 0, steps: 0, wall_s: 0.0, gpu_s: None, status_counts: BTreeMap::new() };
        let mut journal = fresh.clone();
        if resume && journal_path.exists() && path.exists() {
            let text = std::fs::read_to_string(&journal_path).map_err(Error::io(&journal_path))?;
            let j: Journal = serde_json::from_str(&text)
                .map_err(|e| Error::Parse { what: journal_path.display().to_string(), message: e.to_string() })?;
            if j.run_key != key {
                return Err(Error::invalid(
                    "--resume",
                    journal_path.display(),
                    "the partial run there belongs to another sweep, model, backend, precision, format, shard or kernel version: delete it or run without --resume",
                ));
            }
            journal = j;
        }
        let file = std::fs::OpenOptions::new().create(true).read(true).write(true).truncate(false).open(&path).map_err(Error::io(&path))?;
        if journal.bytes > 0 {
            // The journal commits whole chunks: the file holds at least that many bytes and the
            // last committed one ends a line. Anything else was damaged after the fact.
            use std::io::{Read, Seek};
            let len = file.metadata().map_err(Error::io(&path))?.len();
            let mut last = [0u8; 1];
            let ok = len >= journal.bytes && {
                let mut f = &file;
                f.seek(std::io::SeekFrom::Start(journal.bytes - 1)).and_then(|_| f.read_exact(&mut last)).is_ok() && last[0] == b'\n'
            };
            if !ok {
                return Err(Error::invalid(
                    "--resume",
                    path.display(),
                    format!(
                        "the partial file ({len} bytes) does not hold the {} bytes of whole records its journal commits: delete it and its journal, or run without --resume",
                        journal.bytes
                    ),
                ));
            }
        }
        file.set_len(journal.bytes).map_err(Error::io(&path))?;
        let mut p = Partial { path, journal_path, file, journal };
        use std::io::Seek;
        p.file.seek(std::io::SeekFrom::Start(p.journal.bytes)).map_err(Error::io(&p.path))?;
        if p.journal == fresh {
            p.save()?;
        }
        Ok(p)
    }

    fn save(&self) -> Result<()> {
        let text = serde_json::to_string(&self.journal).map_err(|e| Error::Numerical(format!("cannot write the journal: {e}")))?;
        write_atomic(&self.journal_path, &text)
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
        let j = &mut self.journal;
        j.done += lines.len();
        j.bytes += buf.len() as u64;
        j.steps += steps;
        j.wall_s += wall_s;
        if let Some(g) = gpu_s {
            *j.gpu_s.get_or_insert(0.0) += g;
        }
        for s in statuses {
            *j.status_counts.entry(s.to_string()).or_insert(0) += 1;
        }
        self.save()
    }

    /// Remove the journal (the partial file has been renamed or copied into place).
    pub fn finish(self) -> Result<()> {
        drop(self.file);
        let _ = std::fs::remove_file(&self.path);
        std::fs::remove_file(&self.journal_path).map_err(Error::io(&self.journal_path))
    }
}

/// The manifest of a finished file (what `run` and `merge` write).
#[allow(clippy::too_many_arguments)]
pub fn manifest(
    sweep: &Sweep,
    format: Format,
    data: &Path,
    shard: Option<Shard>,
    range: std::ops::Range<usize>,
    backend: &str,
    adapter: &str,
    precision: Precision,
    j: &Journal,
) -> Result<Manifest> {
    let s = &sweep.rotor.spec;
    let sample = sweep.spec.sample.as_ref();
    Ok(Manifest {
        run: header(sweep, shard, range.clone(), backend, adapter.into(), precision, j),
        format,
        data_file: data.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(),
        data_hash: file_hash(data)?,
        records: range.len(),
        seed: sample.map(|x| x.seed),
        method: sample.map(|x| serde_json::to_value(x.method).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()),
        columns: flat_columns(s.cracks.len(), s.discs.len(), s.ambs.len(), sweep.spec.run.orbit_points),
    })
}

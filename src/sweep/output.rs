//! Writing a sweep run: shards (`--shard K/N` or Slurm's array variables), file names that a glob
//! loads, chunked streaming (the host holds one chunk of records), a partial file and its journal
//! so an interrupted run never leaves a finished-looking file and `--resume` completes it
//! byte-identical, and the manifest written beside the data.

use super::dataset::{flat_columns, fnv1a64, fnv_text, hash, header, Column, Header, FNV_OFFSET, SCHEMA_VERSION};
pub use super::journal::{Journal, Partial};
use super::spec::Sweep;
use crate::error::{Error, Result};
use crate::reduced::Precision;
use serde::{Deserialize, Serialize};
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
    /// Parquet: the flat records as typed columns, one row group per chunk, with a
    /// `.manifest.json` beside it and the manifest inside it ([`super::parquet`]).
    Parquet,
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

/// The manifest beside a data file: its whole name and `.manifest.json` (`data.jsonl` →
/// `data.jsonl.manifest.json`), so `NAME.jsonl`, `NAME.parquet`, `NAME.json` and `NAME` each
/// have their own.
pub fn manifest_path(data: &Path) -> PathBuf {
    let mut name = data.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| "data".into());
    name.push(".manifest.json");
    data.with_file_name(name)
}

/// The manifest name of rotorsweep 0.1.0's first releases, `data.jsonl` → `data.manifest.json`
/// (shared by every extension of one stem): read for one release where its `data_file` names
/// `data`, and removed when `data` is replaced.
pub fn legacy_manifest_path(data: &Path) -> Option<PathBuf> {
    let stem = data.file_stem()?;
    data.extension()?;
    let mut name = stem.to_os_string();
    name.push(".manifest.json");
    Some(data.with_file_name(name))
}

/// The legacy manifest of `data` ([`legacy_manifest_path`]) when one is there and its
/// `data_file` names `data` (another file's legacy manifest is not `data`'s).
pub fn legacy_manifest_of(data: &Path) -> Option<PathBuf> {
    let p = legacy_manifest_path(data)?;
    let text = crate::model::read_bounded(&p).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let name = data.file_name()?.to_str()?;
    (v.get("data_file").and_then(|d| d.as_str()) == Some(name)).then_some(p)
}

/// The most seconds a run's time fields may hold (about 3 000 years): their sums stay finite.
pub const MAX_SECONDS: f64 = 1e11;

/// Check a run's times as a manifest or journal holds them: `wall_s` and `gpu_s` finite, in
/// `0..=MAX_SECONDS` and not `-0`, and `gpu_s` only on the `gpu` backend. The reason, on failure.
pub fn check_times(wall_s: f64, gpu_s: Option<f64>, backend: &str) -> std::result::Result<(), String> {
    let fine = |t: f64| t.is_finite() && (0.0..=MAX_SECONDS).contains(&t) && !t.is_sign_negative();
    if !fine(wall_s) || gpu_s.is_some_and(|g| !fine(g)) {
        return Err(format!("times must be finite, in 0..={MAX_SECONDS:e} s and not -0 (wall_s {wall_s:e} s, gpu_s {gpu_s:?} s)"));
    }
    if gpu_s.is_some() && backend != "gpu" {
        return Err(format!("gpu_s ({gpu_s:?}) is measured on the gpu backend only, this run is {backend}"));
    }
    Ok(())
}

/// The partial file and its journal of a data file (hidden names beside it).
pub fn partial_paths(data: &Path) -> (PathBuf, PathBuf) {
    (companion(data, ".partial"), companion(data, ".partial.json"))
}

/// A hidden companion of `data`: `.NAME` + `suffix` beside it (from the name's raw bytes).
pub fn companion(data: &Path, suffix: &str) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(data.file_name().unwrap_or("out".as_ref()));
    name.push(suffix);
    data.with_file_name(name)
}

/// True when the file name `name` is a writer's hidden companion (partial file, journal, lock or
/// temporary) of some output: never a data file.
pub fn is_companion_name(name: &str) -> bool {
    name.starts_with('.')
        && (name.ends_with(".partial") || name.ends_with(".partial.json") || name.ends_with(".lock") || name.contains(".tmp-"))
}

/// The manifest (dataset card) of a data file: the run's [`Header`] and what is in the file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// What was run, on what, and how it went (its fields sit at the top level of the JSON).
    #[serde(flatten)]
    pub run: Header,
    /// `json`, `jsonl` or `parquet`.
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
    /// Class and split counts and the range of every label over the file's points (absent in
    /// manifests of schema 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub labels: Option<super::labels::LabelSummary>,
}

/// The identity of a run, for its journal: sweep, model, backend, precision, format, shard,
/// schema, and the kernel (the hashes of its generated WGSL source and of the CPU mirror's
/// source, `reduced::kernel::MIRROR_SOURCES`), so that a partial run of another kernel version
/// is not continued with this one's records.
pub fn run_key(sweep: &Sweep, backend: &str, precision: Precision, format: Format, shard: Option<Shard>) -> String {
    format!(
        "{}|{}|{backend}|{precision:?}|{format:?}|{:?}|schema{SCHEMA_VERSION}|kernel{}|mirror{}",
        hash(&sweep.spec),
        hash(&sweep.rotor.spec),
        shard.map(|s| (s.index, s.count)),
        hash(&crate::gpu::shader::source(precision, crate::gpu::shader::DEFAULT_WORKGROUP)),
        hash(&crate::reduced::kernel::MIRROR_SOURCES.concat())
    )
}

/// The backend named in a [`run_key`] (its third field).
pub fn key_backend(key: &str) -> &str {
    key.split('|').nth(2).unwrap_or("")
}

/// Remove the manifest beside a data file about to be replaced, and its legacy manifest where
/// that names it (the output contract's first install step).
pub fn remove_manifest(data: &Path) -> Result<()> {
    for m in std::iter::once(manifest_path(data)).chain(legacy_manifest_of(data)) {
        if std::fs::symlink_metadata(&m).is_ok() {
            super::fault::point("unlink");
            std::fs::remove_file(&m).map_err(Error::io(&m))?;
        }
    }
    Ok(())
}

/// FNV-1a 64 of a file's bytes, streamed.
pub fn file_hash(path: &Path) -> Result<String> {
    let f = std::fs::File::open(path).map_err(Error::io(path))?;
    hash_open(&f, &mut std::io::sink()).map_err(Error::io(path))
}

/// FNV-1a 64 of the bytes of the open file `f` from its start to its end, each byte also
/// written to `w` (so what is copied is what is hashed).
pub fn hash_open(f: &std::fs::File, w: &mut dyn Write) -> std::io::Result<String> {
    use std::io::{Read, Seek};
    let mut r = f;
    r.seek(std::io::SeekFrom::Start(0))?;
    let mut h = FNV_OFFSET;
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = r.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h = fnv1a64(h, &buf[..n]);
        w.write_all(&buf[..n])?;
    }
    Ok(fnv_text(h))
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
    super::fault::point("rename");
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

/// The manifest of the finished file `data` whose bytes are the ones journal `j` committed (its
/// `data_hash` is the journal's hash of them; a Parquet file's is set by its writer).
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
        data_hash: j.hash.clone(),
        records: range.len(),
        seed: sample.map(|x| x.seed),
        method: sample.map(|x| serde_json::to_value(x.method).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()),
        columns: flat_columns(&sweep.spec, s, sweep.node, precision),
        labels: Some(super::labels::summary(sweep, range)),
    })
}

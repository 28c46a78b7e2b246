//! Shards of a sweep (`--shard K/N` or Slurm's array variables): contiguous, disjoint point
//! ranges covering the sweep, and the data file name of each (`NAME-KKKKK-of-NNNNN.EXT`, the
//! naming a glob and the Hugging Face Hub load).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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

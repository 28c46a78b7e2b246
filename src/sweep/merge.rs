//! `merge`: join the JSON Lines shards of one sweep into one file and its manifest, after
//! checking that they belong to one run (sweep, model, backend, precision, schema), that every
//! shard 0…N−1 is there exactly once, and that each data file is whole (its hash and record ids
//! match its manifest). The merged data file is byte-identical to the unsharded run's.

use super::dataset::Header;
use super::output::{file_hash, manifest_path, write_atomic, write_atomic_with, Format, Manifest};
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// What a merge did.
#[derive(Debug, Clone)]
pub struct MergeSummary {
    /// Shards joined.
    pub shards: usize,
    /// Records written.
    pub records: usize,
    /// Points per status.
    pub status_counts: BTreeMap<String, usize>,
}

fn read_manifest(path: &Path) -> Result<Manifest> {
    let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
    serde_json::from_str(&text).map_err(|e| Error::Parse { what: path.display().to_string(), message: e.to_string() })
}

/// The manifests named by `inputs`: folders (every `*.manifest.json` in them), manifests, or data
/// files (their manifest beside them).
fn manifests(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(Error::io(p))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.file_name().is_some_and(|n| n.to_string_lossy().ends_with(".manifest.json")))
                .collect();
            found.sort();
            out.extend(found);
        } else if p.to_string_lossy().ends_with(".manifest.json") {
            out.push(p.clone());
        } else {
            let m = manifest_path(p);
            if !m.exists() {
                return Err(Error::invalid(
                    "FILES",
                    p.display(),
                    format!("has no manifest beside it ({}): is it a finished shard?", m.display()),
                ));
            }
            out.push(m);
        }
    }
    out.sort();
    out.dedup();
    if out.is_empty() {
        return Err(Error::invalid("FILES", format!("{inputs:?}"), "no shard manifests (*.manifest.json) found"));
    }
    Ok(out)
}

/// Check that `data` holds exactly the records of `m`: hash, count and ids.
fn check_data(data: &Path, m: &Manifest) -> Result<()> {
    let bad = |why: String| Error::invalid(data.display().to_string(), &m.data_file, why);
    if !data.exists() {
        return Err(bad("the shard's data file is missing".into()));
    }
    if file_hash(data)? != m.data_hash {
        return Err(bad("its bytes do not match its manifest's data_hash (truncated or changed)".into()));
    }
    let f = std::io::BufReader::new(std::fs::File::open(data).map_err(Error::io(data))?);
    let mut next = m.run.first_id;
    for line in f.lines() {
        let line = line.map_err(Error::io(data))?;
        let id: Option<usize> = line.strip_prefix("{\"id\":").and_then(|r| r.split([',', '}']).next()).and_then(|x| x.parse().ok());
        if id != Some(next) {
            return Err(bad(format!("record {} has id {id:?}, expected {next}", next - m.run.first_id)));
        }
        next += 1;
    }
    if next != m.run.end_id {
        return Err(bad(format!("holds ids {}..{next}, its manifest says {}..{}", m.run.first_id, m.run.first_id, m.run.end_id)));
    }
    Ok(())
}

/// Merge the shards named by `inputs` into `out` (and its manifest).
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<MergeSummary> {
    if out.is_dir() {
        return Err(Error::invalid("--out", out.display(), "is a directory: give a file name"));
    }
    if out.to_string_lossy().ends_with(".manifest.json") {
        return Err(Error::invalid("--out", out.display(), "names a manifest: give the merged data file (NAME.jsonl)"));
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        if !parent.is_dir() {
            return Err(Error::invalid("--out", out.display(), "its folder does not exist"));
        }
    }
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let (out_c, out_m) = (canon(out), canon(&manifest_path(out)));
    let mut shards: Vec<(PathBuf, Manifest)> = Vec::new();
    for p in manifests(inputs)? {
        let m = read_manifest(&p)?;
        // The output's own manifest, from an earlier merge into the same folder, is not an input.
        if m.run.shard.is_none() && out_m.is_some() && canon(&p) == out_m {
            continue;
        }
        shards.push((p, m));
    }
    if shards.is_empty() {
        return Err(Error::invalid("FILES", format!("{inputs:?}"), "no shard manifests (*.manifest.json) found"));
    }
    for (p, m) in &shards {
        let data = p.with_file_name(&m.data_file);
        let clash = |x: &Option<PathBuf>| x.is_some() && (*x == canon(p) || *x == canon(&data));
        if clash(&out_c) || clash(&out_m) {
            return Err(Error::invalid("--out", out.display(), format!("is one of the inputs ({}): give a new file name", data.display())));
        }
    }
    let (p0, m0) = &shards[0];
    for (p, m) in &shards {
        let field = p.display().to_string();
        if m.format != Format::Jsonl {
            return Err(Error::invalid(field, "format json", "merge joins JSON Lines shards: run them with --format jsonl"));
        }
        let Some(s) = m.run.shard else {
            return Err(Error::invalid(field, "no shard", "is a whole-sweep file, not a shard"));
        };
        if !(1..=super::output::MAX_SHARDS).contains(&s.count) || s.index >= s.count {
            return Err(Error::invalid(
                field,
                format!("shard {}/{}", s.index, s.count),
                "a damaged manifest: the shard must be K/N with K < N",
            ));
        }
        let r = s.range(m.run.points);
        if m.run.first_id != r.start || m.run.end_id != r.end || m.records != r.len() {
            return Err(Error::invalid(
                field,
                format!("ids {}..{} ({} records)", m.run.first_id, m.run.end_id, m.records),
                format!("a damaged manifest: shard {}/{} of {} points holds ids {}..{}", s.index, s.count, m.run.points, r.start, r.end),
            ));
        }
        let same = m.run.sweep_hash == m0.run.sweep_hash
            && m.run.model_hash == m0.run.model_hash
            && m.run.backend == m0.run.backend
            && m.run.precision == m0.run.precision
            && m.run.schema_version == m0.run.schema_version
            && m.run.rotorsweep_version == m0.run.rotorsweep_version
            && m.run.points == m0.run.points
            && m.run.shard.map(|x| x.count) == m0.run.shard.map(|x| x.count);
        if !same {
            return Err(Error::invalid(
                field,
                format!("shard {}/{}", s.index, s.count),
                format!(
                    "belongs to another run than {} (sweep, model, backend, precision, schema, rotorsweep version or shard count differ)",
                    p0.display()
                ),
            ));
        }
    }
    let n = m0.run.shard.map(|s| s.count).unwrap_or(1);
    let mut by_index: Vec<Option<usize>> = vec![None; n];
    for (i, (p, m)) in shards.iter().enumerate() {
        let k = m.run.shard.map(|s| s.index).unwrap_or(0);
        if let Some(j) = by_index[k] {
            return Err(Error::invalid(
                p.display().to_string(),
                format!("shard {k}/{n}"),
                format!("given twice (also {})", shards[j].0.display()),
            ));
        }
        by_index[k] = Some(i);
    }
    let missing: Vec<usize> = (0..n).filter(|&k| by_index[k].is_none()).collect();
    if !missing.is_empty() {
        return Err(Error::invalid("FILES", format!("{} of {n} shards", n - missing.len()), format!("shards missing: {missing:?}")));
    }
    let order: Vec<&(PathBuf, Manifest)> = by_index.iter().map(|i| &shards[i.expect("checked")]).collect();
    for (p, m) in &order {
        check_data(&p.with_file_name(&m.data_file), m)?;
    }
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let (mut steps, mut wall, mut gpu) = (0u64, 0.0, None);
    for (_, m) in &order {
        for (k, v) in &m.run.status_counts {
            *counts.entry(k.clone()).or_insert(0) += v;
        }
        steps += m.run.trajectory_steps;
        wall += m.run.wall_s;
        if let Some(g) = m.run.gpu_s {
            *gpu.get_or_insert(0.0) += g;
        }
    }
    let name = out.file_name().map(|x| x.to_string_lossy().to_string()).unwrap_or_else(|| "merged.jsonl".into());
    let join = |w: &mut dyn Write| -> std::io::Result<()> {
        for (p, m) in &order {
            std::io::copy(&mut std::fs::File::open(p.with_file_name(&m.data_file))?, w)?;
        }
        Ok(())
    };
    // The manifest goes in place first: the data file never appears without it.
    let manifest = |tmp: &Path| -> Result<()> {
        let run = Header {
            shard: None,
            first_id: 0,
            end_id: m0.run.points,
            status_counts: counts.clone(),
            trajectory_steps: steps,
            wall_s: wall,
            gpu_s: gpu,
            ..m0.run.clone()
        };
        let merged = Manifest { run, data_file: name.clone(), data_hash: file_hash(tmp)?, records: m0.run.points, ..m0.clone() };
        let text = serde_json::to_string_pretty(&merged).map_err(|e| Error::Numerical(format!("cannot write the manifest: {e}")))? + "\n";
        write_atomic(&manifest_path(out), &text)
    };
    write_atomic_with(out, join, manifest)?;
    Ok(MergeSummary { shards: n, records: m0.run.points, status_counts: counts })
}

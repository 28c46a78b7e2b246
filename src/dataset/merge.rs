//! `merge`: join the JSON Lines (or Parquet) shards of one sweep into one file and its manifest, after
//! checking that they belong to one run (every header field but the shard's own, the columns
//! against the model's, the sweep and model against their hashes, and every manifest field, known
//! fields only, equal to what the sweep and model it carries make), that every shard 0…N−1 is
//! there exactly once, and that each data file is whole (its hash and record ids match its
//! manifest); the status counts are recounted from the records, not copied. Each data file is
//! opened once: checked, then copied through that one descriptor and hashed again as it is
//! copied, so a shard replaced or changed after its check is never merged. The merged JSON Lines
//! file is byte-identical to the unsharded run's; a merged Parquet file keeps each shard's row
//! groups (byte-identical to the unsharded run's where the shards split at its chunk boundaries).
//! Standard output (`--out -`), a device or a FIFO as `--out` gets JSON Lines data only.

use super::destination::{classify, lock_path, open_stream, refuse_inputs, OutputLock, Target};
use super::format::Format;
use super::journal::{record_head, Journal};
use super::manifest::{remove_manifest, Manifest};
use crate::atomic::{write_atomic, write_atomic_with};
use crate::dataset::columns::flat_columns;
use crate::dataset::hash::hash_open;
use crate::dataset::hash::{fnv1a64, fnv_text, hash, FNV_OFFSET};
use crate::dataset::header::Header;
use crate::dataset::names::{legacy_manifest_of, legacy_manifest_path, manifest_path};
use crate::error::{Error, Result};
use crate::sweep::spec::Sweep;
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

/// A shard's manifest as read: parsed, and as the JSON value it is (every field, known or not).
struct Given {
    path: PathBuf,
    manifest: Manifest,
    raw: serde_json::Value,
}

fn read_manifest(path: &Path) -> Result<Given> {
    // A FIFO or device at a manifest's name would block or never end: regular files only.
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return Err(Error::invalid(path.display().to_string(), "not a regular file", "a shard's manifest must be a regular file"));
    }
    let text = crate::model::read_bounded(path)?;
    let manifest = crate::model::parse_json(&text, &path.display().to_string())?;
    let raw = crate::model::parse_json(&text, &path.display().to_string())?;
    Ok(Given { path: path.to_path_buf(), manifest, raw })
}

/// The manifest of the data file `p`: beside it ([`manifest_path`]), or its legacy name where
/// that one names it.
fn manifest_of_data(p: &Path) -> Result<PathBuf> {
    let m = manifest_path(p);
    if m.exists() {
        return Ok(m);
    }
    legacy_manifest_of(p).ok_or_else(|| {
        Error::invalid("INPUTS", p.display(), format!("has no manifest beside it ({}): is it a finished shard?", m.display()))
    })
}

/// How a manifest was found, which says which data file it must describe.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Found {
    /// Named on the command line: it says which data file it describes.
    Given,
    /// In a folder: it must carry its data file's manifest name (new or legacy).
    Scanned,
    /// Beside the data file named on the command line (this name): it must describe that file.
    For(std::ffi::OsString),
}

/// The manifests named by `inputs`: folders (every `*.manifest.json` in them), manifests, or data
/// files (their manifest beside them), each with how it was found.
fn manifests(inputs: &[PathBuf]) -> Result<Vec<(PathBuf, Found)>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(Error::io(p))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.file_name().is_some_and(|n| n.to_string_lossy().ends_with(".manifest.json")))
                .collect();
            found.sort();
            out.extend(found.into_iter().map(|f| (f, Found::Scanned)));
        } else if p.to_string_lossy().ends_with(".manifest.json") {
            out.push((p.clone(), Found::Given));
        } else {
            out.push((manifest_of_data(p)?, Found::For(p.file_name().unwrap_or_default().to_os_string())));
        }
    }
    out.sort();
    out.dedup_by(|a, b| a.0 == b.0);
    if out.is_empty() {
        return Err(Error::invalid("INPUTS", format!("{inputs:?}"), "no shard manifests (*.manifest.json) found"));
    }
    Ok(out)
}

/// Refuse a manifest that does not describe the data file it was found for: one beside a named
/// data file must name that file, one found in a folder must carry its data file's name.
fn check_found(g: &Given, found: &Found) -> Result<()> {
    let data = g.path.with_file_name(&g.manifest.data_file);
    let own = g.path.file_name() == manifest_path(&data).file_name()
        || legacy_manifest_path(&data).is_some_and(|l| l.file_name() == g.path.file_name());
    let refuse = |why: String| Error::invalid(g.path.display().to_string(), format!("data_file {}", g.manifest.data_file), why);
    match found {
        Found::Given => Ok(()),
        Found::Scanned if own => Ok(()),
        Found::Scanned => Err(refuse(format!(
            "is not named for its data file ({}): give it by name if it is the shard's manifest",
            manifest_path(&data).file_name().unwrap_or_default().to_string_lossy()
        ))),
        Found::For(name) if data.file_name() == Some(name.as_os_str()) => Ok(()),
        Found::For(name) => Err(refuse(format!(
            "is the manifest beside {} but describes another data file: the file named is not a finished shard",
            name.to_string_lossy()
        ))),
    }
}

/// Drop, of two manifests naming one data file, the legacy-named one (a folder of an older
/// release's shards re-run with this one holds both); other repeats stay (and are refused).
fn drop_legacy_twins(shards: &mut Vec<Given>) {
    let data = |r: &Given| r.path.with_file_name(&r.manifest.data_file);
    let canonical: Vec<PathBuf> = shards.iter().filter(|r| manifest_path(&data(r)).file_name() == r.path.file_name()).map(data).collect();
    shards.retain(|r| manifest_path(&data(r)).file_name() == r.path.file_name() || !canonical.contains(&data(r)));
}

/// Check, in one read, that `data` holds one record a line with ids `first…end − 1` in order; the
/// hash of its bytes and the status counts of its records.
pub fn check_records(data: &Path, first: usize, end: usize) -> Result<(String, BTreeMap<String, usize>)> {
    check_records_in(&std::fs::File::open(data).map_err(Error::io(data))?, data, first, end)
}

/// [`check_records`] on the open file `f` of `data`, read from its start through this descriptor.
fn check_records_in(f: &std::fs::File, data: &Path, first: usize, end: usize) -> Result<(String, BTreeMap<String, usize>)> {
    use std::io::Seek;
    let bad = |why: String| Error::invalid(data.display().to_string(), format!("ids {first}..{end}"), why);
    let mut r = f;
    r.seek(std::io::SeekFrom::Start(0)).map_err(Error::io(data))?;
    let mut f = std::io::BufReader::new(r);
    let (mut next, mut line, mut h) = (first, Vec::new(), FNV_OFFSET);
    let mut counts = BTreeMap::new();
    loop {
        line.clear();
        if f.read_until(b'\n', &mut line).map_err(Error::io(data))? == 0 {
            break;
        }
        h = fnv1a64(h, &line);
        let head = record_head(&line).filter(|_| line.last() == Some(&b'\n'));
        let Some((id, status)) = head else { return Err(bad(format!("line {} is not a whole record", next - first + 1))) };
        if id != next {
            return Err(bad(format!("record {} has id {id}, expected {next}", next - first)));
        }
        *counts.entry(status).or_insert(0) += 1;
        next += 1;
    }
    if next != end {
        return Err(bad(format!("holds ids {first}..{next}")));
    }
    Ok((fnv_text(h), super::records::status_counts_of(&counts)))
}

/// Linux's `O_NONBLOCK` (the same on x86-64 and AArch64).
const O_NONBLOCK: i32 = 0o4000;

/// A shard's data file, opened once: checked, then copied, through this descriptor.
struct Data {
    path: PathBuf,
    file: std::fs::File,
}

/// Open the data file of `m` (beside its manifest `p`), a regular file, and check that it holds
/// exactly the records of `m`: hash, count and ids; its status counts.
fn check_data(p: &Path, m: &Manifest) -> Result<(Data, BTreeMap<String, usize>)> {
    let path = p.with_file_name(&m.data_file);
    let bad = |why: String| Error::invalid(path.display().to_string(), &m.data_file, why);
    // O_NONBLOCK: a FIFO at the data file's name is opened without waiting for a writer, then
    // refused as not a regular file.
    use std::os::unix::fs::OpenOptionsExt;
    let file = match std::fs::OpenOptions::new().read(true).custom_flags(O_NONBLOCK).open(&path) {
        Ok(f) if f.metadata().is_ok_and(|x| x.is_file()) => f,
        _ => return Err(bad("the shard's data file is missing (or not a regular file)".into())),
    };
    let counts = if m.format == Format::Parquet {
        super::parquet::check_open(&file, &path, m)?
    } else {
        let changed = || bad("its bytes do not match its manifest's data_hash (truncated or changed)".into());
        match check_records_in(&file, &path, m.run.first_id, m.run.end_id) {
            Ok((h, _)) if h != m.data_hash => return Err(changed()),
            Ok((_, counts)) => counts,
            // Bytes that are not the manifest's say so first (the hash is read again only here).
            Err(e) => {
                let h = hash_open(&file, &mut std::io::sink()).map_err(Error::io(&path))?;
                return Err(if h != m.data_hash { changed() } else { e });
            }
        }
    };
    if super::records::status_counts_of(&m.run.status_counts) != counts {
        return Err(bad(format!("its records' statuses {counts:?} differ from its manifest's status_counts {:?}", m.run.status_counts)));
    }
    Ok((Data { path, file }, counts))
}

/// The header fields every shard of one run shares (the shard's own blanked), as JSON.
fn shared(m: &Manifest) -> String {
    let run = Header {
        adapter: String::new(),
        // The shard count is shared, the index is the shard's own.
        shard: m.run.shard.map(|s| crate::dataset::shard::Shard { index: 0, count: s.count }),
        first_id: 0,
        end_id: 0,
        status_counts: BTreeMap::new(),
        trajectory_steps: 0,
        wall_s: 0.0,
        gpu_s: None,
        ..m.run.clone()
    };
    let m = Manifest { run, data_file: String::new(), data_hash: String::new(), records: 0, labels: None, ..m.clone() };
    serde_json::to_string(&m).unwrap_or_default()
}

/// Check one shard manifest on its own: sweep and model against their hashes, the columns
/// against the model's, the shard and its ids.
fn check_manifest(p: &Path, m: &Manifest) -> Result<()> {
    let field = p.display().to_string();
    let damaged =
        |what: &str, value: String, why: String| Error::invalid(format!("{field}: {what}"), value, format!("a damaged manifest: {why}"));
    if m.format == Format::Json {
        return Err(Error::invalid(
            field,
            "format json",
            "merge joins JSON Lines or Parquet shards: run them with --format jsonl or parquet",
        ));
    }
    let df = &m.data_file;
    if df.is_empty()
        || df.contains('/')
        || df == "."
        || df == ".."
        || crate::dataset::names::is_companion_name(df)
        || df.ends_with(".manifest.json")
    {
        return Err(damaged("data_file", m.data_file.clone(), "must name a data file beside the manifest".into()));
    }
    if hash(&m.run.sweep) != m.run.sweep_hash {
        return Err(damaged("sweep", m.run.sweep_hash.clone(), "the sweep does not match its sweep_hash".into()));
    }
    if hash(&m.run.model) != m.run.model_hash {
        return Err(damaged("model", m.run.model_hash.clone(), "the model does not match its model_hash".into()));
    }
    let s = &m.run.model;
    let node = match m.run.sweep.run.node {
        Some(n) => n,
        None => {
            crate::model::Rotor::new(s.clone())
                .map_err(|e| damaged("model", m.run.model_hash.clone(), format!("the model does not validate: {e}")))?
                .response_point()
                .1
        }
    };
    let sensors = m
        .run
        .sweep
        .sensors()
        .map_err(|e| damaged("sweep.sensors", m.run.sweep_hash.clone(), format!("the sensors do not validate: {e}")))?;
    let want = flat_columns(&m.run.sweep, sensors.as_ref(), s, node, m.run.precision);
    if m.columns != want {
        return Err(damaged(
            "columns",
            format!("{} columns", m.columns.len()),
            format!("its model and sweep make {} columns (names, types, units): this list differs", want.len()),
        ));
    }
    let Some(sh) = m.run.shard else {
        return Err(Error::invalid(field, "no shard", "is a whole-sweep file, not a shard"));
    };
    if !(1..=crate::dataset::shard::MAX_SHARDS).contains(&sh.count) || sh.index >= sh.count {
        return Err(damaged("shard", format!("{}/{}", sh.index, sh.count), "the shard must be K/N with K < N".into()));
    }
    let r = sh.range(m.run.points);
    if m.records != r.len() {
        return Err(damaged(
            "records",
            m.records.to_string(),
            format!("shard {}/{} of {} points holds {} records", sh.index, sh.count, m.run.points, r.len()),
        ));
    }
    if let Err(why) = super::identity::check_times(m.run.wall_s, m.run.gpu_s, &m.run.backend) {
        return Err(damaged("wall_s", format!("{} / gpu_s {:?}", m.run.wall_s, m.run.gpu_s), why));
    }
    if m.run.first_id != r.start || m.run.end_id != r.end {
        return Err(damaged(
            "first_id",
            format!("ids {}..{} ({} records)", m.run.first_id, m.run.end_id, m.records),
            format!("shard {}/{} of {} points holds ids {}..{}", sh.index, sh.count, m.run.points, r.start, r.end),
        ));
    }
    Ok(())
}

/// A format as the manifest writes it (`jsonl`, `parquet`).
fn format_name(f: Format) -> String {
    serde_json::to_value(f).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

/// The manifest `m`'s sweep and model make for its shard, with its own measured values (status
/// counts, steps, times, adapter, hash): what an honest manifest of that shard holds.
fn expected(sweep: &Sweep, m: &Manifest, data: &Path) -> Result<Manifest> {
    let mut j = Journal::new("", m.run.first_id);
    j.status_counts = m.run.status_counts.clone();
    j.steps = m.run.trajectory_steps;
    j.wall_s = m.run.wall_s;
    j.gpu_s = m.run.gpu_s;
    j.hash = m.data_hash.clone();
    let r = &m.run;
    super::manifest::manifest(sweep, m.format, data, r.shard, r.first_id..r.end_id, &r.backend, &r.adapter, r.precision, &j)
}

/// Refuse a manifest with a field that is not what its sweep and model make (name, seed,
/// method, versions, tolerance, points, columns, labels, …) or a field merge does not know.
fn check_recomputed(sweep: &Sweep, g: &Given) -> Result<()> {
    let m = &g.manifest;
    let want = serde_json::to_value(expected(sweep, m, &g.path.with_file_name(&m.data_file))?).unwrap_or_default();
    // Values compared as parsed (`0` and `0.0` are one number); keys as written.
    let parsed = serde_json::to_value(m).unwrap_or_default();
    let field = g.path.display().to_string();
    if let Some(k) = unknown_key(&g.raw, &parsed, "") {
        return Err(Error::invalid(
            format!("{field}: {k}"),
            "an unknown field",
            "a damaged manifest: merge reads only the fields rotorsweep writes",
        ));
    }
    let (Some(want), Some(got)) = (want.as_object(), parsed.as_object()) else {
        return Err(Error::invalid(g.path.display().to_string(), "manifest", "must be a JSON object"));
    };
    if let Some((k, v)) = want.iter().find(|(k, v)| got.get(*k) != Some(v)) {
        let shown = got.get(k).map(|x| x.to_string()).unwrap_or_else(|| "missing".into());
        let shown: String = shown.chars().take(80).collect();
        return Err(Error::invalid(
            format!("{field}: {k}"),
            shown,
            format!(
                "a damaged manifest: its sweep and model make {} (rotorsweep {}, schema {})",
                v.to_string().chars().take(80).collect::<String>(),
                env!("CARGO_PKG_VERSION"),
                crate::dataset::format::SCHEMA_VERSION
            ),
        ));
    }
    Ok(())
}

/// The first key of `raw` (as written) that its parse `parsed` does not hold, at any depth, as a
/// JSON path; a `null` the parse leaves out (an absent optional field) is not one.
fn unknown_key(raw: &serde_json::Value, parsed: &serde_json::Value, at: &str) -> Option<String> {
    use serde_json::Value;
    match (raw, parsed) {
        (Value::Object(r), Value::Object(p)) => r.iter().find_map(|(k, v)| {
            let path = if at.is_empty() { k.clone() } else { format!("{at}.{k}") };
            match p.get(k) {
                Some(pv) => unknown_key(v, pv, &path),
                None if v.is_null() => None,
                None => Some(path),
            }
        }),
        (Value::Array(r), Value::Array(p)) => r.iter().zip(p).enumerate().find_map(|(i, (a, b))| unknown_key(a, b, &format!("{at}[{i}]"))),
        _ => None,
    }
}

/// The shards of `inputs` for the output `out`, read, each checked on its own and against what
/// its sweep and model make, all of one run, every shard once: in shard order, with the sweep.
fn checked_shards(listed: Vec<(Given, Found)>, inputs: &[PathBuf], out: &Path, target: &Target) -> Result<(Vec<Given>, Sweep)> {
    let out_manifest = manifest_path(out);
    let mut shards: Vec<Given> = Vec::new();
    for (g, found) in listed {
        // The output's own manifest, from an earlier merge into the same folder, is not an input.
        if g.manifest.run.shard.is_none() && matches!(target, Target::File(_)) && super::destination::same_file(&g.path, &out_manifest) {
            continue;
        }
        check_found(&g, &found)?;
        shards.push(g);
    }
    drop_legacy_twins(&mut shards);
    if shards.is_empty() {
        return Err(Error::invalid("INPUTS", format!("{inputs:?}"), "no shard manifests (*.manifest.json) found"));
    }
    for g in &shards {
        check_manifest(&g.path, &g.manifest)?;
    }
    let (p0, m0) = (&shards[0].path, &shards[0].manifest);
    for g in &shards {
        if g.manifest.format != m0.format {
            return Err(Error::invalid(
                g.path.display().to_string(),
                format!("format {}", format_name(g.manifest.format)),
                format!("the shards mix formats: {} is {}; run every shard with one --format", p0.display(), format_name(m0.format)),
            ));
        }
    }
    let key0 = shared(m0);
    for g in &shards {
        if shared(&g.manifest) != key0 {
            let s = g.manifest.run.shard.expect("checked");
            return Err(Error::invalid(
                g.path.display().to_string(),
                format!("shard {}/{}", s.index, s.count),
                format!(
                    "belongs to another run than {} (sweep, model, backend, precision, schema, rotorsweep version, shard count or columns differ)",
                    p0.display()
                ),
            ));
        }
    }
    let sweep = Sweep::with_rotor(m0.run.sweep.clone(), crate::model::Rotor::new(m0.run.model.clone())?, Vec::new())?;
    for g in &shards {
        check_recomputed(&sweep, g)?;
    }
    Ok((in_shard_order(shards)?, sweep))
}

/// The shards sorted by index, each index 0…N−1 exactly once.
fn in_shard_order(shards: Vec<Given>) -> Result<Vec<Given>> {
    let n = shards[0].manifest.run.shard.map(|s| s.count).unwrap_or(1);
    let mut by_index: Vec<Option<Given>> = (0..n).map(|_| None).collect();
    for g in shards {
        let k = g.manifest.run.shard.map(|s| s.index).unwrap_or(0);
        if let Some(other) = &by_index[k] {
            return Err(Error::invalid(
                g.path.display().to_string(),
                format!("shard {k}/{n}"),
                format!("given twice (also {})", other.path.display()),
            ));
        }
        by_index[k] = Some(g);
    }
    let missing: Vec<usize> = (0..n).filter(|&k| by_index[k].is_none()).collect();
    if !missing.is_empty() {
        return Err(Error::invalid("INPUTS", format!("{} of {n} shards", n - missing.len()), format!("shards missing: {missing:?}")));
    }
    Ok(by_index.into_iter().flatten().collect())
}

/// Refuse an `--out` whose extension is not the shards' format, and Parquet to a stream.
fn check_out_format(out: &Path, target: &Target, format: Format) -> Result<()> {
    let ext = out.extension().map(|e| e.to_string_lossy().to_string()).unwrap_or_default();
    let named = match ext.as_str() {
        "jsonl" => Some(Format::Jsonl),
        "parquet" => Some(Format::Parquet),
        _ => None,
    };
    if named.is_some_and(|f| f != format) {
        return Err(Error::invalid(
            "--out",
            out.display(),
            format!(
                "the shards are {}, not .{ext}: merge writes the shards' format, so give the merged file their extension",
                format_name(format)
            ),
        ));
    }
    if format == Format::Parquet && target.is_stream() {
        return Err(Error::invalid(
            "--out",
            out.display(),
            "Parquet shards merge into a file (a Parquet file is read from its end): give --out NAME.parquet",
        ));
    }
    Ok(())
}

/// Copy the JSON Lines shards `data` (checked) to `w` through their descriptors, each hashed again
/// as it is copied: the first shard whose bytes are no longer its manifest's stops the copy
/// (its index in `changed`).
fn join(data: &[Data], order: &[Given], w: &mut dyn Write, changed: &mut Option<usize>) -> std::io::Result<()> {
    for (k, (d, g)) in data.iter().zip(order).enumerate() {
        if hash_open(&d.file, w)? != g.manifest.data_hash {
            *changed = Some(k);
            return Err(std::io::Error::other("a shard changed while it was merged"));
        }
    }
    w.flush()
}

/// The first shard whose bytes are no longer its manifest's (or that cannot be read again).
fn first_changed<'a>(data: &'a [Data], order: &[Given]) -> Option<&'a Data> {
    data.iter()
        .zip(order)
        .find(|(d, g)| hash_open(&d.file, &mut std::io::sink()).ok().as_deref() != Some(g.manifest.data_hash.as_str()))
        .map(|(d, _)| d)
}

/// The refusal of a shard changed after its check.
fn changed_error(d: &Data) -> Error {
    Error::invalid(
        d.path.display().to_string(),
        "its bytes",
        "changed while it was merged (after its check): the merge was abandoned; merge again once the shard is final",
    )
}

/// Merge the shards named by `inputs` into `out` (and its manifest; standard output, a device
/// or a FIFO `out` gets the data only).
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<MergeSummary> {
    let target = classify("--out", Some(out))?;
    if out.to_string_lossy().ends_with(".manifest.json") {
        return Err(Error::invalid("--out", out.display(), "names a manifest: give the merged data file (NAME.jsonl)"));
    }
    let listed: Vec<(Given, Found)> = manifests(inputs)?.into_iter().map(|(p, f)| Ok((read_manifest(&p)?, f))).collect::<Result<_>>()?;
    // Everything merge reads: the inputs as named, the manifests, the data files they name.
    let mut read: Vec<PathBuf> = inputs.iter().filter(|p| !p.is_dir()).cloned().collect();
    for (g, _) in &listed {
        read.push(g.path.with_file_name(&g.manifest.data_file));
        read.push(g.path.clone());
    }
    let outputs = match &target {
        Target::File(_) => {
            [vec![out.to_path_buf(), manifest_path(out), lock_path(out)], legacy_manifest_of(out).into_iter().collect()].concat()
        }
        Target::Stream(_) => vec![out.to_path_buf()],
        Target::Stdout => vec![],
    };
    refuse_inputs("--out", out, &outputs, &read)?;
    let _lock = match &target {
        Target::File(_) => Some(OutputLock::acquire("--out", out, &read)?),
        _ => None,
    };
    let (order, sweep) = checked_shards(listed, inputs, out, &target)?;
    let m0 = order[0].manifest.clone();
    check_out_format(out, &target, m0.format)?;
    let mut j = Journal::new("", 0);
    let mut data = Vec::with_capacity(order.len());
    for g in &order {
        let (d, counts) = check_data(&g.path, &g.manifest)?;
        data.push(d);
        for (k, v) in counts {
            *j.status_counts.entry(k).or_insert(0) += v;
        }
        j.steps += g.manifest.run.trajectory_steps;
        j.wall_s += g.manifest.run.wall_s;
        if let Some(gs) = g.manifest.run.gpu_s {
            *j.gpu_s.get_or_insert(0.0) += gs;
        }
    }
    crate::fault::pause("merge-checked");
    let summary = MergeSummary { shards: order.len(), records: m0.run.points, status_counts: j.status_counts.clone() };
    let mut changed = None;
    let streamed = match &target {
        Target::Stdout => Some((Path::new("<stdout>"), join(&data, &order, &mut std::io::stdout().lock(), &mut changed))),
        Target::Stream(p) => {
            let mut f = open_stream("--out", p)?;
            Some((p.as_path(), join(&data, &order, &mut f, &mut changed)))
        }
        Target::File(_) => None,
    };
    if let Some((what, done)) = streamed {
        return match (done, changed) {
            (_, Some(k)) => Err(changed_error(&data[k])),
            (r, None) => r.map(|_| summary).map_err(Error::sink(what)),
        };
    }
    install(&sweep, &m0, &order, &data, &j, out)?;
    Ok(summary)
}

/// Write the merged file `out` and its manifest, as the output contract says: the old manifest
/// goes, the data file is replaced, then its manifest appears.
fn install(sweep: &Sweep, m0: &Manifest, order: &[Given], data: &[Data], j: &Journal, out: &Path) -> Result<()> {
    let r = &m0.run;
    let points = 0..r.points;
    let mut merged = super::manifest::manifest(sweep, m0.format, out, None, points, &r.backend, &r.adapter, r.precision, j)?;
    // The old manifest goes once the new data is written and synced, just before its rename: a
    // failure before that leaves the old output whole.
    merged.data_hash = if m0.format == Format::Parquet {
        let sources: Vec<super::parquet::Source> = data
            .iter()
            .zip(order)
            .map(|(d, g)| super::parquet::Source { path: &d.path, file: &d.file, hash: &g.manifest.data_hash })
            .collect();
        match super::parquet::merge_files(&sources, &merged, out, || remove_manifest(out)) {
            Ok(h) => h,
            // A shard changed in place may fail to decode before its hash is checked again.
            Err(e) => return Err(first_changed(data, order).map(changed_error).unwrap_or(e)),
        }
    } else {
        let (mut data_hash, mut changed) = (String::new(), None);
        let written = write_atomic_with(
            out,
            |w| join(data, order, w, &mut changed),
            |tmp| {
                data_hash = crate::dataset::hash::file_hash(tmp)?;
                remove_manifest(out)
            },
        );
        if let Some(k) = changed {
            return Err(changed_error(&data[k]));
        }
        written?;
        data_hash
    };
    let text = serde_json::to_string_pretty(&merged).map_err(|e| Error::Numerical(format!("cannot write the manifest: {e}")))? + "\n";
    write_atomic(&manifest_path(out), &text)
}

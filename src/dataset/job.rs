//! One `run` of a sweep (or of one shard of it): chunks of points through a [`Runner`], each
//! chunk's records appended to the partial file and committed to its journal, then the finished
//! file put in place (JSON Lines + manifest; Parquet, converted from the JSON Lines partial
//! file, + manifest; or one JSON document); or, to standard output, a device or a FIFO, each
//! chunk's records streamed straight through. Memory is bounded by one chunk whatever the
//! sweep's size; the records do not depend on the chunk size. The order of the steps, and what a
//! reader may trust at each, is the output contract of `sweeps/README.md`.

use super::destination::{classify, lock_path, open_stream, refuse_inputs, OutputLock, Target};
use super::format::Format;
use super::identity::run_key;
use super::journal::{Journal, Partial};
use super::manifest::{manifest, remove_manifest, Manifest};
use super::records::{flat_line, nested_line, LineShape};
use crate::atomic::{rename_into, write_atomic, write_atomic_with};
use crate::dataset::hash::file_hash;
use crate::dataset::header::header;
use crate::dataset::names::{manifest_path, partial_paths};
use crate::dataset::shard::{shard_path, Shard};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::reduced::Precision;
use crate::sweep::run::Runner;
use crate::sweep::Sweep;
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Default points per chunk on the CPU backend (a chunk is the unit of `--resume`).
pub const CPU_CHUNK_POINTS: usize = 256;
/// Default points per chunk on the GPU backend.
pub const GPU_CHUNK_POINTS: usize = 16_384;
/// Most points per chunk.
pub const MAX_CHUNK_POINTS: usize = 1_000_000;

/// How to run and write.
#[derive(Debug, Clone)]
pub struct JobOptions {
    /// Record layout.
    pub format: Format,
    /// The shard to run (None: the whole sweep).
    pub shard: Option<Shard>,
    /// Output file (the shard's name is derived from it); None: stdout.
    pub out: Option<PathBuf>,
    /// Continue an interrupted run of the same output.
    pub resume: bool,
    /// Points per chunk (None: the backend's default).
    pub chunk_points: Option<usize>,
    /// No progress bar.
    pub quiet: bool,
}

/// What a finished job reports.
#[derive(Debug, Clone)]
pub struct JobSummary {
    /// The data file written (None: stdout).
    pub data: Option<PathBuf>,
    /// Points of this job.
    pub points: usize,
    /// Points per status.
    pub status_counts: std::collections::BTreeMap<String, usize>,
    /// Trajectory steps integrated in this job (resumed parts included).
    pub steps: u64,
    /// Wall time [s] (resumed parts included).
    pub wall_s: f64,
    /// True when the output was already complete (`--resume` of a finished run).
    pub already_complete: bool,
}

fn progress(total: usize, done: usize, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(total as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {bar:40} {pos}/{len} points  {elapsed}  {per_sec}  eta {eta}  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    pb.set_position(done as u64);
    // Redrawn twice a second (spinner, elapsed time) between chunks, so a long chunk is visibly
    // running; the count moves when a chunk's records are committed.
    pb.enable_steady_tick(std::time::Duration::from_millis(500));
    pb
}

/// A finished output that `--resume` may keep: its manifest matches this run, and the data file
/// its hash, record count and ids.
fn complete_already(
    data: &Path,
    sweep: &Sweep,
    backend: &str,
    precision: Precision,
    o: &JobOptions,
    range: &std::ops::Range<usize>,
) -> bool {
    let m = manifest_path(data);
    let Ok(text) = crate::model::read_bounded(&m) else { return false };
    let Ok(man) = crate::model::parse_json::<Manifest>(&text, "manifest") else { return false };
    let same = man.run.sweep_hash == crate::dataset::hash::hash(&sweep.spec)
        && man.run.model_hash == crate::dataset::hash::hash(&sweep.rotor.spec)
        && man.run.backend == backend
        && man.run.precision == precision
        && man.format == o.format
        && man.run.shard == o.shard
        && man.run.first_id == range.start
        && man.run.end_id == range.end
        && man.records == range.len();
    let columns = super::columns::sweep_columns(sweep, precision);
    let tolerance = Some(crate::reduced::run::effective_tolerance(precision, sweep.spec.run.tolerance));
    let same = same && man.columns == columns && man.run.tolerance_applied == tolerance && man.run.points == sweep.len();
    let same = same && man.labels == Some(sweep.label_summary(range.clone()));
    let counts = match man.format {
        Format::Parquet => super::parquet::check_file(data, &man).ok(),
        _ => super::merge::check_records(data, range.start, range.end).ok().filter(|(hash, _)| *hash == man.data_hash).map(|(_, c)| c),
    };
    same && counts.is_some_and(|c| c == super::records::status_counts_of(&man.run.status_counts))
}

/// Refuse `--format parquet` to standard output, a device or a FIFO (exit 2, naming `--format`):
/// a Parquet file is read from its end, so it must be a finished, seekable file.
pub fn refuse_parquet_stream(format: Format, target: &Target) -> Result<()> {
    if format != Format::Parquet || !target.is_stream() {
        return Ok(());
    }
    let what = match target {
        Target::Stream(p) => format!("--out {}", p.display()),
        _ => "standard output".to_string(),
    };
    Err(Error::invalid(
        "--format",
        "parquet",
        format!("a Parquet file is read from its end and needs a finished, seekable file, not {what}: give --out NAME.parquet, or stream --format jsonl"),
    ))
}

/// Run `sweep` (or `o.shard` of it) on `engine` at `precision` and write it as `o` says. The
/// output is checked (`--out` a file whose folder exists, or a stream; never an input of the
/// sweep) and locked, and every basis the sweep needs is checked, before the first point runs.
pub fn run_job(sweep: &Sweep, engine: &Engine, precision: Precision, o: &JobOptions) -> Result<JobSummary> {
    let chunk = o.chunk_points.unwrap_or(match engine {
        Engine::Cpu => CPU_CHUNK_POINTS,
        Engine::Gpu(..) => GPU_CHUNK_POINTS,
    });
    if !(1..=MAX_CHUNK_POINTS).contains(&chunk) {
        return Err(Error::invalid("--chunk-points", chunk, format!("must be in 1..={MAX_CHUNK_POINTS}")));
    }
    let target = classify("--out", o.out.as_deref())?;
    refuse_parquet_stream(o.format, &target)?;
    if o.resume && target.is_stream() {
        let what = o.out.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "without --out".into());
        return Err(Error::invalid("--resume", what, "resuming needs an output file (--out FILE): a stream cannot be continued"));
    }
    match (&target, o.shard) {
        (Target::Stream(p), Some(s)) => {
            return Err(Error::invalid(
                "--shard",
                format!("{}/{}", s.index, s.count),
                format!(
                    "shards are written to files named NAME-KKKKK-of-NNNNN, and --out {} is a stream: give --out a file name",
                    p.display()
                ),
            ))
        }
        (Target::Stdout, Some(_)) if o.format == Format::Jsonl => {
            return Err(Error::invalid("--shard", "without --out", "shards are written to files: give --out"))
        }
        _ => {}
    }
    let range = o.shard.map(|s| s.range(sweep.len())).unwrap_or(0..sweep.len());
    if o.format == Format::Parquet {
        super::parquet::precheck(sweep, precision, range.start.min(sweep.len().saturating_sub(1)))?;
    }
    let key = run_key(sweep, engine.name(), precision, o.format, o.shard);
    let mut job = Job { sweep, engine, precision, o, chunk, range, key, runner: Runner::new(sweep, precision, engine) };
    match target {
        Target::File(out) => job.write_file(&out),
        Target::Stdout => job.write_stream(Path::new("<stdout>"), &mut std::io::stdout().lock()),
        Target::Stream(p) => {
            refuse_inputs("--out", &p, std::slice::from_ref(&p), &sweep.inputs)?;
            job.write_stream(&p, &mut open_stream("--out", &p)?)
        }
    }
}

/// One run being written.
struct Job<'a> {
    sweep: &'a Sweep,
    engine: &'a Engine,
    precision: Precision,
    o: &'a JobOptions,
    chunk: usize,
    range: std::ops::Range<usize>,
    key: String,
    runner: Runner<'a>,
}

impl Job<'_> {
    fn summary(&self, data: Option<PathBuf>, j: &Journal) -> JobSummary {
        JobSummary {
            data,
            points: self.range.len(),
            status_counts: super::records::status_counts_of(&j.status_counts),
            steps: j.steps,
            wall_s: j.wall_s,
            already_complete: false,
        }
    }

    /// The records of `ids` as lines of the run's format, with their statuses.
    fn lines(&mut self, ids: &[usize]) -> Result<(Vec<String>, Vec<&'static str>, crate::sweep::run::RunInfo)> {
        let (records, info) = self.runner.run(ids)?;
        let shape = LineShape::of(self.sweep, self.precision);
        let lines = records
            .par_iter()
            .map(|r| match self.o.format {
                Format::Jsonl | Format::Parquet => flat_line(r, self.sweep.splits.of(r.id), &shape),
                Format::Json => nested_line(r),
            })
            .collect();
        Ok((lines, records.iter().map(|r| r.status.as_str()).collect(), info))
    }

    /// The `--format json` document's opening and closing text.
    fn wrap(&self, j: &Journal) -> Result<(String, String)> {
        let h = header(self.sweep, self.o.shard, self.range.clone(), self.engine.name(), self.engine.describe(), self.precision, j);
        let head = serde_json::to_string(&h).map_err(|e| Error::Numerical(format!("cannot write JSON: {e}")))?;
        Ok((["{\"header\":", &head, ",\n\"records\":[\n"].concat(), "]}\n".to_string()))
    }

    /// Write to a stream: JSON Lines chunk by chunk straight through; a JSON document through an
    /// anonymous spool file (its header, which needs the totals, comes first).
    fn write_stream(&mut self, what: &Path, sink: &mut dyn Write) -> Result<JobSummary> {
        self.runner.precheck()?;
        let mut j = Journal::new(&self.key, self.range.start);
        let pb = progress(self.range.len(), 0, self.o.quiet);
        let mut spool = match self.o.format {
            Format::Json => Some(spool_file()?),
            // (Parquet is refused before: refuse_parquet_stream.)
            Format::Jsonl | Format::Parquet => None,
        };
        let mut start = self.range.start;
        while start < self.range.end {
            let end = (start + self.chunk).min(self.range.end);
            let ids: Vec<usize> = (start..end).collect();
            let (lines, statuses, info) = self.lines(&ids)?;
            let mut buf = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
            for l in &lines {
                buf.push_str(l);
                buf.push('\n');
            }
            match spool.as_mut() {
                Some(f) => f.write_all(buf.as_bytes()).map_err(Error::io(Path::new("<spool file>")))?,
                None => sink.write_all(buf.as_bytes()).and_then(|_| sink.flush()).map_err(Error::sink(what))?,
            }
            j.tally(buf.len() as u64, &statuses, info.steps, info.wall_s, info.gpu_s);
            pb.inc(ids.len() as u64);
            start = end;
        }
        pb.finish_and_clear();
        if let Some(mut f) = spool {
            use std::io::Seek;
            f.rewind().map_err(Error::io(Path::new("<spool file>")))?;
            let wrap = self.wrap(&j)?;
            write_json_doc(sink, std::io::BufReader::new(f), &wrap).and_then(|_| sink.flush()).map_err(Error::sink(what))?;
        }
        Ok(self.summary(None, &j))
    }

    /// Write to a file through the partial file and its journal, under the output's lock.
    fn write_file(&mut self, out: &Path) -> Result<JobSummary> {
        let o = self.o;
        let data = shard_path(out, o.shard);
        if o.shard.is_some() && !matches!(classify("--out", Some(&data))?, Target::File(_)) {
            return Err(Error::invalid("--out", data.display(), "the shard's file name is a stream: give a regular file name"));
        }
        let (partial, journal) = partial_paths(&data);
        let manifest_file = manifest_path(&data);
        let mut outputs = vec![data.clone(), partial.clone(), journal.clone(), lock_path(&data), manifest_file.clone()];
        outputs.extend(crate::dataset::names::legacy_manifest_of(&data));
        for p in &outputs[1..] {
            if std::fs::symlink_metadata(p).is_ok_and(|m| !m.is_file()) {
                return Err(Error::invalid("--out", out.display(), format!("{} exists and is not a regular file: remove it", p.display())));
            }
        }
        refuse_inputs("--out", out, &outputs, &self.sweep.inputs)?;
        let _lock = OutputLock::acquire("--out", &data, &self.sweep.inputs)?;
        let (backend, precision) = (self.engine.name(), self.precision);
        let flat = matches!(o.format, Format::Jsonl | Format::Parquet);
        if o.resume && flat && data.exists() && complete_already(&data, self.sweep, backend, precision, o, &self.range) {
            // A kill after the manifest was written may have left this run's journal (another
            // run's partial files are left as they are).
            if Journal::read(&journal, &self.key).is_ok() {
                let _ = std::fs::remove_file(&partial);
                let _ = std::fs::remove_file(&journal);
            }
            let mut s = self.summary(Some(data), &Journal::new(&self.key, self.range.start));
            s.already_complete = true;
            return Ok(s);
        }
        if o.resume && o.format == Format::Jsonl && !partial.exists() && journal.exists() && data.exists() {
            // Killed between the data file's rename and its manifest: finish the install.
            if let Ok(j) = Journal::read(&journal, &self.key) {
                let whole = std::fs::metadata(&data).is_ok_and(|m| m.len() == j.bytes);
                if j.done == self.range.len() && whole && j.verify(&data).is_ok() {
                    self.write_manifest(&data, &j, None)?;
                    std::fs::remove_file(&journal).map_err(Error::io(&journal))?;
                    return Ok(self.summary(Some(data), &j));
                }
            }
        }
        if o.resume && flat && data.exists() && !o.quiet {
            crate::note!(
                "{}: its manifest does not match this run or its data (checked: run, columns, hash, ids, statuses): recomputing",
                data.display()
            );
        }
        self.runner.precheck()?;
        let mut partial = Partial::open(&data, &self.key, self.range.start, o.resume)?;
        let pb = progress(self.range.len(), partial.journal.done, o.quiet);
        let mut start = self.range.start + partial.journal.done;
        while start < self.range.end {
            let end = (start + self.chunk).min(self.range.end);
            let ids: Vec<usize> = (start..end).collect();
            let (lines, statuses, info) = match self.lines(&ids) {
                Ok(x) => x,
                Err(e) => {
                    if partial.journal.done == 0 {
                        // Nothing of value yet: leave no file behind.
                        let _ = partial.finish();
                    }
                    return Err(e);
                }
            };
            partial.append(&lines, &statuses, info.steps, info.wall_s, info.gpu_s)?;
            pb.inc(ids.len() as u64);
            start = end;
        }
        pb.finish_and_clear();
        let j = partial.journal.clone();
        match o.format {
            Format::Jsonl => {
                // The old manifest goes first, then the data file replaces the old one, then its
                // manifest appears: a data file is finished only beside a manifest whose hash it
                // matches, and no state pairs a manifest with data it does not describe.
                remove_manifest(&data)?;
                if file_hash(&partial.path)? != j.hash {
                    return Err(Error::Numerical(format!(
                        "{} changed while it was written (its hash no longer matches its journal)",
                        partial.path.display()
                    )));
                }
                rename_into(&partial.path, &data)?;
                self.write_manifest(&data, &j, None)?;
            }
            Format::Parquet => {
                // As JSON Lines, but the data file is the partial file's records converted (and
                // checked against its journal on the way) into a temporary Parquet file, synced
                // and renamed in; the partial file and the journal go last.
                remove_manifest(&data)?;
                let m = self.manifest_of(&data, &j)?;
                let hash = super::parquet::write_from_jsonl(&partial.path, &j, &m, self.chunk, &data)?;
                self.write_manifest(&data, &j, Some(hash))?;
            }
            Format::Json => {
                // A manifest of an earlier JSON Lines output of this name does not describe this
                // document: it goes first.
                remove_manifest(&data)?;
                let wrap = self.wrap(&j)?;
                let p = partial.path.clone();
                write_atomic_with(&data, |w| write_json_doc(w, std::io::BufReader::new(std::fs::File::open(&p)?), &wrap), |_| Ok(()))?;
            }
        }
        partial.finish()?;
        Ok(self.summary(Some(data), &j))
    }

    /// The manifest of `data` holding the records `j` committed.
    fn manifest_of(&self, data: &Path, j: &Journal) -> Result<Manifest> {
        let (e, o) = (self.engine, self.o);
        manifest(self.sweep, o.format, data, o.shard, self.range.clone(), e.name(), &e.describe(), self.precision, j)
    }

    /// Write the manifest of `data` (holding the bytes `j` committed, checked by the caller; or,
    /// with `hash`, those records as the Parquet file of that hash), atomically.
    fn write_manifest(&self, data: &Path, j: &Journal, hash: Option<String>) -> Result<()> {
        let mut m = self.manifest_of(data, j)?;
        if let Some(h) = hash {
            m.data_hash = h;
        }
        let text = serde_json::to_string_pretty(&m).map_err(|e| Error::Numerical(format!("cannot write the manifest: {e}")))? + "\n";
        write_atomic(&manifest_path(data), &text)
    }
}

/// An anonymous temporary file (created in the temp folder and unlinked at once): a kill leaves
/// nothing behind.
fn spool_file() -> Result<std::fs::File> {
    let p = std::env::temp_dir().join(format!(
        ".rotorsweep-spool-{}-{:x}",
        std::process::id(),
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0)
    ));
    let f = std::fs::OpenOptions::new().read(true).write(true).create_new(true).open(&p).map_err(Error::io(&p))?;
    let _ = std::fs::remove_file(&p);
    Ok(f)
}

/// The JSON document from record lines: `{"header": …, "records": [` the lines joined by commas
/// `]}`, streamed.
fn write_json_doc(w: &mut dyn Write, lines: impl std::io::BufRead, wrap: &(String, String)) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(w);
    w.write_all(wrap.0.as_bytes())?;
    for (i, line) in lines.lines().enumerate() {
        if i > 0 {
            w.write_all(b",\n")?;
        }
        w.write_all(line?.as_bytes())?;
    }
    w.write_all(b"\n")?;
    w.write_all(wrap.1.as_bytes())?;
    w.flush()
}

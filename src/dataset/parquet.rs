//! Parquet datasets (`--format parquet`): the run's verified JSON Lines partial file converted,
//! streamed one chunk at a time, into a Parquet file whose columns, types and order are the
//! manifest's `columns` (every column nullable; `list<…>[n]` kinds as fixed-size lists), one row
//! group per chunk, with the manifest stored in the file's key-value metadata under
//! [`MANIFEST_KEY`] and each column's unit and description as Arrow field metadata. Writer
//! settings are fixed, so the same records with the same chunking give the same bytes. Also the
//! checks `--resume` and `merge` make on a finished Parquet file, and the merge of Parquet shards
//! row group by row group. The output contract is in `sweeps/README.md`.

use super::journal::Journal;
use super::manifest::Manifest;
use super::records::{probe_lines, status_counts_of};
use crate::atomic::{create_temporary, rename_into, temporary_path};
use crate::dataset::columns::Column;
use crate::dataset::hash::file_hash;
use crate::dataset::hash::{fnv1a64, fnv_text, FNV_OFFSET};
use crate::error::{Error, Result};
use arrow_array::{Array, ArrayRef, BooleanArray, FixedSizeListArray, Float32Array, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_buffer::NullBuffer;
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::arrow_reader::{ArrowReaderMetadata, ArrowReaderOptions, ParquetRecordBatchReaderBuilder};
use parquet::arrow::{ArrowWriter, ProjectionMask};
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use serde_json::value::RawValue;
use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, Read, Write};
use std::path::Path;
use std::sync::Arc;

/// The key-value metadata key of the manifest stored in a Parquet data file.
pub const MANIFEST_KEY: &str = "rotorsweep.manifest";

/// The element type of a column kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    Int,
    Float,
    Float32,
    Bool,
    Str,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "int" => Scalar::Int,
            "float" => Scalar::Float,
            "float32" => Scalar::Float32,
            "bool" => Scalar::Bool,
            "string" => Scalar::Str,
            _ => return None,
        })
    }

    fn arrow(self) -> DataType {
        match self {
            Scalar::Int => DataType::Int64,
            Scalar::Float => DataType::Float64,
            Scalar::Float32 => DataType::Float32,
            Scalar::Bool => DataType::Boolean,
            Scalar::Str => DataType::Utf8,
        }
    }
}

/// A column kind: a scalar, or a fixed-size list of `n` scalars (`list<float>[n]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Kind {
    scalar: Scalar,
    len: Option<usize>,
}

/// Parse a column kind: `int`, `float`, `float32`, `bool`, `string`, or `list<S>[n]` with S one of
/// `float`, `float32`, `int`, `bool`.
fn parse_kind(kind: &str) -> Option<Kind> {
    if let Some(rest) = kind.strip_prefix("list<") {
        let (inner, n) = rest.split_once(">[")?;
        let n: usize = n.strip_suffix(']')?.parse().ok()?;
        let scalar = Scalar::parse(inner).filter(|s| *s != Scalar::Str)?;
        i32::try_from(n).ok()?;
        return Some(Kind { scalar, len: Some(n) });
    }
    Some(Kind { scalar: Scalar::parse(kind)?, len: None })
}

/// The Arrow type of a column kind (`list<float>[9]` → `FixedSizeList(Float64, 9)`); `None` for
/// a kind this writer does not know.
pub fn arrow_type(kind: &str) -> Option<DataType> {
    parse_kind(kind).map(|k| match k.len {
        None => k.scalar.arrow(),
        Some(n) => DataType::FixedSizeList(item_field(k.scalar), n as i32),
    })
}

fn item_field(s: Scalar) -> Arc<Field> {
    Arc::new(Field::new_list_field(s.arrow(), true))
}

/// The Arrow schema of `columns`: one nullable field per column, in order, with the column's
/// `unit` and `description` as field metadata.
pub fn schema(columns: &[Column]) -> Result<SchemaRef> {
    let kinds = kinds(columns)?;
    let fields: Vec<Field> = columns
        .iter()
        .zip(&kinds)
        .map(|(c, k)| {
            let t = match k.len {
                None => k.scalar.arrow(),
                Some(n) => DataType::FixedSizeList(item_field(k.scalar), n as i32),
            };
            let meta: HashMap<String, String> =
                [("unit".to_string(), c.unit.clone()), ("description".to_string(), c.description.clone())].into_iter().collect();
            Field::new(&c.name, t, true).with_metadata(meta)
        })
        .collect();
    Ok(Arc::new(Schema::new(fields)))
}

fn kinds(columns: &[Column]) -> Result<Vec<Kind>> {
    columns
        .iter()
        .enumerate()
        .map(|(i, c)| {
            parse_kind(&c.kind).ok_or_else(|| {
                Error::invalid(
                    format!("columns[{i}].type"),
                    &c.kind,
                    format!(
                        "column `{}`: --format parquet writes int, float, float32, bool, string and list<float|float32|int|bool>[n]",
                        c.name
                    ),
                )
            })
        })
        .collect()
}

/// The manifest as stored inside a Parquet data file: the sidecar manifest with the fields that
/// describe the file itself or one execution of the run, rather than its records, left empty:
/// `data_file` and `data_hash` (a file cannot hold its own hash, and a renamed file is the same
/// data), `adapter` (the CPU's thread count or the GPU), `wall_s` (0) and `gpu_s` (null). So the
/// bytes depend on the records and the chunking only: two runs, a resumed run and a merge of
/// shards give the same file as one uninterrupted run.
pub fn stored_manifest(m: &Manifest) -> Manifest {
    let mut s = m.clone();
    s.data_file = String::new();
    s.data_hash = String::new();
    s.run.adapter = String::new();
    s.run.wall_s = 0.0;
    s.run.gpu_s = None;
    s
}

fn manifest_text(m: &Manifest) -> Result<String> {
    serde_json::to_string(&stored_manifest(m)).map_err(|e| Error::Numerical(format!("cannot write the manifest: {e}")))
}

/// The fixed writer settings: Snappy, Parquet 1.0 pages, page statistics, row groups only where
/// the writer closes them, the parquet-rs version as `created_by`, and the manifest.
fn properties(manifest: String) -> WriterProperties {
    WriterProperties::builder()
        .set_writer_version(WriterVersion::PARQUET_1_0)
        .set_compression(Compression::SNAPPY)
        .set_statistics_enabled(EnabledStatistics::Page)
        .set_max_row_group_row_count(None)
        .set_key_value_metadata(Some(vec![KeyValue::new(MANIFEST_KEY.to_string(), manifest)]))
        .build()
}

/// A failure to read the Parquet file `path`: it cannot be parsed.
fn parquet_error(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> Error + '_ {
    move |e| Error::Parse { what: path.display().to_string(), message: format!("Parquet: {e}") }
}

/// A failure to write the Parquet file `path`: an I/O error (a full disk, a file size limit)
/// is an [`Error::Io`] on `path` saying it could not be written (the exit code of every other
/// failed write), never a parse error; anything else the encoder reports is a failure of the
/// engine.
pub fn write_error(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> Error + '_ {
    move |e| match e {
        parquet::errors::ParquetError::External(inner) => match inner.downcast::<std::io::Error>() {
            Ok(io) => write_io_error(path)(*io),
            Err(other) => Error::Numerical(format!("cannot write the Parquet file {}: {other}", path.display())),
        },
        other => Error::Numerical(format!("cannot write the Parquet file {}: {other}", path.display())),
    }
}

/// `map_err` adapter for an I/O failure while writing the Parquet file `path`: an
/// [`Error::Io`] on `path` whose message says the file could not be written.
fn write_io_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |cause| Error::Io {
        path: path.to_path_buf(),
        cause: std::io::Error::new(cause.kind(), format!("cannot write the Parquet file: {cause}")),
    }
}

fn arrow_error(path: &Path) -> impl Fn(arrow_schema::ArrowError) -> Error + '_ {
    move |e| Error::Parse { what: path.display().to_string(), message: format!("Arrow: {e}") }
}

/// Write `path` atomically through `.NAME.tmp-PID` beside it: `fill` writes the Parquet file into
/// the temporary, which is synced, hashed and renamed onto `path`. On any error the temporary is
/// removed and `path` is untouched. Returns the FNV-1a 64 hash of the file's bytes.
fn write_atomic_parquet(path: &Path, fill: impl FnOnce(&mut std::fs::File) -> Result<()>) -> Result<String> {
    let tmp = temporary_path(path);
    let write = || -> Result<String> {
        let mut f = create_temporary(&tmp).map_err(write_io_error(path))?;
        fill(&mut f)?;
        f.sync_all().map_err(write_io_error(path))?;
        drop(f);
        let hash = file_hash(&tmp)?;
        rename_into(&tmp, path)?;
        Ok(hash)
    };
    let done = write();
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// The values of one column of a chunk being converted.
enum Values {
    Int(Vec<Option<i64>>),
    Float(Vec<Option<f64>>),
    Float32(Vec<Option<f32>>),
    Bool(Vec<Option<bool>>),
    Str(Vec<Option<String>>),
}

impl Values {
    fn new(s: Scalar) -> Values {
        match s {
            Scalar::Int => Values::Int(Vec::new()),
            Scalar::Float => Values::Float(Vec::new()),
            Scalar::Float32 => Values::Float32(Vec::new()),
            Scalar::Bool => Values::Bool(Vec::new()),
            Scalar::Str => Values::Str(Vec::new()),
        }
    }

    /// Append the JSON value `raw` (null, or a value of this type), or say what it is not.
    fn push(&mut self, raw: &str) -> std::result::Result<(), &'static str> {
        if raw == "null" {
            self.push_null();
            return Ok(());
        }
        let number = raw.starts_with(|c: char| c == '-' || c.is_ascii_digit());
        match self {
            // The number's text parsed by the standard library (correctly rounded): the f64 (or
            // f32) the text denotes, bit for bit.
            Values::Int(v) => v.push(Some(raw.parse().map_err(|_| "an integer")?)),
            Values::Float(v) if number => v.push(Some(raw.parse().map_err(|_| "a number")?)),
            Values::Float32(v) if number => v.push(Some(raw.parse().map_err(|_| "a number")?)),
            Values::Float(_) | Values::Float32(_) => return Err("a number"),
            Values::Bool(v) => v.push(Some(match raw {
                "true" => true,
                "false" => false,
                _ => return Err("true or false"),
            })),
            Values::Str(v) => v.push(Some(serde_json::from_str::<String>(raw).map_err(|_| "a string")?)),
        }
        Ok(())
    }

    fn push_null(&mut self) {
        match self {
            Values::Int(v) => v.push(None),
            Values::Float(v) => v.push(None),
            Values::Float32(v) => v.push(None),
            Values::Bool(v) => v.push(None),
            Values::Str(v) => v.push(None),
        }
    }

    fn array(&mut self) -> ArrayRef {
        match self {
            Values::Int(v) => Arc::new(Int64Array::from(std::mem::take(v))),
            Values::Float(v) => Arc::new(Float64Array::from(std::mem::take(v))),
            Values::Float32(v) => Arc::new(Float32Array::from(std::mem::take(v))),
            Values::Bool(v) => Arc::new(BooleanArray::from(std::mem::take(v))),
            Values::Str(v) => Arc::new(StringArray::from(std::mem::take(v))),
        }
    }
}

/// One column of a chunk being converted: its values and, for a list, which rows hold one.
struct ColumnBuffer {
    kind: Kind,
    values: Values,
    valid: Vec<bool>,
}

impl ColumnBuffer {
    fn push(&mut self, raw: &RawValue) -> std::result::Result<(), String> {
        let text = raw.get();
        let Some(n) = self.kind.len else { return self.values.push(text).map_err(|want| format!("must be {want} or null")) };
        let want = || format!("must be a list of {n} values, or null");
        if text == "null" {
            for _ in 0..n {
                self.values.push_null();
            }
            self.valid.push(false);
            return Ok(());
        }
        let items: Vec<&RawValue> = serde_json::from_str(text).map_err(|_| want())?;
        if items.len() != n {
            return Err(format!("{} (it has {})", want(), items.len()));
        }
        for (k, item) in items.iter().enumerate() {
            self.values.push(item.get()).map_err(|w| format!("[{k}] must be {w} or null"))?;
        }
        self.valid.push(true);
        Ok(())
    }

    fn array(&mut self) -> Result<ArrayRef> {
        let values = self.values.array();
        let Some(n) = self.kind.len else { return Ok(values) };
        let valid = std::mem::take(&mut self.valid);
        let rows = valid.len();
        let nulls = (!valid.iter().all(|&v| v)).then(|| NullBuffer::from(valid));
        // The row count given, not inferred from the values: a `list<…>[0]` column (the crack
        // slots of a crack-free model) has no values at all, whatever its rows.
        let list = FixedSizeListArray::try_new_with_length(item_field(self.kind.scalar), n as i32, values, nulls, rows)
            .map_err(|e| Error::Numerical(format!("cannot build a list column: {e}")))?;
        Ok(Arc::new(list))
    }
}

/// Convert the JSON Lines records that journal `j` committed to the partial file `partial` into
/// the Parquet file `data`, atomically (through `.NAME.tmp-PID`, synced, renamed), one row group
/// per `rows_per_group` records, the columns `m.columns`, and `m` stored in the file
/// ([`stored_manifest`]). The partial file is read line by line (one chunk held at a time) and
/// checked on the way: its committed bytes hash to the journal's, and they hold `j.done` records
/// with consecutive ids from `j.first_id`. Returns the FNV-1a 64 hash of the Parquet file's bytes.
pub fn write_from_jsonl(partial: &Path, j: &Journal, m: &Manifest, rows_per_group: usize, data: &Path) -> Result<String> {
    let props = properties(manifest_text(m)?);
    write_atomic_parquet(data, |f| {
        let file = std::fs::File::open(partial).map_err(Error::io(partial))?;
        let r = std::io::BufReader::new(file.take(j.bytes));
        let w = std::io::BufWriter::new(f);
        let (n, h, w) = convert(r, partial, j.first_id, &m.columns, rows_per_group, props, w, data)?;
        if n != j.done {
            return Err(Error::Parse {
                what: partial.display().to_string(),
                message: format!("holds {n} records, its journal {}", j.done),
            });
        }
        if fnv_text(h) != j.hash {
            return Err(Error::Numerical(format!(
                "{} changed while it was written (its hash no longer matches its journal)",
                partial.display()
            )));
        }
        w.into_inner().map_err(|e| write_io_error(data)(e.into_error()))?.flush().map_err(write_io_error(data))
    })
}

/// Check, before the first point runs, that `--format parquet` can write the records of `sweep`
/// at `precision`: two lines of the shape every record of the run has ([`probe_lines`]: point
/// `first_id` with every feature, and diverged) are converted in memory with the manifest's
/// columns. A column kind the writer does not know, a line that is not the columns, or a row
/// group it cannot build is refused here (naming `--format`), not after every point is computed.
pub fn precheck(sweep: &crate::sweep::Sweep, precision: crate::reduced::Precision, first_id: usize) -> Result<()> {
    let columns = super::columns::sweep_columns(sweep, precision);
    let text = probe_lines(sweep, first_id, precision).iter().map(|l| format!("{l}\n")).collect::<String>();
    let probe = Path::new("<the records' shape>");
    let props = properties(String::new());
    let done = convert(text.as_bytes(), probe, first_id, &columns, 1, props, std::io::sink(), probe);
    match done {
        Ok((2, ..)) => Ok(()),
        Ok((n, ..)) => Err(Error::Numerical(format!("the Parquet precheck converted {n} of its 2 lines"))),
        Err(e) => Err(Error::invalid(
            "--format",
            "parquet",
            format!("the records of this sweep cannot be written as Parquet ({e}): give --format jsonl"),
        )),
    }
}

/// Convert JSON Lines records (`r`, read from `source`; ids from `first_id`) into a Parquet file
/// written to `w` (`data` names it in errors): the columns and their order are `columns`, one
/// row group per `rows_per_group` records, one group's records held at a time. A line that is
/// not a JSON object, lacks a column, has a field that is not a column, or holds a value of
/// another type than its column's, is an error naming the column and the record's id. Returns
/// the records converted, the FNV-1a 64 state of the bytes read, and `w`.
#[allow(clippy::too_many_arguments)]
fn convert<W: Write + Send>(
    mut r: impl BufRead,
    source: &Path,
    first_id: usize,
    columns: &[Column],
    rows_per_group: usize,
    props: WriterProperties,
    w: W,
    data: &Path,
) -> Result<(usize, u64, W)> {
    let schema = schema(columns)?;
    let kinds = kinds(columns)?;
    let index: HashMap<&str, usize> = columns.iter().enumerate().map(|(i, c)| (c.name.as_str(), i)).collect();
    let mut w = ArrowWriter::try_new(w, schema.clone(), Some(props)).map_err(write_error(data))?;
    let mut bufs: Vec<ColumnBuffer> =
        kinds.iter().map(|&kind| ColumnBuffer { kind, values: Values::new(kind.scalar), valid: Vec::new() }).collect();
    let flush = |bufs: &mut Vec<ColumnBuffer>, w: &mut ArrowWriter<W>| -> Result<()> {
        let arrays = bufs.iter_mut().map(|b| b.array()).collect::<Result<Vec<_>>>()?;
        let batch = RecordBatch::try_new(schema.clone(), arrays)
            .map_err(|e| Error::Numerical(format!("cannot write the Parquet file {}: its row group: {e}", data.display())))?;
        w.write(&batch).and_then(|_| w.flush()).map_err(write_error(data))
    };
    let (mut h, mut n, mut rows, mut line) = (FNV_OFFSET, 0usize, 0usize, String::new());
    let mut seen = vec![false; columns.len()];
    loop {
        line.clear();
        if r.read_line(&mut line).map_err(Error::io(source))? == 0 {
            break;
        }
        h = fnv1a64(h, line.as_bytes());
        let bad = |message: String| Error::Parse { what: format!("{} (record {n}, id {})", source.display(), first_id + n), message };
        let text = line.strip_suffix('\n').ok_or_else(|| bad("the bytes end inside a record".into()))?;
        let fields: HashMap<String, &RawValue> =
            serde_json::from_str(text).map_err(|e| bad(format!("not a JSON object of the columns: {e}")))?;
        let id = fields.get("id").map(|v| v.get()).unwrap_or("missing");
        if id.parse::<usize>().ok() != Some(first_id + n) {
            return Err(bad(format!("its id is {id}, expected {}", first_id + n)));
        }
        seen.iter_mut().for_each(|s| *s = false);
        for (name, raw) in &fields {
            let Some(&i) = index.get(name.as_str()) else {
                return Err(bad(format!("field `{name}` is not one of the manifest's columns")));
            };
            seen[i] = true;
            bufs[i].push(raw).map_err(|why| bad(format!("column `{name}` ({}): {why}", columns[i].kind)))?;
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            return Err(bad(format!("column `{}` is missing", columns[i].name)));
        }
        n += 1;
        rows += 1;
        if rows == rows_per_group {
            flush(&mut bufs, &mut w)?;
            rows = 0;
        }
    }
    if rows > 0 {
        flush(&mut bufs, &mut w)?;
    }
    Ok((n, h, w.into_inner().map_err(write_error(data))?))
}

/// The manifest stored in the Parquet file `data` (its key-value metadata under
/// [`MANIFEST_KEY`]), parsed.
pub fn read_stored_manifest(data: &Path) -> Result<Manifest> {
    let f = std::fs::File::open(data).map_err(Error::io(data))?;
    let meta = ArrowReaderMetadata::load(&f, ArrowReaderOptions::new()).map_err(parquet_error(data))?;
    stored_of(data, &meta)
}

fn stored_of(data: &Path, meta: &ArrowReaderMetadata) -> Result<Manifest> {
    let text = meta
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == MANIFEST_KEY))
        .and_then(|k| k.value.clone())
        .ok_or_else(|| Error::Parse { what: data.display().to_string(), message: format!("no `{MANIFEST_KEY}` in its metadata") })?;
    crate::model::parse_json(&text, &format!("{} ({MANIFEST_KEY})", data.display()))
}

/// True when two manifests are the same once stored ([`stored_manifest`]), compared as their
/// JSON after the same parse.
fn same_stored(a: &Manifest, b: &Manifest) -> bool {
    let text = |m: &Manifest| serde_json::to_string(&stored_manifest(m)).unwrap_or_default();
    text(a) == text(b)
}

/// Check that the Parquet file `data` holds exactly the records of its manifest `m`: its bytes
/// hash to `m.data_hash`, the manifest stored in it is `m`'s ([`stored_manifest`]), its schema is
/// `m.columns`', and its `id` column holds `first_id…end_id − 1` in order. Returns the status
/// counts recounted from its `status` column (every status present). Errors name the file.
pub fn check_file(data: &Path, m: &Manifest) -> Result<BTreeMap<String, usize>> {
    check_open(&std::fs::File::open(data).map_err(Error::io(data))?, data, m)
}

/// [`check_file`] on the open file `f` of `data` (read through this descriptor only).
pub fn check_open(f: &std::fs::File, data: &Path, m: &Manifest) -> Result<BTreeMap<String, usize>> {
    let bad = |why: String| Error::invalid(data.display().to_string(), &m.data_file, why);
    if crate::dataset::hash::hash_open(f, &mut std::io::sink()).map_err(Error::io(data))? != m.data_hash {
        return Err(bad("its bytes do not match its manifest's data_hash (truncated or changed)".into()));
    }
    let f = f.try_clone().map_err(Error::io(data))?;
    let meta = ArrowReaderMetadata::load(&f, ArrowReaderOptions::new()).map_err(|e| bad(format!("not a Parquet file: {e}")))?;
    let stored = stored_of(data, &meta).map_err(|e| bad(format!("its stored manifest: {e}")))?;
    if !same_stored(&stored, m) {
        return Err(bad(format!("the manifest stored in it (`{MANIFEST_KEY}`) is not its manifest's")));
    }
    check_schema(data, &meta, &m.columns)?;
    let (mut next, mut counts) = (m.run.first_id, BTreeMap::new());
    read_ids_and_statuses(&f, &meta, |ids, statuses| {
        for (id, status) in ids.iter().zip(statuses.iter()) {
            if id != Some(next as i64) {
                return Err(bad(format!("record {} has id {id:?}, expected {next}", next - m.run.first_id)));
            }
            let Some(s) = status else { return Err(bad(format!("record id {next} has a null status"))) };
            *counts.entry(s.to_string()).or_insert(0) += 1;
            next += 1;
        }
        Ok(())
    })
    .map_err(|e| match e {
        e @ Error::Invalid { .. } => e,
        other => bad(other.to_string()),
    })?;
    if next != m.run.end_id || next - m.run.first_id != m.records {
        return Err(bad(format!(
            "holds ids {}..{next}, its manifest {}..{} ({} records)",
            m.run.first_id, m.run.first_id, m.run.end_id, m.records
        )));
    }
    Ok(status_counts_of(&counts))
}

/// Check that the Arrow schema of a Parquet file is the one `columns` make (names, types, order).
fn check_schema(data: &Path, meta: &ArrowReaderMetadata, columns: &[Column]) -> Result<()> {
    let want = schema(columns)?;
    let got = meta.schema();
    let same = got.fields().len() == want.fields().len()
        && got.fields().iter().zip(want.fields().iter()).all(|(a, b)| a.name() == b.name() && a.data_type() == b.data_type());
    if !same {
        return Err(Error::invalid(
            data.display().to_string(),
            format!("{} columns", got.fields().len()),
            format!("its schema is not the {} columns of its manifest (names, types, order)", want.fields().len()),
        ));
    }
    Ok(())
}

/// Read the `id` and `status` columns of a Parquet file, batch by batch.
fn read_ids_and_statuses(
    f: &std::fs::File,
    meta: &ArrowReaderMetadata,
    mut each: impl FnMut(&Int64Array, &StringArray) -> Result<()>,
) -> Result<()> {
    let pos = |name: &str| meta.schema().index_of(name).map_err(|e| Error::Numerical(format!("no `{name}` column: {e}")));
    let (id, status) = (pos("id")?, pos("status")?);
    let mask = ProjectionMask::roots(meta.parquet_schema(), [id, status]);
    let file = f.try_clone().map_err(|e| Error::Numerical(e.to_string()))?;
    let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta.clone())
        .with_projection(mask)
        .build()
        .map_err(|e| Error::Numerical(e.to_string()))?;
    for batch in reader {
        let batch = batch.map_err(|e| Error::Numerical(e.to_string()))?;
        let ids = batch.column_by_name("id").and_then(|c| c.as_any().downcast_ref::<Int64Array>());
        let statuses = batch.column_by_name("status").and_then(|c| c.as_any().downcast_ref::<StringArray>());
        let (Some(ids), Some(statuses)) = (ids, statuses) else {
            return Err(Error::Numerical("the `id` or `status` column has another type".into()));
        };
        each(ids, statuses)?;
    }
    Ok(())
}

/// A shard's data file for [`merge_files`]: opened once, checked through this descriptor, with
/// its manifest's hash.
pub struct Source<'a> {
    /// The data file's path (for messages).
    pub path: &'a Path,
    /// The data file, open.
    pub file: &'a std::fs::File,
    /// Its manifest's `data_hash`.
    pub hash: &'a str,
}

/// Join the Parquet `shards` (data files already checked by [`check_open`] through the same
/// descriptors, in shard order) into `out`, atomically: each input row group becomes one output
/// row group (so shards run with one chunking merge into the file an unsharded run with it
/// writes, where the shards split at chunk boundaries), the schema `m.columns`', `m` stored in
/// the file. The ids are checked again to run on from shard to shard, and each shard's bytes are
/// hashed again after they were copied: a shard changed in place meanwhile fails the merge before
/// the output is renamed in. `before_rename` runs last, the merged file written and synced but
/// not yet in place. Returns the FNV-1a 64 hash of the merged file's bytes.
pub fn merge_files(shards: &[Source], m: &Manifest, out: &Path, before_rename: impl FnOnce() -> Result<()>) -> Result<String> {
    let schema = schema(&m.columns)?;
    let props = properties(manifest_text(m)?);
    write_atomic_parquet(out, |f| {
        let mut w = ArrowWriter::try_new(std::io::BufWriter::new(f), schema.clone(), Some(props)).map_err(write_error(out))?;
        let mut next = 0i64;
        for s in shards {
            let p = s.path;
            let file = s.file.try_clone().map_err(Error::io(p))?;
            let meta = ArrowReaderMetadata::load(&file, ArrowReaderOptions::new()).map_err(parquet_error(p))?;
            check_schema(p, &meta, &m.columns)?;
            for g in 0..meta.metadata().num_row_groups() {
                let rows = meta.metadata().row_group(g).num_rows() as usize;
                let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file.try_clone().map_err(Error::io(p))?, meta.clone())
                    .with_row_groups(vec![g])
                    .with_batch_size(rows.max(1))
                    .build()
                    .map_err(parquet_error(p))?;
                for batch in reader {
                    let batch = batch.map_err(arrow_error(p))?;
                    let batch = RecordBatch::try_new(schema.clone(), batch.columns().to_vec()).map_err(arrow_error(p))?;
                    let ids = batch.column_by_name("id").and_then(|c| c.as_any().downcast_ref::<Int64Array>());
                    let Some(ids) = ids else { return Err(Error::invalid(p.display().to_string(), "id", "has no int id column")) };
                    for id in ids.iter() {
                        if id != Some(next) {
                            return Err(Error::invalid(p.display().to_string(), format!("id {id:?}"), format!("expected id {next}")));
                        }
                        next += 1;
                    }
                    w.write(&batch).map_err(write_error(out))?;
                }
                w.flush().map_err(write_error(out))?;
            }
        }
        let buf = w.into_inner().map_err(write_error(out))?;
        buf.into_inner().map_err(|e| Error::io(out)(e.into_error()))?.flush().map_err(Error::io(out))?;
        for s in shards {
            if crate::dataset::hash::hash_open(s.file, &mut std::io::sink()).map_err(Error::io(s.path))? != s.hash {
                return Err(Error::invalid(
                    s.path.display().to_string(),
                    "its bytes",
                    "changed while it was merged (after its check): nothing was written; merge again once the shard is final",
                ));
            }
        }
        before_rename()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_map_to_arrow_types() {
        let fsl = |t: DataType, n: i32| DataType::FixedSizeList(Arc::new(Field::new_list_field(t, true)), n);
        assert_eq!(arrow_type("int"), Some(DataType::Int64));
        assert_eq!(arrow_type("float"), Some(DataType::Float64));
        assert_eq!(arrow_type("float32"), Some(DataType::Float32));
        assert_eq!(arrow_type("bool"), Some(DataType::Boolean));
        assert_eq!(arrow_type("string"), Some(DataType::Utf8));
        assert_eq!(arrow_type("list<float>[9]"), Some(fsl(DataType::Float64, 9)));
        assert_eq!(arrow_type("list<float32>[16]"), Some(fsl(DataType::Float32, 16)));
        assert_eq!(arrow_type("list<int>[2]"), Some(fsl(DataType::Int64, 2)));
        assert_eq!(arrow_type("list<bool>[0]"), Some(fsl(DataType::Boolean, 0)));
        for bad in ["list<string>[2]", "list<float>[x]", "list<float>9", "double", "list<float>[-1]", ""] {
            assert_eq!(arrow_type(bad), None, "{bad}");
        }
    }

    #[test]
    fn values_are_parsed_by_type_exactly() {
        let mut f = Values::new(Scalar::Float);
        // A 17-digit shortest float: the standard library's correctly rounded parse.
        f.push("0.30000000000000004").unwrap();
        f.push("-1e-300").unwrap();
        f.push("2").unwrap();
        f.push("null").unwrap();
        assert!(f.push("\"1.0\"").is_err() && f.push("true").is_err());
        let Values::Float(v) = f else { panic!() };
        assert_eq!(v, vec![Some(0.1 + 0.2), Some(-1e-300), Some(2.0), None]);
        let mut i = Values::new(Scalar::Int);
        assert!(i.push("1.0").is_err() && i.push("1e3").is_err());
        i.push("-7").unwrap();
        let mut s = Values::new(Scalar::Str);
        s.push("\"a\\\"b\"").unwrap();
        assert!(s.push("1").is_err());
        let Values::Str(sv) = s else { panic!() };
        assert_eq!(sv, vec![Some("a\"b".to_string())]);
        let mut f32s = Values::new(Scalar::Float32);
        f32s.push("0.1").unwrap();
        let Values::Float32(v) = f32s else { panic!() };
        assert_eq!(v, vec![Some(0.1f32)]);
    }

    fn columns() -> Vec<Column> {
        let c =
            |name: &str, kind: &str| Column { name: name.into(), kind: kind.into(), unit: "m".into(), description: format!("{name} here") };
        vec![
            c("id", "int"),
            c("status", "string"),
            c("x", "float"),
            c("y", "float32"),
            c("ok", "bool"),
            c("v", "list<float>[2]"),
            c("w", "list<float32>[2]"),
            c("k", "list<int>[3]"),
            c("t", "list<bool>[1]"),
        ]
    }

    fn line(id: usize, rest: &str) -> String {
        format!("{{\"id\":{id},\"status\":\"ok\",{rest}}}\n")
    }

    const GOOD: &str = "\"x\":1.5,\"y\":0.1,\"ok\":true,\"v\":[1.0,2.0],\"w\":[0.5,0.25],\"k\":[1,-1,3],\"t\":[false]";
    const NULLS: &str = "\"x\":null,\"y\":null,\"ok\":false,\"v\":null,\"w\":null,\"k\":[0,0,0],\"t\":null";

    fn run(lines: &str, rows_per_group: usize) -> Result<std::path::PathBuf> {
        let p = std::env::temp_dir().join(format!("rotorsweep-parquet-unit-{}-{rows_per_group}-{}", std::process::id(), lines.len()));
        let f = std::fs::File::create(&p).map_err(Error::io(&p))?;
        let props = properties("{}".into());
        let (n, _, w) = convert(lines.as_bytes(), Path::new("<lines>"), 5, &columns(), rows_per_group, props, f, &p)?;
        assert_eq!(n, lines.lines().count());
        drop(w);
        Ok(p)
    }

    #[test]
    fn lines_convert_to_typed_nullable_columns_one_row_group_per_chunk() {
        let text = [line(5, GOOD), line(6, NULLS), line(7, GOOD)].concat();
        let p = run(&text, 2).unwrap();
        let f = std::fs::File::open(&p).unwrap();
        let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
        let groups: Vec<i64> = b.metadata().row_groups().iter().map(|g| g.num_rows()).collect();
        assert_eq!(groups, vec![2, 1]);
        let schema = b.schema().clone();
        for (field, c) in schema.fields().iter().zip(columns()) {
            assert_eq!(field.name(), &c.name);
            assert_eq!(Some(field.data_type().clone()), arrow_type(&c.kind), "{}", c.name);
            assert!(field.is_nullable());
            assert_eq!(field.metadata().get("unit").map(String::as_str), Some("m"));
            assert_eq!(field.metadata().get("description"), Some(&format!("{} here", c.name)));
        }
        let batches: Vec<RecordBatch> = b.build().unwrap().map(|x| x.unwrap()).collect();
        let col = |name: &str| batches.iter().map(|b| b.column_by_name(name).unwrap().clone()).collect::<Vec<_>>();
        let ids: Vec<i64> = col("id").iter().flat_map(|a| a.as_any().downcast_ref::<Int64Array>().unwrap().values().to_vec()).collect();
        assert_eq!(ids, vec![5, 6, 7]);
        let x: Vec<Option<f64>> =
            col("x").iter().flat_map(|a| a.as_any().downcast_ref::<Float64Array>().unwrap().iter().collect::<Vec<_>>()).collect();
        assert_eq!(x, vec![Some(1.5), None, Some(1.5)]);
        let y: Vec<Option<f32>> =
            col("y").iter().flat_map(|a| a.as_any().downcast_ref::<Float32Array>().unwrap().iter().collect::<Vec<_>>()).collect();
        assert_eq!(y, vec![Some(0.1f32), None, Some(0.1f32)]);
        let v = col("v");
        let v0 = v[0].as_any().downcast_ref::<FixedSizeListArray>().unwrap();
        assert!(v0.is_valid(0) && v0.is_null(1));
        let inner = v0.value(0);
        assert_eq!(inner.as_any().downcast_ref::<Float64Array>().unwrap().values().to_vec(), vec![1.0, 2.0]);
        let k = col("k");
        let k0 = k[0].as_any().downcast_ref::<FixedSizeListArray>().unwrap().value(0);
        assert_eq!(k0.as_any().downcast_ref::<Int64Array>().unwrap().values().to_vec(), vec![1, -1, 3]);
        let _ = std::fs::remove_file(&p);
    }

    #[test]
    fn a_bad_line_is_an_error_naming_the_column_and_the_id() {
        let cases = [
            (line(6, &GOOD.replace("\"x\":1.5,", "")), "column `x` is missing"),
            (line(6, &GOOD.replace("\"x\":1.5", "\"x\":\"1.5\"")), "column `x` (float): must be a number or null"),
            (line(6, &GOOD.replace("\"k\":[1,-1,3]", "\"k\":[1,-1.5,3]")), "column `k` (list<int>[3]): [1] must be an integer"),
            (line(6, &GOOD.replace("\"v\":[1.0,2.0]", "\"v\":[1.0]")), "column `v` (list<float>[2]): must be a list of 2 values"),
            (line(6, &GOOD.replace("\"ok\":true", "\"ok\":1")), "column `ok` (bool)"),
            (line(6, &format!("{GOOD},\"extra\":1")), "field `extra` is not one of the manifest's columns"),
            (line(7, GOOD), "its id is 7, expected 6"),
            ("{\"id\":6,\n".to_string(), "not a JSON object"),
        ];
        for (bad, says) in cases {
            let text = [line(5, GOOD), bad.clone()].concat();
            let e = run(&text, 4).map(|_| ()).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
            assert!(e.contains("id 6"), "{bad}: names the record: {e}");
        }
    }
}

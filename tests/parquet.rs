//! `--format parquet` keeps the guarantees of JSON Lines: the Parquet file holds the JSON Lines
//! records value for value (f64 bit for bit) with the manifest's types as Arrow types
//! (fixed-size lists, nullable); sharded runs merge into the unsharded run's file; a run killed at
//! any write leaves no output or a whole one, and `--resume` ends byte-identical; the manifest is
//! stored in the file; streams are refused; the same run gives the same bytes.

use crate::common::{kill_at_every_fault_point, manifest, names, ok, refused, run_in, scratch, set, write};
use arrow_array::{Array, BooleanArray, FixedSizeListArray, Float32Array, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use rotorsweep::dataset::hash::file_hash;
use serde_json::value::RawValue;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Eight points in well under a second: short transients, 8-sample orbits (list columns), and
/// half the points diverged (eccentricity 0.1 m: null features and orbits), two of each four
/// consecutive ids (ψ fastest, then the eccentricity, then the D scale), so every half has some.
fn sweep() -> Value {
    json!({
        "name": "pq",
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 4, "record_revs": 1, "orbit_points": 8},
        "grid": {"psi_deg": [0.0, 180.0], "eccentricity_m": [[1e-5, 0.1], [1e-5]], "d_scale": [1.0, 1.1]}
    })
}

fn setup(name: &str) -> PathBuf {
    let d = scratch(name);
    write(&d, "k.json", &sweep());
    d
}

/// The Arrow type a manifest kind names, written out here (not the writer's own mapping).
pub fn expected_type(kind: &str) -> DataType {
    let scalar = |s: &str| match s {
        "int" => DataType::Int64,
        "float" => DataType::Float64,
        "float32" => DataType::Float32,
        "bool" => DataType::Boolean,
        "string" => DataType::Utf8,
        other => panic!("unknown kind {other}"),
    };
    match kind.strip_prefix("list<") {
        Some(rest) => {
            let (inner, n) = rest.split_once(">[").unwrap();
            let n: i32 = n.trim_end_matches(']').parse().unwrap();
            DataType::FixedSizeList(std::sync::Arc::new(arrow_schema::Field::new_list_field(scalar(inner), true)), n)
        }
        None => scalar(kind),
    }
}

/// Every record batch of a Parquet file, and its row-group sizes.
pub fn read(p: &Path) -> (Vec<RecordBatch>, Vec<i64>, arrow_schema::SchemaRef) {
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(p).unwrap()).unwrap();
    let groups = b.metadata().row_groups().iter().map(|g| g.num_rows()).collect();
    let schema = b.schema().clone();
    (b.build().unwrap().map(|x| x.unwrap()).collect(), groups, schema)
}

/// Row `r` of the file's batches: (batch, row in it).
pub fn locate(batches: &[RecordBatch], mut r: usize) -> (&RecordBatch, usize) {
    for b in batches {
        if r < b.num_rows() {
            return (b, r);
        }
        r -= b.num_rows();
    }
    panic!("row out of range");
}

/// Compare one JSON value (`raw`, as written) with row `i` of `a`, by the column's kind.
pub fn same_value(kind: &str, raw: &str, a: &dyn Array, i: usize) -> Result<(), String> {
    if raw == "null" {
        return if a.is_null(i) { Ok(()) } else { Err("null in JSON, a value in Parquet".into()) };
    }
    if a.is_null(i) {
        return Err(format!("{raw} in JSON, null in Parquet"));
    }
    let scalar = |kind: &str, raw: &str, a: &dyn Array, i: usize| -> Result<(), String> {
        let same = match kind {
            "int" => a.as_any().downcast_ref::<Int64Array>().unwrap().value(i) == raw.parse::<i64>().unwrap(),
            // Bit for bit: the JSON text parsed exactly (the standard library's parse).
            "float" => a.as_any().downcast_ref::<Float64Array>().unwrap().value(i).to_bits() == raw.parse::<f64>().unwrap().to_bits(),
            "float32" => a.as_any().downcast_ref::<Float32Array>().unwrap().value(i) == raw.parse::<f64>().unwrap() as f32,
            "bool" => a.as_any().downcast_ref::<BooleanArray>().unwrap().value(i) == (raw == "true"),
            "string" => a.as_any().downcast_ref::<StringArray>().unwrap().value(i) == serde_json::from_str::<String>(raw).unwrap(),
            other => panic!("kind {other}"),
        };
        if same {
            Ok(())
        } else {
            Err(format!("JSON {raw} differs"))
        }
    };
    match kind.strip_prefix("list<") {
        Some(rest) => {
            let inner = rest.split_once('>').unwrap().0;
            let list = a.as_any().downcast_ref::<FixedSizeListArray>().unwrap();
            let items: Vec<&RawValue> = serde_json::from_str(raw).unwrap();
            let v = list.value(i);
            if items.len() != v.len() {
                return Err(format!("{} items in JSON, {} in Parquet", items.len(), v.len()));
            }
            for (k, item) in items.iter().enumerate() {
                scalar(inner, item.get(), v.as_ref(), k).map_err(|e| format!("[{k}]: {e}"))?;
            }
            Ok(())
        }
        None => scalar(kind, raw, a, i),
    }
}

/// The Parquet file `pq` holds exactly the records of the JSON Lines file `jsonl`, with the
/// schema its manifest's columns say.
pub fn assert_same_records(jsonl: &Path, pq: &Path, columns: &[Value]) {
    let (batches, _, schema) = read(pq);
    assert_eq!(schema.fields().len(), columns.len(), "one field per column");
    for (f, c) in schema.fields().iter().zip(columns) {
        let (name, kind) = (c["name"].as_str().unwrap(), c["type"].as_str().unwrap());
        assert_eq!(f.name(), name, "field order = columns order");
        assert_eq!(f.data_type(), &expected_type(kind), "{name}: {kind}");
        assert!(f.is_nullable(), "{name}");
        assert_eq!(f.metadata().get("unit").map(String::as_str), c["unit"].as_str(), "{name}");
        assert_eq!(f.metadata().get("description").map(String::as_str), c["description"].as_str(), "{name}");
    }
    let text = std::fs::read_to_string(jsonl).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), batches.iter().map(|b| b.num_rows()).sum::<usize>());
    let (mut nulls, mut lists) = (0, 0);
    for (r, line) in lines.iter().enumerate() {
        let fields: HashMap<String, &RawValue> = serde_json::from_str(line).unwrap();
        assert_eq!(fields.len(), columns.len());
        let (b, i) = locate(&batches, r);
        for c in columns {
            let (name, kind) = (c["name"].as_str().unwrap(), c["type"].as_str().unwrap());
            let raw = fields[name].get();
            nulls += usize::from(raw == "null");
            lists += usize::from(kind.starts_with("list<"));
            same_value(kind, raw, b.column_by_name(name).unwrap().as_ref(), i).unwrap_or_else(|e| panic!("record {r}, {name}: {e}"));
        }
    }
    assert!(nulls > 0 && lists > 0, "the records include null features and lists");
}

#[test]
fn parquet_holds_the_json_lines_records_value_for_value_with_the_manifest_types() {
    let d = setup("values");
    ok(&d, &["run", "k.json", "--out", "a.jsonl", "-q", "--chunk-points", "3"]);
    // The extension chooses the format.
    ok(&d, &["run", "k.json", "--out", "b.parquet", "-q", "--chunk-points", "3"]);
    assert_eq!(
        names(&d),
        set(&["k.json", "a.jsonl", "a.jsonl.manifest.json", "b.parquet", "b.parquet.manifest.json"]),
        "no companion left"
    );
    let (mj, mp) = (manifest(&d.join("a.jsonl.manifest.json")), manifest(&d.join("b.parquet.manifest.json")));
    assert_eq!((mj["format"].as_str(), mp["format"].as_str()), (Some("jsonl"), Some("parquet")));
    assert_eq!(mp["data_file"], "b.parquet");
    assert_eq!(mp["data_hash"].as_str().unwrap(), file_hash(&d.join("b.parquet")).unwrap(), "data_hash: the Parquet file's bytes");
    for k in ["columns", "records", "status_counts", "sweep_hash", "model_hash", "first_id", "end_id", "trajectory_steps"] {
        assert_eq!(mj[k], mp[k], "{k}");
    }
    assert!(mp["status_counts"]["diverged"].as_u64().unwrap() > 0, "some records diverged: {}", mp["status_counts"]);
    let columns = mp["columns"].as_array().unwrap().clone();
    // No sensors section: every channel is clean, so written under its `clean_` name only.
    assert!(columns.iter().any(|c| c["name"] == "clean_node_y_orbit"), "orbits asked for");
    assert!(!columns.iter().any(|c| c["name"] == "node_y_orbit"), "clean values under a plain name");
    assert_same_records(&d.join("a.jsonl"), &d.join("b.parquet"), &columns);
    // One row group per chunk.
    assert_eq!(read(&d.join("b.parquet")).1, vec![3, 3, 2]);
    // --format parquet with any name.
    ok(&d, &["run", "k.json", "--out", "c.data", "--format", "parquet", "-q", "--chunk-points", "3"]);
    assert_eq!(std::fs::read(d.join("c.data")).unwrap(), std::fs::read(d.join("b.parquet")).unwrap());
}

#[test]
fn the_manifest_is_stored_in_the_file_without_what_describes_one_execution() {
    let d = setup("stored");
    ok(&d, &["run", "k.json", "--out", "o.parquet", "-q"]);
    let f = std::fs::File::open(d.join("o.parquet")).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let kv = b.metadata().file_metadata().key_value_metadata().unwrap();
    let text = kv.iter().find(|k| k.key == rotorsweep::dataset::parquet::MANIFEST_KEY).unwrap().value.clone().unwrap();
    assert_eq!(rotorsweep::dataset::parquet::MANIFEST_KEY, "rotorsweep.manifest");
    let mut stored: Value = serde_json::from_str(&text).unwrap();
    let mut side = manifest(&d.join("o.parquet.manifest.json"));
    assert_eq!(
        (&stored["data_file"], &stored["data_hash"], &stored["adapter"], &stored["wall_s"], &stored["gpu_s"]),
        (&json!(""), &json!(""), &json!(""), &json!(0.0), &Value::Null)
    );
    for k in ["data_file", "data_hash", "adapter", "wall_s", "gpu_s"] {
        stored.as_object_mut().unwrap().remove(k);
        side.as_object_mut().unwrap().remove(k);
    }
    assert_eq!(stored, side, "the stored manifest is the sidecar's but for those fields");
    assert_eq!(stored["format"], "parquet");
    // The Arrow schema travels too (pandas, polars and pyarrow read the fixed-size lists from it).
    assert!(kv.iter().any(|k| k.key == "ARROW:schema"));
}

#[test]
fn the_same_run_gives_the_same_bytes_whatever_the_threads() {
    let d = setup("determinism");
    ok(&d, &["run", "k.json", "--out", "a.parquet", "-q", "--chunk-points", "3"]);
    ok(&d, &["run", "k.json", "--out", "b.parquet", "-q", "--chunk-points", "3"]);
    let o = run_in(&d, &["run", "k.json", "--out", "c.parquet", "-q", "--chunk-points", "3"], &[("RAYON_NUM_THREADS", "1")]);
    assert!(o.status.success());
    let a = std::fs::read(d.join("a.parquet")).unwrap();
    assert_eq!(a, std::fs::read(d.join("b.parquet")).unwrap(), "two runs");
    assert_eq!(a, std::fs::read(d.join("c.parquet")).unwrap(), "one thread");
    // Another chunking: other row groups, the same table.
    ok(&d, &["run", "k.json", "--out", "e.parquet", "-q", "--chunk-points", "5"]);
    assert_eq!(read(&d.join("e.parquet")).1, vec![5, 3]);
    assert_same_table(&d.join("a.parquet"), &d.join("e.parquet"));
}

/// Two Parquet files hold the same table (schema and every value), whatever their row groups.
fn assert_same_table(a: &Path, b: &Path) {
    let (ba, _, sa) = read(a);
    let (bb, _, sb) = read(b);
    assert_eq!(sa.fields(), sb.fields());
    let rows: usize = ba.iter().map(|x| x.num_rows()).sum();
    assert_eq!(rows, bb.iter().map(|x| x.num_rows()).sum::<usize>());
    for r in 0..rows {
        let ((xa, ia), (xb, ib)) = (locate(&ba, r), locate(&bb, r));
        for (ca, cb) in xa.columns().iter().zip(xb.columns()) {
            assert!(ca.slice(ia, 1).as_ref() == cb.slice(ib, 1).as_ref(), "{} and {}: row {r} differs", a.display(), b.display());
        }
    }
}

#[test]
fn sharded_runs_merge_into_the_unsharded_file() {
    let d = setup("merge");
    for (chunk, whole) in [("2", "whole2.parquet"), ("3", "whole3.parquet")] {
        ok(&d, &["run", "k.json", "--out", whole, "-q", "--chunk-points", chunk]);
        let out = format!("s{chunk}.parquet");
        for k in 0..2 {
            ok(&d, &["run", "k.json", "--out", &out, "--shard", &format!("{k}/2"), "-q", "--chunk-points", chunk]);
        }
        let shards = [format!("s{chunk}-00000-of-00002.parquet"), format!("s{chunk}-00001-of-00002.parquet")];
        let merged = format!("m{chunk}.parquet");
        ok(&d, &["merge", &shards[0], &shards[1], "--out", &merged]);
        let (mm, mw) = (manifest(&d.join(format!("m{chunk}.parquet.manifest.json"))), manifest(&d.join(format!("{whole}.manifest.json"))));
        assert_eq!(mm["data_hash"].as_str().unwrap(), file_hash(&d.join(&merged)).unwrap());
        for k in ["records", "status_counts", "format", "columns", "first_id", "end_id", "shard", "trajectory_steps"] {
            assert_eq!(mm[k], mw[k], "chunk {chunk}: {k}");
        }
        if chunk == "2" {
            // The shards (4 points each) split at the unsharded run's chunk boundaries.
            assert_eq!(std::fs::read(d.join(&merged)).unwrap(), std::fs::read(d.join(whole)).unwrap(), "byte-identical");
            assert_eq!(mm["data_hash"], mw["data_hash"]);
        } else {
            assert_eq!(read(&d.join(&merged)).1, vec![3, 1, 3, 1], "the shards' row groups");
            assert_same_table(&d.join(&merged), &d.join(whole));
        }
    }
    // Mixed formats: refused naming the file.
    ok(&d, &["run", "k.json", "--out", "j.jsonl", "--shard", "1/2", "-q"]);
    let err = refused(&d, &["merge", "s2-00000-of-00002.parquet", "j-00001-of-00002.jsonl", "--out", "x.parquet"], "mix formats");
    assert!(err.contains("j-00001-of-00002"), "{err}");
    // Parquet shards into a .jsonl name.
    refused(&d, &["merge", "s2-00000-of-00002.parquet", "s2-00001-of-00002.parquet", "--out", "x.jsonl"], "`--out`");
    // A shard whose bytes changed, or whose stored manifest is not its manifest's.
    let s1 = d.join("s2-00001-of-00002.parquet");
    let good = std::fs::read(&s1).unwrap();
    let mut bad = good.clone();
    let at = bad.len() / 2;
    bad[at] ^= 1;
    std::fs::write(&s1, &bad).unwrap();
    let err = refused(&d, &["merge", "s2-00000-of-00002.parquet", "s2-00001-of-00002.parquet", "--out", "y.parquet"], "data_hash");
    assert!(err.contains("s2-00001-of-00002.parquet"), "{err}");
    std::fs::write(&s1, &good).unwrap();
    let m1 = d.join("s2-00001-of-00002.parquet.manifest.json");
    let text = std::fs::read_to_string(&m1).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["status_counts"]["diverged"] = json!(v["status_counts"]["diverged"].as_u64().unwrap() + 1);
    v["status_counts"]["ok"] = json!(v["status_counts"]["ok"].as_u64().unwrap().saturating_sub(1));
    std::fs::write(&m1, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    refused(&d, &["merge", "s2-00000-of-00002.parquet", "s2-00001-of-00002.parquet", "--out", "y.parquet"], "s2-00001-of-00002");
    std::fs::write(&m1, &text).unwrap();
    assert!(
        !d.join("x.parquet").exists()
            && !d.join("x.jsonl").exists()
            && !d.join("y.parquet").exists()
            && !d.join("y.parquet.manifest.json").exists()
    );
    // Into a FIFO: refused (Parquet is read from its end).
    let fifo = d.join("pipe");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    refused(&d, &["merge", "s2-00000-of-00002.parquet", "s2-00001-of-00002.parquet", "--out", "pipe"], "`--out`");
    let hidden: Vec<String> = names(&d).into_iter().filter(|n| n.starts_with('.')).collect();
    assert!(hidden.is_empty(), "{hidden:?}");
}

/// A finished Parquet output in `dir` is either absent or its manifest matches its bytes and row
/// count; so does a legacy-named manifest (`NAME.manifest.json`) that names it.
fn consistent(dir: &Path, data: &str) -> Result<(), String> {
    for man in crate::common::manifests_of(dir, data) {
        let p = dir.join(data);
        let hash = file_hash(&p).map_err(|e| format!("manifest without data: {e}"))?;
        let rows: i64 = read(&p).1.iter().sum();
        if man["data_hash"].as_str() != Some(hash.as_str()) || man["records"].as_i64() != Some(rows) {
            return Err(format!("manifest {} / {} records beside data {hash} / {rows} rows", man["data_hash"], man["records"]));
        }
    }
    Ok(())
}

#[test]
fn a_parquet_run_killed_at_any_write_resumes_byte_identical() {
    let base = setup("kill");
    let args = ["run", "k.json", "--out", "o.parquet", "-q", "--chunk-points", "2"];
    ok(&base, &args);
    // An older output of another run at the same name.
    let old = setup("kill-old");
    ok(&old, &["run", "k.json", "--out", "o.parquet", "-q", "--precision", "f64"]);
    // ... described by its manifest and by an older release's legacy-named one too.
    std::fs::copy(old.join("o.parquet.manifest.json"), old.join("o.manifest.json")).unwrap();
    let resume = ["run", "k.json", "--out", "o.parquet", "-q", "--resume", "--chunk-points", "2"];
    let keys = ["data_hash", "records", "status_counts", "precision", "sweep_hash", "format"];
    let killed = kill_at_every_fault_point(&base, &old, "o.parquet", &args, &resume, &keys, consistent);
    // 4 chunk commits; 7 renames (journal 5 times, data, manifest); 3 unlinks (the old manifest,
    // the legacy one, the journal).
    assert_eq!(killed, 4 + 7 + 3);
}

#[test]
fn resume_keeps_a_finished_parquet_output_only_when_it_is_this_runs() {
    let d = setup("resume");
    ok(&d, &["run", "k.json", "--out", "o.parquet", "-q"]);
    let good = std::fs::read(d.join("o.parquet")).unwrap();
    let modified = || std::fs::metadata(d.join("o.parquet")).unwrap().modified().unwrap();
    let t0 = modified();
    let o = run_in(&d, &["run", "k.json", "--out", "o.parquet", "--resume"], &[]);
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stderr).contains("complete already"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(modified(), t0, "left as it is");
    // A changed byte, or a manifest of another run: recomputed.
    let mut bad = good.clone();
    let at = bad.len() / 3;
    bad[at] ^= 0x40;
    std::fs::write(d.join("o.parquet"), &bad).unwrap();
    let o = run_in(&d, &["run", "k.json", "--out", "o.parquet", "--resume"], &[]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("recomputing"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(d.join("o.parquet")).unwrap(), good);
    let o = run_in(&d, &["run", "k.json", "--out", "o.parquet", "--resume", "--precision", "f64"], &[]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("recomputing"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(manifest(&d.join("o.parquet.manifest.json"))["precision"], "f64");
    // A JSON Lines output of the same run is not a finished Parquet one.
    ok(&d, &["run", "k.json", "--out", "j.jsonl", "-q"]);
    std::fs::copy(d.join("j.jsonl"), d.join("j.parquet")).unwrap();
    let o = run_in(&d, &["run", "k.json", "--out", "j.parquet", "--resume"], &[]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stderr).contains("recomputing"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(manifest(&d.join("j.parquet.manifest.json"))["format"], "parquet");
}

/// A character device of our own (no /dev node is touched): `mknod` needs root, else `None`.
fn char_device(dir: &Path) -> Option<PathBuf> {
    let p = dir.join("null");
    let ok = Command::new("mknod").arg(&p).args(["c", "1", "3"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    ok.then_some(p)
}

#[test]
fn parquet_to_a_stream_is_refused_naming_format() {
    let d = setup("streams");
    let fifo = d.join("pipe");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let dev = char_device(&d);
    let mut cases = vec![
        vec!["run", "k.json", "--format", "parquet", "--out", "-"],
        vec!["run", "k.json", "--format", "parquet"],
        vec!["run", "k.json", "--format", "parquet", "--out", "pipe"],
    ];
    if dev.is_some() {
        cases.push(vec!["run", "k.json", "--format", "parquet", "--out", "null"]);
    }
    for args in cases {
        let t0 = std::time::Instant::now();
        let err = refused(&d, &args, "`--format`");
        assert!(err.contains("parquet"), "{err}");
        assert!(t0.elapsed().as_secs_f64() < 5.0, "refused before anything ran");
    }
    let mut want = set(&["k.json", "pipe"]);
    if dev.is_some() {
        want.insert("null".into());
    }
    assert_eq!(names(&d), want, "nothing written");
}

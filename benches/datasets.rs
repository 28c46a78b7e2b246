//! Bench: the host side of a dataset run against the compute it serves, in one run on one
//! machine: drawing sample parameters (`Sweep::params` of `sweeps/monte-carlo.json`), writing
//! flat JSON Lines records, and merging shards, each in records per second, beside the CPU
//! backend's records per second on the same sweep. The bar: the host side at least 10×
//! faster than the CPU backend computes. Run with `cargo bench --bench datasets`.

use rayon::prelude::*;
use rotorsweep::dataset::format::Format;
use rotorsweep::dataset::hash::file_hash;
use rotorsweep::dataset::journal::Journal;
use rotorsweep::dataset::manifest::Manifest;
use rotorsweep::dataset::merge::merge;
use rotorsweep::dataset::names::manifest_path;
use rotorsweep::dataset::records::{flat_line, LineShape};
use rotorsweep::dataset::shard::Shard;
use rotorsweep::engine::Engine;
use rotorsweep::reduced::Precision;
use rotorsweep::sweep::run::Runner;
use rotorsweep::sweep::Sweep;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/monte-carlo.json");
    let sweep = Sweep::from_file(&path).expect("monte-carlo.json");
    // Compute: the CPU backend on the first 16 points.
    let engine = Engine::Cpu;
    let mut runner = Runner::new(&sweep, Precision::F32, &engine);
    let ids: Vec<usize> = (0..16).collect();
    let t = Instant::now();
    let (records, info) = runner.run(&ids).expect("run");
    let compute = ids.len() as f64 / t.elapsed().as_secs_f64();
    println!(
        "compute, CPU backend f32 ({} threads): {:.2} records/s ({:.0} trajectory-steps/s)",
        rayon::current_num_threads(),
        compute,
        info.steps as f64 / info.wall_s
    );
    // Sampling: parameters of 10^6 points (a 512-point design is cheap to evaluate anywhere).
    let t = Instant::now();
    let mut acc = 0.0;
    for id in 0..100_000 {
        acc += sweep.params(id % sweep.len()).p_scale;
    }
    let sampling = 100_000.0 / t.elapsed().as_secs_f64();
    println!("sampling: {sampling:.0} parameter sets/s (checksum {acc:.3})");
    // Writing: flat lines of real records, to a file.
    // The run's own line shape (the manifest written below lists the same columns).
    let shape = LineShape::of(&sweep, Precision::F32);
    let dir = std::env::temp_dir().join(format!("rotorsweep-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = 100_000usize;
    let shards = 4;
    let t = Instant::now();
    let mut bytes = 0usize;
    for k in 0..shards {
        let sh = Shard { index: k, count: shards };
        let r = sh.range(n);
        let data = dir.join(format!("d-{k:05}-of-{shards:05}.jsonl"));
        let mut w = std::io::BufWriter::new(std::fs::File::create(&data).unwrap());
        // As `run` does: lines formatted in parallel (rayon), written in order.
        let lines: Vec<String> = r
            .clone()
            .into_par_iter()
            .map(|id| {
                let mut rec = records[id % records.len()].clone();
                rec.id = id;
                flat_line(&rec, sweep.splits.of(id), &shape)
            })
            .collect();
        for line in lines {
            bytes += line.len() + 1;
            w.write_all(line.as_bytes()).unwrap();
            w.write_all(b"\n").unwrap();
        }
        w.flush().unwrap();
        drop(w);
        let mut j = Journal::new("", r.start);
        j.done = r.len();
        let m =
            rotorsweep::dataset::manifest::manifest(&sweep, Format::Jsonl, &data, Some(sh), r.clone(), "cpu", "bench", Precision::F32, &j)
                .unwrap();
        let mut m = Manifest { data_hash: file_hash(&data).unwrap(), ..m };
        m.run.points = n;
        std::fs::write(manifest_path(&data), serde_json::to_string(&m).unwrap()).unwrap();
    }
    let writing = n as f64 / t.elapsed().as_secs_f64();
    println!(
        "writing: {writing:.0} records/s ({:.0} MB/s, {:.1} kB per record)",
        bytes as f64 / t.elapsed().as_secs_f64() / 1e6,
        bytes as f64 / n as f64 / 1e3
    );
    let t = Instant::now();
    let out = dir.join("merged.jsonl");
    merge(std::slice::from_ref(&dir), &out).expect("merge");
    let merging = n as f64 / t.elapsed().as_secs_f64();
    println!("merging (hash check, id check, copy): {merging:.0} records/s");
    println!(
        "host side over compute: sampling {:.0}x, writing {:.0}x, merging {:.0}x (the bar: 10x)",
        sampling / compute,
        writing / compute,
        merging / compute
    );
    let _ = std::fs::remove_dir_all(&dir);
}

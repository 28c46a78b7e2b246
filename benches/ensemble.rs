//! Bench: the ensemble engine, GPU backend and CPU backend (rayon, f32 mirror and f64 reference)
//! in one run on one machine: trajectory-steps per second for ensembles of 1 to 10⁵ points
//! (default rig, two breathing cracks, ψ, depths and gains varied per point), and the counted
//! flops per step (`kernel::flops_per_step`) as GFLOP/s of GPU time, held against the card's
//! FP32 peak when `ROTORSWEEP_PEAK_GFLOPS` gives it.
//!
//! Each size runs `STEPS` steps from the same start (no trajectory finishes early); the GPU's
//! first dispatch (pipeline compile) is taken out by a warm-up run. On a software adapter
//! (lavapipe) the sizes stop at 512 points and 64 steps (one step per dispatch there, about
//! 1 ms per trajectory-step); on hardware they go to 10⁵ points and 1024 steps. Sizes and steps
//! can be set: `ROTORSWEEP_BENCH_SIZES=1,64,4096`, `ROTORSWEEP_BENCH_STEPS=256`.
//! Run with `cargo bench --bench ensemble` (`ROTORSWEEP_GPU=off` for the CPU rows only).

use rotorsweep::gpu::ensemble::{advance_gpu, GpuOptions, GpuReal};
use rotorsweep::gpu::GpuContext;
use rotorsweep::model::Rotor;
use rotorsweep::reduced::basis::{build, Basis, Truncation};
use rotorsweep::reduced::ensemble::Ensemble;
use rotorsweep::reduced::kernel::{flops_per_step, State, Traj};
use rotorsweep::reduced::prepare::{CaseOptions, DEFAULT_ITERATIONS};
use rotorsweep::sim::crack::CrackMode;
use std::time::Instant;

/// Points of the default rig: ψ, both depths (a/D 0.1–0.3) and gain scales (±20 %) varied on a
/// low-discrepancy pattern (golden-ratio sequences), so every trajectory breathes differently.
fn points(n: usize, base: &Rotor) -> (Vec<Rotor>, Vec<CaseOptions>) {
    let frac = |i: usize, a: f64| (i as f64 * a).fract();
    let (mut rotors, mut opts) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let mut spec = base.spec.clone();
        spec.cracks[1].angle = spec.cracks[0].angle + (360.0 * frac(i, 0.618_033_988_75)).to_radians();
        for (k, c) in spec.cracks.iter_mut().enumerate() {
            let d = base.element_diameter[c.element - 1];
            c.depth = (0.1 + 0.2 * frac(i + 7 * k, 0.754_877_666_2)) * d;
        }
        rotors.push(Rotor::new(spec).expect("valid point"));
        opts.push(CaseOptions {
            crack_mode: CrackMode::Breathing,
            iterations: DEFAULT_ITERATIONS,
            tolerance: 1e-6,
            min_revs: 600,
            max_revs: 600,
            record_revs: 4,
            p_scale: 0.8 + 0.4 * frac(i, 0.569_840_290_998),
            d_scale: 0.8 + 0.4 * frac(i, 0.438_744_679_5),
            node: 54,
            periodic_starts: rotorsweep::reduced::prepare::DEFAULT_PERIODIC_STARTS,
        });
    }
    (rotors, opts)
}

fn env_list(name: &str) -> Option<Vec<usize>> {
    std::env::var(name).ok().map(|v| v.split(',').map(|x| x.trim().parse().expect("a list of integers")).collect())
}

struct Row {
    backend: String,
    precision: &'static str,
    n: usize,
    steps: u32,
    wall_s: f64,
    gpu_s: Option<f64>,
}

fn cpu<T: rotorsweep::reduced::kernel::Real>(basis: &Basis, rotors: &[Rotor], opts: &[CaseOptions], steps: u32) -> f64 {
    let mut e = Ensemble::<T>::new(basis, rotors, opts).expect("ensemble");
    e.max_steps = steps as u64;
    let t = Instant::now();
    e.advance_cpu(steps);
    t.elapsed().as_secs_f64()
}

fn gpu<T: GpuReal>(ctx: &GpuContext, basis: &Basis, rotors: &[Rotor], opts: &[CaseOptions], steps: u32) -> (f64, Option<f64>)
where
    Traj<T>: bytemuck::Pod,
    State<T>: bytemuck::Pod,
{
    let mut e = Ensemble::<T>::new(basis, rotors, opts).expect("ensemble");
    e.max_steps = steps as u64;
    let t = Instant::now();
    let stats = advance_gpu(ctx, &mut e, &GpuOptions::default()).expect("GPU run");
    (t.elapsed().as_secs_f64(), stats.gpu_s)
}

fn main() {
    let base = Rotor::default_rig();
    let basis = build(&base, 512, Truncation::StepLimit).expect("basis");
    let ctx = match GpuContext::from_policy() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("no GPU: {e}");
            None
        }
    };
    let software = ctx.as_ref().is_some_and(|c| c.info.device_type == wgpu::DeviceType::Cpu);
    let sizes =
        env_list("ROTORSWEEP_BENCH_SIZES").unwrap_or(if software { vec![1, 8, 64, 512] } else { vec![1, 64, 1024, 16384, 100_000] });
    let steps = env_list("ROTORSWEEP_BENCH_STEPS").map_or(if software { 64 } else { 1024 }, |v| v[0] as u32);
    let threads = rayon::current_num_threads();
    let (r1, o1) = points(1, &base);
    let (flops, nm) = {
        let e = Ensemble::<f32>::new(&basis, &r1, &o1).expect("ensemble");
        (flops_per_step(&e.shared.layout) as f64, e.shared.layout.nm)
    };
    println!("ensemble bench: default rig, {nm} modes, {steps} steps per trajectory, {flops:.3e} counted flops per step");
    if let Some(c) = &ctx {
        println!("GPU: {}", c.describe());
        // Warm-up: the pipelines compile at their first dispatch.
        let t = Instant::now();
        gpu::<f32>(c, &basis, &r1, &o1, 1);
        if c.has_f64() {
            gpu::<f64>(c, &basis, &r1, &o1, 1);
        }
        println!("GPU warm-up (pipeline compile): {:.1} s", t.elapsed().as_secs_f64());
    }
    println!("CPU: rayon on {threads} threads");
    let mut rows = Vec::new();
    for &n in &sizes {
        let (rotors, opts) = points(n, &base);
        // The CPU backend at 10⁵ points would take minutes here: it stops at 16384.
        if n <= 16384 {
            rows.push(Row {
                backend: "cpu".into(),
                precision: "f32",
                n,
                steps,
                wall_s: cpu::<f32>(&basis, &rotors, &opts, steps),
                gpu_s: None,
            });
            rows.push(Row {
                backend: "cpu".into(),
                precision: "f64",
                n,
                steps,
                wall_s: cpu::<f64>(&basis, &rotors, &opts, steps),
                gpu_s: None,
            });
        }
        if let Some(c) = &ctx {
            let (w, g) = gpu::<f32>(c, &basis, &rotors, &opts, steps);
            rows.push(Row { backend: "gpu".into(), precision: "f32", n, steps, wall_s: w, gpu_s: g });
            if c.has_f64() {
                let (w, g) = gpu::<f64>(c, &basis, &rotors, &opts, steps);
                rows.push(Row { backend: "gpu".into(), precision: "f64", n, steps, wall_s: w, gpu_s: g });
            }
        }
    }
    let peak = std::env::var("ROTORSWEEP_PEAK_GFLOPS").ok().and_then(|v| v.parse::<f64>().ok());
    println!("| backend | precision | points | steps | wall [s] | GPU time [s] | trajectory-steps/s (wall) | GFLOP/s (counted, GPU time or wall) |{}", if peak.is_some() { " % of FP32 peak |" } else { "" });
    println!("|---|---|---|---|---|---|---|---|{}", if peak.is_some() { "---|" } else { "" });
    for r in &rows {
        let ts = r.n as f64 * r.steps as f64;
        let t = r.gpu_s.filter(|g| *g > 0.0).unwrap_or(r.wall_s);
        let gflops = ts * flops / t * 1e-9;
        let pct = peak.map(|p| format!(" {:.1} |", 100.0 * gflops / p)).unwrap_or_default();
        println!(
            "| {} | {} | {} | {} | {:.3} | {} | {:.3e} | {:.2} |{pct}",
            r.backend,
            r.precision,
            r.n,
            r.steps,
            r.wall_s,
            r.gpu_s.map_or("–".into(), |g| format!("{g:.3}")),
            ts / r.wall_s,
            gflops
        );
    }
    // GPU over CPU at the largest size both ran.
    for p in ["f32", "f64"] {
        let best = |b: &str| {
            rows.iter()
                .filter(|r| r.backend == b && r.precision == p)
                .max_by_key(|r| r.n)
                .map(|r| (r.n, r.n as f64 * r.steps as f64 / r.wall_s))
        };
        if let (Some((ng, g)), Some((nc, c))) = (best("gpu"), best("cpu")) {
            println!("{p}: GPU {g:.3e} trajectory-steps/s at {ng} points, CPU {c:.3e} at {nc} points: GPU/CPU = {:.2}", g / c);
        }
    }
}

//! Bench: the reduced model against the full order, in one run on one machine: wall time per
//! steady-state case (default rig, two breathing cracks, ψ = 0, tolerance 1e-6) of the full
//! order, the reduced f64 reference and the f32 mirror; trajectory-steps per second single
//! thread and with rayon over an ensemble of ψ; the reduced f64 case without the slow modes'
//! periodic restarts; the flops per step of the kernel (counted from
//! its loops, `kernel::flops_per_step`). Run with `cargo bench --bench reduced`.

use rayon::prelude::*;
use rotorsweep::model::Rotor;
use rotorsweep::reduced::basis::{build, Truncation};
use rotorsweep::reduced::kernel::{flops_per_step, flops_per_step_worst, step_cost, Branches};
use rotorsweep::reduced::prepare::{prepare, CaseOptions, DEFAULT_ITERATIONS};
use rotorsweep::reduced::run::{integrate, run_on, ReducedOptions};
use rotorsweep::reduced::Precision;
use rotorsweep::sim::crack::CrackMode;
use rotorsweep::sim::steady::{run, SteadyOptions};
use std::time::Instant;

fn case() -> CaseOptions {
    CaseOptions {
        crack_mode: CrackMode::Breathing,
        iterations: DEFAULT_ITERATIONS,
        tolerance: 1e-6,
        min_revs: 4,
        max_revs: 600,
        record_revs: 4,
        p_scale: 1.0,
        d_scale: 1.0,
        node: 54,
        periodic_starts: rotorsweep::reduced::prepare::DEFAULT_PERIODIC_STARTS,
    }
}

fn main() {
    let rotor = Rotor::default_rig();
    let t = Instant::now();
    let full = run(&rotor, &SteadyOptions::default()).expect("full order");
    let full_s = t.elapsed().as_secs_f64();
    let full_steps = full.stats.steps as f64;
    println!(
        "full order f64: {:.2} s per steady-state case ({} revs + 4 recorded), {:.0} trajectory-steps/s",
        full_s,
        full.revs_to_steady,
        full_steps / full_s
    );
    let tb = Instant::now();
    let basis = build(&rotor, 512, Truncation::StepLimit).expect("basis");
    let basis_s = tb.elapsed().as_secs_f64();
    println!("reduced basis: {} modes, {:.2} s to build", basis.n_modes(), basis_s);
    for precision in [Precision::F64, Precision::F32] {
        let opt = ReducedOptions { steps_per_rev: 512, truncation: Truncation::StepLimit, precision, case: case(), chunk: 4096 };
        let r = run_on(&rotor, &basis, &opt, Instant::now()).expect("reduced");
        println!(
            "reduced {precision:?}, one thread: {:.3} s per steady-state case ({} revs), {:.0} trajectory-steps/s; {:.0}x the full order per case ({:.0}x with the basis build)",
            r.integrate_s,
            r.revs_to_steady,
            r.stats.steps as f64 / r.integrate_s,
            full_s / r.integrate_s,
            full_s / (r.integrate_s + basis_s)
        );
    }
    // Without the slow modes' periodic restarts (docs/REDUCED.md §4): the plain transient.
    let plain = CaseOptions { periodic_starts: 0, ..case() };
    let opt = ReducedOptions { steps_per_rev: 512, truncation: Truncation::StepLimit, precision: Precision::F64, case: plain, chunk: 4096 };
    let r = run_on(&rotor, &basis, &opt, Instant::now()).expect("reduced");
    println!(
        "reduced F64 without periodic restarts: {:.3} s per steady-state case ({} revs); {:.0}x the full order per case",
        r.integrate_s,
        r.revs_to_steady,
        full_s / r.integrate_s
    );
    let p = prepare::<f32>(&basis, &rotor, &case()).expect("prepare");
    let fl = flops_per_step(&p.layout);
    println!(
        "kernel: {fl} flops per step at the default rig's branch frequencies, {} with every branch taken (two breathing cracks, {} modes, {DEFAULT_ITERATIONS} iterations per stage)",
        flops_per_step_worst(&p.layout),
        basis.n_modes()
    );
    for (part, f) in step_cost(&p.layout, &Branches::DEFAULT_RIG) {
        println!("  {part}: {f} ({:.1} %)", 100.0 * f as f64 / fl as f64);
    }
    // Ensemble over ψ: a fixed number of steps per trajectory (no early finish), all cores.
    let n = 32;
    let steps = 20 * 512u32;
    let rotors: Vec<Rotor> = (0..n)
        .map(|i| {
            let mut s = rotor.spec.clone();
            s.cracks[1].angle = (i as f64 * 360.0 / n as f64).to_radians();
            Rotor::new(s).expect("rotor")
        })
        .collect();
    for precision in [Precision::F64, Precision::F32] {
        let t = Instant::now();
        rotors.par_iter().for_each(|r| {
            let c = CaseOptions { min_revs: 1000, max_revs: 1000, ..case() };
            match precision {
                Precision::F64 => {
                    let mut p = prepare::<f64>(&basis, r, &c).expect("prepare");
                    integrate(&mut p, steps, steps as u64);
                }
                Precision::F32 => {
                    let mut p = prepare::<f32>(&basis, r, &c).expect("prepare");
                    integrate(&mut p, steps, steps as u64);
                }
            }
        });
        let dt = t.elapsed().as_secs_f64();
        let ts = n as f64 * steps as f64 / dt;
        println!(
            "reduced {precision:?}, rayon ({} threads), {n} trajectories x {steps} steps: {:.0} trajectory-steps/s, {:.2} GFLOP/s",
            rayon::current_num_threads(),
            ts,
            ts * fl as f64 / 1e9
        );
    }
}

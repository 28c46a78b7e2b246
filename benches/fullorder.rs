//! Bench: wall time per simulated revolution of the full-order f64 reference (330 DOFs, two
//! breathing cracks, nonlinear AMBs, HHT-α at 512 steps/rev), and the four-case `paper` study.
//! Reported as trajectory-steps per second as well. Run with `cargo bench --bench fullorder`.

use rotorsweep::model::assembly::Assembly;
use rotorsweep::model::statics::equilibrium;
use rotorsweep::model::Rotor;
use rotorsweep::sim::crack::CrackMode;
use rotorsweep::sim::integrator::{FullOrder, StepOptions};
use std::time::Instant;

fn main() {
    let rotor = Rotor::default_rig();
    let asm = Assembly::new(&rotor);
    let st = equilibrium(&rotor, &asm).expect("statics");
    for mode in [CrackMode::Closed, CrackMode::Open, CrackMode::Breathing] {
        let opt = StepOptions { crack_mode: mode, ..Default::default() };
        let mut sim = FullOrder::new(&rotor, &asm, &st, &opt).expect("setup");
        // Warm up one revolution (transient start), then time ten.
        for _ in 0..opt.steps_per_rev {
            sim.advance();
        }
        let revs = 10;
        let it0 = sim.stats.iterations;
        let t = Instant::now();
        for _ in 0..revs * opt.steps_per_rev {
            sim.advance();
        }
        let dt = t.elapsed().as_secs_f64();
        let steps = (revs * opt.steps_per_rev) as f64;
        println!(
            "full order, {mode:?} cracks: {:.1} ms per revolution, {:.0} steps/s, {:.2} iterations/step",
            1e3 * dt / revs as f64,
            steps / dt,
            (sim.stats.iterations - it0) as f64 / steps
        );
    }
}

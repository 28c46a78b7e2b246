//! Bench: wall time of the modal analysis of the default rig (assembly, statics, undamped and
//! damped modes, critical speeds). Run with `cargo bench --bench modes`.

use std::time::Instant;

fn main() {
    let rotor = rotorsweep::model::Rotor::default_rig();
    let reps = 3;
    let t = Instant::now();
    for _ in 0..reps {
        let r = rotorsweep::modal::analyze(&rotor, rotor.spec.speed, 10, None).expect("modes");
        std::hint::black_box(r);
    }
    let dt = t.elapsed().as_secs_f64() / reps as f64;
    println!("modes report (330 DOF default rig, 10 modes + 4 critical speeds): {dt:.3} s per run");
}

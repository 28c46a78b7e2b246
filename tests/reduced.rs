//! Reduced model: exactness in the static limit and of the open-crack frequencies, f32 mirror vs
//! f64 reference, chunk invariance, and harmonics against the full order.

use rotorsweep::model::Rotor;
use rotorsweep::reduced::basis::{build, Truncation};
use rotorsweep::reduced::check::{frequencies_open, static_open};

#[test]
fn open_crack_static_deflection_equals_the_full_order() {
    let rotor = Rotor::default_rig();
    for trunc in [Truncation::Modes(2), Truncation::StepLimit] {
        let basis = build(&rotor, 512, trunc).unwrap();
        for theta in [0.0, 0.7, 2.0] {
            let (red, full) = static_open(&basis, &rotor, theta).unwrap();
            let err = (&red - &full).amax() / full.amax();
            println!("{trunc:?} theta {theta}: |p| {:.3e}, rel err {err:.2e}", full.amax());
            let n = red.len() / 6;
            let worst = |k: usize| (0..n).map(|i| (red[6 * i + k] - full[6 * i + k]).abs()).fold(0.0, f64::max) / (0..n).map(|i| full[6 * i + k].abs()).fold(0.0, f64::max);
            println!("  per dof kind: {:?}", (0..6).map(worst).collect::<Vec<_>>());
            assert!(err < 1e-6);
        }
    }
}

#[test]
fn open_crack_natural_frequencies_match_the_full_order() {
    let rotor = Rotor::default_rig();
    let basis = build(&rotor, 512, Truncation::StepLimit).unwrap();
    let (red, full) = frequencies_open(&basis, &rotor, 0.3, 6).unwrap();
    println!("{red:?}\n{full:?}");
    for (r, f) in red.iter().zip(&full) {
        assert!((r - f).abs() / f < 1e-3);
    }
}

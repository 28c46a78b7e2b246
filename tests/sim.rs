//! Full-order reference simulation: frequency-domain check, rest state, crack harmonics,
//! step convergence, flags.

use crate::common::rel;
use rotorsweep::model::assembly::Assembly;
use rotorsweep::model::dof::{index, TX, UX, UY, UZ};
use rotorsweep::model::statics::equilibrium;
use rotorsweep::model::Rotor;
use rotorsweep::sim::crack::CrackMode;
use rotorsweep::sim::harmonic::unbalance_response;
use rotorsweep::sim::steady::{run, SteadyOptions, SteadyRun};
use rotorsweep::spectrum::harmonics;

fn options(mode: CrackMode, tol: f64) -> SteadyOptions {
    let mut o = SteadyOptions::default();
    o.step.crack_mode = mode;
    o.tolerance = tol;
    o
}

fn amps(r: &SteadyRun, dof: usize) -> Vec<f64> {
    let s: Vec<f64> = r.record.row(dof).iter().copied().collect();
    harmonics(&s, r.revs, 4).iter().map(|h| h.amplitude).collect()
}

fn rig(eccentricity: Option<f64>) -> Rotor {
    let mut s = Rotor::default_rig().spec;
    if let Some(e) = eccentricity {
        for d in &mut s.discs {
            d.eccentricity = e;
        }
    }
    Rotor::new(s).unwrap()
}

/// The recorded 1X of y and z at five nodes (both discs, both AMBs, mid-span) within 1e-4 of the
/// frequency-domain solution `x` in amplitude and in phase [rad].
fn assert_1x_is(run: &SteadyRun, x: &nalgebra::DVector<num_complex::Complex64>) {
    for node in [54, 48, 6, 34, 20] {
        for dof in [UY, UZ] {
            let d = index(node, dof);
            let s: Vec<f64> = run.record.row(d).iter().copied().collect();
            let h = harmonics(&s, run.revs, 2)[1];
            assert!(rel(h.amplitude, x[d].norm()) < 1e-4, "node {node} dof {dof}: {} vs {}", h.amplitude, x[d].norm());
            let dphi = (h.phase - x[d].arg() + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            assert!(dphi.abs() < 1e-4, "node {node} dof {dof}: phase {} vs {}", h.phase, x[d].arg());
        }
    }
}

#[test]
fn uncracked_unbalance_response_equals_the_frequency_domain_solution() {
    // (K − Ω²M + iΩC) X = F at the gravity operating point (AMBs linearized with the static
    // currents). The AMB law is nonlinear, but at 1e-8 m against a 5e-4 m gap its second-order
    // terms are ~1e-5 relative; HHT-α at 512 steps/rev errs by ~(Ωh)²/12 = 1.3e-5 in phase.
    // Both far inside the 0.5 %: asserted at 1e-4 (amplitude) and 1e-4 rad (phase).
    let r = rig(None);
    let asm = Assembly::new(&r);
    let st = equilibrium(&r, &asm).unwrap();
    let x = unbalance_response(&r, &asm, &st).unwrap();
    let run = run(&r, &options(CrackMode::Closed, 1e-6)).unwrap();
    assert!(run.steady && !run.stats.touchdown && !run.stats.diverged, "{} revs, {:?}", run.revs_to_steady, run.last_change);
    assert_1x_is(&run, &x);
    // The recorded control currents are the PD law applied to the journal motion,
    // i_c = i_s − (P x + D ẋ): 0X = i_s − P X_0 and, the law being linear in (x, ẋ),
    // I_1 = −(P + iΩD) X_1. ẋ is the integrator's velocity, which differs from the derivative
    // of the sampled x by ~(Ωh)²/12 = 1.3e-5: asserted at 1e-4 (amplitude) and 1e-4 rad (phase).
    let laws = rotorsweep::model::assembly::amb_laws(&r);
    for (a, (spec, law)) in r.spec.ambs.iter().zip(&laws).enumerate() {
        for (axis, dof, i_s) in [(0, UY, st.current_y[a]), (1, UZ, st.current_z[a])] {
            let xs: Vec<f64> = run.record.row(index(spec.node, dof)).iter().copied().collect();
            let cs: Vec<f64> = run.currents.row(2 * a + axis).iter().copied().collect();
            let (hx, hc) = (harmonics(&xs, run.revs, 2), harmonics(&cs, run.revs, 2));
            let want0 = i_s - law.p * hx[0].amplitude;
            assert!(
                (hc[0].amplitude - want0).abs() <= 1e-9 * i_s.abs().max(1e-3),
                "AMB {a} axis {axis}: 0X {} vs {want0}",
                hc[0].amplitude
            );
            let gain = num_complex::Complex64::new(law.p, r.spec.speed * law.d);
            let want1 = -gain * num_complex::Complex64::from_polar(hx[1].amplitude, hx[1].phase);
            assert!(rel(hc[1].amplitude, want1.norm()) < 1e-4, "AMB {a} axis {axis}: 1X {} vs {}", hc[1].amplitude, want1.norm());
            let dphi = (hc[1].phase - want1.arg() + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            assert!(dphi.abs() < 1e-4, "AMB {a} axis {axis}: 1X phase {} vs {}", hc[1].phase, want1.arg());
        }
    }
    // Axial and torsional motion are decoupled from bending without cracks: exactly zero.
    for node in 0..r.n_nodes() {
        for dof in [UX, TX] {
            assert!(run.record.row(index(node, dof)).amax() == 0.0, "node {node} dof {dof}");
        }
    }
}

#[test]
fn without_unbalance_and_cracks_the_rotor_rests_at_its_static_equilibrium() {
    let r = rig(Some(0.0));
    let asm = Assembly::new(&r);
    let st = equilibrium(&r, &asm).unwrap();
    let mut o = options(CrackMode::Closed, 1e-6);
    o.min_revs = 2;
    o.max_revs = 3;
    let run = run(&r, &o).unwrap();
    let dev = (0..run.record.ncols()).map(|k| (run.record.column(k) - &st.q).amax()).fold(0.0, f64::max);
    // Static sag is 2e-5 m; the rest state must hold it to the Newton tolerance of the static
    // solve and the rounding of the banded products (measured 1.2e-14 m, 6e-10 of the sag).
    assert!(dev < 1e-13, "drift from the static equilibrium {dev:e} m");
    for a in &r.spec.ambs {
        assert!(run.record.row(index(a.node, UZ)).amax() < 1e-12, "journal {} not centred", a.name);
    }
}

#[test]
fn open_crack_gives_even_harmonics_breathing_crack_also_odd_ones() {
    // Without unbalance the only excitation is gravity. A permanently open crack makes the shaft
    // asymmetric: constant in the rotating frame, so the lateral response in the fixed frame holds
    // 0X and 2X only (odd harmonics only from the slight anisotropy of the AMBs, < 1e-6 of 2X).
    // A breathing crack switches its stiffness with the load: 1X, 3X and higher appear.
    let r = rig(Some(0.0));
    let open = run(&r, &options(CrackMode::Open, 1e-5)).unwrap();
    let breathing = run(&r, &options(CrackMode::Breathing, 1e-5)).unwrap();
    for dof in [index(54, UY), index(54, UZ)] {
        let o = amps(&open, dof);
        assert!(o[2] > 1e-8, "open 2X {}", o[2]);
        assert!(o[1] < 1e-6 * o[2] && o[3] < 1e-6 * o[2], "open crack odd harmonics {o:?}");
        let b = amps(&breathing, dof);
        assert!(b[1] > 0.1 * b[2] && b[3] > 0.05 * b[2], "breathing harmonics {b:?}");
    }
}

#[test]
fn cracks_excite_superharmonics_and_axial_and_torsional_motion() {
    // With unbalance, ψ = 0: 2X and 3X appear in the lateral response, and the cracks couple
    // bending into axial and torsional motion (zero without cracks, see above).
    let r = rig(None);
    let run = run(&r, &options(CrackMode::Breathing, 1e-5)).unwrap();
    assert!(run.steady && run.stats.unconverged_steps == 0, "{:?}", run.stats);
    for dof in [index(54, UY), index(54, UZ)] {
        let a = amps(&run, dof);
        assert!(a[2] > 0.1 * a[1] && a[3] > 0.05 * a[1], "lateral harmonics {a:?}");
    }
    let ax = amps(&run, index(54, UX));
    let to = amps(&run, index(54, TX));
    assert!(ax[1] > 1e-9 && to[1] > 1e-10, "axial {ax:?} torsion {to:?}");
}

#[test]
fn halving_the_step_changes_1x_and_2x_by_less_than_half_a_percent() {
    let r = rig(None);
    let coarse = run(&r, &options(CrackMode::Breathing, 1e-5)).unwrap();
    let mut o = options(CrackMode::Breathing, 1e-5);
    o.step.steps_per_rev = 1024;
    let fine = run(&r, &o).unwrap();
    for dof in [index(54, UY), index(54, UZ), index(54, UX)] {
        let (c, f) = (amps(&coarse, dof), amps(&fine, dof));
        for k in [1, 2] {
            assert!(rel(c[k], f[k]) < 5e-3, "dof {dof} {k}X: {} (512) vs {} (1024)", c[k], f[k]);
        }
    }
}

#[test]
fn touchdown_is_flagged_not_dropped() {
    // Near the first critical speed (148 rad/s) a large unbalance drives the journals into the
    // 0.25 mm backup clearance: the run is flagged, and nothing it reports is NaN.
    let mut s = Rotor::default_rig().spec;
    s.speed = 150.0;
    for d in &mut s.discs {
        d.eccentricity = 5e-4;
    }
    let r = Rotor::new(s).unwrap();
    let mut o = options(CrackMode::Closed, 1e-6);
    o.max_revs = 30;
    o.step.steps_per_rev = 128;
    let run = run(&r, &o).unwrap();
    assert!(run.stats.touchdown, "{:?}", run.stats);
    assert!(!run.steady || run.stats.touchdown);
    assert!(run.record.iter().all(|v| v.is_finite()));
}

#[test]
fn same_input_gives_bitwise_the_same_result() {
    // Determinism: no hidden state, no thread-count or timing dependence in the reference.
    let r = rig(None);
    let mut o = options(CrackMode::Breathing, 1e-3);
    o.step.steps_per_rev = 64;
    o.max_revs = 6;
    let (a, b) = (run(&r, &o).unwrap(), run(&r, &o).unwrap());
    assert_eq!(a.revs_to_steady, b.revs_to_steady);
    assert_eq!(a.stats.iterations, b.stats.iterations);
    assert!(a.record.iter().zip(b.record.iter()).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn the_step_resolves_the_fastest_amb_closed_loop_mode() {
    // Issue 21: at 0.5 rad/s and 256 steps per revolution (h = 0.049 s) the full order threw a
    // journal into the magnet at step 1, an integrator failure reported as physics. The step now
    // takes 10 steps per period of the fastest AMB closed-loop mode (`sim::steady::step_rule`):
    // on the default rig the conical rigid-body pair on the bearings, |λ|/2π = 66.9 Hz at
    // 18.1 rad/s (`rotorsweep modes`: f_n 66.905 Hz), so N ≥ 10 · 66.9 Hz / f_rot.
    let r = rig(None);
    let asm = Assembly::new(&r);
    let st = equilibrium(&r, &asm).unwrap();
    let f = rotorsweep::sim::steady::amb_mode_hz(&r, &asm, &st).unwrap().unwrap();
    assert!((66.0..68.0).contains(&f), "fastest AMB mode {f} Hz");
    // The seed paper's 512 steps at 18.1 rad/s are kept (256 would be enough: 232 needed).
    let rule = rotorsweep::sim::steady::step_rule(&r, &asm, &st, 512).unwrap();
    assert_eq!((rule.min_steps_per_rev, rule.steps_per_rev), (256, 512));
    let rule = rotorsweep::sim::steady::step_rule(&r, &asm, &st, 64).unwrap();
    assert_eq!(rule.steps_per_rev, 256);
    // 0.5 rad/s: 10 · 66.9 · 2π / 0.5 = 8407 → 16384; 0.1 rad/s (the slowest allowed) → 65536.
    for (speed, want) in [(0.5, 16384), (1.0, 8192), (0.1, 65536)] {
        let mut s = Rotor::default_rig().spec;
        s.speed = speed;
        let slow = Rotor::new(s).unwrap();
        let st = equilibrium(&slow, &Assembly::new(&slow)).unwrap();
        let rule = rotorsweep::sim::steady::step_rule(&slow, &Assembly::new(&slow), &st, 256).unwrap();
        assert_eq!(rule.steps_per_rev, want, "{speed} rad/s: {rule:?}");
    }
    // Ten times the P gain stiffens the AMB modes beyond what 65536 steps resolve at 0.1 rad/s:
    // refused before any step, naming the flag, never run into a false touchdown.
    let mut s = Rotor::default_rig().spec;
    s.speed = 0.1;
    for a in &mut s.ambs {
        a.p_gain *= 10.0;
    }
    let stiff = Rotor::new(s).unwrap();
    let asm = Assembly::new(&stiff);
    let st = equilibrium(&stiff, &asm).unwrap();
    let err = rotorsweep::sim::steady::step_rule(&stiff, &asm, &st, 256).unwrap_err().to_string();
    assert!(err.contains("--steps-per-rev") && err.contains("65536"), "{err}");
    // The run itself at 0.5 rad/s from 256 requested: 16384 steps, no step at the iteration
    // limit, nothing diverged or touched down (one revolution: the transient, flagged not steady).
    let mut s = Rotor::default_rig().spec;
    s.speed = 0.5;
    let slow = Rotor::new(s).unwrap();
    let mut o = options(CrackMode::Breathing, 1e-6);
    o.step.steps_per_rev = 256;
    o.max_revs = 1;
    o.record_revs = 1;
    let run = run(&slow, &o).unwrap();
    assert_eq!(run.samples_per_rev, 16384);
    assert_eq!(run.step_rule.requested_steps_per_rev, 256);
    assert!(!run.stats.diverged && !run.stats.touchdown, "{:?}", run.stats);
    assert_eq!(run.stats.unconverged_steps, 0, "{:?}", run.stats);
}

/// The default rig at `speed` [rad/s].
fn at_speed(speed: f64, f: impl FnOnce(&mut rotorsweep::model::RotorSpec)) -> Rotor {
    let mut s = Rotor::default_rig().spec;
    s.speed = speed;
    f(&mut s);
    Rotor::new(s).unwrap()
}

#[test]
fn at_the_datasets_speed_the_restarted_orbit_is_the_frequency_domain_solution() {
    // At 750 rad/s the torsion support mode keeps e^-0.013 of an error per revolution and the
    // rigid-body modes on the AMBs e^-0.1…e^-0.8: a plain transient needs thousands of
    // revolutions. The slow modes' restarts (docs/SIMULATION.md) must reach the periodic orbit
    // itself, the exact linear answer (K − Ω²M + iΩC) X = F, within the 1e-4 of the 18.1 rad/s
    // check (HHT-α (Ωh)²/12 = 1.3e-5 at 512 steps/rev; the AMB law's cubic term (x/s0)² ≈ 1e-5
    // at 1.5 µm), in a few tens of revolutions.
    let r = at_speed(750.0, |_| {});
    let asm = Assembly::new(&r);
    let st = equilibrium(&r, &asm).unwrap();
    let x = unbalance_response(&r, &asm, &st).unwrap();
    let run = run(&r, &options(CrackMode::Closed, 1e-6)).unwrap();
    assert!(run.steady && run.revs_to_steady <= 40, "{} revs, {:?}", run.revs_to_steady, run.last_drift);
    assert!(run.restart.restarts > 0 && run.restart.slow_modes_hz.len() >= 6, "{:?}", run.restart);
    assert_1x_is(&run, &x);
}

#[test]
fn the_cracked_rig_is_steady_at_1000_rad_s_and_a_plain_transient_is_not() {
    // a/D 0.3 both at 1000 rad/s, the shipped design's top speed: steady within the default
    // 600 revolutions (measured: 25), every direction's change and the slow modes' drift still
    // to come within the tolerance. Without restarts the drift criterion holds the run: the
    // torsion support mode keeps e^-0.004 per revolution, so 60 plain revolutions are a
    // transient, and a run must not call them steady.
    let r = at_speed(1000.0, |s| {
        s.cracks[0].depth = 0.3 * 0.088;
        s.cracks[1].depth = 0.3 * 0.0951;
    });
    let ok = run(&r, &options(CrackMode::Breathing, 1e-6)).unwrap();
    assert!(ok.steady && ok.revs_to_steady <= 60, "{} revs, {:?}", ok.revs_to_steady, ok.restart);
    assert!(ok.last_change.iter().chain(&ok.last_drift).all(|(_, c)| *c <= 1e-6), "{:?} {:?}", ok.last_change, ok.last_drift);
    let mut plain = options(CrackMode::Breathing, 1e-6);
    plain.periodic_starts = 0;
    plain.max_revs = 60;
    let p = run(&r, &plain).unwrap();
    assert!(!p.steady && p.restart.restarts == 0, "{} revs", p.revs_to_steady);
    let torsion = p.last_drift.iter().find(|(n, _)| n.ends_with("torsion")).unwrap().1;
    assert!(torsion > 1e-6, "torsion drift {torsion}");
}

#[test]
fn the_mean_twist_of_an_open_crack_does_not_depend_on_material_damping() {
    // Isotropic linear bearings, no gravity, open cracks: the rotor turns with a constant shape
    // in the rotating frame, where the crack is fixed, so the steady state is static there and
    // the material damping, which acts on the strain rate in the rotating frame
    // (η_V K_SH q̇ + Ω η_V K_C q = 0 on a co-rotating field), does nothing: the torsion's mean
    // (the cracks' shear–torsion coupling under the unbalance whirl) and the 1X whirl are those of
    // any η_V. Measured: −3.710397e-10 and −3.710395e-10 rad at η_V 1e-5 and 4e-5 s, 5e-7 apart
    // (the 1e-6 tolerance): asserted at 1e-5. (The reduced model's mean twist moves with η_V
    // and its kept modes here: docs/REDUCED.md § 6.)
    let case = |eta: f64| {
        let r = at_speed(500.0, |s| {
            let nodes: Vec<usize> = s.ambs.iter().map(|a| a.node).collect();
            s.ambs.clear();
            s.linear_bearings = nodes
                .into_iter()
                .map(|node| rotorsweep::model::spec::LinearBearingSpec { node, k_yy: 5e6, k_zz: 5e6, c_yy: 2000.0, c_zz: 2000.0 })
                .collect();
            s.gravity = 0.0;
            s.material.material_damping = eta;
            s.external_damping.mass_proportional = 20.0;
        });
        let out = run(&r, &options(CrackMode::Open, 1e-6)).unwrap();
        assert!(out.steady, "eta {eta}: {} revs, {:?} {:?}", out.revs_to_steady, out.last_change, out.last_drift);
        let d2 = r.response_point().1;
        (amps(&out, index(d2, TX))[0], amps(&out, index(d2, UY))[1])
    };
    let (a, b) = (case(1e-5), case(4e-5));
    assert!(a.0 < -1e-10, "a mean twist to compare: {}", a.0);
    assert!(rel(a.0, b.0) < 1e-5, "torsion 0X {} vs {}", a.0, b.0);
    assert!(rel(a.1, b.1) < 1e-5, "D2 y 1X {} vs {}", a.1, b.1);
}

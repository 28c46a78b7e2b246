//! AMB force law, its linearization and the static equilibrium of the default rig.

use crate::common::rel;
use rotorsweep::model::amb::AmbLaw;
use rotorsweep::model::assembly::Assembly;
use rotorsweep::model::dof::{index, UY, UZ};
use rotorsweep::model::statics::equilibrium;
use rotorsweep::model::Rotor;

#[test]
fn linearization_reproduces_k_i_and_k_s() {
    // Issue values for the default AMB: k_i ≈ 1393 N/A and k_s ≈ 5.57e6 N/m at zero control
    // current (k_m = μ0 N² A cos α / 4 = 4.354e-5 N m²/A²); central differences of the nonlinear
    // law must give the analytic derivatives 4 k_m i0/s0² and 4 k_m (i0² + i_c0²)/s0³.
    let r = Rotor::default_rig();
    let law = AmbLaw::new(&r.spec.ambs[0]);
    for ic0 in [0.0, 0.632, -0.3] {
        let lin = law.linearize(ic0);
        let (hx, hi) = (1e-9, 1e-6);
        let ks = (law.force(hx, ic0) - law.force(-hx, ic0)) / (2.0 * hx);
        let ki = (law.force(0.0, ic0 + hi) - law.force(0.0, ic0 - hi)) / (2.0 * hi);
        assert!(rel(ks, lin.k_s) < 1e-6, "k_s at i_c0 = {ic0}: {ks} vs {}", lin.k_s);
        assert!(rel(ki, lin.k_i) < 1e-8, "k_i at i_c0 = {ic0}: {ki} vs {}", lin.k_i);
    }
    let lin = law.linearize(0.0);
    assert!((lin.k_i - 1393.0).abs() < 1.0, "k_i = {}", lin.k_i);
    assert!(rel(lin.k_s, 5.57e6) < 1e-3, "k_s = {}", lin.k_s);
    // Closed loop: k_i P − k_s and k_i D (P = 6650 A/m, D = 3 A s/m).
    assert!(rel(lin.k_eff, lin.k_i * 6650.0 - lin.k_s) < 1e-15);
    assert!(rel(lin.c_eff, lin.k_i * 3.0) < 1e-15);
    // PD loop as a spring-damper: the force of the law under i_c = −(P x + D ẋ) for small x, ẋ.
    let (x, v) = (1e-8, 1e-6);
    let f = law.force(x, law.control_current(x, v, 0.0));
    assert!(rel(-f, lin.k_eff * x + lin.c_eff * v) < 1e-5);
}

#[test]
fn static_equilibrium_centres_the_journals_and_carries_the_weight() {
    // With gravity compensation the journals sit at zero and the two AMB forces carry the
    // weight: ΣF = m g, and the moment balance about node 0 holds (Σ F x = Σ w x).
    let r = Rotor::default_rig();
    let a = Assembly::new(&r);
    let st = equilibrium(&r, &a).unwrap();
    for amb in &r.spec.ambs {
        assert!(st.q[index(amb.node, UZ)].abs() < 1e-12, "{} journal z {}", amb.name, st.q[index(amb.node, UZ)]);
        assert!(st.q[index(amb.node, UY)].abs() < 1e-15);
    }
    let w = r.total_mass() * 9.81;
    let total: f64 = st.force_z.iter().sum();
    assert!(rel(total, w) < 1e-9, "{total} vs {w}");
    // The weight of the overhung discs makes MB2 carry about 881 N (issue: "881 N on one bearing").
    assert!((st.force_z[1] - 881.0).abs() < 1.0, "MB2 carries {} N", st.force_z[1]);
    // Static current from the exact law at x = 0: F = k_i i_c0.
    let law = AmbLaw::new(&r.spec.ambs[1]);
    // (The Newton solution leaves the journal at ~1e-15 m, i.e. ~1e-11 relative in force.)
    assert!(rel(law.force(0.0, st.current_z[1]), st.force_z[1]) < 1e-9);
    // k_s grows with the static current: the loaded bearing is softer vertically.
    let (ly, lz) = st.ambs[1];
    assert!(lz.k_eff < ly.k_eff);
}

//! AMB force law, its linearization and the static equilibrium of the default rig and of the free
//! rig (no axial or torsional support: statics on the supported subspace).

use crate::common::rel;
use nalgebra::{DMatrix, DVector};
use rotorsweep::model::amb::AmbLaw;
use rotorsweep::model::assembly::{Assembly, LinearSystem};
use rotorsweep::model::dof::{index, TX, TY, TZ, UX, UY, UZ};
use rotorsweep::model::rigid::{RigidBody, RigidKind};
use rotorsweep::model::statics::equilibrium;
use rotorsweep::model::Rotor;
use rotorsweep::sim::crack::SimCrack;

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

#[test]
fn free_rotor_statics_on_the_supported_subspace() {
    // The free rig (no axial, no torsional support) carries its weight exactly as the supported
    // rig does: the supports act on u_x and θ_x, which gravity does not load and the uncracked
    // rotor does not couple to bending, so every lateral DOF and static current is the same, and
    // the axial and torsional displacements are zero (mass-orthogonal to the rigid-body modes).
    let sup = Rotor::default_rig();
    let free = crate::common::free_rig();
    let (a, b) = (Assembly::new(&sup), Assembly::new(&free));
    let (s, f) = (equilibrium(&sup, &a).unwrap(), equilibrium(&free, &b).unwrap());
    let scale = s.q.amax();
    for node in 0..sup.n_nodes() {
        for dof in [UY, UZ, TY, TZ] {
            let g = index(node, dof);
            assert!((f.q[g] - s.q[g]).abs() <= 1e-12 * scale, "node {node} dof {dof}: {} vs {}", f.q[g], s.q[g]);
        }
        assert!(f.q[index(node, UX)] == 0.0 && f.q[index(node, TX)] == 0.0);
    }
    for i in 0..2 {
        assert!(rel(f.current_z[i], s.current_z[i]) < 1e-12 && rel(f.force_z[i], s.force_z[i]) < 1e-12);
    }
}

#[test]
fn shifted_stiffness_solves_on_the_supported_subspace() {
    // Independent computation of the free rotor's static solution: pin u_x and θ_x at node 0
    // (a particular solution), then remove the rigid-body part, q − R Rᵀ M q. The shifted solve
    // K̃ q = f (`RigidBody::shifted`) must give the same q. The load is the crack-induced one of
    // both cracks frozen open (−ΔK q_s), which loads u_x and θ_x through the crack's
    // bending–axial–torsion coupling, on the cracked stiffness, so the test is not trivial.
    let r = crate::common::free_rig();
    let asm = Assembly::new(&r);
    let st = equilibrium(&r, &asm).unwrap();
    let sys = LinearSystem::new(&r, &asm, r.spec.speed, &st.ambs);
    let rigid = RigidBody::of(&r, &asm.m);
    assert_eq!(rigid.kinds, vec![RigidKind::Axial, RigidKind::Torsional]);
    // K R = 0 and Rᵀ K = 0 to rounding (every stiffness of the model leaves them unstrained).
    let kr = &sys.k * &rigid.shapes;
    let rk = rigid.shapes.transpose() * &sys.k;
    let bound = 1e-13 * sys.k.amax() * rigid.shapes.amax() * 10.0;
    assert!(kr.amax() < bound && rk.amax() < bound, "K R {:e}, Rᵀ K {:e} (bound {bound:e})", kr.amax(), rk.amax());
    let mut k = sys.k.clone();
    let mut load = DVector::<f64>::zeros(r.n_dof());
    for c in 0..r.spec.cracks.len() {
        let sc = SimCrack::new(&r, c);
        let status = sc.status(vec![(-1.0, 1.0)], 0.7).unwrap();
        let qe = nalgebra::SVector::<f64, 12>::from_fn(|i, _| st.q[sc.dofs[i]]);
        let fe = status.delta_k * qe;
        for i in 0..12 {
            load[sc.dofs[i]] -= fe[i];
            for j in 0..12 {
                k[(sc.dofs[i], sc.dofs[j])] += status.delta_k[(i, j)];
            }
        }
    }
    assert!(rigid.load_components(&load).amax() < 1e-12 * load.amax(), "the crack load is self-equilibrated");
    let shifted = rigid.shifted(&k, &asm.m).lu().solve(&load).unwrap();
    let pinned_dofs = [index(0, UX), index(0, TX)];
    let keep: Vec<usize> = (0..r.n_dof()).filter(|i| !pinned_dofs.contains(i)).collect();
    let kp = DMatrix::from_fn(keep.len(), keep.len(), |i, j| k[(keep[i], keep[j])]);
    let fp = DVector::from_fn(keep.len(), |i, _| load[keep[i]]);
    let xp = kp.lu().solve(&fp).unwrap();
    let mut pinned = DVector::zeros(r.n_dof());
    for (i, &g) in keep.iter().enumerate() {
        pinned[g] = xp[i];
    }
    let pinned = rigid.project_out(&pinned, &asm.m);
    for dof in 0..6 {
        let idx: Vec<usize> = (0..r.n_nodes()).map(|n| index(n, dof)).collect();
        let scale = idx.iter().map(|&g| pinned[g].abs()).fold(0.0, f64::max);
        assert!(scale > 0.0, "dof kind {dof} is loaded");
        let err = idx.iter().map(|&g| (shifted[g] - pinned[g]).abs()).fold(0.0, f64::max);
        assert!(err <= 1e-8 * scale, "dof kind {dof}: {err:e} of {scale:e}");
    }
    assert!((rigid.shapes.transpose() * (&asm.m * &shifted)).amax() < 1e-12 * shifted.amax() * rigid.shapes.amax() * r.total_mass());
}

#[test]
fn a_support_softer_than_the_minimum_is_refused_and_none_is_free() {
    // 0 (or no entry) means free; 0 < k < 1 N/m (or N·m/rad) would leave a near-singular
    // direction that is neither supported nor exactly free.
    for field in ["axial_supports", "torsional_supports"] {
        let mut s = Rotor::default_rig().spec;
        let list = if field == "axial_supports" { &mut s.axial_supports } else { &mut s.torsional_supports };
        list[0].stiffness = 0.5;
        let r = Rotor::new(s.clone()).unwrap();
        let err = equilibrium(&r, &Assembly::new(&r)).unwrap_err().to_string();
        assert!(err.contains(field) && err.contains("free"), "{err}");
        let list = if field == "axial_supports" { &mut s.axial_supports } else { &mut s.torsional_supports };
        list[0].stiffness = 0.0;
        let r = Rotor::new(s).unwrap();
        assert!(equilibrium(&r, &Assembly::new(&r)).is_ok(), "{field} 0: free");
    }
}

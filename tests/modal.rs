//! Modal analysis against closed-form answers (54-element models throughout).

use crate::common::{constrain, negative_pivots, rel, rotor, uniform_shaft};
use rotorsweep::modal::{damped_modes, undamped_modes, undamped_modes_constrained, ModeKind};
use rotorsweep::model::assembly::{Assembly, LinearSystem};
use rotorsweep::model::dof::{index, TX, UX, UY, UZ};
use rotorsweep::model::rigid::RigidKind;
use rotorsweep::model::{DiscSpec, LinearBearingSpec, Rotor, SupportSpec};
use std::f64::consts::PI;

const E: f64 = 2.1e11;
const RHO: f64 = 7850.0;

/// sqrt(EI/(ρA)) / L² for a solid circular shaft.
fn bending_scale(d: f64, l: f64) -> f64 {
    let (a, i) = (PI * d * d / 4.0, PI * d.powi(4) / 64.0);
    (E * i / (RHO * a)).sqrt() / (l * l)
}

fn lateral_y(modes: &[rotorsweep::modal::UndampedMode]) -> Vec<f64> {
    modes.iter().filter(|m| m.kind == ModeKind::LateralY && m.omega > 0.0).map(|m| m.omega).collect()
}

#[test]
fn free_free_beam_bending() {
    // Blevins, "Formulas for Natural Frequency and Mode Shape" (1979), table 8-1: free–free
    // Euler–Bernoulli beam, ω_n = (β_n L)² sqrt(EI/(ρA L⁴)), β_n L = 4.73004074, 7.85320462,
    // 10.9956078, 14.1371655. The beam is slender (L/D = 400) so that the rotary inertia the FE
    // model carries shifts the 4th mode by < 0.01 % ((β r_g)² ≈ 8e-5).
    let (l, d) = (2.0, 0.005);
    let r = rotor(uniform_shaft(54, l, d, RHO));
    let a = Assembly::new(&r);
    let modes = undamped_modes(&a.m, &a.k_sh, 20).unwrap();
    let got = lateral_y(&modes);
    for (n, bl) in [4.730_040_74, 7.853_204_62, 10.995_607_8, 14.137_165_5].iter().enumerate() {
        let want = bl * bl * bending_scale(d, l);
        assert!(rel(got[n], want) < 1e-3, "mode {}: {} vs {want} ({:.2e})", n + 1, got[n], rel(got[n], want));
    }
}

#[test]
fn pinned_pinned_beam_bending_and_eigenvalue_accuracy() {
    // ω_n = (nπ)² sqrt(EI/(ρA L⁴)) (Blevins table 8-1, pinned–pinned). Pins: u_y = u_z = 0 at
    // both ends, axial and torsion held at node 0.
    let (l, d) = (2.0, 0.005);
    let r = rotor(uniform_shaft(54, l, d, RHO));
    let a = Assembly::new(&r);
    let fixed = [index(0, UY), index(0, UZ), index(54, UY), index(54, UZ), index(0, UX), index(0, TX)];
    let modes = undamped_modes_constrained(&a.m, &a.k_sh, &fixed, 20).unwrap();
    let got = lateral_y(&modes);
    let (m, _) = constrain(&a.m, &fixed);
    let (k, _) = constrain(&a.k_sh, &fixed);
    for n in 1..=4 {
        let want = (n as f64 * PI).powi(2) * bending_scale(d, l);
        assert!(rel(got[n - 1], want) < 1e-3, "mode {n}: {} vs {want}", got[n - 1]);
    }
    // Accuracy of the eigen-solution itself (not of the FE model), by an independent Sturm count:
    // the number of eigenvalues of (K, M) below σ is the number of negative pivots of K − σM.
    // Each reported ω² must lie within 1e-10 relative of a true eigenvalue (the y and z planes
    // are degenerate, so the count jumps by 2).
    for (n, w) in got.iter().take(4).enumerate() {
        let lam = w * w;
        let below = negative_pivots(&(&k - &m * (lam * (1.0 - 1e-10))));
        let above = negative_pivots(&(&k - &m * (lam * (1.0 + 1e-10))));
        assert_eq!(above - below, 2, "mode {}: Sturm count {below} -> {above}", n + 1);
    }
}

#[test]
fn axial_and_torsional_rods_fixed_free() {
    // Fixed–free rod: ω_n = (2n − 1)π/(2L) sqrt(E/ρ) axially, sqrt(G/ρ) in torsion
    // (Blevins table 8-16 / 8-19). Node 0 fixed in every direction.
    let (l, d) = (1.08, 0.05);
    let r = rotor(uniform_shaft(54, l, d, RHO));
    let a = Assembly::new(&r);
    let fixed: Vec<usize> = (0..6).map(|j| index(0, j)).collect();
    let g = E / 2.6;
    let modes = undamped_modes_constrained(&a.m, &a.k_sh, &fixed, 60).unwrap();
    let pick = |kind: ModeKind| -> Vec<f64> { modes.iter().filter(|md| md.kind == kind).map(|md| md.omega).collect() };
    let ax = pick(ModeKind::Axial);
    let to = pick(ModeKind::Torsional);
    for n in 1..=3 {
        let f = (2 * n - 1) as f64 * PI / (2.0 * l);
        assert!(rel(ax[n - 1], f * (E / RHO).sqrt()) < 1e-3, "axial {n}: {}", ax[n - 1]);
        assert!(rel(to[n - 1], f * (g / RHO).sqrt()) < 1e-3, "torsion {n}: {}", to[n - 1]);
    }
}

/// A rigid disc at mid-span of a (nearly) massless shaft on two stiff linear bearings.
fn disc_rotor(k_b: f64) -> Rotor {
    let mut s = uniform_shaft(54, 1.0, 0.05, 1e-3);
    s.discs.push(DiscSpec {
        name: "disc".into(),
        node: 27,
        mass: 20.0,
        polar_inertia: 0.5,
        diametral_inertia: 0.25,
        eccentricity: 0.0,
        eccentricity_angle: 0.0,
    });
    for node in [0, 54] {
        s.linear_bearings.push(LinearBearingSpec { node, k_yy: k_b, k_zz: k_b, c_yy: 0.0, c_zz: 0.0 });
    }
    s.axial_supports.push(SupportSpec { node: 0, stiffness: 1e8, damping: 0.0 });
    s.torsional_supports.push(SupportSpec { node: 0, stiffness: 1e6, damping: 0.0 });
    rotor(s)
}

#[test]
fn gyroscopic_disc_on_massless_shaft() {
    // Closed form (e.g. Genta, "Dynamics of Rotating Systems" §4.4; Friswell et al.,
    // "Dynamics of Rotating Machines" §3.6): a disc at mid-span decouples translation from tilt.
    // Translation ω_t = sqrt(k_tt/m) for any speed; tilt I_d ω² ∓ I_p Ω ω − k_rr = 0, so
    // ω_f,b = (±I_p Ω + sqrt(I_p² Ω² + 4 I_d k_rr)) / (2 I_d). Static flexibilities at mid-span
    // of a simply supported Euler–Bernoulli shaft on springs k_b: L³/(48EI) + 1/(2k_b) for a force,
    // L/(12EI) + 2/(L² k_b) for a moment (Hermite elements are exact at nodes for nodal loads).
    // The shaft's own mass (ρ = 1e-3 kg/m³, 2e-6 kg) perturbs the result by ~1e-7.
    let k_b = 1e9;
    let r = disc_rotor(k_b);
    let a = Assembly::new(&r);
    let (l, ei): (f64, f64) = (1.0, E * PI * 0.05f64.powi(4) / 64.0);
    let k_tt = 1.0 / (l.powi(3) / (48.0 * ei) + 1.0 / (2.0 * k_b));
    let k_rr = 1.0 / (l / (12.0 * ei) + 2.0 / (l * l * k_b));
    let (m, ip, id): (f64, f64, f64) = (20.0, 0.5, 0.25);
    for omega in [0.0, 500.0, 1500.0, 4000.0] {
        let sys = LinearSystem::new(&r, &a, omega, &vec![]);
        // Torsional and axial modes of the supports are in the list too: keep the lateral ones.
        let modes: Vec<_> = damped_modes(&sys, 8).unwrap().into_iter().filter(|m| m.kind.is_lateral()).collect();
        let disc = (ip * ip * omega * omega + 4.0 * id * k_rr).sqrt();
        let wf = (ip * omega + disc) / (2.0 * id);
        let wb = (-ip * omega + disc) / (2.0 * id);
        let wt = (k_tt / m).sqrt();
        let got: Vec<f64> = modes.iter().map(|md| md.eigenvalue.im).collect();
        let nearest = |w: f64| modes.iter().min_by(|a, b| (a.eigenvalue.im - w).abs().total_cmp(&(b.eigenvalue.im - w).abs())).unwrap();
        let near_t = modes.iter().filter(|md| rel(md.eigenvalue.im, wt) < 1e-6).count();
        assert_eq!(near_t, 2, "two translational modes at {wt} for Ω = {omega}: {got:?}");
        let (b, f) = (nearest(wb), nearest(wf));
        assert!(rel(b.eigenvalue.im, wb) < 1e-6, "backward at {omega}: {} vs {wb}", b.eigenvalue.im);
        assert!(rel(f.eigenvalue.im, wf) < 1e-6, "forward at {omega}: {} vs {wf}", f.eigenvalue.im);
        if omega > 0.0 {
            assert_eq!(b.kind, ModeKind::BackwardWhirl, "at {omega}");
            assert_eq!(f.kind, ModeKind::ForwardWhirl, "at {omega}");
        }
        for md in &modes {
            assert!(md.damping_ratio.abs() < 1e-9, "undamped system: ζ = {}", md.damping_ratio);
        }
    }
}

#[test]
fn internal_damping_destabilizes_forward_whirl_above_the_critical_speed() {
    // Classical result (Kimball 1924; Genta §4.9): with rotating (material) damping only, the
    // forward whirl of a Jeffcott-like rotor is stable below and unstable above its critical
    // speed ω_cr = ω_t. Here ω_t = sqrt(k_tt/m); the sign of Re λ must change across it.
    let r = {
        let mut s = disc_rotor(1e9).spec.clone();
        s.material.material_damping = 1e-4;
        s.discs[0].polar_inertia = 0.0; // no gyroscopic stiffening of the tilt
        rotor(s)
    };
    let a = Assembly::new(&r);
    let wt = {
        let sys = LinearSystem::new(&r, &a, 0.0, &vec![]);
        damped_modes(&sys, 1).unwrap()[0].natural_frequency_hz * 2.0 * PI
    };
    let growth = |omega: f64| {
        let sys = LinearSystem::new(&r, &a, omega, &vec![]);
        let modes = damped_modes(&sys, 2).unwrap();
        modes.iter().find(|m| m.kind == ModeKind::ForwardWhirl).map(|m| m.eigenvalue.re).expect("forward mode")
    };
    assert!(growth(0.9 * wt) < 0.0, "stable below ω_cr");
    assert!(growth(1.1 * wt) > 0.0, "unstable above ω_cr");
}

#[test]
fn default_rig_first_lateral_critical_is_above_twice_the_speed() {
    // The seed paper runs at 18.1 rad/s, "more than twice lower than the first bending critical".
    let r = Rotor::default_rig();
    let rep = rotorsweep::modal::analyze(&r, r.spec.speed, 10, None).unwrap();
    let first = rep.critical_speeds.first().expect("a critical speed");
    assert!(first.speed_rad_s > 2.0 * 18.1, "first critical {} rad/s", first.speed_rad_s);
    // Axial rigid mode: sqrt(k_x / m_total); torsional: sqrt(k_t / J_total) (rigid rotor on soft
    // supports: the shaft is 1e4 times stiffer than the supports, so within 1e-4).
    let ax = rep.undamped.iter().find(|m| m.kind == ModeKind::Axial).unwrap().omega;
    assert!(rel(ax, (1e5 / r.total_mass()).sqrt()) < 1e-4, "axial {ax}");
    // The bearing carrying weight is softer vertically (k_s grows with i_c0): its planar z mode is
    // the lowest lateral one.
    let lat: Vec<_> = rep.undamped.iter().filter(|m| m.kind.is_lateral()).collect();
    assert_eq!(lat[0].kind, ModeKind::LateralZ);
    assert!(lat[0].frequency_hz < lat[1].frequency_hz);
}

#[test]
fn free_free_rod_on_lateral_bearings_has_rigid_body_modes_and_the_analytic_elastic_ones() {
    // A rotor with no axial or torsional support (ROSS's default): axially and in torsion a
    // free–free rod, ω_n = nπ/L sqrt(E/ρ) and nπ/L sqrt(G/ρ) (Blevins table 8-16 / 8-19), plus
    // one rigid-body mode each at exactly 0, reported as such; the damped list (no damping here:
    // λ = ±iω) has the elastic ones and no spurious near-zero pair.
    let (l, d) = (1.08, 0.05);
    let mut s = uniform_shaft(54, l, d, RHO);
    for node in [0, 54] {
        s.linear_bearings.push(LinearBearingSpec { node, k_yy: 1e7, k_zz: 1e7, c_yy: 0.0, c_zz: 0.0 });
    }
    let r = rotor(s);
    let rep = rotorsweep::modal::analyze(&r, 100.0, 60, None).unwrap();
    assert_eq!(rep.rigid_body_modes, vec![RigidKind::Axial, RigidKind::Torsional]);
    let rigid: Vec<_> = rep.undamped.iter().filter(|m| m.rigid_body).collect();
    assert_eq!(rigid.iter().map(|m| m.kind).collect::<Vec<_>>(), vec![ModeKind::Axial, ModeKind::Torsional]);
    assert!(rigid.iter().all(|m| m.omega == 0.0));
    let g = E / 2.6;
    let pick = |kind: ModeKind| -> Vec<f64> { rep.undamped.iter().filter(|m| m.kind == kind && !m.rigid_body).map(|m| m.omega).collect() };
    let damped = |kind: ModeKind| -> Vec<f64> { rep.damped.iter().filter(|m| m.kind == kind).map(|m| m.eigenvalue.im).collect() };
    let (ax, to) = (pick(ModeKind::Axial), pick(ModeKind::Torsional));
    let (dax, dto) = (damped(ModeKind::Axial), damped(ModeKind::Torsional));
    for n in 1..=3 {
        // Linear rod elements with consistent mass overestimate ω by (k h)²/24 (k = nπ/L, h the
        // element length; e.g. Cook et al., "Concepts and Applications of FEA", §11.4): the
        // expected value carries that known discretization error, so the check is 1e-4.
        let f = n as f64 * PI / l;
        let fe = 1.0 + (f * l / 54.0).powi(2) / 24.0;
        assert!(rel(ax[n - 1], fe * f * (E / RHO).sqrt()) < 1e-4, "axial {n}: {}", ax[n - 1]);
        assert!(rel(to[n - 1], fe * f * (g / RHO).sqrt()) < 1e-4, "torsion {n}: {}", to[n - 1]);
        // Axial and torsional motion have no damping or gyroscopic coupling here: the damped
        // eigenvalues are the undamped ones.
        assert!(rel(dax[n - 1], ax[n - 1]) < 1e-9 && rel(dto[n - 1], to[n - 1]) < 1e-9, "damped {n}");
    }
    // Nothing below the first elastic mode in the damped list (the rigid pairs are deflated).
    let first = rep.undamped.iter().find(|m| !m.rigid_body).unwrap().omega;
    assert!(rep.damped.iter().all(|m| m.eigenvalue.im > 0.9 * first), "{:?}", rep.damped.first());
    // No damping anywhere: every damped mode has ζ = 0 to rounding.
    assert!(rep.damped.iter().all(|m| m.damping_ratio.abs() < 1e-9), "{:?}", rep.stability);
}

#[test]
fn free_rig_keeps_the_supported_rigs_lateral_modes_and_operating_point() {
    // Independent computation: the supports act on u_x and θ_x only, which the uncracked rotor
    // does not couple to bending, so the free rig's lateral modes (undamped, and damped at speed
    // with gyroscopics, ω K_C and the AMBs) and its AMB operating point are the supported rig's.
    let sup = rotorsweep::modal::analyze(&Rotor::default_rig(), 18.1, 12, None).unwrap();
    let free = rotorsweep::modal::analyze(&crate::common::free_rig(), 18.1, 14, None).unwrap();
    assert!(sup.rigid_body_modes.is_empty());
    assert_eq!(free.rigid_body_modes, vec![RigidKind::Axial, RigidKind::Torsional]);
    assert_eq!(free.undamped.iter().take(2).filter(|m| m.rigid_body && m.omega == 0.0).count(), 2);
    let lat_u = |r: &rotorsweep::modal::ModalReport| -> Vec<f64> {
        r.undamped.iter().filter(|m| m.kind.is_lateral()).take(6).map(|m| m.omega).collect()
    };
    let lat_d = |r: &rotorsweep::modal::ModalReport| -> Vec<f64> {
        r.damped.iter().filter(|m| m.kind.is_lateral()).take(6).map(|m| m.eigenvalue.norm()).collect()
    };
    for (a, b) in lat_u(&sup).iter().zip(lat_u(&free)).chain(lat_d(&sup).iter().zip(lat_d(&free))) {
        assert!(rel(b, *a) < 1e-9, "lateral mode {b} vs supported {a}");
    }
    for (a, b) in sup.ambs.iter().zip(&free.ambs) {
        assert!(rel(b.current_z_a, a.current_z_a) < 1e-12 && rel(b.k_eff_z, a.k_eff_z) < 1e-12, "{}", a.name);
    }
    // The supported rig's lowest damped modes are its support modes (0.22 Hz torsion, 5.4 Hz
    // axial); the free rig has no damped mode below its first lateral one (23.7 Hz).
    assert!(sup.damped[0].frequency_hz < 1.0);
    assert!(free.damped.iter().all(|m| m.frequency_hz > 20.0), "{:?}", free.damped[0]);
    assert!(free.stability.stable && free.critical_speeds.len() == sup.critical_speeds.len());
    for (a, b) in sup.critical_speeds.iter().zip(&free.critical_speeds) {
        assert!(rel(b.speed_rad_s, a.speed_rad_s) < 1e-9);
    }
}

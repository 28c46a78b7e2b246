//! Element and assembly structure, mass properties of the default rig, model validation.

use crate::common::{rel, rotor, uniform_shaft};
use rotorsweep::model::assembly::Assembly;
use rotorsweep::model::dof::{index, TX, TY, TZ, UX, UY, UZ};
use rotorsweep::model::element::{self, ElementData};
use rotorsweep::model::{Rotor, DEFAULT_RIG_JSON};
use rotorsweep::Error;
use std::f64::consts::PI;

fn data() -> ElementData {
    ElementData { length: 0.02, diameter: 0.0951, e: 2.1e11, g: 2.1e11 / 2.6, rho: 7850.0 }
}

#[test]
fn element_stiffness_is_the_textbook_beam() {
    // Przemieniecki, "Theory of Matrix Structural Analysis" (1968), §5.4: 12EI/L³, 6EI/L², 4EI/L,
    // 2EI/L, EA/L, GJ/L; signs from θ_z = +v', θ_y = −w'.
    let d = data();
    let k = element::stiffness(&d);
    let (l, ei, ea, gj) = (d.length, d.e * d.inertia(), d.e * d.area(), d.g * d.polar());
    let cases = [
        ((UY, UY), 12.0 * ei / l.powi(3)),
        ((UZ, UZ), 12.0 * ei / l.powi(3)),
        ((UY, TZ), 6.0 * ei / l.powi(2)),
        ((UZ, TY), -6.0 * ei / l.powi(2)),
        ((TZ, TZ), 4.0 * ei / l),
        ((TY, TY), 4.0 * ei / l),
        ((TZ, 6 + TZ), 2.0 * ei / l),
        ((UY, 6 + UY), -12.0 * ei / l.powi(3)),
        ((UY, 6 + TZ), 6.0 * ei / l.powi(2)),
        ((UX, UX), ea / l),
        ((UX, 6 + UX), -ea / l),
        ((TX, TX), gj / l),
    ];
    for ((i, j), want) in cases {
        assert!(rel(k[(i, j)], want) < 1e-12, "K[{i},{j}] = {} want {want}", k[(i, j)]);
    }
    // Consistent mass, translational part: 156 ρAL/420 on the diagonal (Przemieniecki §11.4)
    // plus the rotary-inertia term 6ρI/(5L).
    let m = element::mass(&d);
    let want = 156.0 * d.rho * d.area() * l / 420.0 + 6.0 * d.rho * d.inertia() / (5.0 * l);
    assert!(rel(m[(UY, UY)], want) < 1e-12);
    assert!(rel(m[(UX, UX)], d.rho * d.area() * l / 3.0) < 1e-12);
}

#[test]
fn global_matrices_have_the_right_symmetry() {
    let r = Rotor::default_rig();
    let a = Assembly::new(&r);
    let sym = |m: &nalgebra::DMatrix<f64>, sign: f64| {
        let d = m - m.transpose() * sign;
        d.amax() / m.amax()
    };
    assert!(sym(&a.m, 1.0) < 1e-14, "M symmetric");
    assert!(sym(&a.k_sh, 1.0) < 1e-14, "K symmetric");
    assert!(sym(&a.g, -1.0) < 1e-14, "G skew-symmetric");
    assert!(sym(&a.k_c, -1.0) < 1e-14, "K_C skew-symmetric");
    assert!(a.g.amax() > 0.0 && a.k_c.amax() > 0.0);
}

#[test]
fn free_free_shaft_has_six_rigid_body_modes() {
    // Three translations and three rotations of a free body: K r = 0 for each, and the
    // eigen-solver finds exactly six zero frequencies, the seventh being the first bending mode.
    let r = rotor(uniform_shaft(54, 1.08, 0.05, 7850.0));
    let a = Assembly::new(&r);
    let n = r.n_nodes();
    let mut rigid = Vec::new();
    for local in [UY, UZ, UX, TX] {
        rigid.push(nalgebra::DVector::from_fn(6 * n, |i, _| if i % 6 == local { 1.0 } else { 0.0 }));
    }
    // Rotation about z: u_y = x, θ_z = 1; about y: u_z = −x, θ_y = 1.
    rigid.push(nalgebra::DVector::from_fn(6 * n, |i, _| match i % 6 {
        UY => r.node_x[i / 6],
        TZ => 1.0,
        _ => 0.0,
    }));
    rigid.push(nalgebra::DVector::from_fn(6 * n, |i, _| match i % 6 {
        UZ => -r.node_x[i / 6],
        TY => 1.0,
        _ => 0.0,
    }));
    for (i, v) in rigid.iter().enumerate() {
        let res = (&a.k_sh * v).amax() / (a.k_sh.amax() * v.amax());
        assert!(res < 1e-13, "rigid mode {i}: |K r| = {res}");
    }
    let modes = rotorsweep::modal::undamped_modes(&a.m, &a.k_sh, 8).unwrap();
    let zero = modes.iter().filter(|m| m.omega == 0.0).count();
    assert_eq!(zero, 6, "six rigid-body modes: {:?}", modes.iter().map(|m| m.omega).collect::<Vec<_>>());
    assert!(modes[6].omega > 10.0);
}

#[test]
fn default_rig_mass_and_inertias_are_analytic() {
    // Analytic: shaft Σ ρ π D²/4 L + discs; polar Σ ρ π D⁴/32 L + Σ I_p; diametral about node 0
    // Σ [ρA (x₂³ − x₁³)/3 + ρ I L] + Σ (m x² + I_d).
    let r = Rotor::default_rig();
    let a = Assembly::new(&r);
    let rho = 7850.0;
    let (mut mass, mut polar, mut diam) = (0.0, 0.0, 0.0);
    for e in 0..r.n_elements() {
        let (d, l, x1, x2) = (r.element_diameter[e], r.element_length[e], r.node_x[e], r.node_x[e + 1]);
        let area = PI * d * d / 4.0;
        let i = PI * d.powi(4) / 64.0;
        mass += rho * area * l;
        polar += rho * 2.0 * i * l;
        diam += rho * area * (x2.powi(3) - x1.powi(3)) / 3.0 + rho * i * l;
    }
    for d in &r.spec.discs {
        mass += d.mass;
        polar += d.polar_inertia;
        diam += d.mass * r.node_x[d.node].powi(2) + d.diametral_inertia;
    }
    let n = r.n_nodes();
    let unit = |f: &dyn Fn(usize) -> f64| nalgebra::DVector::from_fn(6 * n, |i, _| f(i));
    let ty = unit(&|i| if i % 6 == UY { 1.0 } else { 0.0 });
    let tx = unit(&|i| if i % 6 == TX { 1.0 } else { 0.0 });
    let rz = unit(&|i| match i % 6 {
        UY => r.node_x[i / 6],
        TZ => 1.0,
        _ => 0.0,
    });
    assert!(rel(ty.dot(&(&a.m * &ty)), mass) < 1e-12);
    assert!(rel(r.total_mass(), mass) < 1e-12);
    assert!(rel(tx.dot(&(&a.m * &tx)), polar) < 1e-12);
    assert!(rel(rz.dot(&(&a.m * &rz)), diam) < 1e-12);
    // Weight: the gravity vector sums to −m g.
    let fz: f64 = (0..n).map(|k| a.f_gravity[index(k, UZ)]).sum();
    assert!(rel(-fz, mass * 9.81) < 1e-12);
    // Sanity of the geometry: 54 elements, 1.08 m, 17.6 mm cracks at 20 % and 18.5 % of D.
    assert_eq!(r.n_elements(), 54);
    assert!(rel(r.node_x[54], 1.08) < 1e-12);
    assert!((0.0176 / r.element_diameter[41] - 0.2).abs() < 1e-3);
    assert!((0.0176 / r.element_diameter[18] - 0.185).abs() < 1e-3);
}

fn expect_invalid(json: &str, field: &str) {
    match Rotor::from_json(json, "test") {
        Err(Error::Invalid { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected invalid `{field}`, got {other:?}"),
    }
}

fn edit(f: impl Fn(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(DEFAULT_RIG_JSON).unwrap();
    f(&mut v);
    v.to_string()
}

#[test]
fn invalid_models_name_the_field() {
    expect_invalid(&edit(|v| v["cracks"][0]["depth"] = 0.05.into()), "cracks[0].depth");
    expect_invalid(&edit(|v| v["shaft"][1]["element_length"] = (-0.02).into()), "shaft[1].element_length");
    expect_invalid(&edit(|v| v["discs"][1]["node"] = 55.into()), "discs[1].node");
    expect_invalid(&edit(|v| v["ambs"][0]["p_gain"] = 100.0.into()), "ambs[0].p_gain");
    expect_invalid(&edit(|v| v["ambs"][1]["backup_clearance"] = 6e-4.into()), "ambs[1].backup_clearance");
    expect_invalid(&edit(|v| v["cracks"][1]["element"] = 0.into()), "cracks[1].element");
    expect_invalid(&edit(|v| v["cracks"][1]["position"] = 0.03.into()), "cracks[1].position");
    expect_invalid(&edit(|v| v["material"]["poisson_ratio"] = 0.5.into()), "material.poisson_ratio");
    // Unknown fields are rejected by the parser, with the field's name in the message.
    match Rotor::from_json(&edit(|v| v["material"]["youngs_modulis"] = 1.0.into()), "test") {
        Err(Error::Parse { message, .. }) => assert!(message.contains("youngs_modulis"), "{message}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

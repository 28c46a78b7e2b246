//! Crack mechanics against the oracles of `crack-mechanics.md` (computed there with
//! Gauss–Legendre quadrature converged to < 1e-10) and structural identities.

use crate::common::{constrain, rel};
use rotorsweep::crack::breathing::cycle;
use rotorsweep::crack::closure::{open_intervals, rotating_moment};
use rotorsweep::crack::element::{to_fixed, CrackedElement};
use rotorsweep::crack::flexibility::{q, Mat6};
use rotorsweep::crack::table::{unit_section, CrackTable, DepthTables};
use rotorsweep::crack::tada::{f1, f2, f_ii, f_iii};
use rotorsweep::crack::{CrackConstants, CrackSection};
use rotorsweep::model::dof::{index, TX, UX, UY, UZ};
use rotorsweep::model::element::{self, ElementData};

const NU: f64 = 0.3;

fn section(depth_ratio: f64, radius: f64, kappa: f64) -> CrackSection {
    CrackSection { radius, depth: 2.0 * radius * depth_ratio, e: 2.1e11, nu: NU, constants: CrackConstants { kappa, ..Default::default() } }
}

#[test]
#[allow(clippy::approx_constant)] // F_III(0.5) = sqrt(4/π) happens to equal 2/sqrt(π).
fn tada_functions_match_the_table() {
    // Reference §2 oracle table (5 decimals).
    let rows = [
        (0.00, 1.12200, 1.12200, 1.12200, 1.00000),
        (0.05, 1.14728, 1.07092, 1.12261, 1.00103),
        (0.10, 1.19570, 1.04083, 1.12464, 1.00414),
        (0.20, 1.36666, 1.03549, 1.13440, 1.01698),
        (0.30, 1.65511, 1.09781, 1.15484, 1.03983),
        (0.40, 2.10796, 1.23447, 1.19123, 1.07533),
        (0.50, 2.82658, 1.47523, 1.25193, 1.12838),
    ];
    for (s, a, b, c, d) in rows {
        for (got, want, name) in [(f1(s), a, "F1"), (f2(s), b, "F2"), (f_ii(s), c, "FII"), (f_iii(s), d, "FIII")] {
            assert!((got - want).abs() < 6e-6, "{name}({s}) = {got}, table {want}");
        }
    }
}

#[test]
fn fully_open_dimensionless_integrals() {
    // Reference §4.1 table: a/D, I55, I44, I33, I35, I_II, I_III, I26, T_II, T_III, H34/H45/H16 half.
    #[rustfmt::skip]
    let rows: [[f64; 13]; 10] = [
        [0.05, 0.0277722, 0.000851701, 0.00193321, 0.00732623, 0.00189168, 0.00150325, 0.00296419, 0.000209487, 0.00584654, 0.0005309, 0.00199956, 0.000260551],
        [0.10, 0.144614, 0.00949909, 0.0112425, 0.0402958, 0.0105972, 0.00843053, 0.0163942, 0.00227171, 0.0319157, 0.00427825, 0.0151367, 0.00203327],
        [0.15, 0.372215, 0.0392339, 0.0324029, 0.109656, 0.0289463, 0.0230677, 0.0442533, 0.00899806, 0.0851064, 0.0147693, 0.0489723, 0.00669631],
        [0.20, 0.72488, 0.109043, 0.0708503, 0.225987, 0.0589709, 0.0471005, 0.0891747, 0.0236003, 0.169576, 0.0364327, 0.11295, 0.0154989],
        [0.25, 1.22153, 0.24646, 0.134412, 0.403365, 0.102398, 0.0820023, 0.15329, 0.0494039, 0.288507, 0.0755096, 0.218347, 0.0295887],
        [0.30, 1.8922, 0.494023, 0.23508, 0.662476, 0.160881, 0.129208, 0.238599, 0.0897375, 0.44488, 0.141554, 0.380798, 0.0500541],
        [0.35, 2.78458, 0.922085, 0.391878, 1.03488, 0.236192, 0.19025, 0.347236, 0.147959, 0.641999, 0.250096, 0.624052, 0.0779894],
        [0.40, 3.97355, 1.65513, 0.636024, 1.57001, 0.330455, 0.266911, 0.481748, 0.227656, 0.883961, 0.427756, 0.986332, 0.114604],
        [0.45, 5.57764, 2.93131, 1.02106, 2.34788, 0.44648, 0.361436, 0.645418, 0.333144, 1.17618, 0.723117, 1.53241, 0.161413],
        [0.50, 7.79039, 5.26635, 1.64573, 3.50479, 0.588365, 0.476908, 0.842766, 0.470692, 1.52611, 1.2343, 2.37997, 0.220637],
    ];
    // 5 significant digits (the table prints 6; its last digit is rounded).
    let tol = 2e-5;
    for r in rows {
        let sec = section(r[0], 0.01, 1.0);
        let m = sec.mode3();
        let c = sec.dimensionless(&sec.flexibility_open());
        let b = sec.half_width();
        let half = sec.dimensionless(&sec.flexibility_interval(0.0, b));
        let checks = [
            (c[(q::MXI, q::MXI)], r[1], "I55"),
            (c[(q::META, q::META)], r[2], "I44"),
            (c[(q::FZ, q::FZ)], r[3], "I33"),
            (c[(q::FZ, q::MXI)], r[4], "I35"),
            (c[(q::FETA, q::FETA)], r[5], "I_II"),
            (c[(q::FXI, q::FXI)] / m, r[6], "I_III"),
            (-c[(q::FXI, q::MZ)] / m, r[7], "I26"),
            (c[(q::MZ, q::MZ)], r[8] + m * r[9], "T_II + m T_III"),
            (-half[(q::FZ, q::META)], r[10], "H34 half (open x > 0)"),
            (-half[(q::MXI, q::META)], r[11], "H45 half"),
            (half[(q::FETA, q::MZ)], r[12], "H16 half"),
            (half[(q::MXI, q::MXI)], 0.5 * r[1], "I55 half"),
        ];
        for (got, want, name) in checks {
            assert!(rel(got, want) < tol, "a/D = {}: {name} = {got}, table {want} ({:.1e})", r[0], rel(got, want));
        }
        // Odd entries vanish for the symmetric (fully open) region; cross-mode entries always.
        for (i, j) in [(q::FZ, q::META), (q::MXI, q::META), (q::FETA, q::MZ), (q::FXI, q::FETA), (q::FXI, q::FZ), (q::FETA, q::MXI)] {
            assert!(c[(i, j)].abs() < 1e-12 * c[(q::MXI, q::MXI)], "a/D = {}: c[{i},{j}] = {}", r[0], c[(i, j)]);
        }
    }
}

#[test]
fn si_units_oracle() {
    // Reference §4.2: E = 2.1e11, ν = 0.3, R = 0.01 m, a/D = 0.3, fully open, κ = 1, m = 1 + ν.
    let c = section(0.3, 0.01, 1.0).flexibility_open();
    let want = [
        ((q::FXI, q::FXI), 7.27872e-11),
        ((q::FETA, q::FETA), 6.97151e-11),
        ((q::FZ, q::FZ), 1.01868e-10),
        ((q::MXI, q::MXI), 8.19955e-06),
        ((q::META, q::META), 2.14076e-06),
        ((q::MZ, q::MZ), 2.89502e-06),
        ((q::FZ, q::MXI), 2.87073e-08),
        ((q::FXI, q::MZ), -1.34411e-08),
    ];
    for ((i, j), w) in want {
        assert!(rel(c[(i, j)], w) < 1e-5, "c[{i},{j}] = {:e}, oracle {w:e}", c[(i, j)]);
        assert_eq!(c[(i, j)], c[(j, i)], "symmetric");
    }
    let nonzero: Vec<(usize, usize)> = want.iter().map(|p| p.0).collect();
    for i in 0..6 {
        for j in 0..6 {
            if !nonzero.contains(&(i, j)) && !nonzero.contains(&(j, i)) {
                assert!(c[(i, j)].abs() < 1e-21, "c[{i},{j}] = {:e}", c[(i, j)]);
            }
        }
    }
}

fn data(l: f64, d: f64) -> ElementData {
    ElementData { length: l, diameter: d, e: 2.1e11, g: 2.1e11 / (2.0 * (1.0 + NU)), rho: 7850.0 }
}

#[test]
fn short_element_rotational_stiffness_ratios() {
    // Reference §5.1: l = D, pure end moment, k/k0 = 1/(1 + (π/8)(1 − ν²) I).
    let rows = [(0.1, 0.9509, 0.9966), (0.2, 0.7943, 0.9625), (0.3, 0.5966, 0.8499), (0.4, 0.4132, 0.6283), (0.5, 0.2643, 0.3470)];
    for (ad, k_open, k_edge) in rows {
        let sec = section(ad, 0.01, 1.0);
        let p = cycle(&sec, 0.02, &[0.0]).unwrap();
        assert!((p[0].k_xixi - k_open).abs() < 6e-5, "a/D {ad}: {}", p[0].k_xixi);
        assert!((p[0].k_etaeta - k_edge).abs() < 6e-5, "a/D {ad}: {}", p[0].k_etaeta);
    }
}

#[test]
fn cracked_element_oracle_and_identities() {
    // Reference §5.2: a/D = 0.3, l = D = 0.02 m, crack at node j, fully open.
    let d = data(0.02, 0.02);
    let intact = element::stiffness(&d);
    // A closed crack gives exactly the intact element (the Hermite element and T C0⁻¹ Tᵀ are two
    // independent constructions of the same Euler–Bernoulli matrix).
    let closed = CrackedElement::new(&d, &Mat6::zeros(), 0.0).unwrap().stiffness_rotating();
    assert!((closed - intact).amax() < 1e-9 * intact.amax(), "closed ≠ intact: {:e}", (closed - intact).amax());
    let c = section(0.3, 0.01, 1.0).flexibility_open();
    let k = CrackedElement::new(&d, &c, 0.0).unwrap().stiffness_rotating();
    let j = 6;
    let ratios = [
        (UY, 0.62256),
        (UZ, 0.45796),
        (UX, 0.90759),
        (rotorsweep::model::dof::TY, 0.31670),
        (rotorsweep::model::dof::TZ, 0.54979),
        (TX, 0.85744),
    ];
    for (dof, want) in ratios {
        let r = k[(j + dof, j + dof)] / intact[(j + dof, j + dof)];
        assert!((r - want).abs() < 6e-6, "dof {dof}: {r} vs {want}");
    }
    assert!(rel(intact[(j + UY, j + UY)], 2.474004e9) < 1e-6);
    // Couplings: K(u_z,j; θ_ξ,j) = −7.4046e6 N, K(u_ξ,j; θ_z,j) = 1.1095e6 N.
    assert!(rel(k[(j + UX, j + rotorsweep::model::dof::TY)], -7.4046e6) < 1e-4, "{}", k[(j + UX, j + rotorsweep::model::dof::TY)]);
    assert!(rel(k[(j + UY, j + TX)], 1.1095e6) < 1e-4, "{}", k[(j + UY, j + TX)]);
    // Symmetric, rigid-body modes in the null space, also after rotation to the fixed frame.
    for phi in [0.0, 0.7, 2.0] {
        let kf = to_fixed(&k, phi);
        assert!((kf - kf.transpose()).amax() < 1e-12 * kf.amax());
        let x = [0.0, 0.02];
        let rigid: Vec<element::Vec12> = vec![
            element::Vec12::from_fn(|i, _| if i % 6 == UY { 1.0 } else { 0.0 }),
            element::Vec12::from_fn(|i, _| if i % 6 == UZ { 1.0 } else { 0.0 }),
            element::Vec12::from_fn(|i, _| if i % 6 == UX { 1.0 } else { 0.0 }),
            element::Vec12::from_fn(|i, _| if i % 6 == TX { 1.0 } else { 0.0 }),
            element::Vec12::from_fn(|i, _| match i % 6 {
                UY => x[i / 6],
                3 => 1.0,
                _ => 0.0,
            }),
            element::Vec12::from_fn(|i, _| match i % 6 {
                UZ => -x[i / 6],
                2 => 1.0,
                _ => 0.0,
            }),
        ];
        for r in &rigid {
            let res = (kf * r).amax() / kf.amax();
            assert!(res < 1e-13, "rigid-body residual {res:e} at φ = {phi}");
        }
    }
    // Open crack: the bending/shear blocks have period π in φ, the axial–bending coupling flips.
    let (a, b) = (to_fixed(&k, 0.4), to_fixed(&k, 0.4 + std::f64::consts::PI));
    assert!((a[(j + UY, j + UY)] - b[(j + UY, j + UY)]).abs() < 1e-9 * a[(j + UY, j + UY)]);
    assert!((a[(j + UX, j + 2)] + b[(j + UX, j + 2)]).abs() < 1e-9 * a[(j + UX, j + 2)].abs());
}

#[test]
fn simply_supported_shaft_with_a_mid_span_crack() {
    // Reference §5.3: k_c/k_0 = 1/(1 + (3π/4)(1 − ν²) I R/L), exact for a hinge at mid-span when
    // the crack's shear compliance is left out (κ = 0), within 0.2 % with it (κ = 1).
    let table = [
        (0.1, [0.9699, 0.9847, 0.9923], [0.9980, 0.9990, 0.9995]),
        (0.3, [0.7114, 0.8314, 0.9079], [0.9042, 0.9497, 0.9742]),
        (0.5, [0.3745, 0.5449, 0.7054], [0.4697, 0.6391, 0.7799]),
    ];
    let dsh = 0.02;
    let ne = 54;
    for (ad, opening, edge) in table {
        for (col, ld) in [5.0, 10.0, 20.0].iter().enumerate() {
            let l = ld * dsh;
            let spec = crate::common::uniform_shaft(ne, l, dsh, 7850.0);
            let r = crate::common::rotor(spec);
            let a = rotorsweep::model::assembly::Assembly::new(&r);
            let e = ne / 2 - 1; // element whose node j is the mid-span node 27
            let d = rotorsweep::model::assembly::element_data(&r, e);
            let fixed = [index(0, UY), index(0, UZ), index(ne, UY), index(ne, UZ), index(0, UX), index(0, TX)];
            for (kappa, tol) in [(0.0, 6e-5), (1.0, 2e-3)] {
                let sec = section(ad, dsh / 2.0, kappa);
                let kc = CrackedElement::new(&d, &sec.flexibility_open(), 0.0).unwrap().stiffness_rotating();
                let mut kg = a.k_sh.clone();
                let ki = element::stiffness(&d);
                for i in 0..12 {
                    for jj in 0..12 {
                        kg[(6 * e + i, 6 * e + jj)] += kc[(i, jj)] - ki[(i, jj)];
                    }
                }
                let defl = |k: &nalgebra::DMatrix<f64>, dof: usize| {
                    let (kr, keep) = constrain(k, &fixed);
                    let f = nalgebra::DVector::from_fn(keep.len(), |i, _| if keep[i] == index(ne / 2, dof) { 1.0 } else { 0.0 });
                    let x = kr.lu().solve(&f).unwrap();
                    x[keep.iter().position(|&g| g == index(ne / 2, dof)).unwrap()]
                };
                // Crack angle 0: η = z (opening, bending by M_ξ), ξ = y (edge-normal).
                let ro = defl(&a.k_sh, UZ) / defl(&kg, UZ);
                let re = defl(&a.k_sh, UY) / defl(&kg, UY);
                assert!((ro - opening[col]).abs() < tol, "a/D {ad} L/D {ld} κ {kappa}: opening {ro} vs {}", opening[col]);
                assert!((re - edge[col]).abs() < tol, "a/D {ad} L/D {ld} κ {kappa}: edge-normal {re} vs {}", edge[col]);
            }
        }
    }
}

#[test]
fn closure_onset_and_full_closure_angles() {
    // Reference §7.2: closure starts at φ_s = atan((1 − ā)/b̄), full closure at 180° − φ_s.
    for (ad, phis) in [(0.2, 36.870), (0.3, 23.578)] {
        let sec = section(ad, 0.01, 1.0);
        let abar: f64 = 2.0 * ad;
        let exact = ((1.0 - abar) / (abar * (2.0 - abar)).sqrt()).atan().to_degrees();
        assert!((exact - phis).abs() < 1e-3);
        let b = sec.half_width();
        let fully_open = |deg: f64| {
            let o = open_intervals(&sec, &rotating_moment(100.0, deg.to_radians()));
            o.len() == 1 && o[0].0 <= -b * (1.0 - 1e-12) && o[0].1 >= b * (1.0 - 1e-12)
        };
        let closed = |deg: f64| open_intervals(&sec, &rotating_moment(100.0, deg.to_radians())).is_empty();
        assert!(fully_open(exact - 0.005) && !fully_open(exact + 0.005), "onset at {exact}");
        assert!(!closed(180.0 - exact - 0.005) && closed(180.0 - exact + 0.005), "closure at {}", 180.0 - exact);
        // At 90° the closure line is at x = 0 and the open side is x < 0.
        let o = open_intervals(&sec, &rotating_moment(100.0, std::f64::consts::FRAC_PI_2));
        assert_eq!(o.len(), 1);
        assert!((o[0].0 + b).abs() < 1e-15 && o[0].1.abs() < 1e-12 * b, "{o:?}");
    }
    // a/D = 0.5: a half-depth crack starts to close immediately.
    let sec = section(0.5, 0.01, 1.0);
    let o = open_intervals(&sec, &rotating_moment(1.0, 0.01f64.to_radians()));
    assert!(o[0].1 < sec.half_width() * (1.0 - 1e-9), "{o:?}");
}

#[test]
fn closure_line_table_oracle() {
    // Reference §7.3, a/D = 0.3, l = D: φ, x_c/b, open %, I55, I44, c45 E'R³, I33, I35,
    // c34 E'R², k_ξξ, k_ηη, k_ξη, f. Printed to 4 decimals (open % to 1).
    #[rustfmt::skip]
    let rows: [[f64; 13]; 9] = [
        [30.0, 0.8861, 94.3, 1.8900, 0.4874, 0.0038, 0.2345, 0.6613, 0.0020, 0.5969, 0.8517, -0.0007, 0.9993],
        [45.0, 0.6275, 81.4, 1.8156, 0.3953, 0.0854, 0.2215, 0.6304, 0.0364, 0.6068, 0.8767, -0.0162, 0.9747],
        [60.0, 0.3967, 69.8, 1.6015, 0.2963, 0.2287, 0.1928, 0.5523, 0.0893, 0.6385, 0.9078, -0.0472, 0.8962],
        [75.0, 0.1917, 59.6, 1.2932, 0.2533, 0.3407, 0.1564, 0.4468, 0.1280, 0.6904, 0.9256, -0.0771, 0.7676],
        [90.0, 0.0, 50.0, 0.9461, 0.2470, 0.3808, 0.1175, 0.3312, 0.1416, 0.7570, 0.9307, -0.0947, 0.6025],
        [105.0, -0.1917, 40.4, 0.5990, 0.2407, 0.3407, 0.0787, 0.2156, 0.1280, 0.8330, 0.9313, -0.0934, 0.4139],
        [120.0, -0.3967, 30.2, 0.2907, 0.1978, 0.2287, 0.0423, 0.1102, 0.0893, 0.9110, 0.9393, -0.0695, 0.2205],
        [135.0, -0.6275, 18.6, 0.0766, 0.0987, 0.0854, 0.0136, 0.0321, 0.0364, 0.9742, 0.9668, -0.0287, 0.0639],
        [150.0, -0.8861, 5.7, 0.0022, 0.0066, 0.0038, 0.0006, 0.0011, 0.0020, 0.9992, 0.9976, -0.0014, 0.0019],
    ];
    let sec = section(0.3, 0.01, 1.0);
    let b = sec.half_width();
    for r in rows {
        let p = &cycle(&sec, 0.02, &[r[0]]).unwrap()[0];
        let open = open_intervals(&sec, &rotating_moment(1.0, r[0].to_radians()));
        let c = sec.dimensionless(&sec.flexibility(&open));
        let x_c = p.closure_line.expect("one partial interval");
        assert!((open[0].0 + b).abs() < 1e-15, "open side is x < 0");
        let got = [
            x_c,
            100.0 * p.open_fraction,
            c[(q::MXI, q::MXI)],
            c[(q::META, q::META)],
            c[(q::MXI, q::META)],
            c[(q::FZ, q::FZ)],
            c[(q::FZ, q::MXI)],
            c[(q::FZ, q::META)],
            p.k_xixi,
            p.k_etaeta,
            p.k_xieta,
            p.breathing,
        ];
        for (i, g) in got.iter().enumerate() {
            let tol = if i == 1 { 0.051 } else { 5.1e-5 };
            assert!((g - r[i + 1]).abs() < tol, "φ = {}: column {} = {g}, table {}", r[0], i + 1, r[i + 1]);
        }
    }
}

#[test]
fn breathing_cycle_shape() {
    // Continuous, between the switching and cosine models while the crack closes toward 90°
    // (cosine ≤ f ≤ 1), monotone from open to closed, mirror symmetric about the fully-open angle
    // (k_ξη antisymmetric), and the reference's values of f at other depths.
    for ad in [0.1, 0.2, 0.3, 0.4, 0.5] {
        let sec = section(ad, 0.01, 1.0);
        let angles: Vec<f64> = (0..=360).map(|d| d as f64).collect();
        let pts = cycle(&sec, 0.02, &angles).unwrap();
        for w in pts.windows(2) {
            assert!((w[1].k_xixi - w[0].k_xixi).abs() < 0.02, "a/D {ad}: jump at {}°", w[1].angle_deg);
        }
        for p in &pts[..=180] {
            let m = &pts[360 - p.angle_deg as usize];
            assert!((p.breathing - m.breathing).abs() < 1e-9, "mirror at {}", p.angle_deg);
            assert!((p.k_xieta + m.k_xieta).abs() < 1e-9);
            if p.angle_deg <= 90.0 {
                assert!(p.breathing >= p.cosine_model - 1e-9 && p.breathing <= 1.0 + 1e-12, "a/D {ad} at {}", p.angle_deg);
            }
            // For shallow cracks f also falls below the cosine while closing (a/D ≤ 0.3, from 120°);
            // deep cracks stay open longer (a/D = 0.5: f(150°) = 0.0889 > 0.067, reference §7.3).
            if p.angle_deg >= 120.0 && ad <= 0.3 {
                assert!(p.breathing <= p.cosine_model + 1e-9 && p.breathing >= -1e-12, "a/D {ad} at {}", p.angle_deg);
            }
        }
        for w in pts[..=180].windows(2) {
            assert!(w[1].breathing <= w[0].breathing + 1e-9, "monotone at {}", w[1].angle_deg);
        }
    }
    // Reference §7.3 (same computation, other depths): f at the listed angles.
    for (ad, pts) in [
        (0.2, vec![(45.0, 0.9957), (90.0, 0.5512), (135.0, 0.0068)]),
        (0.5, vec![(30.0, 0.9892), (45.0, 0.9519), (90.0, 0.6861), (135.0, 0.2459), (150.0, 0.0889), (180.0, 0.0)]),
    ] {
        let sec = section(ad, 0.01, 1.0);
        for (deg, f) in pts {
            let p = &cycle(&sec, 0.02, &[deg]).unwrap()[0];
            assert!((p.breathing - f).abs() < 5.1e-5, "a/D {ad} at {deg}°: f = {} vs {f}", p.breathing);
        }
    }
    // x_c/b at a/D = 0.2: +0.8188 (45°), +0.5183 (60°), 0 (90°), −0.8188 (135°); closed beyond 143.1°.
    let sec = section(0.2, 0.01, 1.0);
    for (deg, xc) in [(45.0, 0.8188), (60.0, 0.5183), (90.0, 0.0), (135.0, -0.8188)] {
        let p = &cycle(&sec, 0.02, &[deg]).unwrap()[0];
        assert!((p.closure_line.unwrap() - xc).abs() < 5.1e-5, "{deg}: {:?}", p.closure_line);
    }
    assert!(cycle(&sec, 0.02, &[143.2]).unwrap()[0].open_intervals.is_empty());
    assert!(!cycle(&sec, 0.02, &[143.0]).unwrap()[0].open_intervals.is_empty());
}

#[test]
fn tables_vanish_across_mode_groups() {
    // crack-mechanics.md §3.4: cross-mode products never appear in the strain energy, so C_crack
    // couples only inside {F_z, M_ξ, M_η} and inside {F_ξ, F_η, M_z}, and c(F_ξ, F_η) = 0. The
    // kernel keeps only those blocks (`kernel::FLEX_ENTRIES`): every other entry of every table
    // (cumulative and density, every position, depths over the grid) must be exactly zero, and
    // the kept storage must index every same-group pair once.
    use rotorsweep::reduced::kernel::{flex_entry, group_member, mode_group, FLEX_ENTRIES};
    let mut seen = [0usize; FLEX_ENTRIES];
    for i in 0..6 {
        for j in 0..6 {
            if mode_group(i) == mode_group(j) {
                assert_eq!(flex_entry(i, j), flex_entry(j, i));
                if i <= j {
                    seen[flex_entry(i, j)] += 1;
                }
            }
        }
    }
    assert_eq!(seen, [1; FLEX_ENTRIES], "kept storage is not one slot per same-group pair");
    for g in 0..2 {
        for a in 0..3 {
            assert_eq!(mode_group(group_member(g, a)), g);
        }
    }
    for ad in [0.0125, 0.1, 0.2375, 0.4, 0.5] {
        let t = CrackTable::new(ad, NU, CrackConstants::default());
        let mut kept_nonzero = [0usize; 2];
        for m in t.cumulative.iter().chain(t.density.iter()) {
            for i in 0..6 {
                for j in 0..6 {
                    if mode_group(i) != mode_group(j) || (i.max(j) == q::FETA && i.min(j) == q::FXI) {
                        assert!(m[(i, j)] == 0.0, "a/D {ad}: entry ({i}, {j}) = {:e}, not zero", m[(i, j)]);
                    } else if m[(i, j)] != 0.0 {
                        kept_nonzero[mode_group(i)] += 1;
                    }
                }
            }
        }
        assert!(kept_nonzero[0] > 0 && kept_nonzero[1] > 0, "a/D {ad}: a group is all zero");
    }
}

#[test]
fn closure_line_tables_interpolate_accurately() {
    // Table look-ups against direct quadrature at positions between the nodes, for one depth and
    // across depths. Errors relative to the fully open value of each entry.
    let consts = CrackConstants::default();
    let t = CrackTable::new(0.3, NU, consts);
    let sec = unit_section(0.3, NU, consts);
    let b = sec.half_width();
    let full = sec.dimensionless(&sec.flexibility_open());
    let scale = |i: usize, j: usize| full[(i, i)].abs().max(full[(j, j)].abs()).sqrt() * full[(i, i)].abs().min(full[(j, j)].abs()).sqrt();
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        let u1 = -1.0 + 2.0 * ((k as f64 * 0.6180339887) % 1.0);
        let u2 = (u1 + 0.9 * ((k as f64 * 0.41421356) % 1.0) * (1.0 - u1)).min(1.0);
        let direct = sec.dimensionless(&sec.flexibility_interval(b * u1, b * u2));
        let tab = t.flexibility(u1, u2);
        for i in 0..6 {
            for j in 0..6 {
                if full[(i, i)] > 0.0 && full[(j, j)] > 0.0 {
                    worst = worst.max((tab[(i, j)] - direct[(i, j)]).abs() / scale(i, j));
                }
            }
        }
    }
    assert!(worst < 1e-7, "closure-line interpolation error {worst:e}");
    // Across depths: grid step 0.0125 in a/D, Lagrange cubic of C̄/(ā² b̄), 200 depths over
    // 0.005…0.5 and three open intervals; error relative to the fully open diagonal entry.
    let dt = DepthTables::new(0.0125, NU, consts).unwrap();
    let mut worst_d: f64 = 0.0;
    for k in 0..200 {
        let ad = 0.005 + 0.495 * (k as f64 + 0.5) / 200.0;
        let s = unit_section(ad, NU, consts);
        let b = s.half_width();
        let fo = s.dimensionless(&s.flexibility_open());
        for (u1, u2) in [(-1.0, 1.0), (-1.0, 0.3), (-0.6, 0.8)] {
            let direct = s.dimensionless(&s.flexibility_interval(u1 * b, u2 * b));
            let tab = dt.flexibility(ad, u1, u2);
            for i in 0..6 {
                if fo[(i, i)] > 0.0 {
                    worst_d = worst_d.max((tab[(i, i)] - direct[(i, i)]).abs() / fo[(i, i)]);
                }
            }
        }
    }
    assert!(worst_d < 1e-4, "depth interpolation error {worst_d:e}");
    eprintln!("closure-line table interpolation error {worst:.2e}, depth interpolation error {worst_d:.2e}");
}

#[test]
fn axial_tension_with_a_closing_moment_opens_both_ends() {
    // K_I ∝ F_z F1/(πR²) + 4 M_ξ r(x) F2/(πR⁴): with tension and a closing moment the ends of the
    // front (small r, s̃ = 0) open while the middle (r = R) stays closed when
    // −F_z R²/(4(R − a)) < M_ξ < −F_z R F1(s̃0)/(4 F2(s̃0)), here a/D = 0.3: −0.00625 < M_ξ/F_z < −0.00377 m.
    use rotorsweep::crack::closure::{tip_sif_sign, ModeIForces};
    let sec = section(0.3, 0.01, 1.0);
    let f = ModeIForces { f_z: 1000.0, m_xi: -5.0, m_eta: 0.0 };
    let open = open_intervals(&sec, &f);
    let b = sec.half_width();
    assert_eq!(open.len(), 2, "{open:?}");
    assert!((open[0].0 + b).abs() < 1e-15 && (open[1].1 - b).abs() < 1e-15);
    // Symmetric about x = 0, roots located to rounding (K_I changes sign across them).
    assert!((open[0].1 + open[1].0).abs() < 1e-12 * b, "{open:?}");
    for x in [open[0].1, open[1].0] {
        let (lo, hi) = (tip_sif_sign(&sec, &f, x - 1e-9 * b), tip_sif_sign(&sec, &f, x + 1e-9 * b));
        assert!(lo * hi < 0.0, "sign change at {x}");
    }
    // The flexibility of the union is the sum over its intervals; odd couplings cancel.
    let c = sec.flexibility(&open);
    let c_sum = sec.flexibility_interval(open[0].0, open[0].1) + sec.flexibility_interval(open[1].0, open[1].1);
    assert!((c - c_sum).amax() < 1e-15 * c.amax());
    assert!(c[(q::FZ, q::META)].abs() < 1e-9 * c[(q::FZ, q::FZ)].abs() / 0.01);
    assert!(c[(q::MXI, q::MXI)] > 0.0 && c[(q::MXI, q::MXI)] < sec.flexibility_open()[(q::MXI, q::MXI)]);
    // Outside the window: one open interval or none.
    assert_eq!(open_intervals(&sec, &ModeIForces { f_z: 1000.0, m_xi: -3.0, m_eta: 0.0 }).len(), 1);
    assert!(open_intervals(&sec, &ModeIForces { f_z: 1000.0, m_xi: -7.0, m_eta: 0.0 }).is_empty());
}

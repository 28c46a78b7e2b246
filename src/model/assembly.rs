//! Global assembly of the uncracked rotor (dense, `n_dof × n_dof`, DOF map of [`super::dof`]).
//!
//! Equation (1) of the seed paper, linear part:
//! M q̈ + (B + η_V K_SH + ω G) q̇ + (K_SH + K_sup + ω K_C) q = f, where B is the external damping
//! (mass-proportional part plus support dampers), K_sup the linear bearings and axial/torsional
//! supports. The AMBs enter either through their nonlinear force (simulation) or linearized at an
//! operating point ([`LinearSystem`], modal analysis).

use super::amb::{AmbLaw, AmbLinear};
use super::dof::{index, DOF_PER_NODE, TX, UX, UY, UZ};
use super::element::{self, ElementData};
use super::{disc, Rotor};
use nalgebra::{DMatrix, DVector};

/// The global matrices of a rotor.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// Mass M (shaft + discs) [kg, kg·m, kg·m²].
    pub m: DMatrix<f64>,
    /// Shaft stiffness K_SH (uncracked).
    pub k_sh: DMatrix<f64>,
    /// Support stiffness K_sup (linear bearings, axial and torsional supports).
    pub k_sup: DMatrix<f64>,
    /// External damping B (α M plus support dampers).
    pub b: DMatrix<f64>,
    /// Gyroscopic matrix G (shaft + discs), term ω G q̇.
    pub g: DMatrix<f64>,
    /// Circulatory matrix K_C of material damping (includes η_V), term ω K_C q.
    pub k_c: DMatrix<f64>,
    /// Gravity load vector [N, N·m].
    pub f_gravity: DVector<f64>,
    /// Material damping coefficient η_V [s] the matrices were built with.
    pub material_damping: f64,
}

/// Element data of element `e` (0-based).
pub fn element_data(rotor: &Rotor, e: usize) -> ElementData {
    let mat = &rotor.spec.material;
    ElementData {
        length: rotor.element_length[e],
        diameter: rotor.element_diameter[e],
        e: mat.youngs_modulus,
        g: rotor.shear_modulus(),
        rho: mat.density,
    }
}

fn add_element(target: &mut DMatrix<f64>, e: usize, m: &element::Mat12) {
    let o = DOF_PER_NODE * e;
    for i in 0..12 {
        for j in 0..12 {
            target[(o + i, o + j)] += m[(i, j)];
        }
    }
}

fn add_node(target: &mut DMatrix<f64>, node: usize, m: &disc::Mat6) {
    let o = DOF_PER_NODE * node;
    for i in 0..6 {
        for j in 0..6 {
            target[(o + i, o + j)] += m[(i, j)];
        }
    }
}

impl Assembly {
    /// Assemble all matrices of `rotor`.
    pub fn new(rotor: &Rotor) -> Self {
        let n = rotor.n_dof();
        let spec = &rotor.spec;
        let eta = spec.material.material_damping;
        let z = || DMatrix::<f64>::zeros(n, n);
        let (mut m, mut k_sh, mut k_sup, mut b, mut g, mut k_c) = (z(), z(), z(), z(), z(), z());
        let mut f_gravity = DVector::zeros(n);
        for e in 0..rotor.n_elements() {
            let d = element_data(rotor, e);
            add_element(&mut m, e, &element::mass(&d));
            add_element(&mut k_sh, e, &element::stiffness(&d));
            add_element(&mut g, e, &element::gyroscopic(&d));
            add_element(&mut k_c, e, &element::circulatory(&d, eta));
            let fe = element::distributed_load(&d, 0.0, -d.rho * d.area() * spec.gravity, 0.0);
            for i in 0..12 {
                f_gravity[DOF_PER_NODE * e + i] += fe[i];
            }
        }
        for dsc in &spec.discs {
            add_node(&mut m, dsc.node, &disc::mass(dsc.mass, dsc.polar_inertia, dsc.diametral_inertia));
            add_node(&mut g, dsc.node, &disc::gyroscopic(dsc.polar_inertia));
            f_gravity[index(dsc.node, UZ)] -= dsc.mass * spec.gravity;
        }
        for lb in &spec.linear_bearings {
            k_sup[(index(lb.node, UY), index(lb.node, UY))] += lb.k_yy;
            k_sup[(index(lb.node, UZ), index(lb.node, UZ))] += lb.k_zz;
            b[(index(lb.node, UY), index(lb.node, UY))] += lb.c_yy;
            b[(index(lb.node, UZ), index(lb.node, UZ))] += lb.c_zz;
        }
        for s in &spec.axial_supports {
            k_sup[(index(s.node, UX), index(s.node, UX))] += s.stiffness;
            b[(index(s.node, UX), index(s.node, UX))] += s.damping;
        }
        for s in &spec.torsional_supports {
            k_sup[(index(s.node, TX), index(s.node, TX))] += s.stiffness;
            b[(index(s.node, TX), index(s.node, TX))] += s.damping;
        }
        b += &m * spec.external_damping.mass_proportional;
        Assembly { m, k_sh, k_sup, b, g, k_c, f_gravity, material_damping: eta }
    }

    /// Linear damping of the spinning uncracked rotor without the AMBs at speed `omega` [rad/s]:
    /// C_lin = B + η_V K_SH + ω G. The one definition used by statics, modal analysis, the
    /// full-order integrator and the reduced model.
    pub fn damping(&self, omega: f64) -> DMatrix<f64> {
        &self.b + &self.k_sh * self.material_damping + &self.g * omega
    }

    /// Linear stiffness of the spinning uncracked rotor without the AMBs at speed `omega` [rad/s]:
    /// K_lin = K_SH + K_sup + ω K_C (the circulatory term of material damping).
    pub fn stiffness(&self, omega: f64) -> DMatrix<f64> {
        &self.k_sh + &self.k_sup + &self.k_c * omega
    }
}

/// AMB laws of a rotor, in spec order.
pub fn amb_laws(rotor: &Rotor) -> Vec<AmbLaw> {
    rotor.spec.ambs.iter().map(AmbLaw::new).collect()
}

/// A linear second-order system M q̈ + C q̇ + K q = f at one speed and operating point.
#[derive(Debug, Clone)]
pub struct LinearSystem {
    /// Mass.
    pub m: DMatrix<f64>,
    /// Damping (B + η_V K_SH + ω G + AMB damping).
    pub c: DMatrix<f64>,
    /// Stiffness (K_SH + K_sup + ω K_C + AMB closed-loop stiffness).
    pub k: DMatrix<f64>,
    /// Mass-normalized rigid-body modes along the free directions (n × r, r = 0 for a rotor
    /// supported in every direction): K R = 0 exactly (`super::rigid`).
    pub rigid: DMatrix<f64>,
}

/// Linearization of every AMB at the static operating point: `(y axis, z axis)` per bearing.
pub type AmbOperatingPoint = Vec<(AmbLinear, AmbLinear)>;

impl LinearSystem {
    /// The uncracked rotor at speed `omega` [rad/s] with the AMBs linearized as given.
    pub fn new(rotor: &Rotor, asm: &Assembly, omega: f64, ambs: &AmbOperatingPoint) -> Self {
        let mut c = asm.damping(omega);
        let mut k = asm.stiffness(omega);
        for (spec, (ly, lz)) in rotor.spec.ambs.iter().zip(ambs) {
            let (iy, iz) = (index(spec.node, UY), index(spec.node, UZ));
            k[(iy, iy)] += ly.k_eff;
            k[(iz, iz)] += lz.k_eff;
            c[(iy, iy)] += ly.c_eff;
            c[(iz, iz)] += lz.c_eff;
        }
        let rigid = super::rigid::RigidBody::of(rotor, &asm.m).shapes;
        LinearSystem { m: asm.m.clone(), c, k, rigid }
    }
}

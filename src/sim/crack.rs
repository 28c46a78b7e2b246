//! The breathing cracks of a simulation: per crack its closure-line table, its current open
//! region and the resulting change of its element's fixed-frame stiffness.

use crate::crack::closure::{open_intervals_sampled, ModeIForces};
use crate::crack::element::{to_fixed, CrackedElement};
use crate::crack::flexibility::Mat6;
use crate::crack::table::CrackTable;
use crate::crack::CrackSection;
use crate::model::assembly::element_data;
use crate::model::element::{self, ElementData, Mat12, Vec12};
use crate::model::Rotor;
use serde::{Deserialize, Serialize};

/// How the cracks behave.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrackMode {
    /// Open part from the sign of the mode-I SIF along the front (crack closure line).
    Breathing,
    /// Always fully open (a gaping crack: an asymmetric shaft).
    Open,
    /// Ignored (intact shaft).
    Closed,
}

/// The crack section of crack `k` of a rotor: its element's diameter, the rotor's material and
/// crack constants. Lives here, where the rotor and the crack mechanics are both known.
pub fn rotor_section(rotor: &Rotor, k: usize) -> CrackSection {
    let c = &rotor.spec.cracks[k];
    let m = &rotor.spec.material;
    CrackSection {
        radius: 0.5 * rotor.element_diameter[c.element - 1],
        depth: c.depth,
        e: m.youngs_modulus,
        nu: m.poisson_ratio,
        constants: rotor.spec.crack_constants,
    }
}

/// Sign-change brackets along the crack front used in the simulation (roots are then bisected to
/// rounding); coarser than the 181 of the CLI, finer than any physical double root spacing.
pub const SIM_SAMPLES: usize = 61;

/// One crack of a simulation.
#[derive(Debug, Clone)]
pub struct SimCrack {
    /// Name.
    pub name: String,
    /// Global DOFs of its element (12).
    pub dofs: [usize; 12],
    /// Section.
    pub section: CrackSection,
    /// Closure-line table of its depth.
    pub table: CrackTable,
    /// Element data.
    pub data: ElementData,
    /// Distance from node j [m].
    pub dist_from_j: f64,
    /// Rotor-fixed angle [rad].
    pub angle: f64,
    /// Intact element stiffness (fixed frame = rotating frame).
    pub k_intact: Mat12,
    /// Conversion of the table's dimensionless entries to SI: c = c̄ / (E' Rⁿ).
    to_si: Mat6,
}

/// The state of a crack at one instant.
#[derive(Debug, Clone)]
pub struct CrackStatus {
    /// Open intervals in x/b.
    pub open: Vec<(f64, f64)>,
    /// The cracked element in the crack frame.
    pub element: CrackedElement,
    /// Crack-frame angle φ [rad] (shaft angle + crack angle).
    pub phi: f64,
    /// Element stiffness in the crack frame (our DOF order), independent of the angle.
    pub k_rot: Mat12,
    /// K_fixed − K_intact (fixed frame, element DOFs).
    pub delta_k: Mat12,
}

impl SimCrack {
    /// Crack `k` of the rotor.
    pub fn new(rotor: &Rotor, k: usize) -> Self {
        let c = &rotor.spec.cracks[k];
        let section = rotor_section(rotor, k);
        let data = element_data(rotor, c.element - 1);
        let depth_ratio = c.depth / (2.0 * section.radius);
        let table = CrackTable::new(depth_ratio, section.nu, section.constants);
        let ep = section.e_prime();
        let r = section.radius;
        let to_si = Mat6::from_fn(|i, j| 1.0 / (ep * r.powi(1 + (i >= 3) as i32 + (j >= 3) as i32)));
        let base = 6 * (c.element - 1);
        SimCrack {
            name: c.name.clone(),
            dofs: std::array::from_fn(|i| base + i),
            section,
            table,
            data,
            dist_from_j: data.length - c.position,
            angle: c.angle,
            k_intact: element::stiffness(&data),
            to_si,
        }
    }

    /// C_crack [SI] of an open region (x/b intervals), from the closure-line table.
    pub fn flexibility(&self, open: &[(f64, f64)]) -> Mat6 {
        let mut c = Mat6::zeros();
        for &(u1, u2) in open {
            c += self.table.flexibility(u1, u2);
        }
        c.component_mul(&self.to_si)
    }

    /// Status for an open region at shaft angle `shaft_angle` [rad].
    pub fn status(&self, open: Vec<(f64, f64)>, shaft_angle: f64) -> crate::Result<CrackStatus> {
        let phi = shaft_angle + self.angle;
        let element = CrackedElement::new(&self.data, &self.flexibility(&open), self.dist_from_j)?;
        let k_rot = element.stiffness_rotating();
        let delta_k = to_fixed(&k_rot, phi) - self.k_intact;
        Ok(CrackStatus { open, element, phi, k_rot, delta_k })
    }

    /// The same open region at a new shaft angle: only the frame rotation is redone.
    pub fn rotate(&self, status: &mut CrackStatus, shaft_angle: f64) {
        status.phi = shaft_angle + self.angle;
        status.delta_k = to_fixed(&status.k_rot, status.phi) - self.k_intact;
    }

    /// Element displacements (fixed frame) from the global vector.
    pub fn gather(&self, q: &nalgebra::DVector<f64>) -> Vec12 {
        Vec12::from_fn(|i, _| q[self.dofs[i]])
    }

    /// Open region implied by the element displacements `q_e` (fixed frame) with the element as it
    /// is in `status`: crack-section forces from the current stiffness, then the CCL.
    pub fn open_region(&self, status: &CrackStatus, q_e: &Vec12) -> Vec<(f64, f64)> {
        let q_rot = crate::crack::element::rotation(status.phi) * q_e;
        let f = status.element.section_forces(&q_rot);
        let forces = ModeIForces { f_z: f[2], m_xi: f[3], m_eta: f[4] };
        let b = self.section.half_width();
        open_intervals_sampled(&self.section, &forces, SIM_SAMPLES).into_iter().map(|(a, c)| (a / b, c / b)).collect()
    }
}

/// True when two open regions differ by more than `tol` (in x/b) anywhere.
pub fn regions_differ(a: &[(f64, f64)], b: &[(f64, f64)], tol: f64) -> bool {
    a.len() != b.len() || a.iter().zip(b).any(|(p, q)| (p.0 - q.0).abs() > tol || (p.1 - q.1).abs() > tol)
}

//! Rigid-body modes of a free rotor: a rotor without an axial support can slide along x, one
//! without a torsional support can turn about x (ROSS builds rotors that way by default). The
//! lateral directions always have supports (`statics::check_supported`).
//!
//! A free direction makes the stiffness singular along one exactly known vector: the uniform
//! axial translation (u_x = 1 at every node) or the uniform rotation (θ_x = 1 at every node).
//! Every stiffness of the model leaves it unstrained: the shaft elements, intact or cracked (a
//! cracked element is built from the cantilever flexibility by rigid-body equilibrium), the
//! circulatory term ω K_C (bending only), the AMBs and linear bearings (lateral only). No load of
//! the model acts along it either: gravity is along −z, unbalance and AMB forces are lateral, and
//! the crack forces are self-equilibrated. So the rigid-body coordinates stay at rest, and every
//! static or quasi-static problem is solved on the supported subspace, the displacements
//! mass-orthogonal to the rigid-body modes (Rᵀ M q = 0: the centre of mass does not move axially
//! and the mass-weighted mean twist is zero).
//!
//! The solves use the shifted stiffness K̃ = K + (M R) Λ (M R)ᵀ with mass-normalized R: for a load
//! with Rᵀ f = 0 (checked), K̃ q = f gives exactly the mass-orthogonal solution of K q = f, because
//! K R = 0 and Rᵀ K = 0 make K̃ act as K on the mass-orthogonal complement and as Λ on R. Λ is
//! chosen inside the stiffness's own range (the diagonal ratio K_ii/M_ii along the free
//! direction), so the shift does not worsen the conditioning. The same K̃ gives the reduced
//! model's residual flexibility of the elastic modes (`reduced::basis`).

use super::dof::{index, TX, UX};
use super::Rotor;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A free direction of the rotor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RigidKind {
    /// No axial support: uniform translation along x.
    Axial,
    /// No torsional support: uniform rotation about x.
    Torsional,
}

impl RigidKind {
    /// The DOF (within a node) the mode moves.
    fn dof(self) -> usize {
        match self {
            RigidKind::Axial => UX,
            RigidKind::Torsional => TX,
        }
    }

    /// Short label for tables and messages.
    pub fn label(self) -> &'static str {
        match self {
            RigidKind::Axial => "axial",
            RigidKind::Torsional => "torsional",
        }
    }
}

/// The rigid-body modes of a rotor (none for a rotor supported in every direction).
#[derive(Debug, Clone)]
pub struct RigidBody {
    /// Which free directions, one per column of `shapes`.
    pub kinds: Vec<RigidKind>,
    /// Mass-normalized shapes R (n_dof × r, Rᵀ M R = I) [m or rad per unit modal coordinate].
    pub shapes: DMatrix<f64>,
}

/// The free directions of a rotor: no support with a positive stiffness along x (axial) or about
/// x (torsional). A damper without a spring leaves the direction free (it only damps the drift).
pub fn free_directions(rotor: &Rotor) -> Vec<RigidKind> {
    let s = &rotor.spec;
    let mut out = vec![];
    if !s.axial_supports.iter().any(|a| a.stiffness > 0.0) {
        out.push(RigidKind::Axial);
    }
    if !s.torsional_supports.iter().any(|a| a.stiffness > 0.0) {
        out.push(RigidKind::Torsional);
    }
    out
}

impl RigidBody {
    /// The rigid-body modes of `rotor`, normalized with its mass matrix `m`.
    pub fn of(rotor: &Rotor, m: &DMatrix<f64>) -> Self {
        let kinds = free_directions(rotor);
        let n = m.nrows();
        let nodes = n / crate::model::dof::DOF_PER_NODE;
        let mut shapes = DMatrix::zeros(n, kinds.len());
        for (j, kind) in kinds.iter().enumerate() {
            let mut r = DVector::zeros(n);
            for node in 0..nodes {
                r[index(node, kind.dof())] = 1.0;
            }
            // The same factor at every node: the shape stays exactly uniform.
            let scale = 1.0 / r.dot(&(m * &r)).sqrt();
            shapes.set_column(j, &(r * scale));
        }
        RigidBody { kinds, shapes }
    }

    /// True when the rotor is supported in every direction.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The shifted stiffness K̃ = K + Σ_j Λ_j (M r_j)(M r_j)ᵀ, with Λ_j = Σ K_ii / Σ M_ii over the
    /// DOFs of free direction j (a stiffness-to-mass ratio of that direction's own elements, so
    /// inside the spectrum of (K, M)). Returns K itself for a supported rotor.
    pub fn shifted(&self, k: &DMatrix<f64>, m: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = k.clone();
        let n = k.nrows();
        for (j, kind) in self.kinds.iter().enumerate() {
            let dofs = (0..n).filter(|i| i % crate::model::dof::DOF_PER_NODE == kind.dof());
            let (sk, sm) = dofs.fold((0.0, 0.0), |(a, b), i| (a + k[(i, i)].abs(), b + m[(i, i)]));
            let lambda = sk / sm;
            let mr = m * self.shapes.column(j);
            out += &mr * mr.transpose() * lambda;
        }
        out
    }

    /// The components of `f` along the rigid-body modes, Rᵀ f (the load's net axial force and
    /// torque per unit modal mass; zero for every load of the model).
    pub fn load_components(&self, f: &DVector<f64>) -> DVector<f64> {
        self.shapes.transpose() * f
    }

    /// Remove the rigid-body part of a displacement: q − R Rᵀ M q (mass-orthogonal projection).
    pub fn project_out(&self, q: &DVector<f64>, m: &DMatrix<f64>) -> DVector<f64> {
        q - &self.shapes * (self.shapes.transpose() * (m * q))
    }
}

//! Shared fixtures and the one test util of the integration binary: programmatic test rotors,
//! constrained eigen-solves, tolerances, a fast sweep (here); the `rotorsweep` binary and running
//! it (`binary`); scratch folders and JSON files (`files`); the kill-at-every-fault-point loop
//! (`kill`); the one rule that skips GPU and Slurm tests where there is no GPU or Slurm (`skip`).
#![allow(dead_code)]

mod binary;
mod files;
mod kill;
pub mod skip;

pub use binary::{bin, ok, refused, repo_dir, rotorsweep_bin, run_in, sweeps_dir};
pub use files::{manifest, manifests_of, names, scratch, set, write};
pub use kill::kill_at_every_fault_point;

use nalgebra::DMatrix;
use rotorsweep::model::{MaterialSpec, Rotor, RotorSpec, SectionSpec};

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A uniform solid shaft of `n` elements, total length `l` [m], diameter `d` [m], steel-like
/// material with density `rho`, nothing attached.
pub fn uniform_shaft(n: usize, l: f64, d: f64, rho: f64) -> RotorSpec {
    RotorSpec {
        name: "uniform".into(),
        description: String::new(),
        material: MaterialSpec { youngs_modulus: 2.1e11, poisson_ratio: 0.3, density: rho, material_damping: 0.0 },
        shaft: vec![SectionSpec { elements: n, element_length: l / n as f64, diameter: d }],
        discs: vec![],
        ambs: vec![],
        linear_bearings: vec![],
        axial_supports: vec![],
        torsional_supports: vec![],
        external_damping: Default::default(),
        gravity: 0.0,
        speed: 0.0,
        cracks: vec![],
        crack_constants: Default::default(),
    }
}

/// Build a rotor from a spec (panics on invalid test fixtures).
pub fn rotor(spec: RotorSpec) -> Rotor {
    Rotor::new(spec).expect("valid test rotor")
}

/// Remove the DOFs in `fixed` from a square matrix (homogeneous Dirichlet conditions).
pub fn constrain(m: &DMatrix<f64>, fixed: &[usize]) -> (DMatrix<f64>, Vec<usize>) {
    let keep: Vec<usize> = (0..m.nrows()).filter(|i| !fixed.contains(i)).collect();
    (DMatrix::from_fn(keep.len(), keep.len(), |i, j| m[(keep[i], keep[j])]), keep)
}

/// Number of negative pivots of the LDLᵀ factorization of the symmetric matrix `a` (no pivoting;
/// FE matrices shifted away from an eigenvalue have no zero pivots). By Sylvester's law of
/// inertia this counts the eigenvalues of (K, M) below σ when a = K − σM.
pub fn negative_pivots(a: &DMatrix<f64>) -> usize {
    let n = a.nrows();
    let mut l = a.clone();
    let mut count = 0;
    for k in 0..n {
        let d = l[(k, k)];
        if d < 0.0 {
            count += 1;
        }
        for i in k + 1..n {
            let f = l[(i, k)] / d;
            if f == 0.0 {
                continue;
            }
            for j in k + 1..=i {
                l[(i, j)] -= f * l[(j, k)];
            }
        }
    }
    count
}

/// Reduced-model run settings of the comparison tests: breathing cracks, the default local
/// iterations, 4 to 600 revolutions, 4 recorded, node 54 (D2), the given gain scales and tolerance.
pub fn case_options(p_scale: f64, d_scale: f64, tolerance: f64) -> rotorsweep::reduced::prepare::CaseOptions {
    rotorsweep::reduced::prepare::CaseOptions {
        crack_mode: rotorsweep::sim::crack::CrackMode::Breathing,
        iterations: rotorsweep::reduced::prepare::DEFAULT_ITERATIONS,
        tolerance,
        min_revs: 4,
        max_revs: 600,
        record_revs: 4,
        p_scale,
        d_scale,
        node: 54,
        periodic_starts: rotorsweep::reduced::prepare::DEFAULT_PERIODIC_STARTS,
    }
}

/// `sweeps/free_rig.json`: the default rig without its axial and torsional supports (a free
/// rotor, as ROSS builds them by default).
pub fn free_rig() -> Rotor {
    Rotor::from_file(&sweeps_dir().join("free_rig.json")).expect("free_rig.json is valid")
}

/// Eight points of the default rig in well under a second (short transients: the statuses are
/// what they are; the I/O is under test).
pub fn fast() -> serde_json::Value {
    serde_json::json!({
        "name": "fast",
        "run": {"steps_per_rev": 256, "tolerance": 1e-3, "min_revs": 2, "max_revs": 4, "record_revs": 1},
        "grid": {"psi_deg": {"from": 0, "to": 315, "step": 45}}
    })
}

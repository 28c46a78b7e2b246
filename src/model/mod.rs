//! The rotor model: description, validation and the finite-element pieces built from it.
//!
//! [`RotorSpec`] is the JSON as written ([`spec`]); [`Rotor`] is a validated spec with the derived
//! geometry (element lengths, node positions). The finite-element matrices are built in
//! [`element`] (shaft), [`disc`], [`assembly`] (global matrices, supports, DOF map in [`dof`]),
//! [`amb`] (force law and linearization), [`rigid`] (rigid-body modes of a free rotor) and
//! [`statics`] (equilibrium under gravity); [`psi`] is the angle ψ between the two cracks (CR2 = CR1 + ψ)
//! and its allowed range.

pub mod amb;
pub mod assembly;
pub mod disc;
pub mod dof;
pub mod element;
pub mod json;
pub mod limits;
pub mod psi;
pub mod rigid;
pub mod spec;
pub mod statics;
mod validate;

pub use spec::*;

use crate::error::{Error, Result};

/// The seed paper's rig with the project's assumed values (see `docs/DEFAULT_RIG.md`).
pub const DEFAULT_RIG_JSON: &str = include_str!("../../sweeps/default_rig.json");

/// Largest model or sweep file read [bytes]: a rotor is a few kB; this stops `--model /dev/zero`.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Read a UTF-8 text file of at most [`MAX_FILE_BYTES`].
pub fn read_bounded(path: &std::path::Path) -> Result<String> {
    use std::io::Read;
    let io = Error::io(path);
    let mut text = String::new();
    std::fs::File::open(path).map_err(&io)?.take(MAX_FILE_BYTES + 1).read_to_string(&mut text).map_err(&io)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(Error::invalid(path.display().to_string(), "file", format!("must be at most {} MiB", MAX_FILE_BYTES >> 20)));
    }
    Ok(text)
}

/// Parse JSON into `T` (duplicate keys refused anywhere), naming the JSON path of the offending
/// field in the error
/// (`ambs[0].backup_clearance: invalid type: null, expected f64 at line 1 column 1053`).
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> Result<T> {
    json::refuse_duplicate_keys(text).map_err(|message| Error::Parse { what: what.to_string(), message })?;
    let de = &mut serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = if path.is_empty() || path == "." { inner.to_string() } else { format!("`{path}`: {inner}") };
        Error::Parse { what: what.to_string(), message }
    })?;
    // Nothing but whitespace may follow the document (a second object would be ignored).
    de.end().map_err(|e| Error::Parse { what: what.to_string(), message: format!("{e} (data after the end of the JSON document)") })?;
    Ok(value)
}

/// A validated rotor.
#[derive(Debug, Clone)]
pub struct Rotor {
    /// The description it was built from.
    pub spec: RotorSpec,
    /// Per element (0-based index e−1): length [m].
    pub element_length: Vec<f64>,
    /// Per element: outer diameter [m].
    pub element_diameter: Vec<f64>,
    /// Per node: axial position x [m] from node 0.
    pub node_x: Vec<f64>,
}

impl Rotor {
    /// The embedded default rig.
    pub fn default_rig() -> Self {
        Self::from_json(DEFAULT_RIG_JSON, "embedded default rig").expect("embedded default rig is valid")
    }

    /// Parse and validate a JSON description. `what` names the source in error messages.
    pub fn from_json(text: &str, what: &str) -> Result<Self> {
        let spec: RotorSpec = parse_json(text, what)?;
        Self::new(spec)
    }

    /// Read, parse and validate a model file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        Self::from_json(&read_bounded(path)?, &path.display().to_string())
    }

    /// Validate a spec and derive the geometry.
    pub fn new(spec: RotorSpec) -> Result<Self> {
        Self::validate(&spec)?;
        let mut element_length = Vec::new();
        let mut element_diameter = Vec::new();
        for s in &spec.shaft {
            for _ in 0..s.elements {
                element_length.push(s.element_length);
                element_diameter.push(s.diameter);
            }
        }
        let mut node_x = vec![0.0];
        for l in &element_length {
            node_x.push(node_x.last().unwrap() + l);
        }
        Ok(Rotor { spec, element_length, element_diameter, node_x })
    }

    /// The smallest factor every AMB's P gain may be scaled by (a sweep's `p_scale`): each AMB's
    /// closed-loop stiffness k_i P − k_s must stay clearly positive, the rule `ambs[i].p_gain`
    /// is validated by (`AMB_STIFFNESS_MARGIN`); 0 without AMBs.
    pub fn p_scale_floor(&self) -> f64 {
        self.spec
            .ambs
            .iter()
            .map(|a| {
                let lin = amb::AmbLaw::new(a).linearize(0.0);
                (1.0 + limits::AMB_STIFFNESS_MARGIN) * lin.k_s / (lin.k_i * a.p_gain)
            })
            .fold(0.0, f64::max)
    }

    /// The name of `node`: the disc sitting there, or "node N".
    pub fn node_name(&self, node: usize) -> String {
        self.spec.discs.iter().find(|d| d.node == node).map(|d| d.name.clone()).unwrap_or(format!("node {node}"))
    }

    /// The position whose motion every command reports by default, the seed paper's D2: the
    /// last disc in the file (name, node), or the free end (`"end"`, the last node) when the
    /// rotor has no disc. The one place this choice is made.
    pub fn response_point(&self) -> (String, usize) {
        match self.spec.discs.last() {
            Some(d) => (d.name.clone(), d.node),
            None => ("end".to_string(), self.n_nodes() - 1),
        }
    }

    /// Number of shaft elements.
    pub fn n_elements(&self) -> usize {
        self.element_length.len()
    }

    /// Number of nodes (elements + 1).
    pub fn n_nodes(&self) -> usize {
        self.n_elements() + 1
    }

    /// Number of degrees of freedom (6 per node).
    pub fn n_dof(&self) -> usize {
        dof::DOF_PER_NODE * self.n_nodes()
    }

    /// Shear modulus G = E / (2 (1 + ν)) [Pa].
    pub fn shear_modulus(&self) -> f64 {
        let m = &self.spec.material;
        m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio))
    }

    /// Total mass of shaft and discs [kg].
    pub fn total_mass(&self) -> f64 {
        let rho = self.spec.material.density;
        let shaft: f64 =
            self.element_length.iter().zip(&self.element_diameter).map(|(l, d)| rho * l * std::f64::consts::PI * d * d / 4.0).sum();
        shaft + self.spec.discs.iter().map(|d| d.mass).sum::<f64>()
    }
}

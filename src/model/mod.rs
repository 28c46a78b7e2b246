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

    /// Check every field against its allowed range ([`limits`]). Errors name the field.
    pub fn validate(spec: &RotorSpec) -> Result<()> {
        use limits::*;
        fn name(field: String, s: &str) -> Result<()> {
            if s.chars().count() > MAX_NAME || s.chars().any(char::is_control) {
                return Err(Error::invalid(
                    field,
                    format!("{:?}", s.chars().take(MAX_NAME).collect::<String>()),
                    format!("must be at most {MAX_NAME} characters, none of them control characters"),
                ));
            }
            Ok(())
        }
        fn unique<'a>(list: &str, names: impl Iterator<Item = &'a str>) -> Result<()> {
            let names: Vec<&str> = names.collect();
            for (i, n) in names.iter().enumerate() {
                name(format!("{list}[{i}].name"), n)?;
                if n.is_empty() {
                    return Err(Error::invalid(format!("{list}[{i}].name"), "\"\"", "must not be empty (it labels outputs)"));
                }
                if let Some(j) = names[..i].iter().position(|m| m == n) {
                    return Err(Error::invalid(
                        format!("{list}[{i}].name"),
                        n,
                        format!("is already the name of {list}[{j}]; names label outputs and must be unique"),
                    ));
                }
            }
            Ok(())
        }
        name("name".into(), &spec.name)?;
        unique("discs", spec.discs.iter().map(|d| d.name.as_str()))?;
        unique("ambs", spec.ambs.iter().map(|d| d.name.as_str()))?;
        unique("cracks", spec.cracks.iter().map(|d| d.name.as_str()))?;
        let m = &spec.material;
        YOUNGS_MODULUS.check("material.youngs_modulus", m.youngs_modulus)?;
        if !(m.poisson_ratio > 0.0 && m.poisson_ratio < 0.5) {
            return Err(Error::invalid("material.poisson_ratio", num(m.poisson_ratio), "must be in (0, 0.5)"));
        }
        DENSITY.check("material.density", m.density)?;
        MATERIAL_DAMPING.check("material.material_damping", m.material_damping)?;
        if spec.shaft.is_empty() {
            return Err(Error::invalid("shaft", "[]", "needs at least one section"));
        }
        let mut n_el = 0usize;
        let mut diam = Vec::new();
        let mut len = Vec::new();
        for (i, s) in spec.shaft.iter().enumerate() {
            if s.elements == 0 || s.elements > MAX_ELEMENTS || n_el + s.elements > MAX_ELEMENTS {
                return Err(Error::invalid(
                    format!("shaft[{i}].elements"),
                    s.elements,
                    format!(
                        "must be >= 1, with at most {MAX_ELEMENTS} elements in all sections together ({n_el} before this section; \
                         the dense assembly and modal analysis grow as the square and cube of the DOF count)"
                    ),
                ));
            }
            ELEMENT_LENGTH.check(format!("shaft[{i}].element_length"), s.element_length)?;
            DIAMETER.check(format!("shaft[{i}].diameter"), s.diameter)?;
            n_el += s.elements;
            for _ in 0..s.elements {
                diam.push(s.diameter);
                len.push(s.element_length);
            }
        }
        let n_nodes = n_el + 1;
        let node_ok = |field: String, node: usize| -> Result<()> {
            if node < n_nodes {
                Ok(())
            } else {
                Err(Error::invalid(field, node, format!("must be a node index in 0..={} (nodes are 0-based)", n_nodes - 1)))
            }
        };
        for (i, d) in spec.discs.iter().enumerate() {
            let f = |s: &str| format!("discs[{i}].{s}");
            node_ok(f("node"), d.node)?;
            DISC_MASS.check(f("mass"), d.mass)?;
            DISC_INERTIA.check(f("polar_inertia"), d.polar_inertia)?;
            DISC_INERTIA.check(f("diametral_inertia"), d.diametral_inertia)?;
            ECCENTRICITY.check(f("eccentricity"), d.eccentricity)?;
            ANGLE.check(f("eccentricity_angle"), d.eccentricity_angle)?;
        }
        for (i, a) in spec.ambs.iter().enumerate() {
            let f = |s: &str| format!("ambs[{i}].{s}");
            node_ok(f("node"), a.node)?;
            if let Some(j) = spec.ambs[..i].iter().position(|b| b.node == a.node) {
                return Err(Error::invalid(f("node"), a.node, format!("node {} already carries ambs[{j}]; one AMB per node", a.node)));
            }
            TURNS.check(f("turns"), a.turns)?;
            POLE_AREA.check(f("pole_area"), a.pole_area)?;
            if !(a.pole_angle >= 0.0 && a.pole_angle < std::f64::consts::FRAC_PI_2) {
                return Err(Error::invalid(f("pole_angle"), num(a.pole_angle), "must be in [0, pi/2) rad"));
            }
            NOMINAL_GAP.check(f("nominal_gap"), a.nominal_gap)?;
            BIAS_CURRENT.check(f("bias_current"), a.bias_current)?;
            MAX_COIL_CURRENT.check(f("max_coil_current"), a.max_coil_current)?;
            if a.max_coil_current <= a.bias_current {
                return Err(Error::invalid(
                    f("max_coil_current"),
                    num(a.max_coil_current),
                    format!("must be > bias_current = {} A", num(a.bias_current)),
                ));
            }
            P_GAIN.check(f("p_gain"), a.p_gain)?;
            D_GAIN.check(f("d_gain"), a.d_gain)?;
            if !(a.backup_clearance > 0.0 && a.backup_clearance < a.nominal_gap) {
                return Err(Error::invalid(
                    f("backup_clearance"),
                    num(a.backup_clearance),
                    format!("must be in (0, nominal_gap = {} m)", num(a.nominal_gap)),
                ));
            }
            let lin = amb::AmbLaw::new(a).linearize(0.0);
            if lin.k_i * a.p_gain < (1.0 + AMB_STIFFNESS_MARGIN) * lin.k_s || !(lin.k_i * a.p_gain).is_finite() {
                return Err(Error::invalid(
                    f("p_gain"),
                    num(a.p_gain),
                    format!(
                        "must be at least {} k_s/k_i = {:.6e} A/m (closed-loop stiffness k_i P - k_s must be clearly > 0; k_i = {:.6e} N/A, k_s = {:.6e} N/m)",
                        1.0 + AMB_STIFFNESS_MARGIN,
                        (1.0 + AMB_STIFFNESS_MARGIN) * lin.k_s / lin.k_i,
                        lin.k_i,
                        lin.k_s
                    ),
                ));
            }
        }
        for (i, b) in spec.linear_bearings.iter().enumerate() {
            let f = |s: &str| format!("linear_bearings[{i}].{s}");
            node_ok(f("node"), b.node)?;
            STIFFNESS.check(f("k_yy"), b.k_yy)?;
            STIFFNESS.check(f("k_zz"), b.k_zz)?;
            DAMPING.check(f("c_yy"), b.c_yy)?;
            DAMPING.check(f("c_zz"), b.c_zz)?;
        }
        for (list, name, k_range, c_range) in [
            (&spec.axial_supports, "axial_supports", STIFFNESS, DAMPING),
            (&spec.torsional_supports, "torsional_supports", TORSIONAL_STIFFNESS, TORSIONAL_DAMPING),
        ] {
            for (i, s) in list.iter().enumerate() {
                node_ok(format!("{name}[{i}].node"), s.node)?;
                k_range.check(format!("{name}[{i}].stiffness"), s.stiffness)?;
                c_range.check(format!("{name}[{i}].damping"), s.damping)?;
            }
        }
        MASS_PROPORTIONAL.check("external_damping.mass_proportional", spec.external_damping.mass_proportional)?;
        GRAVITY.check("gravity", spec.gravity)?;
        SPEED.check("speed", spec.speed)?;
        let cc = &spec.crack_constants;
        if !(cc.kappa.is_finite() && cc.kappa >= 0.0 && cc.kappa <= 2.0) {
            return Err(Error::invalid("crack_constants.kappa", cc.kappa, "must be in [0, 2]"));
        }
        if let Some(m) = cc.mode3_factor {
            if !(m.is_finite() && m > 0.0 && m <= 3.0) {
                return Err(Error::invalid("crack_constants.mode3_factor", m, "must be in (0, 3]"));
            }
        }
        if !(cc.c44_factor.is_finite() && cc.c44_factor > 0.0 && cc.c44_factor <= 2.0) {
            return Err(Error::invalid("crack_constants.c44_factor", cc.c44_factor, "must be in (0, 2]"));
        }
        if spec.cracks.len() > MAX_CRACKS {
            return Err(Error::invalid(
                "cracks",
                format!("{} cracks", spec.cracks.len()),
                format!(
                    "at most {MAX_CRACKS}: each breathing crack adds a closure-line search and a 12x12 element rebuild to every iteration"
                ),
            ));
        }
        for (i, c) in spec.cracks.iter().enumerate() {
            let f = |s: &str| format!("cracks[{i}].{s}");
            // `element` is 1-based (element e joins nodes e−1 and e) while nodes are 0-based:
            // every message that shows an element number says so.
            if c.element == 0 || c.element > n_el {
                return Err(Error::invalid(
                    f("element"),
                    c.element,
                    format!("must be an element number in 1..={n_el} (1-based: element e joins nodes e-1 and e)"),
                ));
            }
            let l = len[c.element - 1];
            let d = diam[c.element - 1];
            if !(c.position >= 0.0 && c.position <= l) {
                return Err(Error::invalid(
                    f("position"),
                    limits::num(c.position),
                    format!(
                        "must be in [0, {l}] m (the length of element {} (1-based), measured from its node {})",
                        c.element,
                        c.element - 1
                    ),
                ));
            }
            if !(c.depth > 0.0 && c.depth <= 0.5 * d) {
                return Err(Error::invalid(
                    f("depth"),
                    limits::num(c.depth),
                    format!(
                        "must be in (0, {}] m (half the diameter {d} m of element {} (1-based); the strip model is valid for a/D <= 0.5)",
                        0.5 * d,
                        c.element
                    ),
                ));
            }
            ANGLE.check(f("angle"), c.angle)?;
            if let Some(j) = spec.cracks[..i].iter().position(|o| o.element == c.element) {
                return Err(Error::invalid(
                    f("element"),
                    c.element,
                    format!("element {} (1-based) already holds cracks[{j}]; one crack per element", c.element),
                ));
            }
        }
        Ok(())
    }
}

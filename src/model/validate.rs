//! [`Rotor::validate`]: every field of a model description checked against its allowed range
//! ([`super::limits`]) before anything is built from it, one step per section of the file
//! (names, material, shaft, discs, AMBs, bearings and supports, damping and operating point,
//! crack constants, cracks), in that order. The first field outside its range is refused,
//! named by its JSON path (`ambs[0].p_gain`) with the range allowed (exit code 2).

use super::limits::{self, *};
use super::{amb, AmbSpec, CrackConstants, CrackSpec, MaterialSpec, Rotor, RotorSpec, SectionSpec};
use crate::error::{Error, Result};

impl Rotor {
    /// Check every field against its allowed range ([`limits`]). Errors name the field.
    pub fn validate(spec: &RotorSpec) -> Result<()> {
        names(spec)?;
        material(&spec.material)?;
        let shaft = shaft(&spec.shaft)?;
        discs(spec, &shaft)?;
        ambs(&spec.ambs, &shaft)?;
        supports(spec, &shaft)?;
        operating_point(spec)?;
        crack_constants(&spec.crack_constants)?;
        cracks(&spec.cracks, &shaft)
    }
}

/// The shaft's elements as the sections give them (per element, 0-based index e − 1).
struct Elements {
    /// Outer diameter [m].
    diameter: Vec<f64>,
    /// Length [m].
    length: Vec<f64>,
}

impl Elements {
    fn count(&self) -> usize {
        self.length.len()
    }

    /// Refuse a `node` (named `field`) that is no node of the shaft.
    fn node(&self, field: String, node: usize) -> Result<()> {
        let n_nodes = self.count() + 1;
        if node < n_nodes {
            Ok(())
        } else {
            Err(Error::invalid(field, node, format!("must be a node index in 0..={} (nodes are 0-based)", n_nodes - 1)))
        }
    }
}

/// A name (of the model, a disc, an AMB or a crack): at most [`MAX_NAME`] characters, none of
/// them a control character.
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

/// The names of the list `list`: each a valid [`name`], not empty, and unique in the list.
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

/// The model's name and the names of its discs, AMBs and cracks (they label outputs).
fn names(spec: &RotorSpec) -> Result<()> {
    name("name".into(), &spec.name)?;
    unique("discs", spec.discs.iter().map(|d| d.name.as_str()))?;
    unique("ambs", spec.ambs.iter().map(|d| d.name.as_str()))?;
    unique("cracks", spec.cracks.iter().map(|d| d.name.as_str()))
}

fn material(m: &MaterialSpec) -> Result<()> {
    YOUNGS_MODULUS.check("material.youngs_modulus", m.youngs_modulus)?;
    if !(m.poisson_ratio > 0.0 && m.poisson_ratio < 0.5) {
        return Err(Error::invalid("material.poisson_ratio", num(m.poisson_ratio), "must be in (0, 0.5)"));
    }
    DENSITY.check("material.density", m.density)?;
    MATERIAL_DAMPING.check("material.material_damping", m.material_damping)
}

/// The shaft's sections, and the elements they make.
fn shaft(sections: &[SectionSpec]) -> Result<Elements> {
    if sections.is_empty() {
        return Err(Error::invalid("shaft", "[]", "needs at least one section"));
    }
    let mut n_el = 0usize;
    let mut el = Elements { diameter: Vec::new(), length: Vec::new() };
    for (i, s) in sections.iter().enumerate() {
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
            el.diameter.push(s.diameter);
            el.length.push(s.element_length);
        }
    }
    Ok(el)
}

fn discs(spec: &RotorSpec, shaft: &Elements) -> Result<()> {
    for (i, d) in spec.discs.iter().enumerate() {
        let f = |s: &str| format!("discs[{i}].{s}");
        shaft.node(f("node"), d.node)?;
        DISC_MASS.check(f("mass"), d.mass)?;
        DISC_INERTIA.check(f("polar_inertia"), d.polar_inertia)?;
        DISC_INERTIA.check(f("diametral_inertia"), d.diametral_inertia)?;
        ECCENTRICITY.check(f("eccentricity"), d.eccentricity)?;
        ANGLE.check(f("eccentricity_angle"), d.eccentricity_angle)?;
    }
    Ok(())
}

/// The AMBs: one per node, each field in range, and a closed-loop stiffness k_i P − k_s clearly
/// positive at the centre (the P gain above [`AMB_STIFFNESS_MARGIN`] over k_s / k_i).
fn ambs(ambs: &[AmbSpec], shaft: &Elements) -> Result<()> {
    for (i, a) in ambs.iter().enumerate() {
        let f = |s: &str| format!("ambs[{i}].{s}");
        shaft.node(f("node"), a.node)?;
        if let Some(j) = ambs[..i].iter().position(|b| b.node == a.node) {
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
    Ok(())
}

/// The linear bearings, then the axial and the torsional supports.
fn supports(spec: &RotorSpec, shaft: &Elements) -> Result<()> {
    for (i, b) in spec.linear_bearings.iter().enumerate() {
        let f = |s: &str| format!("linear_bearings[{i}].{s}");
        shaft.node(f("node"), b.node)?;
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
            shaft.node(format!("{name}[{i}].node"), s.node)?;
            k_range.check(format!("{name}[{i}].stiffness"), s.stiffness)?;
            c_range.check(format!("{name}[{i}].damping"), s.damping)?;
        }
    }
    Ok(())
}

/// The external damping, gravity and the speed.
fn operating_point(spec: &RotorSpec) -> Result<()> {
    MASS_PROPORTIONAL.check("external_damping.mass_proportional", spec.external_damping.mass_proportional)?;
    GRAVITY.check("gravity", spec.gravity)?;
    SPEED.check("speed", spec.speed)
}

fn crack_constants(cc: &CrackConstants) -> Result<()> {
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
    Ok(())
}

/// The cracks: at most [`MAX_CRACKS`], each on an element of its own, within it, and at most half
/// its diameter deep.
fn cracks(cracks: &[CrackSpec], shaft: &Elements) -> Result<()> {
    let n_el = shaft.count();
    if cracks.len() > MAX_CRACKS {
        return Err(Error::invalid(
            "cracks",
            format!("{} cracks", cracks.len()),
            format!("at most {MAX_CRACKS}: each breathing crack adds a closure-line search and a 12x12 element rebuild to every iteration"),
        ));
    }
    for (i, c) in cracks.iter().enumerate() {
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
        let l = shaft.length[c.element - 1];
        let d = shaft.diameter[c.element - 1];
        if !(c.position >= 0.0 && c.position <= l) {
            return Err(Error::invalid(
                f("position"),
                limits::num(c.position),
                format!("must be in [0, {l}] m (the length of element {} (1-based), measured from its node {})", c.element, c.element - 1),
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
        if let Some(j) = cracks[..i].iter().position(|o| o.element == c.element) {
            return Err(Error::invalid(
                f("element"),
                c.element,
                format!("element {} (1-based) already holds cracks[{j}]; one crack per element", c.element),
            ));
        }
    }
    Ok(())
}

//! The model description as it is written in JSON (the "parse" half of parse-then-validate).
//!
//! Every field is in SI units, stated on the field. Unknown fields are rejected. Angles on the
//! rotor (crack and unbalance angles) are measured in the rotor-fixed frame from the reference
//! direction (the mouth of CR1, which points to `+z` at `t = 0`) in the direction of rotation
//! (from `+z` toward `-y`, since the shaft spins about `+x`). See [`super::Rotor::validate`] for
//! the allowed ranges.

use serde::{Deserialize, Serialize};

/// A whole rotor: shaft, discs, supports, bearings, loads and cracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Free-text name, copied into every output.
    pub name: String,
    /// Free-text description, including the source of every assumed value.
    #[serde(default)]
    pub description: String,
    /// Shaft material.
    pub material: MaterialSpec,
    /// Shaft sections, from node 0 (coupling end) along `+x`.
    pub shaft: Vec<SectionSpec>,
    /// Rigid discs.
    #[serde(default)]
    pub discs: Vec<DiscSpec>,
    /// Radial active magnetic bearings.
    #[serde(default)]
    pub ambs: Vec<AmbSpec>,
    /// Linear (spring–damper) radial bearings, for comparisons with conventionally supported rotors.
    #[serde(default)]
    pub linear_bearings: Vec<LinearBearingSpec>,
    /// Axial supports (springs and dampers along x to ground).
    #[serde(default)]
    pub axial_supports: Vec<SupportSpec>,
    /// Torsional supports (springs and dampers about x to the drive, which turns at constant ω).
    #[serde(default)]
    pub torsional_supports: Vec<SupportSpec>,
    /// External (non-rotating) viscous damping, optional.
    #[serde(default)]
    pub external_damping: ExternalDampingSpec,
    /// Gravitational acceleration along `-z` [m/s²]; 0 switches gravity off.
    pub gravity: f64,
    /// Shaft speed ω [rad/s], constant.
    pub speed: f64,
    /// Transverse surface cracks.
    #[serde(default)]
    pub cracks: Vec<CrackSpec>,
    /// The open constants of the crack model (shear factor κ, mode-III factor m, c44 factor);
    /// defaults documented on [`CrackConstants`].
    #[serde(default)]
    pub crack_constants: CrackConstants,
}

/// Isotropic linear-elastic shaft material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio ν [-]; the shear modulus is E / (2 (1 + ν)).
    pub poisson_ratio: f64,
    /// Density ρ [kg/m³].
    pub density: f64,
    /// Material (internal, Kelvin–Voigt) damping coefficient η_V [s]: the rotating shaft's damping
    /// matrix is η_V·K_SH and its circulatory matrix ω·η_V·K_SH·J (equation (1) of the seed paper).
    pub material_damping: f64,
}

/// A run of equal shaft elements with one solid circular cross-section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    /// Number of elements in this run [-].
    pub elements: usize,
    /// Length of each element [m].
    pub element_length: f64,
    /// Outer diameter D [m] (solid shaft).
    pub diameter: f64,
}

/// A rigid axisymmetric disc at a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// Name used in outputs.
    pub name: String,
    /// Node index (0-based; node 0 is the coupling end).
    pub node: usize,
    /// Mass m [kg].
    pub mass: f64,
    /// Polar moment of inertia I_p about the shaft axis [kg·m²].
    pub polar_inertia: f64,
    /// Diametral moment of inertia I_d about a diameter through the centre [kg·m²].
    pub diametral_inertia: f64,
    /// Mass eccentricity ε (unbalance) [m].
    #[serde(default)]
    pub eccentricity: f64,
    /// Rotor-fixed angle of the eccentricity [rad], from CR1's axis in the direction of rotation.
    #[serde(default)]
    pub eccentricity_angle: f64,
}

/// A radial AMB: two opposed electromagnet pairs, one per lateral axis, under PD current control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbSpec {
    /// Name used in outputs.
    pub name: String,
    /// Node of the journal (sensor and actuator collocated) [-].
    pub node: usize,
    /// Turns per electromagnet N [-].
    pub turns: f64,
    /// Pole-face area A of one pole [m²].
    pub pole_area: f64,
    /// Half-angle α between the two poles of a horseshoe and the bearing axis [rad].
    pub pole_angle: f64,
    /// Nominal air gap s0 with the journal centred [m].
    pub nominal_gap: f64,
    /// Bias current i0 in every coil [A].
    pub bias_current: f64,
    /// Upper limit of a coil current [A]; coil currents are limited to 0…max.
    pub max_coil_current: f64,
    /// Proportional gain P of the current controller [A/m].
    pub p_gain: f64,
    /// Derivative gain D of the current controller [A·s/m].
    pub d_gain: f64,
    /// Radial clearance of the backup (touchdown) bearing [m]; reaching it flags the run.
    pub backup_clearance: f64,
    /// Whether the vertical channel adds the static current that carries the bearing's share of
    /// the weight with the journal centred (default true).
    #[serde(default = "default_true")]
    pub gravity_compensation: bool,
}

fn default_true() -> bool {
    true
}

/// A linear spring–damper radial bearing to ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearBearingSpec {
    /// Node [-].
    pub node: usize,
    /// Horizontal stiffness k_yy [N/m].
    pub k_yy: f64,
    /// Vertical stiffness k_zz [N/m].
    pub k_zz: f64,
    /// Horizontal damping c_yy [N·s/m].
    #[serde(default)]
    pub c_yy: f64,
    /// Vertical damping c_zz [N·s/m].
    #[serde(default)]
    pub c_zz: f64,
}

/// A single-direction support (axial [N/m, N·s/m] or torsional [N·m/rad, N·m·s/rad]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// Node [-].
    pub node: usize,
    /// Stiffness [N/m] (axial) or [N·m/rad] (torsional).
    pub stiffness: f64,
    /// Damping [N·s/m] (axial) or [N·m·s/rad] (torsional).
    #[serde(default)]
    pub damping: f64,
}

/// Optional external viscous damping of the non-rotating kind (matrix B of equation (1)).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalDampingSpec {
    /// Mass-proportional coefficient α [1/s]: B += α·M (e.g. surrounding fluid). Default 0.
    #[serde(default)]
    pub mass_proportional: f64,
}

/// A transverse surface crack with a straight front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrackSpec {
    /// Name used in outputs.
    pub name: String,
    /// Element number, 1-based: element e joins nodes e−1 and e [-].
    pub element: usize,
    /// Distance of the crack section from the element's first node (node e−1) [m], 0…element length.
    pub position: f64,
    /// Crack depth a from the surface [m], 0 < a ≤ D/2.
    pub depth: f64,
    /// Rotor-fixed angle of the crack's symmetry axis (its mouth) [rad], from CR1's axis in the
    /// direction of rotation; CR1 itself has 0, CR2 has ψ.
    pub angle: f64,
}

/// The open constants of the crack's strip model (reference `crack-mechanics.md` §3.2, §3.3, §11),
/// part of the model description and logged with results; the mechanics that use them live in
/// `crate::crack`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrackConstants {
    /// Shear factor κ in K_II and K_III of the transverse shear forces [-]. Default 1 (matches the
    /// public ROSS table; 10/9 and 4/3 are other candidates).
    #[serde(default = "one")]
    pub kappa: f64,
    /// Mode-III energy factor m inside (1/E')(K_I² + K_II² + m K_III²) [-]. Default `None` = 1 + ν,
    /// the literature's convention (the exact 1/(2G) energy is m = 1/(1 − ν)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode3_factor: Option<f64>,
    /// Factor on c(M_η, M_η) [-]. Default 1, what (★) gives (32/π); 0.5 reproduces the ROSS table
    /// and `crack_ele_papa.m` (16/π).
    #[serde(default = "one")]
    pub c44_factor: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for CrackConstants {
    fn default() -> Self {
        CrackConstants { kappa: 1.0, mode3_factor: None, c44_factor: 1.0 }
    }
}

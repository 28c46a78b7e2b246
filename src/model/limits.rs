//! The allowed range of every number in a model file, with the reason for each bound.
//!
//! Bounds are wide enough for any rotor from a 1 mm spindle to a 10 m turbine shaft, and narrow
//! enough that every derived quantity stays far inside f64 (EI = E π D⁴/64 ≤ 1e13 · 0.05 · 1e4,
//! forces, the AMB law) and that the dense assembly stays within memory (see [`MAX_ELEMENTS`]).
//! A value outside is refused with the field's name and the range (exit code 2), before anything
//! is computed. [`num`] formats numbers in those messages (no 300-digit numbers).

/// Most shaft elements in total. The assembly is dense: seven n×n f64 matrices with
/// n = 6 (elements + 1), 7 · 1206² · 8 B ≈ 81 MB at 200 elements (peak resident memory of `modes`
/// stays under 1 GB). Time grows faster than memory: `modes` takes 5 s on the 54-element default
/// rig and 4 min on 108 elements on 2 cores (dense complex LUs in the inverse iteration, see
/// `docs/PERFORMANCE.md`). 200 elements of 5 mm still model a 1 m shaft finely.
pub const MAX_ELEMENTS: usize = 200;

/// A closed range `lo..=hi` with its unit and why it is bounded there.
#[derive(Debug, Clone, Copy)]
pub struct Range {
    /// Smallest allowed value (inclusive unless `lo_open`).
    pub lo: f64,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    /// Largest allowed value (inclusive).
    pub hi: f64,
    /// SI unit.
    pub unit: &'static str,
}

const fn closed(lo: f64, hi: f64, unit: &'static str) -> Range {
    Range { lo, lo_open: false, hi, unit }
}

const fn open_lo(lo: f64, hi: f64, unit: &'static str) -> Range {
    Range { lo, lo_open: true, hi, unit }
}

/// Young's modulus: polymers (1e8) to diamond (1.2e12), with margin.
pub const YOUNGS_MODULUS: Range = closed(1e6, 1e13, "Pa");
/// Density: up to osmium (2.3e4) with margin; down to 1e-6 for the massless-shaft idealization of
/// textbook checks (a disc on a shaft of negligible mass, ρ = 1e-3 in the tests).
pub const DENSITY: Range = closed(1e-6, 1e5, "kg/m^3");
/// Kelvin–Voigt coefficient η_V: steel 1e-5 … 1e-3 s; 1 s already makes every mode overdamped.
pub const MATERIAL_DAMPING: Range = closed(0.0, 1.0, "s");
/// Element length: 0.1 mm to 10 m.
pub const ELEMENT_LENGTH: Range = closed(1e-4, 10.0, "m");
/// Shaft diameter: 0.1 mm to 10 m.
pub const DIAMETER: Range = closed(1e-4, 10.0, "m");
/// Disc mass: up to 1000 t (the largest turbine-generator rotors weigh about 300 t).
pub const DISC_MASS: Range = closed(0.0, 1e6, "kg");
/// Disc moments of inertia.
pub const DISC_INERTIA: Range = closed(0.0, 1e7, "kg m^2");
/// Mass eccentricity: up to 0.1 m (ISO 21940 grades give micrometres).
pub const ECCENTRICITY: Range = closed(0.0, 0.1, "m");
/// Rotor-fixed angles: any finite value, but no more than 1000 turns.
pub const ANGLE: Range = closed(-6283.0, 6283.0, "rad");
/// Turns per electromagnet (a coil has at least one; k_m ∝ N² must not underflow).
pub const TURNS: Range = closed(1.0, 1e5, "");
/// Pole-face area: 1 mm² (a micro-bearing) to 1 m².
pub const POLE_AREA: Range = closed(1e-6, 1.0, "m^2");
/// Nominal air gap: AMBs run at 0.2 … 2 mm; 10 µm to 0.1 m keeps 1/s0³ finite.
pub const NOMINAL_GAP: Range = closed(1e-5, 0.1, "m");
/// Bias current: 1 mA to 1 kA.
pub const BIAS_CURRENT: Range = closed(1e-3, 1e3, "A");
/// Coil current limit (must also exceed the bias current).
pub const MAX_COIL_CURRENT: Range = open_lo(0.0, 1e4, "A");
/// Proportional gain.
pub const P_GAIN: Range = closed(0.0, 1e9, "A/m");
/// Derivative gain.
pub const D_GAIN: Range = closed(0.0, 1e6, "A s/m");
/// Support and bearing stiffness (a rigid support is about 1e10 N/m).
pub const STIFFNESS: Range = closed(0.0, 1e13, "N/m");
/// Torsional support stiffness.
pub const TORSIONAL_STIFFNESS: Range = closed(0.0, 1e13, "N m/rad");
/// Support and bearing damping.
pub const DAMPING: Range = closed(0.0, 1e9, "N s/m");
/// Torsional support damping.
pub const TORSIONAL_DAMPING: Range = closed(0.0, 1e9, "N m s/rad");
/// Mass-proportional external damping.
pub const MASS_PROPORTIONAL: Range = closed(0.0, 1e4, "1/s");
/// Gravitational acceleration (0: off; Jupiter is 25 m/s²).
pub const GRAVITY: Range = closed(0.0, 100.0, "m/s^2");
/// Shaft speed: up to 1e5 rad/s (about 1 million rpm, beyond any AMB spindle).
pub const SPEED: Range = closed(0.0, 1e5, "rad/s");
/// Slowest speed of a time simulation: 0.1 rad/s (about 1 rpm); the step is 2π/(ω N), and a
/// slower rotor is quasi-static (use `modes` for its statics).
pub const MIN_SIMULATION_SPEED: f64 = 0.1;
/// Smallest support stiffness that counts as a support in the static-equilibrium check [N/m or
/// N m/rad]: below it the rotor is, to rounding, unsupported.
pub const MIN_SUPPORT_STIFFNESS: f64 = 1.0;
/// Margin of the AMB closed-loop stiffness: k_i P ≥ (1 + margin) k_s. Just above k_s the
/// closed-loop stiffness vanishes, the rotor sags without bound and Newton's method stalls.
pub const AMB_STIFFNESS_MARGIN: f64 = 0.05;
/// Most cracks in one rotor: each breathing crack adds its closure-line search and element
/// rebuild to every Newton iteration (54 cracks took 61 s for 3 revolutions at 64 steps).
pub const MAX_CRACKS: usize = 8;

/// Longest name (discs, bearings, cracks, the model) [characters].
pub const MAX_NAME: usize = 64;

/// A number as error messages show it: plain for ordinary magnitudes, in exponent form otherwise.
pub fn num(v: f64) -> String {
    let plain = format!("{v}");
    if v == 0.0 || (v.is_finite() && (1e-4..1e9).contains(&v.abs()) && plain.len() <= 12) {
        plain
    } else if format!("{v:e}").len() <= 12 {
        format!("{v:e}")
    } else {
        format!("{v:.6e}")
    }
}

impl Range {
    /// Whether `v` is finite and inside.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (if self.lo_open { v > self.lo } else { v >= self.lo }) && v <= self.hi
    }

    /// "must be finite and in [lo, hi] unit".
    pub fn describe(&self) -> String {
        let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
        format!("must be finite and in {}{}, {}]{unit}", if self.lo_open { "(" } else { "[" }, num(self.lo), num(self.hi))
    }

    /// Check `v` for the field `field`.
    pub fn check(&self, field: impl Into<String>, v: f64) -> crate::Result<()> {
        if self.contains(v) {
            Ok(())
        } else {
            Err(crate::Error::invalid(field, num(v), self.describe()))
        }
    }
}

//! `rotorsweep crack-flex` (the 6×6 local flexibility of one crack) and `rotorsweep crack-table`
//! (its breathing cycle under a rotating constant moment).

use super::{emit, Error};
use clap::Args;
use rotorsweep::crack::breathing::{cycle, BreathingPoint};
use rotorsweep::crack::flexibility::Mat6;
use rotorsweep::crack::{CrackConstants, CrackSection};
use rotorsweep::error::Result;
use rotorsweep::model::limits;
use serde::Serialize;

/// Section and material options shared by both commands.
#[derive(Debug, Args)]
pub struct SectionArgs {
    /// Crack depth over shaft diameter a/D, in [0.001, 0.5].
    #[arg(long)]
    pub depth_ratio: f64,
    /// Shaft diameter D [m].
    #[arg(long, default_value_t = 0.02)]
    pub diameter: f64,
    /// Young's modulus E [Pa].
    #[arg(long, default_value_t = 2.1e11)]
    pub youngs_modulus: f64,
    /// Poisson's ratio ν [-].
    #[arg(long, default_value_t = 0.3)]
    pub poisson_ratio: f64,
    /// Shear factor κ [-].
    #[arg(long, default_value_t = 1.0)]
    pub kappa: f64,
    /// Mode-III factor m [-] (default 1 + ν).
    #[arg(long)]
    pub mode3_factor: Option<f64>,
    /// Factor on c(M_η, M_η) [-] (0.5 reproduces the ROSS table).
    #[arg(long, default_value_t = 1.0)]
    pub c44_factor: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

impl SectionArgs {
    fn section(&self) -> Result<CrackSection> {
        // Below a/D = 1e-3 the crack changes the stiffness by less than 1e-8 and the breathing
        // function (1 − k)/(1 − k_open) is a ratio of rounding errors.
        if !(self.depth_ratio >= 1e-3 && self.depth_ratio <= 0.5) {
            return Err(Error::invalid(
                "--depth-ratio",
                limits::num(self.depth_ratio),
                "must be in [0.001, 0.5] (the strip model is valid up to half the diameter; shallower cracks are numerically invisible)",
            ));
        }
        limits::DIAMETER.check("--diameter", self.diameter)?;
        limits::YOUNGS_MODULUS.check("--youngs-modulus", self.youngs_modulus)?;
        if !(self.poisson_ratio > 0.0 && self.poisson_ratio < 0.5) {
            return Err(Error::invalid("--poisson-ratio", limits::num(self.poisson_ratio), "must be in (0, 0.5)"));
        }
        if !(self.kappa >= 0.0 && self.kappa <= 2.0) {
            return Err(Error::invalid("--kappa", limits::num(self.kappa), "must be in [0, 2]"));
        }
        if let Some(m) = self.mode3_factor {
            if !(m > 0.0 && m <= 3.0) {
                return Err(Error::invalid("--mode3-factor", limits::num(m), "must be in (0, 3]"));
            }
        }
        if !(self.c44_factor > 0.0 && self.c44_factor <= 2.0) {
            return Err(Error::invalid("--c44-factor", limits::num(self.c44_factor), "must be in (0, 2]"));
        }
        Ok(CrackSection {
            radius: 0.5 * self.diameter,
            depth: self.depth_ratio * self.diameter,
            e: self.youngs_modulus,
            nu: self.poisson_ratio,
            constants: CrackConstants { kappa: self.kappa, mode3_factor: self.mode3_factor, c44_factor: self.c44_factor },
        })
    }
}

/// Arguments of `rotorsweep crack-flex`.
#[derive(Debug, Args)]
pub struct FlexArgs {
    /// Section, material, constants.
    #[command(flatten)]
    pub section: SectionArgs,
    /// Open part of the crack edge FROM:TO in units of the half-width b (x/b, −1 ≤ FROM < TO ≤ 1);
    /// default fully open.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_open)]
    pub open: Option<(f64, f64)>,
}

/// `FROM:TO` positions x/b along the crack edge (a clap value parser).
fn parse_open(s: &str) -> std::result::Result<(f64, f64), String> {
    let bad = || "must be FROM:TO with -1 <= FROM < TO <= 1 (positions x/b along the crack edge), e.g. -1:0".to_string();
    let p: Vec<&str> = s.split(':').map(str::trim).collect();
    let [u1, u2] = p.as_slice() else { return Err(bad()) };
    let (u1, u2): (f64, f64) = (u1.parse().map_err(|_| bad())?, u2.parse().map_err(|_| bad())?);
    if !(u1 >= -1.0 && u2 <= 1.0 && u1 < u2) {
        return Err(bad());
    }
    Ok((u1, u2))
}

/// Arguments of `rotorsweep crack-table`.
#[derive(Debug, Args)]
pub struct TableArgs {
    /// Section, material, constants.
    #[command(flatten)]
    pub section: SectionArgs,
    /// Angle step [deg] of the cycle 0…360.
    #[arg(long, default_value_t = 5.0)]
    pub step: f64,
    /// Element length l [m] for the stiffness ratios (default: D, as the reference's §7.3).
    #[arg(long)]
    pub element_length: Option<f64>,
}

/// Order of the 6×6 matrices.
pub const ORDER: [&str; 6] = ["F_xi", "F_eta", "F_z", "M_xi", "M_eta", "M_z"];

#[derive(Debug, Serialize)]
struct FlexOut {
    order: [&'static str; 6],
    units: &'static str,
    depth_ratio: f64,
    diameter_m: f64,
    open: (f64, f64),
    constants: CrackConstants,
    mode3_factor_used: f64,
    si: [[f64; 6]; 6],
    dimensionless: [[f64; 6]; 6],
}

fn rows(m: &Mat6) -> [[f64; 6]; 6] {
    let mut r = [[0.0; 6]; 6];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    r
}

/// `rotorsweep crack-flex`.
pub fn run_flex(a: &FlexArgs) -> Result<()> {
    let sec = a.section.section()?;
    let (u1, u2) = a.open.unwrap_or((-1.0, 1.0));
    let b = sec.half_width();
    let c = sec.flexibility_interval(u1 * b, u2 * b);
    let cd = sec.dimensionless(&c);
    let out = FlexOut {
        order: ORDER,
        units: "si: m/N (force-force), 1/N (force-moment), 1/(N m) (moment-moment); dimensionless: c * E' * R^n, n = 1, 2, 3",
        depth_ratio: a.section.depth_ratio,
        diameter_m: a.section.diameter,
        open: (u1, u2),
        constants: sec.constants,
        mode3_factor_used: sec.mode3(),
        si: rows(&c),
        dimensionless: rows(&cd),
    };
    emit(a.section.json, &out, |o| {
        use std::fmt::Write;
        let mut s = format!(
            "crack a/D = {} on D = {} m, open x/b in [{u1}, {u2}], kappa = {}, m = {}, c44 factor = {}\n",
            o.depth_ratio, o.diameter_m, o.constants.kappa, o.mode3_factor_used, o.constants.c44_factor
        );
        for (name, m) in [("SI", &o.si), ("dimensionless c E' R^n", &o.dimensionless)] {
            let _ = writeln!(s, "\n{name} [order {}]:", ORDER.join(", "));
            for (label, row) in ORDER.iter().zip(m) {
                let row: Vec<String> = row.iter().map(|v| format!("{v:>13.5e}")).collect();
                let _ = writeln!(s, "{label:>6} {}", row.join(" "));
            }
        }
        s
    })
}

#[derive(Debug, Serialize)]
struct TableOut {
    depth_ratio: f64,
    diameter_m: f64,
    element_length_m: f64,
    constants: CrackConstants,
    closure_onset_deg: f64,
    full_closure_deg: f64,
    points: Vec<BreathingPoint>,
}

/// `rotorsweep crack-table`.
pub fn run_table(a: &TableArgs) -> Result<()> {
    let sec = a.section.section()?;
    // At least 0.1 deg: 3601 points of the cycle, each a closure line and two strip integrals.
    if !(a.step.is_finite() && (0.1..=90.0).contains(&a.step)) {
        return Err(Error::invalid("--step", limits::num(a.step), "must be finite and in [0.1, 90] deg"));
    }
    let l = a.element_length.unwrap_or(a.section.diameter);
    limits::ELEMENT_LENGTH.check("--element-length", l)?;
    let n = (360.0 / a.step).round() as usize;
    let angles: Vec<f64> = (0..=n).map(|k| (k as f64 * a.step).min(360.0)).collect();
    let pts = cycle(&sec, l, &angles)?;
    let abar = 2.0 * a.section.depth_ratio;
    let onset = ((1.0 - abar) / (abar * (2.0 - abar)).sqrt()).atan().to_degrees();
    let out = TableOut {
        depth_ratio: a.section.depth_ratio,
        diameter_m: a.section.diameter,
        element_length_m: l,
        constants: sec.constants,
        closure_onset_deg: onset,
        full_closure_deg: 180.0 - onset,
        points: pts,
    };
    emit(a.section.json, &out, |out| {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "breathing of a crack a/D = {} under a rotating moment (0 deg: crack fully open); closure starts at {:.3} deg, complete at {:.3} deg",
            out.depth_ratio, out.closure_onset_deg, out.full_closure_deg
        );
        let _ = writeln!(s, "stiffness of an element of length {} m, in units of the intact EI/l", out.element_length_m);
        let _ = writeln!(
            s,
            "{:>7} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8} {:>6}",
            "angle", "open", "x_c/b", "k_xixi", "k_etaeta", "k_xieta", "f", "cosine", "switch"
        );
        // Print rounding noise of exact zeros (closed crack, symmetric open region) as 0.
        let z = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
        for p in &out.points {
            let xc = p.closure_line.map(|v| format!("{v:>8.4}")).unwrap_or_else(|| format!("{:>8}", "-"));
            let _ = writeln!(
                s,
                "{:>7.1} {:>8.4} {xc} {:>9.5} {:>9.5} {:>9.5} {:>8.5} {:>8.5} {:>6.1}",
                p.angle_deg,
                z(p.open_fraction),
                z(p.k_xixi),
                z(p.k_etaeta),
                z(p.k_xieta),
                z(p.breathing),
                z(p.cosine_model),
                p.switching_model
            );
        }
        s
    })
}

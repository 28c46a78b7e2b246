//! `rotorsweep modes`: undamped modes, damped modes at the speed (AMBs linearized at the gravity
//! operating point), critical speeds, and optionally a Campbell table, as text or JSON.

use super::{load_model, parse_range};
use crate::error::{Error, Result};
use crate::modal::{self, CriticalSpeed, ModeKind};
use crate::model::assembly::{Assembly, LinearSystem};
use crate::model::statics::equilibrium;
use crate::model::Rotor;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `rotorsweep modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// Model file (JSON); default: the embedded seed-paper rig.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Speed for the damped modes [rad/s]; default: the model's `speed`.
    #[arg(long)]
    pub speed: Option<f64>,
    /// Campbell table over FROM:TO:N speeds [rad/s].
    #[arg(long)]
    pub campbell: Option<String>,
    /// Number of modes to list (1..=100).
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// One undamped mode in the report.
#[derive(Debug, Serialize)]
pub struct UndampedOut {
    /// 1-based index.
    pub index: usize,
    /// Natural frequency [Hz].
    pub frequency_hz: f64,
    /// Natural angular frequency [rad/s].
    pub omega_rad_s: f64,
    /// Dominant motion.
    pub kind: ModeKind,
}

/// One damped mode in the report.
#[derive(Debug, Serialize)]
pub struct DampedOut {
    /// 1-based index.
    pub index: usize,
    /// Damped natural frequency Im λ/2π [Hz].
    pub frequency_hz: f64,
    /// Undamped-equivalent natural frequency |λ|/2π [Hz].
    pub natural_frequency_hz: f64,
    /// Damping ratio −Re λ/|λ| [-].
    pub damping_ratio: f64,
    /// Dominant motion.
    pub kind: ModeKind,
    /// Whirl ratio (+1 circular forward, −1 circular backward, 0 planar) [-].
    pub whirl_ratio: f64,
    /// Real part of λ [1/s].
    pub eigenvalue_re: f64,
    /// Imaginary part of λ [rad/s].
    pub eigenvalue_im: f64,
}

/// Static operating point of one AMB.
#[derive(Debug, Serialize)]
pub struct AmbStaticOut {
    /// Bearing name.
    pub name: String,
    /// Node.
    pub node: usize,
    /// Vertical force on the rotor [N] (+ up).
    pub force_z_n: f64,
    /// Static vertical control current [A].
    pub current_z_a: f64,
    /// Current stiffness [N/A].
    pub k_i: f64,
    /// Negative stiffness, horizontal [N/m].
    pub k_s_y: f64,
    /// Negative stiffness, vertical (grows with the static current) [N/m].
    pub k_s_z: f64,
    /// Closed-loop stiffness horizontal / vertical [N/m].
    pub k_eff_y: f64,
    /// Closed-loop vertical stiffness [N/m].
    pub k_eff_z: f64,
    /// Closed-loop damping [N·s/m].
    pub c_eff: f64,
    /// Vertical journal displacement at equilibrium [m].
    pub journal_z_m: f64,
}

/// One Campbell row.
#[derive(Debug, Serialize)]
pub struct CampbellOut {
    /// Speed [rad/s].
    pub speed_rad_s: f64,
    /// Modes at this speed.
    pub modes: Vec<DampedOut>,
}

/// The whole report.
#[derive(Debug, Serialize)]
pub struct ModesReport {
    /// Model name.
    pub model: String,
    /// Number of DOFs.
    pub n_dof: usize,
    /// Total mass [kg].
    pub total_mass_kg: f64,
    /// Speed of the damped modes [rad/s].
    pub speed_rad_s: f64,
    /// AMB operating points.
    pub ambs: Vec<AmbStaticOut>,
    /// Undamped modes (AMBs linearized, no damping, no gyroscopics).
    pub undamped: Vec<UndampedOut>,
    /// Damped modes at `speed_rad_s`.
    pub damped: Vec<DampedOut>,
    /// Lateral critical speeds (1X crossings), ascending.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Campbell table, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campbell: Option<Vec<CampbellOut>>,
}

fn damped_out(modes: &[modal::DampedMode]) -> Vec<DampedOut> {
    modes
        .iter()
        .enumerate()
        .map(|(i, m)| DampedOut {
            index: i + 1,
            frequency_hz: m.frequency_hz,
            natural_frequency_hz: m.natural_frequency_hz,
            damping_ratio: m.damping_ratio,
            kind: m.kind,
            whirl_ratio: m.whirl,
            eigenvalue_re: m.eigenvalue.re,
            eigenvalue_im: m.eigenvalue.im,
        })
        .collect()
}

/// Compute the report (used by the CLI and the tests).
pub fn report(rotor: &Rotor, speed: f64, count: usize, campbell: Option<(f64, f64, usize)>) -> Result<ModesReport> {
    if !(speed.is_finite() && speed >= 0.0) {
        return Err(Error::invalid("--speed", speed, "must be finite and >= 0 rad/s"));
    }
    if !(1..=100).contains(&count) {
        return Err(Error::invalid("--count", count, "must be in 1..=100"));
    }
    let asm = Assembly::new(rotor);
    let st = equilibrium(rotor, &asm)?;
    let ambs = rotor
        .spec
        .ambs
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let (ly, lz) = st.ambs[i];
            AmbStaticOut {
                name: a.name.clone(),
                node: a.node,
                force_z_n: st.force_z[i],
                current_z_a: st.current_z[i],
                k_i: lz.k_i,
                k_s_y: ly.k_s,
                k_s_z: lz.k_s,
                k_eff_y: ly.k_eff,
                k_eff_z: lz.k_eff,
                c_eff: lz.c_eff,
                journal_z_m: st.q[crate::model::dof::index(a.node, crate::model::dof::UZ)],
            }
        })
        .collect();
    let sys0 = LinearSystem::new(rotor, &asm, 0.0, &st.ambs);
    let undamped = modal::undamped_modes(&sys0.m, &sys0.k, count)?
        .into_iter()
        .enumerate()
        .map(|(i, m)| UndampedOut { index: i + 1, frequency_hz: m.frequency_hz, omega_rad_s: m.omega, kind: m.kind })
        .collect();
    let damped = damped_out(&modal::damped_modes(&LinearSystem::new(rotor, &asm, speed, &st.ambs), count)?);
    let critical_speeds = modal::critical_speeds(rotor, &asm, &st, 4)?;
    let campbell = match campbell {
        None => None,
        Some((from, to, n)) => {
            let speeds: Vec<f64> = (0..n).map(|i| from + (to - from) * i as f64 / (n - 1) as f64).collect();
            let rows = modal::campbell(rotor, &asm, &st, &speeds, count)?;
            Some(rows.iter().map(|r| CampbellOut { speed_rad_s: r.speed, modes: damped_out(&r.modes) }).collect())
        }
    };
    Ok(ModesReport {
        model: rotor.spec.name.clone(),
        n_dof: rotor.n_dof(),
        total_mass_kg: rotor.total_mass(),
        speed_rad_s: speed,
        ambs,
        undamped,
        damped,
        critical_speeds,
        campbell,
    })
}

/// Text tables of a report.
pub fn render_text(r: &ModesReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "model {}: {} DOFs, total mass {:.3} kg", r.model, r.n_dof, r.total_mass_kg);
    for a in &r.ambs {
        let _ = writeln!(
            s,
            "  {} (node {}): F_z {:.2} N, i_c0 {:.4} A, k_i {:.1} N/A, k_s y/z {:.4e}/{:.4e} N/m, k_eff y/z {:.4e}/{:.4e} N/m, c_eff {:.1} N s/m, journal z {:.2e} m",
            a.name, a.node, a.force_z_n, a.current_z_a, a.k_i, a.k_s_y, a.k_s_z, a.k_eff_y, a.k_eff_z, a.c_eff, a.journal_z_m
        );
    }
    let _ = writeln!(s, "\nundamped modes (0 rad/s, AMBs linearized, no damping):");
    let _ = writeln!(s, "{:>4} {:>16} {:>16}  kind", "#", "f [Hz]", "omega [rad/s]");
    for m in &r.undamped {
        let _ = writeln!(s, "{:>4} {:>16.9} {:>16.9}  {}", m.index, m.frequency_hz, m.omega_rad_s, m.kind.label());
    }
    let _ = writeln!(s, "\ndamped modes at {} rad/s:", r.speed_rad_s);
    let _ = writeln!(s, "{:>4} {:>16} {:>16} {:>12} {:>8}  kind", "#", "f_d [Hz]", "f_n [Hz]", "zeta", "whirl");
    for m in &r.damped {
        let _ = writeln!(
            s,
            "{:>4} {:>16.9} {:>16.9} {:>12.6} {:>8.3}  {}",
            m.index,
            m.frequency_hz,
            m.natural_frequency_hz,
            m.damping_ratio,
            m.whirl_ratio,
            m.kind.label()
        );
    }
    let _ = writeln!(s, "\nlateral critical speeds (1X):");
    for c in &r.critical_speeds {
        let _ = writeln!(s, "  {:>12.4} rad/s {:>10.1} rpm  {} (zeta {:.4})", c.speed_rad_s, c.speed_rpm, c.kind.label(), c.damping_ratio);
    }
    if let Some(rows) = &r.campbell {
        let _ = writeln!(s, "\nCampbell table: damped frequencies [Hz] (kind) per speed [rad/s]");
        for row in rows {
            let _ = write!(s, "{:>10.3}", row.speed_rad_s);
            for m in &row.modes {
                let tag = match m.kind {
                    ModeKind::ForwardWhirl => "F",
                    ModeKind::BackwardWhirl => "B",
                    ModeKind::LateralY => "Y",
                    ModeKind::LateralZ => "Z",
                    ModeKind::Axial => "A",
                    ModeKind::Torsional => "T",
                };
                let _ = write!(s, " {:>11.4}{tag}", m.frequency_hz);
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "(F forward, B backward, Y/Z planar lateral, A axial, T torsional)");
    }
    s
}

/// `rotorsweep modes`.
pub fn run(a: &ModesArgs) -> Result<()> {
    let rotor = load_model(&a.model)?;
    let speed = a.speed.unwrap_or(rotor.spec.speed);
    let campbell = a.campbell.as_deref().map(|s| parse_range("--campbell", s)).transpose()?;
    let r = report(&rotor, speed, a.count, campbell)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r).map_err(|e| Error::Numerical(e.to_string()))?);
    } else {
        print!("{}", render_text(&r));
    }
    Ok(())
}

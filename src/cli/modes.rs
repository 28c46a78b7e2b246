//! `rotorsweep modes`: undamped modes, damped modes at the speed (AMBs linearized at the gravity
//! operating point), critical speeds, and optionally a Campbell table, as text or JSON.

use super::{emit, load_model, SpeedRange};
use clap::Args;
use rotorsweep::error::Result;
use rotorsweep::modal::{self, ModalReport, ModeKind};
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
    /// Campbell table over N equally spaced speeds FROM:TO [rad/s] (0 <= FROM < TO <= 1e5, 2 <= N <= 500).
    #[arg(long, allow_hyphen_values = true, value_parser = SpeedRange::parse)]
    pub campbell: Option<SpeedRange>,
    /// Number of modes to list (1..=100).
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Text tables of a report.
pub fn render_text(r: &ModalReport) -> String {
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
    if !r.rigid_body_modes.is_empty() {
        let kinds: Vec<&str> = r.rigid_body_modes.iter().map(|k| k.label()).collect();
        let _ = writeln!(
            s,
            "free rotor: no {} support, rigid-body mode(s) at 0 Hz (statics on the supported subspace; no load excites them)",
            kinds.join(" and no ")
        );
    }
    let _ = writeln!(s, "\nundamped modes (0 rad/s, AMBs linearized, no damping):");
    let _ = writeln!(s, "{:>4} {:>16} {:>16}  kind", "#", "f [Hz]", "omega [rad/s]");
    for (i, m) in r.undamped.iter().enumerate() {
        let rigid = if m.rigid_body { " (rigid body)" } else { "" };
        let _ = writeln!(s, "{:>4} {:>16.9} {:>16.9}  {}{rigid}", i + 1, m.frequency_hz, m.omega, m.kind.label());
    }
    let _ = writeln!(s, "\ndamped modes at {} rad/s:", r.speed_rad_s);
    let _ = writeln!(s, "{:>4} {:>16} {:>16} {:>12} {:>8}  kind", "#", "f_d [Hz]", "f_n [Hz]", "zeta", "whirl");
    for (i, m) in r.damped.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:>4} {:>16.9} {:>16.9} {:>12.6} {:>8.3}  {}",
            i + 1,
            m.frequency_hz,
            m.natural_frequency_hz,
            m.damping_ratio,
            m.whirl,
            m.kind.label()
        );
    }
    if r.stability.stable {
        let _ = writeln!(
            s,
            "stable at {} rad/s (lowest {} damped modes checked, min zeta {:.6})",
            r.speed_rad_s, r.stability.checked_modes, r.stability.min_damping_ratio
        );
    } else {
        let list: Vec<String> = r
            .stability
            .unstable_modes
            .iter()
            .map(|m| format!("{:.4} Hz {} (zeta {:.4})", m.frequency_hz, m.kind.label(), m.damping_ratio))
            .collect();
        let _ = writeln!(s, "WARNING: UNSTABLE at {} rad/s: {} grow(s) (zeta < 0)", r.speed_rad_s, list.join(", "));
    }
    let _ = writeln!(s, "\nlateral critical speeds (1X):");
    for c in &r.critical_speeds {
        let _ = writeln!(s, "  {:>12.4} rad/s {:>10.1} rpm  {} (zeta {:.4})", c.speed_rad_s, c.speed_rpm, c.kind.label(), c.damping_ratio);
    }
    if let Some(rows) = &r.campbell {
        let _ = writeln!(s, "\nCampbell table: damped frequencies [Hz] (kind) per speed [rad/s]");
        for row in rows {
            let _ = write!(s, "{:>10.3}", row.speed);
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
        match r.instability_onset_rad_s {
            Some(Some(w)) => {
                let _ = writeln!(s, "WARNING: instability onset at {w:.4} rad/s (a damped mode reaches zeta = 0)");
            }
            _ => {
                let _ =
                    writeln!(s, "stable over the whole range (lowest {} damped modes checked at every speed)", r.stability.checked_modes);
            }
        }
    }
    s
}

/// `rotorsweep modes`.
pub fn run(a: &ModesArgs) -> Result<()> {
    let rotor = load_model(&a.model)?;
    let speed = a.speed.unwrap_or(rotor.spec.speed);
    let speeds = a.campbell.map(|r| r.speeds());
    let r = modal::analyze(&rotor, speed, a.count, speeds.as_deref())?;
    emit(a.json, &r, render_text)
}

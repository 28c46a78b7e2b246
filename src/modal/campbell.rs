//! Campbell table (damped modes versus speed) and critical speeds (intersections of the lateral
//! damped natural frequencies with the 1X line, forward and backward).

use super::damped::{damped_modes, track, DampedMode};
use super::ModeKind;
use crate::error::Result;
use crate::model::assembly::{Assembly, LinearSystem};
use crate::model::statics::StaticState;
use crate::model::Rotor;
use serde::Serialize;

/// The damped modes at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct CampbellRow {
    /// Speed ω [rad/s].
    #[serde(rename = "speed_rad_s")]
    pub speed: f64,
    /// Modes, sorted by damped frequency.
    pub modes: Vec<DampedMode>,
}

/// Damped modes at each speed (AMBs linearized at the static operating point `st`).
pub fn campbell(rotor: &Rotor, asm: &Assembly, st: &StaticState, speeds: &[f64], count: usize) -> Result<Vec<CampbellRow>> {
    speeds.iter().map(|&w| Ok(CampbellRow { speed: w, modes: damped_modes(&LinearSystem::new(rotor, asm, w, &st.ambs), count)? })).collect()
}

/// A critical speed: ω at which a lateral damped natural frequency equals ω.
#[derive(Debug, Clone, Serialize)]
pub struct CriticalSpeed {
    /// Critical speed [rad/s].
    pub speed_rad_s: f64,
    /// Critical speed [rev/min].
    pub speed_rpm: f64,
    /// Kind of the mode at the crossing.
    pub kind: ModeKind,
    /// Damping ratio of the mode at the crossing [-].
    pub damping_ratio: f64,
}

/// Critical speeds of the lowest `count` lateral modes, each by fixed-point iteration
/// ω_{k+1} = Im λ(ω_k) on the tracked mode (converges when |dω_d/dΩ| < 1, which holds except
/// for extreme gyroscopic stiffening), falling back to secant steps otherwise. Sorted ascending.
pub fn critical_speeds(rotor: &Rotor, asm: &Assembly, st: &StaticState, count: usize) -> Result<Vec<CriticalSpeed>> {
    let sys0 = LinearSystem::new(rotor, asm, 0.0, &st.ambs);
    // More modes than asked for, so that `count` lateral ones are among them.
    let modes0 = damped_modes(&sys0, 3 * count + 4)?;
    let mut out = Vec::new();
    for m0 in modes0.iter().filter(|m| m.kind.is_lateral()).take(count) {
        let mut mode = m0.clone();
        let mut w = mode.eigenvalue.im;
        let mut prev: Option<(f64, f64)> = None; // (ω, g(ω) = ω_d − ω)
        for _ in 0..60 {
            mode = track(&LinearSystem::new(rotor, asm, w, &st.ambs), &mode);
            let g = mode.eigenvalue.im - w;
            if g.abs() <= 1e-10 * w.abs().max(1.0) {
                break;
            }
            let next = match prev {
                Some((wp, gp)) if (g - gp).abs() > 0.0 && (g.abs() >= 0.5 * gp.abs()) => w - g * (w - wp) / (g - gp),
                _ => w + g,
            };
            prev = Some((w, g));
            w = next.max(0.0);
        }
        let two_pi = 2.0 * std::f64::consts::PI;
        // The whirl direction at the crossing decides the label; planar modes keep theirs.
        out.push(CriticalSpeed { speed_rad_s: w, speed_rpm: w * 60.0 / two_pi, kind: mode.kind, damping_ratio: mode.damping_ratio });
    }
    out.sort_by(|a, b| a.speed_rad_s.total_cmp(&b.speed_rad_s));
    Ok(out)
}

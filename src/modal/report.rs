//! The modal report of a rotor, as the `modes` command prints it: the static operating point of
//! every AMB, undamped modes, damped modes at a speed, lateral critical speeds and optionally a
//! Campbell table. A library function, so that tests and benches use it without the CLI.

use super::{campbell, critical_speeds, damped_modes, undamped_modes, CampbellRow, CriticalSpeed, DampedMode, UndampedMode};
use crate::error::{Error, Result};
use crate::model::assembly::{Assembly, LinearSystem};
use crate::model::dof::{index, UZ};
use crate::model::statics::equilibrium;
use crate::model::Rotor;
use serde::Serialize;

/// Static operating point of one AMB.
#[derive(Debug, Clone, Serialize)]
pub struct AmbStatic {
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
    /// Closed-loop horizontal stiffness [N/m].
    pub k_eff_y: f64,
    /// Closed-loop vertical stiffness [N/m].
    pub k_eff_z: f64,
    /// Closed-loop damping [N·s/m].
    pub c_eff: f64,
    /// Vertical journal displacement at equilibrium [m].
    pub journal_z_m: f64,
}

/// The whole modal report.
#[derive(Debug, Clone, Serialize)]
pub struct ModalReport {
    /// Model name.
    pub model: String,
    /// Number of DOFs.
    pub n_dof: usize,
    /// Total mass [kg].
    pub total_mass_kg: f64,
    /// Speed of the damped modes [rad/s].
    pub speed_rad_s: f64,
    /// AMB operating points.
    pub ambs: Vec<AmbStatic>,
    /// Undamped modes (AMBs linearized, no damping, no gyroscopics).
    pub undamped: Vec<UndampedMode>,
    /// Damped modes at `speed_rad_s`.
    pub damped: Vec<DampedMode>,
    /// Lateral critical speeds (1X crossings), ascending.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Campbell table, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campbell: Option<Vec<CampbellRow>>,
}

/// The modal report of `rotor` with the damped modes at `speed` [rad/s], `count` modes per list
/// (1..=100) and a Campbell table at `campbell_speeds` [rad/s] when given.
pub fn analyze(rotor: &Rotor, speed: f64, count: usize, campbell_speeds: Option<&[f64]>) -> Result<ModalReport> {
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
            AmbStatic {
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
                journal_z_m: st.q[index(a.node, UZ)],
            }
        })
        .collect();
    let sys0 = LinearSystem::new(rotor, &asm, 0.0, &st.ambs);
    let undamped = undamped_modes(&sys0.m, &sys0.k, count)?;
    let damped = damped_modes(&LinearSystem::new(rotor, &asm, speed, &st.ambs), count)?;
    let critical_speeds = critical_speeds(rotor, &asm, &st, 4)?;
    let campbell = campbell_speeds.map(|speeds| campbell(rotor, &asm, &st, speeds, count)).transpose()?;
    Ok(ModalReport {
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

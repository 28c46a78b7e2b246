//! The modal report of a rotor, as the `modes` command prints it: the static operating point of
//! every AMB, undamped modes, damped modes at a speed, lateral critical speeds and optionally a
//! Campbell table. A library function, so that tests and benches use it without the CLI.

use super::{campbell, critical_speeds, damped_modes, undamped_modes, CampbellRow, CriticalSpeed, DampedMode, UndampedMode};
use crate::error::{Error, Result};
use crate::model::assembly::{Assembly, LinearSystem};
use crate::model::dof::{index, UZ};
use crate::model::rigid::{free_directions, RigidKind};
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
    /// Free directions (no axial or torsional support): one rigid-body mode each, at 0 Hz, listed
    /// among the undamped modes with `rigid_body: true`; not in the damped list (λ = 0 does not
    /// oscillate) nor in the stability check. Empty for a rotor supported in every direction.
    pub rigid_body_modes: Vec<RigidKind>,
    /// Undamped modes (AMBs linearized, no damping, no gyroscopics).
    pub undamped: Vec<UndampedMode>,
    /// Damped modes at `speed_rad_s`.
    pub damped: Vec<DampedMode>,
    /// Lateral critical speeds (1X crossings), ascending.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Stability of the operating point at `speed_rad_s` (the lowest [`STABILITY_MODES`] damped
    /// modes at least, listed or not).
    pub stability: Stability,
    /// Campbell table, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campbell: Option<Vec<CampbellRow>>,
    /// With a Campbell table: the lowest speed of its range at which a checked mode becomes
    /// unstable (ζ < 0) [rad/s], located by bisection between the table's speeds to 1e-6 of their
    /// spacing; `null` when every row is stable.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instability_onset_rad_s: Option<Option<f64>>,
}

/// Damped modes checked for stability at every speed, at least: internal-damping instability
/// hits forward modes below the running speed, which are among the lowest 20 for any sane mesh.
pub const STABILITY_MODES: usize = 20;

/// A damped mode with ζ < 0.
#[derive(Debug, Clone, Serialize)]
pub struct UnstableMode {
    /// Damped natural frequency [Hz].
    pub frequency_hz: f64,
    /// Damping ratio [-] (< 0).
    pub damping_ratio: f64,
    /// Kind of the mode.
    pub kind: super::ModeKind,
}

/// Linear stability at one speed: a damped mode with ζ < 0 grows (internal-damping whirl above
/// the first critical speed, or a destabilizing AMB setting).
#[derive(Debug, Clone, Serialize)]
pub struct Stability {
    /// No checked mode has ζ < 0.
    pub stable: bool,
    /// How many of the lowest damped modes were checked.
    pub checked_modes: usize,
    /// Smallest damping ratio among them [-].
    pub min_damping_ratio: f64,
    /// The modes with ζ < 0.
    pub unstable_modes: Vec<UnstableMode>,
}

impl Stability {
    /// Of a list of damped modes.
    pub fn of(modes: &[DampedMode]) -> Self {
        let unstable_modes: Vec<UnstableMode> = modes
            .iter()
            .filter(|m| m.damping_ratio < 0.0)
            .map(|m| UnstableMode { frequency_hz: m.frequency_hz, damping_ratio: m.damping_ratio, kind: m.kind })
            .collect();
        Stability { stable: unstable_modes.is_empty(), checked_modes: modes.len(), min_damping_ratio: min_zeta(modes), unstable_modes }
    }
}

fn min_zeta(modes: &[DampedMode]) -> f64 {
    modes.iter().map(|m| m.damping_ratio).fold(f64::INFINITY, f64::min)
}

/// The `count` lowest modes by natural frequency, sorted by damped frequency (the selection of
/// [`damped_modes`]).
fn lowest(mut modes: Vec<DampedMode>, count: usize) -> Vec<DampedMode> {
    modes.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
    modes.truncate(count);
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    modes
}

/// The lowest speed of a Campbell table at which min ζ turns negative, by bisection between the
/// last stable and the first unstable row.
fn onset(
    rotor: &Rotor,
    asm: &Assembly,
    st: &crate::model::statics::StaticState,
    rows: &[CampbellRow],
    n_check: usize,
) -> Result<Option<f64>> {
    let Some(first) = rows.iter().position(|r| min_zeta(&r.modes) < 0.0) else { return Ok(None) };
    if first == 0 {
        return Ok(Some(rows[0].speed));
    }
    let (mut lo, mut hi) = (rows[first - 1].speed, rows[first].speed);
    let tol = 1e-6 * (hi - lo);
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if min_zeta(&damped_modes(&LinearSystem::new(rotor, asm, mid, &st.ambs), n_check)?) < 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(hi))
}

/// The modal report of `rotor` with the damped modes at `speed` [rad/s], `count` modes per list
/// (1..=100) and a Campbell table at `campbell_speeds` [rad/s] when given.
pub fn analyze(rotor: &Rotor, speed: f64, count: usize, campbell_speeds: Option<&[f64]>) -> Result<ModalReport> {
    crate::model::limits::SPEED.check("--speed", speed)?;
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
    let n_check = count.max(STABILITY_MODES);
    let checked = damped_modes(&LinearSystem::new(rotor, &asm, speed, &st.ambs), n_check)?;
    let stability = Stability::of(&checked);
    let damped = lowest(checked, count);
    let critical_speeds = critical_speeds(rotor, &asm, &st, 4)?;
    let (campbell, instability_onset_rad_s) = match campbell_speeds {
        None => (None, None),
        Some(speeds) => {
            let rows = campbell(rotor, &asm, &st, speeds, n_check)?;
            let onset = onset(rotor, &asm, &st, &rows, n_check)?;
            let rows = rows.into_iter().map(|r| CampbellRow { speed: r.speed, modes: lowest(r.modes, count) }).collect();
            (Some(rows), Some(onset))
        }
    };
    Ok(ModalReport {
        model: rotor.spec.name.clone(),
        n_dof: rotor.n_dof(),
        total_mass_kg: rotor.total_mass(),
        speed_rad_s: speed,
        ambs,
        rigid_body_modes: free_directions(rotor),
        undamped,
        damped,
        critical_speeds,
        stability,
        campbell,
        instability_onset_rad_s,
    })
}

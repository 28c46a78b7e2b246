//! The result of one case, the document `simulate --json` writes (and `compare`, `paper` and
//! `validate` embed): the case (model, ψ, depths, crack mode, speed), how the run went (step,
//! record, status, counters, wall time) and the harmonics per position, SI units throughout;
//! its text form ([`render_case`]) and its exit status ([`CaseReport::flag`]).
//!
//! The document is read back by the same type (`Deserialize`): `identify --measured` takes a
//! `simulate --json` document as clean measured values, so the schema it reads is the one
//! written here, never spelt a second time. A document cut down to what a measurement needs (the
//! speed, the status and its flags, the positions' harmonics) still reads: the descriptive
//! fields then take the defaults their docs give, the record's size those of
//! [`SteadyOptions::default`] (512 steps per revolution, 4 revolutions), as `simulate` itself.

use super::position::PositionHarmonics;
use crate::error::{Error, Result};
use crate::reduced::Precision;
use crate::sim::crack::CrackMode;
use crate::sim::integrator::RunStats;
use crate::sim::steady::{RestartSummary, RunStatus, SteadyOptions};
use serde::{Deserialize, Deserializer, Serialize};

/// The phase convention written with every case.
pub const PHASE_ORIGIN: &str =
    "t = 0 at the first recorded sample, a whole revolution: shaft angle 0, CR1's mouth and the unbalance toward +z; x(t) = sum A_k cos(k w t + phase_k)";

/// Highest harmonic order reported.
pub const MAX_ORDER: usize = 8;

/// The result of one case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseReport {
    /// Model name (read back: `""` when absent).
    #[serde(default)]
    pub model: String,
    /// ψ [deg] in [0, 360) (angle of the second crack from the first); absent unless the model
    /// has two cracks or more.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<f64>,
    /// Crack depths [m] (read back: empty when absent).
    #[serde(default)]
    pub depths_m: Vec<f64>,
    /// Crack mode (read back: the default, `breathing`, when absent).
    #[serde(default = "default_crack_mode")]
    pub crack_mode: CrackMode,
    /// Speed [rad/s].
    pub speed_rad_s: f64,
    /// Time step [s] (read back: 0 when absent).
    #[serde(default)]
    pub time_step_s: f64,
    /// Steps per revolution (= samples per revolution of the record; read back: 512 when
    /// absent).
    #[serde(default = "default_steps_per_rev")]
    pub steps_per_rev: usize,
    /// The full order's step rule, present only when it raised the requested steps per
    /// revolution (to resolve the fastest AMB closed-loop mode, `docs/SIMULATION.md`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_raised: Option<crate::sim::steady::StepRule>,
    /// Recorded revolutions (read back: 4 when absent).
    #[serde(default = "default_record_revs")]
    pub record_revs: usize,
    /// Revolutions integrated before the record (read back: 0 when absent).
    #[serde(default)]
    pub revs_to_steady: usize,
    /// What the result is worth: `ok`, `not_steady`, `touchdown` or `diverged` (then
    /// `positions` is empty: a stopped run has no record).
    pub status: RunStatus,
    /// Steady-state tolerance met.
    pub steady: bool,
    /// Last revolution-to-revolution change per monitored direction [-] (a non-finite change is
    /// written `null`, as JSON has no NaN, and read back as NaN; empty when absent).
    #[serde(default, deserialize_with = "changes")]
    pub last_change: Vec<(String, f64)>,
    /// The full order's slow modes and periodic restarts, with the drift the slow modes still
    /// had at the end of the transient (absent for the reduced model and when read back
    /// without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic_orbit: Option<PeriodicOrbit>,
    /// Iteration counters and flags (touchdown, divergence).
    pub stats: RunStats,
    /// Mean Newton/crack iterations per step (read back: 0 when absent).
    #[serde(default)]
    pub mean_iterations: f64,
    /// Wall time [s] (read back: 0 when absent).
    #[serde(default)]
    pub wall_s: f64,
    /// Phase convention ([`PHASE_ORIGIN`]; read back: empty when absent).
    #[serde(default)]
    pub phase_origin: String,
    /// Harmonics at the node and at the AMB sensors (empty when the run diverged).
    pub positions: Vec<PositionHarmonics>,
    /// The reduced model's settings (reduced runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reduced: Option<ReducedInfo>,
}

/// What the full order's slow modes did ([`crate::sim::restart`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PeriodicOrbit {
    /// The slow modes and the restarts made.
    #[serde(flatten)]
    pub restart: RestartSummary,
    /// Per monitored direction, the slow modes' drift still to come at the end of the last
    /// transient revolution over that direction's scale [-] (steady only when every one is
    /// within the tolerance, as the change is; `null` for a non-finite value).
    #[serde(deserialize_with = "changes")]
    pub last_drift: Vec<(String, f64)>,
}

/// What the reduced model adds to a case's record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReducedInfo {
    /// Kernel precision.
    pub precision: Precision,
    /// Undamped frequencies of the kept modes [Hz].
    pub mode_frequencies_hz: Vec<f64>,
    /// A free rotor's rigid-body modes (`axial`, `torsional`), left out of the basis: no load of
    /// the model acts along them, so they stay at rest (as in the full order). Empty otherwise.
    pub rigid_body_modes: Vec<crate::model::rigid::RigidKind>,
    /// Steady-state tolerance applied [-]: the requested one, raised in f32 to its rounding
    /// floor of 1e-4 (`docs/REDUCED.md` §4).
    pub tolerance: f64,
    /// Local-force iterations per RK4 stage.
    pub iterations_per_stage: usize,
    /// Closure lines with more than two open intervals (merged).
    pub closure_overflows: u64,
    /// Wall time of the integration alone [s].
    pub integrate_s: f64,
}

fn default_crack_mode() -> CrackMode {
    SteadyOptions::default().step.crack_mode
}

fn default_steps_per_rev() -> usize {
    SteadyOptions::default().step.steps_per_rev
}

fn default_record_revs() -> usize {
    SteadyOptions::default().record_revs
}

/// `last_change` read back: a `null` change (written for a NaN or an infinity) is NaN.
fn changes<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vec<(String, f64)>, D::Error> {
    let read = Vec::<(String, Option<f64>)>::deserialize(d)?;
    Ok(read.into_iter().map(|(name, c)| (name, c.unwrap_or(f64::NAN))).collect())
}

impl CaseReport {
    /// `Err(Error::Flagged)` (exit code 3) unless the status is `ok`.
    pub fn flag(&self) -> Result<()> {
        match self.status {
            RunStatus::Ok => Ok(()),
            st => Err(Error::Flagged(format!(
                "{} (psi = {}): status {}{}{}",
                self.model,
                self.psi_deg.map(|p| format!("{p:.1} deg")).unwrap_or("-".into()),
                st.as_str(),
                self.stats.failure.as_deref().map(|f| format!(", {f}")).unwrap_or_default(),
                if self.stats.touchdown { format!(", touchdown at {}", self.stats.touchdown_bearings.join(", ")) } else { String::new() },
            ))),
        }
    }
}

/// Text table of one case.
pub fn render_case(r: &CaseReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: psi = {}, depths {:?} m, {:?} cracks, {} steps/rev (h = {:.3e} s); steady after {} revs ({}), {} steps, {:.2} iterations/step (max {}), wall {:.2} s{}{}",
        r.model,
        r.psi_deg.map(|p| format!("{p:.1} deg")).unwrap_or("-".into()),
        r.depths_m,
        r.crack_mode,
        r.steps_per_rev,
        r.time_step_s,
        r.revs_to_steady,
        match (r.steady, &r.reduced) {
            (true, Some(info)) => format!("tolerance {:e} met", info.tolerance),
            (true, None) => "tolerance met".to_string(),
            _ => "NOT steady".to_string(),
        },
        r.stats.steps,
        r.mean_iterations,
        r.stats.max_iterations_in_step,
        r.wall_s,
        if r.stats.touchdown { format!(", TOUCHDOWN at {}", r.stats.touchdown_bearings.join(", ")) } else { String::new() },
        if r.stats.diverged { ", DIVERGED" } else { "" },
    );
    if let Some(rule) = &r.step_raised {
        let _ = writeln!(
            s,
            "steps per revolution raised from {} to {}: 10 steps per period of the fastest AMB closed-loop mode ({:.1} Hz)",
            rule.requested_steps_per_rev,
            rule.steps_per_rev,
            rule.amb_mode_hz.unwrap_or(0.0)
        );
    }
    if r.positions.is_empty() {
        let _ = writeln!(s, "no harmonics: the run DIVERGED ({})", r.stats.failure.as_deref().unwrap_or("stopped"));
        return s;
    }
    if r.status != RunStatus::Ok {
        let _ = writeln!(s, "WARNING: status {}: these harmonics are not those of a valid steady state", r.status.as_str());
    }
    let _ = writeln!(s, "harmonic amplitudes (0X = mean) [m, rad]:");
    let hdr: Vec<String> = (0..=MAX_ORDER).map(|k| format!("{:>10}", format!("{k}X"))).collect();
    let _ = writeln!(s, "{:>18} {}", "", hdr.join(""));
    for p in &r.positions {
        let mut rows = vec![("horizontal", &p.horizontal), ("vertical", &p.vertical)];
        if let Some(a) = &p.axial {
            rows.push(("axial", a));
        }
        if let Some(t) = &p.torsional {
            rows.push(("torsion", t));
        }
        for (label, hs) in rows {
            let v: Vec<String> = hs.iter().map(|h| format!("{:>10.3e}", h.amplitude)).collect();
            let _ = writeln!(s, "{:>18} {}", format!("{} {label}", p.name), v.join(""));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{ControlCurrent, PositionHarmonics};
    use crate::spectrum::Harmonic;

    fn list(a: f64) -> Vec<Harmonic> {
        (0..=MAX_ORDER).map(|k| Harmonic { order: k, amplitude: a / (k + 1) as f64, phase: 0.1 * k as f64 }).collect()
    }

    #[test]
    fn a_report_reads_back_as_written() {
        let node = PositionHarmonics {
            name: "D2".into(),
            node: 40,
            horizontal: list(1e-5),
            vertical: list(2e-5),
            axial: Some(list(1e-8)),
            torsional: Some(list(1e-7)),
            control_current: None,
            orbit: None,
        };
        let amb = PositionHarmonics {
            name: "MB1".into(),
            node: 3,
            horizontal: list(1e-6),
            vertical: list(3e-6),
            axial: None,
            torsional: None,
            control_current: Some(ControlCurrent { horizontal: list(0.1), vertical: list(0.2) }),
            orbit: None,
        };
        let report = CaseReport {
            model: "rig".into(),
            psi_deg: Some(90.0),
            depths_m: vec![0.01, 0.012],
            crack_mode: CrackMode::Breathing,
            speed_rad_s: 18.1,
            time_step_s: 6.78e-4,
            steps_per_rev: 512,
            step_raised: None,
            record_revs: 4,
            revs_to_steady: 37,
            status: RunStatus::Ok,
            steady: true,
            last_change: vec![("D2 y".into(), 3e-7), ("D2 z".into(), 4e-7)],
            periodic_orbit: Some(PeriodicOrbit {
                restart: RestartSummary {
                    slow_modes_hz: vec![0.22, 5.4],
                    restarts: 3,
                    stopped: false,
                    monodromy_revs: 4,
                    monodromy_measured: true,
                },
                last_drift: vec![("D2 y".into(), 1e-8)],
            }),
            stats: RunStats { steps: 21000, iterations: 42000, touchdown: false, ..RunStats::default() },
            mean_iterations: 2.0,
            wall_s: 5.5,
            phase_origin: PHASE_ORIGIN.into(),
            positions: vec![node, amb],
            reduced: Some(ReducedInfo {
                precision: Precision::F64,
                mode_frequencies_hz: vec![12.5, 40.0],
                rigid_body_modes: Vec::new(),
                tolerance: 1e-6,
                iterations_per_stage: 2,
                closure_overflows: 0,
                integrate_s: 0.4,
            }),
        };
        let written = serde_json::to_string_pretty(&report).unwrap();
        let read: CaseReport = serde_json::from_str(&written).unwrap();
        assert_eq!(serde_json::to_string_pretty(&read).unwrap(), written);
    }

    #[test]
    fn a_cut_document_reads_with_the_writers_defaults() {
        let h = r#"[{"order": 0, "amplitude": 0.0, "phase": 0.0}]"#;
        let doc = format!(
            r#"{{"speed_rad_s": 18.1, "status": "ok", "steady": true, "stats": {{"touchdown": false, "diverged": false}},
                "last_change": [["D2 y", null]], "positions": [{{"horizontal": {h}, "vertical": {h}}}]}}"#
        );
        let r: CaseReport = serde_json::from_str(&doc).unwrap();
        let o = SteadyOptions::default();
        assert_eq!((r.steps_per_rev, r.record_revs, r.crack_mode), (o.step.steps_per_rev, o.record_revs, o.step.crack_mode));
        assert_eq!((r.steps_per_rev, r.record_revs), (512, 4));
        assert!(r.last_change[0].1.is_nan());
        assert_eq!((r.positions[0].name.as_str(), r.positions[0].node), ("", 0));
        // The flags a measurement is judged by are never defaulted.
        let no_flags = doc.replace(r#""stats": {"touchdown": false, "diverged": false},"#, r#""stats": {},"#);
        assert!(serde_json::from_str::<CaseReport>(&no_flags).unwrap_err().to_string().contains("touchdown"));
    }
}

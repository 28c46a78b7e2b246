//! One case from the rotor to its [`CaseReport`]: the rotor set to the case's ψ and depths
//! ([`configure`]), run on the full order ([`run_case`]) or on the reduced model
//! ([`run_reduced_case`]), and summarized in one format for both (harmonics 0X…8X at the node
//! and at every AMB, [`positions`] and [`super::reduced_positions`]). `simulate`, `compare`,
//! `paper` and `validate` all make their cases here, so that a case means the same everywhere.

use super::case::{CaseReport, PeriodicOrbit, ReducedInfo, MAX_ORDER, PHASE_ORIGIN};
use super::position::{psi_of, reduced_positions, ControlCurrent, Orbit, PositionHarmonics};
use crate::error::{Error, Result};
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::Rotor;
use crate::reduced::{ReducedOptions, ReducedRun};
use crate::sim::crack::CrackMode;
use crate::sim::integrator::RunStats;
use crate::sim::steady::{self, RunStatus, SteadyOptions, SteadyRun, StepRule};
use crate::spectrum::{harmonics, Harmonic};

/// Apply `--psi` and `--depths` to a rotor (re-validated).
pub fn configure(rotor: &Rotor, psi_deg: Option<f64>, depths: Option<&[f64]>) -> Result<Rotor> {
    let mut spec = rotor.spec.clone();
    if let Some(psi) = psi_deg {
        crate::model::psi::check("--psi", psi)?;
        if spec.cracks.len() < 2 {
            return Err(Error::invalid("--psi", psi, format!("needs a model with two cracks (this one has {})", spec.cracks.len())));
        }
        spec.cracks[1].angle = crate::model::psi::cr2_angle(spec.cracks[0].angle, psi);
    }
    if let Some(d) = depths {
        if d.len() != spec.cracks.len() {
            return Err(Error::invalid("--depths", format!("{d:?}"), format!("must list one depth [m] per crack ({})", spec.cracks.len())));
        }
        for (k, (c, &a)) in spec.cracks.iter_mut().zip(d).enumerate() {
            let half = 0.5 * rotor.element_diameter[c.element - 1];
            if !(a.is_finite() && a > 0.0 && a <= half) {
                return Err(Error::invalid(
                    "--depths",
                    a,
                    format!(
                        "depth {} (crack {}, element {} (1-based)) must be in (0, {half}] m (half the shaft diameter)",
                        k + 1,
                        c.name,
                        c.element
                    ),
                ));
            }
            c.depth = a;
        }
    }
    Rotor::new(spec)
}

/// Refuse a `--node` that is no node of `rotor`.
pub fn check_node(rotor: &Rotor, node: usize) -> Result<()> {
    if node >= rotor.n_nodes() {
        return Err(Error::invalid("--node", node, format!("must be a node index in 0..={}", rotor.n_nodes() - 1)));
    }
    Ok(())
}

fn signal(run: &SteadyRun, dof: usize) -> Vec<f64> {
    run.record.row(dof).iter().copied().collect()
}

/// The last recorded revolution at `node` (the reduced model's decimated orbit is of the last
/// recorded revolution too).
fn orbit(run: &SteadyRun, node: usize) -> Orbit {
    let (n, revs) = (run.samples_per_rev, run.revs.max(1));
    let last = (revs - 1) * n..revs * n;
    Orbit { y: signal(run, index(node, UY))[last.clone()].to_vec(), z: signal(run, index(node, UZ))[last].to_vec() }
}

/// Harmonics at `node` (with axial and torsion) and at every AMB.
pub fn positions(rotor: &Rotor, run: &SteadyRun, node: usize) -> Vec<PositionHarmonics> {
    let h = |d: usize| harmonics(&signal(run, d), run.revs, MAX_ORDER);
    let name = rotor.node_name(node);
    let mut out = vec![PositionHarmonics {
        name,
        node,
        horizontal: h(index(node, UY)),
        vertical: h(index(node, UZ)),
        axial: Some(h(index(node, UX))),
        torsional: Some(h(index(node, TX))),
        control_current: None,
        orbit: None,
    }];
    let current = |row: usize| -> Vec<Harmonic> {
        let s: Vec<f64> = run.currents.row(row).iter().copied().collect();
        harmonics(&s, run.revs, MAX_ORDER)
    };
    for (i, a) in rotor.spec.ambs.iter().enumerate() {
        out.push(PositionHarmonics {
            name: a.name.clone(),
            node: a.node,
            horizontal: h(index(a.node, UY)),
            vertical: h(index(a.node, UZ)),
            axial: None,
            torsional: None,
            control_current: Some(ControlCurrent { horizontal: current(2 * i), vertical: current(2 * i + 1) }),
            orbit: None,
        });
    }
    out
}

/// What a run gives its case report, the full order's or the reduced model's; the rest
/// (model, ψ, depths, speed, phase convention) comes from the rotor ([`case_report`]).
struct Outcome {
    time_step_s: f64,
    steps_per_rev: usize,
    step_raised: Option<StepRule>,
    record_revs: usize,
    revs_to_steady: usize,
    status: RunStatus,
    steady: bool,
    last_change: Vec<(String, f64)>,
    periodic_orbit: Option<PeriodicOrbit>,
    stats: RunStats,
    wall_s: f64,
    positions: Vec<PositionHarmonics>,
    reduced: Option<ReducedInfo>,
}

/// The report of a case of `rotor` run with `crack_mode`: the one place a [`CaseReport`] is
/// built.
fn case_report(rotor: &Rotor, crack_mode: CrackMode, o: Outcome) -> CaseReport {
    CaseReport {
        model: rotor.spec.name.clone(),
        psi_deg: psi_of(rotor),
        depths_m: rotor.spec.cracks.iter().map(|c| c.depth).collect(),
        crack_mode,
        speed_rad_s: rotor.spec.speed,
        time_step_s: o.time_step_s,
        steps_per_rev: o.steps_per_rev,
        step_raised: o.step_raised,
        record_revs: o.record_revs,
        revs_to_steady: o.revs_to_steady,
        status: o.status,
        steady: o.steady,
        last_change: o.last_change,
        periodic_orbit: o.periodic_orbit,
        mean_iterations: o.stats.iterations as f64 / o.stats.steps.max(1) as f64,
        stats: o.stats,
        wall_s: o.wall_s,
        phase_origin: PHASE_ORIGIN.to_string(),
        positions: o.positions,
        reduced: o.reduced,
    }
}

/// Run one case and summarize it.
pub fn run_case(rotor: &Rotor, opt: &SteadyOptions, node: usize) -> Result<(CaseReport, SteadyRun)> {
    check_node(rotor, node)?;
    let run = steady::run(rotor, opt)?;
    let status = run.status();
    let outcome = Outcome {
        time_step_s: run.dt,
        steps_per_rev: run.samples_per_rev,
        step_raised: (run.step_rule.steps_per_rev != run.step_rule.requested_steps_per_rev).then(|| run.step_rule.clone()),
        record_revs: run.revs,
        revs_to_steady: run.revs_to_steady,
        status,
        steady: run.steady,
        last_change: run.last_change.clone(),
        periodic_orbit: Some(PeriodicOrbit { restart: run.restart.clone(), last_drift: run.last_drift.clone() }),
        stats: run.stats.clone(),
        wall_s: run.wall_s,
        positions: if status == RunStatus::Diverged { Vec::new() } else { positions(rotor, &run, node) },
        reduced: None,
    };
    Ok((case_report(rotor, opt.step.crack_mode, outcome), run))
}

/// Run one case on the reduced model and summarize it in the full order's format.
pub fn run_reduced_case(rotor: &Rotor, opt: &ReducedOptions) -> Result<(CaseReport, ReducedRun)> {
    let run = crate::reduced::run::run(rotor, opt)?;
    Ok((reduced_report(rotor, opt.case.crack_mode, opt.case.node, &run), run))
}

/// As [`run_reduced_case`] on a basis built beforehand (`compare` builds it first, so that a
/// refusal of the basis, e.g. a `--cutoff-hz` below the lowest mode, comes before the full
/// order); `t0` is when the basis build started (the reported wall time includes it).
pub fn run_reduced_case_on(
    rotor: &Rotor,
    basis: &crate::reduced::Basis,
    opt: &ReducedOptions,
    t0: std::time::Instant,
) -> Result<(CaseReport, ReducedRun)> {
    let run = crate::reduced::run::run_on(rotor, basis, opt, t0)?;
    Ok((reduced_report(rotor, opt.case.crack_mode, opt.case.node, &run), run))
}

/// A reduced run summarized in the full order's format.
pub fn reduced_report(rotor: &Rotor, crack_mode: CrackMode, node: usize, run: &ReducedRun) -> CaseReport {
    let outcome = Outcome {
        time_step_s: run.h,
        steps_per_rev: run.steps_per_rev,
        step_raised: None,
        record_revs: run.record_revs,
        revs_to_steady: run.revs_to_steady,
        status: run.status(),
        steady: run.steady,
        last_change: run.last_change.clone(),
        periodic_orbit: None,
        stats: run.stats.clone(),
        wall_s: run.wall_s,
        positions: reduced_positions(rotor, node, run),
        reduced: Some(ReducedInfo {
            precision: run.precision,
            mode_frequencies_hz: run.frequencies_hz.clone(),
            rigid_body_modes: run.rigid_body_modes.clone(),
            tolerance: run.tolerance,
            iterations_per_stage: run.iterations,
            closure_overflows: run.overflow,
            integrate_s: run.integrate_s,
        }),
    };
    case_report(rotor, crack_mode, outcome)
}

impl CaseReport {
    /// Add the one-revolution orbits of a full-order run to every position (every step of the
    /// last recorded revolution).
    pub fn add_orbits(&mut self, run: &SteadyRun) {
        for p in &mut self.positions {
            p.orbit = Some(orbit(run, p.node));
        }
    }

    /// Add the decimated orbits of a reduced run to its positions: 64 samples of the last
    /// recorded revolution ([`super::add_reduced_orbits`]).
    pub fn add_reduced_orbits(&mut self, run: &ReducedRun) {
        let orbits: Vec<Vec<f64>> = run.displacement.iter().map(|c| c.orbit.clone()).collect();
        super::add_reduced_orbits(&mut self.positions, &orbits);
    }
}

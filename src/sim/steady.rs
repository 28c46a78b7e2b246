//! Steady state: integrate from the static equilibrium until the revolution-to-revolution change
//! of every monitored direction falls below a tolerance, then record a whole number of
//! revolutions at a power-of-two number of samples per revolution.
//!
//! Time origin of the recording (and of all phases): the first recorded sample is at a whole
//! revolution, where the shaft angle is 0, i.e. CR1's mouth points to +z and the unbalance (at
//! angle 0) too.

use super::integrator::{FullOrder, RunStats, StepOptions};
use crate::error::Result;
use crate::model::assembly::Assembly;
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::statics::equilibrium;
use crate::model::Rotor;
use nalgebra::DMatrix;

/// Steady-state settings.
#[derive(Debug, Clone)]
pub struct SteadyOptions {
    /// Integrator settings.
    pub step: StepOptions,
    /// Relative revolution-to-revolution change that counts as steady [-]: for every monitored
    /// direction, max |x_r(t) − x_{r−1}(t)| over the revolution divided by its peak-to-peak value.
    pub tolerance: f64,
    /// Revolutions always integrated before the check.
    pub min_revs: usize,
    /// Give up after this many revolutions (the run is flagged not steady).
    pub max_revs: usize,
    /// Revolutions recorded after reaching steady state (power of two).
    pub record_revs: usize,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        SteadyOptions { step: StepOptions::default(), tolerance: 1e-6, min_revs: 4, max_revs: 600, record_revs: 4 }
    }
}

/// A steady-state run.
#[derive(Debug, Clone)]
pub struct SteadyRun {
    /// Revolutions integrated before recording.
    pub revs_to_steady: usize,
    /// Whether the tolerance was met (false: stopped at `max_revs` or diverged).
    pub steady: bool,
    /// Last relative revolution-to-revolution change per monitored direction.
    pub last_change: Vec<(String, f64)>,
    /// Recorded displacements: column k is the state at sample k (n_dof × samples).
    pub record: DMatrix<f64>,
    /// Samples per revolution.
    pub samples_per_rev: usize,
    /// Recorded revolutions.
    pub revs: usize,
    /// Sampling interval [s].
    pub dt: f64,
    /// Counters and flags.
    pub stats: RunStats,
    /// Wall time [s].
    pub wall_s: f64,
}

/// The monitored directions: the response point D2 ([`Rotor::response_point`]) y, z, axial, torsion; each AMB y, z.
pub fn monitored(rotor: &Rotor) -> Vec<(String, usize)> {
    let d2 = rotor.response_point();
    let mut m = vec![
        (format!("{} y", d2.0), index(d2.1, UY)),
        (format!("{} z", d2.0), index(d2.1, UZ)),
        (format!("{} axial", d2.0), index(d2.1, UX)),
        (format!("{} torsion", d2.0), index(d2.1, TX)),
    ];
    for a in &rotor.spec.ambs {
        m.push((format!("{} y", a.name), index(a.node, UY)));
        m.push((format!("{} z", a.name), index(a.node, UZ)));
    }
    m
}

/// Run to steady state and record.
pub fn run(rotor: &Rotor, opt: &SteadyOptions) -> Result<SteadyRun> {
    let t0 = std::time::Instant::now();
    if !(opt.record_revs >= 1 && opt.record_revs.is_power_of_two() && opt.record_revs <= 64) {
        return Err(crate::Error::invalid("record_revs", opt.record_revs, "must be a power of two in 1..=64"));
    }
    let asm = Assembly::new(rotor);
    let st = equilibrium(rotor, &asm)?;
    let mut sim = FullOrder::new(rotor, &asm, &st, &opt.step)?;
    let mon = monitored(rotor);
    let n = opt.step.steps_per_rev;
    let mut prev: Option<Vec<Vec<f64>>> = None;
    let mut revs = 0;
    let mut steady = false;
    let mut last_change = Vec::new();
    let mut alive = true;
    while revs < opt.max_revs && alive {
        let mut cur = vec![Vec::with_capacity(n); mon.len()];
        for _ in 0..n {
            if !sim.advance() {
                alive = false;
                break;
            }
            for (k, (_, d)) in mon.iter().enumerate() {
                cur[k].push(sim.x[*d]);
            }
        }
        revs += 1;
        if !alive {
            break;
        }
        if let Some(p) = &prev {
            last_change = mon
                .iter()
                .enumerate()
                .map(|(k, (name, _))| {
                    let (lo, hi) = cur[k].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
                    let ptp = (hi - lo).max(1e-300);
                    let diff = cur[k].iter().zip(&p[k]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                    (name.clone(), diff / ptp)
                })
                .collect();
            if revs >= opt.min_revs && last_change.iter().all(|(_, c)| *c <= opt.tolerance) {
                steady = true;
                break;
            }
        }
        prev = Some(cur);
    }
    let ns = opt.record_revs * n;
    let mut record = DMatrix::zeros(rotor.n_dof(), ns);
    if alive {
        // Sample k is the state at the start of step k: sample 0 sits at shaft angle 0.
        for k in 0..ns {
            record.set_column(k, &sim.x);
            if !sim.advance() {
                break;
            }
        }
    }
    Ok(SteadyRun {
        revs_to_steady: revs,
        steady: steady && !sim.stats.diverged,
        last_change,
        record,
        samples_per_rev: n,
        revs: opt.record_revs,
        dt: sim.h,
        stats: sim.stats.clone(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

//! Steady state: integrate from the static equilibrium until, for every monitored direction, the
//! revolution-to-revolution change and the slow modes' drift still to come fall below a
//! tolerance (the slow modes restarted on their periodic orbit along the way, [`super::restart`]),
//! then record a whole number of revolutions at a power-of-two number of samples per revolution.
//!
//! Time origin of the recording (and of all phases): the first recorded sample is at a whole
//! revolution, where the shaft angle is 0, i.e. CR1's mouth points to +z and the unbalance (at
//! angle 0) too.

use super::integrator::{FullOrder, RunStats, StepOptions};
use super::restart::{SlowModes, FULL_ORDER_PERIODIC_STARTS};
use crate::error::Result;
use crate::model::assembly::Assembly;
use crate::model::dof::{index, TX, UX, UY, UZ};
use crate::model::statics::{equilibrium, StaticState};
use crate::model::Rotor;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Steady-state settings.
#[derive(Debug, Clone)]
pub struct SteadyOptions {
    /// Integrator settings.
    pub step: StepOptions,
    /// Relative revolution-to-revolution change that counts as steady [-]: for every monitored
    /// direction, max |x_r(t) − x_{r−1}(t)| over the revolution divided by its peak-to-peak value,
    /// and the slow modes' drift still to come over the same scale.
    pub tolerance: f64,
    /// Revolutions always integrated before the check.
    pub min_revs: usize,
    /// Give up after this many revolutions (the run is flagged not steady).
    pub max_revs: usize,
    /// Revolutions recorded after reaching steady state (power of two).
    pub record_revs: usize,
    /// Transient revolutions that may end with a restart of the slow modes on their periodic
    /// orbit ([`super::restart`]; 0: none), the first ones in a row that are not steady.
    pub periodic_starts: usize,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        SteadyOptions {
            step: StepOptions::default(),
            tolerance: 1e-6,
            min_revs: 4,
            max_revs: 600,
            record_revs: 4,
            periodic_starts: FULL_ORDER_PERIODIC_STARTS,
        }
    }
}

/// What a run's result is worth, worst first: `Diverged` (stopped; no record), `Touchdown` (a
/// journal reached its backup clearance: the contact is not modelled, so the record after it is
/// not physical), `NotSteady` (the tolerance was not met within the revolution limit: harmonics of
/// a transient), `Ok`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Steady state reached, no touchdown.
    Ok,
    /// Stopped at the revolution limit before the steady-state tolerance was met.
    NotSteady,
    /// A journal reached its backup clearance.
    Touchdown,
    /// Non-finite state, a journal at the magnet, or a numerical failure; the run stopped.
    Diverged,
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
    /// Last predicted drift per monitored direction: how far the slow modes' periodic orbit
    /// still lay from the state at the end of the last transient revolution, over the same
    /// scale as the change ([`super::restart::SlowModes::remaining`]).
    pub last_drift: Vec<(String, f64)>,
    /// The slow modes and their periodic restarts.
    pub restart: RestartSummary,
    /// Recorded displacements: column k is the state at sample k (n_dof × samples).
    pub record: DMatrix<f64>,
    /// Recorded control currents [A]: row 2a (2a + 1) is AMB a's horizontal (vertical) PD command
    /// at each sample ([`FullOrder::control_currents`]).
    pub currents: DMatrix<f64>,
    /// Samples per revolution.
    pub samples_per_rev: usize,
    /// Recorded revolutions.
    pub revs: usize,
    /// Sampling interval [s].
    pub dt: f64,
    /// The step rule applied ([`step_rule`]): the requested steps per revolution, the fastest
    /// AMB closed-loop mode and the fewest steps per revolution that resolve it.
    pub step_rule: StepRule,
    /// Counters and flags.
    pub stats: RunStats,
    /// Wall time [s].
    pub wall_s: f64,
}

/// The slow modes of a full-order run and the periodic restarts it made.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RestartSummary {
    /// Undamped natural frequencies of the slow modes [Hz] ([`super::restart::SlowModes`]).
    pub slow_modes_hz: Vec<f64>,
    /// Periodic restarts made.
    pub restarts: usize,
    /// The restarts stopped because their jump grew in two restarts in a row (the fixed-point
    /// iteration did not contract); the run then settled plainly. Not a failure.
    pub stopped: bool,
    /// Trial revolutions integrated to measure the slow modes' monodromy (not counted in
    /// `revs_to_steady` nor in the step counters).
    #[serde(default)]
    pub monodromy_revs: usize,
    /// The monodromy was measured (false: a trial revolution stopped, or the measured map had
    /// an eigenvalue within `MIN_RESTART_GAP` of 1, and the slow modes' own linear map served).
    #[serde(default)]
    pub monodromy_measured: bool,
}

impl RunStatus {
    /// The status of a run from its flags, worst first (shared by the full order and the reduced
    /// model).
    pub fn from_flags(diverged: bool, touchdown: bool, steady: bool) -> Self {
        if diverged {
            RunStatus::Diverged
        } else if touchdown {
            RunStatus::Touchdown
        } else if !steady {
            RunStatus::NotSteady
        } else {
            RunStatus::Ok
        }
    }

    /// The name used in JSON and messages.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::NotSteady => "not_steady",
            RunStatus::Touchdown => "touchdown",
            RunStatus::Diverged => "diverged",
        }
    }
}

impl SteadyRun {
    /// The run's status (see [`RunStatus`]).
    pub fn status(&self) -> RunStatus {
        RunStatus::from_flags(self.stats.diverged, self.stats.touchdown, self.steady)
    }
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

/// Floor of a monitored direction's own motion in the steady-state check, relative to the
/// largest monitored peak-to-peak: a direction that moves less (axial and torsion of the default
/// rig without gravity at ψ = 90°, which no load drives: 1e-23 m of rounding against 1e-7 m) is
/// judged against the largest peak-to-peak instead of its own, whose ratio to its rounding never
/// falls below a tolerance. 1e-12 lies 1e4 ε above the f64 rounding of a sum of terms of the
/// largest motion's size and far below the smallest direction a load drives on the default rig
/// (the journals at 0.5 rad/s, 3e-5 of D2); the reduced model's f64 kernel uses the same
/// (`reduced::kernel::Real::MOTION_FLOOR`).
pub const MOTION_FLOOR: f64 = 1e-12;

/// Largest recorded time series [bytes]: every DOF at every recorded sample is kept
/// (n_dof × steps_per_rev × record_revs f64), so the product is bounded before anything is
/// allocated. 1 GiB is 3.2e5 samples of the default rig's 330 DOFs.
pub const MAX_RECORD_BYTES: usize = 1 << 30;

/// Most integrated steps of one run (steps_per_rev × max_revs): about an hour of the full-order
/// model on one core at 30 µs per step.
pub const MAX_STEPS: usize = 100_000_000;

/// Steps per period of the fastest AMB closed-loop mode the full order takes at least.
///
/// HHT-α is unconditionally stable for the linear part, but the nonlinear AMB law (and the
/// crack loop) is iterated by modified Newton on a matrix factored once, and the AMB closed-loop
/// modes (the rotor carried by its bearings' P and D gains: 23.7–66.9 Hz on the default rig,
/// ζ up to 0.24) are what a transient excites and what the PD law acts on. Measured on the
/// default rig (issue 21): with h·ω_AMB = 0.29 (18.1 rad/s, 512 steps) to 1.29 no step hits the
/// iteration limit; at 2.3–2.6 (64 steps at 18.1 rad/s, 2048 at 0.5 rad/s) 23–82 steps do, and
/// at ≥ 4.8 the first steps throw a journal into the magnet, a step-size failure that used to
/// be reported as physics. Ten steps per period (h·ω_AMB ≤ 2π/10 = 0.63) is the usual rule for a
/// mode that must be resolved (its period error (hω)²/12 ≤ 3 %), 2–4× inside that onset.
pub const STEPS_PER_AMB_PERIOD: f64 = 10.0;

/// Share of a damped mode's stiffness energy in the AMBs' closed-loop springs (k_eff |x|² summed
/// over the AMB axes, over Re xᴴ K x) from which the mode counts as an AMB closed-loop mode. On the
/// default rig the four rigid-body modes on the bearings have 0.96–0.99, the first bending pair
/// 0.05 and every higher mode ≤ 0.001: any threshold between separates them; ½ is "mostly the
/// bearings".
pub const AMB_MODE_ENERGY: f64 = 0.5;

/// The full order's step rule for one rotor at its speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepRule {
    /// Steps per revolution asked for.
    pub requested_steps_per_rev: usize,
    /// Undamped-equivalent natural frequency |λ|/2π of the fastest AMB closed-loop mode [Hz]
    /// (`None`: the rotor has no AMB).
    pub amb_mode_hz: Option<f64>,
    /// Fewest steps per revolution (power of two) with [`STEPS_PER_AMB_PERIOD`] steps per period
    /// of that mode: N ≥ 10 f_AMB / f_rot.
    pub min_steps_per_rev: usize,
    /// Steps per revolution used: the larger of the two.
    pub steps_per_rev: usize,
}

/// The fastest AMB closed-loop mode of `rotor` at its speed [Hz]: the largest |λ|/2π among the
/// damped modes of the linearized system whose stiffness energy lies at least
/// [`AMB_MODE_ENERGY`] in the AMBs. `None` without AMBs.
pub fn amb_mode_hz(rotor: &Rotor, asm: &Assembly, st: &StaticState) -> Result<Option<f64>> {
    let n_amb = rotor.spec.ambs.len();
    if n_amb == 0 {
        return Ok(None);
    }
    let sys = crate::model::assembly::LinearSystem::new(rotor, asm, rotor.spec.speed, &st.ambs);
    let k = sys.k.map(|v| Complex64::new(v, 0.0));
    let axes: Vec<(usize, f64)> = rotor
        .spec
        .ambs
        .iter()
        .zip(&st.ambs)
        .flat_map(|(a, (ly, lz))| [(index(a.node, UY), ly.k_eff), (index(a.node, UZ), lz.k_eff)])
        .collect();
    let is_amb = |m: &crate::modal::DampedMode| {
        let x = DVector::from_column_slice(&m.shape);
        let total = (x.adjoint() * &k * &x)[(0, 0)].re;
        let amb: f64 = axes.iter().map(|&(d, ke)| ke * x[d].norm_sqr()).sum();
        total > 0.0 && amb >= AMB_MODE_ENERGY * total
    };
    // Two closed-loop modes per AMB and plane, plus room for the axial and torsional modes that
    // interleave; widened until the highest mode listed is no AMB mode (nothing above it cut off).
    let mut count = 4 * n_amb + 4;
    loop {
        let modes = crate::modal::damped_modes(&sys, count)?;
        let last_is_amb = modes.iter().max_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz)).is_some_and(is_amb);
        if !last_is_amb || modes.len() < count || count >= 100 {
            return Ok(modes.iter().filter(|m| is_amb(m)).map(|m| m.natural_frequency_hz).reduce(f64::max));
        }
        count *= 2;
    }
}

/// Fewest steps per revolution (a power of two ≥ 64) with [`STEPS_PER_AMB_PERIOD`] steps per
/// period of a mode of `mode_hz` at `speed` [rad/s].
pub fn resolving_steps(speed: f64, mode_hz: f64) -> usize {
    let need = (STEPS_PER_AMB_PERIOD * mode_hz * std::f64::consts::TAU / speed).ceil();
    if !(need.is_finite()) || need > (1u64 << 40) as f64 {
        return usize::MAX;
    }
    (need as usize).max(64).next_power_of_two()
}

/// The step rule of `rotor` for `requested` steps per revolution: raised to resolve the fastest
/// AMB closed-loop mode with [`STEPS_PER_AMB_PERIOD`] steps (as the reduced model raises its step
/// to keep RK4 stable, `reduced::basis`). Refused, naming `--steps-per-rev`, when that needs more
/// than 65536 steps per revolution (a speed too low for this rotor's AMB loop).
pub fn step_rule(rotor: &Rotor, asm: &Assembly, st: &StaticState, requested: usize) -> Result<StepRule> {
    // The speed first (as `FullOrder::new` checks it): below it no step count is meaningful.
    let min_speed = crate::model::limits::MIN_SIMULATION_SPEED;
    let speed = rotor.spec.speed;
    if speed.is_nan() || speed < min_speed {
        return Err(crate::Error::invalid(
            "speed",
            crate::model::limits::num(speed),
            format!("must be >= {min_speed} rad/s for a time simulation"),
        ));
    }
    let f = amb_mode_hz(rotor, asm, st)?;
    let min = f.map(|f| resolving_steps(rotor.spec.speed, f)).unwrap_or(64);
    if min > 1 << 16 {
        return Err(crate::Error::invalid(
            "--steps-per-rev",
            requested,
            format!(
                "the full order needs {STEPS_PER_AMB_PERIOD} steps per period of the fastest AMB closed-loop mode ({:.1} Hz), more than 65536 steps per revolution at {} rad/s: raise the speed",
                f.unwrap_or(0.0),
                crate::model::limits::num(rotor.spec.speed)
            ),
        ));
    }
    Ok(StepRule { requested_steps_per_rev: requested, amb_mode_hz: f, min_steps_per_rev: min, steps_per_rev: requested.max(min) })
}

/// Bytes of the record of a run.
pub fn record_bytes(n_dof: usize, steps_per_rev: usize, record_revs: usize) -> usize {
    n_dof.saturating_mul(steps_per_rev).saturating_mul(record_revs).saturating_mul(8)
}

/// Check the record's size and the step count at `steps_per_rev` (`why`: how it was chosen, for
/// the message; the flags are named when the step was raised).
fn check_size(rotor: &Rotor, opt: &SteadyOptions, steps_per_rev: usize, why: Option<&str>) -> Result<()> {
    let n = steps_per_rev;
    let bytes = record_bytes(rotor.n_dof(), n, opt.record_revs);
    let (size, steps) = match why {
        None => ("steps_per_rev x record_revs", "steps_per_rev x max_revs"),
        Some(_) => ("--steps-per-rev x --record-revs", "--steps-per-rev x --max-revs"),
    };
    let because = why.map(|w| format!("the step {w}: ")).unwrap_or_default();
    if bytes > MAX_RECORD_BYTES {
        return Err(crate::Error::invalid(
            size,
            format!("{n} x {}", opt.record_revs),
            format!(
                "{because}the record of {} DOFs would take {:.2} GB, more than {:.2} GB{}",
                rotor.n_dof(),
                bytes as f64 / 1e9,
                MAX_RECORD_BYTES as f64 / 1e9,
                if why.is_some() { ": lower --record-revs" } else { "" }
            ),
        ));
    }
    if n.saturating_mul(opt.max_revs) > MAX_STEPS {
        return Err(crate::Error::invalid(
            steps,
            format!("{n} x {}", opt.max_revs),
            format!("{because}must be at most {MAX_STEPS} steps{}", if why.is_some() { ": lower --max-revs" } else { "" }),
        ));
    }
    Ok(())
}

/// Run to steady state and record.
pub fn run(rotor: &Rotor, opt: &SteadyOptions) -> Result<SteadyRun> {
    let t0 = std::time::Instant::now();
    if !(opt.record_revs >= 1 && opt.record_revs.is_power_of_two() && opt.record_revs <= 64) {
        return Err(crate::Error::invalid("record_revs", opt.record_revs, "must be a power of two in 1..=64"));
    }
    check_size(rotor, opt, opt.step.steps_per_rev, None)?;
    let asm = Assembly::new(rotor);
    let st = equilibrium(rotor, &asm)?;
    // The step resolves the AMB loop (`step_rule`); the bounds are checked again at the step used,
    // before anything is integrated or the record allocated.
    let rule = step_rule(rotor, &asm, &st, opt.step.steps_per_rev)?;
    let n = rule.steps_per_rev;
    if n != opt.step.steps_per_rev {
        let why = format!(
            "raised from {} to {n} to resolve the {:.1} Hz AMB mode",
            rule.requested_steps_per_rev,
            rule.amb_mode_hz.unwrap_or(0.0)
        );
        check_size(rotor, opt, n, Some(&why))?;
    }
    let mut step = opt.step.clone();
    step.steps_per_rev = n;
    let mut sim = FullOrder::new(rotor, &asm, &st, &step)?;
    let mut slow = SlowModes::new(rotor, &asm, &st, sim.h, n)?;
    let settled = settle(&mut sim, &monitored(rotor), &mut slow, opt)?;
    let ns = opt.record_revs * n;
    let mut record = DMatrix::zeros(rotor.n_dof(), ns);
    let mut currents = DMatrix::zeros(2 * rotor.spec.ambs.len(), ns);
    if settled.alive {
        // Sample k is the state at the start of step k: sample 0 sits at shaft angle 0.
        for k in 0..ns {
            record.set_column(k, &sim.x);
            currents.set_column(k, &DVector::from_vec(sim.control_currents()));
            if !sim.advance() {
                break;
            }
        }
    }
    Ok(SteadyRun {
        revs_to_steady: settled.revs,
        steady: settled.steady && !sim.stats.diverged,
        last_change: settled.last_change,
        last_drift: settled.last_drift,
        restart: RestartSummary {
            slow_modes_hz: slow.frequencies_hz(),
            restarts: settled.restarts,
            stopped: settled.stopped,
            monodromy_revs: settled.monodromy_revs,
            monodromy_measured: slow.measured(),
        },
        record,
        currents,
        samples_per_rev: n,
        revs: opt.record_revs,
        dt: sim.h,
        step_rule: rule,
        stats: sim.stats.clone(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// How the transient went ([`settle`]).
#[derive(Default)]
struct Settled {
    revs: usize,
    steady: bool,
    alive: bool,
    last_change: Vec<(String, f64)>,
    last_drift: Vec<(String, f64)>,
    restarts: usize,
    stopped: bool,
    monodromy_revs: usize,
    remeasured: bool,
}

/// Move `sim` onto the slow modes' orbit by `delta` ([`SlowModes::motion`]). A restart that
/// would put a journal at or beyond its backup clearance, or whose crack update fails, is taken
/// back and returns false (the restarts then stop): a touchdown or a divergence must come from
/// the physics, never from a Newton step.
fn restart(sim: &mut FullOrder, slow: &SlowModes, delta: &DVector<f64>) -> bool {
    let before = sim.snapshot();
    let (dx, dv) = slow.motion(delta);
    if sim.shift(&dx, &dv).is_ok() && sim.journals_clear() {
        return true;
    }
    sim.restore(&before);
    false
}

/// One revolution of `sim`, the monitored directions sampled after every step (`None`: the run
/// stopped).
fn revolution(sim: &mut FullOrder, mon: &[(String, usize)]) -> Option<Vec<Vec<f64>>> {
    let n = sim.steps_per_rev;
    let mut cur = vec![Vec::with_capacity(n); mon.len()];
    for _ in 0..n {
        if !sim.advance() {
            return None;
        }
        for (k, (_, d)) in mon.iter().enumerate() {
            cur[k].push(sim.x[*d]);
        }
    }
    Some(cur)
}

/// The scale each monitored direction is judged on: its peak-to-peak over the revolution, or the
/// largest one for a direction that moves less than [`MOTION_FLOOR`] of it (it carries only
/// rounding).
fn scales(cur: &[Vec<f64>]) -> Vec<f64> {
    let ptps: Vec<f64> = cur
        .iter()
        .map(|c| {
            let (lo, hi) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
            hi - lo
        })
        .collect();
    let big = ptps.iter().copied().fold(0.0, f64::max);
    ptps.iter().map(|&p| if p < MOTION_FLOOR * big { big } else { p }.max(1e-300)).collect()
}

/// Integrate until steady: every revolution both criteria are judged per monitored direction on
/// its own scale ([`scales`]), the revolution-to-revolution change (max over the revolution of
/// |x_r(t) − x_{r−1}(t)|) and the slow modes' drift still to come ([`SlowModes::remaining`]:
/// a slow mode at a turning point of its decay, or creeping toward its orbit, changes little
/// in a revolution while its mean is still far off); steady when both are within the
/// tolerance from `min_revs` on. The slow modes' monodromy is measured over the first
/// revolution, and again when a restart's jump grew; a revolution that is not steady and is
/// one of the first `periodic_starts` ends on the slow modes' periodic orbit (the jump M2 Δs,
/// a Newton step of shooting on the slow coordinates), until the jump has grown in two
/// restarts in a row or a restart is taken back ([`restart`]).
fn settle(sim: &mut FullOrder, mon: &[(String, usize)], slow: &mut SlowModes, opt: &SteadyOptions) -> Result<Settled> {
    let mut out = Settled { alive: true, ..Default::default() };
    let mut prev: Option<Vec<Vec<f64>>> = None;
    let (mut last_jump, mut growths) = (f64::INFINITY, 0);
    let mut restarting = opt.periodic_starts > 0 && !slow.is_empty();
    while out.revs < opt.max_revs {
        let start = slow.state(&sim.x, &sim.v);
        let snap = sim.snapshot();
        let Some(cur) = revolution(sim, mon) else {
            out.alive = false;
            out.revs += 1;
            break;
        };
        out.revs += 1;
        let end = slow.state(&sim.x, &sim.v);
        if out.revs == 1 && !slow.is_empty() {
            out.monodromy_revs += slow.monodromy(sim, &snap, &end)?;
        }
        let scale = scales(&cur);
        let mut delta = slow.remaining(&start, &end);
        out.last_drift = mon.iter().zip(&scale).map(|((name, d), s)| (name.clone(), slow.bound_at(&delta, *d) / s)).collect();
        if let Some(p) = &prev {
            out.last_change = mon
                .iter()
                .enumerate()
                .map(|(k, (name, _))| {
                    let diff = cur[k].iter().zip(&p[k]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                    (name.clone(), diff / scale[k])
                })
                .collect();
            let within = |v: &[(String, f64)]| v.iter().all(|(_, c)| *c <= opt.tolerance);
            if out.revs >= opt.min_revs && within(&out.last_change) && within(&out.last_drift) {
                out.steady = true;
                break;
            }
        }
        // No restart after the last transient revolution: the record follows it, and the
        // criteria above describe the state before a jump.
        if restarting && out.restarts < opt.periodic_starts && out.revs < opt.max_revs {
            let mut jump = slow.jump(&delta, sim.omega);
            growths = if jump > last_jump { growths + 1 } else { 0 };
            if growths == 1 && !out.remeasured {
                // The trajectory has moved from where the monodromy was measured: measure again
                // (once: the trial revolutions stay bounded, `docs/SIMULATION.md`).
                out.monodromy_revs += slow.monodromy(sim, &snap, &end)?;
                out.remeasured = true;
                delta = slow.remaining(&start, &end);
                jump = slow.jump(&delta, sim.omega);
            }
            if growths >= 2 || !restart(sim, slow, &delta) {
                restarting = false;
                out.stopped = true;
            } else {
                out.restarts += 1;
                last_jump = jump;
            }
        }
        prev = Some(cur);
    }
    Ok(out)
}

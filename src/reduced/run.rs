//! A reduced steady-state run on the CPU: build the basis, prepare the kernel buffers, advance in
//! chunks until the trajectory has recorded (or stopped), and read its harmonics.

use super::basis::{self, Basis, Truncation};
use super::kernel::{
    self, Layout, Real, State, StateInts, FAIL_GAP, FAIL_LOOP_LIMIT, FAIL_NONFINITE, FAIL_SINGULAR, FLAG_DIVERGED, FLAG_TOUCHDOWN,
    HARMONICS, PHASE_DONE,
};
use super::prepare::{prepare, CaseOptions, Prepared};
use crate::error::{Error, Result};
use crate::model::Rotor;
use crate::sim::integrator::RunStats;
use crate::sim::steady::RunStatus;
use crate::spectrum::Harmonic;

/// Floating-point precision of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// Single (the shader's twin).
    F32,
    /// Double (the reduced model's reference).
    F64,
}

impl Precision {
    /// The name used in JSON and messages (`f32`, `f64`).
    pub fn as_str(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// Steps per chunk of the driver (the result does not depend on it: tested).
pub const DEFAULT_CHUNK: u32 = 4096;

/// Settings of a reduced run.
#[derive(Debug, Clone)]
pub struct ReducedOptions {
    /// Requested steps per revolution (raised to a stable power of two when the kept modes need it).
    pub steps_per_rev: usize,
    /// Which modes to keep.
    pub truncation: Truncation,
    /// Precision.
    pub precision: Precision,
    /// Per-trajectory settings.
    pub case: CaseOptions,
    /// Steps per chunk.
    pub chunk: u32,
}

/// Harmonics of one channel.
#[derive(Debug, Clone)]
pub struct ChannelHarmonics {
    /// Channel name.
    pub name: String,
    /// 0X…8X (0X includes the static offset).
    pub harmonics: Vec<Harmonic>,
    /// Peak-to-peak value over the last recorded revolution (units of the channel).
    pub peak_to_peak: f64,
    /// Decimated orbit of a displacement channel: its value (static offset included, units of the
    /// channel) at shaft angles 2π j / [`ORBIT_POINTS`], j = 0…63, over the last recorded
    /// revolution; empty for current channels and for a diverged run.
    pub orbit: Vec<f64>,
}

/// The result of a reduced run.
#[derive(Debug, Clone)]
pub struct ReducedRun {
    /// Steady-state tolerance applied [-]: the requested one, raised to the precision's rounding
    /// floor ([`effective_tolerance`]).
    pub tolerance: f64,
    /// Displacement channels (node y, z, axial, torsion; AMB y, z) [m, rad].
    pub displacement: Vec<ChannelHarmonics>,
    /// Control-current channels (AMB y, z) [A].
    pub current: Vec<ChannelHarmonics>,
    /// Revolutions before recording.
    pub revs_to_steady: usize,
    /// Tolerance met.
    pub steady: bool,
    /// Last revolution-to-revolution change per displacement channel.
    pub last_change: Vec<(String, f64)>,
    /// Counters and flags (iterations are local-loop iterations: 4 stages × iterations per step).
    pub stats: RunStats,
    /// Steps per revolution used.
    pub steps_per_rev: usize,
    /// Time step [s].
    pub h: f64,
    /// Recorded revolutions.
    pub record_revs: usize,
    /// Kept modes' frequencies [Hz].
    pub frequencies_hz: Vec<f64>,
    /// Free directions whose rigid-body modes are left out (not excited by any load).
    pub rigid_body_modes: Vec<crate::model::rigid::RigidKind>,
    /// Precision.
    pub precision: Precision,
    /// Local-force iterations per stage.
    pub iterations: usize,
    /// Closure lines with more than two open intervals (merged into two).
    pub overflow: u64,
    /// Wall time [s] (basis included).
    pub wall_s: f64,
    /// Wall time of the integration alone [s].
    pub integrate_s: f64,
}

impl ReducedRun {
    /// The run's status.
    pub fn status(&self) -> RunStatus {
        RunStatus::from_flags(self.stats.diverged, self.stats.touchdown, self.steady)
    }
}

/// Integrate a prepared trajectory to the end, `chunk` steps per call of the kernel.
pub fn integrate<T: Real>(p: &mut Prepared<T>, chunk: u32, max_steps: u64) {
    let mut done = 0u64;
    while p.state_ints.phase != PHASE_DONE && done < max_steps {
        kernel::advance(&p.layout, &p.shared, &p.traj, &p.ints, &mut p.state, &mut p.state_ints, chunk);
        done += chunk as u64;
    }
}

/// What [`finish`] reads off a trajectory: displacement and current harmonics, counters, steady,
/// revolutions before recording, last change per displacement channel.
pub type Finished = (Vec<ChannelHarmonics>, Vec<ChannelHarmonics>, RunStats, bool, usize, Vec<(String, f64)>);

/// The channels of a trajectory and the static offsets added to their 0X.
#[derive(Debug, Clone, Copy)]
pub struct Channels<'a> {
    /// Displacement channels (name, DOF).
    pub outputs: &'a [(String, usize)],
    /// Current channels.
    pub currents: &'a [String],
    /// q_s at the displacement channels [m, rad].
    pub qs_out: &'a [f64],
    /// Static control current of each AMB axis [A].
    pub ic_static: &'a [f64],
}

/// Harmonics and flags of a finished trajectory.
pub fn finish<T: Real>(rotor: &Rotor, p: &Prepared<T>) -> Finished {
    let ch = Channels { outputs: &p.outputs, currents: &p.currents, qs_out: &p.qs_out, ic_static: &p.ic_static };
    finish_state(rotor, &p.layout, ch, &p.state, &p.state_ints)
}

/// Harmonics and flags of a finished trajectory's state (of an ensemble or a single run).
pub fn finish_state<T: Real>(rotor: &Rotor, lay: &Layout, p: Channels<'_>, st: &State<T>, si: &StateInts) -> Finished {
    let total = (lay.record_revs * lay.steps_per_rev) as f64;
    let harm = |ch: usize, offset: f64| -> Vec<Harmonic> {
        (0..HARMONICS)
            .map(|k| {
                let (c, s) = (st.rec[ch][2 * k].to_f64(), st.rec[ch][2 * k + 1].to_f64());
                if k == 0 {
                    Harmonic { order: 0, amplitude: offset + c / total, phase: 0.0 }
                } else {
                    Harmonic { order: k, amplitude: 2.0 * c.hypot(s) / total, phase: (-s).atan2(c) }
                }
            })
            .collect()
    };
    // The kernel resets min and max at each revolution's first sample: these are the last one's.
    let ptp = |ch: usize| st.mx[ch].to_f64() - st.mn[ch].to_f64();
    let diverged = si.flags & FLAG_DIVERGED != 0;
    // Written by the kernel in every recorded revolution: one whole revolution only when the
    // recording finished (a trajectory stopped mid-revolution would mix two).
    let orbit = |o: usize| -> Vec<f64> {
        if diverged || si.phase != PHASE_DONE || si.recorded < lay.record_revs || lay.orbit_every == 0 {
            return Vec::new();
        }
        st.orbit[o].iter().map(|x| p.qs_out[o] + x.to_f64()).collect()
    };
    let disp = p
        .outputs
        .iter()
        .enumerate()
        .map(|(o, (name, _))| ChannelHarmonics {
            name: name.clone(),
            harmonics: harm(o, p.qs_out[o]),
            peak_to_peak: ptp(o),
            orbit: orbit(o),
        })
        .collect();
    let cur = p
        .currents
        .iter()
        .enumerate()
        .map(|(a, name)| ChannelHarmonics {
            name: name.clone(),
            harmonics: harm(p.outputs.len() + a, p.ic_static[a]),
            peak_to_peak: ptp(p.outputs.len() + a),
            orbit: Vec::new(),
        })
        .collect();
    let touch: Vec<String> =
        rotor.spec.ambs.iter().enumerate().filter(|(a, _)| si.flags & (FLAG_TOUCHDOWN << a) != 0).map(|(_, s)| s.name.clone()).collect();
    let failure = diverged.then(|| {
        format!(
            "step {}: {}",
            si.fail_step + 1,
            match si.fail_code {
                FAIL_NONFINITE => "non-finite modal state",
                FAIL_GAP => "a journal reached the magnet (beyond 0.999 of the nominal air gap)",
                FAIL_SINGULAR => "singular crack compatibility system",
                FAIL_LOOP_LIMIT => "the device cut the kernel's loops short (loop-pass limit)",
                _ => "stopped",
            }
        )
    });
    let stages = 4 * si.steps as u64;
    let stats = RunStats {
        steps: si.steps as u64,
        iterations: stages * lay.iterations as u64,
        max_iterations_in_step: 4 * lay.iterations as usize,
        unconverged_steps: si.unconverged as u64,
        crack_updates: si.updates as u64,
        touchdown: !touch.is_empty(),
        touchdown_bearings: touch,
        diverged,
        failure,
    };
    let last_change = p.outputs.iter().enumerate().map(|(o, (name, _))| (name.clone(), st.chg[o].to_f64())).collect();
    (disp, cur, stats, si.steady == 1 && !diverged, si.revs as usize, last_change)
}

/// The run record of a finished trajectory.
pub fn assemble(
    basis: &Basis,
    case: &CaseOptions,
    precision: Precision,
    fin: Finished,
    overflow: u32,
    wall_s: f64,
    integrate_s: f64,
) -> ReducedRun {
    let (displacement, current, stats, steady, revs, last_change) = fin;
    ReducedRun {
        tolerance: effective_tolerance(precision, case.tolerance),
        displacement,
        current,
        revs_to_steady: revs,
        steady,
        last_change,
        stats,
        steps_per_rev: basis.steps_per_rev,
        h: basis.h,
        record_revs: case.record_revs,
        frequencies_hz: basis.frequencies_hz.clone(),
        rigid_body_modes: basis.rigid.kinds.clone(),
        precision,
        iterations: case.iterations,
        overflow: overflow as u64,
        wall_s,
        integrate_s,
    }
}

/// The steady-state tolerance a kernel of `precision` applies for a requested `tolerance`: the
/// request, raised to the precision's rounding floor ([`Real::STEADY_FLOOR`]: 1e-4 in f32).
pub fn effective_tolerance(precision: Precision, tolerance: f64) -> f64 {
    match precision {
        Precision::F32 => tolerance.max(<f32 as Real>::STEADY_FLOOR),
        Precision::F64 => tolerance.max(<f64 as Real>::STEADY_FLOOR),
    }
}

/// Most steps a trajectory may take: the transient limit, the record and one revolution.
pub fn max_steps(basis: &Basis, case: &CaseOptions) -> u64 {
    (case.max_revs + case.record_revs + 1) as u64 * basis.steps_per_rev as u64
}

fn run_typed<T: Real>(rotor: &Rotor, basis: &Basis, opt: &ReducedOptions, t0: std::time::Instant) -> Result<ReducedRun> {
    let mut p = prepare::<T>(basis, rotor, &opt.case)?;
    let ti = std::time::Instant::now();
    integrate(&mut p, opt.chunk.max(1), max_steps(basis, &opt.case));
    let integrate_s = ti.elapsed().as_secs_f64();
    let fin = finish(rotor, &p);
    Ok(assemble(basis, &opt.case, opt.precision, fin, p.state_ints.overflow, t0.elapsed().as_secs_f64(), integrate_s))
}

/// Check the run settings a basis will be integrated with (record length, total steps).
pub fn check_case(basis: &Basis, case: &CaseOptions) -> Result<()> {
    if !(case.record_revs.is_power_of_two() && (1..=64).contains(&case.record_revs)) {
        return Err(Error::invalid("record_revs", case.record_revs, "must be a power of two in 1..=64"));
    }
    if basis.steps_per_rev.saturating_mul(case.max_revs) > crate::sim::steady::MAX_STEPS {
        return Err(Error::invalid(
            "steps_per_rev x max_revs",
            format!("{} x {}", basis.steps_per_rev, case.max_revs),
            format!("must be at most {} steps", crate::sim::steady::MAX_STEPS),
        ));
    }
    Ok(())
}

/// Build the basis and run to steady state.
pub fn run(rotor: &Rotor, opt: &ReducedOptions) -> Result<ReducedRun> {
    let t0 = std::time::Instant::now();
    let basis = basis::build(rotor, opt.steps_per_rev, opt.truncation)?;
    run_on(rotor, &basis, opt, t0)
}

/// Run on a basis built beforehand (for the same rotor geometry and speed).
pub fn run_on(rotor: &Rotor, basis: &Basis, opt: &ReducedOptions, t0: std::time::Instant) -> Result<ReducedRun> {
    check_case(basis, &opt.case)?;
    match opt.precision {
        Precision::F32 => run_typed::<f32>(rotor, basis, opt, t0),
        Precision::F64 => run_typed::<f64>(rotor, basis, opt, t0),
    }
}

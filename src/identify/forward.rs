//! The forward model of `identify`: candidate rotors (cracks and disc unbalance) run through the
//! reduced-model ensembles, on the CPU backend or a GPU adapter, at every measured speed; what
//! comes back is each candidate's complex harmonics of the measured channels.
//!
//! Candidates that share their crack elements and speed share one ensemble (one shared buffer:
//! the crack sites fix it), so a Jacobian's finite differences in depth, angle and unbalance are
//! parallel trajectories of one ensemble. A candidate's result depends only on the candidate
//! (the ensemble's determinism), so the search is reproducible for a seed.

use super::measured::{Measured, ORDERS};
use super::prior::Prior;
use crate::channels::channel_columns;
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::gpu::ensemble::{advance_gpu, GpuReal};
use crate::model::spec::CrackSpec;
use crate::model::Rotor;
use crate::reduced::basis::{build, Basis, Truncation};
use crate::reduced::ensemble::Ensemble;
use crate::reduced::kernel::{State, Traj};
use crate::reduced::prepare::CaseOptions;
use crate::reduced::run::DEFAULT_CHUNK;
use crate::reduced::Precision;
use crate::sim::crack::CrackMode;
use crate::sim::steady::RunStatus;
use num_complex::Complex64;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

/// One crack of a candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct CrackGuess {
    /// Element, 1-based.
    pub element: usize,
    /// Relative depth a/D [-].
    pub a_over_d: f64,
    /// Rotor-fixed angle of the crack's mouth from the keyphasor mark [rad].
    pub angle: f64,
}

/// A candidate rotor: its cracks (ascending elements), each disc's unbalance as a complex
/// eccentricity u = e e^{iβ} [m] (β rotor-fixed from the keyphasor mark), and the scales of
/// every AMB's P and D gains.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Cracks.
    pub cracks: Vec<CrackGuess>,
    /// Unbalance per disc [m].
    pub unbalance: Vec<Complex64>,
    /// P and D gain scales of every AMB [-] (`prior::SCALE_NAMES`).
    pub scales: [f64; 2],
}

impl Candidate {
    /// A candidate with `cracks` and `unbalance` at the prior's starting gain scales.
    pub fn new(cracks: Vec<CrackGuess>, unbalance: Vec<Complex64>, prior: &Prior) -> Self {
        Candidate { cracks, unbalance, scales: prior.scale_start() }
    }
}

/// A candidate's harmonics: per measured speed, per measured channel, 0X…8X.
pub type Prediction = Vec<Vec<[Complex64; ORDERS]>>;

/// An ensemble's key (speed index, crack elements) and its members' indices.
type Group = ((usize, Vec<usize>), Vec<usize>);

/// The forward model: the model, one reduced basis per speed, the run settings and the engine.
pub struct Forward<'a> {
    rotor: &'a Rotor,
    prior: &'a Prior,
    speeds: Vec<f64>,
    bases: Vec<Basis>,
    /// Per speed, the index in `channel_columns` of each measured channel.
    columns: Vec<Vec<usize>>,
    case: CaseOptions,
    engine: &'a Engine,
    precision: Precision,
    runs: AtomicU64,
    steps: AtomicU64,
}

/// Steps per revolution of the reduced runs (the datasets' default; raised by the basis where
/// its modes need it).
pub const STEPS_PER_REV: usize = 512;

/// Steady-state tolerance of a candidate run [-]: a revolution-to-revolution change of 1e-5 of
/// the peak-to-peak, far below the 1 % noise of a harmonic.
pub const TOLERANCE: f64 = 1e-5;

impl<'a> Forward<'a> {
    /// The forward model of `measured` on `rotor` (its cracks, unbalance and AMB gain scales
    /// are each candidate's), with the crack positions of `prior`.
    pub fn new(rotor: &'a Rotor, prior: &'a Prior, measured: &Measured, engine: &'a Engine, precision: Precision) -> Result<Self> {
        let all = channel_columns(rotor.spec.ambs.len());
        let mut columns = Vec::new();
        for s in &measured.speeds {
            let mut idx = Vec::new();
            for c in &s.channels {
                let i = all.iter().position(|n| *n == c.column).ok_or_else(|| {
                    Error::invalid("--measured", &c.column, format!("is not a channel of this model (channels: {})", all.join(", ")))
                })?;
                idx.push(i);
            }
            columns.push(idx);
        }
        let speeds: Vec<f64> = measured.speeds.iter().map(|s| s.speed_rad_s).collect();
        let bases = speeds
            .par_iter()
            .map(|&w| {
                let mut spec = rotor.spec.clone();
                spec.speed = w;
                build(&Rotor::new(spec)?, STEPS_PER_REV, Truncation::StepLimit)
            })
            .collect::<Result<Vec<_>>>()?;
        let case = CaseOptions {
            crack_mode: CrackMode::Breathing,
            iterations: 2,
            tolerance: TOLERANCE,
            min_revs: 4,
            max_revs: 600,
            record_revs: 4,
            p_scale: 1.0,
            d_scale: 1.0,
            node: rotor.response_point().1,
            periodic_starts: crate::reduced::prepare::DEFAULT_PERIODIC_STARTS,
        };
        Ok(Forward { rotor, prior, speeds, bases, columns, case, engine, precision, runs: AtomicU64::new(0), steps: AtomicU64::new(0) })
    }

    /// Trajectories run so far and their steps.
    pub fn counts(&self) -> (u64, u64) {
        (self.runs.load(Ordering::Relaxed), self.steps.load(Ordering::Relaxed))
    }

    /// The model's rotor of candidate `c` at speed `w` [rad/s].
    pub fn rotor_of(&self, c: &Candidate, w: f64) -> Result<Rotor> {
        let mut spec = self.rotor.spec.clone();
        spec.speed = w;
        spec.cracks = c
            .cracks
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let e = g.element - 1;
                CrackSpec {
                    name: format!("CR{}", i + 1),
                    element: g.element,
                    position: self.prior.position * self.rotor.element_length[e],
                    depth: g.a_over_d * self.rotor.element_diameter[e],
                    angle: g.angle,
                }
            })
            .collect();
        for (d, u) in spec.discs.iter_mut().zip(&c.unbalance) {
            d.eccentricity = u.norm();
            d.eccentricity_angle = u.arg();
        }
        Rotor::new(spec)
    }

    /// The crack's axial position [m] (from the shaft's first node).
    pub fn crack_z(&self, g: &CrackGuess) -> f64 {
        self.rotor.node_x[g.element - 1] + self.prior.position * self.rotor.element_length[g.element - 1]
    }

    /// The crack's depth [m].
    pub fn depth_m(&self, g: &CrackGuess) -> f64 {
        g.a_over_d * self.rotor.element_diameter[g.element - 1]
    }

    /// Run `cands` at every speed: per candidate its prediction, or `None` when a run diverged
    /// or touched down (no harmonic means anything then).
    pub fn evaluate(&self, cands: &[Candidate]) -> Result<Vec<Option<Prediction>>> {
        let mut groups: Vec<Group> = Vec::new();
        let mut index: HashMap<(usize, Vec<usize>), usize> = HashMap::new();
        for s in 0..self.speeds.len() {
            for (i, c) in cands.iter().enumerate() {
                let key = (s, c.cracks.iter().map(|g| g.element).collect::<Vec<_>>());
                let g = *index.entry(key.clone()).or_insert_with(|| {
                    groups.push((key, Vec::new()));
                    groups.len() - 1
                });
                groups[g].1.push(i);
            }
        }
        let one = |((s, _), members): &Group| -> Result<Vec<Option<Vec<[Complex64; ORDERS]>>>> {
            let c: Vec<&Candidate> = members.iter().map(|&i| &cands[i]).collect();
            match self.precision {
                Precision::F32 => self.group::<f32>(*s, &c),
                Precision::F64 => self.group::<f64>(*s, &c),
            }
        };
        let outs: Vec<_> = match self.engine {
            Engine::Cpu => groups.par_iter().map(one).collect::<Result<Vec<_>>>()?,
            Engine::Gpu(..) => groups.iter().map(one).collect::<Result<Vec<_>>>()?,
        };
        let mut pred: Vec<Option<Prediction>> = vec![Some(vec![Vec::new(); self.speeds.len()]); cands.len()];
        for (((s, _), members), out) in groups.iter().zip(outs) {
            for (&i, o) in members.iter().zip(out) {
                match (o, &mut pred[i]) {
                    (Some(h), Some(p)) => p[*s] = h,
                    _ => pred[i] = None,
                }
            }
        }
        Ok(pred)
    }

    /// One ensemble: candidates `c` (same elements) at speed index `s`.
    fn group<T: GpuReal>(&self, s: usize, c: &[&Candidate]) -> Result<Vec<Option<Vec<[Complex64; ORDERS]>>>>
    where
        Traj<T>: bytemuck::Pod,
        State<T>: bytemuck::Pod,
    {
        let w = self.speeds[s];
        let basis = &self.bases[s];
        let rotors = c.iter().map(|c| self.rotor_of(c, w)).collect::<Result<Vec<_>>>()?;
        let opts: Vec<CaseOptions> =
            c.iter().map(|c| CaseOptions { p_scale: c.scales[0], d_scale: c.scales[1], ..self.case.clone() }).collect();
        let mut ens = Ensemble::<T>::new(basis, &rotors, &opts)?;
        match self.engine {
            Engine::Cpu => ens.advance_cpu(DEFAULT_CHUNK),
            Engine::Gpu(ctx, o) => {
                advance_gpu(ctx, &mut ens, o)?;
            }
        }
        self.runs.fetch_add(rotors.len() as u64, Ordering::Relaxed);
        self.steps.fetch_add(ens.state_ints.iter().map(|s| s.steps as u64).sum(), Ordering::Relaxed);
        let out = (0..rotors.len())
            .map(|i| {
                let run = ens.result(i, &rotors[i], basis, &opts[i], T::PRECISION, 0.0, 0.0);
                if matches!(run.status(), RunStatus::Diverged | RunStatus::Touchdown) {
                    return None;
                }
                let chans: Vec<_> = run.displacement.iter().chain(&run.current).collect();
                let h: Vec<[Complex64; ORDERS]> = self.columns[s]
                    .iter()
                    .map(|&j| std::array::from_fn(|k| Complex64::from_polar(chans[j].harmonics[k].amplitude, chans[j].harmonics[k].phase)))
                    .collect();
                h.iter().all(|x| x.iter().all(|z| z.re.is_finite() && z.im.is_finite())).then_some(h)
            })
            .collect();
        Ok(out)
    }
}

//! Running a sweep's points: a chunk of points grouped by speed (each speed has its own reduced
//! basis) and crack sites (each has its own shared buffer), in ensembles of at most [`BLOCK`]
//! points, each advanced by the chosen backend; one [`Record`] per point, in point order. A
//! point's record depends only on the point (not on the chunk, the group, the batch, the thread
//! count or the backend's chunking).

use super::record::{ChannelFeatures, Record};
use super::spec::{BasisSetting, Sweep};
use crate::channels::{channel_columns, has_orbit};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::gpu::ensemble::{advance_gpu, GpuReal};
use crate::reduced::basis::{build, Basis, Truncation};
use crate::reduced::ensemble::Ensemble;
use crate::reduced::kernel::ORBIT_POINTS;
use crate::reduced::kernel::{State, Traj};
use crate::reduced::prepare::CaseOptions;
use crate::reduced::run::DEFAULT_CHUNK;
use crate::reduced::{Precision, ReducedRun};
use crate::report::add_reduced_orbits;
use crate::report::reduced_positions;
use crate::sim::steady::RunStatus;
use crate::sweep::point::Params;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// Most points prepared and advanced at once.
pub const BLOCK: usize = 16_384;

/// What running the points reports besides the records.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// Wall time [s].
    pub wall_s: f64,
    /// GPU time from timestamp queries [s] (GPU backend on adapters that have them).
    pub gpu_s: Option<f64>,
    /// Trajectory steps integrated.
    pub steps: u64,
}

/// The run options of every point of a sweep.
pub fn case_options(sweep: &Sweep) -> CaseOptions {
    let r = &sweep.spec.run;
    CaseOptions {
        crack_mode: r.crack_mode,
        iterations: r.crack_iterations,
        tolerance: r.tolerance,
        min_revs: r.min_revs,
        max_revs: r.max_revs,
        record_revs: r.record_revs,
        p_scale: 1.0,
        d_scale: 1.0,
        node: sweep.node,
        periodic_starts: r.periodic_starts,
    }
}

/// The truncation the sweep asks for.
pub fn truncation(sweep: &Sweep) -> Truncation {
    match (sweep.spec.run.modes, sweep.spec.run.cutoff_hz) {
        (Some(m), _) => Truncation::Modes(m),
        (None, Some(f)) => Truncation::CutoffHz(f),
        (None, None) => Truncation::StepLimit,
    }
}

/// The reduced basis of the sweep's model at `speed` [rad/s] and `gravity_scale` [-] (the AMB
/// operating point).
pub fn basis_at(sweep: &Sweep, speed: f64, gravity_scale: f64) -> Result<Basis> {
    build(&rotor_at(sweep, speed, gravity_scale)?, sweep.spec.run.steps_per_rev, truncation(sweep))
}

/// The sweep's model at `speed` [rad/s] with its gravity scaled by `gravity_scale` [-].
fn rotor_at(sweep: &Sweep, speed: f64, gravity_scale: f64) -> Result<crate::model::Rotor> {
    let mut spec = sweep.rotor.spec.clone();
    spec.speed = speed;
    spec.gravity *= gravity_scale;
    crate::model::Rotor::new(spec)
}

/// Whether the model's AMBs hold its static load at `speed` and `gravity_scale` (the
/// equilibrium every basis is linearized at); its error where not.
fn equilibrium_at(sweep: &Sweep, speed: f64, gravity_scale: f64) -> Result<()> {
    let rotor = rotor_at(sweep, speed, gravity_scale)?;
    crate::model::statics::equilibrium(&rotor, &crate::model::assembly::Assembly::new(&rotor)).map(|_| ())
}

/// The largest gravity scale below `above` whose static load the model's AMBs hold at `speed`,
/// rounded down to 3 significant digits, as text (None: not even 0). Found by bisection: the
/// static currents grow with the scale (in proportion), so the scales that hold form an interval
/// from 0.
fn largest_gravity_scale(sweep: &Sweep, speed: f64, above: f64) -> Option<String> {
    equilibrium_at(sweep, speed, 0.0).ok()?;
    let (mut lo, mut hi) = (0.0f64, above);
    // 14 halvings: within 1/16384 of `above`, enough for the 3 digits shown.
    for _ in 0..14 {
        let mid = 0.5 * (lo + hi);
        if equilibrium_at(sweep, speed, mid).is_ok() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if lo <= 0.0 {
        return Some("0".into());
    }
    let digits = 2 - lo.log10().floor() as i32;
    let p = 10f64.powi(-digits);
    Some(format!("{:.*}", digits.max(0) as usize, (lo / p).floor() * p))
}

/// A refusal of a basis setting in terms of the sweep file. Where the gravity scale is swept and
/// the model at that scale is refused (a gravity above the model's limit) or its AMBs do not hold
/// the static load (an AMB saturated), the gravity scale's JSON path is named, with the largest
/// scale that holds; otherwise as [`sweep_field`] names it.
fn setting_refusal(sweep: &Sweep, s: &BasisSetting, e: Error) -> Error {
    let Some(at) = &s.gravity_at else { return sweep_field(sweep, e, &s.speed_at, s.speed) };
    let (speed, g) = (s.speed, s.gravity_scale);
    let why = match rotor_at(sweep, speed, g) {
        Err(model) => format!("the model's gravity {} m/s^2 times it is refused: {model}", sweep.rotor.spec.gravity),
        Ok(_) => match equilibrium_at(sweep, speed, g) {
            Ok(()) => return sweep_field(sweep, e, &s.speed_at, speed),
            Err(Error::Invalid { field, value, allowed }) => format!("the static load saturates AMB {field}: {value}: {allowed}"),
            Err(other) => format!("the AMBs do not hold the static load: {other}"),
        },
    };
    let most = largest_gravity_scale(sweep, speed, g).map(|x| format!("; at most {x} holds at this speed")).unwrap_or_default();
    Error::invalid(at.as_str(), g, format!("{why} (at {speed} rad/s, {}){most}", s.speed_at))
}

/// A basis refusal in terms of the sweep file: the CLI flags the reduced model names become the
/// `run.*` fields they come from, and the speed `at` (a JSON path) is named.
fn sweep_field(sweep: &Sweep, e: Error, at: &str, speed: f64) -> Error {
    let truncation = if sweep.spec.run.modes.is_some() { "run.modes" } else { "run.cutoff_hz" };
    match e {
        Error::Invalid { field, value, allowed } => {
            let field = match field.as_str() {
                "--modes" | "--cutoff-hz" | "--modes / --cutoff-hz" => truncation.to_string(),
                "steps_per_rev" | "--steps-per-rev" => "run.steps_per_rev".to_string(),
                "speed" => at.to_string(),
                _ => field,
            };
            Error::Invalid { field, value, allowed: format!("{allowed} (at {speed} rad/s, {at})") }
        }
        other => other,
    }
}

/// The flat features of every channel of `run` (`channel_columns` order), orbits decimated to
/// `points` samples per revolution where the column carries one.
fn features(run: &ReducedRun, columns: &[String], points: usize) -> Vec<ChannelFeatures> {
    run.displacement
        .iter()
        .chain(&run.current)
        .enumerate()
        .map(|(i, c)| ChannelFeatures {
            amp: std::array::from_fn(|k| c.harmonics[k].amplitude),
            phase: std::array::from_fn(|k| c.harmonics[k].phase),
            ptp: c.peak_to_peak,
            // The kernel's ORBIT_POINTS samples, every (ORBIT_POINTS / points)-th.
            orbit: if points > 0 && columns.get(i).is_some_and(|n| has_orbit(n)) && !c.orbit.is_empty() {
                c.orbit.iter().step_by(ORBIT_POINTS / points).copied().collect()
            } else {
                Vec::new()
            },
        })
        .collect()
}

/// A record from a finished run: the positions, or none (and status `diverged`) when the run
/// diverged or any value is not finite (never NaN in a dataset). With a sensor model the
/// positions and channels are what the sensors report (`crate::sensor`), the clean values kept
/// beside them when `sensors.clean_columns` asks for them.
pub fn record(sweep: &Sweep, id: usize, params: Params, rotor: &crate::model::Rotor, run: &ReducedRun) -> Record {
    let columns = channel_columns(rotor.spec.ambs.len());
    let points = sweep.spec.run.orbit_points;
    let measured = sweep.sensors.as_ref().map(|s| crate::sensor::measure_run(run, s, &columns, id));
    let clean = if sweep.sensors.as_ref().is_some_and(|s| s.clean_columns) { features(run, &columns, points) } else { Vec::new() };
    let run = measured.as_ref().unwrap_or(run);
    let mut status = run.status();
    let mut positions = reduced_positions(rotor, sweep.node, run);
    let channels = features(run, &columns, points);
    if points > 0 {
        // The nested record's positions carry the same decimated orbits.
        let orbits: Vec<Vec<f64>> = channels.iter().map(|c| c.orbit.clone()).collect();
        add_reduced_orbits(&mut positions, &orbits);
    }
    // The channels hold every harmonic the positions show (and the peak-to-peak values, orbits).
    let finite =
        channels.iter().chain(&clean).all(|c| c.ptp.is_finite() && c.amp.iter().chain(&c.phase).chain(&c.orbit).all(|x| x.is_finite()));
    let (mut channels, mut clean) = (channels, clean);
    if !finite || status == RunStatus::Diverged {
        status = RunStatus::Diverged;
        positions.clear();
        channels.clear();
        clean.clear();
    }
    let touchdown = rotor.spec.ambs.iter().map(|a| run.stats.touchdown_bearings.contains(&a.name)).collect();
    Record {
        id,
        params,
        status,
        revs_to_steady: run.revs_to_steady,
        failure: run.stats.failure.clone(),
        touchdown_bearings: run.stats.touchdown_bearings.clone(),
        positions,
        channels,
        clean,
        touchdown,
    }
}

/// What one ensemble gives back: its records, its trajectory steps and its GPU time.
type BlockOut = (Vec<Record>, u64, Option<f64>);

fn block<T: GpuReal>(sweep: &Sweep, basis: &Basis, ids: &[usize], params: &[Params], engine: &Engine) -> Result<BlockOut>
where
    Traj<T>: bytemuck::Pod,
    State<T>: bytemuck::Pod,
{
    let base = case_options(sweep);
    let mut rotors = Vec::with_capacity(ids.len());
    let mut opts = Vec::with_capacity(ids.len());
    for p in params {
        rotors.push(p.rotor(&sweep.rotor)?);
        opts.push(CaseOptions { p_scale: p.p_scale, d_scale: p.d_scale, ..base.clone() });
    }
    let t0 = Instant::now();
    let mut ens = Ensemble::<T>::new(basis, &rotors, &opts)?;
    let ti = Instant::now();
    let mut gpu_s = None;
    match engine {
        Engine::Cpu => ens.advance_cpu(DEFAULT_CHUNK),
        Engine::Gpu(ctx, o) => gpu_s = advance_gpu(ctx, &mut ens, o)?.gpu_s,
    }
    let integrate_s = ti.elapsed().as_secs_f64();
    let wall = t0.elapsed().as_secs_f64();
    let steps = ens.state_ints.iter().map(|s| s.steps as u64).sum::<u64>();
    let records = ids
        .iter()
        .enumerate()
        .map(|(i, &id)| {
            let run = ens.result(i, &rotors[i], basis, &opts[i], T::PRECISION, wall, integrate_s);
            record(sweep, id, params[i].clone(), &rotors[i], &run)
        })
        .collect();
    Ok((records, steps, gpu_s))
}

/// Most reduced bases a [`Runner`] keeps (one per speed; a basis is a few hundred kB).
const MAX_BASES: usize = 64;

/// Runs chunks of a sweep's points, keeping the reduced bases of the speeds it has met.
pub struct Runner<'a> {
    sweep: &'a Sweep,
    precision: Precision,
    engine: &'a Engine,
    bases: HashMap<BasisKey, Arc<Basis>>,
}

/// What a reduced basis depends on among a point's parameters: (speed, gravity scale) as bits.
type BasisKey = (u64, u64);

/// A group of a chunk: (basis key, crack sites) and the members' indices in the chunk.
type Group = ((BasisKey, Vec<(usize, u64)>), Vec<usize>);

/// The basis key of a point.
fn basis_key(p: &Params) -> BasisKey {
    (p.speed_rad_s.to_bits(), p.gravity_scale.to_bits())
}

/// The crack sites of a point: the ensembles' grouping key with the speed.
fn sites(p: &Params) -> Vec<(usize, u64)> {
    p.cracks.iter().map(|c| (c.element, c.position_m.to_bits())).collect()
}

impl<'a> Runner<'a> {
    /// A runner of `sweep` at `precision` on `engine`.
    pub fn new(sweep: &'a Sweep, precision: Precision, engine: &'a Engine) -> Self {
        Runner { sweep, precision, engine, bases: HashMap::new() }
    }

    /// Check, before any point runs, that the sweep's settings hold at every point: the basis of
    /// every setting [`Sweep::basis_settings`] lists (every speed and gravity scale of a grid,
    /// in each combination; a sample's extremes) is built, in parallel, and the first
    /// [`MAX_BASES`] of them kept for the run. A refusal names the sweep file's JSON path
    /// (`grid.gravity_scale[j]`, `sample.params.gravity_scale`, `run.modes`, `run.cutoff_hz`,
    /// `run.steps_per_rev`) and the speed's; the first refused setting in the points' order is
    /// reported.
    pub fn precheck(&mut self) -> Result<()> {
        let sweep = self.sweep;
        let settings = sweep.basis_settings();
        let built: Vec<Result<Option<(BasisKey, Basis)>>> = settings
            .par_iter()
            .enumerate()
            .map(|(i, s)| {
                let b = basis_at(sweep, s.speed, s.gravity_scale)?;
                Ok((i < MAX_BASES).then(|| ((s.speed.to_bits(), s.gravity_scale.to_bits()), b)))
            })
            .collect();
        for (b, s) in built.into_iter().zip(&settings) {
            if let Some((key, basis)) = b.map_err(|e| setting_refusal(sweep, s, e))? {
                self.bases.insert(key, Arc::new(basis));
            }
        }
        Ok(())
    }

    /// Run the points `ids` (in this order): grouped by speed (one reduced basis each) and crack
    /// sites (one shared buffer each), every group one ensemble; on the CPU backend the groups run
    /// in parallel. Records come back in the order of `ids`.
    pub fn run(&mut self, ids: &[usize]) -> Result<(Vec<Record>, RunInfo)> {
        let t0 = Instant::now();
        let sweep = self.sweep;
        let params: Vec<Params> = ids.par_iter().map(|&id| sweep.params(id)).collect();
        // Groups in order of first appearance, each keeping its points' order.
        let mut groups: Vec<Group> = Vec::new();
        let mut index: HashMap<(BasisKey, Vec<(usize, u64)>), usize> = HashMap::new();
        for (i, p) in params.iter().enumerate() {
            let key = (basis_key(p), sites(p));
            match index.get(&key) {
                Some(&g) => groups[g].1.push(i),
                None => {
                    index.insert(key.clone(), groups.len());
                    groups.push((key, vec![i]));
                }
            }
        }
        // The bases this chunk needs, built in parallel.
        let mut need: Vec<BasisKey> = groups.iter().map(|((s, _), _)| *s).filter(|s| !self.bases.contains_key(s)).collect();
        need.sort_unstable();
        need.dedup();
        if self.bases.len() + need.len() > MAX_BASES {
            let keep: std::collections::HashSet<BasisKey> = groups.iter().map(|((s, _), _)| *s).collect();
            self.bases.retain(|s, _| keep.contains(s));
        }
        let built: Vec<(BasisKey, Basis)> = need
            .par_iter()
            .map(|&s| basis_at(sweep, f64::from_bits(s.0), f64::from_bits(s.1)).map(|b| (s, b)))
            .collect::<Result<Vec<_>>>()?;
        for (s, b) in built {
            self.bases.insert(s, Arc::new(b));
        }
        let (precision, engine, bases) = (self.precision, self.engine, &self.bases);
        let one = |((speed, _), members): &Group| -> Result<BlockOut> {
            let basis = &bases[speed];
            let mut recs = Vec::with_capacity(members.len());
            let (mut steps, mut gpu) = (0u64, None);
            for part in members.chunks(BLOCK) {
                let gids: Vec<usize> = part.iter().map(|&i| ids[i]).collect();
                let gp: Vec<Params> = part.iter().map(|&i| params[i].clone()).collect();
                let (r, st, g) = match precision {
                    Precision::F32 => block::<f32>(sweep, basis, &gids, &gp, engine)?,
                    Precision::F64 => block::<f64>(sweep, basis, &gids, &gp, engine)?,
                };
                recs.extend(r);
                steps += st;
                if let Some(g) = g {
                    *gpu.get_or_insert(0.0) += g;
                }
            }
            Ok((recs, steps, gpu))
        };
        let outs: Vec<BlockOut> = match engine {
            Engine::Cpu => groups.par_iter().map(one).collect::<Result<Vec<_>>>()?,
            Engine::Gpu(..) => groups.iter().map(one).collect::<Result<Vec<_>>>()?,
        };
        let mut info = RunInfo::default();
        let mut out: Vec<Record> = Vec::with_capacity(ids.len());
        for (r, st, g) in outs {
            out.extend(r);
            info.steps += st;
            if let Some(g) = g {
                *info.gpu_s.get_or_insert(0.0) += g;
            }
        }
        // Back to the order asked for.
        let pos: HashMap<usize, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        out.sort_by_key(|r| pos[&r.id]);
        info.wall_s = t0.elapsed().as_secs_f64();
        Ok((out, info))
    }
}

/// Run the points `ids` of `sweep` (in this order) at `precision` on `engine`.
pub fn run_points(sweep: &Sweep, ids: &[usize], precision: Precision, engine: &Engine) -> Result<(Vec<Record>, RunInfo)> {
    Runner::new(sweep, precision, engine).run(ids)
}

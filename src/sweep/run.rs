//! Running a sweep's points: grouped by speed (each speed has its own reduced basis), in blocks
//! of at most [`BLOCK`] points (bounded memory), each block one ensemble advanced by the chosen
//! backend; one [`Record`] per point, in point order. A point's record depends only on the point
//! (not on the block, the batch or the backend's chunking).

use super::dataset::Record;
use super::spec::Sweep;
use crate::error::Result;
use crate::gpu::ensemble::{advance_gpu, GpuOptions, GpuReal, GpuStats};
use crate::gpu::GpuContext;
use crate::reduced::basis::{build, Basis, Truncation};
use crate::reduced::ensemble::Ensemble;
use crate::reduced::kernel::{State, Traj};
use crate::reduced::prepare::CaseOptions;
use crate::reduced::run::DEFAULT_CHUNK;
use crate::reduced::{Precision, ReducedRun};
use crate::report::reduced_positions;
use crate::sim::steady::RunStatus;
use std::time::Instant;

/// Most points prepared and advanced at once.
pub const BLOCK: usize = 16_384;

/// Where the ensembles run.
pub enum Engine {
    /// rayon over the CPU kernel.
    Cpu,
    /// A GPU adapter.
    Gpu(Box<GpuContext>, GpuOptions),
}

impl Engine {
    /// "cpu" or "gpu".
    pub fn name(&self) -> &'static str {
        match self {
            Engine::Cpu => "cpu",
            Engine::Gpu(..) => "gpu",
        }
    }

    /// The adapter's description, or the CPU's threads.
    pub fn describe(&self) -> String {
        match self {
            Engine::Cpu => format!("cpu ({} threads)", rayon::current_num_threads()),
            Engine::Gpu(ctx, _) => ctx.describe(),
        }
    }
}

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

/// The reduced basis of the sweep's model at `speed` [rad/s].
pub fn basis_at(sweep: &Sweep, speed: f64) -> Result<Basis> {
    let mut spec = sweep.rotor.spec.clone();
    spec.speed = speed;
    let rotor = crate::model::Rotor::new(spec)?;
    build(&rotor, sweep.spec.run.steps_per_rev, truncation(sweep))
}

/// A record from a finished run: the positions, or none (and status `diverged`) when the run
/// diverged or any value is not finite (never NaN in a dataset).
pub fn record(sweep: &Sweep, id: usize, rotor: &crate::model::Rotor, run: &ReducedRun) -> Record {
    let mut status = run.status();
    let mut positions = reduced_positions(rotor, sweep.node, run);
    let finite = positions.iter().all(|p| {
        let mut all = p.horizontal.iter().chain(&p.vertical);
        all.all(|h| h.amplitude.is_finite() && h.phase.is_finite())
            && p.axial.iter().chain(&p.torsional).flatten().all(|h| h.amplitude.is_finite() && h.phase.is_finite())
            && p.control_current
                .iter()
                .flat_map(|c| c.horizontal.iter().chain(&c.vertical))
                .all(|h| h.amplitude.is_finite() && h.phase.is_finite())
    });
    if !finite {
        status = RunStatus::Diverged;
        positions.clear();
    }
    Record {
        id,
        params: sweep.params(id),
        status,
        revs_to_steady: run.revs_to_steady,
        failure: run.stats.failure.clone(),
        touchdown_bearings: run.stats.touchdown_bearings.clone(),
        positions,
    }
}

fn block<T: GpuReal>(sweep: &Sweep, basis: &Basis, ids: &[usize], engine: &Engine, info: &mut RunInfo) -> Result<Vec<Record>>
where
    Traj<T>: bytemuck::Pod,
    State<T>: bytemuck::Pod,
{
    let base = case_options(sweep);
    let mut rotors = Vec::with_capacity(ids.len());
    let mut opts = Vec::with_capacity(ids.len());
    for &id in ids {
        let p = sweep.params(id);
        rotors.push(sweep.rotor_of(&p)?);
        opts.push(CaseOptions { p_scale: p.p_scale, d_scale: p.d_scale, ..base.clone() });
    }
    let t0 = Instant::now();
    let mut ens = Ensemble::<T>::new(basis, &rotors, &opts)?;
    let ti = Instant::now();
    match engine {
        Engine::Cpu => ens.advance_cpu(DEFAULT_CHUNK),
        Engine::Gpu(ctx, o) => {
            let s: GpuStats = advance_gpu(ctx, &mut ens, o)?;
            if let Some(g) = s.gpu_s {
                *info.gpu_s.get_or_insert(0.0) += g;
            }
        }
    }
    let integrate_s = ti.elapsed().as_secs_f64();
    let wall = t0.elapsed().as_secs_f64();
    info.steps += ens.state_ints.iter().map(|s| s.steps as u64).sum::<u64>();
    Ok(ids
        .iter()
        .enumerate()
        .map(|(i, &id)| {
            let run = ens.result(i, &rotors[i], basis, &opts[i], T::PRECISION, wall, integrate_s);
            record(sweep, id, &rotors[i], &run)
        })
        .collect())
}

/// Run the points `ids` of `sweep` (in this order) at `precision` on `engine`.
pub fn run_points(sweep: &Sweep, ids: &[usize], precision: Precision, engine: &Engine) -> Result<(Vec<Record>, RunInfo)> {
    let t0 = Instant::now();
    let mut info = RunInfo::default();
    // Group by speed, in order of first appearance; every group keeps the points' order.
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    for &id in ids {
        let s = sweep.params(id).speed_rad_s;
        match groups.iter_mut().find(|(v, _)| v.to_bits() == s.to_bits()) {
            Some((_, g)) => g.push(id),
            None => groups.push((s, vec![id])),
        }
    }
    let mut out: Vec<Record> = Vec::with_capacity(ids.len());
    for (speed, g) in &groups {
        let basis = basis_at(sweep, *speed)?;
        for chunk in g.chunks(BLOCK) {
            let recs = match precision {
                Precision::F32 => block::<f32>(sweep, &basis, chunk, engine, &mut info)?,
                Precision::F64 => block::<f64>(sweep, &basis, chunk, engine, &mut info)?,
            };
            out.extend(recs);
        }
    }
    // Back to the order asked for.
    let pos: std::collections::HashMap<usize, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    out.sort_by_key(|r| pos[&r.id]);
    info.wall_s = t0.elapsed().as_secs_f64();
    Ok((out, info))
}

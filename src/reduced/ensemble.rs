//! An ensemble of reduced-model trajectories on one shared buffer (one rotor geometry at one
//! speed: the points of a sweep that differ in ψ, depths, unbalance and gains), and the CPU
//! backend that advances them in parallel with rayon, each trajectory with the same
//! [`kernel::advance`] the single run uses. The GPU backend (`crate::gpu::ensemble`) advances the
//! same buffers with the WGSL twin of that function.
//!
//! Trajectories are independent: a trajectory's result depends neither on the ensemble it is in,
//! nor on the chunk size, nor on the thread count (tested).

use super::basis::Basis;
use super::kernel::{self, Real, State, StateInts, Traj, TrajInts, PHASE_DONE};
use super::prepare::{grid_of, point, shared, CaseOptions, Shared};
use super::run::{assemble, check_case, finish_state, max_steps, Channels, Precision, ReducedRun};
use crate::error::{Error, Result};
use crate::model::Rotor;
use rayon::prelude::*;

/// The buffers of an ensemble, as the kernel reads them.
#[derive(Debug, Clone)]
pub struct Ensemble<T: Real> {
    /// Layout, shared data (f64), channels and static offsets.
    pub shared: Shared,
    /// The shared data in the kernel precision.
    pub data: Vec<T>,
    /// Per-trajectory parameters.
    pub traj: Vec<Traj<T>>,
    /// Integer parameters.
    pub ints: Vec<TrajInts>,
    /// State.
    pub state: Vec<State<T>>,
    /// Integer state.
    pub state_ints: Vec<StateInts>,
    /// Most steps any trajectory takes.
    pub max_steps: u64,
}

impl<T: Real> Ensemble<T> {
    /// Prepare the trajectories of `rotors` (one per point: same geometry, their own crack depths
    /// and angles and disc unbalance) with their options `opts` (same run settings, their own
    /// gain scales) on `basis`. The shared data come from the first rotor; the depth tables are
    /// the union of every point's.
    pub fn new(basis: &Basis, rotors: &[Rotor], opts: &[CaseOptions]) -> Result<Self> {
        let (Some(r0), Some(o0)) = (rotors.first(), opts.first()) else {
            return Err(Error::invalid("points", 0, "an ensemble needs at least one point"));
        };
        if rotors.len() != opts.len() {
            return Err(Error::invalid("points", opts.len(), format!("one option set per rotor ({})", rotors.len())));
        }
        check_case(basis, o0)?;
        for (i, (r, o)) in rotors.iter().zip(opts).enumerate() {
            let same_sites = r.spec.cracks.len() == r0.spec.cracks.len()
                && r.spec.cracks.iter().zip(&r0.spec.cracks).all(|(a, b)| a.element == b.element && a.position == b.position);
            if !same_sites {
                return Err(Error::invalid(format!("points[{i}].cracks"), "elements/positions", "must match the ensemble's first point"));
            }
            let same_run = o.crack_mode == o0.crack_mode
                && o.iterations == o0.iterations
                && o.min_revs == o0.min_revs
                && o.max_revs == o0.max_revs
                && o.record_revs == o0.record_revs
                && o.periodic_starts == o0.periodic_starts
                && o.node == o0.node;
            if !same_run {
                return Err(Error::invalid(format!("points[{i}]"), "run settings", "must match the ensemble's first point"));
            }
        }
        let mut grid: Vec<usize> = rotors.iter().zip(opts).flat_map(|(r, o)| grid_of(r, o)).collect();
        grid.sort_unstable();
        grid.dedup();
        let sh = shared(basis, r0, o0, &grid)?;
        let data = sh.cast::<T>();
        let points: Vec<_> = rotors.par_iter().zip(opts).map(|(r, o)| point(basis, r, o, &sh, &data)).collect::<Result<Vec<_>>>()?;
        let n = points.len();
        let (mut traj, mut ints, mut state, mut state_ints) =
            (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        for (t, i, s, si) in points {
            traj.push(t);
            ints.push(i);
            state.push(s);
            state_ints.push(si);
        }
        Ok(Ensemble { shared: sh, data, traj, ints, state, state_ints, max_steps: max_steps(basis, o0) })
    }

    /// Number of trajectories.
    pub fn len(&self) -> usize {
        self.traj.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.traj.is_empty()
    }

    /// True when every trajectory has finished.
    pub fn done(&self) -> bool {
        self.state_ints.iter().all(|s| s.phase == PHASE_DONE)
    }

    /// CPU backend: advance every trajectory to its end, `chunk` steps per kernel call, in
    /// parallel over trajectories (rayon's global pool).
    pub fn advance_cpu(&mut self, chunk: u32) {
        let lay = self.shared.layout;
        let (data, max) = (&self.data, self.max_steps);
        let chunk = chunk.max(1);
        self.state.par_iter_mut().zip(self.state_ints.par_iter_mut()).zip(self.traj.par_iter().zip(&self.ints)).for_each(
            |((st, si), (tp, ti))| {
                let mut done = 0u64;
                while si.phase != PHASE_DONE && done < max {
                    kernel::advance(&lay, data, tp, ti, st, si, chunk);
                    done += chunk as u64;
                }
            },
        );
    }

    /// The run record of trajectory `i` (`rotor` its point's rotor, `case` its options; the wall
    /// times are the ensemble's, shared by its trajectories).
    #[allow(clippy::too_many_arguments)]
    pub fn result(
        &self,
        i: usize,
        rotor: &Rotor,
        basis: &Basis,
        case: &CaseOptions,
        precision: Precision,
        wall_s: f64,
        integrate_s: f64,
    ) -> ReducedRun {
        let sh = &self.shared;
        let ch = Channels { outputs: &sh.outputs, currents: &sh.currents, qs_out: &sh.qs_out, ic_static: &sh.ic_static };
        let fin = finish_state(rotor, &sh.layout, ch, &self.state[i], &self.state_ints[i]);
        assemble(basis, case, precision, fin, self.state_ints[i].overflow, wall_s, integrate_s)
    }
}

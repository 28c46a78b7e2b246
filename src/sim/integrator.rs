//! Full-order f64 time integration of equation (1) of the seed paper by the HHT-α method.
//!
//! M q̈ + (B + η_V K_SH + ω G) q̇ + (K_SH + K_sup + ω K_C + ΔK_cracks(q, t)) q
//!   = f_AMB(q, q̇) + f_unbalance(t) + f_gravity.
//!
//! - HHT-α (Hilber, Hughes & Taylor 1977): M a_{n+1} + (1 + α) g_{n+1} − α g_n = 0 with
//!   g = f_int − f_ext, β = (1 − α)²/4, γ = (1 − 2α)/2, α ∈ [−1/3, 0]. Second-order accurate,
//!   unconditionally stable, with numerical dissipation of the (unresolved) highest FE modes.
//! - Nonlinear forces (AMB law with PD control and coil saturation; crack stiffness) are iterated
//!   by a modified Newton method on the constant banded matrix
//!   S0 = M/(βh²) + (1 + α)(K_lin + K_AMB + γ/(βh)(C_lin + C_AMB)) (AMBs linearized at the
//!   operating point), factored once; the cracks' stiffness change, confined to the DOFs of the two
//!   cracked elements, is added exactly through the Woodbury identity with S0⁻¹P precomputed.
//! - Algebraic loop of the breathing cracks: in every iteration the crack-section forces are
//!   recomputed from the current displacements with the current crack stiffness, and the open
//!   regions from them; a step is accepted only when both the displacement correction and the open
//!   regions have stopped changing.
//! - The shaft angle is derived from the integer step counter (no drift of t += h).

use super::banded::{Banded, BandedLu};
use super::crack::{regions_differ, CrackMode, CrackStatus, SimCrack};
use crate::error::{Error, Result};
use crate::model::amb::AmbLaw;
use crate::model::assembly::{amb_laws, Assembly};
use crate::model::dof::{index, UY, UZ};
use crate::model::statics::StaticState;
use crate::model::Rotor;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::TAU;

/// Integrator settings.
#[derive(Debug, Clone)]
pub struct StepOptions {
    /// Time steps per shaft revolution (the step is h = 2π/(ω N)).
    pub steps_per_rev: usize,
    /// HHT α ∈ [−1/3, 0] (0: Newmark average acceleration).
    pub alpha: f64,
    /// Crack behaviour.
    pub crack_mode: CrackMode,
    /// Maximum iterations per step.
    pub max_iterations: usize,
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions { steps_per_rev: 512, alpha: -0.05, crack_mode: CrackMode::Breathing, max_iterations: 30 }
    }
}

/// Counters and flags of a run.
///
/// Read back (a `simulate --json` document, [`crate::report::CaseReport`]), the two flags must
/// be given; the counters and the names default to 0 and empty when absent.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct RunStats {
    /// Steps taken.
    #[serde(default)]
    pub steps: u64,
    /// Newton iterations in total.
    #[serde(default)]
    pub iterations: u64,
    /// Largest number of iterations of one step.
    #[serde(default)]
    pub max_iterations_in_step: usize,
    /// Steps that hit the iteration limit (accepted with the last iterate).
    #[serde(default)]
    pub unconverged_steps: u64,
    /// Steps in which a crack's open region changed during the iterations.
    #[serde(default)]
    pub crack_updates: u64,
    /// Touchdown: a journal reached its backup clearance.
    pub touchdown: bool,
    /// Names of the bearings that touched down.
    #[serde(default)]
    pub touchdown_bearings: Vec<String>,
    /// The solution diverged (non-finite, a journal beyond the air gap, or a numerical failure);
    /// the run stopped.
    pub diverged: bool,
    /// Why the run stopped, when it did (divergence or numerical failure), for the record;
    /// absent from JSON otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

struct Amb {
    name: String,
    law: AmbLaw,
    dof_y: usize,
    dof_z: usize,
    i_y: f64,
    i_z: f64,
    clearance: f64,
}

impl Amb {
    /// The journal at `x` is at or beyond its backup clearance, or at the magnet (which lies
    /// beyond it: clearance < nominal gap, validated).
    fn touches(&self, x: &DVector<f64>) -> bool {
        let at_magnet = [self.dof_y, self.dof_z].iter().any(|&d| x[d].abs() >= 0.999 * self.law.s0);
        at_magnet || (x[self.dof_y].powi(2) + x[self.dof_z].powi(2)).sqrt() >= self.clearance
    }
}

/// What a step changes, taken and put back around the trial revolutions of the slow modes'
/// monodromy ([`super::restart::SlowModes::monodromy`]).
#[derive(Debug, Clone)]
pub struct Snapshot {
    x: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
    g_prev: DVector<f64>,
    status: Vec<CrackStatus>,
    step: u64,
    stats: RunStats,
}

/// The full-order integrator state.
pub struct FullOrder {
    /// Rotor speed ω [rad/s].
    pub omega: f64,
    /// Time step h [s].
    pub h: f64,
    /// Steps per revolution.
    pub steps_per_rev: usize,
    alpha: f64,
    beta: f64,
    gamma: f64,
    m: Banded,
    /// M factored, for the accelerations of a shifted state ([`Self::shift`]).
    m_lu: BandedLu,
    c: Banded,
    k: Banded,
    s0: BandedLu,
    w: DMatrix<f64>,
    g_pp: DMatrix<f64>,
    p_dofs: Vec<usize>,
    /// Per crack, the Woodbury index of each of its 12 element DOFs.
    p_index: Vec<[usize; 12]>,
    f_grav: DVector<f64>,
    unbalance: Vec<(usize, f64, f64)>,
    ambs: Vec<Amb>,
    /// The cracks (empty when `crack_mode` is `Closed`).
    pub cracks: Vec<SimCrack>,
    /// Their current status.
    pub status: Vec<CrackStatus>,
    crack_mode: CrackMode,
    max_iterations: usize,
    /// Displacements [m, rad].
    pub x: DVector<f64>,
    /// Velocities.
    pub v: DVector<f64>,
    /// Accelerations.
    pub a: DVector<f64>,
    g_prev: DVector<f64>,
    /// Step counter (t = step · h).
    pub step: u64,
    /// Statistics.
    pub stats: RunStats,
}

impl FullOrder {
    /// Set up from the static equilibrium `st` (initial state: q = q_static, q̇ = 0).
    pub fn new(rotor: &Rotor, asm: &Assembly, st: &StaticState, opt: &StepOptions) -> Result<Self> {
        let omega = rotor.spec.speed;
        let min = crate::model::limits::MIN_SIMULATION_SPEED;
        if omega.is_nan() || omega < min {
            return Err(Error::invalid("speed", crate::model::limits::num(omega), format!("must be >= {min} rad/s for a time simulation")));
        }
        if !(opt.steps_per_rev >= 64 && opt.steps_per_rev.is_power_of_two() && opt.steps_per_rev <= 1 << 16) {
            return Err(Error::invalid("steps_per_rev", opt.steps_per_rev, "must be a power of two in 64..=65536"));
        }
        if !(-1.0 / 3.0..=0.0).contains(&opt.alpha) {
            return Err(Error::invalid("hht_alpha", opt.alpha, "must be in [-1/3, 0]"));
        }
        let n = rotor.n_dof();
        let h = TAU / (omega * opt.steps_per_rev as f64);
        let (alpha, beta, gamma) = (opt.alpha, (1.0 - opt.alpha).powi(2) / 4.0, 0.5 - opt.alpha);
        let c_lin = asm.damping(omega);
        let k_lin = asm.stiffness(omega);
        let laws = amb_laws(rotor);
        let ambs: Vec<Amb> = rotor
            .spec
            .ambs
            .iter()
            .zip(&laws)
            .enumerate()
            .map(|(i, (s, l))| Amb {
                name: s.name.clone(),
                law: *l,
                dof_y: index(s.node, UY),
                dof_z: index(s.node, UZ),
                i_y: st.current_y[i],
                i_z: st.current_z[i],
                clearance: s.backup_clearance,
            })
            .collect();
        let mut s0 = &asm.m / (beta * h * h) + (&k_lin + &c_lin * (gamma / (beta * h))) * (1.0 + alpha);
        for (amb, (ly, lz)) in ambs.iter().zip(&st.ambs) {
            s0[(amb.dof_y, amb.dof_y)] += (1.0 + alpha) * (ly.k_eff + gamma / (beta * h) * ly.c_eff);
            s0[(amb.dof_z, amb.dof_z)] += (1.0 + alpha) * (lz.k_eff + gamma / (beta * h) * lz.c_eff);
        }
        let hb = Banded::bandwidth(&s0).max(Banded::bandwidth(&asm.m));
        let s0 = Banded::from_dense(&s0, hb)?.lu()?;
        let m = Banded::from_dense(&asm.m, hb)?;
        let cracks: Vec<SimCrack> = if opt.crack_mode == CrackMode::Closed {
            vec![]
        } else {
            (0..rotor.spec.cracks.len()).map(|k| SimCrack::new(rotor, k)).collect()
        };
        let mut p_dofs: Vec<usize> = cracks.iter().flat_map(|c| c.dofs).collect();
        p_dofs.sort_unstable();
        p_dofs.dedup();
        let mut w = DMatrix::zeros(n, p_dofs.len());
        for (j, &d) in p_dofs.iter().enumerate() {
            let mut e = vec![0.0; n];
            e[d] = 1.0;
            s0.solve_in_place(&mut e);
            w.set_column(j, &DVector::from_vec(e));
        }
        let p_index = cracks.iter().map(|c| std::array::from_fn(|i| p_dofs.binary_search(&c.dofs[i]).expect("crack DOF in P"))).collect();
        let g_pp = DMatrix::from_fn(p_dofs.len(), p_dofs.len(), |i, j| w[(p_dofs[i], j)]);
        let unbalance = rotor.spec.discs.iter().map(|d| (d.node, d.mass * d.eccentricity, d.eccentricity_angle)).collect();
        let full_open = vec![(-1.0, 1.0)];
        let status = cracks.iter().map(|c| c.status(full_open.clone(), 0.0)).collect::<Result<_>>()?;
        let mut me = FullOrder {
            omega,
            h,
            steps_per_rev: opt.steps_per_rev,
            alpha,
            beta,
            gamma,
            m_lu: m.lu()?,
            m,
            c: Banded::from_dense(&c_lin, hb)?,
            k: Banded::from_dense(&k_lin, hb)?,
            s0,
            w,
            g_pp,
            p_dofs,
            p_index,
            f_grav: asm.f_gravity.clone(),
            unbalance,
            ambs,
            cracks,
            status,
            crack_mode: opt.crack_mode,
            max_iterations: opt.max_iterations,
            x: st.q.clone(),
            v: DVector::zeros(n),
            a: DVector::zeros(n),
            g_prev: DVector::zeros(n),
            step: 0,
            stats: RunStats::default(),
        };
        // Cracks at t = 0 in equilibrium with the initial state, then a_0 from M a_0 = −g_0.
        me.settle_cracks(0.0)?;
        let x0 = me.x.clone();
        let v0 = me.v.clone();
        let g0 = me.internal_minus_external(&x0, &v0, 0);
        me.a = me.m_lu.solve(&(-&g0));
        me.g_prev = g0;
        Ok(me)
    }

    /// Shaft angle Ωt at step `s` [rad], from the integer counter.
    pub fn shaft_angle(&self, s: u64) -> f64 {
        TAU * (s % self.steps_per_rev as u64) as f64 / self.steps_per_rev as f64
    }

    /// The state now, to come back to ([`Self::restore`]).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            x: self.x.clone(),
            v: self.v.clone(),
            a: self.a.clone(),
            g_prev: self.g_prev.clone(),
            status: self.status.clone(),
            step: self.step,
            stats: self.stats.clone(),
        }
    }

    /// Come back to a state taken by [`Self::snapshot`], its counters included.
    pub fn restore(&mut self, s: &Snapshot) {
        self.x.copy_from(&s.x);
        self.v.copy_from(&s.v);
        self.a.copy_from(&s.a);
        self.g_prev.copy_from(&s.g_prev);
        self.status.clone_from(&s.status);
        self.step = s.step;
        self.stats.clone_from(&s.stats);
    }

    /// Move the state at the current step by `dx` and `dv` (the slow modes' periodic restart,
    /// [`super::restart`]): the cracks' open regions settled on the new displacements, g taken
    /// at the new state and the accelerations moved by −M⁻¹ Δg, the change of a linear
    /// trajectory shifted by a free motion, so that the HHT-α recurrence goes on as if the run
    /// had come there (no restart of the integrator).
    pub fn shift(&mut self, dx: &DVector<f64>, dv: &DVector<f64>) -> Result<()> {
        self.x += dx;
        self.v += dv;
        // The steps' own tolerance on the regions (`advance`): a zero shift changes nothing.
        self.settle_cracks_to(self.shaft_angle(self.step), 1e-9)?;
        let g = self.internal_minus_external(&self.x, &self.v, self.step);
        self.a -= self.m_lu.solve(&(&g - &self.g_prev));
        self.g_prev = g;
        Ok(())
    }

    fn settle_cracks(&mut self, angle: f64) -> Result<()> {
        self.settle_cracks_to(angle, 1e-12)
    }

    /// Settle the cracks' open regions on the displacements, to `tol` in the regions' ends.
    fn settle_cracks_to(&mut self, angle: f64, tol: f64) -> Result<()> {
        for _ in 0..50 {
            let mut changed = false;
            for k in 0..self.cracks.len() {
                let open = self.crack_region(k, &self.x.clone());
                if regions_differ(&open, &self.status[k].open, tol) {
                    self.status[k] = self.cracks[k].status(open, angle)?;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        Ok(())
    }

    fn crack_region(&self, k: usize, x: &DVector<f64>) -> Vec<(f64, f64)> {
        match self.crack_mode {
            CrackMode::Open => vec![(-1.0, 1.0)],
            _ => self.cracks[k].open_region(&self.status[k], &self.cracks[k].gather(x)),
        }
    }

    /// External force at step `s`: gravity + unbalance.
    fn external(&self, s: u64) -> DVector<f64> {
        let mut f = self.f_grav.clone();
        let th = self.shaft_angle(s);
        let w2 = self.omega * self.omega;
        for &(node, me, beta) in &self.unbalance {
            // Centrifugal force along the rotor-fixed direction (−sin, cos)(Ωt + β).
            f[index(node, UY)] += -me * w2 * (th + beta).sin();
            f[index(node, UZ)] += me * w2 * (th + beta).cos();
        }
        f
    }

    /// Control current of every AMB axis at the current state, [y, z] per AMB in model order [A]:
    /// the PD law's command i_c = i_static − (P x + D ẋ) that `amb_forces` applies (before the
    /// coil currents i0 ± i_c are clipped), the signal an AMB rig measures.
    pub fn control_currents(&self) -> Vec<f64> {
        self.ambs
            .iter()
            .flat_map(|a| [(a.dof_y, a.i_y), (a.dof_z, a.i_z)].map(|(d, ic0)| a.law.control_current(self.x[d], self.v[d], ic0)))
            .collect()
    }

    /// True when every journal is inside its backup clearance (and so inside the air gap).
    pub fn journals_clear(&self) -> bool {
        !self.ambs.iter().any(|a| a.touches(&self.x))
    }

    /// True when a journal is (practically) at the magnet: the force law is singular there.
    fn beyond_gap(&self, x: &DVector<f64>) -> bool {
        self.ambs.iter().any(|a| [a.dof_y, a.dof_z].iter().any(|&d| x[d].abs() >= 0.999 * a.law.s0))
    }

    /// Add the AMB forces on the rotor to `f` (axes beyond the gap contribute nothing; the step
    /// is then flagged as diverged by [`Self::advance`]).
    fn amb_forces(&self, x: &DVector<f64>, v: &DVector<f64>, f: &mut DVector<f64>) {
        for amb in &self.ambs {
            for (d, ic0) in [(amb.dof_y, amb.i_y), (amb.dof_z, amb.i_z)] {
                if x[d].abs() < 0.999 * amb.law.s0 {
                    f[d] += amb.law.force(x[d], amb.law.control_current(x[d], v[d], ic0));
                }
            }
        }
    }

    /// g = f_int − f_ext at (x, v), step `s`, with the current crack status.
    fn internal_minus_external(&self, x: &DVector<f64>, v: &DVector<f64>, s: u64) -> DVector<f64> {
        let mut g = -self.external(s);
        self.c.mul_add(v.as_slice(), g.as_mut_slice(), 1.0);
        self.k.mul_add(x.as_slice(), g.as_mut_slice(), 1.0);
        for (c, st) in self.cracks.iter().zip(&self.status) {
            let fe = st.delta_k * c.gather(x);
            for i in 0..12 {
                g[c.dofs[i]] += fe[i];
            }
        }
        let mut fa = DVector::zeros(x.len());
        self.amb_forces(x, v, &mut fa);
        g - fa
    }

    /// Solve (S0 + (1+α) P ΔK Pᵀ) y = r by the Woodbury identity; `None` when the capacitance
    /// matrix I + D G_PP is singular (the step is then flagged, never solved with zeros).
    fn solve(&self, r: &DVector<f64>) -> Option<DVector<f64>> {
        let z = self.s0.solve(r);
        if self.p_dofs.is_empty() {
            return Some(z);
        }
        let p = self.p_dofs.len();
        let mut d = DMatrix::zeros(p, p);
        for (pix, st) in self.p_index.iter().zip(&self.status) {
            for i in 0..12 {
                for j in 0..12 {
                    d[(pix[i], pix[j])] += (1.0 + self.alpha) * st.delta_k[(i, j)];
                }
            }
        }
        let zp = DVector::from_fn(p, |i, _| z[self.p_dofs[i]]);
        let cap = DMatrix::identity(p, p) + &d * &self.g_pp;
        let y = cap.lu().solve(&(&d * zp)).filter(|y| y.iter().all(|v| v.is_finite()))?;
        Some(z - &self.w * y)
    }

    /// Stop the run with a numerical failure: flagged as diverged with the reason.
    fn fail(&mut self, reason: &str) -> bool {
        self.stats.diverged = true;
        self.stats.failure = Some(format!("step {}: {reason}", self.step + 1));
        false
    }

    /// Advance one step. Returns false (and sets `stats.diverged`) when the run must stop.
    pub fn advance(&mut self) -> bool {
        let (h, beta, gamma, alpha) = (self.h, self.beta, self.gamma, self.alpha);
        let s1 = self.step + 1;
        let angle = self.shaft_angle(s1);
        let xt = &self.x + &self.v * h + &self.a * (h * h * (0.5 - beta));
        let vt = &self.v + &self.a * ((1.0 - gamma) * h);
        let mut x = &xt + &self.a * (beta * h * h);
        // Crack frames turn to the new angle with the previous open regions.
        for (c, st) in self.cracks.iter().zip(self.status.iter_mut()) {
            c.rotate(st, angle);
        }
        let mut iters = 0;
        let mut updated = false;
        let mut converged = false;
        while iters < self.max_iterations {
            iters += 1;
            let a1 = (&x - &xt) / (beta * h * h);
            let v1 = &vt + &a1 * (gamma * h);
            let g1 = self.internal_minus_external(&x, &v1, s1);
            let mut r = &g1 * (1.0 + alpha) - &self.g_prev * alpha;
            self.m.mul_add(a1.as_slice(), r.as_mut_slice(), 1.0);
            let Some(dx) = self.solve(&(-r)) else {
                return self.fail("singular Woodbury capacitance matrix in the crack update");
            };
            x += &dx;
            let scale = x.amax().max(1e-6);
            let mut changed = false;
            for k in 0..self.cracks.len() {
                let open = self.crack_region(k, &x);
                if regions_differ(&open, &self.status[k].open, 1e-9) {
                    match self.cracks[k].status(open, angle) {
                        Ok(st) => self.status[k] = st,
                        Err(e) => return self.fail(&e.to_string()),
                    }
                    changed = true;
                }
            }
            updated |= changed;
            if !x.iter().all(|v| v.is_finite()) {
                break;
            }
            if !changed && dx.amax() <= 1e-11 * scale {
                converged = true;
                break;
            }
        }
        let a1 = (&x - &xt) / (beta * h * h);
        let v1 = &vt + &a1 * (gamma * h);
        self.stats.steps += 1;
        self.stats.iterations += iters as u64;
        self.stats.max_iterations_in_step = self.stats.max_iterations_in_step.max(iters);
        self.stats.crack_updates += updated as u64;
        if !converged {
            self.stats.unconverged_steps += 1;
        }
        // A stop in a step whose iterations did not converge is reached by no solution of the
        // equations: the message says so, so that an integrator failure is not read as physics.
        let unconverged = if converged {
            String::new()
        } else {
            format!(
                " in a step whose iterations did not converge ({iters} of {}): a state no solution reaches, the integrator failed",
                self.max_iterations
            )
        };
        if !x.iter().all(|v| v.is_finite()) {
            return self.fail(&format!("non-finite displacements{unconverged}"));
        }
        // Touchdown before the gap: a journal at the magnet is beyond its backup clearance
        // (clearance < nominal gap, validated), so a run that stops there names the bearing(s).
        for amb in &self.ambs {
            if amb.touches(&x) {
                self.stats.touchdown = true;
                if !self.stats.touchdown_bearings.contains(&amb.name) {
                    self.stats.touchdown_bearings.push(amb.name.clone());
                }
            }
        }
        if self.beyond_gap(&x) {
            return self.fail(&format!("a journal reached the magnet (beyond 0.999 of the nominal air gap){unconverged}"));
        }
        self.g_prev = self.internal_minus_external(&x, &v1, s1);
        self.x = x;
        self.v = v1;
        self.a = a1;
        self.step = s1;
        true
    }
}

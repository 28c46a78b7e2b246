//! The reduced basis of a rotor: undamped modes of the uncracked rotor linearized at its gravity
//! operating point, kept up to a cutoff, and the residual (static minus modal) flexibility that
//! keeps every local force exact in the static limit (`docs/REDUCED.md` §2).
//!
//! Linear system at the operating point (AMBs linearized with their nominal gains):
//! M p̈ + C_L ṗ + K_L p = F, C_L = B + η_V K_SH + ω G + C_AMB, K_L = K_SH + K_sup + ω K_C + K_AMB,
//! p measured from the static equilibrium q_s. Modes Φ of (M, K_s), K_s = K_L − ω K_C (symmetric).
//! With M_r = ΦᵀMΦ, K_r = ΦᵀK_LΦ, C_r = ΦᵀC_LΦ (so that any basis, even a slightly
//! non-orthogonal one, is handled exactly) the response is p = Φ η + G F with
//!
//!   η̈ + M_r⁻¹C_r η̇ + M_r⁻¹K_r η = M_r⁻¹ Φᵀ F,      G = K_L⁻¹ − Φ K_r⁻¹ Φᵀ.
//!
//! In the static limit η = K_r⁻¹ΦᵀF and p = K_L⁻¹ F exactly, whatever the cutoff, including the
//! circulatory term ω K_C (G is built from K_L itself, not from its symmetric part). A free
//! rotor's rigid-body modes are left out of Φ and K_L⁻¹ is taken on the supported subspace
//! (`model::rigid`).

use crate::error::{Error, Result};
use crate::modal::undamped::undamped_modes;
use crate::modal::ModeKind;
use crate::model::amb::AmbLaw;
use crate::model::assembly::{amb_laws, Assembly, LinearSystem};
use crate::model::limits::{num, MIN_SIMULATION_SPEED};
use crate::model::rigid::RigidBody;
use crate::model::statics::{equilibrium, StaticState};
use crate::model::Rotor;
use nalgebra::DMatrix;
use std::f64::consts::{PI, TAU};

/// Most modes the reduced model keeps (fixed size of the kernel's modal arrays).
pub const MAX_MODES: usize = 32;

/// Explicit RK4 is stable for h·ω ≤ 2√2 on the imaginary axis; the step is chosen so that the
/// highest kept mode stays at h·ω_max ≤ 2.5 (12 % margin, and the amplitude error of a lightly
/// damped mode per step, (hω)⁶/144 ≈ 1.7 at the limit, only affects modes far above 8X).
pub const RK4_LIMIT: f64 = 2.5;

/// Fewest steps per revolution (the floor: the 8X harmonic gets 32 steps per period).
pub const MIN_STEPS_PER_REV: usize = 256;

/// Most steps per revolution.
pub const MAX_STEPS_PER_REV: usize = 1 << 16;

/// Which modes to keep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Truncation {
    /// Every mode the step can integrate: f ≤ RK4_LIMIT/(2π h) at the requested steps per
    /// revolution (the default: extra modes cost little, n² per stage, and lower the error).
    #[default]
    StepLimit,
    /// The lowest `n` modes; the step is refined (steps per revolution doubled) until they are stable.
    Modes(usize),
    /// Every mode up to this frequency [Hz]; the step is refined until they are stable.
    CutoffHz(f64),
}

/// The reduced basis.
#[derive(Debug, Clone)]
pub struct Basis {
    /// Rotor speed ω [rad/s] the basis is built for (ω G, ω K_C, the operating point).
    pub omega: f64,
    /// Steps per revolution the basis is integrated with (power of two, ≥ 256).
    pub steps_per_rev: usize,
    /// Time step h = 2π/(ω N) [s].
    pub h: f64,
    /// Undamped natural frequencies of the kept modes [Hz] (of M, K_s).
    pub frequencies_hz: Vec<f64>,
    /// Their dominant motion.
    pub kinds: Vec<ModeKind>,
    /// Mode shapes Φ (n_dof × n_modes), mass-normalized.
    pub phi: DMatrix<f64>,
    /// Force projection Ψ = Φ M_r⁻ᵀ (modal force = Ψᵀ F).
    pub psi_basis: DMatrix<f64>,
    /// M_r⁻¹ K_r.
    pub kd: DMatrix<f64>,
    /// M_r⁻¹ C_r.
    pub cd: DMatrix<f64>,
    /// M_r = ΦᵀMΦ (≈ I).
    pub mr: DMatrix<f64>,
    /// ΦᵀK_sΦ: the symmetric modal stiffness (undamped checks).
    pub ks_r: DMatrix<f64>,
    /// Residual flexibility G = K_L⁻¹ − Φ K_r⁻¹ Φᵀ (n_dof × n_dof) [m/N, rad/(N·m)].
    pub g: DMatrix<f64>,
    /// K_L (for the exactness checks).
    pub k_l: DMatrix<f64>,
    /// C_L, the linear damping at the operating point (material damping η_V K_SH, supports,
    /// AMBs, ω G): the first-order damping lag of the residual motion, −G C_L G Ḟ
    /// (`docs/REDUCED.md` §3).
    pub c_l: DMatrix<f64>,
    /// Ψᵀ C_L G (n_modes × n_dof): the damping force on the kept modes of the residual
    /// (quasi-static) motion G Ḟ, first order in C_L (`docs/REDUCED.md` §3).
    pub psi_basis_cg: DMatrix<f64>,
    /// Static equilibrium of the uncracked rotor (q_s, static currents, AMB linearization).
    pub statics: StaticState,
    /// AMB force laws (nominal gains).
    pub laws: Vec<AmbLaw>,
    /// Mass matrix (for the checks).
    pub m: DMatrix<f64>,
    /// Rigid-body modes of a free rotor (not integrated: no load acts along them).
    pub rigid: RigidBody,
}

impl Basis {
    /// Number of kept modes.
    pub fn n_modes(&self) -> usize {
        self.phi.ncols()
    }
}

/// Smallest power of two N ≥ `requested` with RK4 stable for `omega_max` [rad/s] at speed `omega`.
pub fn stable_steps(requested: usize, omega: f64, omega_max: f64) -> usize {
    let mut n = requested.max(MIN_STEPS_PER_REV).next_power_of_two();
    while n < MAX_STEPS_PER_REV && TAU / (omega * n as f64) * omega_max > RK4_LIMIT {
        n *= 2;
    }
    n
}

/// Build the basis of `rotor` at its speed, for `steps_per_rev` requested steps per revolution.
pub fn build(rotor: &Rotor, steps_per_rev: usize, trunc: Truncation) -> Result<Basis> {
    let omega = rotor.spec.speed;
    if omega.is_nan() || omega < MIN_SIMULATION_SPEED {
        return Err(Error::invalid("speed", num(omega), format!("must be >= {MIN_SIMULATION_SPEED} rad/s for a time simulation")));
    }
    if !(steps_per_rev.is_power_of_two() && (MIN_STEPS_PER_REV..=MAX_STEPS_PER_REV).contains(&steps_per_rev)) {
        return Err(Error::invalid(
            "steps_per_rev",
            steps_per_rev,
            format!("the reduced model needs a power of two in {MIN_STEPS_PER_REV}..={MAX_STEPS_PER_REV}"),
        ));
    }
    let asm = Assembly::new(rotor);
    let st = equilibrium(rotor, &asm)?;
    let sys = LinearSystem::new(rotor, &asm, omega, &st.ambs);
    let n = rotor.n_dof();
    let ks = &sys.k - &asm.k_c * omega;
    // A free rotor's rigid-body modes are not integrated: no load of the model acts along them
    // (`model::rigid`), so their coordinates stay at rest; the residual flexibility below is
    // that of the elastic modes on the supported subspace.
    let rigid = RigidBody::of(rotor, &sys.m);
    let all = undamped_modes(&sys.m, &ks, (MAX_MODES + rigid.kinds.len()).min(n))?;
    let found = all.iter().filter(|m| m.rigid_body).count();
    if found != rigid.kinds.len() {
        return Err(Error::Numerical(format!(
            "reduced basis: {found} rigid-body mode(s) found, {} expected from the free directions",
            rigid.kinds.len()
        )));
    }
    let candidates: Vec<_> = all.into_iter().filter(|m| !m.rigid_body).take(MAX_MODES).collect();
    let keep: Vec<_> = match trunc {
        Truncation::Modes(k) => {
            if !(1..=MAX_MODES).contains(&k) {
                return Err(Error::invalid("--modes", k, format!("must be in 1..={MAX_MODES}")));
            }
            candidates.into_iter().take(k).collect()
        }
        Truncation::CutoffHz(f) => {
            if !(f.is_finite() && f > 0.0 && f <= 1e6) {
                return Err(Error::invalid("--cutoff-hz", num(f), "must be in (0, 1e6] Hz"));
            }
            let k: Vec<_> = candidates.into_iter().filter(|m| m.frequency_hz <= f).collect();
            if k.is_empty() {
                return Err(Error::invalid("--cutoff-hz", num(f), "keeps no mode: it must be at least the lowest natural frequency"));
            }
            k
        }
        Truncation::StepLimit => {
            let h = TAU / (omega * steps_per_rev as f64);
            let k: Vec<_> = candidates.into_iter().filter(|m| m.omega * h <= RK4_LIMIT).collect();
            if k.is_empty() {
                return Err(Error::invalid(
                    "steps_per_rev",
                    steps_per_rev,
                    "is too coarse for even the lowest mode of this rotor (RK4 needs h·ω ≤ 2.5)",
                ));
            }
            k
        }
    };
    let omega_max = keep.iter().map(|m| m.omega).fold(0.0, f64::max);
    let steps = stable_steps(steps_per_rev, omega, omega_max);
    if TAU / (omega * steps as f64) * omega_max > RK4_LIMIT {
        return Err(Error::invalid(
            "--modes / --cutoff-hz",
            format!("{:.1} Hz", omega_max / TAU),
            format!("needs more than {MAX_STEPS_PER_REV} steps per revolution at {} rad/s: keep fewer modes", num(omega)),
        ));
    }
    let nm = keep.len();
    let phi = DMatrix::from_fn(n, nm, |i, j| keep[j].shape[i]);
    let mr = phi.transpose() * &sys.m * &phi;
    let kr = phi.transpose() * &sys.k * &phi;
    let cr = phi.transpose() * &sys.c * &phi;
    let ks_r = phi.transpose() * &ks * &phi;
    let off = (&mr - DMatrix::identity(nm, nm)).amax();
    if off > 1e-6 {
        return Err(Error::Numerical(format!("reduced basis: the kept modes are not mass-orthonormal (|ΦᵀMΦ − I| = {off:e})")));
    }
    let mr_inv = mr.clone().try_inverse().ok_or_else(|| Error::Numerical("reduced basis: singular modal mass".into()))?;
    let kr_inv = kr.clone().try_inverse().ok_or_else(|| Error::Numerical("reduced basis: singular modal stiffness".into()))?;
    // G = K_L⁻¹ − Φ K_r⁻¹ Φᵀ = P_L K_L⁻¹ P_R with P_L = I − Φ K_r⁻¹ Φᵀ K_L, P_R = I − K_L Φ K_r⁻¹ Φᵀ
    // (exact for any Φ). The explicit difference cancels when a support is soft (the default
    // rig's 1 N·m/rad torsional spring: cond K_L ≈ 3e14), and the LU's error lies along the soft
    // mode, which is kept; P_L removes that error, P_R keeps the kept modes out of the loads.
    //
    // A free rotor: K_L is singular along the rigid-body modes R. With the shifted K̃ = K_L +
    // (M R) Λ (M R)ᵀ (`RigidBody::shifted`) and the basis [R, Φ], the same formula gives
    // K̃⁻¹ − [R, Φ] K̃_r⁻¹ [R, Φ]ᵀ: K̃⁻¹ = R Λ⁻¹ Rᵀ + (the supported-subspace flexibility), and the
    // R Λ⁻¹ Rᵀ part cancels exactly, leaving the residual flexibility of the elastic modes.
    let (k_g, phi_g, kr_g_inv) = if rigid.is_empty() {
        (sys.k.clone(), phi.clone(), kr_inv.clone())
    } else {
        let k_g = rigid.shifted(&sys.k, &sys.m);
        let phi_g = DMatrix::from_fn(n, nm + rigid.kinds.len(), |i, j| if j < nm { phi[(i, j)] } else { rigid.shapes[(i, j - nm)] });
        let kr_g = phi_g.transpose() * &k_g * &phi_g;
        let inv = kr_g.try_inverse().ok_or_else(|| Error::Numerical("reduced basis: singular shifted modal stiffness".into()))?;
        (k_g, phi_g, inv)
    };
    let lu = k_g.clone().lu();
    let kphi = &k_g * &phi_g;
    let p_r = DMatrix::identity(n, n) - &kphi * &kr_g_inv * phi_g.transpose();
    let x = lu.solve(&p_r).ok_or_else(|| {
        Error::Numerical("reduced basis: the linearized stiffness is singular (the rotor is not supported in every direction)".into())
    })?;
    let g = &x - &phi_g * (&kr_g_inv * (phi_g.transpose() * &k_g * &x));
    if !g.iter().all(|v| v.is_finite()) {
        return Err(Error::Numerical("reduced basis: non-finite residual flexibility".into()));
    }
    let psi_basis = &phi * mr_inv.transpose();
    let psi_basis_cg = psi_basis.transpose() * &sys.c * &g;
    Ok(Basis {
        psi_basis_cg,
        omega,
        steps_per_rev: steps,
        h: 2.0 * PI / (omega * steps as f64),
        frequencies_hz: keep.iter().map(|m| m.frequency_hz).collect(),
        kinds: keep.iter().map(|m| m.kind).collect(),
        psi_basis,
        kd: &mr_inv * &kr,
        cd: &mr_inv * &cr,
        phi,
        mr,
        ks_r,
        g,
        k_l: sys.k,
        c_l: sys.c,
        statics: st,
        laws: amb_laws(rotor),
        m: sys.m,
        rigid,
    })
}

//! Static equilibrium under gravity.
//!
//! With gravity compensation the vertical AMB channels carry the weight with the journals centred:
//! the bearing forces are the reactions of the shaft pinned (u_z = 0) at the compensated journals,
//! and the static currents follow exactly from the force law at x = 0, F = k_i i_c0. The full
//! nonlinear equilibrium (force law with P feedback and the static currents) is then solved by
//! Newton's method; with compensation it returns the journals centred, which is checked in tests.
//! The equilibrium is that of the spinning rotor: the circulatory term ω K_C of material damping
//! is included. Its forces are self-equilibrated (rigid-body motion is in the null space of
//! K_bend), so it does not change the bearing reactions, but it bends the shaft sideways (the
//! classical horizontal deflection of a spinning, internally damped shaft under gravity).

use super::amb::AmbLaw;
use super::assembly::{amb_laws, AmbOperatingPoint, Assembly};
use super::dof::{index, UY, UZ};
use super::limits::{num, MIN_SUPPORT_STIFFNESS};
use super::rigid::RigidBody;
use super::Rotor;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The static equilibrium of a rotor.
#[derive(Debug, Clone)]
pub struct StaticState {
    /// Displacements [m, rad] (all DOFs).
    pub q: DVector<f64>,
    /// Per AMB: static control current of the vertical channel [A].
    pub current_z: Vec<f64>,
    /// Per AMB: static control current of the horizontal channel [A] (0: no horizontal load).
    pub current_y: Vec<f64>,
    /// Per AMB: vertical bearing force on the rotor [N] (+ up).
    pub force_z: Vec<f64>,
    /// Newton iterations of the nonlinear solve.
    pub iterations: usize,
    /// Linearization of every AMB at this point (y, z).
    pub ambs: AmbOperatingPoint,
}

/// Force of every AMB axis on the rotor for displacements `q` and static currents, P feedback only.
fn amb_forces(rotor: &Rotor, laws: &[AmbLaw], q: &DVector<f64>, cy: &[f64], cz: &[f64]) -> DVector<f64> {
    let mut f = DVector::zeros(q.len());
    for (i, (spec, law)) in rotor.spec.ambs.iter().zip(laws).enumerate() {
        for (dof, ic0) in [(UY, cy[i]), (UZ, cz[i])] {
            let g = index(spec.node, dof);
            let x = q[g];
            f[g] += law.force(x, law.control_current(x, 0.0, ic0));
        }
    }
    f
}

/// Refuse a rotor that has no static equilibrium: lateral supports (AMBs, or linear bearings with
/// stiffness in that plane) at two different nodes at least in each plane. Without them the
/// stiffness matrix is singular in a direction that gravity loads and a solve returns garbage (a
/// rotor "falling" to −1e59 m), so this is an input error naming the field, not a numerical one.
/// Axially and in torsion the rotor may be free (no support with a positive stiffness: see
/// [`super::rigid`]); a support softer than the smallest accepted stiffness is refused, since it
/// would leave a near-singular direction that is neither supported nor exactly free.
pub fn check_supported(rotor: &Rotor) -> Result<()> {
    let spec = &rotor.spec;
    for (plane, field) in [("y", "k_yy"), ("z", "k_zz")] {
        let mut nodes: Vec<usize> = spec.ambs.iter().map(|a| a.node).collect();
        let k = |b: &crate::model::LinearBearingSpec| if plane == "y" { b.k_yy } else { b.k_zz };
        nodes.extend(spec.linear_bearings.iter().filter(|b| k(b) >= MIN_SUPPORT_STIFFNESS).map(|b| b.node));
        nodes.sort_unstable();
        nodes.dedup();
        if nodes.len() < 2 {
            return Err(Error::invalid(
                "ambs, linear_bearings",
                format!("{} supported node(s) in the {plane} plane", nodes.len()),
                format!(
                    "the rotor needs lateral supports at two different nodes at least (AMBs, or linear bearings with {field} >= {MIN_SUPPORT_STIFFNESS} N/m); \
                     otherwise it has no static equilibrium (it falls or tilts freely)"
                ),
            ));
        }
    }
    for (list, name, what) in
        [(&spec.axial_supports, "axial_supports", "slide along x"), (&spec.torsional_supports, "torsional_supports", "turn about x")]
    {
        let stiffest = list.iter().map(|s| s.stiffness).fold(0.0, f64::max);
        if stiffest > 0.0 && stiffest < MIN_SUPPORT_STIFFNESS {
            return Err(Error::invalid(
                name,
                format!("largest stiffness {}", num(stiffest)),
                format!(
                    "a support needs stiffness >= {MIN_SUPPORT_STIFFNESS} (N/m, N m/rad), or no stiffness at all (0, or no entry) for a rotor \
                     free to {what} (rigid-body mode, solved on the supported subspace)"
                ),
            ));
        }
    }
    Ok(())
}

/// Solve the static equilibrium (the rotor must pass [`check_supported`]). A free rotor's
/// equilibrium is the one on the supported subspace, mass-orthogonal to its rigid-body modes
/// (every solve uses the shifted stiffness of [`RigidBody::shifted`]).
pub fn equilibrium(rotor: &Rotor, asm: &Assembly) -> Result<StaticState> {
    check_supported(rotor)?;
    let laws = amb_laws(rotor);
    let n = rotor.n_dof();
    let k = asm.stiffness(rotor.spec.speed);
    let f = &asm.f_gravity;
    let rigid = RigidBody::of(rotor, &asm.m);
    // A free rotor has an equilibrium only for loads without a net axial force or torque; the
    // model's loads have none (gravity is along −z), so this guards the formulation.
    let net = rigid.load_components(f).amax();
    if net > 1e-12 * f.amax().max(1.0) {
        return Err(Error::Numerical(format!("static equilibrium: the load has a component {net:e} along a rigid-body mode")));
    }
    let shift = |a: &DMatrix<f64>| rigid.shifted(a, &asm.m);
    // 1. Reactions of the shaft pinned at the compensated journals.
    let constrained: Vec<usize> = rotor.spec.ambs.iter().filter(|a| a.gravity_compensation).map(|a| index(a.node, UZ)).collect();
    let mut cz = vec![0.0; laws.len()];
    let cy = vec![0.0; laws.len()];
    if !constrained.is_empty() {
        // The pinned problem is solved with the other AMBs as linear springs (k_eff at i_c0 = 0).
        let mut kp = k.clone();
        for (spec, law) in rotor.spec.ambs.iter().zip(&laws) {
            let lin = law.linearize(0.0);
            for dof in [UY, UZ] {
                let g = index(spec.node, dof);
                if !(spec.gravity_compensation && dof == UZ) {
                    kp[(g, g)] += lin.k_eff;
                }
            }
        }
        let free: Vec<usize> = (0..n).filter(|i| !constrained.contains(i)).collect();
        let kps = shift(&kp);
        let kff = DMatrix::from_fn(free.len(), free.len(), |i, j| kps[(free[i], free[j])]);
        let ff = DVector::from_fn(free.len(), |i, _| f[free[i]]);
        let qf = kff.lu().solve(&ff).filter(|x| x.iter().all(|v| v.is_finite())).ok_or_else(|| {
            Error::Numerical(
                "static equilibrium: the rotor pinned at the AMB journals is not supported (axial, torsional or lateral supports missing)"
                    .into(),
            )
        })?;
        let mut q = DVector::zeros(n);
        for (i, &g) in free.iter().enumerate() {
            q[g] = qf[i];
        }
        let r = &kp * &q - f;
        for (i, (spec, law)) in rotor.spec.ambs.iter().zip(&laws).enumerate() {
            if spec.gravity_compensation {
                cz[i] = law.static_current(r[index(spec.node, UZ)]);
                let limit = (law.i_max - law.i0).min(law.i0);
                if cz[i].abs() >= limit {
                    return Err(Error::invalid(
                        format!("ambs[{i}] ({})", spec.name),
                        format!("{} A static current", num(cz[i])),
                        format!(
                            "the weight share {} N it carries needs |i_c0| < {} A (coil currents 0..max_coil_current): \
                             a stronger bearing (bias_current, max_coil_current, pole_area, turns) or a lighter rotor (discs[].mass) is needed",
                            num(r[index(spec.node, UZ)]),
                            num(limit)
                        ),
                    ));
                }
            }
        }
    }
    // 2. Nonlinear equilibrium by Newton's method, from the linear solution with k_eff.
    let mut q = DVector::zeros(n);
    let mut iterations = 0;
    let mut converged = false;
    for it in 0..50 {
        iterations = it + 1;
        let fa = amb_forces(rotor, &laws, &q, &cy, &cz);
        let res = &k * &q - f - &fa;
        let scale = f.amax().max(1.0);
        // Jacobian: K − ∂f_amb/∂q (diagonal entries at the journals, central differences).
        let mut jac = k.clone();
        for (i, (spec, law)) in rotor.spec.ambs.iter().zip(&laws).enumerate() {
            for (dof, ic0) in [(UY, cy[i]), (UZ, cz[i])] {
                let g = index(spec.node, dof);
                let h = 1e-7 * law.s0;
                let fx = |x: f64| law.force(x, law.control_current(x, 0.0, ic0));
                jac[(g, g)] -= (fx(q[g] + h) - fx(q[g] - h)) / (2.0 * h);
            }
        }
        let dq = shift(&jac)
            .lu()
            .solve(&(-&res))
            .ok_or_else(|| Error::Numerical("static equilibrium: singular Jacobian (rotor not supported in every direction)".into()))?;
        q += &dq;
        if res.amax() <= 1e-12 * scale && it > 0 || dq.amax() < 1e-15 {
            converged = true;
            break;
        }
    }
    // The strict test above can stall at the rounding level of an ill-conditioned K (a soft
    // torsional drive next to stiff bending); what must hold is the force balance itself.
    let scale = f.amax().max(1.0);
    let residual = (&k * &q - f - amb_forces(rotor, &laws, &q, &cy, &cz)).amax();
    if !(converged || residual <= 1e-8 * scale) || !q.iter().all(|v| v.is_finite()) {
        return Err(Error::Numerical(format!(
            "static equilibrium: Newton's method did not converge in {iterations} iterations (force residual {residual:e} N)"
        )));
    }
    if !rigid.is_empty() {
        // Rounding leaves the Newton updates a trace along the rigid-body modes: remove it.
        q = rigid.project_out(&q, &asm.m);
    }
    for (i, spec) in rotor.spec.ambs.iter().enumerate() {
        let r = q[index(spec.node, UY)].hypot(q[index(spec.node, UZ)]);
        if r >= spec.backup_clearance {
            return Err(Error::invalid(
                format!("ambs[{i}] ({})", spec.name),
                format!("journal at {} m from the centre in static equilibrium", num(r)),
                format!(
                    "must stay inside the backup clearance {} m: the bearing cannot hold the rotor's weight share",
                    num(spec.backup_clearance)
                ),
            ));
        }
    }
    let fa = amb_forces(rotor, &laws, &q, &cy, &cz);
    let force_z = rotor.spec.ambs.iter().map(|a| fa[index(a.node, UZ)]).collect();
    let ambs = laws.iter().zip(&cz).zip(&cy).map(|((l, &z), &y)| (l.linearize(y), l.linearize(z))).collect();
    Ok(StaticState { q, current_z: cz, current_y: cy, force_z, iterations, ambs })
}

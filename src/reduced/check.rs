//! Exactness checks of the reduced formulation against the full-order matrices, for cracks
//! frozen fully open at a fixed shaft angle (docs/REDUCED.md §5): the static deflection, which
//! the residual flexibility makes exact whatever the cutoff, and the undamped natural
//! frequencies of the open-crack rotor. Dense f64 (nalgebra); used by the tests and `compare`.

use super::basis::Basis;
use super::prepare::crack_operators;
use crate::crack::element::rotation;
use crate::error::{Error, Result};
use crate::modal::undamped::undamped_modes;
use crate::model::Rotor;
use crate::sim::crack::SimCrack;
use nalgebra::{DMatrix, DVector, SMatrix};

/// Per crack: its 12 DOFs, B, H, C_crack (fully open) and R(φ) at shaft angle `theta`.
type Frozen = (Vec<[usize; 12]>, Vec<SMatrix<f64, 12, 6>>, Vec<SMatrix<f64, 6, 6>>, Vec<SMatrix<f64, 6, 6>>, Vec<SMatrix<f64, 12, 12>>);

fn frozen(rotor: &Rotor, theta: f64) -> Frozen {
    let n = rotor.spec.cracks.len();
    let mut out: Frozen = (vec![], vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let sc = SimCrack::new(rotor, k);
        let (b, h) = crack_operators(rotor, k);
        out.0.push(sc.dofs);
        out.1.push(b);
        out.2.push(h);
        out.3.push(sc.flexibility(&[(-1.0, 1.0)]));
        out.4.push(rotation(theta + sc.angle));
    }
    out
}

/// The openings' compatibility matrix I − C (W − H) of all cracks, with W_kl = B_kᵀ R_k Z_kl R_lᵀ B_l
/// for the flexibility `z` between the cracked elements (static Z = Φ K_r⁻¹ Φᵀ + G, or G alone
/// when the modal part is kept as coordinates).
fn crack_system(
    dofs: &[[usize; 12]],
    bs: &[SMatrix<f64, 12, 6>],
    hs: &[SMatrix<f64, 6, 6>],
    cs: &[SMatrix<f64, 6, 6>],
    rs: &[SMatrix<f64, 12, 12>],
    z: &DMatrix<f64>,
) -> DMatrix<f64> {
    let nc = dofs.len();
    let mut a = DMatrix::<f64>::identity(6 * nc, 6 * nc);
    for k in 0..nc {
        for l in 0..nc {
            let zkl = SMatrix::<f64, 12, 12>::from_fn(|i, j| z[(dofs[k][i], dofs[l][j])]);
            let mut e = bs[k].transpose() * rs[k] * zkl * rs[l].transpose() * bs[l];
            if k == l {
                e -= hs[k];
            }
            let ce = cs[k] * e;
            for i in 0..6 {
                for j in 0..6 {
                    a[(6 * k + i, 6 * l + j)] -= ce[(i, j)];
                }
            }
        }
    }
    a
}

/// Crack-induced static deflection p (from the uncracked equilibrium q_s, AMBs linearized) of
/// the rotor with every crack frozen fully open at shaft angle `theta`: (reduced, full order).
/// Reduced: δ from (I − C (W − H)) δ = C Bᵀ R q_s with W through Φ K_r⁻¹ Φᵀ + G, then
/// p = (Φ K_r⁻¹ Φᵀ + G) Σ Rᵀ B δ. Full: (K_L + Σ ΔK) p = −Σ ΔK q_s with the cracked elements of
/// the full order (`SimCrack`).
pub fn static_open(basis: &Basis, rotor: &Rotor, theta: f64) -> Result<(DVector<f64>, DVector<f64>)> {
    let (dofs, bs, hs, cs, rs) = frozen(rotor, theta);
    let nc = dofs.len();
    let n = basis.phi.nrows();
    let kr = &basis.mr * &basis.kd;
    let kr_inv = kr.try_inverse().ok_or_else(|| Error::Numerical("singular modal stiffness".into()))?;
    let z = &basis.phi * kr_inv * basis.phi.transpose() + &basis.g;
    let qs = &basis.statics.q;
    let a = crack_system(&dofs, &bs, &hs, &cs, &rs, &z);
    let mut rhs = DVector::<f64>::zeros(6 * nc);
    for k in 0..nc {
        let qk = SMatrix::<f64, 12, 1>::from_fn(|i, _| qs[dofs[k][i]]);
        let cy = cs[k] * (bs[k].transpose() * rs[k] * qk);
        for i in 0..6 {
            rhs[6 * k + i] = cy[i];
        }
    }
    let delta = a.lu().solve(&rhs).ok_or_else(|| Error::Numerical("singular crack system".into()))?;
    let mut f = DVector::<f64>::zeros(n);
    for k in 0..nc {
        let dk = SMatrix::<f64, 6, 1>::from_fn(|i, _| delta[6 * k + i]);
        let g = rs[k].transpose() * bs[k] * dk;
        for i in 0..12 {
            f[dofs[k][i]] += g[i];
        }
    }
    let p_red = &z * f;
    // Full order.
    let mut k_full = basis.k_l.clone();
    let mut load = DVector::<f64>::zeros(n);
    for (kk, d) in dofs.iter().enumerate() {
        let sc = SimCrack::new(rotor, kk);
        let st = sc.status(vec![(-1.0, 1.0)], theta)?;
        let qe = SMatrix::<f64, 12, 1>::from_fn(|i, _| qs[d[i]]);
        let fe = st.delta_k * qe;
        for i in 0..12 {
            load[d[i]] -= fe[i];
            for j in 0..12 {
                k_full[(d[i], d[j])] += st.delta_k[(i, j)];
            }
        }
    }
    // A free rotor: the mass-orthogonal solution, as the statics (`model::rigid`).
    let p_full =
        basis.rigid.shifted(&k_full, &basis.m).lu().solve(&load).ok_or_else(|| Error::Numerical("singular cracked stiffness".into()))?;
    Ok((p_red, p_full))
}

/// The lowest `count` undamped natural frequencies [Hz] of the rotor with every crack frozen
/// fully open at shaft angle `theta` (symmetric stiffness, AMBs linearized): (reduced, full).
/// Reduced: the massless openings condensed into the modal stiffness, Φᵀ K_s Φ − Σ Φᵀ Rᵀ B Z_η
/// with δ = Z_η η from (I − C (W − H)) δ = C Bᵀ R Φ_c η; full: the cracked K_s + Σ ΔK.
pub fn frequencies_open(basis: &Basis, rotor: &Rotor, theta: f64, count: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let (dofs, bs, hs, cs, rs) = frozen(rotor, theta);
    let nc = dofs.len();
    let nm = basis.n_modes();
    let g = &basis.g;
    let a = crack_system(&dofs, &bs, &hs, &cs, &rs, g);
    let mut rhs = DMatrix::<f64>::zeros(6 * nc, nm);
    for k in 0..nc {
        let phik = DMatrix::from_fn(12, nm, |i, m| basis.phi[(dofs[k][i], m)]);
        let y = DMatrix::from_fn(6, 12, |i, j| (bs[k].transpose() * rs[k])[(i, j)]) * phik;
        let cdm = DMatrix::from_fn(6, 6, |i, j| cs[k][(i, j)]);
        rhs.rows_mut(6 * k, 6).copy_from(&(cdm * y));
    }
    let zeta = a.lu().solve(&rhs).ok_or_else(|| Error::Numerical("singular crack system".into()))?;
    let mut kred = basis.ks_r.clone();
    for k in 0..nc {
        let phik = DMatrix::from_fn(12, nm, |i, m| basis.phi[(dofs[k][i], m)]);
        let rb = DMatrix::from_fn(12, 6, |i, j| (rs[k].transpose() * bs[k])[(i, j)]);
        kred -= phik.transpose() * rb * zeta.rows(6 * k, 6);
    }
    let kred = (&kred + kred.transpose()) * 0.5;
    let red = undamped_modes(&basis.mr, &kred, count.min(nm))?.iter().map(|m| m.frequency_hz).collect();
    let asm = crate::model::assembly::Assembly::new(rotor);
    let mut ks = &basis.k_l - &asm.k_c * basis.omega;
    for (kk, d) in dofs.iter().enumerate() {
        let st = SimCrack::new(rotor, kk).status(vec![(-1.0, 1.0)], theta)?;
        let dk = (st.delta_k + st.delta_k.transpose()) * 0.5;
        for i in 0..12 {
            for j in 0..12 {
                ks[(d[i], d[j])] += dk[(i, j)];
            }
        }
    }
    // The reduced model has no rigid-body modes (a free rotor's are not integrated): compare the
    // elastic ones.
    let full = undamped_modes(&basis.m, &ks, count + basis.rigid.kinds.len())?
        .iter()
        .filter(|m| !m.rigid_body)
        .take(count)
        .map(|m| m.frequency_hz)
        .collect();
    Ok((red, full))
}

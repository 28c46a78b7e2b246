//! The exact AMB force law of one axis relative to the static point: twin of
//! `shaders/reduced/amb.wgsl`.

use super::*;

/// (the static current i_s is added on the host in f64: in f32 it would swamp the change).
/// With F = k_m (A² − B²), A = i₊/(s0 − x), B = i₋/(s0 + x), A − A_s is formed from the current
/// change and p directly (no difference of two large forces).
/// Exact AMB force law of one axis relative to the static point, without cancellation:
/// returns (Δf, i_c): the correction f_AMB(x_s + p, ṗ) − f_AMB(x_s, 0) + k_eff p + c_eff ṗ [N]
/// (what the nominal linear law in the modes misses) and the control-current change i_c − i_s [A]
pub fn amb_axis<T: Real>(a: &TrajAxis<T>, p: T, pdot: T) -> (T, T) {
    let x = a.xs + p;
    let dip = -a.dpx - a.p * p - a.d * pdot;
    let lo = T::ZERO;
    let ups = clamp_to(a.up, lo, a.imax);
    let ums = clamp_to(a.um, lo, a.imax);
    let up = a.up + dip;
    let um = a.um - dip;
    let in_p = a.up >= lo && a.up <= a.imax && up >= lo && up <= a.imax;
    let in_m = a.um >= lo && a.um <= a.imax && um >= lo && um <= a.imax;
    let dp = if in_p { dip } else { clamp_to(up, lo, a.imax) - ups };
    let dm = if in_m { -dip } else { clamp_to(um, lo, a.imax) - ums };
    let ip = ups + dp;
    let im = ums + dm;
    let gp = a.s0 - x;
    let gps = a.s0 - a.xs;
    let gm = a.s0 + x;
    let gms = a.s0 + a.xs;
    let aa = ip / gp;
    let aas = ups / gps;
    let da = (dp * gps + ups * p) / (gp * gps);
    let bb = im / gm;
    let bbs = ums / gms;
    let db = (dm * gms - ums * p) / (gm * gms);
    let df = a.km * (da * (aa + aas) - db * (bb + bbs)) + a.keff * p + a.ceff * pdot;
    (df, dip)
}

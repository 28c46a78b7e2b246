// The exact AMB force law of one axis relative to the static point: twin of
// `src/reduced/kernel/amb.rs` (cancellation-free; see there).

struct AmbOut { df: R, dip: R }

fn amb_axis(t: u32, ax: u32, p: R, pdot: R) -> AmbOut {
    let a = traj[t].axis[ax];
    let x = a.xs + p;
    let dip = -a.dpx - a.p * p - a.d * pdot;
    let lo = R(0.0);
    let ups = clamp_to(a.up, lo, a.imax);
    let ums = clamp_to(a.um, lo, a.imax);
    let up = a.up + dip;
    let um = a.um - dip;
    let in_p = a.up >= lo && a.up <= a.imax && up >= lo && up <= a.imax;
    let in_m = a.um >= lo && a.um <= a.imax && um >= lo && um <= a.imax;
    var dp = dip;
    if (!in_p) {
        dp = clamp_to(up, lo, a.imax) - ups;
    }
    var dm = -dip;
    if (!in_m) {
        dm = clamp_to(um, lo, a.imax) - ums;
    }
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
    return AmbOut(df, dip);
}

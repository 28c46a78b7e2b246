//! The crack closure line from the sign of K_I along the crack front, and the motion of its ends:
//! twin of `shaders/reduced/closure.wgsl`, function for function.

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
use super::*;

/// Lagrange weights at local coordinate t ∈ [0, 3] on 4 unit-spaced nodes.
pub fn lagrange4<T: Real>(t: T) -> [T; 4] {
    let one = T::ONE;
    let two = T::of(2.0);
    let three = T::of(3.0);
    let six = T::of(6.0);
    [
        -((t - one) * (t - two) * (t - three)) / six,
        t * (t - two) * (t - three) / two,
        -(t * (t - one) * (t - three)) / two,
        t * (t - one) * (t - two) / six,
    ]
}

/// Derivatives of the 4-point Lagrange weights at local coordinate t.
pub fn lagrange4_slope<T: Real>(t: T) -> [T; 4] {
    let (one, two, three, six) = (T::ONE, T::of(2.0), T::of(3.0), T::of(6.0));
    let p = |a: T, b: T, c: T| (t - a) * (t - b) + (t - a) * (t - c) + (t - b) * (t - c);
    [-p(one, two, three) / six, p(T::ZERO, two, three) / two, -p(T::ZERO, one, three) / two, p(T::ZERO, one, two) / six]
}

/// The sign function of K_I on closure bracket [k, k + 1] from cubics through its 4
/// interpolation nodes j0 … j0 + 3 (j0 = k − 1 clamped to the grid; exact at the nodes) of
/// sin θ and ρ(θ), each in Newton form in x = u − j0 ([`cubic_at`]); S = F_z R²/4 − M_η b
/// sin θ + M_ξ ρ is formed from the interpolated values, as [`closure_gradient`] does (forming
/// the cubic of S itself rounds its near-cancelling node values first: ten times the noise in
/// the roots, which the steady-state check then sees). Returns (sin θ's, ρ's, j0).
pub fn bracket_cubic<T: Real>(tc: &TrajCrack<T>, csin: &[T], k: usize) -> ([T; 4], [T; 4], usize) {
    let j0 = if k == 0 { 0 } else { (k - 1).min(CLOSURE_NODES - 4) };
    let newton = |v: [T; 4]| {
        let (two, three, six) = (T::of(2.0), T::of(3.0), T::of(6.0));
        [v[0], v[1] - v[0], (v[2] - two * v[1] + v[0]) / two, (v[3] - three * v[2] + three * v[1] - v[0]) / six]
    };
    let sn = newton([csin[j0], csin[j0 + 1], csin[j0 + 2], csin[j0 + 3]]);
    let rho = newton([tc.rho[j0], tc.rho[j0 + 1], tc.rho[j0 + 2], tc.rho[j0 + 3]]);
    (sn, rho, j0)
}

/// A cubic in Newton form on the nodes 0, 1, 2, 3 at x (nested, 8 flops).
pub fn cubic_at<T: Real>(d: &[T; 4], x: T) -> T {
    d[0] + x * (d[1] + (x - T::ONE) * (d[2] + (x - T::of(2.0)) * d[3]))
}

/// The K_I sign function at closure node k: F_z R²/4 − M_η b sin θ_k + M_ξ ρ(θ_k) (the value
/// the interpolants take there exactly), from fa = F_z R²/4 and mb = M_η b (formed once per
/// closure line: the same values, 4 flops a node).
pub fn node_value<T: Real>(tc: &TrajCrack<T>, csin: &[T], fa: T, mxi: T, mb: T, k: usize) -> T {
    fa - mb * csin[k] + mxi * tc.rho[k]
}

/// Closure node k open (K_I > 0).
pub fn node_open<T: Real>(tc: &TrajCrack<T>, csin: &[T], fa: T, mxi: T, mb: T, k: usize) -> bool {
    node_value(tc, csin, fa, mxi, mb, k) > T::ZERO
}

/// The open part of a crack from its section forces Q: at most two intervals in table
/// coordinates τ ∈ [0, 180] (τ = 3u); returns (count, ends, overflowed).
pub fn closure_line<T: Real>(tc: &TrajCrack<T>, csin: &[T], q: &[T; 6]) -> (u32, [T; 4], bool) {
    let (mxi, fa, mb) = (q[3], q[2] * tc.r2q, q[4] * tc.b);
    let mut ends = [T::ZERO; 4];
    let mut n = 0u32;
    let mut overflow = false;
    let mut open = node_open(tc, csin, fa, mxi, mb, 0);
    let mut start = T::ZERO;
    let tpn = T::of(TABLE_PER_NODE as f64);
    let half = T::of(0.5);
    for k in 0..CLOSURE_NODES - 1 {
        let next = node_open(tc, csin, fa, mxi, mb, k + 1);
        if next != open {
            // Illinois (modified regula falsi) on the bracket [k, k + 1]: superlinear, and the
            // bracket never opens (the interpolant is exact at the nodes).
            let (csn, crho, j0) = bracket_cubic(tc, csin, k);
            let sign_at = |x: T| fa - mb * cubic_at(&csn, x) + mxi * cubic_at(&crho, x);
            let off = T::of(j0 as f64);
            let mut lo = T::of(k as f64);
            let mut hi = T::of((k + 1) as f64);
            // The bracket's ends at their exact node values (the Newton form rounds there, and a
            // sign flipped by rounding would move the root to the wrong end).
            let mut flo = node_value(tc, csin, fa, mxi, mb, k);
            let mut fhi = node_value(tc, csin, fa, mxi, mb, k + 1);
            let mut side = 0i32;
            let mut root = half * (lo + hi);
            for _ in 0..ROOT_STEPS {
                let den = fhi - flo;
                let mut x = if den != T::ZERO { hi - fhi * (hi - lo) / den } else { half * (lo + hi) };
                if !(x > lo && x < hi) {
                    x = half * (lo + hi);
                }
                let fx = sign_at(x - off);
                root = x;
                if fx == T::ZERO {
                    break;
                }
                if (fx > T::ZERO) == (flo > T::ZERO) {
                    lo = x;
                    flo = fx;
                    if side == -1 {
                        fhi *= half;
                    }
                    side = -1;
                } else {
                    hi = x;
                    fhi = fx;
                    if side == 1 {
                        flo *= half;
                    }
                    side = 1;
                }
            }
            if open {
                // An interval ends.
                if n < 2 {
                    ends[2 * n as usize] = start * tpn;
                    ends[2 * n as usize + 1] = root * tpn;
                    n += 1;
                } else {
                    ends[3] = root * tpn;
                    overflow = true;
                }
            } else {
                start = root;
            }
            open = next;
        }
    }
    if open {
        let last = T::of((CLOSURE_NODES - 1) as f64);
        if n < 2 {
            ends[2 * n as usize] = start * tpn;
            ends[2 * n as usize + 1] = last * tpn;
            n += 1;
        } else {
            ends[3] = last * tpn;
            overflow = true;
        }
    }
    (n, ends, overflow)
}

/// Motion of a closure-line end: at the root u (closure-grid coordinate) of the K_I sign
/// function S, returns (∂S/∂Q, ∂S/∂u), so that u̇ = −(∂S/∂Q · Q̇)/(∂S/∂u).
pub fn closure_gradient<T: Real>(tc: &TrajCrack<T>, csin: &[T], q: &[T; 6], u: T) -> ([T; 6], T) {
    let f = u.floor();
    let k = if f < T::ZERO { 0 } else { (f.to_f64() as usize).min(CLOSURE_NODES - 2) };
    let j0 = if k == 0 { 0 } else { (k - 1).min(CLOSURE_NODES - 4) };
    let tt = u - T::of(j0 as f64);
    let l = lagrange4(tt);
    let ld = lagrange4_slope(tt);
    let (mut sn, mut rho, mut snd, mut rhod) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
    for i in 0..4 {
        sn += l[i] * csin[j0 + i];
        rho += l[i] * tc.rho[j0 + i];
        snd += ld[i] * csin[j0 + i];
        rhod += ld[i] * tc.rho[j0 + i];
    }
    ([T::ZERO, T::ZERO, tc.r2q, rho, -(tc.b * sn), T::ZERO], q[3] * rhod - q[4] * tc.b * snd)
}

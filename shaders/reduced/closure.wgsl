// The crack closure line from the sign of K_I: twin of `src/reduced/kernel/closure.rs`, function
// for function (`csin_at` is WGSL's only: the Rust side passes the table as a slice).

fn lagrange4(t: R) -> array<R, 4> {
    let one = R(1.0);
    let two = R(2.0);
    let three = R(3.0);
    let six = R(6.0);
    return array<R, 4>(
        -((t - one) * (t - two) * (t - three)) / six,
        t * (t - two) * (t - three) / two,
        -(t * (t - one) * (t - three)) / two,
        t * (t - one) * (t - two) / six,
    );
}

fn lagrange4_slope(t: R) -> array<R, 4> {
    let one = R(1.0);
    let two = R(2.0);
    let three = R(3.0);
    let six = R(6.0);
    let zero = R(0.0);
    let p0 = (t - one) * (t - two) + (t - one) * (t - three) + (t - two) * (t - three);
    let p1 = (t - zero) * (t - two) + (t - zero) * (t - three) + (t - two) * (t - three);
    let p2 = (t - zero) * (t - one) + (t - zero) * (t - three) + (t - one) * (t - three);
    let p3 = (t - zero) * (t - one) + (t - zero) * (t - two) + (t - one) * (t - two);
    return array<R, 4>(-p0 / six, p1 / two, -p2 / two, p3 / six);
}

fn csin_at(k: u32) -> R {
    return sh[lay.o_csin + k];
}

// Cubics of sin θ and ρ(θ) in Newton form on closure bracket [k, k + 1]'s 4 nodes (see the twin).
struct Cubic { sn: array<R, 4>, rho: array<R, 4>, j0: u32 }

fn bracket_cubic(t: u32, c: u32, k: u32) -> Cubic {
    var j0 = 0u;
    if (k != 0u) {
        j0 = min(k - 1u, CLOSURE_NODES - 4u);
    }
    let two = R(2.0);
    let three = R(3.0);
    let six = R(6.0);
    var out: Cubic;
    out.j0 = j0;
    var v: array<R, 4>;
    for (var i = 0u; i < 4u; i++) {
        v[i] = csin_at(j0 + i);
    }
    out.sn = array<R, 4>(v[0], v[1] - v[0], (v[2] - two * v[1] + v[0]) / two, (v[3] - three * v[2] + three * v[1] - v[0]) / six);
    for (var i = 0u; i < 4u; i++) {
        v[i] = traj[t].crack[c].rho[j0 + i];
    }
    out.rho = array<R, 4>(v[0], v[1] - v[0], (v[2] - two * v[1] + v[0]) / two, (v[3] - three * v[2] + three * v[1] - v[0]) / six);
    return out;
}

fn cubic_at(d: array<R, 4>, x: R) -> R {
    return d[0] + x * (d[1] + (x - R(1.0)) * (d[2] + (x - R(2.0)) * d[3]));
}

struct ClosureOut { n: u32, ends: array<R, 4>, overflow: bool }

// fa = F_z R²/4, mb = M_η b (formed once per closure line).
fn node_value(t: u32, c: u32, fa: R, mxi: R, mb: R, k: u32) -> R {
    return fa - mb * csin_at(k) + mxi * traj[t].crack[c].rho[k];
}

fn node_open(t: u32, c: u32, fa: R, mxi: R, mb: R, k: u32) -> bool {
    return node_value(t, c, fa, mxi, mb, k) > R(0.0);
}

// The open part of crack c from its section forces q: at most two intervals in τ ∈ [0, 180].
fn closure_line(t: u32, c: u32, q: array<R, 6>) -> ClosureOut {
    let mxi = q[3];
    let fa = q[2] * traj[t].crack[c].r2q;
    let mb = q[4] * traj[t].crack[c].b;
    var ends = array<R, 4>(R(0.0), R(0.0), R(0.0), R(0.0));
    var n = 0u;
    var overflow = false;
    var open = node_open(t, c, fa, mxi, mb, 0u);
    var start = R(0.0);
    let tpn = R(TABLE_PER_NODE);
    let half = R(0.5);
    for (var k = 0u; k < CLOSURE_NODES - 1u; k++) {
        let next = node_open(t, c, fa, mxi, mb, k + 1u);
        if (next != open) {
            var lo = R(k);
            var hi = R(k + 1u);
            let cub = bracket_cubic(t, c, k);
            let off = R(cub.j0);
            var flo = node_value(t, c, fa, mxi, mb, k);
            var fhi = node_value(t, c, fa, mxi, mb, k + 1u);
            var side = 0i;
            var root = half * (lo + hi);
            for (var it = 0u; it < ROOT_STEPS; it++) {
                let den = fhi - flo;
                var x = half * (lo + hi);
                if (den != R(0.0)) {
                    x = hi - fhi * (hi - lo) / den;
                }
                if (!(x > lo && x < hi)) {
                    x = half * (lo + hi);
                }
                let xx = x - off;
                let fx = fa - mb * cubic_at(cub.sn, xx) + mxi * cubic_at(cub.rho, xx);
                root = x;
                if (fx == R(0.0)) {
                    break;
                }
                if ((fx > R(0.0)) == (flo > R(0.0))) {
                    lo = x;
                    flo = fx;
                    if (side == -1i) {
                        fhi *= half;
                    }
                    side = -1i;
                } else {
                    hi = x;
                    fhi = fx;
                    if (side == 1i) {
                        flo *= half;
                    }
                    side = 1i;
                }
            }
            if (open) {
                if (n < 2u) {
                    ends[2u * n] = start * tpn;
                    ends[2u * n + 1u] = root * tpn;
                    n += 1u;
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
    if (open) {
        let last = R(CLOSURE_NODES - 1u);
        if (n < 2u) {
            ends[2u * n] = start * tpn;
            ends[2u * n + 1u] = last * tpn;
            n += 1u;
        } else {
            ends[3] = last * tpn;
            overflow = true;
        }
    }
    return ClosureOut(n, ends, overflow);
}

struct Gradient { g: array<R, 6>, su: R }

// At the root u of the K_I sign function S: (∂S/∂Q, ∂S/∂u).
fn closure_gradient(t: u32, c: u32, q: array<R, 6>, u: R) -> Gradient {
    let f = floor(u);
    var k = 0u;
    if (!(f < R(0.0))) {
        k = min(u32(f), CLOSURE_NODES - 2u);
    }
    var j0 = 0u;
    if (k != 0u) {
        j0 = min(k - 1u, CLOSURE_NODES - 4u);
    }
    let tt = u - R(j0);
    let l = lagrange4(tt);
    let ld = lagrange4_slope(tt);
    var sn = R(0.0);
    var rho = R(0.0);
    var snd = R(0.0);
    var rhod = R(0.0);
    for (var i = 0u; i < 4u; i++) {
        let cs = csin_at(j0 + i);
        let r = traj[t].crack[c].rho[j0 + i];
        sn += l[i] * cs;
        rho += l[i] * r;
        snd += ld[i] * cs;
        rhod += ld[i] * r;
    }
    let b = traj[t].crack[c].b;
    let g = array<R, 6>(R(0.0), R(0.0), traj[t].crack[c].r2q, rho, -(b * sn), R(0.0));
    return Gradient(g, q[3] * rhod - q[4] * b * snd);
}

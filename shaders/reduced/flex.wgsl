// C_crack of the open part from the depth tables, with the kept depth-interpolated table segments
// of the closure-line ends: twin of `src/reduced/kernel/flex.rs`.

struct Segments { vals: array<array<array<R, SEGMENT>, 4>, MAX_CRACKS>, cell: array<array<u32, 4>, MAX_CRACKS> }

fn table_cell(tau: R) -> u32 {
    let f = floor(tau);
    var k = 0u;
    if (!(f < R(0.0))) {
        k = u32(f);
    }
    return min(k, POSITIONS - 2u);
}

fn table_segment(t: u32, c: u32, k: u32) -> array<R, SEGMENT> {
    var seg: array<R, SEGMENT>;
    for (var q = 0u; q < 4u; q++) {
        let base = lay.o_tab + tints[t].slots[c][q] * SLOT;
        let n = FLEX_ENTRIES;
        let at = array<u32, 4>(base + k * n, base + POSITIONS * n + k * n, base + (k + 1u) * n, base + POSITIONS * n + (k + 1u) * n);
        let wq = traj[t].crack[c].w[q];
        for (var p = 0u; p < 4u; p++) {
            for (var e = 0u; e < FLEX_ENTRIES; e++) {
                seg[p * FLEX_ENTRIES + e] += wq * sh[at[p] + e];
            }
        }
    }
    return seg;
}

fn keep_segment(t: u32, seg: ptr<function, Segments>, c: u32, x: u32, tau: R) {
    let k = table_cell(tau);
    if ((*seg).cell[c][x] != k + 1u) {
        (*seg).vals[c][x] = table_segment(t, c, k);
        (*seg).cell[c][x] = k + 1u;
    }
}

fn segment_accumulate(seg: ptr<function, Segments>, c: u32, x: u32, tau: R, sign: R, slope: bool, acc: ptr<function, array<R, FLEX_ENTRIES>>) {
    let hth = HTH;
    let one = R(1.0);
    let two = R(2.0);
    let three = R(3.0);
    let four = R(4.0);
    let six = R(6.0);
    let u = tau - R(table_cell(tau));
    let u2 = u * u;
    let u3 = u2 * u;
    var h00: R;
    var h10: R;
    var h01: R;
    var h11: R;
    if (slope) {
        h00 = six * u2 - six * u;
        h10 = (three * u2 - four * u + one) * hth;
        h01 = six * u - six * u2;
        h11 = (three * u2 - two * u) * hth;
    } else {
        h00 = two * u3 - three * u2 + one;
        h10 = (u3 - two * u2 + u) * hth;
        h01 = three * u2 - two * u3;
        h11 = (u3 - u2) * hth;
    }
    let a = sign * h00;
    let b = sign * h10;
    let cc = sign * h01;
    let d = sign * h11;
    let n = FLEX_ENTRIES;
    for (var e = 0u; e < n; e++) {
        (*acc)[e] += a * (*seg).vals[c][x][e] + b * (*seg).vals[c][x][n + e] + cc * (*seg).vals[c][x][2u * n + e]
            + d * (*seg).vals[c][x][3u * n + e];
    }
}

fn to_si(t: u32, c: u32, acc: ptr<function, array<R, FLEX_ENTRIES>>) {
    for (var g = 0u; g < 2u; g++) {
        for (var a = 0u; a < 3u; a++) {
            for (var b = a; b < 3u; b++) {
                let i = group_member(g, a);
                let j = group_member(g, b);
                let cat = u32(i >= 3u) + u32(j >= 3u);
                (*acc)[flex_entry(i, j)] *= traj[t].crack[c].si_factors[cat];
            }
        }
    }
}

fn crack_flexibility(t: u32, seg: ptr<function, Segments>, c: u32, n: u32, ends: array<R, 4>) -> array<R, FLEX_ENTRIES> {
    var acc: array<R, FLEX_ENTRIES>;
    for (var p = 0u; p < n; p++) {
        let x1 = 2u * p + 1u;
        keep_segment(t, seg, c, x1, ends[x1]);
        segment_accumulate(seg, c, x1, ends[x1], R(1.0), false, &acc);
        let x0 = 2u * p;
        keep_segment(t, seg, c, x0, ends[x0]);
        segment_accumulate(seg, c, x0, ends[x0], -R(1.0), false, &acc);
    }
    to_si(t, c, &acc);
    return acc;
}

fn crack_flexibility_slope(t: u32, seg: ptr<function, Segments>, c: u32, x: u32, tau: R) -> array<R, FLEX_ENTRIES> {
    var acc: array<R, FLEX_ENTRIES>;
    keep_segment(t, seg, c, x, tau);
    segment_accumulate(seg, c, x, tau, R(1.0), true, &acc);
    to_si(t, c, &acc);
    return acc;
}

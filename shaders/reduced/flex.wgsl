// C_crack of the open part from the depth tables: twin of `src/reduced/kernel/flex.rs`.

fn table_accumulate(t: u32, c: u32, tau: R, sign: R, slope: bool, acc: ptr<function, array<R, SYM>>) {
    let hth = HTH;
    let one = R(1.0);
    let two = R(2.0);
    let three = R(3.0);
    let four = R(4.0);
    let six = R(6.0);
    let f = floor(tau);
    var k = 0u;
    if (!(f < R(0.0))) {
        k = u32(f);
    }
    if (k > POSITIONS - 2u) {
        k = POSITIONS - 2u;
    }
    let x = tau - R(k);
    let x2 = x * x;
    let x3 = x2 * x;
    var h00: R;
    var h10: R;
    var h01: R;
    var h11: R;
    if (slope) {
        h00 = six * x2 - six * x;
        h10 = (three * x2 - four * x + one) * hth;
        h01 = six * x - six * x2;
        h11 = (three * x2 - two * x) * hth;
    } else {
        h00 = two * x3 - three * x2 + one;
        h10 = (x3 - two * x2 + x) * hth;
        h01 = three * x2 - two * x3;
        h11 = (x3 - x2) * hth;
    }
    for (var q = 0u; q < 4u; q++) {
        let base = lay.o_tab + tints[t].slots[c][q] * SLOT;
        let wq = traj[t].crack[c].w[q] * sign;
        let g0 = base + k * SYM;
        let g1 = g0 + SYM;
        let d0 = base + POSITIONS * SYM + k * SYM;
        let d1 = d0 + SYM;
        for (var e = 0u; e < SYM; e++) {
            (*acc)[e] += wq * (h00 * sh[g0 + e] + h10 * sh[d0 + e] + h01 * sh[g1 + e] + h11 * sh[d1 + e]);
        }
    }
}

fn to_si(t: u32, c: u32, acc: ptr<function, array<R, SYM>>) {
    for (var i = 0u; i < 6u; i++) {
        for (var j = i; j < 6u; j++) {
            let cat = u32(i >= 3u) + u32(j >= 3u);
            (*acc)[sym(i, j)] *= traj[t].crack[c].si_factors[cat];
        }
    }
}

fn crack_flexibility(t: u32, c: u32, n: u32, ends: array<R, 4>) -> array<R, SYM> {
    var acc: array<R, SYM>;
    for (var p = 0u; p < n; p++) {
        table_accumulate(t, c, ends[2u * p + 1u], R(1.0), false, &acc);
        table_accumulate(t, c, ends[2u * p], -R(1.0), false, &acc);
    }
    to_si(t, c, &acc);
    return acc;
}

fn crack_flexibility_slope(t: u32, c: u32, tau: R) -> array<R, SYM> {
    var acc: array<R, SYM>;
    table_accumulate(t, c, tau, R(1.0), true, &acc);
    to_si(t, c, &acc);
    return acc;
}

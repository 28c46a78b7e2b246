// Small dense algebra: LU with partial pivoting of the crack compatibility system (n ≤ 12, row
// stride 12): twin of `src/reduced/kernel/linalg.rs`.

// U's diagonal is kept as its reciprocals (see the twin).
fn lu_factor(a: ptr<function, array<R, 144>>, piv: ptr<function, array<u32, 12>>, n: u32) -> bool {
    for (var col = 0u; col < n; col++) {
        var p = col;
        var best = abs((*a)[col * 12u + col]);
        for (var r = col + 1u; r < n; r++) {
            let v = abs((*a)[r * 12u + col]);
            if (v > best) {
                best = v;
                p = r;
            }
        }
        if (!(best > R(0.0))) {
            return false;
        }
        (*piv)[col] = p;
        if (p != col) {
            for (var c = 0u; c < n; c++) {
                let tmp = (*a)[col * 12u + c];
                (*a)[col * 12u + c] = (*a)[p * 12u + c];
                (*a)[p * 12u + c] = tmp;
            }
        }
        let inv = R(1.0) / (*a)[col * 12u + col];
        (*a)[col * 12u + col] = inv;
        for (var r = col + 1u; r < n; r++) {
            let f = (*a)[r * 12u + col] * inv;
            (*a)[r * 12u + col] = f;
            for (var c = col + 1u; c < n; c++) {
                let v = (*a)[col * 12u + c];
                (*a)[r * 12u + c] -= f * v;
            }
        }
    }
    return true;
}

fn lu_solve(a: ptr<function, array<R, 144>>, piv: ptr<function, array<u32, 12>>, b: ptr<function, array<R, 12>>, n: u32) {
    for (var col = 0u; col < n; col++) {
        let pc = (*piv)[col];
        let tmp = (*b)[col];
        (*b)[col] = (*b)[pc];
        (*b)[pc] = tmp;
    }
    for (var col = 0u; col < n; col++) {
        let v = (*b)[col];
        for (var r = col + 1u; r < n; r++) {
            (*b)[r] -= (*a)[r * 12u + col] * v;
        }
    }
    for (var rr = n; rr > 0u; rr--) {
        let r = rr - 1u;
        var x = (*b)[r];
        for (var c = r + 1u; c < n; c++) {
            x -= (*a)[r * 12u + c] * (*b)[c];
        }
        (*b)[r] = x * (*a)[r * 12u + r];
    }
}

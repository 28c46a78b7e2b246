//! Decoupled DOF blocks: the connected components of the sparsity graph of the system matrices.
//! For the uncracked rotor these are the two bending planes (merged by gyroscopics and the
//! circulatory term when spinning), axial and torsional motion. Solving per block keeps
//! (nearly) degenerate modes of different blocks from mixing and makes the dense solves smaller.

use nalgebra::DMatrix;

fn find(p: &mut [usize], i: usize) -> usize {
    let mut r = i;
    while p[r] != r {
        r = p[r];
    }
    let mut i = i;
    while p[i] != r {
        let n = p[i];
        p[i] = r;
        i = n;
    }
    r
}

/// Connected components of the union of the sparsity patterns of `mats` (all n×n), each sorted.
pub fn blocks(mats: &[&DMatrix<f64>]) -> Vec<Vec<usize>> {
    let n = mats[0].nrows();
    let mut p: Vec<usize> = (0..n).collect();
    for m in mats {
        for j in 0..n {
            for i in 0..n {
                if i != j && m[(i, j)] != 0.0 {
                    let (a, b) = (find(&mut p, i), find(&mut p, j));
                    if a != b {
                        p[a.max(b)] = a.min(b);
                    }
                }
            }
        }
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut root_of = vec![usize::MAX; n];
    for i in 0..n {
        let r = find(&mut p, i);
        if root_of[r] == usize::MAX {
            root_of[r] = out.len();
            out.push(Vec::new());
        }
        out[root_of[r]].push(i);
    }
    out
}

/// The sub-matrix of `m` on `idx` × `idx`.
pub fn sub(m: &DMatrix<f64>, idx: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(idx.len(), idx.len(), |i, j| m[(idx[i], idx[j])])
}

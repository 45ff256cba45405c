//! Helpers shared by the `fe_*` integration tests: dense copies of sparse matrices and a dense
//! solve with prescribed DOFs (the test meshes are small).
#![allow(dead_code)]

use faer::sparse::SparseColMat;
use nalgebra::{DMatrix, DVector, Vector3};

/// Dense nalgebra copy of a faer sparse matrix.
pub fn dense(m: &SparseColMat<usize, f64>) -> DMatrix<f64> {
    let d = m.to_dense();
    DMatrix::from_fn(d.nrows(), d.ncols(), |i, j| d[(i, j)])
}

/// Solves K u = f for the free DOFs with u prescribed on `fixed` (dof, value); returns the full
/// u and the reactions r = K u − f (nonzero only on the prescribed DOFs).
pub fn solve_prescribed(
    k: &DMatrix<f64>,
    f: &DVector<f64>,
    fixed: &[(usize, f64)],
) -> (DVector<f64>, DVector<f64>) {
    let n = k.nrows();
    let mut is_fixed = vec![None; n];
    for &(d, v) in fixed {
        is_fixed[d] = Some(v);
    }
    let free: Vec<usize> = (0..n).filter(|&d| is_fixed[d].is_none()).collect();
    let mut u = DVector::zeros(n);
    for (d, v) in is_fixed.iter().enumerate() {
        if let Some(v) = v {
            u[d] = *v;
        }
    }
    let rhs_full = f - k * &u;
    let kff = DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
    let rhs = DVector::from_fn(free.len(), |i, _| rhs_full[free[i]]);
    let sol = kff
        .cholesky()
        .expect("test system must be positive definite after the supports")
        .solve(&rhs);
    for (i, &d) in free.iter().enumerate() {
        u[d] = sol[i];
    }
    let r = k * &u - f;
    (u, r)
}

/// Node-major DOF vector from per-node vectors.
pub fn flatten(v: &[Vector3<f64>]) -> DVector<f64> {
    DVector::from_fn(3 * v.len(), |i, _| v[i / 3][i % 3])
}

/// Per-node vectors from a node-major DOF vector.
pub fn unflatten(v: &DVector<f64>) -> Vec<Vector3<f64>> {
    (0..v.len() / 3)
        .map(|a| Vector3::new(v[3 * a], v[3 * a + 1], v[3 * a + 2]))
        .collect()
}

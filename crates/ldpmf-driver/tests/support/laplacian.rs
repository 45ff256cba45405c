//! A sparse SPD test matrix and its Cholesky factor, shared by the subtree-solve test
//! (`tests/subtree_solve.rs`) and its criterion bench (`benches/subtree_solve.rs`).
#![allow(dead_code)]

use ldpmf_assembly::faer::dyn_stack::{MemBuffer, MemStack};
use ldpmf_assembly::faer::sparse::linalg::SupernodalThreshold;
use ldpmf_assembly::faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use ldpmf_assembly::faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use ldpmf_assembly::faer::traits::ComplexField;
use ldpmf_assembly::faer::{Conj, Mat, Par, Side};
use ldpmf_driver::quasi_static::subtree_solve::{Real, SubtreeSolve};

/// Lower triangle of the 7-point Laplacian of an m × m × m grid plus a diagonal shift (SPD;
/// the diagonal varies a little, so that no two solutions are alike), n = m³.
pub fn laplacian_3d(m: usize) -> SparseColMat<usize, f64> {
    let id = |i: usize, j: usize, k: usize| (i * m + j) * m + k;
    let mut t = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let a = id(i, j, k);
                t.push(Triplet::new(a, a, 6.1 + 0.01 * (a % 7) as f64));
                if i + 1 < m {
                    t.push(Triplet::new(id(i + 1, j, k), a, -1.0));
                }
                if j + 1 < m {
                    t.push(Triplet::new(id(i, j + 1, k), a, -1.0));
                }
                if k + 1 < m {
                    t.push(Triplet::new(id(i, j, k + 1), a, -1.0));
                }
            }
        }
    }
    let n = m * m * m;
    SparseColMat::try_new_from_triplets(n, n, &t).expect("valid triplets")
}

/// Symbolic parameters that force a supernodal factor (the subtree solve's case).
pub fn supernodal() -> CholeskySymbolicParams<'static> {
    CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        ..Default::default()
    }
}

/// A numeric Cholesky factor (AMD ordering) with the scratch of its solves.
pub struct Factor<T> {
    pub symbolic: SymbolicCholesky<usize>,
    pub values: Vec<T>,
    pub scratch: MemBuffer,
}

/// The factor of `k` (lower triangle) in the arithmetic T, `params` for the symbolic analysis.
pub fn factor<T: ComplexField + Default + Clone>(
    k: SparseColMatRef<'_, usize, T>,
    params: CholeskySymbolicParams<'_>,
) -> Factor<T> {
    let symbolic =
        factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
            .expect("symbolic analysis");
    let mut values = vec![T::default(); symbolic.len_val()];
    let mut scratch = MemBuffer::new(
        symbolic
            .factorize_numeric_llt_scratch::<T>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<T>(1, Par::Seq)),
    );
    symbolic
        .factorize_numeric_llt(
            &mut values,
            k,
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut scratch),
            Default::default(),
        )
        .expect("numeric factorization");
    Factor {
        symbolic,
        values,
        scratch,
    }
}

impl<T: ComplexField + Real> Factor<T> {
    /// (L Lᵀ)⁻¹ r by faer's sequential supernodal solve, in the arithmetic T.
    pub fn faer_solve(&mut self, r: &[f64]) -> Vec<f64> {
        let mut x = Mat::<T>::zeros(r.len(), 1);
        for (i, v) in r.iter().enumerate() {
            x[(i, 0)] = T::of(*v);
        }
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
        (0..r.len()).map(|i| x[(i, 0)].to_f64()).collect()
    }

    /// (L Lᵀ)⁻¹ r by `plan` on a rayon pool of `threads` threads.
    pub fn subtree_solve(&self, plan: &SubtreeSolve, r: &[f64], threads: usize) -> Vec<f64> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut ws = plan.workspace::<T>();
        let mut z = vec![0.0; r.len()];
        pool.install(|| plan.solve(&self.values, &mut ws, r, &mut z));
        z
    }
}

/// The right-hand side of the tests and the bench: values in [−1, 1], n of them.
pub fn rhs(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect()
}

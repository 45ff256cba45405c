//! The Cholesky factor M = L Lᵀ that preconditions the corrections (module doc of
//! [`super`]): one symbolic analysis with a fill-reducing ordering
//! ([`super::QuasiStaticOptions::ordering`]), numeric factors in f64 or f32
//! ([`super::QuasiStaticOptions::preconditioner_precision`]) on reused buffers, and the
//! triangular solves without allocation (by subtrees on the rayon pool, `super::subtree_solve`,
//! or faer's sequential solve).

use ldpmf_assembly::faer::dyn_stack::{MemBuffer, MemStack};
use ldpmf_assembly::faer::perm::Perm;
use ldpmf_assembly::faer::sparse::SparseColMat;
use ldpmf_assembly::faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use ldpmf_assembly::faer::traits::ComplexField;
use ldpmf_assembly::faer::{Conj, Mat, Par, Side};
use ldpmf_assembly::system::StructuralSystem;
use ldpmf_assembly::system::ordering::NestedDissection;

use super::subtree_solve::{SubtreeSolve, Workspace};
use super::{Ordering, Precision, QuasiStaticError};

/// Numeric values of the factor in the precision that factorized.
enum Values {
    F64(Vec<f64>),
    F32(Vec<f32>),
}

/// Symbolic analysis, numeric factor and solve buffers.
pub(super) struct Preconditioner {
    symbolic: SymbolicCholesky<usize>,
    precision: Precision,
    values: Values,
    /// The lower triangle's values in f32 (the f32 factorization's input).
    k32: Vec<f32>,
    rhs64: Mat<f64>,
    rhs32: Mat<f32>,
    scratch: MemBuffer,
    /// Parallelism of the numeric factorizations: the rayon pool's threads (faer splits the
    /// dense supernode updates by output blocks, so the factor is the same bits with any
    /// count; `quasi_static_same_bits_with_one_and_two_threads`). The triangular solves run by
    /// subtrees on the same pool (`subtrees`), or sequentially in faer's solve.
    par: Par,
    /// The solves by subtrees (`subtree_solve`), with their buffers; None: faer's solve.
    subtrees: Option<(SubtreeSolve, Workspace<f32>, Workspace<f64>)>,
}

fn fail(e: &dyn std::fmt::Debug) -> QuasiStaticError {
    QuasiStaticError::Factorization {
        detail: format!("{e:?}"),
    }
}

impl Preconditioner {
    /// Symbolic analysis of the lower triangle `k` of the stiffness of `sys` with `ordering`,
    /// then its numeric factor in `precision`.
    /// `subset`: for a matrix in a subset of the unknowns (a static condensation's retained
    /// ones), the system's unknown of every column.
    pub(super) fn new(
        sys: &StructuralSystem,
        k: &SparseColMat<usize, f64>,
        subset: Option<&[usize]>,
        ordering: Ordering,
        precision: Precision,
        subtree_solves: bool,
    ) -> Result<Self, QuasiStaticError> {
        let n = k.nrows();
        let pattern = k.symbolic();
        let params = CholeskySymbolicParams::default();
        let analyse = |ordering: Ordering| -> Result<SymbolicCholesky<usize>, QuasiStaticError> {
            match ordering {
                Ordering::Amd | Ordering::Auto => factorize_symbolic_cholesky(
                    pattern,
                    Side::Lower,
                    SymmetricOrdering::Amd,
                    params,
                ),
                Ordering::NestedDissection => {
                    let columns = (0..n).map(|j| (j, pattern.row_idx_of_col_raw(j)));
                    let fwd = NestedDissection::default().order_subset(sys, subset, columns);
                    let mut inv = vec![0usize; n];
                    for (new, &old) in fwd.iter().enumerate() {
                        inv[old] = new;
                    }
                    let perm = Perm::new_checked(fwd.into_boxed_slice(), inv.into_boxed_slice(), n);
                    factorize_symbolic_cholesky(
                        pattern,
                        Side::Lower,
                        SymmetricOrdering::Custom(perm.as_ref()),
                        params,
                    )
                }
            }
            .map_err(|e| fail(&e))
        };
        let symbolic = match ordering {
            Ordering::Auto => {
                // Both analyses (cheap next to one numeric factorization); the smaller factor.
                let amd = analyse(Ordering::Amd)?;
                let nd = analyse(Ordering::NestedDissection)?;
                if nd.len_val() < amd.len_val() {
                    nd
                } else {
                    amd
                }
            }
            o => analyse(o)?,
        };
        let par = match rayon::current_num_threads() {
            0 | 1 => Par::Seq,
            t => Par::rayon(t),
        };
        let scratch_req = symbolic
            .factorize_numeric_llt_scratch::<f64>(par, Default::default())
            .or(symbolic.factorize_numeric_llt_scratch::<f32>(par, Default::default()))
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .or(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
        let scratch = MemBuffer::try_new(scratch_req).map_err(|e| fail(&e))?;
        let subtrees = subtree_solves
            .then(|| SubtreeSolve::new(&symbolic))
            .flatten()
            .map(|plan| {
                let (w32, w64) = (plan.workspace(), plan.workspace());
                (plan, w32, w64)
            });
        let mut this = Self {
            values: Values::F64(Vec::new()),
            symbolic,
            precision,
            k32: Vec::new(),
            rhs64: Mat::zeros(n, 1),
            rhs32: Mat::zeros(n, 1),
            scratch,
            par,
            subtrees,
        };
        this.factorize(k)?;
        Ok(this)
    }

    /// The arithmetic of the next factorizations (the current factor is kept until then).
    pub(super) fn set_precision(&mut self, precision: Precision) {
        self.precision = precision;
    }

    /// The arithmetic of the next factorizations.
    pub(super) fn precision(&self) -> Precision {
        self.precision
    }

    /// Entries of L (the factor's size; docs/performance.md).
    pub(super) fn factor_entries(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Numeric factorization of the lower triangle `k` (same pattern as the analysis). In f32
    /// a factor that fails (too ill-conditioned for single precision) is made in f64.
    pub(super) fn factorize(
        &mut self,
        k: &SparseColMat<usize, f64>,
    ) -> Result<(), QuasiStaticError> {
        let len = self.symbolic.len_val();
        if self.precision == Precision::F32 {
            self.k32.clear();
            self.k32.extend(k.val().iter().map(|v| *v as f32));
            let k32 = ldpmf_assembly::faer::sparse::SparseColMatRef::new(k.symbolic(), &self.k32);
            let mut values = match std::mem::replace(&mut self.values, Values::F64(Vec::new())) {
                Values::F32(v) => v,
                Values::F64(_) => Vec::new(),
            };
            values.resize(len, 0.0);
            let ok = self
                .symbolic
                .factorize_numeric_llt(
                    &mut values,
                    k32,
                    Side::Lower,
                    Default::default(),
                    self.par,
                    MemStack::new(&mut self.scratch),
                    Default::default(),
                )
                .is_ok();
            if ok {
                self.values = Values::F32(values);
                return Ok(());
            }
        }
        let mut values = match std::mem::replace(&mut self.values, Values::F64(Vec::new())) {
            Values::F64(v) => v,
            Values::F32(_) => Vec::new(),
        };
        values.resize(len, 0.0);
        self.symbolic
            .factorize_numeric_llt(
                &mut values,
                k.as_ref(),
                Side::Lower,
                Default::default(),
                self.par,
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .map_err(|e| fail(&e))?;
        self.values = Values::F64(values);
        Ok(())
    }

    /// z = M⁻¹ r.
    pub(super) fn solve(&mut self, r: &[f64], z: &mut [f64]) {
        if let Some((plan, w32, w64)) = &mut self.subtrees {
            match &self.values {
                Values::F64(values) => plan.solve(values, w64, r, z),
                Values::F32(values) => plan.solve(values, w32, r, z),
            }
            return;
        }
        let stack = MemStack::new(&mut self.scratch);
        match &self.values {
            Values::F64(values) => solve_in(
                &self.symbolic,
                values,
                &mut self.rhs64,
                stack,
                r,
                z,
                |v| v,
                |v| v,
            ),
            Values::F32(values) => solve_in(
                &self.symbolic,
                values,
                &mut self.rhs32,
                stack,
                r,
                z,
                |v| v as f32,
                f64::from,
            ),
        }
    }
}

/// z = (L Lᵀ)⁻¹ r with the factor `values` in the arithmetic T, through the buffer `rhs`.
#[allow(clippy::too_many_arguments)]
fn solve_in<T: ComplexField + Copy>(
    symbolic: &SymbolicCholesky<usize>,
    values: &[T],
    rhs: &mut Mat<T>,
    stack: &mut MemStack,
    r: &[f64],
    z: &mut [f64],
    to: impl Fn(f64) -> T,
    from: impl Fn(T) -> f64,
) {
    for (i, v) in r.iter().enumerate() {
        rhs[(i, 0)] = to(*v);
    }
    LltRef::new(symbolic, values).solve_in_place_with_conj(Conj::No, rhs.as_mut(), Par::Seq, stack);
    for (i, v) in z.iter_mut().enumerate() {
        *v = from(rhs[(i, 0)]);
    }
}

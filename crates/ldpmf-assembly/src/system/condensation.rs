//! Static condensation of the elastic FE end zones (issue #6): the unknowns that only linear
//! elastic FE elements load are eliminated exactly, so that a solver iterates on the LDPM
//! unknowns and the FE unknowns of the interface only.
//!
//! **Partition.** An unknown is *condensed* (set I) when its column of the kinematic map P
//! touches FE DOFs and no LDPM DOF (so its residual is linear: r_I = K_II q_I + K_IB q_B +
//! k_Iλ λ, with K = Pᵀ K_FE P and k_λ = Pᵀ K_FE g); every other unknown is *retained* (set B),
//! as are unknowns the caller asks to keep (e.g. those of the control gauge). I splits into
//! connected blocks (one per end zone on a beam); a block's *coupled* unknowns are the
//! retained ones its stiffness touches (the FE masters of the tied LDPM nodes).
//!
//! **Elimination** (R. J. Guyan, "Reduction of stiffness and mass matrices", AIAA J. 3(2), 380,
//! 1965: exact for the stiffness of linear elastic parts). Equilibrium of the interior, r_I = 0, gives
//!
//! ```text
//! q_I = −K_II⁻¹ (K_IB q_B + k_Iλ λ)                                  (expand)
//! ```
//!
//! and the retained equations become r_B(q_B, q_I(q_B, λ), λ) = 0, whose linearization is
//!
//! ```text
//! A_BB − K_BI K_II⁻¹ K_IB   (coupled to λ: a_Bλ − K_BI K_II⁻¹ k_Iλ)
//! ```
//!
//! with A the full linearization (any facet tangent: the FE part is constant). The Schur
//! correction C = K_BI K_II⁻¹ K_IB is dense on each block's coupled unknowns and computed once
//! (sparse Cholesky of K_II per block, faer, f64; multi-column solves). A residual needs no solve:
//! the full residual at the condensed unknowns' zero plus the Schur correction
//! ([`StaticCondensation::condensed_residual`]); a product is the full product at zero condensed
//! entries plus one dense m × m product per block ([`StaticCondensation::subtract_schur`]); the
//! condensed unknowns are solved for only to show a committed state
//! ([`StaticCondensation::expand`], one solve per block); the preconditioner's matrix is the
//! Schur complement of the full one ([`ReducedAssembly`]), exact because its FE part is K_FE.
//!
//! Units follow the unknowns: mm and rad for q, N and N mm for residuals, N/mm, N and N mm
//! for the stiffness entries (rotations appear where a plate's governing node is condensed).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::Perm;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use rayon::prelude::*;

use super::operator::{StiffnessOperator, StiffnessPattern, csc_pattern, entry_key};
use super::ordering::NestedDissection;
use super::{StructuralSystem, SystemError};
use crate::model::stiffness::FacetModuli;

/// Columns per multi-right-hand-side solve while forming the Schur correction.
const SCHUR_CHUNK: usize = 64;

/// Marks a condensed unknown in [`StaticCondensation::reduced_index`].
const CONDENSED: usize = usize::MAX;

/// One connected block of condensed unknowns.
struct InteriorBlock {
    /// Full indices of its unknowns (ascending).
    interior: Vec<usize>,
    /// Reduced indices of the retained unknowns it couples to (ascending).
    coupled: Vec<usize>,
    /// K_IB by coupled column: offsets, local interior rows, values (units of the stiffness).
    kib_offsets: Vec<usize>,
    kib_rows: Vec<usize>,
    kib_vals: Vec<f64>,
    /// k_Iλ (local; force per unit λ), all zero when the load pattern does not reach the block.
    k_lambda: Vec<f64>,
    /// Cholesky factor of K_II.
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    /// C = K_BI K_II⁻¹ K_IB on the coupled unknowns, column-major m × m.
    schur: Vec<f64>,
    /// K_BI K_II⁻¹ k_Iλ on the coupled unknowns.
    schur_lambda: Vec<f64>,
    /// k_Iλᵀ K_II⁻¹ k_Iλ.
    lambda_lambda: f64,
    /// One-column solve buffer and scratch.
    rhs: Mat<f64>,
    scratch: MemBuffer,
    /// Coupled entries of the vector a Schur product acts on, and the product (length m).
    x_coupled: Vec<f64>,
    y_coupled: Vec<f64>,
}

impl InteriorBlock {
    /// `y_coupled` = C x_c + c_λ x_λ with x_c the coupled entries of `x_r`. C is symmetric:
    /// only its lower triangle is read (column j, rows j..m: contiguous), half the memory
    /// traffic of the full m × m product, which bounds this kernel.
    fn schur_product(&mut self, x_r: &[f64], x_lambda: f64) {
        let m = self.coupled.len();
        for (x, &j) in self.x_coupled.iter_mut().zip(&self.coupled) {
            *x = x_r[j];
        }
        for (y, &c) in self.y_coupled.iter_mut().zip(&self.schur_lambda) {
            *y = c * x_lambda;
        }
        let (xs, ys) = (&self.x_coupled, &mut self.y_coupled);
        for j in 0..m {
            let col = &self.schur[j * m + j..j * m + m];
            let xj = xs[j];
            // Row j: the dot of the column below the diagonal with x (symmetry); rows below
            // j: x_j times the column.
            let (below, xb, yb) = (&col[1..], &xs[j + 1..], &mut ys[j + 1..]);
            let mut acc = [0.0f64; 4];
            let mut cc = below.chunks_exact(4);
            let mut cx = xb.chunks_exact(4);
            let mut cy = yb.chunks_exact_mut(4);
            for ((c, x), y) in (&mut cc).zip(&mut cx).zip(&mut cy) {
                for l in 0..4 {
                    acc[l] += c[l] * x[l];
                    y[l] += c[l] * xj;
                }
            }
            let mut tail = 0.0;
            for ((c, x), y) in cc
                .remainder()
                .iter()
                .zip(cx.remainder())
                .zip(cy.into_remainder())
            {
                tail += c * x;
                *y += c * xj;
            }
            ys[j] += col[0] * xj + ((acc[0] + acc[1]) + (acc[2] + acc[3])) + tail;
        }
    }
}

/// The condensation of a structural system (module doc).
pub struct StaticCondensation {
    n_full: usize,
    /// Reduced index → full index (ascending).
    retained: Vec<usize>,
    /// Full index → reduced index, or [`CONDENSED`].
    reduced_of: Vec<usize>,
    blocks: Vec<InteriorBlock>,
    /// Full-length work vectors.
    x_full: Vec<f64>,
    y_full: Vec<f64>,
}

impl std::fmt::Debug for StaticCondensation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StaticCondensation")
            .field("n_full", &self.n_full)
            .field("n_retained", &self.retained.len())
            .field("blocks", &self.blocks.len())
            .finish()
    }
}

fn factor_error(what: &str, e: &dyn std::fmt::Debug) -> SystemError {
    SystemError::Condensation {
        detail: format!("{what}: {e:?}"),
    }
}

impl StaticCondensation {
    /// The condensation of `sys`, keeping the unknowns `keep` (full indices) retained; `None`
    /// when no unknown can be condensed (no FE end zones).
    pub fn new(sys: &StructuralSystem, keep: &[usize]) -> Result<Option<Self>, SystemError> {
        let n = sys.n_unknowns();
        let lay = *sys.layout();
        if lay.n_fe == 0 {
            return Ok(None);
        }
        let (fe0, fe1) = (lay.fe_offset(), lay.governing_offset());
        // 1. The partition.
        let mut condensed = vec![false; n];
        {
            let mut touches_ldpm = vec![false; n];
            let mut touches_fe = vec![false; n];
            for i in 0..fe1 {
                for (j, w) in sys.map.row(i) {
                    if w == 0.0 {
                        continue;
                    }
                    if i < fe0 {
                        touches_ldpm[j] = true;
                    } else {
                        touches_fe[j] = true;
                    }
                }
            }
            for j in 0..n {
                condensed[j] = touches_fe[j] && !touches_ldpm[j];
            }
            for &j in keep {
                if j < n {
                    condensed[j] = false;
                }
            }
        }
        if !condensed.iter().any(|&c| c) {
            return Ok(None);
        }
        let mut reduced_of = vec![CONDENSED; n];
        let mut retained = Vec::with_capacity(n);
        for j in 0..n {
            if !condensed[j] {
                reduced_of[j] = retained.len();
                retained.push(j);
            }
        }
        // 2. The FE stiffness in q (the facets with zero moduli) and its coupling to λ.
        let zero = vec![
            FacetModuli {
                normal: 0.0,
                tangential: 0.0
            };
            sys.model.n_facets()
        ];
        let k = StiffnessPattern::new(sys).assemble(sys, &zero)?;
        let mut k_lambda = vec![0.0; n];
        StiffnessOperator::new(sys).apply(sys, &zero, &vec![0.0; n], 1.0, &mut k_lambda)?;
        // 3. Connected blocks of the condensed unknowns (union–find over K_II's entries).
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut a: usize) -> usize {
            while parent[a] != a {
                parent[a] = parent[parent[a]];
                a = parent[a];
            }
            a
        }
        let kv = k.val();
        let ks = k.symbolic();
        for c in 0..n {
            if !condensed[c] {
                continue;
            }
            for (p, &r) in ks.row_idx_of_col_raw(c).iter().enumerate() {
                let v = kv[ks.col_ptr()[c] + p];
                if condensed[r] && v != 0.0 {
                    let (a, b) = (root(&mut parent, r), root(&mut parent, c));
                    if a != b {
                        parent[a.max(b)] = a.min(b);
                    }
                }
            }
        }
        let mut block_of_root: std::collections::BTreeMap<usize, usize> = Default::default();
        let mut block_of = vec![usize::MAX; n];
        let mut interiors: Vec<Vec<usize>> = Vec::new();
        for j in 0..n {
            if condensed[j] {
                let r = root(&mut parent, j);
                let b = *block_of_root.entry(r).or_insert_with(|| {
                    interiors.push(Vec::new());
                    interiors.len() - 1
                });
                block_of[j] = b;
                interiors[b].push(j);
            }
        }
        // 4. Per block: K_II (lower, local), K_IB (by coupled column), k_Iλ.
        let nb = interiors.len();
        let mut local = vec![usize::MAX; n];
        for int in &interiors {
            for (l, &j) in int.iter().enumerate() {
                local[j] = l;
            }
        }
        let mut kii: Vec<Vec<(usize, usize, f64)>> = vec![Vec::new(); nb];
        // (block, coupled reduced index, local interior row, value)
        let mut kib: Vec<Vec<(usize, usize, f64)>> = vec![Vec::new(); nb];
        for c in 0..n {
            for (p, &r) in ks.row_idx_of_col_raw(c).iter().enumerate() {
                let v = kv[ks.col_ptr()[c] + p];
                if v == 0.0 {
                    continue;
                }
                match (condensed[r], condensed[c]) {
                    (true, true) => {
                        let b = block_of[c];
                        let (lr, lc) = (local[r], local[c]);
                        kii[b].push((lr.max(lc), lr.min(lc), v));
                    }
                    (true, false) => kib[block_of[r]].push((reduced_of[c], local[r], v)),
                    (false, true) => kib[block_of[c]].push((reduced_of[r], local[c], v)),
                    (false, false) => {}
                }
            }
        }
        let built: Vec<Result<InteriorBlock, SystemError>> = interiors
            .into_par_iter()
            .zip(kii.into_par_iter())
            .zip(kib.into_par_iter())
            .map(|((interior, kii), kib)| {
                InteriorBlock::build(sys, interior, kii, kib, &k_lambda, &local)
            })
            .collect();
        let blocks = built.into_iter().collect::<Result<Vec<_>, _>>()?;

        Ok(Some(Self {
            n_full: n,
            retained,
            reduced_of,
            blocks,
            x_full: vec![0.0; n],
            y_full: vec![0.0; n],
        }))
    }

    /// Number of retained (reduced) unknowns.
    pub fn n_retained(&self) -> usize {
        self.retained.len()
    }

    /// Number of unknowns of the full system.
    pub fn n_full(&self) -> usize {
        self.n_full
    }

    /// Reduced index → full index.
    pub fn retained(&self) -> &[usize] {
        &self.retained
    }

    /// Full index → reduced index (`None` for a condensed unknown).
    pub fn reduced_index(&self, full: usize) -> Option<usize> {
        self.reduced_of
            .get(full)
            .copied()
            .filter(|&k| k != CONDENSED)
    }

    /// Sizes of the interior blocks and of their coupled sets: (condensed, coupled) per block.
    pub fn block_sizes(&self) -> Vec<(usize, usize)> {
        self.blocks
            .iter()
            .map(|b| (b.interior.len(), b.coupled.len()))
            .collect()
    }

    /// Entries of the interior blocks' Cholesky factors.
    pub fn factor_entries(&self) -> usize {
        self.blocks.iter().map(|b| b.symbolic.len_val()).sum()
    }

    /// Full unknowns from the retained ones `q_r` and the load factor: the retained copied,
    /// the condensed in equilibrium, q_I = −K_II⁻¹ (K_IB q_B + k_Iλ λ). One solve per block
    /// (blocks in parallel, results written in block order: same bits for any thread count).
    pub fn expand(&mut self, q_r: &[f64], lambda: f64, q_full: &mut [f64]) {
        debug_assert_eq!(q_r.len(), self.retained.len(), "retained unknowns");
        debug_assert_eq!(q_full.len(), self.n_full, "full unknowns");
        for (k, &j) in self.retained.iter().enumerate() {
            q_full[j] = q_r[k];
        }
        self.blocks.par_iter_mut().for_each(|b| {
            let n_i = b.interior.len();
            for i in 0..n_i {
                b.rhs[(i, 0)] = -b.k_lambda[i] * lambda;
            }
            for (c, &jc) in b.coupled.iter().enumerate() {
                let x = q_r[jc];
                if x != 0.0 {
                    for e in b.kib_offsets[c]..b.kib_offsets[c + 1] {
                        b.rhs[(b.kib_rows[e], 0)] -= b.kib_vals[e] * x;
                    }
                }
            }
            LltRef::new(&b.symbolic, &b.values).solve_in_place_with_conj(
                Conj::No,
                b.rhs.as_mut(),
                Par::Seq,
                MemStack::new(&mut b.scratch),
            );
        });
        for b in &self.blocks {
            for (i, &j) in b.interior.iter().enumerate() {
                q_full[j] = b.rhs[(i, 0)];
            }
        }
    }

    /// Full unknowns with the retained ones `q_r` and the condensed ones zero (the condensed
    /// entries of `q_full` are not written: keep them zero).
    pub fn scatter(&self, q_r: &[f64], q_full: &mut [f64]) {
        debug_assert_eq!(q_r.len(), self.retained.len(), "retained unknowns");
        debug_assert_eq!(q_full.len(), self.n_full, "full unknowns");
        for (k, &j) in self.retained.iter().enumerate() {
            q_full[j] = q_r[k];
        }
    }

    /// The condensed residual and reaction from those of the full system evaluated at
    /// (q_r, condensed 0, λ) ([`Self::scatter`]): the full residual is linear in the condensed
    /// unknowns with the coefficients K_BI (retained rows) and k_Iλ (reaction), so at their
    /// equilibrium values q_I = −K_II⁻¹ (K_IB q_B + k_Iλ λ)
    ///
    /// ```text
    /// r̃_B = r_B(q_B, 0, λ) − C q_B − c_λ λ,     R̃ = R(q_B, 0, λ) − c_λᵀ q_B − k_Iλᵀ K_II⁻¹ k_Iλ λ
    /// ```
    ///
    /// `r_full` → `r_r` (retained entries, corrected); returns R̃. No solve: the LDPM part
    /// depends on retained unknowns only, so it is the same bits as at the expanded state.
    pub fn condensed_residual(
        &mut self,
        q_r: &[f64],
        lambda: f64,
        r_full: &[f64],
        reaction: f64,
        r_r: &mut [f64],
    ) -> f64 {
        self.restrict(r_full, r_r);
        self.subtract_schur(q_r, lambda, r_r);
        let mut reaction = reaction;
        for b in &self.blocks {
            reaction -= b.lambda_lambda * lambda;
            for (a, &ja) in b.coupled.iter().enumerate() {
                reaction -= b.schur_lambda[a] * q_r[ja];
            }
        }
        reaction
    }

    /// The retained entries of a full vector.
    pub fn restrict(&self, full: &[f64], reduced: &mut [f64]) {
        debug_assert_eq!(full.len(), self.n_full, "full vector");
        debug_assert_eq!(reduced.len(), self.retained.len(), "retained vector");
        for (k, &j) in self.retained.iter().enumerate() {
            reduced[k] = full[j];
        }
    }

    /// y_r −= C x_r + c_λ x_λ on every block's coupled unknowns: with y_r the retained part
    /// of the full product at (x_r, condensed 0, x_λ), the product of the condensed matrix.
    pub fn subtract_schur(&mut self, x_r: &[f64], x_lambda: f64, y_r: &mut [f64]) {
        debug_assert_eq!(x_r.len(), self.retained.len(), "retained unknowns");
        debug_assert_eq!(y_r.len(), self.retained.len(), "retained vector");
        // Blocks in parallel, results added in block order: the same bits for any thread count.
        self.blocks
            .par_iter_mut()
            .for_each(|b| b.schur_product(x_r, x_lambda));
        for b in &self.blocks {
            for (y, &j) in b.y_coupled.iter().zip(&b.coupled) {
                y_r[j] -= y;
            }
        }
    }

    /// y_r = K̃ x_r + k̃_λ x_λ, the condensed product, from the full product `full(x, x_λ, y)`.
    pub fn condensed_product<E>(
        &mut self,
        x_r: &[f64],
        x_lambda: f64,
        y_r: &mut [f64],
        full: impl FnOnce(&[f64], f64, &mut [f64]) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut x = std::mem::take(&mut self.x_full);
        let mut y = std::mem::take(&mut self.y_full);
        self.scatter(x_r, &mut x);
        let out = full(&x, x_lambda, &mut y);
        if out.is_ok() {
            self.restrict(&y, y_r);
            self.subtract_schur(x_r, x_lambda, y_r);
        }
        self.x_full = x;
        self.y_full = y;
        out
    }

    /// The pattern of the condensed matrix for full matrices on the pattern `full`.
    pub fn reduced_assembly(&self, full: &SparseColMat<usize, f64>) -> ReducedAssembly {
        let fs = full.symbolic();
        let mut keys: Vec<u64> = Vec::new();
        for c in 0..self.n_full {
            let rc = self.reduced_of[c];
            if rc == CONDENSED {
                continue;
            }
            for &r in fs.row_idx_of_col_raw(c) {
                let rr = self.reduced_of[r];
                if rr != CONDENSED {
                    keys.push(entry_key(rr.max(rc), rr.min(rc)));
                }
            }
        }
        for b in &self.blocks {
            for (ia, &a) in b.coupled.iter().enumerate() {
                for &bb in &b.coupled[..=ia] {
                    keys.push(entry_key(a, bb));
                }
            }
        }
        let n = self.retained.len();
        for j in 0..n {
            keys.push(entry_key(j, j));
        }
        let (col_ptr, row_idx) = csc_pattern(n, keys);
        let position = |r: usize, c: usize| -> usize {
            let rows = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            rows.binary_search(&r).map_or(CONDENSED, |k| col_ptr[c] + k)
        };
        let mut from_full = Vec::with_capacity(full.val().len());
        for c in 0..self.n_full {
            let rc = self.reduced_of[c];
            for &r in fs.row_idx_of_col_raw(c) {
                let rr = self.reduced_of[r];
                from_full.push(if rc == CONDENSED || rr == CONDENSED {
                    CONDENSED
                } else {
                    position(rr.max(rc), rr.min(rc))
                });
            }
        }
        let schur_positions = self
            .blocks
            .iter()
            .map(|b| {
                let m = b.coupled.len();
                let mut v = Vec::with_capacity(m * (m + 1) / 2);
                for (ib, &jb) in b.coupled.iter().enumerate() {
                    for &ja in &b.coupled[ib..] {
                        v.push(position(ja, jb));
                    }
                }
                v
            })
            .collect();
        let diagonal = (0..n).map(|j| position(j, j)).collect();
        ReducedAssembly {
            symbolic: SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            from_full,
            schur_positions,
            diagonal,
        }
    }

    /// The condensed matrix (lower triangle) of a full matrix `full` (lower triangle, on the
    /// pattern `assembly` was made for) whose condensed part is K_FE: the retained entries
    /// minus the Schur corrections, plus `shift` on the diagonal.
    pub fn reduce(
        &self,
        assembly: &ReducedAssembly,
        full: &SparseColMat<usize, f64>,
        shift: Option<&[f64]>,
    ) -> Result<SparseColMat<usize, f64>, SystemError> {
        if full.val().len() != assembly.from_full.len() {
            return Err(SystemError::Length {
                what: "full matrix for the condensation",
                got: full.val().len(),
                expected: assembly.from_full.len(),
            });
        }
        let mut values = vec![0.0; assembly.symbolic.row_idx().len()];
        for (v, &p) in full.val().iter().zip(&assembly.from_full) {
            if p != CONDENSED {
                values[p] += v;
            }
        }
        for (b, positions) in self.blocks.iter().zip(&assembly.schur_positions) {
            let m = b.coupled.len();
            let mut k = 0;
            for ib in 0..m {
                for ia in ib..m {
                    values[positions[k]] -= b.schur[ib * m + ia];
                    k += 1;
                }
            }
        }
        if let Some(shift) = shift {
            if shift.len() != self.retained.len() {
                return Err(SystemError::Length {
                    what: "diagonal shift of the condensed matrix",
                    got: shift.len(),
                    expected: self.retained.len(),
                });
            }
            for (s, &p) in shift.iter().zip(&assembly.diagonal) {
                values[p] += s;
            }
        }
        Ok(SparseColMat::new(assembly.symbolic.clone(), values))
    }
}

/// The pattern of a condensed matrix and where the full matrix's entries go
/// ([`StaticCondensation::reduced_assembly`]).
#[derive(Debug, Clone)]
pub struct ReducedAssembly {
    symbolic: SymbolicSparseColMat<usize>,
    /// Per full lower entry: its position in the condensed values, or [`CONDENSED`].
    from_full: Vec<usize>,
    /// Per block: positions of its Schur correction's lower triangle (column by column).
    schur_positions: Vec<Vec<usize>>,
    /// Positions of the diagonal.
    diagonal: Vec<usize>,
}

impl ReducedAssembly {
    /// The diagonal of a condensed matrix on this pattern.
    pub fn diagonal(&self, k: &SparseColMat<usize, f64>) -> Vec<f64> {
        self.diagonal.iter().map(|&p| k.val()[p]).collect()
    }
}

impl InteriorBlock {
    fn build(
        sys: &StructuralSystem,
        interior: Vec<usize>,
        mut kii: Vec<(usize, usize, f64)>,
        mut kib: Vec<(usize, usize, f64)>,
        k_lambda_full: &[f64],
        local: &[usize],
    ) -> Result<Self, SystemError> {
        let n_i = interior.len();
        // K_II as a lower-triangular CSC. The assembled lower triangle holds every pair of
        // unknowns once, so neither K_II's nor K_IB's list has duplicates.
        kii.sort_unstable_by_key(|e| (e.1, e.0));
        let (col_ptr, row_idx) =
            csc_pattern(n_i, kii.iter().map(|e| entry_key(e.0, e.1)).collect());
        let vals: Vec<f64> = kii.iter().map(|e| e.2).collect();
        let pattern = SymbolicSparseColMat::new_checked(n_i, n_i, col_ptr, None, row_idx);
        let k_ii = SparseColMat::new(pattern, vals);
        // The smaller factor of AMD and nested dissection (on a 16 000-unknown end zone of
        // the EN 14651 beam AMD gave 17.7 M entries).
        let analyse = |ordering: SymmetricOrdering<'_, usize>| {
            factorize_symbolic_cholesky(
                k_ii.symbolic(),
                Side::Lower,
                ordering,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| factor_error("symbolic analysis of an FE interior block", &e))
        };
        let amd = analyse(SymmetricOrdering::Amd)?;
        let fwd = {
            let ks = k_ii.symbolic();
            let columns = (0..n_i).map(|j| (j, ks.row_idx_of_col_raw(j)));
            NestedDissection::default().order_subset(sys, Some(&interior), columns)
        };
        let mut inv = vec![0usize; n_i];
        for (new, &old) in fwd.iter().enumerate() {
            inv[old] = new;
        }
        let perm = Perm::new_checked(fwd.into_boxed_slice(), inv.into_boxed_slice(), n_i);
        let nd = analyse(SymmetricOrdering::Custom(perm.as_ref()))?;
        let symbolic = if nd.len_val() < amd.len_val() {
            nd
        } else {
            amd
        };
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(SCHUR_CHUNK, Par::Seq));
        let mut scratch =
            MemBuffer::try_new(req).map_err(|e| factor_error("factor scratch", &e))?;
        let mut values = vec![0.0; symbolic.len_val()];
        symbolic
            .factorize_numeric_llt(
                &mut values,
                k_ii.as_ref(),
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|e| {
                factor_error(
                    "Cholesky factor of an FE interior block (is the end zone held? an FE \
                     block with no support or tie is singular)",
                    &e,
                )
            })?;
        // K_IB by coupled column.
        kib.sort_unstable_by_key(|e| (e.0, e.1));
        let mut coupled: Vec<usize> = Vec::new();
        let mut kib_offsets = vec![0usize];
        for group in kib.chunk_by(|x, y| x.0 == y.0) {
            coupled.push(group[0].0);
            kib_offsets.push(kib_offsets[kib_offsets.len() - 1] + group.len());
        }
        let kib_rows: Vec<usize> = kib.iter().map(|e| e.1).collect();
        let kib_vals: Vec<f64> = kib.iter().map(|e| e.2).collect();
        let k_lambda: Vec<f64> = interior.iter().map(|&j| k_lambda_full[j]).collect();
        debug_assert!(interior.iter().enumerate().all(|(l, &j)| local[j] == l));
        // C = K_BI K_II⁻¹ K_IB and K_BI K_II⁻¹ k_Iλ, SCHUR_CHUNK columns per solve.
        let m = coupled.len();
        let mut schur = vec![0.0; m * m];
        let mut schur_lambda = vec![0.0; m];
        let mut lambda_lambda = 0.0;
        let llt = LltRef::new(&symbolic, &values);
        let mut x = Mat::<f64>::zeros(n_i, SCHUR_CHUNK);
        // Column index m stands for k_Iλ.
        let mut start = 0;
        while start <= m {
            let end = (start + SCHUR_CHUNK).min(m + 1);
            let w = end - start;
            for k in 0..w {
                let c = start + k;
                for i in 0..n_i {
                    x[(i, k)] = 0.0;
                }
                if c < m {
                    for e in kib_offsets[c]..kib_offsets[c + 1] {
                        x[(kib_rows[e], k)] = kib_vals[e];
                    }
                } else {
                    for i in 0..n_i {
                        x[(i, k)] = k_lambda[i];
                    }
                }
            }
            llt.solve_in_place_with_conj(
                Conj::No,
                x.as_mut().subcols_mut(0, w),
                Par::Seq,
                MemStack::new(&mut scratch),
            );
            for k in 0..w {
                let c = start + k;
                for a in 0..m {
                    let mut s = 0.0;
                    for e in kib_offsets[a]..kib_offsets[a + 1] {
                        s += kib_vals[e] * x[(kib_rows[e], k)];
                    }
                    if c < m {
                        schur[c * m + a] = s;
                    } else {
                        schur_lambda[a] = s;
                    }
                }
                if c == m {
                    lambda_lambda = (0..n_i).map(|i| k_lambda[i] * x[(i, k)]).sum();
                }
            }
            start = end;
        }
        // Symmetrize (the two triangles differ by round-off only).
        for a in 0..m {
            for b in 0..a {
                let s = 0.5 * (schur[a * m + b] + schur[b * m + a]);
                schur[a * m + b] = s;
                schur[b * m + a] = s;
            }
        }
        Ok(Self {
            interior,
            coupled,
            kib_offsets,
            kib_rows,
            kib_vals,
            k_lambda,
            symbolic,
            values,
            schur,
            schur_lambda,
            lambda_lambda,
            rhs: Mat::zeros(n_i, 1),
            scratch,
            x_coupled: vec![0.0; m],
            y_coupled: vec![0.0; m],
        })
    }
}

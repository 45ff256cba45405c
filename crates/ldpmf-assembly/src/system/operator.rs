//! Stiffness of a structural system in the unknowns q (issue #6): K_q = Pᵀ K_z P with
//! K_z = blockdiag(Σ_f A ℓ Bᵀ diag(E_N, E_T, E_T) B, K_FE, 0) for given facet moduli
//! (formulation.md §2), and its coupling to the load factor k_λ = Pᵀ K_z g.
//!
//! Two forms: a matrix-free product ([`StiffnessOperator::apply`], one facet sweep without the
//! law, parallel and deterministic, for conjugate gradients) and an assembled lower triangle
//! ([`StiffnessPattern::assemble`], for the sparse Cholesky factor). The pattern is built once
//! per system; an assembly only fills values.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use nalgebra::{Matrix6, Vector3};
use rayon::prelude::*;

use crate::kinematics::{NodeDofs, NodeLoad};
use crate::model::TetNodalLoads;
use crate::model::facets::{FACETS_PER_TET, TET_CHUNK};
use crate::model::incidence::add_facet_loads;
use crate::model::stiffness::FacetModuli;
use ldpmf_constitutive::matrix::{FacetStrain, FacetStress};

use super::block_tangent::BlockTangent;
use super::tangent::FacetTangent;

use super::{EndZoneForces, StructuralSystem, SystemError};

/// Facet moduli of a whole system (one per LDPM facet).
pub type SystemModuli = Vec<FacetModuli>;

/// Nodes per rayon task.
const NODE_CHUNK: usize = 512;

/// Buffers of the matrix-free product.
#[derive(Debug, Clone)]
pub struct StiffnessOperator {
    z: Vec<f64>,
    fz: Vec<f64>,
    tet_loads: Vec<TetNodalLoads>,
    node_loads: Vec<NodeLoad>,
    fe: EndZoneForces,
}

impl StiffnessOperator {
    /// Buffers sized for `sys`.
    pub fn new(sys: &StructuralSystem) -> Self {
        let nz = sys.layout().len();
        let n_fe = sys.layout().n_fe;
        Self {
            z: vec![0.0; nz],
            fz: vec![0.0; nz],
            tet_loads: vec![[NodeLoad::ZERO; 4]; sys.model.tet_nodes.len()],
            node_loads: vec![NodeLoad::ZERO; sys.model.n_nodes()],
            fe: EndZoneForces::new(sys.end_zones.as_ref(), n_fe),
        }
    }

    /// y = K_q x + k_λ x_λ = Pᵀ K_z (P x + x_λ g) with the facet moduli `moduli` (MPa).
    /// Allocation-free; same bits with any number of threads.
    pub fn apply(
        &mut self,
        sys: &StructuralSystem,
        moduli: &[FacetModuli],
        x: &[f64],
        x_lambda: f64,
        y: &mut [f64],
    ) -> Result<(), SystemError> {
        check_len("facet moduli", moduli.len(), sys.model.n_facets())?;
        self.apply_with(sys, x, x_lambda, y, |f, e| {
            let m = moduli[f];
            FacetStress::new(m.normal * e.n, m.tangential * e.m, m.tangential * e.l)
        })
    }

    /// As [`StiffnessOperator::apply`] with a full 3×3 tangent per facet (non-symmetric in
    /// general: the product of the algorithmic tangent, for Newton–Krylov).
    pub fn apply_tangent(
        &mut self,
        sys: &StructuralSystem,
        tangents: &[FacetTangent],
        x: &[f64],
        x_lambda: f64,
        y: &mut [f64],
    ) -> Result<(), SystemError> {
        check_len("facet tangents", tangents.len(), sys.model.n_facets())?;
        self.apply_with(sys, x, x_lambda, y, |f, e| {
            let s = tangents[f].stress_per_strain * nalgebra::Vector3::new(e.n, e.m, e.l);
            FacetStress::new(s.x, s.y, s.z)
        })
    }

    fn apply_with(
        &mut self,
        sys: &StructuralSystem,
        x: &[f64],
        x_lambda: f64,
        y: &mut [f64],
        stress_of: impl Fn(usize, &FacetStrain) -> FacetStress + Sync,
    ) -> Result<(), SystemError> {
        let model = &sys.model;
        sys.map.apply(x, x_lambda, &mut self.z);
        let z = &self.z;
        let fa = &model.facets;
        let node = |n: u32| -> NodeDofs {
            let s = &z[6 * n as usize..6 * n as usize + 6];
            NodeDofs {
                u: Vector3::new(s[0], s[1], s[2]),
                theta: Vector3::new(s[3], s[4], s[5]),
            }
        };
        // Per tetrahedron, its facets' loads summed on its four nodes (as the sweep,
        // model/sweep.rs), then the gather over each node's tetrahedra.
        self.tet_loads
            .par_iter_mut()
            .with_min_len(TET_CHUNK)
            .enumerate()
            .for_each(|(t, out)| {
                let q = model.tet_nodes[t].map(node);
                let mut acc = [NodeLoad::ZERO; 4];
                for f in FACETS_PER_TET * t..FACETS_PER_TET * (t + 1) {
                    let k = &fa.kinematics[f];
                    let [ci, cj] = fa.corners[f].map(usize::from);
                    let e = k.strain(&q[ci], &q[cj]);
                    add_facet_loads(&mut acc, fa.corners[f], &k.nodal_loads(&stress_of(f, &e)));
                }
                *out = acc;
            });
        model
            .node_tets
            .gather(&self.tet_loads, &mut self.node_loads);
        let nl = &self.node_loads;
        self.fz[..6 * model.n_nodes()]
            .par_chunks_mut(6)
            .with_min_len(NODE_CHUNK)
            .zip(nl.par_iter())
            .for_each(|(o, l)| {
                o[..3].copy_from_slice(l.force.as_slice());
                o[3..].copy_from_slice(l.moment.as_slice());
            });
        self.fe_and_transpose(sys, y)
    }

    /// As [`StiffnessOperator::apply_tangent`] with the LDPM part assembled in node blocks
    /// (`blocks` filled from the same tangents: the same product to round-off, in about a
    /// third of the time on the EN 14651 beam; docs/performance.md).
    pub fn apply_blocks(
        &mut self,
        sys: &StructuralSystem,
        blocks: &BlockTangent,
        x: &[f64],
        x_lambda: f64,
        y: &mut [f64],
    ) -> Result<(), SystemError> {
        check_len("block tangent nodes", blocks.n_nodes(), sys.model.n_nodes())?;
        sys.map.apply(x, x_lambda, &mut self.z);
        blocks.apply(&self.z, &mut self.fz);
        self.fe_and_transpose(sys, y)
    }

    /// The FE end zones' forces K_FE u_FE of `self.z` into `self.fz`, zero on the governing
    /// nodes, then y = Pᵀ fz.
    fn fe_and_transpose(
        &mut self,
        sys: &StructuralSystem,
        y: &mut [f64],
    ) -> Result<(), SystemError> {
        self.fe
            .write_components(sys.end_zones.as_ref(), sys.layout(), &self.z, &mut self.fz)?;
        sys.map.transpose_apply(&self.fz, y);
        Ok(())
    }
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), SystemError> {
    if got != expected {
        return Err(SystemError::Length {
            what,
            got,
            expected,
        });
    }
    Ok(())
}

/// The key of entry (row, col) of a sparsity pattern: sorting keys sorts by column, then row.
#[inline]
pub(crate) fn entry_key(row: usize, col: usize) -> u64 {
    ((col as u64) << 32) | row as u64
}

/// Column pointers and row indices (CSC, rows ascending, no duplicates) of an `n`-column pattern
/// given by entry keys ([`entry_key`]) in any order.
pub(crate) fn csc_pattern(n: usize, mut keys: Vec<u64>) -> (Vec<usize>, Vec<usize>) {
    keys.sort_unstable();
    keys.dedup();
    let mut col_ptr = vec![0usize; n + 1];
    let mut row_idx = Vec::with_capacity(keys.len());
    for e in &keys {
        col_ptr[(e >> 32) as usize + 1] += 1;
        row_idx.push((e & 0xffff_ffff) as usize);
    }
    for k in 0..n {
        col_ptr[k + 1] += col_ptr[k];
    }
    (col_ptr, row_idx)
}

/// Sparsity of the lower triangle of K_q (column-major, rows ascending), built once.
#[derive(Debug, Clone)]
pub struct StiffnessPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// LDPM node pairs (a ≤ b) coupled by a facet, and every node with itself, sorted.
    ldpm_pairs: Vec<(u32, u32)>,
    /// Per facet: block indices of (i, i), (j, j) and (min, max) in `ldpm_pairs`.
    facet_blocks: Vec<[u32; 3]>,
}

impl StiffnessPattern {
    /// The pattern of `sys`: every pair of unknowns coupled through a facet, an FE element, or
    /// a node's own DOFs.
    pub fn new(sys: &StructuralSystem) -> Self {
        let map = &sys.map;
        let lay = sys.layout();
        // Unknowns touched by every component node.
        let node_unknowns = |zs: std::ops::Range<usize>| -> Vec<u32> {
            let mut v: Vec<u32> = zs.flat_map(|i| map.row(i).map(|(j, _)| j as u32)).collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let ldpm: Vec<Vec<u32>> = (0..lay.n_ldpm)
            .map(|n| node_unknowns(6 * n..6 * n + 6))
            .collect();
        let off = lay.fe_offset();
        let fe: Vec<Vec<u32>> = (0..lay.n_fe)
            .map(|m| node_unknowns(off + 3 * m..off + 3 * m + 3))
            .collect();
        // Node pairs (component node ids: LDPM n, FE n_ldpm + m).
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let fa = &sys.model.facets;
        for (&i, &j) in fa.node_i.iter().zip(&fa.node_j) {
            pairs.push((i.min(j), i.max(j)));
        }
        for n in 0..lay.n_ldpm as u32 {
            pairs.push((n, n));
        }
        if let Some(ez) = &sys.end_zones {
            let base = lay.n_ldpm as u32;
            for e in ez.mesh.elements() {
                for a in 0..4 {
                    for b in a..4 {
                        let (x, y) = (e.nodes[a] as u32 + base, e.nodes[b] as u32 + base);
                        pairs.push((x.min(y), x.max(y)));
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let ldpm_pairs: Vec<(u32, u32)> = pairs
            .iter()
            .copied()
            .filter(|p| (p.1 as usize) < lay.n_ldpm)
            .collect();
        let find = |a: u32, b: u32| -> u32 {
            ldpm_pairs
                .binary_search(&(a.min(b), a.max(b)))
                .map_or(u32::MAX, |k| k as u32)
        };
        let facet_blocks = fa
            .node_i
            .iter()
            .zip(&fa.node_j)
            .map(|(&i, &j)| [find(i, i), find(j, j), find(i, j)])
            .collect();
        let unknowns = |c: u32| -> &[u32] {
            if (c as usize) < lay.n_ldpm {
                &ldpm[c as usize]
            } else {
                &fe[c as usize - lay.n_ldpm]
            }
        };
        let mut entries: Vec<u64> = Vec::new();
        for &(a, b) in &pairs {
            for &p in unknowns(a) {
                for &q in unknowns(b) {
                    let (r, c) = (p.max(q), p.min(q));
                    entries.push(entry_key(r as usize, c as usize));
                }
            }
        }
        // Every unknown has its diagonal (governing DOFs included).
        for j in 0..map.n_q {
            entries.push(entry_key(j, j));
        }
        let n = map.n_q;
        let (col_ptr, row_idx) = csc_pattern(n, entries);
        Self {
            n,
            col_ptr,
            row_idx,
            ldpm_pairs,
            facet_blocks,
        }
    }

    /// Number of stored entries (lower triangle).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The diagonal of a matrix assembled on this pattern (0 where the pattern has none).
    pub fn diagonal(&self, k: &SparseColMat<usize, f64>) -> Vec<f64> {
        let v = k.val();
        (0..self.n)
            .map(|j| self.position(j, j).map_or(0.0, |p| v[p]))
            .collect()
    }

    #[inline]
    fn position(&self, row: usize, col: usize) -> Option<usize> {
        let r = &self.row_idx[self.col_ptr[col]..self.col_ptr[col + 1]];
        r.binary_search(&row).ok().map(|k| self.col_ptr[col] + k)
    }

    /// The lower triangle of K_q for facet moduli `moduli` (sequential: deterministic), N/mm,
    /// N and N mm as the unknowns.
    pub fn assemble(
        &self,
        sys: &StructuralSystem,
        moduli: &[FacetModuli],
    ) -> Result<SparseColMat<usize, f64>, SystemError> {
        self.assemble_shifted(sys, moduli, None)
    }

    /// [`Self::assemble`] plus `shift[j]` on every diagonal entry (e.g. a pseudo-viscous term
    /// of the quasi-static solver's bridge), N/mm or N mm.
    pub fn assemble_shifted(
        &self,
        sys: &StructuralSystem,
        moduli: &[FacetModuli],
        shift: Option<&[f64]>,
    ) -> Result<SparseColMat<usize, f64>, SystemError> {
        let model = &sys.model;
        check_len("facet moduli", moduli.len(), model.n_facets())?;
        let map = &sys.map;
        let mut values = vec![0.0; self.row_idx.len()];
        let add = |za: usize, zb: usize, v: f64, values: &mut [f64]| {
            for (qi, wi) in map.row(za) {
                for (qj, wj) in map.row(zb) {
                    if qi >= qj
                        && let Some(p) = self.position(qi, qj)
                    {
                        values[p] += v * wi * wj;
                    }
                }
            }
        };
        // 1. Facet matrices summed into LDPM node-pair blocks (ascending facet order).
        let fa = &model.facets;
        let mut blocks = vec![Matrix6::<f64>::zeros(); self.ldpm_pairs.len()];
        for (f, m) in moduli.iter().enumerate() {
            let k = model.facet_stiffness(f, *m);
            let [ii, jj, ij] = self.facet_blocks[f];
            blocks[ii as usize] += k.fixed_view::<6, 6>(0, 0);
            blocks[jj as usize] += k.fixed_view::<6, 6>(6, 6);
            if ij != ii {
                if fa.node_i[f] < fa.node_j[f] {
                    blocks[ij as usize] += k.fixed_view::<6, 6>(0, 6);
                } else {
                    blocks[ij as usize] += k.fixed_view::<6, 6>(6, 0);
                }
            }
        }
        // 2. Blocks through the map into the lower triangle: K_q = Σ P_aᵀ K_ab P_b over
        //    ordered pairs; a block (a < b) stands for itself and its transpose.
        for (&(a, b), kb) in self.ldpm_pairs.iter().zip(&blocks) {
            let (a, b) = (a as usize, b as usize);
            for ra in 0..6 {
                for cb in 0..6 {
                    let v = kb[(ra, cb)];
                    if v == 0.0 {
                        continue;
                    }
                    for (qi, wi) in map.row(6 * a + ra) {
                        for (qj, wj) in map.row(6 * b + cb) {
                            let (r, c) = (qi.max(qj), qi.min(qj));
                            let times = if a == b {
                                if qi >= qj { 1.0 } else { 0.0 }
                            } else if qi == qj {
                                2.0
                            } else {
                                1.0
                            };
                            if times != 0.0
                                && let Some(p) = self.position(r, c)
                            {
                                values[p] += times * v * wi * wj;
                            }
                        }
                    }
                }
            }
        }
        if let Some(ez) = &sys.end_zones {
            let off = sys.layout().fe_offset();
            for (e, el) in ez.mesh.elements().iter().enumerate() {
                let k = ez.mesh.tets()[e].stiffness(ez.mesh.material_of(e));
                for a in 0..12 {
                    let za = off + 3 * el.nodes[a / 3] + a % 3;
                    for b in 0..12 {
                        let v = k[(a, b)];
                        if v != 0.0 {
                            add(za, off + 3 * el.nodes[b / 3] + b % 3, v, &mut values);
                        }
                    }
                }
            }
        }
        if let Some(shift) = shift {
            check_len("diagonal shift", shift.len(), self.n)?;
            for (j, sj) in shift.iter().enumerate() {
                if let Some(p) = self.position(j, j) {
                    values[p] += sj;
                }
            }
        }
        // SAFETY-free construction: the pattern is sorted and in bounds by construction.
        let symbolic = SymbolicSparseColMat::new_checked(
            self.n,
            self.n,
            self.col_ptr.clone(),
            None,
            self.row_idx.clone(),
        );
        Ok(SparseColMat::new(symbolic, values))
    }
}

//! The LDPM part of the tangent stiffness assembled in 6×6 node blocks (issue #6), for fast
//! repeated products: the Krylov solver applies the same tangent 10–20 times per correction,
//! and a product through the facets (strain, D ε, nodal loads, node gather) reads about 450
//! bytes per facet, against about 290 bytes per node-pair block (roughly one block per ten
//! facets) here.
//!
//! Row block (n, m) of node n is
//!
//! ```text
//! K_nm = Σ_f  A_f ℓ_f  B_{f,n}ᵀ D_f B_{f,m}        (formulation.md §2: t = D ε, ε = B u)
//! ```
//!
//! over the facets f of node n, with m = n or the facet's other node, B_{f,n} the facet's 3×6
//! strain block of node n ([`BMatrix`]) and D_f its 3×3 tangent (non-symmetric in general, so
//! K_nm ≠ K_mnᵀ). Filling runs in parallel over the rows; each row sums its facets in the
//! order of [`crate::model::NodeFacets`], so the blocks — and every product — are the same bits
//! for any number of threads. Filling allocates nothing.
//!
//! **Elastic base.** Most facets of a run stay elastic (D_f = D_el = diag(E0, αE0, αE0), the
//! tangent [`crate::system::trial_tangents_into`] gives them exactly). The blocks of D_el on
//! every facet are summed once, in [`BlockTangent::new`]; a fill copies them and adds
//! A ℓ B_nᵀ (D_f − D_el) B_m for the facets whose tangent differs from D_el (bitwise), so its
//! cost follows the damaged facets, not the mesh. The sum is the same matrix (a different
//! rounding of it).

use nalgebra::{Matrix3, Matrix6, Vector6};
use rayon::prelude::*;

use crate::kinematics::BMatrix;
use crate::model::{Model, NodeFacetEntry};

use super::SystemError;
use super::tangent::FacetTangent;

/// Nodes per rayon task.
const NODE_CHUNK: usize = 64;

/// The blocks of one node's row.
#[derive(Debug, Clone)]
struct Row {
    /// Column nodes, ascending (the node itself included).
    cols: Vec<u32>,
    blocks: Vec<Matrix6<f64>>,
    /// The blocks with the elastic tangent on every facet (module doc, "Elastic base").
    elastic: Vec<Matrix6<f64>>,
    /// Index in `cols` of the node itself.
    diag: usize,
    /// For each of the node's facets (order of `NodeFacets::of`): index in `cols` of the
    /// facet's other node.
    other: Vec<u32>,
}

/// The LDPM tangent in node blocks (module doc).
#[derive(Debug, Clone)]
pub struct BlockTangent {
    rows: Vec<Row>,
    /// The elastic facet tangent diag(E0, αE0, αE0), MPa, of the model's matrix law.
    elastic: FacetTangent,
}

impl BlockTangent {
    /// The block structure of `model` (blocks zero) and its elastic base (module doc).
    pub fn new(model: &Model) -> Self {
        let fa = &model.facets;
        let rows = (0..model.n_nodes())
            .map(|n| {
                let entries = model.node_facets.of(n);
                let other_node = |e: &crate::model::NodeFacetEntry| {
                    let f = e.facet as usize;
                    if e.is_j { fa.node_i[f] } else { fa.node_j[f] }
                };
                let mut cols: Vec<u32> = entries.iter().map(other_node).collect();
                cols.push(n as u32);
                cols.sort_unstable();
                cols.dedup();
                let find = |c: u32| cols.binary_search(&c).unwrap_or(0);
                let other = entries.iter().map(|e| find(other_node(e)) as u32).collect();
                Row {
                    diag: find(n as u32),
                    blocks: vec![Matrix6::zeros(); cols.len()],
                    elastic: vec![Matrix6::zeros(); cols.len()],
                    other,
                    cols,
                }
            })
            .collect();
        let p = &model.params;
        let mut out = Self {
            rows,
            elastic: FacetTangent::diagonal(p.e0, p.e_t()),
        };
        let d_el = out.elastic.stress_per_strain;
        out.rows
            .par_iter_mut()
            .with_min_len(NODE_CHUNK)
            .enumerate()
            .for_each(|(n, row)| {
                for (e, &other) in model.node_facets.of(n).iter().zip(&row.other) {
                    add_facet(model, e, &d_el, row.diag, other as usize, &mut row.elastic);
                }
            });
        out
    }

    /// Number of stored 6×6 blocks.
    pub fn n_blocks(&self) -> usize {
        self.rows.iter().map(|r| r.cols.len()).sum()
    }

    /// Number of nodes (rows).
    pub fn n_nodes(&self) -> usize {
        self.rows.len()
    }

    /// Fills the blocks from the facet tangents `tangents` (one per facet of `model`, MPa);
    /// `model` must be the one the structure was made for.
    pub fn fill(&mut self, model: &Model, tangents: &[FacetTangent]) -> Result<(), SystemError> {
        if tangents.len() != model.n_facets() || self.rows.len() != model.n_nodes() {
            return Err(SystemError::Length {
                what: "facet tangents / nodes of the block tangent",
                got: tangents.len(),
                expected: model.n_facets(),
            });
        }
        let nf = &model.node_facets;
        let d_el = self.elastic.stress_per_strain;
        self.rows
            .par_iter_mut()
            .with_min_len(NODE_CHUNK)
            .enumerate()
            .for_each(|(n, row)| {
                row.blocks.copy_from_slice(&row.elastic);
                for (e, &other) in nf.of(n).iter().zip(&row.other) {
                    let d = &tangents[e.facet as usize].stress_per_strain;
                    if *d != d_el {
                        add_facet(
                            model,
                            e,
                            &(d - d_el),
                            row.diag,
                            other as usize,
                            &mut row.blocks,
                        );
                    }
                }
            });
        Ok(())
    }

    /// The elastic facet tangent the base was summed with (module doc), MPa.
    pub fn elastic_tangent(&self) -> &FacetTangent {
        &self.elastic
    }

    /// y = K z for the LDPM DOFs (6 per node, [u; θ]): `z` and `y` hold at least 6 × nodes
    /// entries (only those are read and written).
    pub fn apply(&self, z: &[f64], y: &mut [f64]) {
        let n = self.rows.len();
        y[..6 * n]
            .par_chunks_mut(6)
            .with_min_len(NODE_CHUNK)
            .zip(self.rows.par_iter())
            .for_each(|(out, row)| {
                let mut acc = Vector6::zeros();
                for (c, k) in row.cols.iter().zip(&row.blocks) {
                    let o = 6 * *c as usize;
                    acc += k * Vector6::from_column_slice(&z[o..o + 6]);
                }
                out.copy_from_slice(acc.as_slice());
            });
    }
}

/// Adds facet `e`'s part A ℓ B_nᵀ D B_{n,m} to a row's blocks: `diag` and `other` index the
/// row's own node and the facet's other node in `blocks` (module doc).
#[inline]
fn add_facet(
    model: &Model,
    e: &NodeFacetEntry,
    d: &Matrix3<f64>,
    diag: usize,
    other: usize,
    blocks: &mut [Matrix6<f64>],
) {
    let f = e.facet as usize;
    let b = BMatrix::new(&model.facets.geometry[f]);
    let (b_n, b_o) = if e.is_j {
        (b.node_j, b.node_i)
    } else {
        (b.node_i, b.node_j)
    };
    // A ℓ B_nᵀ D: 6×3.
    let bt_d = b_n.transpose() * d * model.facets.volume[f];
    blocks[diag] += bt_d * b_n;
    blocks[other] += bt_d * b_o;
}

//! Node → facet incidence and the deterministic gather of facet loads into node loads
//! (formulation.md §2, internal work: f_n = Σ over the facets of node n of their loads on it).
//!
//! The facets of node `n` are a CSR list, ascending by facet, each entry with the side of the
//! facet the node is on. Every node's sum runs over its list in that order, so the gathered
//! loads have the same bits whatever the number of threads.

use rayon::prelude::*;

use crate::kinematics::{FacetNodalLoads, NodeLoad};

/// Nodes per rayon task in the gather.
const NODE_CHUNK: usize = 512;

/// Node → facet incidence in CSR form: the facets of node `n` are
/// `entries[offsets[n]..offsets[n + 1]]`, ascending by facet, each with the side of the facet
/// the node is on.
#[derive(Debug, Clone)]
pub struct NodeFacets {
    /// Start of each node's entries; length nodes + 1.
    pub offsets: Vec<u32>,
    /// (facet index, node is J) pairs.
    pub entries: Vec<NodeFacetEntry>,
}

/// One entry of [`NodeFacets`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeFacetEntry {
    /// Facet index.
    pub facet: u32,
    /// True when the node is the facet's node J, false for node I.
    pub is_j: bool,
}

impl NodeFacets {
    /// Builds the incidence of `n_nodes` nodes from the facets' node pairs.
    pub fn new(n_nodes: usize, node_i: &[u32], node_j: &[u32]) -> Self {
        let mut count = vec![0u32; n_nodes + 1];
        for (&i, &j) in node_i.iter().zip(node_j) {
            count[i as usize + 1] += 1;
            count[j as usize + 1] += 1;
        }
        for k in 0..n_nodes {
            count[k + 1] += count[k];
        }
        let offsets = count.clone();
        let mut fill = count;
        let mut entries = vec![
            NodeFacetEntry {
                facet: 0,
                is_j: false
            };
            2 * node_i.len()
        ];
        // Facets visited in ascending order, so every node's list is ascending.
        for (f, (&i, &j)) in node_i.iter().zip(node_j).enumerate() {
            for (node, is_j) in [(i, false), (j, true)] {
                let slot = &mut fill[node as usize];
                entries[*slot as usize] = NodeFacetEntry {
                    facet: f as u32,
                    is_j,
                };
                *slot += 1;
            }
        }
        Self { offsets, entries }
    }

    /// Number of nodes.
    #[inline]
    pub fn n_nodes(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Entries of node `n`.
    #[inline]
    pub fn of(&self, n: usize) -> &[NodeFacetEntry] {
        &self.entries[self.offsets[n] as usize..self.offsets[n + 1] as usize]
    }

    /// Sum of the loads `facet_loads` (one per facet) of node `n`'s facets on it, in
    /// ascending facet order.
    #[inline]
    pub fn node_load(&self, n: usize, facet_loads: &[FacetNodalLoads]) -> NodeLoad {
        let mut acc = NodeLoad::ZERO;
        for e in self.of(n) {
            let l = &facet_loads[e.facet as usize];
            acc += if e.is_j { l.node_j } else { l.node_i };
        }
        acc
    }

    /// Gathers the node loads of `facet_loads` (one per facet) into `out` (one per node):
    /// parallel over nodes, allocation-free, [`NodeFacets::node_load`] for every node.
    pub fn gather(&self, facet_loads: &[FacetNodalLoads], out: &mut [NodeLoad]) {
        out.par_iter_mut()
            .with_min_len(NODE_CHUNK)
            .enumerate()
            .for_each(|(n, o)| *o = self.node_load(n, facet_loads));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn gather_equals_the_plain_sum_over_the_facets_bit_for_bit_with_any_thread_count() {
        // A chain of random-ish facets over scattered nodes.
        let n_nodes = 300usize;
        let mut node_i = Vec::new();
        let mut node_j = Vec::new();
        for f in 0..4000u32 {
            let i = (f * 37 + 11) % n_nodes as u32;
            let j = (f * 101 + 5 + i) % n_nodes as u32;
            if i != j {
                node_i.push(i);
                node_j.push(j);
            }
        }
        let loads: Vec<FacetNodalLoads> = (0..node_i.len())
            .map(|f| {
                let x = f as f64 * 0.37 + 0.1;
                FacetNodalLoads {
                    node_i: NodeLoad {
                        force: Vector3::new(x.sin(), x.cos() * 1e3, 1.0 / x),
                        moment: Vector3::new(x * 1e-3, -x, x.exp().recip()),
                    },
                    node_j: NodeLoad {
                        force: Vector3::new(-x.sin() * 1.1, x.cos(), x),
                        moment: Vector3::new(x.ln(), 0.3 * x, -1e5 / x),
                    },
                }
            })
            .collect();
        let nf = NodeFacets::new(n_nodes, &node_i, &node_j);
        let mut out = vec![NodeLoad::ZERO; n_nodes];
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| nf.gather(&loads, &mut out));
            for (n, o) in out.iter().enumerate() {
                // Bitwise: the same sum in the same order, and the plain sum over the facets.
                assert_eq!(*o, nf.node_load(n, &loads), "node {n}, {threads} threads");
                let mut plain = NodeLoad::ZERO;
                for f in 0..node_i.len() {
                    if node_i[f] as usize == n {
                        plain += loads[f].node_i;
                    }
                    if node_j[f] as usize == n {
                        plain += loads[f].node_j;
                    }
                }
                assert_eq!(*o, plain, "node {n}");
            }
        }
    }
}

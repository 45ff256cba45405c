//! Node → facet and node → tetrahedron incidence, and the deterministic gather of the
//! tetrahedra's loads into node loads (formulation.md §2, internal work: f_n = Σ over the
//! facets of node n of their loads on it).
//!
//! The sweep sums the loads of a tetrahedron's 12 facets on its four nodes while it computes
//! them ([`TetNodalLoads`], one per tetrahedron), so the gather of a node runs over its
//! tetrahedra (about 19 per node in an LDPM mesh) rather than over its facets (about 110):
//! [`NodeTets`]. [`NodeFacets`] (a node's facets) serves the node-block tangent.
//!
//! Both are CSR lists, ascending by tetrahedron or facet. Every node's sum runs over its list
//! in that order, so the gathered loads have the same bits whatever the number of threads.

use rayon::prelude::*;

use crate::kinematics::{FacetNodalLoads, NodeLoad};

/// Nodes per rayon task in the gather.
const NODE_CHUNK: usize = 512;

/// Loads of the 12 facets of one tetrahedron on its four nodes, in the order of the
/// tetrahedron's node list (N, N mm; formulation.md §2).
pub type TetNodalLoads = [NodeLoad; 4];

/// Adds a facet's loads on its nodes I and J to its tetrahedron's loads, the nodes at
/// positions `corners` of the tetrahedron's node list (`FacetArrays::corners`).
#[inline]
pub fn add_facet_loads(tet: &mut TetNodalLoads, corners: [u8; 2], loads: &FacetNodalLoads) {
    tet[usize::from(corners[0])] += loads.node_i;
    tet[usize::from(corners[1])] += loads.node_j;
}

/// Node → item incidence in CSR form: the entries of node `n` are
/// `entries[offsets[n]..offsets[n + 1]]`, ascending by item (facet or tetrahedron).
#[derive(Debug, Clone)]
pub struct Incidence<E> {
    /// Start of each node's entries; length nodes + 1.
    pub offsets: Vec<u32>,
    /// The entries of all nodes, node by node.
    pub entries: Vec<E>,
}

impl<E: Copy> Incidence<E> {
    /// From `(node, entry)` pairs given in ascending item order, every node below `n_nodes`
    /// (a stable counting sort: every node's list keeps that order).
    fn by_node(n_nodes: usize, pairs: &[(u32, E)]) -> Self {
        let mut offsets = vec![0u32; n_nodes + 1];
        for &(n, _) in pairs {
            offsets[n as usize + 1] += 1;
        }
        for k in 0..n_nodes {
            offsets[k + 1] += offsets[k];
        }
        let mut fill = offsets.clone();
        let mut entries = Vec::with_capacity(pairs.len());
        // Every slot is written once below; start from copies of the first entry.
        if let Some(&(_, first)) = pairs.first() {
            entries.resize(pairs.len(), first);
        }
        for &(n, e) in pairs {
            let slot = &mut fill[n as usize];
            entries[*slot as usize] = e;
            *slot += 1;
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
    pub fn of(&self, n: usize) -> &[E] {
        &self.entries[self.offsets[n] as usize..self.offsets[n + 1] as usize]
    }
}

/// Node → facet incidence: the facets of every node, ascending, each with the side of the
/// facet the node is on.
pub type NodeFacets = Incidence<NodeFacetEntry>;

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
        let pairs: Vec<(u32, NodeFacetEntry)> = node_i
            .iter()
            .zip(node_j)
            .enumerate()
            .flat_map(|(f, (&i, &j))| {
                let facet = f as u32;
                [
                    (i, NodeFacetEntry { facet, is_j: false }),
                    (j, NodeFacetEntry { facet, is_j: true }),
                ]
            })
            .collect();
        Self::by_node(n_nodes, &pairs)
    }
}

/// Node → tetrahedron incidence: the tetrahedra of every node, ascending, each with the node's
/// position in the tetrahedron's node list.
pub type NodeTets = Incidence<NodeTetEntry>;

/// One entry of [`NodeTets`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeTetEntry {
    /// Tetrahedron index.
    pub tet: u32,
    /// Position of the node in the tetrahedron's node list, 0..4.
    pub corner: u8,
}

impl NodeTets {
    /// Builds the incidence of `n_nodes` nodes from the tetrahedra's node lists (every index
    /// below `n_nodes`).
    pub fn new(n_nodes: usize, tet_nodes: &[[u32; 4]]) -> Self {
        let pairs: Vec<(u32, NodeTetEntry)> = tet_nodes
            .iter()
            .enumerate()
            .flat_map(|(t, nn)| {
                let tet = t as u32;
                [0u8, 1, 2, 3].map(|corner| (nn[corner as usize], NodeTetEntry { tet, corner }))
            })
            .collect();
        Self::by_node(n_nodes, &pairs)
    }

    /// Sum of the loads `tet_loads` (one per tetrahedron) of node `n`'s tetrahedra on it, in
    /// ascending tetrahedron order.
    #[inline]
    pub fn node_load(&self, n: usize, tet_loads: &[TetNodalLoads]) -> NodeLoad {
        let mut acc = NodeLoad::ZERO;
        for e in self.of(n) {
            acc += tet_loads[e.tet as usize][usize::from(e.corner)];
        }
        acc
    }

    /// Gathers the node loads of `tet_loads` (one per tetrahedron) into `out` (one per node):
    /// parallel over nodes, allocation-free, [`NodeTets::node_load`] for every node.
    pub fn gather(&self, tet_loads: &[TetNodalLoads], out: &mut [NodeLoad]) {
        out.par_iter_mut()
            .with_min_len(NODE_CHUNK)
            .enumerate()
            .for_each(|(n, o)| *o = self.node_load(n, tet_loads));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn load(x: f64) -> NodeLoad {
        NodeLoad {
            force: Vector3::new(x.sin(), x.cos() * 1e3, 1.0 / x),
            moment: Vector3::new(x * 1e-3, -x.ln(), x.exp().recip() - 1e5 / x),
        }
    }

    #[test]
    fn gather_equals_the_plain_sum_over_the_tetrahedra_bit_for_bit_with_any_thread_count() {
        // Scattered tetrahedra (four distinct nodes each) over 300 nodes.
        let n_nodes = 300u32;
        let tet_nodes: Vec<[u32; 4]> = (0..2000u32)
            .map(|t| {
                let a = (t * 37 + 11) % n_nodes;
                [0, 1, 2, 3].map(|k| (a + k * (1 + t % 53)) % n_nodes)
            })
            .filter(|nn| (0..4).all(|a| (a + 1..4).all(|b| nn[a] != nn[b])))
            .collect();
        let loads: Vec<TetNodalLoads> = (0..tet_nodes.len())
            .map(|t| [0, 1, 2, 3].map(|k| load(t as f64 * 0.37 + 0.1 * k as f64 + 0.05)))
            .collect();
        let nt = NodeTets::new(n_nodes as usize, &tet_nodes);
        assert_eq!(nt.n_nodes(), n_nodes as usize);
        assert_eq!(nt.entries.len(), 4 * tet_nodes.len());
        let mut out = vec![NodeLoad::ZERO; n_nodes as usize];
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| nt.gather(&loads, &mut out));
            for (n, o) in out.iter().enumerate() {
                // Bitwise: the plain sum over the tetrahedra in ascending order.
                let mut plain = NodeLoad::ZERO;
                for (t, nn) in tet_nodes.iter().enumerate() {
                    for (k, &q) in nn.iter().enumerate() {
                        if q as usize == n {
                            plain += loads[t][k];
                        }
                    }
                }
                assert_eq!(*o, plain, "node {n}, {threads} threads");
            }
        }
    }

    #[test]
    fn node_facets_lists_every_facet_side_once_in_ascending_order() {
        let node_i = [0u32, 2, 1, 0, 3];
        let node_j = [1u32, 0, 3, 2, 2];
        let nf = NodeFacets::new(4, &node_i, &node_j);
        assert_eq!(nf.n_nodes(), 4);
        let facets =
            |n: usize| -> Vec<(u32, bool)> { nf.of(n).iter().map(|e| (e.facet, e.is_j)).collect() };
        assert_eq!(facets(0), vec![(0, false), (1, true), (3, false)]);
        assert_eq!(facets(1), vec![(0, true), (2, false)]);
        assert_eq!(facets(2), vec![(1, false), (3, true), (4, true)]);
        assert_eq!(facets(3), vec![(2, true), (4, false)]);
    }
}

//! Fill-reducing ordering of the unknowns for a sparse Cholesky factor of the stiffness:
//! nested dissection by recursive coordinate bisection of the nodes (George, "Nested
//! dissection of a regular finite element mesh", SIAM J. Numer. Anal. 10, 1973; the geometric
//! variant of Miller, Teng, Thurston and Vavasis 1998).
//!
//! The nodes of a part are split at the median of their widest coordinate; the nodes of the
//! smaller side that touch the other side form the separator, which is numbered after both
//! halves; the halves are split again until a part has at most [`NestedDissection::leaf_nodes`]
//! nodes. All unknowns of a node stay consecutive. Governing nodes of rigid plates couple to
//! every slave of their plate and are numbered last.
//!
//! On a 3D lattice the factor of a nested-dissection ordering has O(n^{4/3}) entries against
//! the O(n^{5/3}) of a banded one; approximate minimum degree lies between, closer to nested
//! dissection for small meshes (docs/performance.md, "Quasi-static", for the measured factor
//! sizes of our specimens).

use nalgebra::Point3;

use super::{StructuralSystem, SystemNode};

/// Parameters of the nested dissection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NestedDissection {
    /// Parts with at most this many nodes are not split further.
    pub leaf_nodes: usize,
}

impl Default for NestedDissection {
    fn default() -> Self {
        Self { leaf_nodes: 8 }
    }
}

/// The node graph of the unknowns: which node each unknown belongs to, the nodes' positions
/// (mm) and their adjacency through the stiffness pattern.
struct NodeGraph {
    /// Unknowns of each node, in increasing order.
    unknowns: Vec<Vec<usize>>,
    position: Vec<Point3<f64>>,
    /// Governing nodes (numbered last, not dissected).
    governing: Vec<bool>,
    /// CSR adjacency.
    offsets: Vec<usize>,
    adjacent: Vec<usize>,
}

impl NodeGraph {
    /// `pattern`: for each column j of the stiffness (one side or both), its row indices.
    /// `full_unknown(j)`: the system's unknown that column j stands for (`n` columns).
    fn new<'a>(
        sys: &StructuralSystem,
        n: usize,
        full_unknown: impl Fn(usize) -> usize,
        columns: impl Iterator<Item = (usize, &'a [usize])>,
    ) -> Self {
        let lay = sys.layout();
        let mut keys: Vec<(SystemNode, usize)> = (0..n)
            .map(|j| (lay.dof_at(sys.map.unknown_dof(full_unknown(j))).node, j))
            .collect();
        keys.sort_unstable();
        let mut node_of = vec![0usize; n];
        let mut unknowns: Vec<Vec<usize>> = Vec::new();
        let mut nodes: Vec<SystemNode> = Vec::new();
        for (node, j) in keys {
            if nodes.last() != Some(&node) {
                nodes.push(node);
                unknowns.push(Vec::new());
            }
            node_of[j] = nodes.len() - 1;
            if let Some(u) = unknowns.last_mut() {
                u.push(j);
            }
        }
        let fe_nodes = sys.end_zones.as_ref().map(|e| e.mesh.nodes());
        let position = nodes
            .iter()
            .map(|node| match *node {
                SystemNode::Ldpm(i) => sys.model.nodes[i],
                SystemNode::Fe(i) => fe_nodes.map_or(Point3::origin(), |p| p[i]),
                SystemNode::Governing(g) => sys.spec.governing[g],
            })
            .collect();
        let governing = nodes
            .iter()
            .map(|node| matches!(node, SystemNode::Governing(_)))
            .collect();
        let mut edges: Vec<(usize, usize)> = Vec::new();
        for (j, rows) in columns {
            let b = node_of[j];
            for &i in rows {
                let a = node_of[i];
                if a != b {
                    edges.push((a, b));
                    edges.push((b, a));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut offsets = vec![0usize; nodes.len() + 1];
        for &(a, _) in &edges {
            offsets[a + 1] += 1;
        }
        for a in 0..nodes.len() {
            offsets[a + 1] += offsets[a];
        }
        let adjacent = edges.into_iter().map(|(_, b)| b).collect();
        Self {
            unknowns,
            position,
            governing,
            offsets,
            adjacent,
        }
    }

    fn neighbours(&self, a: usize) -> &[usize] {
        &self.adjacent[self.offsets[a]..self.offsets[a + 1]]
    }
}

/// Scratch of the dissection: the side of every node in the part being split.
struct Dissection<'g> {
    graph: &'g NodeGraph,
    leaf: usize,
    /// 0: not in the current part, 1: first half, 2: second half.
    side: Vec<u8>,
    order: Vec<usize>,
}

impl Dissection<'_> {
    fn split(&mut self, mut part: Vec<usize>) {
        if part.len() <= self.leaf {
            self.order.extend(part);
            return;
        }
        let g = self.graph;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &a in &part {
            for k in 0..3 {
                lo[k] = lo[k].min(g.position[a][k]);
                hi[k] = hi[k].max(g.position[a][k]);
            }
        }
        let axis = (0..3)
            .max_by(|&x, &y| (hi[x] - lo[x]).total_cmp(&(hi[y] - lo[y])))
            .unwrap_or(0);
        // Deterministic median: ties broken by the node index.
        part.sort_unstable_by(|&a, &b| {
            g.position[a][axis]
                .total_cmp(&g.position[b][axis])
                .then(a.cmp(&b))
        });
        let mid = part.len() / 2;
        let (first, second) = part.split_at(mid);
        for &a in first {
            self.side[a] = 1;
        }
        for &a in second {
            self.side[a] = 2;
        }
        let touches =
            |a: usize, other: u8, side: &[u8]| g.neighbours(a).iter().any(|&b| side[b] == other);
        let sep1: Vec<usize> = first
            .iter()
            .copied()
            .filter(|&a| touches(a, 2, &self.side))
            .collect();
        let sep2: Vec<usize> = second
            .iter()
            .copied()
            .filter(|&a| touches(a, 1, &self.side))
            .collect();
        let separator = if sep1.len() <= sep2.len() { sep1 } else { sep2 };
        for &a in &separator {
            self.side[a] = 3;
        }
        let keep = |part: &[usize], side: &[u8], s: u8| -> Vec<usize> {
            part.iter().copied().filter(|&a| side[a] == s).collect()
        };
        let a_part = keep(first, &self.side, 1);
        let b_part = keep(second, &self.side, 2);
        for &a in &part {
            self.side[a] = 0;
        }
        if a_part.is_empty() || b_part.is_empty() {
            // Nothing separates (a clique-like part): stop here.
            self.order.extend(part);
            return;
        }
        self.split(a_part);
        self.split(b_part);
        self.order.extend(separator);
    }
}

impl NestedDissection {
    /// The permutation of the unknowns of `sys` (new position → old unknown) for a stiffness
    /// whose column j has the row indices `columns(j)`.
    pub fn order<'a>(
        &self,
        sys: &StructuralSystem,
        columns: impl Iterator<Item = (usize, &'a [usize])>,
    ) -> Vec<usize> {
        self.order_subset(sys, None, columns)
    }

    /// As [`Self::order`] for a stiffness in a subset of the unknowns (e.g. the retained ones
    /// of a static condensation): column j stands for the system's unknown `subset[j]`
    /// (`None`: all unknowns, column j = unknown j). The permutation is in column indices.
    pub fn order_subset<'a>(
        &self,
        sys: &StructuralSystem,
        subset: Option<&[usize]>,
        columns: impl Iterator<Item = (usize, &'a [usize])>,
    ) -> Vec<usize> {
        let graph = match subset {
            Some(s) => NodeGraph::new(sys, s.len(), |j| s[j], columns),
            None => NodeGraph::new(sys, sys.n_unknowns(), |j| j, columns),
        };
        let n_nodes = graph.unknowns.len();
        let mut dissection = Dissection {
            graph: &graph,
            leaf: self.leaf_nodes.max(1),
            side: vec![0; n_nodes],
            order: Vec::with_capacity(n_nodes),
        };
        let free: Vec<usize> = (0..n_nodes).filter(|&a| !graph.governing[a]).collect();
        dissection.split(free);
        let mut order = dissection.order;
        order.extend((0..n_nodes).filter(|&a| graph.governing[a]));
        order
            .into_iter()
            .flat_map(|a| graph.unknowns[a].iter().copied())
            .collect()
    }
}

//! Fill-reducing ordering of the unknowns for a sparse Cholesky factor of the stiffness:
//! nested dissection by recursive coordinate bisection of the nodes (George, "Nested
//! dissection of a regular finite element mesh", SIAM J. Numer. Anal. 10, 1973; the geometric
//! variant of Miller, Teng, Thurston and Vavasis 1998).
//!
//! The nodes of a part are split at the median of a coordinate; the separator is a minimum
//! vertex cover of the stiffness edges between the two halves (a maximum bipartite matching
//! and König's theorem: the fewest nodes that touch every cut edge), numbered after both
//! halves. Cuts across each of the three axes at several fractions of the part's nodes are
//! tried; the one with the fewest separator unknowns per pair of separated nodes is kept. The halves are split again until a part has at most
//! [`NestedDissection::leaf_nodes`] nodes. All unknowns of a node stay consecutive. Governing
//! nodes of rigid plates couple to every slave of their plate and are numbered last.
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

    /// The nodes of `part` sorted along coordinate `axis` (ties by node index:
    /// deterministic).
    fn sorted_along(&self, part: &[usize], axis: usize) -> Vec<usize> {
        let mut sorted = part.to_vec();
        sorted.sort_unstable_by(|&a, &b| {
            self.position[a][axis]
                .total_cmp(&self.position[b][axis])
                .then(a.cmp(&b))
        });
        sorted
    }
}

/// The split position that puts `fraction` of `n` (at least two) sorted nodes, and at least
/// one, on each side.
fn cut_position(n: usize, fraction: f64) -> usize {
    ((n as f64 * fraction) as usize).clamp(1, n - 1)
}

/// Scratch of the dissection: the side of every node in the part being split.
struct Dissection<'g> {
    graph: &'g NodeGraph,
    leaf: usize,
    /// 0: not in the current part, 1: first half, 2: second half, 3: separator.
    side: Vec<u8>,
    /// Scratch of the matching: the local index of every node of the second half's boundary.
    local: Vec<usize>,
    order: Vec<usize>,
}

/// A bisection of a part: its two halves (separator removed) and the separator.
struct Bisection {
    first: Vec<usize>,
    second: Vec<usize>,
    separator: Vec<usize>,
    /// Unknowns in the separator (the size of the dense block it adds to the factor).
    weight: usize,
}

const NONE: usize = usize::MAX;

/// Where a part is cut along an axis: fractions of its nodes on the first side. The median
/// first; off-median cuts win where they meet a thinner neck of the graph.
const CUT_FRACTIONS: [f64; 9] = [0.5, 0.45, 0.55, 0.4, 0.6, 0.35, 0.65, 0.3, 0.7];

impl Bisection {
    /// The ratio-cut measure of the bisection, separator unknowns / (|first| |second|): small
    /// separators that leave two large parts (a cut into a tiny and a huge part separates
    /// almost nothing). Measured on the cross-code TPB, an EN 14651 beam and a 600 mm panel
    /// against the median cut with the smallest separator: factors 4–12 % smaller
    /// (docs/performance.md).
    fn score(&self) -> f64 {
        self.weight as f64 / (self.first.len().max(1) as f64 * self.second.len().max(1) as f64)
    }
}

impl Dissection<'_> {
    fn split(&mut self, part: Vec<usize>) {
        if part.len() <= self.leaf {
            self.order.extend(part);
            return;
        }
        // Cuts across each axis at the fractions of CUT_FRACTIONS; the one with the smallest
        // separator per pair of separated nodes is kept (ties: the first tried).
        let mut best: Option<(f64, Bisection)> = None;
        for axis in 0..3 {
            let sorted = self.graph.sorted_along(&part, axis);
            for &fraction in &CUT_FRACTIONS {
                let b = self.bisect(&sorted, cut_position(sorted.len(), fraction));
                let score = b.score();
                if best.as_ref().is_none_or(|(s, _)| score < *s) {
                    best = Some((score, b));
                }
            }
        }
        let Some((_, b)) = best else {
            self.order.extend(part);
            return;
        };
        if b.first.is_empty() || b.second.is_empty() {
            // Nothing separates (a clique-like part): stop here.
            self.order.extend(part);
            return;
        }
        self.split(b.first);
        self.split(b.second);
        self.order.extend(b.separator);
    }

    /// Splits the part `sorted` (its nodes sorted along an axis) at position `at`, and
    /// separates the sides by a minimum vertex cover of the edges between them
    /// ([`Self::cut_cover`]).
    fn bisect(&mut self, sorted: &[usize], at: usize) -> Bisection {
        let g = self.graph;
        let (first, second) = sorted.split_at(at);
        for &a in first {
            self.side[a] = 1;
        }
        for &a in second {
            self.side[a] = 2;
        }
        let separator = self.cut_cover(first, second);
        for &a in &separator {
            self.side[a] = 3;
        }
        let keep = |half: &[usize], side: &[u8], s: u8| -> Vec<usize> {
            half.iter().copied().filter(|&a| side[a] == s).collect()
        };
        let b = Bisection {
            first: keep(first, &self.side, 1),
            second: keep(second, &self.side, 2),
            weight: separator.iter().map(|&a| g.unknowns[a].len()).sum(),
            separator,
        };
        for &a in sorted {
            self.side[a] = 0;
        }
        b
    }

    /// The smallest set of nodes that touches every edge between the two halves (sides 1 and
    /// 2 marked in `self.side`): a minimum vertex cover of the bipartite graph of the cut
    /// edges, from a maximum matching (breadth-first augmenting paths) and König's theorem
    /// (the cover is the first-side vertices not reachable from an unmatched first-side
    /// vertex by an alternating path, plus the second-side vertices that are). Never larger
    /// than either half's boundary, which was the separator before. Deterministic: vertices
    /// and edges are visited in the halves' order.
    fn cut_cover(&mut self, first: &[usize], second: &[usize]) -> Vec<usize> {
        let g = self.graph;
        let side = &self.side;
        // Right vertices: the second half's nodes on the cut.
        let mut right: Vec<usize> = Vec::new();
        for &b in second {
            if g.neighbours(b).iter().any(|&a| side[a] == 1) {
                self.local[b] = right.len();
                right.push(b);
            }
        }
        // Left vertices: the first half's nodes on the cut, with their right neighbours.
        let mut left: Vec<usize> = Vec::new();
        let mut offsets = vec![0usize];
        let mut adj: Vec<usize> = Vec::new();
        for &a in first {
            let start = adj.len();
            adj.extend(
                g.neighbours(a)
                    .iter()
                    .filter(|&&b| side[b] == 2)
                    .map(|&b| self.local[b]),
            );
            if adj.len() > start {
                left.push(a);
                offsets.push(adj.len());
            }
        }
        let (nl, nr) = (left.len(), right.len());
        let edges = |u: usize| &adj[offsets[u]..offsets[u + 1]];
        let mut match_l = vec![NONE; nl];
        let mut match_r = vec![NONE; nr];
        // Greedy start, then one breadth-first augmenting search per unmatched left vertex.
        for (u, m) in match_l.iter_mut().enumerate() {
            if let Some(&w) = edges(u).iter().find(|&&w| match_r[w] == NONE) {
                *m = w;
                match_r[w] = u;
            }
        }
        let mut prev = vec![NONE; nr];
        let mut seen = vec![NONE; nr];
        let mut queue: Vec<usize> = Vec::new();
        for root in 0..nl {
            if match_l[root] != NONE {
                continue;
            }
            queue.clear();
            queue.push(root);
            let mut head = 0;
            'search: while head < queue.len() {
                let v = queue[head];
                head += 1;
                for &w in edges(v) {
                    if seen[w] == root {
                        continue;
                    }
                    seen[w] = root;
                    prev[w] = v;
                    if match_r[w] == NONE {
                        // Augment along the tree back to the root.
                        let mut w = w;
                        loop {
                            let v = prev[w];
                            let next = match_l[v];
                            match_l[v] = w;
                            match_r[w] = v;
                            if next == NONE {
                                break;
                            }
                            w = next;
                        }
                        break 'search;
                    }
                    queue.push(match_r[w]);
                }
            }
        }
        // König: alternating reachability from the unmatched left vertices.
        let mut reach_l = vec![false; nl];
        let mut reach_r = vec![false; nr];
        queue.clear();
        for u in 0..nl {
            if match_l[u] == NONE {
                reach_l[u] = true;
                queue.push(u);
            }
        }
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head];
            head += 1;
            for &w in edges(v) {
                if !reach_r[w] {
                    reach_r[w] = true;
                    let m = match_r[w];
                    if m != NONE && !reach_l[m] {
                        reach_l[m] = true;
                        queue.push(m);
                    }
                }
            }
        }
        for &b in &right {
            self.local[b] = NONE;
        }
        let mut cover: Vec<usize> = (0..nl).filter(|&u| !reach_l[u]).map(|u| left[u]).collect();
        cover.extend((0..nr).filter(|&w| reach_r[w]).map(|w| right[w]));
        cover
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
            local: vec![NONE; n_nodes],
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A graph of nodes at `position` with the undirected `edges`, one unknown each.
    fn graph(position: Vec<Point3<f64>>, edges: &[(usize, usize)]) -> NodeGraph {
        let n = position.len();
        let mut pairs: Vec<(usize, usize)> =
            edges.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
        pairs.sort_unstable();
        pairs.dedup();
        let mut offsets = vec![0usize; n + 1];
        for &(a, _) in &pairs {
            offsets[a + 1] += 1;
        }
        for a in 0..n {
            offsets[a + 1] += offsets[a];
        }
        NodeGraph {
            unknowns: (0..n).map(|a| vec![a]).collect(),
            position,
            governing: vec![false; n],
            offsets,
            adjacent: pairs.into_iter().map(|(_, b)| b).collect(),
        }
    }

    fn dissection(g: &NodeGraph) -> Dissection<'_> {
        let n = g.unknowns.len();
        Dissection {
            graph: g,
            leaf: 1,
            side: vec![0; n],
            local: vec![NONE; n],
            order: Vec::new(),
        }
    }

    /// The sorted cut cover of `first` (side 1) against `second` (side 2); the marks are
    /// cleared afterwards.
    fn sorted_cover(d: &mut Dissection<'_>, first: &[usize], second: &[usize]) -> Vec<usize> {
        for &a in first {
            d.side[a] = 1;
        }
        for &b in second {
            d.side[b] = 2;
        }
        let mut cover = d.cut_cover(first, second);
        cover.sort_unstable();
        d.side.fill(0);
        cover
    }

    /// Kőnig's theorem on a complete bipartite cut K(2, 5): the minimum cover is the two
    /// nodes of the small side, whichever half they are in; a matching cut (a perfect
    /// matching of 4 edges) needs 4 nodes.
    #[test]
    fn cut_cover_of_complete_bipartite_and_matching_cuts_is_minimum() {
        let pos = |k: usize| Point3::new(k as f64, 0.0, 0.0);
        // Nodes 0, 1 on side 1; 2..7 on side 2; every cross pair joined.
        let mut edges = Vec::new();
        for a in 0..2 {
            for b in 2..7 {
                edges.push((a, b));
            }
        }
        let g = graph((0..7).map(pos).collect(), &edges);
        let mut d = dissection(&g);
        let (small, large) = (vec![0, 1], vec![2, 3, 4, 5, 6]);
        assert_eq!(sorted_cover(&mut d, &small, &large), vec![0, 1]);
        assert_eq!(sorted_cover(&mut d, &large, &small), vec![0, 1]);
        assert!(d.local.iter().all(|&l| l == NONE), "scratch restored");
        // A perfect matching cut: 0–4, 1–5, 2–6, 3–7.
        let g = graph(
            (0..8).map(pos).collect(),
            &[(0, 4), (1, 5), (2, 6), (3, 7), (0, 1)],
        );
        let mut d = dissection(&g);
        assert_eq!(sorted_cover(&mut d, &[0, 1, 2, 3], &[4, 5, 6, 7]).len(), 4);
    }

    /// On a 3D lattice with 26-neighbour coupling (a stand-in for the LDPM stiffness graph):
    /// every bisection's separator touches every edge between the two sides, is no larger
    /// than the lighter one-sided boundary (the former separator), and the sides plus the
    /// separator are the part.
    #[test]
    fn bisection_separates_and_is_no_larger_than_a_one_sided_boundary() {
        let m = 7usize;
        let id = |i: usize, j: usize, k: usize| (i * m + j) * m + k;
        let mut position = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    // A slight shear, so that the axes are not exact lattice planes.
                    position.push(Point3::new(
                        i as f64 + 0.13 * j as f64,
                        j as f64,
                        k as f64 + 0.07 * i as f64,
                    ));
                }
            }
        }
        let mut edges = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    for (di, dj, dk) in [
                        (1, 0, 0),
                        (0, 1, 0),
                        (0, 0, 1),
                        (1, 1, 0),
                        (1, 0, 1),
                        (0, 1, 1),
                        (1, 1, 1),
                        (1, usize::MAX, 0),
                    ] {
                        let (ii, jj, kk) = (i + di, j.wrapping_add(dj), k + dk);
                        if ii < m && jj < m && kk < m {
                            edges.push((id(i, j, k), id(ii, jj, kk)));
                        }
                    }
                }
            }
        }
        let g = graph(position, &edges);
        let part: Vec<usize> = (0..m * m * m).collect();
        let mut d = dissection(&g);
        for axis in 0..3 {
            let sorted = g.sorted_along(&part, axis);
            for &fraction in &CUT_FRACTIONS {
                let at = cut_position(sorted.len(), fraction);
                let b = d.bisect(&sorted, at);
                let mut all: Vec<usize> = b
                    .first
                    .iter()
                    .chain(&b.second)
                    .chain(&b.separator)
                    .copied()
                    .collect();
                all.sort_unstable();
                assert_eq!(
                    all, part,
                    "axis {axis}, fraction {fraction}: not a partition"
                );
                let mut in_first = vec![false; part.len()];
                for &a in &b.first {
                    in_first[a] = true;
                }
                for &a in &b.first {
                    assert!(
                        g.neighbours(a)
                            .iter()
                            .all(|&c| in_first[c] || !b.second.contains(&c)),
                        "axis {axis}, fraction {fraction}: an edge joins the two sides"
                    );
                }
                // The one-sided boundaries of the same cut.
                let (s1, s2) = sorted.split_at(at);
                let boundary = |from: &[usize], to: &[usize]| {
                    from.iter()
                        .filter(|&&a| g.neighbours(a).iter().any(|c| to.contains(c)))
                        .count()
                };
                let lighter = boundary(s1, s2).min(boundary(s2, s1));
                assert!(
                    b.separator.len() <= lighter,
                    "axis {axis}, fraction {fraction}: separator {} > one-sided boundary {lighter}",
                    b.separator.len()
                );
                assert!(d.side.iter().all(|&s| s == 0), "side marks restored");
            }
        }
    }
}

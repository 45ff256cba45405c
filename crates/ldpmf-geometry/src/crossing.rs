//! Fiber-facet crossings (formulation.md §4.2; Jin et al. 2016, Section 2.2): every fiber
//! against every *projected* facet it crosses, found with a bounding-volume hierarchy over the
//! facets and decided with exact orientation predicates.
//!
//! # The projected facet
//! Mechanics uses the projected facet: the real triangle (T, F, E) of [`Facet::vertices`]
//! projected orthogonally onto the plane through the facet centroid x_C with normal n (the
//! lattice edge direction), v' = v - ((v - x_C) . n) n. Its area is
//! `Facet::projected_area` = A_f |n_f . n|. A fiber crosses the facet when its segment meets
//! that projected triangle (the Workbench and the paper do the same). The projected facets of
//! one tetrahedron do not tile space exactly (each lies in its own plane), so a fiber passing
//! near a facet boundary may cross 0, 1 or 2 facets of one lattice edge: that is a property
//! of the model, not of the search.
//!
//! # Exactness and ties
//! The plane side of each fiber end and the side of the line (a, b) against each triangle
//! edge are `robust::orient3d` (Shewchuk's adaptive exact predicate) on the floating-point
//! projected vertices. Ties (an exact zero) follow fixed rules:
//! - an end exactly on the facet plane counts as lying on the +n side;
//! - the line exactly through a triangle edge u -> w (triangle counter-clockwise about n)
//!   counts as inside iff u < w lexicographically (x, then y, then z). Two triangles that share
//!   that edge bitwise and lie in one plane traverse it in opposite directions, so a fiber
//!   through the edge is counted exactly once for the pair. A line exactly through a shared
//!   vertex is not covered by this rule (it may be counted 0 or more times); random fibers
//!   hit a vertex with probability zero.
//!
//! # Search
//! [`FacetBvh`] is a binary AABB tree over the projected triangles (a linear BVH): the box
//! centres are sorted by their 30-bit Morton code and each range is split at the highest code
//! bit in which it differs (an octree-like split; the middle when all codes are equal), leaves
//! of at most 4 triangles, boxes padded by 1e-9 (1 + |x|) mm so that rounding in the slab test
//! never drops a candidate. Fibers are searched in parallel with rayon; the output is sorted
//! by (fiber, facet) and is the same for any number of threads.

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use crate::fiber::Fiber;
use crate::tessellation::Facet;

/// One fiber crossing one projected facet (formulation.md §4.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiberCrossing {
    /// Index of the facet in the facet slice.
    pub facet: usize,
    /// Index of the fiber in the fiber slice.
    pub fiber: usize,
    /// Unit fiber direction n_f, oriented so that n_f . n >= 0 (n the facet normal).
    pub direction: Vector3<f64>,
    /// Shorter embedded length L_s (fiber length on the nearer side of the facet), mm.
    pub l_short: f64,
    /// Longer embedded length L_l >= L_s, mm; L_s + L_l is the fiber length.
    pub l_long: f64,
    /// Intersection point of the fiber with the facet plane, mm.
    pub point: Point3<f64>,
}

/// A facet's projected triangle, prepared for the exact crossing test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectedFacet {
    /// The projected vertices, ordered counter-clockwise about `n`
    /// ((v1 - v0) x (v2 - v0) . n > 0), mm.
    pub vertices: [Point3<f64>; 3],
    /// Centroid of the real triangle (lies on the projection plane), mm.
    pub centroid: Point3<f64>,
    /// Unit normal n of the projected facet (the lattice edge direction).
    pub n: Vector3<f64>,
    /// False when the projected triangle has zero area (never crossed).
    pub valid: bool,
}

#[inline]
fn c3(p: &Point3<f64>) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

#[inline]
fn orient3d(a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>, d: &Point3<f64>) -> f64 {
    robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// Lexicographic u < w (x, then y, then z): the tie rule for a line exactly through an edge.
#[inline]
fn lex_less(u: &Point3<f64>, w: &Point3<f64>) -> bool {
    (u.x, u.y, u.z) < (w.x, w.y, w.z)
}

impl ProjectedFacet {
    /// Project the real triangle of `facet` onto the plane through its centroid with normal
    /// `facet.n` (formulation.md §4.2) and orient it counter-clockwise about n.
    pub fn new(facet: &Facet) -> ProjectedFacet {
        let n = facet.n;
        let c = facet.centroid;
        let proj = |v: &Point3<f64>| v - (v - c).dot(&n) * n;
        let mut v = [
            proj(&facet.vertices[0]),
            proj(&facet.vertices[1]),
            proj(&facet.vertices[2]),
        ];
        let normal_dot = (v[1] - v[0]).cross(&(v[2] - v[0])).dot(&n);
        if normal_dot < 0.0 {
            v.swap(1, 2);
        }
        let valid = normal_dot != 0.0 && normal_dot.is_finite();
        ProjectedFacet {
            vertices: v,
            centroid: c,
            n,
            valid,
        }
    }

    /// Area of the projected triangle, mm^2 (equals `Facet::projected_area` up to rounding).
    pub fn area(&self) -> f64 {
        let [a, b, c] = &self.vertices;
        0.5 * (b - a).cross(&(c - a)).norm()
    }

    /// Does the segment from `a` to `b` cross the projected triangle? Returns the parameter
    /// t in [0, 1] of the crossing point a + t (b - a). Exact predicates and tie rules as in
    /// the module documentation.
    #[inline]
    pub fn intersect(&self, a: &Point3<f64>, b: &Point3<f64>) -> Option<f64> {
        if !self.valid {
            return None;
        }
        let [v0, v1, v2] = &self.vertices;
        // orient3d > 0: point below the CCW triangle, i.e. on the -n side.
        let above_a = orient3d(v0, v1, v2, a) <= 0.0;
        let above_b = orient3d(v0, v1, v2, b) <= 0.0;
        if above_a == above_b {
            return None;
        }
        // p on the -n side, q on the +n side: a hit inside gives orient3d(p, q, u, w) < 0 for
        // every CCW edge u -> w.
        let (p, q) = if above_a { (b, a) } else { (a, b) };
        let inside = |u: &Point3<f64>, w: &Point3<f64>| {
            let e = orient3d(p, q, u, w);
            e < 0.0 || (e == 0.0 && lex_less(u, w))
        };
        if !(inside(v0, v1) && inside(v1, v2) && inside(v2, v0)) {
            return None;
        }
        let da = (a - self.centroid).dot(&self.n);
        let db = (b - self.centroid).dot(&self.n);
        let t = if da != db { da / (da - db) } else { 0.5 };
        Some(t.clamp(0.0, 1.0))
    }

    /// Axis-aligned box of the projected triangle padded by 1e-9 (1 + max |x|) mm.
    fn padded_box(&self) -> BoundingBox {
        let mut bb = BoundingBox::EMPTY;
        for v in &self.vertices {
            bb.grow_point(v);
        }
        let scale = bb
            .min
            .iter()
            .chain(bb.max.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let pad = 1e-9 * (1.0 + scale);
        for k in 0..3 {
            bb.min[k] -= pad;
            bb.max[k] += pad;
        }
        bb
    }
}

/// The crossing record of fiber `fiber_index` with facet `facet_index` at parameter `t`.
#[inline]
fn crossing(
    fiber_index: usize,
    fiber: &Fiber,
    facet_index: usize,
    n: &Vector3<f64>,
    t: f64,
) -> FiberCrossing {
    let la = t * fiber.length;
    let lb = (1.0 - t) * fiber.length;
    let direction = if fiber.direction.dot(n) < 0.0 {
        -fiber.direction
    } else {
        fiber.direction
    };
    FiberCrossing {
        facet: facet_index,
        fiber: fiber_index,
        direction,
        l_short: la.min(lb),
        l_long: la.max(lb),
        point: fiber.point_at(t),
    }
}

/// Axis-aligned box, mm (internal to the BVH).
#[derive(Debug, Clone, Copy, PartialEq)]
struct BoundingBox {
    min: [f64; 3],
    max: [f64; 3],
}

impl BoundingBox {
    const EMPTY: BoundingBox = BoundingBox {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    #[inline]
    fn grow_point(&mut self, p: &Point3<f64>) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    #[inline]
    fn union(&self, o: &BoundingBox) -> BoundingBox {
        let mut r = *self;
        for k in 0..3 {
            r.min[k] = r.min[k].min(o.min[k]);
            r.max[k] = r.max[k].max(o.max[k]);
        }
        r
    }

    /// Slab test of the segment a + t d, t in [0, 1].
    #[inline]
    fn hit_by(&self, a: &Point3<f64>, d: &Vector3<f64>, inv: &[f64; 3]) -> bool {
        let mut t0 = 0.0f64;
        let mut t1 = 1.0f64;
        for k in 0..3 {
            if d[k] == 0.0 {
                if a[k] < self.min[k] || a[k] > self.max[k] {
                    return false;
                }
            } else {
                let ta = (self.min[k] - a[k]) * inv[k];
                let tb = (self.max[k] - a[k]) * inv[k];
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }
}

/// A BVH node: a leaf holds `count > 0` triangles from `first` in the primitive order; an
/// inner node (`count == 0`) has its left child right after it and its right child at `first`.
#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: BoundingBox,
    first: usize,
    count: usize,
}

/// Maximum number of triangles in a leaf.
const LEAF_SIZE: usize = 4;

/// Bounding-volume hierarchy over the projected facets (see the module documentation).
/// Build once per meso-structure, query with any number of fibers.
#[derive(Debug, Clone)]
pub struct FacetBvh {
    facets: Vec<ProjectedFacet>,
    boxes: Vec<BoundingBox>,
    nodes: Vec<Node>,
    order: Vec<usize>,
}

impl FacetBvh {
    /// Build the tree over `facets` (projected triangles computed in parallel; the tree does
    /// not depend on the number of threads).
    pub fn new(facets: &[Facet]) -> FacetBvh {
        let (projected, boxes): (Vec<ProjectedFacet>, Vec<BoundingBox>) = facets
            .par_iter()
            .map(|f| {
                let p = ProjectedFacet::new(f);
                let b = p.padded_box();
                (p, b)
            })
            .unzip();
        let keys = morton_keys(&boxes);
        let mut nodes = Vec::with_capacity(2 * facets.len() / LEAF_SIZE + 1);
        if !keys.is_empty() {
            build(&mut nodes, &keys, 0, &boxes);
        }
        let order = keys.iter().map(|&k| key_index(k)).collect();
        FacetBvh {
            facets: projected,
            boxes,
            nodes,
            order,
        }
    }

    /// Number of facets in the tree.
    pub fn len(&self) -> usize {
        self.facets.len()
    }

    /// True when the tree holds no facet.
    pub fn is_empty(&self) -> bool {
        self.facets.is_empty()
    }

    /// The projected facet `k`.
    pub fn projected(&self, k: usize) -> &ProjectedFacet {
        &self.facets[k]
    }

    /// Append to `out` the crossings of fiber `fiber_index` (in no particular order).
    pub fn crossings_of(&self, fiber_index: usize, fiber: &Fiber, out: &mut Vec<FiberCrossing>) {
        if self.nodes.is_empty() {
            return;
        }
        let a = fiber.a;
        let d = fiber.b - fiber.a;
        let inv = [1.0 / d.x, 1.0 / d.y, 1.0 / d.z];
        // Depth <= 30 Morton bit levels + log2(N) < 30 + 34 (see `build`): 128 entries suffice.
        let mut stack = [0usize; 128];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let index = stack[top];
            let node = &self.nodes[index];
            if !node.bounds.hit_by(&a, &d, &inv) {
                continue;
            }
            if node.count > 0 {
                for &f in &self.order[node.first..node.first + node.count] {
                    if !self.boxes[f].hit_by(&a, &d, &inv) {
                        continue;
                    }
                    let pf = &self.facets[f];
                    if let Some(t) = pf.intersect(&fiber.a, &fiber.b) {
                        out.push(crossing(fiber_index, fiber, f, &pf.n, t));
                    }
                }
            } else {
                stack[top] = node.first;
                stack[top + 1] = index + 1;
                top += 2;
            }
        }
    }

    /// All crossings of `fibers`, sorted by (fiber, facet); parallel over fibers.
    pub fn find_crossings(&self, fibers: &[Fiber]) -> Vec<FiberCrossing> {
        let per_fiber: Vec<Vec<FiberCrossing>> = fibers
            .par_iter()
            .enumerate()
            .map(|(k, f)| {
                let mut out = Vec::new();
                self.crossings_of(k, f, &mut out);
                out.sort_unstable_by_key(|c| c.facet);
                out
            })
            .collect();
        per_fiber.into_iter().flatten().collect()
    }
}

/// Bits of the facet index in a sort key (below the 30-bit Morton code): 2^34 facets would
/// need terabytes, so every index fits.
const INDEX_BITS: u32 = 34;

/// Morton code (30 bits) of a sort key.
#[inline]
fn key_code(key: u64) -> u64 {
    key >> INDEX_BITS
}

/// Facet index of a sort key.
#[inline]
fn key_index(key: u64) -> usize {
    (key & ((1u64 << INDEX_BITS) - 1)) as usize
}

/// Sort keys `code << 34 | facet` of every box, sorted by code then facet: the box centres
/// are quantised to 10 bits per axis over the box of all centres (0.54 mm cells for the
/// 550 mm beam) and the bits interleaved (x highest). Least-significant-digit radix sort on
/// the code (3 stable passes of 10 bits), so equal codes stay in facet order and the result
/// does not depend on the number of threads.
fn morton_keys(boxes: &[BoundingBox]) -> Vec<u64> {
    let centre = |b: &BoundingBox| {
        [
            0.5 * (b.min[0] + b.max[0]),
            0.5 * (b.min[1] + b.max[1]),
            0.5 * (b.min[2] + b.max[2]),
        ]
    };
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for b in boxes {
        let c = centre(b);
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    const CELLS: f64 = 1023.0;
    let mut scale = [0.0; 3];
    for k in 0..3 {
        let e = hi[k] - lo[k];
        if e > 0.0 && e.is_finite() {
            scale[k] = CELLS / e;
        }
    }
    let mut keys: Vec<u64> = boxes
        .par_iter()
        .enumerate()
        .map(|(i, b)| {
            let c = centre(b);
            let q = |k: usize| {
                let v = ((c[k] - lo[k]) * scale[k]).clamp(0.0, CELLS);
                // NaN (non-finite input) maps to cell 0.
                if v.is_nan() { 0 } else { v as u64 }
            };
            let code = spread_bits(q(0)) << 2 | spread_bits(q(1)) << 1 | spread_bits(q(2));
            code << INDEX_BITS | i as u64
        })
        .collect();
    // The keys were generated in facet order: a stable sort on the code is enough.
    let mut buffer = vec![0u64; keys.len()];
    for pass in 0..3 {
        let shift = INDEX_BITS + 10 * pass;
        let digit = |k: u64| ((k >> shift) & 0x3ff) as usize;
        let mut count = [0usize; 1025];
        for &k in &keys {
            count[digit(k) + 1] += 1;
        }
        for d in 0..1024 {
            count[d + 1] += count[d];
        }
        for &k in &keys {
            let d = digit(k);
            buffer[count[d]] = k;
            count[d] += 1;
        }
        std::mem::swap(&mut keys, &mut buffer);
    }
    keys
}

/// Spread the low 10 bits of `v` to every third bit (bit k to bit 3k).
#[inline]
fn spread_bits(v: u64) -> u64 {
    let mut x = v & 0x3ff;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    x = (x | x << 2) & 0x0924_9249;
    x
}

/// Build the subtree over the sorted `keys` (which start at `offset` in the final order) into
/// `nodes`, splitting at the highest Morton bit in which the range differs (an octree-like
/// spatial split), or in the middle when all codes are equal; returns the subtree's box.
/// Depth <= 30 bit levels + log2(N).
fn build(nodes: &mut Vec<Node>, keys: &[u64], offset: usize, boxes: &[BoundingBox]) -> BoundingBox {
    let me = nodes.len();
    nodes.push(Node {
        bounds: BoundingBox::EMPTY,
        first: offset,
        count: keys.len(),
    });
    if keys.len() <= LEAF_SIZE {
        let bounds = keys
            .iter()
            .fold(BoundingBox::EMPTY, |b, &k| b.union(&boxes[key_index(k)]));
        nodes[me].bounds = bounds;
        return bounds;
    }
    let (first, last) = (key_code(keys[0]), key_code(keys[keys.len() - 1]));
    let mid = if first == last {
        keys.len() / 2
    } else {
        let bit = 63 - (first ^ last).leading_zeros();
        keys.partition_point(|&k| key_code(k) & (1u64 << bit) == 0)
    };
    let lb = build(nodes, &keys[..mid], offset, boxes);
    let right_index = nodes.len();
    let rb = build(nodes, &keys[mid..], offset + mid, boxes);
    let bounds = lb.union(&rb);
    nodes[me] = Node {
        bounds,
        first: right_index,
        count: 0,
    };
    bounds
}

/// All fiber-facet crossings (formulation.md §4.2): build a [`FacetBvh`] over `facets` and
/// search every fiber; sorted by (fiber, facet).
pub fn find_crossings(facets: &[Facet], fibers: &[Fiber]) -> Vec<FiberCrossing> {
    FacetBvh::new(facets).find_crossings(fibers)
}

/// Reference O(N_f N_facets) search with the same exact test, sorted by (fiber, facet): for
/// tests and for checking [`find_crossings`] on small inputs.
pub fn find_crossings_brute_force(facets: &[Facet], fibers: &[Fiber]) -> Vec<FiberCrossing> {
    let projected: Vec<ProjectedFacet> = facets.iter().map(ProjectedFacet::new).collect();
    let mut out = Vec::new();
    for (k, fiber) in fibers.iter().enumerate() {
        for (f, pf) in projected.iter().enumerate() {
            if let Some(t) = pf.intersect(&fiber.a, &fiber.b) {
                out.push(crossing(k, fiber, f, &pf.n, t));
            }
        }
    }
    out
}

/// The crossings grouped by facet (compressed rows): `of(facet)` lists the indices into the
/// crossing slice of that facet's crossings, in crossing order. For the assembly, which needs
/// the fibers bridging each facet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CrossingsByFacet {
    offsets: Vec<usize>,
    crossings: Vec<usize>,
}

impl CrossingsByFacet {
    /// Group `crossings` of a meso-structure with `n_facets` facets. Crossings whose facet index
    /// is out of range are ignored.
    pub fn new(n_facets: usize, crossings: &[FiberCrossing]) -> CrossingsByFacet {
        let mut offsets = vec![0usize; n_facets + 1];
        for c in crossings.iter().filter(|c| c.facet < n_facets) {
            offsets[c.facet + 1] += 1;
        }
        for k in 0..n_facets {
            offsets[k + 1] += offsets[k];
        }
        let mut next = offsets.clone();
        let mut list = vec![0usize; offsets[n_facets]];
        for (i, c) in crossings
            .iter()
            .enumerate()
            .filter(|(_, c)| c.facet < n_facets)
        {
            list[next[c.facet]] = i;
            next[c.facet] += 1;
        }
        CrossingsByFacet {
            offsets,
            crossings: list,
        }
    }

    /// Indices (into the crossing slice) of the crossings of `facet`; empty when out of range.
    #[inline]
    pub fn of(&self, facet: usize) -> &[usize] {
        if facet + 1 >= self.offsets.len() {
            return &[];
        }
        &self.crossings[self.offsets[facet]..self.offsets[facet + 1]]
    }
}

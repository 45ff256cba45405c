//! The 12-facet tessellation of a tetrahedron (formulation.md §1.5, Workbench rules).
//!
//! For every tetrahedron of the Delaunay lattice the construction places
//! - an edge point E_ab in the middle of the gap between the two particle surfaces,
//! - a face point F_k on the face opposite node k (mean of the three points P_a pulled halfway
//!   from the opposite edge point towards each vertex's particle surface),
//! - a tet point T (mean of the four points Q_k pulled halfway from F_k towards particle k),
//!
//! and the two triangles (T, F, E) of every edge are the facets between the cells of the
//! edge's nodes. Facet k of a tet joins the local nodes `I[k]`, `J[k]` of [`FACET_NODE_I`],
//! [`FACET_NODE_J`]; the two facets of one edge use first the face opposite the lower, then
//! the face opposite the higher of the two other local nodes — the order of the Workbench
//! `-data-facets.dat` rows. Surface nodes (particle diameter 0) take the fictitious diameter
//! 1.1 d0 (Workbench rule, formulation.md §1.4).
//!
//! Tangential frame: by default [`default_tangential_frame`] (deterministic; the Workbench draws
//! a random m). A frame read from a file can replace it with [`apply_frames`].

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One facet of the tessellation: the triangle between the cells of nodes `i` and `j` inside
/// tetrahedron `tet`. Mechanics uses the projected facet (normal `n` along the edge, area
/// `projected_area`); the real triangle is kept for output and fiber intersection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet {
    /// Owning tetrahedron (index into the tetrahedra).
    pub tet: usize,
    /// First node of the edge (lower local index in the tet, formulation.md §1.5 `I`).
    pub i: usize,
    /// Second node of the edge (`J`).
    pub j: usize,
    /// The three vertices of the real triangle (T, F, E), mm.
    pub vertices: [Point3<f64>; 3],
    /// Area of the real triangle, mm^2.
    pub area: f64,
    /// Projected area A = A_f |n_f . n|, mm^2.
    pub projected_area: f64,
    /// Centroid of the real triangle, mm.
    pub centroid: Point3<f64>,
    /// Unit normal of the projected facet: (x_j - x_i)/|x_j - x_i|.
    pub n: Vector3<f64>,
    /// First tangential unit vector.
    pub m: Vector3<f64>,
    /// Second tangential unit vector, l = n x m.
    pub l: Vector3<f64>,
    /// Edge length |x_j - x_i| (centre to centre), mm.
    pub length: f64,
    /// Volume of the two sub-tetrahedra (x_i, triangle) and (x_j, triangle), mm^3.
    pub sub_volume: f64,
}

/// Local node `I` of facet k = 0..12 (formulation.md §1.5).
pub const FACET_NODE_I: [usize; 12] = [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2];
/// Local node `J` of facet k = 0..12 (formulation.md §1.5).
pub const FACET_NODE_J: [usize; 12] = [1, 1, 2, 2, 3, 3, 2, 2, 3, 3, 3, 3];
/// Local node k whose opposite face point F_k is the second vertex of facet k (formulation.md
/// §1.5: 12: F3, F4; 13: F2, F4; 14: F2, F3; 23: F1, F4; 24: F1, F3; 34: F1, F2, one-based).
pub const FACET_FACE: [usize; 12] = [2, 3, 1, 3, 1, 2, 0, 3, 0, 2, 0, 1];

/// Ratio of the fictitious diameter of a surface node to d0 (Workbench rule, formulation.md
/// §1.4).
pub const SURFACE_DIAMETER_FACTOR: f64 = 1.1;

/// A tetrahedron whose volume is below this fraction of the cube of its mean edge length is
/// degenerate (a regular tetrahedron has 6 V / L^3 = 0.707).
pub const DEGENERATE_VOLUME_RATIO: f64 = 1e-12;

/// Error of the tessellation: names the tetrahedron, node or facet and the bad value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TessellationError {
    /// Different number of diameters and nodes.
    #[error(
        "{diameters} particle diameters given for {nodes} nodes. Fix: give one diameter per node \
         (0 for surface nodes)"
    )]
    DiameterCount {
        /// Number of diameters.
        diameters: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// A tetrahedron refers to a node that does not exist.
    #[error(
        "tetrahedron {tet} refers to node {node}, but there are only {nodes} nodes. Fix: check \
         the tetrahedra against the node list"
    )]
    NodeIndex {
        /// Tetrahedron index.
        tet: usize,
        /// Node index found.
        node: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// A node has a non-finite coordinate.
    #[error("node {node} has a non-finite coordinate ({x}, {y}, {z}). Fix: correct the node")]
    NonFiniteNode {
        /// Node index.
        node: usize,
        /// x, mm.
        x: f64,
        /// y, mm.
        y: f64,
        /// z, mm.
        z: f64,
    },
    /// A diameter is negative or not finite.
    #[error(
        "node {node} has particle diameter {diameter} mm. Fix: diameters must be >= 0 mm (0 for \
         surface nodes)"
    )]
    BadDiameter {
        /// Node index.
        node: usize,
        /// Diameter, mm.
        diameter: f64,
    },
    /// d0 (smallest simulated aggregate diameter) is not positive and finite.
    #[error("d0 = {d0} mm is not a positive diameter. Fix: give d0 > 0 mm")]
    BadD0 {
        /// The value given, mm.
        d0: f64,
    },
    /// No diameter is nonzero, so d0 cannot be inferred.
    #[error(
        "cannot infer d0: none of the {nodes} particle diameters is nonzero. Fix: give d0 \
         explicitly (TessellationOptions::new)"
    )]
    NoAggregate {
        /// Number of nodes.
        nodes: usize,
    },
    /// Two nodes of a tetrahedron coincide.
    #[error(
        "tetrahedron {tet} is degenerate: nodes {a} and {b} coincide (distance {distance:e} mm). \
         Fix: remove duplicate nodes before the tetrahedralization"
    )]
    CoincidentNodes {
        /// Tetrahedron index.
        tet: usize,
        /// First node.
        a: usize,
        /// Second node.
        b: usize,
        /// Their distance, mm.
        distance: f64,
    },
    /// A tetrahedron has (numerically) zero volume.
    #[error(
        "tetrahedron {tet} (nodes {nodes:?}) is degenerate: volume {volume:e} mm^3 is \
         {ratio:e} of the cube of its mean edge length. Fix: remove flat (sliver) tetrahedra"
    )]
    ZeroVolume {
        /// Tetrahedron index.
        tet: usize,
        /// Its nodes.
        nodes: [usize; 4],
        /// Unsigned volume, mm^3.
        volume: f64,
        /// 6 V / L_mean^3.
        ratio: f64,
    },
    /// The construction produced a non-finite facet.
    #[error(
        "tetrahedron {tet} (nodes {nodes:?}) gives a non-finite facet. Fix: check the particle \
         diameters of its nodes against its edge lengths"
    )]
    NonFiniteFacet {
        /// Tetrahedron index.
        tet: usize,
        /// Its nodes.
        nodes: [usize; 4],
    },
    /// Different number of frames and facets.
    #[error("{frames} tangential frames given for {facets} facets. Fix: give one frame per facet")]
    FrameCount {
        /// Number of frames.
        frames: usize,
        /// Number of facets.
        facets: usize,
    },
    /// A given frame is not orthonormal with the facet normal or not right-handed.
    #[error(
        "tangential frame of facet {facet} is not usable: {what} = {value:e} (tolerance \
         {tolerance:e}). Fix: give unit m, l orthogonal to each other and to n, with l = n x m"
    )]
    BadFrame {
        /// Facet index.
        facet: usize,
        /// Which check failed.
        what: &'static str,
        /// The value found.
        value: f64,
        /// Tolerance.
        tolerance: f64,
    },
}

/// Options of the tessellation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TessellationOptions {
    /// d0, the smallest simulated aggregate diameter, mm.
    pub d0: f64,
    /// Fictitious diameter of a surface node (diameter 0) as a multiple of d0; 1.1 in the
    /// Workbench (formulation.md §1.4).
    pub surface_diameter_factor: f64,
}

impl TessellationOptions {
    /// Options with the given d0 (mm) and the Workbench surface factor 1.1.
    pub fn new(d0: f64) -> Result<Self, TessellationError> {
        if !(d0.is_finite() && d0 > 0.0) {
            return Err(TessellationError::BadD0 { d0 });
        }
        Ok(Self {
            d0,
            surface_diameter_factor: SURFACE_DIAMETER_FACTOR,
        })
    }

    /// Options with d0 inferred by [`infer_d0`] from the particle diameters.
    pub fn from_diameters(diameters: &[f64]) -> Result<Self, TessellationError> {
        let d0 = infer_d0(diameters).ok_or(TessellationError::NoAggregate {
            nodes: diameters.len(),
        })?;
        Self::new(d0)
    }

    /// Diameter used in the construction for a node of particle diameter `d` (mm): `d`, or
    /// `surface_diameter_factor * d0` for a surface node (d = 0).
    #[inline]
    pub fn effective_diameter(&self, d: f64) -> f64 {
        if d > 0.0 {
            d
        } else {
            self.surface_diameter_factor * self.d0
        }
    }
}

/// d0 inferred as the smallest nonzero (positive, finite) particle diameter, mm; `None` if
/// there is none. Exact for a Workbench mesh whose smallest particle is close to d0 (e.g. the
/// 6-12 mm benchmark meshes give about 6.000 mm).
pub fn infer_d0(diameters: &[f64]) -> Option<f64> {
    diameters
        .iter()
        .copied()
        .filter(|d| d.is_finite() && *d > 0.0)
        .fold(None, |acc: Option<f64>, d| {
            Some(acc.map_or(d, |a| a.min(d)))
        })
}

/// A tangential frame (m, l) of a facet, to be used with [`apply_frames`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentialFrame {
    /// First tangential unit vector.
    pub m: Vector3<f64>,
    /// Second tangential unit vector.
    pub l: Vector3<f64>,
}

/// The default tangential frame of a unit normal `n`: m is the coordinate axis least aligned
/// with n (smallest |n_k|, the lowest k on ties) with its n-component removed and normalized,
/// l = n x m. Deterministic and well conditioned (|e_k - n_k n| >= sqrt(2/3)).
#[inline]
pub fn default_tangential_frame(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let a = n.map(f64::abs);
    let k = if a.x <= a.y && a.x <= a.z {
        0
    } else if a.y <= a.z {
        1
    } else {
        2
    };
    let mut m = -n[k] * n;
    m[k] += 1.0;
    let m = m / m.norm();
    (m, n.cross(&m))
}

/// Replaces the tangential frames of `facets` by `frames` (e.g. m = q, l = s of a Workbench
/// `-data-facets.dat`, so that M and L components compare with codes that used that file).
///
/// Each frame must be unit, orthogonal to the facet normal and to each other within
/// `tolerance`, and right-handed (l . (n x m) > 0). It is then cleaned to exact orthonormality:
/// m <- normalized (m - (m.n) n), l <- n x m.
pub fn apply_frames(
    facets: &mut [Facet],
    frames: &[TangentialFrame],
    tolerance: f64,
) -> Result<(), TessellationError> {
    if frames.len() != facets.len() {
        return Err(TessellationError::FrameCount {
            frames: frames.len(),
            facets: facets.len(),
        });
    }
    for (k, (facet, frame)) in facets.iter_mut().zip(frames).enumerate() {
        let n = facet.n;
        let checks = [
            ("|m| - 1", frame.m.norm() - 1.0),
            ("|l| - 1", frame.l.norm() - 1.0),
            ("m . n", frame.m.dot(&n)),
            ("l . n", frame.l.dot(&n)),
            ("m . l", frame.m.dot(&frame.l)),
            ("l . (n x m) - 1", frame.l.dot(&n.cross(&frame.m)) - 1.0),
        ];
        for (what, value) in checks {
            if value.is_nan() || value.abs() > tolerance {
                return Err(TessellationError::BadFrame {
                    facet: k,
                    what,
                    value,
                    tolerance,
                });
            }
        }
        let m = frame.m - frame.m.dot(&n) * n;
        let m = m / m.norm();
        facet.m = m;
        facet.l = n.cross(&m);
    }
    Ok(())
}

/// Signed volume of the tetrahedron (a, b, c, d), mm^3: det[b-a, c-a, d-a] / 6.
#[inline]
pub fn signed_tet_volume(
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
) -> f64 {
    (b - a).dot(&(c - a).cross(&(d - a))) / 6.0
}

/// Quality measure of the tetrahedron (a, b, c, d) against the MEAN edge length:
/// 6 |V| / L_mean^3 (dimensionless; 0.707 for a regular tetrahedron, 0 for a flat one), V from
/// [`signed_tet_volume`]. The Delaunay sliver filter uses it (formulation.md §1.4,
/// [`crate::delaunay::DEFAULT_SLIVER_RATIO`]). Not the same number as
/// [`volume_to_longest_edge_ratio`], which divides by the longest edge.
#[inline]
pub fn volume_to_mean_edge_ratio(
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
) -> f64 {
    let v6 = 6.0 * signed_tet_volume(a, b, c, d).abs();
    let l = ((b - a).norm()
        + (c - a).norm()
        + (d - a).norm()
        + (c - b).norm()
        + (d - b).norm()
        + (d - c).norm())
        / 6.0;
    v6 / (l * l * l)
}

/// Quality measure of the tetrahedron (a, b, c, d) against the LONGEST edge:
/// 6 |V| / L_max^3 (dimensionless; 0.707 for a regular tetrahedron, 0 for a flat one), V from
/// [`signed_tet_volume`]. The FE end-zone tetrahedron (`ldpmf_assembly::fe::Tet4`) rejects
/// elements below its threshold with it. Not the same number as
/// [`volume_to_mean_edge_ratio`] (always <= it).
#[inline]
pub fn volume_to_longest_edge_ratio(
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
    d: &Point3<f64>,
) -> f64 {
    let x = [a, b, c, d];
    let mut longest: f64 = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            longest = longest.max((x[j] - x[i]).norm());
        }
    }
    6.0 * signed_tet_volume(a, b, c, d).abs() / longest.powi(3)
}

/// Point pulled from `from` towards `x` by half of the distance between `from` and the sphere
/// of radius `r` about `x`: from + u (|x - from| - r)/2, u = (x - from)/|x - from|.
#[inline]
fn halfway_to_sphere(from: &Point3<f64>, x: &Point3<f64>, r: f64) -> Point3<f64> {
    let d = x - from;
    let dist = d.norm();
    from + d * ((dist - r) / (2.0 * dist))
}

/// Edges 01 02 03 12 13 23 of a tet (local nodes).
const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// Index into [`EDGES`] of the edge (a, b), a < b.
#[inline]
fn edge_index(a: usize, b: usize) -> usize {
    match (a, b) {
        (0, 1) => 0,
        (0, 2) => 1,
        (0, 3) => 2,
        (1, 2) => 3,
        (1, 3) => 4,
        _ => 5,
    }
}

/// Checks that the tetrahedron `tet` (global `nodes`, positions `x`, mm) has no coincident
/// nodes and a volume above [`DEGENERATE_VOLUME_RATIO`] L_mean^3 / 6.
#[inline]
pub fn check_tet(
    tet: usize,
    nodes: [usize; 4],
    x: &[Point3<f64>; 4],
) -> Result<(), TessellationError> {
    let mut length = [0.0; 6];
    for (k, &(a, b)) in EDGES.iter().enumerate() {
        length[k] = (x[b] - x[a]).norm();
    }
    let mean_length = length.iter().sum::<f64>() / 6.0;
    for (k, &(a, b)) in EDGES.iter().enumerate() {
        if length[k].is_nan() || length[k] <= 1e-12 * mean_length {
            return Err(TessellationError::CoincidentNodes {
                tet,
                a: nodes[a],
                b: nodes[b],
                distance: length[k],
            });
        }
    }
    let volume = signed_tet_volume(&x[0], &x[1], &x[2], &x[3]).abs();
    let ratio = 6.0 * volume / (mean_length * mean_length * mean_length);
    if ratio.is_nan() || ratio <= DEGENERATE_VOLUME_RATIO {
        return Err(TessellationError::ZeroVolume {
            tet,
            nodes,
            volume,
            ratio,
        });
    }
    Ok(())
}

/// The 12 facets of one tetrahedron with node positions `x` (mm) and construction radii `r`
/// (mm, half the effective diameters), formulation.md §1.5, with the default tangential
/// frame. `tet` and `nodes` are stored in the facets. Checks for coincident nodes and zero
/// volume ([`check_tet`]).
pub fn tessellate_tet(
    tet: usize,
    nodes: [usize; 4],
    x: &[Point3<f64>; 4],
    r: &[f64; 4],
) -> Result<[Facet; 12], TessellationError> {
    check_tet(tet, nodes, x)?;
    let facets = facets_of_tet(tet, nodes, x, r);
    if facets.iter().all(facet_is_finite) {
        Ok(facets)
    } else {
        Err(TessellationError::NonFiniteFacet { tet, nodes })
    }
}

/// The construction of [`tessellate_tet`] without the checks (the tet must be
/// non-degenerate). Inlined into the collecting loop so that the 12 facets are built in
/// place rather than copied (the tessellation is memory-bound).
#[inline(always)]
fn facets_of_tet(tet: usize, nodes: [usize; 4], x: &[Point3<f64>; 4], r: &[f64; 4]) -> [Facet; 12] {
    let mut length = [0.0; 6];
    let mut dir = [Vector3::zeros(); 6];
    let mut e = [Point3::origin(); 6];
    for (k, &(a, b)) in EDGES.iter().enumerate() {
        let d = x[b] - x[a];
        let l = d.norm();
        length[k] = l;
        dir[k] = d / l;
        // E lies at r_a + g from x_a with the gap g = (l - r_a - r_b)/2.
        e[k] = x[a] + dir[k] * (0.5 * (l + r[a] - r[b]));
    }
    // Face points F_k (face opposite node k) and the tet point T.
    let mut f = [Point3::origin(); 4];
    let mut t = Vector3::zeros();
    for k in 0..4 {
        // The face's vertices (ascending) and, for each, the edge opposite it in the face.
        let (face, opposite) = match k {
            0 => ([1, 2, 3], [5, 4, 3]),
            1 => ([0, 2, 3], [5, 2, 1]),
            2 => ([0, 1, 3], [4, 2, 0]),
            _ => ([0, 1, 2], [3, 1, 0]),
        };
        let mut sum = Vector3::zeros();
        for v in 0..3 {
            let a = face[v];
            sum += halfway_to_sphere(&e[opposite[v]], &x[a], r[a]).coords;
        }
        f[k] = Point3::from(sum / 3.0);
        t += halfway_to_sphere(&f[k], &x[k], r[k]).coords;
    }
    let t = Point3::from(t / 4.0);

    std::array::from_fn(|k| {
        let (a, b) = (FACET_NODE_I[k], FACET_NODE_J[k]);
        let edge = edge_index(a, b);
        let vf = f[FACET_FACE[k]];
        let ve = e[edge];
        let n = dir[edge];
        let ft = vf - t;
        let et = ve - t;
        let cross = ft.cross(&et);
        // Sub-tets (x_a, T, F, E) and (x_b, T, F, E): det[T - x, F - T, E - T] / 6.
        let sub_volume = ((t - x[a]).dot(&cross).abs() + (t - x[b]).dot(&cross).abs()) / 6.0;
        let (m, l) = default_tangential_frame(&n);
        Facet {
            tet,
            i: nodes[a],
            j: nodes[b],
            vertices: [t, vf, ve],
            area: 0.5 * cross.norm(),
            projected_area: 0.5 * cross.dot(&n).abs(),
            centroid: Point3::from((t.coords + vf.coords + ve.coords) / 3.0),
            n,
            m,
            l,
            length: length[edge],
            sub_volume,
        }
    })
}

/// Checks the inputs of [`tessellate`]: one finite diameter >= 0 per node, finite nodes, tet
/// indices in range.
fn check_inputs(
    nodes: &[Point3<f64>],
    diameters: &[f64],
    tets: &[[usize; 4]],
) -> Result<(), TessellationError> {
    if diameters.len() != nodes.len() {
        return Err(TessellationError::DiameterCount {
            diameters: diameters.len(),
            nodes: nodes.len(),
        });
    }
    for (node, (p, &d)) in nodes.iter().zip(diameters).enumerate() {
        if !p.coords.iter().all(|c| c.is_finite()) {
            return Err(TessellationError::NonFiniteNode {
                node,
                x: p.x,
                y: p.y,
                z: p.z,
            });
        }
        if !(d.is_finite() && d >= 0.0) {
            return Err(TessellationError::BadDiameter { node, diameter: d });
        }
    }
    for (tet, t) in tets.iter().enumerate() {
        if let Some(&node) = t.iter().find(|&&n| n >= nodes.len()) {
            return Err(TessellationError::NodeIndex {
                tet,
                node,
                nodes: nodes.len(),
            });
        }
    }
    Ok(())
}

/// The 12-facet tessellation of all tetrahedra (formulation.md §1.5): facets `12 t .. 12 t + 12`
/// belong to tetrahedron `t`, in the Workbench order. `diameters` are the particle diameters
/// per node, mm (0 for surface nodes, which get `options.effective_diameter(0)`).
///
/// Runs in parallel over tetrahedra (rayon); the result does not depend on the number of
/// threads, and on invalid input the error names the lowest-numbered bad tetrahedron.
pub fn tessellate(
    nodes: &[Point3<f64>],
    diameters: &[f64],
    tets: &[[usize; 4]],
    options: &TessellationOptions,
) -> Result<Vec<Facet>, TessellationError> {
    check_inputs(nodes, diameters, tets)?;
    let positions = |t: &[usize; 4]| [nodes[t[0]], nodes[t[1]], nodes[t[2]], nodes[t[3]]];
    let radii = |t: &[usize; 4]| {
        [
            0.5 * options.effective_diameter(diameters[t[0]]),
            0.5 * options.effective_diameter(diameters[t[1]]),
            0.5 * options.effective_diameter(diameters[t[2]]),
            0.5 * options.effective_diameter(diameters[t[3]]),
        ]
    };
    // One pass: each tet is checked and built while its data is in cache; the lowest bad tet
    // index is kept with an atomic minimum (independent of the scheduling) and its error is
    // recomputed at the end.
    let first_bad = AtomicUsize::new(usize::MAX);
    let mut per_tet: Vec<[Facet; 12]> = Vec::new();
    tets.par_iter()
        .enumerate()
        .with_min_len(256)
        .map(|(k, t)| {
            let x = positions(t);
            if check_tet(k, *t, &x).is_err() {
                first_bad.fetch_min(k, Ordering::Relaxed);
                return [ZERO_FACET; 12];
            }
            let facets = facets_of_tet(k, *t, &x, &radii(t));
            if !facets.iter().all(facet_is_finite) {
                first_bad.fetch_min(k, Ordering::Relaxed);
            }
            facets
        })
        .collect_into_vec(&mut per_tet);
    let bad = first_bad.into_inner();
    if bad != usize::MAX {
        let t = &tets[bad];
        return match tessellate_tet(bad, *t, &positions(t), &radii(t)) {
            Err(e) => Err(e),
            Ok(_) => Err(TessellationError::NonFiniteFacet {
                tet: bad,
                nodes: *t,
            }),
        };
    }
    Ok(per_tet.into_flattened())
}

/// A facet with every field zero (placeholder for a degenerate tet before its error is
/// reported).
const ZERO_FACET: Facet = Facet {
    tet: 0,
    i: 0,
    j: 0,
    vertices: [Point3::new(0.0, 0.0, 0.0); 3],
    area: 0.0,
    projected_area: 0.0,
    centroid: Point3::new(0.0, 0.0, 0.0),
    n: Vector3::new(0.0, 0.0, 0.0),
    m: Vector3::new(0.0, 0.0, 0.0),
    l: Vector3::new(0.0, 0.0, 0.0),
    length: 0.0,
    sub_volume: 0.0,
};

/// Are all fields of the facet finite?
#[inline]
fn facet_is_finite(f: &Facet) -> bool {
    (f.area + f.projected_area + f.sub_volume + f.centroid.coords.sum() + f.m.sum() + f.l.sum())
        .is_finite()
}

/// Unsigned volume of every tetrahedron, mm^3 (error if a tet refers to a missing node).
pub fn tet_volumes(
    nodes: &[Point3<f64>],
    tets: &[[usize; 4]],
) -> Result<Vec<f64>, TessellationError> {
    tets.iter()
        .enumerate()
        .map(|(tet, t)| {
            let p = |k: usize| {
                nodes.get(t[k]).ok_or(TessellationError::NodeIndex {
                    tet,
                    node: t[k],
                    nodes: nodes.len(),
                })
            };
            Ok(signed_tet_volume(p(0)?, p(1)?, p(2)?, p(3)?).abs())
        })
        .collect()
}

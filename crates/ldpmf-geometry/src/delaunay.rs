//! Delaunay tetrahedralization of particle centres and surface nodes (formulation.md §1.4),
//! behind the [`Tetrahedralizer`] trait, and the lattice of a specimen: the Delaunay
//! tetrahedra minus the flat slivers and minus those outside a non-convex specimen.
//!
//! The default [`ExactDelaunay`] is pure Rust: the `axiolid-tetrahedralize` crate (MPL-2.0,
//! used unmodified as a dependency), an incremental Bowyer-Watson triangulation whose
//! orientation and in-sphere decisions are exact signs, with ties (co-spherical points such as
//! a cubic lattice, coplanar hull points) broken by a symbolic perturbation that depends only on
//! the coordinates. Degenerate input therefore cannot crash it; the perturbation may produce
//! tetrahedra of exactly zero volume on coplanar groups (a face of a prism), which
//! [`specimen_lattice`] removes.

use nalgebra::Point3;

use crate::specimen::Specimen;
use crate::tessellation::volume_to_mean_edge_ratio;

/// Errors of the tetrahedralization.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DelaunayError {
    /// A point has a NaN or infinite coordinate.
    #[error("node {index} has a non-finite coordinate; check the specimen dimensions")]
    NonFinite {
        /// Node index.
        index: usize,
    },
    /// A coordinate is outside the range the exact predicates can decide (|x| in
    /// [2^-100, 2^100] or 0).
    #[error(
        "node {index} has a coordinate outside the range 2^-100 .. 2^100 mm the exact \
         predicates can decide; use millimetres and a specimen near the origin"
    )]
    OutOfRange {
        /// Node index.
        index: usize,
    },
    /// The points do not span three dimensions.
    #[error(
        "the {points} nodes span {dimension:?} dimension(s), a tetrahedralization needs 3; \
         check the specimen dimensions"
    )]
    NotFullDimensional {
        /// Number of points.
        points: usize,
        /// Affine dimension found (None: no points).
        dimension: Option<usize>,
    },
    /// Two points coincide.
    #[error("nodes {first} and {second} coincide; duplicate nodes cannot both be lattice nodes")]
    Duplicate {
        /// The earlier node.
        first: usize,
        /// The later node with the same coordinates.
        second: usize,
    },
    /// The sliver threshold is not usable.
    #[error(
        "sliver ratio {value} is invalid: give a ratio 6 V / L_mean^3 in [1e-12, 1e-3) below \
         which tetrahedra count as flat (default 1e-10)"
    )]
    SliverRatio {
        /// The value given.
        value: f64,
    },
}

/// A Delaunay tetrahedralization algorithm.
pub trait Tetrahedralizer: Send + Sync + std::fmt::Debug {
    /// Short name for summaries ("axiolid-tetrahedralize 0.1 (exact, SoS)", …).
    fn name(&self) -> String;
    /// The Delaunay tetrahedra of `points` (mm) as indices into `points`, each positively
    /// oriented: (b - a) . ((c - a) x (d - a)) >= 0. Must not fail on co-spherical or coplanar
    /// subsets; may return tetrahedra of zero volume there.
    fn tetrahedralize(&self, points: &[Point3<f64>]) -> Result<Vec<[usize; 4]>, DelaunayError>;
}

/// The default tetrahedralizer: exact predicates with symbolic perturbation
/// (`axiolid-tetrahedralize`, see the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExactDelaunay;

impl Tetrahedralizer for ExactDelaunay {
    fn name(&self) -> String {
        "axiolid-tetrahedralize 0.1 (exact predicates, symbolic perturbation)".into()
    }

    fn tetrahedralize(&self, points: &[Point3<f64>]) -> Result<Vec<[usize; 4]>, DelaunayError> {
        use axiolid_tetrahedralize::{Delaunay3, Delaunay3Error};
        let input: Vec<axiolid_core::Point3> = points
            .iter()
            .map(|p| axiolid_core::Point3::new(p.x, p.y, p.z))
            .collect();
        let triangulation = Delaunay3::from_points(&input).map_err(|e| match e {
            Delaunay3Error::NonFinite { index } => DelaunayError::NonFinite { index },
            Delaunay3Error::OutOfRange { index } => DelaunayError::OutOfRange { index },
            Delaunay3Error::NotFullDimensional { dimension } => DelaunayError::NotFullDimensional {
                points: points.len(),
                dimension,
            },
            // The enum is non-exhaustive; a future refusal is reported as not decidable.
            _ => DelaunayError::OutOfRange { index: 0 },
        })?;
        for index in 0..points.len() {
            let first = triangulation.vertex_of(index);
            if first != index {
                return Err(DelaunayError::Duplicate {
                    first,
                    second: index,
                });
            }
        }
        Ok(triangulation.tetrahedra().tetrahedra)
    }
}

/// The lattice of a specimen: the kept tetrahedra and what was removed.
#[derive(Debug, Clone, PartialEq)]
pub struct Lattice {
    /// Tetrahedra (node indices), positively oriented, lowest node first, sorted.
    pub tetrahedra: Vec<[usize; 4]>,
    /// Tetrahedra of the Delaunay triangulation before removal.
    pub delaunay_tetrahedra: usize,
    /// Removed because 6 V / L_mean^3 <= the sliver ratio (flat).
    pub removed_slivers: usize,
    /// Removed because the centroid lies outside the specimen (notch).
    pub removed_outside: usize,
}

/// Default sliver ratio: a tetrahedron with 6 V / L_mean^3 ([`volume_to_mean_edge_ratio`]) at
/// or below it counts as flat (a
/// regular tetrahedron has 0.707; the symbolic perturbation's flat tetrahedra have ~1e-16).
pub const DEFAULT_SLIVER_RATIO: f64 = 1e-10;

/// Puts a positively oriented tetrahedron into canonical form: lowest node first, then the
/// others in increasing order with the last two swapped if needed to keep the orientation.
#[inline]
fn canonical(t: [usize; 4]) -> [usize; 4] {
    let mut s = t;
    // Sort with a count of transpositions (the parity of the permutation).
    let mut swaps = 0;
    for i in 0..4 {
        for j in 0..3 - i {
            if s[j] > s[j + 1] {
                s.swap(j, j + 1);
                swaps += 1;
            }
        }
    }
    if swaps % 2 == 1 {
        s.swap(2, 3);
    }
    s
}

/// Tetrahedralizes `points` (mm) with `tetrahedralizer` and keeps the tetrahedra of the
/// specimen: flat ones (6 V / L_mean^3 <= `sliver_ratio`) and those whose centroid lies
/// outside `specimen` (a notch) are removed (formulation.md §1.4). The kept tetrahedra are in
/// canonical form (see [`Lattice::tetrahedra`]) and sorted, so the result does not depend on
/// the algorithm's internal order.
pub fn specimen_lattice(
    points: &[Point3<f64>],
    specimen: &dyn Specimen,
    tetrahedralizer: &dyn Tetrahedralizer,
    sliver_ratio: f64,
) -> Result<Lattice, DelaunayError> {
    if !(sliver_ratio.is_finite() && (1e-12..1e-3).contains(&sliver_ratio)) {
        return Err(DelaunayError::SliverRatio {
            value: sliver_ratio,
        });
    }
    let all = tetrahedralizer.tetrahedralize(points)?;
    let delaunay_tetrahedra = all.len();
    let mut removed_slivers = 0;
    let mut removed_outside = 0;
    let mut tetrahedra = Vec::with_capacity(all.len());
    for t in all {
        let [a, b, c, d] = t.map(|k| points[k]);
        if volume_to_mean_edge_ratio(&a, &b, &c, &d) <= sliver_ratio {
            removed_slivers += 1;
            continue;
        }
        let centroid = Point3::from((a.coords + b.coords + c.coords + d.coords) * 0.25);
        if !specimen.contains(&centroid) {
            removed_outside += 1;
            continue;
        }
        tetrahedra.push(canonical(t));
    }
    tetrahedra.sort_unstable();
    Ok(Lattice {
        tetrahedra,
        delaunay_tetrahedra,
        removed_slivers,
        removed_outside,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_keeps_orientation() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ];
        let vol = |t: [usize; 4]| {
            (p[t[1]] - p[t[0]]).dot(&(p[t[2]] - p[t[0]]).cross(&(p[t[3]] - p[t[0]])))
        };
        // All even permutations of the positive (0,1,2,3).
        for t in [
            [0, 1, 2, 3],
            [1, 0, 3, 2],
            [2, 3, 0, 1],
            [3, 2, 1, 0],
            [1, 2, 0, 3],
            [2, 0, 1, 3],
        ] {
            assert!(vol(t) > 0.0);
            let c = canonical(t);
            assert_eq!(c[0], 0);
            assert!(vol(c) > 0.0, "{t:?} -> {c:?}");
        }
    }
}

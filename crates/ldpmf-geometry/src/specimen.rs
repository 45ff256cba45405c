//! Specimen shapes behind one trait: the volume particles and fibers are placed in.
//!
//! Coordinates in mm. Implementations (prism, notched prism, cylinder / round panel, …) live
//! in this module, one type per shape.

use nalgebra::Point3;

/// Axis-aligned bounding box, mm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3<f64>,
    /// Upper corner.
    pub max: Point3<f64>,
}

/// A point on the specimen surface, with the kind of place it sits on (surface nodes are laid
/// on corners and edges first so that the boundary is represented; formulation.md §1.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Position, mm.
    pub position: Point3<f64>,
    /// Corner, edge or face.
    pub kind: SurfaceKind,
}

/// Where on the boundary a surface point sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SurfaceKind {
    /// A vertex of the boundary.
    Corner,
    /// On an edge (intersection of two faces), not a corner.
    Edge,
    /// In the interior of a face.
    Face,
}

/// The shape of a specimen (or of the sub-region of it that is modelled with particles).
///
/// All lengths in mm. `signed_distance` is positive inside, zero on the surface, negative
/// outside; its magnitude is the Euclidean distance to the surface (exact or a lower bound
/// that is exact near the surface, as documented by the implementation).
pub trait Specimen: Send + Sync + std::fmt::Debug {
    /// Short human-readable name ("prism 150x150x550", …).
    fn name(&self) -> String;
    /// Is `p` inside (or on the surface of) the specimen?
    fn contains(&self, p: &Point3<f64>) -> bool {
        self.signed_distance(p) >= 0.0
    }
    /// Signed distance to the surface: > 0 inside, < 0 outside, mm.
    fn signed_distance(&self, p: &Point3<f64>) -> f64;
    /// Bounding box.
    fn bounds(&self) -> Aabb;
    /// Volume, mm^3.
    fn volume(&self) -> f64;
    /// Points covering the surface at about `spacing` mm: corners, edges, then faces.
    fn surface_points(&self, spacing: f64) -> Vec<SurfacePoint>;
}

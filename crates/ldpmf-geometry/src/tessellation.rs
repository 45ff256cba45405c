//! The 12-facet tessellation of a tetrahedron (formulation.md §1.5, Workbench rules).

use nalgebra::{Point3, Vector3};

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

//! # ldpmf-geometry
//!
//! From a mix design and a specimen to a meso-structure: particle sizes, packing, surface
//! nodes, Delaunay tetrahedralization, the 12-facet tessellation of every tetrahedron, cell
//! masses and inertias, fibers and their facet crossings; readers for the Chrono/FreeCAD
//! Workbench mesh files; VTU output for ParaView. Units: mm, tonne.

#![warn(missing_docs)]

pub mod cell;
pub mod crossing;
pub mod delaunay;
pub mod fiber;
pub mod mesostructure;
pub mod mix;
pub mod packing;
pub mod specimen;
pub mod surface;
pub mod tessellation;
pub mod vtk;
pub mod workbench;

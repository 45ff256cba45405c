//! # LDPM facet law of the concrete matrix
//!
//! Implements formulation.md §3 (Cusatis et al. 2011, "Lattice Discrete Particle Model
//! (LDPM) for failure behavior of concrete. I", Cem. Concr. Compos. 33; as coded in the Abaqus
//! VUEL of the Cusatis group): tension/shear fracture with exponential softening, pore
//! collapse and compaction in compression, internal friction.
//!
//! Usage: build [`MatrixParams`] once (e.g. [`MatrixParams::from_ron_file`]), one
//! [`FacetConstants`] per facet (it depends on the edge length), start each facet from
//! `FacetState::default()`, and call [`update`] with the facet's strain increment and its
//! tetrahedron's volumetric strain every step:
//!
//! ```
//! use ldpmf_constitutive::matrix::{FacetConstants, FacetState, FacetStrain, MatrixParams, update};
//! let params = MatrixParams::from_ron_str(include_str!("../../../../data/materials/single_tet.ron"))?;
//! let c = FacetConstants::new(&params, 1.0); // edge length 1 mm
//! let mut state = FacetState::default();
//! for _ in 0..100 {
//!     let up = update(&params, &c, &state, FacetStrain::new(2e-6, 0.0, 0.0), 0.0);
//!     state = up.state;
//! }
//! assert!(state.stress.n <= params.sigma_t); // tensile boundary
//! # Ok::<(), ldpmf_constitutive::matrix::MatrixParamsError>(())
//! ```
//!
//! Units: strains dimensionless, stresses MPa, lengths mm, energies per unit facet volume MPa.

mod constants;
mod error;
mod law;
mod params;
mod state;

pub use constants::{FacetConstants, LENGTH_GUARD};
pub use error::MatrixParamsError;
pub use law::{
    ELASTIC_LINE_TOLERANCE, EPS_N_ZERO, ElasticLimit, compressive_boundary, elastic_line_update,
    elastic_line_update_within, friction_boundary, on_elastic_line, tensile_strength_at, update,
};
pub use params::{DEFAULT_H_C1_RATIO, DEFAULT_KAPPA_C3, MatrixParams};
pub use state::{FacetState, FacetStrain, FacetStress, FacetUpdate};

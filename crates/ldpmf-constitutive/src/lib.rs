//! # ldpmf-constitutive
//!
//! The constitutive laws of LDPM-F, free of any geometry or assembly type:
//!
//! * [`matrix`]: the LDPM facet law of the concrete matrix (Cusatis et al. 2011, as in the
//!   Abaqus VUEL of 2019): tension/shear softening, compression with pore collapse, friction.
//! * [`fiber`]: the fiber–matrix law of LDPM-F (Lin, Kanda & Li 1999; Yang et al. 2008; Jin et
//!   al. 2016 §2): single-side debonding and pullout, two-way pullout of a crossing fiber with
//!   spalling, snubbing and rupture.
//! * [`bridging`]: the facet's total traction, matrix plus fibers (parallel coupling).
//!
//! Every vector here is given in the facet's local frame (N, M, L): the normal `n` along the
//! edge joining the two particles, and two tangential directions `m`, `l`. Units: mm, N, MPa.
//!
//! This crate is linked by downstream crates: it depends on no other crate of the workspace.

#![warn(missing_docs)]

pub mod bridging;
pub mod fiber;
pub mod frame;
pub mod matrix;

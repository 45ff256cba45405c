//! ldpmf-geometry

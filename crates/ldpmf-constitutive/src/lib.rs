//! ldpmf-constitutive

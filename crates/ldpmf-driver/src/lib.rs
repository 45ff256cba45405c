//! ldpmf-driver

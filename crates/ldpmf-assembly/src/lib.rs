//! ldpmf-assembly

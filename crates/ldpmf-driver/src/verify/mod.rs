//! Verification replays against reference data (shared by `cargo xtask verify` and tests).

pub mod crosscode;
pub mod pullout;
pub mod single_tet;
pub mod tessellation;

//! `cargo xtask` verify_single_tet (placeholder during development).

use std::path::PathBuf;

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the cross-code benchmark data.
    #[arg(long, default_value = "../shared/benchmarks/ldpm-crosscode")]
    pub data: PathBuf,
}

/// Runs it.
pub fn run(_args: Args) -> crate::XResult {
    Err("verify_single_tet: not implemented yet".into())
}

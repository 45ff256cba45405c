//! `ldpmf generate` (placeholder during development).

/// Arguments of `ldpmf generate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `ldpmf generate`.
pub fn run(_args: Args) -> crate::CliResult {
    Err("ldpmf generate: not implemented yet".into())
}

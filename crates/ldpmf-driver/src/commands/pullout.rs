//! `ldpmf pullout` (placeholder during development).

/// Arguments of `ldpmf pullout`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `ldpmf pullout`.
pub fn run(_args: Args) -> crate::CliResult {
    Err("ldpmf pullout: not implemented yet".into())
}

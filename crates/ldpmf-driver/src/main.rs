//! The `ldpmf` command.

use clap::{Parser, Subcommand};
use ldpmf_driver::commands;

/// ldpmf: Lattice Discrete Particle Model with fibers (LDPM-F) for fiber-reinforced concrete.
#[derive(Debug, Parser)]
#[command(name = "ldpmf", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Build a meso-structure (particles, facets, fibers, crossings) from a scenario file.
    Generate(commands::generate::Args),
    /// Single-fiber two-way pullout test: CSV and plot of the bridging force against opening.
    Pullout(commands::pullout::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Generate(a) => commands::generate::run(a),
        Command::Pullout(a) => commands::pullout::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

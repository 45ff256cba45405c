//! `cargo xtask …`: verification runs against reference data and whole-run benchmarks.
//!
//! Every verification writes its table to `target/verify/` and exits non-zero when a value is
//! over its tolerance.

use clap::{Parser, Subcommand};

mod bench_beams;
mod bench_geometry;
mod bench_panels;
mod bench_report;
mod verify_crosscode;
mod verify_pullout;
mod verify_single_tet;
mod verify_tessellation;

/// Result of an xtask command.
pub type XResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

#[derive(Debug, Parser)]
#[command(name = "cargo xtask")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Verification runs against the references (cross-code benchmark, the paper).
    Verify {
        #[command(subcommand)]
        what: Verify,
    },
    /// Timing of meso-structure generation (EN 14651 beam, round panels).
    BenchGeometry(bench_geometry::Args),
    /// The paper's EN 14651 campaign (5 mixes x 7 seeds; Tables 5-7, Fig. 6) into
    /// docs/validation/paper-beams.md (`--quick`: 2 seeds, short CMOD, target/bench-quick/).
    BenchBeams(bench_beams::Args),
    /// The paper's round panels (3 seeds each; ASTM C1550, radial cracks, load drops) into
    /// docs/validation/paper-panels.md (`--quick`: 2 seeds, short deflection).
    BenchPanels(bench_panels::Args),
}

#[derive(Debug, Subcommand)]
enum Verify {
    /// The 14 single-tetrahedron cases against the Abaqus VUEL, OAS and Chrono.
    SingleTet(verify_single_tet::Args),
    /// Our tessellation against the Workbench facet files; cell volumes of specimen meshes.
    Tessellation(verify_tessellation::Args),
    /// Single-fiber pullout figures of the paper (Fig. 9 and text).
    Pullout(verify_pullout::Args),
    /// Specimen tests of the LDPM cross-code benchmark against every peer.
    Crosscode(verify_crosscode::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Verify { what } => match what {
            Verify::SingleTet(a) => verify_single_tet::run(a),
            Verify::Tessellation(a) => verify_tessellation::run(a),
            Verify::Pullout(a) => verify_pullout::run(a),
            Verify::Crosscode(a) => verify_crosscode::run(a),
        },
        Command::BenchGeometry(a) => bench_geometry::run(a),
        Command::BenchBeams(a) => bench_beams::run(a),
        Command::BenchPanels(a) => bench_panels::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

//! `cargo xtask verify tessellation`: our 12-facet tessellation against the Workbench facet
//! files of the two single-tet geometries, node mass matrices against the benchmark 24x24
//! matrices, and cell volumes of the specimen meshes (formulation.md §1.5-1.6). Writes
//! `target/verify/tessellation.csv`; fails when a value is over its tolerance.

use std::path::PathBuf;

use ldpmf_driver::verify::tessellation;

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the cross-code benchmark data.
    #[arg(long, default_value = "../shared/benchmarks/ldpm-crosscode")]
    pub data: PathBuf,
}

/// Runs the verification, prints the tables and writes the CSV.
pub fn run(args: Args) -> crate::XResult {
    let report = tessellation::run(&args.data)?;
    print!("{}", report.table());
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let csv = manifest
        .parent()
        .unwrap_or(manifest)
        .join("target")
        .join("verify")
        .join("tessellation.csv");
    report.write_csv(&csv)?;
    println!("wrote {}", csv.display());
    let failures = report.failures();
    if failures.is_empty() {
        println!("tessellation: all checks pass");
        Ok(())
    } else {
        Err(format!("tessellation: {}", failures.join("; ")).into())
    }
}

//! `cargo xtask verify single-tet`: the 14 single-tetrahedron cases of the cross-code
//! benchmark replayed with our kinematics and matrix law, against the Abaqus VUEL (facet
//! stresses and strains, nodal reactions; 1 %) and, where the VUEL result is absent (cases 2
//! and 4), OAS and Chrono (2 %). Prints a summary, writes `target/verify/single-tet.csv`
//! (`geometry,case,reference,facet,component,rel_rms`) and fails when a row is over tolerance.

use std::path::PathBuf;
use std::time::Instant;

use ldpmf_driver::verify::single_tet::{self, CaseId, ComparisonRow, Options};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the cross-code benchmark data.
    #[arg(long, default_value = "../shared/benchmarks/ldpm-crosscode")]
    pub data: PathBuf,
    /// Largest replay step, s (the Abaqus increment was 2.5e-5 s).
    #[arg(long, default_value_t = single_tet::DEFAULT_MAX_STEP_S)]
    pub max_step: f64,
    /// Also compare with OAS and Chrono where the VUEL result exists (informative, 2 %).
    #[arg(long)]
    pub all_references: bool,
    /// Output CSV (default: target/verify/single-tet.csv in the workspace).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Use the linearized volumetric strain instead of the finite one (diagnostic: shows
    /// what the choice changes; the acceptance run uses the finite measure).
    #[arg(long)]
    pub linearized_volume: bool,
    /// Also write our histories, sampled at the gating reference's output times, to
    /// `DIR/<geometry>-case<N>.csv` (layout of abaqus_facets.csv plus reactions and epsV).
    #[arg(long)]
    pub dump: Option<PathBuf>,
}

/// Writes our history of case `id` at the output times of its gating reference facet file.
fn dump_history(
    data: &std::path::Path,
    id: CaseId,
    options: &Options,
    dir: &std::path::Path,
) -> crate::XResult {
    let inputs = single_tet::CaseInputs::load(data, id)?;
    let reference = [
        single_tet::Reference::Abaqus,
        single_tet::Reference::Chrono,
        single_tet::Reference::Oas,
    ]
    .into_iter()
    .find(|r| inputs.dir.join(r.file()).is_file())
    .ok_or_else(|| format!("{}: no reference facet file", inputs.dir.display()))?;
    let table = single_tet::Table::read(&inputs.dir.join(reference.file()))?;
    let samples = single_tet::replay(
        &inputs.geometry,
        &inputs.motion,
        &inputs.law,
        &table.times()?,
        options.max_step_s,
        options.volumetric,
    );
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join(format!("{}-case{}.csv", id.shape.name(), id.case));
    std::fs::write(&path, single_tet::history_csv(&samples))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}

/// Runs the verification, prints the tables and writes the CSV.
pub fn run(args: Args) -> crate::XResult {
    if args.max_step.is_nan() || args.max_step <= 0.0 || args.max_step.is_infinite() {
        return Err(format!(
            "--max-step {}: must be a positive time step in s, e.g. 2.5e-5",
            args.max_step
        )
        .into());
    }
    let options = Options {
        max_step_s: args.max_step,
        all_references: args.all_references,
        volumetric: if args.linearized_volume {
            single_tet::VolumetricMeasure::Linearized
        } else {
            single_tet::VolumetricMeasure::Finite
        },
    };
    let start = Instant::now();
    let mut rows: Vec<ComparisonRow> = Vec::new();
    for id in CaseId::all() {
        let t0 = Instant::now();
        let r = single_tet::verify_case(&args.data, id, &options)?;
        eprintln!(
            "{} case {}: {} rows in {:.2} s",
            id.shape.name(),
            id.case,
            r.len(),
            t0.elapsed().as_secs_f64()
        );
        rows.extend(r);
        if let Some(dir) = &args.dump {
            dump_history(&args.data, id, &options, dir)?;
        }
    }
    print!("{}", single_tet::summary(&rows));
    let mut sorted: Vec<&ComparisonRow> = rows.iter().collect();
    sorted.sort_by(|a, b| b.rel_rms.total_cmp(&a.rel_rms));
    println!("worst rows:");
    for r in sorted.iter().take(10) {
        println!(
            "  {} case {} {} {} {}: rel_rms {:.4} % (peak {:.4e}, tolerance {} %)",
            r.geometry,
            r.case,
            r.reference.name(),
            r.item,
            r.component,
            100.0 * r.rel_rms,
            r.peak,
            100.0 * r.tolerance
        );
    }
    let out = args.out.unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join("target")
            .join("verify")
            .join("single-tet.csv")
    });
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("{}: cannot create folder: {e}", parent.display()))?;
    }
    std::fs::write(&out, single_tet::to_csv(&rows))
        .map_err(|e| format!("{}: cannot write: {e}", out.display()))?;
    println!(
        "wrote {} ({} rows, {:.1} s, max step {} s)",
        out.display(),
        rows.len(),
        start.elapsed().as_secs_f64(),
        args.max_step
    );
    let failures: Vec<&ComparisonRow> = rows.iter().filter(|r| !r.passes()).collect();
    if failures.is_empty() {
        println!("single-tet: all {} rows within tolerance", rows.len());
        Ok(())
    } else {
        Err(format!(
            "single-tet: {} of {} rows over tolerance (worst {} case {} {} {} {}: {:.3} %)",
            failures.len(),
            rows.len(),
            sorted[0].geometry,
            sorted[0].case,
            sorted[0].reference.name(),
            sorted[0].item,
            sorted[0].component,
            100.0 * sorted[0].rel_rms
        )
        .into())
    }
}

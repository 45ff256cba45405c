//! `cargo xtask verify pullout`: the paper's single-fiber figures (Jin et al. 2016, Fig. 9
//! and text; formulation.md §4.5) against ours. Prints the table, the scan of readings of
//! the two-way test, and writes `target/verify/pullout.csv`
//! (`fiber,quantity,paper,ours,rel_err`). Exits non-zero when an acceptance row (SF opening
//! at complete debonding, SF load drop) is over its 5 % tolerance.

use std::path::PathBuf;

use ldpmf_constitutive::fiber::{FiberLaw, FiberParams};
use ldpmf_driver::verify::pullout::{
    PAPER_READING, SYMMETRIC_ORTHOGONAL_READING, fit_reading, paper_rows, reading_figures, rows_csv,
};

fn workspace_root() -> PathBuf {
    let xtask = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    xtask.parent().map_or(xtask.clone(), PathBuf::from)
}

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder with `sf.ron` and `ms2.ron` (paper Tables 1 and 4).
    #[arg(long)]
    pub fibers: Option<PathBuf>,
    /// Output CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs it.
pub fn run(args: Args) -> crate::XResult {
    let dir = args
        .fibers
        .unwrap_or_else(|| workspace_root().join("data/fibers"));
    let out = args
        .out
        .unwrap_or_else(|| workspace_root().join("target/verify/pullout.csv"));
    let sp = FiberParams::from_ron_file(&dir.join("sf.ron"))?;
    let mp = FiberParams::from_ron_file(&dir.join("ms2.ron"))?;
    let sl = FiberLaw::new(&sp, None)?;
    let ml = FiberLaw::new(&mp, None)?;
    let fibers = [(&sp, &sl), (&mp, &ml)];

    let scan = fit_reading(&fibers)?;
    println!(
        "Two-way test readings (L_s/L_f, angle), best 8 of {} by RMS relative error:",
        scan.len()
    );
    for s in scan.iter().take(8) {
        println!(
            "  L_s = {:.2} L_f, angle {:>4.1} deg: RMS {:.4}, SF drop error {:+.4}",
            s.reading.short_fraction, s.reading.angle_deg, s.rms_rel_err, s.sf_drop_rel_err
        );
    }
    for (label, r) in [
        ("symmetric orthogonal", SYMMETRIC_ORTHOGONAL_READING),
        ("chosen", PAPER_READING),
    ] {
        for (p, l) in &fibers {
            let f = reading_figures(l, &p.name, r)?;
            println!(
                "  {label:<20} {:<3} L_s = {:.2} L_f, {:>4.1} deg: debonding at w = {:.4} mm, level {:.1} N, drop {:.2} N",
                p.name,
                r.short_fraction,
                r.angle_deg,
                f.debonding_opening_mm,
                f.level_before_drop_n,
                f.load_drop_n
            );
        }
    }

    let rows = paper_rows(&fibers, PAPER_READING)?;
    println!(
        "\nPaper vs ours (reading: L_s = {:.2} L_f, angle {} deg):",
        PAPER_READING.short_fraction, PAPER_READING.angle_deg
    );
    println!(
        "{:<4} {:<36} {:>10} {:>12} {:>9}  check",
        "fib", "quantity", "paper", "ours", "rel_err"
    );
    let mut failed = Vec::new();
    for r in &rows {
        let check = match r.tolerance {
            Some(t) if r.passes() => format!("ok (<= {:.0} %)", 100.0 * t),
            Some(t) => {
                failed.push(format!("{} {}", r.fiber, r.quantity));
                format!("FAIL (> {:.0} %)", 100.0 * t)
            }
            None => "reported".to_owned(),
        };
        println!(
            "{:<4} {:<36} {:>10.4} {:>12.4} {:>+8.2}%  {check}",
            r.fiber,
            r.quantity,
            r.paper,
            r.ours,
            100.0 * r.rel_err()
        );
    }
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    std::fs::write(&out, rows_csv(&rows))
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    println!("wrote {}", out.display());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!("verify pullout: over tolerance: {}", failed.join(", ")).into())
    }
}

//! `ldpmf ensemble SCENARIO.ron --seeds 7 [--seed S] [--out DIR] [--threads N]` (issue #7):
//! runs the scenario for the seeds S, S+1, …, S+n−1 (S: the scenario's seed), each with
//! [`super::run::run_scenario_file`] into `DIR/seed-<seed>/`, then writes into DIR:
//!
//! | file | content |
//! |---|---|
//! | `ensemble.csv` | mean, min, max, std of the load (N) on a common grid of the control abscissa (CMOD for beams, central deflection for panels; `postprocess::ensemble`) |
//! | `ensemble.png` | mean and min/max band, with every run's curve |
//! | `ensemble.md` | statistics of every table (EN 14651 f_L, f_R,j; fib MC2010 class from the characteristic values; ASTM C1550 energies; fibers per band; FPZ; panels: number of radial cracks and the smallest and largest angle between them), peak loads, failed seeds; panels: the radial cracks of every run and how many meet 3 at 120 ± 20° |
//! | `radial_cracks.csv` | panels: every run's radial cracks (`seed,crack,angle_deg,facets,max_opening_mm,angle_to_next_deg`; the rows of each run's own `radial_cracks.csv`) |
//!
//! A seed whose solver stops early keeps its curve up to its last converged step (the grid
//! ends at the shortest run); the command then fails after writing everything.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::plot::{Chart, Series, write_png};
use crate::postprocess::en14651::En14651Result;
use crate::postprocess::ensemble::{
    Curve, EnsembleCurve, ensemble_curves, stats_markdown, table_stats,
};
use crate::postprocess::panel_cracks::{ANGLE_TOLERANCE_DEG, CRACK_CSV_HEADER};

use super::run::{
    RunOverrides, RunReport, RunSettings, TestKind, model_code_line, run_scenario_file,
};

/// Arguments of `ldpmf ensemble`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file (RON).
    pub scenario: PathBuf,
    /// Number of meso-structures (seeds).
    #[arg(long, default_value_t = 7)]
    pub seeds: usize,
    /// First seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory; default `runs/<scenario name>-ensemble`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads and a short-run target.
    #[command(flatten)]
    pub overrides: RunOverrides,
}

/// Points of the common grid of `ensemble.csv`.
pub const ENSEMBLE_POINTS: usize = 200;

/// `ldpmf ensemble`.
pub fn run(args: Args) -> crate::CliResult {
    if args.seeds == 0 {
        return Err("--seeds 0: give the number of meso-structures, at least 1 (e.g. 7)".into());
    }
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .scenario
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "run".into());
        PathBuf::from("runs").join(format!("{stem}-ensemble"))
    });
    let first = match args.seed {
        Some(s) => s,
        None => crate::scenario::Scenario::from_file(&args.scenario)?.seed,
    };
    let last_offset = u64::try_from(args.seeds - 1).unwrap_or(u64::MAX);
    if first.checked_add(last_offset).is_none() {
        return Err(format!(
            "seeds {first} + {} exceed the largest seed {}: give a smaller --seed or fewer --seeds",
            args.seeds - 1,
            u64::MAX
        )
        .into());
    }
    let mut reports = Vec::new();
    for k in 0..=last_offset {
        let seed = first + k;
        eprintln!("seed {seed} ({} of {})", k + 1, args.seeds);
        let settings = RunSettings {
            seed: Some(seed),
            out_dir: out.join(format!("seed-{seed}")),
            threads: args.overrides.threads,
            progress: true,
            target_mm: args.overrides.target_mm,
        };
        let r = run_scenario_file(&args.scenario, &settings)?;
        eprintln!("{}", r.one_line());
        reports.push(r);
    }
    let failed = write_ensemble(&reports, &out)?;
    eprintln!(
        "ensemble of {} runs written to {}",
        reports.len(),
        out.display()
    );
    if !failed.is_empty() {
        return Err(format!(
            "the solver stopped early for seed(s) {failed:?} (their curves end at the last \
             converged step; see {}/seed-*/summary.md)",
            out.display()
        )
        .into());
    }
    Ok(())
}

/// The series of an ensemble figure, load in kN: the mean (legend `mean_label`), min and max
/// of `e` (the band of `postprocess::ensemble::ensemble_curves`, load in N), then one curve
/// per run from `runs`: (legend, control abscissa in mm, load in N).
pub fn ensemble_series<'a>(
    e: &EnsembleCurve,
    mean_label: String,
    runs: impl IntoIterator<Item = (String, &'a [f64], &'a [f64])>,
) -> Vec<Series> {
    let kn = |x: &[f64], load_n: &[f64]| -> Vec<(f64, f64)> {
        x.iter().zip(load_n).map(|(a, b)| (*a, b * 1e-3)).collect()
    };
    let mut series = vec![
        Series {
            label: mean_label,
            points: kn(&e.x, &e.mean),
        },
        Series {
            label: "min".into(),
            points: kn(&e.x, &e.min),
        },
        Series {
            label: "max".into(),
            points: kn(&e.x, &e.max),
        },
    ];
    series.extend(runs.into_iter().map(|(label, x, load_n)| Series {
        label,
        points: kn(x, load_n),
    }));
    series
}

fn io(path: &std::path::Path, e: impl std::fmt::Display) -> String {
    format!("{}: cannot write it: {e}", path.display())
}

/// Writes `ensemble.csv`, `ensemble.png` and `ensemble.md` of `reports` into `out`; returns
/// the seeds whose solver stopped early.
pub fn write_ensemble(reports: &[RunReport], out: &std::path::Path) -> Result<Vec<u64>, String> {
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let Some(first) = reports.first() else {
        return Err("no run to put together".into());
    };
    let abscissa = first.abscissa;
    let xs: Vec<Vec<f64>> = reports
        .iter()
        .map(|r| r.curve.values(abscissa).unwrap_or_default())
        .collect();
    let ys: Vec<Vec<f64>> = reports
        .iter()
        .map(|r| r.curve.values("load_n").unwrap_or_default())
        .collect();
    let curves: Vec<Curve<'_>> = xs.iter().zip(&ys).map(|(x, y)| Curve { x, y }).collect();
    let mut md = String::new();
    let _ = writeln!(md, "# ldpmf ensemble: {} runs\n", reports.len());
    for r in reports {
        let _ = writeln!(md, "- {}", r.one_line());
        if let Some(e) = &r.solver_error {
            let _ = writeln!(md, "  - **solver stopped early**: {e}");
        }
    }
    md.push('\n');
    match ensemble_curves(&curves, ENSEMBLE_POINTS) {
        Ok(e) => {
            let p = out.join("ensemble.csv");
            let csv = e
                .to_csv()
                .replacen("x,", &format!("{abscissa},"), 1)
                .replacen(
                    ",mean,min,max,std_dev",
                    ",mean_load_n,min_load_n,max_load_n,std_load_n",
                    1,
                );
            std::fs::write(&p, csv).map_err(|er| io(&p, er))?;
            let series = ensemble_series(
                &e,
                "mean".into(),
                reports
                    .iter()
                    .zip(xs.iter().zip(&ys))
                    .map(|(r, (x, y))| (format!("seed {}", r.seed), x.as_slice(), y.as_slice())),
            );
            let chart = Chart {
                title: format!("ensemble of {} meso-structures", reports.len()),
                x_label: if first.kind == TestKind::Beam {
                    "CMOD [mm]".into()
                } else {
                    "central deflection [mm]".into()
                },
                y_label: "load [kN]".into(),
                series,
            };
            let p = out.join("ensemble.png");
            write_png(&chart, &p, (900, 600)).map_err(|er| io(&p, er))?;
            let _ = writeln!(
                md,
                "Curves: `ensemble.csv` ({} points from {:.4} to {:.4} mm, the shortest run).\n",
                e.x.len(),
                e.x.first().copied().unwrap_or(0.0),
                e.x.last().copied().unwrap_or(0.0)
            );
        }
        Err(er) => {
            let _ = writeln!(md, "No ensemble curve: {er}\n");
        }
    }
    // Tables.
    let mut rows: Vec<(String, Vec<f64>)> = Vec::new();
    let mut push = |name: String, v: Option<f64>| {
        if let Some(v) = v {
            match rows.iter_mut().find(|(n, _)| *n == name) {
                Some((_, vals)) => vals.push(v),
                None => rows.push((name, vec![v])),
            }
        }
    };
    for r in reports {
        let peak = r
            .curve
            .values("load_n")
            .map(|v| v.iter().fold(0.0f64, |a, b| a.max(*b)));
        push("peak load N".into(), peak);
        if let Some(e) = &r.en14651 {
            push("f_L MPa".into(), Some(e.limit_of_proportionality_mpa));
            for (name, _, res) in e.residuals() {
                push(format!("{name} MPa"), res.map(|x| x.strength_mpa));
            }
        }
        if let Some(a) = &r.astm_c1550 {
            for en in a.energies() {
                if en.reached {
                    push(
                        format!("energy to {} mm J", en.target_deflection_mm),
                        Some(en.energy_j),
                    );
                }
            }
        }
        if let Some(c) = &r.fiber_bands {
            for (band, b) in [("bottom", c.bottom), ("middle", c.middle), ("top", c.top)] {
                push(format!("fibers {band}"), Some(b.crossing as f64));
                push(format!("active fibers {band}"), Some(b.active as f64));
            }
            push(
                "active fibers bottom+middle".into(),
                Some(c.active_bottom_plus_middle() as f64),
            );
        }
        if let Some(c) = &r.radial_cracks {
            push("radial cracks".into(), Some(c.cracks.len() as f64));
            let between = &c.angles_between_deg;
            if c.cracks.len() > 1 {
                push(
                    "smallest angle between cracks °".into(),
                    between.iter().copied().reduce(f64::min),
                );
                push(
                    "largest angle between cracks °".into(),
                    between.iter().copied().reduce(f64::max),
                );
            }
        }
        for f in &r.fpz {
            push(
                format!("FPZ facets at {} mm", f.at_mm),
                Some(f.summary.whole.facet_count as f64),
            );
            push(
                format!("FPZ power at {} mm J/s", f.at_mm),
                Some(f.summary.whole.total_power_j_per_s),
            );
            push(
                format!("FPZ width (extent) at {} mm", f.at_mm),
                Some(f.summary.extent_width_mm()),
            );
            push(
                format!("FPZ width (90 % power) at {} mm", f.at_mm),
                Some(f.summary.power_width_mm()),
            );
        }
    }
    let columns: Vec<(&str, &[f64])> = rows
        .iter()
        .map(|(n, v)| (n.as_str(), v.as_slice()))
        .collect();
    match table_stats(&columns) {
        Ok(st) => {
            let _ = writeln!(
                md,
                "## Statistics of the tables (n = runs that reached the value)\n\n{}",
                stats_markdown(&st)
            );
        }
        Err(e) => {
            let _ = writeln!(md, "No table statistics: {e}\n");
        }
    }
    let en: Vec<En14651Result> = reports.iter().filter_map(|r| r.en14651.clone()).collect();
    if !en.is_empty() {
        let _ = writeln!(md, "{}\n", model_code_line(&en));
    }
    if first.kind == TestKind::Panel {
        md.push_str(&radial_cracks_markdown(reports));
        let p = out.join("radial_cracks.csv");
        std::fs::write(&p, radial_cracks_csv(reports)).map_err(|e| io(&p, e))?;
    }
    let p = out.join("ensemble.md");
    std::fs::write(&p, md).map_err(|e| io(&p, e))?;
    Ok(reports
        .iter()
        .filter(|r| r.solver_error.is_some())
        .map(|r| r.seed)
        .collect())
}

/// `radial_cracks.csv` of an ensemble: the rows of every run's `radial_cracks.csv`, each
/// prefixed with its seed (runs without a crack analysis have no row).
pub fn radial_cracks_csv(reports: &[RunReport]) -> String {
    let mut s = format!("seed,{CRACK_CSV_HEADER}\n");
    for r in reports {
        if let Some(c) = &r.radial_cracks {
            for row in c.to_csv().lines().skip(1) {
                let _ = writeln!(s, "{},{row}", r.seed);
            }
        }
    }
    s
}

/// The radial-crack section of `ensemble.md`: one row per run and the count of runs with the
/// paper's pattern (3 cracks, every angle between neighbours at 120 ± [`ANGLE_TOLERANCE_DEG`]).
pub fn radial_cracks_markdown(reports: &[RunReport]) -> String {
    let mut s = format!(
        "## Radial cracks (last state of each run; `seed-<seed>/crack_map.png`)\n\n\
         | seed | reached mm | cracks | angles ° | angles between ° | 3 at 120 ± {ANGLE_TOLERANCE_DEG}° |\n\
         |---|---|---|---|---|---|\n"
    );
    let mut pass = 0;
    for r in reports {
        let reached = r
            .curve
            .values(r.abscissa)
            .and_then(|v| v.last().copied())
            .map(|x| format!("{x:.3}"))
            .unwrap_or_else(|| "–".into());
        match &r.radial_cracks {
            Some(c) => {
                let ok = c.is_paper_pattern();
                pass += usize::from(ok);
                let _ = writeln!(
                    s,
                    "| {} | {reached} | {} | {} | {} | {} |",
                    r.seed,
                    c.cracks.len(),
                    c.angles_text(),
                    c.angles_between_text(),
                    if ok { "yes" } else { "no" }
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "| {} | {reached} | no analysis (see seed-{}/summary.md) | – | – | no |",
                    r.seed, r.seed
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "\n**{pass} of {} panels** have three radial cracks at 120 ± {ANGLE_TOLERANCE_DEG}°.\n",
        reports.len()
    );
    s
}

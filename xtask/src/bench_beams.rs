//! `cargo xtask bench-beams [--quick] [--seeds N] [--target-mm X] [--mixes plain,sf20,...]
//! [--out DIR] [--threads N] [--replot]` (issue #7): the paper's EN 14651 campaign (Jin et al.
//! 2016, §3–5; formulation.md §5.1, §5.3, §6) — every mix of `data/scenarios/en14651_*.ron`
//! for 7 meso-structures (seeds), written to `paper-beams.md` with figures and CSVs
//! (docs/design/bench-paper.md for every rule).
//!
//! Mixes: `plain`, `sf20`, `sf35`, `ms2_5`, `ms2_10`.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use ldpmf_driver::commands::run::{
    beam_plane_fiber_counts, fiber_plane_csv, model_code_line, read_fiber_plane_csv,
};
use ldpmf_driver::history::History;
use ldpmf_driver::postprocess::en14651::{self, En14651Result, En14651Specimen};
use ldpmf_driver::postprocess::fpz::FpzThresholds;
use ldpmf_driver::scenario::{Scenario, SolverSpec};

use crate::XResult;
use crate::bench_report::{
    self as rep, BenchArgs, RunRecord, TABLE5, TABLE6, compare_mean, fit_line, fmt_ratio,
    fmt_stats, mean_u32, ratio, stats, table7,
};

/// Arguments of `cargo xtask bench-beams`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    bench: BenchArgs,
}

/// Meso-structures per mix in the full campaign (paper §4: seven).
pub const FULL_SEEDS: usize = 7;
/// CMOD target of `--quick`, mm: past the FPZ output at 0.1 mm (chosen so that the quick
/// bench of 5 mixes × 2 seeds takes about 8 min on the 2-core machine; bench-paper.md).
pub const QUICK_TARGET_MM: f64 = 0.12;
/// CMODs of the FPZ outputs (paper Table 7), mm.
pub const FPZ_AT_MM: [f64; 2] = [0.1, 1.0];
/// CMOD of the post-peak load ratio SF-35 / SF-20 (paper §4 and Fig. 6), mm.
pub const RATIO_CMOD_MM: f64 = 0.8;
/// The paper's FPZ power threshold as a fraction of the largest facet power at the peak
/// load of the plain beam (paper §5: 0.001 J/s "equals to 1.24 % of the maximum" there).
pub const FPZ_POWER_FRACTION_OF_PEAK_MAX: f64 = ldpmf_driver::scenario::FPZ_POWER_FRACTION_OF_PEAK;
/// Relative tolerance of "our counts against Table 6" (issue #7: within 15 %).
pub const COUNT_TOLERANCE: f64 = 0.15;

/// One mix of the campaign.
#[derive(Debug, Clone, Copy)]
pub struct Mix {
    /// Command-line name.
    pub key: &'static str,
    /// The paper's name (Tables 5–7).
    pub paper: &'static str,
    /// Scenario file under data/scenarios/.
    pub scenario: &'static str,
    /// Index in `TABLE5` / `TABLE6` (`None`: plain).
    pub table: Option<usize>,
    /// Steel (SF) or synthetic (MS2) fibers, for Fig. 6's two panels.
    pub family: &'static str,
}

/// The five mixes (paper Tables 1–2).
pub const MIXES: [Mix; 5] = [
    Mix {
        key: "plain",
        paper: "plain",
        scenario: "en14651_plain.ron",
        table: None,
        family: "plain",
    },
    Mix {
        key: "sf20",
        paper: "SF-20",
        scenario: "en14651_sf20.ron",
        table: Some(0),
        family: "SF",
    },
    Mix {
        key: "sf35",
        paper: "SF-35",
        scenario: "en14651_sf35.ron",
        table: Some(1),
        family: "SF",
    },
    Mix {
        key: "ms2_5",
        paper: "MS2-5",
        scenario: "en14651_ms2_5.ron",
        table: Some(2),
        family: "MS2",
    },
    Mix {
        key: "ms2_10",
        paper: "MS2-10",
        scenario: "en14651_ms2_10.ron",
        table: Some(3),
        family: "MS2",
    },
];

/// Fibers per band of one run (`fibers_bands.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Bands {
    /// Crossing fibers: bottom, middle, top third.
    pub crossing: [f64; 3],
    /// Active fibers: bottom, middle, top third.
    pub active: [f64; 3],
}

/// Reads `fibers_bands.csv` (`band,crossing,active,ruptured,pulled_out`).
pub fn read_bands(path: &Path) -> Option<Bands> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut b = Bands::default();
    let mut seen = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let k = match f.first().copied() {
            Some("bottom") => 0,
            Some("middle") => 1,
            Some("top") => 2,
            _ => continue,
        };
        b.crossing[k] = f.get(1)?.trim().parse().ok()?;
        b.active[k] = f.get(2)?.trim().parse().ok()?;
        seen += 1;
    }
    (seen == 3).then_some(b)
}

/// Reads the rows at CMOD `at` (mm) of `fibers_bands_at.csv`
/// (`at_mm,control_mm,step,band,crossing,active,...`): the step's CMOD and the bands.
pub fn read_bands_at(path: &Path, at: f64) -> Option<(f64, Bands)> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut b = Bands::default();
    let mut control = None;
    let mut seen = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let asked: f64 = f.first()?.parse().ok()?;
        if (asked - at).abs() > 1e-9 {
            continue;
        }
        let k = match f.get(3).copied() {
            Some("bottom") => 0,
            Some("middle") => 1,
            Some("top") => 2,
            _ => continue,
        };
        control = Some(f.get(1)?.parse().ok()?);
        b.crossing[k] = f.get(4)?.parse().ok()?;
        b.active[k] = f.get(5)?.parse().ok()?;
        seen += 1;
    }
    (seen == 3).then_some((control?, b))
}

/// One FPZ output of a run (`fpz.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FpzRead {
    /// Asked CMOD, mm.
    pub at_mm: f64,
    /// CMOD of the step used, mm.
    pub control_mm: f64,
    /// Facets in the FPZ.
    pub facets: f64,
    /// Total power, J/s.
    pub power_j_per_s: f64,
    /// Width, lowest to highest FPZ facet, mm.
    pub extent_width_mm: f64,
    /// Width holding 90 % of the power, mm.
    pub power_width_mm: f64,
    /// Largest facet power (all facets), J/s.
    pub max_power_j_per_s: f64,
}

/// Reads `fpz.csv` (columns by name).
pub fn read_fpz(path: &Path) -> Vec<FpzRead> {
    let Ok(h) = History::read_csv(path) else {
        return Vec::new();
    };
    let col = |n: &str| h.values(n).unwrap_or_default();
    let (at, c, f, p, e, w, m) = (
        col("at_mm"),
        col("control_mm"),
        col("facets"),
        col("total_power_j_per_s"),
        col("extent_width_mm"),
        col("power_width_mm"),
        col("max_power_j_per_s"),
    );
    (0..at.len().min(m.len()))
        .map(|i| FpzRead {
            at_mm: at[i],
            control_mm: c[i],
            facets: f[i],
            power_j_per_s: p[i],
            extent_width_mm: e[i],
            power_width_mm: w[i],
            max_power_j_per_s: m[i],
        })
        .collect()
}

/// EN 14651 (§ on the conversion of CMOD into deflection): in flexure the load-point
/// deflection of the standard prism is δ = 0.85 CMOD + 0.04 mm (the two halves rotating about
/// the crack; the campaign's runs: δ / CMOD 0.80–0.90 at CMOD 4 mm).
pub const EN14651_DEFLECTION_PER_CMOD: f64 = 0.85;
/// The offset of that relation, mm.
pub const EN14651_DEFLECTION_OFFSET_MM: f64 = 0.04;
/// A run has *left flexure* at the first step, from CMOD [`FLEXURE_CHECK_FROM_MM`] on, whose
/// load-point deflection exceeds this multiple of the EN 14651 relation: the loading pin then
/// moves by another mechanism than the opening crack (MS2-10 seed 1 of the 2026-12-24
/// campaign: δ 34 mm at CMOD 2.7 mm; docs/design/bench-paper.md).
pub const FLEXURE_DEFLECTION_LIMIT: f64 = 2.0;
/// CMOD from which the flexure check applies, mm (below it the elastic deflection and the
/// crack's formation make δ / CMOD larger: up to 2.1 before CMOD 0.5 mm in the campaign).
pub const FLEXURE_CHECK_FROM_MM: f64 = 0.5;

/// The index of the first sample of a curve (CMOD, load-point deflection, mm) that has left
/// flexure ([`FLEXURE_DEFLECTION_LIMIT`]); `None` if none has.
pub fn left_flexure(cmod_mm: &[f64], deflection_mm: &[f64]) -> Option<usize> {
    cmod_mm.iter().zip(deflection_mm).position(|(&c, &d)| {
        c >= FLEXURE_CHECK_FROM_MM
            && d > FLEXURE_DEFLECTION_LIMIT
                * (EN14651_DEFLECTION_PER_CMOD * c + EN14651_DEFLECTION_OFFSET_MM)
    })
}

/// Where a run left flexure ([`left_flexure`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeftFlexure {
    /// CMOD of the first sample that left flexure, mm.
    pub cmod_mm: f64,
    /// Its load-point deflection, mm.
    pub deflection_mm: f64,
    /// The largest CMOD the run reached, mm.
    pub reached_mm: f64,
}

/// The beam-specific results of one run, all computed from its files.
#[derive(Debug, Clone)]
pub struct BeamRun {
    /// The run.
    pub run: RunRecord,
    /// EN 14651 of its curve (`None`: CMOD 0.05 mm not reached).
    pub en14651: Option<En14651Result>,
    /// Fibers per band at the last converged step.
    pub bands: Option<Bands>,
    /// Fibers per band at CMOD [`RATIO_CMOD_MM`] (the paper's Fig. 6), with the step's CMOD,
    /// if the run reached it (`fibers_bands_at.csv`).
    pub bands_at_fig6: Option<(f64, Bands)>,
    /// Fibers crossing the flat crack plane per band (`fibers_plane.csv`; see [`read_plane`]).
    pub plane: Option<[f64; 3]>,
    /// FPZ outputs reached.
    pub fpz: Vec<FpzRead>,
    /// Where the run left flexure, if it did: its curve (and so its EN 14651 values) ends
    /// before that sample.
    pub left_flexure: Option<LeftFlexure>,
}

impl BeamRun {
    fn from_run(mut run: RunRecord) -> Self {
        let left_flexure = (|| {
            let c = run.curve.values("cmod_mm")?;
            let d = run.curve.values("deflection_mm")?;
            let i = left_flexure(&c, &d)?;
            let at = LeftFlexure {
                cmod_mm: c[i],
                deflection_mm: d[i],
                reached_mm: run.reached_mm(),
            };
            Some((i, at))
        })();
        if let Some((i, _)) = left_flexure {
            // The curve's rows are those of curve.csv: keep the samples before the first one
            // out of flexure.
            run.x_mm.truncate(i);
            run.load_n.truncate(i);
        }
        let left_flexure = left_flexure.map(|(_, at)| at);
        let en14651 = en14651::evaluate(&run.x_mm, &run.load_n, &En14651Specimen::default()).ok();
        let bands = read_bands(&run.dir.join("fibers_bands.csv"));
        let bands_at_fig6 = read_bands_at(&run.dir.join("fibers_bands_at.csv"), RATIO_CMOD_MM);
        let fpz = read_fpz(&run.dir.join("fpz.csv"));
        let plane = bands.and_then(|_| read_plane(&run.dir));
        Self {
            run,
            en14651,
            bands,
            bands_at_fig6,
            plane,
            fpz,
            left_flexure,
        }
    }

    fn fpz_at(&self, at: f64) -> Option<&FpzRead> {
        self.fpz.iter().find(|f| (f.at_mm - at).abs() < 1e-9)
    }
}

/// The flat-plane fiber counts of the run in `dir`: its `fibers_plane.csv`, or, for a run made
/// before that file existed, the counts of the meso-structure built again from the run's
/// `scenario.ron` (no solve; `ldpmf_driver::commands::run::beam_plane_fiber_counts`), then
/// written to `fibers_plane.csv` so that the next report reads them.
fn read_plane(dir: &Path) -> Option<[f64; 3]> {
    let file = dir.join("fibers_plane.csv");
    let c = match read_fiber_plane_csv(&file) {
        Some(c) => c,
        None => {
            let c = beam_plane_fiber_counts(&dir.join("scenario.ron"), None)
                .map_err(|e| eprintln!("  {}: no plane count: {e}", dir.display()))
                .ok()??;
            let _ = rep::write_file(&file, &fiber_plane_csv(&c));
            c
        }
    };
    Some([c.bottom as f64, c.middle as f64, c.top as f64])
}

fn scenario_target(s: &Scenario, path: &Path) -> Option<f64> {
    let test = s.test_or_default(path).ok()?;
    match s.solver_or_default(&test) {
        SolverSpec::QuasiStatic(q) => Some(q.target_mm),
        SolverSpec::Explicit(e) => Some(e.target_mm),
    }
}

/// The FPZ power threshold (J/s) from a short plain run: 1.24 % of the largest facet power
/// at the FPZ output nearest the peak load (module constants; bench-paper.md).
fn calibrate_fpz(a: &BenchArgs, runs_dir: &Path, data: &Path) -> Result<(f64, String), String> {
    let dir = runs_dir.join("fpz-calibration");
    let seed = FPZ_CALIBRATION_SEED;
    let sc = dir.join("scenario-bench.ron");
    let probes = vec![0.03, 0.035, 0.04, 0.045, 0.05, 0.055];
    if !a.replot {
        rep::derive_scenario(&data.join("en14651_plain.ron"), &sc, |s| {
            s.outputs.no_vtu = true;
            s.outputs.fpz_at_mm = probes.clone();
            s.outputs.fpz_thresholds = Some(FpzThresholds::default());
        })?;
    }
    eprintln!(
        "FPZ threshold calibration: plain beam, seed {}, CMOD to 0.06 mm",
        seed
    );
    let r = rep::run_one(
        &sc,
        "fpz-calibration",
        seed,
        0.06,
        &dir.join(format!("seed-{}", seed)),
        a.threads,
        a.replot,
        "cmod_mm",
    );
    let peak_cmod = r
        .x_mm
        .iter()
        .zip(&r.load_n)
        .fold((0.0, f64::NEG_INFINITY), |acc, (x, y)| {
            if *y > acc.1 { (*x, *y) } else { acc }
        })
        .0;
    let rows = read_fpz(&r.dir.join("fpz.csv"));
    let best = rows
        .iter()
        .filter(|f| f.max_power_j_per_s.is_finite() && f.max_power_j_per_s > 0.0)
        .min_by(|p, q| {
            (p.control_mm - peak_cmod)
                .abs()
                .total_cmp(&(q.control_mm - peak_cmod).abs())
        })
        .ok_or_else(|| {
            format!(
                "FPZ calibration: no FPZ output with a facet power in {} (run stopped: {:?})",
                r.dir.display(),
                r.meta.error
            )
        })?;
    let threshold = FPZ_POWER_FRACTION_OF_PEAK_MAX * best.max_power_j_per_s;
    let note = format!(
        "FPZ power threshold **{threshold:.3e} J/s** = {:.2} % of the largest facet power \
         {:.3e} J/s of the plain beam (seed {}) at CMOD {:.4} mm, the FPZ output nearest its \
         peak load (CMOD {:.4} mm); the paper's 0.001 J/s is 1.24 % of its maximum at the \
         peak (paper §5). Combined stress ≥ 0.2 MPa and σ_N > 0 as in the paper. Calibration \
         run: {:.1} s.",
        100.0 * FPZ_POWER_FRACTION_OF_PEAK_MAX,
        best.max_power_j_per_s,
        seed,
        best.control_mm,
        peak_cmod,
        r.meta.wall_s
    );
    Ok((threshold, note))
}

/// Seed of the plain beam whose peak calibrates the FPZ power threshold: fixed, so that a bench
/// over other seeds (`--first-seed`, a re-run of some seeds) uses the same threshold.
const FPZ_CALIBRATION_SEED: u64 = 1;

/// `cargo xtask bench-beams`.
pub fn run(args: Args) -> XResult {
    let a = args.bench;
    let t_bench = Instant::now();
    let root = rep::workspace_root();
    let data = root.join("data/scenarios");
    let report_dir = root.join(a.report_dir());
    let runs_dir = root.join(a.runs_dir("beams"));
    let mixes: Vec<Mix> = match &a.mixes {
        None => MIXES.to_vec(),
        Some(names) => rep::pick_mixes(names, &MIXES, |m| m.key, "mix")?,
    };
    if let Some(t) = a.target_mm
        && !(t.is_finite() && t > 0.0)
    {
        return Err(format!("--target-mm {t}: give a CMOD > 0 mm (e.g. 4.0)").into());
    }
    let seeds = a.seeds_or(FULL_SEEDS);
    std::fs::create_dir_all(&report_dir)
        .map_err(|e| format!("--out {}: cannot create it: {e}", report_dir.display()))?;
    let load0 = rep::load_average();
    let (threshold, fpz_note) = calibrate_fpz(&a, &runs_dir, &data)?;
    let mut tasks: Vec<rep::RunTask> = Vec::new();
    for mix in &mixes {
        let src = data.join(mix.scenario);
        let base = Scenario::from_file(&src)?;
        let target = a
            .target_mm
            .or(a.quick.then_some(QUICK_TARGET_MM))
            .or_else(|| scenario_target(&base, &src))
            .unwrap_or(4.0);
        let sc = runs_dir.join(mix.key).join("scenario-bench.ron");
        if !a.replot {
            rep::derive_scenario(&src, &sc, |s| {
                s.outputs.no_vtu = true;
                s.outputs.fpz_at_mm = FPZ_AT_MM.to_vec();
                s.outputs.fpz_thresholds = Some(FpzThresholds {
                    min_power_j_per_s: threshold,
                    ..FpzThresholds::default()
                });
            })?;
        }
        eprintln!(
            "{} ({}): {} seeds to CMOD {target} mm",
            mix.paper,
            mix.key,
            seeds.len()
        );
        tasks.extend(rep::mix_tasks(&sc, mix.key, &seeds, target));
    }
    let all_runs = rep::run_tasks(&a, &tasks, &runs_dir, "cmod_mm");
    let beams: Vec<(Mix, Vec<BeamRun>)> = mixes
        .iter()
        .zip(all_runs.chunks(seeds.len().max(1)))
        .map(|(mix, runs)| (*mix, runs.iter().cloned().map(BeamRun::from_run).collect()))
        .collect();
    let md = report(
        &a,
        &beams,
        &all_runs,
        &report_dir,
        &fpz_note,
        load0,
        t_bench,
    );
    rep::finish_report(
        "bench-beams",
        &report_dir,
        "paper-beams.md",
        &md,
        all_runs.len(),
        t_bench,
    )?;
    Ok(())
}

/// The per-band counts of one run under one counting rule.
type CountOf = fn(&BeamRun) -> Option<[f64; 3]>;

/// One count table (module doc of the report section): ours per band and in total against
/// Tables 6 and 5, for the counts `get` of each run; rows also go to `csv`.
fn count_table(
    beams: &[(Mix, Vec<BeamRun>)],
    rule: &str,
    title: &str,
    get: CountOf,
    csv: &mut String,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "### Fibers crossing {title}\n\n\
         | mix | band | ours mean ± std | n | CMOD of the count mm | Table 6 mean | Table 5 mean | ours / Table 6 | within {:.0} % |\n\
         |---|---|---|---|---|---|---|---|---|",
        100.0 * COUNT_TOLERANCE
    );
    for (mix, runs) in beams {
        let Some(t) = mix.table else { continue };
        let cmods: Vec<f64> = runs
            .iter()
            .filter(|r| get(r).is_some())
            .map(|r| r.run.reached_mm())
            .collect();
        let cm = if rule == "plane" {
            "(placement)".to_string()
        } else {
            stats("cmod", &cmods)
                .map_or_else(|| "–".into(), |c| format!("{:.3}–{:.3}", c.min, c.max))
        };
        for (k, band) in ["bottom", "middle", "top", "total"].iter().enumerate() {
            let ours: Vec<f64> = runs
                .iter()
                .filter_map(get)
                .map(|b| if k < 3 { b[k] } else { b.iter().sum() })
                .collect();
            let st = stats(band, &ours);
            let (t6, t5) = if k < 3 {
                (mean_u32(TABLE6[t].band(k)), mean_u32(TABLE5[t].band(k)))
            } else {
                (
                    (0..3).map(|b| mean_u32(TABLE6[t].band(b))).sum(),
                    (0..3).map(|b| mean_u32(TABLE5[t].band(b))).sum(),
                )
            };
            let c = compare_mean(st.as_ref().map(|x| x.mean), t6, COUNT_TOLERANCE);
            let _ = writeln!(
                s,
                "| {} | {band} | {} | {} | {cm} | {t6:.1} | {t5:.1} | {} | {} |",
                TABLE6[t].mix,
                fmt_stats(&st, 1),
                st.as_ref().map_or(0, |x| x.n),
                fmt_ratio(c.ratio),
                if c.pass { "PASS" } else { "FAIL" }
            );
            let _ = writeln!(
                csv,
                "{rule},{},{band},{},{},{},{t6:.4},{t5:.4},{},{}",
                mix.paper,
                st.as_ref()
                    .map_or(String::new(), |x| format!("{:.4}", x.mean)),
                st.as_ref()
                    .and_then(|x| x.std_dev)
                    .map_or(String::new(), |d| format!("{d:.4}")),
                st.as_ref().map_or(0, |x| x.n),
                c.ratio.map_or(String::new(), |r| format!("{r:.4}")),
                if c.pass { "PASS" } else { "FAIL" }
            );
        }
    }
    s.push('\n');
    s
}

/// Fibers expected to cross a flat ligament section of an EN 14651 prism for straight fibers
/// of uniform position and isotropic orientation: N = V_f A / (2 A_f), the orientation factor
/// 1/2 of 3-D random fibers (Krenchel 1975; Soroushian & Lee 1990), A the ligament area
/// width × (height − notch depth), A_f = π d_f² / 4. No wall effect, flat crack. `None`
/// for plain concrete or a specimen that is not a notched prism.
pub fn planar_isotropic_count(s: &Scenario) -> Option<f64> {
    let f = s.fibers.as_ref()?;
    let ldpmf_geometry::specimen::SpecimenShape::NotchedPrism(p) = &s.specimen else {
        return None;
    };
    let area_mm2 = p.width_mm * (p.height_mm - p.notch_depth_mm);
    let fiber_mm2 = std::f64::consts::PI * f.diameter * f.diameter / 4.0;
    Some(f.volume_fraction * area_mm2 / (2.0 * fiber_mm2))
}

/// The counts of every fiber mix (ours, Tables 5 and 6) over the planar isotropic estimate
/// ([`planar_isotropic_count`]): what the numbers say beyond ours / Table 6.
fn stereology_section(beams: &[(Mix, Vec<BeamRun>)]) -> String {
    let mut s = String::from(
        "### The counts over random-fiber stereology\n\n\
         N_iso = V_f A / (2 A_f): the fibers a flat ligament section of area A crosses \
         (A = width × (height − notch depth), 150 × 125 mm² here) when fibers are straight, uniformly placed and isotropic (orientation factor \
         1/2). Fibers kept inside the LDPM block (a fiber leaving it is drawn again) cross \
         the plane more often, longer fibers more so; a rough crack adds the fibers crossing \
         it off the plane. For fibers placed at random the ratio does not depend on the \
         dosage (docs/design/bench-paper.md, \"What the counts say\").\n\n\
         | mix | V_f | d_f mm | N_iso | ours (crack) / N_iso | ours (plane) / N_iso | Table 6 / N_iso | Table 5 / N_iso |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let dir = rep::workspace_root().join("data/scenarios");
    for (mix, runs) in beams {
        let Some(t) = mix.table else { continue };
        let Ok(sc) = Scenario::from_file(&dir.join(mix.scenario)) else {
            continue;
        };
        let (Some(n_iso), Some(f)) = (planar_isotropic_count(&sc), sc.fibers.as_ref()) else {
            continue;
        };
        let ours: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.bands)
            .map(|b| b.crossing.iter().sum())
            .collect();
        let ours = stats("total", &ours).map(|x| x.mean / n_iso);
        let plane: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.plane)
            .map(|b| b.iter().sum())
            .collect();
        let plane = stats("plane", &plane).map(|x| x.mean / n_iso);
        let t6: f64 = (0..3).map(|b| mean_u32(TABLE6[t].band(b))).sum();
        let t5: f64 = (0..3).map(|b| mean_u32(TABLE5[t].band(b))).sum();
        let _ = writeln!(
            s,
            "| {} | {:.2} % | {} | {n_iso:.1} | {} | {} | {:.3} | {:.3} |",
            mix.paper,
            100.0 * f.volume_fraction,
            f.diameter,
            fmt_ratio(ours),
            fmt_ratio(plane),
            t6 / n_iso,
            t5 / n_iso
        );
    }
    s.push('\n');
    s
}

/// The mean load of `runs` at CMOD `at` (runs that reached it) and how many reached it.
fn mean_load_at(runs: &[BeamRun], at: f64) -> (Option<f64>, usize) {
    let v: Vec<f64> = runs.iter().filter_map(|r| r.run.load_at(at)).collect();
    let n = v.len();
    ((n > 0).then(|| v.iter().sum::<f64>() / n as f64), n)
}

fn max_reached(runs: &[BeamRun]) -> f64 {
    runs.iter().map(|r| r.run.reached_mm()).fold(0.0, f64::max)
}

#[allow(clippy::too_many_arguments)]
fn report(
    a: &BenchArgs,
    beams: &[(Mix, Vec<BeamRun>)],
    all_runs: &[RunRecord],
    dir: &Path,
    fpz_note: &str,
    load0: Option<f64>,
    t_bench: Instant,
) -> String {
    let mut s = String::new();
    let seeds = a.seeds_or(FULL_SEEDS);
    let _ = writeln!(
        s,
        "# EN 14651 beams: the paper's campaign (Jin et al. 2016, §3–5)\n\n\
         Written by `cargo xtask bench-beams{}` (docs/design/bench-paper.md). {} seeds per mix \
         ({}…{}), {} thread(s) per run, machine load average {} at the start (of this report; with `--replot` the runs are older). Every number \
         below is computed from the run folders under `{}`; the paper's values are its Tables \
         5–7 as transcribed in formulation.md §6.\n",
        if a.quick { " --quick" } else { "" },
        seeds.len(),
        seeds.first().copied().unwrap_or(1),
        seeds.last().copied().unwrap_or(1),
        a.threads
            .map_or_else(|| "all".to_string(), |t| t.to_string()),
        load0.map_or_else(|| "unknown".into(), |l| format!("{l:.2}")),
        a.runs_dir("beams").display()
    );
    if a.quick {
        let _ = writeln!(
            s,
            "**Quick bench:** short CMOD target; f_R,j, CMOD 0.8 and 1.0 mm outputs are not \
             reached and fibers are counted at the end of the short run. The numbers check the \
             pipeline, not the paper.\n"
        );
    }
    let failed: Vec<String> = all_runs
        .iter()
        .filter(|r| r.failed())
        .map(|r| {
            format!(
                "{} seed {} (CMOD reached {:.4} mm: {})",
                r.meta.mix,
                r.meta.seed,
                r.reached_mm(),
                rep::one_line(r.meta.error.as_deref().unwrap_or(""))
            )
        })
        .collect();
    let out_of_flexure: Vec<String> = beams
        .iter()
        .flat_map(|(_, runs)| runs.iter())
        .filter_map(|r| {
            let l = r.left_flexure?;
            Some(format!(
                "{} seed {}: at CMOD {:.4} mm the load-point deflection is {:.3} mm, more than \
                 {FLEXURE_DEFLECTION_LIMIT} × ({EN14651_DEFLECTION_PER_CMOD} CMOD + \
                 {EN14651_DEFLECTION_OFFSET_MM} mm), the EN 14651 relation of flexure (the run \
                 went on to CMOD {:.4} mm)",
                r.run.meta.mix, r.run.meta.seed, l.cmod_mm, l.deflection_mm, l.reached_mm
            ))
        })
        .collect();
    if !out_of_flexure.is_empty() {
        let _ = writeln!(
            s,
            "**Runs that left flexure** (the loading pin moves by another mechanism than the \
             opening crack; their curves end, and their values are left out, from that step on; \
             the fiber counts are those of the last converged step):\n"
        );
        for f in &out_of_flexure {
            let _ = writeln!(s, "- {f}");
        }
        s.push('\n');
    }
    if !failed.is_empty() {
        let _ = writeln!(
            s,
            "**Runs that stopped before their target** (their results up to the last converged \
             step are used; values they did not reach are left out of the statistics):\n"
        );
        for f in &failed {
            let _ = writeln!(s, "- {f}");
        }
        s.push('\n');
    }
    // Curves and EN 14651.
    let _ = writeln!(s, "## Load–CMOD curves and EN 14651\n");
    for (mix, runs) in beams {
        let recs: Vec<&RunRecord> = runs.iter().map(|r| &r.run).collect();
        let fig = rep::ensemble_figure(
            &recs,
            &format!("EN 14651 {}: {} meso-structures", mix.paper, runs.len()),
            "CMOD [mm]",
            dir,
            &format!("beams-{}", mix.key),
        );
        let _ = writeln!(s, "### {}\n\n{fig}\n", mix.paper);
        let en: Vec<&En14651Result> = runs.iter().filter_map(|r| r.en14651.as_ref()).collect();
        let _ = writeln!(
            s,
            "| quantity | n | mean | std | min | max |\n|---|---|---|---|---|---|"
        );
        let mut row = |name: &str, v: Vec<f64>| {
            match stats(name, &v) {
                Some(st) => {
                    let _ = writeln!(
                        s,
                        "| {name} | {} | {:.3} | {} | {:.3} | {:.3} |",
                        st.n,
                        st.mean,
                        st.std_dev.map_or_else(|| "–".into(), |d| format!("{d:.3}")),
                        st.min,
                        st.max
                    );
                }
                None => {
                    let _ = writeln!(s, "| {name} | 0 | not reached | | | |");
                }
            };
        };
        row(
            "peak load kN",
            en.iter().map(|e| e.peak_load_n * 1e-3).collect(),
        );
        row(
            "f_L MPa",
            en.iter().map(|e| e.limit_of_proportionality_mpa).collect(),
        );
        for j in 0..4 {
            let name = ["f_R1 MPa", "f_R2 MPa", "f_R3 MPa", "f_R4 MPa"][j];
            row(
                name,
                en.iter()
                    .filter_map(|e| e.residuals()[j].2.map(|r| r.strength_mpa))
                    .collect(),
            );
        }
        let owned: Vec<En14651Result> = en.iter().map(|e| (*e).clone()).collect();
        let class = if owned.is_empty() {
            "fib Model Code 2010: no class (no run reached CMOD 0.05 mm)".to_string()
        } else {
            model_code_line(&owned)
        };
        let _ = writeln!(s, "\n{class}\n");
    }
    // Counts.
    let _ = writeln!(
        s,
        "## Fibers bridging the crack per band (paper Tables 5 and 6)\n\n\
         Three counts per run, in thirds of the ligament. **Crack**: at each run's last \
         converged step (the paper: at the end of the test), the fibers crossing an opened \
         facet (|w| > `crack_min_opening_mm`, 0.01 mm) within d_a of the crack plane; a fiber \
         counts once, in the band of its widest crossing (`postprocess::fiber_bands`, \
         `fibers_crack.csv` lists them). **Active**: of those, the fibers whose widest \
         crossing opens by more than 2 v_d and still bridges (the paper's rule for active \
         fibers, §4.2; 2 v_d = 0.094 mm SF, 0.300 mm MS2), at the same step. **Plane**: the \
         fibers crossing the flat plane of the notch on the ligament, as placed \
         (`plane_counts`, `fibers_plane.csv`; geometric, the same for any solver). The paper does not say which rule its Table 6 used; the \
         crack rule is the one this report has gated on from the start, the other two are \
         shown beside it. PASS: our mean within {:.0} % of Table 6's mean.\n",
        100.0 * COUNT_TOLERANCE
    );
    let mut count_csv = String::from(
        "rule,mix,band,ours_mean,ours_std,n,table6_mean,table5_mean,ratio_to_table6,pass\n",
    );
    let rules: [(&str, &str, CountOf); 3] = [
        ("crack", "the crack (last converged step)", |r| {
            r.bands.map(|b| b.crossing)
        }),
        (
            "active",
            "the crack and active: opening > 2 v_d (last converged step)",
            |r| r.bands.map(|b| b.active),
        ),
        ("plane", "the flat crack plane (as placed)", |r| r.plane),
    ];
    for (rule, title, get) in rules {
        s.push_str(&count_table(beams, rule, title, get, &mut count_csv));
    }
    let _ = rep::write_file(&dir.join("beams-counts.csv"), &count_csv);
    let _ = writeln!(s, "\nData: `beams-counts.csv`.\n");
    s.push_str(&stereology_section(beams));
    // SF-35 / SF-20.
    let _ = writeln!(s, "## SF-35 / SF-20 at CMOD {RATIO_CMOD_MM} mm\n");
    let find = |k: &str| beams.iter().find(|(m, _)| m.key == k).map(|(_, r)| r);
    match (find("sf35"), find("sf20")) {
        (Some(r35), Some(r20)) => {
            let (p35, n35) = mean_load_at(r35, RATIO_CMOD_MM);
            let (p20, n20) = mean_load_at(r20, RATIO_CMOD_MM);
            let plain = find("plain");
            let p0 = plain.and_then(|p| mean_load_at(p, RATIO_CMOD_MM).0);
            let counts = |runs: &[BeamRun], f: &dyn Fn(&Bands) -> f64| {
                let v: Vec<f64> = runs
                    .iter()
                    .filter_map(|r| r.bands.as_ref())
                    .map(f)
                    .collect();
                stats("c", &v).map(|x| x.mean)
            };
            let total = |b: &Bands| b.crossing.iter().sum::<f64>();
            let active = |b: &Bands| b.active[0] + b.active[1];
            let load_ratio = ratio(p35, p20);
            let net_ratio = match (p35, p20, p0) {
                (Some(a35), Some(a20), Some(a0)) => ratio(Some(a35 - a0), Some(a20 - a0)),
                _ => None,
            };
            let count_ratio = ratio(counts(r35, &total), counts(r20, &total));
            let active_ratio = ratio(counts(r35, &active), counts(r20, &active));
            let t6 = |t: usize| (0..3).map(|b| mean_u32(TABLE6[t].band(b))).sum::<f64>();
            let t6_ratio = t6(1) / t6(0);
            let reach = |runs: &[BeamRun], n: usize| {
                if n > 0 {
                    format!("{n} of {} runs", runs.len())
                } else {
                    format!("not reached (CMOD reached {:.3} mm)", max_reached(runs))
                }
            };
            let _ = writeln!(
                s,
                "| quantity | value |\n|---|---|\n\
                 | mean load SF-35 at {RATIO_CMOD_MM} mm | {} ({}) |\n\
                 | mean load SF-20 at {RATIO_CMOD_MM} mm | {} ({}) |\n\
                 | mean load plain at {RATIO_CMOD_MM} mm | {} |\n\
                 | **load ratio SF-35 / SF-20** | {} |\n\
                 | net ratio (SF-35 − plain) / (SF-20 − plain) | {} |\n\
                 | fibers in the crack, ratio SF-35 / SF-20 (ours) | {} |\n\
                 | active fibers bottom + middle, ratio SF-35 / SF-20 (ours) | {} |\n\
                 | fibers in the crack, ratio SF-35 / SF-20 (Table 6) | {t6_ratio:.3} |\n\
                 | V_f ratio 0.45 / 0.26 | {:.3} |\n",
                p35.map_or_else(|| "–".into(), |p| format!("{:.3} kN", p * 1e-3)),
                reach(r35, n35),
                p20.map_or_else(|| "–".into(), |p| format!("{:.3} kN", p * 1e-3)),
                reach(r20, n20),
                p0.map_or_else(|| "–".into(), |p| format!("{:.3} kN", p * 1e-3)),
                fmt_ratio(load_ratio),
                fmt_ratio(net_ratio),
                fmt_ratio(count_ratio),
                fmt_ratio(active_ratio),
                0.45 / 0.26
            );
            let follows = match (load_ratio, count_ratio) {
                (Some(l), Some(c)) => format!(
                    "The load ratio is {:.0} % of the count ratio{}.",
                    100.0 * l / c,
                    net_ratio.map_or_else(String::new, |n| format!(
                        "; the net (fiber) load ratio is {:.0} % of it",
                        100.0 * n / c
                    ))
                ),
                _ => "The load ratio needs both mixes at the CMOD (not reached).".into(),
            };
            let _ = writeln!(
                s,
                "{follows} The paper: SF-35 is predicted about 45 % above its experiment at CMOD \
                 0.8 mm (formulation.md §5.1).\n"
            );
        }
        _ => {
            let _ = writeln!(s, "Needs both `sf20` and `sf35` in `--mixes`.\n");
        }
    }
    // FPZ.
    let _ = writeln!(
        s,
        "## Fracture process zone at CMOD 0.1 and 1.0 mm (paper Table 7)\n\n{fpz_note}\n\n\
         Width: `extent` (lowest to highest FPZ facet along the beam axis) and `90 %` (the \
         shortest interval holding 90 % of the FPZ power). Ratios are 1.0 mm / 0.1 mm of the \
         means. The paper's power depends on its loading rate (not stated): compare ratios.\n\n\
         | mix | CMOD mm | n | width extent mm | width 90 % mm | facets | power J/s | Table 7 width mm | Table 7 facets | Table 7 power J/s |\n\
         |---|---|---|---|---|---|---|---|---|---|"
    );
    let mut ratio_rows = String::from(
        "| mix | width (extent) 1.0/0.1 | width (90 %) 1.0/0.1 | facets 1.0/0.1 | power 1.0/0.1 | Table 7 width | Table 7 facets | Table 7 power |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (mix, runs) in beams {
        let mut means: Vec<[Option<f64>; 4]> = Vec::new();
        for at in FPZ_AT_MM {
            let rows: Vec<&FpzRead> = runs.iter().filter_map(|r| r.fpz_at(at)).collect();
            let col = |f: &dyn Fn(&FpzRead) -> f64| {
                stats("x", &rows.iter().map(|r| f(r)).collect::<Vec<_>>())
            };
            let (e, w, f, p) = (
                col(&|r| r.extent_width_mm),
                col(&|r| r.power_width_mm),
                col(&|r| r.facets),
                col(&|r| r.power_j_per_s),
            );
            let t = table7(mix.paper, at);
            if rows.is_empty() {
                let _ = writeln!(
                    s,
                    "| {} | {at} | 0 | not reached (CMOD reached {:.3} mm) | | | | {} | {} | {} |",
                    mix.paper,
                    max_reached(runs),
                    t.map_or("–".into(), |t| format!("{}", t.width_mm)),
                    t.map_or("–".into(), |t| format!("{}", t.facets)),
                    t.map_or("–".into(), |t| format!("{}", t.power_j_per_s)),
                );
            } else {
                let _ = writeln!(
                    s,
                    "| {} | {at} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    mix.paper,
                    rows.len(),
                    fmt_stats(&e, 1),
                    fmt_stats(&w, 1),
                    fmt_stats(&f, 0),
                    fmt_stats(&p, 4),
                    t.map_or("–".into(), |t| format!("{}", t.width_mm)),
                    t.map_or("–".into(), |t| format!("{}", t.facets)),
                    t.map_or("–".into(), |t| format!("{}", t.power_j_per_s)),
                );
            }
            means.push([e, w, f, p].map(|x| x.map(|v| v.mean)));
        }
        let r = |k: usize| fmt_ratio(ratio(means[1][k], means[0][k]));
        let t = |f: &dyn Fn(&rep::Table7Row) -> f64| {
            fmt_ratio(ratio(
                table7(mix.paper, 1.0).map(f),
                table7(mix.paper, 0.1).map(f),
            ))
        };
        let _ = writeln!(
            ratio_rows,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            mix.paper,
            r(0),
            r(1),
            r(2),
            r(3),
            t(&|x| x.width_mm),
            t(&|x| x.facets as f64),
            t(&|x| x.power_j_per_s)
        );
    }
    let _ = writeln!(
        s,
        "\nRatios CMOD 1.0 / 0.1 (the paper: plain narrows, SF-20 stays wide):\n\n{ratio_rows}"
    );
    // Fig. 6.
    let _ = writeln!(s, "{}", fig6(beams, dir));
    // Wall times.
    let _ = writeln!(
        s,
        "## Wall times\n\n{}",
        rep::wall_time_table(
            all_runs,
            (!a.replot).then(|| t_bench.elapsed().as_secs_f64())
        )
    );
    s
}

/// Fig. 6: load increment over plain at the CMOD of the count against the active fibers in
/// bottom + middle, one point per seed; PNG, CSV and the fitted slopes.
fn fig6(beams: &[(Mix, Vec<BeamRun>)], dir: &Path) -> String {
    let mut s = String::from(
        "## Load increment against active fibers (paper Fig. 6)\n\n\
         Per seed of a fiber mix: ΔP = P_mix(c) − mean P_plain(c) at the CMOD c of its fiber \
         count (CMOD 0.8 mm when the run reached it, `fibers_bands_at.csv`; else its last \
         converged step), against its active fibers (opening > 2 v_d, still \
         bridging) in the bottom + middle thirds; also 100 (P_mix/P_plain − 1), the paper's \
         ordinate (at CMOD 0.8 mm in the paper). The plain mean uses the plain runs that \
         reached c.\n\n",
    );
    let Some(plain) = beams.iter().find(|(m, _)| m.key == "plain").map(|(_, r)| r) else {
        s.push_str("Needs `plain` in `--mixes`.\n");
        return s;
    };
    let mut csv = String::from(
        "mix,seed,cmod_mm,active_bottom_middle,load_n,plain_mean_load_n,delta_load_n,increment_percent\n",
    );
    let mut groups: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut skipped = Vec::new();
    for (mix, runs) in beams.iter().filter(|(m, _)| m.table.is_some()) {
        let mut pts = Vec::new();
        for r in runs {
            // At CMOD 0.8 mm (the paper's) when the run reached it, else at its last step.
            let at = match r.bands_at_fig6 {
                Some((c, b)) => r.run.load_at(c).map(|p| (b, c, p)),
                None => match (r.bands, r.run.x_mm.last(), r.run.load_n.last()) {
                    (Some(b), Some(&c), Some(&p)) => Some((b, c, p)),
                    _ => None,
                },
            };
            let Some((b, c, p)) = at else {
                continue;
            };
            let (p0, n0) = mean_load_at(plain, c);
            let Some(p0) = p0 else {
                skipped.push(format!(
                    "{} seed {} (plain not reached CMOD {c:.3} mm)",
                    mix.paper, r.run.meta.seed
                ));
                continue;
            };
            let _ = n0;
            let active = b.active[0] + b.active[1];
            let dp = p - p0;
            let _ = writeln!(
                csv,
                "{},{},{c:.6},{active},{p:.3},{p0:.3},{dp:.3},{:.3}",
                mix.paper,
                r.run.meta.seed,
                100.0 * (p / p0 - 1.0)
            );
            pts.push((active, dp * 1e-3));
        }
        groups.push((mix.paper.to_string(), pts));
    }
    let _ = rep::write_file(&dir.join("beams-fig6.csv"), &csv);
    let _ = writeln!(
        s,
        "| fibers | points | slope kN per active fiber | intercept kN | R² |\n|---|---|---|---|---|"
    );
    for family in ["SF", "MS2"] {
        let pts: Vec<(f64, f64)> = beams
            .iter()
            .filter(|(m, _)| m.family == family)
            .flat_map(|(m, _)| {
                groups
                    .iter()
                    .filter(move |(g, _)| g == m.paper)
                    .flat_map(|(_, p)| p.iter().copied())
            })
            .collect();
        match fit_line(&pts) {
            Some(f) => {
                let _ = writeln!(
                    s,
                    "| {family} | {} | {:.4} | {:.3} | {:.3} |",
                    f.n, f.slope, f.intercept, f.r2
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "| {family} | {} | – (fewer than two distinct counts) | | |",
                    pts.len()
                );
            }
        }
    }
    let png = dir.join("beams-fig6.png");
    match rep::scatter(
        &png,
        "load increment over plain vs active fibers (Fig. 6)",
        "active fibers, bottom + middle",
        "P_mix - P_plain [kN]",
        &groups,
    ) {
        Ok(()) => {
            let _ = writeln!(s, "\n![Fig. 6](beams-fig6.png) Data: `beams-fig6.csv`.\n");
        }
        Err(e) => {
            let _ = writeln!(s, "\nNo Fig. 6 image: {e}. Data: `beams-fig6.csv`.\n");
        }
    }
    if !skipped.is_empty() {
        let _ = writeln!(s, "Left out: {}.\n", skipped.join("; "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_isotropic_count_of_the_paper_mixes() {
        let dir = rep::workspace_root().join("data/scenarios");
        let n = |f: &str| planar_isotropic_count(&Scenario::from_file(&dir.join(f)).unwrap());
        // V_f A / (2 A_f), A = 150 x 125 mm^2: SF-20 0.0026 * 18750 / (2 * 0.785398) = 31.03;
        // MS2-5 0.0037 * 18750 / (2 * 0.541061) = 64.11.
        assert!((n("en14651_sf20.ron").unwrap() - 31.035).abs() < 0.01);
        assert!((n("en14651_ms2_5.ron").unwrap() - 64.11).abs() < 0.01);
        assert_eq!(n("en14651_plain.ron"), None);
    }

    #[test]
    fn en14651_flexure_check() {
        // Flexure: δ = 0.85 CMOD + 0.04 mm (EN 14651), with an elastic excess before 0.5 mm.
        let cmod: Vec<f64> = (0..=40).map(|k| 0.1 * k as f64).collect();
        let mut defl: Vec<f64> = cmod.iter().map(|c| 0.85 * c + 0.04).collect();
        defl[2] = 2.5 * (0.85 * cmod[2] + 0.04); // CMOD 0.2 mm: before the check applies
        assert_eq!(left_flexure(&cmod, &defl), None);
        // The pin runs away from CMOD 1.7 mm on (the MS2-10 seed 1 case).
        for (d, c) in defl.iter_mut().zip(&cmod).skip(17) {
            *d += 15.0 * (c - 1.6);
        }
        // CMOD 1.6 mm: still 0.85 CMOD + 0.04 = 1.40 mm; CMOD 1.7 mm: 1.485 + 1.5 = 2.985 mm,
        // above 2 × 1.485 = 2.970 mm.
        assert_eq!(left_flexure(&cmod, &defl), Some(17));
        assert_eq!(left_flexure(&cmod[..17], &defl[..17]), None);
    }

    #[test]
    fn reads_band_and_fpz_files() {
        let d = std::env::temp_dir().join(format!("xtask-bench-beams-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(
            d.join("fibers_bands.csv"),
            "band,crossing,active,ruptured,pulled_out\nbottom,12,5,0,1\nmiddle,9,2,0,0\ntop,4,0,0,0\ntotal,25,7,0,1\n",
        )
        .unwrap();
        let b = read_bands(&d.join("fibers_bands.csv")).unwrap();
        assert_eq!(b.crossing, [12.0, 9.0, 4.0]);
        assert_eq!(b.active, [5.0, 2.0, 0.0]);
        std::fs::write(
            d.join("fpz.csv"),
            "at_mm,control_mm,step,facets,total_power_j_per_s,extent_width_mm,power_width_mm,max_power_j_per_s,max_combined_stress_mpa\n\
             0.1,0.109906,9,120,1.5e-4,70.5,40.25,4.5e-5,19.3\n",
        )
        .unwrap();
        let f = read_fpz(&d.join("fpz.csv"));
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].facets, 120.0);
        assert_eq!(f[0].extent_width_mm, 70.5);
        assert_eq!(f[0].max_power_j_per_s, 4.5e-5);
        assert!(read_bands(&d.join("missing.csv")).is_none());
        // fibers_bands_at.csv as `ldpmf run` writes it (`fiber_bands_at_csv`), two CMODs.
        std::fs::write(
            d.join("fibers_bands_at.csv"),
            "at_mm,control_mm,step,band,crossing,active,ruptured,pulled_out\n\
             0.5,0.5,20,bottom,10,3,0,0\n0.5,0.5,20,middle,8,1,0,0\n0.5,0.5,20,top,2,0,0,0\n\
             0.5,0.5,20,total,20,4,0,0\n\
             0.8,0.8,31,bottom,12,6,0,1\n0.8,0.8,31,middle,9,3,0,0\n0.8,0.8,31,top,4,1,0,0\n\
             0.8,0.8,31,total,25,10,0,1\n",
        )
        .unwrap();
        let (c, b) = read_bands_at(&d.join("fibers_bands_at.csv"), 0.8).unwrap();
        assert_eq!(c, 0.8);
        assert_eq!(b.crossing, [12.0, 9.0, 4.0]);
        assert_eq!(b.active, [6.0, 3.0, 1.0]);
        assert!(read_bands_at(&d.join("fibers_bands_at.csv"), 1.0).is_none());
        let _ = std::fs::remove_dir_all(&d);
    }
}

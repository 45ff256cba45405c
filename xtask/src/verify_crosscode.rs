//! `cargo xtask verify crosscode --test NAME`: the specimen tests of the LDPM cross-code
//! benchmark (see `ldpmf_driver::verify::crosscode`). Writes `target/verify/crosscode-<test>.csv`
//! (our curve / history), replaces the test's rows of `target/verify/crosscode-summary.csv`
//! (`test,quantity,peers_min,peers_max,ours`) and of its docs copy
//! `docs/verification/crosscode-summary.csv` (the other tests' rows kept in both), and writes a
//! PNG of ours against every peer to `docs/verification/`. The TPB (LDPM + FE end zones) runs on the structural
//! system with `ldpmf_driver::explicit_system` ([`run_tpb`]).

use std::path::{Path, PathBuf};

use ldpmf_driver::explicit::{ExplicitOptions, MassScaling};
use ldpmf_driver::explicit_system::benchmark::{SystemRunOptions, run as run_system};
use ldpmf_driver::history::History;
use ldpmf_driver::plot::{Chart, Series, write_png};
use ldpmf_driver::verify::crosscode::{
    Benchmark, RunOptions, SummaryRow, TestName, default_mass_scaling, modal, our_curve, peers,
    update_summary,
};

/// Arguments of `verify crosscode`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Test: uc-fixed, uc-free, dogbone, uniaxial-strain, free-vibration, tpb.
    #[arg(long)]
    pub test: String,
    /// Benchmark folder.
    #[arg(long, default_value = "../shared/benchmarks/ldpm-crosscode")]
    pub data: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "target/verify")]
    pub out: PathBuf,
    /// Folder for the copies of the summary and plots (default `docs/verification` for a
    /// full run; a run shortened by `--end-time` writes no copies unless this is given, so
    /// that a timing run does not replace the published results).
    #[arg(long)]
    pub docs: Option<PathBuf>,
    /// Selective mass scaling to this stable step, s (default per test; 0 = physical masses).
    #[arg(long)]
    pub target_dt: Option<f64>,
    /// End time, s (default: the deck's total time).
    #[arg(long)]
    pub end_time: Option<f64>,
    /// Output interval, s: the curve's samples, from which the peak load is read (1e-4 s is
    /// 1.5e-3 mm of the TPB's u; at 1e-3 s its samples missed the TPB's peak crest by 2.9 %,
    /// docs/design/explicit-system.md).
    #[arg(long, default_value_t = 1e-4)]
    pub output_every: f64,
    /// Snapshot times, s (comma separated), written as VTU into `<out>/crosscode-<test>-vtu/`.
    #[arg(long, value_delimiter = ',')]
    pub snapshots: Vec<f64>,
    /// Do not run: re-read `<out>/crosscode-<test>.csv` of an earlier run and redo the
    /// comparison, summary rows and plot (run statistics rows are then left out).
    #[arg(long)]
    pub replot: bool,
    /// Mass-proportional damping, 1/s.
    #[arg(long, default_value_t = 0.0)]
    pub damping: f64,
    /// TPB only: `explicit` (default) or `quasi-static` (CMOD-controlled Newton–Krylov,
    /// `ldpmf_driver::quasi_static`; writes `crosscode-tpb-quasi-static.csv` and compares with
    /// the peers and with our explicit curve if `crosscode-tpb.csv` exists).
    #[arg(long, default_value = "explicit")]
    pub solver: String,
    /// Quasi-static: residual tolerance (relative to the load).
    #[arg(long, default_value_t = 1e-3)]
    pub qs_tolerance: f64,
    /// Quasi-static: acceptance tolerance of a stagnating step (the OAS deck accepts up to 0.1).
    #[arg(long, default_value_t = 5e-2)]
    pub qs_acceptance: f64,
    /// Quasi-static: increment cap near the peak, as a fraction of the CMOD (the solver's
    /// `peak_increment_ratio`; 0: off, as in scenarios by default). The default resolves the
    /// TPB peak as steps of 0.004 mm do (docs/design/quasi-static.md, "Step size").
    #[arg(long, default_value_t = 0.04)]
    pub qs_peak_increment_ratio: f64,
    /// Quasi-static: largest CMOD increment, mm.
    #[arg(long, default_value_t = 0.02)]
    pub qs_max_increment: f64,
    /// Quasi-static: fill-reducing ordering of the preconditioner's factor, `auto` (the
    /// smaller of the two, the solver's default), `nd` (nested dissection) or `amd`.
    #[arg(long, default_value = "auto")]
    pub qs_ordering: String,
}

/// The published copies' folder when a full run is made.
const DEFAULT_DOCS: &str = "docs/verification";

impl Args {
    /// Where this run writes the docs copies (None: a shortened run without `--docs`).
    fn docs_dir(&self) -> Option<PathBuf> {
        match (&self.docs, self.end_time) {
            (Some(d), _) => Some(d.clone()),
            (None, None) => Some(PathBuf::from(DEFAULT_DOCS)),
            (None, Some(_)) => None,
        }
    }

    /// `<docs>/<name>` when this run writes docs copies.
    fn docs_file(&self, name: &str) -> Option<PathBuf> {
        self.docs_dir().map(|d| d.join(name))
    }
}

/// Writes a chart as PNG to `path` when there is one (a failure is reported, not fatal).
fn plot_to(chart: &Chart, path: Option<PathBuf>) {
    if let Some(p) = path
        && let Err(e) = write_png(chart, &p, (1000, 700))
    {
        eprintln!("plot: {e}");
    }
}

/// Largest relative difference of the quasi-static TPB peak from our explicit one (issue #6).
const EXPLICIT_PEAK_TOLERANCE: f64 = 0.02;

/// Replaces the rows of `rows`' tests in `<out>/crosscode-summary.csv` and in the docs copy
/// `<docs>/crosscode-summary.csv` (each keeps the rows of the other tests, so one test run from
/// a fresh `target/` does not drop the others from the docs).
fn publish_summary(args: &Args, rows: &[SummaryRow]) -> crate::XResult {
    update_summary(&args.out.join("crosscode-summary.csv"), rows)?;
    if let Some(p) = args.docs_file("crosscode-summary.csv") {
        update_summary(&p, rows)?;
    }
    Ok(())
}

/// The value of row (`test`, `quantity`) of a summary CSV, if the file and the row exist.
fn summary_value(path: &Path, test: &str, quantity: &str) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines().skip(1).find_map(|l| {
        let f: Vec<&str> = l.split(',').collect();
        (f.len() == 5 && f[0] == test && f[1] == quantity)
            .then(|| f[4].parse().ok())
            .flatten()
    })
}

fn tolerance(test: TestName) -> f64 {
    match test {
        TestName::Dogbone => 0.03,
        _ => 0.02,
    }
}

/// Runs one test.
pub fn run(args: Args) -> crate::XResult {
    let test = TestName::parse(&args.test)?;
    if let Some(dt) = args.target_dt
        && !(dt.is_finite() && dt >= 0.0)
    {
        return Err(format!(
            "--target-dt {dt}: must be a finite step >= 0 s (0 = physical masses, e.g. 2e-6)"
        )
        .into());
    }
    std::fs::create_dir_all(&args.out)?;
    match args.docs_dir() {
        Some(d) => std::fs::create_dir_all(d)?,
        None => println!(
            "docs copies (summary, plots) not written: the run is shortened by --end-time \
             (give --docs DIR to write them)"
        ),
    }
    let t0 = std::time::Instant::now();
    let mut bench = Benchmark::build(test, &args.data)?;
    println!(
        "{}: {} nodes, {} facets, {} governing nodes, built in {:.1} s",
        test.dir(),
        bench.model.n_nodes(),
        bench.model.n_facets(),
        bench.constraints.n_governing(),
        t0.elapsed().as_secs_f64()
    );
    if test == TestName::Tpb {
        return match args.solver.as_str() {
            "explicit" => run_tpb(&args, &bench),
            "quasi-static" => run_tpb_quasi_static(&args, &bench),
            other => {
                Err(format!("--solver {other}: unknown; use `explicit` or `quasi-static`").into())
            }
        };
    }
    let results = args.data.join(test.dir()).join("results");
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    // Comparisons against the peers actually made (a run without any must not pass).
    let mut made = 0usize;
    if test == TestName::FreeVibration {
        let modes = modal::natural_frequencies(&bench.model, &bench.constraints, 4)?;
        println!(
            "modal: {} free DOFs, {} iterations, f = {:?} Hz",
            modes.free_dofs, modes.iterations, modes.frequencies_hz
        );
        let fft = peers::read_peers(&results, "_FFT_data.txt")?;
        let mut h = History::new(vec!["mode".into(), "frequency_Hz".into()]);
        for (k, f) in modes.frequencies_hz.iter().enumerate() {
            h.push(vec![(k + 1) as f64, *f])?;
        }
        h.write_csv(&args.out.join("crosscode-free-vibration.csv"))?;
        // First two (bending) modes against the peers' Ux and Uy spectrum peaks of the gauge
        // node (FFT resolution 11.4 Hz).
        for (col, name, ours) in [
            (1usize, "f1_bending_Hz", modes.frequencies_hz[0]),
            (2usize, "f2_bending_Hz", modes.frequencies_hz[1]),
        ] {
            let vals: Vec<f64> = fft
                .iter()
                .filter_map(|p| peers::fft_peak(p, col, 500.0, 3000.0))
                .collect();
            for (p, v) in fft.iter().zip(&vals) {
                println!("  peer {} {name}: {v:.1}", p.name);
            }
            let (lo, hi) = band(&vals);
            check(
                &mut failed,
                &mut made,
                test,
                name,
                lo,
                hi,
                ours,
                tolerance(test),
            );
            rows.push(SummaryRow {
                test: test.dir().into(),
                quantity: name.into(),
                peers_min: lo,
                peers_max: hi,
                ours,
            });
        }
    } else {
        let scaling = match args.target_dt {
            Some(dt) if dt > 0.0 => MassScaling::TargetStep(dt),
            Some(_) => MassScaling::None, // 0 (negative/non-finite rejected above)
            None => default_mass_scaling(test),
        };
        let opts = RunOptions {
            explicit: ExplicitOptions {
                mass_scaling: scaling,
                damping: args.damping,
                ..Default::default()
            },
            end_time: args.end_time,
            output_every: args.output_every,
            snapshots: args.snapshots.clone(),
            snapshot_dir: args.out.join(format!("crosscode-{}-vtu", test.dir())),
        };
        let csv = args.out.join(format!("crosscode-{}.csv", test.dir()));
        let r = if args.replot {
            None
        } else {
            let r = bench.run_explicit(&opts)?;
            println!(
                "explicit: {} steps of {:.3e} s (physical stable x0.9: {:.3e} s; added mass {:.1} %), \
                 wall {:.1} s, {:.2} ms/step, final energy error {:.3} %",
                r.steps,
                r.dt,
                r.dt_physical,
                100.0 * r.added_mass,
                r.wall_s,
                r.ms_per_step,
                r.history
                    .rows
                    .last()
                    .and_then(|x| x.last())
                    .copied()
                    .unwrap_or(f64::NAN)
            );
            r.history.write_csv(&csv)?;
            Some(r)
        };
        let history = match &r {
            Some(r) => r.history.clone(),
            None => History::read_csv(&csv)?,
        };
        let ours = our_curve(test, &history);
        let peer = peers::read_peers(&results, "_data.txt")?;
        // Peers first, ours last (drawn on top).
        let mut series = peer_series(&peer);
        series.push(Series {
            label: "ldpmf (ours)".into(),
            points: ours.clone(),
        });
        let (xl, yl) = match test {
            TestName::Dogbone => ("top displacement u [mm]", "stress [MPa]"),
            _ => ("strain [-]", "stress [MPa]"),
        };
        let chart = Chart {
            title: format!("cross-code {}", test.dir()),
            x_label: xl.into(),
            y_label: yl.into(),
            series,
        };
        plot_to(
            &chart,
            args.docs_file(&format!("crosscode-{}.png", test.dir())),
        );
        let ours_end = ours.iter().map(|p| p.0).fold(0.0, f64::max);
        match test {
            TestName::UniaxialStrain => {
                for eps in [0.005, 0.01, 0.02, 0.03, 0.04] {
                    if eps > ours_end {
                        failed.push(format!(
                            "{} stress_at_strain_{eps}: not compared, our run ended at strain \
                             {ours_end:.4} < {eps} (run to the deck's total time, no --end-time)",
                            test.dir()
                        ));
                        continue;
                    }
                    let vals: Vec<f64> = peer
                        .iter()
                        .filter_map(|p| peers::interpolate(&p.pairs(1, 2), eps))
                        .collect();
                    let (lo, hi) = band(&vals);
                    let o = peers::interpolate(&ours, eps).unwrap_or(f64::NAN);
                    let name = format!("stress_at_strain_{eps}_MPa");
                    check(&mut failed, &mut made, test, &name, lo, hi, o, 0.0);
                    rows.push(SummaryRow {
                        test: test.dir().into(),
                        quantity: name,
                        peers_min: lo,
                        peers_max: hi,
                        ours: o,
                    });
                }
            }
            _ => {
                let vals: Vec<f64> = peer
                    .iter()
                    .map(|p| peers::peak_abs(&p.pairs(1, 2)))
                    .collect();
                for (p, v) in peer.iter().zip(&vals) {
                    println!("  peer {} peak {v:.4} MPa", p.name);
                }
                let (lo, hi) = band(&vals);
                let o = peers::peak_abs(&ours);
                check(
                    &mut failed,
                    &mut made,
                    test,
                    "peak_stress_MPa",
                    lo,
                    hi,
                    o,
                    tolerance(test),
                );
                rows.push(SummaryRow {
                    test: test.dir().into(),
                    quantity: "peak_stress_MPa".into(),
                    peers_min: lo,
                    peers_max: hi,
                    ours: o,
                });
                post_peak_rows(test, &ours, ours_end, &peer, &mut rows);
            }
        }
        // Largest energy-balance error once the external work exceeds 1e-3 of its final value
        // (before that the error is a ratio of vanishing energies).
        let w_ext = history.values("W_ext_Nmm").unwrap_or_default();
        let w_final = w_ext.last().copied().unwrap_or(0.0).abs();
        let err_max = history
            .values("energy_error_percent")
            .unwrap_or_default()
            .into_iter()
            .zip(&w_ext)
            .filter(|(_, w)| w.abs() > 1e-3 * w_final)
            .map(|(e, _)| e)
            .fold(0.0, f64::max);
        // With --replot the step time of the earlier run is kept from the summary file.
        let ms = match &r {
            Some(r) => Some(r.ms_per_step),
            None => std::fs::read_to_string(args.out.join("crosscode-summary.csv"))
                .ok()
                .and_then(|t| {
                    t.lines()
                        .find(|l| l.starts_with(&format!("{},ms_per_step,", test.dir())))
                        .and_then(|l| l.rsplit(',').next()?.parse::<f64>().ok())
                }),
        };
        if let Some(ms) = ms {
            rows.push(SummaryRow {
                test: test.dir().into(),
                quantity: "ms_per_step".into(),
                peers_min: f64::NAN,
                peers_max: f64::NAN,
                ours: ms,
            });
        }
        rows.push(SummaryRow {
            test: test.dir().into(),
            quantity: "energy_error_max_percent".into(),
            peers_min: f64::NAN,
            peers_max: f64::NAN,
            ours: err_max,
        });
        // Acceptance: energy balance error < 1 %.
        if err_max.is_nan() || err_max >= 1.0 {
            failed.push(format!(
                "{} energy_error_max_percent: {err_max:.3} % is not below the acceptance 1 %",
                test.dir()
            ));
        }
    }
    if made == 0 {
        failed.push(format!(
            "{}: no comparison with the peers was made",
            test.dir()
        ));
    }
    publish_summary(&args, &rows)?;
    if failed.is_empty() {
        println!("{}: all within tolerance", test.dir());
        Ok(())
    } else {
        Err(failed.join("; ").into())
    }
}

fn band(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

#[allow(clippy::too_many_arguments)]
fn check(
    failed: &mut Vec<String>,
    made: &mut usize,
    test: TestName,
    q: &str,
    lo: f64,
    hi: f64,
    ours: f64,
    tol: f64,
) {
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        println!("{} {q}: no peer value -> FAIL", test.dir());
        failed.push(format!(
            "{} {q}: no peer value to compare with (peer result files missing or without this \
             quantity; check --data)",
            test.dir()
        ));
        return;
    }
    *made += 1;
    let ok = ours >= lo * (1.0 - tol) && ours <= hi * (1.0 + tol);
    println!(
        "{} {q}: peers {lo:.4}..{hi:.4} (±{:.0} %), ours {ours:.4} -> {}",
        test.dir(),
        100.0 * tol,
        if ok { "PASS" } else { "FAIL" }
    );
    if !ok {
        failed.push(format!(
            "{} {q}: ours {ours:.4} outside {lo:.4}..{hi:.4} ±{:.0} %",
            test.dir(),
            100.0 * tol
        ));
    }
}

/// The TPB: the deck as a structural system (LDPM block, FE end zones, hanging nodes, plates)
/// run with the explicit system solver; load P (N) against the load-point displacement u (mm)
/// compared with every peer: the peak load (peers' band ± 2 %), and the post-peak loads at
/// u = 0.5 and 1.0 mm inside the envelope (min..max) of the peers that reach that u.
fn run_tpb(args: &Args, bench: &Benchmark) -> crate::XResult {
    let test = TestName::Tpb;
    let csv = args.out.join("crosscode-tpb.csv");
    let summary = args.out.join("crosscode-summary.csv");
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    let mut made = 0usize;
    let run = if args.replot {
        None
    } else {
        let t0 = std::time::Instant::now();
        let mut sb = bench.static_system()?;
        println!(
            "tpb system: {} unknowns ({} LDPM, {} FE, {} governing nodes), built in {:.1} s",
            sb.system.n_unknowns(),
            sb.system.layout().n_ldpm,
            sb.system.layout().n_fe,
            sb.system.layout().n_governing,
            t0.elapsed().as_secs_f64()
        );
        let scaling = match args.target_dt {
            Some(dt) if dt > 0.0 => MassScaling::TargetStep(dt),
            Some(_) => MassScaling::None,
            None => default_mass_scaling(test),
        };
        let opts = SystemRunOptions {
            explicit: ExplicitOptions {
                mass_scaling: scaling,
                damping: args.damping,
                ..Default::default()
            },
            end_time: args.end_time,
            output_every: args.output_every,
            progress_every_s: 30.0,
        };
        let r = run_system(bench, &mut sb, &opts)?;
        println!(
            "explicit system: {} unknowns, {} steps of {:.3e} s (physical stable x0.9: {:.3e} s), \
             wall {:.1} s, {:.2} ms/step with {} rayon threads",
            r.unknowns,
            r.steps,
            r.dt,
            r.dt_physical,
            r.wall_s,
            r.ms_per_step,
            rayon_threads()
        );
        for p in &r.parts {
            println!(
                "  part {}: physical {:.4e} t, added {:.4e} t ({:.2} %), physical stable step \
                 {:.3e} s",
                p.part,
                p.physical_t,
                p.added_t,
                100.0 * p.added_t / p.physical_t.max(f64::MIN_POSITIVE),
                p.dt_critical_physical_s
            );
        }
        r.history.write_csv(&csv)?;
        Some(r)
    };
    let history = match &run {
        Some(r) => r.history.clone(),
        None => History::read_csv(&csv)?,
    };
    let u = history.values("u_mm").unwrap_or_default();
    let p = history.values("load_N").unwrap_or_default();
    let ours: Vec<(f64, f64)> = u.iter().copied().zip(p.iter().copied()).collect();
    let results = args.data.join(test.dir()).join("results");
    let peer = peers::read_peers(&results, "_data.txt")?;
    let mut series = peer_series(&peer);
    series.push(Series {
        label: "ldpmf (ours)".into(),
        points: ours.clone(),
    });
    let chart = Chart {
        title: "cross-code tpb".into(),
        x_label: "load-point displacement u [mm]".into(),
        y_label: "load P [N]".into(),
        series,
    };
    plot_to(&chart, args.docs_file("crosscode-tpb.png"));
    // Peak load: compared only once our curve has passed its peak (the last load below 90 %
    // of the largest), otherwise reported as not compared.
    let ours_peak = ours.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
    let u_peak = ours
        .iter()
        .find(|q| q.1 == ours_peak)
        .map_or(f64::NAN, |q| q.0);
    let ours_end = ours.iter().map(|q| q.0).fold(0.0, f64::max);
    let passed = ours.last().is_some_and(|q| q.1 < 0.9 * ours_peak);
    let (vals, (lo, hi)) = tpb_peer_peak_band(&peer);
    for (pc, v) in peer.iter().zip(&vals) {
        println!("  peer {} peak {v:.1} N", pc.name);
    }
    println!(
        "tpb: our peak load {ours_peak:.1} N at u = {u_peak:.4} mm; run ended at u = {ours_end:.4} mm"
    );
    if passed {
        check(
            &mut failed,
            &mut made,
            test,
            "peak_load_N",
            lo,
            hi,
            ours_peak,
            0.02,
        );
    } else {
        failed.push(format!(
            "tpb peak_load_N: not compared, our run ended at u = {ours_end:.4} mm before the \
             load dropped below 90 % of its largest value {ours_peak:.1} N (run longer)"
        ));
    }
    rows.push(SummaryRow {
        test: test.dir().into(),
        quantity: "peak_load_N".into(),
        peers_min: lo,
        peers_max: hi,
        ours: ours_peak,
    });
    tpb_post_peak_rows(
        test,
        test.dir(),
        &ours,
        ours_end,
        &peer,
        &mut failed,
        &mut made,
        &mut rows,
    );
    // Largest energy-balance error once the external work exceeds 1e-3 of its final value.
    let w_ext = history.values("W_ext_Nmm").unwrap_or_default();
    let w_final = w_ext.last().copied().unwrap_or(0.0).abs();
    let max_after = |col: &str| {
        history
            .values(col)
            .unwrap_or_default()
            .into_iter()
            .zip(&w_ext)
            .filter(|(_, w)| w.abs() > 1e-3 * w_final)
            .map(|(e, _)| e)
            .fold(0.0, f64::max)
    };
    let err_max = max_after("energy_error_percent");
    let split_max = max_after("internal_split_error_percent");
    println!(
        "tpb: energy balance error max {err_max:.4} %, internal-work split error max {split_max:.4} %"
    );
    let ms = match &run {
        Some(r) => Some(r.ms_per_step),
        None => std::fs::read_to_string(&summary).ok().and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("tpb,ms_per_step,"))
                .and_then(|l| l.rsplit(',').next()?.parse::<f64>().ok())
        }),
    };
    let mut stat = |q: &str, v: f64| {
        rows.push(SummaryRow {
            test: test.dir().into(),
            quantity: q.into(),
            peers_min: f64::NAN,
            peers_max: f64::NAN,
            ours: v,
        })
    };
    if let Some(ms) = ms {
        stat("ms_per_step", ms);
    }
    if let Some(r) = &run {
        stat("steps", r.steps as f64);
        stat("wall_s", r.wall_s);
        stat("dt_s", r.dt);
        stat("added_mass_percent", 100.0 * r.added_mass);
    }
    stat("energy_error_max_percent", err_max);
    stat("internal_split_error_max_percent", split_max);
    if err_max.is_nan() || err_max >= 1.0 {
        failed.push(format!(
            "tpb energy_error_max_percent: {err_max:.3} % is not below the acceptance 1 %"
        ));
    }
    if made == 0 {
        failed.push("tpb: no comparison with the peers was made".into());
    }
    publish_summary(args, &rows)?;
    if failed.is_empty() {
        println!("tpb: all within tolerance");
        Ok(())
    } else {
        Err(failed.join("; ").into())
    }
}

/// The TPB with the quasi-static solver: CMOD control up to the peers' last load-point
/// displacement (1.485 mm); compared with the peers (peak, P at u = 0.5 and 1.0 mm) and with our
/// explicit curve (peak ratio) when `crosscode-tpb.csv` exists.
fn run_tpb_quasi_static(args: &Args, bench: &Benchmark) -> crate::XResult {
    use ldpmf_driver::quasi_static::{QuasiStaticOptions, QuasiStaticSolver};
    let test = TestName::Tpb;
    let csv = args.out.join("crosscode-tpb-quasi-static.csv");
    let summary = args.out.join("crosscode-summary.csv");
    let t0 = std::time::Instant::now();
    let sb = bench.static_system()?;
    let cmod = sb
        .cmod
        .ok_or("tpb deck: no relative (CMOD) gauge in exporters.inp")?;
    let mut sys = sb.system;
    let ordering = match args.qs_ordering.as_str() {
        "auto" => ldpmf_driver::quasi_static::Ordering::Auto,
        "nd" => ldpmf_driver::quasi_static::Ordering::NestedDissection,
        "amd" => ldpmf_driver::quasi_static::Ordering::Amd,
        other => {
            return Err(format!("--qs-ordering {other}: give `auto`, `nd` or `amd`").into());
        }
    };
    let opts = QuasiStaticOptions {
        ordering,
        control_gauge: cmod,
        target_mm: 3.0,
        initial_increment_mm: 0.002,
        max_increment_mm: args.qs_max_increment,
        peak_increment_ratio: args.qs_peak_increment_ratio,
        min_increment_mm: 1e-4,
        tolerance: args.qs_tolerance,
        acceptance_tolerance: args.qs_acceptance,
        stop_at: Some((sb.deflection, 1.485)),
        ..Default::default()
    };
    let mut solver = QuasiStaticSolver::new(&sys, opts)?;
    let mut history = History::new(
        [
            "step",
            "u_mm",
            "cmod_mm",
            "load_N",
            "W_ext_Nmm",
            "W_elastic_Nmm",
            "W_dissipated_Nmm",
            "energy_error_percent",
            "iterations",
            "krylov",
            "residual",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
    );
    let mut last_print = std::time::Instant::now();
    let result = solver.run(&mut sys, |r, _| {
        let _ = history.push(vec![
            r.step as f64,
            r.gauges[sb.deflection],
            r.gauges[cmod],
            r.reaction_n,
            r.external_work,
            r.elastic_energy,
            r.dissipated_energy,
            r.balance_error_percent(),
            r.iterations as f64,
            r.cg_iterations as f64,
            r.residual,
        ]);
        if last_print.elapsed().as_secs_f64() > 20.0 {
            last_print = std::time::Instant::now();
            eprintln!(
                "  step {} u {:.4} mm CMOD {:.4} mm P {:.1} N ({:.0} s)",
                r.step,
                r.gauges[sb.deflection],
                r.gauges[cmod],
                r.reaction_n,
                t0.elapsed().as_secs_f64()
            );
        }
    });
    let wall = t0.elapsed().as_secs_f64();
    let stats = solver.stats();
    history.write_csv(&csv)?;
    println!("tpb quasi-static: wall {wall:.1} s; {stats:?}");
    if let Err(e) = &result {
        println!("tpb quasi-static stopped: {e}");
    }
    let u = history.values("u_mm").unwrap_or_default();
    let p = history.values("load_N").unwrap_or_default();
    let ours: Vec<(f64, f64)> = u.iter().copied().zip(p.iter().copied()).collect();
    let peer = peers::read_peers(&args.data.join(test.dir()).join("results"), "_data.txt")?;
    let explicit: Option<Vec<(f64, f64)>> = History::read_csv(&args.out.join("crosscode-tpb.csv"))
        .ok()
        .map(|h| {
            let u = h.values("u_mm").unwrap_or_default();
            let p = h.values("load_N").unwrap_or_default();
            u.into_iter().zip(p).collect()
        });
    let mut series = peer_series(&peer);
    if let Some(e) = &explicit {
        series.push(Series {
            label: "ldpmf explicit".into(),
            points: e.clone(),
        });
    }
    series.push(Series {
        label: "ldpmf quasi-static".into(),
        points: ours.clone(),
    });
    let chart = Chart {
        title: "cross-code tpb: quasi-static".into(),
        x_label: "load-point displacement u [mm]".into(),
        y_label: "load P [N]".into(),
        series,
    };
    plot_to(&chart, args.docs_file("crosscode-tpb-quasi-static.png"));
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    let mut made = 0usize;
    let name = "tpb-quasi-static";
    let peak = ours.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
    let end = ours.iter().map(|q| q.0).fold(0.0, f64::max);
    let (_, (lo, hi)) = tpb_peer_peak_band(&peer);
    check(
        &mut failed,
        &mut made,
        test,
        "qs_peak_load_N",
        lo,
        hi,
        peak,
        0.02,
    );
    rows.push(SummaryRow {
        test: name.into(),
        quantity: "peak_load_N".into(),
        peers_min: lo,
        peers_max: hi,
        ours: peak,
    });
    tpb_post_peak_rows(
        test,
        name,
        &ours,
        end,
        &peer,
        &mut failed,
        &mut made,
        &mut rows,
    );
    let mut stat = |q: &str, v: f64| {
        rows.push(SummaryRow {
            test: name.into(),
            quantity: q.into(),
            peers_min: f64::NAN,
            peers_max: f64::NAN,
            ours: v,
        })
    };
    if let Some(e) = &explicit {
        // Issue #6: the quasi-static peak within 2 % of our explicit one (raw samples).
        let ep = e.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
        let diff = 100.0 * (peak / ep - 1.0);
        let verdict = if diff.abs() <= 100.0 * EXPLICIT_PEAK_TOLERANCE {
            "PASS"
        } else {
            failed.push(format!(
                "{name}: peak {peak:.1} N differs from our explicit peak {ep:.1} N by {diff:+.2} % \
                 (tolerance {:.0} %; the explicit curve is {}; its raw peak is a crest of the \
                 load's oscillation as the crack runs, with physical masses too: \
                 docs/verification.md §9)",
                100.0 * EXPLICIT_PEAK_TOLERANCE,
                args.out.join("crosscode-tpb.csv").display()
            ));
            "FAIL"
        };
        println!(
            "tpb: quasi-static peak {peak:.1} N vs our explicit (raw) peak {ep:.1} N: {diff:+.2} % \
             -> {verdict}"
        );
        stat("explicit_raw_peak_N", ep);
        stat("explicit_peak_difference_percent", diff);
        // The explicit run's wall time as its summary row recorded it (the out folder, else the
        // docs copy).
        let docs_summary = args
            .docs_dir()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_DOCS))
            .join("crosscode-summary.csv");
        if let Some(ew) = summary_value(&summary, "tpb", "wall_s")
            .or_else(|| summary_value(&docs_summary, "tpb", "wall_s"))
        {
            println!(
                "tpb: explicit run {ew:.1} s (recorded), quasi-static {wall:.1} s: {:.1} x",
                ew / wall
            );
            stat("explicit_wall_s", ew);
            stat("speedup_vs_explicit", ew / wall);
        }
    }
    let err = history
        .values("energy_error_percent")
        .unwrap_or_default()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    stat("energy_error_max_percent", err);
    stat("wall_s", wall);
    stat("steps", stats.steps as f64);
    stat("corrections", stats.iterations as f64);
    stat("krylov_iterations", stats.cg_iterations as f64);
    stat("factorizations", stats.factorizations as f64);
    stat("relaxed_steps", stats.relaxed_steps as f64);
    stat("worst_accepted_residual", stats.worst_accepted_residual);
    println!(
        "tpb quasi-static: peak {peak:.1} N (peers {lo:.1}..{hi:.1}); ended at u = {end:.4} mm; \
         energy error max {err:.4} %"
    );
    if err >= 1.0 {
        failed.push(format!("{name}: energy balance error {err:.3} % >= 1 %"));
    }
    if made == 0 {
        failed.push(format!("{name}: no comparison with the peers was made"));
    }
    publish_summary(args, &rows)?;
    if let Err(e) = result {
        failed.push(format!("{name}: {e}"));
    }
    if failed.is_empty() {
        println!("{name}: all within tolerance");
        Ok(())
    } else {
        Err(failed.join("; ").into())
    }
}

/// One chart series per peer: columns 1 and 2 of its results file (the test's x and y).
fn peer_series(peer: &[peers::PeerCurve]) -> Vec<Series> {
    peer.iter()
        .map(|p| Series {
            label: p.name.clone(),
            points: p.pairs(1, 2),
        })
        .collect()
}

/// The peers' peak-load band (min, max over the peers' largest loads), N.
fn tpb_peer_peak_band(peer: &[peers::PeerCurve]) -> (Vec<f64>, (f64, f64)) {
    let vals: Vec<f64> = peer
        .iter()
        .map(|p| {
            p.pairs(1, 2)
                .iter()
                .map(|q| q.1)
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let b = band(&vals);
    (vals, b)
}

/// Abscissae after the peak (strain, or the dogbone's displacement in mm) where the stress is
/// compared with the envelope of the peers that reach them; about evenly spaced from past the
/// peers' peaks to near the end of their curves (the shortest full-length peer).
fn post_peak_abscissae(test: TestName) -> &'static [f64] {
    match test {
        TestName::UcFixed => &[0.005, 0.0065, 0.008, 0.0095],
        TestName::UcFree => &[0.003, 0.0035, 0.004, 0.0045],
        TestName::Dogbone => &[0.04, 0.06, 0.08, 0.095],
        _ => &[],
    }
}

/// |stress| of `ours` after the peak against the min … max of the peers that reach each
/// abscissa (no widening), as summary rows; reported, not gated (the gate for these
/// tests is the peak). A point beyond our run's end `end` gets NaN and a note.
fn post_peak_rows(
    test: TestName,
    ours: &[(f64, f64)],
    end: f64,
    peer: &[peers::PeerCurve],
    rows: &mut Vec<SummaryRow>,
) {
    let (mut inside, mut compared) = (0, 0);
    let unit = if test == TestName::Dogbone {
        "u_"
    } else {
        "strain_"
    };
    let suffix = if test == TestName::Dogbone { "mm" } else { "" };
    for &x in post_peak_abscissae(test) {
        let vals: Vec<f64> = peer
            .iter()
            .filter_map(|p| peers::interpolate(&p.pairs(1, 2), x).map(f64::abs))
            .collect();
        let (lo, hi) = band(&vals);
        let o = if x <= end {
            peers::interpolate(ours, x).map_or(f64::NAN, f64::abs)
        } else {
            println!("  post-peak at {unit}{x}{suffix}: not compared, our run ended at {end:.4}");
            f64::NAN
        };
        if o.is_finite() {
            compared += 1;
            let ok = o >= lo && o <= hi;
            inside += usize::from(ok);
            println!(
                "  post-peak at {unit}{x}{suffix}: peers {lo:.3}..{hi:.3} ({} reach it), ours {o:.3} \
                 MPa -> {}",
                vals.len(),
                if ok { "inside" } else { "outside" }
            );
        }
        rows.push(SummaryRow {
            test: test.dir().into(),
            quantity: format!("stress_at_{unit}{x}{suffix}_MPa"),
            peers_min: lo,
            peers_max: hi,
            ours: o,
        });
    }
    if compared > 0 {
        println!(
            "{} post-peak: {inside} of {compared} points inside the peers' envelope",
            test.dir()
        );
    }
}

/// Loads at u = 0.5 and 1.0 mm of `ours` against the peers that reach that u (no widening),
/// as summary rows of `name`; a u beyond our run's end `end` is reported as not compared.
#[allow(clippy::too_many_arguments)]
fn tpb_post_peak_rows(
    test: TestName,
    name: &str,
    ours: &[(f64, f64)],
    end: f64,
    peer: &[peers::PeerCurve],
    failed: &mut Vec<String>,
    made: &mut usize,
    rows: &mut Vec<SummaryRow>,
) {
    for u_at in [0.5, 1.0] {
        let vals: Vec<f64> = peer
            .iter()
            .filter_map(|p| peers::interpolate(&p.pairs(1, 2), u_at))
            .collect();
        let (lo, hi) = band(&vals);
        let q = format!("load_at_u_{u_at}mm_N");
        let o = peers::interpolate(ours, u_at).unwrap_or(f64::NAN);
        if u_at > end {
            failed.push(format!(
                "{name} {q}: not compared, our run ended at u = {end:.4} mm < {u_at} mm"
            ));
        } else {
            check(failed, made, test, &q, lo, hi, o, 0.0);
        }
        rows.push(SummaryRow {
            test: name.into(),
            quantity: q,
            peers_min: lo,
            peers_max: hi,
            ours: o,
        });
    }
}

fn rayon_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

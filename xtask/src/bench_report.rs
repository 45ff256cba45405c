//! Shared pieces of `cargo xtask bench-beams` and `bench-panels` (issue #7;
//! docs/design/bench-paper.md): command-line options, the per-run record (from a fresh run or
//! read back from its folder for `--replot`), statistics and ratio logic, the linear fit of
//! Fig. 6, Markdown helpers and the transcribed tables of the paper (formulation.md §6).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use ldpmf_driver::commands::ensemble::ensemble_series;
use ldpmf_driver::commands::run::{RunSettings, run_scenario_file};
use ldpmf_driver::history::History;
use ldpmf_driver::plot::{
    Chart, PointGroup, ScatterChart, StraightLine, write_png, write_scatter_png,
};
use ldpmf_driver::postprocess::curve;
use ldpmf_driver::postprocess::ensemble::{Curve, ScalarStats, ensemble_curves};
use ldpmf_driver::scenario::Scenario;

/// Options shared by both benches.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Reduced campaign (2 seeds, short control target; docs/design/bench-paper.md).
    #[arg(long)]
    pub quick: bool,
    /// Meso-structures (seeds) per mix (default: 7 beams / 3 panels; 2 with --quick).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// First seed; the seeds are S, S+1, … (default 1).
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Final value of the control gauge, mm (CMOD for beams, central deflection for panels;
    /// default: the scenario's, or the quick value with --quick).
    #[arg(long)]
    pub target_mm: Option<f64>,
    /// Comma-separated mixes (default: all; see the bench's doc for the names).
    #[arg(long, value_delimiter = ',')]
    pub mixes: Option<Vec<String>>,
    /// Report folder (default docs/validation/, or target/bench-quick/ with --quick); the
    /// runs go under target/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads per run (default: all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Runs (seeds of a mix) at the same time (default 1). On the 2-core machine
    /// `--jobs 2 --threads 1` gives the most runs per hour (one facet sweep gains only 12 %
    /// from a second thread, docs/performance.md); results do not depend on it.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Do not run: rebuild the report from the run folders of an earlier bench (same
    /// options).
    #[arg(long)]
    pub replot: bool,
}

impl BenchArgs {
    /// The report folder.
    pub fn report_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            if self.quick {
                PathBuf::from("target/bench-quick")
            } else {
                PathBuf::from("docs/validation")
            }
        })
    }

    /// The folder of the run folders (always under target/).
    pub fn runs_dir(&self, bench: &str) -> PathBuf {
        PathBuf::from("target").join(if self.quick {
            format!("bench-quick/runs-{bench}")
        } else {
            format!("bench-paper/runs-{bench}")
        })
    }

    /// The seeds of one mix.
    pub fn seeds_or(&self, full: usize) -> Vec<u64> {
        let n = self
            .seeds
            .unwrap_or(if self.quick { 2 } else { full })
            .max(1);
        (0..n as u64).map(|k| self.first_seed + k).collect()
    }
}

/// The workspace root (xtask's parent), so that the bench runs from any folder.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// What the bench keeps of one run (`bench_run.ron` in its folder, with the files `ldpmf
/// run` writes).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunMeta {
    /// Mix name.
    pub mix: String,
    /// Seed.
    pub seed: u64,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// The control target asked for, mm.
    pub target_mm: f64,
    /// The solver's message if it stopped before the target; the error if the run did not
    /// start.
    pub error: Option<String>,
}

/// One run: its meta data and its curve.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Meta data.
    pub meta: RunMeta,
    /// Run folder.
    pub dir: PathBuf,
    /// Control abscissa (CMOD or central deflection), mm.
    pub x_mm: Vec<f64>,
    /// Load, N.
    pub load_n: Vec<f64>,
    /// The whole curve as the run wrote it (`curve.csv`; empty if the run did not start), for
    /// the columns besides the abscissa and the load.
    pub curve: History,
}

impl RunRecord {
    /// Largest control value reached, mm (0 without a curve).
    pub fn reached_mm(&self) -> f64 {
        self.x_mm.iter().copied().fold(0.0, f64::max)
    }

    /// The load at control value `at_mm` by first passage (`None`: not reached).
    pub fn load_at(&self, at_mm: f64) -> Option<f64> {
        load_at(&self.x_mm, &self.load_n, at_mm)
    }

    /// Whether the run ended early (solver stop or failure).
    pub fn failed(&self) -> bool {
        self.meta.error.is_some()
    }
}

/// The load of a curve at `at_mm` by first passage with linear interpolation
/// (`postprocess::curve::first_passage`); `None` when not reached. The last sample counts as
/// reached within 1e-9 relative (the solver's round-off at its target).
pub fn load_at(x: &[f64], y: &[f64], at_mm: f64) -> Option<f64> {
    if let (Some(&xl), Some(&yl)) = (x.last(), y.last())
        && x.iter().all(|v| *v < at_mm)
        && (xl - at_mm).abs() <= 1e-9 * at_mm.abs().max(1e-3)
    {
        return Some(yl);
    }
    curve::first_passage(x, y, at_mm).map(|p| p.value)
}

/// Runs `scenario` (already derived for the bench) for one seed into `dir`, or reads the
/// earlier run back with `replot`. Never fails: a run that does not start is recorded with
/// its error and an empty curve.
#[allow(clippy::too_many_arguments)]
pub fn run_one(
    scenario: &Path,
    mix: &str,
    seed: u64,
    target_mm: f64,
    dir: &Path,
    threads: Option<usize>,
    replot: bool,
    abscissa: &str,
) -> RunRecord {
    if replot {
        return read_run(dir, mix, seed, target_mm, abscissa);
    }
    let settings = RunSettings {
        seed: Some(seed),
        out_dir: dir.to_path_buf(),
        threads,
        progress: false,
        target_mm: Some(target_mm),
    };
    let t0 = Instant::now();
    let result = run_scenario_file(scenario, &settings);
    let wall_s = t0.elapsed().as_secs_f64();
    let rec = match result {
        Ok(r) => {
            eprintln!("  {mix} {}", r.one_line());
            let x = r.curve.values(r.abscissa).unwrap_or_default();
            let y = r.curve.values("load_n").unwrap_or_default();
            RunRecord {
                meta: RunMeta {
                    mix: mix.into(),
                    seed,
                    wall_s,
                    target_mm,
                    error: r.solver_error.clone(),
                },
                dir: dir.to_path_buf(),
                x_mm: x,
                load_n: y,
                curve: r.curve.clone(),
            }
        }
        Err(e) => {
            eprintln!("  {mix} seed {seed}: run failed: {e}");
            RunRecord {
                meta: RunMeta {
                    mix: mix.into(),
                    seed,
                    wall_s,
                    target_mm,
                    error: Some(format!("run did not start: {e}")),
                },
                dir: dir.to_path_buf(),
                x_mm: Vec::new(),
                load_n: Vec::new(),
                curve: History::default(),
            }
        }
    };
    let _ = std::fs::create_dir_all(dir);
    if let Ok(text) = ron::ser::to_string_pretty(&rec.meta, ron::ser::PrettyConfig::default()) {
        let _ = std::fs::write(dir.join("bench_run.ron"), text);
    }
    rec
}

/// The mixes named by `--mixes` (`names`, each trimmed) out of `all`, in the order given;
/// `key` is a mix's command-line name, `what` names a mix in the error ("mix", "panel").
pub fn pick_mixes<M: Copy>(
    names: &[String],
    all: &[M],
    key: impl Fn(&M) -> &str,
    what: &str,
) -> Result<Vec<M>, String> {
    names
        .iter()
        .map(|n| {
            all.iter()
                .copied()
                .find(|m| key(m) == n.trim())
                .ok_or_else(|| {
                    format!(
                        "--mixes: unknown {what} `{n}`; give a comma-separated list of {}",
                        all.iter().map(&key).collect::<Vec<_>>().join(", ")
                    )
                })
        })
        .collect()
}

/// Writes the bench's report `md` as `report_dir/<file>`, rewrites the index `paper.md`
/// ([`write_index`]) and says on stderr how many runs took how long (`t_bench`: the bench's
/// start).
pub fn finish_report(
    bench: &str,
    report_dir: &Path,
    file: &str,
    md: &str,
    n_runs: usize,
    t_bench: Instant,
) -> Result<(), String> {
    let path = report_dir.join(file);
    write_file(&path, md)?;
    write_index(report_dir)?;
    eprintln!(
        "{bench}: {n_runs} runs in {:.1} s; report {}",
        t_bench.elapsed().as_secs_f64(),
        path.display()
    );
    Ok(())
}

/// One run of a campaign: a mix's bench scenario, a seed and the control target (mm).
#[derive(Debug, Clone)]
pub struct RunTask {
    /// The mix's derived scenario (`<runs>/<mix>/scenario-bench.ron`).
    pub scenario: PathBuf,
    /// The mix's key (folder name).
    pub mix: String,
    /// The seed.
    pub seed: u64,
    /// Target of the control gauge, mm.
    pub target_mm: f64,
}

/// Runs (or, with `--replot`, reads back) every task with [`run_one`], each into
/// `runs_dir/<mix>/seed-<seed>/`, with the threads and `--replot` of `a`; `abscissa` is the
/// curve column of the control gauge (`cmod_mm` for beams, `deflection_mm` for panels).
/// `--jobs N` workers take the tasks from one queue in order, across the mixes: a worker
/// that is done with a mix's last seed starts the next mix instead of waiting for that mix's
/// slowest run. Returns the runs in task order.
pub fn run_tasks(
    a: &BenchArgs,
    tasks: &[RunTask],
    runs_dir: &Path,
    abscissa: &str,
) -> Vec<RunRecord> {
    let one = |t: &RunTask| {
        run_one(
            &t.scenario,
            &t.mix,
            t.seed,
            t.target_mm,
            &runs_dir.join(&t.mix).join(format!("seed-{}", t.seed)),
            a.threads,
            a.replot,
            abscissa,
        )
    };
    let jobs = if a.replot { 1 } else { a.jobs };
    in_queue_order(jobs, tasks, one)
}

/// `f` of every item, `jobs` workers taking the items from one queue in order; the results in
/// item order (whatever order the workers finished in).
fn in_queue_order<T: Sync, R: Send>(
    jobs: usize,
    items: &[T],
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let jobs = jobs.clamp(1, items.len().max(1));
    if jobs == 1 {
        return items.iter().map(f).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::Mutex::new(Vec::with_capacity(items.len()));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(item) = items.get(k) else { break };
                    let r = f(item);
                    if let Ok(mut d) = done.lock() {
                        d.push((k, r));
                    }
                }
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_by_key(|e| e.0);
    done.into_iter().map(|e| e.1).collect()
}

/// The tasks of one mix: every seed of `seeds` on `scenario` to `target_mm`.
pub fn mix_tasks(scenario: &Path, mix: &str, seeds: &[u64], target_mm: f64) -> Vec<RunTask> {
    seeds
        .iter()
        .map(|&seed| RunTask {
            scenario: scenario.to_path_buf(),
            mix: mix.to_string(),
            seed,
            target_mm,
        })
        .collect()
}

fn read_run(dir: &Path, mix: &str, seed: u64, target_mm: f64, abscissa: &str) -> RunRecord {
    let meta = std::fs::read_to_string(dir.join("bench_run.ron"))
        .ok()
        .and_then(|t| ron::from_str::<RunMeta>(&t).ok())
        .unwrap_or_else(|| RunMeta {
            mix: mix.into(),
            seed,
            wall_s: f64::NAN,
            target_mm,
            error: Some(format!(
                "--replot: {} missing or unreadable (run the bench without --replot first)",
                dir.join("bench_run.ron").display()
            )),
        });
    let curve = History::read_csv(&dir.join("curve.csv")).unwrap_or_default();
    RunRecord {
        meta,
        dir: dir.to_path_buf(),
        x_mm: curve.values(abscissa).unwrap_or_default(),
        load_n: curve.values("load_n").unwrap_or_default(),
        curve,
    }
}

/// Reads `data/scenarios/<file>`, lets `edit` change it, writes it to `dest` (the scenario as
/// the bench runs it; paths absolute).
pub fn derive_scenario(
    source: &Path,
    dest: &Path,
    edit: impl FnOnce(&mut Scenario),
) -> Result<(), String> {
    let mut s = Scenario::from_file(source).map_err(|e| e.to_string())?;
    edit(&mut s);
    let text = s
        .to_ron_string()
        .map_err(|e| format!("{}: cannot serialise the scenario: {e}", source.display()))?;
    if let Some(p) = dest.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    // Written beside and renamed into place, so that a reader (another bench started at the
    // same time) never sees a half-written file.
    let tmp = dest.with_extension(format!("ron.{}.tmp", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| format!("{}: cannot write it: {e}", tmp.display()))?;
    std::fs::rename(&tmp, dest).map_err(|e| format!("{}: cannot write it: {e}", dest.display()))
}

/// Statistics of `values` (`None` when empty or not finite).
pub fn stats(name: &str, values: &[f64]) -> Option<ScalarStats> {
    ScalarStats::of(name, values).ok()
}

/// `mean ± std (n)` or `mean (n = 1)` or `–`.
pub fn fmt_stats(s: &Option<ScalarStats>, digits: usize) -> String {
    match s {
        None => "–".into(),
        Some(s) => match s.std_dev {
            Some(sd) => format!("{:.*} ± {:.*}", digits, s.mean, digits, sd),
            None => format!("{:.*} (n = 1)", digits, s.mean),
        },
    }
}

/// num / den when both are given, finite and den ≠ 0.
pub fn ratio(num: Option<f64>, den: Option<f64>) -> Option<f64> {
    match (num, den) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && b != 0.0 => Some(a / b),
        _ => None,
    }
}

/// A ratio for a table: three digits or `–`.
pub fn fmt_ratio(r: Option<f64>) -> String {
    r.map_or_else(|| "–".into(), |v| format!("{v:.3}"))
}

/// Ours against a reference mean: the ratio and whether it is within `tolerance` (relative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Our mean / the reference mean.
    pub ratio: Option<f64>,
    /// |ratio − 1| ≤ tolerance.
    pub pass: bool,
}

/// Compares our mean with a reference mean (`tolerance` relative, e.g. 0.15).
pub fn compare_mean(ours: Option<f64>, reference: f64, tolerance: f64) -> Comparison {
    let ratio = ratio(ours, Some(reference));
    Comparison {
        ratio,
        pass: ratio.is_some_and(|r| (r - 1.0).abs() <= tolerance),
    }
}

/// Mean of integer counts.
pub fn mean_u32(v: &[u32]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().map(|&c| c as f64).sum::<f64>() / v.len() as f64
}

/// Least-squares line y = slope x + intercept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Slope.
    pub slope: f64,
    /// Intercept.
    pub intercept: f64,
    /// Coefficient of determination R² (1 when the points are on the line; NaN when all y
    /// are equal).
    pub r2: f64,
    /// Points used.
    pub n: usize,
}

/// Fits a line through `points` (x, y); `None` with fewer than two distinct x.
pub fn fit_line(points: &[(f64, f64)]) -> Option<LineFit> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 1e-12 * (1.0 + mx * mx) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = pts
        .iter()
        .map(|p| (p.1 - slope * p.0 - intercept).powi(2))
        .sum();
    Some(LineFit {
        slope,
        intercept,
        r2: if syy > 0.0 {
            1.0 - ss_res / syy
        } else {
            f64::NAN
        },
        n,
    })
}

/// Mean curve and min/max band of the runs of one mix (`postprocess::ensemble`, 200 points
/// to the shortest run), with every run's curve, as PNG and CSV. Returns a Markdown line
/// (the image link or why there is none).
pub fn ensemble_figure(
    runs: &[&RunRecord],
    title: &str,
    x_label: &str,
    dir: &Path,
    stem: &str,
) -> String {
    let usable: Vec<&&RunRecord> = runs.iter().filter(|r| r.x_mm.len() >= 2).collect();
    let curves: Vec<Curve<'_>> = usable
        .iter()
        .map(|r| Curve {
            x: &r.x_mm,
            y: &r.load_n,
        })
        .collect();
    let e = match ensemble_curves(&curves, 200) {
        Ok(e) => e,
        Err(e) => return format!("No curve figure: {e}."),
    };
    let csv = dir.join(format!("{stem}.csv"));
    let text = e.to_csv().replacen(
        "x,mean,min,max,std_dev",
        "x_mm,mean_load_n,min_load_n,max_load_n,std_load_n",
        1,
    );
    if let Err(er) = std::fs::write(&csv, text) {
        return format!("No curve figure: {}: {er}.", csv.display());
    }
    let series = ensemble_series(
        &e,
        format!("mean of {}", e.n_curves),
        usable.iter().map(|r| {
            (
                format!("seed {}", r.meta.seed),
                r.x_mm.as_slice(),
                r.load_n.as_slice(),
            )
        }),
    );
    let chart = Chart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "load [kN]".into(),
        series,
    };
    let png = dir.join(format!("{stem}.png"));
    match write_png(&chart, &png, (900, 600)) {
        Ok(o) => format!(
            "![{title}]({stem}.png) (mean, min/max band to {:.3} mm = the shortest run, and every \
             seed; data `{stem}.csv`){}",
            e.x.last().copied().unwrap_or(0.0),
            if o.labels_drawn {
                ""
            } else {
                "; drawn without text (no usable font)"
            }
        ),
        Err(er) => format!("No curve figure: {er}."),
    }
}

/// Markdown table of the wall times of every run, and the total; `bench_wall_s`: the whole
/// bench's wall time, `None` for a `--replot` (the runs were read back, not timed again).
pub fn wall_time_table(runs: &[RunRecord], bench_wall_s: Option<f64>) -> String {
    let mut s = String::from(
        "| mix | seed | reached mm | target mm | steps | wall s | status |\n|---|---|---|---|---|---|---|\n",
    );
    let mut total = 0.0;
    for r in runs {
        if r.meta.wall_s.is_finite() {
            total += r.meta.wall_s;
        }
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {} | {} | {:.1} | {} |",
            r.meta.mix,
            r.meta.seed,
            r.reached_mm(),
            r.meta.target_mm,
            r.x_mm.len(),
            r.meta.wall_s,
            r.meta
                .error
                .as_deref()
                .map_or_else(|| "ok".to_string(), |e| format!("stopped: {}", one_line(e)))
        );
    }
    let whole = match bench_wall_s {
        Some(w) => format!(
            "whole bench (runs, calibration, post-processing, report): **{w:.1} s** ({:.1} min)",
            w / 60.0
        ),
        None => "report rebuilt with `--replot` from the runs' folders (the wall times are \
                 those the runs recorded; runs made with `--jobs N` overlap in time)"
            .to_string(),
    };
    let _ = writeln!(
        s,
        "\nSum of the run wall times: **{total:.1} s** ({:.1} min); {whole}.",
        total / 60.0
    );
    s
}

/// The first line of a message, without `|` (for a Markdown cell).
pub fn one_line(s: &str) -> String {
    s.lines().next().unwrap_or("").replace('|', "/")
}

/// The machine's load average over the last minute (Linux), for the report.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Writes `text` to `path`, creating the folder.
pub fn write_file(path: &Path, text: &str) -> Result<(), String> {
    if let Some(p) = path.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write it: {e}", path.display()))
}

/// Writes `paper.md` in `dir`: the links to the beams and panels sections that exist.
pub fn write_index(dir: &Path) -> Result<(), String> {
    let mut s = String::from(
        "# Validation against Jin et al. (2016): the paper's campaign\n\n\
         Written by `cargo xtask bench-beams` and `cargo xtask bench-panels` \
         (docs/design/bench-paper.md). Each bench rewrites only its own file:\n\n",
    );
    for (file, what) in [
        (
            "paper-beams.md",
            "EN 14651 beams (paper §3–5, Tables 5–7, Fig. 6)",
        ),
        ("paper-panels.md", "round panels (paper §6, ASTM C1550)"),
    ] {
        if dir.join(file).exists() {
            let _ = writeln!(s, "- [{what}]({file})");
        } else {
            let _ = writeln!(s, "- {what}: not run yet");
        }
    }
    write_file(&dir.join("paper.md"), &s)
}

/// A scatter plot of point groups (one colour each) with each group's least-squares line
/// ([`fit_line`]), as PNG ([`write_scatter_png`]; text left out when no font is usable).
pub fn scatter(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let chart = ScatterChart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        groups: groups
            .iter()
            .map(|(label, points)| PointGroup {
                label: label.clone(),
                points: points.clone(),
                line: fit_line(points).map(|f| StraightLine {
                    slope: f.slope,
                    intercept: f.intercept,
                }),
            })
            .collect(),
    };
    write_scatter_png(&chart, path, (900, 600))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// Fibers bridging the crack per band in the paper (formulation.md §6).
#[derive(Debug, Clone, Copy)]
pub struct PaperCounts {
    /// The paper's mix name.
    pub mix: &'static str,
    /// Bottom third.
    pub bottom: &'static [u32],
    /// Middle third.
    pub middle: &'static [u32],
    /// Top third.
    pub top: &'static [u32],
}

impl PaperCounts {
    /// The counts of band `k` (0 bottom, 1 middle, 2 top).
    pub fn band(&self, k: usize) -> &'static [u32] {
        match k {
            0 => self.bottom,
            1 => self.middle,
            _ => self.top,
        }
    }
}

/// Table 5 of Jin et al. (2016): experiments, specimens #1–#7 (formulation.md §6).
pub const TABLE5: [PaperCounts; 4] = [
    PaperCounts {
        mix: "SF-20",
        bottom: &[8, 10, 22, 18, 12, 15, 18],
        middle: &[9, 15, 17, 9, 11, 13, 14],
        top: &[15, 16, 23, 4, 13, 24, 25],
    },
    PaperCounts {
        mix: "SF-35",
        bottom: &[12, 17, 15, 15, 19, 15, 28],
        middle: &[5, 28, 12, 15, 15, 12, 22],
        top: &[19, 12, 21, 22, 14, 27, 25],
    },
    PaperCounts {
        mix: "MS2-5",
        bottom: &[24, 18, 28, 29, 32, 18, 25],
        middle: &[34, 13, 20, 21, 34, 15, 23],
        top: &[21, 18, 25, 24, 30, 26, 24],
    },
    PaperCounts {
        mix: "MS2-10",
        bottom: &[67, 31, 21, 25, 37, 38, 37],
        middle: &[47, 39, 27, 38, 40, 30, 37],
        top: &[37, 34, 34, 40, 49, 46, 40],
    },
];

/// Table 6 of Jin et al. (2016): the paper's simulations (SF: 14 meso-structures, MS2: 7;
/// formulation.md §6).
pub const TABLE6: [PaperCounts; 4] = [
    PaperCounts {
        mix: "SF-20",
        bottom: &[17, 12, 10, 16, 15, 8, 17, 10, 11, 28, 21, 21, 19, 12],
        middle: &[17, 11, 21, 14, 15, 14, 16, 18, 15, 9, 18, 15, 20, 16],
        top: &[11, 13, 12, 9, 5, 13, 10, 9, 12, 14, 9, 4, 12, 19],
    },
    PaperCounts {
        mix: "SF-35",
        bottom: &[25, 31, 20, 27, 29, 19, 33, 27, 28, 24, 35, 25, 21, 16],
        middle: &[22, 23, 31, 26, 32, 31, 37, 26, 25, 22, 27, 28, 29, 29],
        top: &[22, 16, 23, 27, 19, 10, 16, 15, 17, 19, 19, 21, 19, 20],
    },
    PaperCounts {
        mix: "MS2-5",
        bottom: &[18, 25, 24, 27, 26, 27, 23],
        middle: &[26, 28, 23, 29, 24, 20, 22],
        top: &[12, 24, 13, 22, 17, 11, 20],
    },
    PaperCounts {
        mix: "MS2-10",
        bottom: &[37, 43, 37, 44, 44, 43, 50],
        middle: &[36, 33, 43, 38, 40, 42, 57],
        top: &[38, 40, 39, 40, 33, 32, 38],
    },
];

/// One row of Table 7 of Jin et al. (2016) (formulation.md §6).
#[derive(Debug, Clone, Copy)]
pub struct Table7Row {
    /// The paper's test name.
    pub test: &'static str,
    /// CMOD, mm.
    pub cmod_mm: f64,
    /// FPZ width, mm.
    pub width_mm: f64,
    /// Facets in the FPZ.
    pub facets: u32,
    /// Total power, J/s.
    pub power_j_per_s: f64,
}

/// Table 7 of Jin et al. (2016): the fracture process zone at CMOD 0.1 and 1.0 mm.
pub const TABLE7: [Table7Row; 10] = [
    t7("plain", 0.1, 75.5, 6050, 93.3),
    t7("plain", 1.0, 36.1, 1934, 36.9),
    t7("SF-20", 0.1, 75.6, 5566, 85.1),
    t7("SF-20", 1.0, 76.2, 4876, 90.1),
    t7("SF-35", 0.1, 80.8, 6866, 79.7),
    t7("SF-35", 1.0, 73.8, 6170, 126.4),
    t7("MS2-5", 0.1, 84.3, 6664, 99.4),
    t7("MS2-5", 1.0, 38.4, 2648, 56.7),
    t7("MS2-10", 0.1, 82.2, 6180, 89.7),
    t7("MS2-10", 1.0, 65.8, 3108, 43.4),
];

const fn t7(test: &'static str, cmod_mm: f64, width_mm: f64, facets: u32, p: f64) -> Table7Row {
    Table7Row {
        test,
        cmod_mm,
        width_mm,
        facets,
        power_j_per_s: p,
    }
}

/// The Table 7 row of `test` at `cmod_mm`.
pub fn table7(test: &str, cmod_mm: f64) -> Option<&'static Table7Row> {
    TABLE7
        .iter()
        .find(|r| r.test == test && (r.cmod_mm - cmod_mm).abs() < 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table6_comparison_pass_and_fail() {
        // Table 6 SF-20 bottom: mean 15.5.
        let t6 = mean_u32(TABLE6[0].bottom);
        assert!((t6 - 217.0 / 14.0).abs() < 1e-12);
        let pass = compare_mean(Some(17.0), t6, 0.15);
        assert!(pass.pass && (pass.ratio.unwrap() - 17.0 / t6).abs() < 1e-12);
        // 15 % above exactly passes; 16 % above fails; none fails.
        assert!(compare_mean(Some(1.15 * t6), t6, 0.15).pass);
        assert!(!compare_mean(Some(1.16 * t6), t6, 0.15).pass);
        assert!(!compare_mean(Some(0.84 * t6), t6, 0.15).pass);
        assert!(!compare_mean(None, t6, 0.15).pass);
        // Table 5 and Table 6 sizes as the paper gives them.
        for (t5, t6) in TABLE5.iter().zip(&TABLE6) {
            assert_eq!(t5.mix, t6.mix);
            for k in 0..3 {
                assert_eq!(t5.band(k).len(), 7);
                assert_eq!(
                    t6.band(k).len(),
                    if t6.mix.starts_with("SF") { 14 } else { 7 }
                );
            }
        }
        assert!((mean_u32(TABLE5[3].bottom) - 256.0 / 7.0).abs() < 1e-12);
    }

    #[test]
    fn ratio_logic() {
        assert_eq!(ratio(Some(3.0), Some(2.0)), Some(1.5));
        assert_eq!(ratio(Some(3.0), Some(0.0)), None);
        assert_eq!(ratio(None, Some(2.0)), None);
        assert_eq!(ratio(Some(f64::NAN), Some(2.0)), None);
        assert_eq!(fmt_ratio(None), "–");
        assert_eq!(fmt_ratio(Some(2.0 / 3.0)), "0.667");
        // Table 7: plain narrows, SF-20 stays wide.
        let p = ratio(
            table7("plain", 1.0).map(|r| r.width_mm),
            table7("plain", 0.1).map(|r| r.width_mm),
        )
        .unwrap();
        assert!((p - 36.1 / 75.5).abs() < 1e-12);
        let s = ratio(
            table7("SF-20", 1.0).map(|r| r.width_mm),
            table7("SF-20", 0.1).map(|r| r.width_mm),
        )
        .unwrap();
        assert!(s > 1.0 && p < 0.5);
        assert!(table7("plain", 0.5).is_none());
    }

    #[test]
    fn load_at_first_passage_and_target_round_off() {
        let x = [0.0, 0.5, 1.0, 0.9, 1.5];
        let y = [0.0, 10.0, 20.0, 18.0, 30.0];
        assert_eq!(load_at(&x, &y, 0.75), Some(15.0));
        assert_eq!(load_at(&x, &y, 2.0), None);
        // A run that stops 2e-16 short of its target reads its last sample.
        let x = [0.0, 0.4999999999999998];
        assert_eq!(load_at(&x, &[0.0, 7.0], 0.5), Some(7.0));
    }

    #[test]
    fn queue_returns_every_result_once_in_item_order() {
        // Items that take longer the earlier they come, so the workers finish out of order.
        let items: Vec<u64> = (0..12).collect();
        let slow = |&k: &u64| {
            std::thread::sleep(std::time::Duration::from_millis(2 * (12 - k)));
            10 * k
        };
        let want: Vec<u64> = items.iter().map(|k| 10 * k).collect();
        for jobs in [1, 2, 3, 20] {
            assert_eq!(in_queue_order(jobs, &items, slow), want, "jobs {jobs}");
        }
        assert!(in_queue_order(2, &[] as &[u64], slow).is_empty());
    }

    #[test]
    fn line_fit() {
        let f = fit_line(&[(1.0, 3.0), (2.0, 5.0), (4.0, 9.0)]).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-12 && (f.intercept - 1.0).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12 && f.n == 3);
        let g = fit_line(&[(0.0, 0.0), (1.0, 2.0), (2.0, 1.0)]).unwrap();
        assert!((g.slope - 0.5).abs() < 1e-12 && g.r2 < 1.0);
        assert!(fit_line(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
        assert!(fit_line(&[(1.0, 1.0)]).is_none());
    }
}

//! `cargo xtask bench-geometry`: wall-clock time of meso-structure generation (generate +
//! tessellate + cells + fibers + crossings) per stage, and peak memory, for the EN 14651 beam
//! (paper mix, SF-35; goal <= 1 s on one thread) and the large round panel (800 x 75 mm, SF;
//! goal <= 3 s). Each case runs in a child process of its own (this program with `--case`) so
//! that its peak resident memory (VmHWM of /proc/self/status) is its own. Writes
//! `target/bench/geometry.csv`; fails when a case is over its goal.

use std::path::{Path, PathBuf};
use std::process::Command;

use ldpmf_driver::scenario::Scenario;
use ldpmf_geometry::mesostructure::{Mesostructure, StageTimes};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of the scenario files.
    #[arg(long, default_value = "data/scenarios")]
    pub scenarios: PathBuf,
    /// Threads of the rayon pool (the goals are for 1).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Runs per case; the fastest run is reported (and the median).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Internal: run one scenario file in this process and print one result line.
    #[arg(long, hide = true)]
    pub case: Option<PathBuf>,
}

/// The benchmark cases: scenario file, goal in seconds.
const CASES: [(&str, f64); 2] = [("en14651_sf35.ron", 1.0), ("round_panel_800_sf.ron", 3.0)];

/// Peak resident set size of this process, kB (VmHWM), or 0 where /proc is unavailable.
fn peak_memory_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

fn stage_fields(t: &StageTimes) -> [f64; 9] {
    [
        t.surface,
        t.sizes,
        t.packing,
        t.delaunay,
        t.tessellation,
        t.cells,
        t.fibers,
        t.crossings,
        t.total,
    ]
}

const STAGES: [&str; 9] = [
    "surface",
    "sizes",
    "packing",
    "delaunay",
    "tessellation",
    "cells",
    "fibers",
    "crossings",
    "total",
];

/// Child mode: generate `path` `repeat` times, print `RESULT` lines.
fn run_case(path: &Path, threads: usize, repeat: usize) -> crate::XResult {
    let scenario = Scenario::from_file(path)?;
    let spec = scenario.mesostructure_spec();
    let mut runs = Vec::new();
    let mut counts = String::new();
    for _ in 0..repeat.max(1) {
        let m = Mesostructure::generate_in_pool(&spec, threads)?;
        let s = &m.summary;
        counts = format!(
            "{} {} {} {} {} {}",
            s.particles, s.surface_nodes, s.tetrahedra, s.facets, s.fibers, s.crossings
        );
        runs.push(stage_fields(&s.times));
    }
    runs.sort_by(|a, b| a[8].total_cmp(&b[8]));
    let best = runs[0];
    let median = runs[runs.len() / 2][8];
    let stages: Vec<String> = best.iter().map(|t| format!("{t:.6}")).collect();
    println!(
        "RESULT {} {median:.6} {} {}",
        stages.join(" "),
        counts,
        peak_memory_kb()
    );
    Ok(())
}

/// Runs the benchmark.
pub fn run(args: Args) -> crate::XResult {
    if let Some(path) = &args.case {
        return run_case(path, args.threads, args.repeat);
    }
    let exe = std::env::current_exe()?;
    let mut csv = format!(
        "case,threads,{},median_total_s,goal_s,particles,surface_nodes,tetrahedra,facets,fibers,\
         crossings,peak_memory_mb\n",
        STAGES.map(|s| format!("{s}_s")).join(",")
    );
    let mut over = Vec::new();
    println!(
        "meso-structure generation, {} thread(s), best of {} runs (s):",
        args.threads, args.repeat
    );
    println!(
        "{:<26} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>9}",
        "case",
        "surface",
        "sizes",
        "packing",
        "delaunay",
        "tessel.",
        "cells",
        "fibers",
        "crossing",
        "total",
        "goal",
        "peak MB"
    );
    for (file, goal) in CASES {
        let path = args.scenarios.join(file);
        let output = Command::new(&exe)
            .arg("bench-geometry")
            .arg("--case")
            .arg(&path)
            .arg("--threads")
            .arg(args.threads.to_string())
            .arg("--repeat")
            .arg(args.repeat.to_string())
            .env("RAYON_NUM_THREADS", args.threads.to_string())
            .output()?;
        if !output.status.success() {
            return Err(format!(
                "bench-geometry: case {} failed: {}",
                path.display(),
                String::from_utf8_lossy(&output.stderr)
            )
            .into());
        }
        let stdout = String::from_utf8_lossy(&output.stdout);
        let line = stdout
            .lines()
            .find(|l| l.starts_with("RESULT "))
            .ok_or_else(|| format!("bench-geometry: case {file} printed no result"))?;
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()?;
        // 9 stage times, median, 6 counts, peak kB.
        if v.len() != 17 {
            return Err(format!("bench-geometry: malformed result line {line:?}").into());
        }
        let total = v[8];
        let peak_mb = v[16] / 1024.0;
        println!(
            "{:<26} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>6.1} {:>9.1}",
            file, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], total, goal, peak_mb
        );
        println!(
            "{:<26} {} particles, {} surface nodes, {} tets, {} facets, {} fibers, {} crossings; median total {:.3} s",
            "", v[10], v[11], v[12], v[13], v[14], v[15], v[9]
        );
        let stages: Vec<String> = v[..9].iter().map(|t| format!("{t:.6}")).collect();
        csv.push_str(&format!(
            "{file},{},{},{:.6},{goal},{},{},{},{},{},{},{peak_mb:.1}\n",
            args.threads,
            stages.join(","),
            v[9],
            v[10],
            v[11],
            v[12],
            v[13],
            v[14],
            v[15]
        ));
        if total > goal {
            over.push(format!("{file}: {total:.3} s > {goal} s"));
        }
    }
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("target")
        .join("bench");
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("geometry.csv"), csv)?;
    println!("wrote {}", out.join("geometry.csv").display());
    if over.is_empty() {
        println!("bench-geometry: all cases within their goals");
        Ok(())
    } else {
        Err(format!("bench-geometry: over the goal: {}", over.join("; ")).into())
    }
}

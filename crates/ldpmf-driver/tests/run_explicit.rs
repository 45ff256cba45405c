//! `ldpmf run` with `solver: Explicit(...)` (docs/design/explicit-run.md) on the tiny plain
//! beam of data/scenarios/explicit_test_beam.ron (the beam of quasi_static_test_beam.ron,
//! loaded at 2 mm/s after a 0.5 ms velocity ramp, CMOD to 4e-4 mm: elastic).
//!
//! Physics checked against the same beam run quasi-statically through the same command: the
//! load–deflection curve of the explicit run is straight with the elastic slope of the
//! quasi-static first step (least-squares slope within 3 %), the energy balance error stays
//! below 1 %, the kinetic energy is a small part of the external work at the end (quasi-static
//! loading). Also: every output is written, the outputs "at CMOD x" are taken at the first
//! recorded state at or beyond x, curve.csv has the same bytes with 1 and 2 threads, and bad
//! explicit settings (data/bad/scenario_explicit_*.ron) are reported with their field.

mod common;

use std::path::{Path, PathBuf};

use common::{BEAM_RUN_FILES, assert_files_written, data, scratch};
use ldpmf_driver::commands::run::{RunReport, RunSettings, SolverKind, run_scenario_file};
use ldpmf_driver::history::History;
use ldpmf_driver::quasi_static::QuasiStaticOptions;
use ldpmf_driver::scenario::{Control, QuasiStaticRun, Scenario, SolverSpec};

fn settings(out: PathBuf, threads: usize) -> RunSettings {
    RunSettings {
        seed: None,
        out_dir: out,
        threads: Some(threads),
        progress: false,
        target_mm: None,
    }
}

/// The elastic slope dP/dλ (N/mm) of the first quasi-static step of the same beam: the
/// scenario with `solver: QuasiStatic(control: Cmod, ...)` and one step of CMOD 1e-4 mm.
fn quasi_static_elastic_slope(dir: &Path) -> f64 {
    let mut sc = Scenario::from_file(&data("scenarios/explicit_test_beam.ron")).unwrap();
    sc.solver = Some(SolverSpec::QuasiStatic(QuasiStaticRun {
        control: Control::Cmod,
        target_mm: 1e-4,
        options: QuasiStaticOptions {
            initial_increment_mm: 1e-4,
            max_increment_mm: 1e-4,
            ..QuasiStaticOptions::default()
        },
    }));
    sc.outputs.no_vtu = true;
    sc.outputs.fpz_at_mm.clear();
    let p = dir.join("quasi_static.ron");
    std::fs::write(&p, sc.to_ron_string().unwrap()).unwrap();
    let r = run_scenario_file(&p, &settings(dir.join("qs"), 2)).unwrap();
    assert!(r.solver_error.is_none(), "{:?}", r.solver_error);
    assert_eq!(r.solver, SolverKind::QuasiStatic);
    let load = r.curve.values("load_n").unwrap();
    let lambda = r.curve.values("lambda_mm").unwrap();
    load[0] / lambda[0]
}

/// Least-squares slope of `y` on `x` (with intercept).
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn run_explicit_test_beam_elastic_slope_energy_outputs_same_bits_1_2_threads() {
    let t0 = std::time::Instant::now();
    let dir = scratch("run_explicit", "beam");
    let scenario = data("scenarios/explicit_test_beam.ron");
    let reports: Vec<RunReport> = [1, 2]
        .iter()
        .map(|&t| {
            let r =
                run_scenario_file(&scenario, &settings(dir.join(format!("out{t}")), t)).unwrap();
            assert!(r.solver_error.is_none(), "{:?}", r.solver_error);
            r
        })
        .collect();
    let r = &reports[0];
    assert_eq!(r.solver, SolverKind::Explicit);
    let x = r.explicit.as_ref().expect("explicit statistics");
    let out = dir.join("out1");

    // Every output file.
    assert_files_written(&out, &BEAM_RUN_FILES);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for s in [
        "explicit central differences",
        "added mass",
        "W_kin/W_ext",
        "energy balance",
        "Wall times",
    ] {
        assert!(summary.contains(s), "summary.md lacks {s:?}:\n{summary}");
    }
    let written = std::fs::read_to_string(out.join("scenario.ron")).unwrap();
    assert!(written.contains("Explicit"), "{written}");

    // The curve reaches the target; the recorded steps are time-step indices.
    let h = History::read_csv(&out.join("curve.csv")).unwrap();
    assert_eq!(h.rows.len(), r.curve.rows.len());
    let cmod = h.values("cmod_mm").unwrap();
    let lambda = h.values("lambda_mm").unwrap();
    let load = h.values("load_n").unwrap();
    let time = h.values("time_s").unwrap();
    let step = h.values("step").unwrap();
    let target = 4e-4;
    let last = *cmod.last().unwrap();
    assert!(last >= target && last < 1.1 * target, "last CMOD {last}");
    assert!(cmod[..cmod.len() - 1].iter().all(|c| *c < target));
    for (s, t) in step.iter().zip(&time) {
        assert!(
            (s * x.dt_s - t).abs() <= 1e-9 * t.max(x.dt_s),
            "step {s} at t {t}"
        );
    }
    assert_eq!(*step.last().unwrap() as u64 + 1, x.steps);
    // Without mass scaling the step is the physical stable step x 0.9.
    assert_eq!(x.added_mass_percent, 0.0);
    assert!((x.dt_s - x.dt_physical_s).abs() <= 1e-15);

    // Outputs at CMOD 2e-4 mm: the first recorded state at or beyond it.
    assert_eq!(r.fpz.len(), 1);
    let f = &r.fpz[0];
    assert_eq!(f.at_mm, 2e-4);
    let k = step.iter().position(|s| *s as usize == f.step).unwrap();
    assert!((cmod[k] - f.control_mm).abs() <= 1e-9 * f.control_mm);
    assert!(cmod[k] >= 2e-4 && cmod[k - 1] < 2e-4);

    // Elastic slope against the quasi-static first step, over the records past half the
    // final deflection (after the velocity ramp, 0.5 ms).
    let k_qs = quasi_static_elastic_slope(&dir);
    let from = lambda
        .iter()
        .position(|l| *l >= 0.5 * lambda.last().unwrap())
        .unwrap();
    let k_ex = slope(&lambda[from..], &load[from..]);
    let rel = k_ex / k_qs - 1.0;
    println!(
        "elastic slope: explicit {k_ex:.1} N/mm ({} records), quasi-static {k_qs:.1} N/mm, {:+.3} %",
        lambda.len() - from,
        100.0 * rel
    );
    assert!(rel.abs() < 0.03, "slope {k_ex} vs {k_qs}");
    // Straight: every recorded secant past the ramp within 3 % of the quasi-static slope.
    for i in from..lambda.len() {
        let s = load[i] / lambda[i] / k_qs - 1.0;
        assert!(s.abs() < 0.03, "secant at record {i}: {:+.3} %", 100.0 * s);
    }

    // Energies: balance below 1 %, kinetic energy small at the end.
    println!(
        "energy balance max {:.4} %, final {:.4} %; W_kin/W_ext max {:.3e}, final {:.3e}; {} \
         steps of {:.3e} s, {:.2} ms/step",
        x.balance_error_max_percent,
        x.balance_error_final_percent,
        x.kinetic_to_external_max,
        x.kinetic_to_external_final,
        x.steps,
        x.dt_s,
        x.ms_per_step
    );
    assert!(x.balance_error_max_percent < 1.0);
    assert!(x.kinetic_to_external_final < 0.02);
    let bal = h.values("balance_error_percent").unwrap();
    assert!(bal.last().unwrap().abs() < 1.0);

    // Same bits with 1 and 2 threads.
    for f in ["curve.csv", "fpz.csv"] {
        let a = std::fs::read(dir.join("out1").join(f)).unwrap();
        let b = std::fs::read(dir.join("out2").join(f)).unwrap();
        assert_eq!(a, b, "{f} differs between 1 and 2 threads");
    }
    println!("test wall time {:.1} s", t0.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The error message of running data/bad/`name`; the run must fail and name the file.
fn error_of(name: &str) -> String {
    let out = scratch("run_explicit", name);
    let e = match run_scenario_file(&data(&format!("bad/{name}")), &settings(out.clone(), 1)) {
        Ok(_) => panic!("{name}: the run should have failed"),
        Err(e) => e.to_string(),
    };
    let _ = std::fs::remove_dir_all(&out);
    assert!(e.contains(name), "{name}: the file is not named: {e}");
    e
}

fn has(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "missing {p:?} in: {e}");
    }
}

#[test]
fn run_explicit_bad_settings_name_the_field() {
    has(
        &error_of("scenario_explicit_negative_rate.ron"),
        &["solver.Explicit.loading_rate_mm_per_s", "-2", "> 0"],
    );
    has(
        &error_of("scenario_explicit_unknown_field.ron"),
        &[
            "loading_speed_mm_per_s",
            "line 10",
            "unknown fields are not allowed",
        ],
    );
    has(
        &error_of("scenario_explicit_zero_record.ron"),
        &["solver.Explicit.record_every", "Steps(0)", "> 0"],
    );
    has(
        &error_of("scenario_explicit_bad_time_step.ron"),
        &["solver.Explicit.target_time_step_s", "-0.000001", "> 0"],
    );
    has(
        &error_of("scenario_explicit_negative_damping.ron"),
        &["solver.Explicit.damping_per_s", "-10", ">= 0"],
    );
    // Needs the model (the stable step): fails after the set-up, before the first step.
    has(
        &error_of("scenario_explicit_step_limit.ron"),
        &["solver.Explicit.max_steps", "100", "raise `max_steps`"],
    );
}

/// The explicit scenarios in data/scenarios read and validate for a run.
#[test]
fn run_explicit_scenarios_in_data_read_and_validate() {
    for name in [
        "explicit_test_beam.ron",
        "explicit_test_beam_peak.ron",
        "explicit_test_beam_peak_mass_scaled.ron",
        "explicit_test_beam_peak_quasi_static.ron",
    ] {
        let p = data(&format!("scenarios/{name}"));
        let s = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
        s.validate_for_run(&p).unwrap_or_else(|e| panic!("{e}"));
    }
}

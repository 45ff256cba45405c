//! `ldpmf run` end to end on a tiny notched beam (90 x 25 x 32 mm, CMOD to 0.1 mm): every
//! output file is written, the EN 14651 table agrees with the curve (f_L recomputed here from
//! curve.csv by the EN 14651 §9 definition), and curve.csv has the same bytes with 1 and 2
//! threads. With fibers the quasi-static solver stops early today (no convergence at the onset
//! of cracking, docs/user-guide.md): the second test checks that the command then writes
//! everything up to the last converged step and exits with the solver's message.

mod common;

use std::path::{Path, PathBuf};

use common::{BEAM_RUN_FILES, assert_files_written, data, scratch};
use ldpmf_driver::commands::run::{RunSettings, run_scenario_file};
use ldpmf_driver::history::History;

/// Writes the tiny-beam scenario into `dir` and returns its path: plain, or with fibers 20 x
/// 0.5 mm at V_f 0.5 % (a matching SF-like fiber material) and solver options that give up
/// quickly.
fn tiny_scenario(dir: &Path, fibers: bool) -> PathBuf {
    let fiber = "(
        name: \"SF-20mm\",
        elastic_modulus_mpa: 210000.0,
        section: Diameter(0.5),
        length_mm: 20.0,
        tensile_strength_mpa: 1100.0,
        bond_friction_mpa: 6.0,
        debond_energy_n_per_mm: 0.005,
        slip_hardening: 0.0,
        k_sp: 6.2,
        k_sp_sigma_t_mpa: Some(150.0),
        k_sn: 0.5,
        k_rup: 0.0,
    )";
    std::fs::write(dir.join("fiber.ron"), fiber).unwrap();
    let text = format!(
        "(
    description: \"tiny fiber beam for the run tests\",
    specimen: NotchedPrism(length_mm: 90.0, width_mm: 25.0, height_mm: 32.0,
                           notch_width_mm: 2.0, notch_depth_mm: 6.0),
    mix: (cement_kg_m3: 357.0, water_cement_ratio: 0.49, air_fraction: 0.25,
          grading: Fuller(min_diameter_mm: 6.0, max_diameter_mm: 12.0, exponent: 0.5)),
    {}
    seed: 11,
    material: {:?},
    test: Beam(span_mm: 80.0),
    solver: QuasiStatic(control: Cmod, target_mm: 0.1,
                        options: (initial_increment_mm: 0.005, max_increment_mm: 0.02{})),
    outputs: (fpz_at_mm: [0.05, 0.1], vtu_at_mm: [0.05]),
)",
        if fibers {
            "fibers: (length_mm: 20.0, diameter_mm: 0.5, volume_fraction: 0.005, inside: Trim),
    fiber_material: \"fiber.ron\","
        } else {
            ""
        },
        data("materials/paper_table3.ron").display().to_string(),
        if fibers {
            ", min_increment_mm: 0.0005, max_iterations: 8"
        } else {
            ""
        }
    );
    let p = dir.join("tiny_beam.ron");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn run_tiny_beam_writes_every_file_en14651_consistent_same_bits_1_2_threads() {
    let dir = scratch("run_test", "outputs");
    let scenario = tiny_scenario(&dir, false);
    let mut reports = Vec::new();
    for threads in [1, 2] {
        let settings = RunSettings {
            seed: None,
            out_dir: dir.join(format!("out{threads}")),
            threads: Some(threads),
            progress: false,
            target_mm: None,
        };
        let r = run_scenario_file(&scenario, &settings).unwrap();
        assert!(r.solver_error.is_none(), "{:?}", r.solver_error);
        reports.push(r);
    }
    let out = dir.join("out1");
    assert_files_written(&out, &BEAM_RUN_FILES);
    assert_files_written(&out, &["en14651.csv", "en14651.md"]);
    assert!(!out.join("astm_c1550.csv").exists());
    let r = &reports[0];
    assert!(!out.join("fibers_bands.csv").exists(), "plain beam");
    assert_eq!(r.fpz.len(), 2, "FPZ at 0.05 and 0.1 mm");
    // Default FPZ power threshold: 1.24 % of the largest facet power at the peak-load step
    // (scenario `Outputs::fpz_power_fraction_of_peak`): the zone is not empty, and the note
    // says which threshold was used.
    for row in &r.fpz {
        assert!(
            row.summary.whole.facet_count > 0,
            "FPZ at {} mm selects facets: {:?}",
            row.at_mm,
            row.summary
        );
    }
    assert!(
        r.notes.iter().any(|n| n.contains("FPZ power threshold")),
        "{:?}",
        r.notes
    );

    // The run reached the target.
    let h = History::read_csv(&out.join("curve.csv")).unwrap();
    let cmod = h.values("cmod_mm").unwrap();
    let load = h.values("load_n").unwrap();
    assert!((cmod.last().unwrap() - 0.1).abs() < 1e-9);
    assert_eq!(h.rows.len(), r.stats.steps);

    // EN 14651 §9: F_L = the largest load for 0 <= CMOD <= 0.05 mm (the load at 0.05 mm
    // interpolated on the segment that crosses it), f_L = 3 F_L L / (2 b h_sp^2) with L = 80,
    // b = 25, h_sp = 32 - 6 = 26 mm.
    let mut f_l: f64 = 0.0;
    let mut prev = (0.0, 0.0);
    for (&c, &p) in cmod.iter().zip(&load) {
        if c <= 0.05 {
            f_l = f_l.max(p);
        } else {
            let t = (0.05 - prev.0) / (c - prev.0);
            f_l = f_l.max(prev.1 + t * (p - prev.1));
            break;
        }
        prev = (c, p);
    }
    let stress = 3.0 * f_l * 80.0 / (2.0 * 25.0 * 26.0 * 26.0);
    let e = r.en14651.as_ref().expect("EN 14651 table");
    assert!((e.limit_of_proportionality_load_n - f_l).abs() <= 1e-9 * f_l);
    assert!((e.limit_of_proportionality_mpa - stress).abs() <= 1e-9 * stress);
    assert!(e.f_r1.is_none(), "CMOD 0.5 mm not reached");
    let csv = std::fs::read_to_string(out.join("en14651.csv")).unwrap();
    assert!(csv.contains("f_L"), "{csv}");
    let md = std::fs::read_to_string(out.join("en14651.md")).unwrap();
    assert!(md.contains("Model Code 2010"), "{md}");

    // Same bits with 1 and 2 threads.
    let a = std::fs::read(dir.join("out1/curve.csv")).unwrap();
    let b = std::fs::read(dir.join("out2/curve.csv")).unwrap();
    assert_eq!(a, b, "curve.csv differs between 1 and 2 threads");
    let a = std::fs::read(dir.join("out1/fpz.csv")).unwrap();
    let b = std::fs::read(dir.join("out2/fpz.csv")).unwrap();
    assert_eq!(a, b, "fpz.csv differs between 1 and 2 threads");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The command on the fiber beam: the solver stops before the target; every file up to the
/// last converged step is written, the exit status is non-zero and stderr has the message.
#[test]
fn run_command_solver_stop_writes_up_to_last_converged_step() {
    let dir = scratch("run_test", "stop");
    let scenario = tiny_scenario(&dir, true);
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ldpmf"))
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "2"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    if o.status.success() {
        // The solver learnt to run fibers through: then the fiber outputs must be complete.
        assert!(out.join("fibers_bands.csv").exists());
        assert_crack_rows_match_bands(&out);
        return;
    }
    assert!(stderr.contains("no convergence"), "{stderr}");
    assert!(stderr.contains("last converged step"), "{stderr}");
    for f in [
        "curve.csv",
        "summary.md",
        "fibers_bands.csv",
        "scenario.ron",
    ] {
        assert!(out.join(f).exists(), "{f} missing; stderr: {stderr}");
    }
    let h = History::read_csv(&out.join("curve.csv")).unwrap();
    assert!(!h.rows.is_empty(), "converged steps are kept");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("stopped before the target"), "{summary}");
    let bands = std::fs::read_to_string(out.join("fibers_bands.csv")).unwrap();
    assert!(
        bands.starts_with("band,crossing,active,ruptured,pulled_out\n"),
        "{bands}"
    );
    assert_crack_rows_match_bands(&out);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `fibers_crack.csv` has one row per fiber of the `total` line of `fibers_bands.csv`.
fn assert_crack_rows_match_bands(out: &std::path::Path) {
    let bands = std::fs::read_to_string(out.join("fibers_bands.csv")).unwrap();
    let total: usize = bands
        .lines()
        .find_map(|l| l.strip_prefix("total,"))
        .and_then(|r| r.split(',').next())
        .and_then(|n| n.parse().ok())
        .expect("a total line in fibers_bands.csv");
    let rows = std::fs::read_to_string(out.join("fibers_crack.csv")).unwrap();
    let mut lines = rows.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("fiber,band,from_crack_plane_mm,")
    );
    assert_eq!(lines.count(), total, "{rows}");
    // The flat-plane count is written too, and the driver recomputes it from the scenario
    // written to the run folder (what `cargo xtask bench-beams --replot` does for old runs).
    let plane = ldpmf_driver::commands::run::read_fiber_plane_csv(&out.join("fibers_plane.csv"))
        .expect("fibers_plane.csv");
    let again =
        ldpmf_driver::commands::run::beam_plane_fiber_counts(&out.join("scenario.ron"), None)
            .unwrap()
            .expect("a fiber beam");
    assert_eq!(plane, again);
}

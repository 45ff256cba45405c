//! Bad scenario files for `ldpmf run` (data/bad/scenario_run_*.ron): each error names the
//! file, the field, the bad value and the fix. None of them gets as far as generating.

use std::path::{Path, PathBuf};

use ldpmf_driver::commands::run::{RunSettings, run_scenario_file};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(p)
}

/// The error message of running data/bad/`name`; the run must fail.
fn error_of(name: &str) -> String {
    let out = std::env::temp_dir().join(format!("ldpmf_run_bad_{}_{name}", std::process::id()));
    let settings = RunSettings {
        seed: None,
        out_dir: out.clone(),
        threads: Some(1),
        progress: false,
        target_mm: None,
    };
    let e = match run_scenario_file(&data(&format!("bad/{name}")), &settings) {
        Ok(_) => panic!("{name}: the run should have failed"),
        Err(e) => e.to_string(),
    };
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        e.contains(name),
        "{name}: the message does not name the file: {e}"
    );
    e
}

fn has(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "missing {p:?} in: {e}");
    }
}

#[test]
fn run_bad_unknown_field_names_it() {
    let e = error_of("scenario_run_unknown_field.ron");
    has(&e, &["line 8", "vtu_at", "unknown fields are not allowed"]);
}

#[test]
fn run_bad_missing_material_file() {
    let e = error_of("scenario_run_missing_material.ron");
    has(&e, &["`material`", "no_such_material.ron", "no such file"]);
}

#[test]
fn run_bad_material_value_names_material_and_field() {
    let e = error_of("scenario_run_bad_material_value.ron");
    has(&e, &["`material`", "matrix_negative_e0.ron", "e0"]);
}

#[test]
fn run_bad_negative_target() {
    let e = error_of("scenario_run_negative_target.ron");
    has(&e, &["solver.QuasiStatic.target_mm", "-0.5", "> 0"]);
}

#[test]
fn run_bad_dynamic_bridge_rate_names_the_option() {
    let e = error_of("scenario_run_dynamic_bridge_rate.ron");
    has(
        &e,
        &[
            "solver.QuasiStatic.options.dynamic_bridge.rate_mm_per_s",
            "= 0",
            "mm/s",
        ],
    );
}

#[test]
fn run_bad_peak_increment_ratio_names_the_option() {
    let e = error_of("scenario_run_peak_increment_ratio.ron");
    has(
        &e,
        &[
            "solver.QuasiStatic.options.peak_increment_ratio",
            "1.5",
            "[0, 1)",
        ],
    );
}

#[test]
fn run_bad_fibers_without_fiber_material() {
    let e = error_of("scenario_run_fibers_without_material.ron");
    has(&e, &["`fiber_material`", "None", "../fibers/sf.ron"]);
}

#[test]
fn run_bad_missing_fiber_material_file() {
    let e = error_of("scenario_run_missing_fiber_material.ron");
    has(
        &e,
        &["`fiber_material`", "no_such_fiber.ron", "no such file"],
    );
}

#[test]
fn run_bad_panel_test_on_prism() {
    let e = error_of("scenario_run_panel_on_prism.ron");
    has(&e, &["`test`", "Panel", "Cylinder", "NotchedPrism"]);
}

#[test]
fn run_bad_target_inside_options() {
    let e = error_of("scenario_run_target_in_options.ron");
    has(
        &e,
        &["solver.QuasiStatic.options.target_mm", "next to `options`"],
    );
}

#[test]
fn run_bad_negative_fpz_output() {
    let e = error_of("scenario_run_negative_fpz.ron");
    has(&e, &["outputs.fpz_at_mm", "-1", "> 0"]);
}

#[test]
fn run_bad_fpz_power_fraction_above_one() {
    let e = error_of("scenario_run_fpz_power_fraction.ron");
    has(&e, &["outputs.fpz_power_fraction_of_peak", "1.5", "(0, 1]"]);
}

/// Existing scenario files (without the run fields, and with them) still read.
#[test]
fn run_scenarios_in_data_read_and_validate() {
    use ldpmf_driver::scenario::Scenario;
    for name in [
        "en14651_plain.ron",
        "en14651_sf20.ron",
        "en14651_sf35.ron",
        "en14651_ms2_5.ron",
        "en14651_ms2_10.ron",
        "en14651_midspan_sf35.ron",
        "round_panel_600_plain.ron",
        "round_panel_600_sf.ron",
        "round_panel_600_sf039.ron",
        "round_panel_800_plain.ron",
        "round_panel_800_sf026.ron",
        "round_panel_800_sf.ron",
        "small_notched_test.ron",
    ] {
        let p = data(&format!("scenarios/{name}"));
        let s = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
        if name.starts_with("small") {
            // fibers without fiber_material: fine for `generate`, an error for `run`.
            let e = s.validate_for_run(&p).unwrap_err().to_string();
            assert!(e.contains("fiber_material"), "{e}");
        } else {
            s.validate_for_run(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(s.material.as_ref().is_some_and(|m| m.is_absolute()));
        }
    }
}

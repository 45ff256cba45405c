//! `ldpmf ensemble` on two meso-structures of a tiny plain notched beam (CMOD to 0.06 mm):
//! each seed in `seed-<k>/`, the ensemble curve on a common grid within the min/max band, the
//! statistics of the EN 14651 table with n = 2 and the Model Code line.

use std::path::{Path, PathBuf};

use ldpmf_driver::history::History;

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(p)
}

#[test]
fn run_ensemble_two_seeds_tiny_beam() {
    let dir = std::env::temp_dir().join(format!("ldpmf_run_ensemble_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("tiny.ron");
    std::fs::write(
        &scenario,
        format!(
            "(
    description: \"tiny plain beam for the ensemble test\",
    specimen: NotchedPrism(length_mm: 90.0, width_mm: 25.0, height_mm: 32.0,
                           notch_width_mm: 2.0, notch_depth_mm: 6.0),
    mix: (cement_kg_m3: 357.0, water_cement_ratio: 0.49, air_fraction: 0.25,
          grading: Fuller(min_diameter_mm: 6.0, max_diameter_mm: 12.0, exponent: 0.5)),
    seed: 21,
    material: {:?},
    test: Beam(span_mm: 80.0),
    solver: QuasiStatic(control: Cmod, target_mm: 0.06,
                        options: (initial_increment_mm: 0.005, max_increment_mm: 0.02)),
    outputs: (fpz_at_mm: [0.05], no_vtu: true),
)",
            data("materials/paper_table3.ron").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("ens");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ldpmf"))
        .arg("ensemble")
        .arg(&scenario)
        .args(["--seeds", "2", "--threads", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    for f in [
        "seed-21/curve.csv",
        "seed-22/curve.csv",
        "seed-22/en14651.md",
        "ensemble.csv",
        "ensemble.png",
        "ensemble.md",
    ] {
        assert!(out.join(f).exists(), "{f} missing; {stderr}");
    }
    assert!(!out.join("seed-21/snapshots.pvd").exists(), "no_vtu");
    let a = std::fs::read(out.join("seed-21/curve.csv")).unwrap();
    let b = std::fs::read(out.join("seed-22/curve.csv")).unwrap();
    assert_ne!(a, b, "two seeds, two meso-structures");
    let e = History::read_csv(&out.join("ensemble.csv")).unwrap();
    assert_eq!(e.rows.len(), 200);
    let (mean, lo, hi) = (
        e.values("mean_load_n").unwrap(),
        e.values("min_load_n").unwrap(),
        e.values("max_load_n").unwrap(),
    );
    for (i, ((m, l), h)) in mean.iter().zip(&lo).zip(&hi).enumerate() {
        assert!(l <= m && m <= h, "row {i}");
    }
    let md = std::fs::read_to_string(out.join("ensemble.md")).unwrap();
    assert!(md.contains("| f_L MPa | 2 |"), "{md}");
    assert!(md.contains("| peak load N | 2 |"), "{md}");
    assert!(md.contains("FPZ facets at 0.05 mm"), "{md}");
    assert!(md.contains("fib Model Code 2010"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Seeds past u64::MAX are refused before any run (they used to wrap in release builds).
#[test]
fn ensemble_seed_range_past_u64_max_is_refused() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ldpmf"))
        .arg("ensemble")
        .arg(data("scenarios/en14651_plain.ron"))
        .args(["--seeds", "3", "--seed", &(u64::MAX - 1).to_string()])
        .args([
            "--out",
            std::env::temp_dir()
                .join("ldpmf_ensemble_seed_range")
                .to_str()
                .unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{stderr}");
    assert!(
        stderr.contains("--seed") && stderr.contains("--seeds"),
        "{stderr}"
    );
}

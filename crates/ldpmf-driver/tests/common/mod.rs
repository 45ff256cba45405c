//! Helpers shared by the `run_*` integration tests of `ldpmf run` (run_outputs.rs,
//! run_explicit.rs): the repository's `data/` folder, scratch folders and the check that a
//! run folder holds every output file.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// `data/<p>` of the repository (scenarios, materials, bad inputs).
pub fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(p)
}

/// A fresh, empty scratch folder `<tmp>/ldpmf_<test>_<pid>_<name>` of one test.
pub fn scratch(test: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpmf_{test}_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The files every `ldpmf run` of a beam with FPZ outputs and two VTU snapshots writes
/// (docs/user-guide.md), whatever the solver.
pub const BEAM_RUN_FILES: [&str; 10] = [
    "scenario.ron",
    "curve.csv",
    "curve.png",
    "curve.svg",
    "fpz.csv",
    "snapshots.pvd",
    "snapshot_000_facets.vtu",
    "snapshot_000_nodes.vtu",
    "snapshot_001_facets.vtu",
    "summary.md",
];

/// Asserts that every file of `files` exists in the run folder `out` and is not empty.
pub fn assert_files_written(out: &Path, files: &[&str]) {
    for f in files {
        let p = out.join(f);
        let len = std::fs::metadata(&p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .len();
        assert!(len > 0, "{} is empty", p.display());
    }
}

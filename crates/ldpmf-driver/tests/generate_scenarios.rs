//! `ldpmf generate`: the shipped scenarios parse and validate, the small one generates the
//! same files with 1 and 2 threads, and every bad scenario gives a typed error that names the
//! file and the field.

use std::path::{Path, PathBuf};

use ldpmf_driver::commands::generate::{Args, run};
use ldpmf_driver::scenario::{Scenario, ScenarioError};
use ldpmf_geometry::fiber::{DistributionSpec, FiberError};
use ldpmf_geometry::mesostructure::{GeometryError, Mesostructure, StageTimes, Summary};
use ldpmf_geometry::mix::MixError;
use ldpmf_geometry::packing::PackingError;
use ldpmf_geometry::specimen::SpecimenError;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ldpmf-generate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn shipped_scenarios_parse_and_validate() {
    let mut count = 0;
    for entry in std::fs::read_dir(data("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "ron") {
            let s = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            // Round trip through the writer.
            let text = s.to_ron_string().unwrap();
            assert_eq!(Scenario::from_ron_str(&text, &path).unwrap(), s);
            count += 1;
        }
    }
    assert!(count >= 4);
    let beam = Scenario::from_file(&data("scenarios/en14651_sf35.ron")).unwrap();
    let f = beam.fibers.unwrap();
    assert_eq!(
        (f.length, f.diameter, f.volume_fraction),
        (50.0, 1.0, 0.0045)
    );
    assert_eq!(beam.mix.cement_kg_m3, 357.0);
}

#[test]
fn small_scenario_generates_same_files_with_one_and_two_threads() {
    let scenario = data("scenarios/small_notched_test.ron");
    let mut outputs = Vec::new();
    for threads in [1, 2] {
        let out = temp_dir(&format!("small-{threads}"));
        run(Args {
            scenario: scenario.clone(),
            out: out.clone(),
            threads: Some(threads),
            seed: None,
            facets_csv: true,
            no_vtu: false,
        })
        .unwrap();
        for f in [
            "scenario.ron",
            "summary.ron",
            "nodes.csv",
            "tetrahedra.csv",
            "cells.csv",
            "fibers.csv",
            "crossings.csv",
            "particles.vtu",
            "facets.vtu",
            "tetrahedra.vtu",
            "fibers.vtu",
        ] {
            assert!(out.join(f).is_file(), "{f} missing");
        }
        outputs.push(out);
    }
    // Every file but summary.ron is deterministic: byte-identical with 1 and 2 threads.
    let names = |dir: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let files = names(&outputs[0]);
    assert_eq!(files, names(&outputs[1]), "different files written");
    assert!(files.iter().any(|f| f == "facets.csv"));
    for f in files.iter().filter(|f| *f != "summary.ron") {
        assert!(
            f.ends_with(".csv") || f.ends_with(".vtu") || f == "scenario.ron",
            "unexpected output {f}: decide whether it is deterministic"
        );
        let a = std::fs::read(outputs[0].join(f)).unwrap();
        let b = std::fs::read(outputs[1].join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // summary.ron: equal except the thread count and the stage timings.
    let (s1, s2) = (read_summary(&outputs[0]), read_summary(&outputs[1]));
    assert_eq!((s1.threads, s2.threads), (1, 2));
    assert_eq!(s1.content_hash, s2.content_hash);
    assert_eq!(s1.summary, s2.summary);
    let hash = |dir: &Path| read_summary(dir).content_hash;
    // The written scenario reproduces the meso-structure.
    let again = Scenario::from_file(&outputs[0].join("scenario.ron")).unwrap();
    let m = Mesostructure::generate(&again.mesostructure_spec()).unwrap();
    assert_eq!(hash(&outputs[0]), format!("{:016x}", m.content_hash()));
    let nodes = std::fs::read_to_string(outputs[0].join("nodes.csv")).unwrap();
    assert_eq!(nodes.lines().count(), m.nodes.len() + 1);
    for o in outputs {
        std::fs::remove_dir_all(o).ok();
    }
}

/// `summary.ron` as written by `ldpmf generate`, with the stage timings zeroed (they are the
/// only non-deterministic part besides the thread count).
#[derive(Debug, serde::Deserialize)]
struct SummaryFile {
    content_hash: String,
    threads: usize,
    summary: Summary,
}

fn read_summary(dir: &Path) -> SummaryFile {
    let text = std::fs::read_to_string(dir.join("summary.ron")).unwrap();
    let mut s: SummaryFile = ron::from_str(&text).unwrap_or_else(|e| panic!("summary.ron: {e}"));
    s.summary.times = StageTimes::default();
    s
}

#[test]
fn fiber_list_scenario_regenerates_from_written_scenario() {
    // Given RELATIVE to the working directory (cargo runs tests in the package folder), with
    // a fiber-list path relative to the scenario file: the copy in out/ must still find the
    // list when read from out/ (its path is made absolute).
    let scenario = PathBuf::from("../../data/scenarios/cube100_fiber_list.ron");
    assert!(scenario.is_file(), "run from the package folder");
    let out = temp_dir("fiber-list");
    run(Args {
        scenario,
        out: out.clone(),
        threads: Some(1),
        seed: None,
        facets_csv: false,
        no_vtu: true,
    })
    .unwrap();
    let written = read_summary(&out);
    assert_eq!(written.summary.fibers, 12);
    let again = Scenario::from_file(&out.join("scenario.ron")).unwrap_or_else(|e| panic!("{e}"));
    let list = match &again.fibers.as_ref().unwrap().distribution {
        DistributionSpec::List { path } => path.clone(),
        other => panic!("expected a List distribution, got {other:?}"),
    };
    assert!(list.is_absolute(), "{}", list.display());
    assert_eq!(
        list,
        data("fibers_lists/example_cube100.csv")
            .canonicalize()
            .unwrap()
    );
    let m = Mesostructure::generate(&again.mesostructure_spec()).unwrap();
    assert_eq!(written.content_hash, format!("{:016x}", m.content_hash()));
    assert_eq!(m.fibers.len(), 12);
    std::fs::remove_dir_all(out).ok();
}

fn bad(name: &str) -> ScenarioError {
    let path = data(&format!("bad/{name}"));
    let e = Scenario::from_file(&path).err().or_else(|| {
        let s = Scenario::from_file(&path).unwrap();
        Mesostructure::generate(&s.mesostructure_spec())
            .err()
            .map(|source| ScenarioError::Invalid {
                path: path.clone(),
                source: Box::new(source),
            })
    });
    let e = e.unwrap_or_else(|| panic!("{name} was accepted"));
    assert!(
        e.to_string().contains(name),
        "{name}: message does not name the file: {e}"
    );
    e
}

fn invalid(e: &ScenarioError, check: impl Fn(&GeometryError) -> bool) -> bool {
    matches!(e, ScenarioError::Invalid { source, .. } if check(source))
}

#[test]
fn bad_scenarios_give_typed_errors() {
    let e = bad("scenario_unknown_field.ron");
    assert!(
        matches!(&e, ScenarioError::Parse { line: 6, message, .. } if message.contains("sead")),
        "{e}"
    );
    let e = bad("scenario_syntax.ron");
    assert!(matches!(&e, ScenarioError::Parse { line: 4, .. }), "{e}");
    let e = bad("scenario_d0_above_da.ron");
    assert!(
        invalid(&e, |g| matches!(
            g,
            GeometryError::Mix(MixError::MinAboveMax { .. })
        )),
        "{e}"
    );
    let e = bad("scenario_degenerate_specimen.ron");
    assert!(
        invalid(&e, |g| matches!(
            g,
            GeometryError::Specimen(SpecimenError::Degenerate { .. })
        )),
        "{e}"
    );
    assert!(e.to_string().contains("specimen.height_mm"));
    let e = bad("scenario_volume_fraction_too_high.ron");
    assert!(
        invalid(&e, |g| matches!(
            g,
            GeometryError::Packing(PackingError::VolumeFractionTooHigh { .. })
        )),
        "{e}"
    );
    let e = bad("scenario_fiber_too_long.ron");
    assert!(
        invalid(&e, |g| matches!(
            g,
            GeometryError::Fiber(FiberError::TooLong { .. })
        )),
        "{e}"
    );
    let e = bad("scenario_missing_fiber_list.ron");
    assert!(
        invalid(&e, |g| matches!(
            g,
            GeometryError::Fiber(FiberError::ListIo { .. })
        )),
        "{e}"
    );
    assert!(e.to_string().contains("no_such_fibers.csv"));
    let e = bad("scenario_bad_fiber_list.ron");
    assert!(
        invalid(&e, |g| matches!(
            g,
            GeometryError::Fiber(FiberError::ListParse { .. })
        )),
        "{e}"
    );
    // Lengths in m instead of mm: refused before generation (else about 5e11 particles or 2e12
    // fibers would be allocated), naming the field and the unit.
    let e = bad("scenario_d0_in_metres.ron");
    assert!(
        invalid(
            &e,
            |g| matches!(g, GeometryError::TooLarge { field, .. } if field == "mix.grading.min_diameter_mm")
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("scenario_d0_in_metres.ron")
            && e.to_string().contains("lengths are mm"),
        "{e}"
    );
    let e = bad("scenario_fiber_in_metres.ron");
    assert!(
        invalid(
            &e,
            |g| matches!(g, GeometryError::Fiber(FiberError::InvalidSpec { field, .. }) if field == "fibers.diameter_mm")
        ),
        "{e}"
    );
    assert!(e.to_string().contains("lengths are mm"), "{e}");
    let e = Scenario::from_file(&data("bad/no_such_scenario.ron")).unwrap_err();
    assert!(matches!(e, ScenarioError::Read { .. }));
}

#[test]
fn command_line_reports_a_bad_scenario() {
    let out = temp_dir("cli");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ldpmf"))
        .arg("generate")
        .arg(data("bad/scenario_d0_above_da.ron"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("scenario_d0_above_da.ron")
            && stderr.contains("mix.grading.min_diameter_mm"),
        "{stderr}"
    );
}

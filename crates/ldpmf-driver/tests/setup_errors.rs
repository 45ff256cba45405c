//! Bad inputs to the test set-ups (`setup::beam`, `setup::panel`) give typed errors that name
//! the file (for test files), the field, the bad value and the fix. Bad files: `data/bad/
//! setup_*.ron`.

use std::path::{Path, PathBuf};

use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_driver::scenario::Scenario;
use ldpmf_driver::setup::beam::beam_mesostructure_spec;
use ldpmf_driver::setup::panel::panel_mesostructure_spec;
use ldpmf_driver::setup::{BeamTest, FeEndZones, PanelTest, SetupError, build_beam, build_panel};
use ldpmf_geometry::mesostructure::{Mesostructure, MesostructureSpec};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

fn params() -> MatrixParams {
    MatrixParams::elastic(51_000.0, 0.25, 2.4e-9)
}

fn spec(file: &str) -> MesostructureSpec {
    Scenario::from_file(&data(&format!("scenarios/{file}")))
        .unwrap()
        .mesostructure_spec()
}

fn field_of(e: &SetupError) -> &str {
    println!("{e}");
    match e {
        SetupError::Field { field, .. } => field,
        other => panic!("expected a field error, got: {other}"),
    }
}

fn hybrid(fe_length_mm: f64, span_mm: f64) -> BeamTest {
    BeamTest {
        span_mm,
        end_zones: Some(FeEndZones {
            fe_length_mm,
            element_size_mm: None,
            young_mpa: None,
            poisson: None,
            rotation: Default::default(),
        }),
        ..BeamTest::default()
    }
}

#[test]
fn bad_test_files_name_the_file_and_the_field() {
    let f = data("bad/setup_beam_unknown_field.ron");
    let e = BeamTest::from_ron_file(&f).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SetupError::Parse { line: 5, .. }), "{msg}");
    assert!(msg.contains("setup_beam_unknown_field.ron") && msg.contains("supprt_width_mm"));

    // (file, field, the bad value as the message writes it)
    for (file, field, value) in [
        ("setup_beam_negative_span.ron", "beam.span_mm", "-500"),
        (
            "setup_beam_bad_poisson.ron",
            "beam.end_zones.poisson",
            "0.6",
        ),
        (
            "setup_beam_negative_cmod_gauge.ron",
            "beam.cmod_gauge_width_mm",
            "-75",
        ),
    ] {
        let e = BeamTest::from_ron_file(&data(&format!("bad/{file}"))).unwrap_err();
        assert_eq!(field_of(&e), field);
        let msg = e.to_string();
        assert!(msg.contains(file) && msg.contains(value), "{msg}");
    }

    let e = BeamTest::from_ron_file(&data("bad/no_such_setup.ron")).unwrap_err();
    assert!(matches!(e, SetupError::Read { .. }), "{e}");

    // The good default files parse.
    let t =
        BeamTest::from_ron_str("(end_zones: (fe_length_mm: 200))", Path::new("inline")).unwrap();
    assert_eq!(t.span_mm, 500.0);
    assert_eq!(t.end_zones.unwrap().fe_length_mm, 200.0);
    let p = PanelTest::from_ron_str("(pad_rotation: Free)", Path::new("inline")).unwrap();
    assert_eq!(p.pivot_diameter_mm, 40.0);
}

#[test]
fn beam_geometry_errors_name_the_field_and_the_limit() {
    let s = spec("small_beam_setup_test.ron");
    // Supports outside the 260 mm specimen.
    let e = beam_mesostructure_spec(
        &s,
        &BeamTest {
            span_mm: 300.0,
            ..BeamTest::default()
        },
    )
    .unwrap_err();
    assert_eq!(field_of(&e), "beam.span_mm");
    assert!(e.to_string().contains("at most 250 mm"), "{e}");
    // An FE zone reaching into the notch region (longer than about half the span).
    let e = beam_mesostructure_spec(&s, &hybrid(125.0, 240.0)).unwrap_err();
    assert_eq!(field_of(&e), "beam.end_zones.fe_length_mm");
    assert!(e.to_string().contains("at most"), "{e}");
    // An FE zone too short to hold the support strip.
    let e = beam_mesostructure_spec(&s, &hybrid(12.0, 240.0)).unwrap_err();
    assert_eq!(field_of(&e), "beam.end_zones.fe_length_mm");
    assert!(e.to_string().contains("at least"), "{e}");
    // FE elements of 0.01 mm (a slip of units): refused before the mesh is built.
    let t = BeamTest::from_ron_file(&data("bad/setup_beam_element_size_in_metres.ron")).unwrap();
    let e = beam_mesostructure_spec(&s, &t).unwrap_err();
    assert_eq!(field_of(&e), "beam.end_zones.element_size_mm");
    assert!(
        e.to_string().contains("finite elements") && e.to_string().contains("at least"),
        "{e}"
    );
    // The wrong specimen.
    let e = beam_mesostructure_spec(&spec("round_panel_setup_test.ron"), &BeamTest::default())
        .unwrap_err();
    assert!(matches!(e, SetupError::WrongSpecimen { .. }), "{e}");
}

#[test]
fn beam_build_errors_name_the_device_and_the_fix() {
    // small_notched_test.ron: top surface nodes every 6 mm (72, 78 mm), notch at x = 75 mm.
    let s = spec("small_notched_test.ron");
    let s = MesostructureSpec { fibers: None, ..s };
    let meso = Mesostructure::generate(&s).unwrap();
    let narrow = BeamTest {
        span_mm: 120.0,
        loading_width_mm: 2.0,
        ..BeamTest::default()
    };
    let e = build_beam(&meso, params(), &narrow).unwrap_err();
    match &e {
        SetupError::NoNodes { field, .. } => assert_eq!(*field, "beam.loading_width_mm"),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("loading strip"), "{e}");
    // A meso-structure without the particle region the hybrid test needs.
    let e = build_beam(&meso, params(), &hybrid(40.0, 120.0)).unwrap_err();
    assert!(matches!(e, SetupError::RegionMismatch { .. }), "{e}");
    assert!(e.to_string().contains("beam_mesostructure_spec"), "{e}");
    // The beam test on the wrong specimen and the panel test on a beam.
    let e = build_panel(&meso, params(), &PanelTest::default()).unwrap_err();
    assert!(matches!(e, SetupError::WrongSpecimen { .. }), "{e}");
    // And it builds with a strip that catches a node row.
    let ok = BeamTest {
        span_mm: 120.0,
        ..BeamTest::default()
    };
    build_beam(&meso, params(), &ok).unwrap();
}

#[test]
fn panel_errors_name_the_field() {
    let s = spec("round_panel_setup_test.ron");
    let t = PanelTest::from_ron_file(&data("bad/setup_panel_support_outside.ron")).unwrap();
    let e = panel_mesostructure_spec(&s, &t).unwrap_err();
    assert_eq!(field_of(&e), "panel.support_diameter_mm");
    assert!(e.to_string().contains("at most 160 mm"), "{e}");
    let t = PanelTest::from_ron_file(&data("bad/setup_panel_pivots_touching.ron")).unwrap();
    let e = panel_mesostructure_spec(&s, &t).unwrap_err();
    assert_eq!(field_of(&e), "panel.pivot_angles_deg[2]");
    assert!(e.to_string().contains("pads touch"), "{e}");
    let e = PanelTest::from_ron_file(&data("bad/setup_panel_pivot_angle_range.ron")).unwrap_err();
    assert_eq!(field_of(&e), "panel.pivot_angles_deg[1]");
    assert!(
        e.to_string().contains("setup_panel_pivot_angle_range.ron"),
        "{e}"
    );
    let e = panel_mesostructure_spec(&spec("small_beam_setup_test.ron"), &PanelTest::default())
        .unwrap_err();
    assert!(matches!(e, SetupError::WrongSpecimen { .. }), "{e}");
    let meso =
        Mesostructure::generate(&panel_mesostructure_spec(&s, &PanelTest::default()).unwrap())
            .unwrap();
    let tiny = PanelTest {
        pivot_diameter_mm: 0.5,
        ..PanelTest::default()
    };
    let e = build_panel(&meso, params(), &tiny).unwrap_err();
    match &e {
        SetupError::NoNodes { field, .. } => assert_eq!(*field, "panel.pivot_diameter_mm"),
        other => panic!("{other}"),
    }
    let e = build_beam(&meso, params(), &BeamTest::default()).unwrap_err();
    assert!(matches!(e, SetupError::WrongSpecimen { .. }), "{e}");
}

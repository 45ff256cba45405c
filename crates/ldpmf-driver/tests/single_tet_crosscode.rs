//! The 14 single-tetrahedron cases of the LDPM cross-code benchmark (BSD-3,
//! Concrete-Chrono-Development/concrete-calibration), on the trimmed copy in `data/single-tet/`
//! (see its README: stress/strain columns only, every 6th facet row, every 12th nodal row).
//! Against the Abaqus VUEL (facet stresses, strains, nodal reactions; 1 %) where its result
//! exists, else against OAS and Chrono (2 %). The full-data run is
//! `cargo xtask verify single-tet`.

use std::path::{Path, PathBuf};

use ldpmf_driver::verify::single_tet::{
    CaseId, ComparisonRow, Options, Reference, TetShape, VolumetricMeasure, verify_case,
};

/// Replay step for the tests, s: 4× the Abaqus increment (the measured effect on the worst
/// rel_rms is below 0.001 percentage points, docs/design/kinematics-and-single-tet.md).
const TEST_STEP_S: f64 = 1e-4;

fn data_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data")
}

fn run(shape: TetShape, case: u8) -> Vec<ComparisonRow> {
    let options = Options {
        max_step_s: TEST_STEP_S,
        all_references: false,
        volumetric: VolumetricMeasure::Finite,
    };
    let rows = verify_case(&data_root(), CaseId { shape, case }, &options)
        .unwrap_or_else(|e| panic!("{} case {case}: {e}", shape.name()));
    assert!(!rows.is_empty());
    rows
}

/// Asserts every row of `reference` within its tolerance; prints the worst one.
fn check(rows: &[ComparisonRow], reference: Reference, expected_rows: usize) {
    let sel: Vec<&ComparisonRow> = rows.iter().filter(|r| r.reference == reference).collect();
    assert_eq!(
        sel.len(),
        expected_rows,
        "rows against {}",
        reference.name()
    );
    let worst = sel
        .iter()
        .max_by(|a, b| a.rel_rms.total_cmp(&b.rel_rms))
        .expect("rows");
    println!(
        "{} case {} vs {}: worst {}{} {:.4} %",
        worst.geometry,
        worst.case,
        reference.name(),
        worst.component,
        worst.item,
        100.0 * worst.rel_rms
    );
    let bad: Vec<String> = sel
        .iter()
        .filter(|r| !r.passes())
        .map(|r| format!("{}{} {:.3} %", r.component, r.item, 100.0 * r.rel_rms))
        .collect();
    assert!(
        bad.is_empty(),
        "over {} %: {bad:?}",
        100.0 * sel[0].tolerance
    );
}

/// 12 facets × (sN, sM, sL, eN, eM, eL).
const VUEL_FACET_ROWS: usize = 72;
/// 4 nodes × (RF1..3, RM1..3).
const VUEL_NODE_ROWS: usize = 24;
/// 12 facets × (sN, sT) (the trimmed OAS file has no strains).
const OAS_ROWS: usize = 24;
/// 12 facets × (sN, sM, sL).
const CHRONO_ROWS: usize = 36;

macro_rules! vuel_case {
    ($name:ident, $shape:expr, $case:expr, $node_rows:expr) => {
        #[test]
        fn $name() {
            let rows = run($shape, $case);
            check(&rows, Reference::Abaqus, VUEL_FACET_ROWS);
            check(&rows, Reference::AbaqusNodes, $node_rows);
        }
    };
}

macro_rules! other_codes_case {
    ($name:ident, $shape:expr, $case:expr) => {
        #[test]
        fn $name() {
            let rows = run($shape, $case);
            check(&rows, Reference::Oas, OAS_ROWS);
            check(&rows, Reference::Chrono, CHRONO_ROWS);
        }
    };
}

vuel_case!(
    single_tet_vuel_regular_case1,
    TetShape::Regular,
    1,
    VUEL_NODE_ROWS
);
other_codes_case!(single_tet_oas_chrono_regular_case2, TetShape::Regular, 2);
vuel_case!(
    single_tet_vuel_regular_case3,
    TetShape::Regular,
    3,
    VUEL_NODE_ROWS
);
other_codes_case!(single_tet_oas_chrono_regular_case4, TetShape::Regular, 4);
vuel_case!(
    single_tet_vuel_regular_case5,
    TetShape::Regular,
    5,
    VUEL_NODE_ROWS
);
vuel_case!(
    single_tet_vuel_regular_case6,
    TetShape::Regular,
    6,
    VUEL_NODE_ROWS
);
vuel_case!(
    single_tet_vuel_regular_case7,
    TetShape::Regular,
    7,
    VUEL_NODE_ROWS
);
vuel_case!(
    single_tet_vuel_irregular_case1,
    TetShape::Irregular,
    1,
    VUEL_NODE_ROWS
);
other_codes_case!(
    single_tet_oas_chrono_irregular_case2,
    TetShape::Irregular,
    2
);
vuel_case!(
    single_tet_vuel_irregular_case3,
    TetShape::Irregular,
    3,
    VUEL_NODE_ROWS
);
other_codes_case!(
    single_tet_oas_chrono_irregular_case4,
    TetShape::Irregular,
    4
);
vuel_case!(
    single_tet_vuel_irregular_case5,
    TetShape::Irregular,
    5,
    VUEL_NODE_ROWS
);
// Irregular case 6: the workbook has no reaction moments (benchmark README), only RF rows.
vuel_case!(single_tet_vuel_irregular_case6, TetShape::Irregular, 6, 12);
vuel_case!(
    single_tet_vuel_irregular_case7,
    TetShape::Irregular,
    7,
    VUEL_NODE_ROWS
);

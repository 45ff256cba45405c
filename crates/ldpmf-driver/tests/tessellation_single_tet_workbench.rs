//! Single-tet tessellation and node mass matrices against the Workbench files and the
//! Abaqus/Chrono mass matrices of the cross-code benchmark (copies in `data/single-tet/`,
//! BSD-3, see `data/single-tet/README.md`). formulation.md §1.5-1.6.

use std::path::PathBuf;

use ldpmf_driver::verify::tessellation::{
    MASS_MATRIX_TOLERANCE, SINGLE_TET_DENSITY, SINGLE_TET_GEOMETRIES, SINGLE_TET_TOLERANCE,
    check_single_tet, compare_mass_matrix,
};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/single-tet")
}

#[test]
fn tessellation_single_tet_workbench() {
    for (name, prefix) in SINGLE_TET_GEOMETRIES {
        let check = check_single_tet(&data().join(name), prefix, name).unwrap();
        println!(
            "{name}: {} facets, max_rel_err {:.3e} ({}), frame {:.3e}",
            check.facets, check.max_rel_err, check.worst, check.max_frame_err
        );
        assert_eq!(check.facets, 12);
        assert!(
            check.max_rel_err <= SINGLE_TET_TOLERANCE,
            "{name}: {:.3e} at {}",
            check.max_rel_err,
            check.worst
        );
    }
}

#[test]
fn tessellation_single_tet_mass_matrix_abaqus_chrono() {
    for (name, prefix) in SINGLE_TET_GEOMETRIES {
        for code in ["abaqus", "chrono"] {
            let csv = data()
                .join(name)
                .join("matrices")
                .join(format!("mass_{code}.csv"));
            let err =
                compare_mass_matrix(&data().join(name), prefix, &csv, SINGLE_TET_DENSITY).unwrap();
            println!("{name} vs {code}: {err:.3e}");
            assert!(err <= MASS_MATRIX_TOLERANCE, "{name} vs {code}: {err:.3e}");
        }
    }
}

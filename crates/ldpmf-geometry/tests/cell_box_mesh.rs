//! Cells (formulation.md §1.6) of a jittered structured box mesh: volumes, static moments and
//! second moments of all cells add up to those of the box, exactly; mass matrices are
//! symmetric positive definite.

mod tessellation_common;
use tessellation_common as common;

use ldpmf_geometry::cell::{CellError, cell_properties, node_masses};
use ldpmf_geometry::tessellation::{TessellationOptions, tessellate, tet_volumes};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

fn check_box(seed: u64, jitter: f64) {
    let mesh = common::box_mesh([5, 4, 6], 10.0, jitter, (3.0, 6.0), seed);
    let o = TessellationOptions::from_diameters(&mesh.diameters).unwrap();
    let facets = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &o).unwrap();
    let cells = cell_properties(&mesh.nodes, &mesh.tets, &facets).unwrap();
    let [a, b, c] = mesh.size;
    let volume = a * b * c;
    let tets: f64 = tet_volumes(&mesh.nodes, &mesh.tets).unwrap().iter().sum();
    let cell_sum: f64 = cells.iter().map(|c| c.volume).sum();
    assert!((tets - volume).abs() < 1e-12 * volume);
    assert!(
        (cell_sum - volume).abs() < 1e-12 * volume,
        "{cell_sum} vs {volume}"
    );
    assert!(cells.iter().all(|c| c.volume > 0.0));
    // First moments about the origin: sum_I (F_I + V_I x_I) = V x_c.
    let mut first = Vector3::zeros();
    let mut second = Matrix3::zeros();
    for (cell, x) in cells.iter().zip(&mesh.nodes) {
        let x = x.coords;
        first += cell.first_moment + x * cell.volume;
        second += cell.second_moment
            + cell.first_moment * x.transpose()
            + x * cell.first_moment.transpose()
            + x * x.transpose() * cell.volume;
    }
    let centre = Vector3::new(a, b, c) / 2.0;
    assert!((first - centre * volume).norm() < 1e-11 * volume * centre.norm());
    // int x_p x_q dV over the box [0,a]x[0,b]x[0,c].
    let s = Vector3::new(a, b, c);
    let mut exact = Matrix3::zeros();
    for p in 0..3 {
        for q in 0..3 {
            exact[(p, q)] = if p == q {
                volume * s[p] * s[p] / 3.0
            } else {
                volume * s[p] * s[q] / 4.0
            };
        }
    }
    assert!(
        (second - exact).norm() < 1e-11 * exact.norm(),
        "{second} vs {exact}"
    );
}

#[test]
fn cell_box_mesh_moments_add_up() {
    check_box(1, 0.0);
    check_box(2, 0.15);
}

#[test]
fn cell_mass_matrix_symmetric_positive_definite() {
    let mesh = common::box_mesh([3, 3, 3], 10.0, 0.1, (3.0, 6.0), 3);
    let o = TessellationOptions::from_diameters(&mesh.diameters).unwrap();
    let facets = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &o).unwrap();
    let rho = 2.4e-9;
    let masses = node_masses(&mesh.nodes, &mesh.tets, &facets, rho).unwrap();
    let cells = cell_properties(&mesh.nodes, &mesh.tets, &facets).unwrap();
    for (m, c) in masses.iter().zip(&cells) {
        let mm = m.mass_matrix();
        assert!((mm - mm.transpose()).norm() <= 1e-15 * mm.norm());
        assert!(mm.cholesky().is_some(), "not positive definite: {mm}");
        assert!((m.mass - rho * c.volume).abs() <= 1e-15 * m.mass);
        let lumped = m.lumped();
        assert_eq!(lumped.mass, m.mass);
        assert_eq!(lumped.rotational, m.inertia.diagonal());
        // J about the node >= J about the cell centroid (parallel axis theorem).
        let r = c.centroid_offset();
        let jc = m.inertia - (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m.mass;
        assert!(jc.symmetric_eigenvalues().min() > 0.0);
    }
    assert!(matches!(
        node_masses(&mesh.nodes, &mesh.tets, &facets, 0.0),
        Err(CellError::BadDensity { .. })
    ));
    assert!(matches!(
        cell_properties(&mesh.nodes[..5], &mesh.tets, &facets),
        Err(CellError::TetNodeIndex { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    #[test]
    fn cell_box_mesh_volume_property(seed in 0u64..1000, jitter in 0.0..0.2f64) {
        let mesh = common::box_mesh([3, 2, 2], 10.0, jitter, (2.0, 6.0), seed);
        let o = TessellationOptions::from_diameters(&mesh.diameters).unwrap();
        let facets = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &o).unwrap();
        let cells = cell_properties(&mesh.nodes, &mesh.tets, &facets).unwrap();
        let v: f64 = cells.iter().map(|c| c.volume).sum();
        prop_assert!((v - 12000.0).abs() < 1e-12 * 12000.0, "{}", v);
    }
}

/// Tet 1899 of the cross-code TPB mesh (`tpb/mesh/LDPMgeo000`, BSD-3), at the notch tip: four
/// surface nodes whose fictitious diameter (1.1 d0 = 6.6 mm) exceeds the edges, so the
/// Workbench construction folds. The oriented cells still add up to the tet volume.
#[test]
fn cell_volumes_partition_folded_tet_tpb_notch_tip() {
    use ldpmf_geometry::tessellation::signed_tet_volume;
    use nalgebra::Point3;
    let x = vec![
        Point3::new(48.75, 100.0, 102.165062),
        Point3::new(45.26002502, 100.0, 102.7366257),
        Point3::new(47.5, 100.0, 100.0),
        Point3::new(50.0, 98.03968048, 102.5),
    ];
    let tets = [[0, 1, 2, 3]];
    let o = TessellationOptions::new(6.0).unwrap();
    let facets = tessellate(&x, &[0.0; 4], &tets, &o).unwrap();
    let unsigned: f64 = facets.iter().map(|f| f.sub_volume).sum();
    let v = signed_tet_volume(&x[0], &x[1], &x[2], &x[3]).abs();
    assert!(
        unsigned / v > 1.09,
        "the construction folds here: {}",
        unsigned / v
    );
    let cells = cell_properties(&x, &tets, &facets).unwrap();
    let sum: f64 = cells.iter().map(|c| c.volume).sum();
    assert!((sum - v).abs() <= 1e-12 * v, "{sum} vs {v}");
}

//! The elastic stiffness of the single tetrahedron, K = Σ_f A ℓ Bᵀ D B over its 12 facets
//! (formulation.md §2), against the 24×24 matrices exported from the Abaqus VUEL and Chrono
//! (cross-code benchmark `single-tet/{regular,irregular}/matrices/`, BSD-3, copied to
//! `data/single-tet/*/matrices/`). Inputs: E0 = 30000 MPa, α = 0.2 (the suite's `params.csv`),
//! facet frames, centroids and projected areas of the Workbench facet file.

use std::path::{Path, PathBuf};

use ldpmf_assembly::kinematics::{BMatrix, FacetFrame, FacetGeometry};
use ldpmf_assembly::nalgebra::DMatrix;
use ldpmf_geometry::tessellation::{FACET_NODE_I, FACET_NODE_J};
use ldpmf_geometry::workbench::WorkbenchMesh;

const E0_MPA: f64 = 30000.0;
const ALPHA: f64 = 0.2;
fn data(shape: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/single-tet")
        .join(shape)
}

fn our_stiffness(shape: &str) -> DMatrix<f64> {
    let mesh = WorkbenchMesh::read_dir(&data(shape)).expect("single-tet geometry in data/");
    let tet = mesh.tets[0];
    let facets = mesh.facets.as_ref().expect("facet file");
    let mut k = DMatrix::<f64>::zeros(24, 24);
    for (row, (&a, &b)) in facets
        .iter()
        .zip(FACET_NODE_I.iter().zip(FACET_NODE_J.iter()))
    {
        let (x_i, x_j) = (mesh.nodes[tet[a]], mesh.nodes[tet[b]]);
        let g = FacetGeometry {
            x_i,
            x_j,
            centroid: row.centroid,
            frame: FacetFrame {
                n: row.n,
                m: row.m,
                l: row.l,
            },
            length: (x_j - x_i).norm(),
            area: row.projected_area,
        };
        let kf = BMatrix::new(&g).elastic_stiffness(g.area * g.length, E0_MPA, ALPHA * E0_MPA);
        for (p, gp) in [(0, 6 * a), (6, 6 * b)] {
            for (q, gq) in [(0, 6 * a), (6, 6 * b)] {
                for r in 0..6 {
                    for c in 0..6 {
                        k[(gp + r, gq + c)] += kf[(p + r, q + c)];
                    }
                }
            }
        }
    }
    k
}

fn reference(shape: &str, file: &str) -> DMatrix<f64> {
    let path = data(shape).join("matrices").join(file);
    let text = std::fs::read_to_string(&path).expect("matrix file");
    let v: Vec<f64> = text
        .lines()
        .flat_map(|l| {
            l.split(',')
                .map(|x| x.trim().parse::<f64>().expect("number"))
        })
        .collect();
    assert_eq!(v.len(), 576, "{}", path.display());
    DMatrix::from_row_slice(24, 24, &v)
}

/// max |K − K_ref| / max |K_ref|.
fn rel_max(ours: &DMatrix<f64>, r: &DMatrix<f64>) -> f64 {
    (ours - r).abs().max() / r.abs().max()
}

#[test]
fn stiffness_single_tet_abaqus_regular() {
    let e = rel_max(
        &our_stiffness("regular"),
        &reference("regular", "stiffness_abaqus.csv"),
    );
    println!("regular vs Abaqus: {e:e}");
    assert!(e < 1e-5, "{e}");
}

#[test]
fn stiffness_single_tet_abaqus_irregular() {
    let e = rel_max(
        &our_stiffness("irregular"),
        &reference("irregular", "stiffness_abaqus.csv"),
    );
    println!("irregular vs Abaqus: {e:e}");
    assert!(e < 1e-5, "{e}");
}

#[test]
fn stiffness_single_tet_chrono_regular() {
    let e = rel_max(
        &our_stiffness("regular"),
        &reference("regular", "stiffness_chrono.csv"),
    );
    println!("regular vs Chrono: {e:e}");
    assert!(e < 1e-5, "{e}");
}

#[test]
fn stiffness_single_tet_chrono_irregular() {
    let e = rel_max(
        &our_stiffness("irregular"),
        &reference("irregular", "stiffness_chrono.csv"),
    );
    println!("irregular vs Chrono: {e:e}");
    assert!(e < 1e-5, "{e}");
}

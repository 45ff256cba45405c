//! Which kinematics the Abaqus VUEL uses, decided from its facet strains (cross-code benchmark,
//! trimmed copy in `data/single-tet/`): the small-rotation linear field A(x_K, x) q_K in the
//! reference configuration (formulation.md §2) reproduces the VUEL's eN, eM, eL in the
//! rotation cases (node rotation up to 0.2 rad, nlgeom=YES in Abaqus); finite rotations
//! R(θ) of the rigid bodies do not. The law plays no role in the strains; a linear-elastic
//! facet law (σ_N = E0 ε_N, σ_T = α E0 ε_T) is used, and its stresses match the VUEL on the
//! elastic first rows.

use std::path::{Path, PathBuf};

use ldpmf_assembly::kinematics::{NodeDofs, strain_from_jump};
use ldpmf_assembly::nalgebra::{Rotation3, Vector3};
use ldpmf_constitutive::matrix::{FacetState, FacetStrain, FacetStress};
use ldpmf_driver::verify::single_tet::{
    CaseId, CaseInputs, FacetLaw, Table, TetShape, VolumetricMeasure, rel_rms, replay,
};

/// E0 and α of the suite's params.csv (inputs of the elastic test law).
struct Elastic {
    e0: f64,
    alpha: f64,
}

impl FacetLaw for Elastic {
    fn update(&self, _f: usize, s: &FacetState, d: FacetStrain, _ev: f64) -> FacetState {
        let mut n = *s;
        n.strain = n.strain + d;
        n.stress = FacetStress {
            n: self.e0 * n.strain.n,
            m: self.alpha * self.e0 * n.strain.m,
            l: self.alpha * self.e0 * n.strain.l,
        };
        n
    }
}

fn load(shape: TetShape, case: u8) -> (CaseInputs, Table) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
    let id = CaseId { shape, case };
    let inputs = CaseInputs::load(&root, id).expect("case inputs");
    let table = Table::read(&PathBuf::from(&inputs.dir).join("abaqus_facets.csv")).expect("table");
    (inputs, table)
}

/// Worst rel_rms over facets and components of our strains against the VUEL's.
fn worst_strain_error(shape: TetShape, case: u8, finite_rotation: bool) -> f64 {
    let (inputs, table) = load(shape, case);
    let times = table.times().expect("time column");
    let law = Elastic {
        e0: inputs.law.params.e0,
        alpha: inputs.law.params.alpha,
    };
    let samples = replay(
        &inputs.geometry,
        &inputs.motion,
        &law,
        &times,
        1e-3,
        VolumetricMeasure::Finite,
    );
    let mut worst: f64 = 0.0;
    for (f, facet) in inputs.geometry.facets.iter().enumerate() {
        let g = &facet.geometry;
        let ours: Vec<FacetStrain> = if finite_rotation {
            // rigid bodies rotated by R(θ): point x of body K moves by u_K + (R_K − I)(x − x_K)
            times
                .iter()
                .map(|&t| {
                    let q = inputs.motion.node_dofs(t);
                    let body = |x_k: &ldpmf_assembly::nalgebra::Point3<f64>, q: &NodeDofs| {
                        let r = Rotation3::new(q.theta);
                        q.u + (r * (g.centroid - x_k) - (g.centroid - x_k))
                    };
                    let jump: Vector3<f64> =
                        body(&g.x_j, &q[facet.node_j]) - body(&g.x_i, &q[facet.node_i]);
                    strain_from_jump(&g.frame, g.length, &jump)
                })
                .collect()
        } else {
            samples.iter().map(|s| s.facets[f].strain).collect()
        };
        for (c, pick) in [
            ("eN", (|e: &FacetStrain| e.n) as fn(&FacetStrain) -> f64),
            ("eM", |e: &FacetStrain| e.m),
            ("eL", |e: &FacetStrain| e.l),
        ] {
            let r = table
                .values(&format!("{c}_{}", f + 1))
                .expect("strain column");
            let o: Vec<f64> = ours.iter().map(pick).collect();
            worst = worst.max(rel_rms(&o, &r).0);
        }
    }
    worst
}

#[test]
fn single_tet_vuel_strains_follow_linear_kinematics() {
    for shape in [TetShape::Regular, TetShape::Irregular] {
        for case in [1, 3, 5, 6, 7] {
            let linear = worst_strain_error(shape, case, false);
            println!(
                "{} case {case}: linear kinematics, worst strain rel_rms {:.2e}",
                shape.name(),
                linear
            );
            // the CSV carries 6 significant digits
            assert!(linear < 1e-5, "{} case {case}: {linear}", shape.name());
        }
    }
}

#[test]
fn single_tet_vuel_strains_reject_finite_rotations() {
    for shape in [TetShape::Regular, TetShape::Irregular] {
        for case in [5, 6, 7] {
            let finite = worst_strain_error(shape, case, true);
            println!(
                "{} case {case}: finite rotations, worst strain rel_rms {:.2e}",
                shape.name(),
                finite
            );
            assert!(finite > 1e-3, "{} case {case}: {finite}", shape.name());
        }
    }
}

/// On the first output rows the facets are still elastic (|σ_N| < σ_t): the elastic law's
/// stresses equal the VUEL's there.
#[test]
fn single_tet_vuel_elastic_first_rows() {
    for shape in [TetShape::Regular, TetShape::Irregular] {
        for case in [1, 3, 5, 6, 7] {
            let (inputs, table) = load(shape, case);
            let p = &inputs.law.params;
            let times: Vec<f64> = table.times().expect("times");
            let law = Elastic {
                e0: p.e0,
                alpha: p.alpha,
            };
            let samples = replay(
                &inputs.geometry,
                &inputs.motion,
                &law,
                &times,
                1e-4,
                VolumetricMeasure::Finite,
            );
            let mut checked = 0;
            for (k, s) in samples.iter().enumerate() {
                // elastic while every facet's effective stress is below σ_t
                if s.facets
                    .iter()
                    .any(|f| f.stress.effective(p.alpha) >= 0.99 * p.sigma_t)
                {
                    break;
                }
                for (f, fs) in s.facets.iter().enumerate() {
                    for (c, v) in [
                        ("sN", fs.stress.n),
                        ("sM", fs.stress.m),
                        ("sL", fs.stress.l),
                    ] {
                        let col = table.column(&format!("{c}_{}", f + 1)).expect("column");
                        let r = table.rows[k][col];
                        assert!(
                            (v - r).abs() <= 1e-5 * (1.0 + r.abs()),
                            "{} case {case} t={} {c}{}: {v} vs {r}",
                            shape.name(),
                            s.time,
                            f + 1
                        );
                    }
                }
                checked += 1;
            }
            assert!(checked >= 1, "{} case {case}: no elastic row", shape.name());
        }
    }
}

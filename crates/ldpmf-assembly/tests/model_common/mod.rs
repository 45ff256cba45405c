//! Shared helpers of the model tests: a small generated prism (6–12 mm Fuller grading, the
//! cross-code benchmark's), a deterministic displacement field, one tessellated tetrahedron
//! and the paper's SF fiber law; pseudo-random vectors and the product of a stored lower
//! triangle for the linear-algebra checks.
#![allow(dead_code)]

use ldpmf_assembly::kinematics::NodeDofs;
use ldpmf_assembly::model::Model;
use ldpmf_assembly::nalgebra::{Point3, Vector3};
use ldpmf_constitutive::fiber::{FiberLaw, FiberParams};
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::mesostructure::Mesostructure;

/// The cross-code specimen material (data/materials/crosscode_specimens.ron).
pub fn crosscode_params() -> MatrixParams {
    MatrixParams::from_ron_str(include_str!(
        "../../../../data/materials/crosscode_specimens.ron"
    ))
    .expect("crosscode material")
}

/// A generated prism `l × w × h` mm, seed `seed` (the shared small-specimen mix of
/// `ldpmf_assembly::system::fixtures`).
pub fn prism(l: f64, w: f64, h: f64, seed: u64) -> Mesostructure {
    ldpmf_assembly::system::fixtures::prism_mesostructure(l, w, h, seed).expect("generation")
}

/// Model of a meso-structure with `params`.
pub fn model_of(m: &Mesostructure, params: MatrixParams) -> Model {
    let nodes: Vec<_> = m.nodes.iter().map(|n| n.position).collect();
    Model::new(&nodes, &m.tetrahedra, &m.facets, params).expect("model")
}

/// A smooth, deterministic displacement and rotation field of amplitude `a` (mm, rad/mm).
pub fn field(model: &Model, a: f64) -> Vec<NodeDofs> {
    model
        .nodes
        .iter()
        .map(|p| {
            let s = (0.05 * p.x).sin() + (0.07 * p.y).cos() * (0.03 * p.z).sin();
            NodeDofs::new(
                Vector3::new(
                    a * p.x * 0.01 + a * s,
                    -a * 0.3 * s,
                    a * (0.02 * p.z + s * s),
                ),
                Vector3::new(a * 0.01 * s, a * 0.005, -a * 0.008 * s),
            )
        })
        .collect()
}

/// The SF fiber of the paper (data/fibers/sf.ron, Tables 1 and 4).
pub fn sf_law() -> FiberLaw {
    let p = FiberParams::from_ron_str(include_str!("../../../../data/fibers/sf.ron"), "sf.ron")
        .expect("sf.ron");
    FiberLaw::new(&p, None).expect("law")
}

/// One tetrahedron (mm) and its 12 facets.
pub fn single_tet() -> (
    Vec<Point3<f64>>,
    Vec<[usize; 4]>,
    Vec<ldpmf_geometry::tessellation::Facet>,
) {
    let x = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(12.0, 0.5, -0.3),
        Point3::new(4.0, 11.0, 0.7),
        Point3::new(3.5, 4.0, 10.5),
    ];
    let r = [3.0, 3.5, 4.0, 3.2];
    let facets = ldpmf_geometry::tessellation::tessellate_tet(0, [0, 1, 2, 3], &x, &r)
        .expect("tessellation");
    (x.to_vec(), vec![[0, 1, 2, 3]], facets.to_vec())
}

/// The facet of [`single_tet`] that [`single_fiber_models`] puts its fiber through, and the
/// fiber's embedded lengths (mm).
pub const FIBER_FACET: usize = 0;
pub const FIBER_L_SHORT: f64 = 8.0;
pub const FIBER_L_LONG: f64 = 17.0;

/// [`single_tet`] with the cross-code matrix and one SF fiber ([`sf_law`]) through facet
/// [`FIBER_FACET`] at its centroid, inclined by `angle_deg` from n towards m, embedded
/// [`FIBER_L_SHORT`] and [`FIBER_L_LONG`]: (with the fiber, without it, the crossing).
pub fn single_fiber_models(
    angle_deg: f64,
) -> (Model, Model, ldpmf_geometry::crossing::FiberCrossing) {
    let (nodes, tets, facets) = single_tet();
    let bare = Model::new(&nodes, &tets, &facets, crosscode_params()).expect("model");
    let mut with = bare.clone();
    let fr = bare.facets.geometry[FIBER_FACET].frame;
    let a = angle_deg.to_radians();
    let crossing = ldpmf_geometry::crossing::FiberCrossing {
        facet: FIBER_FACET,
        fiber: 0,
        direction: (fr.n * a.cos() + fr.m * a.sin()).normalize(),
        l_short: FIBER_L_SHORT,
        l_long: FIBER_L_LONG,
        point: bare.facets.geometry[FIBER_FACET].centroid,
    };
    with.attach_fiber_crossings(&[crossing], sf_law())
        .expect("attach");
    (with, bare, crossing)
}

/// `n` pseudo-random numbers in [−0.5, 0.5) (a fixed LCG: the same on every machine).
pub fn pseudo_random(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

/// y = K x for a symmetric K stored as its lower triangle.
pub fn sym_lower_product(
    k: &ldpmf_assembly::faer::sparse::SparseColMat<usize, f64>,
    x: &[f64],
) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    let s = k.symbolic();
    let (cp, ri, v) = (s.col_ptr(), s.row_idx(), k.val());
    for c in 0..x.len() {
        for e in cp[c]..cp[c + 1] {
            let r = ri[e];
            y[r] += v[e] * x[c];
            if r != c {
                y[c] += v[e] * x[r];
            }
        }
    }
    y
}

/// ‖a − b‖ / ‖b‖.
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

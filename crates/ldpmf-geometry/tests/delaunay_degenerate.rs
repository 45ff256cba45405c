//! Delaunay tetrahedralization: degenerate input (co-spherical lattices, coplanar faces) does
//! not crash; the kept tetrahedra are positive and fill the specimen, notch included.

use ldpmf_geometry::delaunay::*;
use ldpmf_geometry::specimen::*;
use ldpmf_geometry::tessellation::signed_tet_volume;
use nalgebra::Point3;
use rand::{Rng, SeedableRng};

fn volume_of(points: &[Point3<f64>], tets: &[[usize; 4]]) -> f64 {
    tets.iter()
        .map(|t| {
            let v = signed_tet_volume(&points[t[0]], &points[t[1]], &points[t[2]], &points[t[3]]);
            assert!(v > 0.0, "tet {t:?} has volume {v}");
            v
        })
        .sum()
}

#[test]
fn cubic_lattice_is_cospherical_and_does_not_crash() {
    let n = 7;
    let mut pts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                pts.push(Point3::new(
                    i as f64 * 10.0,
                    j as f64 * 10.0,
                    k as f64 * 10.0,
                ));
            }
        }
    }
    let cube = Prism::new(60.0, 60.0, 60.0);
    let lattice = specimen_lattice(&pts, &cube, &ExactDelaunay, DEFAULT_SLIVER_RATIO).unwrap();
    let v = volume_of(&pts, &lattice.tetrahedra);
    assert!((v - 216_000.0).abs() / 216_000.0 < 1e-12, "{v}");
    // Every node is used.
    let mut used = vec![false; pts.len()];
    for t in &lattice.tetrahedra {
        for &k in t {
            used[k] = true;
        }
    }
    assert!(used.iter().all(|&u| u));
    // Canonical and sorted.
    assert!(
        lattice
            .tetrahedra
            .iter()
            .all(|t| t[0] < t[1] && t[0] < t[2] && t[0] < t[3])
    );
    assert!(lattice.tetrahedra.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn points_on_a_sphere_do_not_crash() {
    // Fibonacci points on a sphere plus its centre: all but one co-spherical.
    let mut pts = vec![Point3::new(0.0, 0.0, 0.0)];
    let n = 200;
    for k in 0..n {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = k as f64 * 2.399_963_229_728_653;
        pts.push(Point3::new(
            50.0 * r * phi.cos(),
            50.0 * r * phi.sin(),
            50.0 * z,
        ));
    }
    let tets = ExactDelaunay.tetrahedralize(&pts).unwrap();
    assert!(!tets.is_empty());
}

#[test]
fn degenerate_inputs_are_typed_errors() {
    let flat: Vec<Point3<f64>> = (0..20)
        .map(|k| Point3::new(k as f64, (k * k) as f64, 0.0))
        .collect();
    assert!(matches!(
        ExactDelaunay.tetrahedralize(&flat),
        Err(DelaunayError::NotFullDimensional {
            dimension: Some(2),
            ..
        })
    ));
    let mut dup: Vec<Point3<f64>> = (0..8)
        .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64))
        .collect();
    dup.push(dup[3]);
    assert!(matches!(
        ExactDelaunay.tetrahedralize(&dup),
        Err(DelaunayError::Duplicate {
            first: 3,
            second: 8
        })
    ));
    let nan = vec![Point3::new(f64::NAN, 0.0, 0.0); 4];
    assert!(matches!(
        ExactDelaunay.tetrahedralize(&nan),
        Err(DelaunayError::NonFinite { index: 0 })
    ));
}

#[test]
fn notched_prism_lattice_conforms_to_the_notch() {
    // Surface nodes of the EN 14651 beam plus random interior points kept 10.5 mm from them
    // (the particle clearance for d = 10 mm): the tetrahedra fill the notched volume exactly.
    let beam = NotchedPrism::en14651();
    let mut pts: Vec<Point3<f64>> = beam
        .surface_points(10.0)
        .iter()
        .map(|p| p.position)
        .collect();
    let surface = pts.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut placed = 0;
    while placed < 1500 {
        let p = Point3::new(
            rng.random::<f64>() * 550.0,
            rng.random::<f64>() * 150.0,
            rng.random::<f64>() * 150.0,
        );
        if beam.signed_distance(&p) >= 5.0 && surface.iter().all(|q| (q - p).norm() >= 10.5) {
            pts.push(p);
            placed += 1;
        }
    }
    let lattice = specimen_lattice(&pts, &beam, &ExactDelaunay, DEFAULT_SLIVER_RATIO).unwrap();
    assert!(lattice.removed_outside > 0);
    let v = volume_of(&pts, &lattice.tetrahedra);
    assert!(
        (v - beam.volume()).abs() / beam.volume() < 1e-12,
        "{v} vs {}",
        beam.volume()
    );
}

#[test]
fn bad_sliver_ratio_is_rejected() {
    let cube = Prism::new(1.0, 1.0, 1.0);
    let pts: Vec<Point3<f64>> = cube
        .surface_points(1.0)
        .iter()
        .map(|p| p.position)
        .collect();
    assert!(matches!(
        specimen_lattice(&pts, &cube, &ExactDelaunay, 0.5),
        Err(DelaunayError::SliverRatio { .. })
    ));
}

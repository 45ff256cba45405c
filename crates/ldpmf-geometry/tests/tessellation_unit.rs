//! Unit tests of the tessellation (formulation.md §1.5): symmetry of the regular tet,
//! degenerate input, the surface-node rule, frames from a file, thread independence, and the
//! overlap of sub-tetrahedra when particle spheres are larger than the edges.

mod tessellation_common;
use tessellation_common as common;

use ldpmf_geometry::tessellation::{
    Facet, TangentialFrame, TessellationError, TessellationOptions, apply_frames,
    default_tangential_frame, infer_d0, signed_tet_volume, tessellate, tet_volumes,
    volume_to_longest_edge_ratio, volume_to_mean_edge_ratio,
};
use nalgebra::{Point3, Vector3};

fn regular() -> [Point3<f64>; 4] {
    [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.5, 0.866_025_403_784_438_6, 0.0),
        Point3::new(0.5, 0.288_675_134_594_812_9, 0.816_496_580_927_726),
    ]
}

#[test]
fn tessellation_regular_tet_is_symmetric() {
    let x = regular();
    let d = [0.6; 4];
    let o = TessellationOptions::from_diameters(&d).unwrap();
    let f = tessellate(&x, &d, &[[0, 1, 2, 3]], &o).unwrap();
    let v = signed_tet_volume(&x[0], &x[1], &x[2], &x[3]);
    // Benchmark README: volume 0.117851 mm^3; facets.dat: Vol 0.009820927516, pArea
    // 0.02946278255 for every facet.
    assert!((v - 0.117_851).abs() < 1e-6);
    for facet in &f {
        assert!((facet.sub_volume - v / 12.0).abs() < 1e-15);
        assert!((facet.projected_area - 0.029_462_782_55).abs() < 1e-11);
        assert!((facet.area - facet.projected_area).abs() < 1e-15);
    }
    // Equal diameters: T is the centroid.
    let c = (x[0].coords + x[1].coords + x[2].coords + x[3].coords) / 4.0;
    assert!((f[0].vertices[0].coords - c).norm() < 1e-15);
}

#[test]
fn tessellation_surface_nodes_use_fictitious_diameter() {
    let x = regular();
    let o = TessellationOptions::new(0.6 / 1.1).unwrap();
    let a = tessellate(&x, &[0.0; 4], &[[0, 1, 2, 3]], &o).unwrap();
    let b = tessellate(&x, &[0.6; 4], &[[0, 1, 2, 3]], &o).unwrap();
    for (fa, fb) in a.iter().zip(&b) {
        assert!((fa.centroid - fb.centroid).norm() < 1e-15);
    }
    assert_eq!(o.effective_diameter(0.0), 1.1 * o.d0);
    assert_eq!(o.effective_diameter(0.7), 0.7);
    assert_eq!(infer_d0(&[0.0, 7.0, 6.5, 0.0, 9.0]), Some(6.5));
    assert_eq!(infer_d0(&[0.0, 0.0]), None);
    assert!(matches!(
        TessellationOptions::from_diameters(&[0.0, 0.0]),
        Err(TessellationError::NoAggregate { nodes: 2 })
    ));
    assert!(matches!(
        TessellationOptions::new(-1.0),
        Err(TessellationError::BadD0 { .. })
    ));
}

#[test]
fn tessellation_degenerate_input_is_an_error() {
    let o = TessellationOptions::new(0.1).unwrap();
    let mut x = regular().to_vec();
    x.push(Point3::new(0.5, 0.3, 0.0)); // node 4 in the plane z = 0 of nodes 0, 1, 2
    x.push(Point3::new(1.0, 0.0, 0.0)); // node 5 coincides with node 1
    let d = vec![0.2; 6];
    let good = [0, 1, 2, 3];
    assert!(matches!(
        tessellate(&x, &d, &[good, good, [0, 1, 2, 4], [0, 1, 3, 5]], &o),
        Err(TessellationError::ZeroVolume {
            tet: 2,
            nodes: [0, 1, 2, 4],
            ..
        })
    ));
    let err = tessellate(&x, &d, &[good, [0, 1, 3, 5]], &o).unwrap_err();
    assert!(matches!(
        err,
        TessellationError::CoincidentNodes {
            tet: 1,
            a: 1,
            b: 5,
            ..
        }
    ));
    assert!(err.to_string().contains("tetrahedron 1"));
    assert!(matches!(
        tessellate(&x, &d, &[[0, 1, 2, 9]], &o),
        Err(TessellationError::NodeIndex {
            tet: 0,
            node: 9,
            nodes: 6
        })
    ));
    assert!(matches!(
        tessellate(&x, &d[..5], &[good], &o),
        Err(TessellationError::DiameterCount {
            diameters: 5,
            nodes: 6
        })
    ));
    let mut bad_d = d.clone();
    bad_d[3] = f64::NAN;
    assert!(matches!(
        tessellate(&x, &bad_d, &[good], &o),
        Err(TessellationError::BadDiameter { node: 3, .. })
    ));
    assert!(tet_volumes(&x, &[[0, 1, 2, 7]]).is_err());
}

#[test]
fn tessellation_default_frame_is_orthonormal() {
    for n in [
        Vector3::x(),
        -Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0).normalize(),
        Vector3::new(-0.3, 0.9, 1e-9).normalize(),
    ] {
        let (m, l) = default_tangential_frame(&n);
        assert!((m.norm() - 1.0).abs() < 1e-15 && m.dot(&n).abs() < 1e-15);
        assert!((l - n.cross(&m)).norm() < 1e-15);
    }
}

#[test]
fn tessellation_apply_frames_checks_and_cleans() {
    let x = regular();
    let d = [0.6; 4];
    let o = TessellationOptions::from_diameters(&d).unwrap();
    let mut f = tessellate(&x, &d, &[[0, 1, 2, 3]], &o).unwrap();
    // A frame rotated in the plane by 30 degrees, perturbed by 1e-11.
    let frames: Vec<TangentialFrame> = f
        .iter()
        .map(|g| {
            let (s, c) = 30f64.to_radians().sin_cos();
            let m = g.m * c + g.l * s + g.n * 1e-11;
            TangentialFrame {
                m,
                l: g.n.cross(&m),
            }
        })
        .collect();
    apply_frames(&mut f, &frames, 1e-8).unwrap();
    for (g, fr) in f.iter().zip(&frames) {
        assert!(g.m.dot(&g.n).abs() < 1e-15);
        assert!((g.m - fr.m).norm() < 1e-10);
    }
    let mut left = frames.clone();
    left[3].l = -left[3].l;
    assert!(matches!(
        apply_frames(&mut f, &left, 1e-8),
        Err(TessellationError::BadFrame { facet: 3, .. })
    ));
    assert!(matches!(
        apply_frames(&mut f, &frames[..5], 1e-8),
        Err(TessellationError::FrameCount {
            frames: 5,
            facets: 12
        })
    ));
}

fn bits(f: &[Facet]) -> Vec<u64> {
    f.iter()
        .flat_map(|g| {
            let mut v = vec![g.tet as u64, g.i as u64, g.j as u64];
            v.extend(
                g.vertices
                    .iter()
                    .flat_map(|p| p.coords.iter().map(|c| c.to_bits())),
            );
            v.extend([g.area, g.projected_area, g.sub_volume, g.length].map(f64::to_bits));
            v.extend(g.m.iter().chain(g.l.iter()).map(|c| c.to_bits()));
            v
        })
        .collect()
}

#[test]
fn tessellation_same_bits_on_one_and_two_threads() {
    let mesh = common::box_mesh([6, 5, 4], 10.0, 0.15, (3.0, 5.0), 7);
    let o = TessellationOptions::new(3.0).unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &o).unwrap())
    };
    let one = run(1);
    assert_eq!(one.len(), 12 * mesh.tets.len());
    assert_eq!(bits(&one), bits(&run(2)));
}

/// One of the four tets at the notch tip of the benchmark TPB mesh (`tpb/mesh/LDPMgeo000`,
/// tet 1899, nodes 707 792 750 1107; cross-code benchmark, BSD-3): four surface nodes whose
/// fictitious diameter 1.1 d0 = 6.6 mm exceeds the tet's edges (2.3-5.1 mm). The face points
/// then leave their faces and the |sub-volumes| (Workbench `Vol`, absolute values) overlap:
/// they add up to 1.098 times the tet volume, while their oriented sum is still exact.
#[test]
fn tessellation_overlapping_spheres_overlap_sub_tets_tpb_notch_tip() {
    let x = [
        Point3::new(48.75, 100.0, 102.165062),
        Point3::new(45.26002502, 100.0, 102.7366257),
        Point3::new(47.5, 100.0, 100.0),
        Point3::new(50.0, 98.03968048, 102.5),
    ];
    let d = [0.0; 4];
    let o = TessellationOptions::new(6.0).unwrap();
    let f = tessellate(&x, &d, &[[0, 1, 2, 3]], &o).unwrap();
    let v = signed_tet_volume(&x[0], &x[1], &x[2], &x[3]).abs();
    let sum: f64 = f.iter().map(|g| g.sub_volume).sum();
    assert!((sum / v - 1.0979).abs() < 1e-3, "{}", sum / v);
    // Oriented sum: each sub-tet signed like the same sub-tet built from the tet centroid,
    // face centroid and edge midpoint (a proper decomposition).
    let c = Point3::from((x[0].coords + x[1].coords + x[2].coords + x[3].coords) / 4.0);
    let mut oriented = 0.0;
    for (k, g) in f.iter().enumerate() {
        let face = ldpmf_geometry::tessellation::FACET_FACE[k];
        let others: Vec<usize> = (0..4).filter(|&q| q != face).collect();
        let fc = Point3::from(others.iter().map(|&q| x[q].coords).sum::<Vector3<f64>>() / 3.0);
        let e = Point3::from((x[g.i].coords + x[g.j].coords) / 2.0);
        for node in [g.i, g.j] {
            let reference = signed_tet_volume(&x[node], &c, &fc, &e).signum();
            let [t, ff, ee] = g.vertices;
            oriented += reference * signed_tet_volume(&x[node], &t, &ff, &ee);
        }
    }
    assert!((oriented - v).abs() < 1e-12 * v, "{oriented} vs {v}");
    assert!(f.iter().all(|g| g.projected_area > 0.0));
}

#[test]
fn tet_quality_ratios_mean_and_longest_edge() {
    // Regular tetrahedron, unit edges: 6 V = 1/sqrt(2) and L_mean = L_max = 1.
    let x = regular();
    let r = std::f64::consts::FRAC_1_SQRT_2;
    assert!((volume_to_mean_edge_ratio(&x[0], &x[1], &x[2], &x[3]) - r).abs() < 1e-12);
    assert!((volume_to_longest_edge_ratio(&x[0], &x[1], &x[2], &x[3]) - r).abs() < 1e-12);
    // Corner tetrahedron of the unit cube: 6 V = 1, edges 1, 1, 1, sqrt2, sqrt2, sqrt2.
    let o = Point3::origin();
    let (a, b, c) = (
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(0.0, 0.0, 1.0),
    );
    let mean = (3.0 + 3.0 * 2f64.sqrt()) / 6.0;
    assert!((volume_to_mean_edge_ratio(&o, &a, &b, &c) - 1.0 / mean.powi(3)).abs() < 1e-12);
    assert!((volume_to_longest_edge_ratio(&o, &a, &b, &c) - 2f64.powf(-1.5)).abs() < 1e-12);
    // Orientation does not matter; a flat one gives 0.
    assert_eq!(
        volume_to_mean_edge_ratio(&o, &b, &a, &c),
        volume_to_mean_edge_ratio(&o, &a, &b, &c)
    );
    let flat = Point3::new(1.0, 1.0, 0.0);
    assert_eq!(volume_to_longest_edge_ratio(&o, &a, &b, &flat), 0.0);
}

//! Specimen shapes: signed distance (against a brute-force oracle), volume, surface nodes,
//! sub-regions, errors.

use ldpmf_geometry::specimen::*;
use ldpmf_geometry::surface::surface_nodes;
use nalgebra::Point3;
use proptest::prelude::*;
use std::collections::HashSet;

/// An axis-aligned rectangle: a box with one zero extent.
type Rect = ([f64; 3], [f64; 3]);

fn dist_to_rect(p: &Point3<f64>, r: &Rect) -> f64 {
    (0..3)
        .map(|k| {
            let d = (r.0[k] - p[k]).max(p[k] - r.1[k]).max(0.0);
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

/// The boundary of the notched prism as rectangles (independent of the implementation).
fn notched_boundary(s: &NotchedPrism) -> Vec<Rect> {
    let [x0, y0, z0] = s.origin_mm;
    let (x9, y9, z9) = (x0 + s.length_mm, y0 + s.width_mm, z0 + s.height_mm);
    let (x1, x2) = s.notch_x_range();
    let zd = z0 + s.notch_depth_mm;
    let mut r = vec![
        ([x0, y0, z0], [x1, y9, z0]),
        ([x2, y0, z0], [x9, y9, z0]),
        ([x0, y0, z9], [x9, y9, z9]),
        ([x0, y0, z0], [x0, y9, z9]),
        ([x9, y0, z0], [x9, y9, z9]),
        ([x1, y0, z0], [x1, y9, zd]),
        ([x2, y0, z0], [x2, y9, zd]),
        ([x1, y0, zd], [x2, y9, zd]),
    ];
    for y in [y0, y9] {
        r.push(([x0, y, z0], [x1, y, zd]));
        r.push(([x2, y, z0], [x9, y, zd]));
        r.push(([x0, y, zd], [x9, y, z9]));
    }
    r
}

fn small_notched() -> NotchedPrism {
    NotchedPrism {
        origin_mm: [10.0, -5.0, 2.0],
        length_mm: 200.0,
        width_mm: 80.0,
        height_mm: 100.0,
        notch_width_mm: 4.0,
        notch_depth_mm: 25.0,
        notch_center_x_mm: None,
    }
}

proptest! {
    #[test]
    fn notched_prism_signed_distance_matches_brute_force(
        x in -20.0f64..240.0, y in -20.0f64..100.0, z in -20.0f64..130.0,
    ) {
        let s = small_notched();
        let p = Point3::new(x, y, z);
        let oracle = notched_boundary(&s)
            .iter()
            .map(|r| dist_to_rect(&p, r))
            .fold(f64::INFINITY, f64::min);
        let sd = s.signed_distance(&p);
        if s.contains(&p) {
            // Exact inside the material.
            prop_assert!((sd - oracle).abs() < 1e-9, "inside: {sd} vs {oracle}");
        } else {
            // A lower bound outside, exact inside the notch.
            prop_assert!(-sd <= oracle + 1e-9, "outside: {sd} vs {oracle}");
            if s.in_notch(&p) {
                prop_assert!((-sd - oracle).abs() < 1e-9, "notch: {sd} vs {oracle}");
            }
        }
    }

    #[test]
    fn cylinder_signed_distance_is_exact(
        x in -450.0f64..450.0, y in -450.0f64..450.0, z in -30.0f64..110.0,
    ) {
        let c = Cylinder::new(800.0, 75.0);
        let p = Point3::new(x, y, z);
        let rho = (x * x + y * y).sqrt();
        let sd = c.signed_distance(&p);
        let inside = rho <= 400.0 && (0.0..=75.0).contains(&z);
        prop_assert_eq!(c.contains(&p), inside);
        // Brute force: distance to mantle, top and bottom disks.
        let d_mantle = ((rho - 400.0).powi(2) + (z.clamp(0.0, 75.0) - z).powi(2)).sqrt();
        let d_disk = |zz: f64| ((rho - rho.min(400.0)).powi(2) + (z - zz).powi(2)).sqrt();
        let oracle = d_mantle.min(d_disk(0.0)).min(d_disk(75.0));
        prop_assert!((sd.abs() - oracle).abs() < 1e-9, "{sd} vs {oracle}");
    }
}

#[test]
fn volumes_and_bounds() {
    let beam = NotchedPrism::en14651();
    beam.validate().unwrap();
    assert_eq!(beam.volume(), 550.0 * 150.0 * 150.0 - 4.0 * 25.0 * 150.0);
    assert_eq!(beam.notch_x_range(), (273.0, 277.0));
    let b = beam.bounds();
    assert_eq!(b.max, Point3::new(550.0, 150.0, 150.0));
    let c = Cylinder::new(600.0, 60.0);
    assert!((c.volume() - std::f64::consts::PI * 300.0 * 300.0 * 60.0).abs() < 1e-6);
    let n = c.rim_segments(10.0) as f64;
    let poly = 0.5 * n * 300.0f64.powi(2) * (std::f64::consts::TAU / n).sin() * 60.0;
    assert_eq!(c.lattice_volume(10.0), poly);
    assert!((poly - c.volume()) / c.volume() > -1e-3);
}

fn check_surface_points(s: &dyn Specimen, spacing: f64) -> Vec<SurfacePoint> {
    let pts = surface_nodes(s, spacing).unwrap();
    let mut seen = HashSet::new();
    for p in &pts {
        assert!(
            s.signed_distance(&p.position).abs() < 1e-9,
            "{:?} off the surface",
            p.position
        );
        assert!(seen.insert([
            p.position.x.to_bits(),
            p.position.y.to_bits(),
            p.position.z.to_bits()
        ]));
    }
    // Corners first, then edges, then faces.
    let rank = |k: SurfaceKind| match k {
        SurfaceKind::Corner => 0,
        SurfaceKind::Edge => 1,
        SurfaceKind::Face => 2,
    };
    assert!(pts.windows(2).all(|w| rank(w[0].kind) <= rank(w[1].kind)));
    pts
}

#[test]
fn prism_surface_points_cover_faces_edges_corners() {
    let p = Prism::new(100.0, 50.0, 30.0);
    let pts = check_surface_points(&p, 10.0);
    // 11 x 6 x 4 lattice, boundary points only.
    assert_eq!(pts.len(), 11 * 6 * 4 - 9 * 4 * 2);
    assert_eq!(
        pts.iter().filter(|p| p.kind == SurfaceKind::Corner).count(),
        8
    );
    assert_eq!(
        pts.iter().filter(|p| p.kind == SurfaceKind::Edge).count(),
        4 * (9 + 4 + 2)
    );
}

#[test]
fn notched_prism_surface_points_include_notch_faces() {
    let beam = NotchedPrism::en14651();
    let pts = check_surface_points(&beam, 10.0);
    // 8 outer corners + 8 notch corners (mouth and tip on both side faces).
    assert_eq!(
        pts.iter().filter(|p| p.kind == SurfaceKind::Corner).count(),
        16
    );
    // Nodes on both walls at the same (y, z): mirrored grids.
    let wall = |x: f64| -> HashSet<[u64; 2]> {
        pts.iter()
            .filter(|p| p.position.x == x && p.position.z <= 25.0)
            .map(|p| [p.position.y.to_bits(), p.position.z.to_bits()])
            .collect()
    };
    let (a, b) = (wall(273.0), wall(277.0));
    assert_eq!(a, b);
    assert_eq!(a.len(), 16 * 4);
    // Nothing inside the notch.
    assert!(pts.iter().all(|p| !beam.in_notch(&p.position)));
}

#[test]
fn cylinder_surface_points_rings() {
    let c = Cylinder::new(600.0, 60.0);
    let pts = check_surface_points(&c, 10.0);
    let n = c.rim_segments(10.0);
    assert_eq!(
        pts.iter().filter(|p| p.kind == SurfaceKind::Edge).count(),
        2 * n
    );
    assert_eq!(
        pts.iter().filter(|p| p.kind == SurfaceKind::Corner).count(),
        0
    );
    // About one node per spacing^2 of surface.
    let area = 2.0 * std::f64::consts::PI * 300.0 * 300.0 + std::f64::consts::TAU * 300.0 * 60.0;
    let per_node = area / pts.len() as f64;
    assert!(
        (70.0..130.0).contains(&per_node),
        "{per_node} mm^2 per node"
    );
}

#[test]
fn particle_region_clips_the_specimen() {
    let beam = SpecimenShape::NotchedPrism(NotchedPrism::en14651());
    let mid = Aabb::new(
        Point3::new(200.0, -1.0, -1.0),
        Point3::new(350.0, 151.0, 151.0),
    );
    match beam.clipped(&mid).unwrap() {
        SpecimenShape::NotchedPrism(n) => {
            assert_eq!(n.origin_mm, [200.0, 0.0, 0.0]);
            assert_eq!(n.length_mm, 150.0);
            assert_eq!(n.notch_x_range(), (273.0, 277.0));
            assert_eq!(n.volume(), 150.0 * 150.0 * 150.0 - 4.0 * 25.0 * 150.0);
        }
        other => panic!("{other:?}"),
    }
    let end = Aabb::new(Point3::new(0.0, 0.0, 0.0), Point3::new(100.0, 150.0, 150.0));
    assert!(matches!(
        beam.clipped(&end).unwrap(),
        SpecimenShape::Prism(_)
    ));
    let through = Aabb::new(Point3::new(0.0, 0.0, 0.0), Point3::new(275.0, 150.0, 150.0));
    assert!(matches!(
        beam.clipped(&through),
        Err(SpecimenError::Region { .. })
    ));
    let outside = Aabb::new(
        Point3::new(600.0, 0.0, 0.0),
        Point3::new(700.0, 150.0, 150.0),
    );
    assert!(matches!(
        beam.clipped(&outside),
        Err(SpecimenError::Region { .. })
    ));
    let panel = SpecimenShape::Cylinder(Cylinder::new(600.0, 60.0));
    assert!(matches!(
        panel.clipped(&mid),
        Err(SpecimenError::Region { .. })
    ));
}

#[test]
fn degenerate_dimensions_are_typed_errors() {
    let e = Prism::new(100.0, 0.0, 50.0).validate().unwrap_err();
    assert!(
        matches!(e, SpecimenError::Degenerate { ref field, value, .. } if field == "specimen.width_mm" && value == 0.0)
    );
    assert!(e.to_string().contains("specimen.width_mm"));
    assert!(Cylinder::new(f64::NAN, 60.0).validate().is_err());
    let mut n = NotchedPrism::en14651();
    n.notch_depth_mm = 150.0;
    assert!(matches!(n.validate(), Err(SpecimenError::Notch { .. })));
    let mut n = NotchedPrism::en14651();
    n.notch_center_x_mm = Some(1.0);
    assert!(matches!(n.validate(), Err(SpecimenError::Notch { .. })));
    assert!(matches!(
        surface_nodes(&Prism::new(1.0, 1.0, 1.0), 0.0),
        Err(SpecimenError::Spacing { .. })
    ));
}

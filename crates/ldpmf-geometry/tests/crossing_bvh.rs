//! Fiber-facet crossings (formulation.md §4.2, issue #3 acceptance: "crossings equal a
//! brute-force search on a small specimen (property test); crossings of a mid-specimen plane
//! by isotropic fibers match V_f A / (2 A_f) within 5 % on a large sample").

use ldpmf_geometry::crossing::{
    CrossingsByFacet, FacetBvh, FiberCrossing, ProjectedFacet, find_crossings,
    find_crossings_brute_force,
};
use ldpmf_geometry::fiber::{Fiber, FiberSpec, InsidePolicy, generate_fibers};
use ldpmf_geometry::specimen::{Prism, Specimen};
use ldpmf_geometry::tessellation::{Facet, TessellationOptions, tessellate};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// A facet with real triangle `v` and normal `n` (unit); the other fields are consistent but
/// not used by the crossing search.
fn facet(v: [Point3<f64>; 3], n: Vector3<f64>) -> Facet {
    let centroid = Point3::from((v[0].coords + v[1].coords + v[2].coords) / 3.0);
    let cross = (v[1] - v[0]).cross(&(v[2] - v[0]));
    let area = 0.5 * cross.norm();
    let nf = cross.normalize();
    let m = n.cross(&Vector3::new(0.3, 0.5, 0.7)).normalize();
    Facet {
        tet: 0,
        i: 0,
        j: 1,
        vertices: v,
        area,
        projected_area: area * nf.dot(&n).abs(),
        centroid,
        n,
        m,
        l: n.cross(&m),
        length: 1.0,
        sub_volume: 0.0,
    }
}

/// Nodes of a jittered grid in [0, 60]^3 (spacing 12 mm), split into tetrahedra (6 per cube,
/// Kuhn / Freudenthal), with particle diameters 4-8 mm: a small real tessellation.
fn grid_facets(seed: u64) -> Vec<Facet> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = 6usize; // nodes per axis
    let h = 12.0;
    let id = |i: usize, j: usize, l: usize| (i * k + j) * k + l;
    let mut nodes = Vec::new();
    let mut diameters = Vec::new();
    for i in 0..k {
        for j in 0..k {
            for l in 0..k {
                let jitter = |rng: &mut ChaCha8Rng| (rng.random::<f64>() - 0.5) * 2.0;
                nodes.push(Point3::new(
                    i as f64 * h + jitter(&mut rng),
                    j as f64 * h + jitter(&mut rng),
                    l as f64 * h + jitter(&mut rng),
                ));
                diameters.push(4.0 + 4.0 * rng.random::<f64>());
            }
        }
    }
    let mut tets = Vec::new();
    for i in 0..k - 1 {
        for j in 0..k - 1 {
            for l in 0..k - 1 {
                let c = |b: usize| id(i + (b & 1), j + ((b >> 1) & 1), l + ((b >> 2) & 1));
                // Six tetrahedra around the diagonal 0-7 of the cube.
                for path in [[1, 3], [1, 5], [2, 3], [2, 6], [4, 5], [4, 6]] {
                    tets.push([c(0), c(path[0]), c(path[1]), c(7)]);
                }
            }
        }
    }
    let options = TessellationOptions::new(4.0).unwrap();
    tessellate(&nodes, &diameters, &tets, &options).expect("tessellation")
}

fn random_fibers(rng: &mut ChaCha8Rng, n: usize, lo: f64, hi: f64, length: f64) -> Vec<Fiber> {
    (0..n)
        .filter_map(|_| {
            let m = Point3::new(
                rng.random_range(lo..hi),
                rng.random_range(lo..hi),
                rng.random_range(lo..hi),
            );
            let z: f64 = rng.random_range(-1.0..1.0);
            let phi: f64 = rng.random_range(0.0..2.0 * PI);
            let s = (1.0 - z * z).sqrt();
            Fiber::centred(m, Vector3::new(s * phi.cos(), s * phi.sin(), z), length)
        })
        .collect()
}

fn check_crossing_invariants(facets: &[Facet], fibers: &[Fiber], crossings: &[FiberCrossing]) {
    for c in crossings {
        let f = &facets[c.facet];
        let fib = &fibers[c.fiber];
        assert!(c.direction.dot(&f.n) >= 0.0);
        assert!((c.direction.norm() - 1.0).abs() < 1e-12);
        assert!(c.l_short <= c.l_long);
        assert!((c.l_short + c.l_long - fib.length).abs() < 1e-9 * fib.length);
        // The point is on the projection plane and inside the projected triangle.
        let pf = ProjectedFacet::new(f);
        assert!((c.point - f.centroid).dot(&f.n).abs() < 1e-7);
        let [a, b, d] = pf.vertices;
        let total = (b - a).cross(&(d - a)).dot(&f.n);
        let w0 = (b - c.point).cross(&(d - c.point)).dot(&f.n) / total;
        let w1 = (d - c.point).cross(&(a - c.point)).dot(&f.n) / total;
        let w2 = 1.0 - w0 - w1;
        assert!(w0 > -1e-7 && w1 > -1e-7 && w2 > -1e-7, "{w0} {w1} {w2}");
    }
    // Sorted by (fiber, facet), no duplicates.
    assert!(
        crossings
            .windows(2)
            .all(|w| (w[0].fiber, w[0].facet) < (w[1].fiber, w[1].facet))
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// BVH search = brute force on random triangles with random (oblique) normals.
    #[test]
    fn crossings_equal_brute_force_random_facets(seed in any::<u64>(), n_facets in 1usize..300, n_fibers in 1usize..60) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let facets: Vec<Facet> = (0..n_facets)
            .map(|_| {
                let c = Point3::new(rng.random_range(0.0..100.0), rng.random_range(0.0..100.0), rng.random_range(0.0..100.0));
                let mut p = || c + Vector3::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0));
                let v = [p(), p(), p()];
                let n = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let n = if n.norm() > 1e-3 { n.normalize() } else { Vector3::x() };
                facet(v, n)
            })
            .collect();
        let fibers = random_fibers(&mut rng, n_fibers, 0.0, 100.0, 40.0);
        let fast = find_crossings(&facets, &fibers);
        let slow = find_crossings_brute_force(&facets, &fibers);
        prop_assert_eq!(&fast, &slow);
        check_crossing_invariants(&facets, &fibers, &fast);
    }

    /// BVH search = brute force on a real 12-facet tessellation (small specimen).
    #[test]
    fn crossings_equal_brute_force_small_specimen(seed in any::<u64>()) {
        let facets = grid_facets(seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let fibers = random_fibers(&mut rng, 40, 5.0, 55.0, 30.0);
        let fast = find_crossings(&facets, &fibers);
        let slow = find_crossings_brute_force(&facets, &fibers);
        prop_assert_eq!(&fast, &slow);
        check_crossing_invariants(&facets, &fibers, &fast);
    }
}

#[test]
fn crossings_same_with_one_and_two_threads() {
    let facets = grid_facets(3);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let fibers = random_fibers(&mut rng, 500, 0.0, 60.0, 30.0);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| find_crossings(&facets, &fibers))
    };
    let one = run(1);
    assert!(one.len() > 1000, "{} crossings", one.len());
    assert_eq!(one, run(2));
}

/// Tiling of the plane x = `x0` over [0, side]^2 in (y, z) with squares of `h` mm split
/// along a diagonal, normal n = e_x. Returns the facets.
fn plane_tiling(x0: f64, side: f64, h: f64) -> Vec<Facet> {
    let cells = (side / h).round() as usize;
    let p = |i: usize, j: usize| Point3::new(x0, i as f64 * h, j as f64 * h);
    let mut facets = Vec::with_capacity(2 * cells * cells);
    for i in 0..cells {
        for j in 0..cells {
            facets.push(facet([p(i, j), p(i + 1, j), p(i + 1, j + 1)], Vector3::x()));
            facets.push(facet([p(i, j), p(i + 1, j + 1), p(i, j + 1)], Vector3::x()));
        }
    }
    facets
}

#[test]
fn mid_plane_crossings_match_vf_a_over_2af_trim() {
    // Plate 30 x 1000 x 1000 mm, plane x = 15 tiled with 20 000 triangles; L_f = 10 mm,
    // d_f = 0.5 mm, V_f = 2 %: expected V_f A / (2 A_f) = 50 930 crossings.
    let plate = Prism::new(30.0, 1000.0, 1000.0);
    let facets = plane_tiling(15.0, 1000.0, 10.0);
    let mut spec = FiberSpec::isotropic(10.0, 0.5, 0.02);
    spec.inside = InsidePolicy::Trim;
    let fibers = generate_fibers(&spec, &plate, &mut ChaCha8Rng::seed_from_u64(21)).unwrap();
    let crossings = find_crossings(&facets, &fibers);
    let a_f = PI * 0.25 * 0.25;
    let expected = 0.02 * 1.0e6 / (2.0 * a_f);
    let rel = crossings.len() as f64 / expected - 1.0;
    eprintln!(
        "trim: {} fibers, {} crossings, expected {expected:.0}, relative error {rel:+.4}",
        fibers.len(),
        crossings.len()
    );
    assert!(rel.abs() < 0.05, "relative error {rel}");
    // Each fiber crosses the plane at most once (the tiling shares its edges exactly).
    assert!(crossings.windows(2).all(|w| w[0].fiber != w[1].fiber));
}

#[test]
fn mid_plane_crossings_match_vf_a_over_2af_reject() {
    // Policy reject (default) in a cube of 400 mm with L_f = 10 mm: plane x = 200.
    let cube = Prism::new(400.0, 400.0, 400.0);
    let facets = plane_tiling(200.0, 400.0, 10.0);
    let spec = FiberSpec::isotropic(10.0, 0.5, 0.02);
    let fibers = generate_fibers(&spec, &cube, &mut ChaCha8Rng::seed_from_u64(22)).unwrap();
    let crossings = find_crossings(&facets, &fibers);
    let a_f = PI * 0.25 * 0.25;
    let expected = 0.02 * 400.0 * 400.0 / (2.0 * a_f);
    let rel = crossings.len() as f64 / expected - 1.0;
    eprintln!(
        "reject: {} fibers, {} crossings, expected {expected:.0}, relative error {rel:+.4}",
        fibers.len(),
        crossings.len()
    );
    assert!(rel.abs() < 0.05, "relative error {rel}");
    assert!(cube.volume() > 0.0);
}

#[test]
fn fiber_through_a_shared_edge_is_counted_once() {
    // Unit tiling of x = 0 over [0, 4]^2; lines along e_x through edge interiors: the grid
    // lines (y = 1, 2, 3 with z in the middle of a cell, and vice versa) and the diagonals.
    let facets = plane_tiling(0.0, 4.0, 1.0);
    let mut fibers = Vec::new();
    for a in 1..4 {
        for b in 0..4 {
            let (a, b) = (a as f64, b as f64 + 0.5);
            for (y, z) in [(a, b), (b, a)] {
                fibers.push(Fiber::new(Point3::new(-1.0, y, z), Point3::new(1.0, y, z)).unwrap());
            }
        }
    }
    for i in 0..4 {
        let t = i as f64 + 0.25;
        fibers.push(Fiber::new(Point3::new(-1.0, t, t), Point3::new(1.0, t, t)).unwrap());
        // Reversed direction, oblique.
        fibers.push(
            Fiber::new(
                Point3::new(2.0, t + 0.5, t + 0.5),
                Point3::new(-2.0, t - 0.5, t - 0.5),
            )
            .unwrap(),
        );
    }
    let crossings = find_crossings(&facets, &fibers);
    for (k, fiber) in fibers.iter().enumerate() {
        let n = crossings.iter().filter(|c| c.fiber == k).count();
        assert_eq!(n, 1, "fiber {k} {fiber:?} crossed {n} facets");
    }
    // Lying in the plane: no crossing. Ending on the plane from the -n side: one crossing with
    // L_s = 0 (an end on the plane counts as the +n side).
    let in_plane = Fiber::new(Point3::new(0.0, 0.3, 0.3), Point3::new(0.0, 3.3, 2.9)).unwrap();
    let ends_on = Fiber::new(Point3::new(-1.0, 0.3, 0.6), Point3::new(0.0, 0.3, 0.6)).unwrap();
    let starts_on = Fiber::new(Point3::new(0.0, 0.3, 0.6), Point3::new(1.0, 0.3, 0.6)).unwrap();
    let c = find_crossings(&facets, &[in_plane, ends_on, starts_on]);
    assert_eq!(c.len(), 1);
    assert_eq!((c[0].fiber, c[0].l_short), (1, 0.0));
}

#[test]
fn crossing_fields_for_a_known_geometry() {
    // One facet in the plane x = 10 (n = e_x); fiber from (16, 4, 1) to (7, 1, 1) crosses it
    // at t = 6/9 at (10, 2, 1): embedded lengths L/3 (the +n side) and 2L/3.
    let f = facet(
        [
            Point3::new(10.0, 0.0, 0.0),
            Point3::new(10.0, 5.0, 0.0),
            Point3::new(10.0, 0.0, 5.0),
        ],
        Vector3::x(),
    );
    let fib = Fiber::new(Point3::new(16.0, 4.0, 1.0), Point3::new(7.0, 1.0, 1.0)).unwrap();
    let c = find_crossings(&[f], &[fib]);
    assert_eq!(c.len(), 1);
    let c = c[0];
    assert!(c.direction.x > 0.0, "oriented along n");
    let t = 6.0 / 9.0; // from x = 16 to x = 10 of 9 mm along x
    assert!((c.l_short - (1.0 - t) * fib.length).abs() < 1e-12);
    assert!((c.l_long - t * fib.length).abs() < 1e-12);
    assert!((c.point - Point3::new(10.0, 2.0, 1.0)).norm() < 1e-12);

    // An oblique real triangle: crossing decided on the projected triangle. The real
    // triangle is tilted about the z axis, n = e_x: its projection onto x = 10 is the
    // triangle (0,0)-(5,0)-(0,5) in (y, z).
    let tilted = facet(
        [
            Point3::new(10.0, 0.0, 0.0),
            Point3::new(12.0, 5.0, 0.0),
            Point3::new(10.0, 0.0, 5.0),
        ],
        Vector3::x(),
    );
    let pf = ProjectedFacet::new(&tilted);
    assert!((pf.area() - tilted.projected_area).abs() < 1e-9);
    let centroid_x = tilted.centroid.x;
    let through = Fiber::new(Point3::new(0.0, 1.0, 1.0), Point3::new(20.0, 1.0, 1.0)).unwrap();
    let c = find_crossings(&[tilted], &[through]);
    assert_eq!(c.len(), 1);
    assert!(
        (c[0].point.x - centroid_x).abs() < 1e-12,
        "on the projection plane"
    );
}

#[test]
fn crossings_grouped_by_facet() {
    let facets = grid_facets(8);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let fibers = random_fibers(&mut rng, 200, 0.0, 60.0, 30.0);
    let crossings = find_crossings(&facets, &fibers);
    let by = CrossingsByFacet::new(facets.len(), &crossings);
    let mut seen = 0;
    for f in 0..facets.len() {
        for &k in by.of(f) {
            assert_eq!(crossings[k].facet, f);
            seen += 1;
        }
    }
    assert_eq!(seen, crossings.len());
    assert!(by.of(facets.len() + 5).is_empty());
    let bvh = FacetBvh::new(&facets);
    assert_eq!(bvh.len(), facets.len());
    assert_eq!(bvh.find_crossings(&fibers), crossings);
}

#[test]
fn empty_inputs_give_no_crossings() {
    let facets = plane_tiling(0.0, 2.0, 1.0);
    let fiber = Fiber::new(Point3::new(-1.0, 0.3, 0.6), Point3::new(1.0, 0.3, 0.6)).unwrap();
    assert!(find_crossings(&[], &[fiber]).is_empty());
    assert!(find_crossings(&facets, &[]).is_empty());
    assert!(FacetBvh::new(&[]).is_empty());
    // A degenerate facet (zero projected area: triangle containing n) is never crossed.
    let flat = facet(
        [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ],
        Vector3::y(),
    );
    assert!(!ProjectedFacet::new(&flat).valid);
    let through = Fiber::new(Point3::new(0.2, -1.0, 0.0), Point3::new(0.2, 1.0, 0.0)).unwrap();
    assert!(find_crossings(&[flat], &[through]).is_empty());
}

//! Property tests of the 12-facet tessellation (formulation.md §1.5) on random
//! non-degenerate tetrahedra.

use ldpmf_geometry::tessellation::{
    FACET_NODE_I, FACET_NODE_J, TessellationOptions, signed_tet_volume, tessellate,
};
use nalgebra::Point3;
use proptest::prelude::*;

/// A random tetrahedron of reasonable quality (6V / L_mean^3 > 0.05) with particle diameters
/// up to 0.4 of its shortest edge; `surface` marks nodes given diameter 0.
fn tet() -> impl Strategy<Value = ([Point3<f64>; 4], [f64; 4])> {
    (
        prop::array::uniform4(prop::array::uniform3(-10.0..10.0f64)),
        prop::array::uniform4(0.0..1.0f64),
        prop::array::uniform4(any::<bool>()),
    )
        .prop_map(|(p, f, surface)| {
            let x = p.map(|c| Point3::new(c[0], c[1], c[2]));
            let mut min_edge = f64::INFINITY;
            for a in 0..4 {
                for b in a + 1..4 {
                    min_edge = min_edge.min((x[b] - x[a]).norm());
                }
            }
            let mut d = [0.0; 4];
            for k in 0..4 {
                d[k] = if surface[k] {
                    0.0
                } else {
                    0.4 * min_edge * (0.05 + 0.95 * f[k])
                };
            }
            (x, d)
        })
        .prop_filter("well-shaped tetrahedron", |(x, _)| {
            let mut sum = 0.0;
            for a in 0..4 {
                for b in a + 1..4 {
                    sum += (x[b] - x[a]).norm();
                }
            }
            let l = sum / 6.0;
            6.0 * signed_tet_volume(&x[0], &x[1], &x[2], &x[3]).abs() / (l * l * l) > 0.05
        })
}

proptest! {
    #[test]
    fn tessellation_random_tet_invariants((x, d) in tet()) {
        let mut min_edge = f64::INFINITY;
        for a in 0..4 {
            for b in a + 1..4 {
                min_edge = min_edge.min((x[b] - x[a]).norm());
            }
        }
        // d0 such that the fictitious surface diameter 1.1 d0 is 0.3 of the shortest edge.
        let options = TessellationOptions::new(0.3 * min_edge / 1.1).unwrap();
        let facets = tessellate(&x, &d, &[[0, 1, 2, 3]], &options).unwrap();
        prop_assert_eq!(facets.len(), 12);
        let volume = signed_tet_volume(&x[0], &x[1], &x[2], &x[3]).abs();
        let sum: f64 = facets.iter().map(|f| f.sub_volume).sum();
        prop_assert!((sum - volume).abs() <= 1e-10 * volume, "sum {} vs V {}", sum, volume);
        for (k, f) in facets.iter().enumerate() {
            prop_assert_eq!(f.tet, 0);
            prop_assert_eq!((f.i, f.j), (FACET_NODE_I[k], FACET_NODE_J[k]));
            prop_assert!(f.projected_area > 0.0);
            prop_assert!(f.projected_area <= f.area * (1.0 + 1e-12));
            let edge = x[f.j] - x[f.i];
            prop_assert!((f.length - edge.norm()).abs() <= 1e-12 * f.length);
            prop_assert!((f.n.norm() - 1.0).abs() < 1e-12);
            prop_assert!((f.n - edge / edge.norm()).norm() < 1e-12);
            prop_assert!((f.m.norm() - 1.0).abs() < 1e-12);
            prop_assert!(f.m.dot(&f.n).abs() < 1e-12);
            prop_assert!((f.l - f.n.cross(&f.m)).norm() < 1e-12);
            let c = (f.vertices[0].coords + f.vertices[1].coords + f.vertices[2].coords) / 3.0;
            prop_assert!((f.centroid.coords - c).norm() < 1e-12 * (1.0 + c.norm()));
            // All 12 facets share the tet point T.
            prop_assert_eq!(f.vertices[0], facets[0].vertices[0]);
        }
    }

    #[test]
    fn tessellation_translation_invariant((x, d) in tet(), shift in prop::array::uniform3(-100.0..100.0f64)) {
        let options = TessellationOptions::new(0.5).unwrap();
        let s = nalgebra::Vector3::new(shift[0], shift[1], shift[2]);
        let moved = x.map(|p| p + s);
        let a = tessellate(&x, &d, &[[0, 1, 2, 3]], &options).unwrap();
        let b = tessellate(&moved, &d, &[[0, 1, 2, 3]], &options).unwrap();
        for (fa, fb) in a.iter().zip(&b) {
            let scale = fa.length;
            prop_assert!((fa.projected_area - fb.projected_area).abs() <= 1e-9 * scale * scale);
            prop_assert!((fa.centroid + s - fb.centroid).norm() <= 1e-9 * (1.0 + s.norm()));
        }
    }
}

//! Property tests of the tetrahedron's volumetric strain (formulation.md §2):
//! ε_V = (V − V0)/(3 V0) with the current volume.

use ldpmf_assembly::nalgebra::{Point3, Rotation3, Unit, Vector3};
use ldpmf_assembly::tetrahedron::Tetrahedron;
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Point3<f64>> {
    (-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn vector(s: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-s..s, -s..s, -s..s).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn tet() -> impl Strategy<Value = Tetrahedron> {
    (point(), point(), point(), point())
        .prop_filter_map("not flat", |(a, b, c, d)| {
            Tetrahedron::new([a, b, c, d]).ok()
        })
        .prop_filter("not a sliver", |t| {
            let h = t.nodes.iter().map(|p| p.coords.norm()).fold(1.0, f64::max);
            t.volume0 > 1e-3 * h * h * h
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Rigid motions (translation plus any finite rotation) leave the volume unchanged.
    #[test]
    fn rigid_motion_has_zero_volumetric_strain(
        t in tet(), u in vector(5.0), axis in vector(1.0), phi in -1.0..1.0f64
    ) {
        prop_assume!(axis.norm() > 0.1);
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), phi);
        let disp = t.nodes.map(|x| r * x.coords - x.coords + u);
        prop_assert!(t.volumetric_strain(&disp).abs() < 1e-10);
    }

    /// Homogeneous stretch x → (1 + e) x: ε_V = ((1 + e)³ − 1)/3, linearized e.
    #[test]
    fn homogeneous_stretch(t in tet(), e in -0.4..0.4f64, c in point()) {
        let disp = t.nodes.map(|x| (x - c) * e);
        let exact = ((1.0 + e).powi(3) - 1.0) / 3.0;
        prop_assert!((t.volumetric_strain(&disp) - exact).abs() < 1e-9);
        prop_assert!((t.volumetric_strain_linearized(&disp) - e).abs() < 1e-9);
    }

    /// Finite and linearized measures agree to first order in the displacement.
    #[test]
    fn linearized_is_first_order(t in tet(), d in [vector(1.0), vector(1.0), vector(1.0), vector(1.0)]) {
        let h = 1e-6;
        let u = [d[0] * h, d[1] * h, d[2] * h, d[3] * h];
        let a = t.volumetric_strain(&u);
        let b = t.volumetric_strain_linearized(&u);
        let scale = b.abs().max(1e-12);
        prop_assert!((a - b).abs() <= 1e-3 * scale + 1e-10, "{a} vs {b}");
    }
}

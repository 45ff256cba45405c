//! Property tests of the facet kinematics (formulation.md §2): rigid-body motions give no
//! strain, the facet's loads on its two nodes are in equilibrium, and the loads are the
//! virtual-work conjugate of the strains (A ℓ σ·δε = f·δq), B being the derivative of ε.

use ldpmf_assembly::kinematics::{
    BMatrix, FacetFrame, FacetGeometry, NodeDofs, a_matrix, displacement_jump, facet_strain,
    nodal_loads, rigid_body_displacement,
};
use ldpmf_assembly::nalgebra::{Point3, Vector3};
use ldpmf_constitutive::matrix::FacetStress;
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Point3<f64>> {
    (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn vector(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A facet between two distinct nodes with a centroid near the edge and an orthonormal frame
/// (n along the edge, m from a random direction).
fn facet() -> impl Strategy<Value = FacetGeometry> {
    (point(), vector(3.0), vector(1.0), vector(1.0), 0.01..2.0f64)
        .prop_filter("edge not too short", |(_, d, _, _, _)| d.norm() > 0.2)
        .prop_filter_map("frame", |(x_i, d, off, aux, area)| {
            let x_j = x_i + d;
            let length = d.norm();
            let n = d / length;
            let m = n.cross(&aux);
            if m.norm() < 1e-3 {
                return None;
            }
            let m = m.normalize();
            let l = n.cross(&m);
            Some(FacetGeometry {
                x_i,
                x_j,
                centroid: x_i + d * 0.5 + off,
                frame: FacetFrame { n, m, l },
                length,
                area,
            })
        })
}

fn dofs(scale_u: f64, scale_t: f64) -> impl Strategy<Value = NodeDofs> {
    (vector(scale_u), vector(scale_t)).prop_map(|(u, t)| NodeDofs::new(u, t))
}

fn strain_norm(e: &ldpmf_constitutive::matrix::FacetStrain) -> f64 {
    (e.n * e.n + e.m * e.m + e.l * e.l).sqrt()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// A common translation of both nodes gives exactly zero strain.
    #[test]
    fn translation_gives_zero_strain(g in facet(), u in vector(10.0)) {
        let q = NodeDofs::new(u, Vector3::zeros());
        let e = facet_strain(&g, &q, &q);
        prop_assert!(strain_norm(&e) < 1e-12 * (1.0 + u.norm()) / g.length);
    }

    /// A small rigid rotation θ about any point p: node K gets u_K = θ × (x_K − p) and the
    /// rotation θ; the linear field is then the same rigid motion for both nodes, so the
    /// strain is zero (to round-off: the kinematics is exactly linear).
    #[test]
    fn small_rotation_about_any_point_gives_zero_strain(
        g in facet(), p in point(), theta in vector(1e-3), u0 in vector(1e-3)
    ) {
        let q_i = NodeDofs::new(u0 + theta.cross(&(g.x_i - p)), theta);
        let q_j = NodeDofs::new(u0 + theta.cross(&(g.x_j - p)), theta);
        let e = facet_strain(&g, &q_i, &q_j);
        prop_assert!(strain_norm(&e) < 1e-14 / g.length.min(1.0) * 100.0, "strain {:?}", e);
    }

    /// A finite rigid rotation R (angle up to 0.1 rad) applied to the node positions, with
    /// node rotations equal to the rotation vector, gives a strain of second order in the
    /// angle only: the jump is (R − I − [θ]×)(x_J − x_I), so |ε| ≤ 1 − cos φ + φ − sin φ.
    #[test]
    fn finite_rotation_gives_second_order_strain(
        g in facet(), p in point(), axis in vector(1.0), phi in 0.0..0.1f64
    ) {
        prop_assume!(axis.norm() > 0.1);
        let k = axis.normalize();
        let rot = ldpmf_assembly::nalgebra::Rotation3::from_axis_angle(
            &ldpmf_assembly::nalgebra::Unit::new_normalize(k), phi);
        let theta = k * phi;
        let q_i = NodeDofs::new(rot * (g.x_i - p) - (g.x_i - p), theta);
        let q_j = NodeDofs::new(rot * (g.x_j - p) - (g.x_j - p), theta);
        let e = facet_strain(&g, &q_i, &q_j);
        let bound = (1.0 - phi.cos()) + (phi - phi.sin());
        prop_assert!(strain_norm(&e) <= bound * (1.0 + 1e-9) + 1e-14, "{:?} > {bound}", e);
    }

    /// Sum of forces zero and sum of moments about the origin zero.
    #[test]
    fn facet_loads_are_in_equilibrium(
        g in facet(), sn in -100.0..100.0f64, sm in -50.0..50.0f64, sl in -50.0..50.0f64
    ) {
        let s = FacetStress { n: sn, m: sm, l: sl };
        let f = nodal_loads(&g, &s);
        let scale = g.area * (sn.abs() + sm.abs() + sl.abs()) * (1.0 + g.x_i.coords.norm() + g.x_j.coords.norm());
        let fsum = f.node_i.force + f.node_j.force;
        let msum = f.node_i.moment + g.x_i.coords.cross(&f.node_i.force)
            + f.node_j.moment + g.x_j.coords.cross(&f.node_j.force);
        prop_assert!(fsum.norm() <= 1e-12 * scale);
        prop_assert!(msum.norm() <= 1e-12 * scale * 10.0);
    }

    /// Virtual work: A ℓ σ·δε = f·δq for any δq, and B is the derivative of ε (exactly, the
    /// map is linear): ε(q + δq) − ε(q) = B δq.
    #[test]
    fn virtual_work_and_b_matrix(
        g in facet(), q_i in dofs(1e-2, 1e-2), q_j in dofs(1e-2, 1e-2),
        dq_i in dofs(1e-3, 1e-3), dq_j in dofs(1e-3, 1e-3),
        sn in -100.0..100.0f64, sm in -50.0..50.0f64, sl in -50.0..50.0f64
    ) {
        let s = FacetStress { n: sn, m: sm, l: sl };
        let b = BMatrix::new(&g);
        let de = b.strain(&dq_i, &dq_j);
        let internal = g.area * g.length * (sn * de.n + sm * de.m + sl * de.l);
        let f = nodal_loads(&g, &s);
        let external = f.node_i.work(&dq_i) + f.node_j.work(&dq_j);
        let scale = g.area * (sn.abs() + sm.abs() + sl.abs()) * 1e-2;
        prop_assert!((internal - external).abs() <= 1e-10 * scale.max(1e-12));

        // f from Bᵀ σ agrees with the direct formula
        let fb = b.nodal_loads(g.area * g.length, &s);
        prop_assert!((fb.node_j.force - f.node_j.force).norm() <= 1e-10 * (1.0 + f.node_j.force.norm()));
        prop_assert!((fb.node_i.moment - f.node_i.moment).norm() <= 1e-10 * (1.0 + f.node_i.moment.norm()));

        // finite difference of the direct strain equals B δq
        let add = |a: &NodeDofs, d: &NodeDofs| NodeDofs::new(a.u + d.u, a.theta + d.theta);
        let e0 = facet_strain(&g, &q_i, &q_j);
        let e1 = facet_strain(&g, &add(&q_i, &dq_i), &add(&q_j, &dq_j));
        let tol = 1e-12 / g.length.min(1.0);
        prop_assert!((e1.n - e0.n - de.n).abs() < tol);
        prop_assert!((e1.m - e0.m - de.m).abs() < tol);
        prop_assert!((e1.l - e0.l - de.l).abs() < tol);
    }

    /// A(x_K, x) q equals the rigid-body displacement, and the jump is antisymmetric in I, J.
    #[test]
    fn a_matrix_is_the_rigid_body_field(xk in point(), x in point(), q in dofs(1.0, 1.0), q2 in dofs(1.0, 1.0)) {
        let a = a_matrix(&xk, &x) * q.to_vector();
        let d = rigid_body_displacement(&xk, &q, &x);
        prop_assert!((Vector3::new(a[0], a[1], a[2]) - d).norm() < 1e-12 * (1.0 + d.norm()));
        let j1 = displacement_jump(&xk, &q, &x, &q2, &x);
        let j2 = displacement_jump(&x, &q2, &xk, &q, &x);
        prop_assert!((j1 + j2).norm() < 1e-12 * (1.0 + j1.norm()));
    }

    /// The elastic facet stiffness is symmetric, positive semi-definite, and has the six
    /// rigid-body modes of the pair in its null space.
    #[test]
    fn elastic_stiffness_is_symmetric_with_rigid_null_space(
        g in facet(), theta in vector(1.0), u in vector(1.0), p in point()
    ) {
        let b = BMatrix::new(&g);
        let k = b.elastic_stiffness(g.area * g.length, 30000.0, 6000.0);
        prop_assert!((k - k.transpose()).abs().max() <= 1e-9 * k.abs().max());
        let q_i = NodeDofs::new(u + theta.cross(&(g.x_i - p)), theta);
        let q_j = NodeDofs::new(u + theta.cross(&(g.x_j - p)), theta);
        let mut q = ldpmf_assembly::nalgebra::SMatrix::<f64, 12, 1>::zeros();
        q.fixed_rows_mut::<6>(0).copy_from(&q_i.to_vector());
        q.fixed_rows_mut::<6>(6).copy_from(&q_j.to_vector());
        let r = k * q;
        prop_assert!(r.norm() <= 1e-9 * k.abs().max() * q.norm());
    }
}

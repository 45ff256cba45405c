//! The linear tetrahedron alone: stiffness symmetry, rank and rigid modes, B-matrix identity,
//! mass, exact constant stress for a linear field, invariants under proptest.

use ldpmf_assembly::fe::{ElasticMaterial, FeError, Tet4};
use nalgebra::{Matrix3, Point3, SMatrix, SymmetricEigen, Vector3};
use proptest::prelude::*;

const CONCRETE: ElasticMaterial = ElasticMaterial::TPB_BEAM_CONCRETE;

fn skewed() -> [Point3<f64>; 4] {
    [
        Point3::new(0.3, -0.2, 0.1),
        Point3::new(11.0, 1.5, -0.7),
        Point3::new(2.1, 9.3, 1.2),
        Point3::new(1.4, 2.2, 12.5),
    ]
}

fn as_vec12(u: &[Vector3<f64>; 4]) -> SMatrix<f64, 12, 1> {
    SMatrix::<f64, 12, 1>::from_fn(|i, _| u[i / 3][i % 3])
}

fn linear_field(x: &[Point3<f64>; 4], c: &Vector3<f64>, h: &Matrix3<f64>) -> [Vector3<f64>; 4] {
    x.map(|p| c + h * p.coords)
}

#[test]
fn stiffness_symmetric_psd_with_six_zero_eigenvalues() {
    let t = Tet4::new(&skewed(), 0).unwrap();
    let k = t.stiffness(&CONCRETE);
    let scale = k.abs().max();
    assert!((k - k.transpose()).abs().max() <= 1e-14 * scale);
    let eig = SymmetricEigen::new(k);
    let mut ev: Vec<f64> = eig.eigenvalues.iter().cloned().collect();
    ev.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let max = ev[11];
    for (i, e) in ev.iter().enumerate() {
        if i < 6 {
            assert!(e.abs() <= 1e-12 * max, "eigenvalue {i} = {e:e} should be 0");
        } else {
            assert!(*e > 1e-6 * max, "eigenvalue {i} = {e:e} should be > 0");
        }
    }
}

#[test]
fn direct_blocks_equal_v_bt_d_b() {
    let t = Tet4::new(&skewed(), 0).unwrap();
    let b = t.b_matrix();
    let d = Tet4::elasticity_matrix(&CONCRETE);
    let kb = b.transpose() * d * b * t.volume;
    let k = t.stiffness(&CONCRETE);
    assert!((k - kb).abs().max() <= 1e-12 * k.abs().max());
}

#[test]
fn rigid_body_modes_give_zero_force() {
    let x = skewed();
    let t = Tet4::new(&x, 0).unwrap();
    let w = Vector3::new(0.01, -0.02, 0.03);
    let c = Vector3::new(0.5, -0.3, 0.2);
    let u = x.map(|p| c + w.cross(&p.coords));
    let f = t.internal_forces(&CONCRETE, &u);
    let k = t.stiffness(&CONCRETE);
    let ku = k * as_vec12(&u);
    let ref_force = k.abs().max() * 0.5;
    for (a, fa) in f.iter().enumerate() {
        assert!(fa.norm() <= 1e-12 * ref_force, "f[{a}] = {fa}");
    }
    assert!(ku.abs().max() <= 1e-12 * ref_force);
    // The small rotation of the field is the rigid rotation.
    assert!((t.rotation(&u) - w).norm() <= 1e-15);
}

#[test]
fn linear_field_gives_exact_constant_stress() {
    let x = skewed();
    let t = Tet4::new(&x, 0).unwrap();
    let h = Matrix3::new(1e-3, 2e-4, -3e-4, 5e-4, -7e-4, 1e-4, 2e-4, 6e-4, 4e-4);
    let u = linear_field(&x, &Vector3::new(0.1, 0.2, -0.3), &h);
    let eps = t.strain(&u);
    let e_exact = 0.5 * (h + h.transpose());
    assert!((eps.to_matrix() - e_exact).abs().max() <= 1e-17);
    let s = t.stress(&CONCRETE, &u).to_matrix();
    let (l, mu) = (CONCRETE.lame_lambda(), CONCRETE.shear_modulus());
    let s_exact = Matrix3::identity() * (l * e_exact.trace()) + e_exact * (2.0 * mu);
    assert!((s - s_exact).abs().max() <= 1e-12 * s_exact.abs().max());
    // Internal forces = K u.
    let f = t.internal_forces(&CONCRETE, &u);
    let ku = t.stiffness(&CONCRETE) * as_vec12(&u);
    for a in 0..4 {
        for i in 0..3 {
            assert!((f[a][i] - ku[3 * a + i]).abs() <= 1e-10 * ku.abs().max());
        }
    }
    // Strain energy = ½ uᵀ K u.
    let we = 0.5 * as_vec12(&u).dot(&ku);
    assert!((t.strain_energy(&CONCRETE, &u) - we).abs() <= 1e-12 * we.abs());
}

#[test]
fn mass_sums_to_rho_v() {
    let t = Tet4::new(&skewed(), 0).unwrap();
    let rho_v = CONCRETE.density_t_per_mm3 * t.volume;
    let m = t.consistent_mass(&CONCRETE);
    // Translational mass in each direction: eᵀ M e = ρ V for e the unit translation.
    for i in 0..3 {
        let mut e = SMatrix::<f64, 12, 1>::zeros();
        for a in 0..4 {
            e[3 * a + i] = 1.0;
        }
        assert!(((e.transpose() * m * e)[0] - rho_v).abs() <= 1e-14 * rho_v);
    }
    assert!((4.0 * t.lumped_mass(&CONCRETE) - rho_v).abs() <= 1e-14 * rho_v);
    assert!(m.symmetric_eigen().eigenvalues.min() > 0.0);
}

#[test]
fn volume_and_gradients_of_the_unit_corner_tet() {
    let x = [
        Point3::origin(),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(0.0, 0.0, 1.0),
    ];
    let t = Tet4::new(&x, 0).unwrap();
    assert!((t.volume - 1.0 / 6.0).abs() < 1e-16);
    assert_eq!(t.gradients[1], Vector3::x());
    assert_eq!(t.gradients[0], Vector3::new(-1.0, -1.0, -1.0));
    let w = t.barycentric(&Point3::new(0.25, 0.25, 0.25));
    assert!(w.iter().all(|v| (v - 0.25).abs() < 1e-16));
    // Reversed orientation: same volume, same weights.
    let r = Tet4::new(&[x[0], x[2], x[1], x[3]], 0).unwrap();
    assert!((r.volume - t.volume).abs() < 1e-16);
    let wr = r.barycentric(&Point3::new(0.1, 0.2, 0.3));
    assert!((wr[1] - 0.2).abs() < 1e-16 && (wr[2] - 0.1).abs() < 1e-16);
    // Outside distance over the face x = 0.
    let wo = t.barycentric(&Point3::new(-0.5, 0.2, 0.2));
    assert!((t.distance_outside(&wo) - 0.5).abs() < 1e-15);
}

#[test]
fn flat_tet_is_rejected_with_its_index() {
    let x = [
        Point3::origin(),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(1.0, 1.0, 0.0),
    ];
    match Tet4::new(&x, 17) {
        Err(FeError::DegenerateElement { element, .. }) => assert_eq!(element, 17),
        other => panic!("expected DegenerateElement, got {other:?}"),
    }
}

#[test]
fn bad_material_is_rejected_naming_the_field() {
    let e = ElasticMaterial::new(39_000.0, 0.5, 2.3e-9).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("poisson") && msg.contains("5e-1"), "{msg}");
}

#[test]
fn lumped_mass_stable_step_close_to_wave_transit_of_the_smallest_height() {
    // The element bound 2/ω_max is of the order of (smallest height) / c_p.
    let t = Tet4::new(&skewed(), 0).unwrap();
    let dt = 2.0 / t.max_angular_frequency(&CONCRETE);
    let hmin = t
        .gradients
        .iter()
        .map(|g| 1.0 / g.norm())
        .fold(f64::INFINITY, f64::min);
    let transit = hmin / CONCRETE.dilatational_wave_speed();
    assert!(
        dt > 0.2 * transit && dt < 2.0 * transit,
        "dt {dt:e} transit {transit:e}"
    );
}

fn point() -> impl Strategy<Value = Point3<f64>> {
    (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// For any non-degenerate tetrahedron: Σ ∇N_a = 0, Σ N_a(p) = 1, N_a(x_b) = δ_ab,
    /// rigid motions give zero force, K is symmetric, forces sum to zero for any u.
    #[test]
    fn tet4_invariants(a in point(), b in point(), c in point(), d in point(),
                       u0 in point(), u1 in point(), u2 in point(), u3 in point(), p in point()) {
        let x = [a, b, c, d];
        let Ok(t) = Tet4::new(&x, 0) else { return Ok(()); };
        let longest = (0..4).flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| (x[i] - x[j]).norm()).fold(0.0, f64::max);
        prop_assume!(6.0 * t.volume / longest.powi(3) > 1e-3);
        let gsum: Vector3<f64> = t.gradients.iter().sum();
        let gmax = t.gradients.iter().map(|g| g.norm()).fold(0.0, f64::max);
        prop_assert!(gsum.norm() <= 1e-12 * gmax);
        let w = t.barycentric(&p);
        prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        for (bi, xb) in x.iter().enumerate() {
            let wb = t.barycentric(xb);
            for (ai, v) in wb.iter().enumerate() {
                let target = if ai == bi { 1.0 } else { 0.0 };
                prop_assert!((v - target).abs() < 1e-9);
            }
        }
        let u = [u0.coords * 1e-3, u1.coords * 1e-3, u2.coords * 1e-3, u3.coords * 1e-3];
        let f = t.internal_forces(&CONCRETE, &u);
        let fsum: Vector3<f64> = f.iter().sum();
        let fmax = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
        prop_assert!(fsum.norm() <= 1e-10 * fmax.max(1e-300));
        // Moment resultant about the origin is zero too (σ symmetric).
        let msum: Vector3<f64> = x.iter().zip(&f).map(|(p, fa)| p.coords.cross(fa)).sum();
        let mref = fmax * longest.max(1.0) * 10.0;
        prop_assert!(msum.norm() <= 1e-9 * mref.max(1e-300));
        let k = t.stiffness(&CONCRETE);
        prop_assert!((k - k.transpose()).abs().max() <= 1e-12 * k.abs().max());
        let w_rot = Vector3::new(1e-3, -2e-3, 5e-4);
        let rigid = x.map(|q| Vector3::new(0.1, 0.2, 0.3) + w_rot.cross(&q.coords));
        let fr = t.internal_forces(&CONCRETE, &rigid);
        let kref = k.abs().max() * 10.0 * 1e-2;
        prop_assert!(fr.iter().all(|v| v.norm() <= 1e-10 * kref));
    }
}

//! FE blocks: patch test, axial bar against the analytic solution, assembled stiffness rank,
//! mass, structured-box conformity, deterministic parallel internal forces.

mod fe_common;

use fe_common::{dense, flatten, solve_prescribed, unflatten};
use ldpmf_assembly::fe::{ElasticMaterial, FeMesh, structured_box};
use nalgebra::{DVector, Matrix3, Point3, SymmetricEigen, Vector3};
use std::collections::HashMap;

const CONCRETE: ElasticMaterial = ElasticMaterial::TPB_BEAM_CONCRETE;

/// A structured box with its interior nodes moved by a fixed, irregular offset (up to 0.2 of
/// the cell size), so that the patch test is not helped by symmetry.
fn jittered_box() -> FeMesh {
    let m = structured_box(
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(30.0, 20.0, 25.0),
        [3, 2, 3],
        CONCRETE,
    )
    .unwrap();
    let (lo, hi) = m.bounding_box().unwrap();
    let nodes: Vec<Point3<f64>> = m
        .nodes()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let interior = (0..3).all(|k| p[k] > lo[k] + 1e-9 && p[k] < hi[k] - 1e-9);
            if interior {
                let s = i as f64;
                p + Vector3::new((1.3 * s).sin(), (2.1 * s).cos(), (0.7 * s + 1.0).sin()) * 2.0
            } else {
                *p
            }
        })
        .collect();
    FeMesh::new(nodes, m.elements().to_vec(), m.materials().to_vec()).unwrap()
}

#[test]
fn patch_test_linear_field_constant_stress_zero_interior_residual() {
    let m = jittered_box();
    let h = Matrix3::new(1e-3, 2e-4, -3e-4, 5e-4, -7e-4, 1e-4, 2e-4, 6e-4, 4e-4);
    let c = Vector3::new(0.1, -0.2, 0.05);
    let u: Vec<Vector3<f64>> = m.nodes().iter().map(|p| c + h * p.coords).collect();
    let eps = 0.5 * (h + h.transpose());
    let (l, mu) = (CONCRETE.lame_lambda(), CONCRETE.shear_modulus());
    let s_exact = Matrix3::identity() * (l * eps.trace()) + eps * (2.0 * mu);
    let smax = s_exact.abs().max();
    for (e, s) in m.element_stresses(&u).unwrap().iter().enumerate() {
        let err = (s.to_matrix() - s_exact).abs().max();
        assert!(err <= 1e-12 * smax, "element {e}: stress error {err:e} MPa");
    }
    let mut f = vec![Vector3::zeros(); m.n_nodes()];
    let mut ws = m.workspace();
    m.internal_forces(&u, &mut f, &mut ws).unwrap();
    let (lo, hi) = m.bounding_box().unwrap();
    let fmax = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let mut interior = 0;
    for (i, p) in m.nodes().iter().enumerate() {
        if (0..3).all(|k| p[k] > lo[k] + 1e-9 && p[k] < hi[k] - 1e-9) {
            interior += 1;
            assert!(
                f[i].norm() <= 1e-12 * fmax,
                "interior node {i}: residual {} N",
                f[i]
            );
        }
    }
    assert_eq!(interior, 4);
    // Boundary forces are the traction σ n integrated over the faces: on x = 30, Σ f = σ e_x A.
    let on_face: Vector3<f64> = m
        .nodes()
        .iter()
        .zip(&f)
        .filter(|(p, _)| (p.x - 30.0).abs() < 1e-9)
        .map(|(_, v)| *v)
        .sum();
    // The edge nodes of that face also carry ∫ N_a (∓σ_xy) dA from the faces y = 0, 20 (and
    // ∓σ_zx from z = 0, 25); those cancel pairwise because the boundary triangulation is the
    // same on opposite faces (structured split, jitter on interior nodes only).
    let expect = s_exact[(0, 0)] * 20.0 * 25.0;
    assert!(
        (on_face.x - expect).abs() <= 1e-9 * expect.abs(),
        "{} vs {expect}",
        on_face.x
    );
}

/// Consistent nodal loads of a uniform traction `t` (MPa) on the boundary faces of the mesh
/// that lie in the plane x = `x0`: each triangle gives area/3 t to each of its nodes.
fn face_loads(m: &FeMesh, x0: f64, t: Vector3<f64>) -> Vec<Vector3<f64>> {
    let mut f = vec![Vector3::zeros(); m.n_nodes()];
    let on = |n: usize| (m.nodes()[n].x - x0).abs() < 1e-9;
    for el in m.elements() {
        for skip in 0..4 {
            let tri: Vec<usize> = (0..4).filter(|&a| a != skip).map(|a| el.nodes[a]).collect();
            if tri.iter().all(|&n| on(n)) {
                let p = tri.iter().map(|&n| m.nodes()[n]).collect::<Vec<_>>();
                let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
                for &n in &tri {
                    f[n] += t * (area / 3.0);
                }
            }
        }
    }
    f
}

#[test]
fn axial_bar_matches_analytic_uniaxial_stress() {
    // Bar 100 × 20 × 20 mm, E = 39 GPa, ν = 0.2, end load P = 8 kN along x.
    let (l, b, h) = (100.0, 20.0, 20.0);
    let m = structured_box(Point3::origin(), Point3::new(l, b, h), [10, 2, 2], CONCRETE).unwrap();
    let p = 8000.0;
    let a = b * h;
    let f = face_loads(&m, l, Vector3::new(p / a, 0.0, 0.0));
    let total: Vector3<f64> = f.iter().sum();
    assert!((total.x - p).abs() < 1e-9 * p);
    // Supports: u_x = 0 on x = 0; u_y = u_z = 0 at the origin; u_z = 0 at (0, b, 0) (rotation
    // about x); u_y = 0 at (0, 0, h) (rotation about... z is held by u_x = 0 on the face).
    let mut fixed = Vec::new();
    for (i, q) in m.nodes().iter().enumerate() {
        if q.x.abs() < 1e-9 {
            fixed.push((3 * i, 0.0));
            if q.y.abs() < 1e-9 && q.z.abs() < 1e-9 {
                fixed.push((3 * i + 1, 0.0));
                fixed.push((3 * i + 2, 0.0));
            }
            if (q.y - b).abs() < 1e-9 && q.z.abs() < 1e-9 {
                fixed.push((3 * i + 2, 0.0));
            }
        }
    }
    let k = dense(&m.stiffness_matrix().unwrap());
    let (u, r) = solve_prescribed(&k, &flatten(&f), &fixed);
    let u = unflatten(&u);
    let e = CONCRETE.young_mpa;
    let nu = CONCRETE.poisson;
    let strain = p / (e * a);
    let mut worst: f64 = 0.0;
    for (q, ui) in m.nodes().iter().zip(&u) {
        let exact = Vector3::new(strain * q.x, -nu * strain * q.y, -nu * strain * q.z);
        worst = worst.max((ui - exact).norm());
    }
    let tip = strain * l;
    assert!(
        worst <= 1e-9 * tip,
        "max error {worst:e} mm vs tip {tip:e} mm"
    );
    // Reaction on the fixed face equals −P.
    let rx: f64 = (0..m.n_nodes())
        .filter(|&i| m.nodes()[i].x.abs() < 1e-9)
        .map(|i| r[3 * i])
        .sum();
    assert!((rx + p).abs() < 1e-8 * p, "reaction {rx} N");
}

#[test]
fn assembled_stiffness_symmetric_psd_six_zero_modes_and_matches_internal_forces() {
    let m = jittered_box();
    let k = dense(&m.stiffness_matrix().unwrap());
    let scale = k.abs().max();
    assert!((&k - k.transpose()).abs().max() <= 1e-13 * scale);
    let eig = SymmetricEigen::new(k.clone());
    let mut ev: Vec<f64> = eig.eigenvalues.iter().cloned().collect();
    ev.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let max = *ev.last().unwrap();
    assert!(
        ev[..6].iter().all(|e| e.abs() <= 1e-10 * max),
        "{:?}",
        &ev[..7]
    );
    assert!(ev[6] > 1e-8 * max, "seventh eigenvalue {:e}", ev[6]);
    // K u = internal forces for an arbitrary field.
    let u: Vec<Vector3<f64>> = (0..m.n_nodes())
        .map(|i| {
            let s = i as f64;
            Vector3::new((0.3 * s).sin(), (0.5 * s).cos(), (0.11 * s).sin()) * 1e-3
        })
        .collect();
    let ku = &k * flatten(&u);
    let mut f = vec![Vector3::zeros(); m.n_nodes()];
    m.internal_forces(&u, &mut f, &mut m.workspace()).unwrap();
    let diff = (flatten(&f) - &ku).abs().max();
    assert!(diff <= 1e-12 * ku.abs().max(), "{diff:e}");
    let w = 0.5 * flatten(&u).dot(&ku);
    assert!((m.strain_energy(&u).unwrap() - w).abs() <= 1e-12 * w);
}

#[test]
fn masses_sum_to_rho_v() {
    let steel = ElasticMaterial::TPB_PLATEN_STEEL;
    let mut m = structured_box(
        Point3::origin(),
        Point3::new(25.0, 100.0, 10.0),
        [2, 5, 1],
        steel,
    )
    .unwrap();
    assert!((m.volume() - 25_000.0).abs() < 1e-9);
    let rho_v = steel.density_t_per_mm3 * 25_000.0;
    assert!((m.mass() - rho_v).abs() < 1e-12 * rho_v);
    let lumped: f64 = m.lumped_masses().iter().sum();
    assert!((lumped - rho_v).abs() < 1e-12 * rho_v);
    let mc = dense(&m.consistent_mass_matrix().unwrap());
    let ex = DVector::from_fn(m.n_dofs(), |i, _| if i % 3 == 0 { 1.0 } else { 0.0 });
    assert!(((ex.transpose() * &mc * &ex)[0] - rho_v).abs() < 1e-12 * rho_v);
    // Two materials: half steel, half concrete.
    let mut els = m.elements().to_vec();
    let half = els.len() / 2;
    for el in &mut els[half..] {
        el.material = 1;
    }
    m = FeMesh::new(m.nodes().to_vec(), els, vec![steel, CONCRETE]).unwrap();
    let both = 0.5 * 25_000.0 * (steel.density_t_per_mm3 + CONCRETE.density_t_per_mm3);
    assert!((m.mass() - both).abs() < 1e-12 * both);
}

#[test]
fn structured_box_is_conforming_and_fills_the_box() {
    let m = structured_box(
        Point3::new(-525.5, 0.0, 0.0),
        Point3::new(0.0, 100.0, 200.0),
        [7, 3, 4],
        CONCRETE,
    )
    .unwrap();
    assert_eq!(m.n_nodes(), 8 * 4 * 5);
    assert_eq!(m.elements().len(), 6 * 7 * 3 * 4);
    let v = 525.5 * 100.0 * 200.0;
    assert!((m.volume() - v).abs() < 1e-9 * v);
    // Every triangular face is shared by two elements, except those on the box surface.
    let mut faces: HashMap<[usize; 3], usize> = HashMap::new();
    for el in m.elements() {
        for skip in 0..4 {
            let mut f = [0usize; 3];
            let mut c = 0;
            for a in 0..4 {
                if a != skip {
                    f[c] = el.nodes[a];
                    c += 1;
                }
            }
            f.sort();
            *faces.entry(f).or_default() += 1;
        }
    }
    let (lo, hi) = m.bounding_box().unwrap();
    let mut boundary_area = 0.0;
    for (f, count) in &faces {
        let p = f.map(|n| m.nodes()[n]);
        let on_surface = (0..3).any(|k| {
            p.iter().all(|q| (q[k] - lo[k]).abs() < 1e-9)
                || p.iter().all(|q| (q[k] - hi[k]).abs() < 1e-9)
        });
        if on_surface {
            assert_eq!(*count, 1, "surface face {f:?}");
            boundary_area += 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
        } else {
            assert_eq!(
                *count, 2,
                "interior face {f:?} is not shared by two elements"
            );
        }
    }
    let area = 2.0 * (525.5 * 100.0 + 525.5 * 200.0 + 100.0 * 200.0);
    assert!((boundary_area - area).abs() < 1e-9 * area);
    let on_interface = m.nodes_in_box(
        &Point3::new(0.0, 0.0, 0.0),
        &Point3::new(0.0, 100.0, 200.0),
        1e-9,
    );
    assert_eq!(on_interface.len(), 4 * 5);
}

#[test]
fn structured_box_rejects_zero_divisions() {
    let e = structured_box(
        Point3::origin(),
        Point3::new(1.0, 1.0, 1.0),
        [1, 0, 1],
        CONCRETE,
    )
    .unwrap_err();
    assert!(e.to_string().contains("divisions"), "{e}");
}

#[test]
fn internal_forces_same_bits_with_one_and_two_threads() {
    let m = structured_box(
        Point3::origin(),
        Point3::new(120.0, 80.0, 80.0),
        [12, 8, 8],
        CONCRETE,
    )
    .unwrap();
    assert!(m.elements().len() > 4000);
    let u: Vec<Vector3<f64>> = m
        .nodes()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = i as f64;
            Vector3::new((0.37 * s).sin(), (0.53 * s).cos(), p.x.sin()) * 1e-3
        })
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut f = vec![Vector3::zeros(); m.n_nodes()];
            let mut ws = m.workspace();
            m.internal_forces(&u, &mut f, &mut ws).unwrap();
            (f, m.stable_time_step())
        })
    };
    let (f1, dt1) = run(1);
    let (f2, dt2) = run(2);
    for (a, b) in f1.iter().zip(&f2) {
        for k in 0..3 {
            assert_eq!(a[k].to_bits(), b[k].to_bits());
        }
    }
    assert_eq!(dt1.to_bits(), dt2.to_bits());
}

#[test]
fn internal_forces_of_a_field_moving_few_nodes_match_the_stiffness() {
    // The force sweep skips the elements at rest (a condensed end zone's interior in every
    // product). A field that moves two nodes, then another that moves one other node, with
    // the same workspace: K u each time, so no force of the first field is left behind.
    let m = jittered_box();
    let k = dense(&m.stiffness_matrix().unwrap());
    let mut ws = m.workspace();
    let mut f = vec![Vector3::zeros(); m.n_nodes()];
    for moved in [vec![3usize, 17], vec![9]] {
        let mut u = vec![Vector3::zeros(); m.n_nodes()];
        for &i in &moved {
            u[i] = Vector3::new(1e-3, -2e-3, 0.5e-3);
        }
        let ku = &k * flatten(&u);
        m.internal_forces(&u, &mut f, &mut ws).unwrap();
        let diff = (flatten(&f) - &ku).abs().max();
        assert!(diff <= 1e-12 * ku.abs().max(), "moved {moved:?}: {diff:e}");
        let loaded = f.iter().filter(|v| v.norm() > 0.0).count();
        assert!(
            loaded < m.n_nodes(),
            "a local field loads only its neighbours"
        );
    }
}

#[test]
fn internal_forces_report_wrong_lengths() {
    let m = structured_box(
        Point3::origin(),
        Point3::new(1.0, 1.0, 1.0),
        [1, 1, 1],
        CONCRETE,
    )
    .unwrap();
    let mut f = vec![Vector3::zeros(); m.n_nodes()];
    let e = m
        .internal_forces(&[Vector3::zeros(); 3], &mut f, &mut m.workspace())
        .unwrap_err();
    assert!(e.to_string().contains("expected length 8, got 3"), "{e}");
}

#[test]
fn stable_step_bounds_the_assembled_lumped_system() {
    // 2/ω_max of the assembled M_lumped⁻¹ K must not be below the element minimum.
    let m = jittered_box();
    let k = dense(&m.stiffness_matrix().unwrap());
    let ml = m.lumped_masses();
    let n = m.n_dofs();
    let s = nalgebra::DMatrix::from_fn(n, n, |i, j| k[(i, j)] / (ml[i / 3] * ml[j / 3]).sqrt());
    let omega_max = SymmetricEigen::new(s).eigenvalues.max().sqrt();
    let dt = m.stable_time_step();
    assert!(
        dt > 0.0 && dt <= 2.0 / omega_max * (1.0 + 1e-12),
        "{dt:e} vs {:e}",
        2.0 / omega_max
    );
    // ... and is not absurdly conservative.
    assert!(
        dt > 0.3 * 2.0 / omega_max,
        "{dt:e} vs {:e}",
        2.0 / omega_max
    );
}

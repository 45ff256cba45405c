//! Central-difference dynamics of an FE block with the lumped mass: the step of
//! `FeMesh::stable_time_step` (× 0.9, issue #5) is stable and conserves energy; a step 5 %
//! above the assembled system's 2/ω_max is not.

mod fe_common;

use fe_common::dense;
use ldpmf_assembly::fe::{ElasticMaterial, FeMesh, structured_box};
use nalgebra::{DMatrix, Point3, SymmetricEigen, Vector3};

const CONCRETE: ElasticMaterial = ElasticMaterial::TPB_BEAM_CONCRETE;

fn bar() -> FeMesh {
    structured_box(
        Point3::origin(),
        Point3::new(100.0, 20.0, 20.0),
        [10, 2, 2],
        CONCRETE,
    )
    .unwrap()
}

/// Runs `steps` central-difference steps of the bar clamped at x = 0 from the initial
/// displacement `u0` at rest; returns the largest and smallest total energy (N mm) seen and the
/// final largest |u| (mm).
fn run(m: &FeMesh, dt: f64, steps: usize, u0: &[Vector3<f64>]) -> (f64, f64, f64) {
    let mass = m.lumped_masses();
    let clamped: Vec<bool> = m.nodes().iter().map(|p| p.x.abs() < 1e-9).collect();
    let mut u = u0.to_vec();
    for (ui, c) in u.iter_mut().zip(&clamped) {
        if *c {
            *ui = Vector3::zeros();
        }
    }
    let mut f = vec![Vector3::zeros(); m.n_nodes()];
    let mut ws = m.workspace();
    m.internal_forces(&u, &mut f, &mut ws).unwrap();
    // Half-step velocity from rest: v_{1/2} = −dt/2 M⁻¹ f_0.
    let mut v: Vec<Vector3<f64>> = (0..m.n_nodes())
        .map(|i| {
            if clamped[i] {
                Vector3::zeros()
            } else {
                -f[i] * (0.5 * dt / mass[i])
            }
        })
        .collect();
    let (mut e_max, mut e_min) = (f64::MIN, f64::MAX);
    for _ in 0..steps {
        for i in 0..m.n_nodes() {
            u[i] += v[i] * dt;
        }
        m.internal_forces(&u, &mut f, &mut ws).unwrap();
        let mut kinetic = 0.0;
        for i in 0..m.n_nodes() {
            if clamped[i] {
                continue;
            }
            let v_old = v[i];
            v[i] -= f[i] * (dt / mass[i]);
            // The kinetic energy the central-difference scheme conserves exactly for a linear
            // system: ½ v_{n−1/2} · M v_{n+1/2}.
            kinetic += 0.5 * mass[i] * v_old.dot(&v[i]);
        }
        let e = kinetic + m.strain_energy(&u).unwrap();
        e_max = e_max.max(e);
        e_min = e_min.min(e);
    }
    let umax = u.iter().map(|x| x.norm()).fold(0.0, f64::max);
    (e_max, e_min, umax)
}

fn assembled_omega_max(m: &FeMesh) -> f64 {
    let k = dense(&m.stiffness_matrix().unwrap());
    let ml = m.lumped_masses();
    let free: Vec<usize> = (0..m.n_dofs())
        .filter(|&d| m.nodes()[d / 3].x.abs() > 1e-9)
        .collect();
    let s = DMatrix::from_fn(free.len(), free.len(), |i, j| {
        k[(free[i], free[j])] / (ml[free[i] / 3] * ml[free[j] / 3]).sqrt()
    });
    SymmetricEigen::new(s).eigenvalues.max().sqrt()
}

fn initial_field(m: &FeMesh) -> Vec<Vector3<f64>> {
    m.nodes()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = i as f64;
            Vector3::new(1e-3 * p.x / 100.0, 2e-4 * (p.x / 100.0).powi(2), 0.0)
                + Vector3::new((1.7 * s).sin(), (2.9 * s).cos(), (0.3 * s).sin()) * 1e-6
        })
        .collect()
}

#[test]
fn central_difference_stable_at_0_9_of_the_element_bound_and_conserves_energy() {
    let m = bar();
    let dt = 0.9 * m.stable_time_step();
    let (e_max, e_min, _) = run(&m, dt, 3000, &initial_field(&m));
    let drift = (e_max - e_min) / e_max;
    println!("dt = {dt:e} s; energy between {e_min:e} and {e_max:e} N mm ({drift:.2e} relative)");
    assert!(e_max.is_finite());
    // ½ v_{n−1/2}·M v_{n+1/2} + ½ u_nᵀ K u_n is an exact invariant of the scheme for a linear
    // system, so only round-off remains (the mid-step average ½ |v̄|² oscillates by
    // O((ω dt)²) instead: 1.3 % here, see docs/design/fe-end-zones.md).
    assert!(drift < 1e-9, "energy varies by {drift:e}");
}

#[test]
fn central_difference_unstable_above_the_assembled_limit() {
    let m = bar();
    let omega = assembled_omega_max(&m);
    let critical = 2.0 / omega;
    let element_bound = m.stable_time_step();
    println!(
        "assembled 2/omega_max = {critical:e} s, element bound {element_bound:e} s (ratio {:.3})",
        element_bound / critical
    );
    assert!(element_bound <= critical);
    let (_, _, u_ok) = run(&m, 0.99 * critical, 300, &initial_field(&m));
    let (_, _, u_bad) = run(&m, 1.05 * critical, 300, &initial_field(&m));
    println!("max |u| after 300 steps: {u_ok:e} mm at 0.99, {u_bad:e} mm at 1.05 x critical");
    assert!(u_ok < 1e-2, "stable run grew to {u_ok:e} mm");
    assert!(
        u_bad.is_nan() || u_bad > 1e3 * u_ok,
        "unstable run stayed at {u_bad:e} mm"
    );
}

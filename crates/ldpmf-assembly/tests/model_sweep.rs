//! The internal-force sweep of the assembled model: thread-independent bits, elastic stiffness
//! against the sweep (formulation.md §2), energy identities, trial/commit semantics, masses.

mod model_common;

use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::dofs::{from_flat, loads_to_flat, to_flat};
use ldpmf_constitutive::matrix::MatrixParams;
use model_common::*;

fn forces(model: &mut ldpmf_assembly::model::Model, u: &[NodeDofs]) -> Vec<NodeLoad> {
    let mut f = vec![NodeLoad::ZERO; model.n_nodes()];
    model.trial_forces(u, &mut f).expect("sweep");
    f
}

#[test]
fn sweep_same_bits_one_and_two_threads() {
    let m = prism(50.0, 50.0, 50.0, 3);
    let mut a = model_of(&m, crosscode_params());
    let mut b = a.clone();
    // Large enough to crack and crush facets (strains ~1e-3).
    let u1 = field(&a, 0.05);
    let u2 = field(&a, 0.08);
    let run = |model: &mut ldpmf_assembly::model::Model, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut f = vec![NodeLoad::ZERO; model.n_nodes()];
            model.internal_forces(&u1, &mut f).expect("sweep");
            model.internal_forces(&u2, &mut f).expect("sweep");
            (loads_to_flat(&f), model.dissipated_energy())
        })
    };
    let (fa, da) = run(&mut a, 1);
    let (fb, db) = run(&mut b, 2);
    assert!(da > 0.0, "the field must damage some facets");
    assert_eq!(da.to_bits(), db.to_bits());
    assert!(fa.iter().zip(&fb).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn elastic_stiffness_matches_sweep_and_finite_differences() {
    let m = prism(50.0, 50.0, 50.0, 5);
    let mut model = model_of(&m, crosscode_params());
    let k = model.elastic_stiffness().expect("K");
    // Small field: strains ~1e-7, well inside the elastic range of the law.
    let u = field(&model, 1e-6);
    let f = loads_to_flat(&forces(&mut model, &u));
    let mut q = Vec::new();
    to_flat(&u, &mut q);
    // K u by columns.
    let n = model.n_dofs();
    let mut ku = vec![0.0; n];
    let col_ptr = k.symbolic().col_ptr();
    let row_idx = k.symbolic().row_idx();
    let val = k.val();
    for j in 0..n {
        for p in col_ptr[j]..col_ptr[j + 1] {
            ku[row_idx[p]] += val[p] * q[j];
        }
    }
    let scale = f.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let err = f
        .iter()
        .zip(&ku)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        err < 1e-9 * scale,
        "K u vs sweep: max error {err:e}, scale {scale:e}"
    );
    // Central finite differences of the sweep on a few DOFs (columns of K).
    for &dof in &[0usize, 4, 6 * 7 + 2, 6 * 11 + 5, n - 1] {
        let h = 1e-7;
        let mut qp = q.clone();
        qp[dof] += h;
        let mut qm = q.clone();
        qm[dof] -= h;
        let fp = loads_to_flat(&forces(&mut model, &from_flat(&qp)));
        let fm = loads_to_flat(&forces(&mut model, &from_flat(&qm)));
        let mut col = vec![0.0; n];
        for p in col_ptr[dof]..col_ptr[dof + 1] {
            col[row_idx[p]] = val[p];
        }
        let cs = col.iter().map(|x| x.abs()).fold(0.0, f64::max);
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!(
                (fd - col[i]).abs() < 1e-5 * cs,
                "dof {dof} row {i}: FD {fd:e} vs K {:e}",
                col[i]
            );
        }
    }
}

#[test]
fn elastic_energy_is_half_u_dot_f_and_trial_does_not_commit() {
    let m = prism(50.0, 50.0, 50.0, 8);
    let p = MatrixParams::elastic(60273.0, 0.25, 2.338e-9);
    let mut model = model_of(&m, p);
    let u = field(&model, 1e-3);
    let f = forces(&mut model, &u);
    // Not committed yet.
    assert_eq!(model.elastic_energy(), 0.0);
    model.commit();
    let w: f64 = f.iter().zip(&u).map(|(l, q)| l.work(q)).sum();
    let e = model.elastic_energy();
    assert!(
        (e - 0.5 * w).abs() < 1e-10 * e,
        "E = {e}, u.f/2 = {}",
        0.5 * w
    );
}

#[test]
fn lumped_mass_is_rho_v_and_rigid_motion_gives_no_force() {
    let m = prism(50.0, 50.0, 50.0, 9);
    let mut model = model_of(&m, crosscode_params());
    let v = 50.0f64.powi(3);
    let mt = model.total_mass();
    assert!(
        (mt - 2.338e-9 * v).abs() < 1e-9 * mt,
        "mass {mt} vs rho V {}",
        2.338e-9 * v
    );
    // Small rigid motion: u = a + w × x, θ = w.
    let a = ldpmf_assembly::nalgebra::Vector3::new(1e-4, -2e-4, 3e-4);
    let w = ldpmf_assembly::nalgebra::Vector3::new(2e-6, 1e-6, -3e-6);
    let u: Vec<NodeDofs> = model
        .nodes
        .iter()
        .map(|p| NodeDofs::new(a + w.cross(&p.coords), w))
        .collect();
    let f = loads_to_flat(&forces(&mut model, &u));
    let fmax = f.iter().map(|x| x.abs()).fold(0.0, f64::max);
    // Elastic force of a strain 1e-5 on a facet is ~ E0 1e-5 A ~ 0.6 A N: rigid motion must be
    // many orders below.
    assert!(fmax < 1e-6, "rigid motion gives force {fmax:e}");
}

//! The internal-force sweep of the assembled model: thread-independent bits, elastic stiffness
//! against the sweep (formulation.md §2), energy identities, trial/commit semantics, masses.

mod model_common;

use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::FacetArrays;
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

/// `internal_forces` writes the new facet states over the committed ones in the sweep: the
/// forces, the committed states and the dissipation must be those of `trial_forces` then
/// `commit`, bit for bit, along a path that cracks and crushes facets, unloads and reloads.
#[test]
fn internal_forces_in_place_equals_trial_then_commit() {
    let m = prism(50.0, 50.0, 50.0, 3);
    let mut in_place = model_of(&m, crosscode_params());
    let mut two_arrays = in_place.clone();
    let mut f = vec![NodeLoad::ZERO; in_place.n_nodes()];
    for (step, s) in [1e-6, 0.02, 0.05, 0.08, 0.03, -0.02, 0.09]
        .into_iter()
        .enumerate()
    {
        let u = field(&in_place, s);
        in_place.internal_forces(&u, &mut f).expect("sweep");
        let g = forces(&mut two_arrays, &u);
        let d_trial = two_arrays.trial_dissipation();
        two_arrays.commit();
        assert!(
            f.iter().zip(&g).all(|(a, b)| a == b),
            "step {step}: forces differ"
        );
        assert!(
            in_place.committed_states() == two_arrays.committed_states(),
            "step {step}: committed states differ"
        );
        assert_eq!(
            in_place.dissipated_energy().to_bits(),
            two_arrays.dissipated_energy().to_bits(),
            "step {step}"
        );
        if step == 2 {
            assert!(d_trial > 0.0, "the path must dissipate ({d_trial})");
        }
    }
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

/// The sweep sums each tetrahedron's facet loads on its nodes before the gather: the result
/// must be the plain sum over the facets of `facet_response` (same loads, another order, so
/// equal to round-off), here with cracked and crushed facets.
#[test]
fn sweep_equals_the_sum_of_the_facet_responses() {
    use ldpmf_assembly::model::sweep::facet_response;
    let m = prism(50.0, 50.0, 50.0, 5);
    let mut model = model_of(&m, crosscode_params());
    let u = field(&model, 0.06);
    let f = forces(&mut model, &u);
    let fa = &model.facets;
    let eps_v = model.volumetric_strains();
    let mut plain = vec![NodeLoad::ZERO; model.n_nodes()];
    let mut damaged = 0;
    for k in 0..fa.len() {
        let (i, j) = (fa.node_i[k] as usize, fa.node_j[k] as usize);
        let (up, l) = facet_response(
            &model.params,
            &fa.geometry[k],
            &fa.constants[k],
            &model.committed_states()[k],
            &u[i],
            &u[j],
            eps_v[FacetArrays::tet_of(k)],
        );
        damaged += usize::from(up.dissipation > 0.0);
        plain[i] += l.node_i;
        plain[j] += l.node_j;
    }
    assert!(damaged > 100, "the field must damage facets ({damaged})");
    let scale = loads_to_flat(&plain)
        .iter()
        .fold(0.0f64, |a, x| a.max(x.abs()));
    for (n, (a, b)) in f.iter().zip(&plain).enumerate() {
        let d = (a.force - b.force).norm() + (a.moment - b.moment).norm();
        assert!(
            d <= 1e-12 * scale,
            "node {n}: {a:?} against {b:?} (scale {scale})"
        );
    }
}

/// Facets must come as the tessellation gives them, 12 per tetrahedron in order: a facet
/// moved to another tetrahedron's slot is an error naming it and the fix.
#[test]
fn facets_out_of_tetrahedron_order_are_an_error() {
    use ldpmf_assembly::model::{Model, ModelError};
    let m = prism(40.0, 40.0, 40.0, 2);
    let nodes: Vec<_> = m.nodes.iter().map(|n| n.position).collect();
    let mut facets = m.facets.clone();
    // Facet 0 of tetrahedron 0 swapped with facet 0 of the last tetrahedron.
    let last = facets.len() - 12;
    facets.swap(0, last);
    let e = Model::new(&nodes, &m.tetrahedra, &facets, crosscode_params()).unwrap_err();
    match &e {
        ModelError::FacetOfTet {
            facet,
            expected_tet,
            ..
        } => {
            assert_eq!((*facet, *expected_tet), (0, 0));
        }
        other => panic!("expected FacetOfTet, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("model facet 0") && msg.contains("tessellate"),
        "{msg}"
    );
}

/// The sweep rebuilds a facet's l as n × m (`FacetKinematics`): a frame whose l is anything
/// else (here the left-handed −n × m) is an error naming the facet and the fix, not a silent
/// change of sign of the L components.
#[test]
fn facet_frame_not_right_handed_is_an_error() {
    use ldpmf_assembly::model::{Model, ModelError};
    let m = prism(40.0, 40.0, 40.0, 2);
    let nodes: Vec<_> = m.nodes.iter().map(|n| n.position).collect();
    let mut facets = m.facets.clone();
    facets[5].l = -facets[5].l;
    let e = Model::new(&nodes, &m.tetrahedra, &facets, crosscode_params()).unwrap_err();
    match &e {
        ModelError::FacetFrame { facet, difference } => {
            assert_eq!(*facet, 5);
            assert!(*difference > 0.5, "{difference}");
        }
        other => panic!("expected FacetFrame, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("model facet 5") && msg.contains("apply_frames"),
        "{msg}"
    );
    // The tessellation's own frames pass, and the facet arrays keep its n and m.
    let model = Model::new(&nodes, &m.tetrahedra, &m.facets, crosscode_params()).expect("model");
    let k = &model.facets.kinematics[5];
    assert_eq!((k.n, k.m), (m.facets[5].n, m.facets[5].m));
    assert_eq!(k.frame().l, m.facets[5].l);
}

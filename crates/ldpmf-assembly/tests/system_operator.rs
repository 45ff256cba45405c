//! The structural system (issue #6): kinematic map, assembled stiffness against the
//! matrix-free product, the residual's linearization, the facet tangent, determinism and the
//! typed errors of conflicting definitions.

mod model_common;

use ldpmf_assembly::constraint::DofSet;
use ldpmf_assembly::model::FacetArrays;
use ldpmf_assembly::model::dofs::Dof;
use ldpmf_assembly::nalgebra::{Point3, Vector3};
use ldpmf_assembly::system::fixtures::one_and_two_threads;
use ldpmf_assembly::system::{
    BlockTangent, FacetTangent, LoadedDof, StiffnessOperator, StiffnessPattern, StructuralSystem,
    SystemDof, SystemError, SystemNode, SystemPlate, SystemSpec, trial_tangents_into,
};
use model_common::{crosscode_params, model_of, prism, pseudo_random, rel_diff, sym_lower_product};

/// The shared hybrid LDPM + FE cube with a loading plate (`system::fixtures`).
fn hybrid() -> StructuralSystem {
    ldpmf_assembly::system::fixtures::hybrid_cube(3).unwrap()
}

#[test]
fn system_assembled_stiffness_equals_matrix_free_product() {
    let sys = hybrid();
    let n = sys.n_unknowns();
    let pattern = StiffnessPattern::new(&sys);
    // Varied moduli: every facet its own E_N, E_T.
    let e = sys.model.elastic_facet_moduli();
    let w = pseudo_random(sys.model.n_facets(), 9);
    let moduli: Vec<_> = w
        .iter()
        .map(|r| ldpmf_assembly::model::stiffness::FacetModuli {
            normal: e.normal * (0.55 + r),
            tangential: e.tangential * (0.5 - 0.8 * r).abs().max(0.01),
        })
        .collect();
    let k = pattern.assemble(&sys, &moduli).unwrap();
    let mut op = StiffnessOperator::new(&sys);
    for seed in [1, 2, 3] {
        let x = pseudo_random(n, seed);
        let mut y = vec![0.0; n];
        op.apply(&sys, &moduli, &x, 0.0, &mut y).unwrap();
        let ya = sym_lower_product(&k, &x);
        let d = rel_diff(&ya, &y);
        assert!(
            d < 1e-12,
            "assembled vs matrix-free: relative difference {d:e}"
        );
    }
}

/// Non-symmetric pseudo-random facet tangents around the elastic moduli (MPa).
fn random_tangents(n_facets: usize, seed: u64) -> Vec<FacetTangent> {
    let r = pseudo_random(9 * n_facets, seed);
    (0..n_facets)
        .map(|f| {
            let mut t = FacetTangent::diagonal(40_000.0, 10_000.0);
            for a in 0..3 {
                for b in 0..3 {
                    t.stress_per_strain[(a, b)] += 20_000.0 * r[9 * f + 3 * a + b];
                }
            }
            t
        })
        .collect()
}

#[test]
fn system_block_tangent_product_equals_the_facet_product() {
    let sys = hybrid();
    let n = sys.n_unknowns();
    let tangents = random_tangents(sys.model.n_facets(), 21);
    let mut blocks = BlockTangent::new(&sys.model);
    blocks.fill(&sys.model, &tangents).unwrap();
    assert!(blocks.n_blocks() > sys.model.n_nodes());
    let mut op = StiffnessOperator::new(&sys);
    for (seed, x_lambda) in [(1, 0.0), (2, 0.3)] {
        let x = pseudo_random(n, seed);
        let mut y_facets = vec![0.0; n];
        op.apply_tangent(&sys, &tangents, &x, x_lambda, &mut y_facets)
            .unwrap();
        let mut y_blocks = vec![0.0; n];
        op.apply_blocks(&sys, &blocks, &x, x_lambda, &mut y_blocks)
            .unwrap();
        let d = rel_diff(&y_blocks, &y_facets);
        assert!(d < 1e-12, "block product vs facet product: {d:e}");
    }
    // Refilling with other tangents replaces (does not add to) the blocks.
    let other = random_tangents(sys.model.n_facets(), 22);
    blocks.fill(&sys.model, &other).unwrap();
    let x = pseudo_random(n, 3);
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    op.apply_tangent(&sys, &other, &x, 0.0, &mut a).unwrap();
    op.apply_blocks(&sys, &blocks, &x, 0.0, &mut b).unwrap();
    assert!(rel_diff(&b, &a) < 1e-12);
    // Same bits with one and two threads.
    let (one, two) = one_and_two_threads(|| {
        let mut bt = BlockTangent::new(&sys.model);
        bt.fill(&sys.model, &tangents).unwrap();
        let mut op = StiffnessOperator::new(&sys);
        let mut y = vec![0.0; n];
        op.apply_blocks(&sys, &bt, &x, 0.1, &mut y).unwrap();
        y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    })
    .unwrap();
    assert_eq!(one, two);
}

/// The elastic base of the blocks (block_tangent.rs, "Elastic base"): with most facets at the
/// elastic tangent and the others anything, the block product is still the facet product, and
/// a refill after all facets went back to elastic gives the elastic blocks.
#[test]
fn system_block_tangent_with_mostly_elastic_facets_equals_the_facet_product() {
    let sys = hybrid();
    let n = sys.n_unknowns();
    let e = sys.model.elastic_facet_moduli();
    let elastic = FacetTangent::diagonal(e.normal, e.tangential);
    let random = random_tangents(sys.model.n_facets(), 23);
    // Every third facet damaged (a general tangent), the rest elastic.
    let mixed: Vec<FacetTangent> = random
        .iter()
        .enumerate()
        .map(|(f, t)| if f % 3 == 0 { *t } else { elastic })
        .collect();
    let mut blocks = BlockTangent::new(&sys.model);
    assert_eq!(blocks.elastic_tangent(), &elastic);
    let mut op = StiffnessOperator::new(&sys);
    let x = pseudo_random(n, 5);
    for tangents in [&mixed, &vec![elastic; sys.model.n_facets()], &mixed] {
        blocks.fill(&sys.model, tangents).unwrap();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        op.apply_tangent(&sys, tangents, &x, 0.2, &mut a).unwrap();
        op.apply_blocks(&sys, &blocks, &x, 0.2, &mut b).unwrap();
        let d = rel_diff(&b, &a);
        assert!(d < 1e-12, "block product vs facet product: {d:e}");
    }
}

#[test]
fn system_residual_is_the_elastic_stiffness_for_small_displacements() {
    let mut sys = hybrid();
    let n = sys.n_unknowns();
    let e = sys.model.elastic_facet_moduli();
    let moduli = vec![e; sys.model.n_facets()];
    let mut op = StiffnessOperator::new(&sys);
    // Amplitude far below the elastic limit (σ_t/E0 ~ 1e-4 over mm lengths).
    let x: Vec<f64> = pseudo_random(n, 4).iter().map(|v| 1e-7 * v).collect();
    let lambda = 2e-7;
    let mut r = vec![0.0; n];
    let reaction = sys.trial_residual(&x, lambda, &mut r).unwrap();
    let mut y = vec![0.0; n];
    op.apply(&sys, &moduli, &x, lambda, &mut y).unwrap();
    let d = rel_diff(&r, &y);
    assert!(d < 1e-9, "residual vs K q + k_λ λ: {d:e}");
    assert!(reaction.is_finite());
}

/// The algorithmic tangent (finite differences of the law, system/tangent.rs) predicts every
/// facet's stress change along a continued loading path at fixed volumetric strain: the law is
/// evaluated from the committed state at two trial strains ε_b and ε_c = ε_b + δ along the
/// path, and D δ is compared with σ(ε_c) − σ(ε_b). Facets cracked and in softening included.
#[test]
fn system_facet_tangent_predicts_the_stress_change_along_the_path() {
    use ldpmf_assembly::kinematics::{NodeLoad, facet_strain};
    use ldpmf_constitutive::matrix::{FacetStrain, update};
    let meso = prism(50.0, 50.0, 50.0, 3);
    let mut model = model_of(&meso, crosscode_params());
    let n = model.n_nodes();
    let mut f = vec![NodeLoad::ZERO; n];
    let ua = model_common::field(&model, 3e-3);
    model.trial_forces(&ua, &mut f).unwrap();
    model.commit();
    let ub = model_common::field(&model, 3.5e-3);
    model.trial_forces(&ub, &mut f).unwrap();
    let mut t = vec![FacetTangent::diagonal(0.0, 0.0); model.n_facets()];
    trial_tangents_into(&model, true, &mut t);
    let uc = model_common::field(&model, 3.5e-3 * (1.0 + 1e-7));
    let (mut err2, mut act2, mut damaged) = (0.0, 0.0, 0);
    for (k, tk) in t.iter().enumerate() {
        let g = &model.facets.geometry[k];
        let (i, j) = (
            model.facets.node_i[k] as usize,
            model.facets.node_j[k] as usize,
        );
        let c = &model.states.committed[k];
        let ev = model.volumetric_strains()[FacetArrays::tet_of(k)];
        let stress = |e: FacetStrain| {
            let d = FacetStrain::new(e.n - c.strain.n, e.m - c.strain.m, e.l - c.strain.l);
            update(&model.params, &model.facets.constants[k], c, d, ev)
                .state
                .stress
        };
        let (eb, ec) = (
            facet_strain(g, &ub[i], &ub[j]),
            facet_strain(g, &uc[i], &uc[j]),
        );
        let (sb, sc) = (stress(eb), stress(ec));
        let de = Vector3::new(ec.n - eb.n, ec.m - eb.m, ec.l - eb.l);
        let act = Vector3::new(sc.n - sb.n, sc.m - sb.m, sc.l - sb.l);
        err2 += (tk.stress_per_strain * de - act).norm_squared();
        act2 += act.norm_squared();
        if model.states.trial[k].dissipated > 0.0 {
            damaged += 1;
        }
    }
    let rel = (err2 / act2).sqrt();
    assert!(damaged > 100, "the path must damage facets: {damaged}");
    assert!(
        rel < 1e-5,
        "tangent vs law: relative {rel:e} ({damaged} damaged facets)"
    );
}

#[test]
fn system_residual_same_bits_with_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sys = hybrid();
            let n = sys.n_unknowns();
            let x: Vec<f64> = pseudo_random(n, 6).iter().map(|v| 1e-3 * v).collect();
            let mut r = vec![0.0; n];
            let reaction = sys.trial_residual(&x, 0.01, &mut r).unwrap();
            let mut op = StiffnessOperator::new(&sys);
            let mut y = vec![0.0; n];
            let e = sys.model.elastic_facet_moduli();
            op.apply(&sys, &vec![e; sys.model.n_facets()], &x, 1.0, &mut y)
                .unwrap();
            (r, reaction, y, sys.gauge_values())
        })
    };
    let a = run(1);
    let b = run(2);
    assert!(
        a.0.iter()
            .zip(&b.0)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(a.1.to_bits(), b.1.to_bits());
    assert!(
        a.2.iter()
            .zip(&b.2)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(a.3, b.3);
}

#[test]
fn system_rejects_conflicting_and_floating_definitions() {
    let meso = prism(50.0, 50.0, 50.0, 5);
    let model = model_of(&meso, crosscode_params());
    let d = SystemDof::new(SystemNode::Ldpm(0), Dof::Ux);
    let load = LoadedDof {
        dof: d,
        weight: 1.0,
    };
    // Fixed and loaded at once.
    let spec = SystemSpec {
        fixed: vec![d],
        loaded: vec![load],
        ..Default::default()
    };
    let e = StructuralSystem::new(model.clone(), None, spec).unwrap_err();
    assert!(matches!(e, SystemError::Conflict { .. }), "{e}");
    assert!(e.to_string().contains("LDPM node 0 DOF ux"), "{e}");
    // A plate whose governing rotation about the tie direction nothing depends on.
    let spec = SystemSpec {
        governing: vec![Point3::new(0.0, 0.0, 0.0)],
        plates: vec![SystemPlate {
            governing: 0,
            slaves: vec![SystemNode::Ldpm(1)],
            dofs: DofSet {
                ux: true,
                ..Default::default()
            },
        }],
        loaded: vec![load],
        ..Default::default()
    };
    let e = StructuralSystem::new(model.clone(), None, spec).unwrap_err();
    assert!(matches!(e, SystemError::Floating { .. }), "{e}");
    // An FE rotation.
    let spec = SystemSpec {
        fixed: vec![SystemDof::new(SystemNode::Fe(0), Dof::Rx)],
        loaded: vec![load],
        ..Default::default()
    };
    let e = StructuralSystem::new(model.clone(), None, spec).unwrap_err();
    assert!(
        matches!(
            e,
            SystemError::NodeIndex { .. } | SystemError::FeRotation { .. }
        ),
        "{e}"
    );
    // No load.
    let e = StructuralSystem::new(model, None, SystemSpec::default()).unwrap_err();
    assert!(matches!(e, SystemError::NoLoad), "{e}");
}

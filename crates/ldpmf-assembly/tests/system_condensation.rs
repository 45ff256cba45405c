//! Static (Guyan) condensation of the elastic FE end zones (`system::condensation`): the
//! partition, the condensed residual and reaction against the full system at the interior's
//! equilibrium, the condensed product against the full product, the condensed matrix against
//! the condensed product, and determinism. On the shared hybrid LDPM + FE cube, and on a
//! variant whose load pattern also drives the FE block (so that k_Iλ ≠ 0).

mod model_common;

use ldpmf_assembly::model::dofs::Dof;
use ldpmf_assembly::model::stiffness::FacetModuli;
use ldpmf_assembly::system::fixtures::one_and_two_threads;
use ldpmf_assembly::system::{
    LoadedDof, StaticCondensation, StiffnessOperator, StiffnessPattern, StructuralSystem,
    SystemDof, SystemNode,
};
use model_common::{pseudo_random, rel_diff, sym_lower_product};

/// The shared hybrid cube (`system::fixtures::hybrid_cube`): loaded through a plate on the LDPM.
fn hybrid() -> StructuralSystem {
    ldpmf_assembly::system::fixtures::hybrid_cube(3).unwrap()
}

/// The hybrid cube with its far FE face (x = 70 mm) pulled along x by 0.3 λ mm instead of
/// fixed: the load pattern reaches the condensed block.
fn hybrid_fe_loaded() -> StructuralSystem {
    let s = hybrid();
    let ez = s.end_zones.clone().unwrap();
    let face: Vec<usize> = (0..ez.mesh.n_nodes())
        .filter(|&m| (ez.mesh.nodes()[m].x - 70.0).abs() < 1e-9)
        .collect();
    let mut spec = s.spec.clone();
    spec.fixed.retain(|d| {
        !(d.dof == Dof::Ux && matches!(d.node, SystemNode::Fe(m) if face.contains(&m)))
    });
    for m in face {
        spec.loaded.push(LoadedDof {
            dof: SystemDof::new(SystemNode::Fe(m), Dof::Ux),
            weight: 0.3,
        });
    }
    StructuralSystem::new(s.model.clone(), Some(ez), spec).unwrap()
}

/// `n` pseudo-random numbers in [−scale/2, scale/2).
fn random(n: usize, seed: u64, scale: f64) -> Vec<f64> {
    pseudo_random(n, seed)
        .into_iter()
        .map(|v| scale * v)
        .collect()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn condensation(sys: &StructuralSystem) -> StaticCondensation {
    StaticCondensation::new(sys, &[]).unwrap().unwrap()
}

fn condensed_entries(sys: &StructuralSystem, c: &StaticCondensation, v: &[f64]) -> Vec<f64> {
    (0..sys.n_unknowns())
        .filter(|&j| c.reduced_index(j).is_none())
        .map(|j| v[j])
        .collect()
}

#[test]
fn guyan_partition_condenses_the_fe_interior_only() {
    let sys = hybrid();
    let c = condensation(&sys);
    let n = sys.n_unknowns();
    let lay = *sys.layout();
    let n_condensed = n - c.n_retained();
    // The 3 × 5 × 5-node FE block: its x = 50 face carries the tied LDPM nodes (masters, kept),
    // x = 70 is fixed, so the x = 60 layer (25 nodes, 75 unknowns) is condensed.
    assert_eq!(n_condensed, 75, "condensed unknowns");
    assert_eq!(c.block_sizes().len(), 1);
    assert_eq!(c.block_sizes()[0].0, 75);
    assert!(c.block_sizes()[0].1 > 0, "the block couples to the masters");
    // No LDPM DOF depends on a condensed unknown.
    for i in 0..lay.fe_offset() {
        for (j, w) in sys.map.row(i) {
            assert!(
                w == 0.0 || c.reduced_index(j).is_some(),
                "LDPM row {i} depends on condensed unknown {j}"
            );
        }
    }
    // Retained indices are a bijection onto the non-condensed unknowns.
    for (k, &j) in c.retained().iter().enumerate() {
        assert_eq!(c.reduced_index(j), Some(k));
    }
    // `keep` is honoured.
    let some_condensed = (0..n).find(|&j| c.reduced_index(j).is_none()).unwrap();
    let kept = StaticCondensation::new(&sys, &[some_condensed])
        .unwrap()
        .unwrap();
    assert!(kept.reduced_index(some_condensed).is_some());
    assert_eq!(kept.n_retained(), c.n_retained() + 1);
}

#[test]
fn guyan_without_end_zones_there_is_nothing_to_condense() {
    let sys = hybrid();
    let plain = StructuralSystem::new(
        sys.model.clone(),
        None,
        ldpmf_assembly::system::SystemSpec {
            fixed: sys
                .spec
                .fixed
                .iter()
                .copied()
                .filter(|d| matches!(d.node, SystemNode::Ldpm(_) | SystemNode::Governing(_)))
                .collect(),
            ..sys.spec.clone()
        },
    )
    .unwrap();
    assert!(StaticCondensation::new(&plain, &[]).unwrap().is_none());
}

/// The condensed residual and reaction (condensed unknowns at zero + Schur correction) equal
/// the full system's at the expanded state, whose interior is in equilibrium.
fn check_residual(mut sys: StructuralSystem, lambda: f64) {
    let mut c = condensation(&sys);
    let n = sys.n_unknowns();
    let q_r = random(c.n_retained(), 7, 2e-3);
    let mut q_full = vec![0.0; n];
    c.expand(&q_r, lambda, &mut q_full);
    let mut r_full = vec![0.0; n];
    let reaction_full = sys.trial_residual(&q_full, lambda, &mut r_full).unwrap();
    let mut r_b = vec![0.0; c.n_retained()];
    c.restrict(&r_full, &mut r_b);
    // Interior equilibrium: the condensed rows vanish to round-off of the FE forces.
    let scale = norm(&r_b).max(1e-30);
    let r_i = condensed_entries(&sys, &c, &r_full);
    assert!(
        norm(&r_i) <= 1e-9 * scale,
        "interior residual {} against retained {}",
        norm(&r_i),
        scale
    );
    // The condensed residual without a solve.
    let mut q0 = vec![0.0; n];
    c.scatter(&q_r, &mut q0);
    let mut r0 = vec![0.0; n];
    let reaction0 = sys.trial_residual(&q0, lambda, &mut r0).unwrap();
    let mut r_r = vec![0.0; c.n_retained()];
    let reaction = c.condensed_residual(&q_r, lambda, &r0, reaction0, &mut r_r);
    let d = rel_diff(&r_r, &r_b);
    assert!(d < 1e-9, "condensed residual vs full: {d:e}");
    let dr = (reaction - reaction_full).abs() / reaction_full.abs().max(1e-30);
    assert!(
        dr < 1e-9,
        "reaction {reaction} vs full {reaction_full}: {dr:e}"
    );
}

#[test]
fn guyan_condensed_residual_equals_the_full_residual_at_interior_equilibrium() {
    check_residual(hybrid(), 0.004);
}

#[test]
fn guyan_condensed_residual_with_the_load_pattern_on_the_fe_block() {
    check_residual(hybrid_fe_loaded(), 0.004);
}

/// The condensed product equals the full product at the interior's equilibrium, and the
/// assembled condensed matrix (with a diagonal shift) equals the condensed product.
fn check_product(sys: StructuralSystem) {
    let mut c = condensation(&sys);
    let n = sys.n_unknowns();
    let e = sys.model.elastic_facet_moduli();
    // Some facets softened: the condensation does not depend on the LDPM moduli.
    let moduli: Vec<FacetModuli> = (0..sys.model.n_facets())
        .map(|f| {
            if f % 3 == 0 {
                FacetModuli {
                    normal: 0.1 * e.normal,
                    tangential: 0.3 * e.tangential,
                }
            } else {
                e
            }
        })
        .collect();
    let mut op = StiffnessOperator::new(&sys);
    let x_r = random(c.n_retained(), 11, 1.0);
    let x_lambda = 0.7;
    let mut x_full = vec![0.0; n];
    c.expand(&x_r, x_lambda, &mut x_full);
    let mut y_full = vec![0.0; n];
    op.apply(&sys, &moduli, &x_full, x_lambda, &mut y_full)
        .unwrap();
    let mut y_b = vec![0.0; c.n_retained()];
    c.restrict(&y_full, &mut y_b);
    let y_i = condensed_entries(&sys, &c, &y_full);
    assert!(
        norm(&y_i) <= 1e-9 * norm(&y_b),
        "interior rows of the product"
    );
    let mut y_r = vec![0.0; c.n_retained()];
    c.condensed_product(&x_r, x_lambda, &mut y_r, |x, xl, y| {
        op.apply(&sys, &moduli, x, xl, y)
    })
    .unwrap();
    let d = rel_diff(&y_r, &y_b);
    assert!(d < 1e-10, "condensed product vs full: {d:e}");
    // The assembled condensed matrix (x_λ = 0), with a diagonal shift.
    let k_full = StiffnessPattern::new(&sys).assemble(&sys, &moduli).unwrap();
    let ra = c.reduced_assembly(&k_full);
    let shift = random(c.n_retained(), 5, 100.0);
    let k_r = c.reduce(&ra, &k_full, Some(&shift)).unwrap();
    let mut y0 = vec![0.0; c.n_retained()];
    c.condensed_product(&x_r, 0.0, &mut y0, |x, xl, y| {
        op.apply(&sys, &moduli, x, xl, y)
    })
    .unwrap();
    for ((y, s), x) in y0.iter_mut().zip(&shift).zip(&x_r) {
        *y += s * x;
    }
    let d = rel_diff(&sym_lower_product(&k_r, &x_r), &y0);
    assert!(d < 1e-10, "condensed matrix vs condensed product: {d:e}");
    let diag = ra.diagonal(&k_r);
    assert!(diag.iter().all(|&v| v > 0.0), "positive diagonal");
}

#[test]
fn guyan_condensed_product_equals_the_full_product_at_interior_equilibrium() {
    check_product(hybrid());
}

#[test]
fn guyan_condensed_product_with_the_load_pattern_on_the_fe_block() {
    check_product(hybrid_fe_loaded());
}

#[test]
fn guyan_expand_same_bits_with_one_and_two_threads() {
    let (one, two) = one_and_two_threads(|| {
        let sys = hybrid_fe_loaded();
        let mut c = condensation(&sys);
        let q_r = random(c.n_retained(), 3, 1e-2);
        let mut q = vec![0.0; sys.n_unknowns()];
        c.expand(&q_r, 0.01, &mut q);
        q.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    })
    .unwrap();
    assert_eq!(one, two);
}

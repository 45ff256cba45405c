//! Fibers in a generated meso-structure: the small notched test prism of
//! `data/scenarios/small_notched_test.ron` (150 x 60 x 60 mm, notch 3 x 12 mm, 6–12 mm Fuller
//! grading, fibers L_f 30 mm, d_f 0.5 mm, V_f 1 %, seed 7), built here directly with the
//! geometry types. The fiber law is the SF fiber of data/fibers/sf.ron (paper Table 4 bond
//! parameters) with the scenario's fiber geometry (L_f 30 mm, d_f 0.5 mm).
//!
//! Checks: same bits with 1 and 2 rayon threads (forces, crossing states, energies), fibers
//! on uncracked facets carry nothing, and the secant moduli are finite, >= 0 and capped.

mod model_common;

use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::Model;
use ldpmf_assembly::model::dofs::loads_to_flat;
use ldpmf_constitutive::fiber::{FiberLaw, FiberParams, FiberSection};
use ldpmf_geometry::mesostructure::{Mesostructure, MesostructureSpec};
use model_common::crosscode_params;

/// The small notched prism with fibers (`ldpmf_assembly::system::fixtures`).
fn small_notched_spec() -> MesostructureSpec {
    ldpmf_assembly::system::fixtures::small_notched_fiber_spec()
}

fn sf_law() -> FiberLaw {
    let mut p = FiberParams::from_ron_str(include_str!("../../../data/fibers/sf.ron"), "sf.ron")
        .expect("sf.ron");
    p.section = FiberSection::Diameter(0.5);
    p.length_mm = 30.0;
    FiberLaw::new(&p, None).expect("law")
}

fn fiber_model() -> Model {
    let m = Mesostructure::generate(&small_notched_spec()).expect("generation");
    assert!(m.crossings.len() > 100, "{} crossings", m.crossings.len());
    let nodes: Vec<_> = m.nodes.iter().map(|n| n.position).collect();
    let mut model =
        Model::new(&nodes, &m.tetrahedra, &m.facets, crosscode_params()).expect("model");
    model
        .attach_fiber_crossings(&m.crossings, sf_law())
        .expect("fibers");
    model
}

/// The shared notch-opening field (`ldpmf_assembly::system::fixtures::notch_opening`).
fn notch_opening(model: &Model, a: f64) -> Vec<NodeDofs> {
    ldpmf_assembly::system::fixtures::notch_opening(&model.nodes, a)
}

struct Run {
    forces: Vec<f64>,
    states: Vec<ldpmf_constitutive::fiber::CrossingState>,
    dissipated: f64,
    elastic: f64,
}

fn run(model: &mut Model, threads: usize, amplitudes: &[f64]) -> Run {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut f = vec![NodeLoad::ZERO; model.n_nodes()];
        for &a in amplitudes {
            let u = notch_opening(model, a);
            model.internal_forces(&u, &mut f).expect("sweep");
        }
        let fb = model.fibers().expect("fibers");
        Run {
            forces: loads_to_flat(&f),
            states: fb.committed_states().to_vec(),
            dissipated: model.dissipated_energy(),
            elastic: model.elastic_energy(),
        }
    })
}

#[test]
fn fiber_sweep_same_bits_one_and_two_threads_and_bounded_secants() {
    let mut a = fiber_model();
    let mut b = a.clone();
    // Loading, unloading, reloading. (Paths starting with smaller openings, e.g. 0.02 mm,
    // stop at a NoConvergence of the fiber law on a crossing whose opening points against
    // the fiber, w . n_f < 0: a constitutive-crate limitation reported in
    // docs/design/fibers-in-model.md; see `fiber_law_errors_are_the_same_with_one_and_two_threads`.)
    let path = [0.08, 0.2, 0.1, 0.3];
    let ra = run(&mut a, 1, &path);
    let rb = run(&mut b, 2, &path);
    let fa = a.fibers().expect("fibers");
    let active = fa.active_count();
    let force_sum: f64 = fa
        .committed_responses()
        .iter()
        .map(|r| r.bridging_force_n)
        .sum();
    eprintln!(
        "{} crossings on {} facets, {} active, sum P_f {force_sum:.1} N, skipped {}; energies: \
         dissipated {:.3} N mm (fibers {:.3}), elastic {:.3} N mm (fibers {:.3})",
        fa.len(),
        fa.facets_with_crossings().len(),
        active,
        fa.skipped_zero_embedment(),
        ra.dissipated,
        fa.dissipated_energy(),
        ra.elastic,
        fa.elastic_energy()
    );
    assert!(active > 0, "the notch opening must activate some fibers");
    assert!(fa.dissipated_energy() > 0.0);
    assert!(
        ra.forces
            .iter()
            .zip(&rb.forces)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(ra.states, rb.states);
    assert_eq!(ra.dissipated.to_bits(), rb.dissipated.to_bits());
    assert_eq!(ra.elastic.to_bits(), rb.elastic.to_bits());

    // Fibers on facets whose matrix is still elastic (no crack opening) carry nothing.
    for (c, r) in fa.committed_responses().iter().enumerate() {
        if r.opening_mm.norm() == 0.0 {
            assert!(!r.is_active() && r.bridging_force_n == 0.0, "crossing {c}");
        }
    }

    // Secant moduli: finite, >= 0, <= the cap (E0 normal, alpha E0 tangential).
    let base = a.secant_moduli();
    let mut m = base.clone();
    a.add_fiber_secant_moduli(&mut m);
    let (e0, et) = (a.params.e0, a.params.e_t());
    let mut increased = 0;
    for (x, y) in m.iter().zip(&base) {
        assert!(x.normal.is_finite() && x.tangential.is_finite());
        // base <= base + added <= base + cap (rounded the same way as the sum).
        assert!(
            x.normal >= y.normal && x.normal <= y.normal + e0,
            "{x:?} from {y:?}"
        );
        assert!(
            x.tangential >= y.tangential && x.tangential <= y.tangential + et,
            "{x:?} from {y:?}"
        );
        if x != y {
            increased += 1;
        }
    }
    assert!(increased > 0);
    let fibers = a.fibers().expect("fibers");
    for (f, (x, y)) in m.iter().zip(&base).enumerate() {
        if fibers.crossings_of_facet(f).is_empty() {
            assert_eq!(x, y, "facet {f} has no crossing");
        }
    }
}

/// A fiber-law failure is reported for the lowest failing crossing (lowest facet) whatever
/// the thread count. The path is one on which the law currently fails (w . n_f < 0 on an
/// inclined fiber, see the module doc of ldpmf_assembly::model::fibers); if the law is
/// fixed the path runs through and the results must agree bit for bit.
#[test]
fn fiber_law_errors_are_the_same_with_one_and_two_threads() {
    let model = fiber_model();
    let go = |threads: usize| {
        let mut m = model.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut f = vec![NodeLoad::ZERO; m.n_nodes()];
            for a in [0.02, 0.05, 0.1] {
                let u = notch_opening(&m, a);
                m.internal_forces(&u, &mut f).map_err(|e| e.to_string())?;
            }
            Ok::<_, String>(loads_to_flat(&f))
        })
    };
    let (r1, r2) = (go(1), go(2));
    match (&r1, &r2) {
        (Err(e1), Err(e2)) => {
            eprintln!("fiber law failure (same with 1 and 2 threads): {e1}");
            assert_eq!(e1, e2);
        }
        (Ok(f1), Ok(f2)) => {
            assert!(f1.iter().zip(f2).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        _ => panic!("1 thread: {r1:?}\n2 threads: {r2:?}"),
    }
}

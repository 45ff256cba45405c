//! Fibers in the assembled model (LDPM-F, formulation.md §4.4) on one tetrahedron with one
//! fiber crossing facet 0: the facet's loads minus the matrix-only loads are the bridging
//! force P_f n'_f of the single-crossing law (`update_crossing`) applied at the facet centroid;
//! commit/trial semantics of the crossing states; no fiber action in compression; bounded
//! secant moduli; typed errors.

mod model_common;

use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::stiffness::FacetModuli;
use ldpmf_assembly::model::{FiberBridging, FiberBridgingError, Model, ModelError};
use ldpmf_assembly::nalgebra::Vector3;
use ldpmf_constitutive::fiber::{
    CrossingGeometry, CrossingRegime, CrossingState, FiberLaw, FiberParams, update_crossing,
};
use ldpmf_constitutive::frame::FacetVector;
use ldpmf_geometry::crossing::FiberCrossing;
use model_common::{crosscode_params, sf_law, single_tet};

/// The facet the fiber crosses.
const FACET: usize = model_common::FIBER_FACET;

/// A model with and one without the fiber (inclined by `angle_deg` from n towards m).
fn models(angle_deg: f64) -> (Model, Model, FiberCrossing) {
    model_common::single_fiber_models(angle_deg)
}

/// DOFs pulling node J of facet 0 away from node I along the facet normal by `delta` mm,
/// with a small tangential part (so that the opening is 3-D).
fn pull(model: &Model, delta: f64) -> Vec<NodeDofs> {
    let g = &model.facets.geometry[FACET];
    let j = model.facets.node_j[FACET] as usize;
    let mut u = vec![NodeDofs::ZERO; model.n_nodes()];
    u[j].u = g.frame.n * delta + g.frame.l * (0.3 * delta);
    u
}

fn forces(model: &mut Model, u: &[NodeDofs]) -> Vec<NodeLoad> {
    let mut f = vec![NodeLoad::ZERO; model.n_nodes()];
    model.trial_forces(u, &mut f).expect("sweep");
    f
}

/// The crossing geometry in the facet frame, independently of the model's constructor.
fn geometry(model: &Model, c: &FiberCrossing) -> CrossingGeometry {
    let fr = model.facets.geometry[c.facet].frame;
    let (n, m, l) = fr.project(&c.direction);
    CrossingGeometry::new(FacetVector::new(n, m, l), c.l_short, c.l_long).expect("geometry")
}

/// Checks that `with - bare` on the facet's two nodes is the load of the bridging force
/// `force` (facet frame, N) at the centroid, to 1e-9 relative; returns the largest relative
/// error.
fn assert_bridging_loads(
    model: &Model,
    with: &[NodeLoad],
    bare: &[NodeLoad],
    force: FacetVector,
) -> f64 {
    let g = &model.facets.geometry[FACET];
    let f = g.frame.combine(force.n, force.m, force.l);
    let (i, j) = (
        model.facets.node_i[FACET] as usize,
        model.facets.node_j[FACET] as usize,
    );
    let scale = f.norm() * (1.0 + (g.centroid - g.x_i).norm() + (g.centroid - g.x_j).norm());
    let checks = [
        (with[j].force - bare[j].force, f),
        (with[i].force - bare[i].force, -f),
        (
            with[j].moment - bare[j].moment,
            (g.centroid - g.x_j).cross(&f),
        ),
        (
            with[i].moment - bare[i].moment,
            -(g.centroid - g.x_i).cross(&f),
        ),
    ];
    let mut worst: f64 = 0.0;
    for (k, (got, want)) in checks.iter().enumerate() {
        let err = (got - want).norm();
        worst = worst.max(err / scale);
        assert!(
            err <= 1e-9 * scale,
            "check {k}: got {got:?}, want {want:?}, error {err:e} (scale {scale:e})"
        );
    }
    // The other nodes do not see the fiber at all.
    for n in 0..model.n_nodes() {
        if n != i && n != j {
            assert_eq!(with[n], bare[n], "node {n}");
        }
    }
    worst
}

#[test]
fn single_fiber_facet_reproduces_the_crossing_law() {
    for angle in [0.0, 25.0] {
        let (mut with, mut bare, crossing) = models(angle);
        let law = sf_law();
        // The model's geometry is the projection of the global direction onto the facet
        // frame, renormalized; compare it with an independent projection. The law is then
        // fed with the model's own geometry: at 0 deg the inclination theta = arccos(n_f . n)
        // has an infinite derivative, so a 1e-16 change of n_f moves theta by 1e-8 rad and
        // the force by ~1e-7 through spalling (a property of Eq. 19, not of the wiring).
        let geom = with.fibers().expect("fibers").geometries()[0];
        let indep = geometry(&bare, &crossing);
        assert!((geom.direction() - indep.direction()).norm() <= 1e-15);
        assert_eq!(
            (geom.l_short_mm(), geom.l_long_mm()),
            (indep.l_short_mm(), indep.l_long_mm())
        );
        let mut active = 0;
        let mut worst: f64 = 0.0;
        // From the virgin state (no commit) at several openings.
        for delta in [0.002, 0.01, 0.03, 0.08, 0.2, 0.6, 2.0] {
            let u = pull(&bare, delta);
            let fw = forces(&mut with, &u);
            let fb = forces(&mut bare, &u);
            let st = bare.states.trial[FACET];
            let w = st.crack_opening(&bare.params, &bare.facets.constants[FACET]);
            let expected = update_crossing(&law, &geom, w, st.strain.n, &CrossingState::default())
                .expect("law");
            let got = with.fibers().expect("fibers").trial_responses()[0];
            let rel = (got.force_n - expected.force).norm() / expected.force.norm().max(1e-300);
            assert!(
                rel <= 1e-9 || expected.force == got.force_n,
                "angle {angle}, delta {delta}: model {:?} vs law {:?}",
                got.force_n,
                expected.force
            );
            assert_eq!(got.opening_mm, w);
            assert_eq!(got.regime, expected.regime);
            if expected.bridging_force_n > 0.0 {
                active += 1;
                assert!(got.is_active());
            }
            worst = worst.max(assert_bridging_loads(&bare, &fw, &fb, expected.force));
            eprintln!(
                "angle {angle} deg, pull {delta} mm: w = ({:.4e}, {:.4e}, {:.4e}) mm, \
                 P_f = {:.3} N, {:?}",
                w.n, w.m, w.l, expected.bridging_force_n, expected.regime
            );
        }
        assert!(
            active >= 4,
            "angle {angle}: only {active} openings carried force"
        );

        // A loading-unloading path with commits: the model's crossing follows the law's chain.
        with.reset_states();
        bare.reset_states();
        let mut state = CrossingState::default();
        for delta in [0.01, 0.05, 0.12, 0.05, 0.2, 0.4, 0.1, 0.8] {
            let u = pull(&bare, delta);
            let fw = forces(&mut with, &u);
            let fb = forces(&mut bare, &u);
            let st = bare.states.trial[FACET];
            let w = st.crack_opening(&bare.params, &bare.facets.constants[FACET]);
            let expected = update_crossing(&law, &geom, w, st.strain.n, &state).expect("law");
            worst = worst.max(assert_bridging_loads(&bare, &fw, &fb, expected.force));
            with.commit();
            bare.commit();
            state = expected.state;
            let fibers = with.fibers().expect("fibers");
            assert_eq!(fibers.committed_states()[0], state, "delta {delta}");
            let cf = fibers.committed_facet_force(FACET);
            assert!((cf - expected.force).norm() <= 1e-9 * expected.force.norm().max(1e-300));
            let g = with
                .crossing_force_global(0)
                .expect("global force of crossing 0");
            let fr = &with.facets.geometry[FACET].frame;
            let want = fr.combine(expected.force.n, expected.force.m, expected.force.l);
            assert!((g - want).norm() <= 1e-12 * want.norm().max(1.0));
        }
        eprintln!("angle {angle} deg: largest relative load error {worst:.2e}");
        // Energies: the fibers' part is non-negative and the model's totals include it.
        let fibers = with.fibers().expect("fibers");
        let (fe, fd) = (fibers.elastic_energy(), fibers.dissipated_energy());
        assert!(fe >= 0.0 && fd > 0.0, "fiber energies {fe}, {fd}");
        // Per facet (the FPZ of the LDPM-F facet): the facets' parts add up to the total.
        let per_facet: f64 = fibers
            .facets_with_crossings()
            .iter()
            .map(|&f| fibers.committed_facet_dissipation(f))
            .sum();
        assert!((per_facet - fd).abs() <= 1e-12 * fd, "{per_facet} vs {fd}");
        let de = with.dissipated_energy() - bare.dissipated_energy();
        assert!((de - fd).abs() <= 1e-9 * fd, "{de} vs {fd}");
        let ee = with.elastic_energy() - bare.elastic_energy();
        assert!(
            (ee - fe).abs() <= 1e-9 * fe.max(1e-300) + 1e-12,
            "{ee} vs {fe}"
        );
    }
}

#[test]
fn trial_without_commit_leaves_crossing_states_unchanged() {
    let (mut with, _, _) = models(15.0);
    let u1 = pull(&with, 0.05);
    let u2 = pull(&with, 0.3);
    forces(&mut with, &u1);
    with.commit();
    // The trial at the committed displacement (a zero increment for every facet).
    let f1 = forces(&mut with, &u1);
    let committed: Vec<CrossingState> = with.fibers().expect("fibers").committed_states().to_vec();
    let committed_resp = with
        .fibers()
        .expect("fibers")
        .committed_responses()
        .to_vec();
    assert!(committed_resp[0].bridging_force_n > 0.0);
    // Trials at a larger opening, repeated: committed states unchanged, trials equal.
    let d0 = with.dissipated_energy();
    let f2 = forces(&mut with, &u2);
    let trial2 = with.fibers().expect("fibers").trial_states().to_vec();
    assert_ne!(
        trial2, committed,
        "the larger opening must change the trial history"
    );
    assert!(with.trial_dissipation() > 0.0);
    let f2b = forces(&mut with, &u2);
    assert_eq!(f2, f2b);
    let fb = with.fibers().expect("fibers");
    assert_eq!(fb.committed_states(), committed.as_slice());
    assert_eq!(fb.committed_responses(), committed_resp.as_slice());
    assert_eq!(with.dissipated_energy().to_bits(), d0.to_bits());
    // Back to the committed opening: the same forces as at the commit, bit for bit.
    let f1b = forces(&mut with, &u1);
    assert_eq!(f1, f1b);
    // A commit without a new trial is harmless.
    with.commit();
    with.commit();
    assert_eq!(
        with.fibers().expect("fibers").committed_states(),
        committed.as_slice()
    );
    // internal_forces commits the crossings too.
    let mut out = vec![NodeLoad::ZERO; with.n_nodes()];
    with.internal_forces(&u2, &mut out).expect("sweep");
    assert_eq!(out, f2);
    let fb = with.fibers().expect("fibers");
    assert_eq!(fb.committed_states(), trial2.as_slice());
    assert_eq!(fb.trial_states(), trial2.as_slice());
}

#[test]
fn fibers_do_nothing_in_compression() {
    let (mut with, mut bare, _) = models(20.0);
    // Virgin, pushed together: eps_N < 0.
    for delta in [-0.001, -0.02, -0.3] {
        let u = pull(&bare, delta);
        let fw = forces(&mut with, &u);
        let fb = forces(&mut bare, &u);
        assert!(bare.states.trial[FACET].strain.n < 0.0);
        let r = with.fibers().expect("fibers").trial_responses()[0];
        assert_eq!(r.regime, CrossingRegime::Inactive);
        assert_eq!(r.force_n, FacetVector::ZERO);
        assert!(!r.is_active());
        assert_eq!(
            fw, fb,
            "delta {delta}: fibers changed the loads in compression"
        );
    }
    // Opened first (history), then closed into compression: inactive, history kept.
    let u = pull(&bare, 0.2);
    forces(&mut with, &u);
    forces(&mut bare, &u);
    with.commit();
    bare.commit();
    let opened = with.fibers().expect("fibers").committed_states()[0];
    assert!(opened.short.max_slip_mm > 0.0 || opened.long.max_slip_mm > 0.0);
    let u = pull(&bare, -0.05);
    let fw = forces(&mut with, &u);
    let fb = forces(&mut bare, &u);
    let fibers = with.fibers().expect("fibers");
    assert_eq!(fibers.trial_responses()[0].force_n, FacetVector::ZERO);
    assert_eq!(fibers.trial_states()[0], opened);
    assert_eq!(fw, fb);
}

#[test]
fn secant_moduli_are_bounded_and_follow_the_rule() {
    let (mut with, _, _) = models(25.0);
    let e0 = with.params.e0;
    let et = with.params.e_t();
    let g = with.facets.geometry[FACET];
    let mut seen_inside = false;
    for delta in [-0.01, 0.0, 1e-4, 0.003, 0.02, 0.1, 0.5, 3.0, 30.0] {
        let u = pull(&with, delta);
        forces(&mut with, &u);
        let base = vec![
            FacetModuli {
                normal: 0.0,
                tangential: 0.0
            };
            with.n_facets()
        ];
        let mut m = base.clone();
        with.add_fiber_secant_moduli(&mut m);
        for (f, md) in m.iter().enumerate() {
            assert!(md.normal.is_finite() && md.tangential.is_finite());
            assert!(md.normal >= 0.0 && md.normal <= e0, "{delta}: {md:?}");
            assert!(
                md.tangential >= 0.0 && md.tangential <= et,
                "{delta}: {md:?}"
            );
            if f != FACET {
                assert_eq!(*md, base[f]);
            }
        }
        let r = with.fibers().expect("fibers").trial_responses()[0];
        if r.opening_mm.n / g.length >= 1e-12 && r.force_n.n > 0.0 {
            let want = (r.force_n.n / g.area / (r.opening_mm.n / g.length)).min(e0);
            assert!((m[FACET].normal - want).abs() <= 1e-12 * want);
            seen_inside |= want < e0;
        } else {
            assert_eq!(m[FACET].normal, 0.0, "{delta}: no force, no secant");
        }
    }
    assert!(seen_inside, "some opening must give a secant below the cap");
    // A short slice is handled (entries beyond it ignored), and no fibers add nothing.
    let mut short: Vec<FacetModuli> = Vec::new();
    with.add_fiber_secant_moduli(&mut short);
    let (_, bare, _) = models(0.0);
    let mut m = vec![
        FacetModuli {
            normal: 1.0,
            tangential: 2.0
        };
        bare.n_facets()
    ];
    bare.add_fiber_secant_moduli(&mut m);
    assert!(m.iter().all(|x| x.normal == 1.0 && x.tangential == 2.0));
}

#[test]
fn typed_errors_for_bad_crossings() {
    let (_, bare, crossing) = models(0.0);
    let frames = bare.facet_frames();
    let law = sf_law();
    let bad_facet = FiberCrossing {
        facet: 12,
        ..crossing
    };
    let e = FiberBridging::new(&[crossing, bad_facet], &frames, law).unwrap_err();
    assert!(matches!(
        e,
        FiberBridgingError::FacetIndex {
            crossing: 1,
            facet: 12,
            facets: 12,
            ..
        }
    ));
    assert!(e.to_string().contains("facet 12"), "{e}");
    let flipped = FiberCrossing {
        direction: -crossing.direction,
        ..crossing
    };
    let e = FiberBridging::new(&[flipped], &frames, law).unwrap_err();
    assert!(
        matches!(e, FiberBridgingError::Geometry { crossing: 0, .. }),
        "{e}"
    );
    let nan = FiberCrossing {
        l_long: f64::NAN,
        ..crossing
    };
    assert!(FiberBridging::new(&[nan], &frames, law).is_err());
    // L_s = 0 (fiber ending on the facet plane) is skipped and counted.
    let zero = FiberCrossing {
        l_short: 0.0,
        ..crossing
    };
    let fb = FiberBridging::new(&[zero, crossing], &frames, law).expect("skip");
    assert_eq!((fb.len(), fb.skipped_zero_embedment()), (1, 1));
    // Materials.
    let e = FiberBridging::with_materials(&[crossing], &frames, vec![law], &[1]).unwrap_err();
    assert!(matches!(
        e,
        FiberBridgingError::MaterialIndex { material: 1, .. }
    ));
    let e = FiberBridging::with_materials(&[crossing], &frames, vec![law], &[]).unwrap_err();
    assert!(matches!(
        e,
        FiberBridgingError::MaterialTable { fiber: 0, .. }
    ));
    let e = FiberBridging::with_materials(&[crossing], &frames, vec![], &[0]).unwrap_err();
    assert!(matches!(e, FiberBridgingError::NoMaterial));
    // Wrong model.
    let on_8 = FiberCrossing {
        facet: 8,
        ..crossing
    };
    let other = FiberBridging::new(&[on_8], &frames[..6], law);
    assert!(matches!(
        other,
        Err(FiberBridgingError::FacetIndex { facets: 6, .. })
    ));
    let fb = FiberBridging::new(&[], &frames[..6], law).expect("empty");
    let mut m = bare.clone();
    let e = m.attach_fibers(fb).unwrap_err();
    assert!(matches!(
        e,
        ModelError::FiberFacetCount {
            fiber_facets: 6,
            facets: 12
        }
    ));
    // A crossing on a facet of zero area.
    let mut m = bare.clone();
    m.facets.geometry[FACET].area = 0.0;
    let fb = FiberBridging::new(&[crossing], &frames, law).expect("fibers");
    let e = m.attach_fibers(fb).unwrap_err();
    assert!(
        matches!(e, ModelError::FiberFacetArea { facet: 0, .. }),
        "{e}"
    );
}

#[test]
fn fiber_law_failure_names_the_lowest_facet() {
    // A non-finite displacement reaches the fiber law as a non-finite opening.
    let (nodes, tets, facets) = single_tet();
    let mut model = Model::new(&nodes, &tets, &facets, crosscode_params()).expect("model");
    let frames = model.facet_frames();
    let mk = |f: usize| {
        let g = &model.facets.geometry[f];
        FiberCrossing {
            facet: f,
            fiber: f,
            direction: g.frame.n,
            l_short: 5.0,
            l_long: 10.0,
            point: g.centroid,
        }
    };
    let crossings: Vec<_> = [7usize, 3, 9].iter().map(|&f| mk(f)).collect();
    let fb = FiberBridging::new(&crossings, &frames, sf_law()).expect("fibers");
    assert_eq!(fb.facets(), &[3, 7, 9]);
    model.attach_fibers(fb).expect("attach");
    let mut u = vec![NodeDofs::ZERO; model.n_nodes()];
    for q in &mut u {
        q.u = Vector3::new(f64::NAN, 0.0, 0.0);
    }
    let mut out = vec![NodeLoad::ZERO; model.n_nodes()];
    let e = model.trial_forces(&u, &mut out).unwrap_err();
    match e {
        ModelError::FiberLaw {
            facet, crossing, ..
        } => assert_eq!((facet, crossing), (3, 0)),
        other => panic!("unexpected error {other}"),
    }
}

/// Reproducer of a fiber-law limitation found by the model sweep (not an assembly bug): a
/// fresh inclined crossing (theta = 60 deg, L_s = 2 mm) whose facet opening points against
/// the fiber (w . n_f < 0) makes `update_crossing` return NoConvergence in the spalling
/// iteration. Inputs captured from the small notched prism (crossing of fiber 862 on facet
/// 18227 at a 0.02 mm notch opening). A random scan (20 000 cases, w_N > 0, |w| 1e-7..1e-2
/// mm) failed in 2441 of 6153 cases with w . n_f <= 0 and in none of 13 847 with w . n_f > 0.
/// Fixed in the constitutive crate (docs/design/fiber-law-robustness.md): it must converge.
#[test]
fn crossing_law_converges_for_an_opening_against_the_fiber() {
    let mut p = FiberParams::from_ron_str(include_str!("../../../data/fibers/sf.ron"), "sf.ron")
        .expect("sf.ron");
    p.section = ldpmf_constitutive::fiber::FiberSection::Diameter(0.5);
    p.length_mm = 30.0;
    let law = FiberLaw::new(&p, None).expect("law");
    let g = CrossingGeometry::new(
        FacetVector::new(0.5009575495081782, -0.7303724136892099, 0.4643249626205326),
        1.9937993498548137,
        28.006200650145185,
    )
    .expect("geometry");
    let w = FacetVector::new(
        1.6204559470592666e-5,
        7.537762033989839e-6,
        -1.5012379316567485e-5,
    );
    assert!(w.dot(g.direction()) < 0.0);
    let r = update_crossing(&law, &g, w, 5.829397535567332e-5, &CrossingState::default());
    assert!(r.is_ok(), "{r:?}");
}

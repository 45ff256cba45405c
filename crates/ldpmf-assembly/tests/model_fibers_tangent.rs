//! The fibers' part of the facet tangent (`system::tangent`, module doc "Fibers") and the
//! activation window of the bridging force (`model::fibers`, module doc "Activation window"),
//! on the one-tetrahedron, one-crossing model of tests/model_fibers.rs (SF fiber of Jin et al.
//! 2016 on facet 0, the cross-code matrix):
//!
//! * χ(ε_N) = 3t² − 2t³, t = clamp(ε_N / (σ_t/E0), 0, 1), and its derivative (proptest);
//! * the facet tangent with fibers predicts the change of the nodal loads of a cracked,
//!   fiber-bridged tetrahedron along a continued loading path (debonding and pullout), the
//!   matrix-only tangent does not;
//! * inside the window the bridging force is χ times the crossing law's, and the tangent's
//!   columns (with the χ' term) match central finite differences of the model;
//! * the bridging force is continuous across facet closure ε_N = 0 on a sheared crack.
//!
//! Finite differences of the model itself are the reference throughout (the tangent claims to
//! be the derivative of `Model::trial_forces`); the crossing law `update_crossing` and the
//! smooth-step formula written out here are the independent references of the scaling.

mod model_common;

use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad, facet_strain, nodal_loads};
use ldpmf_assembly::model::Model;
use ldpmf_assembly::model::fibers::activation;
use ldpmf_assembly::nalgebra::{Matrix3, Vector3};
use ldpmf_assembly::system::{FacetTangent, trial_tangents_into};
use ldpmf_constitutive::fiber::{CrossingRegime, update_crossing};
use ldpmf_constitutive::frame::FacetVector;
use ldpmf_constitutive::matrix::{FacetStress, MatrixParams};
use model_common::{crosscode_params, sf_law};
use proptest::prelude::*;

/// The facet the fiber crosses.
const FACET: usize = model_common::FIBER_FACET;

/// A model with one SF fiber crossing facet 0 at its centroid (inclined by `angle_deg` from
/// n towards m; embedded lengths 8 and 17 mm) and the same model without it.
fn models(angle_deg: f64) -> (Model, Model) {
    let (with, bare, _) = model_common::single_fiber_models(angle_deg);
    (with, bare)
}

/// DOFs that give facet 0 the strain `e` = (ε_N, ε_M, ε_L): node J translated by
/// ℓ (ε_N n + ε_M m + ε_L l), every other DOF zero (formulation.md §2 with θ = 0).
fn strained(model: &Model, e: [f64; 3]) -> Vec<NodeDofs> {
    let g = &model.facets.geometry[FACET];
    let j = model.facets.node_j[FACET] as usize;
    let mut u = vec![NodeDofs::ZERO; model.n_nodes()];
    u[j].u = (g.frame.n * e[0] + g.frame.m * e[1] + g.frame.l * e[2]) * g.length;
    u
}

fn forces(model: &mut Model, u: &[NodeDofs]) -> Vec<NodeLoad> {
    let mut f = vec![NodeLoad::ZERO; model.n_nodes()];
    model.trial_forces(u, &mut f).expect("sweep");
    f
}

/// [`models`] with facet 0 cracked (opening 0.002 mm normal, 0.0005 and 0.0006 mm
/// tangential) and committed, both models.
fn cracked_models(angle_deg: f64) -> (Model, Model) {
    let (mut with, mut bare) = models(angle_deg);
    let lf = with.facets.geometry[FACET].length;
    let crack = strained(&with, [0.002 / lf, 0.0005 / lf, 0.0006 / lf]);
    forces(&mut with, &crack);
    forces(&mut bare, &crack);
    with.commit();
    bare.commit();
    (with, bare)
}

fn tangents(model: &Model, with_fibers: bool) -> Vec<FacetTangent> {
    let mut t = vec![FacetTangent::diagonal(0.0, 0.0); model.n_facets()];
    trial_tangents_into(model, with_fibers, &mut t);
    t
}

/// The nodal-load change the facet tangents `t` predict for the displacement increment `du`:
/// Σ_f (loads of the stress T_f δε_f), δε_f = B_f δu (the kinematics of `apply_tangent`).
fn predicted(model: &Model, t: &[FacetTangent], du: &[NodeDofs]) -> Vec<NodeLoad> {
    let mut out = vec![NodeLoad::ZERO; model.n_nodes()];
    for (f, tf) in t.iter().enumerate() {
        let g = &model.facets.geometry[f];
        let (i, j) = (
            model.facets.node_i[f] as usize,
            model.facets.node_j[f] as usize,
        );
        let e = facet_strain(g, &du[i], &du[j]);
        let s = tf.stress_per_strain * Vector3::new(e.n, e.m, e.l);
        let l = nodal_loads(g, &FacetStress::new(s.x, s.y, s.z));
        out[i] += l.node_i;
        out[j] += l.node_j;
    }
    out
}

/// Forces and moments of all nodes as one vector (N, N mm).
fn flat(f: &[NodeLoad]) -> Vec<f64> {
    f.iter()
        .flat_map(|l| {
            [
                l.force.x, l.force.y, l.force.z, l.moment.x, l.moment.y, l.moment.z,
            ]
        })
        .collect()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// |a − b| / |b|.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    norm(&d) / norm(b)
}

/// The activation window ε_a = σ_t / E0.
fn window(p: &MatrixParams) -> f64 {
    p.sigma_t / p.e0
}

/// The smooth step of the module doc written out independently: χ(t) = 3t² − 2t³ on
/// [0, 1], 0 below, 1 above; and dχ/dε_N = 6 t (1 − t) / ε_a.
fn smooth_step(p: &MatrixParams, eps_n: f64) -> (f64, f64) {
    let t = (eps_n / window(p)).clamp(0.0, 1.0);
    (
        3.0 * t * t - 2.0 * t * t * t,
        6.0 * t * (1.0 - t) / window(p),
    )
}

/// Σ P_f n'_f of facet 0's crossings at the last trial (facet frame, N).
fn fiber_force(model: &Model) -> Vector3<f64> {
    let fb = model.fibers().expect("fibers");
    let mut s = Vector3::zeros();
    for r in &fb.trial_responses()[fb.crossings_of_facet(FACET)] {
        s += Vector3::new(r.force_n.n, r.force_n.m, r.force_n.l);
    }
    s
}

/// The crossing law's force at the last trial of `model`, unscaled: `update_crossing` from the
/// committed crossing state at the opening and normal strain the model fed it.
fn raw_law_force(model: &Model) -> FacetVector {
    let fb = model.fibers().expect("fibers");
    let r = fb.trial_responses()[0];
    update_crossing(
        &sf_law(),
        &fb.geometries()[0],
        r.opening_mm,
        r.normal_strain,
        &fb.committed_states()[0],
    )
    .expect("law")
    .force
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// `activation` is the smooth step of the module doc ("Activation window"): 0 for
    /// ε_N <= 0, 1 for ε_N >= σ_t/E0, 3t² − 2t³ between (independent formula), within
    /// [0, 1], monotone, Lipschitz with the step's largest slope 1.5/ε_a (continuity), and its
    /// returned derivative is the central finite difference of χ (step 1e-6 ε_a: truncation
    /// 2h²/ε_a³ ~ 2e-12/ε_a, round-off ~1e-10/ε_a; tolerance 1e-8/ε_a, 1e-5/ε_a within 2h of
    /// the two kinks where χ'' jumps by 6/ε_a²). Random matrix strengths and moduli.
    #[test]
    fn activation_is_a_monotone_c1_smooth_step(
        sigma_t in 0.5f64..10.0,
        e0 in 1.0e4f64..1.0e5,
        t in -1.0f64..2.0,
        dt in 0.0f64..0.5,
    ) {
        let p = MatrixParams { sigma_t, e0, ..crosscode_params() };
        let ea = window(&p);
        let eps = t * ea;
        let (chi, dchi) = activation(&p, eps);
        let (want, dwant) = smooth_step(&p, eps);
        prop_assert!((0.0..=1.0).contains(&chi));
        if eps <= 0.0 {
            prop_assert_eq!((chi, dchi), (0.0, 0.0));
        } else if eps >= ea {
            prop_assert_eq!((chi, dchi), (1.0, 0.0));
        } else {
            prop_assert!((chi - want).abs() <= 1e-15, "χ({t}) = {chi}, formula {want}");
            prop_assert!((dchi - dwant).abs() * ea <= 1e-14, "χ'({t}) = {dchi}, formula {dwant}");
        }
        // Monotone and continuous (Lipschitz 1.5 / ε_a).
        let (chi2, _) = activation(&p, eps + dt * ea);
        prop_assert!(chi2 >= chi, "χ({}) = {chi2} < χ({t}) = {chi}", t + dt);
        prop_assert!(chi2 - chi <= 1.5 * dt + 1e-15, "jump {} over Δt {dt}", chi2 - chi);
        // Derivative against a central finite difference.
        let h = 1e-6 * ea;
        let fd = (activation(&p, eps + h).0 - activation(&p, eps - h).0) / (2.0 * h);
        let near_kink = t.abs() < 2e-6 || (t - 1.0).abs() < 2e-6;
        let tol = if near_kink { 1e-5 } else { 1e-8 } / ea;
        prop_assert!((fd - dchi).abs() <= tol, "t {t}: χ' {dchi}, finite difference {fd}");
    }
}

/// In elastic mode (σ_t = ∞, `MatrixParams::elastic`) the window is empty: the paper's rule
/// χ = 0 for ε_N <= 0 and χ = 1 for any ε_N > 0, zero slope (module doc "Activation window").
#[test]
fn activation_in_elastic_mode_is_the_paper_step() {
    let p = MatrixParams::elastic(60_000.0, 0.25, 2.4e-9);
    assert_eq!(activation(&p, -1e-3), (0.0, 0.0));
    assert_eq!(activation(&p, 0.0), (0.0, 0.0));
    assert_eq!(activation(&p, 1e-300), (1.0, 0.0));
    assert_eq!(activation(&p, 1.0), (1.0, 0.0));
}

/// The facet tangent with fibers (D + (ℓ/A) G (I − E⁻¹ D), module doc of system/tangent.rs)
/// predicts the change of the nodal loads (forces and moments of all four nodes) of the
/// fiber-bridged tetrahedron for a small continued increment along the loading path
/// (`Model::trial_forces` at u_b and u_b (1 + 1e-6), the reference; the prediction maps the
/// facet strains of δu through each facet's tangent and back to nodal loads), and the
/// matrix-only tangent does not. Paths past cracking (ε_N ≫ σ_t/E0, so χ = 1), committed
/// once before the trial: a debonding fiber (regime Embedded, opening 2 → 3 µm; fiber at 20°
/// and 0°) and one whose short side pulls out (0.1 → 0.15 mm, 20°). Measured relative
/// errors: with fibers 4.7e-7, 3.7e-7, 2.8e-7 (the tangents' one-sided difference steps),
/// without 1.14, 0.99, 1.11. Bounds: 1e-4 with fibers; the matrix-only error at least 10×
/// that and above 0.1.
#[test]
fn fiber_tangent_predicts_the_nodal_load_change() {
    let eta = 1e-6;
    for (angle, da, db, regime) in [
        (20.0, 0.002, 0.003, CrossingRegime::Embedded),
        (20.0, 0.1, 0.15, CrossingRegime::ShortSidePullout),
        (0.0, 0.002, 0.003, CrossingRegime::Embedded),
    ] {
        let (mut with, _) = models(angle);
        let lf = with.facets.geometry[FACET].length;
        // Opening with components along n, m and l; node J also rotates a little.
        let path = |m: &Model, d: f64| {
            let mut u = strained(m, [d / lf, 0.25 * d / lf, 0.3 * d / lf]);
            let j = m.facets.node_j[FACET] as usize;
            u[j].theta = Vector3::new(1e-3, -2e-3, 1.5e-3) * d;
            u
        };
        let ua = path(&with, da);
        forces(&mut with, &ua);
        with.commit();
        let ub = path(&with, db);
        let fb = forces(&mut with, &ub);
        let r = with.fibers().expect("fibers").trial_responses()[0];
        assert_eq!(r.regime, regime, "angle {angle}, path {da} -> {db} mm");
        assert!(r.normal_strain > window(&with.params));
        assert!(r.bridging_force_n > 10.0, "P_f = {}", r.bridging_force_n);
        let tw = tangents(&with, true);
        let to = tangents(&with, false);
        let uc = path(&with, db * (1.0 + eta));
        let fc = forces(&mut with, &uc);
        let du: Vec<NodeDofs> = uc
            .iter()
            .zip(&ub)
            .map(|(c, b)| NodeDofs::new(c.u - b.u, c.theta - b.theta))
            .collect();
        let actual: Vec<f64> = flat(&fc)
            .iter()
            .zip(flat(&fb))
            .map(|(c, b)| c - b)
            .collect();
        let err_with = rel(&flat(&predicted(&with, &tw, &du)), &actual);
        let err_without = rel(&flat(&predicted(&with, &to, &du)), &actual);
        eprintln!(
            "angle {angle} deg, path {da} -> {db} mm ({regime:?}, P_f {:.2} N): relative \
             error of the predicted load change with fibers {err_with:.3e}, without \
             {err_without:.3e}",
            r.bridging_force_n
        );
        assert!(err_with < 1e-4, "with fibers: {err_with:e}");
        assert!(
            err_without > 10.0 * err_with && err_without > 0.1,
            "without fibers {err_without:e} vs with {err_with:e}"
        );
    }
}

/// Inside the activation window (0 < ε_N < σ_t/E0) on a crack opened before in tension and
/// shear (ε_N ≈ 2.9 σ_t/E0, committed) and now sheared further at a small normal strain: the
/// bridging force is χ(ε_N) times the crossing law's force (independent smooth-step formula,
/// `update_crossing` from the committed state), and the fibers' part of the facet tangent
/// (tangent with minus without fibers) matches central finite differences of Σ P_f n'_f / A
/// of the model in all three strain columns; the ε_N column holds the slope term
/// χ' Σ P_f n'_f / A (checked against the formula, and 54–103 % of that column, so a missing
/// term would fail). Also the total traction σ + Σ P_f n'_f / A against the full tangent.
/// Cases with the matrix unloaded (σ = 0, D = 0) and with the matrix on its tension–shear
/// boundary (D ≠ 0: the coupling (I − E⁻¹ D) is exercised). FD step 1e-4 ε_a (central:
/// truncation ~1e-8 relative). Measured worst relative column errors: fiber part 2.3e-7,
/// total 2.2e-7 (the tangents' one-sided steps); bounds 1e-4.
#[test]
fn fiber_tangent_matches_finite_differences_inside_the_activation_window() {
    // (fiber angle, ε_N / ε_a, shear jump along m and l (mm), matrix on its boundary).
    for (angle, tau, shear, loaded) in [
        (20.0, 0.5, [0.001, 0.0012], false),
        (0.0, 0.3, [0.001, 0.0012], false),
        (20.0, 0.85, [0.001, 0.0012], false),
        (20.0, 0.5, [0.0036, 0.003], true),
        (0.0, 0.2, [0.0036, 0.003], true),
    ] {
        let (mut with, mut bare) = cracked_models(angle);
        let g = with.facets.geometry[FACET];
        let (lf, area) = (g.length, g.area);
        let ea = window(&with.params);
        let e_b = [tau * ea, shear[0] / lf, shear[1] / lf];
        let u_b = strained(&with, e_b);
        forces(&mut with, &u_b);
        forces(&mut bare, &u_b);
        // The scaling: χ < 1, and the model's force is χ × the law's.
        let st = with.states.trial[FACET].strain;
        assert!(
            (st.n - tau * ea).abs() <= 1e-12 * ea,
            "ε_N {} vs {}",
            st.n,
            tau * ea
        );
        let (chi, dchi) = smooth_step(&with.params, st.n);
        assert!(chi > 0.0 && chi < 1.0);
        let raw = raw_law_force(&with);
        let raw = Vector3::new(raw.n, raw.m, raw.l);
        let f_b = fiber_force(&with);
        assert!(raw.norm() > 1.0, "the law carries {raw:?} N");
        assert!(
            (f_b - raw * chi).norm() <= 1e-12 * raw.norm(),
            "force {f_b:?} vs χ {chi} × law {raw:?}"
        );
        // The fibers' part of the tangent and the total tangent at the trial.
        let t_with = tangents(&with, true)[FACET].stress_per_strain;
        let t_bare = tangents(&bare, false)[FACET].stress_per_strain;
        let t_without = tangents(&with, false)[FACET].stress_per_strain;
        assert_eq!(t_bare, t_without, "the matrix tangent ignores the fibers");
        // Unloaded matrix: σ = 0 and D = 0 (the effective stress of the incremental rule is
        // clipped at 0); loaded: D ≠ 0, so the coupling G (I − E⁻¹ D) is exercised.
        if loaded {
            assert!(t_bare.norm() > 0.1 * with.params.e0, "D = {t_bare}");
        } else {
            assert_eq!(t_bare, Matrix3::zeros(), "D = {t_bare}");
        }
        let fiber_part = t_with - t_bare;
        let slope = raw * (dchi / area);
        let (_, a) = with
            .fibers()
            .expect("fibers")
            .trial_stiffness(&with.params, FACET);
        assert!(
            (Vector3::new(a.n, a.m, a.l) - raw * dchi).norm() <= 1e-9 * (raw * dchi).norm(),
            "a = {a:?} vs χ' × law {:?}",
            raw * dchi
        );
        // Central differences of the model, column by column.
        let h = 1e-4 * ea;
        let mut fd_fiber = Matrix3::zeros();
        let mut fd_total = Matrix3::zeros();
        for k in 0..3 {
            let mut side = [Vector3::zeros(); 2];
            let mut side_total = [Vector3::zeros(); 2];
            for (s, sign) in [1.0, -1.0].into_iter().enumerate() {
                let mut e = e_b;
                e[k] += sign * h;
                let u = strained(&with, e);
                forces(&mut with, &u);
                let ms = with.states.trial[FACET].stress;
                side[s] = fiber_force(&with) / area;
                side_total[s] = Vector3::new(ms.n, ms.m, ms.l) + side[s];
            }
            fd_fiber.set_column(k, &((side[0] - side[1]) / (2.0 * h)));
            fd_total.set_column(k, &((side_total[0] - side_total[1]) / (2.0 * h)));
        }
        let col_err = |t: &Matrix3<f64>, fd: &Matrix3<f64>| {
            (0..3)
                .map(|k| (t.column(k) - fd.column(k)).norm() / fd.column(k).norm())
                .fold(0.0, f64::max)
        };
        let err_fiber = col_err(&fiber_part, &fd_fiber);
        let err_total = col_err(&t_with, &fd_total);
        // Without the slope term the ε_N column would be off by |slope| / |column|.
        let slope_share = slope.norm() / fd_fiber.column(0).norm();
        eprintln!(
            "angle {angle} deg, ε_N = {tau} ε_a (χ {chi:.4}): fiber part of the tangent vs \
             finite differences {err_fiber:.3e}, total {err_total:.3e}; slope term χ' ΣP_f/A \
             = {:.4e} MPa, {slope_share:.3} of the ε_N column",
            slope.norm()
        );
        assert!(err_fiber < 1e-4, "fiber part: {err_fiber:e}");
        assert!(err_total < 1e-4, "total: {err_total:e}");
        assert!(
            slope_share > 100.0 * err_fiber,
            "the slope term ({slope_share}) must matter"
        );
    }
}

/// The bridging force is continuous across facet closure (module doc "Activation window";
/// the paper's rule switched a loaded fiber off at once at ε_N < 0, a jump that made Newton
/// cycle): a crack opened in tension and shear, committed, then sheared further at
/// ε_N = ±s for s = 10^-k σ_t/E0, k = 1..4. The bridging part of the nodal loads (model with
/// fiber minus model without, forces and moments) is exactly zero at −s (and so is the
/// fibers' part of the tangent), and at +s it is at most the smooth step's 3 (s/ε_a)² times
/// the loads of the law's force (reference: `update_crossing` at the same opening, which
/// stays above 1 N: what the old rule transmitted at once) — so the jump shrinks
/// quadratically with the gap. Measured at k = 4: 2.2e-5 (fiber at 0°, shear 3 µm, law force
/// 77 N) and 7.5e-7 (20°, 1 µm, 4.8 N).
#[test]
fn fiber_activation_is_continuous_across_closure() {
    for (angle, shear) in [(0.0, 0.003), (20.0, 0.001)] {
        let (mut with, mut bare) = cracked_models(angle);
        let lf = with.facets.geometry[FACET].length;
        let ea = window(&with.params);
        let bridging = |with: &mut Model, bare: &mut Model, eps_n: f64| {
            let u = strained(with, [eps_n, shear / lf, 1.2 * shear / lf]);
            let fw = flat(&forces(with, &u));
            let fb = flat(&forces(bare, &u));
            let d: Vec<f64> = fw.iter().zip(&fb).map(|(a, b)| a - b).collect();
            d
        };
        let g = with.facets.geometry[FACET];
        // Loads of a force F at the centroid (±F, ±(x_C − x_K) × F on the two nodes):
        // |loads| <= |F| sqrt(2 + |x_C − x_I|² + |x_C − x_J|²).
        let lever =
            (2.0 + (g.centroid - g.x_i).norm_squared() + (g.centroid - g.x_j).norm_squared())
                .sqrt();
        let mut last = f64::INFINITY;
        for k in 1..=4 {
            let s = ea * 10f64.powi(-k);
            let below = bridging(&mut with, &mut bare, -s);
            assert!(
                below.iter().all(|&x| x == 0.0),
                "s {s:e}: fibers act on a closed facet"
            );
            assert_eq!(
                tangents(&with, true)[FACET],
                tangents(&with, false)[FACET],
                "s {s:e}: a fiber stiffness on a closed facet"
            );
            let above = bridging(&mut with, &mut bare, s);
            let raw = raw_law_force(&with).norm();
            assert!(
                with.fibers().expect("fibers").trial_responses()[0].is_active(),
                "the crossing bridges the open crack"
            );
            assert!(raw > 1.0, "s {s:e}: the law carries only {raw} N");
            let jump = norm(&above);
            let t = s / ea;
            let bound = 3.0 * t * t * raw * lever;
            eprintln!(
                "angle {angle} deg, shear {shear} mm, ε_N = ±{s:.3e}: bridging load jump \
                 {jump:.3e} (law force {raw:.3} N, bound {bound:.3e})"
            );
            assert!(jump > 0.0, "the fiber bridges at ε_N = +s");
            assert!(jump <= bound * (1.0 + 1e-9), "jump {jump:e} > {bound:e}");
            assert!(
                jump < last / 50.0,
                "jump {jump:e} does not shrink (previous {last:e})"
            );
            last = jump;
        }
    }
}

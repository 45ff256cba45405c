//! Robustness of the crossing-fiber update for every opening direction (formulation.md §4.4;
//! `fiber::crossing` module doc, "Opening against the fiber"; docs/design/fiber-law-robustness.md).
//!
//! * the reproducer of the assembly engineer (`crossing_law_converges_for_an_opening_against_the_fiber`,
//!   exact inputs of `crates/ldpmf-assembly/tests/model_fibers.rs`);
//! * a seeded scan of 20 000 fresh crossings (the scan that found the failure) and 20 000
//!   crossings with a random history, every one checked against the equations it solves;
//! * continuity across w·n_f = 0;
//! * proptest: random geometry (theta in [0, 90 deg), L_s <= L_l), random history from a path,
//!   any opening with w·n >= 0 up to |w| = L_f: Ok, finite, P_f >= 0, the equations hold,
//!   the force is continuous in w away from the documented drops, and a retraced loop does
//!   not create energy.

use ldpmf_constitutive::fiber::{
    BondStiffness, CrossingGeometry, CrossingRegime, CrossingState, CrossingUpdate, FiberLaw,
    FiberParams, FiberSection, SideLaw, SideState, update_crossing,
};
use ldpmf_constitutive::frame::FacetVector;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// SF (paper Tables 1/4) with the scenario's thin fiber: d_f = 0.5 mm, L_f = 30 mm, as in
/// the assembly reproducer.
fn sf_thin() -> FiberLaw {
    sf_thin_with(BondStiffness::Elastic)
}

/// [`sf_thin`] with the given bond before debonding.
fn sf_thin_with(bond: BondStiffness) -> FiberLaw {
    let mut p = FiberParams::from_ron_str(include_str!("../../../data/fibers/sf.ron"), "sf.ron")
        .expect("data/fibers/sf.ron");
    p.section = FiberSection::Diameter(0.5);
    p.length_mm = 30.0;
    p.bond_stiffness = bond;
    FiberLaw::new(&p, None).expect("SF law")
}

fn file_law(name: &str) -> FiberLaw {
    let text = match name {
        "sf" => include_str!("../../../data/fibers/sf.ron"),
        _ => include_str!("../../../data/fibers/ms2.ron"),
    };
    FiberLaw::new(
        &FiberParams::from_ron_str(text, name).expect("fiber file"),
        None,
    )
    .expect("law")
}

/// kappa = sin(theta/2) / (k_sp sigma_t d_f cos^2(theta/2)) (mm/N), Eq. 19.
fn kappa(law: &FiberLaw, g: &CrossingGeometry) -> f64 {
    let th = g.inclination_rad();
    (th / 2.0).sin() / (law.spalling_strength_mpa * law.diameter_mm * (th / 2.0).cos().powi(2))
}

/// Largest residuals seen by [`check_equations`] (relative).
#[derive(Debug, Default, Clone, Copy)]
struct Residuals {
    compatibility: f64,
    spalling: f64,
    equilibrium: f64,
}

/// Checks one update against the equations of §4.4 and the documented limits. Returns the
/// relative residuals.
fn check_equations(
    law: &FiberLaw,
    g: &CrossingGeometry,
    w: FacetVector,
    committed: &CrossingState,
    u: &CrossingUpdate,
) -> Result<Residuals, String> {
    let mut r = Residuals::default();
    if !(u.force.is_finite()
        && u.bridging_force_n.is_finite()
        && u.embedded_force_n.is_finite()
        && u.spalling_mm.is_finite()
        && u.slip_short_mm.is_finite()
        && u.slip_long_mm.is_finite())
    {
        return Err(format!("non-finite result {u:?}"));
    }
    if u.bridging_force_n < 0.0 || u.embedded_force_n < 0.0 {
        return Err(format!("negative force {u:?}"));
    }
    if u.force.n < -1e-12 * u.bridging_force_n {
        return Err(format!("bridging force points into the crack {u:?}"));
    }
    if u.spalling_mm < committed.spalling_mm {
        return Err(format!(
            "spalling healed {} -> {}",
            committed.spalling_mm, u.spalling_mm
        ));
    }
    let nf = g.direction();
    let wn = w.dot(nf);
    match u.regime {
        CrossingRegime::Slack => {
            let s0 = w.dot(w) / (-4.0 * wn);
            if !(wn < 0.0 && committed.spalling_mm >= s0 && u.force == FacetVector::ZERO) {
                return Err(format!("slack without s_f,old >= s_0 = {s0}: {u:?}"));
            }
            return Ok(r);
        }
        CrossingRegime::Inactive | CrossingRegime::Ruptured | CrossingRegime::PulledOut => {
            if u.force != FacetVector::ZERO {
                return Err(format!("dead or inactive fiber with a force {u:?}"));
            }
            return Ok(r);
        }
        _ => {}
    }
    // Snubbing, Eq. 20.
    let snub = (law.k_sn * u.deflection_angle_rad).exp() * u.embedded_force_n;
    if (u.bridging_force_n - snub).abs() > 1e-12 * (1.0 + snub) {
        return Err(format!("snubbing P_f {} vs {snub}", u.bridging_force_n));
    }
    // Compatibility |w'| = 2 s_f + v_s + v_l (w' = w + 2 s_f n_f).
    let wp = w + nf * (2.0 * u.spalling_mm);
    let len = wp.norm();
    let c = 2.0 * u.spalling_mm + u.slip_short_mm + u.slip_long_mm;
    r.compatibility = (len - c).abs() / len;
    if r.compatibility > 1e-12 {
        return Err(format!("compatibility |w'| {len} vs {c}: {u:?}"));
    }
    // Direction of the force along w'.
    if u.bridging_force_n > 0.0 {
        let d = u.force * (1.0 / u.bridging_force_n) - wp * (1.0 / len);
        if d.norm() > 1e-12 {
            return Err(format!("force not along w': {u:?}"));
        }
    }
    // Two-way equilibrium P_s(v_s) = P_l(v_l) = P (sides that slipped; a side with zero
    // slip is rigidly bonded or on its secant at zero and carries P without a slip test).
    let sides = [
        SideLaw::new(law, g.l_short_mm()),
        SideLaw::new(law, g.l_long_mm()),
    ];
    for (side, st, v) in [
        (&sides[0], &u.state.short, u.slip_short_mm),
        (&sides[1], &u.state.long, u.slip_long_mm),
    ] {
        if v > 0.0 && u.regime != CrossingRegime::RigidBond {
            let p = side.force(st, v);
            let e = (p - u.embedded_force_n).abs() / (1.0 + u.embedded_force_n);
            r.equilibrium = r.equilibrium.max(e);
            if e > 1e-9 {
                return Err(format!(
                    "equilibrium P_side {p} vs P {}: {u:?}",
                    u.embedded_force_n
                ));
            }
        }
    }
    // Spalling, Eq. 19: s_f = max(s_f,old, kappa P_fN).
    let demand = kappa(law, g) * (u.bridging_force_n * wp.n / len).max(0.0);
    let s = u.spalling_mm;
    let scale = w.norm() + s;
    if s > committed.spalling_mm {
        r.spalling = (s - demand).abs() / scale;
    } else {
        r.spalling = (demand - s).max(0.0) / scale;
    }
    // The root is located to a few ulp of s; where P_f is very sensitive to s (a stiff
    // secant at a tiny slip) that leaves a relative residual of order 1e-8 in Eq. 19.
    if r.spalling > 1e-6 {
        return Err(format!(
            "spalling s_f {s} vs Eq. 19 demand {demand} (s_old {}): {u:?}",
            committed.spalling_mm
        ));
    }
    if u.regime == CrossingRegime::RigidBond {
        if u.slip_short_mm != 0.0 || u.slip_long_mm != 0.0 {
            return Err(format!("rigid bond with slip {u:?}"));
        }
        if u.embedded_force_n > law.initiation_force_n * (1.0 + 1e-12) {
            return Err(format!(
                "rigid bond above P_c = {}: {u:?}",
                law.initiation_force_n
            ));
        }
    }
    Ok(r)
}

#[test]
fn crossing_law_converges_for_an_opening_against_the_fiber() {
    // Exact inputs of the ignored reproducer in crates/ldpmf-assembly/tests/model_fibers.rs.
    // Rigid bond (Eq. 17 as written), where limit 2 of the module doc applies.
    let law = sf_thin_with(BondStiffness::Rigid);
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
    let st = CrossingState::default();
    let u = update_crossing(&law, &g, w, 5.829397535567332e-5, &st).expect("converges");
    check_equations(&law, &g, w, &st, &u).unwrap();
    // Limit 2 of the module doc: the spalled length is s_0 = |w|^2/(4|w·n_f|), the fiber
    // spans w' without slip and carries the force that makes Eq. 19 exact.
    let s0 = w.dot(w) / (-4.0 * w.dot(g.direction()));
    assert_eq!(u.regime, CrossingRegime::RigidBond);
    assert!(
        (u.spalling_mm - s0).abs() <= 1e-15 * s0,
        "{} vs {s0}",
        u.spalling_mm
    );
    let wp = w + g.direction() * (2.0 * u.spalling_mm);
    assert!((wp.norm() - 2.0 * s0).abs() <= 1e-12 * s0);
    let demand = kappa(&law, &g) * u.force.n;
    assert!((demand - s0).abs() <= 1e-12 * s0, "Eq. 19 {demand} vs {s0}");
    assert!(u.embedded_force_n > 0.0 && u.embedded_force_n < law.initiation_force_n);
    // Elastic bond (default): an ordinary root with slip, every equation holds.
    let law = sf_thin();
    let u = update_crossing(&law, &g, w, 5.829397535567332e-5, &st).expect("converges");
    check_equations(&law, &g, w, &st, &u).unwrap();
    assert_eq!(u.regime, CrossingRegime::Embedded);
    assert!(u.slip_short_mm > 0.0 && u.slip_long_mm > 0.0);
    assert!(u.spalling_mm < s0);
}

/// The scan that found the failure (docs/design/fibers-in-model.md): fresh state, SF with
/// d_f 0.5 mm, theta up to 87 deg, L_s 0.5–15 mm, random opening with w_N > 0,
/// |w| 1e-7…1e-2 mm. Every case must return Ok and satisfy the equations.
#[test]
fn scan_fresh_crossings_every_opening_direction() {
    let law = sf_thin();
    let mut rng = ChaCha8Rng::seed_from_u64(20_000);
    let mut worst = Residuals::default();
    let (mut against, mut rigid) = (0, 0);
    for _ in 0..20_000 {
        let th = rng.random_range(0.0..87f64).to_radians();
        let ph = rng.random_range(0.0..std::f64::consts::TAU);
        let d = FacetVector::new(th.cos(), th.sin() * ph.cos(), th.sin() * ph.sin());
        let ls = rng.random_range(0.5..15.0);
        let g = CrossingGeometry::new(d, ls, 30.0 - ls).unwrap();
        let mag = 10f64.powf(rng.random_range(-7.0..-2.0));
        let a = rng.random_range(0.0..1.0f64).acos();
        let b = rng.random_range(0.0..std::f64::consts::TAU);
        let w = FacetVector::new(a.cos(), a.sin() * b.cos(), a.sin() * b.sin()) * mag;
        let st = CrossingState::default();
        let u = update_crossing(&law, &g, w, 1e-4, &st)
            .unwrap_or_else(|e| panic!("w {w:?} dir {d:?} L_s {ls}: {e}"));
        let r = check_equations(&law, &g, w, &st, &u)
            .unwrap_or_else(|e| panic!("w {w:?} dir {d:?} L_s {ls}: {e}"));
        worst.compatibility = worst.compatibility.max(r.compatibility);
        worst.spalling = worst.spalling.max(r.spalling);
        worst.equilibrium = worst.equilibrium.max(r.equilibrium);
        against += usize::from(w.dot(d) <= 0.0);
        rigid += usize::from(u.regime == CrossingRegime::RigidBond);
    }
    println!("against the fiber {against}, rigid bond {rigid}, worst residuals {worst:?}");
    assert!(against > 4000);
}

/// Random history (1–5 random openings of any direction with w_N >= 0, |w| up to L_f/2),
/// then a random opening; SF and MS2 of the paper and the thin SF. All Ok, equations hold.
#[test]
fn scan_crossings_with_history_every_opening_direction() {
    let laws = [
        (file_law("sf"), 50.0),
        (file_law("ms2"), 40.0),
        (sf_thin(), 30.0),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(4242);
    let mut worst = Residuals::default();
    let mut regimes = [0usize; 8];
    for i in 0..20_000 {
        let (law, lf) = &laws[i % 3];
        let th = rng.random_range(0.0..89.9f64).to_radians();
        let ph = rng.random_range(0.0..std::f64::consts::TAU);
        let d = FacetVector::new(th.cos(), th.sin() * ph.cos(), th.sin() * ph.sin());
        let ls = rng.random_range(0.01..0.5) * lf;
        let g = CrossingGeometry::new(d, ls, lf - ls).unwrap();
        let opening = |rng: &mut ChaCha8Rng| {
            let mag = 10f64.powf(rng.random_range(-7.0..(0.5 * lf).log10()));
            let a = rng.random_range(0.0..1.0f64).acos();
            let b = rng.random_range(0.0..std::f64::consts::TAU);
            FacetVector::new(a.cos(), a.sin() * b.cos(), a.sin() * b.sin()) * mag
        };
        let mut st = CrossingState::default();
        for _ in 0..rng.random_range(1..=5) {
            let w = opening(&mut rng);
            let u = update_crossing(law, &g, w, 1.0, &st).expect("history update");
            check_equations(law, &g, w, &st, &u)
                .unwrap_or_else(|e| panic!("history: w {w:?} dir {d:?} L_s {ls}: {e}"));
            st = u.state;
        }
        let w = opening(&mut rng);
        let u = update_crossing(law, &g, w, 1.0, &st)
            .unwrap_or_else(|e| panic!("w {w:?} dir {d:?} L_s {ls} state {st:?}: {e}"));
        let r = check_equations(law, &g, w, &st, &u)
            .unwrap_or_else(|e| panic!("w {w:?} dir {d:?} L_s {ls} state {st:?}: {e}"));
        worst.compatibility = worst.compatibility.max(r.compatibility);
        worst.spalling = worst.spalling.max(r.spalling);
        worst.equilibrium = worst.equilibrium.max(r.equilibrium);
        regimes[u.regime as usize] += 1;
    }
    println!("regimes {regimes:?}, worst residuals {worst:?}");
}

/// The force is continuous when the opening turns through w·n_f = 0 (fresh and with a
/// history): the change over an angle eps shrinks with eps.
#[test]
fn force_continuous_across_opening_perpendicular_to_fiber() {
    let law = sf_thin();
    for deg in [15.0f64, 45.0, 70.0, 85.0] {
        let t = deg.to_radians();
        let nf = FacetVector::new(t.cos(), t.sin(), 0.0);
        let g = CrossingGeometry::new(nf, 6.0, 24.0).unwrap();
        // Openings w(alpha) = r (cos alpha, -sin alpha, 0): w_N = r cos alpha >= 0 and
        // w·n_f = r cos(alpha + t), zero at alpha_0 = 90 deg - t.
        let a0 = std::f64::consts::FRAC_PI_2 - t;
        for r in [1e-4, 1e-2, 0.3] {
            for history in [false, true] {
                let st = if history {
                    update_crossing(
                        &law,
                        &g,
                        FacetVector::new(0.5 * r, 0.1 * r, 0.0),
                        1.0,
                        &CrossingState::default(),
                    )
                    .unwrap()
                    .state
                } else {
                    CrossingState::default()
                };
                let at = |a: f64| {
                    let w = FacetVector::new(a.cos(), -a.sin(), 0.0) * r;
                    update_crossing(&law, &g, w, 1.0, &st).unwrap()
                };
                let mid = at(a0);
                let mut prev = f64::INFINITY;
                for eps in [1e-4, 1e-6, 1e-8] {
                    let (lo, hi) = (at(a0 - eps), at(a0 + eps));
                    assert!((a0 - eps).cos() * t.cos() - (a0 - eps).sin() * t.sin() > 0.0);
                    let jump = (hi.force - lo.force).norm();
                    let tol = 1e-9 * (1.0 + mid.bridging_force_n);
                    assert!(
                        jump <= tol || jump <= 0.2 * prev,
                        "{deg} deg r {r} history {history}: jump {jump} N at eps {eps} (previous {prev}); {lo:?} {hi:?}"
                    );
                    prev = jump.max(tol);
                }
            }
        }
    }
}

/// Rigid bond at s_0 joins the ordinary solution continuously: along a ray with
/// w·n_f < 0, the force grows linearly from 0 (P = s_0/(kappa exp(k_sn phi') n'_f·n),
/// s_0 proportional to |w|), then leaves the rigid bond at P = P_c without a jump.
#[test]
fn rigid_bond_limit_is_continuous_along_a_ray() {
    let law = sf_thin_with(BondStiffness::Rigid);
    let t = 60f64.to_radians();
    let g = CrossingGeometry::new(FacetVector::new(t.cos(), t.sin(), 0.0), 4.0, 26.0).unwrap();
    let dir = FacetVector::new(0.4, -0.9, 0.2) * (1.0 / (0.16f64 + 0.81 + 0.04).sqrt());
    assert!(dir.dot(g.direction()) < 0.0);
    let n = 4000;
    let w_end = 3.0;
    let mut prev: Option<CrossingUpdate> = None;
    let mut left_rigid = None;
    for i in 1..=n {
        let w = dir * (w_end * i as f64 / n as f64);
        let u = update_crossing(&law, &g, w, 1.0, &CrossingState::default()).unwrap();
        check_equations(&law, &g, w, &CrossingState::default(), &u).unwrap();
        if let Some(p) = prev {
            if p.regime == CrossingRegime::RigidBond && u.regime != CrossingRegime::RigidBond {
                left_rigid = Some((p.embedded_force_n, u.embedded_force_n, u.regime));
            }
            if p.regime == u.regime {
                let jump = (u.bridging_force_n - p.bridging_force_n).abs();
                assert!(
                    jump <= 0.01 * law.initiation_force_n,
                    "jump {jump} N at step {i}: {p:?} {u:?}"
                );
            }
        } else {
            assert_eq!(u.regime, CrossingRegime::RigidBond);
        }
        prev = Some(u);
    }
    let (before, after, regime) = left_rigid.expect("leaves the rigid bond on the ray");
    assert_eq!(regime, CrossingRegime::Embedded);
    let pc = law.initiation_force_n;
    assert!(
        (before - pc).abs() <= 0.01 * pc && (after - pc).abs() <= 0.01 * pc,
        "P {before} -> {after} vs P_c {pc}"
    );
}

/// Elastic bond (docs/design/fiber-law-robustness.md "Elastic bond"): along rays from
/// w = 0 (along the fiber, normal, and against the fiber) the force starts at 0, grows
/// continuously: before the first full debonding no step dw changes the bridging force by
/// more than e^{k_sn pi} k_t,max dw (k_t,max the stiffer side's linear stiffness, >= its
/// bar stiffness E_f A_f / L_e; two sides in series are softer, and spalling only adds
/// compliance).
#[test]
fn elastic_bond_force_continuous_from_zero_opening() {
    for (law, lf) in [
        (file_law("sf"), 50.0),
        (file_law("ms2"), 40.0),
        (sf_thin(), 30.0),
    ] {
        for (deg, ls_frac) in [(0.0, 0.5), (0.0, 0.1), (32.5, 0.43), (60.0, 0.2)] {
            let t = f64::to_radians(deg);
            let ls = ls_frac * lf;
            let g = CrossingGeometry::new(FacetVector::new(t.cos(), t.sin(), 0.0), ls, lf - ls)
                .unwrap();
            let sides = [SideLaw::new(&law, ls), SideLaw::new(&law, lf - ls)];
            let k_max = sides
                .iter()
                .map(|s| s.elastic_branch().expect("elastic branch").1)
                .fold(0.0, f64::max);
            let snub = (law.k_sn * std::f64::consts::PI).exp();
            for dir in [
                FacetVector::new(1.0, 0.0, 0.0),
                g.direction(),
                FacetVector::new(0.3, -0.95, 0.0) * (1.0 / (0.09f64 + 0.9025).sqrt()),
            ] {
                // Force -> 0 as w -> 0 (linear in |w| on the elastic branch).
                let f = |w: f64| {
                    update_crossing(&law, &g, dir * w, 1.0, &CrossingState::default())
                        .unwrap()
                        .bridging_force_n
                };
                let (f1, f2) = (f(1e-9), f(1e-12));
                assert!(f1 <= snub * k_max * 1e-9, "{deg} deg: P_f(1e-9 mm) = {f1}");
                assert!(
                    f2 <= 2e-3 * f1 + 1e-15,
                    "{deg} deg: P_f(1e-12) {f2} vs P_f(1e-9) {f1}"
                );
                // Monotone path 0 -> 0.02 mm (the bond branch and the start of debonding):
                // no jump larger than snub k_max dw.
                let n = 2000;
                let dw = 0.02 / n as f64;
                let mut st = CrossingState::default();
                let mut prev = 0.0;
                for i in 1..=n {
                    let w = dir * (dw * i as f64);
                    let u = update_crossing(&law, &g, w, 1.0, &st).unwrap();
                    check_equations(&law, &g, w, &st, &u).unwrap();
                    assert!(
                        !matches!(u.regime, CrossingRegime::RigidBond),
                        "elastic bond reported a rigid bond: {u:?}"
                    );
                    let localized = matches!(
                        u.regime,
                        CrossingRegime::ShortSidePullout
                            | CrossingRegime::LongSidePullout
                            | CrossingRegime::Ruptured
                            | CrossingRegime::PulledOut
                    );
                    if localized {
                        break; // documented drop at full debonding (very short sides)
                    }
                    let jump = (u.bridging_force_n - prev).abs();
                    assert!(
                        jump <= snub * k_max * dw * (1.0 + 1e-9),
                        "{deg} deg L_s {ls}: jump {jump} N > k dw = {} N at w {}",
                        snub * k_max * dw,
                        dw * i as f64
                    );
                    prev = u.bridging_force_n;
                    st = u.state;
                }
            }
        }
    }
}

/// Elastic bond, single side: continuous at 0 and at the tangent point v_t (C^1), the
/// initiation slip is the G_d term of Eq. 16, v_d and the peak are those of Eqs. 16–17,
/// and P/v never increases below v_d (so the secant rule creates no energy).
#[test]
fn elastic_bond_side_envelope() {
    for (law, lf) in [
        (file_law("sf"), 50.0),
        (file_law("ms2"), 40.0),
        (sf_thin(), 30.0),
    ] {
        for frac in [0.01, 0.1, 0.3, 0.5] {
            let le = frac * lf;
            let s = SideLaw::new(&law, le);
            let (v_t, k_t) = s.elastic_branch().expect("elastic branch");
            // Rigid counterpart: identical v_d, P_0 + P_c and pullout branch.
            let mut p = FiberParams::from_ron_str(
                if lf == 40.0 {
                    include_str!("../../../data/fibers/ms2.ron")
                } else {
                    include_str!("../../../data/fibers/sf.ron")
                },
                "fiber",
            )
            .unwrap();
            if lf == 30.0 {
                p.section = FiberSection::Diameter(0.5);
                p.length_mm = 30.0;
            }
            p.bond_stiffness = BondStiffness::Rigid;
            let r = SideLaw::new(&FiberLaw::new(&p, None).unwrap(), le);
            assert_eq!(s.debond_slip_mm, r.debond_slip_mm);
            assert_eq!(s.peak_force_n(), r.peak_force_n());
            let vd = s.debond_slip_mm;
            let pd = s.envelope(vd * (1.0 - 1e-12));
            assert!((pd - s.peak_force_n()).abs() <= 1e-6 * pd, "{pd} vs peak");
            for x in [1.0, 1.1, 1.5] {
                assert_eq!(s.envelope(x * vd), r.envelope(x * vd));
            }
            // Linear from 0, continuous at v_t, slope continuous at v_t.
            assert_eq!(s.envelope(0.0), 0.0);
            assert!((s.envelope(0.5 * v_t) - 0.5 * k_t * v_t).abs() <= 1e-12 * k_t * v_t);
            let e = 1e-7 * v_t;
            let (a, b) = (s.envelope(v_t - e), s.envelope(v_t + e));
            assert!(
                (b - a) <= 2.0 * k_t * e * (1.0 + 1e-3),
                "kink at v_t: {a} {b}"
            );
            // Stiffness of the linear branch >= the bar E_f A_f / L_e.
            assert!(k_t >= law.elastic_modulus_mpa * law.area_mm2 / le * (1.0 - 1e-12));
            // P/v non-increasing on (0, v_d): star-shaped envelope.
            let mut q_prev = f64::INFINITY;
            for i in 1..=1000 {
                let v = vd * i as f64 / 1000.0 * (1.0 - 1e-12);
                let q = s.envelope(v) / v;
                assert!(
                    q <= q_prev * (1.0 + 1e-12),
                    "P/v rises at v {v}: {q} > {q_prev}"
                );
                q_prev = q;
            }
            let st = SideState {
                max_slip_mm: 0.5 * (v_t + vd),
            };
            assert!(s.dissipated_energy(&st) >= 0.0);
        }
    }
}

// ---------------------------------------------------------------------------------------
// proptest

fn params() -> impl Strategy<Value = FiberParams> {
    (
        (
            5000.0..250000.0f64,
            0.3..1.2f64,
            20.0..60.0f64,
            0.5..10.0f64,
        ),
        (0.0..0.02f64, 0.0..1.0f64, 0.0..0.5f64, 20.0..300.0f64),
        prop_oneof![Just(1e6), 300.0..2000.0f64],
        any::<bool>(),
    )
        .prop_map(
            |((e, d, lf, tau), (g, ksn, krup, ksp), strength, rigid)| FiberParams {
                name: "prop".into(),
                elastic_modulus_mpa: e,
                section: FiberSection::Diameter(d),
                length_mm: lf,
                tensile_strength_mpa: strength,
                bond_friction_mpa: tau,
                debond_energy_n_per_mm: g,
                slip_hardening: 0.0,
                k_sp: 6.2,
                k_sp_sigma_t_mpa: Some(ksp),
                k_sn: ksn,
                k_rup: krup,
                bond_stiffness: if rigid {
                    BondStiffness::Rigid
                } else {
                    BondStiffness::Elastic
                },
            },
        )
}

/// Unit direction from (u in [0, 1), phi): theta = 90 deg u (so theta in [0, 90 deg)).
fn fiber_direction(u: f64, phi: f64) -> FacetVector {
    let th = std::f64::consts::FRAC_PI_2 * u;
    FacetVector::new(th.cos(), th.sin() * phi.cos(), th.sin() * phi.sin())
}

/// Opening with w·n >= 0: cos of its angle to n in [0, 1], azimuth, |w| = L_f x 10^(-e).
fn opening_from(cn: f64, az: f64, exponent: f64, lf: f64) -> FacetVector {
    let sn = (1.0 - cn * cn).max(0.0).sqrt();
    FacetVector::new(cn, sn * az.cos(), sn * az.sin()) * (lf * 10f64.powf(-exponent))
}

type OpeningDraw = (f64, f64, f64);

fn opening_draw() -> impl Strategy<Value = OpeningDraw> {
    (0.0..=1.0f64, 0.0..std::f64::consts::TAU, 0.0..6.0f64)
}

#[derive(Debug, Clone)]
struct Setup {
    params: FiberParams,
    direction: (f64, f64),
    short_fraction: f64,
    history: Vec<OpeningDraw>,
}

fn setup() -> impl Strategy<Value = Setup> {
    (
        params(),
        (0.0..1.0f64, 0.0..std::f64::consts::TAU),
        0.01..=0.5f64,
        prop::collection::vec(opening_draw(), 0..6),
    )
        .prop_map(|(params, direction, short_fraction, history)| Setup {
            params,
            direction,
            short_fraction,
            history,
        })
}

struct Built {
    law: FiberLaw,
    geometry: CrossingGeometry,
    state: CrossingState,
}

fn build(s: &Setup) -> Result<Built, TestCaseError> {
    let law = FiberLaw::new(&s.params, None).unwrap();
    let lf = s.params.length_mm;
    let ls = s.short_fraction * lf;
    let geometry =
        CrossingGeometry::new(fiber_direction(s.direction.0, s.direction.1), ls, lf - ls).unwrap();
    let mut state = CrossingState::default();
    for &(cn, az, e) in &s.history {
        let w = opening_from(cn, az, e, lf);
        let u = update_crossing(&law, &geometry, w, 1.0, &state)
            .map_err(|e| TestCaseError::fail(format!("history update: {e}")))?;
        check_equations(&law, &geometry, w, &state, &u).map_err(TestCaseError::fail)?;
        state = u.state;
    }
    Ok(Built {
        law,
        geometry,
        state,
    })
}

proptest! {
    // 256 cases by default; PROPTEST_CASES overrides (runs with 20 000 are reported in
    // docs/design/fiber-law-robustness.md).
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256),
        .. ProptestConfig::default()
    })]

    #[test]
    fn update_is_ok_finite_nonnegative_for_every_opening(s in setup(), w in opening_draw()) {
        let b = build(&s)?;
        let w = opening_from(w.0, w.1, w.2, s.params.length_mm);
        let u = update_crossing(&b.law, &b.geometry, w, 1.0, &b.state);
        prop_assert!(u.is_ok(), "{:?}", u);
        let u = u.unwrap();
        check_equations(&b.law, &b.geometry, w, &b.state, &u).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn force_continuous_in_opening_away_from_documented_drops(
        s in setup(),
        w in opening_draw(),
        dir in (0.0..1.0f64, 0.0..std::f64::consts::TAU),
    ) {
        // F(w + delta e) - F(w) must shrink with delta unless the regime or the status
        // changes (activation, full debonding, rupture, pullout, slack <-> rigid bond).
        let b = build(&s)?;
        let w = opening_from(w.0, w.1, w.2, s.params.length_mm);
        let e = fiber_direction(dir.0, dir.1);
        let at = |x: FacetVector| update_crossing(&b.law, &b.geometry, x, 1.0, &b.state).unwrap();
        let u0 = at(w);
        let d1 = 1e-6 * w.norm();
        let (u1, u2) = (at(w + e * d1), at(w + e * (1e-3 * d1)));
        let same = |a: &CrossingUpdate, b: &CrossingUpdate| a.regime == b.regime && a.state.status == b.state.status;
        if same(&u0, &u1) && same(&u0, &u2) {
            let j1 = (u1.force - u0.force).norm();
            let j2 = (u2.force - u0.force).norm();
            // Roundoff: the update is accurate to ~1e-8 relative where a stiff secant makes
            // P_f sensitive to s_f at the ulp level.
            let noise = 1e-7 * (1.0 + u0.bridging_force_n);
            prop_assert!(j2 <= 0.2 * j1 + noise,
                "not continuous at w {:?}: |dF| {} over {} mm, {} over {} mm; {:?} {:?}", w, j1, d1, j2, 1e-3 * d1, u0, u2);
        }
    }

    #[test]
    fn swapping_short_and_long_changes_nothing_for_any_opening(s in setup(), w in opening_draw()) {
        // The two sides are treated alike (module doc): swapping L_s, L_l and their
        // histories gives the same force bit for bit, also against the fiber.
        let b = build(&s)?;
        let g = b.geometry;
        let sw = CrossingGeometry::new(g.direction(), g.l_long_mm(), g.l_short_mm()).unwrap();
        let st = CrossingState { short: b.state.long, long: b.state.short, ..b.state };
        let w = opening_from(w.0, w.1, w.2, s.params.length_mm);
        let x = update_crossing(&b.law, &g, w, 1.0, &b.state).unwrap();
        let y = update_crossing(&b.law, &sw, w, 1.0, &st).unwrap();
        prop_assert_eq!(x.force, y.force);
        prop_assert_eq!(x.slip_short_mm, y.slip_long_mm);
        prop_assert_eq!(x.spalling_mm, y.spalling_mm);
    }

    #[test]
    fn retraced_loop_creates_no_energy(
        s in setup(),
        w1 in opening_draw(),
        w2 in opening_draw(),
    ) {
        // 0 -> w1 -> w2 -> w1 -> 0 along straight segments, from a random history: the
        // work of the bridging force (trapezoid rule, 1000 sub-steps per segment) is not
        // negative: the fiber gives back at most what it was given.
        let b = build(&s)?;
        let (work, quadrature) = loop_work(&b, &s, &[w1, w2, w1]);
        prop_assert!(work >= -quadrature - 1e-12, "loop created energy: work {} N mm (quadrature bound {})", work, quadrature);
    }
}

/// Work (N mm) of the bridging force around the closed polygon 0 -> corners -> 0 from the
/// committed state of `b`, trapezoid rule with 1000 sub-steps per segment, and a bound of
/// the quadrature error: sum over the steps of |dF · dw| / 2, exact bound for a force that
/// varies monotonically along each step (jumps included).
fn loop_work(b: &Built, s: &Setup, corners: &[OpeningDraw]) -> (f64, f64) {
    let lf = s.params.length_mm;
    let mut pts = vec![FacetVector::ZERO];
    pts.extend(corners.iter().map(|c| opening_from(c.0, c.1, c.2, lf)));
    pts.push(FacetVector::ZERO);
    let mut st = b.state;
    let (mut work, mut bound) = (0.0, 0.0);
    let mut prev = (FacetVector::ZERO, FacetVector::ZERO);
    for k in 1..pts.len() {
        for i in 1..=1000 {
            let x = pts[k - 1] + (pts[k] - pts[k - 1]) * (i as f64 / 1000.0);
            let u = update_crossing(&b.law, &b.geometry, x, 1.0, &st).unwrap();
            let dw = x - prev.0;
            work += 0.5 * (u.force + prev.1).dot(dw);
            bound += 0.5 * (u.force - prev.1).norm() * dw.norm();
            prev = (x, u.force);
            st = u.state;
        }
    }
    (work, bound)
}

/// Exploration (not an acceptance test; run with `--ignored --nocapture`): closed loops that
/// are NOT retraced, 0 -> w1 -> w2 -> 0. Snubbing (Eq. 20) is a function of the current
/// geometry, so such a loop may return more work than it took (docs/design/fiber-law.md,
/// "Energy"); this counts how often and how much beyond the quadrature bound.
#[test]
#[ignore]
fn explore_non_retraced_loops() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = (setup(), opening_draw(), opening_draw());
    for k_sn in [None, Some(0.0)] {
        let (mut n, mut created, mut worst) = (0, 0, 0.0f64);
        for _ in 0..2000 {
            let (mut s, w1, w2) = strategy.new_tree(&mut runner).unwrap().current();
            if let Some(k) = k_sn {
                s.params.k_sn = k;
            }
            let Ok(b) = build(&s) else { continue };
            let (work, bound) = loop_work(&b, &s, &[w1, w2]);
            n += 1;
            if work < -bound - 1e-12 {
                created += 1;
                worst = worst.min(work + bound);
                let lf = s.params.length_mm;
                let nf = b.geometry.direction();
                let against = [w1, w2]
                    .iter()
                    .any(|c| opening_from(c.0, c.1, c.2, lf).dot(nf) < 0.0);
                println!(
                    "  work {work:.4} N mm (bound {bound:.2e}), a corner against the fiber: {against}"
                );
            }
        }
        println!(
            "non-retraced loops, k_sn {k_sn:?}: {created} of {n} create energy beyond the quadrature bound (worst {worst} N mm)"
        );
    }
}

//! Property tests of the crossing-fiber pullout law (formulation.md §4.3–4.4, issue #4):
//! positivity, zero at w = 0 and after pullout or rupture, continuity except the documented
//! drops, unload–reload back to the envelope, work = integral of P dw, symmetry in
//! L_s <-> L_l, snubbing growing with the angle, monotonicity in tau_0.

use ldpmf_constitutive::fiber::{
    BondStiffness, CrossingGeometry, CrossingRegime, CrossingState, CrossingStatus, CrossingUpdate,
    FiberLaw, FiberParams, FiberSection, SideLaw, update_crossing,
};
use ldpmf_constitutive::frame::FacetVector;
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    params: FiberParams,
    short_fraction: f64,
    angle_deg: f64,
    tangential: (f64, f64),
}

fn params() -> impl Strategy<Value = FiberParams> {
    (
        5000.0..250000.0f64,
        0.3..1.2f64,
        20.0..60.0f64,
        0.5..10.0f64,
        0.0..0.02f64,
        0.0..1.0f64,
        0.0..0.5f64,
        20.0..300.0f64,
        any::<bool>(),
    )
        .prop_map(|(e, d, lf, tau, g, ksn, krup, ksp, rigid)| FiberParams {
            name: "prop".into(),
            elastic_modulus_mpa: e,
            section: FiberSection::Diameter(d),
            length_mm: lf,
            // High strength by default; rupture has its own property.
            tensile_strength_mpa: 1e6,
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
        })
}

fn case() -> impl Strategy<Value = Case> {
    (
        params(),
        0.05..0.5f64,
        0.0..70.0f64,
        (-0.5..0.5f64, -0.5..0.5f64),
    )
        .prop_map(|(params, short_fraction, angle_deg, tangential)| Case {
            params,
            short_fraction,
            angle_deg,
            tangential,
        })
}

fn geometry(c: &Case) -> CrossingGeometry {
    let t = c.angle_deg.to_radians();
    let ls = c.short_fraction * c.params.length_mm;
    CrossingGeometry::new(
        FacetVector::new(t.cos(), t.sin(), 0.0),
        ls,
        c.params.length_mm - ls,
    )
    .unwrap()
}

fn law(p: &FiberParams) -> FiberLaw {
    FiberLaw::new(p, None).unwrap()
}

fn opening(c: &Case, w: f64) -> FacetVector {
    FacetVector::new(w, c.tangential.0 * w, c.tangential.1 * w)
}

/// Opening scale: twice the debonding slip of the long side.
fn w_scale(l: &FiberLaw, g: &CrossingGeometry) -> f64 {
    2.0 * SideLaw::new(l, g.l_long_mm()).debond_slip_mm
}

fn path(
    l: &FiberLaw,
    g: &CrossingGeometry,
    c: &Case,
    ws: impl IntoIterator<Item = f64>,
    start: CrossingState,
) -> Vec<(f64, CrossingUpdate)> {
    let mut st = start;
    let mut out = Vec::new();
    for w in ws {
        let u = update_crossing(l, g, opening(c, w), 1.0, &st).expect("crossing update");
        st = u.state;
        out.push((w, u));
    }
    out
}

fn ramp(w0: f64, w1: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..=n).map(move |i| {
        if i == n {
            w1
        } else {
            w0 + (w1 - w0) * i as f64 / n as f64
        }
    })
}

fn event(a: &CrossingUpdate, b: &CrossingUpdate) -> bool {
    let embedded =
        |r: CrossingRegime| matches!(r, CrossingRegime::Embedded | CrossingRegime::RigidBond);
    a.regime == CrossingRegime::Inactive
        || a.state.status != b.state.status
        || (embedded(a.regime) && !embedded(b.regime))
}

proptest! {
    // 48 cases by default; PROPTEST_CASES overrides.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(48),
        .. ProptestConfig::default()
    })]

    #[test]
    fn force_nonnegative_and_zero_at_zero_opening(c in case()) {
        let l = law(&c.params);
        let g = geometry(&c);
        let ws = w_scale(&l, &g);
        let p = path(&l, &g, &c, ramp(0.0, 3.0 * ws, 300).chain(ramp(3.0 * ws, 0.0, 100)), CrossingState::default());
        prop_assert_eq!(p[0].1.force, FacetVector::ZERO);
        for (w, u) in &p {
            prop_assert!(u.bridging_force_n >= 0.0 && u.embedded_force_n >= 0.0, "w {} P_f {}", w, u.bridging_force_n);
            prop_assert!(u.force.is_finite());
            prop_assert!(u.force.n >= -1e-12 * u.bridging_force_n, "bridging force points into the crack");
        }
        prop_assert_eq!(p.last().unwrap().1.force, FacetVector::ZERO);
    }

    #[test]
    fn zero_after_full_pullout_or_rupture(c in case(), strength in 200.0..3000.0f64) {
        let mut c = c;
        c.params.tensile_strength_mpa = strength;
        let l = law(&c.params);
        let g = geometry(&c);
        let w_end = 1.2 * c.params.length_mm;
        let p = path(&l, &g, &c, ramp(0.0, w_end, 800), CrossingState::default());
        let first_dead = p.iter().position(|(_, u)| u.state.status != CrossingStatus::Intact);
        prop_assert!(first_dead.is_some(), "neither pulled out nor ruptured up to w = {}", w_end);
        let k = first_dead.unwrap();
        let last_state = p.last().unwrap().1.state;
        for (_, u) in &p[k..] {
            prop_assert_eq!(u.force, FacetVector::ZERO);
        }
        // Reloading a dead fiber gives nothing.
        let again = path(&l, &g, &c, ramp(0.0, w_end, 50), last_state);
        prop_assert!(again.iter().all(|(_, u)| u.force == FacetVector::ZERO));
    }

    #[test]
    fn continuous_except_documented_drops(c in case()) {
        let l = law(&c.params);
        let g = geometry(&c);
        let ws = w_scale(&l, &g);
        let n = 300;
        let p = path(&l, &g, &c, ramp(0.0, 3.0 * ws, n), CrossingState::default());
        let peak = p.iter().map(|(_, u)| u.bridging_force_n).fold(0.0, f64::max);
        for i in 1..p.len() {
            let (a, b) = (&p[i - 1].1, &p[i].1);
            let jump = (b.bridging_force_n - a.bridging_force_n).abs();
            if jump <= 0.02 * peak || event(a, b) {
                continue;
            }
            // Refine the step from the committed state: a continuous curve shrinks its jumps.
            let sub = path(&l, &g, &c, ramp(p[i - 1].0, p[i].0, 64).skip(1), a.state);
            let mut prev = *a;
            let mut worst: f64 = 0.0;
            let mut had_event = false;
            for (_, u) in &sub {
                had_event |= event(&prev, u);
                worst = worst.max((u.bridging_force_n - prev.bridging_force_n).abs());
                prev = *u;
            }
            prop_assert!(had_event || worst <= 0.5 * jump, "undocumented jump {} N at w = {} (refined {})", jump, p[i].0, worst);
        }
    }

    #[test]
    fn unload_reload_returns_to_envelope(c in case(), k in 20usize..280, r in 0.0..0.95f64) {
        let l = law(&c.params);
        let g = geometry(&c);
        let ws = w_scale(&l, &g);
        let n = 300;
        let h = 3.0 * ws / n as f64;
        let mono = path(&l, &g, &c, (0..=n).map(|i| i as f64 * h), CrossingState::default());
        let st_k = mono[k].1.state;
        let w_k = k as f64 * h;
        let un = path(&l, &g, &c, ramp(w_k, r * w_k, 20).skip(1), st_k);
        // Unloading never exceeds the force at the start of unloading (secant).
        let start = mono[k].1.bridging_force_n;
        for (_, u) in &un {
            prop_assert!(u.bridging_force_n <= start * (1.0 + 1e-9) + 1e-9);
        }
        let back = path(&l, &g, &c, ramp(r * w_k, w_k, 20).skip(1).chain(((k + 1)..=n).map(|i| i as f64 * h)), un.last().unwrap().1.state);
        let tail = &back[20..];
        for (j, (_, u)) in tail.iter().enumerate() {
            let m = &mono[k + 1 + j].1;
            let tol = 1e-7 * (1.0 + m.bridging_force_n);
            prop_assert!((u.bridging_force_n - m.bridging_force_n).abs() <= tol,
                "w {}: reload {} vs envelope {}", m.slip_short_mm, u.bridging_force_n, m.bridging_force_n);
        }
    }

    #[test]
    fn single_side_work_equals_integral_of_force_over_slip(p in params(), le in 2.0..30.0f64, k in 30usize..380, r in 0.0..0.9f64) {
        // One side under slip control, load / partial unload / reload past the drop: the
        // trapezoid integral of P dv equals the side's energy (dissipated + stored).
        let l = law(&p);
        let s = SideLaw::new(&l, le);
        let n = 400;
        let h = 2.0 * s.debond_slip_mm / n as f64;
        let v_k = k as f64 * h;
        let vs: Vec<f64> = (0..=k).map(|i| i as f64 * h)
            .chain(ramp(v_k, r * v_k, 100).skip(1))
            .chain(ramp(r * v_k, 2.0 * s.debond_slip_mm, 400).skip(1))
            .collect();
        let mut st = ldpmf_constitutive::fiber::SideState::default();
        let mut work = 0.0;
        let mut prev = (0.0, 0.0);
        for &v in &vs {
            let f = s.force(&st, v);
            work += 0.5 * (f + prev.1) * (v - prev.0);
            prev = (v, f);
            st.max_slip_mm = st.max_slip_mm.max(v);
        }
        let energy = s.dissipated_energy(&st) + s.stored_energy(&st, prev.0);
        // Trapezoid: O(h^2) on smooth parts, <= P_peak h / 2 at the activation and debonding jumps.
        let tol = 1e-3 * energy + s.peak_force_n() * h;
        prop_assert!((work - energy).abs() <= tol, "work {} vs energy {} (tol {})", work, energy, tol);
        prop_assert!(s.dissipated_energy(&st) >= 0.0);
    }

    #[test]
    fn crossing_work_equals_integral_of_force_over_opening(p in params(), f in 0.05..0.5f64, k in 30usize..380, r in 0.0..0.9f64) {
        // Orthogonal fiber, normal opening: P_f = P and dw = dv_s + dv_l, so the work
        // integral of P dw equals the sum of the sides' energies (dissipated + stored),
        // plus, when G_d > 0, the energy released by the snap at full debonding of the
        // short side (the long side unloads elastically at fixed w; bounded below).
        let c = Case { params: p, short_fraction: f, angle_deg: 0.0, tangential: (0.0, 0.0) };
        let l = law(&c.params);
        let g = geometry(&c);
        let ws = w_scale(&l, &g);
        let n = 400;
        let h = 2.0 * ws / n as f64;
        let w_k = k as f64 * h;
        let ws_path: Vec<f64> = (0..=k).map(|i| i as f64 * h)
            .chain(ramp(w_k, r * w_k, 100).skip(1))
            .chain(ramp(r * w_k, 2.0 * ws, 400).skip(1))
            .collect();
        let res = path(&l, &g, &c, ws_path.iter().copied(), CrossingState::default());
        let mut work = 0.0;
        let mut peak: f64 = 0.0;
        for i in 1..res.len() {
            let dw = res[i].0 - res[i - 1].0;
            work += 0.5 * (res[i].1.bridging_force_n + res[i - 1].1.bridging_force_n) * dw;
            peak = peak.max(res[i].1.bridging_force_n);
        }
        let last = &res.last().unwrap().1;
        let sides = [SideLaw::new(&l, g.l_short_mm()), SideLaw::new(&l, g.l_long_mm())];
        let energy = sides[0].dissipated_energy(&last.state.short) + sides[0].stored_energy(&last.state.short, last.slip_short_mm)
            + sides[1].dissipated_energy(&last.state.long) + sides[1].stored_energy(&last.state.long, last.slip_long_mm);
        // Snap loss: the long side unloads on its secant from P_A = P_0 + P_c, the short
        // side's peak, at the slip v_snap where its own debonding branch carries P_A:
        // released - absorbed <= v_snap (P_c)^2 / (2 P_A). That slip is the long side's, not
        // v_d(L_s): with the elastic bond the debonding curve starts at v_c = P_c L_e/(E_f A_f),
        // which grows with L_e, and on its linear branch v = P_A / k_t. Found by bisection of
        // the long side's (increasing) debonding branch on [0, v_d(L_l)].
        let s0 = &sides[0];
        let p_a = s0.peak_force_n();
        let (mut lo, mut hi) = (0.0, sides[1].debond_slip_mm);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if sides[1].debonding_force(mid) < p_a { lo = mid } else { hi = mid }
        }
        let v_snap = hi;
        let snap = v_snap * s0.initiation_force_n.powi(2) / (2.0 * s0.peak_force_n());
        // Trapezoid error: O(h^2) on smooth parts, <= peak h at each of the (at most three)
        // jumps (activation, full debonding, and the reload onto the envelope).
        let tol = 2e-3 * energy + 3.0 * peak * h;
        prop_assert!(work >= energy - tol, "work {} < state energy {} (tol {})", work, energy, tol);
        prop_assert!(work <= energy + snap + tol, "work {} > state energy {} + snap {} (tol {})", work, energy, snap, tol);
    }

    #[test]
    fn crossing_work_equals_integral_without_debond_energy(p in params(), f in 0.05..0.5f64, k in 30usize..380, r in 0.0..0.9f64) {
        // G_d = 0: no drop, no snap: the work integral equals the sides' energy.
        let mut p = p;
        p.debond_energy_n_per_mm = 0.0;
        let c = Case { params: p, short_fraction: f, angle_deg: 0.0, tangential: (0.0, 0.0) };
        let l = law(&c.params);
        let g = geometry(&c);
        let ws = w_scale(&l, &g);
        let n = 400;
        let h = 2.0 * ws / n as f64;
        let w_k = k as f64 * h;
        let ws_path: Vec<f64> = (0..=k).map(|i| i as f64 * h)
            .chain(ramp(w_k, r * w_k, 100).skip(1))
            .chain(ramp(r * w_k, 2.0 * ws, 400).skip(1))
            .collect();
        let res = path(&l, &g, &c, ws_path.iter().copied(), CrossingState::default());
        let mut work = 0.0;
        let mut peak: f64 = 0.0;
        for i in 1..res.len() {
            work += 0.5 * (res[i].1.bridging_force_n + res[i - 1].1.bridging_force_n) * (res[i].0 - res[i - 1].0);
            peak = peak.max(res[i].1.bridging_force_n);
        }
        let last = &res.last().unwrap().1;
        let sides = [SideLaw::new(&l, g.l_short_mm()), SideLaw::new(&l, g.l_long_mm())];
        let energy = sides[0].dissipated_energy(&last.state.short) + sides[0].stored_energy(&last.state.short, last.slip_short_mm)
            + sides[1].dissipated_energy(&last.state.long) + sides[1].stored_energy(&last.state.long, last.slip_long_mm);
        // Trapezoid error: O(h^2) on smooth parts; the sqrt start of Eq. 17 (G_d = 0) and
        // a debonding slip shorter than a step are resolved to <= peak h.
        let tol = 2e-3 * energy + peak * h;
        prop_assert!((work - energy).abs() <= tol, "work {} vs energy {} (tol {})", work, energy, tol);
    }

    #[test]
    fn swapping_short_and_long_changes_nothing(c in case()) {
        let l = law(&c.params);
        let g = geometry(&c);
        let sw = CrossingGeometry::new(g.direction(), g.l_long_mm(), g.l_short_mm()).unwrap();
        let ws = w_scale(&l, &g);
        let ramp_ws = || ramp(0.0, 3.0 * ws, 200).chain(ramp(3.0 * ws, ws, 50)).chain(ramp(ws, 5.0 * ws, 100));
        let a = path(&l, &g, &c, ramp_ws(), CrossingState::default());
        let b = path(&l, &sw, &c, ramp_ws(), CrossingState::default());
        for ((_, x), (_, y)) in a.iter().zip(&b) {
            prop_assert_eq!(x.force, y.force);
            prop_assert_eq!(x.slip_short_mm, y.slip_long_mm);
            prop_assert_eq!(x.state.short, y.state.long);
        }
    }

    #[test]
    fn more_snubbing_with_larger_angle(p in params(), f in 0.05..0.5f64, a1 in 0.0..70.0f64, a2 in 0.0..70.0f64, x in 0.05..0.95f64) {
        // Same fiber, same normal opening on the debonding branch: the snubbing factor
        // P_f / P = exp(k_sn phi') does not decrease with the inclination.
        let (lo, hi) = if a1 <= a2 { (a1, a2) } else { (a2, a1) };
        let l = law(&p);
        let mk = |deg: f64| Case { params: p.clone(), short_fraction: f, angle_deg: deg, tangential: (0.0, 0.0) };
        let (c1, c2) = (mk(lo), mk(hi));
        let (g1, g2) = (geometry(&c1), geometry(&c2));
        let w = x * 2.0 * SideLaw::new(&l, g1.l_short_mm()).debond_slip_mm;
        let u1 = update_crossing(&l, &g1, opening(&c1, w), 1.0, &CrossingState::default()).unwrap();
        let u2 = update_crossing(&l, &g2, opening(&c2, w), 1.0, &CrossingState::default()).unwrap();
        prop_assert!(u2.deflection_angle_rad >= u1.deflection_angle_rad - 1e-12,
            "phi' {} at {} deg < {} at {} deg", u2.deflection_angle_rad, hi, u1.deflection_angle_rad, lo);
        let s1 = u1.bridging_force_n / u1.embedded_force_n;
        let s2 = u2.bridging_force_n / u2.embedded_force_n;
        prop_assert!(s2 >= s1 * (1.0 - 1e-12));
    }

    #[test]
    fn elastic_bond_envelope_monotone_in_tau0(p in params(), f in 0.05..0.95f64, factor in 1.0..3.0f64, x in 0.0..1.0f64) {
        // The side envelope with the elastic bond rises with tau_0 at every slip (the curve
        // P_c + sqrt(k tau_0 (v - v_c)) rises, so does the tangent from the origin). The
        // crossing force need not (see `monotone_in_tau0`).
        let mut p1 = p.clone();
        p1.bond_stiffness = BondStiffness::Elastic;
        let mut p2 = p1.clone();
        p2.bond_friction_mpa *= factor;
        let le = f * p.length_mm;
        let (a, b) = (SideLaw::new(&law(&p1), le), SideLaw::new(&law(&p2), le));
        let v = x * a.debond_slip_mm;
        prop_assert!(b.envelope(v) >= a.envelope(v) * (1.0 - 1e-12), "v {v}: {} < {}", b.envelope(v), a.envelope(v));
    }

    #[test]
    fn monotone_in_tau0(c in case(), factor in 1.0..3.0f64) {
        // Rigid bond only. With the elastic bond the long side's linear stiffness k_t rises
        // with tau_0, so a G_d-dominated short side can reach its debonding peak at a
        // smaller opening and drop earlier (counter-example: L_s = 1 mm, G_d = 0.018 N/mm,
        // tau_0 = 0.5 MPa; docs/design/fiber-law-robustness.md "Elastic bond").
        // Without snubbing: with it, the larger force spalls more, which lowers the
        // deflection angle and the snubbing factor (`snubbing_can_make_a_stronger_bond_bridge_less`).
        let mut c = c;
        c.params.bond_stiffness = BondStiffness::Rigid;
        c.params.k_sn = 0.0;
        let l1 = law(&c.params);
        let mut p2 = c.params.clone();
        p2.bond_friction_mpa *= factor;
        let l2 = law(&p2);
        let g = geometry(&c);
        let ws = w_scale(&l1, &g);
        let a = path(&l1, &g, &c, ramp(0.0, 4.0 * ws, 300), CrossingState::default());
        let b = path(&l2, &g, &c, ramp(0.0, 4.0 * ws, 300), CrossingState::default());
        for ((w, x), (_, y)) in a.iter().zip(&b) {
            prop_assert!(y.bridging_force_n >= x.bridging_force_n * (1.0 - 1e-9),
                "w {}: tau x{} gives {} < {}", w, factor, y.bridging_force_n, x.bridging_force_n);
        }
    }
}

/// The case proptest found (2026-12-24) against `monotone_in_tau0` when it still included
/// snubbing: an inclined fiber (40 deg, k_sn = 0.55, tangential opening) whose bond friction
/// raised by 2.5 % bridges 1.3 % less at w = 0.10 mm. The stronger bond carries the larger
/// pullout force, which spalls more matrix (Eq. 19); the longer free length lowers the
/// deflection angle and with it the snubbing factor exp(k_sn phi') (Eq. 20). Physical, so
/// the bridging force is only monotone in tau_0 without snubbing.
#[test]
fn snubbing_can_make_a_stronger_bond_bridge_less() {
    let p = FiberParams {
        name: "prop".into(),
        elastic_modulus_mpa: 38740.093726931584,
        section: FiberSection::Diameter(0.36731259969189695),
        length_mm: 51.0102022843827,
        tensile_strength_mpa: 1e6,
        bond_friction_mpa: 3.782197278799472,
        debond_energy_n_per_mm: 0.013399708104162357,
        slip_hardening: 0.0,
        k_sp: 6.2,
        k_sp_sigma_t_mpa: Some(263.1694446178395),
        k_sn: 0.5518791156488076,
        k_rup: 0.0,
        bond_stiffness: BondStiffness::Rigid,
    };
    let c = Case {
        params: p.clone(),
        short_fraction: 0.09086537317280444,
        angle_deg: 40.20717848477359,
        tangential: (-0.2227014485481029, 0.3768979617406821),
    };
    let g = geometry(&c);
    let ws = w_scale(&law(&p), &g);
    // The crossing's path of `p` and of `p` with tau_0 x 1.025, with snubbing factor k_sn.
    let pair = |k_sn: f64| {
        let mut weak = p.clone();
        weak.k_sn = k_sn;
        let mut strong = weak.clone();
        strong.bond_friction_mpa *= 1.0253764284491143;
        [weak, strong].map(|q| {
            path(
                &law(&q),
                &g,
                &c,
                ramp(0.0, 4.0 * ws, 300),
                CrossingState::default(),
            )
        })
    };
    let [weak, strong] = pair(p.k_sn);
    let (w, a) = &weak[3];
    let b = &strong[3].1;
    assert!((w - 0.1016).abs() < 1e-3, "{w}");
    assert!(
        b.embedded_force_n > a.embedded_force_n,
        "{} vs {}",
        b.embedded_force_n,
        a.embedded_force_n
    );
    assert!(
        b.spalling_mm > a.spalling_mm,
        "{} vs {}",
        b.spalling_mm,
        a.spalling_mm
    );
    assert!(b.deflection_angle_rad < a.deflection_angle_rad);
    assert!(
        b.bridging_force_n < 0.995 * a.bridging_force_n,
        "{} vs {}",
        b.bridging_force_n,
        a.bridging_force_n
    );
    // Without snubbing the same pair is ordered as the bond.
    let [weak0, strong0] = pair(0.0);
    for ((w, x), (_, y)) in weak0.iter().zip(&strong0) {
        assert!(
            y.bridging_force_n >= x.bridging_force_n * (1.0 - 1e-9),
            "w {w}"
        );
    }
}

//! Property tests of the LDPM facet law of the matrix (formulation.md §3): boundaries, finite
//! results, zero increments, symmetry and the per-step energy bookkeeping, over wide random
//! parameter sets and strain paths.

use ldpmf_constitutive::matrix::{
    EPS_N_ZERO, FacetConstants, FacetState, FacetStrain, MatrixParams, friction_boundary, update,
};
use proptest::prelude::*;

/// Valid parameter sets spanning wide ranges (all rules of `validate`).
fn params_strategy() -> impl Strategy<Value = MatrixParams> {
    (
        (
            1e3..1e5f64,
            0.05..1.0f64,
            0.5..10.0f64,
            10.0..1e4f64,
            0.5..5.0f64,
            0.0..1.0f64,
        ),
        (
            10.0..500.0f64,
            0.0..1.0f64,
            0.0..0.5f64,
            1.0..10.0f64,
            0.0..2.0f64,
            0.0..10.0f64,
        ),
        (
            0.01..1.0f64,
            0.0..1.0f64,
            0.0..0.5f64,
            50.0..1000.0f64,
            0.5..3.0f64,
        ),
        (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64),
    )
        .prop_map(|(a, b, c, d)| MatrixParams {
            density: 2.4e-9,
            e0: a.0,
            alpha: a.1,
            sigma_t: a.2,
            l_t: a.3,
            r_st: a.4,
            n_t: a.5,
            sigma_c0: b.0,
            h_c0_ratio: b.1,
            h_c1_ratio: b.2,
            kappa_c0: b.3,
            kappa_c1: b.4,
            kappa_c2: b.5,
            kappa_c3: c.0,
            mu_0: c.1,
            mu_inf: c.2,
            sigma_n0: c.3,
            e_d_ratio: c.4,
            beta: d.0,
            k_t: d.1,
            r_s: d.2,
        })
}

/// One strain component: 0, or +-10^x with x in [-9, -1].
fn component() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        4 => (-9.0..-1.0f64, any::<bool>()).prop_map(|(x, neg)| if neg { -(10f64.powf(x)) } else { 10f64.powf(x) }),
    ]
}

/// A strain path: increments with the tetrahedron's volumetric strain at each step's end.
fn path_strategy(max_len: usize) -> impl Strategy<Value = Vec<(FacetStrain, f64)>> {
    prop::collection::vec(
        ((component(), component(), component()), -0.5..0.5f64)
            .prop_map(|((n, m, l), v)| (FacetStrain::new(n, m, l), v)),
        1..max_len,
    )
}

/// Tension-shear boundary sigma_bt from formulation §3.2, evaluated with trigonometric
/// functions of omega (independent of the implementation's algebraic form).
fn tensile_boundary(p: &MatrixParams, l: f64, s: &FacetState) -> f64 {
    let (sigma_t, h_t) = if l < 0.99 * p.l_t {
        (p.sigma_t, 2.0 * p.e0 / (p.l_t / l - 1.0))
    } else {
        (
            p.sigma_t * (0.99 * p.l_t / l).sqrt(),
            2.0 * p.e0 / (1.0 / 0.99 - 1.0),
        )
    };
    let e = s.strain;
    let eps_t = (e.m * e.m + e.l * e.l).sqrt();
    let omega = if eps_t == 0.0 {
        std::f64::consts::FRAC_PI_2
    } else {
        (e.n / (p.alpha.sqrt() * eps_t)).atan()
    };
    // r = sigma_s / (sqrt(alpha) sigma_t,facet), sigma_s = r_st sigma_t (VUEL: unscaled).
    let r = p.r_st * p.sigma_t / (p.alpha.sqrt() * sigma_t);
    let (sn, c2) = (omega.sin(), omega.cos().powi(2));
    let s0 = sigma_t * 2.0 / (sn + (sn * sn + 4.0 * c2 / (r * r)).sqrt());
    let h_s = p.r_s * p.e0;
    let h0 =
        h_s / p.alpha + (h_t - h_s / p.alpha) * (2.0 * omega / std::f64::consts::PI).powf(p.n_t);
    let chi_max = (s.eps_n_max.powi(2) + p.alpha * s.eps_t_max_sq).sqrt();
    s0 * (-h0 * (chi_max - s0 / p.e0).max(0.0) / s0).exp()
}

/// Compressive boundary sigma_bc from formulation §3.3 (magnitude).
fn compressive_bound(p: &MatrixParams, eps_n: f64, eps_v: f64) -> f64 {
    let eps_d = eps_n - eps_v;
    let eps_dv = eps_v + p.beta * eps_d;
    let eps_c0 = p.sigma_c0 / p.e0;
    let eps_c1 = p.kappa_c0 * eps_c0;
    let eps_v0 = p.kappa_c3 * eps_c0;
    let r_dv = if eps_v <= 0.0 {
        -eps_d.abs() / (eps_v - eps_v0)
    } else {
        eps_d.abs() / eps_v0
    };
    let (h_c0, h_c1) = (p.h_c0_ratio * p.e0, p.h_c1_ratio * p.e0);
    let h_c = (h_c0 - h_c1) / (1.0 + p.kappa_c2 * (r_dv - p.kappa_c1).max(0.0)) + h_c1;
    if -eps_dv <= eps_c1 {
        p.sigma_c0 + (-eps_dv - eps_c0).max(0.0) * h_c
    } else {
        let s_c1 = p.sigma_c0 + (eps_c1 - eps_c0) * h_c;
        s_c1 * ((-eps_dv - eps_c1) * h_c / s_c1).exp()
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-300
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// After every step the stress lies on or inside its boundary: tension/shear boundary and
    /// sigma_N >= 0 with the stress along (eps_N, alpha eps_M, alpha eps_L) when open;
    /// -sigma_bc <= sigma_N <= 0 and |sigma_T| <= sigma_bs(sigma_N) when closed. The strain
    /// maxima are the running maxima; everything is finite.
    #[test]
    fn stress_stays_inside_its_boundaries(
        p in params_strategy(),
        l in 0.01..2e4f64,
        path in path_strategy(40),
    ) {
        prop_assert!(p.validate().is_ok());
        let c = FacetConstants::new(&p, l);
        let mut s = FacetState::default();
        let (mut n_max, mut t_max) = (0.0f64, 0.0f64);
        for (d, eps_v) in path {
            let up = update(&p, &c, &s, d, eps_v);
            s = up.state;
            prop_assert!(s.stress.is_finite() && s.strain.is_finite(), "{s:?}");
            prop_assert!(up.dissipation.is_finite() && s.dissipated.is_finite());
            n_max = n_max.max(s.strain.n);
            t_max = t_max.max(s.strain.tangential());
            prop_assert!(close(s.eps_n_max, n_max, 1e-12) && close(s.eps_t_max(), t_max, 1e-12));
            let e = s.strain;
            if e.n > EPS_N_ZERO {
                let sigma = s.stress.effective(p.alpha);
                let bound = tensile_boundary(&p, l, &s);
                prop_assert!(sigma <= bound * (1.0 + 1e-9) + 1e-12, "sigma {sigma} > bound {bound}");
                prop_assert!(s.stress.n >= 0.0);
                // Collinear with (eps_N, alpha eps_M, alpha eps_L).
                let k = p.alpha;
                let cross_m = s.stress.n * k * e.m - s.stress.m * e.n;
                let cross_l = s.stress.n * k * e.l - s.stress.l * e.n;
                let s_abs = s.stress.n.abs() + s.stress.m.abs() + s.stress.l.abs();
                let scale = s_abs * (e.n.abs() + e.m.abs() + e.l.abs()) + 1e-300;
                prop_assert!(cross_m.abs() <= 1e-9 * scale && cross_l.abs() <= 1e-9 * scale);
            } else {
                let bc = compressive_bound(&p, e.n, eps_v);
                prop_assert!(s.stress.n <= 0.0);
                prop_assert!(s.stress.n >= -bc * (1.0 + 1e-9) - 1e-12, "{} < -{bc}", s.stress.n);
                let bs = friction_boundary(&p, s.stress.n);
                prop_assert!(s.stress.tangential() <= bs * (1.0 + 1e-9) + 1e-12,
                    "|sigma_T| {} > {bs}", s.stress.tangential());
            }
        }
    }

    /// Results stay finite for any finite input: extreme strains, volumetric strains and
    /// lengths.
    #[test]
    fn finite_for_any_finite_input(
        p in params_strategy(),
        l in 1e-6..1e6f64,
        path in prop::collection::vec(
            ((-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64), -0.9..10.0f64), 1..20),
    ) {
        let c = FacetConstants::new(&p, l);
        let mut s = FacetState::default();
        for ((n, m, ll), eps_v) in path {
            let up = update(&p, &c, &s, FacetStrain::new(n, m, ll), eps_v);
            s = up.state;
            prop_assert!(s.stress.is_finite() && up.dissipation.is_finite(), "{s:?}");
            prop_assert!(s.crack_opening(&p, &c).is_finite());
        }
    }

    /// A zero increment (same eps_V) changes nothing and dissipates nothing.
    #[test]
    fn zero_increment_changes_nothing(
        p in params_strategy(),
        l in 0.01..2e4f64,
        path in path_strategy(20),
    ) {
        let c = FacetConstants::new(&p, l);
        let mut s = FacetState::default();
        let mut last_v = 0.0;
        for (d, eps_v) in path {
            s = update(&p, &c, &s, d, eps_v).state;
            last_v = eps_v;
        }
        let up = update(&p, &c, &s, FacetStrain::ZERO, last_v);
        // Absolute floor 1e-12 x 1e-88 = 1e-100 MPa: the effective stress squares the components,
        // so stresses below ~1e-154 MPa underflow to zero (physically irrelevant).
        let scale = s.stress.effective(p.alpha) + 1e-88;
        prop_assert_eq!(up.state.strain, s.strain);
        prop_assert!((up.state.stress.n - s.stress.n).abs() <= 1e-12 * scale, "{:?} vs {:?}", up.state.stress, s.stress);
        prop_assert!((up.state.stress.m - s.stress.m).abs() <= 1e-12 * scale);
        prop_assert!((up.state.stress.l - s.stress.l).abs() <= 1e-12 * scale);
        prop_assert_eq!((up.state.eps_n_max, up.state.eps_t_max_sq), (s.eps_n_max, s.eps_t_max_sq));
        prop_assert!(up.dissipation.abs() <= 1e-12 * (s.elastic_energy(&p) + s.dissipated.abs()) + 1e-176);
    }

    /// Mirroring the tangential strains mirrors the tangential stresses (isotropy in the facet
    /// plane); the normal stress and the dissipation do not change.
    #[test]
    fn tangential_mirror_symmetry(
        p in params_strategy(),
        l in 0.01..2e4f64,
        path in path_strategy(20),
    ) {
        let c = FacetConstants::new(&p, l);
        let (mut a, mut b) = (FacetState::default(), FacetState::default());
        for (d, eps_v) in path {
            a = update(&p, &c, &a, d, eps_v).state;
            b = update(&p, &c, &b, FacetStrain::new(d.n, -d.m, -d.l), eps_v).state;
        }
        let scale = a.stress.effective(p.alpha) + 1e-300;
        prop_assert!((a.stress.n - b.stress.n).abs() <= 1e-12 * scale);
        prop_assert!((a.stress.m + b.stress.m).abs() <= 1e-12 * scale);
        prop_assert!((a.stress.l + b.stress.l).abs() <= 1e-12 * scale);
        prop_assert!((a.dissipated - b.dissipated).abs() <= 1e-9 * (a.dissipated.abs() + scale * scale / p.e0) + 1e-300);
    }

    /// Energy bookkeeping (formulation §3.5): with E_d = E0, on every step that does not cross
    /// eps_N = 0, dissipation = trapezoidal work - change of the elastic energy
    /// sigma_N^2/(2 E0) + sigma_T^2/(2 E_T).
    #[test]
    fn dissipation_is_work_minus_elastic_energy(
        mut p in params_strategy(),
        l in 0.01..2e4f64,
        path in path_strategy(40),
    ) {
        p.e_d_ratio = 1.0;
        let c = FacetConstants::new(&p, l);
        let mut s = FacetState::default();
        for (d, eps_v) in path {
            let up = update(&p, &c, &s, d, eps_v);
            let crossed = (s.strain.n > EPS_N_ZERO) != (up.state.strain.n > EPS_N_ZERO);
            if !crossed {
                let (o, n) = (s.stress, up.state.stress);
                let work = 0.5 * ((o.n + n.n) * d.n + (o.m + n.m) * d.m + (o.l + n.l) * d.l);
                let du = up.state.elastic_energy(&p) - s.elastic_energy(&p);
                let scale = work.abs() + s.elastic_energy(&p) + up.state.elastic_energy(&p) + 1e-300;
                prop_assert!((up.dissipation - (work - du)).abs() <= 1e-9 * scale,
                    "{} vs {}", up.dissipation, work - du);
            }
            s = up.state;
        }
    }
}

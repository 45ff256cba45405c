//! Unit tests of the LDPM facet law of the matrix (formulation.md §3) on hand-checkable paths.

use std::path::Path;

use ldpmf_constitutive::matrix::{
    FacetConstants, FacetState, FacetStrain, MatrixParams, compressive_boundary, friction_boundary,
    tensile_strength_at, update,
};

fn params(file: &str) -> MatrixParams {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/materials")
        .join(file);
    MatrixParams::from_ron_file(&path).unwrap()
}

/// Drives one facet along `n` equal increments of `d` (volumetric strain `eps_v` fixed) and
/// returns the final state and the summed dissipation.
fn drive(
    p: &MatrixParams,
    c: &FacetConstants,
    mut s: FacetState,
    d: FacetStrain,
    n: usize,
    eps_v: f64,
) -> (FacetState, f64) {
    let mut diss = 0.0;
    for _ in 0..n {
        let up = update(p, c, &s, d, eps_v);
        diss += up.dissipation;
        s = up.state;
    }
    (s, diss)
}

fn scaled(d: FacetStrain, k: f64) -> FacetStrain {
    FacetStrain::new(d.n * k, d.m * k, d.l * k)
}

#[test]
fn elastic_slopes_in_tension_and_shear() {
    let p = params("single_tet.ron");
    let c = FacetConstants::new(&p, 1.0);
    let (s, diss) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(1e-6, 0.0, 0.0),
        50,
        0.0,
    );
    assert!((s.stress.n - p.e0 * 5e-5).abs() < 1e-9);
    assert!(diss.abs() < 1e-15);
    // Shear under zero normal strain is on the compression side: E_T = alpha E0 until sigma_s.
    let (s, _) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(0.0, 1e-6, -2e-6),
        50,
        0.0,
    );
    assert!((s.stress.m - p.e_t() * 5e-5).abs() < 1e-9);
    assert!((s.stress.l + p.e_t() * 1e-4).abs() < 1e-9);
}

#[test]
fn boundary_strengths_match_formulation() {
    let p = params("paper_table3.ron");
    let c = FacetConstants::new(&p, 10.0);
    // Pure tension (omega = pi/2): sigma_t. Pure shear (omega = 0): sigma_s / sqrt(alpha).
    assert!((tensile_strength_at(&c, 1.0, 0.0) - p.sigma_t).abs() < 1e-12);
    let shear = p.r_st * p.sigma_t / p.alpha.sqrt();
    assert!((tensile_strength_at(&c, 0.0, 1.0) - shear).abs() < 1e-12);
    // Intermediate angle: the formulation's expression with sin/cos.
    let w: f64 = 0.4;
    let a = p.alpha;
    let r2 = p.r_st * p.r_st;
    let (sn, cs) = (w.sin(), w.cos());
    let expected =
        p.sigma_t * (-sn + (sn * sn + 4.0 * a * cs * cs / r2).sqrt()) / (2.0 * a * cs * cs / r2);
    assert!((tensile_strength_at(&c, sn, cs * cs) - expected).abs() < 1e-12 * expected);
    // Friction boundary at sigma_N = 0 is sigma_s, and grows with compression.
    assert!((friction_boundary(&p, 0.0) - p.r_st * p.sigma_t).abs() < 1e-12);
    let s = -50.0;
    let fb = p.r_st * p.sigma_t + (p.mu_0 - p.mu_inf) * p.sigma_n0 * (1.0 - (s / p.sigma_n0).exp())
        - p.mu_inf * s;
    assert!((friction_boundary(&p, s) - fb).abs() < 1e-12);
}

/// Pure-tension softening to full separation dissipates G_t per unit projected area: the
/// dissipation per unit volume times l equals sigma_t^2 l_t / (2 E0), within 1 %, for edge
/// lengths from 1 mm to beyond the 0.99 l_t guard.
#[test]
fn pure_tension_dissipates_g_t_per_unit_area() {
    for file in [
        "single_tet.ron",
        "paper_table3.ron",
        "crosscode_specimens.ron",
    ] {
        let p = params(file);
        let g_t = p.tensile_fracture_energy();
        for frac in [0.004, 0.02, 0.1, 0.5, 0.9, 0.985, 1.0, 1.5, 4.0] {
            let l = frac * p.l_t;
            let c = FacetConstants::new(&p, l);
            // Step: 1/200 of the softening decay strain sigma_t/H_t (and of the peak strain).
            let decay = c.sigma_t() / c.h_t();
            let peak = c.sigma_t() / p.e0;
            let h = decay.min(peak) / 200.0;
            let mut s = FacetState::default();
            let mut total = 0.0;
            let mut steps = 0;
            while !(s.strain.n > peak && s.stress.n < 1e-10 * c.sigma_t()) {
                let up = update(&p, &c, &s, FacetStrain::new(h, 0.0, 0.0), 0.0);
                total += up.dissipation;
                s = up.state;
                steps += 1;
                assert!(steps < 2_000_000, "{file} l = {l}: no separation");
            }
            let per_area = total * l;
            let rel = (per_area - g_t).abs() / g_t;
            println!(
                "{file} l = {l:.1} mm: G_t error {:.4} % ({steps} steps)",
                100.0 * rel
            );
            assert!(
                rel < 0.01,
                "{file} l = {l} mm: {per_area} N/mm vs G_t {g_t} ({steps} steps)"
            );
            assert!((s.dissipated - total).abs() <= 1e-12 * total);
        }
    }
}

/// Unloading in the softening regime follows slope E0 (formulation §3.2: sigma_old +
/// E0 (chi - chi_old)), reloading retraces it elastically back to the boundary, without
/// dissipation; past the previous maximum softening resumes.
#[test]
fn tension_unloading_and_reloading_are_elastic() {
    let p = params("single_tet.ron");
    let c = FacetConstants::new(&p, 1.0);
    let h = 1e-7;
    let peak = p.sigma_t / p.e0;
    let (s_max, _) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(h, 0.0, 0.0),
        (3.0 * peak / h) as usize,
        0.0,
    );
    let sigma_max = s_max.stress.n;
    assert!(
        sigma_max < p.sigma_t && sigma_max > 0.5 * p.sigma_t,
        "softening: {sigma_max}"
    );
    // Unload by a strain that leaves a positive stress.
    let back = 0.5 * sigma_max / p.e0;
    let (s_un, d_un) = drive(
        &p,
        &c,
        s_max,
        FacetStrain::new(-back / 100.0, 0.0, 0.0),
        100,
        0.0,
    );
    let slope = (sigma_max - s_un.stress.n) / back;
    assert!(
        (slope - p.e0).abs() < 1e-6 * p.e0,
        "unloading slope {slope}"
    );
    assert!(d_un.abs() < 1e-12);
    // The crack opening stays that of the maximum state (elastic unloading keeps w_N).
    let w_max = s_max.crack_opening(&p, &c).n;
    let w_un = s_un.crack_opening(&p, &c).n;
    assert!((w_max - w_un).abs() < 1e-12 && w_max > 0.0);
    // Reload to the same strain: same stress.
    let (s_re, d_re) = drive(
        &p,
        &c,
        s_un,
        FacetStrain::new(back / 100.0, 0.0, 0.0),
        100,
        0.0,
    );
    assert!(
        (s_re.stress.n - sigma_max).abs() < 1e-9,
        "{} vs {sigma_max}",
        s_re.stress.n
    );
    assert!(d_re.abs() < 1e-12);
    // Beyond: softening continues on the boundary, dissipating energy.
    let (s_more, d_more) = drive(&p, &c, s_re, FacetStrain::new(h, 0.0, 0.0), 100, 0.0);
    assert!(s_more.stress.n < s_re.stress.n && d_more > 0.0);
}

/// Unloading all the way to zero stress: the stress is clamped at 0 (no compression while the
/// crack is open), and closing the crack (eps_N < 0) gives compression with slope E0.
#[test]
fn crack_closure_is_clamped_then_compressive() {
    let p = params("single_tet.ron");
    let c = FacetConstants::new(&p, 1.0);
    let peak = p.sigma_t / p.e0;
    let (s, _) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(1e-7, 0.0, 0.0),
        (4.0 * peak / 1e-7) as usize,
        0.0,
    );
    let n0 = s.strain.n;
    // Back to eps_N = +1e-6 (still open): zero stress.
    let (s1, _) = drive(
        &p,
        &c,
        s,
        FacetStrain::new(-(n0 - 1e-6) / 50.0, 0.0, 0.0),
        50,
        0.0,
    );
    assert_eq!(s1.stress.n, 0.0);
    // Close to -1e-5 in one step or in 100 steps: same compressive stress E0 * eps_N (the
    // increment across eps_N = 0 is split at the crossing).
    let target = -1e-5;
    let one = update(
        &p,
        &c,
        &s1,
        FacetStrain::new(target - s1.strain.n, 0.0, 0.0),
        0.0,
    )
    .state;
    let (many, _) = drive(
        &p,
        &c,
        s1,
        FacetStrain::new((target - s1.strain.n) / 100.0, 0.0, 0.0),
        100,
        0.0,
    );
    assert!(
        (one.stress.n - p.e0 * target).abs() < 1e-9,
        "{}",
        one.stress.n
    );
    assert!((many.stress.n - one.stress.n).abs() < 1e-9);
}

/// Compression with eps_V = 0 (purely deviatoric facet strain): the boundary stays at the
/// pore-collapse stress sigma_c0 (the plateau), whatever eps_N.
#[test]
fn pore_collapse_plateau() {
    let p = params("single_tet.ron");
    let c = FacetConstants::new(&p, 1.0);
    let eps_c0 = p.sigma_c0 / p.e0;
    let (s, diss) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(-eps_c0 / 100.0, 0.0, 0.0),
        500,
        0.0,
    );
    assert!((s.stress.n + p.sigma_c0).abs() < 1e-9, "{}", s.stress.n);
    // Dissipation = sigma_c0 times the plastic strain 4 eps_c0.
    assert!(
        (diss - p.sigma_c0 * 4.0 * eps_c0).abs() < 1e-6 * diss,
        "{diss}"
    );
}

/// Hydrostatic compression (eps_N = eps_V, eps_D = 0, r_DV = 0 so H_c = H_c0): linear
/// hardening from sigma_c0 with slope H_c0 up to eps_c1 = kappa_c0 eps_c0, exponential
/// beyond (formulation §3.3).
#[test]
fn compaction_hardening_follows_the_boundary() {
    let p = params("single_tet.ron");
    let c = FacetConstants::new(&p, 1.0);
    let eps_c0 = p.sigma_c0 / p.e0;
    let eps_c1 = p.kappa_c0 * eps_c0;
    let h_c0 = p.h_c0_ratio * p.e0;
    let mut s = FacetState::default();
    let h = eps_c0 / 200.0;
    let mut expected_prev = 0.0;
    let mut on_boundary = 0;
    for k in 1..=2000 {
        let eps = -(k as f64) * h;
        s = update(&p, &c, &s, FacetStrain::new(-h, 0.0, 0.0), eps).state;
        let y = -eps;
        let bound = if y <= eps_c0 {
            p.sigma_c0
        } else if y <= eps_c1 {
            p.sigma_c0 + h_c0 * (y - eps_c0)
        } else {
            let s_c1 = p.sigma_c0 + h_c0 * (eps_c1 - eps_c0);
            s_c1 * ((y - eps_c1) * h_c0 / s_c1).exp()
        };
        // sigma_N = max(-sigma_bc, elastic trial): once the exponential boundary is steeper
        // than E0 the stress follows the elastic line below it.
        let trial: f64 = expected_prev - p.e0 * h;
        let expected = trial.max(-bound);
        if expected == -bound {
            on_boundary += 1;
        }
        assert!(
            (s.stress.n - expected).abs() < 1e-9 * expected.abs().max(1.0),
            "eps {eps}: {} vs {expected}",
            s.stress.n
        );
        if y > eps_c0 {
            assert!((compressive_boundary(&p, eps, eps) - bound).abs() < 1e-9 * bound);
        }
        expected_prev = expected;
    }
    assert!(
        on_boundary > 1000,
        "the path must run along the boundary: {on_boundary} steps"
    );
}

/// Densification: once sigma_N < -sigma_c0 the normal unloading modulus is E_d.
#[test]
fn densified_unloading_uses_e_d() {
    let mut p = params("single_tet.ron");
    p.e_d_ratio = 2.0;
    let c = FacetConstants::new(&p, 1.0);
    let eps_c0 = p.sigma_c0 / p.e0;
    let mut s = FacetState::default();
    for k in 1..=300 {
        let eps = -(k as f64) * eps_c0 / 100.0;
        s = update(&p, &c, &s, FacetStrain::new(-eps_c0 / 100.0, 0.0, 0.0), eps).state;
    }
    let before = s.stress.n;
    assert!(before < -p.sigma_c0);
    let d = 1e-5;
    let eps_v = s.strain.n + d;
    let after = update(&p, &c, &s, FacetStrain::new(d, 0.0, 0.0), eps_v)
        .state
        .stress
        .n;
    assert!(((after - before) / d - 2.0 * p.e0).abs() < 1e-6 * p.e0);
}

/// Shear under constant compression saturates at the friction boundary
/// sigma_s + (mu_0 - mu_inf) sigma_N0 (1 - exp(sigma_N/sigma_N0)) - mu_inf sigma_N, in the
/// direction of the shear strain increment.
#[test]
fn friction_limit_holds() {
    for mu_inf in [0.0, 0.1] {
        let mut p = params("single_tet.ron");
        p.mu_inf = mu_inf;
        let c = FacetConstants::new(&p, 1.0);
        // Compress elastically to sigma_N = -60 MPa (eps_V = 0: boundary sigma_c0 = 120).
        let eps_n = -60.0 / p.e0;
        let (s, _) = drive(
            &p,
            &c,
            FacetState::default(),
            FacetStrain::new(eps_n / 10.0, 0.0, 0.0),
            10,
            0.0,
        );
        assert!((s.stress.n + 60.0).abs() < 1e-9);
        let (s, diss) = drive(&p, &c, s, FacetStrain::new(0.0, 3e-5, 4e-5), 2000, 0.0);
        let limit = friction_boundary(&p, -60.0);
        let manual = p.r_st * p.sigma_t
            + (p.mu_0 - mu_inf) * p.sigma_n0 * (1.0 - (-60.0 / p.sigma_n0).exp())
            + mu_inf * 60.0;
        assert!((limit - manual).abs() < 1e-9);
        assert!(
            (s.stress.tangential() - limit).abs() < 1e-9 * limit,
            "{} vs {limit}",
            s.stress.tangential()
        );
        assert!(
            (s.stress.m / s.stress.l - 0.75).abs() < 1e-12,
            "radial return keeps the direction"
        );
        assert!(
            (s.stress.n + 60.0).abs() < 1e-9,
            "shear does not change sigma_N"
        );
        assert!(diss > 0.0);
    }
}

#[test]
fn elastic_mode_is_linear_and_dissipation_free() {
    let p = MatrixParams::elastic(60273.0, 0.25, 2.338e-9);
    let c = FacetConstants::new(&p, 5.0);
    let mut s = FacetState::default();
    for d in [
        FacetStrain::new(1e-3, -2e-3, 5e-4),
        FacetStrain::new(-5e-2, 1e-2, 0.0),
        FacetStrain::new(1.0, 0.0, -1.0),
    ] {
        let up = update(&p, &c, &s, d, -0.3);
        assert_eq!(up.dissipation, 0.0);
        s = up.state;
    }
    let e = s.strain;
    assert!((s.stress.n - p.e0 * e.n).abs() < 1e-9 * p.e0);
    assert!((s.stress.m - p.e_t() * e.m).abs() < 1e-9 * p.e0);
    assert!((s.stress.l - p.e_t() * e.l).abs() < 1e-9 * p.e0);
    assert!(s.crack_opening(&p, &c).norm() < 1e-9);
}

/// After full separation in tension the crack opening is l eps_N (all strain is opening).
#[test]
fn crack_opening_of_a_separated_facet() {
    let p = params("single_tet.ron");
    let l = 2.0;
    let c = FacetConstants::new(&p, l);
    let (s, _) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(1e-5, 0.0, 0.0),
        20_000,
        0.0,
    );
    assert!(s.stress.n < 1e-12);
    let w = s.crack_opening(&p, &c);
    assert!((w.n - l * s.strain.n).abs() < 1e-12 && w.m == 0.0 && w.l == 0.0);
    // Before the peak the opening is zero.
    let (s, _) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(1e-6, 0.0, 0.0),
        50,
        0.0,
    );
    assert!(s.crack_opening(&p, &c).norm() < 1e-15);
}

/// Length guard (formulation §3.2): for l >= 0.99 l_t the facet strength is scaled by
/// sqrt(0.99 l_t / l) and H_t = 2 E0 / (1/0.99 - 1).
#[test]
fn length_guard_constants() {
    let p = params("paper_table3.ron");
    let short = FacetConstants::new(&p, 10.0);
    assert_eq!(short.sigma_t(), p.sigma_t);
    assert!((short.h_t() - 2.0 * p.e0 / (p.l_t / 10.0 - 1.0)).abs() < 1e-9);
    let long = FacetConstants::new(&p, 2.0 * p.l_t);
    assert!((long.sigma_t() - p.sigma_t * (0.99_f64 / 2.0).sqrt()).abs() < 1e-12);
    assert!((long.h_t() - 2.0 * p.e0 / (1.0 / 0.99 - 1.0)).abs() < 1e-6);
    assert_eq!(long.length(), 2.0 * p.l_t);
}

/// The tensile unloading parameter k_t: below k_t (chi_max - sigma_bt/E0) the boundary is 0.
#[test]
fn tensile_unloading_parameter() {
    let mut p = params("single_tet.ron");
    p.k_t = 0.9;
    let c = FacetConstants::new(&p, 1.0);
    let peak = p.sigma_t / p.e0;
    let (s, _) = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(1e-7, 0.0, 0.0),
        (3.0 * peak / 1e-7) as usize,
        0.0,
    );
    let chi_max = s.strain.n;
    let threshold = p.k_t * (chi_max - s.stress.n / p.e0);
    // Unload to just below the threshold: stress 0.
    let d = threshold * 0.999 - chi_max;
    let un = update(&p, &c, &s, FacetStrain::new(d, 0.0, 0.0), 0.0).state;
    assert_eq!(un.stress.n, 0.0);
    // With k_t = 0 the same unloading leaves a positive stress.
    p.k_t = 0.0;
    let s0 = drive(
        &p,
        &c,
        FacetState::default(),
        FacetStrain::new(1e-7, 0.0, 0.0),
        (3.0 * peak / 1e-7) as usize,
        0.0,
    )
    .0;
    let un0 = update(&p, &c, &s0, FacetStrain::new(-1e-6, 0.0, 0.0), 0.0).state;
    assert!(un0.stress.n > 0.0);
}

#[test]
fn zero_increment_on_virgin_facet() {
    let p = params("single_tet.ron");
    let c = FacetConstants::new(&p, 1.0);
    let up = update(&p, &c, &FacetState::default(), FacetStrain::ZERO, 0.0);
    assert_eq!(up.state, FacetState::default());
    assert_eq!(up.dissipation, 0.0);
    // Scaling helper used by the property tests.
    assert_eq!(
        scaled(FacetStrain::new(1.0, 2.0, 3.0), 2.0),
        FacetStrain::new(2.0, 4.0, 6.0)
    );
}

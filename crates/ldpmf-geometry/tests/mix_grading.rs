//! Mix design and particle sizes (formulation.md §1.1, §1.2).

use ldpmf_geometry::mix::{
    Grading, MixDesign, MixError, SievePoint, draw_diameters, mean_particle_volume, particle_volume,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Kolmogorov-Smirnov statistic of `sample` against `cdf`.
fn ks_statistic(sample: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut s = sample.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len() as f64;
    s.iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = cdf(x);
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        })
        .fold(0.0, f64::max)
}

/// Fuller number CDF written independently of the crate from formulation.md §1.2: the
/// sampler there is d = d0 [1 - P (1 - (d0/da)^q)]^(-1/q) with q = 3 - nF, whose inverse is
/// F(d) = (1 - (d0/d)^q) / (1 - (d0/da)^q) for d0 <= d <= da (0 below d0, 1 above da).
fn fuller_number_cdf_formulation(d: f64, d0: f64, da: f64, nf: f64) -> f64 {
    if d <= d0 {
        return 0.0;
    }
    if d >= da {
        return 1.0;
    }
    let q = 3.0 - nf;
    (1.0 - (d0 / d).powf(q)) / (1.0 - (d0 / da).powf(q))
}

/// Critical value of the one-sample KS test at 1 % (asymptotic, 1.628 / sqrt(n)).
fn ks_critical_1pct(n: usize) -> f64 {
    1.628 / (n as f64).sqrt()
}

#[test]
fn paper_mix_aggregate_fractions() {
    let mix = MixDesign::paper();
    mix.validate().unwrap();
    // v_a = 1 - 357/3150 - 0.49 * 357/1000 - 0.03.
    let v_a = 1.0 - 357.0 / 3150.0 - 0.49 * 0.357 - 0.03;
    assert!((mix.aggregate_volume_fraction() - v_a).abs() < 1e-15);
    assert!((v_a - 0.681_737).abs() < 1e-6);
    // v_a0 = [1 - (10/22)^0.5] v_a.
    let v_a0 = (1.0 - (10.0f64 / 22.0).sqrt()) * v_a;
    assert!((mix.simulated_volume_fraction() - v_a0).abs() < 1e-15);
    assert!((v_a0 - 0.222_110).abs() < 1e-6);
    // a/c = 5.02 with rho_agg 2700 kg/m^3: 0.664, 2.6 % below the volume balance.
    let check = mix.aggregate_check().unwrap();
    assert!((check.from_aggregate_cement_ratio - 5.02 * 357.0 / 2700.0).abs() < 1e-12);
    assert!(check.relative_difference.abs() < 0.05, "{check:?}");
}

#[test]
fn fuller_sizes_pass_ks_test_against_fuller_cdf() {
    // The EN 14651 beam's simulated aggregate volume: V_a0 = v_a0 * 12.36e6 mm^3.
    let mix = MixDesign::paper();
    let target = mix.simulated_volume_fraction() * 12.36e6;
    for seed in [1u64, 2, 3] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let d = draw_diameters(&mix.grading, target, &mut rng);
        assert!(d.len() > 1500, "{}", d.len());
        let Grading::Fuller {
            min_diameter_mm: d0,
            max_diameter_mm: da,
            exponent: nf,
        } = mix.grading
        else {
            panic!("the paper mix is graded by a Fuller curve");
        };
        assert_eq!((d0, da, nf), (10.0, 22.0, 0.5));
        let stat = ks_statistic(&d, |x| fuller_number_cdf_formulation(x, d0, da, nf));
        let crit = ks_critical_1pct(d.len());
        assert!(
            stat < crit,
            "seed {seed}: D = {stat} >= {crit} (n = {})",
            d.len()
        );
        // Sorted large to small, inside [d0, da], volume just below the target.
        assert!(d.windows(2).all(|w| w[0] >= w[1]));
        assert!(d.iter().all(|&x| (10.0..=22.0).contains(&x)));
        let v: f64 = d.iter().map(|&x| particle_volume(x)).sum();
        assert!(v <= target && v > target - particle_volume(22.0));
        assert!((target - v) / target < 0.01);
    }
}

#[test]
fn fuller_mass_distribution_matches_passing_curve() {
    // Volume-weighted: the mass fraction of drawn particles below d follows
    // (F(d) - F(d0)) / (1 - F(d0)) with F(d) = (d/da)^nF.
    let g = Grading::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let d = draw_diameters(&g, 5e7, &mut rng);
    let total: f64 = d.iter().map(|&x| particle_volume(x)).sum();
    for probe in [12.0, 15.0, 18.0, 20.0] {
        let below: f64 = d
            .iter()
            .filter(|&&x| x < probe)
            .map(|&x| particle_volume(x))
            .sum();
        let expected = (g.passing(probe) - g.passing(10.0)) / (1.0 - g.passing(10.0));
        assert!(
            (below / total - expected).abs() < 0.01,
            "d = {probe}: {} vs {expected}",
            below / total
        );
    }
}

fn sieve() -> Grading {
    Grading::Sieve {
        min_diameter_mm: 4.0,
        sieves: vec![
            SievePoint {
                size_mm: 2.0,
                passing: 0.20,
            },
            SievePoint {
                size_mm: 4.0,
                passing: 0.35,
            },
            SievePoint {
                size_mm: 8.0,
                passing: 0.55,
            },
            SievePoint {
                size_mm: 16.0,
                passing: 0.85,
            },
            SievePoint {
                size_mm: 22.0,
                passing: 1.0,
            },
        ],
    }
}

#[test]
fn sieve_curve_sizes_pass_ks_test_and_mass_fractions() {
    let g = sieve();
    g.validate().unwrap();
    assert!((g.simulated_fraction() - 0.65).abs() < 1e-12);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let d = draw_diameters(&g, 3e6, &mut rng);
    let stat = ks_statistic(&d, |x| g.number_cdf(x));
    assert!(
        stat < ks_critical_1pct(d.len()),
        "D = {stat}, n = {}",
        d.len()
    );
    // Mass between sieves 8 and 16 mm: (0.85 - 0.55) / 0.65 of the simulated volume.
    let total: f64 = d.iter().map(|&x| particle_volume(x)).sum();
    let mid: f64 = d
        .iter()
        .filter(|&&x| (8.0..16.0).contains(&x))
        .map(|&x| particle_volume(x))
        .sum();
    assert!((mid / total - 0.30 / 0.65).abs() < 0.02, "{}", mid / total);
}

#[test]
fn d0_above_da_is_a_typed_error() {
    let mut mix = MixDesign::paper();
    mix.grading = Grading::Fuller {
        min_diameter_mm: 25.0,
        max_diameter_mm: 22.0,
        exponent: 0.5,
    };
    let e = mix.validate().unwrap_err();
    assert!(
        matches!(
            e,
            MixError::MinAboveMax {
                d0: 25.0,
                da: 22.0,
                ..
            }
        ),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.contains("mix.grading.min_diameter_mm") && text.contains("25"),
        "{text}"
    );
}

#[test]
fn bad_mix_numbers_are_typed_errors() {
    let mut mix = MixDesign::paper();
    mix.water_cement_ratio = -0.4;
    assert!(
        matches!(mix.validate(), Err(MixError::Invalid { ref field, .. }) if field == "mix.water_cement_ratio")
    );
    let mut mix = MixDesign::paper();
    mix.cement_kg_m3 = 1500.0;
    assert!(matches!(mix.validate(), Err(MixError::NoAggregate { .. })));
    let mut g = sieve();
    if let Grading::Sieve { sieves, .. } = &mut g {
        sieves[2].passing = 0.3;
    }
    assert!(matches!(
        g.validate(),
        Err(MixError::SieveCurve { index: 2, .. })
    ));
}

proptest! {
    #[test]
    fn fuller_sampler_inverts_cdf(d0 in 2.0f64..10.0, ratio in 1.2f64..4.0, nf in 0.2f64..1.0, u in 0.0f64..1.0) {
        let g = Grading::Fuller { min_diameter_mm: d0, max_diameter_mm: d0 * ratio, exponent: nf };
        let d = g.sampler().diameter(u);
        prop_assert!(d >= d0 * (1.0 - 1e-12) && d <= d0 * ratio * (1.0 + 1e-12));
        prop_assert!((fuller_number_cdf_formulation(d, d0, d0 * ratio, nf) - u).abs() < 1e-9);
        // The crate's own CDF agrees with the independent one.
        prop_assert!((g.number_cdf(d) - fuller_number_cdf_formulation(d, d0, d0 * ratio, nf)).abs() < 1e-12);
    }

    #[test]
    fn sieve_sampler_inverts_cdf(u in 0.0f64..1.0) {
        let g = sieve();
        let d = g.sampler().diameter(u);
        prop_assert!((4.0..=22.0 * (1.0 + 1e-12)).contains(&d));
        prop_assert!((g.number_cdf(d) - u).abs() < 1e-9);
    }
}

/// The estimate behind the size check of `MesostructureSpec::validate`: the mean volume of a
/// drawn particle, from the inverse CDF, against the mean over a large draw (Fuller and sieve).
#[test]
fn mean_particle_volume_matches_the_drawn_mean() {
    for (g, target) in [
        (Grading::paper(), 5e7),
        (
            Grading::Fuller {
                min_diameter_mm: 2.0,
                max_diameter_mm: 16.0,
                exponent: 0.5,
            },
            2e6,
        ),
        (sieve(), 3e6),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = draw_diameters(&g, target, &mut rng);
        let drawn = d.iter().map(|&x| particle_volume(x)).sum::<f64>() / d.len() as f64;
        let estimate = mean_particle_volume(&g);
        assert!(
            (estimate / drawn - 1.0).abs() < 0.03,
            "{g:?}: estimate {estimate} mm^3, drawn mean {drawn} mm^3 over {} particles",
            d.len()
        );
    }
}

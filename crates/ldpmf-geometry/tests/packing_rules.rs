//! Particle placement (formulation.md §1.3): the rejection rules hold for every placed
//! particle, impossible packings fail with requested and achieved fractions.

use ldpmf_geometry::mix::{Grading, draw_diameters, particle_volume};
use ldpmf_geometry::packing::{PackingError, PackingOptions, pack};
use ldpmf_geometry::specimen::*;
use ldpmf_geometry::surface::surface_nodes;
use nalgebra::Point3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn check_rules(s: &dyn Specimen, d0: f64, da: f64, fraction: f64, seed: u64) {
    let surface: Vec<Point3<f64>> = surface_nodes(s, d0)
        .unwrap()
        .iter()
        .map(|p| p.position)
        .collect();
    let g = Grading::Fuller {
        min_diameter_mm: d0,
        max_diameter_mm: da,
        exponent: 0.5,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = draw_diameters(&g, fraction * s.volume(), &mut rng);
    let opts = PackingOptions::default();
    let packing = pack(s, &d, &surface, d0, &opts, &mut rng).unwrap();
    let p = &packing.particles;
    assert_eq!(p.len(), d.len());
    let gap = opts.gap_factor * d0;
    for (i, a) in p.iter().enumerate() {
        assert!(
            s.signed_distance(&a.center) >= 0.5 * a.diameter - 1e-12,
            "particle {i} pokes out"
        );
        for q in &surface {
            assert!((q - a.center).norm() >= 0.5 * a.diameter + 0.55 * d0 - 1e-12);
        }
        for b in &p[..i] {
            let dist = (a.center - b.center).norm();
            assert!(
                dist >= 0.5 * (a.diameter + b.diameter) + gap - 1e-12,
                "overlap {dist}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn no_overlaps_prism(seed in 0u64..1000, fraction in 0.05f64..0.18) {
        check_rules(&Prism::new(120.0, 80.0, 60.0), 6.0, 12.0, fraction, seed);
    }

    #[test]
    fn no_overlaps_notched(seed in 0u64..1000) {
        let s = NotchedPrism {
            origin_mm: [0.0; 3], length_mm: 160.0, width_mm: 60.0, height_mm: 60.0,
            notch_width_mm: 4.0, notch_depth_mm: 15.0, notch_center_x_mm: None,
        };
        check_rules(&s, 6.0, 12.0, 0.2, seed);
    }

    #[test]
    fn no_overlaps_cylinder(seed in 0u64..1000) {
        check_rules(&Cylinder::new(150.0, 40.0), 6.0, 12.0, 0.2, seed);
    }
}

#[test]
fn volume_fraction_too_high_reports_requested_and_achieved() {
    let s = Prism::new(60.0, 60.0, 60.0);
    let surface: Vec<Point3<f64>> = surface_nodes(&s, 6.0)
        .unwrap()
        .iter()
        .map(|p| p.position)
        .collect();
    let g = Grading::Fuller {
        min_diameter_mm: 6.0,
        max_diameter_mm: 12.0,
        exponent: 0.5,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let d = draw_diameters(&g, 0.6 * s.volume(), &mut rng);
    let opts = PackingOptions {
        max_attempts_per_particle: 2000,
        ..PackingOptions::default()
    };
    let e = pack(&s, &d, &surface, 6.0, &opts, &mut rng).unwrap_err();
    match &e {
        PackingError::VolumeFractionTooHigh {
            requested,
            achieved,
            placed,
            total,
            ..
        } => {
            let v: f64 = d.iter().map(|&x| particle_volume(x)).sum();
            assert!((requested - v / s.volume()).abs() < 1e-12);
            assert!(achieved < requested && *achieved > 0.0);
            assert!(placed < total);
        }
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(
        text.contains("volume fraction too high") && text.contains("0.5"),
        "{text}"
    );
}

#[test]
fn particle_larger_than_specimen_is_a_typed_error() {
    let s = Prism::new(100.0, 100.0, 10.0);
    let e = pack(
        &s,
        &[22.0],
        &[],
        10.0,
        &PackingOptions::default(),
        &mut ChaCha8Rng::seed_from_u64(0),
    )
    .unwrap_err();
    assert!(
        matches!(e, PackingError::ParticleDoesNotFit { .. }),
        "{e:?}"
    );
}

#[test]
fn same_seed_same_packing() {
    let s = Prism::new(100.0, 100.0, 100.0);
    let g = Grading::paper();
    let run = || {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let d = draw_diameters(&g, 0.2 * s.volume(), &mut rng);
        pack(&s, &d, &[], 10.0, &PackingOptions::default(), &mut rng).unwrap()
    };
    assert_eq!(run(), run());
}

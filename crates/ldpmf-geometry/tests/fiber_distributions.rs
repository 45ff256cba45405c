//! Fiber count, distributions and inside policies (formulation.md §4.1, issue #3 acceptance
//! "Fibers: count as the formula; isotropic orientations pass a uniformity test; all inside
//! with the reject policy").

use ldpmf_geometry::fiber::{
    DistributionSpec, Fiber, FiberError, FiberSpec, InsidePolicy, Orientation, fiber_count,
    generate_fibers, segment_inside,
};
use ldpmf_geometry::specimen::{NotchedPrism, Prism, Specimen};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Pearson chi-square statistic of `counts` against equal expected counts.
fn chi_square(counts: &[usize]) -> f64 {
    let n: usize = counts.iter().sum();
    let e = n as f64 / counts.len() as f64;
    counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum()
}

/// Chi-square critical value for 19 degrees of freedom at the 0.1 % level (tables).
const CHI2_19_0_001: f64 = 43.82;

/// Bin cos(theta) = d_z in [-1, 1] and phi in [-pi, pi) into 20 bins each.
fn orientation_histograms(dirs: impl Iterator<Item = Vector3<f64>>) -> ([usize; 20], [usize; 20]) {
    let mut hz = [0usize; 20];
    let mut hphi = [0usize; 20];
    for d in dirs {
        let z = ((d.z + 1.0) * 10.0).floor().clamp(0.0, 19.0) as usize;
        let p = ((d.y.atan2(d.x) + PI) / (2.0 * PI) * 20.0)
            .floor()
            .clamp(0.0, 19.0) as usize;
        hz[z] += 1;
        hphi[p] += 1;
    }
    (hz, hphi)
}

#[test]
fn fiber_count_en14651_sf35() {
    // Paper Table 1-2: SF L_f = 50 mm, d_f = 1 mm, SF-35 V_f = 0.45 %; beam 550x150x150 mm.
    let v = 550.0 * 150.0 * 150.0;
    let n = fiber_count(0.0045, v, 1.0, 50.0);
    let a_f = PI * 0.25;
    // The smallest count whose steel volume reaches V_f V (formulation.md §4.1).
    assert!(n as f64 * a_f * 50.0 >= 0.0045 * v);
    assert!((n - 1) as f64 * a_f * 50.0 < 0.0045 * v);
    assert_eq!(n, (4.0 * 0.0045 * v / (PI * 1.0 * 50.0)).ceil() as usize);
    assert_eq!(fiber_count(0.0, v, 1.0, 50.0), 0);
    assert_eq!(fiber_count(0.01, v, 0.0, 50.0), 0);
}

proptest! {
    #[test]
    fn fiber_count_is_ceil_of_the_formula(
        v_f in 1e-4f64..0.05, volume in 1e3f64..1e8, d_f in 0.1f64..2.0, l_f in 5.0f64..80.0
    ) {
        let n = fiber_count(v_f, volume, d_f, l_f);
        let per = PI * d_f * d_f * l_f / 4.0;
        let target = v_f * volume;
        // Allow one ulp-level slack at exact integers.
        prop_assert!(n as f64 * per >= target * (1.0 - 1e-12));
        prop_assert!(n == 0 || ((n - 1) as f64) * per < target * (1.0 + 1e-12));
    }

    #[test]
    fn fiber_new_keeps_its_invariants(
        a in prop::array::uniform3(-100.0f64..100.0), b in prop::array::uniform3(-100.0f64..100.0)
    ) {
        let (a, b) = (Point3::from(a), Point3::from(b));
        if let Some(f) = Fiber::new(a, b) {
            prop_assert!((f.length - (b - a).norm()).abs() <= 1e-12 * (1.0 + f.length));
            prop_assert!((f.direction.norm() - 1.0).abs() < 1e-12);
            prop_assert!((f.point_at(1.0) - b).norm() < 1e-9);
        } else {
            prop_assert!(a == b);
        }
    }
}

#[test]
fn isotropic_direction_sampler_is_uniform_on_the_sphere() {
    let mut r = rng(11);
    let n = 100_000;
    let dirs: Vec<Vector3<f64>> = (0..n)
        .map(|_| Orientation::Isotropic.sample(&mut r))
        .collect();
    let (hz, hphi) = orientation_histograms(dirs.iter().copied());
    let (cz, cphi) = (chi_square(&hz), chi_square(&hphi));
    eprintln!("sampler: chi-square (19 dof) cos(theta) {cz:.2}, phi {cphi:.2}");
    assert!(cz < CHI2_19_0_001, "chi-square on cos(theta): {cz}");
    assert!(cphi < CHI2_19_0_001, "chi-square on phi: {cphi}");
    // E|cos theta| = 1/2, standard deviation of |cos| is 1/sqrt(12).
    let mean_abs = dirs.iter().map(|d| d.z.abs()).sum::<f64>() / n as f64;
    let sigma = (1.0 / 12.0f64).sqrt() / (n as f64).sqrt();
    eprintln!("sampler: mean |cos theta| = {mean_abs:.5} (sigma {sigma:.5})");
    assert!(
        (mean_abs - 0.5).abs() < 4.0 * sigma,
        "mean |cos theta| = {mean_abs}"
    );
}

#[test]
fn isotropic_fibers_in_a_large_prism_are_uniform_and_inside() {
    // L_f / side = 1/50: the bias of rejection at the walls is far below the test's power.
    let prism = Prism::new(500.0, 500.0, 500.0);
    let spec = FiberSpec::isotropic(10.0, 0.5, 0.0);
    let mut spec = spec;
    // About 20 000 fibers.
    spec.volume_fraction = 20_000.0 * PI * 0.25 * 0.25 * 10.0 / prism.volume();
    let fibers = generate_fibers(&spec, &prism, &mut rng(5)).expect("placement");
    assert_eq!(fibers.len(), spec.count(prism.volume()));
    let (hz, hphi) = orientation_histograms(fibers.iter().map(|f| f.direction));
    let (cz, cphi) = (chi_square(&hz), chi_square(&hphi));
    eprintln!(
        "{} placed fibers: chi-square (19 dof) cos(theta) {cz:.2}, phi {cphi:.2}",
        fibers.len()
    );
    assert!(cz < CHI2_19_0_001, "chi-square on cos(theta): {cz}");
    assert!(cphi < CHI2_19_0_001, "chi-square on phi: {cphi}");
    for f in &fibers {
        assert!(prism.contains(&f.a) && prism.contains(&f.b));
        assert!((f.length - 10.0).abs() < 1e-9);
    }
    // Midpoints uniform: chi-square of x in 20 bins.
    let mut hx = [0usize; 20];
    for f in &fibers {
        hx[((f.midpoint().x / 25.0).floor() as usize).min(19)] += 1;
    }
    // Positions near the walls are slightly depleted by rejection (1/50 of the side): a
    // weaker check than for orientations.
    let cx = chi_square(&hx);
    eprintln!("placed fibers: chi-square (19 dof) of midpoint x {cx:.2}");
    assert!(cx < 2.0 * CHI2_19_0_001, "chi-square on x: {cx}");
}

#[test]
fn reject_policy_keeps_every_fiber_inside_the_notched_beam() {
    let beam = NotchedPrism::en14651();
    let spec = FiberSpec::isotropic(50.0, 1.0, 0.0045);
    let fibers = generate_fibers(&spec, &beam, &mut rng(1)).expect("placement");
    assert_eq!(fibers.len(), spec.count(beam.volume()));
    for f in &fibers {
        assert!(segment_inside(&beam, &f.a, &f.b));
        // Dense independent check: 201 points along the fiber.
        for k in 0..=200 {
            let p = f.point_at(k as f64 / 200.0);
            assert!(beam.contains(&p), "fiber {f:?} leaves the beam at {p}");
        }
    }
    // A fiber across the notch has both ends inside but is outside.
    let across = Fiber::new(Point3::new(265.0, 75.0, 5.0), Point3::new(285.0, 75.0, 5.0)).unwrap();
    assert!(beam.contains(&across.a) && beam.contains(&across.b));
    assert!(!segment_inside(&beam, &across.a, &across.b));
}

#[test]
fn trim_policy_cuts_fibers_at_the_surface() {
    let prism = Prism::new(100.0, 100.0, 30.0);
    let mut spec = FiberSpec::isotropic(50.0, 1.0, 0.01);
    spec.inside = InsidePolicy::Trim;
    let fibers = generate_fibers(&spec, &prism, &mut rng(2)).expect("placement");
    assert_eq!(fibers.len(), spec.count(prism.volume()));
    let mut trimmed = 0;
    for f in &fibers {
        assert!(prism.contains(&f.a) && prism.contains(&f.b));
        assert!(f.length <= 50.0 + 1e-9);
        if f.length < 50.0 - 1e-9 {
            trimmed += 1;
            // A cut end lies on the surface (within the bisection tolerance).
            let da = prism.signed_distance(&f.a);
            let db = prism.signed_distance(&f.b);
            assert!(
                da.min(db) < 1e-9,
                "trimmed fiber without an end on the surface"
            );
        }
    }
    // In a 30 mm thick plate most 50 mm fibers are cut.
    assert!(trimmed > fibers.len() / 2, "{trimmed} of {}", fibers.len());
}

#[test]
fn fiber_longer_than_the_specimen_is_a_typed_error() {
    let prism = Prism::new(30.0, 30.0, 30.0);
    let spec = FiberSpec::isotropic(60.0, 1.0, 0.01);
    let err = generate_fibers(&spec, &prism, &mut rng(3)).unwrap_err();
    assert!(matches!(err, FiberError::TooLong { length, .. } if length == 60.0));
    let msg = err.to_string();
    assert!(
        msg.contains("fiber longer than the specimen allows"),
        "{msg}"
    );
    assert!(
        msg.contains("L_f = 60 mm") && msg.contains("prism 30x30x30"),
        "{msg}"
    );

    // Shorter than the diagonal but no draw fits: fibers forced along z in a 5 mm plate.
    let plate = Prism::new(200.0, 200.0, 5.0);
    let mut spec = FiberSpec::isotropic(20.0, 1.0, 0.001);
    spec.distribution = DistributionSpec::Preferred {
        axis: [0.0, 0.0, 1.0],
        kappa: 1e4,
    };
    spec.max_attempts = 200;
    let err = generate_fibers(&spec, &plate, &mut rng(3)).unwrap_err();
    assert!(
        matches!(err, FiberError::TooLong { attempts: 200, .. }),
        "{err}"
    );
}

#[test]
fn invalid_specifications_name_the_field() {
    let prism = Prism::new(100.0, 100.0, 100.0);
    let cases: Vec<(FiberSpec, &str)> = vec![
        (FiberSpec::isotropic(-50.0, 1.0, 0.01), "fibers.length_mm"),
        (FiberSpec::isotropic(50.0, 0.0, 0.01), "fibers.diameter_mm"),
        (
            FiberSpec::isotropic(50.0, 1.0, 1.5),
            "fibers.volume_fraction",
        ),
        (
            FiberSpec::isotropic(50.0, 1.0, f64::NAN),
            "fibers.volume_fraction",
        ),
        (
            FiberSpec {
                distribution: DistributionSpec::Preferred {
                    axis: [0.0, 0.0, 0.0],
                    kappa: 1.0,
                },
                ..FiberSpec::isotropic(50.0, 1.0, 0.01)
            },
            "fibers.distribution.Preferred.axis",
        ),
        (
            FiberSpec {
                distribution: DistributionSpec::Settling {
                    axis: [0.0, 0.0, 1.0],
                    profile: vec![(0.0, 1.0), (0.5, -1.0), (1.0, 1.0)],
                    orientation: Orientation::Isotropic,
                },
                ..FiberSpec::isotropic(50.0, 1.0, 0.01)
            },
            "fibers.distribution.Settling.profile",
        ),
        (
            FiberSpec {
                distribution: DistributionSpec::Clustered {
                    centres: ldpmf_geometry::fiber::ClusterCentres::Random { count: 3 },
                    spread: 0.0,
                    orientation: Orientation::Isotropic,
                },
                ..FiberSpec::isotropic(50.0, 1.0, 0.01)
            },
            "fibers.distribution.Clustered.spread_mm",
        ),
    ];
    for (spec, field) in cases {
        let err = generate_fibers(&spec, &prism, &mut rng(0)).unwrap_err();
        match &err {
            FiberError::InvalidSpec { field: f, .. } => assert_eq!(f, field, "{err}"),
            other => panic!("expected InvalidSpec for {field}, got {other}"),
        }
    }
}

#[test]
fn same_seed_same_fibers_different_seed_different_fibers() {
    let beam = NotchedPrism::en14651();
    let spec = FiberSpec::isotropic(50.0, 1.0, 0.0045);
    let a = generate_fibers(&spec, &beam, &mut rng(42)).unwrap();
    let b = generate_fibers(&spec, &beam, &mut rng(42)).unwrap();
    let c = generate_fibers(&spec, &beam, &mut rng(43)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn preferred_orientation_concentrates_along_the_axis() {
    let prism = Prism::new(400.0, 400.0, 400.0);
    let axis = Vector3::new(1.0, 1.0, 0.0).normalize();
    let moment = |kappa: f64| {
        let spec = FiberSpec {
            distribution: DistributionSpec::Preferred {
                axis: [1.0, 1.0, 0.0],
                kappa,
            },
            ..FiberSpec::isotropic(10.0, 0.5, 0.0)
        };
        let mut spec = spec;
        spec.volume_fraction = 20_000.0 * PI * 0.0625 * 10.0 / prism.volume();
        let f = generate_fibers(&spec, &prism, &mut rng(9)).unwrap();
        f.iter()
            .map(|f| f.direction.dot(&axis).powi(2))
            .sum::<f64>()
            / f.len() as f64
    };
    // E[(axis . d)^2] of the Dimroth-Watson law (numerical integral, see orientation.rs):
    // kappa = 10: 0.8927, kappa = -10: 0.0500, kappa = 0: 1/3.
    let (m10, mm10, m0) = (moment(10.0), moment(-10.0), moment(0.0));
    eprintln!("Watson E[(axis.d)^2]: kappa 10 {m10:.4}, -10 {mm10:.4}, 0 {m0:.4}");
    assert!((m10 - 0.8927).abs() < 0.01);
    assert!((mm10 - 0.0500).abs() < 0.01);
    assert!((m0 - 1.0 / 3.0).abs() < 0.01);
}

#[test]
fn settling_profile_sets_the_depth_density() {
    // Relative density 1.5 at the bottom, 0.5 at the top: a share of
    // int_0^0.5 (1.5 - s) ds / int_0^1 (1.5 - s) ds = 0.625 of the midpoints in the lower half.
    let prism = Prism::new(300.0, 300.0, 300.0);
    let mut spec = FiberSpec {
        distribution: DistributionSpec::Settling {
            axis: [0.0, 0.0, 1.0],
            profile: vec![(0.0, 1.5), (1.0, 0.5)],
            orientation: Orientation::Isotropic,
        },
        inside: InsidePolicy::Trim,
        ..FiberSpec::isotropic(10.0, 0.5, 0.0)
    };
    spec.volume_fraction = 20_000.0 * PI * 0.0625 * 10.0 / prism.volume();
    let f = generate_fibers(&spec, &prism, &mut rng(4)).unwrap();
    let lower = f.iter().filter(|f| f.midpoint().z < 150.0).count() as f64 / f.len() as f64;
    let sigma = (0.625f64 * 0.375 / f.len() as f64).sqrt();
    eprintln!("settling: lower-half share {lower:.4} (expected 0.625, sigma {sigma:.4})");
    assert!(
        (lower - 0.625).abs() < 4.0 * sigma,
        "lower-half share {lower}"
    );
}

#[test]
fn clustered_fibers_gather_about_their_centres() {
    let prism = Prism::new(400.0, 400.0, 400.0);
    let mut spec = FiberSpec {
        distribution: DistributionSpec::Clustered {
            centres: ldpmf_geometry::fiber::ClusterCentres::Given(vec![
                [100.0, 100.0, 100.0],
                [300.0, 300.0, 300.0],
            ]),
            spread: 15.0,
            orientation: Orientation::Isotropic,
        },
        inside: InsidePolicy::Trim,
        ..FiberSpec::isotropic(10.0, 0.5, 0.0)
    };
    spec.volume_fraction = 10_000.0 * PI * 0.0625 * 10.0 / prism.volume();
    let f = generate_fibers(&spec, &prism, &mut rng(6)).unwrap();
    let (c1, c2) = (
        Point3::new(100.0, 100.0, 100.0),
        Point3::new(300.0, 300.0, 300.0),
    );
    let mut near1 = 0usize;
    let mut sum_sq = 0.0;
    for fib in &f {
        let m = fib.midpoint();
        let (d1, d2) = ((m - c1).norm_squared(), (m - c2).norm_squared());
        if d1 < d2 {
            near1 += 1;
        }
        sum_sq += d1.min(d2);
    }
    // E|x - c|^2 = 3 spread^2 for the isotropic normal offset.
    let mean_sq = sum_sq / f.len() as f64;
    eprintln!("clustered: mean squared offset {mean_sq:.1} mm^2 (expected 675), share {near1}");
    assert!((mean_sq / (3.0 * 225.0) - 1.0).abs() < 0.05, "{mean_sq}");
    let share = near1 as f64 / f.len() as f64;
    assert!((share - 0.5).abs() < 0.03, "{share}");
}

#[test]
fn fiber_spec_ron_round_trip_and_unknown_fields() {
    let text = "(length_mm: 50.0, diameter_mm: 1.0, volume_fraction: 0.0045, \
                distribution: Preferred(axis: (0.0, 0.0, 1.0), kappa: 5.0), inside: Trim)";
    let spec: FiberSpec = ron::from_str(text).expect("parse");
    assert_eq!(spec.length, 50.0);
    assert_eq!(spec.inside, InsidePolicy::Trim);
    assert_eq!(spec.max_attempts, 1000);
    let back: FiberSpec = ron::from_str(&ron::to_string(&spec).unwrap()).unwrap();
    assert_eq!(back, spec);
    let minimal: FiberSpec =
        ron::from_str("(length_mm: 40.0, diameter_mm: 0.83, volume_fraction: 0.0074)").unwrap();
    assert_eq!(minimal.distribution, DistributionSpec::Isotropic);
    assert_eq!(minimal.inside, InsidePolicy::Reject);
    for t in [
        "Settling(axis: (0.0, 0.0, 1.0), profile: [(0.0, 1.5), (1.0, 0.5)])",
        "Clustered(centres: Random(count: 4), spread_mm: 20.0, orientation: Watson(axis: (1.0, 0.0, 0.0), kappa: -3.0))",
        "Clustered(centres: Given([(1.0, 2.0, 3.0)]), spread_mm: 20.0)",
        "List(path: \"fibers.csv\")",
    ] {
        let s = format!(
            "(length_mm: 50.0, diameter_mm: 1.0, volume_fraction: 0.01, distribution: {t})"
        );
        let spec: FiberSpec = ron::from_str(&s).unwrap_or_else(|e| panic!("{t}: {e}"));
        spec.validate().expect("valid");
    }
    let typo = "(length_mm: 50.0, diameter_mm: 1.0, volume_fraction: 0.01, lenght: 3.0)";
    let err = ron::from_str::<FiberSpec>(typo).unwrap_err().to_string();
    assert!(err.contains("lenght"), "{err}");
}

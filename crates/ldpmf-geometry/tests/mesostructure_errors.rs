//! Bad input gives typed errors naming the field: volume fraction too high, d0 > da, fiber
//! longer than the specimen allows, degenerate specimen dimensions, unreadable fiber list, a
//! meso-structure too large to hold (lengths in m instead of mm).

use ldpmf_geometry::fiber::{DistributionSpec, FiberError, FiberSpec};
use ldpmf_geometry::mesostructure::*;
use ldpmf_geometry::mix::{Grading, MixDesign, MixError};
use ldpmf_geometry::packing::PackingError;
use ldpmf_geometry::specimen::*;

fn spec() -> MesostructureSpec {
    MesostructureSpec {
        specimen: SpecimenShape::Prism(Prism::new(150.0, 150.0, 150.0)),
        particle_region: None,
        mix: MixDesign::paper(),
        fibers: None,
        seed: 1,
        options: GenerationOptions::default(),
    }
}

#[test]
fn volume_fraction_too_high() {
    let mut s = spec();
    // Little paste, no air, fine grading: v_a0 ~ 0.7.
    s.mix.cement_kg_m3 = 150.0;
    s.mix.water_cement_ratio = 0.3;
    s.mix.air_fraction = 0.0;
    s.mix.grading = Grading::Fuller {
        min_diameter_mm: 2.0,
        max_diameter_mm: 22.0,
        exponent: 0.5,
    };
    s.options.packing.max_attempts_per_particle = 500;
    match Mesostructure::generate(&s) {
        Err(GeometryError::Packing(PackingError::VolumeFractionTooHigh {
            requested,
            achieved,
            ..
        })) => {
            assert!(
                requested > 0.5 && achieved < requested,
                "{requested} {achieved}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn d0_above_da() {
    let mut s = spec();
    s.mix.grading = Grading::Fuller {
        min_diameter_mm: 30.0,
        max_diameter_mm: 22.0,
        exponent: 0.5,
    };
    let e = Mesostructure::generate(&s).unwrap_err();
    assert!(
        matches!(e, GeometryError::Mix(MixError::MinAboveMax { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("d0 > da"));
}

#[test]
fn degenerate_specimen_dimensions() {
    let mut s = spec();
    s.specimen = SpecimenShape::Prism(Prism::new(100.0, -100.0, 100.0));
    let e = Mesostructure::generate(&s).unwrap_err();
    assert!(
        matches!(e, GeometryError::Specimen(SpecimenError::Degenerate { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("specimen.width_mm"));
    // Thinner than the largest particle.
    s.specimen = SpecimenShape::Prism(Prism::new(100.0, 100.0, 15.0));
    let e = Mesostructure::generate(&s).unwrap_err();
    assert!(
        matches!(
            e,
            GeometryError::Packing(PackingError::ParticleDoesNotFit { .. })
        ),
        "{e:?}"
    );
}

#[test]
fn fiber_longer_than_the_specimen_allows() {
    let mut s = spec();
    s.specimen = SpecimenShape::Prism(Prism::new(100.0, 100.0, 30.0));
    s.mix.grading = Grading::Fuller {
        min_diameter_mm: 4.0,
        max_diameter_mm: 8.0,
        exponent: 0.5,
    };
    let mut f = FiberSpec::isotropic(200.0, 1.0, 0.005);
    f.max_attempts = 50;
    s.fibers = Some(f);
    let e = Mesostructure::generate(&s).unwrap_err();
    assert!(
        matches!(e, GeometryError::Fiber(FiberError::TooLong { .. })),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("fiber longer than the specimen allows")
    );
}

#[test]
fn unreadable_fiber_list() {
    let mut s = spec();
    let mut f = FiberSpec::isotropic(50.0, 1.0, 0.005);
    f.distribution = DistributionSpec::List {
        path: "/nonexistent/fibers.csv".into(),
    };
    s.fibers = Some(f);
    let e = Mesostructure::generate(&s).unwrap_err();
    assert!(
        matches!(e, GeometryError::Fiber(FiberError::ListIo { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("/nonexistent/fibers.csv"));
    // A malformed file.
    let dir = std::env::temp_dir().join(format!("ldpmf-bad-list-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("fibers.csv");
    std::fs::write(&path, "x1,y1,z1,x2,y2,z2\n1,2,3,4,five,6\n").unwrap();
    let mut f = FiberSpec::isotropic(50.0, 1.0, 0.005);
    f.distribution = DistributionSpec::List { path: path.clone() };
    s.fibers = Some(f);
    let e = Mesostructure::generate(&s).unwrap_err();
    assert!(
        matches!(e, GeometryError::Fiber(FiberError::ListParse { .. })),
        "{e:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_options() {
    let mut s = spec();
    s.options.surface_spacing_factor = 0.0;
    assert!(matches!(
        Mesostructure::generate(&s),
        Err(GeometryError::Option { .. })
    ));
    let mut s = spec();
    s.options.packing.gap_factor = -1.0;
    assert!(matches!(
        Mesostructure::generate(&s),
        Err(GeometryError::Packing(PackingError::Invalid { .. }))
    ));
}

/// Lengths in m instead of mm: d0 = 0.01 gives about 5e11 particles (the paper's mix in a
/// 150 mm cube has about 1e3). `validate` refuses before anything is drawn; without the check
/// `generate` would try to allocate them.
#[test]
fn grading_in_metres_is_too_large() {
    let mut s = spec();
    s.mix.grading = Grading::Fuller {
        min_diameter_mm: 0.010,
        max_diameter_mm: 0.022,
        exponent: 0.5,
    };
    let e = s.validate().unwrap_err();
    match &e {
        GeometryError::TooLarge {
            field,
            value,
            what,
            estimate,
            limit,
            ..
        } => {
            assert_eq!(field, "mix.grading.min_diameter_mm");
            assert_eq!(*value, 0.010);
            assert_eq!(what, "particles");
            assert!(*estimate > 1e11 && *estimate > *limit, "{e}");
        }
        other => panic!("expected TooLarge, got {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("lengths are mm") && msg.contains("0.01"),
        "{msg}"
    );
    // The paper's grading in the same cube passes the check.
    spec().validate().unwrap();
}

/// The surface count is checked on its own: a 100 m x 100 m plate 30 mm thick with a grading of
/// almost one size (21.99–22 mm) has few particles (about 1e4) but 2e10 mm^2 of skin, about
/// 4e7 surface nodes at a 22 mm spacing.
#[test]
fn surface_too_large() {
    let mut s = spec();
    s.specimen = SpecimenShape::Prism(Prism::new(1e5, 1e5, 30.0));
    s.mix.grading = Grading::Fuller {
        min_diameter_mm: 21.99,
        max_diameter_mm: 22.0,
        exponent: 0.5,
    };
    let e = s.validate().unwrap_err();
    match &e {
        GeometryError::TooLarge {
            field,
            what,
            estimate,
            ..
        } => {
            assert_eq!(field, "mix.grading.min_diameter_mm");
            assert_eq!(what, "surface nodes");
            assert!((3e7..5e7).contains(estimate), "{e}");
        }
        other => panic!("expected TooLarge, got {other}"),
    }
    assert!(e.to_string().contains("surface_spacing_factor"), "{e}");
}

/// Fibers in m: d_f = 0.00055, L_f = 0.035 in a 150 mm cube give about 1.8e12 fibers.
#[test]
fn fibers_in_metres_are_too_many() {
    let mut s = spec();
    s.fibers = Some(FiberSpec::isotropic(0.035, 0.00055, 0.0045));
    let e = s.validate().unwrap_err();
    match &e {
        GeometryError::Fiber(FiberError::InvalidSpec { field, fix, .. }) => {
            assert_eq!(field, "fibers.diameter_mm");
            assert!(fix.contains("lengths are mm") && fix.contains("e12"), "{e}");
        }
        other => panic!("expected the fiber count refused, got {other}"),
    }
    // The same fibers in mm pass.
    s.fibers = Some(FiberSpec::isotropic(35.0, 0.55, 0.0045));
    s.validate().unwrap();
}

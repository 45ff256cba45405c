//! Bad input gives typed errors naming the field: volume fraction too high, d0 > da, fiber
//! longer than the specimen allows, degenerate specimen dimensions, unreadable fiber list.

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

//! Small structural systems for tests, benchmarks and examples (shared by the assembly and
//! driver test suites so that every suite exercises the same specimen).
//!
//! [`hybrid_cube`]: a generated 50 mm LDPM cube (6–12 mm Fuller grading, 25 % air so that it
//! packs; the cross-code specimen material) with an elastic FE block (E 30 GPa, ν 0.2) glued to
//! its x = 50 face through hanging-node ties; LDPM fixed at x = 0, FE fixed at x = 70 mm; loaded
//! through a rigid plate on the top face (x = 15…35 mm) whose governing node moves down by λ
//! (uz, rx and ry of the slaves follow the plate; its rx and ry are free unknowns). Gauges:
//! `u_mm` (the plate's downward displacement) and `spread_mm` (relative u_x of two bottom
//! points 10 mm apart).

use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::mesostructure::{GenerationOptions, Mesostructure, MesostructureSpec};
use ldpmf_geometry::mix::{Grading, MixDesign};
use ldpmf_geometry::specimen::{Prism, SpecimenShape};
use nalgebra::{Point3, Vector3};

use super::{
    EndZones, Gauge, LoadedDof, StructuralSystem, SystemDof, SystemError, SystemNode, SystemPlate,
    SystemSpec,
};
use crate::constraint::DofSet;
use crate::fe::{ElasticMaterial, TieOptions, TieSet, structured_box};
use crate::model::{Dof, Model};

/// The cross-code specimen material (`data/materials/crosscode_specimens.ron`).
pub fn crosscode_params() -> MatrixParams {
    MatrixParams::from_ron_str(include_str!(
        "../../../../data/materials/crosscode_specimens.ron"
    ))
    .unwrap_or_else(|e| unreachable!("the shipped crosscode material parses: {e}"))
}

/// A generated prism `l × w × h` mm (6–12 mm Fuller grading, 25 % air), seed `seed`.
pub fn prism_mesostructure(
    l: f64,
    w: f64,
    h: f64,
    seed: u64,
) -> Result<Mesostructure, ldpmf_geometry::mesostructure::GeometryError> {
    let spec = MesostructureSpec {
        specimen: SpecimenShape::Prism(Prism::new(l, w, h)),
        particle_region: None,
        mix: MixDesign {
            grading: Grading::Fuller {
                min_diameter_mm: 6.0,
                max_diameter_mm: 12.0,
                exponent: 0.5,
            },
            air_fraction: 0.25,
            ..MixDesign::paper()
        },
        fibers: None,
        seed,
        options: GenerationOptions::default(),
    };
    Mesostructure::generate(&spec)
}

/// The meso-structure spec of `data/scenarios/small_notched_test.ron`: a 150 × 60 × 60 mm
/// notched prism (notch 3 × 12 mm), the paper's mix with 6–12 mm Fuller grading, 30 × 0.5 mm
/// isotropic fibers at V_f 1 %, seed 7 (the RON's omitted fields take their serde defaults).
pub fn small_notched_fiber_spec() -> MesostructureSpec {
    MesostructureSpec {
        specimen: SpecimenShape::NotchedPrism(ldpmf_geometry::specimen::NotchedPrism {
            origin_mm: [0.0; 3],
            length_mm: 150.0,
            width_mm: 60.0,
            height_mm: 60.0,
            notch_width_mm: 3.0,
            notch_depth_mm: 12.0,
            notch_center_x_mm: None,
        }),
        particle_region: None,
        mix: MixDesign {
            cement_kg_m3: 357.0,
            water_cement_ratio: 0.49,
            aggregate_cement_ratio: None,
            grading: Grading::Fuller {
                min_diameter_mm: 6.0,
                max_diameter_mm: 12.0,
                exponent: 0.5,
            },
            ..MixDesign::paper()
        },
        fibers: Some(ldpmf_geometry::fiber::FiberSpec::isotropic(30.0, 0.5, 0.01)),
        seed: 7,
        options: GenerationOptions::default(),
    }
}

/// A notch-opening field for the small notched prism: the halves x < 75 mm and x > 75 mm
/// pulled apart along x by `a` mm (smoothly, over 10 mm about the notch plane), with a little
/// shear along z; no rotations.
pub fn notch_opening(nodes: &[Point3<f64>], a: f64) -> Vec<crate::kinematics::NodeDofs> {
    nodes
        .iter()
        .map(|p| {
            let s = ((p.x - 75.0) / 5.0).tanh();
            crate::kinematics::NodeDofs::new(
                Vector3::new(0.5 * a * s, 0.0, 0.1 * a * s),
                Vector3::zeros(),
            )
        })
        .collect()
}

/// The hybrid cube system of the module doc, meso-structure seed `seed`.
pub fn hybrid_cube(seed: u64) -> Result<StructuralSystem, SystemError> {
    let meso = prism_mesostructure(50.0, 50.0, 50.0, seed)?;
    let nodes: Vec<_> = meso.nodes.iter().map(|n| n.position).collect();
    let model = Model::new(&nodes, &meso.tetrahedra, &meso.facets, crosscode_params())?;
    let x = model.nodes.clone();
    let mesh = structured_box(
        Point3::new(50.0, 0.0, 0.0),
        Point3::new(70.0, 50.0, 50.0),
        [2, 4, 4],
        ElasticMaterial::new(30_000.0, 0.2, 2.4e-9)?,
    )?;
    let slaves: Vec<(usize, Point3<f64>)> = (0..x.len())
        .filter(|&i| (x[i].x - 50.0).abs() < 1e-9)
        .map(|i| (i, x[i]))
        .collect();
    let ties = TieSet::locate(&mesh, &slaves, &TieOptions::default())?;
    let mut spec = SystemSpec::default();
    for (i, p) in x.iter().enumerate() {
        if p.x.abs() < 1e-9 {
            for d in [Dof::Ux, Dof::Uy, Dof::Uz] {
                spec.fixed.push(SystemDof::new(SystemNode::Ldpm(i), d));
            }
        }
    }
    for (i, p) in mesh.nodes().iter().enumerate() {
        if (p.x - 70.0).abs() < 1e-9 {
            for d in [Dof::Ux, Dof::Uy, Dof::Uz] {
                spec.fixed.push(SystemDof::new(SystemNode::Fe(i), d));
            }
        }
    }
    let top: Vec<SystemNode> = (0..x.len())
        .filter(|&i| (x[i].z - 50.0).abs() < 1e-9 && x[i].x > 15.0 && x[i].x < 35.0)
        .map(SystemNode::Ldpm)
        .collect();
    spec.governing.push(Point3::new(25.0, 25.0, 50.0));
    spec.plates.push(SystemPlate {
        governing: 0,
        slaves: top,
        dofs: DofSet {
            uz: true,
            rx: true,
            ry: true,
            ..Default::default()
        },
    });
    for d in [Dof::Ux, Dof::Uy, Dof::Rz] {
        spec.fixed.push(SystemDof::new(SystemNode::Governing(0), d));
    }
    let uz = SystemDof::new(SystemNode::Governing(0), Dof::Uz);
    spec.loaded.push(LoadedDof {
        dof: uz,
        weight: -1.0,
    });
    spec.gauges.push(Gauge::single("u_mm", uz, -1.0));
    spec.gauges.push(Gauge::ldpm_relative(
        "spread_mm",
        &x,
        &Point3::new(20.0, 25.0, 0.0),
        &Point3::new(30.0, 25.0, 0.0),
        &Vector3::x(),
    )?);
    StructuralSystem::new(model, Some(EndZones { mesh, ties }), spec)
}

/// Runs `f` in a rayon pool of one thread and in one of two (the determinism tests: results
/// must be the same bits for any thread count).
pub fn one_and_two_threads<T: Send>(
    f: impl Fn() -> T + Sync,
) -> Result<(T, T), rayon::ThreadPoolBuildError> {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map(|pool| pool.install(&f))
    };
    Ok((run(1)?, run(2)?))
}

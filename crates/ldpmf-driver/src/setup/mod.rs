//! Test set-ups (issue #6, #7): from a meso-structure and a test description to a
//! [`ldpmf_assembly::system::StructuralSystem`] (supports, loading pattern, gauges, FE end
//! zones).
//!
//! * [`beam`]: the notched three-point-bending beam of EN 14651 (formulation.md §5.1, paper
//!   §3): two rigid support strips (pin + roller, statically determinate), a rigid loading
//!   strip at the top of mid-span driven by the load factor (u_z = −λ mm), the CMOD gauge at the
//!   notch mouth, optional elastic FE end zones tied to an LDPM mid-span block.
//! * [`panel`]: the round panel of ASTM C1550 / paper §6 (formulation.md §5.2): three rigid
//!   pivot pads at 120°, a rigid central loading disc (u_z = −λ mm), the central deflection.
//! * [`elastic`]: the linear elastic response of a system (sparse Cholesky of the elastic K),
//!   used to check a set-up before a nonlinear run.
//!
//! Conventions shared by both set-ups (units mm, N): every support or loading device is a rigid
//! plate ([`SystemPlate`]) whose governing node sits at the centre of the contact area; the
//! governing DOFs that no slave depends on (e.g. the rotation of a strip whose slaves lie on one
//! line) are *inert* and fixed ([`inert_governing_dofs`]): fixing them constrains nothing. The
//! reaction of a fixed governing DOF is the virtual work of the slaves' internal forces,
//! R_k = Σ_s Σ_d (∂z_{s,d}/∂z_{g,k}) F_{s,d} ([`Reaction`], [`plate_reaction`]).

pub mod beam;
pub mod elastic;
pub mod panel;

use std::path::{Path, PathBuf};

use ldpmf_assembly::constraint::{DofSet, rigid_row};
use ldpmf_assembly::fe::FeError;
use ldpmf_assembly::model::{Dof, Model, ModelError};
use ldpmf_assembly::nalgebra::{Point3, Vector3};
use ldpmf_assembly::system::{
    StructuralSystem, SystemDof, SystemError, SystemNode, SystemPlate, SystemSpec,
};
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::mesostructure::{Mesostructure, RegionBox};

pub use beam::{BeamSystem, BeamTest, FeEndZones, TieRotation, build_beam};
pub use elastic::{ElasticResponse, elastic_response};
pub use panel::{PanelSystem, PanelTest, PlateRotation, build_panel};

/// A governing-node DOF is treated as unreferenced (inert) when the largest weight any slave
/// gives it is at or below this (1 for translations, a lever arm in mm for rotations).
pub const INERT_WEIGHT: f64 = 1e-9;

/// Errors of the test set-ups; each names the field (as written in a test file, e.g.
/// `beam.span_mm`), the bad value and the fix.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A value of the test description is out of range.
    #[error("{origin}`{field}` = {value}: {fix}")]
    Field {
        /// The file (with a trailing ": ") or empty.
        origin: String,
        /// The field path, e.g. `beam.end_zones.fe_length_mm`.
        field: String,
        /// The value given.
        value: f64,
        /// What is wrong and what to write instead.
        fix: String,
    },
    /// The meso-structure is not of the shape the test needs.
    #[error("{test} needs a {expected} specimen, but the meso-structure is a {found}; {fix}")]
    WrongSpecimen {
        /// The test.
        test: &'static str,
        /// The shape it needs.
        expected: &'static str,
        /// The shape found.
        found: String,
        /// How to fix it.
        fix: &'static str,
    },
    /// The meso-structure's particle region does not match what the test needs.
    #[error(
        "the meso-structure was generated with particle_region = {found}, but this test needs \
         {expected}; generate it from the spec returned by {helper} (the test decides the \
         particle region)"
    )]
    RegionMismatch {
        /// What the test needs (printed [`RegionBox`], or `None`).
        expected: String,
        /// What the meso-structure has (printed).
        found: String,
        /// The helper that makes the right spec.
        helper: &'static str,
    },
    /// A support, loading device or gauge found no node to act on.
    #[error("no {kind} nodes found for the {what}; fix `{field}`: {fix}")]
    NoNodes {
        /// "LDPM" or "FE".
        kind: &'static str,
        /// The device, with its position.
        what: String,
        /// The field that sets its size.
        field: &'static str,
        /// How to fix it.
        fix: String,
    },
    /// The test file cannot be read.
    #[error("test file {path}: cannot read it: {source}; check the path")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The test file is not valid RON for the test.
    #[error(
        "test file {path}, line {line}, column {column}: {message}. Fix: see \
         docs/design/setups.md for the format (unknown fields are not allowed)"
    )]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser found.
        message: String,
    },
    /// The elastic stiffness is not positive definite (an unknown has no stiffness).
    #[error(
        "the elastic stiffness of the set-up is not positive definite ({message}): some unknown \
         has no stiffness (a rigid-body mode not removed, or a floating node); check the \
         supports"
    )]
    NotPositiveDefinite {
        /// faer's message.
        message: String,
    },
    /// The LDPM model cannot be built (boxed: the error is large).
    #[error("LDPM model: {0}")]
    Model(Box<ModelError>),
    /// The FE end zone cannot be built.
    #[error("FE end zone: {0}")]
    Fe(Box<FeError>),
    /// The structural system rejected the definitions.
    #[error("structural system: {0}")]
    System(Box<SystemError>),
}

impl From<ModelError> for SetupError {
    fn from(e: ModelError) -> Self {
        SetupError::Model(Box::new(e))
    }
}

impl From<FeError> for SetupError {
    fn from(e: FeError) -> Self {
        SetupError::Fe(Box::new(e))
    }
}

impl From<SystemError> for SetupError {
    fn from(e: SystemError) -> Self {
        SetupError::System(Box::new(e))
    }
}

/// A region for the error messages: `(min_mm: .., max_mm: ..)` or `None`.
pub(crate) fn region_text(r: &Option<RegionBox>) -> String {
    match r {
        Some(b) => format!("(min_mm: {:?}, max_mm: {:?})", b.min_mm, b.max_mm),
        None => "None (the whole specimen)".to_string(),
    }
}

/// A support reaction: Σ w_k F_k over component DOFs (F = internal forces of the parts at the
/// last evaluated state, N), e.g. the vertical reaction of a support strip. At equilibrium it
/// is the force the support exerts on the specimen (positive along the DOF).
#[derive(Debug, Clone, PartialEq)]
pub struct Reaction {
    /// Name (CSV column header), e.g. `reaction_left_n`.
    pub name: String,
    /// Terms (component DOF, weight).
    pub terms: Vec<(SystemDof, f64)>,
}

/// The LDPM model of a meso-structure (all its nodes, tetrahedra and facets) with the matrix
/// material `params` (formulation.md §2, §3). Fibers are not attached: call
/// [`Model::attach_fibers`] on the system's model when needed.
pub fn model_of(meso: &Mesostructure, params: MatrixParams) -> Result<Model, SetupError> {
    let nodes: Vec<Point3<f64>> = meso.nodes.iter().map(|n| n.position).collect();
    Ok(Model::new(&nodes, &meso.tetrahedra, &meso.facets, params)?)
}

/// The governing DOFs of `plate` (governing node at `x_g`, mm) that no slave depends on: the
/// largest |∂z_slave/∂z_g,k| over the slaves (positions `slave_pos`, mm) and the tied DOFs is
/// at or below [`INERT_WEIGHT`]. Such a DOF carries no stiffness; fixing it constrains nothing.
pub fn inert_governing_dofs(
    plate: &SystemPlate,
    x_g: &Point3<f64>,
    slave_pos: &[Point3<f64>],
) -> Vec<Dof> {
    let mut max_w = [0.0f64; 6];
    for xs in slave_pos {
        let arm: Vector3<f64> = xs - x_g;
        for d in plate.dofs.iter() {
            let row = rigid_row(&arm, d);
            for (k, m) in max_w.iter_mut().enumerate() {
                *m = m.max(row[k].abs());
            }
        }
    }
    Dof::ALL
        .iter()
        .zip(max_w)
        .filter(|(_, w)| *w <= INERT_WEIGHT)
        .map(|(d, _)| *d)
        .collect()
}

/// The reaction conjugate to governing DOF `k` of a rigid plate: R = Σ_s Σ_d rigid_row(x_s −
/// x_g, d)\[k\] F_{s,d} (virtual work; [`ldpmf_assembly::constraint::rigid_row`]).
pub fn plate_reaction(
    name: &str,
    plate: &SystemPlate,
    x_g: &Point3<f64>,
    slave_pos: &[Point3<f64>],
    k: Dof,
) -> Reaction {
    let mut terms = Vec::new();
    for (s, xs) in plate.slaves.iter().zip(slave_pos) {
        let arm: Vector3<f64> = xs - x_g;
        for d in plate.dofs.iter() {
            let w = rigid_row(&arm, d)[k.offset()];
            if w != 0.0 {
                terms.push((SystemDof::new(*s, d), w));
            }
        }
    }
    Reaction {
        name: name.to_string(),
        terms,
    }
}

/// Internal forces of every part at the displacements of the system's last evaluation
/// ([`StructuralSystem::trial_residual`]), stacked as z (N, N mm; zero on governing nodes).
/// Re-evaluates the LDPM trial forces at the same state (the trial states are rewritten with
/// the same values; nothing is committed).
pub fn component_forces(sys: &mut StructuralSystem) -> Result<Vec<f64>, SetupError> {
    let lay = *sys.layout();
    let mut fz = vec![0.0; lay.len()];
    let u = sys.ldpm_displacements().to_vec();
    let mut f = vec![ldpmf_assembly::kinematics::NodeLoad::ZERO; u.len()];
    sys.model.trial_forces(&u, &mut f)?;
    for (n, l) in f.iter().enumerate() {
        fz[6 * n..6 * n + 3].copy_from_slice(l.force.as_slice());
        fz[6 * n + 3..6 * n + 6].copy_from_slice(l.moment.as_slice());
    }
    if let Some(ez) = &sys.end_zones {
        let u_fe = sys.fe_displacements();
        let mut f_fe = vec![Vector3::zeros(); u_fe.len()];
        let mut ws = ez.mesh.workspace();
        ez.mesh.internal_forces(u_fe, &mut f_fe, &mut ws)?;
        let off = lay.fe_offset();
        for (m, v) in f_fe.iter().enumerate() {
            fz[off + 3 * m..off + 3 * m + 3].copy_from_slice(v.as_slice());
        }
    }
    Ok(fz)
}

/// Values of `reactions` (N) at the system's last evaluated state ([`component_forces`]).
pub fn reaction_values(
    sys: &mut StructuralSystem,
    reactions: &[Reaction],
) -> Result<Vec<f64>, SetupError> {
    let fz = component_forces(sys)?;
    let lay = *sys.layout();
    let mut out = Vec::with_capacity(reactions.len());
    for r in reactions {
        let mut s = 0.0;
        for (d, w) in &r.terms {
            s += w * fz[lay.index(d, &r.name)?];
        }
        out.push(s);
    }
    Ok(out)
}

/// A rigid plate being assembled: its slaves with their positions (mm).
#[derive(Debug, Clone)]
pub(crate) struct PlateBuilder {
    pub plate: SystemPlate,
    pub x_g: Point3<f64>,
    pub slave_pos: Vec<Point3<f64>>,
}

impl PlateBuilder {
    /// Adds the governing node to `spec` and returns the builder of its plate. The governing
    /// node sits at the nominal centre `x_g`, except in a coordinate in which all slaves share
    /// one value (a single row of nodes, a face): there it takes that value. A support whose
    /// slaves lie on one line then has no lever arm about that line, its rotation about it is
    /// inert (fixed), and the device cannot rock as a mechanism (a pin 0.4 mm beside its one row
    /// of nodes would let the beam rotate freely about the other support).
    pub fn new(
        spec: &mut SystemSpec,
        x_g: Point3<f64>,
        slaves: Vec<(SystemNode, Point3<f64>)>,
        dofs: DofSet,
    ) -> Self {
        let governing = spec.governing.len();
        let mut x_g = x_g;
        if let Some((_, first)) = slaves.first() {
            for k in 0..3 {
                let (lo, hi) = slaves
                    .iter()
                    .fold((first[k], first[k]), |(lo, hi), (_, p)| {
                        (lo.min(p[k]), hi.max(p[k]))
                    });
                if hi - lo <= INERT_WEIGHT {
                    x_g[k] = 0.5 * (lo + hi);
                }
            }
        }
        spec.governing.push(x_g);
        let (nodes, pos): (Vec<_>, Vec<_>) = slaves.into_iter().unzip();
        Self {
            plate: SystemPlate {
                governing,
                slaves: nodes,
                dofs,
            },
            x_g,
            slave_pos: pos,
        }
    }

    /// The governing DOF `d`.
    pub fn dof(&self, d: Dof) -> SystemDof {
        SystemDof::new(SystemNode::Governing(self.plate.governing), d)
    }

    /// Pushes the plate into `spec`, fixing `fixed` and every inert governing DOF that is not
    /// in `fixed` or `loaded`.
    pub fn finish(self, spec: &mut SystemSpec, fixed: &[Dof], loaded: &[Dof]) -> Reaction0 {
        let inert = inert_governing_dofs(&self.plate, &self.x_g, &self.slave_pos);
        for d in Dof::ALL {
            if fixed.contains(&d) || (inert.contains(&d) && !loaded.contains(&d)) {
                spec.fixed.push(self.dof(d));
            }
        }
        let out = Reaction0 {
            plate: self.plate.clone(),
            x_g: self.x_g,
            slave_pos: self.slave_pos,
        };
        spec.plates.push(self.plate);
        out
    }
}

/// What is kept of a finished plate to build its reactions.
#[derive(Debug, Clone)]
pub(crate) struct Reaction0 {
    pub plate: SystemPlate,
    pub x_g: Point3<f64>,
    pub slave_pos: Vec<Point3<f64>>,
}

impl Reaction0 {
    /// The reaction conjugate to governing DOF `k` ([`plate_reaction`]).
    pub fn reaction(&self, name: &str, k: Dof) -> Reaction {
        plate_reaction(name, &self.plate, &self.x_g, &self.slave_pos, k)
    }
}

/// RON options of the test files (the scenario reader's: `implicit_some`,
/// `unwrap_variant_newtypes`).
pub(crate) fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

/// Parses RON `text` as a `T`; `origin` names the file in errors.
pub(crate) fn parse_ron<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &Path,
) -> Result<T, SetupError> {
    ron_options()
        .from_str(text)
        .map_err(|e: ron::error::SpannedError| SetupError::Parse {
            path: origin.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
}

/// Reads the file at `path`.
/// Reads a test-description file (`T` = [`BeamTest`] or [`PanelTest`]) and checks its
/// intrinsic ranges with `validate`; every error names the file.
pub(crate) fn read_test_file<T: serde::de::DeserializeOwned>(
    path: &Path,
    validate: impl Fn(&T) -> Result<(), SetupError>,
) -> Result<T, SetupError> {
    let text = read_text(path)?;
    let t: T = parse_ron(&text, path)?;
    validate(&t).map_err(|e| with_origin(e, path))?;
    Ok(t)
}

pub(crate) fn read_text(path: &Path) -> Result<String, SetupError> {
    std::fs::read_to_string(path).map_err(|source| SetupError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// A finite, positive check: `Err(Field)` naming `field` otherwise.
pub(crate) fn positive(field: &str, value: f64, fix: &str) -> Result<(), SetupError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SetupError::Field {
            origin: String::new(),
            field: field.to_string(),
            value,
            fix: format!("give a finite length > 0 mm ({fix})"),
        })
    }
}

/// Adds the file name to a [`SetupError::Field`] (other errors unchanged).
pub(crate) fn with_origin(e: SetupError, path: &Path) -> SetupError {
    match e {
        SetupError::Field {
            field, value, fix, ..
        } => SetupError::Field {
            origin: format!("test file {}: ", path.display()),
            field,
            value,
            fix,
        },
        other => other,
    }
}

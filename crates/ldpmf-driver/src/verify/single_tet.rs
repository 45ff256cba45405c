//! Verification: the 14 single-tetrahedron cases of the LDPM cross-code benchmark
//! (`single-tet/` of `ldpm-crosscode`, BSD-3, Concrete-Chrono-Development/concrete-calibration)
//! against the Abaqus VUEL, OAS and Chrono.
//!
//! Each case prescribes the six DOFs of the four nodes of one tetrahedron (`bcs.csv`,
//! `amplitude.csv`); we replay that motion with the kinematics of `ldpmf-assembly`
//! (formulation.md §2) and the matrix law of `ldpmf-constitutive` (§3) and compare the 12
//! facets' stresses (and strains) and the nodal reactions with the reference histories:
//!
//! * where the VUEL result exists (`abaqus_facets.csv`, `abaqus_nodes.csv`: all cases except
//!   2 and 4 of both geometries), with it, tolerance [`VUEL_TOLERANCE`];
//! * otherwise with OAS (normal stress and shear magnitude, OAS's tangent axes differ; Pa) and
//!   Chrono (same N, M, L axes as Abaqus), tolerance [`OTHER_CODE_TOLERANCE`].
//!
//! The measure is the relative RMS: RMS of the difference over the reference's output times
//! divided by the peak |reference| of that facet and component (0 where the peak is below
//! 1e-6). `cargo xtask verify single-tet` runs it on the full data, `cargo test` on the trimmed
//! copy in `data/single-tet/`.

mod compare;
mod input;
mod reference;
mod replay;

use std::path::{Path, PathBuf};

pub use compare::{
    ComparisonRow, Reference, ZERO_PEAK, compare_facets, compare_nodes, history_csv, rel_rms,
    summary, to_csv,
};
pub use input::{Amplitude, PrescribedDof, PrescribedMotion, TetFacet, TetGeometry, read_params};
pub use reference::{Table, read_text};
pub use replay::{FacetLaw, FacetSample, LdpmLaw, Sample, VolumetricMeasure, replay};

/// Tolerance on rel_rms against the Abaqus VUEL (task acceptance: 1 %).
pub const VUEL_TOLERANCE: f64 = 0.01;
/// Tolerance on rel_rms against OAS and Chrono where the VUEL result is absent (2 %).
pub const OTHER_CODE_TOLERANCE: f64 = 0.02;
/// Default largest replay step, s (the Abaqus increment was 2.5e-5 s).
pub const DEFAULT_MAX_STEP_S: f64 = 2.5e-5;

/// Errors of the single-tet verification: each names the file and what to fix.
#[derive(Debug, thiserror::Error)]
pub enum SingleTetError {
    /// A file could not be read.
    #[error("{path}: cannot read ({source}); check the path (pass --data DIR to the xtask)")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line could not be parsed.
    #[error("{path}, line {line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A material parameter is missing or not admissible.
    #[error("{path}: parameter `{name}` = {value}: {fix}")]
    Param {
        /// The `params.csv`.
        path: PathBuf,
        /// Parameter name.
        name: String,
        /// Bad value (NaN when missing).
        value: f64,
        /// How to fix it.
        fix: String,
    },
    /// A reference table lacks a column the comparison needs.
    #[error("{path}: column `{column}` is missing; use the benchmark's (or data/'s) file as is")]
    MissingColumn {
        /// The table.
        path: PathBuf,
        /// Column name.
        column: String,
    },
    /// The Workbench geometry is unusable.
    #[error("Workbench geometry in {dir}: {message}")]
    Geometry {
        /// Folder.
        dir: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The case's tetrahedron is degenerate (its four nodes are nearly coplanar).
    #[error(
        "Workbench geometry in {dir}: the tetrahedron of nodes {nodes:?} (0-based rows of \
         {nodes_file}) is unusable: {source}"
    )]
    Tetrahedron {
        /// Case folder.
        dir: PathBuf,
        /// The Workbench nodes file the coordinates come from.
        nodes_file: PathBuf,
        /// The tetrahedron's node indices (0-based rows of `nodes_file`).
        nodes: [usize; 4],
        /// What is wrong with it (boxed: it holds the node coordinates).
        source: Box<ldpmf_assembly::tetrahedron::TetrahedronError>,
    },
    /// A case folder has no reference to compare with.
    #[error("{dir}: no reference file (abaqus_facets.csv, oas_facets.csv, chrono_facets.csv)")]
    NoReference {
        /// Case folder.
        dir: PathBuf,
    },
}

/// The two tetrahedra of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TetShape {
    /// Unit-edge regular tetrahedron, diameters 0.6 mm.
    Regular,
    /// Irregular tetrahedron, volume 1.291667 mm³.
    Irregular,
}

impl TetShape {
    /// Folder name (`regular`, `irregular`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Regular => "regular",
            Self::Irregular => "irregular",
        }
    }
}

/// One of the 14 cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CaseId {
    /// Tetrahedron.
    pub shape: TetShape,
    /// Load case 1..=7.
    pub case: u8,
}

impl CaseId {
    /// All 14 cases, regular first.
    pub fn all() -> Vec<Self> {
        [TetShape::Regular, TetShape::Irregular]
            .into_iter()
            .flat_map(|shape| (1..=7).map(move |case| Self { shape, case }))
            .collect()
    }

    /// The case folder under the benchmark root (`<root>/single-tet/<shape>/case<N>`) or under
    /// the repository copy `data/` (same layout).
    pub fn dir(self, root: &Path) -> PathBuf {
        root.join("single-tet")
            .join(self.shape.name())
            .join(format!("case{}", self.case))
    }
}

/// Options of a verification run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Largest replay step, s.
    pub max_step_s: f64,
    /// Also compare with OAS and Chrono where the VUEL result exists (rows then carry the
    /// 2 % tolerance; by default only the gating references are compared).
    pub all_references: bool,
    /// Volumetric strain measure (finite by default; linearized only to show its effect).
    pub volumetric: VolumetricMeasure,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_step_s: DEFAULT_MAX_STEP_S,
            all_references: false,
            volumetric: VolumetricMeasure::Finite,
        }
    }
}

/// The geometry folder of a case: the case folder if it holds the Workbench files (benchmark
/// layout), else its parent (the repository's `data/single-tet/<shape>/`).
fn geometry_dir(case_dir: &Path) -> PathBuf {
    let has_nodes = std::fs::read_dir(case_dir)
        .map(|it| {
            it.filter_map(Result::ok)
                .any(|e| e.file_name().to_string_lossy().ends_with("-data-nodes.dat"))
        })
        .unwrap_or(false);
    if has_nodes {
        case_dir.to_path_buf()
    } else {
        case_dir
            .parent()
            .map_or_else(|| case_dir.to_path_buf(), Path::to_path_buf)
    }
}

/// Loaded inputs of one case.
#[derive(Debug, Clone)]
pub struct CaseInputs {
    /// Which case.
    pub id: CaseId,
    /// Case folder.
    pub dir: PathBuf,
    /// The tetrahedron.
    pub geometry: TetGeometry,
    /// The prescribed motion.
    pub motion: PrescribedMotion,
    /// The law with the case's parameters.
    pub law: LdpmLaw,
}

impl CaseInputs {
    /// Reads the case under `root` (benchmark root or `data/`).
    pub fn load(root: &Path, id: CaseId) -> Result<Self, SingleTetError> {
        let dir = id.dir(root);
        let geometry = TetGeometry::read(&geometry_dir(&dir))?;
        let motion = PrescribedMotion::read(&dir.join("bcs.csv"), &dir.join("amplitude.csv"))?;
        let params = read_params(&dir.join("params.csv"))?;
        let law = LdpmLaw::new(params, &geometry);
        Ok(Self {
            id,
            dir,
            geometry,
            motion,
            law,
        })
    }
}

/// Runs one case against its references and returns the comparison rows.
pub fn verify_case(
    root: &Path,
    id: CaseId,
    options: &Options,
) -> Result<Vec<ComparisonRow>, SingleTetError> {
    let inputs = CaseInputs::load(root, id)?;
    verify_loaded(&inputs, &inputs.law, options)
}

/// Runs a loaded case with a given facet law (the LDPM law, or e.g. an elastic law in tests).
pub fn verify_loaded(
    inputs: &CaseInputs,
    law: &impl FacetLaw,
    options: &Options,
) -> Result<Vec<ComparisonRow>, SingleTetError> {
    let dir = &inputs.dir;
    let g = inputs.id.shape.name();
    let c = inputs.id.case;
    let has_vuel = dir.join(Reference::Abaqus.file()).is_file();
    let mut plan: Vec<(Reference, f64)> = Vec::new();
    if has_vuel {
        plan.push((Reference::Abaqus, VUEL_TOLERANCE));
        if dir.join(Reference::AbaqusNodes.file()).is_file() {
            plan.push((Reference::AbaqusNodes, VUEL_TOLERANCE));
        }
    }
    if !has_vuel || options.all_references {
        for r in [Reference::Oas, Reference::Chrono] {
            if dir.join(r.file()).is_file() {
                plan.push((r, OTHER_CODE_TOLERANCE));
            }
        }
    }
    if plan.is_empty() {
        return Err(SingleTetError::NoReference { dir: dir.clone() });
    }
    let mut rows = Vec::new();
    for (reference, tolerance) in plan {
        let table = Table::read(&dir.join(reference.file()))?;
        let times = table.times()?;
        let ours = replay(
            &inputs.geometry,
            &inputs.motion,
            law,
            &times,
            options.max_step_s,
            options.volumetric,
        );
        let new = match reference {
            Reference::AbaqusNodes => compare_nodes(&table, &ours, g, c, tolerance)?,
            _ => compare_facets(&table, reference, &ours, g, c, tolerance)?,
        };
        rows.extend(new);
    }
    Ok(rows)
}

//! Scenario files (RON): specimen, particle region, mix, fibers, seed and generation options
//! of one simulation (issue #3). Later issues add the test and solver settings as further
//! fields of [`Scenario`] (each with `#[serde(default)]` so that existing files stay valid).
//!
//! A scenario file (lengths in mm, mix quantities in kg/m^3):
//!
//! ```ron
//! (
//!     description: "EN 14651 beam, paper mix, SF-35",
//!     specimen: NotchedPrism(length_mm: 550, width_mm: 150, height_mm: 150,
//!                            notch_width_mm: 4, notch_depth_mm: 25),
//!     mix: (cement_kg_m3: 357, water_cement_ratio: 0.49, aggregate_cement_ratio: 5.02,
//!           grading: Fuller(min_diameter_mm: 10, max_diameter_mm: 22, exponent: 0.5)),
//!     fibers: (length_mm: 50, diameter_mm: 1, volume_fraction: 0.0045),
//!     seed: 1,
//! )
//! ```
//!
//! Parsing is strict: an unknown field is an error (`deny_unknown_fields`), and every error
//! names the file, the line and column or the field, the bad value and the fix. The RON
//! extensions `implicit_some` (write `fibers: (...)` for `Some(...)`) and
//! `unwrap_variant_newtypes` (write `Prism(length_mm: ...)` for `Prism((length_mm: ...))`)
//! are on.

use std::path::{Path, PathBuf};

use ldpmf_geometry::fiber::FiberSpec;
use ldpmf_geometry::mesostructure::{
    GenerationOptions, GeometryError, MesostructureSpec, RegionBox,
};
use ldpmf_geometry::mix::MixDesign;
use ldpmf_geometry::specimen::SpecimenShape;
use serde::{Deserialize, Serialize};

/// One simulation scenario, as read from a RON file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text for the reader.
    #[serde(default)]
    pub description: String,
    /// The specimen (mm).
    pub specimen: SpecimenShape,
    /// The box (mm) in which particles are generated; the rest of the specimen is left to
    /// finite elements (a later issue ties them). Leave out for the whole specimen.
    #[serde(default)]
    pub particle_region: Option<RegionBox>,
    /// The mix design (paper Table 3; formulation.md §1.1).
    pub mix: MixDesign,
    /// The fibers; leave out for plain concrete. A fiber list path is relative to the
    /// scenario file.
    #[serde(default)]
    pub fibers: Option<FiberSpec>,
    /// Seed of every random draw (sizes, positions, fibers).
    pub seed: u64,
    /// Generation options (surface spacing, placement rules, sliver threshold).
    #[serde(default)]
    pub generation: GenerationOptions,
}

/// Errors of reading a scenario file; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("scenario file {path}: cannot read it: {source}; check the path")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid RON for a scenario (syntax, unknown or missing field, wrong type).
    #[error(
        "scenario file {path}, line {line}, column {column}: {message}. Fix: see \
         data/scenarios/*.ron for the format (unknown fields are not allowed)"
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
    /// The values are out of range.
    #[error("scenario file {path}: {source}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the field and the fix.
        source: Box<GeometryError>,
    },
}

fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

impl Scenario {
    /// Reads, parses and validates the scenario file at `path`. A relative fiber-list path
    /// is taken relative to the file's directory and made absolute
    /// ([`ldpmf_geometry::fiber::FiberSpec::with_base_dir`]), so that the scenario written back
    /// out (`ldpmf generate`'s `out/scenario.ron`) reads the same list from any folder.
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut scenario = Scenario::from_ron_str(&text, path)?;
        if let Some(f) = scenario.fibers.take() {
            let dir = path.parent().unwrap_or(Path::new("."));
            scenario.fibers = Some(f.with_base_dir(dir));
        }
        scenario.validate(path)?;
        Ok(scenario)
    }

    /// Parses scenario text; `origin` names it in errors. Does not validate the values.
    pub fn from_ron_str(text: &str, origin: &Path) -> Result<Scenario, ScenarioError> {
        ron_options()
            .from_str(text)
            .map_err(|e: ron::error::SpannedError| ScenarioError::Parse {
                path: origin.to_path_buf(),
                line: e.span.start.line,
                column: e.span.start.col,
                message: e.code.to_string(),
            })
    }

    /// Checks every value (without generating); `origin` names the file in errors.
    pub fn validate(&self, origin: &Path) -> Result<(), ScenarioError> {
        self.mesostructure_spec()
            .validate()
            .map(|_| ())
            .map_err(|source| ScenarioError::Invalid {
                path: origin.to_path_buf(),
                source: Box::new(source),
            })
    }

    /// What the geometry crate needs to generate the meso-structure.
    pub fn mesostructure_spec(&self) -> MesostructureSpec {
        MesostructureSpec {
            specimen: self.specimen.clone(),
            particle_region: self.particle_region,
            mix: self.mix.clone(),
            fibers: self.fibers.clone(),
            seed: self.seed,
            options: self.generation,
        }
    }

    /// The scenario as RON text (the same extensions as the reader), e.g. to store next to
    /// the results.
    pub fn to_ron_string(&self) -> Result<String, ron::Error> {
        ron_options().to_string_pretty(self, ron::ser::PrettyConfig::default())
    }
}

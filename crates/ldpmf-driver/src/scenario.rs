//! Scenario files (RON): specimen, particle region, mix, fibers, seed and generation options
//! of one simulation (issue #3); the matrix and fiber materials, the test set-up, the solver
//! and the outputs of `ldpmf run` (issue #7). Every field added after issue #3 is optional
//! (`#[serde(default)]`), so older files stay valid.
//!
//! Run fields (docs/user-guide.md):
//!
//! ```ron
//! (
//!     // ... specimen, mix, fibers, seed as above ...
//!     material: "../materials/paper_table3.ron",   // matrix (default: this path)
//!     fiber_material: "../fibers/sf.ron",          // required with `fibers` for a run
//!     test: Beam(span_mm: 500, end_zones: (fe_length_mm: 200)),  // or Panel(...)
//!     solver: QuasiStatic(control: Cmod, target_mm: 4.0, options: (tolerance: 1e-3)),
//!     // or: solver: Explicit(control: Cmod, target_mm: 4.0, loading_rate_mm_per_s: 2.0),
//!     outputs: (fpz_at_mm: [0.1, 1.0], vtu_at_mm: [0.1, 1.0]),
//! )
//! ```
//!
//! Paths (`material`, `fiber_material`, a fiber list) are relative to the scenario file's
//! folder and are made absolute by [`Scenario::from_file`].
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

use crate::postprocess::fpz::FpzThresholds;
use crate::quasi_static::QuasiStaticOptions;
use crate::setup::{BeamTest, PanelTest};

/// The default matrix material, relative to the scenario file's folder: the paper's Table 3
/// (`data/materials/paper_table3.ron` for a scenario in `data/scenarios/`).
pub const DEFAULT_MATERIAL: &str = "../materials/paper_table3.ron";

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
    /// Matrix parameters (RON of `MatrixParams`, formulation.md §3), relative to the scenario
    /// file's folder; `None`: [`DEFAULT_MATERIAL`] (paper Table 3).
    #[serde(default)]
    pub material: Option<PathBuf>,
    /// Fiber parameters (RON of `FiberParams`, formulation.md §4; paper Tables 1, 4), relative
    /// to the scenario file's folder, e.g. `../fibers/sf.ron`. Required by `ldpmf run` when
    /// `fibers` is given.
    #[serde(default)]
    pub fiber_material: Option<PathBuf>,
    /// The test set-up; `None`: the default test of the specimen (EN 14651 beam for a
    /// notched prism, ASTM C1550 round panel for a cylinder).
    #[serde(default)]
    pub test: Option<TestSpec>,
    /// The solver; `None`: quasi-static with the default control of the test
    /// ([`SolverSpec::default_for`]).
    #[serde(default)]
    pub solver: Option<SolverSpec>,
    /// What `ldpmf run` writes besides the curve and the tables.
    #[serde(default)]
    pub outputs: Outputs,
}

/// The test set-up of a run (formulation.md §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TestSpec {
    /// EN 14651 three-point bending of a notched prism (formulation.md §5.1).
    Beam(BeamTest),
    /// ASTM C1550 round panel on three pivots (formulation.md §5.2).
    Panel(PanelTest),
}

/// The gauge that drives a quasi-static run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Control {
    /// Crack mouth opening displacement of a beam, mm (EN 14651).
    Cmod,
    /// Load-point deflection of a beam or central deflection of a panel, mm.
    Deflection,
}

impl Control {
    /// The name in the files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Control::Cmod => "Cmod",
            Control::Deflection => "Deflection",
        }
    }
}

/// Quasi-static run: the control gauge, its final value and the solver options
/// ([`QuasiStaticOptions`]; its `control_gauge` and `target_mm` are set from `control` and
/// `target_mm` here and must be left out of `options`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuasiStaticRun {
    /// The control gauge.
    pub control: Control,
    /// Final value of the control gauge, mm (> 0).
    pub target_mm: f64,
    /// Solver options (defaults: [`QuasiStaticOptions::default`]).
    #[serde(default)]
    pub options: QuasiStaticOptions,
}

/// Explicit dynamic run (formulation.md §2; the paper's solver; docs/design/explicit-run.md):
/// the loading device (the loading strip of a beam, the loading disc of a panel; the load
/// factor λ, mm) moves down at `loading_rate_mm_per_s` after a linear velocity ramp of
/// `ramp_s`, and the run ends when the `control` gauge reaches `target_mm`
/// (`crate::explicit_system::ExplicitSystemSolver`, central differences with the FE end
/// zones). Only `control` and `target_mm` are required, e.g.
/// `Explicit(control: Cmod, target_mm: 4.0)` or
/// `Explicit(control: Cmod, target_mm: 0.5, loading_rate_mm_per_s: 5.0,
/// target_time_step_s: 1e-6, record_every: ControlMm(0.005))`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplicitRun {
    /// The gauge whose final value ends the run.
    pub control: Control,
    /// Final value of the control gauge, mm (> 0).
    pub target_mm: f64,
    /// Speed of the loading device after the ramp, mm/s (> 0; default
    /// [`DEFAULT_EXPLICIT_RATE_MM_PER_S`]).
    #[serde(default = "default_explicit_rate")]
    pub loading_rate_mm_per_s: f64,
    /// Duration of the linear velocity ramp from rest to the loading rate, s (>= 0; default
    /// [`DEFAULT_EXPLICIT_RAMP_S`]): λ = v t² / (2 t_r) while t < t_r, then v (t − t_r / 2).
    #[serde(default = "default_explicit_ramp")]
    pub ramp_s: f64,
    /// Selective mass scaling to this time step, s (> 0); `None`: physical masses and the
    /// stable step of the mesh (docs/design/explicit-system.md).
    #[serde(default)]
    pub target_time_step_s: Option<f64>,
    /// Mass-proportional damping coefficient c, 1/s (>= 0; default 0: none).
    #[serde(default)]
    pub damping_per_s: f64,
    /// Fraction of the stable step used, in (0, 1] (default 0.9).
    #[serde(default = "default_explicit_safety")]
    pub safety: f64,
    /// When a state is written to the curve; `None`: every `target_mm / 400` of the control
    /// gauge ([`DEFAULT_EXPLICIT_RECORDS`] records over the run). States at the output values
    /// (`outputs.fpz_at_mm`, `outputs.vtu_at_mm`, `outputs.fibers_at_mm`) and at the target are
    /// always recorded.
    #[serde(default)]
    pub record_every: Option<RecordEvery>,
    /// Safety limit on the number of time steps (> 0; default
    /// [`DEFAULT_EXPLICIT_MAX_STEPS`]); a run that reaches it stops with a message and keeps
    /// what it recorded.
    #[serde(default = "default_explicit_max_steps")]
    pub max_steps: u64,
}

/// When an explicit run writes a state to the curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RecordEvery {
    /// Every k time steps (k > 0).
    Steps(u64),
    /// Every Δ mm of the control gauge (first step at or beyond each multiple of Δ; Δ > 0).
    ControlMm(f64),
}

/// Default speed of the loading device of an explicit run, mm/s. The paper's EN 14651 beam
/// (span 500 mm, 150 x 150 mm) has its first bending mode near 1 kHz (simply supported
/// Euler–Bernoulli estimate, E ≈ 35 GPa, ρ = 2.4e-9 t/mm³; docs/design/explicit-run.md); at
/// 2 mm/s the load-point deflection at the peak (≈ 0.05 mm) is reached after ≈ 25 ms, some 25
/// periods, so inertia forces stay below 1 % of the load.
pub const DEFAULT_EXPLICIT_RATE_MM_PER_S: f64 = 2.0;
/// Default velocity ramp of an explicit run, s (the cross-code TPB deck's 2 ms; about two
/// periods of the paper beam's first bending mode).
pub const DEFAULT_EXPLICIT_RAMP_S: f64 = 2e-3;
/// Default number of recorded states of an explicit run (`record_every: None`).
pub const DEFAULT_EXPLICIT_RECORDS: f64 = 400.0;
/// Default step limit of an explicit run.
pub const DEFAULT_EXPLICIT_MAX_STEPS: u64 = 20_000_000;

fn default_explicit_rate() -> f64 {
    DEFAULT_EXPLICIT_RATE_MM_PER_S
}

fn default_explicit_ramp() -> f64 {
    DEFAULT_EXPLICIT_RAMP_S
}

fn default_explicit_safety() -> f64 {
    0.9
}

fn default_explicit_max_steps() -> u64 {
    DEFAULT_EXPLICIT_MAX_STEPS
}

impl ExplicitRun {
    /// The recording rule of the run: the given one or every `target_mm /`
    /// [`DEFAULT_EXPLICIT_RECORDS`] mm of the control gauge.
    pub fn record_rule(&self) -> RecordEvery {
        self.record_every.unwrap_or(RecordEvery::ControlMm(
            self.target_mm / DEFAULT_EXPLICIT_RECORDS,
        ))
    }

    /// Checks the explicit settings (not `target_mm`, checked with the quasi-static one);
    /// the error is (field, value, what is wrong and the fix).
    pub fn check(&self) -> Result<(), (String, String, String)> {
        let bad =
            |f: &str, v: String, fix: &str| Err((format!("solver.Explicit.{f}"), v, fix.into()));
        let r = self.loading_rate_mm_per_s;
        if !(r.is_finite() && r > 0.0) {
            return bad(
                "loading_rate_mm_per_s",
                r.to_string(),
                "give the speed of the loading device in mm/s, finite and > 0 (default 2.0), \
                 or leave it out",
            );
        }
        if !(self.ramp_s.is_finite() && self.ramp_s >= 0.0) {
            return bad(
                "ramp_s",
                self.ramp_s.to_string(),
                "give the velocity ramp in s, finite and >= 0 (default 0.002; 0: start at full \
                 speed)",
            );
        }
        if let Some(dt) = self.target_time_step_s
            && !(dt.is_finite() && dt > 0.0)
        {
            return bad(
                "target_time_step_s",
                dt.to_string(),
                "give the time step of the mass scaling in s, finite and > 0 (e.g. 1e-6), or \
                 leave it out for the physical masses",
            );
        }
        if !(self.damping_per_s.is_finite() && self.damping_per_s >= 0.0) {
            return bad(
                "damping_per_s",
                self.damping_per_s.to_string(),
                "give the mass-proportional damping in 1/s, finite and >= 0 (default 0: none)",
            );
        }
        if !(self.safety > 0.0 && self.safety <= 1.0) {
            return bad(
                "safety",
                self.safety.to_string(),
                "give the fraction of the stable step in (0, 1] (default 0.9)",
            );
        }
        match self.record_every {
            Some(RecordEvery::Steps(0)) => {
                return bad(
                    "record_every",
                    "Steps(0)".into(),
                    "give a number of steps > 0, e.g. Steps(100), or ControlMm(0.01)",
                );
            }
            Some(RecordEvery::ControlMm(d)) if !(d.is_finite() && d > 0.0) => {
                return bad(
                    "record_every",
                    format!("ControlMm({d})"),
                    "give a control-gauge interval in mm, finite and > 0, e.g. ControlMm(0.01)",
                );
            }
            _ => {}
        }
        if self.max_steps == 0 {
            return bad(
                "max_steps",
                "0".into(),
                "give a step limit > 0 (default 20000000), or leave it out",
            );
        }
        Ok(())
    }
}

/// The solver of a run.
// One per run, read once: the size of the quasi-static variant's options costs nothing, and
// boxing it would only burden every scenario match.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SolverSpec {
    /// Path-following quasi-static solver (`crate::quasi_static`).
    QuasiStatic(QuasiStaticRun),
    /// Explicit dynamics (`crate::explicit_system`; docs/design/explicit-run.md).
    Explicit(ExplicitRun),
}

/// Default final CMOD of a beam run, mm (EN 14651 reads f_R,4 at 3.5 mm).
pub const DEFAULT_BEAM_TARGET_CMOD_MM: f64 = 4.0;
/// Default final central deflection of a panel run, mm (ASTM C1550 energy to 40 mm).
pub const DEFAULT_PANEL_TARGET_DEFLECTION_MM: f64 = 40.0;

impl SolverSpec {
    /// The default solver of a test: quasi-static, CMOD to
    /// [`DEFAULT_BEAM_TARGET_CMOD_MM`] for a beam, central deflection to
    /// [`DEFAULT_PANEL_TARGET_DEFLECTION_MM`] for a panel.
    pub fn default_for(test: &TestSpec) -> SolverSpec {
        let (control, target_mm) = match test {
            TestSpec::Beam(_) => (Control::Cmod, DEFAULT_BEAM_TARGET_CMOD_MM),
            TestSpec::Panel(_) => (Control::Deflection, DEFAULT_PANEL_TARGET_DEFLECTION_MM),
        };
        SolverSpec::QuasiStatic(QuasiStaticRun {
            control,
            target_mm,
            options: QuasiStaticOptions::default(),
        })
    }
}

fn default_fpz_at() -> Vec<f64> {
    vec![0.1, 1.0]
}

/// Outputs of `ldpmf run` (docs/user-guide.md). Values of the control gauge in mm; each output
/// is taken at the first converged step at or beyond the value (first passage).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// Control values (mm) at which a VTU snapshot is written (the last step always is).
    #[serde(default = "default_fpz_at")]
    pub vtu_at_mm: Vec<f64>,
    /// Control values (mm) at which the fracture process zone is analysed (paper Table 7:
    /// CMOD 0.1 and 1.0 mm).
    #[serde(default = "default_fpz_at")]
    pub fpz_at_mm: Vec<f64>,
    /// Write no VTU file at all.
    #[serde(default)]
    pub no_vtu: bool,
    /// Fibers within this distance of the crack plane are counted (mm); `None`: the largest
    /// aggregate size d_a.
    #[serde(default)]
    pub crack_half_width_mm: Option<f64>,
    /// Crossings opening less than this do not belong to the crack (mm).
    #[serde(default = "default_min_opening")]
    pub crack_min_opening_mm: f64,
    /// FPZ selection thresholds. `None` (default): the paper's combined stress >= 0.2 MPa and
    /// tension only, and a power threshold of [`Outputs::fpz_power_fraction_of_peak`] times
    /// the largest facet power at the step of the peak load of the same run (the paper's
    /// 0.001 J/s "equals to 1.24 % of the maximum" of its plain beam, §5; an absolute power
    /// depends on the loading rate, which the paper does not give, so 0.001 J/s at the EN 14651
    /// rate selects no facet). `Some`: these thresholds as given, e.g.
    /// `(min_power_j_per_s: 0.001, min_combined_stress_mpa: 0.2, tension_only: true)`.
    #[serde(default)]
    pub fpz_thresholds: Option<FpzThresholds>,
    /// Control values (mm) at which the fibers bridging the crack are counted per band
    /// (`fibers_bands_at.csv`; beams with fibers; default [0.8], the CMOD of the paper's
    /// Fig. 6). The last converged step is always counted (`fibers_bands.csv`).
    #[serde(default = "default_fibers_at")]
    pub fibers_at_mm: Vec<f64>,
    /// FPZ of the LDPM-F facet (default true): the fiber bridging acts in parallel with the
    /// matrix on a facet (Jin et al. 2016, §2: the crack-bridging forces of the fibers that
    /// cross a facet are added and act in parallel with the LDPM law), so a facet's stress is
    /// the matrix traction plus Σ P_f / A and its dissipation the matrix's plus its crossings'.
    /// `false`: the matrix alone (what the runs before 2026-12-14 wrote).
    #[serde(default = "default_true")]
    pub fpz_with_fibers: bool,
    /// Fraction of the largest facet power at the peak-load step that a facet must dissipate
    /// to be in the FPZ when `fpz_thresholds` is `None` (default 0.0124, paper §5).
    #[serde(default = "default_fpz_power_fraction")]
    pub fpz_power_fraction_of_peak: f64,
}

/// The paper's FPZ power threshold as a fraction of the largest facet power at the peak
/// (Jin et al. 2016, §5: 0.001 J/s "equals to 1.24 % of the maximum").
pub const FPZ_POWER_FRACTION_OF_PEAK: f64 = 0.0124;

fn default_fibers_at() -> Vec<f64> {
    vec![0.8]
}

fn default_fpz_power_fraction() -> f64 {
    FPZ_POWER_FRACTION_OF_PEAK
}

fn default_true() -> bool {
    true
}

fn default_min_opening() -> f64 {
    0.01
}

impl Default for Outputs {
    fn default() -> Self {
        Self {
            vtu_at_mm: default_fpz_at(),
            fpz_at_mm: default_fpz_at(),
            no_vtu: false,
            crack_half_width_mm: None,
            crack_min_opening_mm: default_min_opening(),
            fpz_thresholds: None,
            fibers_at_mm: default_fibers_at(),
            fpz_power_fraction_of_peak: FPZ_POWER_FRACTION_OF_PEAK,
            fpz_with_fibers: true,
        }
    }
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
    /// A run field is out of range or names a file that cannot be used.
    #[error("scenario file {path}: `{field}` = {value}: {fix}")]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, e.g. `solver.QuasiStatic.target_mm`.
        field: String,
        /// The value given (printed).
        value: String,
        /// What is wrong and the fix.
        fix: String,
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
        let dir = path.parent().unwrap_or(Path::new("."));
        if let Some(f) = scenario.fibers.take() {
            scenario.fibers = Some(f.with_base_dir(dir));
        }
        let material = scenario
            .material
            .take()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_MATERIAL));
        scenario.material = Some(absolute(dir, &material));
        if let Some(m) = scenario.fiber_material.take() {
            scenario.fiber_material = Some(absolute(dir, &m));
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

    /// The test of a run: the given one, or the default test of the specimen (EN 14651 beam
    /// for a notched prism, round panel for a cylinder); `origin` names the file in errors.
    pub fn test_or_default(&self, origin: &Path) -> Result<TestSpec, ScenarioError> {
        if let Some(t) = &self.test {
            return Ok(t.clone());
        }
        match &self.specimen {
            SpecimenShape::NotchedPrism(_) => Ok(TestSpec::Beam(BeamTest::default())),
            SpecimenShape::Cylinder(_) => Ok(TestSpec::Panel(PanelTest::default())),
            SpecimenShape::Prism(_) => Err(ScenarioError::Field {
                path: origin.to_path_buf(),
                field: "test".into(),
                value: "None".into(),
                fix: "a plain prism has no default test; use a NotchedPrism (EN 14651 beam) or \
                      a Cylinder (round panel) specimen"
                    .into(),
            }),
        }
    }

    /// The solver of a run for `test`: the given one or [`SolverSpec::default_for`].
    pub fn solver_or_default(&self, test: &TestSpec) -> SolverSpec {
        self.solver
            .clone()
            .unwrap_or_else(|| SolverSpec::default_for(test))
    }

    /// Checks the fields `ldpmf run` needs beyond generation (material files present, fibers
    /// with their material, the test fits the specimen, targets and output values positive);
    /// `origin` names the file in errors. Call after [`Scenario::from_file`] (paths resolved).
    pub fn validate_for_run(&self, origin: &Path) -> Result<(), ScenarioError> {
        let field = |field: &str, value: String, fix: String| ScenarioError::Field {
            path: origin.to_path_buf(),
            field: field.to_string(),
            value,
            fix,
        };
        let material = self
            .material
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_MATERIAL));
        if !material.is_file() {
            return Err(field(
                "material",
                format!("{:?}", material.display().to_string()),
                format!(
                    "no such file; give the matrix parameters RON relative to the scenario's \
                     folder (e.g. \"{DEFAULT_MATERIAL}\"), or leave `material` out when \
                     data/materials/ is next to the scenario's folder"
                ),
            ));
        }
        if self.fibers.is_some() {
            match &self.fiber_material {
                None => {
                    return Err(field(
                        "fiber_material",
                        "None".into(),
                        "the scenario has `fibers`; give their parameters, e.g. \
                         `fiber_material: \"../fibers/sf.ron\"` (steel) or \"../fibers/ms2.ron\" \
                         (polystyrene), relative to the scenario's folder"
                            .into(),
                    ));
                }
                Some(p) if !p.is_file() => {
                    return Err(field(
                        "fiber_material",
                        format!("{:?}", p.display().to_string()),
                        "no such file; give the FiberParams RON relative to the scenario's \
                         folder, e.g. \"../fibers/sf.ron\""
                            .into(),
                    ));
                }
                Some(_) => {}
            }
        }
        let test = self.test_or_default(origin)?;
        match (&test, &self.specimen) {
            (TestSpec::Beam(_), SpecimenShape::NotchedPrism(_)) => {}
            (TestSpec::Panel(_), SpecimenShape::Cylinder(_)) => {}
            (TestSpec::Beam(_), s) => {
                return Err(field(
                    "test",
                    "Beam(...)".into(),
                    format!(
                        "the EN 14651 beam test needs a NotchedPrism specimen, found {}; change \
                         `specimen` or use `test: Panel(...)` for a cylinder",
                        shape_name(s)
                    ),
                ));
            }
            (TestSpec::Panel(_), s) => {
                return Err(field(
                    "test",
                    "Panel(...)".into(),
                    format!(
                        "the round-panel test needs a Cylinder specimen, found {}; change \
                         `specimen` or use `test: Beam(...)` for a notched prism",
                        shape_name(s)
                    ),
                ));
            }
        }
        let (name, control, target) = match self.solver_or_default(&test) {
            SolverSpec::QuasiStatic(q) => {
                let d = QuasiStaticOptions::default();
                if q.options.target_mm != d.target_mm || q.options.control_gauge != d.control_gauge
                {
                    return Err(field(
                        "solver.QuasiStatic.options.target_mm/control_gauge",
                        format!("{}/{}", q.options.target_mm, q.options.control_gauge),
                        "leave them out of `options`: write `control: Cmod` (or Deflection) \
                         and `target_mm` next to `options`"
                            .into(),
                    ));
                }
                if let Err((f, v, fix)) = q.options.check_peak_increment_ratio() {
                    return Err(field(
                        &format!("solver.QuasiStatic.options.{f}"),
                        v,
                        fix.into(),
                    ));
                }
                if let Err((f, v, fix)) = q.options.dynamic_bridge.validate() {
                    return Err(field(
                        &format!("solver.QuasiStatic.options.{f}"),
                        v,
                        fix.into(),
                    ));
                }
                ("QuasiStatic", q.control, q.target_mm)
            }
            SolverSpec::Explicit(e) => {
                if let Err((f, v, fix)) = e.check() {
                    return Err(field(&f, v, fix));
                }
                ("Explicit", e.control, e.target_mm)
            }
        };
        if !(target.is_finite() && target > 0.0) {
            return Err(field(
                &format!("solver.{name}.target_mm"),
                target.to_string(),
                "give the final value of the control gauge in mm, finite and > 0 (e.g. 4.0 \
                 for CMOD, 40.0 for a panel deflection)"
                    .into(),
            ));
        }
        if matches!(test, TestSpec::Panel(_)) && control == Control::Cmod {
            return Err(field(
                &format!("solver.{name}.control"),
                "Cmod".into(),
                "a round panel has no CMOD; use `control: Deflection`".into(),
            ));
        }
        for (fname, values) in [
            ("outputs.vtu_at_mm", &self.outputs.vtu_at_mm),
            ("outputs.fpz_at_mm", &self.outputs.fpz_at_mm),
            ("outputs.fibers_at_mm", &self.outputs.fibers_at_mm),
        ] {
            if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(field(
                    fname,
                    v.to_string(),
                    "give control-gauge values in mm, finite and > 0".into(),
                ));
            }
        }
        if let Some(h) = self.outputs.crack_half_width_mm
            && !(h.is_finite() && h > 0.0)
        {
            return Err(field(
                "outputs.crack_half_width_mm",
                h.to_string(),
                "give a half-width > 0 mm, or leave it out (d_a)".into(),
            ));
        }
        let m = self.outputs.crack_min_opening_mm;
        if !(m.is_finite() && m >= 0.0) {
            return Err(field(
                "outputs.crack_min_opening_mm",
                m.to_string(),
                "give an opening >= 0 mm (default 0.01)".into(),
            ));
        }
        let f = self.outputs.fpz_power_fraction_of_peak;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(field(
                "outputs.fpz_power_fraction_of_peak",
                f.to_string(),
                "give a fraction in (0, 1] (default 0.0124, the paper's 1.24 %)".into(),
            ));
        }
        Ok(())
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

/// `p` relative to `dir` unless absolute.
fn absolute(dir: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        let joined = dir.join(p);
        std::path::absolute(&joined).unwrap_or(joined)
    }
}

fn shape_name(s: &SpecimenShape) -> &'static str {
    match s {
        SpecimenShape::NotchedPrism(_) => "a NotchedPrism",
        SpecimenShape::Prism(_) => "a Prism",
        SpecimenShape::Cylinder(_) => "a Cylinder",
    }
}

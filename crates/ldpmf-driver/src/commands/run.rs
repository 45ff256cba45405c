//! `ldpmf run SCENARIO.ron [--seed N] [--out DIR] [--threads N] [--target-mm X]` (issue #7):
//! generates the meso-structure, attaches the fibers, builds the test set-up (EN 14651 beam or
//! round panel, `crate::setup`), runs the quasi-static solver (`crate::quasi_static`) or the
//! explicit one (`crate::explicit_system`, `solver: Explicit(...)`; docs/design/explicit-run.md)
//! and post-processes (`crate::postprocess`). Both solvers feed one record path (`Record`:
//! load, gauges, energies and the solver's own columns) into the same outputs. Writes into
//! DIR:
//!
//! | file | content |
//! |---|---|
//! | `scenario.ron` | the scenario as run (paths absolute, seed as used) |
//! | `curve.csv` | per recorded state: step, CMOD (beams), deflection, load, λ, energies; quasi-static: iterations, Krylov iterations, residual; explicit: time, kinetic energy, damping work |
//! | `curve.png`, `curve.svg` | load (kN) against CMOD (beams) or central deflection (panels) |
//! | `en14651.csv`, `en14651.md` | beams: f_L, f_R,1..4 (EN 14651 §9), fib MC2010 class |
//! | `astm_c1550.csv`, `astm_c1550.md` | panels: energy to 5, 10, 20, 40 mm (ASTM C1550) |
//! | `radial_cracks.csv`, `crack_map.png` | panels: the radial cracks of the last state (`postprocess::panel_cracks`) and a plan view of the cracked bottom layer |
//! | `fibers_bands.csv` | beams with fibers: fibers bridging the crack per third of the ligament |
//! | `fibers_bands_at.csv` | beams with fibers: the same at `outputs.fibers_at_mm` (default CMOD 0.8 mm, paper Fig. 6) |
//! | `fpz.csv` | beams: fracture process zone at the chosen CMODs (paper §5, Table 7) |
//! | `snapshots.pvd`, `snapshot_*_{facets,nodes,fe}.vtu` | ParaView series |
//! | `summary.md` | the tables, wall times, solver statistics |
//!
//! Outputs "at" a control value are taken at the first converged step (quasi-static) or the
//! first time step (explicit; that state is always recorded) whose control gauge is at or
//! beyond it (first passage; the step's own value is written next to the asked one).
//! If the solver stops without convergence, everything up to the last converged step is
//! written and [`RunReport::solver_error`] holds the message (the command then fails).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use ldpmf_assembly::constraint::PiecewiseLinear;
use ldpmf_assembly::system::StructuralSystem;
use ldpmf_constitutive::bridging::facet_traction;
use ldpmf_constitutive::fiber::{CrossingStatus, FiberLaw, FiberParams, SideLaw};
use ldpmf_constitutive::frame::FacetVector;
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::mesostructure::Mesostructure;
use ldpmf_geometry::specimen::SpecimenShape;
use ldpmf_geometry::tessellation::Facet;
use ldpmf_geometry::vtk::{self, PvdCollection};

use crate::explicit::{ExplicitOptions, MassScaling};
use crate::explicit_system::{
    ExplicitSystemError, ExplicitSystemSolver, PartMass, constant_rate_history,
};
use crate::history::History;
use crate::plot::{Chart, Series, write_plan_png, write_png, write_svg};
use crate::postprocess::astm_c1550::{self, AstmC1550Result};
use crate::postprocess::en14651::{self, En14651Result};
use crate::postprocess::fiber_bands::{
    CrackFiber, CrackLigament, FiberBandCounts, FiberCrackCrossing, FiberFate, PlaneCounts,
    count_fibers, counts_of, crack_fibers, plane_counts,
};
use crate::postprocess::fpz::{
    FacetDissipation, FpzFacet, FpzOptions, FpzSummary, HeightBanding, LoadingRate, analyse,
};
use crate::postprocess::model_code::{self, VariationKnowledge};
use crate::postprocess::panel_cracks::{
    ANGLE_TOLERANCE_DEG, CrackFacet, CrackPattern, CrackPatternOptions, crack_map,
    find_radial_cracks,
};
use crate::postprocess::{Axis, PointMm};
use crate::quasi_static::{QuasiStaticError, QuasiStaticSolver, SolverStats, StepRecord};
use crate::scenario::{
    Control, ExplicitRun, QuasiStaticRun, RecordEvery, Scenario, ScenarioError, SolverSpec,
    TestSpec,
};
use crate::setup::{
    BeamSystem, PanelSystem, SetupError, beam::beam_mesostructure_spec, build_beam, build_panel,
    panel::panel_mesostructure_spec,
};

/// Arguments of `ldpmf run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file (RON), e.g. data/scenarios/en14651_plain.ron.
    pub scenario: PathBuf,
    /// Replace the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (created if missing); default `runs/<scenario name>`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads and a short-run target.
    #[command(flatten)]
    pub overrides: RunOverrides,
}

/// Options of every run, shared by `ldpmf run` and `ldpmf ensemble`.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct RunOverrides {
    /// Threads per run (default: all cores); the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Replace the solver's final value of the control gauge, mm (e.g. a short run).
    #[arg(long)]
    pub target_mm: Option<f64>,
}

/// How to run a scenario ([`run_scenario_file`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Replace the scenario's seed.
    pub seed: Option<u64>,
    /// Output directory (created if missing).
    pub out_dir: PathBuf,
    /// Threads of the rayon pool (`None`: all cores).
    pub threads: Option<usize>,
    /// Draw a progress bar on stderr (only when stderr is a terminal).
    pub progress: bool,
    /// Replace the solver's `target_mm` (mm; checked like the scenario's).
    pub target_mm: Option<f64>,
}

/// Errors of a run; each names the file or the field and the fix.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario file is wrong.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A material file cannot be read or is invalid.
    #[error("scenario file {scenario}: `{field}` = {file}: {message}")]
    Material {
        /// The scenario file.
        scenario: PathBuf,
        /// `material` or `fiber_material`.
        field: &'static str,
        /// The material file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The meso-structure cannot be generated.
    #[error("scenario file {scenario}: generation failed: {message}")]
    Generation {
        /// The scenario file.
        scenario: PathBuf,
        /// The geometry error.
        message: String,
    },
    /// The test set-up cannot be built.
    #[error("scenario file {scenario}: test set-up: {source}")]
    Setup {
        /// The scenario file.
        scenario: PathBuf,
        /// The set-up error.
        source: Box<SetupError>,
    },
    /// The fibers cannot be attached to the model.
    #[error("scenario file {scenario}: fibers: {message}")]
    Fibers {
        /// The scenario file.
        scenario: PathBuf,
        /// The model error.
        message: String,
    },
    /// The solver cannot start (options, factorization).
    #[error("scenario file {scenario}: solver: {source}")]
    Solver {
        /// The scenario file.
        scenario: PathBuf,
        /// The solver error.
        source: Box<QuasiStaticError>,
    },
    /// The explicit solver cannot start (masses, stable step, options).
    #[error("scenario file {scenario}: explicit solver: {source}")]
    Explicit {
        /// The scenario file.
        scenario: PathBuf,
        /// The solver error.
        source: Box<ExplicitSystemError>,
    },
    /// An explicit setting does not fit the model (e.g. the step limit is below the steps the
    /// run needs).
    #[error("scenario file {scenario}: `{field}` = {value}: {fix}")]
    ExplicitSettings {
        /// The scenario file.
        scenario: PathBuf,
        /// The field, e.g. `solver.Explicit.max_steps`.
        field: &'static str,
        /// The value given (printed).
        value: String,
        /// What is wrong and the fix.
        fix: String,
    },
    /// The solver is not available for this test (kept for callers; no set-up answers it
    /// today).
    #[error("scenario file {scenario}: `solver` = {solver}: {fix}")]
    Unsupported {
        /// The scenario file.
        scenario: PathBuf,
        /// The solver asked for.
        solver: &'static str,
        /// What to do instead.
        fix: &'static str,
    },
    /// The thread pool cannot be built.
    #[error("--threads {threads}: cannot build the thread pool: {message}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// rayon's message.
        message: String,
    },
    /// An output file cannot be written.
    #[error("{path}: cannot write it: {message}; check that the folder is writable")]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

/// Which test was run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TestKind {
    /// EN 14651 beam.
    Beam,
    /// Round panel.
    Panel,
}

/// The fracture process zone at one asked control value.
#[derive(Debug, Clone, PartialEq)]
pub struct FpzRow {
    /// The asked control value, mm.
    pub at_mm: f64,
    /// The control value of the step used, mm (first passage).
    pub control_mm: f64,
    /// The step.
    pub step: usize,
    /// The analysis (`postprocess::fpz`).
    pub summary: FpzSummary,
}

/// The fibers bridging the crack at one asked control value (`outputs.fibers_at_mm`).
#[derive(Debug, Clone, PartialEq)]
pub struct FiberBandsRow {
    /// The asked control value, mm.
    pub at_mm: f64,
    /// The control value of the step used, mm (first passage).
    pub control_mm: f64,
    /// The step.
    pub step: usize,
    /// The counts per band (`postprocess::fiber_bands`).
    pub counts: FiberBandCounts,
}

/// Wall times of a run, s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Meso-structure generation.
    pub generation_s: f64,
    /// Set-up (model, FE end zones, fibers, plates).
    pub setup_s: f64,
    /// Solver set-up (pattern, first factorization).
    pub solver_setup_s: f64,
    /// The steps (including the per-step outputs).
    pub solve_s: f64,
    /// Post-processing and writing.
    pub output_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// Sizes of the run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunSizes {
    /// LDPM nodes.
    pub nodes: usize,
    /// Facets.
    pub facets: usize,
    /// Fibers.
    pub fibers: usize,
    /// Fiber–facet crossings attached to the model.
    pub crossings: usize,
    /// FE nodes (end zones).
    pub fe_nodes: usize,
    /// Unknowns of the system.
    pub unknowns: usize,
    /// Threads used.
    pub threads: usize,
}

/// What a run produced (also written to files).
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Output directory.
    pub out_dir: PathBuf,
    /// The test.
    pub kind: TestKind,
    /// Seed used.
    pub seed: u64,
    /// The curve (`curve.csv`).
    pub curve: History,
    /// Name of the abscissa column of the curve plot and the ensemble (`cmod_mm` or
    /// `deflection_mm`).
    pub abscissa: &'static str,
    /// Beams: EN 14651 (`None` for a run that did not reach CMOD 0.05 mm; see `notes`).
    pub en14651: Option<En14651Result>,
    /// Panels: ASTM C1550.
    pub astm_c1550: Option<AstmC1550Result>,
    /// Panels: the radial cracks of the last state (`postprocess::panel_cracks`, the rules of
    /// `cargo xtask bench-panels`).
    pub radial_cracks: Option<CrackPattern>,
    /// Beams with fibers: fibers bridging the crack at the last converged step.
    pub fiber_bands: Option<FiberBandCounts>,
    /// Beams with fibers: the fibers counted in `fiber_bands`, one row each
    /// (`fibers_crack.csv`), in increasing fiber index.
    pub crack_fibers: Vec<CrackFiber>,
    /// Beams with fibers: the fibers crossing the flat crack plane x = x_c on the ligament,
    /// per band (`fibers_plane.csv`; geometric, [`plane_counts`]).
    pub fiber_plane: Option<PlaneCounts>,
    /// Beams with fibers: fibers bridging the crack at the asked control values that the run
    /// reached (`outputs.fibers_at_mm`).
    pub fiber_bands_at: Vec<FiberBandsRow>,
    /// Beams: the FPZ at the asked CMODs that the run reached.
    pub fpz: Vec<FpzRow>,
    /// Solver statistics.
    pub stats: SolverStats,
    /// Wall times.
    pub timings: Timings,
    /// Sizes.
    pub sizes: RunSizes,
    /// Messages about outputs that could not be made (e.g. a run too short for f_L).
    pub notes: Vec<String>,
    /// The solver's error if it stopped before the target (everything up to the last converged
    /// step is written).
    pub solver_error: Option<String>,
    /// Which solver ran.
    pub solver: SolverKind,
    /// Explicit runs: steps, time step, masses, energy checks (`None` for quasi-static runs,
    /// whose statistics are [`RunReport::stats`]).
    pub explicit: Option<ExplicitStats>,
}

/// The solver of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// `crate::quasi_static` (path following on the control gauge).
    QuasiStatic,
    /// `crate::explicit_system` (central differences, constant loading rate).
    Explicit,
}

/// Statistics of an explicit run (docs/design/explicit-run.md). Energies in N mm.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExplicitStats {
    /// Time steps done.
    pub steps: u64,
    /// Time step Δt, s.
    pub dt_s: f64,
    /// The stable step of the physical masses × safety, s (= Δt without mass scaling).
    pub dt_physical_s: f64,
    /// Mass added by the scaling over the physical translational mass, %.
    pub added_mass_percent: f64,
    /// Mass per part (LDPM, FE materials).
    pub parts: Vec<PartMass>,
    /// Simulated time of the last recorded state, s.
    pub end_time_s: f64,
    /// Speed of the loading device, mm/s.
    pub loading_rate_mm_per_s: f64,
    /// Mean wall time per step, ms.
    pub ms_per_step: f64,
    /// Largest W_kin / W_ext over the records with W_ext >= 1 % of the final W_ext (the
    /// quasi-static check: small means inertia played no part).
    pub kinetic_to_external_max: f64,
    /// W_kin / W_ext at the record of the peak load.
    pub kinetic_to_external_at_peak: f64,
    /// W_kin / W_ext at the last record.
    pub kinetic_to_external_final: f64,
    /// Largest |energy balance error| (`balance_error_percent` of curve.csv) over the records
    /// with W_ext >= 1 % of the final W_ext, %.
    pub balance_error_max_percent: f64,
    /// Energy balance error at the last record, %.
    pub balance_error_final_percent: f64,
}

/// `ldpmf run`.
pub fn run(args: Args) -> crate::CliResult {
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .scenario
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "run".into());
        PathBuf::from("runs").join(stem)
    });
    let settings = RunSettings {
        seed: args.seed,
        out_dir: out,
        threads: args.overrides.threads,
        progress: true,
        target_mm: args.overrides.target_mm,
    };
    let report = run_scenario_file(&args.scenario, &settings)?;
    eprintln!("{}", report.one_line());
    if let Some(e) = report.solver_error {
        return Err(format!(
            "{e}\n(the results up to the last converged step are in {})",
            report.out_dir.display()
        )
        .into());
    }
    Ok(())
}

impl RunReport {
    /// A one-line summary for the terminal.
    pub fn one_line(&self) -> String {
        let steps = self.curve.rows.len();
        let last = self
            .curve
            .values(self.abscissa)
            .and_then(|v| v.last().copied())
            .unwrap_or(0.0);
        let peak = self
            .curve
            .values("load_n")
            .map(|v| v.iter().fold(0.0f64, |a, b| a.max(*b)))
            .unwrap_or(0.0);
        let steps = match &self.explicit {
            Some(x) => format!(
                "{} explicit steps of {:.3e} s ({steps} recorded)",
                x.steps, x.dt_s
            ),
            None => format!("{steps} steps"),
        };
        format!(
            "seed {}: {steps} to {} = {last:.4} mm, peak load {:.1} N, {:.1} s; written to {}",
            self.seed,
            self.abscissa,
            peak,
            self.timings.total_s,
            self.out_dir.display()
        )
    }
}

fn out_err(path: &Path) -> impl Fn(String) -> RunError + '_ {
    move |message| RunError::Output {
        path: path.to_path_buf(),
        message,
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), RunError> {
    std::fs::write(path, text).map_err(|e| out_err(path)(e.to_string()))
}

/// The built test: the system, the control gauge and what the post-processing needs.
enum Built {
    Beam(Box<BeamSystem>),
    Panel(Box<PanelSystem>),
}

impl Built {
    fn system(&mut self) -> &mut StructuralSystem {
        match self {
            Built::Beam(b) => &mut b.system,
            Built::Panel(p) => &mut p.system,
        }
    }
}

/// The solver's own columns of a record.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SolverColumns {
    /// Quasi-static: corrections, Krylov iterations and relative residual of the step.
    QuasiStatic {
        iterations: usize,
        cg_iterations: usize,
        residual: f64,
    },
    /// Explicit: simulated time (s), kinetic energy and damping work (N mm).
    Explicit {
        time_s: f64,
        kinetic_energy: f64,
        damping_work: f64,
    },
}

/// One recorded state of either solver: a row of curve.csv and the state every output "at a
/// control value" is taken from. Energies in N mm, lengths in mm, forces in N.
#[derive(Debug, Clone, Copy)]
struct Record<'a> {
    /// Quasi-static: converged step (1-based); explicit: time-step index n (t = n Δt).
    step: usize,
    /// Load factor λ (mm of the loading pattern).
    lambda: f64,
    /// The load, N.
    reaction_n: f64,
    /// Every gauge, mm.
    gauges: &'a [f64],
    external_work: f64,
    elastic_energy: f64,
    dissipated_energy: f64,
    /// Dissipated since the previous record.
    step_dissipation: f64,
    /// (W_ext − E_el − E_diss [− W_kin − W_damp]) / scale, %.
    balance_error_percent: f64,
    solver: SolverColumns,
}

impl<'a> Record<'a> {
    fn quasi_static(rec: &'a StepRecord) -> Self {
        Record {
            step: rec.step,
            lambda: rec.lambda,
            reaction_n: rec.reaction_n,
            gauges: &rec.gauges,
            external_work: rec.external_work,
            elastic_energy: rec.elastic_energy,
            dissipated_energy: rec.dissipated_energy,
            step_dissipation: rec.step_dissipation,
            balance_error_percent: rec.balance_error_percent(),
            solver: SolverColumns::QuasiStatic {
                iterations: rec.iterations,
                cg_iterations: rec.cg_iterations,
                residual: rec.residual,
            },
        }
    }
}

/// The columns of curve.csv for `solver` (`cmod`: the test has a CMOD gauge).
fn curve_columns(solver: SolverKind, cmod: bool) -> Vec<String> {
    let mut columns: Vec<String> = vec!["step".into()];
    if cmod {
        columns.push("cmod_mm".into());
    }
    let own: &[&str] = match solver {
        SolverKind::QuasiStatic => &["iterations", "krylov_iterations", "residual"],
        SolverKind::Explicit => &["time_s", "kinetic_energy_nmm", "damping_work_nmm"],
    };
    for c in [
        "deflection_mm",
        "load_n",
        "lambda_mm",
        "external_work_nmm",
        "elastic_energy_nmm",
        "dissipated_energy_nmm",
        "step_dissipation_nmm",
        "balance_error_percent",
    ]
    .iter()
    .chain(own)
    {
        columns.push((*c).into());
    }
    columns
}

/// Outputs kept while the solver runs (fed by [`Record`]s of either solver).
struct StepOutputs<'a> {
    out_dir: &'a Path,
    facets: &'a [Facet],
    kind: TestKind,
    control_gauge: usize,
    cmod_gauge: Option<usize>,
    deflection_gauge: usize,
    curve: History,
    /// When curve.csv was last written.
    curve_written: Option<Instant>,
    vtu_at: Vec<f64>,
    vtu_next: usize,
    pvd: PvdCollection,
    snapshot: usize,
    fpz_at: Vec<f64>,
    fpz_next: usize,
    fpz_options: FpzOptions,
    fpz: Vec<FpzRow>,
    /// Beams: the crack ligament of the fiber counts.
    ligament: Option<CrackLigament>,
    fibers_at: Vec<f64>,
    fibers_next: usize,
    fiber_bands_at: Vec<FiberBandsRow>,
    /// Dissipated energy of every facet at the previous record, N mm.
    prev_dissipated: Vec<f64>,
    cur_dissipated: Vec<f64>,
    prev_control: f64,
    /// The FPZ power threshold relative to the peak (`Outputs::fpz_power_fraction_of_peak`),
    /// when the scenario gives no absolute thresholds.
    fpz_relative: Option<f64>,
    /// The FPZ of the LDPM-F facet, matrix + fibers (`Outputs::fpz_with_fibers`).
    fpz_with_fibers: bool,
    /// Largest load so far (N), the largest facet power of that step (J/s) and its control
    /// value (mm).
    peak_load_n: f64,
    peak_max_power_j_per_s: f64,
    peak_control_mm: f64,
    error: Option<RunError>,
    notes: Vec<String>,
    progress: ProgressBar,
    target: f64,
}

/// curve.csv is rewritten during the run at most this often (s of wall time), so that a
/// long run can be followed and a killed one keeps its curve; the final file is complete.
const CURVE_REWRITE_S: f64 = 1.0;

impl StepOutputs<'_> {
    /// The next control value (mm) at which an output (FPZ, VTU, fiber counts) is still due.
    fn next_event_mm(&self) -> Option<f64> {
        [
            self.fpz_at.get(self.fpz_next).copied(),
            self.vtu_at.get(self.vtu_next).copied(),
            self.fibers_at.get(self.fibers_next).copied(),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min)
    }

    /// Records one state (`sys` holds it, committed): curve row, FPZ and VTU outputs whose
    /// control value it reaches first, progress.
    fn on_record(&mut self, rec: &Record, sys: &StructuralSystem) {
        let control = rec.gauges[self.control_gauge];
        let mut row = vec![rec.step as f64];
        if let Some(c) = self.cmod_gauge {
            row.push(rec.gauges[c]);
        }
        row.extend_from_slice(&[
            rec.gauges[self.deflection_gauge],
            rec.reaction_n,
            rec.lambda,
            rec.external_work,
            rec.elastic_energy,
            rec.dissipated_energy,
            rec.step_dissipation,
            rec.balance_error_percent,
        ]);
        match rec.solver {
            SolverColumns::QuasiStatic {
                iterations,
                cg_iterations,
                residual,
            } => row.extend_from_slice(&[iterations as f64, cg_iterations as f64, residual]),
            SolverColumns::Explicit {
                time_s,
                kinetic_energy,
                damping_work,
            } => row.extend_from_slice(&[time_s, kinetic_energy, damping_work]),
        }
        let path = self.out_dir.join("curve.csv");
        let write_now = self
            .curve_written
            .is_none_or(|t| t.elapsed().as_secs_f64() >= CURVE_REWRITE_S);
        let pushed = self.curve.push(row).and_then(|_| {
            if write_now {
                self.curve_written = Some(Instant::now());
                self.curve.write_csv(&path)
            } else {
                Ok(())
            }
        });
        if let Err(e) = pushed {
            self.keep(RunError::Output {
                path,
                message: e.to_string(),
            });
        }
        // Per-facet dissipated energy (matrix, and the fibers in parallel), N mm.
        let model = &sys.model;
        for (d, (s, v)) in self
            .cur_dissipated
            .iter_mut()
            .zip(model.committed_states().iter().zip(&model.facets.volume))
        {
            *d = s.dissipated * v;
        }
        if let (true, Some(fb)) = (self.fpz_with_fibers, model.fibers()) {
            for &f in fb.facets_with_crossings() {
                self.cur_dissipated[f] += fb.committed_facet_dissipation(f);
            }
        }
        if self.kind == TestKind::Beam
            && self.fpz_relative.is_some()
            && rec.reaction_n.abs() > self.peak_load_n
        {
            // A new peak: the largest facet power of this step (the FPZ power reference).
            self.peak_load_n = rec.reaction_n.abs();
            self.peak_control_mm = control;
            let dt = LoadingRate::En14651Cmod.time_increment_s(self.prev_control, control);
            let de = self
                .cur_dissipated
                .iter()
                .zip(&self.prev_dissipated)
                .map(|(c, p)| c - p)
                .fold(0.0, f64::max);
            self.peak_max_power_j_per_s = de * 1e-3 / dt;
        }
        while self.fpz_next < self.fpz_at.len() && reached(control, self.fpz_at[self.fpz_next]) {
            let at = self.fpz_at[self.fpz_next];
            self.fpz_next += 1;
            if self.kind == TestKind::Beam {
                let dt = LoadingRate::En14651Cmod.time_increment_s(self.prev_control, control);
                if let Some(f) = self.fpz_relative {
                    self.fpz_options.thresholds.min_power_j_per_s = f * self.peak_max_power_j_per_s;
                }
                match fpz_of(
                    sys,
                    &self.cur_dissipated,
                    &self.prev_dissipated,
                    dt,
                    &self.fpz_options,
                    self.fpz_with_fibers,
                ) {
                    Ok(summary) => self.fpz.push(FpzRow {
                        at_mm: at,
                        control_mm: control,
                        step: rec.step,
                        summary,
                    }),
                    Err(e) => self.notes.push(format!("FPZ at {at} mm: {e}")),
                }
            }
        }
        while self.fibers_next < self.fibers_at.len()
            && reached(control, self.fibers_at[self.fibers_next])
        {
            let at = self.fibers_at[self.fibers_next];
            self.fibers_next += 1;
            if let (Some(lig), Some(crossings)) = (&self.ligament, fiber_crossings(sys)) {
                match count_fibers(&crossings, lig) {
                    Ok(counts) => self.fiber_bands_at.push(FiberBandsRow {
                        at_mm: at,
                        control_mm: control,
                        step: rec.step,
                        counts,
                    }),
                    Err(e) => self
                        .notes
                        .push(format!("fibers bridging the crack at {at} mm: {e}")),
                }
            }
        }
        std::mem::swap(&mut self.prev_dissipated, &mut self.cur_dissipated);
        self.prev_control = control;
        while self.vtu_next < self.vtu_at.len() && reached(control, self.vtu_at[self.vtu_next]) {
            self.vtu_next += 1;
            self.snapshot_now(sys, control);
        }
        self.show_progress(rec.step, control, rec.reaction_n);
    }

    /// Moves the progress bar (ETA from the control gauge's share of the target).
    fn show_progress(&self, step: usize, control: f64, load_n: f64) {
        let frac = (control / self.target).clamp(0.0, 1.0);
        self.progress.set_position((1000.0 * frac) as u64);
        self.progress.set_message(format!(
            "step {} control {:.4}/{:.3} mm load {:.1} N",
            step, control, self.target, load_n
        ));
    }

    fn keep(&mut self, e: RunError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
    }

    /// Writes VTU snapshot files of the current (committed) state at control value `time`.
    fn snapshot_now(&mut self, sys: &StructuralSystem, time: f64) {
        if let Err(e) = self.write_snapshot(sys, time) {
            self.keep(e);
        }
    }

    fn write_snapshot(&mut self, sys: &StructuralSystem, time: f64) -> Result<(), RunError> {
        let k = self.snapshot;
        self.snapshot += 1;
        let model = &sys.model;
        let name = |part: &str| format!("snapshot_{k:03}_{part}.vtu");
        let vtk_err = |e: vtk::VtkError| RunError::Output {
            path: self.out_dir.join(format!("snapshot_{k:03}_*.vtu")),
            message: e.to_string(),
        };
        let st = model.committed_states();
        if self.facets.len() == st.len() {
            let mut opening = Vec::with_capacity(3 * st.len());
            let mut stress = Vec::with_capacity(3 * st.len());
            let mut density = Vec::with_capacity(st.len());
            let mut energy = Vec::with_capacity(st.len());
            for (f, s) in st.iter().enumerate() {
                let w = s.crack_opening(&model.params, &model.facets.constants[f]);
                opening.extend_from_slice(&[w.n, w.m, w.l]);
                stress.extend_from_slice(&[s.stress.n, s.stress.m, s.stress.l]);
                density.push(s.dissipated);
                energy.push(s.dissipated * model.facets.volume[f]);
            }
            vtk::write_facets(
                &self.out_dir.join(name("facets")),
                self.facets,
                &[
                    ("crack_opening_nml_mm", &opening),
                    ("stress_nml_MPa", &stress),
                    ("dissipated_density_MPa", &density),
                    ("dissipated_Nmm", &energy),
                ],
            )
            .map_err(vtk_err)?;
            self.pvd.push_part(time, 0, name("facets"));
        } else if k == 0 {
            self.notes.push(format!(
                "VTU: the model has {} facets, the meso-structure {}; facets not written",
                st.len(),
                self.facets.len()
            ));
        }
        let u = sys.ldpm_displacements();
        let mut disp = Vec::with_capacity(3 * u.len());
        let mut rot = Vec::with_capacity(3 * u.len());
        for q in u {
            disp.extend_from_slice(&[q.u.x, q.u.y, q.u.z]);
            rot.extend_from_slice(&[q.theta.x, q.theta.y, q.theta.z]);
        }
        vtk::write_points(
            &self.out_dir.join(name("nodes")),
            &model.nodes,
            &[("displacement_mm", &disp), ("rotation_rad", &rot)],
        )
        .map_err(vtk_err)?;
        self.pvd.push_part(time, 1, name("nodes"));
        if let Some(ez) = &sys.end_zones {
            let u_fe = sys.fe_displacements();
            let disp: Vec<f64> = u_fe.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
            let tets: Vec<[usize; 4]> = ez.mesh.elements().iter().map(|e| e.nodes).collect();
            vtk::write_tetrahedra(
                &self.out_dir.join(name("fe")),
                ez.mesh.nodes(),
                &tets,
                &[("displacement_mm", &disp)],
                &[],
            )
            .map_err(vtk_err)?;
            self.pvd.push_part(time, 2, name("fe"));
        }
        Ok(())
    }
}

/// Whether control value `control` (mm) has reached `at` (mm), allowing the solver's round-off
/// at its target (1e-9 relative).
#[inline]
fn reached(control: f64, at: f64) -> bool {
    control >= at - 1e-9 * at.abs().max(1e-3)
}

/// The FPZ of the committed state: facet stresses and the energy each facet dissipated in the
/// last step (`cur` − `prev`, N mm) over the step's physical time `dt` (s). With
/// `with_fibers`, a facet's stress is the LDPM-F traction: the matrix's plus the bridging
/// force of its crossings over its area (`cur`/`prev` then hold the fibers' dissipation too).
fn fpz_of(
    sys: &StructuralSystem,
    cur: &[f64],
    prev: &[f64],
    dt: f64,
    options: &FpzOptions,
    with_fibers: bool,
) -> Result<FpzSummary, crate::postprocess::fpz::FpzError> {
    let model = &sys.model;
    let fibers = model.fibers().filter(|_| with_fibers);
    let facets: Vec<FpzFacet> = model
        .committed_states()
        .iter()
        .enumerate()
        .map(|(f, s)| {
            let g = &model.facets.geometry[f];
            let matrix = FacetVector::new(s.stress.n, s.stress.m, s.stress.l);
            // The sweep's traction (paper §2.3); A > 0 is checked when fibers are attached.
            let t = fibers
                .and_then(|fb| facet_traction(matrix, fb.committed_facet_force(f), g.area).ok())
                .unwrap_or(matrix);
            FpzFacet {
                centroid: PointMm::new(g.centroid.x, g.centroid.y, g.centroid.z),
                sigma_n_mpa: t.n,
                sigma_m_mpa: t.m,
                sigma_l_mpa: t.l,
                dissipation: FacetDissipation::EnergyIncrement {
                    energy_n_mm: (cur[f] - prev[f]).max(0.0),
                    time_increment_s: dt,
                },
                area_mm2: g.area,
            }
        })
        .collect();
    analyse(&facets, options)
}

/// The facets of the committed state for the panel crack finder: centroid and crack opening
/// |w| (mm; the `crack_opening_nml_mm` of the VTU snapshots).
fn crack_facets(sys: &StructuralSystem) -> Vec<CrackFacet> {
    let model = &sys.model;
    model
        .committed_states()
        .iter()
        .enumerate()
        .map(|(f, s)| {
            let c = &model.facets.geometry[f].centroid;
            CrackFacet {
                centroid: PointMm::new(c.x, c.y, c.z),
                opening_mm: s
                    .crack_opening(&model.params, &model.facets.constants[f])
                    .norm(),
            }
        })
        .collect()
}

/// The fibers crossing the crack of a beam at the committed state (paper §4.2): opening |w| of
/// the facet at the crossing, v_d of a fiber embedded L_f/2 on either side (paper: "2 v_d is
/// the overall crack opening associated with a full debonded straight fiber, orthogonal to the
/// crack surface"; 0.094 mm for SF, 0.300 mm for MS2).
fn fiber_crossings(sys: &StructuralSystem) -> Option<Vec<FiberCrackCrossing>> {
    let fb = sys.model.fibers()?;
    let laws = fb.laws();
    let vd: Vec<f64> = laws
        .iter()
        .map(|l: &FiberLaw| SideLaw::new(l, 0.5 * l.length_mm).debond_slip_mm)
        .collect();
    let resp = fb.committed_responses();
    let states = fb.committed_states();
    Some(
        (0..fb.len())
            .map(|c| {
                let w = resp[c].opening_mm;
                let p = fb.points()[c];
                FiberCrackCrossing {
                    fiber: fb.fibers()[c],
                    point: PointMm::new(p.x, p.y, p.z),
                    opening_mm: (w.n * w.n + w.m * w.m + w.l * w.l).sqrt(),
                    debond_slip_mm: vd[fb.materials()[c] as usize],
                    fate: match states[c].status {
                        CrossingStatus::Intact => FiberFate::Bridging,
                        CrossingStatus::Ruptured => FiberFate::Ruptured,
                        CrossingStatus::PulledOut => FiberFate::PulledOut,
                    },
                }
            })
            .collect(),
    )
}

/// Reads the scenario at `path` and runs it with `settings` (module doc). Errors before the
/// first step are returned; a solver that stops later leaves its message in
/// [`RunReport::solver_error`] with every file written up to the last converged step.
pub fn run_scenario_file(path: &Path, settings: &RunSettings) -> Result<RunReport, RunError> {
    let t_total = Instant::now();
    let mut scenario = Scenario::from_file(path)?;
    if let Some(s) = settings.seed {
        scenario.seed = s;
    }
    if let Some(t) = settings.target_mm {
        let test = scenario.test_or_default(path)?;
        let mut solver = scenario.solver_or_default(&test);
        match &mut solver {
            SolverSpec::QuasiStatic(q) => q.target_mm = t,
            SolverSpec::Explicit(e) => e.target_mm = t,
        }
        scenario.solver = Some(solver);
    }
    scenario.validate_for_run(path)?;
    let test = scenario.test_or_default(path)?;
    let solver = scenario.solver_or_default(&test);
    let material = scenario.material.clone().unwrap_or_default();
    let params = MatrixParams::from_ron_file(&material).map_err(|e| RunError::Material {
        scenario: path.to_path_buf(),
        field: "material",
        file: material.clone(),
        message: e.to_string(),
    })?;
    let fiber_law = match (&scenario.fibers, &scenario.fiber_material) {
        (Some(_), Some(fm)) => {
            let fp = FiberParams::from_ron_file(fm).map_err(|e| RunError::Material {
                scenario: path.to_path_buf(),
                field: "fiber_material",
                file: fm.clone(),
                message: e.to_string(),
            })?;
            Some(
                FiberLaw::new(&fp, Some(params.sigma_t)).map_err(|e| RunError::Material {
                    scenario: path.to_path_buf(),
                    field: "fiber_material",
                    file: fm.clone(),
                    message: e.to_string(),
                })?,
            )
        }
        _ => None,
    };
    let threads = settings
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Threads {
            threads,
            message: e.to_string(),
        })?;
    std::fs::create_dir_all(&settings.out_dir)
        .map_err(|e| out_err(&settings.out_dir)(e.to_string()))?;
    pool.install(|| {
        run_in_pool(
            path, &scenario, &test, &solver, params, fiber_law, settings, threads, t_total,
        )
    })
}

/// The meso-structure the test needs (for a beam with FE end zones: the mid-span block only).
fn generate_for_test(
    path: &Path,
    scenario: &Scenario,
    test: &TestSpec,
) -> Result<Mesostructure, RunError> {
    let setup_err = |e: SetupError| RunError::Setup {
        scenario: path.to_path_buf(),
        source: Box::new(e),
    };
    let base = scenario.mesostructure_spec();
    let spec = match test {
        TestSpec::Beam(b) => beam_mesostructure_spec(&base, b),
        TestSpec::Panel(p) => panel_mesostructure_spec(&base, p),
    }
    .map_err(setup_err)?;
    Mesostructure::generate(&spec).map_err(|e| RunError::Generation {
        scenario: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The crack ligament of the fiber counts of a beam: plane x = `crack_plane_x_mm`, heights
/// `ligament_z_mm`, the scenario's half-width (default d_a) and opening threshold.
fn beam_crack_ligament(
    scenario: &Scenario,
    crack_plane_x_mm: f64,
    ligament_z_mm: (f64, f64),
) -> CrackLigament {
    CrackLigament {
        vertical_axis: Axis::Z,
        notch_tip_mm: ligament_z_mm.0,
        top_mm: ligament_z_mm.1,
        crack_axis: Axis::X,
        crack_position_mm: crack_plane_x_mm,
        half_width_mm: scenario
            .outputs
            .crack_half_width_mm
            .unwrap_or_else(|| scenario.mix.grading.da()),
        min_opening_mm: scenario.outputs.crack_min_opening_mm,
    }
}

/// The fibers of `meso` crossing the flat crack plane of `ligament` (`fibers_plane.csv`).
fn fiber_plane_counts(
    meso: &Mesostructure,
    ligament: &CrackLigament,
) -> Result<PlaneCounts, crate::postprocess::fiber_bands::FiberBandError> {
    let segments: Vec<(PointMm, PointMm)> = meso
        .fibers
        .iter()
        .map(|f| {
            (
                PointMm::new(f.a.x, f.a.y, f.a.z),
                PointMm::new(f.b.x, f.b.y, f.b.z),
            )
        })
        .collect();
    plane_counts(&segments, ligament)
}

/// The flat-section fiber count of the EN 14651 beam of the scenario at `path` (with `seed`
/// if given): the meso-structure `ldpmf run` would build, no solve (a second or two). `None`
/// for a plain beam or a test that is not a beam. For the counts of runs made before
/// `fibers_plane.csv` existed (`cargo xtask bench-beams --replot`).
pub fn beam_plane_fiber_counts(
    path: &Path,
    seed: Option<u64>,
) -> Result<Option<PlaneCounts>, RunError> {
    let mut scenario = Scenario::from_file(path)?;
    if let Some(s) = seed {
        scenario.seed = s;
    }
    let test = scenario.test_or_default(path)?;
    let (TestSpec::Beam(_), SpecimenShape::NotchedPrism(prism), Some(_)) =
        (&test, &scenario.specimen, &scenario.fibers)
    else {
        return Ok(None);
    };
    let ligament = beam_crack_ligament(
        &scenario,
        prism.notch_center_x(),
        (prism.notch_tip_z(), prism.origin_mm[2] + prism.height_mm),
    );
    let meso = generate_for_test(path, &scenario, &test)?;
    fiber_plane_counts(&meso, &ligament)
        .map(Some)
        .map_err(|e| RunError::Generation {
            scenario: path.to_path_buf(),
            message: format!("fibers crossing the crack plane: {e}"),
        })
}

#[allow(clippy::too_many_arguments)]
fn run_in_pool(
    path: &Path,
    scenario: &Scenario,
    test: &TestSpec,
    solver_spec: &SolverSpec,
    params: MatrixParams,
    fiber_law: Option<FiberLaw>,
    settings: &RunSettings,
    threads: usize,
    t_total: Instant,
) -> Result<RunReport, RunError> {
    let out_dir = settings.out_dir.as_path();
    let setup_err = |e: SetupError| RunError::Setup {
        scenario: path.to_path_buf(),
        source: Box::new(e),
    };
    // Generation.
    let t0 = Instant::now();
    let meso = generate_for_test(path, scenario, test)?;
    let generation_s = t0.elapsed().as_secs_f64();
    // Set-up.
    let t0 = Instant::now();
    let mut built = match test {
        TestSpec::Beam(b) => Built::Beam(Box::new(
            build_beam(&meso, params.clone(), b).map_err(setup_err)?,
        )),
        TestSpec::Panel(p) => Built::Panel(Box::new(
            build_panel(&meso, params.clone(), p).map_err(setup_err)?,
        )),
    };
    if let Some(law) = fiber_law {
        built
            .system()
            .model
            .attach_fiber_crossings(&meso.crossings, law)
            .map_err(|e| RunError::Fibers {
                scenario: path.to_path_buf(),
                message: e.to_string(),
            })?;
    }
    let setup_s = t0.elapsed().as_secs_f64();
    let (kind, cmod_gauge, deflection_gauge) = match &built {
        Built::Beam(b) => (TestKind::Beam, Some(b.cmod), b.deflection),
        Built::Panel(p) => (TestKind::Panel, None, p.deflection),
    };
    let (solver_kind, control, target_mm) = match solver_spec {
        SolverSpec::QuasiStatic(q) => (SolverKind::QuasiStatic, q.control, q.target_mm),
        SolverSpec::Explicit(e) => (SolverKind::Explicit, e.control, e.target_mm),
    };
    let control_gauge = match control {
        Control::Cmod => cmod_gauge.unwrap_or(deflection_gauge),
        Control::Deflection => deflection_gauge,
    };
    let n_facets = built.system().model.n_facets();
    let sizes = {
        let sys = built.system();
        RunSizes {
            nodes: sys.model.n_nodes(),
            facets: n_facets,
            fibers: meso.fibers.len(),
            crossings: sys.model.fibers().map_or(0, |f| f.len()),
            fe_nodes: sys.end_zones.as_ref().map_or(0, |e| e.mesh.nodes().len()),
            unknowns: sys.n_unknowns(),
            threads,
        }
    };
    let columns = curve_columns(solver_kind, cmod_gauge.is_some());
    let progress = if settings.progress {
        let pb = ProgressBar::new(1000);
        if let Ok(style) = ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {percent:>3}% ETA {eta} {msg}",
        ) {
            pb.set_style(style);
        }
        pb
    } else {
        ProgressBar::hidden()
    };
    let mut vtu_at = scenario.outputs.vtu_at_mm.clone();
    vtu_at.sort_by(f64::total_cmp);
    let mut fpz_at = scenario.outputs.fpz_at_mm.clone();
    fpz_at.sort_by(f64::total_cmp);
    let mut fibers_at = scenario.outputs.fibers_at_mm.clone();
    fibers_at.sort_by(f64::total_cmp);
    let (fpz_options, ligament) = match &built {
        Built::Beam(b) => {
            let o = FpzOptions {
                thresholds: scenario.outputs.fpz_thresholds.unwrap_or_default(),
                width_axis: Axis::X,
                height_bands: Some(HeightBanding {
                    axis: Axis::Z,
                    bottom_mm: b.ligament_z_mm.0,
                    top_mm: b.ligament_z_mm.1,
                    bands: 3,
                }),
                ..FpzOptions::default()
            };
            let lig = beam_crack_ligament(scenario, b.crack_plane_x_mm, b.ligament_z_mm);
            (o, Some(lig))
        }
        Built::Panel(_) => (FpzOptions::default(), None),
    };
    let mut outs = StepOutputs {
        out_dir,
        facets: &meso.facets,
        kind,
        control_gauge,
        cmod_gauge,
        deflection_gauge,
        curve: History::new(columns),
        curve_written: None,
        vtu_at: if scenario.outputs.no_vtu {
            Vec::new()
        } else {
            vtu_at
        },
        vtu_next: 0,
        pvd: PvdCollection::new(),
        snapshot: 0,
        fpz_at,
        fpz_next: 0,
        fpz_options,
        fpz: Vec::new(),
        ligament,
        fibers_at,
        fibers_next: 0,
        fiber_bands_at: Vec::new(),
        prev_dissipated: vec![0.0; n_facets],
        cur_dissipated: vec![0.0; n_facets],
        prev_control: 0.0,
        fpz_with_fibers: scenario.outputs.fpz_with_fibers,
        fpz_relative: scenario
            .outputs
            .fpz_thresholds
            .is_none()
            .then_some(scenario.outputs.fpz_power_fraction_of_peak),
        peak_load_n: 0.0,
        peak_max_power_j_per_s: 0.0,
        peak_control_mm: 0.0,
        error: None,
        notes: Vec::new(),
        progress,
        target: target_mm,
    };
    let outcome = match solver_spec {
        SolverSpec::QuasiStatic(q) => {
            run_quasi_static(built.system(), q, control_gauge, &mut outs, path)?
        }
        SolverSpec::Explicit(e) => run_explicit(built.system(), e, control_gauge, &mut outs, path)?,
    };
    outs.progress.finish_and_clear();
    if let (Some(f), false) = (outs.fpz_relative, outs.fpz.is_empty()) {
        let note = format!(
            "FPZ power threshold {:.3e} J/s = {:.2} % of the largest facet power ({:.3e} J/s, \
             EN 14651 loading rate) at the peak-load step (control {:.4} mm; paper §5: 0.001 J/s \
             is 1.24 % of its maximum)",
            f * outs.peak_max_power_j_per_s,
            100.0 * f,
            outs.peak_max_power_j_per_s,
            outs.peak_control_mm
        );
        outs.notes.push(note);
    }
    let SolverOutcome {
        stats,
        explicit,
        error: solver_error,
        setup_s: solver_setup_s,
        solve_s,
    } = outcome;
    // Last state snapshot (if not the one just written).
    let t0 = Instant::now();
    let supports = match &built {
        Built::Panel(p) => Some((p.support_diameter_mm, p.pivot_angles_deg)),
        Built::Beam(_) => None,
    };
    let lip_checks = match &built {
        Built::Beam(b) => lip_notes(b),
        Built::Panel(_) => Vec::new(),
    };
    let sys = built.system();
    if !scenario.outputs.no_vtu && !outs.curve.rows.is_empty() {
        let last = sys.gauge_values()[control_gauge];
        if outs.pvd.entries.last().map(|e| e.time) != Some(last) {
            outs.snapshot_now(sys, last);
        }
    }
    if let Some(e) = outs.error.take() {
        return Err(e);
    }
    let mut notes = std::mem::take(&mut outs.notes);
    notes.extend(lip_checks);
    let cracks = match (supports, &scenario.specimen) {
        (Some((d, angles)), SpecimenShape::Cylinder(cyl)) if !outs.curve.rows.is_empty() => {
            let o = CrackPatternOptions::for_round_panel(cyl, d, angles);
            let facets = crack_facets(sys);
            match find_radial_cracks(&facets, &o) {
                Ok(pattern) => {
                    let last = sys.gauge_values()[control_gauge];
                    let title = format!(
                        "{}, seed {}: cracked bottom layer at {last:.3} mm",
                        scenario.description, scenario.seed
                    );
                    let map = crack_map(&facets, &o, &pattern, o.outer_radius_mm, &title);
                    Some((pattern, map))
                }
                Err(e) => {
                    notes.push(format!("radial cracks: {e}"));
                    None
                }
            }
        }
        _ => None,
    };
    let (fiber_bands, crack_fibers) = match (&ligament, fiber_crossings(sys)) {
        (Some(lig), Some(crossings)) => match crack_fibers(&crossings, lig) {
            Ok((fibers, in_crack)) => (Some(counts_of(&fibers, crossings.len(), in_crack)), fibers),
            Err(e) => {
                notes.push(format!("fibers bridging the crack: {e}"));
                (None, Vec::new())
            }
        },
        _ => (None, Vec::new()),
    };
    let fiber_plane = match &ligament {
        Some(lig) if !meso.fibers.is_empty() => match fiber_plane_counts(&meso, lig) {
            Ok(c) => Some(c),
            Err(e) => {
                notes.push(format!("fibers crossing the crack plane: {e}"));
                None
            }
        },
        _ => None,
    };
    let curve = std::mem::take(&mut outs.curve);
    let abscissa = if kind == TestKind::Beam {
        "cmod_mm"
    } else {
        "deflection_mm"
    };
    let mut report = RunReport {
        out_dir: out_dir.to_path_buf(),
        kind,
        seed: scenario.seed,
        curve,
        abscissa,
        en14651: None,
        astm_c1550: None,
        radial_cracks: cracks.as_ref().map(|c| c.0.clone()),
        fiber_bands,
        crack_fibers,
        fiber_plane,
        fiber_bands_at: std::mem::take(&mut outs.fiber_bands_at),
        fpz: std::mem::take(&mut outs.fpz),
        stats,
        timings: Timings {
            generation_s,
            setup_s,
            solver_setup_s,
            solve_s,
            ..Timings::default()
        },
        sizes,
        notes,
        solver_error,
        solver: solver_kind,
        explicit,
    };
    let x = report.curve.values(abscissa).unwrap_or_default();
    let load = report.curve.values("load_n").unwrap_or_default();
    match &built {
        Built::Beam(b) => match en14651::evaluate(&x, &load, &b.en14651_specimen()) {
            Ok(r) => report.en14651 = Some(r),
            Err(e) => report.notes.push(format!("EN 14651: {e}")),
        },
        Built::Panel(_) => match astm_c1550::evaluate(&x, &load) {
            Ok(r) => report.astm_c1550 = Some(r),
            Err(e) => report.notes.push(format!("ASTM C1550: {e}")),
        },
    }
    // Files.
    let mut sc = scenario.clone();
    sc.test = Some(test.clone());
    sc.solver = Some(solver_spec.clone());
    if let Ok(text) = sc.to_ron_string() {
        write_text(&out_dir.join("scenario.ron"), &text)?;
    }
    let curve_path = out_dir.join("curve.csv");
    report
        .curve
        .write_csv(&curve_path)
        .map_err(|e| out_err(&curve_path)(e.to_string()))?;
    if !x.is_empty() {
        let chart = Chart {
            title: scenario.description.clone(),
            x_label: if kind == TestKind::Beam {
                "CMOD [mm]".into()
            } else {
                "central deflection [mm]".into()
            },
            y_label: "load [kN]".into(),
            series: vec![Series {
                label: format!("seed {}", scenario.seed),
                points: x.iter().zip(&load).map(|(a, p)| (*a, p * 1e-3)).collect(),
            }],
        };
        for (name, svg) in [("curve.png", false), ("curve.svg", true)] {
            let p = out_dir.join(name);
            let r = if svg {
                write_svg(&chart, &p, (900, 600))
            } else {
                write_png(&chart, &p, (900, 600))
            };
            match r {
                Ok(o) if !o.labels_drawn => report
                    .notes
                    .push(format!("{name}: no usable font, drawn without text")),
                Ok(_) => {}
                Err(e) => return Err(out_err(&p)(e.to_string())),
            }
        }
    }
    if let Some(r) = &report.en14651 {
        write_text(&out_dir.join("en14651.csv"), &r.to_csv())?;
        let mut md = r.to_markdown();
        md.push('\n');
        md.push_str(&model_code_line(std::slice::from_ref(r)));
        md.push('\n');
        write_text(&out_dir.join("en14651.md"), &md)?;
    }
    if let Some(r) = &report.astm_c1550 {
        write_text(&out_dir.join("astm_c1550.csv"), &r.to_csv())?;
        write_text(&out_dir.join("astm_c1550.md"), &r.to_markdown())?;
    }
    if let Some((pattern, map)) = &cracks {
        write_text(&out_dir.join("radial_cracks.csv"), &pattern.to_csv())?;
        let p = out_dir.join("crack_map.png");
        match write_plan_png(map, &p, 800) {
            Ok(o) if !o.labels_drawn => report
                .notes
                .push("crack_map.png: no usable font, drawn without text".to_string()),
            Ok(_) => {}
            Err(e) => return Err(out_err(&p)(e.to_string())),
        }
    }
    if !report.fiber_bands_at.is_empty() {
        write_text(
            &out_dir.join("fibers_bands_at.csv"),
            &fiber_bands_at_csv(&report.fiber_bands_at),
        )?;
    }
    if let Some(c) = &report.fiber_plane {
        write_text(&out_dir.join("fibers_plane.csv"), &fiber_plane_csv(c))?;
    }
    if let Some(c) = &report.fiber_bands {
        write_text(&out_dir.join("fibers_bands.csv"), &fiber_bands_csv(c))?;
        let crack_axis = ligament.map(|l| (l.crack_axis, l.crack_position_mm, l.vertical_axis));
        if let Some(axes) = crack_axis {
            write_text(
                &out_dir.join("fibers_crack.csv"),
                &crack_fibers_csv(&report.crack_fibers, axes),
            )?;
        }
    }
    if kind == TestKind::Beam {
        write_text(&out_dir.join("fpz.csv"), &fpz_csv(&report.fpz))?;
    }
    if !outs.pvd.entries.is_empty() {
        let p = out_dir.join("snapshots.pvd");
        outs.pvd.write(&p).map_err(|e| out_err(&p)(e.to_string()))?;
    }
    report.timings.output_s = t0.elapsed().as_secs_f64();
    report.timings.total_s = t_total.elapsed().as_secs_f64();
    write_text(
        &out_dir.join("summary.md"),
        &summary_markdown(&report, path, control),
    )?;
    Ok(report)
}

/// What a solver driver hands back to [`run_in_pool`].
struct SolverOutcome {
    /// Quasi-static statistics (default for explicit runs).
    stats: SolverStats,
    /// Explicit statistics.
    explicit: Option<ExplicitStats>,
    /// Why the solver stopped before the target.
    error: Option<String>,
    /// Solver set-up wall time, s.
    setup_s: f64,
    /// Stepping wall time (with the per-record outputs), s.
    solve_s: f64,
}

/// Runs the quasi-static solver (`crate::quasi_static`) on `sys`, recording every converged
/// step into `outs`.
fn run_quasi_static(
    sys: &mut StructuralSystem,
    qs: &QuasiStaticRun,
    control_gauge: usize,
    outs: &mut StepOutputs,
    path: &Path,
) -> Result<SolverOutcome, RunError> {
    let mut options = qs.options.clone();
    options.control_gauge = control_gauge;
    options.target_mm = qs.target_mm;
    // Steps land on the control values of the requested outputs.
    options.landings_mm.extend(
        outs.fpz_at
            .iter()
            .chain(&outs.vtu_at)
            .chain(&outs.fibers_at),
    );
    let t0 = Instant::now();
    let mut solver = QuasiStaticSolver::new(sys, options).map_err(|e| RunError::Solver {
        scenario: path.to_path_buf(),
        source: Box::new(e),
    })?;
    let setup_s = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let result = solver.run(sys, |rec, sys| {
        outs.on_record(&Record::quasi_static(rec), sys)
    });
    let solve_s = t0.elapsed().as_secs_f64();
    let (stats, error) = match result {
        Ok(s) => (s, None),
        Err(e) => (solver.stats(), Some(e.to_string())),
    };
    Ok(SolverOutcome {
        stats,
        explicit: None,
        error,
        setup_s,
        solve_s,
    })
}

/// Every this many time steps an explicit run moves the progress bar between records.
const EXPLICIT_PROGRESS_STEPS: u64 = 256;

/// A notch-lip node counts as split off when its u_x is more than this (mm) …
const LIP_OUTLIER_MM: f64 = 0.05;
/// … plus this fraction of the CMOD off the median of its lip (`BeamSystem::lip_outliers`).
const LIP_OUTLIER_FRACTION: f64 = 0.05;

/// Notes on the notch-lip nodes that a crack split off or freed by the last state: outside
/// the CMOD gauge they are only reported; inside it they falsify the CMOD, and the note says by
/// how much and what to change (docs/design/setups.md, "CMOD").
fn lip_notes(b: &BeamSystem) -> Vec<String> {
    let cmod = b.system.gauge_values()[b.cmod];
    let tolerance = LIP_OUTLIER_MM + LIP_OUTLIER_FRACTION * cmod.abs();
    let gauge_nodes = |lip: usize| {
        let terms = &b.system.spec.gauges[b.cmod].terms;
        let w = if lip == 0 { -1.0 } else { 1.0 };
        terms.iter().filter(|(_, x)| x * w > 0.0).count().max(1)
    };
    b.lip_outliers(tolerance)
        .iter()
        .map(|o| {
            let side = if o.lip == 0 { "left" } else { "right" };
            let head = format!(
                "CMOD gauge check at the last state (CMOD {cmod:.4} mm): the {side} notch-lip \
                 node {} at y = {:.1} mm is {:+.3} mm in x off its lip's median (a particle of \
                 the notch mouth split off or freed by a crack)",
                o.node, o.y_mm, o.offset_mm
            );
            if o.in_gauge {
                format!(
                    "{head}; it is in the CMOD gauge, so the CMOD is off by {:+.3} mm: narrow \
                     `test: Beam(cmod_gauge_width_mm: ...)` and run again",
                    o.offset_mm / gauge_nodes(o.lip) as f64 * if o.lip == 0 { -1.0 } else { 1.0 }
                )
            } else {
                format!("{head}; the CMOD gauge does not average it")
            }
        })
        .collect()
}

/// Runs the explicit solver (`crate::explicit_system`) on `sys`: the loading device moves at
/// the scenario's rate until the control gauge reaches its target; states are recorded by
/// the recording rule, at the first passage of every output value and at the target
/// (docs/design/explicit-run.md).
fn run_explicit(
    sys: &mut StructuralSystem,
    ex: &ExplicitRun,
    control_gauge: usize,
    outs: &mut StepOutputs,
    path: &Path,
) -> Result<SolverOutcome, RunError> {
    let solver_err = |e: ExplicitSystemError| RunError::Explicit {
        scenario: path.to_path_buf(),
        source: Box::new(e),
    };
    let t0 = Instant::now();
    let options = ExplicitOptions {
        safety: ex.safety,
        dt: None,
        mass_scaling: ex
            .target_time_step_s
            .map_or(MassScaling::None, MassScaling::TargetStep),
        damping: ex.damping_per_s,
    };
    let mut solver = ExplicitSystemSolver::new(sys, PiecewiseLinear::constant(0.0), &options)
        .map_err(solver_err)?;
    let dt = solver.dt;
    // λ(t) long enough for the step limit (one extra step of margin).
    let end_s = ex.ramp_s + (ex.max_steps as f64 + 1.0) * dt;
    solver
        .set_load_history(
            constant_rate_history(ex.loading_rate_mm_per_s, ex.ramp_s, end_s)
                .map_err(solver_err)?,
        )
        .map_err(solver_err)?;
    // A deflection-controlled beam knows its duration (deflection = λ): check the limit now.
    if ex.control == Control::Deflection && outs.kind == TestKind::Beam {
        let v = ex.loading_rate_mm_per_s;
        let ramp_mm = 0.5 * v * ex.ramp_s;
        let t_end = if ex.target_mm >= ramp_mm {
            ex.target_mm / v + 0.5 * ex.ramp_s
        } else {
            (2.0 * ex.target_mm * ex.ramp_s / v).sqrt()
        };
        let needed = (t_end / dt).ceil();
        if needed > ex.max_steps as f64 {
            return Err(RunError::ExplicitSettings {
                scenario: path.to_path_buf(),
                field: "solver.Explicit.max_steps",
                value: ex.max_steps.to_string(),
                fix: format!(
                    "the run needs about {needed:.0} steps of {dt:.3e} s ({t_end:.4e} s of \
                     loading to {} mm at {v} mm/s); raise `max_steps`, the loading rate or \
                     `target_time_step_s` (mass scaling)",
                    ex.target_mm
                ),
            });
        }
    }
    let setup_s = t0.elapsed().as_secs_f64();
    let rule = ex.record_rule();
    let mut next_record_mm = match rule {
        RecordEvery::ControlMm(d) => d,
        RecordEvery::Steps(_) => f64::INFINITY,
    };
    let mut prev_dissipated = 0.0;
    let mut error = None;
    let t0 = Instant::now();
    loop {
        if solver.step >= ex.max_steps {
            error = Some(format!(
                "explicit solver: step limit `solver.Explicit.max_steps` = {} reached at t = \
                 {:.4e} s with the control gauge at {:.5} mm of {} mm; raise `max_steps`, the \
                 loading rate or `target_time_step_s`",
                ex.max_steps, solver.evaluated_time, solver.gauges[control_gauge], ex.target_mm
            ));
            break;
        }
        if let Err(e) = solver.step(sys) {
            error = Some(e.to_string());
            break;
        }
        // The state just evaluated and committed: t_n = n Δt.
        let n = solver.step - 1;
        let control = solver.gauges[control_gauge];
        let done = reached(control, ex.target_mm);
        let event = outs.next_event_mm().is_some_and(|at| reached(control, at));
        let periodic = match rule {
            RecordEvery::Steps(k) => n > 0 && n % k == 0,
            RecordEvery::ControlMm(d) => {
                if control >= next_record_mm {
                    next_record_mm = ((control / d).floor() + 1.0) * d;
                    true
                } else {
                    false
                }
            }
        };
        if done || event || periodic {
            let e = match solver.energies(sys) {
                Ok(e) => e,
                Err(e) => {
                    error = Some(e.to_string());
                    break;
                }
            };
            let stored = e.elastic_ldpm + e.elastic_fe + e.dissipated;
            let w = &e.works;
            let scale = w.external.abs().max(w.kinetic).max(stored.abs());
            let balance = if scale > 0.0 {
                100.0 * (w.external - stored - w.kinetic - w.damping) / scale
            } else {
                0.0
            };
            let rec = Record {
                step: n as usize,
                lambda: solver.lambda,
                reaction_n: solver.reaction,
                gauges: &solver.gauges,
                external_work: w.external,
                elastic_energy: e.elastic_ldpm + e.elastic_fe,
                dissipated_energy: e.dissipated,
                step_dissipation: e.dissipated - prev_dissipated,
                balance_error_percent: balance,
                solver: SolverColumns::Explicit {
                    time_s: solver.evaluated_time,
                    kinetic_energy: w.kinetic,
                    damping_work: w.damping,
                },
            };
            prev_dissipated = e.dissipated;
            outs.on_record(&rec, sys);
            if outs.error.is_some() {
                break;
            }
        } else if n % EXPLICIT_PROGRESS_STEPS == 0 {
            outs.show_progress(n as usize, control, solver.reaction);
        }
        if done {
            break;
        }
    }
    let solve_s = t0.elapsed().as_secs_f64();
    let mut stats = ExplicitStats {
        steps: solver.step,
        dt_s: dt,
        dt_physical_s: solver.dt_critical_physical * ex.safety,
        added_mass_percent: 100.0 * solver.added_mass_fraction(),
        parts: solver.parts.clone(),
        end_time_s: solver.evaluated_time,
        loading_rate_mm_per_s: ex.loading_rate_mm_per_s,
        ms_per_step: 1e3 * solve_s / solver.step.max(1) as f64,
        ..ExplicitStats::default()
    };
    energy_checks(&outs.curve, &mut stats);
    Ok(SolverOutcome {
        stats: SolverStats::default(),
        explicit: Some(stats),
        error,
        setup_s,
        solve_s,
    })
}

/// The quasi-static checks of an explicit run from its curve: W_kin / W_ext and the energy
/// balance error over the records with W_ext >= 1 % of the final W_ext, at the peak load and
/// at the end ([`ExplicitStats`]).
fn energy_checks(curve: &History, stats: &mut ExplicitStats) {
    let (Some(w), Some(k), Some(b), Some(p)) = (
        curve.values("external_work_nmm"),
        curve.values("kinetic_energy_nmm"),
        curve.values("balance_error_percent"),
        curve.values("load_n"),
    ) else {
        return;
    };
    let Some(&w_final) = w.last() else {
        return;
    };
    let ratio = |i: usize| if w[i] > 0.0 { k[i] / w[i] } else { 0.0 };
    for i in 0..w.len() {
        if w[i] >= 0.01 * w_final && w[i] > 0.0 {
            stats.kinetic_to_external_max = stats.kinetic_to_external_max.max(ratio(i));
            stats.balance_error_max_percent = stats.balance_error_max_percent.max(b[i].abs());
        }
    }
    let peak = (0..p.len()).fold(0, |m, i| if p[i] > p[m] { i } else { m });
    stats.kinetic_to_external_at_peak = ratio(peak);
    stats.kinetic_to_external_final = ratio(w.len() - 1);
    stats.balance_error_final_percent = b[b.len() - 1];
}

/// The fib Model Code 2010 class line of EN 14651 results (`model_code::classify_specimens`,
/// V_X unknown), or why there is none.
pub fn model_code_line(results: &[En14651Result]) -> String {
    match model_code::classify_specimens(results, VariationKnowledge::Unknown) {
        Ok(c) => format!("fib Model Code 2010: {}", c.summary()),
        Err(e) => format!("fib Model Code 2010: no class ({e})"),
    }
}

/// `fibers_bands.csv`: one row per band (bottom, middle, top third of the ligament) and the
/// total.
pub fn fiber_bands_csv(c: &FiberBandCounts) -> String {
    let mut s = String::from("band,crossing,active,ruptured,pulled_out\n");
    for (name, [n, a, r, p]) in band_lines(c) {
        let _ = writeln!(s, "{name},{n},{a},{r},{p}");
    }
    s
}

/// `fibers_plane.csv`: the fibers crossing the flat crack plane per band and the total
/// (`band,crossing`).
pub fn fiber_plane_csv(c: &PlaneCounts) -> String {
    format!(
        "band,crossing\nbottom,{}\nmiddle,{}\ntop,{}\ntotal,{}\n",
        c.bottom,
        c.middle,
        c.top,
        c.total()
    )
}

/// Reads `fibers_plane.csv` ([`fiber_plane_csv`]); `None` if the file is missing or not of
/// that form.
pub fn read_fiber_plane_csv(path: &Path) -> Option<PlaneCounts> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut c = PlaneCounts::default();
    let mut seen = 0;
    for line in text.lines().skip(1) {
        let (band, n) = line.split_once(',')?;
        let n: usize = n.trim().parse().ok()?;
        match band {
            "bottom" => c.bottom = n,
            "middle" => c.middle = n,
            "top" => c.top = n,
            _ => continue,
        }
        seen += 1;
    }
    (seen == 3).then_some(c)
}

/// `fibers_crack.csv`: one row per fiber counted in `fibers_bands.csv` (its widest crossing):
/// fiber index, band, distance of the crossing from the crack plane along the crack axis (mm,
/// signed), height along the vertical axis (mm), opening |w| (mm), v_d (mm), active, fate,
/// and how many of the fiber's crossings belong to the crack.
pub fn crack_fibers_csv(
    fibers: &[CrackFiber],
    (crack_axis, x_c, vertical): (Axis, f64, Axis),
) -> String {
    let mut s = String::from(
        "fiber,band,from_crack_plane_mm,height_mm,opening_mm,debond_slip_mm,active,fate,crossings_in_crack\n",
    );
    for f in fibers {
        let c = &f.crossing;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{:?},{}",
            c.fiber,
            f.band.name(),
            c.point.along(crack_axis) - x_c,
            c.point.along(vertical),
            c.opening_mm,
            c.debond_slip_mm,
            u8::from(f.is_active()),
            c.fate,
            f.crossings_in_crack
        );
    }
    s
}

/// `fibers_bands_at.csv`: the rows of [`fiber_bands_csv`] at every asked control value reached
/// (`outputs.fibers_at_mm`), prefixed by the asked value, the step's control value (mm) and the
/// step.
pub fn fiber_bands_at_csv(rows: &[FiberBandsRow]) -> String {
    let mut s = String::from("at_mm,control_mm,step,band,crossing,active,ruptured,pulled_out\n");
    for row in rows {
        for (name, [n, a, r, p]) in band_lines(&row.counts) {
            let _ = writeln!(
                s,
                "{},{},{},{name},{n},{a},{r},{p}",
                row.at_mm, row.control_mm, row.step
            );
        }
    }
    s
}

/// (band, [crossing, active, ruptured, pulled out]) for the three bands and their total.
fn band_lines(c: &FiberBandCounts) -> [(&'static str, [usize; 4]); 4] {
    let row = |b: &crate::postprocess::fiber_bands::BandCount| {
        [b.crossing, b.active, b.ruptured, b.pulled_out]
    };
    let (bo, mi, to) = (row(&c.bottom), row(&c.middle), row(&c.top));
    let total = std::array::from_fn(|k| bo[k] + mi[k] + to[k]);
    [
        ("bottom", bo),
        ("middle", mi),
        ("top", to),
        ("total", total),
    ]
}

/// `fpz.csv`: one row per asked CMOD reached (paper Table 7 columns and more).
pub fn fpz_csv(rows: &[FpzRow]) -> String {
    let mut s = String::from(
        "at_mm,control_mm,step,facets,total_power_j_per_s,extent_width_mm,power_width_mm,\
         max_power_j_per_s,max_combined_stress_mpa,rejected_compression,rejected_power,\
         rejected_stress,bottom_facets,middle_facets,top_facets,bottom_power_j_per_s,\
         middle_power_j_per_s,top_power_j_per_s\n",
    );
    for r in rows {
        let f = &r.summary;
        let band = |k: usize| f.bands.get(k);
        let _ = write!(
            s,
            "{},{:.6},{},{},{:.6e},{:.4},{:.4},{:.6e},{:.6},{},{},{}",
            r.at_mm,
            r.control_mm,
            r.step,
            f.whole.facet_count,
            f.whole.total_power_j_per_s + 0.0,
            f.extent_width_mm(),
            f.power_width_mm(),
            f.max_power_j_per_s,
            f.max_combined_stress_mpa,
            f.rejected_compression,
            f.rejected_power,
            f.rejected_stress
        );
        for k in 0..3 {
            let _ = write!(s, ",{}", band(k).map_or(0, |b| b.facet_count));
        }
        for k in 0..3 {
            let _ = write!(
                s,
                ",{:.6e}",
                band(k).map_or(0.0, |b| b.total_power_j_per_s) + 0.0
            );
        }
        s.push('\n');
    }
    s
}

/// " (by the rescue's position in the list: 1st 3, 4th 1)" for the nonzero entries of
/// [`SolverStats::rescued_by`], "" when no step was rescued.
fn rescued_by_position(by: &[usize]) -> String {
    let parts: Vec<String> = by
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| {
            let later = if k + 1 == by.len() { " or later" } else { "" };
            format!("{} {n}", ordinal(k + 1) + later)
        })
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(
            " (by the rescue's position in the list: {})",
            parts.join(", ")
        )
    }
}

/// 1st, 2nd, 3rd, 4th, …
fn ordinal(k: usize) -> String {
    let suffix = match (k % 10, k % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{k}{suffix}")
}

/// The solver section of summary.md for an explicit run.
fn explicit_summary(s: &mut String, x: &ExplicitStats, control: Control) {
    let _ = writeln!(
        s,
        "## Solver (explicit central differences, control {}, loading rate {} mm/s)\n\n\
         | steps | time step s | physical stable step x safety s | added mass % | simulated \
         time s | ms/step |\n|---|---|---|---|---|---|\n| {} | {:.4e} | {:.4e} | {:.2} | {:.5e} | \
         {:.3} |\n",
        control.name(),
        x.loading_rate_mm_per_s,
        x.steps,
        x.dt_s,
        x.dt_physical_s,
        x.added_mass_percent,
        x.end_time_s,
        x.ms_per_step
    );
    let _ = writeln!(
        s,
        "Quasi-static check (records with W_ext >= 1 % of the final W_ext):\n\n\
         | W_kin/W_ext max | W_kin/W_ext at peak load | W_kin/W_ext final | energy balance \
         error max % | energy balance error final % |\n|---|---|---|---|---|\n\
         | {:.3e} | {:.3e} | {:.3e} | {:.4} | {:.4} |\n",
        x.kinetic_to_external_max,
        x.kinetic_to_external_at_peak,
        x.kinetic_to_external_final,
        x.balance_error_max_percent,
        x.balance_error_final_percent
    );
    let _ = writeln!(
        s,
        "| part | physical mass t | added mass t | physical stable step s |\n|---|---|---|---|"
    );
    for p in &x.parts {
        let _ = writeln!(
            s,
            "| {} | {:.4e} | {:.4e} | {:.4e} |",
            p.part, p.physical_t, p.added_t, p.dt_critical_physical_s
        );
    }
    s.push('\n');
}

fn summary_markdown(r: &RunReport, scenario: &Path, control: Control) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# ldpmf run: {}\n", scenario.display());
    let _ = writeln!(s, "{}\n", r.one_line());
    if let Some(e) = &r.solver_error {
        let _ = writeln!(
            s,
            "**The solver stopped before the target:** {e}\n\nEverything below is up to the \
             last converged step.\n"
        );
    }
    let z = &r.sizes;
    let _ = writeln!(
        s,
        "## Sizes\n\n| LDPM nodes | facets | fibers | crossings | FE nodes | unknowns | threads |\n\
         |---|---|---|---|---|---|---|\n| {} | {} | {} | {} | {} | {} | {} |\n",
        z.nodes, z.facets, z.fibers, z.crossings, z.fe_nodes, z.unknowns, z.threads
    );
    let t = &r.timings;
    let _ = writeln!(
        s,
        "## Wall times (s)\n\n| generation | set-up | solver set-up | steps | outputs | total |\n\
         |---|---|---|---|---|---|\n| {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |\n",
        t.generation_s, t.setup_s, t.solver_setup_s, t.solve_s, t.output_s, t.total_s
    );
    match &r.explicit {
        None => {
            let st = &r.stats;
            let _ = writeln!(
                s,
                "## Solver (quasi-static, control {})\n\n| iterated unknowns | steps | cuts | \
                 corrections | residuals | Krylov iterations | factorizations | factor entries | \
                 residual s | Krylov s (products, preconditioner) | factor s |\n\
                 |---|---|---|---|---|---|---|---|---|---|---|\n\
                 | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} ({:.2}, {:.2}) | {:.2} |\n",
                control.name(),
                st.iterated_unknowns,
                st.steps,
                st.cuts,
                st.iterations,
                st.residuals,
                st.cg_iterations,
                st.factorizations,
                st.factor_entries,
                st.residual_s,
                st.cg_s,
                st.product_s,
                st.precondition_s,
                st.factor_s
            );
            let _ = writeln!(
                s,
                "Steps accepted relaxed (residual between tolerance and acceptance): {} (worst \
                 {:.2e}); rescues (another iteration path after a failure at the minimum \
                 increment): {}, of which the step then converged: {}{}; softening floor set \
                 or raised after a failed line search: {} times; corrections recomputed with \
                 loose particles stiffened: {} (at most {} unknowns); dynamic bridges (explicit \
                 dynamics after a failure with no rescue left): {} ({} explicit steps, {:.1} s; \
                 work taken out by bridges {:.4e} N mm).\n",
                st.relaxed_steps,
                st.worst_accepted_residual,
                st.rescues,
                st.rescued_steps,
                rescued_by_position(&st.rescued_by),
                st.floor_raises,
                st.loose_marks,
                st.loose_unknowns_max,
                st.dynamic_bridges,
                st.dynamic_bridge_steps,
                st.dynamic_bridge_s,
                st.bridge_work
            );
        }
        Some(x) => explicit_summary(&mut s, x, control),
    }
    if let Some(e) = &r.en14651 {
        let _ = writeln!(
            s,
            "## EN 14651\n\n{}\n{}\n",
            e.to_markdown(),
            model_code_line(std::slice::from_ref(e))
        );
    }
    if let Some(a) = &r.astm_c1550 {
        let _ = writeln!(s, "## ASTM C1550\n\n{}\n", a.to_markdown());
    }
    if let Some(c) = &r.radial_cracks {
        let _ = writeln!(
            s,
            "## Radial cracks (last state; `crack_map.png`)\n\n| cracks | angles ° | angles \
             between ° | 3 at 120 ± {ANGLE_TOLERANCE_DEG}° | cracked / bottom-layer facets |\n|---|---|---|---|---|\n\
             | {} | {} | {} | {} | {} / {} |\n",
            c.cracks.len(),
            c.angles_text(),
            c.angles_between_text(),
            if c.is_paper_pattern() { "yes" } else { "no" },
            c.cracked_facets,
            c.layer_facets
        );
    }
    for row in &r.fiber_bands_at {
        let _ = writeln!(
            s,
            "## Fibers bridging the crack at {} {} mm (step {}, {:.4} mm; active: opening > 2 v_d)\n\n\
             ```\n{}```\nActive in bottom + middle: {}\n",
            control.name(),
            row.at_mm,
            row.step,
            row.control_mm,
            fiber_bands_csv(&row.counts),
            row.counts.active_bottom_plus_middle()
        );
    }
    if let Some(c) = &r.fiber_bands {
        let _ = writeln!(
            s,
            "## Fibers bridging the crack (last step; active: opening > 2 v_d)\n\n```\n{}```\n\
             Active in bottom + middle: {}\n",
            fiber_bands_csv(c),
            c.active_bottom_plus_middle()
        );
    }
    if r.kind == TestKind::Beam {
        let _ = writeln!(
            s,
            "## Fracture process zone (paper thresholds; EN 14651 loading rate)\n\n\
             | CMOD asked mm | CMOD mm | facets | total power J/s | width (extent) mm | width (90 % power) mm |\n\
             |---|---|---|---|---|---|"
        );
        for f in &r.fpz {
            let _ = writeln!(
                s,
                "| {} | {:.4} | {} | {:.4} | {:.1} | {:.1} |",
                f.at_mm,
                f.control_mm,
                f.summary.whole.facet_count,
                f.summary.whole.total_power_j_per_s + 0.0,
                f.summary.extent_width_mm(),
                f.summary.power_width_mm()
            );
        }
        s.push('\n');
    }
    if !r.notes.is_empty() {
        let _ = writeln!(s, "## Notes\n");
        for n in &r.notes {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{ordinal, rescued_by_position};

    #[test]
    fn rescued_steps_are_listed_by_the_rescue_position() {
        assert_eq!(rescued_by_position(&[0; 8]), "");
        assert_eq!(
            rescued_by_position(&[3, 0, 0, 1, 0, 0, 0, 2]),
            " (by the rescue's position in the list: 1st 3, 4th 1, 8th or later 2)"
        );
        let names = [1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 101].map(ordinal);
        assert_eq!(
            names,
            [
                "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd", "101st"
            ]
        );
    }
}

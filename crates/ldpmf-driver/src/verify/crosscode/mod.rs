//! The LDPM cross-code benchmark (Lale et al., arXiv:2603.13190; data
//! `../shared/benchmarks/ldpm-crosscode/`, BSD-3): build each specimen test from its Workbench
//! mesh (facets regenerated with `tessellate`) and its OAS deck, run it with the explicit solver
//! (or a modal analysis for free vibration), compare with every peer.

pub mod deck;
pub mod elastic;
pub mod modal;
pub mod peers;
pub mod static_system;

use std::path::{Path, PathBuf};
use std::time::Instant;

use ldpmf_assembly::constraint::{
    ConstraintSpec, Constraints, NodalForce, NodeRef, PrescribedDof, RigidPlate,
};
use ldpmf_assembly::model::{Dof, Model, dofs};
use ldpmf_assembly::nalgebra::Point3;
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::tessellation::{Facet, TessellationOptions, tessellate};
use ldpmf_geometry::workbench::WorkbenchMesh;

use crate::explicit::{ExplicitOptions, ExplicitSolver, MassScaling};
use crate::history::History;
use deck::{DeckMaterial, GaugeKind, M_TO_MM, OasDeck, PlateNodes};

/// Error type of the cross-code runs (message names the file/field and the fix).
pub type CrossError = Box<dyn std::error::Error + Send + Sync>;

/// The six specimen tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TestName {
    /// Unconfined compression, bonded platens.
    UcFixed,
    /// Unconfined compression, frictionless platens.
    UcFree,
    /// Direct tension of a dogbone.
    Dogbone,
    /// Confined (uniaxial-strain) compression.
    UniaxialStrain,
    /// Elastic free vibration of a cantilever prism.
    FreeVibration,
    /// Notched three-point bending (LDPM + FE).
    Tpb,
}

impl TestName {
    /// All tests.
    pub const ALL: [TestName; 6] = [
        TestName::FreeVibration,
        TestName::UcFixed,
        TestName::UcFree,
        TestName::Dogbone,
        TestName::UniaxialStrain,
        TestName::Tpb,
    ];

    /// Folder name in the benchmark.
    pub fn dir(self) -> &'static str {
        match self {
            TestName::UcFixed => "uc-fixed",
            TestName::UcFree => "uc-free",
            TestName::Dogbone => "dogbone",
            TestName::UniaxialStrain => "uniaxial-strain",
            TestName::FreeVibration => "free-vibration",
            TestName::Tpb => "tpb",
        }
    }

    /// From the folder name.
    pub fn parse(s: &str) -> Result<Self, CrossError> {
        Self::ALL.into_iter().find(|t| t.dir() == s).ok_or_else(|| {
            format!(
                "--test {s}: unknown test; use one of uc-fixed, uc-free, dogbone, uniaxial-strain, \
                 free-vibration, tpb"
            )
            .into()
        })
    }

    /// Folder holding the mesh (uc-free and free-vibration use the uc-fixed mesh, README).
    pub fn mesh_dir(self) -> &'static str {
        match self {
            TestName::UcFree | TestName::FreeVibration => "uc-fixed",
            t => t.dir(),
        }
    }
}

/// A benchmark test built and ready to run.
#[derive(Debug)]
pub struct Benchmark {
    /// Which test.
    pub test: TestName,
    /// The deck.
    pub deck: OasDeck,
    /// The regenerated facets.
    pub facets: Vec<Facet>,
    /// The model.
    pub model: Model,
    /// Constraints and loads.
    pub constraints: Constraints,
    /// Global OAS index of the first governing node (particles + 36 aux nodes per tet).
    pub first_governing: usize,
}

impl Benchmark {
    /// Builds `test` from the benchmark folder `data`.
    pub fn build(test: TestName, data: &Path) -> Result<Self, CrossError> {
        let mesh_dir = data.join(test.mesh_dir()).join("mesh");
        let mesh = WorkbenchMesh::read_dir(&mesh_dir)?;
        let opts = TessellationOptions::from_diameters(&mesh.diameters)?;
        let facets = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &opts)?;
        let deck_dir = data.join(test.dir()).join("oas_input");
        let fallback = data.join("uc-fixed").join("oas_input");
        let deck = OasDeck::read(&deck_dir, Some(&fallback))?;
        if let Some(n) = deck.particle_count
            && n != mesh.nodes.len()
        {
            return Err(format!(
                "{}: nodes.inp has {n} particles but the mesh in {} has {}; use the matching mesh",
                deck_dir.display(),
                mesh_dir.display(),
                mesh.nodes.len()
            )
            .into());
        }
        let Some(&material) = deck.tet_materials.first() else {
            return Err(format!(
                "{}/mechElems.inp: no LDPMTetra element found; the deck needs the LDPM tets",
                deck_dir.display()
            )
            .into());
        };
        if let Some((k, &other)) = deck
            .tet_materials
            .iter()
            .enumerate()
            .find(|&(_, &m)| m != material)
        {
            return Err(format!(
                "{}/mechElems.inp: LDPMTetra {k} uses material {other} but the first uses \
                 {material}; this runner supports one material for all LDPM tets",
                deck_dir.display()
            )
            .into());
        }
        let params: MatrixParams = match deck.materials.get(material) {
            Some(DeckMaterial::Ldpm(p)) | Some(DeckMaterial::ElasticLattice(p)) => (**p).clone(),
            _ => {
                return Err(format!(
                    "{}/materials.inp: material {material} of the LDPM tets is not an \
                     LDPMMaterial or VectMechMaterial",
                    deck_dir.display()
                )
                .into());
            }
        };
        let model = Model::new(&mesh.nodes, &mesh.tets, &facets, params).map_err(|e| {
            format!(
                "{}: cannot build the model from the mesh in {}: {e}",
                deck_dir.display(),
                mesh_dir.display()
            )
        })?;
        let first_governing = mesh.nodes.len() + 36 * mesh.tets.len();
        let constraints = constraints_of(&deck, &mesh.nodes, first_governing, &deck_dir)?;
        Ok(Self {
            test,
            deck,
            facets,
            model,
            constraints,
            first_governing,
        })
    }

    /// The node a global OAS index refers to.
    pub fn node_ref(&self, global: usize) -> Result<NodeRef, CrossError> {
        node_ref(
            global,
            self.model.n_nodes(),
            self.first_governing,
            self.deck.governing.len(),
        )
    }
}

fn node_ref(
    global: usize,
    n: usize,
    first_gov: usize,
    n_gov: usize,
) -> Result<NodeRef, CrossError> {
    if global < n {
        Ok(NodeRef::Node(global))
    } else if global >= first_gov && global - first_gov < n_gov {
        Ok(NodeRef::Governing(global - first_gov))
    } else {
        Err(format!(
            "OAS node {global} is neither a particle (< {n}) nor a governing node ({first_gov}..{}); \
             FE nodes are not supported by this runner",
            first_gov + n_gov
        )
        .into())
    }
}

/// Rigid plates, BCs and loads of the deck in model terms (mm, N; functions scaled m → mm for
/// translations, N m → N mm for moments).
fn constraints_of(
    deck: &OasDeck,
    nodes: &[Point3<f64>],
    first_gov: usize,
    deck_dir: &Path,
) -> Result<Constraints, CrossError> {
    let n_gov = deck.governing.len();
    let mut spec = ConstraintSpec {
        governing: deck.governing.clone(),
        histories: deck.functions.clone(),
        ..Default::default()
    };
    for p in &deck.plates {
        let g = match node_ref(p.governing, nodes.len(), first_gov, n_gov)? {
            NodeRef::Governing(g) => g,
            NodeRef::Node(n) => {
                return Err(format!(
                    "{}: rigid plate governed by particle {n}; only governing nodes supported",
                    deck_dir.display()
                )
                .into());
            }
        };
        let region = |k: usize| {
            deck.regions.get(k).copied().ok_or_else(|| {
                format!(
                    "{}/regions.inp: region {k} used by a rigid plate does not exist",
                    deck_dir.display()
                )
            })
        };
        let slaves: Vec<usize> = match p.nodes {
            PlateNodes::Inside(k) => {
                let r = region(k)?;
                (0..nodes.len())
                    .filter(|&i| r.contains(&nodes[i]))
                    .collect()
            }
            PlateNodes::Outside(k) => {
                let r = region(k)?;
                (0..nodes.len())
                    .filter(|&i| !r.contains(&nodes[i]))
                    .collect()
            }
            PlateNodes::Box { min, max } => Constraints::nodes_in_box(nodes, &min, &max),
        };
        spec.plates.push(RigidPlate {
            governing: g,
            slaves,
            dofs: p.dofs,
        });
    }
    for bc in &deck.bcs {
        let node = node_ref(bc.node, nodes.len(), first_gov, n_gov)?;
        for d in Dof::ALL {
            let k = d.offset();
            if let Some(f) = bc.kinematic[k] {
                spec.prescribed.push(PrescribedDof {
                    node,
                    dof: d,
                    history: f,
                    scale: if d.is_translation() { M_TO_MM } else { 1.0 },
                });
            }
            if let Some(f) = bc.load[k] {
                spec.forces.push(NodalForce {
                    node,
                    dof: d,
                    history: f,
                    scale: if d.is_translation() { 1.0 } else { 1e3 },
                });
            }
        }
    }
    Constraints::new(spec, nodes).map_err(|e| {
        format!(
            "{}: constraints/BCs of the deck (constraint.inp, mechBC.inp, functions.inp): {e}",
            deck_dir.display()
        )
        .into()
    })
}

/// Options of an explicit benchmark run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Times (s, ascending) at which VTU snapshots are written into `snapshot_dir`.
    pub snapshots: Vec<f64>,
    /// Folder of the snapshots (`<test>-<k>.vtu`, `<test>-<k>-nodes.vtu`, `<test>.pvd`).
    pub snapshot_dir: PathBuf,
    /// Explicit solver options.
    pub explicit: ExplicitOptions,
    /// End time, s (None: the deck's total time).
    pub end_time: Option<f64>,
    /// Output interval, s.
    pub output_every: f64,
}

/// An invalid [`RunOptions`] field.
#[derive(Debug, thiserror::Error)]
pub enum RunOptionsError {
    /// `output_every` is not a positive finite time.
    #[error("RunOptions.output_every = {0} s: must be a finite time > 0 s (e.g. 1e-4)")]
    OutputEvery(f64),
    /// A snapshot time is not finite or the list is not ascending.
    #[error(
        "RunOptions.snapshots[{index}] = {value} s: snapshot times must be finite and ascending"
    )]
    Snapshot {
        /// Position in the list.
        index: usize,
        /// The bad time, s.
        value: f64,
    },
}

impl RunOptions {
    /// Checks `output_every > 0` (finite) and that `snapshots` are finite and ascending.
    pub fn validate(&self) -> Result<(), RunOptionsError> {
        if !(self.output_every.is_finite() && self.output_every > 0.0) {
            return Err(RunOptionsError::OutputEvery(self.output_every));
        }
        for (k, &t) in self.snapshots.iter().enumerate() {
            if !t.is_finite() || (k > 0 && t < self.snapshots[k - 1]) {
                return Err(RunOptionsError::Snapshot { index: k, value: t });
            }
        }
        Ok(())
    }
}

/// Result of an explicit run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The history (gauges, energies).
    pub history: History,
    /// Steps done.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Stable step of the physical masses (before the safety factor), s.
    pub dt_physical: f64,
    /// Added mass fraction of the scaling.
    pub added_mass: f64,
    /// Wall time of the stepping, s.
    pub wall_s: f64,
    /// Mean wall time per step, ms.
    pub ms_per_step: f64,
}

impl Benchmark {
    /// Runs the deck with the explicit solver; the history has `time_s`, every deck gauge (mm,
    /// N, rad, N mm) and the energies (N mm = mJ).
    pub fn run_explicit(&mut self, opts: &RunOptions) -> Result<RunResult, CrossError> {
        opts.validate()?;
        let mut solver = ExplicitSolver::new(&self.model, &self.constraints, &opts.explicit)?;
        let end = opts.end_time.unwrap_or(self.deck.solver.total_time_s);
        let mut cols = vec!["time_s".to_string()];
        let gauges = self.deck.gauges.clone();
        let mut refs = Vec::new();
        for g in &gauges {
            let (unit, r) = match &g.kind {
                GaugeKind::Dof { node, dof } => (
                    if dof.is_translation() { "mm" } else { "rad" },
                    Some(self.node_ref(*node)?),
                ),
                GaugeKind::Force { node, dof } => (
                    if dof.is_translation() { "N" } else { "Nmm" },
                    Some(self.node_ref(*node)?),
                ),
                GaugeKind::Relative { .. } => ("mm", None),
            };
            let base = g.name.split('[').next().unwrap_or(&g.name).to_string();
            cols.push(format!("{base}_{unit}"));
            refs.push(r);
        }
        // Relative gauges: nearest model nodes to the two points.
        let nearest = |p: &Point3<f64>| {
            (0..self.model.n_nodes())
                .min_by(|&a, &b| {
                    (self.model.nodes[a] - p)
                        .norm()
                        .total_cmp(&(self.model.nodes[b] - p).norm())
                })
                .unwrap_or(0)
        };
        let rel: Vec<Option<(usize, usize)>> = gauges
            .iter()
            .map(|g| match &g.kind {
                GaugeKind::Relative { a, b, .. } => Some((nearest(a), nearest(b))),
                _ => None,
            })
            .collect();
        for c in [
            "W_ext_Nmm",
            "W_int_Nmm",
            "W_kin_Nmm",
            "W_damp_Nmm",
            "W_dissipated_Nmm",
            "W_elastic_Nmm",
            "energy_error_percent",
        ] {
            cols.push(c.to_string());
        }
        let mut history = History::new(cols);
        let sample = |solver: &ExplicitSolver, model: &Model| -> Vec<f64> {
            let mut row = vec![solver.time];
            for (k, g) in gauges.iter().enumerate() {
                let v = match (&g.kind, refs[k]) {
                    (GaugeKind::Dof { dof, .. }, Some(NodeRef::Node(n))) => {
                        dofs::get(&solver.u[n], *dof)
                    }
                    (GaugeKind::Dof { dof, .. }, Some(NodeRef::Governing(q))) => {
                        dofs::get(&solver.gov_u[q], *dof)
                    }
                    (GaugeKind::Force { dof, .. }, Some(NodeRef::Node(n))) => {
                        dofs::load_component(&solver.f_int[n], *dof)
                    }
                    (GaugeKind::Force { dof, .. }, Some(NodeRef::Governing(q))) => {
                        dofs::load_component(&solver.governing_internal_force(q), *dof)
                    }
                    (GaugeKind::Relative { dof, .. }, _) => match rel[k] {
                        Some((a, b)) => {
                            dofs::get(&solver.u[b], *dof) - dofs::get(&solver.u[a], *dof)
                        }
                        None => f64::NAN,
                    },
                    _ => f64::NAN,
                };
                row.push(v);
            }
            let e = solver.energies;
            row.extend_from_slice(&[
                e.external,
                e.internal,
                e.kinetic,
                e.damping,
                model.dissipated_energy(),
                model.elastic_energy(),
                e.balance_error_percent(),
            ]);
            row
        };
        let t0 = Instant::now();
        let mut next_out = 0.0;
        let mut next_snap = 0;
        let mut pvd = ldpmf_geometry::vtk::PvdCollection::new();
        if !opts.snapshots.is_empty() {
            std::fs::create_dir_all(&opts.snapshot_dir).map_err(|e| {
                format!(
                    "{}: cannot create the snapshot folder: {e}",
                    opts.snapshot_dir.display()
                )
            })?;
        }
        let mut last_print = Instant::now();
        while solver.time < end - 0.5 * solver.dt {
            solver.step(&mut self.model, &self.constraints)?;
            if solver.time >= next_out - 1e-12 {
                history.push(sample(&solver, &self.model))?;
                next_out += opts.output_every;
            }
            if next_snap < opts.snapshots.len() && solver.time >= opts.snapshots[next_snap] - 1e-12
            {
                let name = format!("{}-{next_snap}.vtu", self.test.dir());
                solver.write_snapshot(&self.model, &self.facets, &opts.snapshot_dir.join(&name))?;
                pvd.push(solver.time, name);
                next_snap += 1;
            }
            if last_print.elapsed().as_secs_f64() > 30.0 {
                last_print = Instant::now();
                let e = solver.energies;
                eprintln!(
                    "  t = {:.5} s, step {}, {:.2} ms/step, W_ext {:.4e} W_int {:.4e} W_kin {:.3e} error {:.3} %",
                    solver.time,
                    solver.step,
                    1e3 * t0.elapsed().as_secs_f64() / solver.step as f64,
                    e.external,
                    e.internal,
                    e.kinetic,
                    e.balance_error_percent()
                );
            }
        }
        history.push(sample(&solver, &self.model))?;
        if !opts.snapshots.is_empty() {
            pvd.write(&opts.snapshot_dir.join(format!("{}.pvd", self.test.dir())))?;
        }
        let wall = t0.elapsed().as_secs_f64();
        Ok(RunResult {
            history,
            steps: solver.step,
            dt: solver.dt,
            dt_physical: solver.dt_critical_physical * opts.explicit.safety,
            added_mass: solver.added_mass_fraction,
            wall_s: wall,
            ms_per_step: 1e3 * wall / solver.step.max(1) as f64,
        })
    }
}

/// One row of `crosscode-summary.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Test folder name.
    pub test: String,
    /// Quantity with unit.
    pub quantity: String,
    /// Smallest peer value.
    pub peers_min: f64,
    /// Largest peer value.
    pub peers_max: f64,
    /// Ours.
    pub ours: f64,
}

/// Replaces the rows of the tests in `rows` in the summary file (creating it), keeping others.
pub fn update_summary(path: &Path, rows: &[SummaryRow]) -> Result<(), CrossError> {
    let mut lines: Vec<String> = std::fs::read_to_string(path)
        .map(|t| t.lines().skip(1).map(str::to_string).collect())
        .unwrap_or_default();
    let tests: Vec<&str> = rows.iter().map(|r| r.test.as_str()).collect();
    lines.retain(|l| !tests.contains(&l.split(',').next().unwrap_or("")));
    for r in rows {
        lines.push(format!(
            "{},{},{:.6},{:.6},{:.6}",
            r.test, r.quantity, r.peers_min, r.peers_max, r.ours
        ));
    }
    lines.sort();
    let mut text = String::from("test,quantity,peers_min,peers_max,ours\n");
    for l in lines {
        text.push_str(&l);
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()).into())
}

/// The curve (x, y) of a test from our history, as the peers' `results` columns define it
/// (README "Test descriptions"): UC strain = |u|/200, stress = |load|/(100·100); dogbone u (mm),
/// stress = load/(60·50); uniaxial strain = |u|/200, stress = |load|/(π 50²).
pub fn our_curve(test: TestName, h: &History) -> Vec<(f64, f64)> {
    let u = h.values("u_mm").unwrap_or_default();
    let f = h.values("load_N").unwrap_or_default();
    u.iter()
        .zip(&f)
        .map(|(&u, &f)| match test {
            TestName::UcFixed | TestName::UcFree => (u.abs() / 200.0, f.abs() / 1.0e4),
            TestName::Dogbone => (u, f / (60.0 * 50.0)),
            TestName::UniaxialStrain => {
                (u.abs() / 200.0, f.abs() / (std::f64::consts::PI * 2500.0))
            }
            _ => (u, f),
        })
        .collect()
}

/// Path helper: `<root>/target/verify`.
pub fn verify_dir(root: &Path) -> PathBuf {
    root.join("target").join("verify")
}

/// Mass scaling used by default per test (module doc of `explicit`): selective scaling to a
/// target step; the loading times are 10³–10⁴ × the first periods, so inertia stays small.
/// The TPB is the exception that needs the smaller step: at 2e-6 s (+93 % of the beam's mass,
/// +943 % on the LDPM block) its load oscillates about ±300 N and the raw peak is 4064 N, 6.7 %
/// above the peers; at 1e-6 s (+15 %; LDPM +161 %) the peak is 3807 N, inside their band, but
/// P(u = 0.5 mm) is 1 % above it; at 5e-7 s (LDPM +0.55 %, 200 000 steps) peak, P(0.5 mm) and
/// P(1 mm) are all inside (docs/verification.md §9).
pub fn default_mass_scaling(test: TestName) -> MassScaling {
    match test {
        TestName::UniaxialStrain => MassScaling::TargetStep(4e-6),
        TestName::Tpb => MassScaling::TargetStep(5e-7),
        _ => MassScaling::TargetStep(2e-6),
    }
}

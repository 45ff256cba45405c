//! The meso-structure: from a specimen, a mix, a fiber specification and a seed to nodes,
//! tetrahedra, facets, cell masses, fibers and fiber-facet crossings (issue #3;
//! formulation.md §1, §4.1-4.2).
//!
//! Pipeline of [`Mesostructure::generate`], one timed stage each ([`StageTimes`]):
//! 1. surface nodes on the particle region at spacing `surface_spacing_factor * d0`
//!    ([`crate::surface`]);
//! 2. particle diameters from the mix until V_a0 = v_a0 V ([`crate::mix::draw_diameters`]);
//! 3. placement, largest first ([`crate::packing::pack`]);
//! 4. Delaunay of particles + surface nodes, slivers and tetrahedra outside the specimen
//!    removed ([`crate::delaunay::specimen_lattice`]);
//! 5. 12-facet tessellation ([`crate::tessellation::tessellate`]);
//! 6. cell volume, mass, static moment and inertia per node ([`crate::cell`]);
//! 7. fibers ([`crate::fiber::generate_fibers`]) and 8. crossings
//!    ([`crate::crossing::find_crossings`]).
//!
//! Reproducibility: one seed; sizes, positions and fibers use separate ChaCha8 streams (1, 2,
//! 3) of it, so changing the fiber specification does not move the particles. The parallel
//! stages (tessellation, crossings) give the same bits for any number of threads;
//! [`Mesostructure::content_hash`] checks it.
//!
//! Node order: particles (large to small, as placed), then surface nodes (corners, edges,
//! faces). A surface node has diameter 0 (Workbench convention); the tessellation gives it the
//! fictitious diameter `surface_diameter_factor * d0`.

use std::time::Instant;

use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::cell::{CellError, CellProperties, NodeMass, cell_properties};
use crate::crossing::{FiberCrossing, find_crossings};
use crate::delaunay::{
    DEFAULT_SLIVER_RATIO, DelaunayError, ExactDelaunay, Tetrahedralizer, specimen_lattice,
};
use crate::fiber::{Fiber, FiberError, FiberSpec, generate_fibers};
use crate::mix::{MixDesign, MixError, draw_diameters, mean_particle_volume, particle_volume};
use crate::packing::{PackingError, PackingOptions, pack};
use crate::specimen::{Aabb, Specimen, SpecimenError, SpecimenShape, SurfaceKind};
use crate::surface::surface_nodes;
use crate::tessellation::{
    Facet, SURFACE_DIAMETER_FACTOR, TessellationError, TessellationOptions, signed_tet_volume,
    tessellate,
};

/// Random stream of the particle sizes.
pub const STREAM_SIZES: u64 = 1;
/// Random stream of the particle positions.
pub const STREAM_PLACEMENT: u64 = 2;
/// Random stream of the fibers.
pub const STREAM_FIBERS: u64 = 3;

/// Relative tolerance of the check that the tetrahedra fill the specimen (the lattice volume
/// of [`Specimen::lattice_volume`]).
pub const VOLUME_TOLERANCE: f64 = 1e-9;

/// Every error of the generation, by stage. Messages name the field, the bad value and the
/// fix; the driver adds the scenario file.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// The mix design.
    #[error(transparent)]
    Mix(#[from] MixError),
    /// The specimen or the particle region.
    #[error(transparent)]
    Specimen(#[from] SpecimenError),
    /// The particle placement (volume fraction too high, particle larger than the specimen).
    #[error(transparent)]
    Packing(#[from] PackingError),
    /// The tetrahedralization.
    #[error(transparent)]
    Delaunay(#[from] DelaunayError),
    /// The tessellation.
    #[error(transparent)]
    Tessellation(#[from] TessellationError),
    /// The cell properties.
    #[error(transparent)]
    Cell(#[from] CellError),
    /// The fibers (fiber longer than the specimen allows, unreadable fiber list, ...).
    #[error(transparent)]
    Fiber(#[from] FiberError),
    /// A generation option is out of range.
    #[error("generation option `{field}` = {value} is invalid: {fix}")]
    Option {
        /// Field path, e.g. `generation.surface_spacing_factor`.
        field: String,
        /// The value given.
        value: f64,
        /// What to write instead.
        fix: String,
    },
    /// The tetrahedra do not fill the specimen (a notch not resolved by the surface nodes).
    #[error(
        "the tetrahedra of {specimen} add up to {tet_volume} mm^3 instead of {lattice_volume} \
         mm^3 (relative difference {relative:e}): the lattice does not conform to the \
         boundary; use a smaller generation.surface_spacing_factor"
    )]
    NonConforming {
        /// Specimen name.
        specimen: String,
        /// Sum of the kept tetrahedra, mm^3.
        tet_volume: f64,
        /// Expected, mm^3.
        lattice_volume: f64,
        /// Relative difference.
        relative: f64,
    },
    /// The meso-structure asked for is far larger than any machine can hold (most often
    /// lengths written in m instead of mm); see [`MAX_NODES`].
    #[error(
        "`{field}` = {value} gives about {estimate:.2e} {what}, more than the limit {limit:.0e} \
         ({specimen}): {fix}"
    )]
    TooLarge {
        /// Field path of the length that sets the count, e.g. `mix.grading.min_diameter_mm`.
        field: String,
        /// The value given, mm.
        value: f64,
        /// What is counted ("particles", "surface nodes").
        what: String,
        /// The estimated count.
        estimate: f64,
        /// The limit ([`MAX_NODES`]).
        limit: f64,
        /// The specimen (or particle region) it is counted in.
        specimen: String,
        /// What to write instead.
        fix: String,
    },
    /// The thread pool of [`Mesostructure::generate_in_pool`] could not be built.
    #[error("cannot start a pool of {threads} threads: {message}")]
    ThreadPool {
        /// Threads asked for.
        threads: usize,
        /// rayon's message.
        message: String,
    },
}

/// A box (mm) in a scenario file: `(min_mm: (x, y, z), max_mm: (x, y, z))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionBox {
    /// Lower corner, mm.
    pub min_mm: [f64; 3],
    /// Upper corner, mm.
    pub max_mm: [f64; 3],
}

impl RegionBox {
    /// As an [`Aabb`].
    pub fn aabb(&self) -> Aabb {
        Aabb::new(Point3::from(self.min_mm), Point3::from(self.max_mm))
    }
}

/// Options of the generation; the defaults are the Workbench rules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerationOptions {
    /// Surface node spacing as a multiple of d0 (formulation.md §1.4: about d0), default 1.
    #[serde(default = "default_spacing_factor")]
    pub surface_spacing_factor: f64,
    /// Fictitious diameter of surface nodes in the tessellation as a multiple of d0 (1.1).
    #[serde(default = "default_surface_diameter_factor")]
    pub surface_diameter_factor: f64,
    /// Placement rules (formulation.md §1.3).
    #[serde(default)]
    pub packing: PackingOptions,
    /// Tetrahedra with 6 V / L_mean^3 at or below this are flat and removed (1e-10).
    #[serde(default = "default_sliver_ratio")]
    pub sliver_ratio: f64,
}

fn default_spacing_factor() -> f64 {
    1.0
}
fn default_surface_diameter_factor() -> f64 {
    SURFACE_DIAMETER_FACTOR
}
fn default_sliver_ratio() -> f64 {
    DEFAULT_SLIVER_RATIO
}

impl Default for GenerationOptions {
    fn default() -> Self {
        GenerationOptions {
            surface_spacing_factor: default_spacing_factor(),
            surface_diameter_factor: default_surface_diameter_factor(),
            packing: PackingOptions::default(),
            sliver_ratio: default_sliver_ratio(),
        }
    }
}

impl GenerationOptions {
    /// Checks the options.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let bad = |field: &str, value: f64, fix: &str| GeometryError::Option {
            field: field.into(),
            value,
            fix: fix.into(),
        };
        if !(self.surface_spacing_factor.is_finite()
            && self.surface_spacing_factor >= 0.1
            && self.surface_spacing_factor <= 10.0)
        {
            return Err(bad(
                "generation.surface_spacing_factor",
                self.surface_spacing_factor,
                "a factor of d0 in [0.1, 10] (default 1.0)",
            ));
        }
        if !(self.surface_diameter_factor.is_finite() && self.surface_diameter_factor > 0.0) {
            return Err(bad(
                "generation.surface_diameter_factor",
                self.surface_diameter_factor,
                "a factor of d0 > 0 (Workbench 1.1)",
            ));
        }
        if !(self.sliver_ratio.is_finite() && (1e-12..1e-3).contains(&self.sliver_ratio)) {
            return Err(bad(
                "generation.sliver_ratio",
                self.sliver_ratio,
                "a ratio 6 V / L_mean^3 in [1e-12, 1e-3) (default 1e-10)",
            ));
        }
        self.packing.validate()?;
        Ok(())
    }
}

/// The most particles, and separately the most surface nodes, that
/// [`MesostructureSpec::validate`] lets through. A meso-structure has about 40–50 facets per
/// node, so 1e7 nodes are about 5e8 facets, more than a thousand times the 600 mm round panel
/// (433 260 facets) and far beyond 24 GiB. The limit is there to turn a slip of units (d0 in
/// m: 0.01 instead of 10 mm multiplies the count by 1e9) into an error before generation
/// exhausts the memory, not to bound real studies.
pub const MAX_NODES: f64 = 1e7;

/// The most fibers [`MesostructureSpec::validate`] lets through (a fine micro-fiber mix such
/// as PVA, d_f = 0.04 mm, L_f = 8 mm, V_f = 2 % in an EN 14651 beam, has about 2.5e7).
pub const MAX_FIBERS: f64 = 1e8;

/// What [`Mesostructure::generate`] is asked for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MesostructureSpec {
    /// The whole specimen.
    pub specimen: SpecimenShape,
    /// The box in which particles are generated (the rest is left to finite elements);
    /// `None`: the whole specimen.
    #[serde(default)]
    pub particle_region: Option<RegionBox>,
    /// The mix design.
    pub mix: MixDesign,
    /// The fibers; `None`: plain concrete.
    #[serde(default)]
    pub fibers: Option<FiberSpec>,
    /// Seed of all random draws.
    pub seed: u64,
    /// Generation options.
    #[serde(default)]
    pub options: GenerationOptions,
}

impl MesostructureSpec {
    /// Checks the whole specification before any heavy work; returns the particle region.
    pub fn validate(&self) -> Result<SpecimenShape, GeometryError> {
        self.specimen.validate()?;
        self.mix.validate()?;
        self.options.validate()?;
        if let Some(f) = &self.fibers {
            f.validate()?;
            // Fail before the heavy stages if a fiber list cannot be read.
            if let crate::fiber::DistributionSpec::List { path } = &f.distribution {
                crate::fiber::read_fiber_list(path)?;
            }
        }
        let region = match &self.particle_region {
            Some(b) => self.specimen.clipped(&b.aabb())?,
            None => self.specimen.clone(),
        };
        region.validate()?;
        self.check_size(&region)?;
        Ok(region)
    }

    /// Estimates of the particle, surface-node and fiber counts in `region` against
    /// [`MAX_NODES`] and [`MAX_FIBERS`], before anything is allocated.
    fn check_size(&self, region: &SpecimenShape) -> Result<(), GeometryError> {
        let name = region.name();
        let d0 = self.mix.grading.d0();
        let too_large = |field: &str, value: f64, what: &str, estimate: f64, fix: String| {
            GeometryError::TooLarge {
                field: field.into(),
                value,
                what: what.into(),
                estimate,
                limit: MAX_NODES,
                specimen: name.clone(),
                fix,
            }
        };
        let units = "lengths are mm (d0 = 10.0 for 10 mm, not 0.01); for a finer grading model \
                     a smaller specimen or a particle_region";
        let target = self.mix.simulated_volume_fraction() * region.volume();
        let particles = target / mean_particle_volume(&self.mix.grading);
        if !(particles.is_finite() && particles <= MAX_NODES) {
            return Err(too_large(
                "mix.grading.min_diameter_mm",
                d0,
                "particles",
                particles,
                units.into(),
            ));
        }
        let spacing = self.surface_spacing();
        let e = region.bounds().extent();
        let surface = 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x) / (spacing * spacing);
        if !(surface.is_finite() && surface <= MAX_NODES) {
            return Err(too_large(
                "mix.grading.min_diameter_mm",
                d0,
                "surface nodes",
                surface,
                format!(
                    "the surface spacing is generation.surface_spacing_factor ({}) x d0; {units}",
                    self.options.surface_spacing_factor
                ),
            ));
        }
        if let Some(f) = &self.fibers
            && !matches!(f.distribution, crate::fiber::DistributionSpec::List { .. })
        {
            let volume = region.volume();
            let n = crate::fiber::fiber_count_real(f.volume_fraction, volume, f.diameter, f.length);
            if !(n.is_finite() && n <= MAX_FIBERS) {
                return Err(GeometryError::Fiber(FiberError::InvalidSpec {
                    field: "fibers.diameter_mm".into(),
                    value: format!("{}", f.diameter),
                    fix: format!(
                        "with length_mm = {} and volume_fraction = {} this gives about {n:.2e} \
                         fibers in the {volume:.4e} mm^3 of {name}, more than the limit \
                         {MAX_FIBERS:.0e}; lengths are mm (a 0.55 mm fiber is 0.55, not 0.00055)",
                        f.length, f.volume_fraction
                    ),
                }));
            }
        }
        Ok(())
    }

    /// Surface node spacing, mm.
    pub fn surface_spacing(&self) -> f64 {
        self.options.surface_spacing_factor * self.mix.grading.d0()
    }
}

/// What a node is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum NodeKind {
    /// An aggregate particle centre.
    Particle,
    /// A surface node on a corner, an edge or a face.
    Surface(SurfaceKind),
}

/// A lattice node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Position, mm.
    pub position: Point3<f64>,
    /// Particle diameter, mm; 0 for surface nodes (Workbench convention).
    pub diameter: f64,
    /// Particle or surface node.
    pub kind: NodeKind,
}

impl Node {
    /// Is this a surface node?
    pub fn is_surface(&self) -> bool {
        matches!(self.kind, NodeKind::Surface(_))
    }
}

/// Wall-clock time of each stage, s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Validation and surface nodes.
    pub surface: f64,
    /// Particle sizes.
    pub sizes: f64,
    /// Placement.
    pub packing: f64,
    /// Delaunay and removal.
    pub delaunay: f64,
    /// Tessellation.
    pub tessellation: f64,
    /// Cell volumes, masses and inertias.
    pub cells: f64,
    /// Fiber placement.
    pub fibers: f64,
    /// Fiber-facet crossings.
    pub crossings: f64,
    /// All stages.
    pub total: f64,
}

/// Counts, volumes and timings of a meso-structure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Name of the particle region (the meshed specimen).
    pub specimen: String,
    /// Seed.
    pub seed: u64,
    /// The tetrahedralizer used.
    pub tetrahedralizer: String,
    /// Surface node spacing, mm.
    pub surface_spacing_mm: f64,
    /// Aggregate particles.
    pub particles: usize,
    /// Surface nodes (corners + edges + faces).
    pub surface_nodes: usize,
    /// Surface nodes on corners.
    pub corner_nodes: usize,
    /// Surface nodes on edges.
    pub edge_nodes: usize,
    /// Tetrahedra of the Delaunay triangulation.
    pub delaunay_tetrahedra: usize,
    /// Flat tetrahedra removed.
    pub removed_slivers: usize,
    /// Tetrahedra outside the specimen removed (notch).
    pub removed_outside: usize,
    /// Tetrahedra kept.
    pub tetrahedra: usize,
    /// Facets (12 per tetrahedron).
    pub facets: usize,
    /// Fibers.
    pub fibers: usize,
    /// Fiber-facet crossings.
    pub crossings: usize,
    /// Volume of the particle region, mm^3.
    pub specimen_volume_mm3: f64,
    /// Volume the lattice should fill ([`Specimen::lattice_volume`]), mm^3.
    pub lattice_volume_mm3: f64,
    /// Sum of the tetrahedron volumes, mm^3.
    pub tetrahedra_volume_mm3: f64,
    /// Sum of the cell volumes, mm^3.
    pub cell_volume_mm3: f64,
    /// Total node mass, t.
    pub mass_t: f64,
    /// Aggregate volume fraction v_a of the mix.
    pub aggregate_fraction: f64,
    /// Simulated aggregate volume fraction v_a0 (requested).
    pub simulated_aggregate_fraction: f64,
    /// Requested simulated aggregate volume V_a0 = v_a0 V, mm^3.
    pub target_aggregate_volume_mm3: f64,
    /// Volume of the placed particles, mm^3.
    pub placed_aggregate_volume_mm3: f64,
    /// Trial points drawn by the placement.
    pub packing_trials: u64,
    /// Fiber volume / specimen volume (below V_f when trimming).
    pub fiber_volume_fraction: f64,
    /// Stage timings, s.
    pub times: StageTimes,
}

/// A meso-structure (issue #3): nodes, tetrahedra, facets, cells, fibers, crossings.
#[derive(Debug, Clone)]
pub struct Mesostructure {
    /// What it was generated from.
    pub spec: MesostructureSpec,
    /// The region that carries particles (the specimen, or its part inside
    /// `spec.particle_region`).
    pub region: SpecimenShape,
    /// Particles, then surface nodes.
    pub nodes: Vec<Node>,
    /// Tetrahedra (node indices), positively oriented, lowest node first, sorted.
    pub tetrahedra: Vec<[usize; 4]>,
    /// Facets: `12 t .. 12 t + 12` belong to tetrahedron `t` (formulation.md §1.5).
    pub facets: Vec<Facet>,
    /// Geometric cell properties per node: volume, first and second moments about the node.
    pub cells: Vec<CellProperties>,
    /// Mass, static moment and 6x6 inertia per node (density of the mix).
    pub masses: Vec<NodeMass>,
    /// Fibers.
    pub fibers: Vec<Fiber>,
    /// Fiber-facet crossings, sorted by (fiber, facet).
    pub crossings: Vec<FiberCrossing>,
    /// Counts, volumes, timings.
    pub summary: Summary,
}

fn seconds(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

impl Mesostructure {
    /// Generates the meso-structure of `spec` with the default tetrahedralizer, in the current
    /// rayon pool.
    pub fn generate(spec: &MesostructureSpec) -> Result<Mesostructure, GeometryError> {
        Self::generate_with(spec, &ExactDelaunay)
    }

    /// Generates inside a new rayon pool of `threads` threads (the result is the same for any
    /// number).
    pub fn generate_in_pool(
        spec: &MesostructureSpec,
        threads: usize,
    ) -> Result<Mesostructure, GeometryError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| GeometryError::ThreadPool {
                threads,
                message: e.to_string(),
            })?;
        pool.install(|| Self::generate(spec))
    }

    /// Generates the meso-structure of `spec` with the given tetrahedralizer.
    pub fn generate_with(
        spec: &MesostructureSpec,
        tetrahedralizer: &dyn Tetrahedralizer,
    ) -> Result<Mesostructure, GeometryError> {
        let start = Instant::now();
        let mut times = StageTimes::default();

        // 1. Validation, surface nodes.
        let t = Instant::now();
        let region = spec.validate()?;
        let d0 = spec.mix.grading.d0();
        let spacing = spec.surface_spacing();
        let surface = surface_nodes(&region, spacing)?;
        let surface_positions: Vec<Point3<f64>> = surface.iter().map(|s| s.position).collect();
        times.surface = seconds(t);

        // 2. Sizes.
        let t = Instant::now();
        let volume = region.volume();
        let v_a = spec.mix.aggregate_volume_fraction();
        let v_a0 = spec.mix.simulated_volume_fraction();
        let target = v_a0 * volume;
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        rng.set_stream(STREAM_SIZES);
        let diameters = draw_diameters(&spec.mix.grading, target, &mut rng);
        times.sizes = seconds(t);

        // 3. Placement.
        let t = Instant::now();
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        rng.set_stream(STREAM_PLACEMENT);
        let packing = pack(
            &region,
            &diameters,
            &surface_positions,
            d0,
            &spec.options.packing,
            &mut rng,
        )?;
        times.packing = seconds(t);

        let mut nodes: Vec<Node> = packing
            .particles
            .iter()
            .map(|p| Node {
                position: p.center,
                diameter: p.diameter,
                kind: NodeKind::Particle,
            })
            .collect();
        nodes.extend(surface.iter().map(|s| Node {
            position: s.position,
            diameter: 0.0,
            kind: NodeKind::Surface(s.kind),
        }));
        let positions: Vec<Point3<f64>> = nodes.iter().map(|n| n.position).collect();
        let node_diameters: Vec<f64> = nodes.iter().map(|n| n.diameter).collect();

        // 4. Delaunay.
        let t = Instant::now();
        let lattice = specimen_lattice(
            &positions,
            &region,
            tetrahedralizer,
            spec.options.sliver_ratio,
        )?;
        let tet_volume: f64 = lattice
            .tetrahedra
            .iter()
            .map(|t| {
                signed_tet_volume(
                    &positions[t[0]],
                    &positions[t[1]],
                    &positions[t[2]],
                    &positions[t[3]],
                )
            })
            .sum();
        let lattice_volume = region.lattice_volume(spacing);
        let relative = (tet_volume - lattice_volume).abs() / lattice_volume;
        if relative.is_nan() || relative > VOLUME_TOLERANCE {
            return Err(GeometryError::NonConforming {
                specimen: region.name(),
                tet_volume,
                lattice_volume,
                relative,
            });
        }
        times.delaunay = seconds(t);

        // 5. Tessellation.
        let t = Instant::now();
        let mut options = TessellationOptions::new(d0)?;
        options.surface_diameter_factor = spec.options.surface_diameter_factor;
        let facets = tessellate(&positions, &node_diameters, &lattice.tetrahedra, &options)?;
        times.tessellation = seconds(t);

        // 6. Cells.
        let t = Instant::now();
        let cells = cell_properties(&positions, &lattice.tetrahedra, &facets)?;
        let rho = spec.mix.density_t_mm3();
        let masses: Vec<NodeMass> = cells.iter().map(|c| c.with_density(rho)).collect();
        times.cells = seconds(t);

        // 7. Fibers.
        let t = Instant::now();
        let fibers = match &spec.fibers {
            Some(f) => {
                let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
                rng.set_stream(STREAM_FIBERS);
                generate_fibers(f, &region, &mut rng)?
            }
            None => Vec::new(),
        };
        times.fibers = seconds(t);

        // 8. Crossings.
        let t = Instant::now();
        let crossings = if fibers.is_empty() {
            Vec::new()
        } else {
            find_crossings(&facets, &fibers)
        };
        times.crossings = seconds(t);
        times.total = seconds(start);

        let count = |k: SurfaceKind| surface.iter().filter(|s| s.kind == k).count();
        let fiber_volume = spec
            .fibers
            .as_ref()
            .map_or(0.0, |f| crate::fiber::fiber_volume(&fibers, f.diameter));
        let summary = Summary {
            specimen: region.name(),
            seed: spec.seed,
            tetrahedralizer: tetrahedralizer.name(),
            surface_spacing_mm: spacing,
            particles: packing.particles.len(),
            surface_nodes: surface.len(),
            corner_nodes: count(SurfaceKind::Corner),
            edge_nodes: count(SurfaceKind::Edge),
            delaunay_tetrahedra: lattice.delaunay_tetrahedra,
            removed_slivers: lattice.removed_slivers,
            removed_outside: lattice.removed_outside,
            tetrahedra: lattice.tetrahedra.len(),
            facets: facets.len(),
            fibers: fibers.len(),
            crossings: crossings.len(),
            specimen_volume_mm3: volume,
            lattice_volume_mm3: lattice_volume,
            tetrahedra_volume_mm3: tet_volume,
            cell_volume_mm3: cells.iter().map(|c| c.volume).sum(),
            mass_t: masses.iter().map(|m| m.mass).sum(),
            aggregate_fraction: v_a,
            simulated_aggregate_fraction: v_a0,
            target_aggregate_volume_mm3: target,
            placed_aggregate_volume_mm3: packing
                .particles
                .iter()
                .map(|p| particle_volume(p.diameter))
                .sum(),
            packing_trials: packing.trials,
            fiber_volume_fraction: fiber_volume / volume,
            times,
        };
        Ok(Mesostructure {
            spec: spec.clone(),
            region,
            nodes,
            tetrahedra: lattice.tetrahedra,
            facets,
            cells,
            masses,
            fibers,
            crossings,
            summary,
        })
    }

    /// Node positions, mm.
    pub fn positions(&self) -> Vec<Point3<f64>> {
        self.nodes.iter().map(|n| n.position).collect()
    }

    /// Node diameters, mm (0 for surface nodes).
    pub fn diameters(&self) -> Vec<f64> {
        self.nodes.iter().map(|n| n.diameter).collect()
    }

    /// FNV-1a (64 bit) hash of the bit patterns of every node (position, diameter, kind),
    /// tetrahedron, facet (all fields), cell (volume, moments), node mass, fiber and crossing:
    /// equal for equal meso-structures, whatever the number of threads. Timings are not
    /// included.
    pub fn content_hash(&self) -> u64 {
        let mut h = Fnv1a::new();
        h.write_u64(self.spec.seed);
        h.write_usize(self.nodes.len());
        for n in &self.nodes {
            h.write_point(&n.position);
            h.write_f64(n.diameter);
            h.write_u64(match n.kind {
                NodeKind::Particle => 0,
                NodeKind::Surface(SurfaceKind::Corner) => 1,
                NodeKind::Surface(SurfaceKind::Edge) => 2,
                NodeKind::Surface(SurfaceKind::Face) => 3,
            });
        }
        h.write_usize(self.tetrahedra.len());
        for t in &self.tetrahedra {
            for &k in t {
                h.write_usize(k);
            }
        }
        h.write_usize(self.facets.len());
        for f in &self.facets {
            h.write_usize(f.tet);
            h.write_usize(f.i);
            h.write_usize(f.j);
            for v in &f.vertices {
                h.write_point(v);
            }
            h.write_f64(f.area);
            h.write_f64(f.projected_area);
            h.write_point(&f.centroid);
            for v in [&f.n, &f.m, &f.l] {
                h.write_f64(v.x);
                h.write_f64(v.y);
                h.write_f64(v.z);
            }
            h.write_f64(f.length);
            h.write_f64(f.sub_volume);
        }
        for c in &self.cells {
            h.write_f64(c.volume);
            for v in c.first_moment.iter().chain(c.second_moment.iter()) {
                h.write_f64(*v);
            }
        }
        for m in &self.masses {
            h.write_f64(m.mass);
            for v in m.static_moment.iter().chain(m.inertia.iter()) {
                h.write_f64(*v);
            }
        }
        h.write_usize(self.fibers.len());
        for f in &self.fibers {
            h.write_point(&f.a);
            h.write_point(&f.b);
        }
        h.write_usize(self.crossings.len());
        for c in &self.crossings {
            h.write_usize(c.facet);
            h.write_usize(c.fiber);
            h.write_f64(c.direction.x);
            h.write_f64(c.direction.y);
            h.write_f64(c.direction.z);
            h.write_f64(c.l_short);
            h.write_f64(c.l_long);
            h.write_point(&c.point);
        }
        h.finish()
    }
}

/// The 64-bit FNV-1a hash (Fowler-Noll-Vo; offset basis 0xcbf29ce484222325, prime
/// 0x100000001b3), fed byte by byte with little-endian bit patterns.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv1a {
    /// A hasher at the offset basis.
    pub fn new() -> Fnv1a {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    /// Feeds bytes.
    #[inline]
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds a u64 (little-endian).
    #[inline]
    pub fn write_u64(&mut self, v: u64) {
        self.write(&v.to_le_bytes());
    }

    /// Feeds a usize as u64.
    #[inline]
    pub fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }

    /// Feeds the bit pattern of an f64.
    #[inline]
    pub fn write_f64(&mut self, v: f64) {
        self.write_u64(v.to_bits());
    }

    /// Feeds x, y, z.
    #[inline]
    pub fn write_point(&mut self, p: &Point3<f64>) {
        self.write_f64(p.x);
        self.write_f64(p.y);
        self.write_f64(p.z);
    }

    /// The hash value.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

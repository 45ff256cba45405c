//! Particle placement (formulation.md §1.3): largest first, random trial points uniform in the
//! specimen, with the Workbench rejection rules, in O(N) through uniform grids.
//!
//! A trial centre x for a particle of diameter d is rejected if
//! - the sphere pokes out of the specimen: signed distance < d/2;
//! - it is closer than d/2 + c_s d0 to a surface node (c_s = 0.55, Workbench);
//! - it overlaps a placed particle j: |x - x_j| < (d + d_j)/2 + delta, delta = c_g d0
//!   (c_g = 0.2, Workbench).
//!
//! Packing fails with [`PackingError::VolumeFractionTooHigh`] (requested and achieved volume
//! fractions) when a particle finds no place within `max_attempts_per_particle` trials; it never
//! loops without end.

use nalgebra::{Point3, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::mix::particle_volume;
use crate::specimen::Specimen;

/// Options of the placement; defaults are the Workbench values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingOptions {
    /// Minimum gap between particle surfaces delta as a multiple of d0 (Workbench 0.2).
    #[serde(default = "default_gap")]
    pub gap_factor: f64,
    /// Minimum distance of a particle surface from a surface node as a multiple of d0
    /// (Workbench 0.55).
    #[serde(default = "default_clearance")]
    pub surface_clearance_factor: f64,
    /// Trials per particle before giving up (Workbench maxIter 50000).
    #[serde(default = "default_attempts")]
    pub max_attempts_per_particle: usize,
}

fn default_gap() -> f64 {
    0.2
}
fn default_clearance() -> f64 {
    0.55
}
fn default_attempts() -> usize {
    50_000
}

impl Default for PackingOptions {
    fn default() -> Self {
        PackingOptions {
            gap_factor: default_gap(),
            surface_clearance_factor: default_clearance(),
            max_attempts_per_particle: default_attempts(),
        }
    }
}

impl PackingOptions {
    /// Checks the factors (finite, >= 0) and the attempt budget (>= 1).
    pub fn validate(&self) -> Result<(), PackingError> {
        let bad = |field: &str, value: f64, fix: &str| PackingError::Invalid {
            field: field.to_string(),
            value,
            fix: fix.to_string(),
        };
        if !(self.gap_factor.is_finite() && self.gap_factor >= 0.0) {
            return Err(bad(
                "generation.packing.gap_factor",
                self.gap_factor,
                "a factor >= 0 of d0 (Workbench 0.2)",
            ));
        }
        if !(self.surface_clearance_factor.is_finite() && self.surface_clearance_factor >= 0.0) {
            return Err(bad(
                "generation.packing.surface_clearance_factor",
                self.surface_clearance_factor,
                "a factor >= 0 of d0 (Workbench 0.55)",
            ));
        }
        if self.max_attempts_per_particle == 0 {
            return Err(bad(
                "generation.packing.max_attempts_per_particle",
                0.0,
                "allow at least one trial (Workbench 50000)",
            ));
        }
        Ok(())
    }
}

/// A placed aggregate particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Centre, mm.
    pub center: Point3<f64>,
    /// Diameter, mm.
    pub diameter: f64,
}

/// Errors of the placement.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PackingError {
    /// A particle found no place: the requested aggregate volume does not fit.
    #[error(
        "volume fraction too high: the requested simulated aggregate volume fraction \
         {requested:.4} does not fit in {specimen}; placing stopped at {achieved:.4} \
         ({placed} of {total} particles; particle {placed} of d = {diameter:.3} mm found no \
         place in {attempts} trials). Fix: lower the aggregate content (cement, w/c, air or \
         grading of the mix), raise d0, use a larger specimen, or raise \
         generation.packing.max_attempts_per_particle"
    )]
    VolumeFractionTooHigh {
        /// Requested V_a0 / V.
        requested: f64,
        /// Placed volume / V when placing stopped.
        achieved: f64,
        /// Particles placed.
        placed: usize,
        /// Particles to place.
        total: usize,
        /// Diameter of the particle that found no place, mm.
        diameter: f64,
        /// Trials made for it.
        attempts: usize,
        /// Specimen name.
        specimen: String,
    },
    /// The largest particle (with its clearance) is larger than the specimen.
    #[error(
        "degenerate specimen dimensions: a particle of d = {diameter} mm does not fit in \
         {specimen} (extent {extent:?} mm); use a larger specimen or a smaller da"
    )]
    ParticleDoesNotFit {
        /// Diameter, mm.
        diameter: f64,
        /// Specimen name.
        specimen: String,
        /// Bounding-box extent, mm.
        extent: [f64; 3],
    },
    /// An option is out of range.
    #[error("packing option `{field}` = {value} is invalid: {fix}")]
    Invalid {
        /// Field path.
        field: String,
        /// The value given.
        value: f64,
        /// What to write instead.
        fix: String,
    },
}

/// Result of the placement.
#[derive(Debug, Clone, PartialEq)]
pub struct Packing {
    /// The particles, in the order placed (large to small).
    pub particles: Vec<Particle>,
    /// Total number of trial points drawn.
    pub trials: u64,
}

/// A uniform grid of points for neighbour queries within one cell size.
struct Grid {
    origin: Point3<f64>,
    inv_cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl Grid {
    fn new(lo: Point3<f64>, hi: Point3<f64>, cell: f64) -> Grid {
        let cell = cell.max(1e-9);
        let mut dims = [1usize; 3];
        for k in 0..3 {
            let n = ((hi[k] - lo[k]) / cell).floor() + 1.0;
            // The specimen is finite and the cell at least d0-sized, so this stays small.
            dims[k] = if n.is_finite() && n >= 1.0 {
                (n as usize).min(1 << 20)
            } else {
                1
            };
        }
        Grid {
            origin: lo,
            inv_cell: 1.0 / cell,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
        }
    }

    #[inline]
    fn coord(&self, p: &Point3<f64>, k: usize) -> usize {
        let c = ((p[k] - self.origin[k]) * self.inv_cell).floor();
        if c <= 0.0 {
            0
        } else {
            (c as usize).min(self.dims[k] - 1)
        }
    }

    #[inline]
    fn insert(&mut self, p: &Point3<f64>, id: u32) {
        let (i, j, k) = (self.coord(p, 0), self.coord(p, 1), self.coord(p, 2));
        self.cells[(k * self.dims[1] + j) * self.dims[0] + i].push(id);
    }

    /// Calls `f` for every id in the 27 cells around `p`; stops when `f` returns true and
    /// returns true then.
    #[inline]
    fn any_near(&self, p: &Point3<f64>, mut f: impl FnMut(u32) -> bool) -> bool {
        let c = [self.coord(p, 0), self.coord(p, 1), self.coord(p, 2)];
        let lo = |k: usize| c[k].saturating_sub(1);
        let hi = |k: usize| (c[k] + 1).min(self.dims[k] - 1);
        for k in lo(2)..=hi(2) {
            for j in lo(1)..=hi(1) {
                let row = (k * self.dims[1] + j) * self.dims[0];
                for i in lo(0)..=hi(0) {
                    if self.cells[row + i].iter().any(|&id| f(id)) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Places particles of the given diameters (mm, large to small, as from
/// [`crate::mix::draw_diameters`]) in `specimen`, avoiding the `surface_nodes` (mm), by the
/// rules of formulation.md §1.3 with `d0` (mm) the smallest simulated diameter. Deterministic
/// for a given rng state; sequential on purpose (the order of draws fixes the result).
pub fn pack(
    specimen: &dyn Specimen,
    diameters: &[f64],
    surface_nodes: &[Point3<f64>],
    d0: f64,
    options: &PackingOptions,
    rng: &mut impl Rng,
) -> Result<Packing, PackingError> {
    options.validate()?;
    let bounds = specimen.bounds();
    let volume = specimen.volume();
    let d_max = diameters.iter().copied().fold(0.0, f64::max);
    let gap = options.gap_factor * d0;
    let clearance = options.surface_clearance_factor * d0;
    let total_volume: f64 = diameters.iter().map(|&d| particle_volume(d)).sum();
    let requested = total_volume / volume;

    let extent = bounds.extent();
    if diameters
        .first()
        .is_some_and(|&d| (0..3).any(|k| extent[k] < d))
    {
        return Err(PackingError::ParticleDoesNotFit {
            diameter: diameters[0],
            specimen: specimen.name(),
            extent: extent.into(),
        });
    }

    let margin = Vector3::repeat(d_max + gap + clearance);
    let lo = bounds.min - margin;
    let hi = bounds.max + margin;
    // Cells at least d0-sized (d_max >= d0 whenever a particle was drawn; with none and no
    // gap or clearance the cells would otherwise shrink to nothing).
    let mut particle_grid = Grid::new(lo, hi, (d_max + gap).max(d0));
    let mut surface_grid = Grid::new(lo, hi, (0.5 * d_max + clearance).max(0.5 * d0));
    for (k, p) in surface_nodes.iter().enumerate() {
        surface_grid.insert(p, k as u32);
    }

    let mut particles: Vec<Particle> = Vec::with_capacity(diameters.len());
    let mut placed_volume = 0.0;
    let mut trials: u64 = 0;
    for &d in diameters {
        let r = 0.5 * d;
        let box_lo = bounds.min + Vector3::repeat(r);
        let span = bounds.extent() - Vector3::repeat(d);
        let surface_limit_sq = (r + clearance) * (r + clearance);
        let mut placed = false;
        for _ in 0..options.max_attempts_per_particle {
            trials += 1;
            let (u, v, w): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
            let x = Point3::new(
                box_lo.x + u * span.x,
                box_lo.y + v * span.y,
                box_lo.z + w * span.z,
            );
            if specimen.signed_distance(&x) < r {
                continue;
            }
            if surface_grid.any_near(&x, |id| {
                (surface_nodes[id as usize] - x).norm_squared() < surface_limit_sq
            }) {
                continue;
            }
            if particle_grid.any_near(&x, |id| {
                let q = &particles[id as usize];
                let limit = r + 0.5 * q.diameter + gap;
                (q.center - x).norm_squared() < limit * limit
            }) {
                continue;
            }
            particle_grid.insert(&x, particles.len() as u32);
            particles.push(Particle {
                center: x,
                diameter: d,
            });
            placed_volume += particle_volume(d);
            placed = true;
            break;
        }
        if !placed {
            return Err(PackingError::VolumeFractionTooHigh {
                requested,
                achieved: placed_volume / volume,
                placed: particles.len(),
                total: diameters.len(),
                diameter: d,
                attempts: options.max_attempts_per_particle,
                specimen: specimen.name(),
            });
        }
    }
    Ok(Packing { particles, trials })
}

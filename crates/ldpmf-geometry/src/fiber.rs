//! Fibers of an LDPM-F meso-structure: the straight fiber segment, the fiber specification of a
//! scenario, the fiber count from the volume fraction and the placement inside a specimen
//! (formulation.md §4.1; Jin et al. 2016, Section 2.2).
//!
//! Lengths in mm, volumes in mm^3, volume fractions dimensionless (0.0045 = 0.45 %).
//!
//! Usage (the caller owns the seed):
//!
//! ```
//! use ldpmf_geometry::fiber::{FiberSpec, generate_fibers};
//! use ldpmf_geometry::specimen::{NotchedPrism, Specimen};
//! use rand::SeedableRng;
//!
//! let spec: FiberSpec =
//!     ron::from_str("(length_mm: 50.0, diameter_mm: 1.0, volume_fraction: 0.0045)").unwrap();
//! let beam = NotchedPrism::en14651();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let fibers = generate_fibers(&spec, &beam, &mut rng).unwrap();
//! assert_eq!(fibers.len(), spec.count(beam.volume())); // 1417 SF-35 fibers
//! ```
//!
//! Positions and orientations come from a [`FiberDistribution`]; the built-ins are selected in
//! the scenario file by [`DistributionSpec`].

mod distribution;
mod list;
mod orientation;

pub use distribution::{
    ClusterCentres, Clustered, DirectionSampler, DistributionSpec, FiberDistribution, FiberRequest,
    Isotropic, MidpointSampler, PreferredOrientation, Settling, place_random_fibers,
    segment_inside, trim_to_specimen, uniform_point_in,
};
pub use list::{FiberList, read_fiber_list, write_fiber_list};
pub use orientation::Orientation;

use nalgebra::{Point3, Vector3};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::specimen::Specimen;

/// A straight fiber: the segment from end `a` to end `b` (mm), formulation.md §4.1.
///
/// Invariant (kept by [`Fiber::new`]): `length = |b - a| > 0` and `direction = (b - a)/length`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fiber {
    /// First end, mm.
    pub a: Point3<f64>,
    /// Second end, mm.
    pub b: Point3<f64>,
    /// Length |b - a|, mm.
    pub length: f64,
    /// Unit direction (b - a)/|b - a|.
    pub direction: Vector3<f64>,
}

impl Fiber {
    /// The fiber from `a` to `b` (mm). `None` when the ends coincide or are not finite.
    pub fn new(a: Point3<f64>, b: Point3<f64>) -> Option<Fiber> {
        let d = b - a;
        let length = d.norm();
        if !(length.is_finite() && length > 0.0) {
            return None;
        }
        Some(Fiber {
            a,
            b,
            length,
            direction: d / length,
        })
    }

    /// The fiber of length `length` (mm) centred at `midpoint` along the unit vector `direction`.
    pub fn centred(midpoint: Point3<f64>, direction: Vector3<f64>, length: f64) -> Option<Fiber> {
        let h = 0.5 * length * direction;
        Fiber::new(midpoint - h, midpoint + h)
    }

    /// Midpoint (a + b)/2, mm.
    #[inline]
    pub fn midpoint(&self) -> Point3<f64> {
        nalgebra::center(&self.a, &self.b)
    }

    /// The point a + t (b - a) at parameter `t` in [0, 1], mm.
    #[inline]
    pub fn point_at(&self, t: f64) -> Point3<f64> {
        self.a + t * (self.b - self.a)
    }
}

/// What to do with a fiber that does not lie inside the specimen (formulation.md §4.1,
/// **Decision**: reject by default; the Workbench also offers trimming).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum InsidePolicy {
    /// Draw the fiber again (new position and orientation) until it lies wholly inside; after
    /// `max_attempts` failures for one fiber, [`FiberError::TooLong`].
    #[default]
    Reject,
    /// Keep the fiber whose midpoint is inside and cut it where it first leaves the specimen
    /// (bisection on `Specimen::signed_distance`). Trimmed fibers are shorter than L_f, so the
    /// placed volume fraction is below V_f.
    Trim,
}

/// The fiber part of a scenario file (RON): geometry, dosage, distribution and inside policy.
/// The seed is the caller's (one seed for the whole meso-structure).
///
/// ```ron
/// (length_mm: 50.0, diameter_mm: 1.0, volume_fraction: 0.0045,
///  distribution: Isotropic, inside: Reject)
/// ```
/// Paper Table 1-2: SF L_f = 50 mm, d_f = 1 mm, SF-35 V_f = 0.45 %; MS2 L_f = 40 mm,
/// d_f = 0.83 mm, MS2-10 V_f = 0.74 %.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiberSpec {
    /// Fiber length L_f, mm (RON field `length_mm`).
    #[serde(rename = "length_mm")]
    pub length: f64,
    /// Equivalent fiber diameter d_f = 2 sqrt(A_f / pi), mm (RON field `diameter_mm`).
    #[serde(rename = "diameter_mm")]
    pub diameter: f64,
    /// Fiber volume fraction V_f (dimensionless, 0.0045 = 0.45 %). Not used by
    /// [`DistributionSpec::List`], whose count comes from the file.
    pub volume_fraction: f64,
    /// Positions and orientations (default isotropic, uniform positions).
    #[serde(default)]
    pub distribution: DistributionSpec,
    /// Fibers leaving the specimen: reject (default) or trim.
    #[serde(default)]
    pub inside: InsidePolicy,
    /// Draws allowed per fiber (policy reject) or per point (rejection sampling of positions)
    /// before giving up with a typed error. Default 1000.
    #[serde(default = "default_max_attempts")]
    pub max_attempts: usize,
}

fn default_max_attempts() -> usize {
    1000
}

impl FiberSpec {
    /// A spec with isotropic orientation, uniform positions and the reject policy.
    pub fn isotropic(length: f64, diameter: f64, volume_fraction: f64) -> FiberSpec {
        FiberSpec {
            length,
            diameter,
            volume_fraction,
            distribution: DistributionSpec::Isotropic,
            inside: InsidePolicy::Reject,
            max_attempts: default_max_attempts(),
        }
    }

    /// Check the numbers (finite, positive, V_f in [0, 1), ...) and the distribution parameters.
    pub fn validate(&self) -> Result<(), FiberError> {
        positive("fibers.length_mm", self.length, "give L_f in mm, e.g. 50.0")?;
        positive(
            "fibers.diameter_mm",
            self.diameter,
            "give d_f in mm, e.g. 1.0",
        )?;
        if !(self.volume_fraction.is_finite() && (0.0..1.0).contains(&self.volume_fraction)) {
            return Err(FiberError::InvalidSpec {
                field: "fibers.volume_fraction".into(),
                value: format!("{}", self.volume_fraction),
                fix: "V_f is a fraction in [0, 1): 0.45 % is 0.0045".into(),
            });
        }
        if self.max_attempts == 0 {
            return Err(FiberError::InvalidSpec {
                field: "fibers.max_attempts".into(),
                value: "0".into(),
                fix: "allow at least one draw per fiber (default 1000)".into(),
            });
        }
        self.distribution.validate()
    }

    /// Number of fibers for the specimen volume `volume` (mm^3): [`fiber_count`].
    pub fn count(&self, volume: f64) -> usize {
        fiber_count(self.volume_fraction, volume, self.diameter, self.length)
    }

    /// The same spec with a relative file path (the CSV of [`DistributionSpec::List`]) taken
    /// relative to `dir` (the directory of the scenario file) and made ABSOLUTE: canonicalized
    /// when the file exists, else joined to the current directory (the later read then fails
    /// naming that path). An absolute path does not depend on the working directory, so a
    /// scenario written back out (`ldpmf generate`'s `out/scenario.ron`) can be read from
    /// anywhere and regenerates the same meso-structure.
    pub fn with_base_dir(mut self, dir: &Path) -> FiberSpec {
        if let DistributionSpec::List { path } = &mut self.distribution
            && path.is_relative()
        {
            let joined = dir.join(&*path);
            *path = joined
                .canonicalize()
                .or_else(|_| std::path::absolute(&joined))
                .unwrap_or(joined);
        }
        self
    }
}

pub(crate) fn positive(field: &str, value: f64, fix: &str) -> Result<(), FiberError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FiberError::InvalidSpec {
            field: field.into(),
            value: format!("{value}"),
            fix: format!("must be a finite number > 0: {fix}"),
        })
    }
}

/// N_f before rounding, 4 V_f V / (pi d_f^2 L_f), as a real number (no saturation: a size
/// check compares it with a limit before [`fiber_count`] turns it into a count).
pub fn fiber_count_real(v_f: f64, volume: f64, d_f: f64, l_f: f64) -> f64 {
    4.0 * v_f * volume / (std::f64::consts::PI * d_f * d_f * l_f)
}

/// Number of fibers N_f = ceil(4 V_f V / (pi d_f^2 L_f)) (formulation.md §4.1): the smallest
/// count whose steel volume N_f pi d_f^2 L_f / 4 reaches V_f V.
///
/// `v_f` dimensionless, `volume` mm^3, `d_f` and `l_f` mm. Returns 0 for V_f = 0 or for
/// non-positive / non-finite arguments (validate the spec first: [`FiberSpec::validate`]).
pub fn fiber_count(v_f: f64, volume: f64, d_f: f64, l_f: f64) -> usize {
    let n = fiber_count_real(v_f, volume, d_f, l_f);
    if n.is_finite() && n > 0.0 {
        n.ceil() as usize
    } else {
        0
    }
}

/// Draw the fibers of `spec` inside `specimen` (formulation.md §4.1): the count from V_f and
/// the specimen volume ([`fiber_count`]), positions and orientations from the distribution,
/// the inside policy applied. Deterministic for a given rng state (pass a seeded
/// `rand_chacha::ChaCha8Rng`); serial on purpose (the draw order fixes the result).
pub fn generate_fibers(
    spec: &FiberSpec,
    specimen: &dyn Specimen,
    rng: &mut impl Rng,
) -> Result<Vec<Fiber>, FiberError> {
    spec.validate()?;
    let distribution = spec.distribution.build()?;
    let request = FiberRequest {
        specimen,
        length: spec.length,
        count: spec.count(specimen.volume()),
        inside: spec.inside,
        max_attempts: spec.max_attempts,
    };
    let rng: &mut dyn RngCore = rng;
    distribution.generate(&request, rng)
}

/// Total fiber volume sum(L pi d_f^2 / 4) of `fibers` with diameter `d_f` (mm), mm^3; divided
/// by the specimen volume it is the placed volume fraction (below V_f when trimming).
pub fn fiber_volume(fibers: &[Fiber], d_f: f64) -> f64 {
    let a = 0.25 * std::f64::consts::PI * d_f * d_f;
    fibers.iter().map(|f| f.length * a).sum()
}

/// Errors of fiber specification, placement and fiber lists. Each message names the field or
/// file, the bad value and the fix.
#[derive(Debug, thiserror::Error)]
pub enum FiberError {
    /// A number of the specification is out of range.
    #[error("fiber specification: `{field}` = {value} is invalid: {fix}")]
    InvalidSpec {
        /// Field path in the scenario, e.g. `fibers.length`.
        field: String,
        /// The bad value as written.
        value: String,
        /// What to write instead.
        fix: String,
    },
    /// No fiber of length L_f fits inside the specimen within the allowed draws (policy reject).
    #[error(
        "fiber longer than the specimen allows: L_f = {length} mm does not fit inside {specimen} \
         ({reason}); use shorter fibers, a larger specimen, `inside: Trim`, or raise \
         `max_attempts` (now {attempts})"
    )]
    TooLong {
        /// Fiber length L_f, mm.
        length: f64,
        /// Specimen name.
        specimen: String,
        /// Draws allowed per fiber.
        attempts: usize,
        /// Why (no draw succeeded, or longer than the bounding-box diagonal).
        reason: String,
    },
    /// Rejection sampling found no point inside the specimen (empty or nearly empty region).
    #[error(
        "no point inside {specimen} after {attempts} uniform draws in its bounding box ({what}); \
         check the specimen dimensions or the distribution parameters"
    )]
    NoPointInside {
        /// Specimen name.
        specimen: String,
        /// Draws made.
        attempts: usize,
        /// Which sampler failed (uniform, settling profile, cluster).
        what: String,
    },
    /// The fiber list file cannot be opened or read.
    #[error(
        "fiber list {path}: cannot read the file: {source}; check the path (relative paths are relative to the scenario file)"
    )]
    ListIo {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line of the fiber list is malformed.
    #[error("fiber list {path}, line {line}: field `{field}` = {value:?}: {fix}")]
    ListParse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Column name (x1, y1, z1, x2, y2, z2) or `header` / `line`.
        field: String,
        /// The offending text.
        value: String,
        /// What is expected.
        fix: String,
    },
    /// A listed fiber leaves the specimen (policy reject cannot redraw a measured fiber).
    #[error(
        "fiber list {path}, line {line}: the fiber leaves {specimen}; move or drop it, or use \
         `inside: Trim` (which needs its midpoint inside)"
    )]
    ListOutside {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Specimen name.
        specimen: String,
    },
}

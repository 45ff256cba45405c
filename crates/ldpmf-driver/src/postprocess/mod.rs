//! Post-processing of load curves and model states (issue #7): EN 14651 residual strengths
//! and the fib Model Code 2010 class, ASTM C1550 energies, fracture-process-zone analysis,
//! fibers bridging the crack per band, ensemble statistics.
//!
//! Every function here takes plain inputs (slices of numbers, small structs defined in this
//! module) and no solver types, so that the output of any solver (this one, a cross-code
//! run, an experiment's CSV) can be post-processed. Units: mm, N, MPa, s; energies in J where
//! the standards report J (1 J = 1000 N·mm). Rules chosen where the standards or the paper
//! leave a choice are in each module's documentation and in `docs/design/postprocess.md`.
//!
//! - [`curve`]: validation and the shared first-passage reading of sampled curves.
//! - [`en14651`]: f_L and f_R,j of a load-CMOD curve.
//! - [`model_code`]: fib MC2010 §5.6.3 class, EN 1990 Annex D characteristic values.
//! - [`astm_c1550`]: round-panel energies to 5, 10, 20, 40 mm.
//! - [`fpz`]: fracture-process-zone facets, power and width (Jin et al. 2016, §5).
//! - [`fiber_bands`]: fibers bridging the crack per third of the ligament (Tables 5–6).
//! - [`ensemble`]: mean/min/max/std of several curves, statistics of scalar tables.

pub mod astm_c1550;
pub mod curve;
pub mod en14651;
pub mod ensemble;
pub mod fiber_bands;
pub mod fpz;
pub mod model_code;
pub mod panel_cracks;

/// A point in the specimen's frame, mm.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PointMm {
    /// x, mm.
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// z, mm.
    pub z: f64,
}

impl PointMm {
    /// The point from its coordinates, mm.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    /// The coordinate along `axis`, mm.
    #[inline]
    pub fn along(&self, axis: Axis) -> f64 {
        match axis {
            Axis::X => self.x,
            Axis::Y => self.y,
            Axis::Z => self.z,
        }
    }

    /// Whether all three coordinates are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

/// A coordinate axis of the specimen frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

/// A closed interval [lower, upper] along an axis, mm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct IntervalMm {
    /// Lower bound, mm.
    pub lower_mm: f64,
    /// Upper bound, mm.
    pub upper_mm: f64,
}

impl IntervalMm {
    /// upper − lower, mm.
    #[inline]
    pub fn width_mm(&self) -> f64 {
        self.upper_mm - self.lower_mm
    }
}

//! Fiber distributions (formulation.md §4.1): where fibers sit and how they point. The trait
//! [`FiberDistribution`] is the plug-in interface; [`DistributionSpec`] is the serde enum of
//! the built-ins a scenario file selects.

use nalgebra::{Point3, Unit, Vector3};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

use super::list::FiberList;
use super::orientation::{Orientation, isotropic_direction, standard_normal, unit_axis};
use super::{Fiber, FiberError, InsidePolicy};
use crate::specimen::Specimen;

/// What a distribution is asked for: `count` fibers of length `length` (mm) inside `specimen`,
/// with the inside policy and the draw budget of the [`super::FiberSpec`].
#[derive(Debug, Clone, Copy)]
pub struct FiberRequest<'a> {
    /// The region fibers are placed in.
    pub specimen: &'a dyn Specimen,
    /// Fiber length L_f, mm.
    pub length: f64,
    /// Number of fibers (from [`super::fiber_count`]).
    pub count: usize,
    /// Reject or trim fibers that leave the specimen.
    pub inside: InsidePolicy,
    /// Draws allowed per fiber and per point before a typed error.
    pub max_attempts: usize,
}

/// A fiber distribution: produces the fibers of a request from a random stream.
///
/// Implementations must be deterministic functions of the rng stream (no thread-dependent
/// state) and must respect `request.inside`. Random distributions usually delegate to
/// [`place_random_fibers`] with their own midpoint and direction samplers.
pub trait FiberDistribution: Send + Sync + std::fmt::Debug {
    /// Short human-readable name ("isotropic", "Watson kappa = 5 about [0, 0, 1]", ...).
    fn name(&self) -> String;
    /// The fibers (formulation.md §4.1).
    fn generate(
        &self,
        request: &FiberRequest<'_>,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<Fiber>, FiberError>;
}

/// The built-in distributions, as written in a scenario file (RON), e.g.
/// `Isotropic`, `Preferred(axis: (0.0, 0.0, 1.0), kappa: 5.0)`,
/// `Settling(axis: (0.0, 0.0, 1.0), profile: [(0.0, 1.5), (1.0, 0.5)])`,
/// `Clustered(centres: Random(count: 6), spread_mm: 20.0)`, `List(path: "fibers.csv")`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DistributionSpec {
    /// Uniform positions, isotropic orientations (the paper's choice): [`Isotropic`].
    #[default]
    Isotropic,
    /// Uniform positions, Dimroth-Watson orientations about `axis` with strength `kappa`
    /// (see [`Orientation::Watson`]): [`PreferredOrientation`].
    Preferred {
        /// Preferred axis (normalised on use).
        axis: [f64; 3],
        /// Concentration, dimensionless: > 0 along the axis, < 0 normal to it, 0 isotropic.
        kappa: f64,
    },
    /// Depth-dependent density (settling during casting): [`Settling`].
    Settling {
        /// "Up" axis (normalised on use); the relative height s in [0, 1] runs from the lowest
        /// to the highest point of the specimen's bounding box along it.
        axis: [f64; 3],
        /// Piecewise-linear relative density: pairs (s, rho) with s strictly increasing from
        /// 0 to 1 and rho >= 0 (not all zero), e.g. [(0.0, 1.5), (1.0, 0.5)].
        profile: Vec<(f64, f64)>,
        /// Orientation law (default isotropic).
        #[serde(default)]
        orientation: Orientation,
    },
    /// Fibers gathered around cluster centres (poor mixing, balling): [`Clustered`].
    Clustered {
        /// The centres: drawn uniformly in the specimen, or given (mm).
        centres: ClusterCentres,
        /// Standard deviation of the fiber midpoints about their centre, per axis, mm (RON
        /// field `spread_mm`).
        #[serde(rename = "spread_mm")]
        spread: f64,
        /// Orientation law (default isotropic).
        #[serde(default)]
        orientation: Orientation,
    },
    /// Fiber end points read from a CSV file (CT scan): [`FiberList`]. Count and lengths come
    /// from the file; `volume_fraction` and `length` of the spec are not used for placement.
    List {
        /// The CSV file (relative to the scenario file, made absolute by
        /// [`super::FiberSpec::with_base_dir`]).
        path: PathBuf,
    },
}

/// Cluster centres of [`DistributionSpec::Clustered`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ClusterCentres {
    /// `count` centres drawn uniformly inside the specimen (from the same rng stream).
    Random {
        /// Number of clusters, >= 1.
        count: usize,
    },
    /// Given centres, mm.
    Given(Vec<[f64; 3]>),
}

impl DistributionSpec {
    /// Check the parameters; errors name the field under `fibers.distribution`.
    pub fn validate(&self) -> Result<(), FiberError> {
        self.build().map(|_| ())
    }

    /// The distribution object (validated).
    pub fn build(&self) -> Result<Box<dyn FiberDistribution>, FiberError> {
        const F: &str = "fibers.distribution";
        Ok(match self {
            DistributionSpec::Isotropic => Box::new(Isotropic),
            DistributionSpec::Preferred { axis, kappa } => {
                let orientation = Orientation::Watson {
                    axis: *axis,
                    kappa: *kappa,
                };
                orientation.validate(&format!("{F}.Preferred"))?;
                Box::new(PreferredOrientation { orientation })
            }
            DistributionSpec::Settling {
                axis,
                profile,
                orientation,
            } => Box::new(Settling::new(
                unit_axis(axis, &format!("{F}.Settling.axis"))?,
                profile.clone(),
                orientation.clone(),
            )?),
            DistributionSpec::Clustered {
                centres,
                spread,
                orientation,
            } => Box::new(Clustered::new(
                centres.clone(),
                *spread,
                orientation.clone(),
            )?),
            DistributionSpec::List { path } => Box::new(FiberList { path: path.clone() }),
        })
    }
}

/// Uniform positions in the specimen and isotropic orientations (formulation.md §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Isotropic;

impl FiberDistribution for Isotropic {
    fn name(&self) -> String {
        "isotropic".into()
    }

    fn generate(
        &self,
        request: &FiberRequest<'_>,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<Fiber>, FiberError> {
        let (specimen, attempts) = (request.specimen, request.max_attempts);
        place_random_fibers(
            request,
            rng,
            &mut |rng| uniform_point_in(specimen, attempts, rng),
            &mut |_, rng| isotropic_direction(rng),
        )
    }
}

/// Uniform positions, orientations from an [`Orientation`] law (normally
/// [`Orientation::Watson`]: a preferred axis with strength kappa).
#[derive(Debug, Clone, PartialEq)]
pub struct PreferredOrientation {
    /// The orientation law.
    pub orientation: Orientation,
}

impl FiberDistribution for PreferredOrientation {
    fn name(&self) -> String {
        format!("preferred orientation {:?}", self.orientation)
    }

    fn generate(
        &self,
        request: &FiberRequest<'_>,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<Fiber>, FiberError> {
        let (specimen, attempts) = (request.specimen, request.max_attempts);
        place_random_fibers(
            request,
            rng,
            &mut |rng| uniform_point_in(specimen, attempts, rng),
            &mut |_, rng| self.orientation.sample(rng),
        )
    }
}

/// Depth-dependent fiber density (settling): midpoints have density proportional to the
/// piecewise-linear profile rho(s) of the relative height s along `axis`, drawn by rejection
/// (uniform point, accepted with probability rho(s)/max rho).
#[derive(Debug, Clone, PartialEq)]
pub struct Settling {
    axis: Unit<Vector3<f64>>,
    profile: Vec<(f64, f64)>,
    rho_max: f64,
    orientation: Orientation,
}

impl Settling {
    /// Validate and build: `profile` pairs (s, rho) with s strictly increasing from 0 to 1,
    /// rho finite and >= 0, max rho > 0.
    pub fn new(
        axis: Unit<Vector3<f64>>,
        profile: Vec<(f64, f64)>,
        orientation: Orientation,
    ) -> Result<Settling, FiberError> {
        let field = "fibers.distribution.Settling.profile";
        let bad = |fix: &str| FiberError::InvalidSpec {
            field: field.into(),
            value: format!("{profile:?}"),
            fix: fix.into(),
        };
        if profile.len() < 2 {
            return Err(bad(
                "give at least two points (s, rho), e.g. [(0.0, 1.5), (1.0, 0.5)]",
            ));
        }
        if profile[0].0 != 0.0 || profile[profile.len() - 1].0 != 1.0 {
            return Err(bad(
                "the relative heights s must start at 0.0 and end at 1.0",
            ));
        }
        if profile
            .windows(2)
            .any(|w| w[1].0 <= w[0].0 || w[1].0.is_nan())
        {
            return Err(bad("the relative heights s must be strictly increasing"));
        }
        if profile.iter().any(|p| !(p.1.is_finite() && p.1 >= 0.0)) {
            return Err(bad("the relative densities rho must be finite and >= 0"));
        }
        let rho_max = profile.iter().map(|p| p.1).fold(0.0, f64::max);
        if rho_max <= 0.0 {
            return Err(bad("at least one relative density must be > 0"));
        }
        orientation.validate("fibers.distribution.Settling.orientation")?;
        Ok(Settling {
            axis,
            profile,
            rho_max,
            orientation,
        })
    }

    /// Relative density rho(s) at relative height `s` in [0, 1] (linear interpolation).
    pub fn density(&self, s: f64) -> f64 {
        let p = &self.profile;
        let s = s.clamp(0.0, 1.0);
        let k = p.partition_point(|q| q.0 <= s).clamp(1, p.len() - 1);
        let (s0, r0) = p[k - 1];
        let (s1, r1) = p[k];
        r0 + (r1 - r0) * (s - s0) / (s1 - s0)
    }

    /// Range [h_min, h_max] (mm) of the height x . axis over the corners of `specimen`'s
    /// bounding box.
    pub fn height_range(&self, specimen: &dyn Specimen) -> (f64, f64) {
        let b = specimen.bounds();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for c in 0..8 {
            let p = Vector3::new(
                if c & 1 == 0 { b.min.x } else { b.max.x },
                if c & 2 == 0 { b.min.y } else { b.max.y },
                if c & 4 == 0 { b.min.z } else { b.max.z },
            );
            let h = p.dot(&self.axis);
            lo = lo.min(h);
            hi = hi.max(h);
        }
        (lo, hi)
    }

    fn sample_point(
        &self,
        specimen: &dyn Specimen,
        (lo, hi): (f64, f64),
        attempts: usize,
        rng: &mut dyn RngCore,
    ) -> Result<Point3<f64>, FiberError> {
        for _ in 0..attempts {
            let p = uniform_point_in(specimen, attempts, rng)?;
            let s = if hi > lo {
                (p.coords.dot(&self.axis) - lo) / (hi - lo)
            } else {
                0.0
            };
            if rng.random::<f64>() * self.rho_max < self.density(s) {
                return Ok(p);
            }
        }
        Err(FiberError::NoPointInside {
            specimen: specimen.name(),
            attempts,
            what: format!(
                "settling profile {:?}: its density is nearly zero where the specimen is",
                self.profile
            ),
        })
    }
}

impl FiberDistribution for Settling {
    fn name(&self) -> String {
        format!(
            "settling along {:?}, profile {:?}",
            self.axis.as_ref(),
            self.profile
        )
    }

    fn generate(
        &self,
        request: &FiberRequest<'_>,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<Fiber>, FiberError> {
        let (specimen, attempts) = (request.specimen, request.max_attempts);
        let range = self.height_range(specimen);
        place_random_fibers(
            request,
            rng,
            &mut |rng| self.sample_point(specimen, range, attempts, rng),
            &mut |_, rng| self.orientation.sample(rng),
        )
    }
}

/// Clustered fibers: each fiber picks a centre uniformly at random and its midpoint is the
/// centre plus an isotropic normal offset of standard deviation `spread` (mm) per axis,
/// redrawn until inside the specimen.
#[derive(Debug, Clone, PartialEq)]
pub struct Clustered {
    centres: ClusterCentres,
    spread: f64,
    orientation: Orientation,
}

/// The most random cluster centres [`Clustered::new`] accepts.
pub const MAX_CLUSTERS: usize = 10_000_000;

impl Clustered {
    /// Validate and build (1 <= count <= [`MAX_CLUSTERS`] or a non-empty finite list; spread
    /// finite and > 0).
    pub fn new(
        centres: ClusterCentres,
        spread: f64,
        orientation: Orientation,
    ) -> Result<Clustered, FiberError> {
        let field = "fibers.distribution.Clustered";
        match &centres {
            ClusterCentres::Random { count: 0 } => {
                return Err(FiberError::InvalidSpec {
                    field: format!("{field}.centres.count"),
                    value: "0".into(),
                    fix: "at least one cluster".into(),
                });
            }
            ClusterCentres::Random { count } if *count > MAX_CLUSTERS => {
                return Err(FiberError::InvalidSpec {
                    field: format!("{field}.centres.count"),
                    value: format!("{count}"),
                    fix: format!(
                        "at most {MAX_CLUSTERS} clusters (each is a point drawn and kept in \
                         memory; more clusters than fibers is the uniform distribution)"
                    ),
                });
            }
            ClusterCentres::Given(list)
                if list.is_empty() || list.iter().flatten().any(|x| !x.is_finite()) =>
            {
                return Err(FiberError::InvalidSpec {
                    field: format!("{field}.centres"),
                    value: format!("{list:?}"),
                    fix: "give at least one centre with finite coordinates in mm".into(),
                });
            }
            _ => {}
        }
        super::positive(
            &format!("{field}.spread_mm"),
            spread,
            "standard deviation of the midpoints about a centre, e.g. 20.0",
        )?;
        orientation.validate(&format!("{field}.orientation"))?;
        Ok(Clustered {
            centres,
            spread,
            orientation,
        })
    }
}

impl FiberDistribution for Clustered {
    fn name(&self) -> String {
        format!("clustered {:?}, spread {} mm", self.centres, self.spread)
    }

    fn generate(
        &self,
        request: &FiberRequest<'_>,
        rng: &mut dyn RngCore,
    ) -> Result<Vec<Fiber>, FiberError> {
        let (specimen, attempts) = (request.specimen, request.max_attempts);
        let centres: Vec<Point3<f64>> = match &self.centres {
            ClusterCentres::Random { count } => (0..*count)
                .map(|_| uniform_point_in(specimen, attempts, rng))
                .collect::<Result<_, _>>()?,
            ClusterCentres::Given(list) => list.iter().map(|c| Point3::from(*c)).collect(),
        };
        let spread = self.spread;
        let mut sample = |rng: &mut dyn RngCore| {
            for _ in 0..attempts {
                let c = centres[rng.random_range(0..centres.len())];
                let offset = Vector3::new(
                    standard_normal(rng),
                    standard_normal(rng),
                    standard_normal(rng),
                );
                let p = c + spread * offset;
                if specimen.contains(&p) {
                    return Ok(p);
                }
            }
            Err(FiberError::NoPointInside {
                specimen: specimen.name(),
                attempts,
                what: format!("clusters about {centres:?} with spread {spread} mm"),
            })
        };
        place_random_fibers(request, rng, &mut sample, &mut |_, rng| {
            self.orientation.sample(rng)
        })
    }
}

/// Draws a fiber midpoint (mm) inside the specimen, or a typed error.
pub type MidpointSampler<'s> = dyn FnMut(&mut dyn RngCore) -> Result<Point3<f64>, FiberError> + 's;

/// Draws a unit fiber direction for a fiber with the given midpoint (mm).
pub type DirectionSampler<'s> = dyn FnMut(&Point3<f64>, &mut dyn RngCore) -> Vector3<f64> + 's;

/// The placement loop shared by the random distributions: for each of `request.count` fibers,
/// draw a midpoint and a direction and apply the inside policy (formulation.md §4.1):
/// reject redraws both until the whole segment is inside ([`segment_inside`]), at most
/// `max_attempts` times, then [`FiberError::TooLong`]; trim cuts the fiber at the surface
/// ([`trim_to_specimen`]).
pub fn place_random_fibers(
    request: &FiberRequest<'_>,
    rng: &mut dyn RngCore,
    sample_midpoint: &mut MidpointSampler<'_>,
    sample_direction: &mut DirectionSampler<'_>,
) -> Result<Vec<Fiber>, FiberError> {
    let specimen = request.specimen;
    let length = request.length;
    let too_long = |reason: String| FiberError::TooLong {
        length,
        specimen: specimen.name(),
        attempts: request.max_attempts,
        reason,
    };
    if request.count == 0 {
        return Ok(Vec::new());
    }
    if !(length.is_finite() && length > 0.0) {
        return Err(FiberError::InvalidSpec {
            field: "fibers.length_mm".into(),
            value: format!("{length}"),
            fix: "must be a finite number > 0 (mm)".into(),
        });
    }
    if request.inside == InsidePolicy::Reject {
        let b = specimen.bounds();
        let diagonal = (b.max - b.min).norm();
        if length > diagonal || diagonal.is_nan() {
            return Err(too_long(format!(
                "longer than the bounding-box diagonal {diagonal:.3} mm"
            )));
        }
    }
    let mut fibers = Vec::with_capacity(request.count);
    for _ in 0..request.count {
        match request.inside {
            InsidePolicy::Reject => {
                let mut placed = None;
                for _ in 0..request.max_attempts {
                    let m = sample_midpoint(rng)?;
                    let d = sample_direction(&m, rng);
                    if let Some(f) = Fiber::centred(m, d, length)
                        && segment_inside(specimen, &f.a, &f.b)
                    {
                        placed = Some(f);
                        break;
                    }
                }
                match placed {
                    Some(f) => fibers.push(f),
                    None => {
                        return Err(too_long(format!(
                            "none of {} draws of fiber {} lay inside",
                            request.max_attempts,
                            fibers.len()
                        )));
                    }
                }
            }
            InsidePolicy::Trim => {
                let mut placed = None;
                for _ in 0..request.max_attempts {
                    let m = sample_midpoint(rng)?;
                    let d = sample_direction(&m, rng);
                    if let Some(f) = trim_to_specimen(specimen, &m, &d, length) {
                        placed = Some(f);
                        break;
                    }
                }
                match placed {
                    Some(f) => fibers.push(f),
                    None => {
                        return Err(FiberError::NoPointInside {
                            specimen: specimen.name(),
                            attempts: request.max_attempts,
                            what: "midpoints for trimmed fibers".into(),
                        });
                    }
                }
            }
        }
    }
    Ok(fibers)
}

/// A point uniform in `specimen`: uniform in its bounding box, rejected until
/// `Specimen::contains` (at most `attempts` draws, then [`FiberError::NoPointInside`]).
pub fn uniform_point_in(
    specimen: &dyn Specimen,
    attempts: usize,
    rng: &mut dyn RngCore,
) -> Result<Point3<f64>, FiberError> {
    let b = specimen.bounds();
    let e = b.max - b.min;
    for _ in 0..attempts {
        let p = Point3::new(
            b.min.x + e.x * rng.random::<f64>(),
            b.min.y + e.y * rng.random::<f64>(),
            b.min.z + e.z * rng.random::<f64>(),
        );
        if specimen.contains(&p) {
            return Ok(p);
        }
    }
    Err(FiberError::NoPointInside {
        specimen: specimen.name(),
        attempts,
        what: "uniform positions".into(),
    })
}

/// Result of marching along a segment from an inside start.
enum Trace {
    /// The whole segment is inside.
    Inside,
    /// The segment leaves the specimen; the parameter (mm from the start) of the last inside
    /// point found by bisection.
    Exit(f64),
}

/// March from `p0` (inside) to `p1` by sphere tracing on the signed distance: from a point at
/// distance s > 0 from the surface the next s mm of the segment are inside. Steps are at least
/// 1e-4 of the segment length, so an excursion outside thinner than that can be missed
/// (documented tolerance). On the first outside sample, bisection (to 1e-12 of the length)
/// between the last inside and the outside sample.
fn trace(specimen: &dyn Specimen, p0: &Point3<f64>, p1: &Point3<f64>) -> Trace {
    let d = p1 - p0;
    let len = d.norm();
    if len == 0.0 {
        return Trace::Inside;
    }
    let dir = d / len;
    let at = |t: f64| p0 + t * dir;
    let min_step = len * 1e-4;
    let mut t_in = 0.0;
    let mut s_in = specimen.signed_distance(p0).max(0.0);
    loop {
        let t = (t_in + s_in.max(min_step)).min(len);
        let s = specimen.signed_distance(&if t >= len { *p1 } else { at(t) });
        if s < 0.0 || s.is_nan() {
            let (mut lo, mut hi) = (t_in, t);
            // 64 halvings reach 1e-12 len from any bracket (<= len); the cap guards rounding.
            for _ in 0..64 {
                if hi - lo <= 1e-12 * len {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if specimen.signed_distance(&at(mid)) >= 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Trace::Exit(lo);
        }
        if t >= len {
            return Trace::Inside;
        }
        t_in = t;
        s_in = s;
    }
}

/// Does the segment from `a` to `b` (mm) lie inside `specimen`? Both ends inside and no exit
/// found by sphere tracing (see the module docs of the tolerance: 1e-4 of the length). Works
/// for non-convex specimens (a fiber across a notch is outside).
pub fn segment_inside(specimen: &dyn Specimen, a: &Point3<f64>, b: &Point3<f64>) -> bool {
    specimen.contains(a) && matches!(trace(specimen, a, b), Trace::Inside)
}

/// The fiber of length `length` (mm) centred at `midpoint` along the unit `direction`, cut
/// where it first leaves `specimen` on either side of the midpoint (policy trim). `None` when
/// the midpoint is outside. The cut ends satisfy `contains` (bisection to 1e-12 L).
pub fn trim_to_specimen(
    specimen: &dyn Specimen,
    midpoint: &Point3<f64>,
    direction: &Vector3<f64>,
    length: f64,
) -> Option<Fiber> {
    if !specimen.contains(midpoint) {
        return None;
    }
    let h = 0.5 * length;
    let end = |sign: f64| {
        let target = midpoint + sign * h * direction;
        match trace(specimen, midpoint, &target) {
            Trace::Inside => target,
            Trace::Exit(t) => midpoint + sign * t * direction,
        }
    };
    Fiber::new(end(-1.0), end(1.0))
}

//! Specimen shapes behind one trait: the volume particles and fibers are placed in.
//!
//! Coordinates in mm. Implementations (prism, notched prism, cylinder / round panel, …) live
//! in this module, one type per shape.

use nalgebra::Point3;

/// Axis-aligned bounding box, mm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3<f64>,
    /// Upper corner.
    pub max: Point3<f64>,
}

/// A point on the specimen surface, with the kind of place it sits on (surface nodes are laid
/// on corners and edges first so that the boundary is represented; formulation.md §1.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Position, mm.
    pub position: Point3<f64>,
    /// Corner, edge or face.
    pub kind: SurfaceKind,
}

/// Where on the boundary a surface point sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SurfaceKind {
    /// A vertex of the boundary.
    Corner,
    /// On an edge (intersection of two faces), not a corner.
    Edge,
    /// In the interior of a face.
    Face,
}

/// The shape of a specimen (or of the sub-region of it that is modelled with particles).
///
/// All lengths in mm. `signed_distance` is positive inside, zero on the surface, negative
/// outside; its magnitude is the Euclidean distance to the surface (exact or a lower bound
/// that is exact near the surface, as documented by the implementation).
pub trait Specimen: Send + Sync + std::fmt::Debug {
    /// Short human-readable name ("prism 150x150x550", …).
    fn name(&self) -> String;
    /// Is `p` inside (or on the surface of) the specimen?
    fn contains(&self, p: &Point3<f64>) -> bool {
        self.signed_distance(p) >= 0.0
    }
    /// Signed distance to the surface: > 0 inside, < 0 outside, mm.
    fn signed_distance(&self, p: &Point3<f64>) -> f64;
    /// Bounding box.
    fn bounds(&self) -> Aabb;
    /// Volume, mm^3.
    fn volume(&self) -> f64;
    /// Points covering the surface at about `spacing` mm: corners, edges, then faces.
    fn surface_points(&self, spacing: f64) -> Vec<SurfacePoint>;
    /// Volume of the polyhedron spanned by [`Specimen::surface_points`]`(spacing)`, mm^3: what
    /// the tetrahedra of the lattice add up to. Equal to [`Specimen::volume`] for shapes with
    /// plane faces; the inscribed polygonal prism for a cylinder.
    fn lattice_volume(&self, spacing: f64) -> f64 {
        let _ = spacing;
        self.volume()
    }
}

impl Aabb {
    /// The box with corners `min` and `max` (mm).
    pub fn new(min: Point3<f64>, max: Point3<f64>) -> Aabb {
        Aabb { min, max }
    }

    /// Edge lengths (max - min), mm.
    pub fn extent(&self) -> nalgebra::Vector3<f64> {
        self.max - self.min
    }

    /// Volume, mm^3 (0 if the box is empty).
    pub fn volume(&self) -> f64 {
        let e = self.extent();
        e.x.max(0.0) * e.y.max(0.0) * e.z.max(0.0)
    }

    /// Is `p` inside the closed box?
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }
}

/// Errors of the specimen description. Messages name the field (as written in a scenario
/// file), the bad value and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecimenError {
    /// A dimension is zero, negative or not finite.
    #[error(
        "degenerate specimen dimensions: `{field}` = {value} mm; it must be a finite length > 0 \
         mm ({fix})"
    )]
    Degenerate {
        /// Field path, e.g. `specimen.width_mm`.
        field: String,
        /// The value given, mm.
        value: f64,
        /// What to write instead.
        fix: String,
    },
    /// The notch does not fit in the prism.
    #[error("notch does not fit: `{field}` = {value} mm; {fix}")]
    Notch {
        /// Field path, e.g. `specimen.notch_depth_mm`.
        field: String,
        /// The value given, mm.
        value: f64,
        /// What to write instead.
        fix: String,
    },
    /// The particle sub-region does not make a usable shape with the specimen.
    #[error("particle region {min:?} .. {max:?} mm: {reason}")]
    Region {
        /// Lower corner of the region, mm.
        min: [f64; 3],
        /// Upper corner of the region, mm.
        max: [f64; 3],
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The surface-node spacing is not a positive length.
    #[error(
        "surface node spacing {value} mm is not a positive length; give a spacing > 0 (about \
         d0, the smallest aggregate diameter)"
    )]
    Spacing {
        /// The value given, mm.
        value: f64,
    },
}

fn check_length(field: &str, value: f64, fix: &str) -> Result<(), SpecimenError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SpecimenError::Degenerate {
            field: field.to_string(),
            value,
            fix: fix.to_string(),
        })
    }
}

fn check_origin(field: &str, origin: &[f64; 3]) -> Result<(), SpecimenError> {
    for (k, v) in origin.iter().enumerate() {
        if !v.is_finite() {
            return Err(SpecimenError::Degenerate {
                field: format!("{field}[{k}]"),
                value: *v,
                fix: "give a finite coordinate, e.g. 0.0".into(),
            });
        }
    }
    Ok(())
}

/// Signed distance of `p` to the box `[lo, hi]`: positive inside (exact), negative outside
/// (exact), mm.
#[inline]
fn box_signed_distance(p: &Point3<f64>, lo: &Point3<f64>, hi: &Point3<f64>) -> f64 {
    let mut outside_sq = 0.0;
    let mut max_q = f64::NEG_INFINITY;
    for k in 0..3 {
        let c = 0.5 * (lo[k] + hi[k]);
        let h = 0.5 * (hi[k] - lo[k]);
        let q = (p[k] - c).abs() - h;
        max_q = max_q.max(q);
        if q > 0.0 {
            outside_sq += q * q;
        }
    }
    if max_q <= 0.0 {
        -max_q
    } else {
        -outside_sq.sqrt()
    }
}

/// A rectangular prism (box) `[origin, origin + (length, width, height)]`, mm: the compression
/// prism, a beam without notch, or a particle sub-region. x along the length, y across the
/// width, z up.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prism {
    /// Lower corner, mm (default (0, 0, 0)).
    #[serde(default)]
    pub origin_mm: [f64; 3],
    /// Extent along x, mm.
    pub length_mm: f64,
    /// Extent along y, mm.
    pub width_mm: f64,
    /// Extent along z, mm.
    pub height_mm: f64,
}

impl Prism {
    /// The prism `[0, length] x [0, width] x [0, height]` (mm).
    pub fn new(length_mm: f64, width_mm: f64, height_mm: f64) -> Prism {
        Prism {
            origin_mm: [0.0; 3],
            length_mm,
            width_mm,
            height_mm,
        }
    }

    /// Checks that all dimensions are finite and positive.
    pub fn validate(&self) -> Result<(), SpecimenError> {
        check_origin("specimen.origin_mm", &self.origin_mm)?;
        check_length("specimen.length_mm", self.length_mm, "e.g. 550.0")?;
        check_length("specimen.width_mm", self.width_mm, "e.g. 150.0")?;
        check_length("specimen.height_mm", self.height_mm, "e.g. 150.0")
    }

    /// Lower corner, mm.
    pub fn min(&self) -> Point3<f64> {
        Point3::from(self.origin_mm)
    }

    /// Upper corner, mm.
    pub fn max(&self) -> Point3<f64> {
        Point3::new(
            self.origin_mm[0] + self.length_mm,
            self.origin_mm[1] + self.width_mm,
            self.origin_mm[2] + self.height_mm,
        )
    }
}

impl Specimen for Prism {
    fn name(&self) -> String {
        format!(
            "prism {}x{}x{} mm",
            self.length_mm, self.width_mm, self.height_mm
        )
    }

    /// Exact inside and outside.
    fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        box_signed_distance(p, &self.min(), &self.max())
    }

    fn bounds(&self) -> Aabb {
        Aabb::new(self.min(), self.max())
    }

    fn volume(&self) -> f64 {
        self.length_mm * self.width_mm * self.height_mm
    }

    /// A structured grid on each face (spacing <= `spacing`, edges divided evenly): the points
    /// are the boundary points of one rectilinear lattice, so every face is covered by
    /// Delaunay faces.
    fn surface_points(&self, spacing: f64) -> Vec<SurfacePoint> {
        crate::surface::prism_surface_points(self, spacing)
    }
}

/// A prism with a rectangular notch cut from the bottom face (z = origin z) across the whole
/// width (y), centred at `notch_center_x_mm` (default mid-length): the EN 14651 beam is
/// 550 x 150 x 150 mm with a notch 4 mm wide (x) and 25 mm deep (z). The shape is not convex;
/// [`Specimen::signed_distance`] is exact inside the material and inside the notch, and a lower
/// bound of the distance elsewhere outside.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NotchedPrism {
    /// Lower corner, mm (default (0, 0, 0)).
    #[serde(default)]
    pub origin_mm: [f64; 3],
    /// Extent along x (beam length), mm.
    pub length_mm: f64,
    /// Extent along y (beam width), mm.
    pub width_mm: f64,
    /// Extent along z (beam height), mm.
    pub height_mm: f64,
    /// Notch width along x, mm.
    pub notch_width_mm: f64,
    /// Notch depth from the bottom face, mm.
    pub notch_depth_mm: f64,
    /// x of the notch centre plane, mm; `None`: mid-length.
    #[serde(default)]
    pub notch_center_x_mm: Option<f64>,
}

impl NotchedPrism {
    /// The EN 14651 beam: 550 x 150 x 150 mm, notch 4 mm wide and 25 mm deep at mid-span.
    pub fn en14651() -> NotchedPrism {
        NotchedPrism {
            origin_mm: [0.0; 3],
            length_mm: 550.0,
            width_mm: 150.0,
            height_mm: 150.0,
            notch_width_mm: 4.0,
            notch_depth_mm: 25.0,
            notch_center_x_mm: None,
        }
    }

    /// The prism without the notch.
    pub fn outer(&self) -> Prism {
        Prism {
            origin_mm: self.origin_mm,
            length_mm: self.length_mm,
            width_mm: self.width_mm,
            height_mm: self.height_mm,
        }
    }

    /// x of the notch centre plane, mm.
    pub fn notch_center_x(&self) -> f64 {
        self.notch_center_x_mm
            .unwrap_or(self.origin_mm[0] + 0.5 * self.length_mm)
    }

    /// The notch walls: (x_1, x_2) = centre -/+ width/2, mm.
    pub fn notch_x_range(&self) -> (f64, f64) {
        let c = self.notch_center_x();
        (c - 0.5 * self.notch_width_mm, c + 0.5 * self.notch_width_mm)
    }

    /// z of the notch tip (the notch's top face), mm.
    pub fn notch_tip_z(&self) -> f64 {
        self.origin_mm[2] + self.notch_depth_mm
    }

    /// Checks the dimensions and that the notch lies inside the prism with material on both
    /// sides and above it.
    pub fn validate(&self) -> Result<(), SpecimenError> {
        self.outer().validate()?;
        check_length("specimen.notch_width_mm", self.notch_width_mm, "e.g. 4.0")?;
        check_length("specimen.notch_depth_mm", self.notch_depth_mm, "e.g. 25.0")?;
        if self.notch_depth_mm >= self.height_mm {
            return Err(SpecimenError::Notch {
                field: "specimen.notch_depth_mm".into(),
                value: self.notch_depth_mm,
                fix: format!(
                    "the notch must be shallower than the height {} mm",
                    self.height_mm
                ),
            });
        }
        if let Some(c) = self.notch_center_x_mm
            && !c.is_finite()
        {
            return Err(SpecimenError::Notch {
                field: "specimen.notch_center_x_mm".into(),
                value: c,
                fix: "give a finite x or leave it out (mid-length)".into(),
            });
        }
        let (x1, x2) = self.notch_x_range();
        let (lo, hi) = (self.origin_mm[0], self.origin_mm[0] + self.length_mm);
        if !(x1 > lo && x2 < hi) {
            return Err(SpecimenError::Notch {
                field: "specimen.notch_width_mm".into(),
                value: self.notch_width_mm,
                fix: format!(
                    "the notch x = {x1} .. {x2} mm must lie strictly inside the prism x = {lo} \
                     .. {hi} mm; reduce the width or move notch_center_x_mm"
                ),
            });
        }
        Ok(())
    }

    /// Signed distance to the slot (positive inside the notch, exact). The slot box extends
    /// beyond the bottom face and the side faces, so only the walls and the tip count.
    #[inline]
    fn slot_signed_distance(&self, p: &Point3<f64>) -> f64 {
        let (x1, x2) = self.notch_x_range();
        let margin = self.length_mm + self.width_mm + self.height_mm;
        let lo = Point3::new(x1, self.origin_mm[1] - margin, self.origin_mm[2] - margin);
        let hi = Point3::new(
            x2,
            self.origin_mm[1] + self.width_mm + margin,
            self.notch_tip_z(),
        );
        box_signed_distance(p, &lo, &hi)
    }

    /// Is `p` inside the open notch slot (strictly between the walls, below the tip, within
    /// the prism's y and z range)?
    pub fn in_notch(&self, p: &Point3<f64>) -> bool {
        let (x1, x2) = self.notch_x_range();
        p.x > x1
            && p.x < x2
            && p.z < self.notch_tip_z()
            && p.z >= self.origin_mm[2]
            && p.y >= self.origin_mm[1]
            && p.y <= self.origin_mm[1] + self.width_mm
    }
}

impl Specimen for NotchedPrism {
    fn name(&self) -> String {
        format!(
            "notched prism {}x{}x{} mm, notch {}x{} mm at x = {} mm",
            self.length_mm,
            self.width_mm,
            self.height_mm,
            self.notch_width_mm,
            self.notch_depth_mm,
            self.notch_center_x()
        )
    }

    /// min(d_prism, -d_slot): exact inside the material (the nearest boundary point is on a
    /// face of the prism or of the notch) and inside the notch; outside the prism a lower bound
    /// of the distance.
    fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        let outer = box_signed_distance(p, &self.outer().min(), &self.outer().max());
        outer.min(-self.slot_signed_distance(p))
    }

    fn bounds(&self) -> Aabb {
        self.outer().bounds()
    }

    fn volume(&self) -> f64 {
        self.outer().volume() - self.notch_width_mm * self.notch_depth_mm * self.width_mm
    }

    /// Structured grids per face; the notch walls carry mirrored grids so that the notch is
    /// exactly a union of empty Delaunay cells (see `surface.rs`).
    fn surface_points(&self, spacing: f64) -> Vec<SurfacePoint> {
        crate::surface::notched_prism_surface_points(self, spacing)
    }
}

/// A circular cylinder with vertical axis (z): a round panel (600 x 60 mm, 800 x 75 mm) or a
/// compression cylinder. `center_mm` is the centre of the bottom face.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cylinder {
    /// Centre of the bottom face, mm (default (0, 0, 0)).
    #[serde(default)]
    pub center_mm: [f64; 3],
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// Height (panel thickness), mm.
    pub height_mm: f64,
}

impl Cylinder {
    /// The round panel of diameter `diameter_mm` and thickness `height_mm`, bottom face centred
    /// at the origin.
    pub fn new(diameter_mm: f64, height_mm: f64) -> Cylinder {
        Cylinder {
            center_mm: [0.0; 3],
            diameter_mm,
            height_mm,
        }
    }

    /// Checks the dimensions.
    pub fn validate(&self) -> Result<(), SpecimenError> {
        check_origin("specimen.center_mm", &self.center_mm)?;
        check_length("specimen.diameter_mm", self.diameter_mm, "e.g. 800.0")?;
        check_length("specimen.height_mm", self.height_mm, "e.g. 75.0")
    }

    /// Radius, mm.
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter_mm
    }

    /// Number of segments of the polygon that the surface nodes at `spacing` (mm) put on the
    /// rim: ceil(2 pi R / spacing), at least 3.
    pub fn rim_segments(&self, spacing: f64) -> usize {
        crate::surface::intervals(std::f64::consts::TAU * self.radius(), spacing).max(3)
    }
}

impl Specimen for Cylinder {
    fn name(&self) -> String {
        format!("cylinder D {} x H {} mm", self.diameter_mm, self.height_mm)
    }

    /// Exact inside and outside.
    fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        let c = &self.center_mm;
        let rho = ((p.x - c[0]).powi(2) + (p.y - c[1]).powi(2)).sqrt();
        let dr = rho - self.radius();
        let dz = (c[2] - p.z).max(p.z - c[2] - self.height_mm);
        if dr <= 0.0 && dz <= 0.0 {
            -dr.max(dz)
        } else {
            -(dr.max(0.0).powi(2) + dz.max(0.0).powi(2)).sqrt()
        }
    }

    fn bounds(&self) -> Aabb {
        let c = &self.center_mm;
        let r = self.radius();
        Aabb::new(
            Point3::new(c[0] - r, c[1] - r, c[2]),
            Point3::new(c[0] + r, c[1] + r, c[2] + self.height_mm),
        )
    }

    fn volume(&self) -> f64 {
        std::f64::consts::PI * self.radius().powi(2) * self.height_mm
    }

    /// Rings of nodes on the mantle at the same angles at every height; concentric rings on the
    /// top and bottom disks whose outer ring is the mantle's.
    fn surface_points(&self, spacing: f64) -> Vec<SurfacePoint> {
        crate::surface::cylinder_surface_points(self, spacing)
    }

    /// The inscribed polygonal prism with [`Cylinder::rim_segments`] sides:
    /// (n/2) R^2 sin(2 pi/n) H.
    fn lattice_volume(&self, spacing: f64) -> f64 {
        let n = self.rim_segments(spacing) as f64;
        0.5 * n * self.radius().powi(2) * (std::f64::consts::TAU / n).sin() * self.height_mm
    }
}

/// The specimen of a scenario file (RON), one variant per shape, e.g.
/// `NotchedPrism(length_mm: 550, width_mm: 150, height_mm: 150, notch_width_mm: 4,
/// notch_depth_mm: 25)` or `Cylinder(diameter_mm: 800, height_mm: 75)`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SpecimenShape {
    /// A box (compression prism, unnotched beam).
    Prism(Prism),
    /// A box with a rectangular notch from the bottom face (EN 14651 beam).
    NotchedPrism(NotchedPrism),
    /// A vertical cylinder (round panel).
    Cylinder(Cylinder),
}

impl SpecimenShape {
    /// The shape behind the [`Specimen`] trait.
    pub fn as_specimen(&self) -> &dyn Specimen {
        match self {
            SpecimenShape::Prism(s) => s,
            SpecimenShape::NotchedPrism(s) => s,
            SpecimenShape::Cylinder(s) => s,
        }
    }

    /// Checks the dimensions of the shape.
    pub fn validate(&self) -> Result<(), SpecimenError> {
        match self {
            SpecimenShape::Prism(s) => s.validate(),
            SpecimenShape::NotchedPrism(s) => s.validate(),
            SpecimenShape::Cylinder(s) => s.validate(),
        }
    }

    /// The part of the specimen inside the box `region` (the sub-region modelled with
    /// particles; the rest is left to finite elements): a prism or a notched prism clipped to
    /// the box; a cylinder only if the box contains it whole.
    pub fn clipped(&self, region: &Aabb) -> Result<SpecimenShape, SpecimenError> {
        let err = |reason: String| SpecimenError::Region {
            min: region.min.coords.into(),
            max: region.max.coords.into(),
            reason,
        };
        for k in 0..3 {
            if !(region.min[k].is_finite() && region.max[k].is_finite()) {
                return Err(err("give finite corners".into()));
            }
        }
        let b = self.as_specimen().bounds();
        let lo = Point3::new(
            b.min.x.max(region.min.x),
            b.min.y.max(region.min.y),
            b.min.z.max(region.min.z),
        );
        let hi = Point3::new(
            b.max.x.min(region.max.x),
            b.max.y.min(region.max.y),
            b.max.z.min(region.max.z),
        );
        if (0..3).any(|k| hi[k] <= lo[k]) {
            return Err(err(format!(
                "does not overlap the specimen {:?} .. {:?} mm; give a box inside the specimen",
                b.min.coords.as_slice(),
                b.max.coords.as_slice()
            )));
        }
        let boxed = Prism {
            origin_mm: lo.coords.into(),
            length_mm: hi.x - lo.x,
            width_mm: hi.y - lo.y,
            height_mm: hi.z - lo.z,
        };
        match self {
            SpecimenShape::Prism(_) => Ok(SpecimenShape::Prism(boxed)),
            SpecimenShape::NotchedPrism(s) => {
                let (x1, x2) = s.notch_x_range();
                let depth = s.notch_tip_z() - lo.z;
                let bottom_kept = lo.z <= s.origin_mm[2];
                if x2 <= lo.x || x1 >= hi.x || depth <= 0.0 {
                    return Ok(SpecimenShape::Prism(boxed));
                }
                if !(x1 > lo.x && x2 < hi.x) {
                    return Err(err(format!(
                        "cuts through the notch (x = {x1} .. {x2} mm); make the region's x range \
                         contain the notch with material on both sides, or leave it out"
                    )));
                }
                if !bottom_kept {
                    return Err(err(
                        "starts above the bottom face but below the notch tip; let the region \
                         reach the bottom face or start above the notch"
                            .into(),
                    ));
                }
                Ok(SpecimenShape::NotchedPrism(NotchedPrism {
                    origin_mm: boxed.origin_mm,
                    length_mm: boxed.length_mm,
                    width_mm: boxed.width_mm,
                    height_mm: boxed.height_mm,
                    notch_width_mm: s.notch_width_mm,
                    notch_depth_mm: depth,
                    notch_center_x_mm: Some(s.notch_center_x()),
                }))
            }
            SpecimenShape::Cylinder(c) => {
                if region.contains(&b.min) && region.contains(&b.max) {
                    Ok(SpecimenShape::Cylinder(c.clone()))
                } else {
                    Err(err(
                        "a particle sub-region of a cylinder is not supported; leave \
                         particle_region out or make it contain the whole cylinder"
                            .into(),
                    ))
                }
            }
        }
    }
}

impl Specimen for SpecimenShape {
    fn name(&self) -> String {
        self.as_specimen().name()
    }
    fn contains(&self, p: &Point3<f64>) -> bool {
        self.as_specimen().contains(p)
    }
    fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.as_specimen().signed_distance(p)
    }
    fn bounds(&self) -> Aabb {
        self.as_specimen().bounds()
    }
    fn volume(&self) -> f64 {
        self.as_specimen().volume()
    }
    fn surface_points(&self, spacing: f64) -> Vec<SurfacePoint> {
        self.as_specimen().surface_points(spacing)
    }
    fn lattice_volume(&self, spacing: f64) -> f64 {
        self.as_specimen().lattice_volume(spacing)
    }
}

//! The notched three-point-bending beam (EN 14651; formulation.md §5.1; paper §3) as a
//! [`StructuralSystem`].
//!
//! Coordinates of [`NotchedPrism`] (mm): x along the beam, y across the width b, z up; the
//! notch is cut from the bottom face z = z₀ at x = x_c (the notch centre). Supports at
//! x_c ∓ span/2 on the bottom face, load at x_c on the top face.
//!
//! **Devices** (rigid plates, governing node at the centre of the contact strip):
//!
//! | device | slaves | tied slave DOFs | governing DOFs fixed | free |
//! |---|---|---|---|---|
//! | left support (pin) | bottom nodes with \|x − x_L\| ≤ w_s/2 | u_x, u_y, u_z | u_x, u_y, u_z, θ_x | θ_y (pin), θ_z |
//! | right support (roller) | bottom nodes with \|x − x_R\| ≤ w_s/2 | u_y, u_z | u_y, u_z | θ_x (rolls about the beam axis), θ_y, θ_z; slaves free in x |
//! | loading strip | top nodes with \|x − x_c\| ≤ w_l/2 | u_z | — (u_z = −λ) | θ_x, θ_y; slaves free in x, y |
//!
//! Six fixed DOFs remove the six rigid-body motions of the beam exactly once (statically
//! determinate): t_x (left u_x), t_y (left u_y), t_z and θ_y (left and right u_z), θ_z (left and
//! right u_y, 2 × half-span apart), θ_x (left θ_x: the left strip is a line support across the
//! width; the right one may roll, so the beam is not held in torsion — EN 14651 asks one
//! support to rotate about the longitudinal axis). The right support is free in x (no arching
//! thrust), the loading strip is frictionless (only u_z tied). Governing DOFs no slave depends
//! on (e.g. θ_y of a strip whose slaves lie on one line) are fixed as inert (module doc of
//! [`super`]).
//!
//! **Strip widths.** Default 10 mm for the supports and the loading strip: a rigid strip about one
//! surface-node spacing wide (d₀ = 10 mm for the paper mix), so that it catches at least one row
//! of surface nodes wherever it sits (the surface grid is not aligned with the supports), and
//! small against the 500 mm span (EN 14651's rollers are 30 mm in diameter and touch the beam on
//! a line). A strip that catches no node is an error naming the width to change.
//!
//! **Gauges.** `cmod_mm`: the mean u_x of the LDPM nodes on the bottom edge of the right notch
//! wall (x₂ = x_c + notch/2, z = z₀) minus that of the left wall (x₁), over the nodes within
//! `cmod_gauge_width_mm` of the mid-width (default half the beam width): the opening of the
//! notch mouth where EN 14651's transducer sits, astride the notch at mid-width. Averaging over
//! several nodes makes it less sensitive to the one particle under a point gauge. The side
//! faces are left out on purpose: there the notch mouth has corner particles with three free
//! faces, and a crack may run round such a corner and take it to the other half, or free it
//! altogether. A freed particle is held only by the modulus floor, so its displacement within
//! the solver's tolerance is arbitrary (hundreds of mm were seen), and a gauge that averages it
//! no longer measures the crack: in the MS2-10 beam of seed 1 (bench-beams of 2026-12-23) the
//! corner node at the left lip drifted by 33 mm in x, the control held the gauge at 1.70 mm
//! while the crack mouth opened by 3.77 mm, and the run looked as if it had left flexure
//! (docs/design/bench-paper.md, "A freed corner particle in the CMOD gauge").
//! `deflection_mm`: −u_z of the loading strip (positive down; = λ).
//!
//! **FE end zones** (optional, [`FeEndZones`]): the paper models the mid-span block with
//! LDPM-F and the ends with elastic FE tied master–slave (§3, Fig. 3a). The meso-structure
//! then has particles only in x ∈ [x₀ + ℓ_FE, x₀ + L − ℓ_FE] ([`beam_particle_region`],
//! [`beam_mesostructure_spec`]); each end is a structured Kuhn-tet block
//! ([`ldpmf_assembly::fe::structured_box`]) split at the support line so that a row of FE nodes
//! lies on it; the LDPM nodes on the two interface planes are tied into the blocks
//! ([`TieSet::locate`]); the supports act on FE nodes.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use ldpmf_assembly::constraint::DofSet;
use ldpmf_assembly::fe::{
    ElasticMaterial, FeElement, FeMesh, RotationTie, TieOptions, TieSet, structured_box,
};
use ldpmf_assembly::model::Dof;
use ldpmf_assembly::nalgebra::Point3;
use ldpmf_assembly::system::{
    EndZones, Gauge, LoadedDof, StructuralSystem, SystemDof, SystemNode, SystemSpec,
};
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::mesostructure::{Mesostructure, MesostructureSpec, RegionBox};
use ldpmf_geometry::specimen::{NotchedPrism, SpecimenShape};
use serde::{Deserialize, Serialize};

use super::{PlateBuilder, Reaction, SetupError, model_of, parse_ron, positive, region_text};
use crate::postprocess::en14651::En14651Specimen;

fn default_span() -> f64 {
    500.0
}
fn default_strip() -> f64 {
    10.0
}

/// What the rotations of an LDPM node tied to an FE end zone do (serde form of
/// [`RotationTie`]; docs/design/fe-end-zones.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TieRotation {
    /// Rotations stay free DOFs of the LDPM node (OAS `MechHangingNode`, JAX-LDPM; default).
    #[default]
    Free,
    /// θ = ½ curl u of the containing element (stiffer interface; for studies).
    HalfCurl,
}

impl From<TieRotation> for RotationTie {
    fn from(r: TieRotation) -> Self {
        match r {
            TieRotation::Free => RotationTie::Free,
            TieRotation::HalfCurl => RotationTie::HalfCurl,
        }
    }
}

/// Elastic FE end zones of the beam (paper §3: LDPM-F at mid-span, elastic FE at the ends, tied
/// master–slave). Lengths mm, moduli MPa.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeEndZones {
    /// Length of the FE part at each end, mm (the EN 14651 scenario
    /// `en14651_midspan_sf35.ron`: 200 mm, leaving a 150 mm LDPM block).
    pub fe_length_mm: f64,
    /// FE element (hexahedral cell) size, mm; `None`: the LDPM surface-node spacing
    /// (`MesostructureSpec::surface_spacing`, about d₀), so that the interface grids match.
    #[serde(default)]
    pub element_size_mm: Option<f64>,
    /// Young's modulus E of the elastic concrete, MPa; `None`: from the LDPM parameters,
    /// E = E₀ (2 + 3α)/(4 + α) (paper Eq. 1; 33 000 MPa for E₀ = 51 000, α = 0.25).
    #[serde(default)]
    pub young_mpa: Option<f64>,
    /// Poisson's ratio ν; `None`: ν = (1 − α)/(4 + α) (paper Eq. 2; 0.176 for α = 0.25).
    #[serde(default)]
    pub poisson: Option<f64>,
    /// Rotations of the tied LDPM nodes (default free).
    #[serde(default)]
    pub rotation: TieRotation,
}

/// The three-point-bending test of a notched beam (EN 14651; formulation.md §5.1). Lengths mm.
/// The defaults are EN 14651's: span 500 mm, LDPM over the whole specimen. RON, e.g.
/// `(span_mm: 500, end_zones: (fe_length_mm: 200))`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamTest {
    /// Distance between the support lines, mm (EN 14651: 500), centred on the notch.
    #[serde(default = "default_span")]
    pub span_mm: f64,
    /// Width (along x) of each rigid support strip, mm (default 10; module doc).
    #[serde(default = "default_strip")]
    pub support_width_mm: f64,
    /// Width (along x) of the rigid loading strip on the top face, mm (default 10).
    #[serde(default = "default_strip")]
    pub loading_width_mm: f64,
    /// Elastic FE end zones; `None`: LDPM over the whole specimen.
    #[serde(default)]
    pub end_zones: Option<FeEndZones>,
    /// Width (along y) of the CMOD gauge, centred on the beam's mid-width, mm: the gauge
    /// averages the notch-lip nodes within it (module doc, "Gauges"). `None`: half the beam
    /// width (75 mm for EN 14651's 150 mm), which leaves out the corners of the notch mouth on
    /// the side faces.
    #[serde(default)]
    pub cmod_gauge_width_mm: Option<f64>,
}

impl Default for BeamTest {
    /// EN 14651: span 500 mm, 10 mm strips, LDPM over the whole specimen.
    fn default() -> Self {
        Self {
            span_mm: default_span(),
            support_width_mm: default_strip(),
            loading_width_mm: default_strip(),
            end_zones: None,
            cmod_gauge_width_mm: None,
        }
    }
}

/// Where the parts of a beam test sit along x (mm), once checked against the specimen.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BeamLayout {
    x0: f64,
    x1: f64,
    xc: f64,
    supports: [f64; 2],
    /// LDPM block [x_a, x_b] (the whole length without end zones).
    ldpm: (f64, f64),
    /// FE cell size, mm (end zones only).
    element_size: f64,
}

impl BeamTest {
    /// Reads and checks (intrinsic ranges) a test file; errors name the file.
    pub fn from_ron_file(path: &Path) -> Result<Self, SetupError> {
        super::read_test_file(path, Self::validate)
    }

    /// Parses test text (`origin` names it in errors); does not validate.
    pub fn from_ron_str(text: &str, origin: &Path) -> Result<Self, SetupError> {
        parse_ron(text, origin)
    }

    /// Checks the values that do not depend on the specimen.
    pub fn validate(&self) -> Result<(), SetupError> {
        positive("beam.span_mm", self.span_mm, "EN 14651: 500")?;
        positive("beam.support_width_mm", self.support_width_mm, "e.g. 10")?;
        positive("beam.loading_width_mm", self.loading_width_mm, "e.g. 10")?;
        if let Some(w) = self.cmod_gauge_width_mm {
            positive(
                "beam.cmod_gauge_width_mm",
                w,
                "e.g. 75 (half the width of a 150 mm beam), or leave it out",
            )?;
        }
        if let Some(ez) = &self.end_zones {
            positive("beam.end_zones.fe_length_mm", ez.fe_length_mm, "e.g. 200")?;
            if let Some(h) = ez.element_size_mm {
                positive("beam.end_zones.element_size_mm", h, "e.g. 10, about d0")?;
            }
            if let Some(e) = ez.young_mpa {
                positive("beam.end_zones.young_mpa", e, "MPa, e.g. 33000")?;
            }
            if let Some(nu) = ez.poisson
                && !(nu.is_finite() && nu > -1.0 && nu < 0.5)
            {
                return Err(SetupError::Field {
                    origin: String::new(),
                    field: "beam.end_zones.poisson".into(),
                    value: nu,
                    fix: "give -1 < nu < 0.5 (concrete about 0.18), or leave it out (Eq. 2)".into(),
                });
            }
        }
        Ok(())
    }

    /// The particle region the test needs for `prism` (mm): the mid-span block between the
    /// two FE end zones, or `None` (LDPM over the whole specimen).
    pub fn particle_region(&self, prism: &NotchedPrism) -> Option<RegionBox> {
        self.end_zones.as_ref().map(|ez| {
            let o = prism.origin_mm;
            RegionBox {
                min_mm: [o[0] + ez.fe_length_mm, o[1], o[2]],
                max_mm: [
                    o[0] + prism.length_mm - ez.fe_length_mm,
                    o[1] + prism.width_mm,
                    o[2] + prism.height_mm,
                ],
            }
        })
    }

    /// Checks the test against the specimen (`da`: largest aggregate, mm; `spacing`: LDPM
    /// surface-node spacing, mm) and places its parts.
    fn layout(
        &self,
        prism: &NotchedPrism,
        da: f64,
        spacing: f64,
    ) -> Result<BeamLayout, SetupError> {
        self.validate()?;
        let x0 = prism.origin_mm[0];
        let x1 = x0 + prism.length_mm;
        let xc = prism.notch_center_x();
        let (n1, n2) = prism.notch_x_range();
        let tol = 1e-9 * prism.length_mm;
        let half = 0.5 * self.span_mm;
        let ws = 0.5 * self.support_width_mm;
        let field = |field: &str, value: f64, fix: String| SetupError::Field {
            origin: String::new(),
            field: field.to_string(),
            value,
            fix,
        };
        let supports = [xc - half, xc + half];
        if supports[0] - ws < x0 - tol || supports[1] + ws > x1 + tol {
            let max = 2.0 * ((xc - x0).min(x1 - xc) - ws);
            return Err(field(
                "beam.span_mm",
                self.span_mm,
                format!(
                    "the support strips at x = {} and {} mm ({} mm wide) lie outside the \
                     specimen x = {x0} .. {x1} mm; give a span of at most {max} mm (or narrower \
                     strips)",
                    supports[0], supports[1], self.support_width_mm
                ),
            ));
        }
        let inner = (0.5 * prism.notch_width_mm).max(0.5 * self.loading_width_mm);
        if half - ws <= inner {
            return Err(field(
                "beam.span_mm",
                self.span_mm,
                format!(
                    "the support strips overlap the notch or the loading strip (x = {} .. {} \
                     mm); give a longer span",
                    xc - inner,
                    xc + inner
                ),
            ));
        }
        let mut layout = BeamLayout {
            x0,
            x1,
            xc,
            supports,
            ldpm: (x0, x1),
            element_size: spacing,
        };
        if let Some(ez) = &self.end_zones {
            let h = ez.element_size_mm.unwrap_or(spacing);
            if h > 0.5 * prism.width_mm.min(prism.height_mm) {
                return Err(field(
                    "beam.end_zones.element_size_mm",
                    h,
                    format!(
                        "larger than half the cross-section ({} x {} mm); give at most {} mm",
                        prism.width_mm,
                        prism.height_mm,
                        0.5 * prism.width_mm.min(prism.height_mm)
                    ),
                ));
            }
            // Six tetrahedra per cell of the two blocks; checked before any allocation.
            let cells_of = |len: f64| cells(len, h) as f64;
            let elements = 6.0
                * 2.0
                * cells_of(ez.fe_length_mm)
                * cells_of(prism.width_mm)
                * cells_of(prism.height_mm);
            if elements > MAX_FE_ELEMENTS {
                let h_min = (12.0 * ez.fe_length_mm * prism.width_mm * prism.height_mm
                    / MAX_FE_ELEMENTS)
                    .cbrt();
                return Err(field(
                    "beam.end_zones.element_size_mm",
                    h,
                    format!(
                        "gives about {elements:.2e} finite elements in the two end zones, more \
                         than the limit {MAX_FE_ELEMENTS:.0e}; lengths are mm: give at least \
                         {h_min:.3} mm (about d0 is enough: the end zones are elastic)"
                    ),
                ));
            }
            let xa = x0 + ez.fe_length_mm;
            let xb = x1 - ez.fe_length_mm;
            // The LDPM block must hold the notch and the loading strip with one largest
            // aggregate of material on each side.
            let lo = n1.min(xc - 0.5 * self.loading_width_mm) - da;
            let hi = n2.max(xc + 0.5 * self.loading_width_mm) + da;
            if xa > lo || xb < hi {
                let max = (lo - x0).min(x1 - hi);
                return Err(field(
                    "beam.end_zones.fe_length_mm",
                    ez.fe_length_mm,
                    format!(
                        "the LDPM block x = {xa} .. {xb} mm must contain the notch and the \
                         loading strip (x = {} .. {} mm) with d_a = {da} mm of material on each \
                         side; give at most {max} mm (about half the span or less)",
                        lo + da,
                        hi - da
                    ),
                ));
            }
            // The supports must sit in the FE zones, one element clear of the interface.
            let need = (supports[0] + ws + h - x0).max(x1 - (supports[1] - ws - h));
            if ez.fe_length_mm < need - tol {
                return Err(field(
                    "beam.end_zones.fe_length_mm",
                    ez.fe_length_mm,
                    format!(
                        "the support strips (x = {} and {} mm, {} mm wide) must lie inside the \
                         FE zones, one element ({h} mm) clear of the LDPM interface; give at \
                         least {need} mm, or leave end_zones out (LDPM over the whole specimen)",
                        supports[0], supports[1], self.support_width_mm
                    ),
                ));
            }
            layout.ldpm = (xa, xb);
            layout.element_size = h;
        }
        Ok(layout)
    }
}

/// The particle region (mm) that `test` needs on the beam `prism` (module doc): `None` without
/// FE end zones. Checks the test against the specimen.
pub fn beam_particle_region(
    prism: &NotchedPrism,
    test: &BeamTest,
    da_mm: f64,
    spacing_mm: f64,
) -> Result<Option<RegionBox>, SetupError> {
    test.layout(prism, da_mm, spacing_mm)?;
    Ok(test.particle_region(prism))
}

fn notched_prism(shape: &SpecimenShape) -> Result<&NotchedPrism, SetupError> {
    match shape {
        SpecimenShape::NotchedPrism(p) => Ok(p),
        SpecimenShape::Prism(p) => Err(SetupError::WrongSpecimen {
            test: "the EN 14651 beam test",
            expected: "NotchedPrism",
            found: format!(
                "Prism {} x {} x {} mm",
                p.length_mm, p.width_mm, p.height_mm
            ),
            fix: "write `specimen: NotchedPrism(..., notch_width_mm: 4, notch_depth_mm: 25)`",
        }),
        SpecimenShape::Cylinder(c) => Err(SetupError::WrongSpecimen {
            test: "the EN 14651 beam test",
            expected: "NotchedPrism",
            found: format!("Cylinder D {} x H {} mm", c.diameter_mm, c.height_mm),
            fix: "use the round-panel test (setup::panel) for a cylinder",
        }),
    }
}

/// The meso-structure spec for `test` from a scenario's spec: the same, with the particle
/// region the test needs (the mid-span block with FE end zones; none without). The test
/// decides: a region already in the scenario is replaced.
pub fn beam_mesostructure_spec(
    spec: &MesostructureSpec,
    test: &BeamTest,
) -> Result<MesostructureSpec, SetupError> {
    let prism = notched_prism(&spec.specimen)?;
    let region = beam_particle_region(prism, test, spec.mix.grading.da(), spec.surface_spacing())?;
    Ok(MesostructureSpec {
        particle_region: region,
        ..spec.clone()
    })
}

/// The beam as a structural system, with what the solver and the post-processing need.
#[derive(Debug, Clone)]
pub struct BeamSystem {
    /// The system (LDPM model, FE end zones, plates, supports, loading, gauges).
    pub system: StructuralSystem,
    /// Index of the CMOD gauge (`cmod_mm`) in `system.spec.gauges`.
    pub cmod: usize,
    /// Index of the load-point deflection gauge (`deflection_mm`, positive down).
    pub deflection: usize,
    /// Vertical reactions of the left and right supports (N, positive up at equilibrium;
    /// their sum is the load R).
    pub support_reactions: [Reaction; 2],
    /// x of the crack plane (notch centre), mm.
    pub crack_plane_x_mm: f64,
    /// Vertical range of the ligament (notch tip to top face), z in mm. (The paper's figures
    /// call the vertical axis y; here it is z.)
    pub ligament_z_mm: (f64, f64),
    /// Beam width b, mm.
    pub width_mm: f64,
    /// Ligament height h_sp (top face to notch tip), mm.
    pub ligament_height_mm: f64,
    /// Span, mm.
    pub span_mm: f64,
    /// x of the two support lines, mm.
    pub supports_x_mm: [f64; 2],
    /// x range of the LDPM block, mm (the whole length without end zones).
    pub ldpm_x_range_mm: (f64, f64),
    /// Number of LDPM nodes tied to the FE end zones (0 without).
    pub tied_nodes: usize,
    /// LDPM nodes on the bottom edges of the left and right notch walls over the whole width
    /// (the CMOD gauge averages those within `cmod_gauge_width_mm` of the mid-width).
    pub notch_lips: [Vec<usize>; 2],
}

/// A node of a notch lip whose u_x is off the median of its lip ([`BeamSystem::lip_outliers`]):
/// a particle of the notch mouth that a crack has split off or freed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LipOutlier {
    /// LDPM node index.
    pub node: usize,
    /// 0: left lip (x₁), 1: right lip (x₂).
    pub lip: usize,
    /// y of the node, mm.
    pub y_mm: f64,
    /// u_x of the node minus the median u_x of its lip, mm.
    pub offset_mm: f64,
    /// True when the CMOD gauge averages this node (then the CMOD is off by
    /// `offset_mm` / (the lip's number of gauge nodes)).
    pub in_gauge: bool,
}

impl BeamSystem {
    /// The lip nodes whose u_x (last evaluation) differs from the median u_x of their lip by
    /// more than `tolerance_mm`. An intact lip moves as one edge (in the elastic small beam its
    /// u_x is within 6 % of the CMOD of the median, the side-face corners farthest; test
    /// `cmod_gauge_averages_the_mid_width_lip_nodes`), so a large outlier is a particle that a
    /// crack has split off or freed.
    pub fn lip_outliers(&self, tolerance_mm: f64) -> Vec<LipOutlier> {
        let x = &self.system.model.nodes;
        let u = self.system.ldpm_displacements();
        let gauge = &self.system.spec.gauges[self.cmod];
        let in_gauge = |n: usize| {
            gauge
                .terms
                .iter()
                .any(|(d, _)| d.node == SystemNode::Ldpm(n))
        };
        let mut out = Vec::new();
        for (lip, nodes) in self.notch_lips.iter().enumerate() {
            if nodes.is_empty() {
                continue;
            }
            let mut ux: Vec<f64> = nodes.iter().map(|&n| u[n].u.x).collect();
            ux.sort_by(f64::total_cmp);
            let median = ux[ux.len() / 2];
            for &n in nodes {
                let offset_mm = u[n].u.x - median;
                if offset_mm.abs() > tolerance_mm {
                    out.push(LipOutlier {
                        node: n,
                        lip,
                        y_mm: x[n].y,
                        offset_mm,
                        in_gauge: in_gauge(n),
                    });
                }
            }
        }
        out
    }

    /// The EN 14651 §9 specimen numbers (L, b, h_sp) for the post-processing.
    pub fn en14651_specimen(&self) -> En14651Specimen {
        En14651Specimen {
            span_mm: self.span_mm,
            width_mm: self.width_mm,
            ligament_height_mm: self.ligament_height_mm,
        }
    }
}

/// Merges FE blocks into one mesh, identifying nodes with bit-identical coordinates (the shared
/// faces of [`structured_box`] blocks with the same y, z grids). One material.
fn merge_blocks(blocks: &[FeMesh], material: ElasticMaterial) -> Result<FeMesh, SetupError> {
    let mut index: HashMap<[u64; 3], usize> = HashMap::new();
    let mut nodes = Vec::new();
    let mut elements = Vec::new();
    for b in blocks {
        let map: Vec<usize> = b
            .nodes()
            .iter()
            .map(|p| {
                let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
                *index.entry(key).or_insert_with(|| {
                    nodes.push(*p);
                    nodes.len() - 1
                })
            })
            .collect();
        for e in b.elements() {
            elements.push(FeElement {
                nodes: e.nodes.map(|n| map[n]),
                material: 0,
            });
        }
    }
    Ok(FeMesh::new(nodes, elements, vec![material])?)
}

/// The most linear tetrahedra the two FE end zones may have (`BeamTest::layout` refuses more):
/// the paper's beam with 10 mm elements has about 5e4; the limit turns a slip of units in
/// `element_size_mm` into an error before the mesh is allocated.
pub const MAX_FE_ELEMENTS: f64 = 5e6;

/// Cells of size at most `h` over `len` (at least one).
fn cells(len: f64, h: f64) -> usize {
    ((len / h) * (1.0 - 1e-12)).ceil().max(1.0) as usize
}

/// The two FE end blocks of `prism`, each split at its support line.
fn end_blocks(
    prism: &NotchedPrism,
    lay: &BeamLayout,
    material: ElasticMaterial,
) -> Result<FeMesh, SetupError> {
    let o = prism.origin_mm;
    let h = lay.element_size;
    let (ny, nz) = (cells(prism.width_mm, h), cells(prism.height_mm, h));
    let (y0, y1) = (o[1], o[1] + prism.width_mm);
    let (z0, z1) = (o[2], o[2] + prism.height_mm);
    let mut blocks = Vec::with_capacity(4);
    let pieces = [
        (lay.x0, lay.supports[0]),
        (lay.supports[0], lay.ldpm.0),
        (lay.ldpm.1, lay.supports[1]),
        (lay.supports[1], lay.x1),
    ];
    for (a, b) in pieces {
        blocks.push(structured_box(
            Point3::new(a, y0, z0),
            Point3::new(b, y1, z1),
            [cells(b - a, h), ny, nz],
            material,
        )?);
    }
    merge_blocks(&blocks, material)
}

/// Builds the beam test `test` on the meso-structure `meso` (a [`NotchedPrism`], generated
/// from [`beam_mesostructure_spec`]) with the matrix material `params` (module doc). The FE end
/// zones, if any, are described by `test.end_zones` (material default from `params`: paper
/// Eq. 1–2, density `params.density`).
pub fn build_beam(
    meso: &Mesostructure,
    params: MatrixParams,
    test: &BeamTest,
) -> Result<BeamSystem, SetupError> {
    let prism = notched_prism(&meso.spec.specimen)?;
    let lay = test.layout(
        prism,
        meso.spec.mix.grading.da(),
        meso.spec.surface_spacing(),
    )?;
    let expected = test.particle_region(prism);
    let close = |a: &Option<RegionBox>, b: &Option<RegionBox>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => (0..3).all(|k| {
            let t = 1e-9 * prism.length_mm;
            (a.min_mm[k] - b.min_mm[k]).abs() <= t && (a.max_mm[k] - b.max_mm[k]).abs() <= t
        }),
        _ => false,
    };
    if !close(&expected, &meso.spec.particle_region) {
        return Err(SetupError::RegionMismatch {
            expected: region_text(&expected),
            found: region_text(&meso.spec.particle_region),
            helper: "setup::beam::beam_mesostructure_spec",
        });
    }
    let (e_mpa, nu) = eq1_elastic_constants(&params);
    let density = params.density;
    let model = model_of(meso, params)?;
    let x = &model.nodes;
    let o = prism.origin_mm;
    let (z0, z1) = (o[2], o[2] + prism.height_mm);
    let yc = o[1] + 0.5 * prism.width_mm;
    let tol = 1e-6 * prism.length_mm.max(prism.height_mm);

    // FE end zones and ties.
    let mut tied = BTreeSet::new();
    let end_zones = match &test.end_zones {
        None => None,
        Some(ez) => {
            let material = ElasticMaterial {
                young_mpa: ez.young_mpa.unwrap_or(e_mpa),
                poisson: ez.poisson.unwrap_or(nu),
                density_t_per_mm3: density,
            };
            let mesh = end_blocks(prism, &lay, material)?;
            let mut slaves = Vec::new();
            for (side, xi) in [("left", lay.ldpm.0), ("right", lay.ldpm.1)] {
                let before = slaves.len();
                for (n, p) in x.iter().enumerate() {
                    if (p.x - xi).abs() <= tol {
                        slaves.push((n, *p));
                    }
                }
                if slaves.len() == before {
                    return Err(SetupError::NoNodes {
                        kind: "LDPM",
                        what: format!("{side} FE interface plane x = {xi} mm"),
                        field: "beam.end_zones.fe_length_mm",
                        fix: "generate the meso-structure from beam_mesostructure_spec so that \
                              its particle region ends on the interface planes"
                            .into(),
                    });
                }
            }
            let ties = TieSet::locate(
                &mesh,
                &slaves,
                &TieOptions {
                    rotation: ez.rotation.into(),
                    ..TieOptions::default()
                },
            )?;
            tied.extend(slaves.iter().map(|s| s.0));
            Some(EndZones { mesh, ties })
        }
    };

    let mut spec = SystemSpec::default();
    // Support strips.
    let ws = 0.5 * test.support_width_mm;
    let mut supports = Vec::with_capacity(2);
    for (i, xs) in lay.supports.iter().enumerate() {
        let name = if i == 0 { "left" } else { "right" };
        let mut slaves: Vec<(SystemNode, Point3<f64>)> = Vec::new();
        let kind;
        if let Some(ez) = &end_zones {
            kind = "FE";
            let masters: BTreeSet<usize> = ez.ties.ties().iter().flat_map(|t| t.masters).collect();
            for m in ez.mesh.nodes_in_box(
                &Point3::new(xs - ws, o[1], z0),
                &Point3::new(xs + ws, o[1] + prism.width_mm, z0),
                tol,
            ) {
                if masters.contains(&m) {
                    return Err(SetupError::Field {
                        origin: String::new(),
                        field: "beam.end_zones.fe_length_mm".into(),
                        value: test.end_zones.as_ref().map_or(0.0, |e| e.fe_length_mm),
                        fix: format!(
                            "FE node {m} under the {name} support is also a master of an LDPM \
                             tie; lengthen the FE zone or narrow the support strip"
                        ),
                    });
                }
                slaves.push((SystemNode::Fe(m), ez.mesh.nodes()[m]));
            }
        } else {
            kind = "LDPM";
            for (n, p) in x.iter().enumerate() {
                if p.z <= z0 + tol && (p.x - xs).abs() <= ws + tol && !tied.contains(&n) {
                    slaves.push((SystemNode::Ldpm(n), *p));
                }
            }
        }
        if slaves.is_empty() {
            return Err(SetupError::NoNodes {
                kind,
                what: format!("{name} support strip (bottom face, x = {xs} ± {ws} mm)"),
                field: "beam.support_width_mm",
                fix: format!(
                    "widen it to at least the node spacing under it (surface nodes about \
                     {} mm apart)",
                    meso.spec.surface_spacing()
                ),
            });
        }
        let (tied_dofs, fixed): (DofSet, &[Dof]) = if i == 0 {
            (
                DofSet::from_flags([true, true, true, false, false, false]),
                &[Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx],
            )
        } else {
            (
                DofSet::from_flags([false, true, true, false, false, false]),
                &[Dof::Uy, Dof::Uz],
            )
        };
        let b = PlateBuilder::new(&mut spec, Point3::new(*xs, yc, z0), slaves, tied_dofs);
        supports.push(b.finish(&mut spec, fixed, &[]));
    }
    // Loading strip.
    let wl = 0.5 * test.loading_width_mm;
    let slaves: Vec<(SystemNode, Point3<f64>)> = x
        .iter()
        .enumerate()
        .filter(|(n, p)| p.z >= z1 - tol && (p.x - lay.xc).abs() <= wl + tol && !tied.contains(n))
        .map(|(n, p)| (SystemNode::Ldpm(n), *p))
        .collect();
    if slaves.is_empty() {
        return Err(SetupError::NoNodes {
            kind: "LDPM",
            what: format!("loading strip (top face, x = {} ± {wl} mm)", lay.xc),
            field: "beam.loading_width_mm",
            fix: format!(
                "widen it to at least the surface-node spacing ({} mm)",
                meso.spec.surface_spacing()
            ),
        });
    }
    let load = PlateBuilder::new(
        &mut spec,
        Point3::new(lay.xc, yc, z1),
        slaves,
        DofSet::from_flags([false, false, true, false, false, false]),
    );
    let load_uz = load.dof(Dof::Uz);
    spec.loaded.push(LoadedDof {
        dof: load_uz,
        weight: -1.0,
    });
    load.finish(&mut spec, &[], &[Dof::Uz]);

    // Gauges.
    let (n1, n2) = prism.notch_x_range();
    let gauge_width = test.cmod_gauge_width_mm.unwrap_or(0.5 * prism.width_mm);
    if gauge_width > prism.width_mm + tol {
        return Err(SetupError::Field {
            origin: String::new(),
            field: "beam.cmod_gauge_width_mm".into(),
            value: gauge_width,
            fix: format!(
                "give at most the beam width ({} mm), or leave it out (half the width)",
                prism.width_mm
            ),
        });
    }
    let lip = |xw: f64| -> Vec<usize> {
        (0..x.len())
            .filter(|&n| (x[n].x - xw).abs() <= tol && x[n].z <= z0 + tol)
            .collect()
    };
    let notch_lips = [lip(n1), lip(n2)];
    let in_gauge = |nodes: &[usize]| -> Vec<usize> {
        nodes
            .iter()
            .copied()
            .filter(|&n| (x[n].y - yc).abs() <= 0.5 * gauge_width + tol)
            .collect()
    };
    let (left, right) = (in_gauge(&notch_lips[0]), in_gauge(&notch_lips[1]));
    if left.is_empty() || right.is_empty() {
        return Err(SetupError::NoNodes {
            kind: "LDPM",
            what: format!(
                "CMOD gauge (bottom edges of the notch walls x = {n1}, {n2} mm, within \
                 {gauge_width} mm of the mid-width)"
            ),
            field: "beam.cmod_gauge_width_mm",
            fix: format!(
                "widen it to at least the surface-node spacing ({} mm), or use a \
                 meso-structure generated by this code (its notch walls carry surface nodes \
                 on their bottom edges)",
                meso.spec.surface_spacing()
            ),
        });
    }
    let mut cmod_terms = Vec::with_capacity(left.len() + right.len());
    for &n in &right {
        cmod_terms.push((
            SystemDof::new(SystemNode::Ldpm(n), Dof::Ux),
            1.0 / right.len() as f64,
        ));
    }
    for &n in &left {
        cmod_terms.push((
            SystemDof::new(SystemNode::Ldpm(n), Dof::Ux),
            -1.0 / left.len() as f64,
        ));
    }
    spec.gauges.push(Gauge {
        name: "cmod_mm".into(),
        terms: cmod_terms,
    });
    spec.gauges
        .push(Gauge::single("deflection_mm", load_uz, -1.0));
    let support_reactions = [
        supports[0].reaction("reaction_left_n", Dof::Uz),
        supports[1].reaction("reaction_right_n", Dof::Uz),
    ];
    let tied_nodes = end_zones.as_ref().map_or(0, |e| e.ties.len());
    let system = StructuralSystem::new(model, end_zones, spec)?;
    Ok(BeamSystem {
        system,
        cmod: 0,
        deflection: 1,
        support_reactions,
        crack_plane_x_mm: lay.xc,
        ligament_z_mm: (prism.notch_tip_z(), z1),
        width_mm: prism.width_mm,
        ligament_height_mm: z1 - prism.notch_tip_z(),
        span_mm: test.span_mm,
        supports_x_mm: lay.supports,
        ldpm_x_range_mm: lay.ldpm,
        tied_nodes,
        notch_lips,
    })
}

/// Macroscopic E (MPa) and ν of the LDPM parameters (paper Eq. 1–2; formulation.md §3):
/// E = E₀ (2 + 3α)/(4 + α), ν = (1 − α)/(4 + α).
pub fn eq1_elastic_constants(params: &MatrixParams) -> (f64, f64) {
    let a = params.alpha;
    (
        params.e0 * (2.0 + 3.0 * a) / (4.0 + a),
        (1.0 - a) / (4.0 + a),
    )
}

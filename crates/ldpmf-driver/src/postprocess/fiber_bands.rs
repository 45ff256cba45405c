//! Fibers bridging the main crack, counted per third of the ligament (formulation.md §5.1;
//! Jin et al. 2016, §4.2–4.3, Fig. 3(b), Tables 5–6, Fig. 6).
//!
//! Rules (ours where the paper is silent, documented in `docs/design/postprocess.md`):
//! - **The crack**: the crossings whose point lies within `half_width_mm` of the crack plane
//!   x = x_c (along `crack_axis`), on the ligament y0 ≤ y ≤ y1 (notch tip to top face, along
//!   `vertical_axis`), with an opening above `min_opening_mm` (strictly; default 0: any
//!   opened facet).
//! - **Once per fiber**: a fiber crossing several facets of the crack counts once; its
//!   *representative* crossing is the one with the largest opening (the first such in input
//!   order on ties), which decides its band and its state.
//! - **Bands**: bottom, middle, top thirds of y1 − y0 by the representative crossing point;
//!   a point exactly on a third line goes to the upper band.
//! - **Active** (paper §4.2, Fig. 7): opening > 2 v_d, the crack opening at which a straight
//!   fiber orthogonal to the crack has fully debonded, *and* the fiber still bridges (not
//!   ruptured, not pulled out). The caller passes v_d per crossing; the paper uses one value
//!   per fiber type (2 v_d = 0.094 mm SF, 0.300 mm MS2, for L_e = L_f/2).
//!   Ruptured and pulled-out fibers are counted as crossing the crack and reported apart.

use std::collections::HashMap;

use super::{Axis, PointMm};

/// What has become of a fiber at a crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum FiberFate {
    /// Still bridging the crack.
    Bridging,
    /// Broken (formulation.md §4.4 rupture).
    Ruptured,
    /// Fully pulled out (slip beyond v_d + L_e).
    PulledOut,
}

/// One fiber–facet crossing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FiberCrackCrossing {
    /// Fiber index (same index = same fiber).
    pub fiber: usize,
    /// Crossing point, mm.
    pub point: PointMm,
    /// Crack opening |w| of the facet at the crossing, mm.
    pub opening_mm: f64,
    /// v_d: slip at complete debonding for this crossing, mm (formulation.md §4.3).
    pub debond_slip_mm: f64,
    /// Fiber state at this crossing.
    pub fate: FiberFate,
}

/// The crack plane and ligament where fibers are counted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrackLigament {
    /// Vertical axis (height over the ligament).
    pub vertical_axis: Axis,
    /// y0: height of the notch tip, mm.
    pub notch_tip_mm: f64,
    /// y1: height of the top face, mm.
    pub top_mm: f64,
    /// Axis normal to the crack plane (the beam axis).
    pub crack_axis: Axis,
    /// x_c: position of the crack plane along `crack_axis`, mm.
    pub crack_position_mm: f64,
    /// Crossings within this distance of the plane belong to the crack, mm.
    pub half_width_mm: f64,
    /// Crossings must open more than this to belong to the crack, mm (default 0).
    pub min_opening_mm: f64,
}

impl CrackLigament {
    /// The band of height `h_mm` on the ligament: thirds of `top_mm − notch_tip_mm`, a point
    /// exactly on a third line in the upper band.
    pub fn band_of(&self, h_mm: f64) -> Band {
        let s = (h_mm - self.notch_tip_mm) / (self.top_mm - self.notch_tip_mm);
        if s < 1.0 / 3.0 {
            Band::Bottom
        } else if s < 2.0 / 3.0 {
            Band::Middle
        } else {
            Band::Top
        }
    }

    /// The EN 14651 prism of the paper (formulation.md §5.1) in a frame with x along the beam
    /// (mid-span at `crack_position_mm`), y up from the bottom face: notch tip y0 = 25 mm,
    /// top y1 = 150 mm; the caller picks the half-width.
    pub fn en14651_prism(crack_position_mm: f64, half_width_mm: f64) -> Self {
        Self {
            vertical_axis: Axis::Y,
            notch_tip_mm: 25.0,
            top_mm: 150.0,
            crack_axis: Axis::X,
            crack_position_mm,
            half_width_mm,
            min_opening_mm: 0.0,
        }
    }
}

/// Errors of the count, naming the field or the crossing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FiberBandError {
    /// The ligament is invalid.
    #[error("crack ligament: {field} = {value} is invalid; {fix}")]
    Ligament {
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
        /// How to fix it.
        fix: &'static str,
    },
    /// A crossing has a non-finite or negative value.
    #[error("fiber crossing {index} (fiber {fiber}): {field} = {value} is invalid; {fix}")]
    Crossing {
        /// Index in the slice.
        index: usize,
        /// Fiber index.
        fiber: usize,
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
        /// How to fix it.
        fix: &'static str,
    },
}

/// Fiber counts in one band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct BandCount {
    /// Fibers crossing the crack in this band (any state).
    pub crossing: usize,
    /// Of which active: opening > 2 v_d and still bridging.
    pub active: usize,
    /// Of which ruptured.
    pub ruptured: usize,
    /// Of which pulled out.
    pub pulled_out: usize,
}

/// Counts per third of the ligament (paper Tables 5–6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct FiberBandCounts {
    /// Bottom third (next to the notch).
    pub bottom: BandCount,
    /// Middle third.
    pub middle: BandCount,
    /// Top third.
    pub top: BandCount,
    /// Crossings given.
    pub crossings_given: usize,
    /// Crossings that belong to the crack.
    pub crossings_in_crack: usize,
}

impl FiberBandCounts {
    /// Fibers crossing the crack, all bands.
    pub fn fibers_in_crack(&self) -> usize {
        self.bottom.crossing + self.middle.crossing + self.top.crossing
    }

    /// Active fibers in the lower two thirds, Bottom + Middle (paper Fig. 6(a), 6(c)).
    pub fn active_bottom_plus_middle(&self) -> usize {
        self.bottom.active + self.middle.active
    }
}

fn check(lig: &CrackLigament) -> Result<(), FiberBandError> {
    let bad = |field, value, fix| Err(FiberBandError::Ligament { field, value, fix });
    for (field, value) in [
        ("notch_tip_mm", lig.notch_tip_mm),
        ("top_mm", lig.top_mm),
        ("crack_position_mm", lig.crack_position_mm),
    ] {
        if !value.is_finite() {
            return bad(field, value, "give a finite coordinate in mm");
        }
    }
    if lig.top_mm <= lig.notch_tip_mm {
        return bad(
            "top_mm",
            lig.top_mm,
            "the top must lie above the notch tip (notch_tip_mm)",
        );
    }
    if !(lig.half_width_mm.is_finite() && lig.half_width_mm >= 0.0) {
        return bad(
            "half_width_mm",
            lig.half_width_mm,
            "give a half-width >= 0 mm around the crack plane",
        );
    }
    if !(lig.min_opening_mm.is_finite() && lig.min_opening_mm >= 0.0) {
        return bad(
            "min_opening_mm",
            lig.min_opening_mm,
            "give a threshold >= 0 mm (0: any opened facet)",
        );
    }
    Ok(())
}

/// A third of the ligament (paper Fig. 3(b)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Band {
    /// Bottom third (next to the notch).
    Bottom,
    /// Middle third.
    Middle,
    /// Top third.
    Top,
}

impl Band {
    /// Lower-case name, as in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Band::Bottom => "bottom",
            Band::Middle => "middle",
            Band::Top => "top",
        }
    }
}

/// One fiber of the crack: its representative crossing (the widest) and its band.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CrackFiber {
    /// The representative crossing.
    pub crossing: FiberCrackCrossing,
    /// Its band.
    pub band: Band,
    /// How many of this fiber's crossings belong to the crack.
    pub crossings_in_crack: usize,
}

impl CrackFiber {
    /// Active (module doc): still bridging and opening > 2 v_d.
    pub fn is_active(&self) -> bool {
        self.crossing.fate == FiberFate::Bridging
            && self.crossing.opening_mm > 2.0 * self.crossing.debond_slip_mm
    }
}

/// The fibers of the crack, one per fiber, in increasing fiber index (module doc for every
/// rule), and the number of crossings that belong to the crack.
pub fn crack_fibers(
    crossings: &[FiberCrackCrossing],
    ligament: &CrackLigament,
) -> Result<(Vec<CrackFiber>, usize), FiberBandError> {
    check(ligament)?;
    let mut representative: HashMap<usize, CrackFiber> = HashMap::new();
    let mut crossings_in_crack = 0;
    for (index, c) in crossings.iter().enumerate() {
        let bad = |field, value, fix| FiberBandError::Crossing {
            index,
            fiber: c.fiber,
            field,
            value,
            fix,
        };
        if !c.point.is_finite() {
            let v = [c.point.x, c.point.y, c.point.z]
                .into_iter()
                .find(|v| !v.is_finite())
                .unwrap_or(f64::NAN);
            return Err(bad("point", v, "give a finite crossing point in mm"));
        }
        if !(c.opening_mm.is_finite() && c.opening_mm >= 0.0) {
            return Err(bad(
                "opening_mm",
                c.opening_mm,
                "give the crack opening magnitude |w| >= 0 in mm",
            ));
        }
        if !(c.debond_slip_mm.is_finite() && c.debond_slip_mm >= 0.0) {
            return Err(bad(
                "debond_slip_mm",
                c.debond_slip_mm,
                "give v_d >= 0 in mm (formulation.md §4.3)",
            ));
        }
        let h = c.point.along(ligament.vertical_axis);
        let near = (c.point.along(ligament.crack_axis) - ligament.crack_position_mm).abs()
            <= ligament.half_width_mm;
        let on_ligament = h >= ligament.notch_tip_mm && h <= ligament.top_mm;
        if !(near && on_ligament && c.opening_mm > ligament.min_opening_mm) {
            continue;
        }
        crossings_in_crack += 1;
        let band = ligament.band_of(h);
        representative
            .entry(c.fiber)
            .and_modify(|r| {
                r.crossings_in_crack += 1;
                if c.opening_mm > r.crossing.opening_mm {
                    r.crossing = *c;
                    r.band = band;
                }
            })
            .or_insert(CrackFiber {
                crossing: *c,
                band,
                crossings_in_crack: 1,
            });
    }
    let mut fibers: Vec<CrackFiber> = representative.into_values().collect();
    fibers.sort_by_key(|f| f.crossing.fiber);
    Ok((fibers, crossings_in_crack))
}

/// Counts the fibers bridging the crack per band (module doc for every rule).
pub fn count_fibers(
    crossings: &[FiberCrackCrossing],
    ligament: &CrackLigament,
) -> Result<FiberBandCounts, FiberBandError> {
    let (fibers, crossings_in_crack) = crack_fibers(crossings, ligament)?;
    Ok(counts_of(&fibers, crossings.len(), crossings_in_crack))
}

/// The counts per band of the fibers of [`crack_fibers`].
pub fn counts_of(
    fibers: &[CrackFiber],
    crossings_given: usize,
    crossings_in_crack: usize,
) -> FiberBandCounts {
    let mut out = FiberBandCounts {
        bottom: BandCount::default(),
        middle: BandCount::default(),
        top: BandCount::default(),
        crossings_given,
        crossings_in_crack,
    };
    for f in fibers {
        let band = match f.band {
            Band::Bottom => &mut out.bottom,
            Band::Middle => &mut out.middle,
            Band::Top => &mut out.top,
        };
        band.crossing += 1;
        match f.crossing.fate {
            FiberFate::Bridging => {
                if f.is_active() {
                    band.active += 1;
                }
            }
            FiberFate::Ruptured => band.ruptured += 1,
            FiberFate::PulledOut => band.pulled_out += 1,
        }
    }
    out
}

/// Fibers crossing the flat crack plane per band: the *flat-section* count (paper Tables 5–6
/// compared in `docs/validation/paper-beams.md`). Purely geometric: the fibers as placed,
/// whatever the crack does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct PlaneCounts {
    /// Bottom third.
    pub bottom: usize,
    /// Middle third.
    pub middle: usize,
    /// Top third.
    pub top: usize,
}

impl PlaneCounts {
    /// All bands.
    pub fn total(&self) -> usize {
        self.bottom + self.middle + self.top
    }
}

/// Counts the straight fibers `segments` (end points, mm) that cross the plane x = x_c of
/// `ligament` (along `crack_axis`) at a height on the ligament (notch tip to top), per band of
/// the crossing point ([`CrackLigament::band_of`]). A fiber crosses when its ends lie on
/// either side, one end on the plane counting as the side x ≥ x_c (so a fiber is never counted
/// twice); the half-width and the opening threshold play no part.
pub fn plane_counts(
    segments: &[(PointMm, PointMm)],
    ligament: &CrackLigament,
) -> Result<PlaneCounts, FiberBandError> {
    check(ligament)?;
    let mut out = PlaneCounts::default();
    let xc = ligament.crack_position_mm;
    for (index, (a, b)) in segments.iter().enumerate() {
        if !(a.is_finite() && b.is_finite()) {
            return Err(FiberBandError::Crossing {
                index,
                fiber: index,
                field: "end points",
                value: f64::NAN,
                fix: "give finite fiber end points in mm",
            });
        }
        let (xa, xb) = (a.along(ligament.crack_axis), b.along(ligament.crack_axis));
        if (xa < xc) == (xb < xc) {
            continue;
        }
        let t = (xc - xa) / (xb - xa);
        let (ha, hb) = (
            a.along(ligament.vertical_axis),
            b.along(ligament.vertical_axis),
        );
        let h = ha + t * (hb - ha);
        if h < ligament.notch_tip_mm || h > ligament.top_mm {
            continue;
        }
        match ligament.band_of(h) {
            Band::Bottom => out.bottom += 1,
            Band::Middle => out.middle += 1,
            Band::Top => out.top += 1,
        }
    }
    Ok(out)
}

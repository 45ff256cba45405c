//! Verification of the fiber law against the paper's single-fiber figures (Jin et al. 2016,
//! Fig. 9 and the text of §4.1/§4.3; formulation.md §4.5). Shared by `cargo xtask verify
//! pullout`, `ldpmf pullout` and the driver tests.
//!
//! The paper gives six two-way pullout numbers (opening at complete debonding of the short
//! end, level before the load drop, load drop; SF and MS2) but not the embedment lengths nor
//! the angle of that test. A *reading* fixes them: L_s = `short_fraction` L_f,
//! L_l = L_f - L_s, fiber inclined by `angle_deg` to the facet normal in the (n, m) plane,
//! opening along n. [`fit_reading`] scans readings and ranks them; [`PAPER_READING`] is the
//! documented choice (see docs/design/fiber-law.md for the scan and why).

use ldpmf_constitutive::fiber::{
    CrossingGeometry, CrossingRegime, CrossingState, CrossingUpdate, FiberError, FiberLaw,
    FiberParams, SideLaw, update_crossing,
};
use ldpmf_constitutive::frame::FacetVector;

/// Errors of the pullout verification and of `ldpmf pullout`.
#[derive(Debug, thiserror::Error)]
pub enum PulloutError {
    /// The fiber law failed (bad parameters, geometry or non-convergence).
    #[error(transparent)]
    Fiber(#[from] FiberError),
    /// The monotonic test never reached complete debonding of a side.
    #[error(
        "fiber `{fiber}`: no complete debonding up to w = {w_max} mm (L_s = {ls} mm, \
         L_l = {ll} mm, angle {angle_deg} deg): raise --wmax"
    )]
    NoDebonding {
        /// Fiber name.
        fiber: String,
        /// Largest opening tried (mm).
        w_max: f64,
        /// Short embedded length (mm).
        ls: f64,
        /// Long embedded length (mm).
        ll: f64,
        /// Inclination (deg).
        angle_deg: f64,
    },
    /// A command-line value is out of range.
    #[error("--{option} = {value} is invalid: {fix}")]
    BadOption {
        /// Option name.
        option: &'static str,
        /// Value given.
        value: f64,
        /// What is admissible.
        fix: &'static str,
    },
}

/// The embedment lengths and angle of the paper's two-way pullout test (not given by the
/// paper; see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// L_s / L_f (0 < x <= 0.5).
    pub short_fraction: f64,
    /// Inclination theta of the fiber to the facet normal (deg).
    pub angle_deg: f64,
}

/// The reading used for the table: the crack crosses the fiber at 43 % of its length
/// (L_s = 0.43 L_f, L_l = 0.57 L_f) and the fiber is inclined by 27.5 degrees to the crack
/// normal. It is the best of the scan of [`fit_reading`] (RMS relative error 6.2 % on the
/// six two-way numbers with the elastic bond before debonding, the default since issue #6;
/// 32.5 deg and 5.7 % with the rigid bond; a test checks that it stays the best); see
/// docs/design/fiber-law.md and docs/design/fiber-law-robustness.md.
/// No fiber parameter is tuned: Table 1/4 values only.
pub const PAPER_READING: Reading = Reading {
    short_fraction: 0.43,
    angle_deg: 27.5,
};

/// The simplest reading, for comparison: symmetric (L_s = L_l = L_f/2) and orthogonal.
pub const SYMMETRIC_ORTHOGONAL_READING: Reading = Reading {
    short_fraction: 0.5,
    angle_deg: 0.0,
};

/// The paper's numbers (§4.5): (quantity, SF, MS2), lengths in mm and forces in N.
pub const PAPER_FIGURES: [(&str, f64, f64); 4] = [
    ("orthogonal_debonding_opening_mm", 0.094, 0.300),
    ("two_way_short_debonding_opening_mm", 0.086, 0.268),
    ("two_way_level_before_drop_n", 474.0, 101.0),
    ("two_way_load_drop_n", 71.0, 14.0),
];

/// One sample of a monotonic pullout test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulloutSample {
    /// Crack opening |w| (mm).
    pub w_mm: f64,
    /// The crossing update at that opening.
    pub update: CrossingUpdate,
}

/// Geometry of a single-fiber test: fiber in the (n, m) plane at `angle_deg` to the normal.
pub fn test_geometry(ls: f64, ll: f64, angle_deg: f64) -> Result<CrossingGeometry, PulloutError> {
    if !(angle_deg.is_finite() && (0.0..90.0).contains(&angle_deg)) {
        return Err(PulloutError::BadOption {
            option: "angle",
            value: angle_deg,
            fix: "the fiber inclination to the crack normal must be in [0, 90) degrees",
        });
    }
    let t = angle_deg.to_radians();
    Ok(CrossingGeometry::new(
        FacetVector::new(t.cos(), t.sin(), 0.0),
        ls,
        ll,
    )?)
}

/// The most steps [`monotone_pullout`] accepts (its curve is kept in memory).
pub const MAX_PULLOUT_STEPS: usize = 10_000_000;

/// Monotonic two-way pullout: opening w n from 0 to `w_max` (mm) in `steps` equal steps,
/// the crossing state carried from step to step. The first sample is w = 0.
pub fn monotone_pullout(
    law: &FiberLaw,
    geometry: &CrossingGeometry,
    w_max: f64,
    steps: usize,
) -> Result<Vec<PulloutSample>, PulloutError> {
    if !(w_max.is_finite() && w_max > 0.0) {
        return Err(PulloutError::BadOption {
            option: "wmax",
            value: w_max,
            fix: "the largest opening must be positive (mm)",
        });
    }
    if steps == 0 {
        return Err(PulloutError::BadOption {
            option: "steps",
            value: 0.0,
            fix: "at least one step",
        });
    }
    if steps > MAX_PULLOUT_STEPS {
        return Err(PulloutError::BadOption {
            option: "steps",
            value: steps as f64,
            fix: "at most 10 000 000 steps (the curve is kept in memory)",
        });
    }
    let mut out = Vec::with_capacity(steps + 1);
    let mut state = CrossingState::default();
    for i in 0..=steps {
        let w = w_max * i as f64 / steps as f64;
        let u = update_crossing(law, geometry, FacetVector::new(w, 0.0, 0.0), 1.0, &state)?;
        state = u.state;
        out.push(PulloutSample { w_mm: w, update: u });
    }
    Ok(out)
}

/// The figures of one two-way test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoWayFigures {
    /// Opening at which the first side (the short one) completes debonding (mm).
    pub debonding_opening_mm: f64,
    /// Bridging force P_f just before the drop (N).
    pub level_before_drop_n: f64,
    /// P_f just before minus just after complete debonding (N).
    pub load_drop_n: f64,
}

fn localized(u: &CrossingUpdate) -> bool {
    !matches!(
        u.regime,
        CrossingRegime::Embedded | CrossingRegime::RigidBond | CrossingRegime::Inactive
    )
}

/// Finds the complete debonding of the first side on a monotonic path: a coarse path of
/// 2000 steps up to `w_max` locates the step, bisection from the state at its start
/// (valid: no history is unloaded before the event) pins the opening to 1e-12 relative.
pub fn two_way_figures(
    law: &FiberLaw,
    name: &str,
    geometry: &CrossingGeometry,
    w_max: f64,
) -> Result<TwoWayFigures, PulloutError> {
    const STEPS: usize = 2000;
    let mut state = CrossingState::default();
    let mut w_prev = 0.0;
    for i in 1..=STEPS {
        let w = w_max * i as f64 / STEPS as f64;
        let u = update_crossing(law, geometry, FacetVector::new(w, 0.0, 0.0), 1.0, &state)?;
        if localized(&u) {
            let base = state;
            let (mut lo, mut hi) = (w_prev, w);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let t =
                    update_crossing(law, geometry, FacetVector::new(mid, 0.0, 0.0), 1.0, &base)?;
                if localized(&t) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let before =
                update_crossing(law, geometry, FacetVector::new(lo, 0.0, 0.0), 1.0, &base)?;
            // Just past the event (1e-9 relative) so that the state is off the boundary
            // V = V_cap where the hardening cap P_0 + P_c is a supremum.
            let w_after = hi * (1.0 + 1e-9);
            let after = update_crossing(
                law,
                geometry,
                FacetVector::new(w_after, 0.0, 0.0),
                1.0,
                &before.state,
            )?;
            return Ok(TwoWayFigures {
                debonding_opening_mm: hi,
                level_before_drop_n: before.bridging_force_n,
                load_drop_n: before.bridging_force_n - after.bridging_force_n,
            });
        }
        state = u.state;
        w_prev = w;
    }
    Err(PulloutError::NoDebonding {
        fiber: name.to_owned(),
        w_max,
        ls: geometry.l_short_mm(),
        ll: geometry.l_long_mm(),
        angle_deg: geometry.inclination_rad().to_degrees(),
    })
}

/// Two-way figures of a fiber under a reading.
pub fn reading_figures(
    law: &FiberLaw,
    name: &str,
    r: Reading,
) -> Result<TwoWayFigures, PulloutError> {
    let ls = r.short_fraction * law.length_mm;
    let g = test_geometry(ls, law.length_mm - ls, r.angle_deg)?;
    two_way_figures(law, name, &g, 5.0)
}

/// One row of the paper-vs-ours table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Fiber name (`SF`, `MS2`).
    pub fiber: String,
    /// Quantity name (see [`PAPER_FIGURES`]).
    pub quantity: &'static str,
    /// The paper's value (mm or N).
    pub paper: f64,
    /// Ours (mm or N).
    pub ours: f64,
    /// Tolerance on |rel_err| when this row is an acceptance row.
    pub tolerance: Option<f64>,
}

impl Row {
    /// (ours - paper) / paper.
    pub fn rel_err(&self) -> f64 {
        (self.ours - self.paper) / self.paper
    }

    /// True unless the row has a tolerance and is over it.
    pub fn passes(&self) -> bool {
        self.tolerance.is_none_or(|t| self.rel_err().abs() <= t)
    }
}

/// Opening at complete debonding of an orthogonal fiber with L_s = L_l = L_f/2, measured
/// on the two-way test (mm); equals 2 v_d(L_f/2) of Eq. 16.
pub fn orthogonal_debonding_opening(law: &FiberLaw, name: &str) -> Result<f64, PulloutError> {
    let half = 0.5 * law.length_mm;
    let g = test_geometry(half, half, 0.0)?;
    Ok(two_way_figures(law, name, &g, 5.0)?.debonding_opening_mm)
}

/// Tolerance of the acceptance rows (issue #4): SF opening at complete debonding and SF drop.
pub const ACCEPTANCE_TOLERANCE: f64 = 0.05;

/// The eight rows of `target/verify/pullout.csv` for the SF and MS2 fibers under `reading`.
/// Acceptance rows (with a tolerance): SF `orthogonal_debonding_opening_mm` and SF
/// `two_way_load_drop_n`.
pub fn paper_rows(
    fibers: &[(&FiberParams, &FiberLaw); 2],
    reading: Reading,
) -> Result<Vec<Row>, PulloutError> {
    let mut rows = Vec::with_capacity(8);
    for (k, (p, law)) in fibers.iter().enumerate() {
        let ortho = orthogonal_debonding_opening(law, &p.name)?;
        let f = reading_figures(law, &p.name, reading)?;
        let ours = [
            ortho,
            f.debonding_opening_mm,
            f.level_before_drop_n,
            f.load_drop_n,
        ];
        for (i, (q, sf, ms2)) in PAPER_FIGURES.iter().enumerate() {
            let paper = if k == 0 { *sf } else { *ms2 };
            let acceptance = k == 0 && (i == 0 || i == 3);
            rows.push(Row {
                fiber: p.name.clone(),
                quantity: q,
                paper,
                ours: ours[i],
                tolerance: acceptance.then_some(ACCEPTANCE_TOLERANCE),
            });
        }
    }
    Ok(rows)
}

/// CSV text `fiber,quantity,paper,ours,rel_err` of the rows.
pub fn rows_csv(rows: &[Row]) -> String {
    let mut s = String::from("fiber,quantity,paper,ours,rel_err\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{:.6},{:.6}\n",
            r.fiber,
            r.quantity,
            r.paper,
            r.ours,
            r.rel_err()
        ));
    }
    s
}

/// A scored reading of [`fit_reading`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoredReading {
    /// The reading.
    pub reading: Reading,
    /// Root-mean-square relative error over the six two-way numbers.
    pub rms_rel_err: f64,
    /// Relative error of the SF two-way load drop (an acceptance row).
    pub sf_drop_rel_err: f64,
}

/// Scans readings: `short_fraction` in {0.30, 0.31, ..., 0.50}, angle in {0, 2.5, ..., 60}
/// deg, and returns them sorted by RMS relative error on the six two-way numbers.
pub fn fit_reading(
    fibers: &[(&FiberParams, &FiberLaw); 2],
) -> Result<Vec<ScoredReading>, PulloutError> {
    let mut out = Vec::new();
    for i in 0..=20 {
        for j in 0..=24 {
            let reading = Reading {
                short_fraction: 0.30 + 0.01 * i as f64,
                angle_deg: 2.5 * j as f64,
            };
            let mut sq = 0.0;
            let mut sf_drop = 0.0;
            for (k, (p, law)) in fibers.iter().enumerate() {
                let f = reading_figures(law, &p.name, reading)?;
                let ours = [f.debonding_opening_mm, f.level_before_drop_n, f.load_drop_n];
                for (q, o) in ours.iter().enumerate() {
                    let paper = if k == 0 {
                        PAPER_FIGURES[q + 1].1
                    } else {
                        PAPER_FIGURES[q + 1].2
                    };
                    let e = (o - paper) / paper;
                    sq += e * e;
                    if k == 0 && q == 2 {
                        sf_drop = e;
                    }
                }
            }
            out.push(ScoredReading {
                reading,
                rms_rel_err: (sq / 6.0).sqrt(),
                sf_drop_rel_err: sf_drop,
            });
        }
    }
    out.sort_by(|a, b| a.rms_rel_err.total_cmp(&b.rms_rel_err));
    Ok(out)
}

/// v_d(L_f/2) of Eq. 16 (mm), for the identity checks.
pub fn half_length_debond_slip(law: &FiberLaw) -> f64 {
    SideLaw::new(law, 0.5 * law.length_mm).debond_slip_mm
}

//! The fibers of the assembled model (LDPM-F, formulation.md §4; Jin et al. 2016 §2.3) in
//! structure-of-arrays form: every fiber–facet crossing of the geometry crate
//! ([`ldpmf_geometry::crossing::FiberCrossing`]) with its geometry in the facet's frame, its
//! fiber material, and its committed and trial history ([`CrossingState`]).
//!
//! # What the sweep does with a facet's crossings
//! After the matrix pass of [`Model::trial_forces`] (formulation.md §2, §3) every crossing c
//! of facet f is updated from its COMMITTED state into its TRIAL state with
//! [`update_crossing`] (formulation.md §4.4), fed with
//!
//! * `opening_mm` = the crack opening of the facet's TRIAL matrix state,
//!   w = ℓ (ε − σ/E) per component with E_N = E0, E_T = α E0
//!   ([`ldpmf_constitutive::matrix::FacetState::crack_opening`], formulation.md §3 item 4,
//!   "it is what the fibers see"); zero while the matrix is elastic, so a fiber only works
//!   across a crack;
//! * `normal_strain` = the facet's total trial normal strain ε_N (formulation.md §2); the
//!   fiber is inactive for ε_N < 0 (activation rule of §4.4).
//!
//! *Opening round-off.* On an elastic facet w = ℓ (ε − σ/E) is zero only in exact arithmetic:
//! σ/E0 differs from ε by a few ulp, so w comes out at ~1e-20 mm with any sign instead of 0.
//! The fiber law takes any w ≠ 0 as a crack (a fresh fiber then jumps to its debond
//! initiation force P_c, formulation.md §4.3 — 72 N for SF — and at such openings the law
//! may even fail to converge), so the sweep passes w = 0 when
//! |w| <= [`OPENING_ROUNDOFF`] ℓ |ε| (1e-8 of the facet's total displacement jump; a real
//! crack exceeds it as soon as the inelastic strain is 1e-8 of the total). Likewise w = 0 is
//! passed while ε_N <= [`EPS_N_ZERO`] (2.2e-16), where the matrix law itself treats the facet
//! as closed (compression branch, σ_N = 0 for |ε_N| < EPS as in the VUEL), so that a facet at
//! ε_N ~ 1e-16 does not show a "crack" of ℓ ε_N ~ 1e-15 mm to its fibers. Otherwise w is
//! passed unchanged.
//!
//! *Activation window.* The paper's rule (formulation.md §4.4 "Activation": P_f = 0 for
//! ε_N < 0) switches a loaded fiber off at once when its facet closes, also while the facet
//! still opens in shear: a jump of the facet traction (hundreds of N on one facet) that a
//! static solver cannot equilibrate (observed: Newton cycling between the two sides of
//! ε_N = 0 on a sheared facet, docs/design/quasi-static.md). The force the facet receives is
//! therefore χ(ε_N) P_f n'_f with the smooth step χ = 3t² − 2t³, t = clamp(ε_N / ε_a, 0, 1)
//! over the window ε_a = σ_t / E0 (the matrix's cracking strain, [`activation`]): χ = 1 on
//! every facet opened past its cracking strain, the paper's rule for ε_N <= 0, continuous and
//! C¹ in between. The crossing's history follows the law unscaled.
//!
//! The facet's traction is the total t = σ_matrix + (Σ_c P_f n'_f) / A (formulation.md §4.4
//! last item, [`ldpmf_constitutive::bridging::facet_traction`]): the sweep has the matrix
//! part's loads already, and this pass computes the loads of the bridging part
//! (Σ_c P_f n'_f) / A with the same (linear) [`nodal_loads`], the crossings summed in
//! ascending crossing order (i.e. by fiber); the sweep adds them
//! ([`FiberBridging::bridging_loads`]). The matrix history (`FacetState::stress`) keeps the
//! matrix stress only.
//!
//! The crossing pass runs in parallel over crossings, the bridging pass in parallel over the
//! facets that have crossings; facets without crossings are not visited (they cost nothing).
//! Every result depends only on (committed state, trial displacement): the same bits for
//! any number of threads. A fiber-law failure is returned as
//! [`ModelError::FiberLaw`] of the lowest crossing index, which is the lowest facet index.
//!
//! # Crossings that are skipped
//! A fiber ending exactly on a facet plane gives a crossing with L_s = 0
//! (docs/design/fibers-and-crossings.md, "Open"): it can carry no pullout force, and
//! [`CrossingGeometry`] rejects a zero embedment, so such crossings are dropped at
//! construction and counted ([`FiberBridging::skipped_zero_embedment`]).
//!
//! # Fiber materials
//! Every crossing carries a material index into [`FiberBridging::laws`]. [`FiberBridging::new`]
//! builds one fiber type; [`FiberBridging::with_materials`] takes several types and the
//! material of every fiber (e.g. a hybrid steel + polymer mix).
//!
//! # Energies (per crossing, N mm)
//! * work W: the work of the transmitted force χ P_f n'_f on the facet's displacement jump
//!   ℓ ε, accumulated at every commit by the trapezoidal rule (`step_work`). The jump, not the
//!   crack opening w: the fiber traction is applied to the facet's nodes, so it also works on
//!   the matrix's elastic part ℓ E⁻¹ σ of the jump (the parallel coupling of §4.4);
//! * stored (elastic) energy E: χ Σ_sides P v / 2 on the side's secant
//!   ([`SideLaw::stored_energy`]) for an intact crossing, 0 for a broken or pulled-out one;
//! * dissipated energy D = W − E: the slip work of both sides plus everything the slip work
//!   does not see — snubbing, spalling, the snap at full debonding, the work on the matrix's
//!   elastic jump — so that the model's energy balance closes.
//!
//! Measured on the 1 % fiber test beam (`data/scenarios/quasi_static_test_beam_sf.ron`,
//! CMOD 0.2 mm): the balance error of the run is within 0.08 %; with D the sides' slip work
//! alone (the former bookkeeping) it was 2.2 %.

use std::ops::Range;

use ldpmf_constitutive::fiber::{
    CrossingGeometry, CrossingRegime, CrossingState, CrossingStatus, FiberError, FiberLaw, SideLaw,
    update_crossing,
};
use ldpmf_constitutive::frame::FacetVector;
use ldpmf_constitutive::matrix::{EPS_N_ZERO, FacetState, FacetStress, MatrixParams};
use ldpmf_geometry::crossing::FiberCrossing;
use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;

use crate::kinematics::{FacetFrame, FacetNodalLoads, nodal_loads};

use super::facets::FacetArrays;
use super::stiffness::FacetModuli;
use super::{Model, ModelError};

/// Crossings per rayon task of the crossing pass (an update costs 0.03–3 µs).
const CROSSING_CHUNK: usize = 256;
/// Facets with crossings per rayon task of the bridging pass.
const FIBER_FACET_CHUNK: usize = 1024;
/// Strain (w/ℓ) below which an opening component counts as zero for the secant rule.
pub const SECANT_ZERO_STRAIN: f64 = 1e-12;
/// Relative round-off bound of the crack opening: an opening |w| <= `OPENING_ROUNDOFF` ℓ |ε|
/// (ε the facet's total strain vector) is taken as exactly zero (module doc, "Opening").
pub const OPENING_ROUNDOFF: f64 = 1e-8;

/// Errors building a [`FiberBridging`] from the geometry crate's crossings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FiberBridgingError {
    /// A crossing names a facet that the model does not have.
    #[error(
        "fiber crossing {crossing} (fiber {fiber}) refers to facet {facet} but there are \
         {facets} facets: compute the crossings on the same tessellation as the model \
         (ldpmf_geometry::crossing::find_crossings(&mesostructure.facets, ..))"
    )]
    FacetIndex {
        /// Index of the crossing in the input slice.
        crossing: usize,
        /// Fiber of the crossing.
        fiber: usize,
        /// Offending facet index.
        facet: usize,
        /// Number of facets (frames) given.
        facets: usize,
    },
    /// The crossing geometry is not admissible for the fiber law.
    #[error(
        "fiber crossing {crossing} (facet {facet}, fiber {fiber}): {source} (fix: the \
         direction must be a finite unit vector with n_f . n > 0 and both embedded lengths \
         positive; see ldpmf_geometry::crossing::FiberCrossing)"
    )]
    Geometry {
        /// Index of the crossing in the input slice.
        crossing: usize,
        /// Facet of the crossing.
        facet: usize,
        /// Fiber of the crossing.
        fiber: usize,
        /// What the fiber law rejected (boxed: keeps the error small).
        source: Box<FiberError>,
    },
    /// No fiber material was given.
    #[error("fiber bridging: no fiber material given; pass at least one FiberLaw")]
    NoMaterial,
    /// More fiber materials than the per-crossing index can address.
    #[error("fiber bridging: {count} fiber materials given, at most 65536 are supported")]
    TooManyMaterials {
        /// Number of materials given.
        count: usize,
    },
    /// The fiber → material table does not cover a fiber of the crossings.
    #[error(
        "fiber bridging: crossing {crossing} is on fiber {fiber} but the fiber material table \
         has {entries} entries: give one material index per fiber (fiber_material[fiber])"
    )]
    MaterialTable {
        /// Index of the crossing in the input slice.
        crossing: usize,
        /// Fiber without a material entry.
        fiber: usize,
        /// Entries in the table.
        entries: usize,
    },
    /// A fiber's material index is out of range.
    #[error(
        "fiber bridging: fiber {fiber} has material {material} but only {materials} fiber \
         materials were given: material indices are zero-based into the laws"
    )]
    MaterialIndex {
        /// Fiber.
        fiber: usize,
        /// Offending material index.
        material: usize,
        /// Number of materials given.
        materials: usize,
    },
}

/// The response of one crossing to the facet's opening in one sweep (formulation.md §4.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossingResponse {
    /// Bridging force P_f n'_f on the facet, facet frame (N).
    pub force_n: FacetVector,
    /// Crack opening w of the facet the crossing was updated with, facet frame (mm)
    /// (formulation.md §3 item 4).
    pub opening_mm: FacetVector,
    /// Total normal strain ε_N of the facet (–).
    pub normal_strain: f64,
    /// Slip v_s of the short side (mm).
    pub slip_short_mm: f64,
    /// Slip v_l of the long side (mm).
    pub slip_long_mm: f64,
    /// Bridging force magnitude P_f = exp(k_sn φ') P (N), Eq. 20.
    pub bridging_force_n: f64,
    /// Branch of the crossing law.
    pub regime: CrossingRegime,
    /// Activation factor χ(ε_N) the force was scaled by (module doc, "Activation window").
    pub activation: f64,
    /// Displacement jump ℓ ε of the facet, facet frame (mm): what the transmitted force works
    /// on (module doc, "Energies").
    pub jump_mm: FacetVector,
}

impl CrossingResponse {
    /// The response of a virgin crossing before any sweep: no opening, no force.
    pub const VIRGIN: Self = Self {
        force_n: FacetVector::ZERO,
        opening_mm: FacetVector::ZERO,
        normal_strain: 0.0,
        slip_short_mm: 0.0,
        slip_long_mm: 0.0,
        bridging_force_n: 0.0,
        regime: CrossingRegime::Inactive,
        activation: 0.0,
        jump_mm: FacetVector::ZERO,
    };

    /// True when the fiber bridges the crack: intact, ε_N >= 0 and w ≠ 0 (regime neither
    /// `Inactive` nor `Ruptured` nor `PulledOut`, formulation.md §4.4 "Activation"). An
    /// active fiber carries P_f >= 0 (0 only on the secant at zero slip).
    #[inline]
    pub fn is_active(&self) -> bool {
        !matches!(
            self.regime,
            CrossingRegime::Inactive | CrossingRegime::Ruptured | CrossingRegime::PulledOut
        )
    }
}

/// The fibers of a model (module doc): crossings grouped by facet (CSR), their geometry in the
/// facet frame, fiber material, fiber index, crossing point and committed/trial history.
#[derive(Debug, Clone)]
pub struct FiberBridging {
    /// Fiber materials (formulation.md §4.3; [`FiberLaw::new`]).
    laws: Vec<FiberLaw>,
    /// Facet → crossings: the crossings of facet f are `facet_offsets[f]..facet_offsets[f+1]`;
    /// length n_facets + 1.
    facet_offsets: Vec<usize>,
    /// Facets with at least one crossing, ascending.
    fiber_facets: Vec<usize>,
    /// Facet of every crossing (ascending).
    facet: Vec<usize>,
    /// Fiber of every crossing (ascending within a facet).
    fiber: Vec<usize>,
    /// Material index of every crossing into `laws`.
    material: Vec<u16>,
    /// Direction n_f (facet frame) and embedded lengths of every crossing.
    geometry: Vec<CrossingGeometry>,
    /// Intersection point of the fiber with the facet plane, mm.
    point: Vec<Point3<f64>>,
    /// History at the end of the last committed step.
    committed: Vec<CrossingState>,
    /// History computed by the last trial sweep.
    trial: Vec<CrossingState>,
    /// Response of the committed step.
    committed_response: Vec<CrossingResponse>,
    /// Response of the last trial sweep.
    trial_response: Vec<CrossingResponse>,
    /// Work of the transmitted force on the opening up to the committed step, N mm
    /// (module doc, "Energies").
    work_nmm: Vec<f64>,
    /// Loads of the bridging traction of every facet with crossings at the last trial, one
    /// per `fiber_facets` entry.
    loads: Vec<FacetNodalLoads>,
    /// Crossings dropped because L_s = 0 (module doc).
    skipped_zero_embedment: usize,
}

impl FiberBridging {
    /// One fiber type `law` for all crossings (formulation.md §4.2–4.4). `crossings` as the
    /// geometry crate gives them (any order; sorted here by facet, then fiber), `frames` the
    /// model's facet frames (one per facet, [`Model::facet_frames`]), used to express the
    /// fiber directions in the facet frame.
    pub fn new(
        crossings: &[FiberCrossing],
        frames: &[FacetFrame],
        law: FiberLaw,
    ) -> Result<Self, FiberBridgingError> {
        Self::build(crossings, frames, vec![law], |_, _| Ok(0))
    }

    /// Several fiber types: `laws[k]` is material k, `fiber_material[fiber]` the material of
    /// each fiber (one entry per fiber index that occurs in `crossings`).
    pub fn with_materials(
        crossings: &[FiberCrossing],
        frames: &[FacetFrame],
        laws: Vec<FiberLaw>,
        fiber_material: &[usize],
    ) -> Result<Self, FiberBridgingError> {
        let n_laws = laws.len();
        Self::build(crossings, frames, laws, |c, fib| {
            let &m = fiber_material
                .get(fib)
                .ok_or(FiberBridgingError::MaterialTable {
                    crossing: c,
                    fiber: fib,
                    entries: fiber_material.len(),
                })?;
            if m >= n_laws {
                return Err(FiberBridgingError::MaterialIndex {
                    fiber: fib,
                    material: m,
                    materials: n_laws,
                });
            }
            Ok(m as u16)
        })
    }

    fn build(
        crossings: &[FiberCrossing],
        frames: &[FacetFrame],
        laws: Vec<FiberLaw>,
        material_of: impl Fn(usize, usize) -> Result<u16, FiberBridgingError>,
    ) -> Result<Self, FiberBridgingError> {
        if laws.is_empty() {
            return Err(FiberBridgingError::NoMaterial);
        }
        if laws.len() > usize::from(u16::MAX) + 1 {
            return Err(FiberBridgingError::TooManyMaterials { count: laws.len() });
        }
        let n_facets = frames.len();
        // Validate and convert, keeping the input index for the errors and the sort.
        let mut kept: Vec<(usize, usize, usize, u16, CrossingGeometry)> =
            Vec::with_capacity(crossings.len());
        let mut skipped = 0;
        for (c, x) in crossings.iter().enumerate() {
            if x.facet >= n_facets {
                return Err(FiberBridgingError::FacetIndex {
                    crossing: c,
                    fiber: x.fiber,
                    facet: x.facet,
                    facets: n_facets,
                });
            }
            let material = material_of(c, x.fiber)?;
            if x.l_short == 0.0 && x.l_long > 0.0 {
                skipped += 1;
                continue;
            }
            let fr = &frames[x.facet];
            let (n, m, l) = fr.project(&x.direction);
            let mut d = FacetVector::new(n, m, l);
            let norm = d.norm();
            // Remove the rounding of the projection (|d| = 1 within 1e-15 for an orthonormal
            // frame); a non-unit input direction is still rejected below.
            if norm.is_finite() && (norm - 1.0).abs() <= 1e-12 {
                d = d * (1.0 / norm);
            }
            let g = CrossingGeometry::new(d, x.l_short, x.l_long).map_err(|source| {
                FiberBridgingError::Geometry {
                    crossing: c,
                    facet: x.facet,
                    fiber: x.fiber,
                    source: Box::new(source),
                }
            })?;
            kept.push((x.facet, x.fiber, c, material, g));
        }
        kept.sort_by_key(|k| (k.0, k.1, k.2));
        let n = kept.len();
        let mut facet_offsets = vec![0usize; n_facets + 1];
        for k in &kept {
            facet_offsets[k.0 + 1] += 1;
        }
        for f in 0..n_facets {
            facet_offsets[f + 1] += facet_offsets[f];
        }
        let fiber_facets: Vec<usize> = (0..n_facets)
            .filter(|&f| facet_offsets[f + 1] > facet_offsets[f])
            .collect();
        let point = kept
            .iter()
            .map(|k| crossings[k.2].point)
            .collect::<Vec<_>>();
        Ok(Self {
            laws,
            loads: vec![FacetNodalLoads::default(); fiber_facets.len()],
            facet_offsets,
            fiber_facets,
            facet: kept.iter().map(|k| k.0).collect(),
            fiber: kept.iter().map(|k| k.1).collect(),
            material: kept.iter().map(|k| k.3).collect(),
            geometry: kept.iter().map(|k| k.4).collect(),
            point,
            committed: vec![CrossingState::default(); n],
            trial: vec![CrossingState::default(); n],
            committed_response: vec![CrossingResponse::VIRGIN; n],
            trial_response: vec![CrossingResponse::VIRGIN; n],
            work_nmm: vec![0.0; n],
            skipped_zero_embedment: skipped,
        })
    }

    /// Number of crossings kept.
    #[inline]
    pub fn len(&self) -> usize {
        self.facet.len()
    }

    /// True when no crossing was kept.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.facet.is_empty()
    }

    /// Number of facets the CSR was built for.
    #[inline]
    pub fn n_facets(&self) -> usize {
        self.facet_offsets.len() - 1
    }

    /// Crossings dropped at construction because their short embedded length is 0
    /// (a fiber ending exactly on the facet plane; module doc).
    pub fn skipped_zero_embedment(&self) -> usize {
        self.skipped_zero_embedment
    }

    /// The fiber materials; crossing c uses `laws()[materials()[c]]`.
    pub fn laws(&self) -> &[FiberLaw] {
        &self.laws
    }

    /// Material index of every crossing into [`FiberBridging::laws`].
    pub fn materials(&self) -> &[u16] {
        &self.material
    }

    /// Range of the crossings of facet `f` (empty for a facet without crossings or out of
    /// range).
    #[inline]
    pub fn crossings_of_facet(&self, f: usize) -> Range<usize> {
        match (self.facet_offsets.get(f), self.facet_offsets.get(f + 1)) {
            (Some(&a), Some(&b)) => a..b,
            _ => 0..0,
        }
    }

    /// CSR offsets facet → crossings (length n_facets + 1).
    pub fn facet_offsets(&self) -> &[usize] {
        &self.facet_offsets
    }

    /// Facets that have at least one crossing, ascending.
    pub fn facets_with_crossings(&self) -> &[usize] {
        &self.fiber_facets
    }

    /// Facet of every crossing (ascending).
    pub fn facets(&self) -> &[usize] {
        &self.facet
    }

    /// Fiber of every crossing (index into the geometry crate's fiber list).
    pub fn fibers(&self) -> &[usize] {
        &self.fiber
    }

    /// Crossing point of every crossing (fiber ∩ facet plane), mm.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.point
    }

    /// Geometry of every crossing: n_f in the facet frame, L_s, L_l (mm).
    pub fn geometries(&self) -> &[CrossingGeometry] {
        &self.geometry
    }

    /// Committed history of every crossing.
    pub fn committed_states(&self) -> &[CrossingState] {
        &self.committed
    }

    /// Trial history of every crossing (from the last trial sweep; equal to the committed one
    /// after a commit).
    pub fn trial_states(&self) -> &[CrossingState] {
        &self.trial
    }

    /// Response of every crossing in the committed step: bridging force (N, facet frame),
    /// opening (mm), slips, regime; see [`CrossingResponse::is_active`].
    pub fn committed_responses(&self) -> &[CrossingResponse] {
        &self.committed_response
    }

    /// Response of every crossing in the last trial sweep.
    pub fn trial_responses(&self) -> &[CrossingResponse] {
        &self.trial_response
    }

    /// Sum of the committed bridging forces Σ P_f n'_f of facet `f`'s crossings, facet
    /// frame (N); zero for a facet without crossings.
    pub fn committed_facet_force(&self, f: usize) -> FacetVector {
        let mut s = FacetVector::ZERO;
        for r in &self.committed_response[self.crossings_of_facet(f)] {
            s += r.force_n;
        }
        s
    }

    /// Energy dissipated so far by the committed crossings of facet `f` (N mm; zero for a facet
    /// without crossings): the parallel fiber part of the LDPM-F facet's dissipation.
    pub fn committed_facet_dissipation(&self, f: usize) -> f64 {
        self.crossings_of_facet(f)
            .map(|c| self.committed_energies(c).1)
            .sum()
    }

    /// Number of crossings whose committed response is active.
    pub fn active_count(&self) -> usize {
        self.committed_response
            .iter()
            .filter(|r| r.is_active())
            .count()
    }

    /// Stored and dissipated energy of crossing `c` (N mm) for a state and response (module
    /// doc, "Energies").
    /// Work of the transmitted force on the facet's displacement jump from the committed to
    /// the trial response of crossing `c` (trapezoidal rule, N mm).
    fn step_work(&self, c: usize) -> f64 {
        let (a, b) = (&self.committed_response[c], &self.trial_response[c]);
        let f = (a.force_n + b.force_n) * 0.5;
        let dw = b.jump_mm - a.jump_mm;
        f.n * dw.n + f.m * dw.m + f.l * dw.l
    }

    /// (stored, dissipated) energy of crossing `c` in `state` with response `resp` after the
    /// work `work` (module doc, "Energies"), N mm.
    fn energies(
        &self,
        c: usize,
        state: &CrossingState,
        resp: &CrossingResponse,
        work: f64,
    ) -> (f64, f64) {
        let stored = match state.status {
            CrossingStatus::Intact => {
                let law = &self.laws[usize::from(self.material[c])];
                let g = &self.geometry[c];
                let s = SideLaw::new(law, g.l_short_mm());
                let l = SideLaw::new(law, g.l_long_mm());
                resp.activation
                    * (s.stored_energy(&state.short, resp.slip_short_mm)
                        + l.stored_energy(&state.long, resp.slip_long_mm))
            }
            CrossingStatus::Ruptured | CrossingStatus::PulledOut => 0.0,
        };
        (stored, work - stored)
    }

    /// (stored, dissipated) energy of committed crossing `c`, N mm.
    fn committed_energies(&self, c: usize) -> (f64, f64) {
        self.energies(
            c,
            &self.committed[c],
            &self.committed_response[c],
            self.work_nmm[c],
        )
    }

    /// Stored (elastic) energy of the committed crossings, N mm (sequential sum).
    pub fn elastic_energy(&self) -> f64 {
        (0..self.len()).map(|c| self.committed_energies(c).0).sum()
    }

    /// Dissipated energy of the committed crossings, N mm (sequential sum).
    pub fn dissipated_energy(&self) -> f64 {
        (0..self.len()).map(|c| self.committed_energies(c).1).sum()
    }

    /// Energy dissipated by the fibers from the committed to the trial states, N mm
    /// (sequential sum): the step's work minus the change of the stored energy.
    pub fn trial_dissipation(&self) -> f64 {
        (0..self.len())
            .map(|c| {
                let w = self.work_nmm[c];
                self.energies(
                    c,
                    &self.trial[c],
                    &self.trial_response[c],
                    w + self.step_work(c),
                )
                .1 - self
                    .energies(c, &self.committed[c], &self.committed_response[c], w)
                    .1
            })
            .sum()
    }

    /// Committed ← trial (states and responses), and trial ← committed again so that a
    /// commit without a new trial is harmless.
    pub(crate) fn commit(&mut self) {
        for c in 0..self.len() {
            self.work_nmm[c] += self.step_work(c);
        }
        std::mem::swap(&mut self.committed, &mut self.trial);
        std::mem::swap(&mut self.committed_response, &mut self.trial_response);
        self.trial.copy_from_slice(&self.committed);
        self.trial_response
            .copy_from_slice(&self.committed_response);
    }

    /// Every crossing back to the virgin state.
    pub(crate) fn reset(&mut self) {
        self.committed.fill(CrossingState::default());
        self.trial.fill(CrossingState::default());
        self.committed_response.fill(CrossingResponse::VIRGIN);
        self.trial_response.fill(CrossingResponse::VIRGIN);
        self.work_nmm.fill(0.0);
    }

    /// The stiffness of the bridging force of facet `f` at the last trial sweep, facet frame:
    /// (G, a) with G = Σ_c ∂(χ P_f n'_f)/∂w (N/mm; rows F_N, F_M, F_L, columns w_N, w_M, w_L) and
    /// a = Σ_c ∂(χ P_f n'_f)/∂ε_N = χ'(ε_N) Σ_c P_f n'_f (N), χ the activation factor (module
    /// doc, "Activation window"). ∂P_f n'_f/∂w by one-sided finite differences of the crossing
    /// law (formulation.md §4.4) from each crossing's committed state, the normal strain at its
    /// trial value; step 1e-7 (|w| + 1e-3 mm), far above the law's solve tolerance (1e-15 of the
    /// length scale). Inactive crossings (w = 0 or ε_N <= 0) contribute nothing, nor does a
    /// crossing whose perturbed update fails. Zero for a facet without crossings.
    pub fn trial_stiffness(&self, params: &MatrixParams, f: usize) -> (Matrix3<f64>, FacetVector) {
        let mut g = Matrix3::zeros();
        let mut a = FacetVector::ZERO;
        if f + 1 >= self.facet_offsets.len() {
            return (g, a);
        }
        for c in self.facet_offsets[f]..self.facet_offsets[f + 1] {
            let r = &self.trial_response[c];
            let w = r.opening_mm;
            let (chi, dchi) = activation(params, r.normal_strain);
            if w == FacetVector::ZERO || chi == 0.0 {
                continue;
            }
            let raw = r.force_n * (1.0 / chi);
            let law = &self.laws[usize::from(self.material[c])];
            let h = 1e-7 * (w.norm() + 1e-3);
            let mut col = Matrix3::zeros();
            let mut ok = true;
            for k in 0..3 {
                let mut wk = w;
                match k {
                    0 => wk.n += h,
                    1 => wk.m += h,
                    _ => wk.l += h,
                }
                match update_crossing(
                    law,
                    &self.geometry[c],
                    wk,
                    r.normal_strain,
                    &self.committed[c],
                ) {
                    Ok(u) => {
                        let d = (u.force - raw) * (chi / h);
                        col[(0, k)] = d.n;
                        col[(1, k)] = d.m;
                        col[(2, k)] = d.l;
                    }
                    Err(_) => ok = false,
                }
            }
            if ok && col.iter().all(|v| v.is_finite()) {
                g += col;
                a += raw * dchi;
            }
        }
        (g, a)
    }

    /// The loads of the bridging traction (Σ_c P_f n'_f) / A on the two nodes of every facet
    /// with crossings, at the last trial sweep, ascending by facet: (facet, loads).
    pub fn bridging_loads(&self) -> impl Iterator<Item = (&usize, &FacetNodalLoads)> {
        self.fiber_facets.iter().zip(&self.loads)
    }

    /// The fiber part of a trial sweep (module doc): crossings from committed into trial
    /// states for the facets' trial matrix states `matrix_trial`, then the loads of the
    /// bridging traction of every facet with crossings ([`FiberBridging::bridging_loads`]).
    /// Allocation-free; same bits for any thread count.
    pub(crate) fn trial_sweep(
        &mut self,
        params: &MatrixParams,
        facets: &FacetArrays,
        matrix_trial: &[FacetState],
    ) -> Result<(), ModelError> {
        let laws = &self.laws;
        let material = &self.material;
        let geometry = &self.geometry;
        let facet = &self.facet;
        let committed = &self.committed;
        let committed_response = &self.committed_response;
        // 1. Crossings, parallel over crossings.
        let failure = (
            self.trial.par_iter_mut(),
            self.trial_response.par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(CROSSING_CHUNK)
            .enumerate()
            .filter_map(|(c, (state, resp))| {
                let f = facet[c];
                let ms = &matrix_trial[f];
                let w = crack_opening(params, facets, ms, f);
                let eps_n = ms.strain.n;
                let law = &laws[usize::from(material[c])];
                // A zero increment (the committed opening and normal strain, bit for bit) is
                // the committed state itself: a trial at the committed displacement then
                // leaves every crossing exactly as committed (the law's iterative solve would
                // reproduce it only to round-off).
                let cr = &committed_response[c];
                if w == cr.opening_mm && eps_n == cr.normal_strain {
                    *state = committed[c];
                    *resp = *cr;
                    return None;
                }
                match update_crossing(law, &geometry[c], w, eps_n, &committed[c]) {
                    Ok(u) => {
                        let (chi, _) = activation(params, eps_n);
                        *state = u.state;
                        *resp = CrossingResponse {
                            force_n: u.force * chi,
                            opening_mm: w,
                            normal_strain: eps_n,
                            slip_short_mm: u.slip_short_mm,
                            slip_long_mm: u.slip_long_mm,
                            bridging_force_n: u.bridging_force_n * chi,
                            regime: u.regime,
                            activation: chi,
                            jump_mm: FacetVector::new(ms.strain.n, ms.strain.m, ms.strain.l)
                                * facets.constants[f].length(),
                        };
                        None
                    }
                    Err(e) => {
                        *state = committed[c];
                        Some((c, e))
                    }
                }
            })
            .min_by_key(|(c, _)| *c);
        if let Some((c, source)) = failure {
            return Err(ModelError::FiberLaw {
                facet: self.facet[c],
                crossing: c,
                fiber: self.fiber[c],
                source: Box::new(source),
            });
        }
        // 2. Facets with crossings: loads of the bridging traction (parallel, compact buffer).
        let offsets = &self.facet_offsets;
        let responses = &self.trial_response;
        (self.fiber_facets.par_iter(), self.loads.par_iter_mut())
            .into_par_iter()
            .with_min_len(FIBER_FACET_CHUNK)
            .for_each(|(&f, out)| {
                let mut sum = FacetVector::ZERO;
                for r in &responses[offsets[f]..offsets[f + 1]] {
                    sum += r.force_n;
                }
                // (Σ P_f n'_f) / A, the bridging part of bridging::facet_traction (A > 0
                // checked by Model::attach_fibers).
                let t = sum * (1.0 / facets.geometry[f].area);
                *out = nodal_loads(&facets.geometry[f], &FacetStress::new(t.n, t.m, t.l));
            });
        Ok(())
    }
}

/// The activation factor χ(ε_N) and its derivative dχ/dε_N (module doc, "Activation
/// window") for the matrix parameters `params`: 0 for ε_N <= 0, 1 for ε_N >= σ_t/E0, the smooth
/// step between. In elastic mode (σ_t = ∞) the paper's step: χ = 1 for ε_N > 0.
#[inline]
pub fn activation(params: &MatrixParams, normal_strain: f64) -> (f64, f64) {
    let window = params.sigma_t / params.e0;
    if normal_strain <= 0.0 {
        return (0.0, 0.0);
    }
    if !window.is_finite() || normal_strain >= window {
        return (1.0, 0.0);
    }
    let t = normal_strain / window;
    (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t) / window)
}

/// The crack opening of facet `f` the fibers see (mm, facet frame): formulation.md §3 item 4
/// from the trial matrix state `ms`, set to zero at round-off level (module doc, "Opening").
#[inline]
fn crack_opening(
    params: &MatrixParams,
    facets: &FacetArrays,
    ms: &FacetState,
    f: usize,
) -> FacetVector {
    let c = &facets.constants[f];
    let e = &ms.strain;
    if e.n <= EPS_N_ZERO {
        // Closed for the matrix law (compression branch): no crack for the fibers either.
        return FacetVector::ZERO;
    }
    let w = ms.crack_opening(params, c);
    let jump = c.length() * (e.n * e.n + e.m * e.m + e.l * e.l).sqrt();
    if w.norm() <= OPENING_ROUNDOFF * jump {
        FacetVector::ZERO
    } else {
        w
    }
}

impl Model {
    /// The frame (n, m, l) of every facet, as [`FiberBridging::new`] needs it.
    pub fn facet_frames(&self) -> Vec<FacetFrame> {
        self.facets.geometry.iter().map(|g| g.frame).collect()
    }

    /// Builds the fibers of this model from the geometry crate's crossings (computed on the
    /// same tessellation) with one fiber type `law`, and attaches them
    /// ([`FiberBridging::new`] then [`Model::attach_fibers`]).
    pub fn attach_fiber_crossings(
        &mut self,
        crossings: &[FiberCrossing],
        law: FiberLaw,
    ) -> Result<(), ModelError> {
        let fibers = FiberBridging::new(crossings, &self.facet_frames(), law)?;
        self.attach_fibers(fibers)
    }

    /// The attached fibers, if any.
    pub fn fibers(&self) -> Option<&FiberBridging> {
        self.fibers.as_ref()
    }

    /// Bridging force of crossing `c` in global axes, N (committed response), or None when
    /// there are no fibers or no such crossing.
    pub fn crossing_force_global(&self, c: usize) -> Option<Vector3<f64>> {
        let fb = self.fibers.as_ref()?;
        let r = fb.committed_response.get(c)?;
        let fr = &self.facets.geometry[fb.facet[c]].frame;
        Some(fr.combine(r.force_n.n, r.force_n.m, r.force_n.l))
    }

    /// Adds the bounded secant stiffness of the fibers to the facet moduli `moduli` (one
    /// entry per facet, MPa, as [`Model::secant_moduli`] returns them; entries beyond the
    /// model's facets are ignored), from the TRIAL crossing responses (equal to the committed
    /// ones after a commit).
    ///
    /// For a facet with crossings, F = Σ P_f n'_f (N, facet frame), w its crack opening (mm),
    /// A, ℓ its area and length: E_N += (F_N / A) / (w_N / ℓ), E_T += (F_T / A) / (w_T / ℓ)
    /// with F_T = |(F_M, F_L)|, w_T = |(w_M, w_L)| (the secant of the bridging traction
    /// against the opening strain, formulation.md §4.4 parallel coupling). Each addition is
    /// clamped to [0, cap] with the cap the matrix's elastic modulus of that component
    /// (E0 normal, α E0 tangential): fibers at most double the elastic facet stiffness. At
    /// zero opening (w/ℓ < [`SECANT_ZERO_STRAIN`]) the addition is the cap when the force
    /// component is positive (a rigidly bonded fresh fiber) and 0 otherwise (inactive
    /// fibers carry nothing).
    pub fn add_fiber_secant_moduli(&self, moduli: &mut [FacetModuli]) {
        let Some(fb) = self.fibers.as_ref() else {
            return;
        };
        let cap_n = self.params.e0;
        let cap_t = self.params.e_t();
        for &f in &fb.fiber_facets {
            let Some(md) = moduli.get_mut(f) else {
                continue;
            };
            let g = &self.facets.geometry[f];
            let range = fb.crossings_of_facet(f);
            let mut force = FacetVector::ZERO;
            for r in &fb.trial_response[range.clone()] {
                force += r.force_n;
            }
            // All crossings of a facet see the same opening.
            let w = fb.trial_response[range.start].opening_mm;
            let sec = |traction: f64, strain: f64, cap: f64| -> f64 {
                // NaN-safe: a NaN traction adds 0, a NaN strain the cap.
                let e = if traction.is_nan() || traction <= 0.0 {
                    0.0
                } else if strain.is_nan() || strain < SECANT_ZERO_STRAIN {
                    cap
                } else {
                    traction / strain
                };
                e.clamp(0.0, cap)
            };
            md.normal += sec(force.n / g.area, w.n / g.length, cap_n);
            md.tangential += sec(
                force.tangential_norm() / g.area,
                w.tangential_norm() / g.length,
                cap_t,
            );
        }
    }
}

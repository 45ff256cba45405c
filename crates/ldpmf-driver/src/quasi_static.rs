//! Quasi-static path-following solver with indirect displacement control (issue #6).
//!
//! **Problem.** Static equilibrium of a [`StructuralSystem`] in its unknowns q with the load
//! factor λ as an extra unknown (z = P q + λ g, `ldpmf_assembly::system`):
//!
//! ```text
//! r(q, λ) = Pᵀ F(P q + λ g) = 0,      c_qᵀ q + c_λ λ = τ_n
//! ```
//!
//! where the second equation says that the control gauge (e.g. the CMOD) takes the prescribed
//! value τ_n of step n (indirect displacement control: the load follows from the crack
//! opening, so a notched beam's softening — and a snap-back in the load-point deflection — is
//! traced with monotone τ).
//!
//! **Iteration.** From the committed state the predictor extrapolates the last converged
//! increment; each correction solves the bordered system
//!
//! ```text
//! [ K      k_λ ] [Δq]   [ −r        ]
//! [ c_qᵀ   c_λ ] [Δλ] = [ τ − gauge ]
//! ```
//!
//! with K, by default ([`Linearization::Tangent`]), the algorithmic tangent of the trial state:
//! every facet's ∂t/∂ε by finite differences of the law, the crossing fibers' part included
//! ([`QuasiStaticOptions::fiber_tangent`]; `ldpmf_assembly::system::tangent`). K is never
//! assembled for the products: restarted GMRES uses the matrix-free product
//! (`StiffnessOperator::apply_tangent`), right-preconditioned by a sparse Cholesky factor
//! (faer; `preconditioner`) of the stiffness with the positive part of the tangent's diagonal,
//! refactored (symbolic analysis and ordering reused, [`QuasiStaticOptions::ordering`]) when a
//! solve needs more than [`QuasiStaticOptions::refactor_iterations`] iterations; the factor is
//! f32 by default ([`QuasiStaticOptions::preconditioner_precision`]). [`Linearization::Secant`]
//! (secant moduli σ/ε, positive definite, conjugate gradients) is kept for comparison.
//!
//! **Convergence** of a step: ‖r‖ ≤ tol · R_ref with moments scaled by a length
//! (N mm → N over the mean facet length) and R_ref = max(|R|, 0.01 R_peak, w · mean |R|) (R the
//! reaction conjugate to λ, the load in N; the mean over the converged steps, weight
//! [`QuasiStaticOptions::average_reference`], 1 by default). The time-averaged load is the
//! reference force of Abaqus/Standard's residual check (its "time-averaged flux" q̃); without it
//! the absolute tolerance shrinks with the load in a softening tail, down to a fraction of a
//! newton that the non-smooth facet law cannot meet. A step that does not converge within the
//! iteration limit is cut (halved) from the committed state; below the minimum increment the
//! solver stops with [`QuasiStaticError::NoConvergence`], the last converged state kept in the
//! system and every converged step already delivered to the caller.
//!
//! **Line search.** A correction is halved while the residual grows
//! ([`QuasiStaticOptions::line_search_steps`] times); when no factor decreases it, the best
//! factor tried is taken (the residual of the non-smooth law need not fall monotonically).
//!
//! **Gauge projection** ([`QuasiStaticOptions::hold_gauge`], default on). GMRES solves the
//! bordered system to a relative tolerance, so its gauge row is met only to that tolerance;
//! after every (line-searched) correction the trial state is put back on τ along
//! [−M⁻¹ k_λ; 1], the preconditioner's response to the load factor (the last row of the
//! bordered preconditioner is the gauge row itself, so this removes the misfit exactly, in one
//! pass over the unknowns). Every correction after the first of a step then starts on the
//! constraint, and the line search, which only compares states on it, applies to all of them.
//!
//! **Softening floor** ([`QuasiStaticOptions::softening_floor`], default 1e-2). When no
//! line-search factor decreases the residual (or GMRES fails even with a fresh factor), the facets whose tangent has a diagonal entry
//! below the floor (× the elastic moduli) take their secant moduli raised to it for the rest
//! of the attempt (× 10 at each further such failure, up to the elastic moduli), and the
//! preconditioner is refactored. Measured on the stalls of the beam campaign: the corrections
//! grew to 10–10⁴ mm on a few unknowns while the residual hardly changed, the signature of
//! nearly free particles (every facet softened: a tangent near zero or negative), and the
//! floor bounds them. Only the iteration matrix changes; the residual and the converged states
//! do not. However an attempt ends, its best iterate on the constraint is accepted (counted as
//! relaxed) if it is within the acceptance tolerance.
//!
//! **Loose particles** ([`QuasiStaticOptions::loose_stiffness`], off by default;
//! [`Rescue::LooseParticles`]). The node-by-node version of the floor: a correction that moves
//! an LDPM node by more than `loose_factor` times the larger of the step's
//! increment and `initial_increment_mm` marks that node; its unknowns get κ times their
//! elastic diagonal added to the iteration matrix (preconditioner and products; × 10 if
//! marked again, up to the elastic diagonal) for the rest of the attempt, and the correction
//! is recomputed (at most [`LOOSE_RETRIES`] times). Every other facet keeps its tangent.
//! Traced on the campaign's stalled fiber beams (docs/design/quasi-static.md, "Loose
//! particles"): the nodes thrown are surface nodes at the corners of the notch (notch face,
//! notch top and side face), whose few facets have all cracked.
//!
//! **Bridge** (experimental, off by default: [`QuasiStaticOptions::bridge_after_cuts`] = 0).
//! After that many consecutive cuts of one step, the best iterate of the failed attempt is
//! committed and relaxed at the same control value by pseudo steps that add a pseudo-viscous
//! term s (q − q_committed), s = μ diag(K_elastic), to the residual and s to the iteration
//! matrix (overdamped pseudo-dynamics), each committed, with μ halved after easy pseudo steps
//! and raised after hard or failed ones, until the static equilibrium converges. Its work is
//! [`SolverStats::bridge_work`]. Measured on the 260 × 40 × 60 mm beam's tail (CMOD 0.917 mm,
//! docs/design/quasi-static.md): it did not reach equilibrium in 44 pseudo steps (plain
//! residual 0.16–1.0), so it stays off until it is shown to pass a snap-back.
//!
//! **Rescue** ([`QuasiStaticOptions::rescues`], default: the other factor precision, the
//! tangent predictor, the softening floor, then the stagnation fallback). Which post-peak steps
//! converge depends on the iteration path (the law
//! is non-smooth; docs/design/quasi-static.md, "Measured"): the same beam passed a stall with
//! the f32 factor and not with the f64 one, or with one ordering and not another. So a step
//! that fails at the minimum increment is not the end of the run: the solver changes the
//! iteration path (next rescue of the list, on top of the earlier ones), resets the increment
//! and retries from the same committed state; after [`RESCUE_SPAN_STEPS`] converged steps
//! (beyond the crawl range: [`QuasiStaticOptions::crawl_attempts`]) the user's options return.
//! Counted in [`SolverStats::rescues`], [`SolverStats::rescued_steps`] and, by the position of
//! the rescue the step converged with, [`SolverStats::rescued_by`]; the run stops only
//! when the list is exhausted. A step that spends its
//! [`QuasiStaticOptions::step_krylov_budget`] over its cut attempts counts as failed at the
//! minimum increment too: on a large specimen a cut cascade down to the minimum increment costs
//! many minutes and, in the runs measured, a stall was passed by a rescue, not by a smaller
//! increment (docs/design/quasi-static.md, "Step budget").
//!
//! **Determinism.** All sums run in a fixed order; faer's global parallelism is sequential and
//! the triangular solves run sequentially; the numeric factorizations use the rayon pool's
//! threads, where faer splits the dense supernode updates by output blocks (each entry summed in
//! the same order), so the results have the same bits for any number of rayon threads.

use std::time::Instant;

mod dynamic_bridge;
mod preconditioner;
pub mod subtree_solve;
use preconditioner::Preconditioner;

pub use dynamic_bridge::DynamicBridgeOptions;
use ldpmf_assembly::faer;
use ldpmf_assembly::model::stiffness::FacetModuli;
use ldpmf_assembly::system::condensation::ReducedAssembly;
use ldpmf_assembly::system::operator::{StiffnessOperator, StiffnessPattern};
use ldpmf_assembly::system::{
    BlockTangent, FacetTangent, StaticCondensation, StructuralSystem, SystemError, SystemNode,
    trial_tangents_into,
};

/// Options of the quasi-static solver (lengths mm).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuasiStaticOptions {
    /// Index of the control gauge in the system's gauges.
    pub control_gauge: usize,
    /// Final value of the control gauge, mm.
    pub target_mm: f64,
    /// First increment of the control gauge, mm.
    pub initial_increment_mm: f64,
    /// Largest increment, mm.
    pub max_increment_mm: f64,
    /// Smallest increment before giving up, mm.
    pub min_increment_mm: f64,
    /// Relative residual tolerance (module doc).
    pub tolerance: f64,
    /// A step whose corrections stagnate (no 10 % decrease of the best residual in
    /// `stagnation_iterations` corrections) or run out is accepted if its best residual is below
    /// this (counted in [`SolverStats::relaxed_steps`]); otherwise it is cut. Equal to
    /// `tolerance`: never relax.
    pub acceptance_tolerance: f64,
    /// Corrections without progress that count as stagnation.
    pub stagnation_iterations: usize,
    /// Corrections per step before cutting the step.
    pub max_iterations: usize,
    /// Relative tolerance of each CG solve (‖residual‖ / ‖right-hand side‖).
    pub cg_tolerance: f64,
    /// CG iterations per solve before giving up the correction.
    pub cg_max_iterations: usize,
    /// Inexact Newton (S. C. Eisenstat, H. F. Walker, "Choosing the forcing terms in an
    /// inexact Newton method", SIAM J. Sci. Comput. 17(1), 16, 1996, choice 2 with γ = 0.9,
    /// α = 2 and their safeguard): > 0 makes the Krylov tolerance of each correction
    /// η = 0.9 (ρ_k / ρ_(k−1))², ρ the relative residual, kept in [`cg_tolerance`, this]; the
    /// first correction of a step uses this. 0 (default): every solve to `cg_tolerance`.
    ///
    /// [`cg_tolerance`]: Self::cg_tolerance
    pub krylov_forcing_max: f64,
    /// Refactor the preconditioner when a CG solve needed more iterations than this.
    pub refactor_iterations: usize,
    /// Lower bound of the secant moduli as a fraction of the elastic ones (keeps K definite).
    pub modulus_floor: f64,
    /// Largest number of steps.
    pub max_steps: usize,
    /// Increments are enlarged (× 1.5) after a step that took at most this many corrections.
    pub easy_iterations: usize,
    /// Increments are reduced (× 0.6) after a step that took at least this many corrections.
    pub hard_iterations: usize,
    /// Increments are enlarged (× 1.5) after this many converged steps in a row that neither
    /// enlarged nor reduced them (corrections between `easy_iterations` and
    /// `hard_iterations`): past a load drop the corrections per step can stay at 5–11 whatever
    /// the increment, and the increment of the cut that found the drop then never grows back
    /// (an 800 mm panel crept 0.0026 mm in 73 steps, docs/design/quasi-static.md, "Step size").
    /// 0: off.
    pub steady_steps_to_grow: usize,
    /// Near a load maximum ([`PeakZone`]; docs/design/quasi-static.md, "Step size") the
    /// increment is kept at most this fraction of the control gauge's magnitude, so that the
    /// peak and the start of the softening are resolved. With the growth rule alone the
    /// cross-code TPB reached its peak in CMOD steps of 0.005–0.015 mm, and its peak load came
    /// out 0.26 % lower than with steps of 0.004 mm; with 0.04 it is 0.02 % lower. 0 (the
    /// default): off. Not on by default, because in the one EN 14651 SF-20 run made with 0.04
    /// the tail then took another iteration path, 290 s against 118 s.
    /// `cargo xtask verify crosscode --solver quasi-static` uses 0.04.
    pub peak_increment_ratio: f64,
    /// The iteration matrix: algorithmic tangent (Newton, GMRES) or secant (CG).
    pub linearization: Linearization,
    /// GMRES restart length.
    pub gmres_restart: usize,
    /// Halvings of a correction that increases the residual.
    pub line_search_steps: usize,
    /// Newton: factorize the positive part of the tangent's diagonal instead of the secant.
    pub tangent_preconditioner: bool,
    /// Stop once gauge `.0` has reached `.1` in magnitude (mm), e.g. the load-point deflection
    /// at which the peers stop, even if the control target is not reached.
    pub stop_at: Option<(usize, f64)>,
    /// Print every correction to stderr: residual, line-search factor, Krylov iterations, Δλ,
    /// load, the largest entry of the correction and its DOF (an LDPM node with its position),
    /// the gauge misfit, the softening floor, the loose unknowns, and
    /// the crossings whose trial branch jumped from the committed one (new ruptures,
    /// pull-outs, debonding drops; the largest change of a crossing's force).
    pub trace: bool,
    /// On stagnation, give softening facets their secant moduli for the rest of the attempt.
    pub stagnation_fallback: bool,
    /// Predictor: extrapolate the last converged increment (true) or start the corrections
    /// from the committed state (false: the first correction is a tangent predictor).
    pub extrapolate_predictor: bool,
    /// Bridge a snap-back (module doc, "Bridge") after this many consecutive cuts of one step;
    /// 0: never bridge (cut down to `min_increment_mm`, then stop).
    pub bridge_after_cuts: usize,
    /// First pseudo-viscosity of a bridge, as a multiple of the elastic stiffness diagonal
    /// (> 0; 1: each pseudo step moves an elastic DOF about half-way to equilibrium).
    pub bridge_viscosity: f64,
    /// Pseudo steps of one bridge before it gives up.
    pub bridge_max_steps: usize,
    /// The dynamic bridge after a failure with no rescue left (module doc of
    /// `quasi_static::dynamic_bridge`; on by default, `max_bridges: 0` turns it off).
    pub dynamic_bridge: DynamicBridgeOptions,
    /// Arithmetic of the preconditioner's Cholesky factor: `F32` (default: half the memory
    /// traffic of the triangular solves, measured 34 % less wall time on the EN 14651 beam; a
    /// factor that fails in f32 is made in f64) or `F64`. The Krylov iteration, the products
    /// and every residual stay f64, so the converged states meet the same tolerance.
    pub preconditioner_precision: Precision,
    /// Run the preconditioner's triangular solves by independent subtrees of the factor's
    /// elimination tree on the rayon pool (default true; `subtree_solve`: the same bits with
    /// any thread count). `false`: faer's sequential solve (a different round-off).
    pub subtree_solves: bool,
    /// Weight of the time-averaged load in the residual reference (module doc,
    /// "Convergence"): R_ref = max(|R|, 0.01 R_peak, this × mean |R| of the converged steps);
    /// 0: the current load only.
    pub average_reference: f64,
    /// Fill-reducing ordering of the preconditioner's factor (default `Auto`: the smaller of
    /// nested dissection and AMD).
    pub ordering: Ordering,
    /// Control values (mm) that steps land on exactly (e.g. the CMODs of requested outputs):
    /// a step that would pass one is shortened to end on it; the increment is not changed.
    pub landings_mm: Vec<f64>,
    /// Newton: include the fibers' opening stiffness in the facet tangents (default true;
    /// `ldpmf_assembly::system::tangent`, "Fibers"). `false` leaves the fibers out of the
    /// iteration matrix (they stay in every residual): slower convergence once fibers carry
    /// the load; kept for comparison.
    pub fiber_tangent: bool,
    /// Eliminate the unknowns that only the elastic FE end zones load, exactly, before the
    /// iteration (static condensation, `ldpmf_assembly::system::condensation`; default true).
    /// The iteration then runs on the LDPM unknowns and the FE interface only; the converged
    /// states are the same to the tolerance. `false`: iterate on every unknown.
    pub condense_end_zones: bool,
    /// Newton: assemble the LDPM part of the tangent in 6×6 node blocks once per correction
    /// for the Krylov products (`ldpmf_assembly::system::block_tangent`; default true) instead
    /// of a pass over the facets per product. The same products to round-off.
    pub block_tangent: bool,
    /// A *crawl*: this many step attempts (converged or cut) in a row with increments of at
    /// most [`CRAWL_INCREMENT_FACTOR`] × `min_increment_mm`, not interrupted by a converged
    /// step with a larger one (the iteration creeps through a non-smooth point, steps
    /// accepted between cuts, the control hardly moving). Handled at the next converged step as
    /// a failure at the minimum increment: the next rescue, else the run stops with
    /// [`QuasiStaticError::Crawl`], the last converged state kept. 0: creep on.
    pub crawl_attempts: usize,
    /// Krylov iterations (the bulk of the work: each is a tangent product and a
    /// preconditioner solve) one step may spend over all its attempts (the first and its cuts)
    /// before it counts as failed at the minimum increment: the next rescue starts (with a
    /// budget of its own), else the run stops with [`QuasiStaticError::StepBudget`], the last
    /// converged state kept. A count, not a time: the same run stops at the same place on any
    /// machine. 0: no budget (cut down to `min_increment_mm`).
    pub step_krylov_budget: usize,
    /// What to change, in this order, when a step fails at the minimum increment, before the
    /// run stops (module doc, "Rescue"): each rescue retries the step from the committed state
    /// on another iteration path and holds for [`RESCUE_SPAN_STEPS`] converged steps beyond the
    /// crawl range ([`CRAWL_INCREMENT_FACTOR`] × `min_increment_mm`). Empty:
    /// stop at the first such failure.
    pub rescues: Vec<Rescue>,
    /// Hold the control gauge exactly after every correction (default false: on in
    /// [`Rescue::SofteningFloor`]; module doc,
    /// "Gauge projection"): the inexact Krylov solve leaves the gauge row of the bordered
    /// system off by up to its tolerance, so the gauge is put back on τ along the
    /// preconditioner's load direction [−M⁻¹ k_λ; 1] (no extra solve). Every correction after
    /// the first of a step then starts on the constraint and is line-searched. `false`: the
    /// former path (the gauge is reached within the corrections; until it is held to 1e-9 the
    /// full correction is taken without a line search).
    pub hold_gauge: bool,
    /// However an attempt ends (stagnation, a Krylov failure, the corrections used up),
    /// accept its best iterate on the constraint, the predictor included, if it is within
    /// `acceptance_tolerance` (counted as relaxed). Default false (on in
    /// [`Rescue::SofteningFloor`]): only a stagnated attempt's last iterate is accepted.
    pub accept_best_iterate: bool,
    /// Floor of the iteration matrix on softened facets after a failed line search (module
    /// doc, "Softening floor"): when no line-search factor decreases the residual, every
    /// facet whose tangent has a diagonal entry below this fraction of the elastic modulus
    /// takes, for the rest of the attempt, its secant moduli raised to at least this fraction
    /// (× 10 at each further failure, up to the elastic moduli). Softened facets have a
    /// negative or vanishing tangent; a particle whose facets have all softened is then
    /// nearly free and the corrections grow without bound. The residual is unchanged, so the
    /// converged state is too. 0 (default): never; [`Rescue::SofteningFloor`] sets
    /// [`DEFAULT_SOFTENING_FLOOR`].
    pub softening_floor: f64,
    /// Stiffness of loose particles, a fraction κ of the elastic stiffness diagonal (module
    /// doc, "Loose particles"). When a correction moves an LDPM node by more than
    /// [`Self::loose_factor`] times the larger of the step's control increment and
    /// `initial_increment_mm` (a particle or surface node whose facets have all softened:
    /// nearly free, so that the Newton correction throws it by millimetres), the node's
    /// unknowns get κ times their elastic diagonal added to the iteration matrix (in the
    /// preconditioner and in the products alike; × 10 at each further such correction, up to
    /// the elastic diagonal) for the rest of the attempt, and the correction is recomputed.
    /// The residual is unchanged, so the converged state is too; those nodes converge as in
    /// a modified Newton method. 0 (default): never; [`Rescue::LooseParticles`] sets
    /// [`DEFAULT_LOOSE_STIFFNESS`].
    pub loose_stiffness: f64,
    /// The distance that marks a node loose ([`Self::loose_stiffness`]), as a multiple of the
    /// larger of the step's control increment and `initial_increment_mm` (> 0; default
    /// [`DEFAULT_LOOSE_FACTOR`]).
    pub loose_factor: f64,
}

/// Increments up to this multiple of `min_increment_mm` count toward a crawl
/// ([`QuasiStaticOptions::crawl_attempts`]).
pub const CRAWL_INCREMENT_FACTOR: f64 = 10.0;

/// Default [`QuasiStaticOptions::step_krylov_budget`]: 10–30 times what a converged step
/// spends on average in the measured runs (74 on the cross-code TPB, 88 on the EN 14651 SF-20
/// beam, 167 on the 600 mm round panel); a stall on that panel spent about 4 600 per try of its
/// cut cascade (docs/design/quasi-static.md, "Step budget").
pub const DEFAULT_STEP_KRYLOV_BUDGET: usize = 2000;

/// Default [`QuasiStaticOptions::steady_steps_to_grow`].
pub const DEFAULT_STEADY_STEPS_TO_GROW: usize = 5;

/// The load–control curve near its maximum, for [`QuasiStaticOptions::peak_increment_ratio`]:
/// the last converged step is in the zone when its load is within [`PeakZone::LOAD_BAND`] of
/// the largest load so far and its secant slope (load change over control change) has fallen
/// below [`PeakZone::SLOPE_RATIO`] of the first step's. The rising, nearly linear branch and
/// the softening tail are outside it.
#[derive(Debug, Clone, Copy)]
pub struct PeakZone {
    first_slope: Option<f64>,
    max_load: f64,
    last: (f64, f64),
}

impl PeakZone {
    /// Fraction of the largest load within which a step counts as near the peak.
    pub const LOAD_BAND: f64 = 0.03;
    /// Fraction of the first step's slope below which the curve counts as flattened.
    pub const SLOPE_RATIO: f64 = 0.5;

    /// At the start of a run: control value `tau` (mm), load `load` (N).
    pub fn new(tau: f64, load: f64) -> Self {
        Self {
            first_slope: None,
            max_load: load.abs(),
            last: (tau, load.abs()),
        }
    }

    /// Records a converged step; true when it lies in the zone.
    pub fn accept(&mut self, tau: f64, load: f64) -> bool {
        let load = load.abs();
        let (tau0, load0) = self.last;
        self.last = (tau, load);
        self.max_load = self.max_load.max(load);
        let d_tau = (tau - tau0).abs();
        if d_tau.is_nan() || d_tau <= 0.0 {
            return false;
        }
        let slope = (load - load0) / d_tau;
        let first = *self.first_slope.get_or_insert(slope);
        first > 0.0
            && slope < Self::SLOPE_RATIO * first
            && load >= (1.0 - Self::LOAD_BAND) * self.max_load
    }
}

/// Converged steps beyond the crawl range a rescue holds before the user's options return.
pub const RESCUE_SPAN_STEPS: usize = 5;

/// Positions of the rescue list counted apart in [`SolverStats::rescued_by`].
pub const RESCUE_POSITIONS: usize = 8;

/// A change of the iteration path for a step that failed at the minimum increment
/// ([`QuasiStaticOptions::rescues`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Rescue {
    /// Factorize the preconditioner in the other precision (f32 ↔ f64).
    OtherPrecision,
    /// Start the corrections from the committed state (a tangent predictor) instead of
    /// extrapolating the last increment.
    NoExtrapolation,
    /// Give softening facets their secant moduli when the corrections stagnate
    /// ([`QuasiStaticOptions::stagnation_fallback`]).
    StagnationFallback,
    /// The post-peak-stall path (module doc, "Softening floor"): hold the gauge after every
    /// correction ([`QuasiStaticOptions::hold_gauge`]), the softening floor
    /// [`DEFAULT_SOFTENING_FLOOR`] unless one is set ([`QuasiStaticOptions::softening_floor`]),
    /// and accept an attempt's best iterate ([`QuasiStaticOptions::accept_best_iterate`]).
    SofteningFloor,
    /// Stiffen the loose unknowns of the iteration matrix
    /// ([`QuasiStaticOptions::loose_stiffness`], [`DEFAULT_LOOSE_STIFFNESS`] unless one is set).
    LooseParticles,
}

/// The softening floor of [`Rescue::SofteningFloor`] when the options set none.
pub const DEFAULT_SOFTENING_FLOOR: f64 = 1e-2;

/// The loose-unknown stiffness of [`Rescue::LooseParticles`] when the options set none.
pub const DEFAULT_LOOSE_STIFFNESS: f64 = 1e-2;

/// Default [`QuasiStaticOptions::loose_factor`]: a correction that moves an LDPM node by more
/// than 50 times the larger of the step's control increment and `initial_increment_mm` (0.1 mm
/// with the defaults) marks the node loose. Ordinary corrections on the traced stalls moved
/// nodes by 0.003–0.03 mm, the thrown ones by 1–10⁷ mm.
pub const DEFAULT_LOOSE_FACTOR: f64 = 50.0;

/// Recomputations of one correction with newly marked loose particles.
pub const LOOSE_RETRIES: usize = 3;

/// Floating-point format of the preconditioner's factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Precision {
    /// Double precision.
    F64,
    /// Single precision (the factor and the triangular solves only).
    F32,
}

/// Fill-reducing ordering of the preconditioner's symbolic analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Ordering {
    /// The smaller factor of `NestedDissection` and `Amd` (both symbolic analyses are done;
    /// measured: nested dissection 12 % smaller on the EN 14651 beam, AMD 19 % smaller on the
    /// cross-code TPB).
    Auto,
    /// Nested dissection by recursive coordinate bisection of the nodes
    /// (`ldpmf_assembly::system::ordering`).
    NestedDissection,
    /// Approximate minimum degree (faer's default).
    Amd,
}

/// The matrix of the corrections (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Linearization {
    /// Newton: the facets' algorithmic tangent (finite differences of the law), GMRES
    /// preconditioned by the secant Cholesky factor.
    Tangent,
    /// Secant moduli σ/ε (symmetric positive definite), preconditioned CG.
    Secant,
}

impl Default for QuasiStaticOptions {
    fn default() -> Self {
        Self {
            control_gauge: 0,
            target_mm: 1.0,
            initial_increment_mm: 0.002,
            max_increment_mm: 0.05,
            min_increment_mm: 1e-6,
            tolerance: 1e-3,
            acceptance_tolerance: 5e-2,
            stagnation_iterations: 3,
            max_iterations: 25,
            cg_tolerance: 1e-2,
            krylov_forcing_max: 0.0,
            cg_max_iterations: 200,
            refactor_iterations: 25,
            modulus_floor: 1e-6,
            max_steps: 100_000,
            easy_iterations: 4,
            hard_iterations: 12,
            steady_steps_to_grow: DEFAULT_STEADY_STEPS_TO_GROW,
            peak_increment_ratio: 0.0,
            linearization: Linearization::Tangent,
            gmres_restart: 40,
            line_search_steps: 3,
            tangent_preconditioner: true,
            stop_at: None,
            trace: false,
            stagnation_fallback: false,
            extrapolate_predictor: true,
            bridge_after_cuts: 0,
            bridge_viscosity: 1.0,
            bridge_max_steps: 200,
            dynamic_bridge: DynamicBridgeOptions::default(),
            average_reference: 1.0,
            ordering: Ordering::Auto,
            fiber_tangent: true,
            condense_end_zones: true,
            block_tangent: true,
            crawl_attempts: 30,
            step_krylov_budget: DEFAULT_STEP_KRYLOV_BUDGET,
            rescues: vec![
                Rescue::OtherPrecision,
                Rescue::NoExtrapolation,
                Rescue::SofteningFloor,
                Rescue::StagnationFallback,
                Rescue::LooseParticles,
            ],
            hold_gauge: false,
            accept_best_iterate: false,
            softening_floor: 0.0,
            loose_stiffness: 0.0,
            loose_factor: DEFAULT_LOOSE_FACTOR,
            landings_mm: Vec::new(),
            preconditioner_precision: Precision::F32,
            subtree_solves: true,
        }
    }
}

impl QuasiStaticOptions {
    /// The check of [`Self::peak_increment_ratio`], also run by the scenario's validation
    /// before anything is generated: (field, value, fix) when it fails.
    pub fn check_peak_increment_ratio(&self) -> Result<(), (&'static str, String, &'static str)> {
        let r = self.peak_increment_ratio;
        if r.is_finite() && (0.0..1.0).contains(&r) {
            return Ok(());
        }
        Err((
            "peak_increment_ratio",
            r.to_string(),
            "give a fraction in [0, 1) of the control value, e.g. 0.04 (0: no cap near the peak)",
        ))
    }

    /// Checks every field; the error names it and the fix.
    pub fn validate(&self, n_gauges: usize) -> Result<(), QuasiStaticError> {
        let bad = |field: &'static str, value: String, fix: &'static str| {
            Err(QuasiStaticError::Option { field, value, fix })
        };
        if self.control_gauge >= n_gauges {
            return bad(
                "control_gauge",
                self.control_gauge.to_string(),
                "give the index of one of the system's gauges",
            );
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(self.target_mm.is_finite() && self.target_mm != 0.0) {
            return bad(
                "target_mm",
                self.target_mm.to_string(),
                "give the final gauge value in mm (finite, non-zero)",
            );
        }
        if let Some(l) = self.landings_mm.iter().find(|l| !l.is_finite()) {
            return bad(
                "landings_mm",
                l.to_string(),
                "give finite control values in mm",
            );
        }
        if !pos(self.initial_increment_mm)
            || !pos(self.max_increment_mm)
            || !pos(self.min_increment_mm)
            || self.min_increment_mm > self.initial_increment_mm
            || self.initial_increment_mm > self.max_increment_mm
        {
            return bad(
                "initial_increment_mm/max_increment_mm/min_increment_mm",
                format!(
                    "{}/{}/{}",
                    self.initial_increment_mm, self.max_increment_mm, self.min_increment_mm
                ),
                "give 0 < min <= initial <= max (mm)",
            );
        }
        if !(pos(self.tolerance) && self.tolerance < 1.0) {
            return bad(
                "tolerance",
                self.tolerance.to_string(),
                "give a relative tolerance in (0, 1), e.g. 1e-3",
            );
        }
        if !(self.acceptance_tolerance.is_finite()
            && self.acceptance_tolerance >= self.tolerance
            && self.acceptance_tolerance < 1.0)
        {
            return bad(
                "acceptance_tolerance",
                self.acceptance_tolerance.to_string(),
                "give a value in [tolerance, 1), e.g. 1e-2 (equal to tolerance: never relax)",
            );
        }
        if !(self.krylov_forcing_max == 0.0
            || (self.krylov_forcing_max >= self.cg_tolerance && self.krylov_forcing_max < 1.0))
        {
            return bad(
                "krylov_forcing_max",
                self.krylov_forcing_max.to_string(),
                "give 0 (fixed Krylov tolerance) or a value in [cg_tolerance, 1), e.g. 0.1",
            );
        }
        if !(pos(self.cg_tolerance) && self.cg_tolerance < 1.0) {
            return bad(
                "cg_tolerance",
                self.cg_tolerance.to_string(),
                "give a relative tolerance in (0, 1), e.g. 1e-4",
            );
        }
        if !(self.modulus_floor.is_finite() && self.modulus_floor > 0.0 && self.modulus_floor < 1.0)
        {
            return bad(
                "modulus_floor",
                self.modulus_floor.to_string(),
                "give a fraction in (0, 1), e.g. 1e-6",
            );
        }
        if let Err((field, value, fix)) = self.check_peak_increment_ratio() {
            return bad(field, value, fix);
        }
        if !(self.bridge_viscosity.is_finite() && self.bridge_viscosity > 0.0) {
            return bad(
                "bridge_viscosity",
                self.bridge_viscosity.to_string(),
                "give a multiple of the elastic stiffness diagonal > 0, e.g. 1",
            );
        }
        if !(self.softening_floor.is_finite() && (0.0..=1.0).contains(&self.softening_floor)) {
            return bad(
                "softening_floor",
                self.softening_floor.to_string(),
                "give a fraction of the elastic moduli in [0, 1], e.g. 1e-3 (0: no floor)",
            );
        }
        if !(self.loose_stiffness.is_finite() && (0.0..=1.0).contains(&self.loose_stiffness)) {
            return bad(
                "loose_stiffness",
                self.loose_stiffness.to_string(),
                "give a fraction of the elastic stiffness diagonal in [0, 1], e.g. 1e-2 (0: off)",
            );
        }
        if !(self.loose_factor.is_finite() && self.loose_factor > 0.0) {
            return bad(
                "loose_factor",
                self.loose_factor.to_string(),
                "give a multiple of the step's increment > 0, e.g. 50",
            );
        }
        if !(self.average_reference.is_finite() && (0.0..=1.0).contains(&self.average_reference)) {
            return bad(
                "average_reference",
                self.average_reference.to_string(),
                "give a weight in [0, 1] (1: the time-averaged load, as Abaqus; 0: the current load)",
            );
        }
        if self.bridge_after_cuts > 0 && self.bridge_max_steps == 0 {
            return bad(
                "bridge_max_steps",
                "0".into(),
                "give a positive number of pseudo steps, or set bridge_after_cuts: 0 to never bridge",
            );
        }
        if let Err((field, value, fix)) = self.dynamic_bridge.validate() {
            return bad(field, value, fix);
        }
        if let Some((g, v)) = self.stop_at
            && (g >= n_gauges || !v.is_finite())
        {
            return bad(
                "stop_at",
                format!("({g}, {v})"),
                "give (gauge index, finite value in mm)",
            );
        }
        if self.max_iterations == 0 || self.cg_max_iterations == 0 || self.max_steps == 0 {
            return bad(
                "max_iterations/cg_max_iterations/max_steps",
                format!(
                    "{}/{}/{}",
                    self.max_iterations, self.cg_max_iterations, self.max_steps
                ),
                "give positive counts",
            );
        }
        Ok(())
    }
}

/// Errors of the quasi-static solver.
#[derive(Debug, thiserror::Error)]
pub enum QuasiStaticError {
    /// An option is out of range.
    #[error("quasi-static option `{field}` = {value}: {fix}")]
    Option {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// How to fix it.
        fix: &'static str,
    },
    /// The system failed (model, FE, lengths).
    #[error("{0}")]
    System(#[from] SystemError),
    /// The stiffness is not positive definite (a floating part?).
    #[error(
        "the stiffness could not be factorized ({detail}): a part of the specimen can move \
         freely; check the supports (fixed DOFs) of the test set-up"
    )]
    Factorization {
        /// faer's message.
        detail: String,
    },
    /// A bridge (module doc, "Bridge") did not reach the static equilibrium.
    #[error(
        "no convergence at step {step}: the bridge through a snap-back at control gauge \
         {gauge_mm:.6} mm did not reach equilibrium in {pseudo_steps} pseudo steps (last residual \
         {residual:e}); the system holds the last pseudo step (not in equilibrium). Try a larger \
         bridge_max_steps or bridge_viscosity, or smaller max_increment_mm"
    )]
    BridgeFailed {
        /// Step number (1-based).
        step: usize,
        /// Control gauge of the bridge, mm.
        gauge_mm: f64,
        /// Pseudo steps tried.
        pseudo_steps: usize,
        /// Relative residual of the last static attempt.
        residual: f64,
    },
    /// The dynamic bridge could not be set up or its explicit integration failed.
    #[error(
        "dynamic bridge: {detail}. Fix the cause named, or set dynamic_bridge: (max_bridges: 0)"
    )]
    DynamicBridge {
        /// The explicit integrator's message.
        detail: String,
    },
    /// A dynamic bridge (module doc of `quasi_static::dynamic_bridge`) found no static
    /// equilibrium.
    #[error(
        "no convergence at step {step}: {cause}; the dynamic bridge from control gauge \
         {from_mm:.6} mm reached {gauge_mm:.6} mm in {explicit_steps} explicit steps without a \
         static equilibrium (last residual {residual:e}); the system holds the last explicit \
         state tried (not in equilibrium). Try a larger dynamic_bridge.max_steps or advance_mm, \
         or another seed"
    )]
    DynamicBridgeFailed {
        /// Step number (1-based).
        step: usize,
        /// What the static steps ran into (the error the bridge was to avoid).
        cause: String,
        /// Gauge where the bridge started, mm.
        from_mm: f64,
        /// Gauge of the last state tried, mm.
        gauge_mm: f64,
        /// Explicit steps of the bridge.
        explicit_steps: usize,
        /// Relative residual of the last static try.
        residual: f64,
    },
    /// A step did not converge even with the smallest increment.
    #[error(
        "no convergence at step {step}: control gauge {gauge_mm:.6} mm -> {target_mm:.6} mm with \
         the minimum increment {increment_mm:e} mm; last residual {residual:e} (tolerance \
         {tolerance:e}); the system holds the last converged state (gauge {gauge_mm:.6} mm). Try a \
         smaller min_increment_mm, a larger max_iterations or tolerance"
    )]
    NoConvergence {
        /// Step number (1-based).
        step: usize,
        /// Gauge at the last converged state, mm.
        gauge_mm: f64,
        /// Gauge value tried, mm.
        target_mm: f64,
        /// The increment, mm.
        increment_mm: f64,
        /// Relative residual at the end of the last attempt.
        residual: f64,
        /// Its tolerance.
        tolerance: f64,
    },
    /// A step used up its Krylov iterations ([`QuasiStaticOptions::step_krylov_budget`]) with
    /// no rescue left.
    #[error(
        "no convergence at step {step}: {krylov_iterations} Krylov iterations over its attempts \
         from control gauge {gauge_mm:.6} mm (the last towards {target_mm:.6} mm, increment \
         {increment_mm:e} mm, residual {residual:e}) used up step_krylov_budget; the system \
         holds the last converged state. Try a larger step_krylov_budget (0: none), another \
         seed, or a larger acceptance_tolerance"
    )]
    StepBudget {
        /// Step number (1-based).
        step: usize,
        /// Gauge at the last converged state, mm.
        gauge_mm: f64,
        /// Gauge value of the last attempt, mm.
        target_mm: f64,
        /// Increment of the last attempt, mm.
        increment_mm: f64,
        /// Krylov iterations spent on the step (the last try; each rescue has its own budget).
        krylov_iterations: usize,
        /// Relative residual at the end of the last attempt.
        residual: f64,
    },
    /// A crawl ([`QuasiStaticOptions::crawl_attempts`]) with no rescue left.
    #[error(
        "stalled after step {step}: {attempts} step attempts in a row with increments of at most \
         {CRAWL_INCREMENT_FACTOR} x min_increment_mm moved the control gauge by {advance_mm:.3e} mm \
         in all, to {gauge_mm:.6} mm: the iteration creeps through a non-smooth point; the \
         system holds the last converged state. Try another seed or iteration path (rescues), a \
         larger crawl_attempts, or crawl_attempts: 0 to creep on"
    )]
    Crawl {
        /// Last converged step (1-based).
        step: usize,
        /// Gauge at the last converged state, mm.
        gauge_mm: f64,
        /// Attempts of the crawl.
        attempts: usize,
        /// Gauge advance over them, mm.
        advance_mm: f64,
    },
}

/// Counters and timings of a run (seconds of wall time).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct SolverStats {
    /// Converged steps.
    pub steps: usize,
    /// Cut (rejected) step attempts.
    pub cuts: usize,
    /// Steps accepted with a residual between `tolerance` and `acceptance_tolerance`.
    pub relaxed_steps: usize,
    /// Largest relative residual of an accepted step.
    pub worst_accepted_residual: f64,
    /// Attempts in which the stagnation fallback (secant moduli on softening facets) was used.
    pub fallbacks: usize,
    /// Failed line searches that set or raised the softening floor
    /// ([`QuasiStaticOptions::softening_floor`]).
    pub floor_raises: usize,
    /// Corrections (each: one residual sweep and two CG solves).
    pub iterations: usize,
    /// Residual evaluations (facet sweeps with the law).
    pub residuals: usize,
    /// CG iterations in all.
    pub cg_iterations: usize,
    /// Numeric Cholesky factorizations (the first included).
    pub factorizations: usize,
    /// Entries of the preconditioner's Cholesky factor L (its size; the ordering's measure).
    pub factor_entries: usize,
    /// Unknowns the iteration runs on: all of the system's, or the retained ones of the static
    /// condensation ([`QuasiStaticOptions::condense_end_zones`]).
    pub iterated_unknowns: usize,
    /// Entries of the condensed FE interior blocks' Cholesky factors (0 without condensation).
    pub condensation_factor_entries: usize,
    /// Time in residual sweeps.
    pub residual_s: f64,
    /// Time in CG (products and preconditioner solves).
    pub cg_s: f64,
    /// Time assembling and factorizing.
    pub factor_s: f64,
    /// Of which assembling.
    pub assembly_s: f64,
    /// Time in preconditioner solves (part of `cg_s`).
    pub precondition_s: f64,
    /// Time in stiffness products (part of `cg_s`).
    pub product_s: f64,
    /// Rescues used (module doc, "Rescue").
    pub rescues: usize,
    /// Of which the failed step then converged (the run went on).
    pub rescued_steps: usize,
    /// The rescued steps by the position in [`QuasiStaticOptions::rescues`] of the rescue they
    /// converged with (index 0: the first of the list, on its own; index k: the (k + 1)-th,
    /// on top of the earlier ones; the last entry also counts later positions).
    pub rescued_by: [usize; RESCUE_POSITIONS],
    /// Snap-backs passed by a bridge (module doc, "Bridge").
    pub bridges: usize,
    /// Pseudo steps of all bridges.
    pub bridge_steps: usize,
    /// Work taken out by the bridges, N mm: the pseudo-viscous forces' and the kinetic energy
    /// the dynamic bridges removed (it closes the energy balance: external work = elastic +
    /// dissipated + this).
    pub bridge_work: f64,
    /// Dynamic bridges run (module doc of `quasi_static::dynamic_bridge`).
    pub dynamic_bridges: usize,
    /// Explicit steps of all dynamic bridges.
    pub dynamic_bridge_steps: usize,
    /// Time in dynamic bridges (explicit steps and their static tries), s.
    pub dynamic_bridge_s: f64,
    /// Corrections recomputed because they moved loose particles
    /// ([`QuasiStaticOptions::loose_stiffness`]).
    pub loose_marks: usize,
    /// The most loose unknowns of one attempt.
    pub loose_unknowns_max: usize,
}

/// One converged step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step number (1-based).
    pub step: usize,
    /// Load factor λ (mm of the loading pattern).
    pub lambda: f64,
    /// Reaction conjugate to λ, N (the load for a unit pattern).
    pub reaction_n: f64,
    /// Every gauge, mm.
    pub gauges: Vec<f64>,
    /// Corrections this step took.
    pub iterations: usize,
    /// CG iterations this step took.
    pub cg_iterations: usize,
    /// Relative residual at convergence.
    pub residual: f64,
    /// External work Σ ½ (R_n + R_{n+1}) Δλ, N mm.
    pub external_work: f64,
    /// Recoverable energy (LDPM facets + FE), N mm.
    pub elastic_energy: f64,
    /// Dissipated energy (LDPM facets), N mm.
    pub dissipated_energy: f64,
    /// Energy dissipated in this step, N mm.
    pub step_dissipation: f64,
    /// Work the bridges have taken out so far ([`SolverStats::bridge_work`]), N mm.
    pub bridge_work: f64,
}

impl StepRecord {
    /// Energy balance error (W − E − D − B) / max(W, tiny), percent, with B the work the
    /// bridges took out.
    pub fn balance_error_percent(&self) -> f64 {
        let w = self.external_work.abs().max(1e-30);
        100.0
            * (self.external_work - self.elastic_energy - self.dissipated_energy - self.bridge_work)
            / w
    }
}

/// The solver's state between steps (module doc).
pub struct QuasiStaticSolver {
    options: QuasiStaticOptions,
    pattern: StiffnessPattern,
    /// The static condensation of the FE end zones and the pattern of the condensed matrix
    /// ([`QuasiStaticOptions::condense_end_zones`]); every vector of the solver is then in the
    /// retained unknowns.
    condensation: Option<(StaticCondensation, ReducedAssembly)>,
    /// Condensed runs: the full unknowns with zero condensed entries (residuals), the expanded
    /// ones (committed states) and the full residual.
    q_full: Vec<f64>,
    q_expanded: Vec<f64>,
    r_full: Vec<f64>,
    factor: Preconditioner,
    op: StiffnessOperator,
    /// Iteration moduli (trial secant, floored).
    moduli: Vec<FacetModuli>,
    /// Algorithmic tangents of the last trial (Newton).
    tangents: Vec<FacetTangent>,
    /// Their LDPM part in node blocks ([`QuasiStaticOptions::block_tangent`]).
    blocks: Option<BlockTangent>,
    elastic: FacetModuli,
    /// Committed unknowns and load factor.
    q: Vec<f64>,
    lambda: f64,
    /// Last converged increment (predictor).
    dq_last: Vec<f64>,
    dlambda_last: f64,
    dtau_last: f64,
    /// Control gauge in (q, λ).
    c_q: Vec<(usize, f64)>,
    c_lambda: f64,
    /// Residual row weights (1 for forces, 1/ℓ for moments).
    row_weight: Vec<f64>,
    /// Work vectors.
    w: Work,
    tau: f64,
    reaction: f64,
    reaction_peak: f64,
    /// Σ |R| over the converged steps and their number (the time average of the load).
    reaction_sum: f64,
    reaction_count: usize,
    external_work: f64,
    refactor_pending: bool,
    /// Stagnation fallback active in this attempt (see `linearize`).
    softening_secant: bool,
    /// Diagonal of the elastic stiffness (bridge scale).
    stiffness_diagonal: Vec<f64>,
    /// Pseudo-viscous diagonal of the active bridge (module doc, "Bridge"); used when
    /// `bridging`.
    shift: Vec<f64>,
    /// Stiffness added to the loose unknowns in the current attempt (module doc, "Loose
    /// particles"), in the products and at every factorization; used when `loose_count > 0`.
    loose: Vec<f64>,
    loose_count: usize,
    /// The iterated unknowns that are DOFs of LDPM nodes: (iterated index, z index), by z
    /// (so the unknowns of one node are consecutive).
    ldpm_unknowns: Vec<(u32, u32)>,
    /// Current softening floor of the attempt (0: none; `QuasiStaticOptions::softening_floor`).
    floor_now: f64,
    bridging: bool,
    /// Relative plain residual (without the pseudo-viscous term) of the last committed
    /// pseudo step.
    bridge_plain_rel: f64,
    /// Load factor and relative residual of the best iterate of the last attempt (`w.q_best`).
    best_lambda: f64,
    best_rel: f64,
    /// Krylov tolerance of the next correction (relative to its right-hand side).
    krylov_tolerance: f64,
    stats: SolverStats,
    step: usize,
}

struct Work {
    r: Vec<f64>,
    a: Vec<f64>,
    bm: Vec<f64>,
    kl: Vec<f64>,
    rhs: Vec<f64>,
    qt: Vec<f64>,
    qb: Vec<f64>,
    /// Best iterate of the current attempt (the bridge starts from it).
    q_best: Vec<f64>,
    basis: Vec<Vec<f64>>,
    cg_z: Vec<f64>,
    cg_ap: Vec<f64>,
}

/// Trace: the crossings whose trial branch jumps from the committed one (new ruptures, pull-
/// outs, debonding drops) and the largest change of a crossing's force, N.
fn trace_fiber_events(sys: &StructuralSystem) -> String {
    use ldpmf_constitutive::fiber::CrossingRegime as R;
    let Some(fb) = sys.model.fibers() else {
        return String::from("-");
    };
    let (mut rup, mut out, mut drop, mut dmax) = (0, 0, 0, 0.0f64);
    for (t, c) in fb.trial_responses().iter().zip(fb.committed_responses()) {
        let d = t.force_n - c.force_n;
        dmax = dmax.max(d.dot(d).sqrt());
        let hard = matches!(c.regime, R::Embedded | R::RigidBond);
        match t.regime {
            R::Ruptured if c.regime != R::Ruptured => rup += 1,
            R::PulledOut if c.regime != R::PulledOut => out += 1,
            R::ShortSidePullout | R::LongSidePullout if hard => drop += 1,
            _ => {}
        }
    }
    format!("rupt {rup} out {out} drop {drop} max dF {dmax:.1}")
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl QuasiStaticSolver {
    /// Prepares the solver for `sys` at its current (undeformed, committed) state: symbolic
    /// and numeric Cholesky of the elastic stiffness.
    pub fn new(
        sys: &StructuralSystem,
        options: QuasiStaticOptions,
    ) -> Result<Self, QuasiStaticError> {
        options.validate(sys.spec.gauges.len())?;
        faer::set_global_parallelism(faer::Par::Seq);
        let t0 = Instant::now();
        let n_full = sys.n_unknowns();
        let pattern = StiffnessPattern::new(sys);
        let elastic = sys.model.elastic_facet_moduli();
        let moduli = vec![elastic; sys.model.n_facets()];
        let (c_q_full, c_lambda) = sys.gauge_in_unknowns(options.control_gauge);
        let keep: Vec<usize> = c_q_full.iter().map(|e| e.0).collect();
        let condensation = if options.condense_end_zones {
            StaticCondensation::new(sys, &keep)?
        } else {
            None
        };
        let k_full = pattern.assemble(sys, &moduli)?;
        let condensation = condensation.map(|c| {
            let ra = c.reduced_assembly(&k_full);
            (c, ra)
        });
        let (k, subset, c_q) = match &condensation {
            Some((c, ra)) => {
                let c_q = c_q_full
                    .iter()
                    .filter_map(|&(j, w)| c.reduced_index(j).map(|k| (k, w)))
                    .collect();
                (c.reduce(ra, &k_full, None)?, Some(c.retained()), c_q)
            }
            None => (k_full, None, c_q_full),
        };
        let n = k.nrows();
        let factor = Preconditioner::new(
            sys,
            &k,
            subset,
            options.ordering,
            options.preconditioner_precision,
            options.subtree_solves,
        )?;
        let factor_entries = factor.factor_entries();
        let stiffness_diagonal = match &condensation {
            Some((_, ra)) => ra.diagonal(&k),
            None => pattern.diagonal(&k),
        };
        let full_index = |j: usize| subset.map_or(j, |s| s[j]);
        let lay = *sys.layout();
        let lref = {
            let l = &sys.model.facets.geometry;
            if l.is_empty() {
                1.0
            } else {
                l.iter().map(|g| g.length).sum::<f64>() / l.len() as f64
            }
        };
        let row_weight = (0..n)
            .map(|j| {
                let d = lay.dof_at(sys.map.unknown_dof(full_index(j)));
                if d.dof.is_translation() {
                    1.0
                } else {
                    1.0 / lref
                }
            })
            .collect();
        let n_ldpm_dofs = 6 * sys.model.n_nodes();
        let mut ldpm_unknowns: Vec<(u32, u32)> = (0..n)
            .filter_map(|j| {
                let z = sys.map.unknown_dof(full_index(j));
                (z < n_ldpm_dofs).then_some((j as u32, z as u32))
            })
            .collect();
        ldpm_unknowns.sort_unstable_by_key(|&(_, z)| z);
        let stats = SolverStats {
            factorizations: 1,
            factor_entries,
            iterated_unknowns: n,
            condensation_factor_entries: condensation
                .as_ref()
                .map_or(0, |(c, _)| c.factor_entries()),
            factor_s: t0.elapsed().as_secs_f64(),
            ..Default::default()
        };
        let z = vec![0.0; n];
        // Full-length buffers only when condensed.
        let n_cond = if condensation.is_some() { n_full } else { 0 };
        let blocks = (options.block_tangent && options.linearization == Linearization::Tangent)
            .then(|| BlockTangent::new(&sys.model));
        let krylov_tolerance = options.cg_tolerance;
        Ok(Self {
            options,
            pattern,
            condensation,
            q_full: vec![0.0; n_cond],
            q_expanded: vec![0.0; n_cond],
            r_full: vec![0.0; n_cond],
            factor,
            op: StiffnessOperator::new(sys),
            blocks,
            tangents: vec![
                FacetTangent::diagonal(elastic.normal, elastic.tangential);
                sys.model.n_facets()
            ],
            moduli,
            elastic,
            q: z.clone(),
            lambda: 0.0,
            dq_last: z.clone(),
            dlambda_last: 0.0,
            dtau_last: 0.0,
            c_q,
            c_lambda,
            row_weight,
            w: Work {
                r: z.clone(),
                a: vec![0.0; n + 1],
                bm: z.clone(),
                kl: z.clone(),
                rhs: vec![0.0; n + 1],
                qt: z.clone(),
                qb: z.clone(),
                q_best: z.clone(),
                basis: Vec::new(),
                cg_z: vec![0.0; n + 1],
                cg_ap: vec![0.0; n + 1],
            },
            tau: 0.0,
            reaction: 0.0,
            reaction_peak: 0.0,
            reaction_sum: 0.0,
            reaction_count: 0,
            external_work: 0.0,
            refactor_pending: false,
            softening_secant: false,
            shift: vec![0.0; n],
            loose: vec![0.0; n],
            loose_count: 0,
            ldpm_unknowns,
            floor_now: 0.0,
            stiffness_diagonal,
            bridging: false,
            bridge_plain_rel: f64::INFINITY,
            best_lambda: 0.0,
            best_rel: f64::INFINITY,
            krylov_tolerance,
            stats,
            step: 0,
        })
    }

    /// Counters and timings so far.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// Committed control-gauge value, mm.
    pub fn control_value(&self) -> f64 {
        self.tau
    }

    /// Committed load factor.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Committed unknowns of the iteration: all of the system's, or with the end zones
    /// condensed ([`QuasiStaticOptions::condense_end_zones`]) the retained ones only (the full
    /// field is in the system after every committed step: `StructuralSystem::
    /// component_displacements`).
    pub fn unknowns(&self) -> &[f64] {
        &self.q
    }

    fn scaled_norm(&self, r: &[f64]) -> f64 {
        r.iter()
            .zip(&self.row_weight)
            .map(|(v, w)| (v * w) * (v * w))
            .sum::<f64>()
            .sqrt()
    }

    /// Trace: the system DOF of iterated unknown `j` and, for an LDPM node, its position (mm).
    fn describe_unknown(&self, sys: &StructuralSystem, j: usize) -> String {
        let full = self
            .condensation
            .as_ref()
            .map_or(j, |(c, _)| c.retained()[j]);
        let d = sys.layout().dof_at(sys.map.unknown_dof(full));
        match d.node {
            SystemNode::Ldpm(k) => {
                let x = sys.model.nodes[k];
                format!("{d} ({:.1}, {:.1}, {:.1})", x.x, x.y, x.z)
            }
            _ => d.to_string(),
        }
    }

    fn gauge_of(&self, q: &[f64], lambda: f64) -> f64 {
        self.c_q.iter().map(|(j, w)| w * q[*j]).sum::<f64>() + self.c_lambda * lambda
    }

    /// The state (q, λ) is on the control value τ (to 1e-9 of it, at least 1e-12 mm).
    fn on_gauge(&self, q: &[f64], lambda: f64, tau: f64) -> bool {
        (self.gauge_of(q, lambda) - tau).abs() <= 1e-9 * tau.abs().max(1e-3)
    }

    /// c_λ − c_qᵀ b_M: the gauge's response to the load factor through the preconditioner
    /// (b_M = M⁻¹ k_λ of the current correction).
    fn gauge_response(&self) -> f64 {
        let cb: f64 = self.c_q.iter().map(|(j, w)| w * self.w.bm[*j]).sum();
        self.c_lambda - cb
    }

    /// Puts the trial state (`self.w.qt`, `lambda`) back on the control value τ along
    /// [−b_M; 1], b_M = M⁻¹ k_λ of the current correction: the last row of the bordered
    /// preconditioner is the gauge row itself, so P⁻¹ [0; δ] corrects the gauge misfit δ
    /// exactly, and with b_M at hand it costs one pass over the unknowns.
    fn hold_gauge(&mut self, tau: f64, lambda: &mut f64) {
        let delta = tau - self.gauge_of(&self.w.qt, *lambda);
        let denom = self.gauge_response();
        if delta == 0.0 || denom == 0.0 || !denom.is_finite() {
            return;
        }
        let xl = delta / denom;
        for (t, b) in self.w.qt.iter_mut().zip(&self.w.bm) {
            *t -= xl * b;
        }
        *lambda += xl;
    }

    /// k_λ = K·0 + k_λ·1 with the current iteration operator into `self.w.kl`, and
    /// b_M = M⁻¹ k_λ with the current factor into `self.w.bm` (the preconditioner's load
    /// direction, module doc, "Gauge projection").
    fn load_direction(&mut self, sys: &StructuralSystem) -> Result<(), QuasiStaticError> {
        let mut kl = std::mem::take(&mut self.w.kl);
        let mut zero = std::mem::take(&mut self.w.qb);
        zero.fill(0.0);
        self.apply_k(sys, &zero, 1.0, &mut kl)?;
        self.w.qb = zero;
        let mut bm = std::mem::take(&mut self.w.bm);
        self.factor.solve(&kl, &mut bm);
        self.w.bm = bm;
        self.w.kl = kl;
        Ok(())
    }

    /// Sets the softening floor of the attempt (`QuasiStaticOptions::softening_floor`) or
    /// raises it × 10, up to the elastic moduli; the factor is then refactored. False when
    /// there is no floor to set or raise.
    fn raise_floor(&mut self) -> bool {
        let f0 = self.options.softening_floor;
        if f0 <= 0.0 || self.floor_now >= 1.0 {
            return false;
        }
        self.floor_now = if self.floor_now > 0.0 {
            (10.0 * self.floor_now).min(1.0)
        } else {
            f0
        };
        self.stats.floor_raises += 1;
        self.refactor_pending = true;
        true
    }

    fn refactor(&mut self, sys: &StructuralSystem) -> Result<(), QuasiStaticError> {
        let t0 = Instant::now();
        if self.options.linearization == Linearization::Tangent
            && self.options.tangent_preconditioner
        {
            // The symmetric positive part of the tangent's diagonal: matches the tangent on
            // every facet that is not softening.
            let fl = self.options.modulus_floor;
            let (en, et) = (self.elastic.normal * fl, self.elastic.tangential * fl);
            for (m, t) in self.moduli.iter_mut().zip(&self.tangents) {
                let d = &t.stress_per_strain;
                m.normal = d[(0, 0)].max(en);
                m.tangential = (0.5 * (d[(1, 1)] + d[(2, 2)])).max(et);
            }
        }
        // The diagonal added to the matrix: the bridge's pseudo-viscosity and the loose
        // particles' stiffness.
        let with_loose: Vec<f64>;
        let shift = if self.loose_count > 0 {
            let bridge = self.bridging;
            with_loose = (self.shift.iter().zip(&self.loose))
                .map(|(s, l)| if bridge { s + l } else { *l })
                .collect();
            Some(with_loose.as_slice())
        } else {
            self.bridging.then_some(self.shift.as_slice())
        };
        let k = match &self.condensation {
            Some((c, ra)) => c.reduce(ra, &self.pattern.assemble(sys, &self.moduli)?, shift)?,
            None => self.pattern.assemble_shifted(sys, &self.moduli, shift)?,
        };
        self.stats.assembly_s += t0.elapsed().as_secs_f64();
        self.factor.factorize(&k)?;
        self.stats.factorizations += 1;
        self.stats.factor_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Loose particles (module doc): after a correction `a` (iterated unknowns first) that
    /// moves an LDPM node by more than `cap` mm, that node's unknowns get κ =
    /// `loose_stiffness` times their elastic diagonal added to the iteration matrix (× 10 if
    /// they already had it, up to the elastic diagonal), for the rest of the attempt. True
    /// when a node was so marked: the correction is then recomputed.
    fn mark_loose(&mut self, a: &[f64], cap: f64) -> bool {
        let kappa = self.options.loose_stiffness;
        if kappa <= 0.0 {
            return false;
        }
        let mut marked = false;
        // `ldpm_unknowns` is sorted by DOF, so each chunk is the unknowns of one node.
        for node in self.ldpm_unknowns.chunk_by(|p, q| p.1 / 6 == q.1 / 6) {
            let far = node
                .iter()
                .any(|&(j, z)| z % 6 < 3 && a[j as usize].abs() > cap);
            if !far {
                continue;
            }
            for &(j, _) in node {
                let (l, e) = (
                    &mut self.loose[j as usize],
                    self.stiffness_diagonal[j as usize],
                );
                let next = if *l > 0.0 {
                    (10.0 * *l).min(e)
                } else {
                    kappa * e
                };
                if next > *l {
                    self.loose_count += usize::from(*l == 0.0);
                    *l = next;
                    marked = true;
                }
            }
        }
        if marked {
            self.stats.loose_marks += 1;
            self.stats.loose_unknowns_max = self.stats.loose_unknowns_max.max(self.loose_count);
        }
        marked
    }

    /// Iteration moduli from the last trial: secant, floored.
    fn update_moduli(&mut self, sys: &StructuralSystem) {
        sys.model.trial_secant_moduli_into(&mut self.moduli);
        let fl = self.options.modulus_floor;
        let (en, et) = (self.elastic.normal * fl, self.elastic.tangential * fl);
        for m in &mut self.moduli {
            m.normal = m.normal.max(en);
            m.tangential = m.tangential.max(et);
        }
    }

    fn residual(
        &mut self,
        sys: &mut StructuralSystem,
        use_trial_q: bool,
        lambda: f64,
    ) -> Result<f64, QuasiStaticError> {
        let t0 = Instant::now();
        let q: &[f64] = if use_trial_q { &self.w.qt } else { &self.q };
        let r = match &mut self.condensation {
            Some((c, _)) => {
                // The condensed unknowns stay zero in `q_full` here; their equilibrium values
                // enter through the Schur correction (`condensed_residual`).
                c.scatter(q, &mut self.q_full);
                let r = sys.trial_residual(&self.q_full, lambda, &mut self.r_full)?;
                c.condensed_residual(q, lambda, &self.r_full, r, &mut self.w.r)
            }
            None => sys.trial_residual(q, lambda, &mut self.w.r)?,
        };
        if self.bridging && use_trial_q {
            // Pseudo-viscous force of the bridge: s (q − q_committed).
            for (((r, s), t), c) in self
                .w
                .r
                .iter_mut()
                .zip(&self.shift)
                .zip(&self.w.qt)
                .zip(&self.q)
            {
                *r += s * (t - c);
            }
        }
        self.stats.residuals += 1;
        self.stats.residual_s += t0.elapsed().as_secs_f64();
        Ok(r)
    }

    /// y = K x + k_λ x_λ with the iteration operator (secant moduli or tangents).
    fn apply_k(
        &mut self,
        sys: &StructuralSystem,
        x: &[f64],
        x_lambda: f64,
        y: &mut [f64],
    ) -> Result<(), QuasiStaticError> {
        let (op, moduli, tangents) = (&mut self.op, &self.moduli, &self.tangents);
        let (linearization, blocks) = (self.options.linearization, self.blocks.as_ref());
        let mut full = |x: &[f64], x_lambda: f64, y: &mut [f64]| match (linearization, blocks) {
            (Linearization::Secant, _) => op.apply(sys, moduli, x, x_lambda, y),
            (Linearization::Tangent, Some(b)) => op.apply_blocks(sys, b, x, x_lambda, y),
            (Linearization::Tangent, None) => op.apply_tangent(sys, tangents, x, x_lambda, y),
        };
        match self.condensation.as_mut() {
            Some((c, _)) => c.condensed_product(x, x_lambda, y, full)?,
            None => full(x, x_lambda, y)?,
        }
        if self.bridging {
            for ((y, s), x) in y.iter_mut().zip(&self.shift).zip(x) {
                *y += s * x;
            }
        }
        if self.loose_count > 0 {
            for ((y, s), x) in y.iter_mut().zip(&self.loose).zip(x) {
                *y += s * x;
            }
        }
        Ok(())
    }

    /// y = A x for the bordered matrix A = [K k_λ; c_qᵀ c_λ] (vectors of n + 1: [q; λ]).
    fn apply_bordered(
        &mut self,
        sys: &StructuralSystem,
        x: &[f64],
        y: &mut [f64],
    ) -> Result<(), QuasiStaticError> {
        let t0 = Instant::now();
        let n = self.q.len();
        let (xq, xl) = x.split_at(n);
        let (yq, yl) = y.split_at_mut(n);
        self.apply_k(sys, xq, xl[0], yq)?;
        self.stats.product_s += t0.elapsed().as_secs_f64();
        yl[0] = self.c_q.iter().map(|(j, w)| w * xq[*j]).sum::<f64>() + self.c_lambda * xl[0];
        Ok(())
    }

    /// z = P⁻¹ r for the bordered preconditioner P = [M k_λ; c_qᵀ c_λ], M = L Lᵀ the
    /// Cholesky factor: one triangular solve pair, using b_M = M⁻¹ k_λ (block elimination).
    fn precondition_bordered(&mut self, r: &[f64], z: &mut [f64]) {
        let n = self.q.len();
        let t0 = Instant::now();
        let (rq, rl) = r.split_at(n);
        let (zq, zl) = z.split_at_mut(n);
        self.factor.solve(rq, zq);
        self.stats.precondition_s += t0.elapsed().as_secs_f64();
        let ct: f64 = self.c_q.iter().map(|(j, w)| w * zq[*j]).sum();
        let xl = (rl[0] - ct) / self.gauge_response();
        for (zi, bi) in zq.iter_mut().zip(&self.w.bm) {
            *zi -= xl * bi;
        }
        zl[0] = xl;
    }

    /// Restarted GMRES with right preconditioning for the bordered system A x = `self.w.rhs`
    /// (n + 1 entries; x: initial guess in, solution out); returns the iterations, or `None`
    /// without convergence. The tangent is not symmetric, so CG does not apply.
    fn gmres(
        &mut self,
        sys: &StructuralSystem,
        x: &mut [f64],
    ) -> Result<Option<usize>, QuasiStaticError> {
        let t0 = Instant::now();
        let n1 = x.len();
        let m = self.options.gmres_restart.max(1);
        let rhs = std::mem::take(&mut self.w.rhs);
        let rhs_norm = dot(&rhs, &rhs).sqrt();
        let mut result = None;
        if rhs_norm == 0.0 {
            x.fill(0.0);
            result = Some(0);
        }
        let tol = self.krylov_tolerance * rhs_norm;
        let mut basis = std::mem::take(&mut self.w.basis);
        if basis.len() < m + 1 {
            basis.resize(m + 1, vec![0.0; n1]);
        }
        let mut total = 0;
        let mut ax = std::mem::take(&mut self.w.cg_ap);
        let mut z = std::mem::take(&mut self.w.cg_z);
        let mut h = vec![vec![0.0; m]; m + 1];
        let mut cs = vec![0.0; m];
        let mut sn = vec![0.0; m];
        let mut g = vec![0.0; m + 1];
        let mut x_zero = x.iter().all(|v| *v == 0.0);
        while result.is_none() && total < self.options.cg_max_iterations {
            if x_zero {
                // The usual start from 0: r = b, no product.
                basis[0].copy_from_slice(&rhs);
                x_zero = false;
            } else {
                self.apply_bordered(sys, x, &mut ax)?;
                for i in 0..n1 {
                    basis[0][i] = rhs[i] - ax[i];
                }
            }
            let beta = dot(&basis[0], &basis[0]).sqrt();
            if beta <= tol {
                result = Some(total);
                break;
            }
            basis[0].iter_mut().for_each(|v| *v /= beta);
            h.iter_mut().for_each(|r| r.fill(0.0));
            g.fill(0.0);
            g[0] = beta;
            let mut k_used = 0;
            for j in 0..m {
                let vj = std::mem::take(&mut basis[j]);
                self.precondition_bordered(&vj, &mut z);
                basis[j] = vj;
                self.apply_bordered(sys, &z, &mut ax)?;
                for i in 0..=j {
                    let hij = dot(&ax, &basis[i]);
                    h[i][j] = hij;
                    for (a, v) in ax.iter_mut().zip(&basis[i]) {
                        *a -= hij * v;
                    }
                }
                let hn = dot(&ax, &ax).sqrt();
                h[j + 1][j] = hn;
                if hn > 0.0 {
                    for (v, a) in basis[j + 1].iter_mut().zip(&ax) {
                        *v = a / hn;
                    }
                }
                for i in 0..j {
                    let t = cs[i] * h[i][j] + sn[i] * h[i + 1][j];
                    h[i + 1][j] = -sn[i] * h[i][j] + cs[i] * h[i + 1][j];
                    h[i][j] = t;
                }
                let d = (h[j][j] * h[j][j] + h[j + 1][j] * h[j + 1][j]).sqrt();
                if d == 0.0 {
                    break;
                }
                cs[j] = h[j][j] / d;
                sn[j] = h[j + 1][j] / d;
                h[j][j] = d;
                h[j + 1][j] = 0.0;
                g[j + 1] = -sn[j] * g[j];
                g[j] *= cs[j];
                k_used = j + 1;
                total += 1;
                self.stats.cg_iterations += 1;
                if g[j + 1].abs() <= tol || hn == 0.0 || total >= self.options.cg_max_iterations {
                    break;
                }
            }
            if k_used == 0 {
                break;
            }
            // y = H⁻¹ g, x += P⁻¹ (V y).
            let mut y = vec![0.0; k_used];
            for i in (0..k_used).rev() {
                let mut s = g[i];
                for k in i + 1..k_used {
                    s -= h[i][k] * y[k];
                }
                y[i] = s / h[i][i];
            }
            ax.fill(0.0);
            for (k, yk) in y.iter().enumerate() {
                for (a, v) in ax.iter_mut().zip(&basis[k]) {
                    *a += yk * v;
                }
            }
            self.precondition_bordered(&ax, &mut z);
            for (xi, zi) in x.iter_mut().zip(&z) {
                *xi += zi;
            }
            if g[k_used].abs() <= tol {
                result = Some(total);
            }
        }
        self.w.basis = basis;
        self.w.cg_ap = ax;
        self.w.cg_z = z;
        self.w.rhs = rhs;
        self.stats.cg_s += t0.elapsed().as_secs_f64();
        Ok(result)
    }

    /// Iteration operator at the last trial: secant moduli (floored; also the preconditioner's
    /// matrix) and, for Newton, the algorithmic tangents.
    fn linearize(&mut self, sys: &StructuralSystem) -> Result<(), QuasiStaticError> {
        self.update_moduli(sys);
        if self.options.linearization == Linearization::Tangent {
            trial_tangents_into(&sys.model, self.options.fiber_tangent, &mut self.tangents);
            if self.floor_now > 0.0 {
                // Softening floor: facets whose tangent has a diagonal entry below the floor
                // take their secant moduli raised to it.
                let (en, et) = (
                    self.elastic.normal * self.floor_now,
                    self.elastic.tangential * self.floor_now,
                );
                for (t, m) in self.tangents.iter_mut().zip(&self.moduli) {
                    let d = &t.stress_per_strain;
                    if d[(0, 0)] < en || d[(1, 1)] < et || d[(2, 2)] < et {
                        *t = FacetTangent::diagonal(m.normal.max(en), m.tangential.max(et));
                    }
                }
            } else if self.softening_secant {
                // Stagnation fallback: softening facets (a negative diagonal tangent) take
                // their secant moduli, i.e. the stiffness of unloading to the origin, which
                // stops the loading/unloading cycling of the non-smooth law.
                for (t, m) in self.tangents.iter_mut().zip(&self.moduli) {
                    let d = &t.stress_per_strain;
                    if d[(0, 0)] < 0.0 || d[(1, 1)] < 0.0 || d[(2, 2)] < 0.0 {
                        *t = FacetTangent::diagonal(m.normal, m.tangential);
                    }
                }
            }
            if let Some(b) = self.blocks.as_mut() {
                let t0 = Instant::now();
                b.fill(&sys.model, &self.tangents)?;
                self.stats.product_s += t0.elapsed().as_secs_f64();
            }
        }
        Ok(())
    }

    /// Tries to reach control value `tau` from the committed state. On success the state is
    /// committed; returns (corrections, Krylov iterations, relative residual), or
    /// `Err(residual)` on failure.
    fn attempt(
        &mut self,
        sys: &mut StructuralSystem,
        tau: f64,
    ) -> Result<Result<(usize, usize, f64), f64>, QuasiStaticError> {
        let n = self.q.len();
        let dtau = tau - self.tau;
        // Predictor.
        // A bridge's pseudo step starts from the committed state: an extrapolated increment
        // would load the pseudo-viscous term with the whole increment.
        let s = if self.dtau_last != 0.0 && self.options.extrapolate_predictor && !self.bridging {
            dtau / self.dtau_last
        } else {
            0.0
        };
        for i in 0..n {
            self.w.qt[i] = self.q[i] + s * self.dq_last[i];
        }
        let mut lambda = self.lambda + s * self.dlambda_last;
        let cg_before = self.stats.cg_iterations;
        let mut reaction = self.residual(sys, true, lambda)?;
        let mut rel = self.relative(reaction);
        let mut best = f64::INFINITY;
        let mut since_best = 0;
        self.softening_secant = false;
        if self.loose_count > 0 {
            // The loose particles of the last attempt are stiffened no more.
            self.loose.fill(0.0);
            self.loose_count = 0;
            self.refactor_pending = true;
        }
        self.floor_now = 0.0;
        self.best_rel = f64::INFINITY;
        // The predictor is a candidate too (an extrapolated increment keeps the gauge on τ).
        if self.options.accept_best_iterate
            && rel.is_finite()
            && self.on_gauge(&self.w.qt, lambda, tau)
        {
            self.best_rel = rel;
            self.best_lambda = lambda;
            self.w.q_best.copy_from_slice(&self.w.qt);
        }
        let forcing = self.options.krylov_forcing_max;
        self.krylov_tolerance = if forcing > 0.0 {
            forcing
        } else {
            self.options.cg_tolerance
        };
        let mut last_it = 0;
        for it in 1..=self.options.max_iterations {
            if !rel.is_finite() {
                break;
            }
            last_it = it;
            self.stats.iterations += 1;
            self.linearize(sys)?;
            if self.refactor_pending {
                self.refactor(sys)?;
                self.refactor_pending = false;
            }
            // Bordered correction A [Δq; Δλ] = [−r; τ − gauge] (module doc); b_M = M⁻¹ k_λ
            // for the preconditioner.
            let g_now = self.gauge_of(&self.w.qt, lambda);
            self.load_direction(sys)?;
            for i in 0..n {
                self.w.rhs[i] = -self.w.r[i];
            }
            self.w.rhs[n] = tau - g_now;
            let mut a = std::mem::take(&mut self.w.a);
            a.fill(0.0);
            let mut ia = self.gmres(sys, &mut a)?;
            if ia.is_none() {
                // Refactor with the current moduli and redo this correction once.
                self.refactor(sys)?;
                let mut bm = std::mem::take(&mut self.w.bm);
                self.factor.solve(&self.w.kl, &mut bm);
                self.w.bm = bm;
                a.fill(0.0);
                ia = self.gmres(sys, &mut a)?;
            }
            if ia.is_none() && self.raise_floor() {
                // Still no solve: the tangent is far from the factor's positive matrix (many
                // softened facets); once more with the softening floor set or raised.
                self.linearize(sys)?;
                self.refactor(sys)?;
                self.refactor_pending = false;
                self.load_direction(sys)?;
                a.fill(0.0);
                ia = self.gmres(sys, &mut a)?;
            }
            // Loose particles (module doc): a correction that throws an LDPM node far is
            // recomputed with those nodes stiffened, a few times at most.
            let cap = self.options.loose_factor * dtau.abs().max(self.options.initial_increment_mm);
            for _ in 0..LOOSE_RETRIES {
                if ia.is_none() || !self.mark_loose(&a[..n], cap) {
                    break;
                }
                self.refactor(sys)?;
                self.refactor_pending = false;
                self.load_direction(sys)?;
                a.fill(0.0);
                ia = self.gmres(sys, &mut a)?;
            }
            if ia.unwrap_or(usize::MAX) > self.options.refactor_iterations {
                self.refactor_pending = true;
            }
            if ia.is_none() {
                self.w.a = a;
                break;
            }
            let dl = a[n];
            // Line search on the residual (only once the gauge constraint holds).
            let gauge_held = self.on_gauge(&self.w.qt, lambda, tau);
            self.w.qb.copy_from_slice(&self.w.qt);
            let (lambda_base, rel_base) = (lambda, rel);
            let mut alpha = 1.0;
            // The best factor tried (the residual is non-smooth: halving need not decrease it).
            let mut best_ls = (f64::INFINITY, 1.0);
            for ls in 0..=self.options.line_search_steps {
                for ((t, b), d) in self.w.qt.iter_mut().zip(&self.w.qb).zip(&a[..n]) {
                    *t = b + alpha * d;
                }
                lambda = lambda_base + alpha * dl;
                if self.options.hold_gauge {
                    self.hold_gauge(tau, &mut lambda);
                }
                reaction = self.residual(sys, true, lambda)?;
                rel = self.relative(reaction);
                if !gauge_held || rel < rel_base {
                    break;
                }
                if rel < best_ls.0 {
                    best_ls = (rel, alpha);
                }
                if ls == self.options.line_search_steps {
                    self.raise_floor();
                    if best_ls.1 != alpha {
                        alpha = best_ls.1;
                        for ((t, b), d) in self.w.qt.iter_mut().zip(&self.w.qb).zip(&a[..n]) {
                            *t = b + alpha * d;
                        }
                        lambda = lambda_base + alpha * dl;
                        if self.options.hold_gauge {
                            self.hold_gauge(tau, &mut lambda);
                        }
                        reaction = self.residual(sys, true, lambda)?;
                        rel = self.relative(reaction);
                    }
                    break;
                }
                alpha *= 0.5;
            }
            self.w.a = a;
            if forcing > 0.0 && rel.is_finite() && rel_base > 0.0 {
                // Eisenstat–Walker choice 2 and its safeguard.
                let prev = self.krylov_tolerance;
                let mut eta = 0.9 * (rel / rel_base).powi(2);
                if 0.9 * prev * prev > 0.1 {
                    eta = eta.max(0.9 * prev * prev);
                }
                self.krylov_tolerance = eta.clamp(self.options.cg_tolerance, forcing);
            }
            if self.options.trace {
                let (j_max, dq_max) =
                    self.w.a[..n]
                        .iter()
                        .enumerate()
                        .fold(
                            (0, 0.0f64),
                            |m, (j, v)| if v.abs() > m.1 { (j, v.abs()) } else { m },
                        );
                let misfit = self.gauge_of(&self.w.qt, lambda) - tau;
                eprintln!(
                    "    tau {tau:.6} it {it:2} rel {rel:.3e} (from {rel_base:.3e}) alpha {alpha} \
                     krylov {:?} dlambda {dl:.3e} R {reaction:.3} |dq| {dq_max:.3e} at {} gauge {misfit:.1e} floor {:.0e} loose {} fibers {}",
                    ia,
                    self.describe_unknown(sys, j_max),
                    self.floor_now,
                    self.loose_count,
                    trace_fiber_events(sys)
                );
            }
            let gauge_ok = self.on_gauge(&self.w.qt, lambda, tau);
            if rel <= self.options.tolerance && gauge_ok {
                let cg = self.stats.cg_iterations - cg_before;
                self.commit_step(sys, tau, lambda, reaction)?;
                return Ok(Ok((it, cg, rel)));
            }
            if gauge_ok && rel < self.best_rel {
                self.best_rel = rel;
                self.best_lambda = lambda;
                self.w.q_best.copy_from_slice(&self.w.qt);
            }
            if gauge_ok && rel < 0.9 * best {
                best = rel;
                since_best = 0;
            } else {
                since_best += 1;
            }
            if self.options.stagnation_fallback
                && since_best >= self.options.stagnation_iterations.div_ceil(2)
                && !self.softening_secant
            {
                self.softening_secant = true;
                self.stats.fallbacks += 1;
            }
            let stagnated = since_best >= self.options.stagnation_iterations
                || it == self.options.max_iterations;
            if stagnated {
                // Accept the current iterate if it is within the acceptance tolerance.
                if gauge_ok && rel <= self.options.acceptance_tolerance {
                    let cg = self.stats.cg_iterations - cg_before;
                    self.stats.relaxed_steps += 1;
                    self.commit_step(sys, tau, lambda, reaction)?;
                    return Ok(Ok((it, cg, rel)));
                }
                break;
            }
        }
        // However the attempt ended (stagnation, a Krylov failure, the corrections used up),
        // its best iterate on the constraint is accepted if it is within the acceptance
        // tolerance, as a stagnated one is.
        if self.options.accept_best_iterate
            && self.best_rel <= self.options.acceptance_tolerance
            && !self.bridging
        {
            // (Stored only with the gauge held.)
            let lambda = self.best_lambda;
            let best = std::mem::take(&mut self.w.q_best);
            self.w.qt.copy_from_slice(&best);
            self.w.q_best = best;
            let reaction = self.residual(sys, true, lambda)?;
            let rel_best = self.relative(reaction);
            if rel_best <= self.options.acceptance_tolerance
                && self.on_gauge(&self.w.qt, lambda, tau)
            {
                let cg = self.stats.cg_iterations - cg_before;
                self.stats.relaxed_steps += 1;
                self.commit_step(sys, tau, lambda, reaction)?;
                return Ok(Ok((last_it, cg, rel_best)));
            }
        }
        Ok(Err(rel))
    }

    /// Mean |R| over the converged steps, N (0 before the first).
    fn average_reaction(&self) -> f64 {
        if self.reaction_count == 0 {
            0.0
        } else {
            self.reaction_sum / self.reaction_count as f64
        }
    }

    fn relative(&self, reaction: f64) -> f64 {
        let norm = self.scaled_norm(&self.w.r);
        let r_ref = reaction
            .abs()
            .max(0.01 * self.reaction_peak)
            .max(self.options.average_reference * self.average_reaction())
            .max(f64::MIN_POSITIVE);
        norm / r_ref
    }

    fn commit_step(
        &mut self,
        sys: &mut StructuralSystem,
        tau: f64,
        lambda: f64,
        reaction: f64,
    ) -> Result<(), QuasiStaticError> {
        if let Some((c, _)) = self.condensation.as_mut() {
            // The system's state at the expanded unknowns (FE displacements, gauges, energies
            // for the outputs); the LDPM trial state is the same bits as in the residual.
            // First, so that an error leaves nothing half committed.
            let t0 = Instant::now();
            c.expand(&self.w.qt, lambda, &mut self.q_expanded);
            sys.trial_residual(&self.q_expanded, lambda, &mut self.r_full)?;
            self.stats.residuals += 1;
            self.stats.residual_s += t0.elapsed().as_secs_f64();
        }
        if self.bridging {
            // Work of the pseudo-viscous force s Δq over Δq; the plain residual r − s Δq.
            let mut work = 0.0;
            for j in 0..self.q.len() {
                let d = self.w.qt[j] - self.q[j];
                let f = self.shift[j] * d;
                work += f * d;
                self.w.r[j] -= f;
            }
            self.stats.bridge_work += work;
            self.bridge_plain_rel = self.relative(reaction);
        }
        sys.model.commit();
        for i in 0..self.q.len() {
            self.dq_last[i] = self.w.qt[i] - self.q[i];
            self.q[i] = self.w.qt[i];
        }
        self.dlambda_last = lambda - self.lambda;
        self.external_work += 0.5 * (self.reaction + reaction) * (lambda - self.lambda);
        self.dtau_last = tau - self.tau;
        self.lambda = lambda;
        self.tau = tau;
        self.reaction = reaction;
        self.reaction_peak = self.reaction_peak.max(reaction.abs());
        self.reaction_sum += reaction.abs();
        self.reaction_count += 1;
        Ok(())
    }

    /// Switches the bridge's pseudo-viscous term on with viscosity `mu` (× the elastic
    /// stiffness diagonal; with the end zones condensed, the diagonal of the elastic Schur
    /// complement on the retained unknowns) or off; the preconditioner is refactored at the
    /// next correction.
    fn set_bridge(&mut self, mu: Option<f64>) {
        match mu {
            Some(mu) => {
                for (s, d) in self.shift.iter_mut().zip(&self.stiffness_diagonal) {
                    *s = mu * d;
                }
                self.bridging = true;
            }
            None => self.bridging = false,
        }
        self.refactor_pending = true;
    }

    /// Passes a snap-back at control value `tau` (module doc, "Bridge"): pseudo steps, each
    /// committed, until the static equilibrium at `tau` converges. Returns what
    /// [`Self::attempt`] returns for that last static step (corrections and Krylov iterations
    /// summed over the bridge), or `Err(residual)` if the bridge gave up.
    fn bridge(
        &mut self,
        sys: &mut StructuralSystem,
        tau: f64,
    ) -> Result<Result<(usize, usize, f64), f64>, QuasiStaticError> {
        let (easy, hard) = (self.options.easy_iterations, self.options.hard_iterations);
        let mut mu = self.options.bridge_viscosity;
        let cg0 = self.stats.cg_iterations;
        let mut corrections = 0;
        let mut last = f64::INFINITY;
        self.stats.bridges += 1;
        // The jump: the best iterate of the failed static attempt at `tau` becomes the
        // committed state; the pseudo steps then relax it at fixed `tau` (module doc).
        if !self.best_rel.is_finite() {
            return Ok(Err(self.best_rel));
        }
        self.w.qt.copy_from_slice(&self.w.q_best);
        let lambda = self.best_lambda;
        let reaction = self.residual(sys, true, lambda)?;
        if self.options.trace {
            eprintln!(
                "  bridge at {tau:.6}: start from the best static iterate, residual {:.3e}",
                self.relative(reaction)
            );
        }
        self.commit_step(sys, tau, lambda, reaction)?;
        for k in 0..self.options.bridge_max_steps {
            self.set_bridge(Some(mu));
            let pseudo = self.attempt(sys, tau)?;
            self.set_bridge(None);
            match pseudo {
                Ok((it, _, rel)) => {
                    corrections += it;
                    self.stats.bridge_steps += 1;
                    let plain = self.bridge_plain_rel;
                    if self.options.trace {
                        eprintln!(
                            "  bridge at {tau:.6}: pseudo step {} (viscosity {mu:.2e}) in {it}                              corrections, residual {rel:.2e}, plain residual {plain:.3e}",
                            k + 1
                        );
                    }
                    // Try the static equilibrium once the plain residual is small, and every
                    // fifth pseudo step.
                    if plain <= self.options.acceptance_tolerance || (k + 1) % 5 == 0 {
                        match self.attempt(sys, tau)? {
                            Ok((it2, _, rel2)) => {
                                corrections += it2;
                                return Ok(Ok((corrections, self.stats.cg_iterations - cg0, rel2)));
                            }
                            Err(r) => last = r,
                        }
                    }
                    if it <= easy {
                        mu *= 0.5;
                    } else if it >= hard {
                        mu *= 2.0;
                    }
                }
                Err(r) => {
                    last = r;
                    mu *= 4.0;
                }
            }
        }
        Ok(Err(last))
    }

    /// Evaluates the system at the committed state (expanded when condensed), so that what the
    /// caller reads after a failure (displacements, gauges, VTU) is the last converged state and
    /// not the last trial; the facets' committed states are not changed.
    fn show_committed(&mut self, sys: &mut StructuralSystem) -> Result<(), QuasiStaticError> {
        match self.condensation.as_mut() {
            Some((c, _)) => {
                c.expand(&self.q, self.lambda, &mut self.q_expanded);
                sys.trial_residual(&self.q_expanded, self.lambda, &mut self.r_full)?;
            }
            None => {
                sys.trial_residual(&self.q, self.lambda, &mut self.w.r)?;
            }
        }
        Ok(())
    }

    /// Applies rescue `r`, the `k`-th of the list, after `cause` (on top of the earlier ones of
    /// the same failure); the preconditioner is refactored at the next correction.
    fn start_rescue(&mut self, r: Rescue, k: usize, cause: &str) {
        self.stats.rescues += 1;
        self.refactor_pending = true;
        if self.options.trace {
            eprintln!("  rescue {k} after {cause} at {:.6}: {r:?}", self.tau);
        }
        match r {
            Rescue::OtherPrecision => {
                let p = match self.factor.precision() {
                    Precision::F32 => Precision::F64,
                    Precision::F64 => Precision::F32,
                };
                self.factor.set_precision(p);
            }
            Rescue::NoExtrapolation => self.options.extrapolate_predictor = false,
            Rescue::StagnationFallback => self.options.stagnation_fallback = true,
            Rescue::LooseParticles => {
                if self.options.loose_stiffness == 0.0 {
                    self.options.loose_stiffness = DEFAULT_LOOSE_STIFFNESS;
                }
            }
            Rescue::SofteningFloor => {
                self.options.hold_gauge = true;
                self.options.accept_best_iterate = true;
                if self.options.softening_floor == 0.0 {
                    self.options.softening_floor = DEFAULT_SOFTENING_FLOOR;
                }
            }
        }
    }

    /// Back to the user's options `o` after a rescue's span.
    fn end_rescues(&mut self, o: &QuasiStaticOptions) {
        self.factor.set_precision(o.preconditioner_precision);
        self.options.extrapolate_predictor = o.extrapolate_predictor;
        self.options.hold_gauge = o.hold_gauge;
        self.options.accept_best_iterate = o.accept_best_iterate;
        self.options.softening_floor = o.softening_floor;
        self.options.stagnation_fallback = o.stagnation_fallback;
        self.options.loose_stiffness = o.loose_stiffness;
        self.refactor_pending = true;
    }

    fn note_accepted(&mut self, rel: f64) {
        self.stats.worst_accepted_residual = self.stats.worst_accepted_residual.max(rel);
    }

    /// Counts the converged step (corrections, Krylov iterations, residual) just committed and
    /// hands its record to `on_step`; true if [`QuasiStaticOptions::stop_at`] is reached.
    fn deliver(
        &mut self,
        sys: &StructuralSystem,
        (iters, cg, rel): (usize, usize, f64),
        diss_before: f64,
        on_step: &mut impl FnMut(&StepRecord, &StructuralSystem),
    ) -> Result<bool, QuasiStaticError> {
        self.note_accepted(rel);
        self.step += 1;
        self.stats.steps += 1;
        let elastic = sys.model.elastic_energy() + sys.fe_strain_energy()?;
        let diss = sys.model.dissipated_energy();
        let rec = StepRecord {
            step: self.step,
            lambda: self.lambda,
            reaction_n: self.reaction,
            gauges: sys.gauge_values(),
            iterations: iters,
            cg_iterations: cg,
            residual: rel,
            external_work: self.external_work,
            elastic_energy: elastic,
            dissipated_energy: diss,
            step_dissipation: diss - diss_before,
            bridge_work: self.stats.bridge_work,
        };
        on_step(&rec, sys);
        Ok(self
            .options
            .stop_at
            .is_some_and(|(g, v)| rec.gauges.get(g).is_some_and(|x| x.abs() >= v.abs())))
    }

    /// The dynamic bridge after `cause` (a failure with no rescue left); on success the
    /// bridged state is delivered as a step (true: `stop_at` reached), else the error.
    fn run_dynamic_bridge(
        &mut self,
        sys: &mut StructuralSystem,
        cause: QuasiStaticError,
        on_step: &mut impl FnMut(&StepRecord, &StructuralSystem),
    ) -> Result<bool, QuasiStaticError> {
        let diss_before = sys.model.dissipated_energy();
        let (from, steps0) = (self.tau, self.stats.dynamic_bridge_steps);
        if self.options.trace {
            eprintln!("  dynamic bridge after: {cause}");
        }
        let bridged = match self.dynamic_bridge(sys) {
            Err(QuasiStaticError::DynamicBridge { detail }) => {
                // The bridge could not run: the failure it was to pass stays in the message.
                self.show_committed(sys)?;
                return Err(QuasiStaticError::DynamicBridge {
                    detail: format!("{detail}; it was to pass: {cause}"),
                });
            }
            other => other?,
        };
        match bridged {
            Ok(done) => self.deliver(sys, done, diss_before, on_step),
            Err(residual) => {
                self.show_committed(sys)?;
                Err(QuasiStaticError::DynamicBridgeFailed {
                    step: self.step + 1,
                    cause: cause.to_string(),
                    from_mm: from,
                    gauge_mm: self.tau,
                    explicit_steps: self.stats.dynamic_bridge_steps - steps0,
                    residual,
                })
            }
        }
    }

    /// Runs from the current state to the target, calling `on_step` after every converged step
    /// (with the system at that state). Returns the statistics; on
    /// [`QuasiStaticError::NoConvergence`] the converged steps have been delivered already.
    pub fn run(
        &mut self,
        sys: &mut StructuralSystem,
        mut on_step: impl FnMut(&StepRecord, &StructuralSystem),
    ) -> Result<SolverStats, QuasiStaticError> {
        let o = self.options.clone();
        let dir = o.target_mm.signum();
        let mut inc = o.initial_increment_mm;
        let mut consecutive_cuts = 0;
        // The rescues of the current failure (index of the next one), the converged steps
        // since the last rescue, and whether the step in progress is being rescued.
        let mut next_rescue = 0;
        let mut since_rescue = 0;
        let mut rescuing = false;
        // The current crawl: its attempts and the committed gauge at its start.
        let mut crawl = (0usize, self.tau);
        // Krylov iterations counted when the current step's budget started.
        let mut budget_start = self.stats.cg_iterations;
        // Converged steps in a row that left the increment as it was.
        let mut steady = 0usize;
        let mut peak_zone = PeakZone::new(self.tau, self.reaction);
        while dir * (o.target_mm - self.tau) > 1e-12 * o.target_mm.abs() {
            if self.stats.steps >= o.max_steps {
                break;
            }
            // The next stop: the target or the first landing ahead of the committed value.
            let eps = 1e-12 * o.target_mm.abs().max(1e-3);
            let stop = o
                .landings_mm
                .iter()
                .copied()
                .filter(|&l| dir * (l - self.tau) > eps && dir * (o.target_mm - l) > eps)
                .min_by(|a, b| (dir * a).total_cmp(&(dir * b)))
                .unwrap_or(o.target_mm);
            let remaining = dir * (stop - self.tau);
            let step_inc = inc.min(remaining);
            // The step lands on the stop exactly (no accumulated round-off: an output "at CMOD
            // 0.5 mm" must find a step at 0.5 mm).
            let tau = if step_inc >= remaining {
                stop
            } else {
                self.tau + dir * step_inc
            };
            let diss_before = sys.model.dissipated_energy();
            let tau_before = self.tau;
            let mut outcome = self.attempt(sys, tau)?;
            if outcome.is_err()
                && o.bridge_after_cuts > 0
                && consecutive_cuts + 1 >= o.bridge_after_cuts
            {
                // A snap-back (or a kink the corrections cannot pass): bridge it at this target.
                outcome = self.bridge(sys, tau)?;
                if let Err(rel) = outcome {
                    // The pseudo steps are committed: no going back to cut the step.
                    self.show_committed(sys)?;
                    return Err(QuasiStaticError::BridgeFailed {
                        step: self.step + 1,
                        gauge_mm: tau,
                        pseudo_steps: o.bridge_max_steps,
                        residual: rel,
                    });
                }
            }
            // Attempts within the crawl range count toward a crawl, whatever their outcome; a
            // converged step beyond it ends the crawl.
            let tiny = step_inc <= CRAWL_INCREMENT_FACTOR * o.min_increment_mm * (1.0 + 1e-12);
            if tiny {
                if crawl.0 == 0 {
                    crawl.1 = tau_before;
                }
                crawl.0 += 1;
            } else if outcome.is_ok() {
                crawl.0 = 0;
            }
            // A failure with no rescue left: the dynamic bridge's cause, else the run's error.
            let failure = match outcome {
                Ok((iters, cg, rel)) => {
                    consecutive_cuts = 0;
                    budget_start = self.stats.cg_iterations;
                    if rescuing {
                        rescuing = false;
                        self.stats.rescued_steps += 1;
                        self.stats.rescued_by[next_rescue.clamp(1, RESCUE_POSITIONS) - 1] += 1;
                    }
                    // The rescues' span counts steps beyond the crawl range only, so that a
                    // crawl cannot end a span and start the list again.
                    if next_rescue > 0 && !tiny {
                        since_rescue += 1;
                        if since_rescue >= RESCUE_SPAN_STEPS {
                            self.end_rescues(&o);
                            next_rescue = 0;
                        }
                    }
                    if self.deliver(sys, (iters, cg, rel), diss_before, &mut on_step)? {
                        break;
                    }
                    let grown = (inc * 1.5).min(o.max_increment_mm);
                    if iters <= o.easy_iterations {
                        inc = grown;
                        steady = 0;
                    } else if iters >= o.hard_iterations {
                        inc = (inc * 0.6).max(o.min_increment_mm);
                        steady = 0;
                    } else {
                        steady += 1;
                        if o.steady_steps_to_grow > 0 && steady >= o.steady_steps_to_grow {
                            inc = grown;
                            steady = 0;
                        }
                    }
                    if peak_zone.accept(self.tau, self.reaction) && o.peak_increment_ratio > 0.0 {
                        let cap = (o.peak_increment_ratio * self.tau.abs()).max(o.min_increment_mm);
                        inc = inc.min(cap);
                    }
                    if o.crawl_attempts > 0 && crawl.0 >= o.crawl_attempts {
                        let (attempts, from) = crawl;
                        crawl.0 = 0;
                        if let Some(&r) = o.rescues.get(next_rescue) {
                            // As after a failure at the minimum increment (below).
                            next_rescue += 1;
                            since_rescue = 0;
                            self.start_rescue(r, next_rescue, "a crawl");
                            inc = o.initial_increment_mm;
                            consecutive_cuts = 0;
                            budget_start = self.stats.cg_iterations;
                            continue;
                        }
                        Some(QuasiStaticError::Crawl {
                            step: self.step,
                            gauge_mm: self.tau,
                            attempts,
                            advance_mm: (self.tau - from).abs(),
                        })
                    } else {
                        None
                    }
                }
                Err(rel) => {
                    steady = 0;
                    self.stats.cuts += 1;
                    consecutive_cuts += 1;
                    let spent = self.stats.cg_iterations - budget_start;
                    let over_budget = o.step_krylov_budget > 0 && spent >= o.step_krylov_budget;
                    if (over_budget || step_inc <= o.min_increment_mm * (1.0 + 1e-12))
                        && let Some(&r) = o.rescues.get(next_rescue)
                    {
                        // Another iteration path from the same committed state (module doc).
                        next_rescue += 1;
                        since_rescue = 0;
                        rescuing = true;
                        let cause = if over_budget {
                            "the step's Krylov budget used up"
                        } else {
                            "a failure at the minimum increment"
                        };
                        self.start_rescue(r, next_rescue, cause);
                        inc = o.initial_increment_mm;
                        consecutive_cuts = 0;
                        budget_start = self.stats.cg_iterations;
                        continue;
                    }
                    let failure = if over_budget {
                        Some(QuasiStaticError::StepBudget {
                            step: self.step + 1,
                            gauge_mm: self.tau,
                            target_mm: tau,
                            increment_mm: step_inc,
                            krylov_iterations: spent,
                            residual: rel,
                        })
                    } else if step_inc <= o.min_increment_mm * (1.0 + 1e-12) {
                        Some(QuasiStaticError::NoConvergence {
                            step: self.step + 1,
                            gauge_mm: self.tau,
                            target_mm: tau,
                            increment_mm: step_inc,
                            residual: rel,
                            tolerance: o.tolerance,
                        })
                    } else {
                        None
                    };
                    if failure.is_none() {
                        inc = (step_inc * 0.5).max(o.min_increment_mm);
                        // The predictor direction from a failed step is not trusted.
                        self.refactor_pending = true;
                    }
                    failure
                }
            };
            if let Some(err) = failure {
                if !self.dynamic_bridge_left() {
                    self.show_committed(sys)?;
                    return Err(err);
                }
                // No rescue left: the dynamic bridge (module doc of `dynamic_bridge`), then the
                // user's options, the whole rescue list and the first increment again.
                let stop = self.run_dynamic_bridge(sys, err, &mut on_step)?;
                self.end_rescues(&o);
                (next_rescue, since_rescue, rescuing) = (0, 0, false);
                (inc, consecutive_cuts, steady) = (o.initial_increment_mm, 0, 0);
                budget_start = self.stats.cg_iterations;
                crawl = (0, self.tau);
                if stop {
                    break;
                }
            }
        }
        Ok(self.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The peak zone of a load curve sampled like a quasi-static run: the nearly linear rise
    /// is outside, the flattened top and the first softening steps inside, the tail outside.
    #[test]
    fn peak_zone_holds_the_flattened_top_and_not_the_rise_or_the_tail() {
        // P(w) = 3600 (1 - (1 - w/0.1)^2) for w <= 0.1 mm, then a linear drop of 20 kN/mm.
        let load = |w: f64| {
            if w <= 0.1 {
                3600.0 * (1.0 - (1.0 - w / 0.1).powi(2))
            } else {
                3600.0 - 20_000.0 * (w - 0.1)
            }
        };
        let mut zone = PeakZone::new(0.0, 0.0);
        let inside: Vec<(f64, bool)> = (1..=30)
            .map(|k| {
                let w = 0.005 * k as f64;
                (w, zone.accept(w, load(w)))
            })
            .collect();
        for &(w, is_in) in &inside {
            // The secant slope falls below half the first one past w = 0.05 mm; the load is
            // 3 % below the maximum past w = 0.1054 mm.
            let expected = w > 0.0505 && w < 0.1054;
            assert_eq!(is_in, expected, "w = {w} mm");
        }
        // A load of the other sign (a reaction read with its sign) gives the same zone.
        let mut neg = PeakZone::new(0.0, 0.0);
        let mirrored: Vec<bool> = (1..=30)
            .map(|k| neg.accept(0.005 * k as f64, -load(0.005 * k as f64)))
            .collect();
        assert_eq!(mirrored, inside.iter().map(|x| x.1).collect::<Vec<_>>());
        // A repeated control value (no advance) is never in the zone.
        assert!(!zone.accept(0.15, load(0.15)));
    }
    use crate::scenario::Scenario;
    use crate::setup::{BeamTest, build_beam};
    use ldpmf_constitutive::matrix::MatrixParams;
    use ldpmf_geometry::mesostructure::Mesostructure;

    fn small_beam() -> crate::setup::BeamSystem {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let sc = Scenario::from_file(&root.join("data/scenarios/quasi_static_test_beam.ron"))
            .expect("scenario");
        let meso = Mesostructure::generate(&sc.mesostructure_spec()).expect("meso-structure");
        let params = MatrixParams::from_ron_file(&root.join("data/materials/paper_table3.ron"))
            .expect("material");
        let test = BeamTest {
            span_mm: 90.0,
            ..BeamTest::default()
        };
        build_beam(&meso, params, &test).expect("beam")
    }

    #[test]
    fn loose_particles_are_the_nodes_a_correction_throws_far() {
        let b = small_beam();
        let options = QuasiStaticOptions {
            control_gauge: b.cmod,
            loose_stiffness: 1e-2,
            ..Default::default()
        };
        let mut s = QuasiStaticSolver::new(&b.system, options).expect("solver");
        let n = s.q.len();
        // A correction that moves one free LDPM node by 1 mm in y and every other unknown
        // by far less than the cap.
        let (j0, z0) = s.ldpm_unknowns[0];
        let node = z0 / 6;
        let of_node: Vec<usize> = s
            .ldpm_unknowns
            .iter()
            .filter(|(_, z)| z / 6 == node)
            .map(|&(j, _)| j as usize)
            .collect();
        assert_eq!(of_node.len(), 6, "a free node has six unknowns");
        let mut a = vec![1e-4; n];
        let uy = s
            .ldpm_unknowns
            .iter()
            .find(|(_, z)| *z == 6 * node + 1)
            .expect("u_y of the node")
            .0 as usize;
        a[uy] = 1.0;
        let cap = 0.1;
        assert!(s.mark_loose(&a, cap));
        let e = s.stiffness_diagonal.clone();
        for (j, (l, e)) in s.loose.iter().zip(&e).enumerate() {
            let want = if of_node.contains(&j) { 1e-2 * e } else { 0.0 };
            assert_eq!(*l, want, "unknown {j} (node {node}: {of_node:?})");
        }
        assert_eq!(s.loose_count, 6);
        // Thrown again: × 10, up to the elastic diagonal.
        let j0 = j0 as usize;
        assert!(s.mark_loose(&a, cap));
        assert!((s.loose[j0] / e[j0] - 1e-1).abs() < 1e-12);
        let mut more = 0;
        while s.mark_loose(&a, cap) {
            more += 1;
            assert!(more <= 2, "the elastic diagonal is reached after two more");
        }
        assert_eq!(s.loose[j0], e[j0], "nothing left to stiffen");
        assert_eq!(s.loose_count, 6);
        assert_eq!(s.stats.loose_unknowns_max, 6);
        // Below the cap nothing is marked; with the option off neither.
        a[uy] = 0.05;
        s.loose.fill(0.0);
        s.loose_count = 0;
        assert!(!s.mark_loose(&a, cap));
        a[uy] = 1.0;
        s.options.loose_stiffness = 0.0;
        assert!(!s.mark_loose(&a, cap));
        assert!(s.loose.iter().all(|&l| l == 0.0));
    }
}

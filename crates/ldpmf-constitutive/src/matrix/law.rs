//! The facet update of the LDPM matrix law (formulation.md §3.1-3.3, §3.5).
//!
//! Details formulation.md leaves implicit follow the Abaqus VUEL of the Cusatis group
//! (`umatLDPM`, 2020 version), read for understanding; see docs/design/matrix-law.md for the list
//! of choices.

use super::constants::FacetConstants;
use super::params::MatrixParams;
use super::state::{FacetState, FacetStrain, FacetStress, FacetUpdate};

/// Advances one facet by the strain increment `d_eps` (dimensionless) given the
/// tetrahedron's total volumetric strain `eps_v` = (V - V0)/(3 V0) at the end of the increment
/// (formulation §2). Pure, allocation-free.
///
/// * eps_N > [`EPS_N_ZERO`] (after the increment): tension and shear, formulation §3.2 — effective stress
///   sigma = min(sigma_bt, max(0, sigma_old + E0 (chi - chi_old))) projected back with
///   sigma_N = sigma eps_N/chi, sigma_{M,L} = alpha sigma eps_{M,L}/chi.
/// * eps_N <= [`EPS_N_ZERO`]: compression and friction, formulation §3.3 — normal stress bounded by the
///   pore-collapse/hardening boundary, shear by the frictional boundary (radial return).
/// * The dissipated energy increment (§3.5) is the trapezoidal work on the inelastic strain
///   increment, 0.5 (sigma + sigma_old) . (d eps - d sigma / E).
/// * Elastic mode ([`MatrixParams::is_elastic`]): sigma += diag(E0, E_T, E_T) d eps.
/// * An increment across eps_N = 0 (crack closing or opening) is split at the crossing, the
///   part on each side going through its own branch, so that the result does not depend on
///   where the step boundaries fall (the VUEL, with its tiny explicit steps, does not split).
/// * A facet on the elastic line that stays inside the elastic domain ([`elastic_line_update`])
///   gets sigma = diag(E0, E_T, E_T) eps in total form and no dissipation: what the branches
///   above give in exact arithmetic, without their square roots (most facets of a specimen,
///   most of the time).
/// * A softened facet in tension whose elastic trial lies below a cheap lower bound of its
///   boundary (unloading or reloading inside the envelope) skips the boundary's `asin`,
///   `powf` and `exp`, with the same bits (docs/design/matrix-law.md, decision 15).
#[inline]
pub fn update(
    params: &MatrixParams,
    c: &FacetConstants,
    state: &FacetState,
    d_eps: FacetStrain,
    eps_v: f64,
) -> FacetUpdate {
    if !params.is_elastic()
        && let Some(up) = elastic_line_update(params, c, state, state.strain + d_eps)
    {
        return up;
    }
    update_branches(params, c, state, d_eps, eps_v)
}

/// [`update`] without the elastic-line short cut: the branches of the law.
#[inline(always)]
fn update_branches(
    params: &MatrixParams,
    c: &FacetConstants,
    state: &FacetState,
    d_eps: FacetStrain,
    eps_v: f64,
) -> FacetUpdate {
    let n_new = state.strain.n + d_eps.n;
    let open_old = state.strain.n > EPS_N_ZERO;
    let open_new = n_new > EPS_N_ZERO;
    if open_old != open_new && !params.is_elastic() {
        return update_crossing(params, c, state, d_eps, eps_v, open_old, open_new);
    }
    update_single(params, c, state, d_eps, eps_v, open_new)
}

/// An increment that crosses eps_N = 0 (rare: a crack closing or opening), kept out of line so
/// that [`update`] stays small enough to inline into the caller's loop.
#[cold]
#[inline(never)]
fn update_crossing(
    params: &MatrixParams,
    c: &FacetConstants,
    state: &FacetState,
    d_eps: FacetStrain,
    eps_v: f64,
    open_old: bool,
    open_new: bool,
) -> FacetUpdate {
    let n_old = state.strain.n;
    let n_new = n_old + d_eps.n;
    // Fraction of the increment that brings eps_N to zero.
    let f = n_old / (n_old - n_new);
    if f >= 1.0 {
        // eps_N ends within round-off of zero without crossing it: stay on the old side.
        return update_single(params, c, state, d_eps, eps_v, open_old);
    }
    if f > 0.0 {
        let first = FacetStrain::new(-n_old, f * d_eps.m, f * d_eps.l);
        let rest = FacetStrain::new(d_eps.n + n_old, d_eps.m - first.m, d_eps.l - first.l);
        // The first part ends exactly at eps_N = 0 and stays in the branch it started in.
        let a = update_single(params, c, state, first, eps_v, open_old);
        let mut b = update_single(params, c, &a.state, rest, eps_v, open_new);
        b.dissipation += a.dissipation;
        return b;
    }
    update_single(params, c, state, d_eps, eps_v, open_new)
}

/// Relative tolerance of "sigma = E eps" in [`on_elastic_line`]: far above the round-off of an
/// elastic history (a few ulps per step), far below any damage, slip or compaction.
pub const ELASTIC_LINE_TOLERANCE: f64 = 1e-12;

/// True when the facet's strength and friction parameters admit the elastic-line short cut
/// (the conditions of [`elastic_line_update`] that do not depend on the state):
/// c = alpha/r_st'^2 <= 1/2, so that the tension-shear strength sigma_0(omega) >= sigma_t at
/// every omega (formulation §3.2: then 2 chi >= G, see [`tension_shear`]); sqrt(alpha) sigma_t <
/// sigma_s, so that a shear strain inside the tensile limit, sqrt(alpha) E0 eps_T <= sigma_t,
/// stays below the cohesion in compression (and its r_s softening has not started);
/// mu_0 >= mu_inf >= 0 (validated parameters), so that friction only adds strength.
#[inline(always)]
fn elastic_short_cut_admitted(params: &MatrixParams, c: &FacetConstants) -> bool {
    let sigma_t = c.sigma_t();
    let sigma_s = params.r_st * params.sigma_t;
    (c.inv_ratio_sq() <= 0.5)
        & (params.alpha * sigma_t * sigma_t < sigma_s * sigma_s)
        & (params.mu_inf >= 0.0)
        & (params.mu_0 >= params.mu_inf)
}

/// A state on the elastic line of the law (formulation.md §3): it never reached the tensile
/// strength, chi_max E0 <= sigma_t of the facet, and its stress is diag(E0, E_T, E_T) times its
/// strain within [`ELASTIC_LINE_TOLERANCE`] (relative, with an absolute floor of that fraction
/// of sigma_t for components near zero), so no slip or pore collapse moved it off the line. With
/// [`elastic_short_cut_admitted`] parameters false when c = alpha/r_st'^2 > 1/2 (sigma_0(omega)
/// may then fall below sigma_t). Its tangent is then diag(E0, E_T, E_T) exactly.
///
/// The dissipated energy is not a test: on the elastic line the trapezoidal dissipation of the
/// branches is a round-off of either sign, not zero.
#[inline]
pub fn on_elastic_line(params: &MatrixParams, c: &FacetConstants, state: &FacetState) -> bool {
    let sigma_t = c.sigma_t();
    if c.inv_ratio_sq() > 0.5 {
        return false;
    }
    let chi_max2 = state.eps_n_max * state.eps_n_max + params.alpha * state.eps_t_max_sq;
    // `<=` is false for a NaN history: not on the line.
    let within_strength = chi_max2 * params.e0 * params.e0 <= sigma_t * sigma_t;
    within_strength && stress_on_line(params, sigma_t, &state.stress, &state.strain)
}

#[inline(always)]
fn stress_on_line(
    params: &MatrixParams,
    sigma_t: f64,
    stress: &FacetStress,
    strain: &FacetStrain,
) -> bool {
    let floor = ELASTIC_LINE_TOLERANCE * sigma_t;
    let on = |sig: f64, eps: f64, e: f64| {
        let lin = e * eps;
        (sig - lin).abs() <= ELASTIC_LINE_TOLERANCE * lin.abs().max(sig.abs()) + floor
    };
    let e_t = params.alpha * params.e0;
    on(stress.n, strain.n, params.e0) && on(stress.m, strain.m, e_t) && on(stress.l, strain.l, e_t)
}

/// The elastic-line short cut of [`update`], with the new *total* strain `strain`: for callers
/// that run it first over many facets and [`update`] only where it gives `None` (the same
/// result as [`update`] either way, to round-off; a loop without the branches' code in it
/// compiles to much faster code). `Some` when the parameters admit it
/// ([`elastic_short_cut_admitted`]), the old state lies exactly on the elastic line (stress =
/// diag(E0, E_T, E_T) strain to the last bit, which this function's own results do; states
/// the branches computed go on through the branches) and the increment stays inside the
/// elastic domain:
///
/// * the new history maxima keep chi_max E0 <= sigma_t: in tension the boundary is
///   sigma_0(omega) >= sigma_t >= E0 chi (no softening, and the k_t rule cannot act, since
///   chi > 0 >= k_t (chi_max - sigma_0/E0)); in compression the shear strain is inside the
///   cohesion (see [`elastic_short_cut_admitted`]);
/// * E0 eps_N >= -sigma_c0 at both ends of the increment (no pore collapse; eps_N along the
///   increment lies between them);
///
/// Then every branch of the law gives sigma = diag(E0, E_T, E_T) eps in exact arithmetic, which
/// this returns in total form (no drift of old + increment), with no dissipation. `None`
/// otherwise: the caller runs the branches. One exception, on purpose: for 0 < eps_N <=
/// [`EPS_N_ZERO`], the band in which the branches count round-off strains as closed and give
/// sigma_N = min(0, sigma_N,old + E0 d eps_N), this keeps sigma_N = E0 eps_N, which differs by
/// at most E0 [`EPS_N_ZERO`] (1e-11 MPa for E0 = 50 GPa). Without it, the round-off strains
/// of a wave front arriving at a facet at rest (1e-27 and the like) would put the facet's
/// stress off the line for good, and most facets would leave the short cut in the first steps.
#[inline(always)]
pub fn elastic_line_update(
    params: &MatrixParams,
    c: &FacetConstants,
    state: &FacetState,
    strain: FacetStrain,
) -> Option<FacetUpdate> {
    elastic_line_update_within(params, ElasticLimit::new(params, c), state, strain)
}

/// What the elastic-line short cut needs of a facet's [`FacetConstants`], in 8 bytes instead
/// of 40: the facet's tensile strength sigma_t (MPa) when its parameters admit the short cut
/// ([`elastic_short_cut_admitted`]), NaN when they do not (every comparison with NaN is false,
/// so the short cut then declines). A sweep over many facets that keeps these in their own
/// array streams 8 bytes per facet for the facets on the elastic line (most of them) and
/// touches the constants only for the others (docs/performance.md, "A leaner facet layout").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticLimit {
    /// sigma_t of the facet, MPa, or NaN when the short cut is not admitted.
    sigma_t: f64,
}

impl ElasticLimit {
    /// The limit of a facet with constants `c` under `params`.
    #[inline]
    pub fn new(params: &MatrixParams, c: &FacetConstants) -> Self {
        let sigma_t = if elastic_short_cut_admitted(params, c) {
            c.sigma_t()
        } else {
            f64::NAN
        };
        Self { sigma_t }
    }

    /// True when the facet's parameters admit the short cut.
    #[inline]
    pub fn admitted(self) -> bool {
        !self.sigma_t.is_nan()
    }
}

/// [`elastic_line_update`] from the facet's [`ElasticLimit`] instead of its constants: the same
/// decisions and the same bits (the limit holds the sigma_t the test compares with, or NaN
/// where the parameters do not admit the short cut).
#[inline(always)]
pub fn elastic_line_update_within(
    params: &MatrixParams,
    limit: ElasticLimit,
    state: &FacetState,
    strain: FacetStrain,
) -> Option<FacetUpdate> {
    let e0 = params.e0;
    let (old, old_strain) = (&state.stress, &state.strain);
    // Decided first, with its own branch: a cracked, crushed or slipped facet is off the line
    // in sigma_N, so the branches' callers pay one product and one comparison here.
    if old.n != e0 * old_strain.n {
        return None;
    }
    let e_t = params.alpha * e0;
    let sigma_t = limit.sigma_t;
    let eps_t2 = strain.m * strain.m + strain.l * strain.l;
    let eps_n_max = state.eps_n_max.max(strain.n);
    let eps_t_max_sq = state.eps_t_max_sq.max(eps_t2);
    let chi_max2 = eps_n_max * eps_n_max + params.alpha * eps_t_max_sq;
    let lowest_n = state.strain.n.min(strain.n);
    // `&`, not `&&`: the tests are cheap and almost always all true; one branch. A NaN limit
    // (short cut not admitted) fails the first.
    let inside = (chi_max2 * e0 * e0 <= sigma_t * sigma_t)
        & (e0 * lowest_n >= -params.sigma_c0)
        & (old.m == e_t * old_strain.m)
        & (old.l == e_t * old_strain.l);
    if !inside {
        return None;
    }
    Some(FacetUpdate {
        state: FacetState {
            strain,
            stress: FacetStress::new(e0 * strain.n, e_t * strain.m, e_t * strain.l),
            eps_n_max,
            eps_t_max_sq,
            dissipated: state.dissipated,
        },
        dissipation: 0.0,
    })
}

/// Normal strains at or below this (machine epsilon, 2.2e-16) count as closed: the
/// compression-friction branch applies (as in the VUEL, which zeroes |eps_N| < EPSILON), so that
/// round-off around eps_N = 0 does not switch the facet into the tension branch.
pub const EPS_N_ZERO: f64 = f64::EPSILON;

/// One increment through one branch: tension-shear if `tension`, else compression-friction.
/// Out of line on purpose: measured (docs/design/matrix-law.md, Performance) 10-15 % faster on
/// the tension and compression bench paths than with `#[inline(always)]`.
#[inline(never)]
fn update_single(
    params: &MatrixParams,
    c: &FacetConstants,
    state: &FacetState,
    d_eps: FacetStrain,
    eps_v: f64,
    tension: bool,
) -> FacetUpdate {
    let e0 = params.e0;
    let alpha = params.alpha;
    let old = state.stress;
    let strain = state.strain + d_eps;
    // eps_T^2 = eps_M^2 + eps_L^2; eps_T itself only when its maximum grows.
    let eps_t2 = strain.m * strain.m + strain.l * strain.l;
    let eps_n_max = state.eps_n_max.max(strain.n);
    let eps_t_max_sq = state.eps_t_max_sq.max(eps_t2);

    if params.is_elastic() {
        let e_t = alpha * e0;
        let stress = FacetStress::new(
            old.n + e0 * d_eps.n,
            old.m + e_t * d_eps.m,
            old.l + e_t * d_eps.l,
        );
        return FacetUpdate {
            state: FacetState {
                strain,
                stress,
                eps_n_max,
                eps_t_max_sq,
                ..*state
            },
            dissipation: 0.0,
        };
    }

    // Two divisions per call, off the critical path (caching them in FacetConstants was
    // measured: no gain, 16 more bytes per facet).
    let inv_e0 = 1.0 / e0;
    let inv_alpha = 1.0 / alpha;
    let (stress, dissipation) = if tension {
        tension_shear::<true>(
            params,
            c,
            state,
            &strain,
            d_eps,
            eps_t2,
            eps_n_max,
            eps_t_max_sq,
            inv_e0,
            inv_alpha,
        )
    } else {
        let (stress, inv_e_n) = compression_friction(
            params,
            &old,
            &strain,
            d_eps,
            eps_v,
            eps_n_max,
            eps_t_max_sq,
            inv_e0,
            inv_alpha,
        );
        let d = trapezoidal_dissipation(&stress, &old, d_eps, inv_e_n, inv_e0 * inv_alpha);
        (stress, d)
    };

    FacetUpdate {
        state: FacetState {
            strain,
            stress,
            eps_n_max,
            eps_t_max_sq,
            dissipated: state.dissipated + dissipation,
        },
        dissipation,
    }
}

/// Dissipated energy of one increment per unit facet volume, MPa (formulation §3.5): the
/// trapezoidal work on the inelastic strain increment, 0.5 (sigma + sigma_old) . (d eps -
/// d sigma / E) with E = (E_N, E_T, E_T) given as reciprocals `inv_e_n`, `inv_e_t` (1/MPa).
#[inline(always)]
fn trapezoidal_dissipation(
    stress: &FacetStress,
    old: &FacetStress,
    d_eps: FacetStrain,
    inv_e_n: f64,
    inv_e_t: f64,
) -> f64 {
    let d_in_n = d_eps.n - (stress.n - old.n) * inv_e_n;
    let d_in_m = d_eps.m - (stress.m - old.m) * inv_e_t;
    let d_in_l = d_eps.l - (stress.l - old.l) * inv_e_t;
    0.5 * ((stress.n + old.n) * d_in_n + (stress.m + old.m) * d_in_m + (stress.l + old.l) * d_in_l)
}

/// Strength of the tension-shear boundary at coupling angle omega, sigma_0(omega), MPa
/// (formulation §3.2), written with sin w = eps_N/chi and cos^2 w = alpha eps_T^2/chi^2 and in
/// the cancellation-free form sigma_t 2 / (sin w + sqrt(sin^2 w + 4 c cos^2 w)), which equals
/// sigma_t [-sin w + sqrt(sin^2 w + 4 c cos^2 w)] / (2 c cos^2 w), c = alpha / r_st^2.
/// `sin_w > 0` (tension) is required.
#[inline]
pub fn tensile_strength_at(c: &FacetConstants, sin_w: f64, cos2_w: f64) -> f64 {
    let k = c.inv_ratio_sq() * cos2_w;
    if k == 0.0 {
        return c.sigma_t(); // pure tension, sin w = 1
    }
    c.sigma_t() * 2.0 / (sin_w + (sin_w * sin_w + 4.0 * k).sqrt())
}

/// Tension-shear branch, eps_N > 0 (formulation §3.2). Returns the new stresses and the
/// dissipation of the increment per unit facet volume (MPa).
///
/// Division- and root-lean form of §3.2 (same equations): with chi = sqrt(eps_N^2 + alpha
/// eps_T^2) and G = eps_N + sqrt(eps_N^2 + 4 c alpha eps_T^2), c = alpha/r^2,
/// sigma_0 = 2 sigma_t chi / G and 1/sigma_0 = G / (2 sigma_t chi) (this is
/// [`tensile_strength_at`] multiplied through by chi). omega = atan(eps_N/(sqrt(alpha) eps_T))
/// is taken as asin(sin w) for omega <= pi/4 and pi/2 - asin(cos w) above, sin w = eps_N/chi,
/// cos w = sqrt(alpha) eps_T/chi (exact identities; each asin argument is <= 1/sqrt(2), where
/// asin is well conditioned).
///
/// With `BOUNDARY_LOWER_BOUND` (always, but in the test that checks it), a softened facet whose
/// elastic trial lies below [`softened_boundary_lower_bound`] skips the boundary's `asin`, `powf` and `exp`:
/// the boundary cannot bind there, so the result is the same to the bit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tension_shear<const BOUNDARY_LOWER_BOUND: bool>(
    params: &MatrixParams,
    c: &FacetConstants,
    state: &FacetState,
    strain: &FacetStrain,
    d_eps: FacetStrain,
    eps_t2: f64,
    eps_n_max: f64,
    eps_t_max_sq: f64,
    inv_e0: f64,
    inv_alpha: f64,
) -> (FacetStress, f64) {
    let e0 = params.e0;
    let alpha = params.alpha;
    let eps_n = strain.n;
    let alpha_eps_t2 = alpha * eps_t2;
    // Same expression as chi_old (FacetStrain::effective): a zero increment must give
    // chi - chi_old = 0 exactly, not a round-off that E0 amplifies.
    let chi = (eps_n * eps_n + alpha_eps_t2).sqrt();
    if chi.is_nan() || chi <= 0.0 {
        // eps_N so small that chi underflows: the facet carries nothing.
        let d = trapezoidal_dissipation(
            &FacetStress::ZERO,
            &state.stress,
            d_eps,
            inv_e0,
            inv_e0 * inv_alpha,
        );
        return (FacetStress::ZERO, d);
    }
    let inv_chi = 1.0 / chi;
    let chi_old = state.strain.effective(alpha);
    let chi_max = (eps_n_max * eps_n_max + alpha * eps_t_max_sq).sqrt();

    // Strength sigma_0(omega) and its reciprocal.
    let (s0, inv_s0) = if alpha_eps_t2 == 0.0 {
        (c.sigma_t(), c.inv_sigma_t()) // pure tension, sin w = 1
    } else {
        let g = eps_n + (eps_n * eps_n + 4.0 * c.inv_ratio_sq() * alpha_eps_t2).sqrt();
        let s0 = 2.0 * c.sigma_t() * chi / g;
        (s0, g * inv_chi * (0.5 * c.inv_sigma_t()))
    };

    let old = &state.stress;
    let s_t2 = old.m * old.m + old.l * old.l;
    let sigma_old2 = old.n * old.n + s_t2 * inv_alpha;
    let sigma_old = sigma_old2.sqrt();
    let trial = (sigma_old + e0 * (chi - chi_old)).max(0.0);

    // Boundary sigma_bt = s0 exp(-H0 <chi_max - s0/E0> / s0).
    let excess = chi_max - s0 * inv_e0;
    let mut bound = if excess <= 0.0 {
        s0
    } else if BOUNDARY_LOWER_BOUND
        && params.k_t == 0.0
        && trial <= softened_boundary_lower_bound(params, c, s0, inv_s0, excess, inv_alpha)
    {
        // min(sigma_bt, trial) = trial: the boundary is not needed (k_t = 0: no unloading
        // rule reads it).
        #[cfg(test)]
        tests::LOWER_BOUND_TAKEN.with(|n| n.set(n.get() + 1));
        trial
    } else {
        // (2 omega / pi)^n_t with omega in (0, pi/2].
        let h_s_alpha = params.r_s * e0 * inv_alpha;
        let weight = if alpha_eps_t2 == 0.0 || params.n_t == 0.0 {
            1.0
        } else {
            let two_omega_over_pi = if eps_n * eps_n <= alpha_eps_t2 {
                (eps_n * inv_chi).asin() * std::f64::consts::FRAC_2_PI
            } else {
                1.0 - (alpha_eps_t2.sqrt() * inv_chi).asin() * std::f64::consts::FRAC_2_PI
            };
            two_omega_over_pi.powf(params.n_t)
        };
        let h0 = h_s_alpha + (c.h_t() - h_s_alpha) * weight;
        s0 * (-h0 * excess * inv_s0).exp()
    };
    // Tensile unloading rule (k_t): below k_t (chi_max - sigma_bt/E0) the boundary vanishes.
    if params.k_t > 0.0 && chi <= params.k_t * (chi_max - bound * inv_e0) {
        bound = 0.0;
    }
    let sigma = bound.min(trial);
    let f = sigma * inv_chi;
    // Dissipation (formulation §3.5): `trapezoidal_dissipation` expanded as
    // 0.5 (s + s_old).d eps - 0.5 (s.s/E - s_old.s_old/E), E = (E0, E_T, E_T), and written for
    // s = f (eps_N, alpha eps_M, alpha eps_L): s.d eps = f (eps_N d eps_N + alpha (eps_M d eps_M
    // + eps_L d eps_L)) and s.s/E = sigma^2/E0 (s_old.s_old/E = sigma_old^2/E0). Same value up
    // to round-off; only three operations follow sigma (the end of the critical path).
    let a = eps_n * d_eps.n + alpha * (strain.m * d_eps.m + strain.l * d_eps.l);
    let b = old.n * d_eps.n + old.m * d_eps.m + old.l * d_eps.l + sigma_old2 * inv_e0;
    let dissipation = 0.5 * ((f * a + b) - sigma * sigma * inv_e0);
    (
        FacetStress::new(f * eps_n, alpha * f * strain.m, alpha * f * strain.l),
        dissipation,
    )
}

/// A lower bound of the softened tensile boundary sigma_bt = s0 exp(-H0 excess / s0), MPa, for
/// `excess` = chi_max - s0/E0 > 0, that needs no `asin`, `powf` or `exp`
/// (docs/design/matrix-law.md, decision 15):
///
/// * H0 = H_s/alpha + (H_t - H_s/alpha) (2 omega/pi)^n_t lies between H_s/alpha and H_t (the
///   weight is in [0, 1]), so H0 <= H_max = max(H_t, H_s/alpha) and x = H_max excess / s0 >= the
///   exponent's argument;
/// * (1 - x/8)^8 <= exp(-x) for 0 <= x <= 8 (8 ln(1 - x/8) <= -x), and 0 beyond;
/// * the factor 1 - 1e-12 covers the round-off of both sides (a few tens of ulps at most, the
///   exponent's argument being below 8 wherever the bound is not 0), so the computed bound is
///   below the computed boundary.
///
/// A trial stress at or below it is therefore below sigma_bt, and min(sigma_bt, trial) = trial.
#[inline(always)]
fn softened_boundary_lower_bound(
    params: &MatrixParams,
    c: &FacetConstants,
    s0: f64,
    inv_s0: f64,
    excess: f64,
    inv_alpha: f64,
) -> f64 {
    let h_max = c.h_t().max(params.r_s * params.e0 * inv_alpha);
    let y = (1.0 - 0.125 * h_max * excess * inv_s0).max(0.0);
    let y2 = y * y;
    let y4 = y2 * y2;
    s0 * (y4 * y4) * (1.0 - 1e-12)
}

/// Compression-friction branch, eps_N <= 0 (formulation §3.3). Returns the new stresses and
/// the reciprocal of the normal modulus used (E0, or E_d after densification).
///
/// Two exact short cuts: sigma_bc >= sigma_c0 (validated parameters: H_c >= 0,
/// kappa_c0 >= 1), so it is evaluated only when the elastic trial passes -sigma_c0; and the
/// frictional part of sigma_bs is >= 0 (mu_0 >= mu_inf >= 0, checked here), so a shear trial
/// inside the cohesion needs no friction exponential.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn compression_friction(
    params: &MatrixParams,
    old: &FacetStress,
    strain: &FacetStrain,
    d_eps: FacetStrain,
    eps_v: f64,
    eps_n_max: f64,
    eps_t_max_sq: f64,
    inv_e0: f64,
    inv_alpha: f64,
) -> (FacetStress, f64) {
    let e0 = params.e0;
    let e_t = params.alpha * e0;
    let sigma_c0 = params.sigma_c0;

    // Normal stress: pore collapse and compaction boundary sigma_bc.
    let (e_n, inv_e_n) = if old.n < -sigma_c0 {
        let e_d = params.e_d_ratio * e0;
        (e_d, 1.0 / e_d)
    } else {
        (e0, inv_e0)
    };
    let trial_n = old.n + e_n * d_eps.n;
    let sigma_n = if trial_n < -sigma_c0 {
        trial_n.max(-compressive_boundary_with(params, inv_e0, strain.n, eps_v))
    } else {
        trial_n.min(0.0)
    };

    // Shear: cohesive part (softened with r_s > 0, VUEL) plus friction.
    let sigma_s = params.r_st * params.sigma_t;
    let cohesion = if params.r_s > 0.0 {
        let chi_max2 = eps_n_max * eps_n_max + params.alpha * eps_t_max_sq;
        let excess = (chi_max2 * inv_alpha).sqrt() - sigma_s / e_t;
        if excess < 0.0 {
            sigma_s
        } else {
            sigma_s * (-params.r_s * e0 * excess / sigma_s).exp()
        }
    } else {
        sigma_s
    };
    let mut sigma_m = old.m + e_t * d_eps.m;
    let mut sigma_l = old.l + e_t * d_eps.l;
    let trial = (sigma_m * sigma_m + sigma_l * sigma_l).sqrt();
    // The frictional gain is >= 0 for mu_0 >= mu_inf >= 0 (validated parameters): a trial
    // inside the cohesion needs no friction exponential.
    if trial > cohesion || params.mu_inf < 0.0 || params.mu_0 < params.mu_inf {
        // 1/|trial| is computed while the friction exponential runs (off the critical path).
        let inv_trial = 1.0 / trial;
        let bound_t = cohesion + friction_gain(params, 1.0 / params.sigma_n0, sigma_n);
        if trial > bound_t {
            let scale = bound_t * inv_trial;
            sigma_m *= scale;
            sigma_l *= scale;
        }
    }
    (FacetStress::new(sigma_n, sigma_m, sigma_l), inv_e_n)
}

/// Magnitude of the compressive boundary sigma_bc, MPa (formulation §3.3), for the facet's
/// normal strain `eps_n` and the tetrahedron's volumetric strain `eps_v`:
/// sigma_c0 up to -eps_DV = eps_c0, linear hardening with H_c up to eps_c1 = kappa_c0 eps_c0,
/// exponential beyond. H_c depends on r_DV, the deviatoric-to-volumetric strain ratio.
#[inline]
pub fn compressive_boundary(params: &MatrixParams, eps_n: f64, eps_v: f64) -> f64 {
    compressive_boundary_with(params, 1.0 / params.e0, eps_n, eps_v)
}

/// [`compressive_boundary`] with 1/E0 given (the law passes the cached value; same bits).
/// H_c = (H_c0 - H_c1)/(1 + kappa_c2 <r_DV - kappa_c1>) + H_c1 with r_DV = |eps_D|/q,
/// q = eps_V0 - eps_V (eps_V < 0) or eps_V0, is evaluated with one division as
/// (H_c0 - H_c1) q / (q + kappa_c2 (|eps_D| - kappa_c1 q)) + H_c1, and only beyond the plateau.
#[inline(always)]
fn compressive_boundary_with(params: &MatrixParams, inv_e0: f64, eps_n: f64, eps_v: f64) -> f64 {
    let e0 = params.e0;
    let sigma_c0 = params.sigma_c0;
    let eps_d = eps_n - eps_v;
    let eps_dv = eps_v + params.beta * eps_d;
    let eps_c0 = sigma_c0 * inv_e0;
    let y = -eps_dv;
    if y <= eps_c0 {
        return sigma_c0;
    }
    let eps_c1 = params.kappa_c0 * eps_c0;
    let eps_v0 = params.kappa_c3 * eps_c0;
    let q = if eps_v < 0.0 { eps_v0 - eps_v } else { eps_v0 };
    let over = eps_d.abs() - params.kappa_c1 * q;
    let h_c0 = params.h_c0_ratio * e0;
    let h_c1 = params.h_c1_ratio * e0;
    let h_c = if over > 0.0 {
        (h_c0 - h_c1) * q / (q + params.kappa_c2 * over) + h_c1
    } else {
        (h_c0 - h_c1) + h_c1
    };
    if y <= eps_c1 {
        sigma_c0 + (y - eps_c0) * h_c
    } else {
        let sigma_c1 = sigma_c0 + (eps_c1 - eps_c0) * h_c;
        sigma_c1 * ((y - eps_c1) * h_c / sigma_c1).exp()
    }
}

/// Frictional shear boundary sigma_bs, MPa (formulation §3.3), for the (new) normal stress
/// `sigma_n` <= 0 and r_s = 0: sigma_s + (mu_0 - mu_inf) sigma_N0 - mu_inf sigma_N -
/// (mu_0 - mu_inf) sigma_N0 exp(sigma_N / sigma_N0).
#[inline]
pub fn friction_boundary(params: &MatrixParams, sigma_n: f64) -> f64 {
    params.r_st * params.sigma_t + friction_gain(params, 1.0 / params.sigma_n0, sigma_n)
}

/// The frictional part of sigma_bs, MPa: (mu_0 - mu_inf) sigma_N0 (1 - exp(sigma_N/sigma_N0))
/// - mu_inf sigma_N (>= 0 for sigma_N <= 0), with `inv_sigma_n0` = 1/sigma_N0 (1/MPa).
#[inline(always)]
fn friction_gain(params: &MatrixParams, inv_sigma_n0: f64, sigma_n: f64) -> f64 {
    let d_mu = params.mu_0 - params.mu_inf;
    let s_n0 = params.sigma_n0;
    d_mu * s_n0 * (1.0 - (sigma_n * inv_sigma_n0).exp()) - params.mu_inf * sigma_n
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn paper() -> MatrixParams {
        MatrixParams::from_ron_str(include_str!("../../../../data/materials/paper_table3.ron"))
            .expect("paper_table3.ron parses")
    }

    /// Drives one facet from the virgin state along `path` (total strains) with [`update`].
    fn drive(p: &MatrixParams, c: &FacetConstants, path: &[[f64; 3]]) -> Vec<FacetState> {
        let mut s = FacetState::default();
        path.iter()
            .map(|e| {
                let d = FacetStrain::new(e[0] - s.strain.n, e[1] - s.strain.m, e[2] - s.strain.l);
                s = update(p, c, &s, d, 0.0).state;
                s
            })
            .collect()
    }

    /// An elastic cycle with shear, through compression and back, takes the short cut at every
    /// increment (no dissipation at all, not even round-off) and stays on the elastic line; a
    /// cracked facet and a facet that slipped in compression leave it.
    #[test]
    fn elastic_line_holds_along_an_elastic_cycle_and_not_after_cracking_or_slip() {
        let p = paper();
        let c = FacetConstants::new(&p, 10.0);
        let e_lim = c.sigma_t() / p.e0;
        let elastic_path: Vec<[f64; 3]> = (0..200)
            .map(|k| {
                let t = k as f64 / 199.0 * std::f64::consts::TAU;
                [
                    0.6 * e_lim * t.sin(),
                    0.3 * e_lim * (1.3 * t).cos(),
                    0.2 * e_lim * t.cos(),
                ]
            })
            .collect();
        let mut s = FacetState::default();
        for (k, e) in elastic_path.iter().enumerate() {
            let d = FacetStrain::new(e[0] - s.strain.n, e[1] - s.strain.m, e[2] - s.strain.l);
            assert!(
                elastic_line_update(&p, &c, &s, s.strain + d).is_some(),
                "increment {k} left the short cut: {s:?}"
            );
            s = update(&p, &c, &s, d, 0.0).state;
            assert_eq!(s.dissipated, 0.0, "increment {k}");
            assert!(on_elastic_line(&p, &c, &s), "increment {k}: {s:?}");
        }
        // Past the tensile strength, then unloaded to half: damaged.
        let cracked = drive(&p, &c, &[[2.0 * e_lim, 0.0, 0.0], [1.0 * e_lim, 0.0, 0.0]]);
        assert!(cracked.iter().all(|s| !on_elastic_line(&p, &c, s)));
        assert!(cracked[1].stress.n < 0.9 * p.e0 * cracked[1].strain.n);
        // Strong compression with a large shear: the frictional slip leaves the line.
        let slipped = drive(
            &p,
            &c,
            &[[-2.0 * e_lim, 0.0, 0.0], [-2.0 * e_lim, 40.0 * e_lim, 0.0]],
        );
        assert!(!on_elastic_line(&p, &c, &slipped[1]), "{:?}", slipped[1]);
        // Pore collapse: beyond sigma_c0 in compression, then back.
        let e_c = p.sigma_c0 / p.e0;
        let collapsed = drive(&p, &c, &[[-3.0 * e_c, 0.0, 0.0], [-0.5 * e_c, 0.0, 0.0]]);
        assert!(
            !on_elastic_line(&p, &c, &collapsed[1]),
            "{:?}",
            collapsed[1]
        );
    }

    /// Round-off strains of a facet at rest (a wave front arriving: 1e-27) fall in the closed
    /// band 0 < eps_N <= EPS_N_ZERO, where the branches give sigma_N = 0. The short cut keeps
    /// sigma_N = E0 eps_N (within E0 EPS_N_ZERO of the branches), so the facet stays on it for
    /// the loading that follows.
    #[test]
    fn round_off_strains_of_a_facet_at_rest_keep_it_on_the_short_cut() {
        let p = paper();
        let c = FacetConstants::new(&p, 10.0);
        let rest = FacetState::default();
        let tiny = FacetStrain::new(4.4e-27, 3.1e-24, -4.0e-27);
        let fast = elastic_line_update(&p, &c, &rest, tiny).expect("short cut");
        let branches = update_branches(&p, &c, &rest, tiny, 0.0);
        assert_eq!(branches.state.stress.n, 0.0);
        assert_eq!(fast.state.stress.n, p.e0 * tiny.n);
        assert!((fast.state.stress.n - branches.state.stress.n).abs() <= p.e0 * EPS_N_ZERO);
        assert_eq!(fast.state.stress.m, branches.state.stress.m);
        // The next, real increment still takes the short cut.
        let e_lim = c.sigma_t() / p.e0;
        let next = FacetStrain::new(0.5 * e_lim, 0.1 * e_lim, 0.0);
        assert!(elastic_line_update(&p, &c, &fast.state, next).is_some());
        // Through `update`, the state is the short cut's.
        assert_eq!(update(&p, &c, &rest, tiny, 0.0).state, fast.state);
    }

    /// A strength ratio with c = alpha/r_st'^2 > 1/2 (sigma_0(omega) can fall below sigma_t)
    /// turns the short cut off; so do friction coefficients with mu_0 < mu_inf.
    #[test]
    fn elastic_line_short_cut_is_off_where_its_proof_does_not_hold() {
        let mut p = paper();
        p.r_st = 0.6; // c = 0.25 / 0.36 > 1/2
        let c = FacetConstants::new(&p, 10.0);
        assert!(c.inv_ratio_sq() > 0.5);
        let d = FacetStrain::new(1e-6, 1e-6, 0.0);
        assert!(elastic_line_update(&p, &c, &FacetState::default(), d).is_none());
        assert!(!ElasticLimit::new(&p, &c).admitted());
        let mut p = paper();
        p.mu_inf = 0.5;
        let c = FacetConstants::new(&p, 10.0);
        assert!(elastic_line_update(&p, &c, &FacetState::default(), d).is_none());
        assert!(!ElasticLimit::new(&p, &c).admitted());
    }

    /// The limit of admitted parameters is the facet's own sigma_t (the sweep's 8-byte form
    /// of the constants decides as they do), for short and long facets (the guard scaling).
    #[test]
    fn elastic_limit_holds_the_facet_tensile_strength() {
        let p = paper();
        for l in [0.5, 5.0, 50.0, 500.0] {
            let c = FacetConstants::new(&p, l);
            let limit = ElasticLimit::new(&p, &c);
            assert!(limit.admitted(), "l = {l}");
            assert_eq!(limit.sigma_t.to_bits(), c.sigma_t().to_bits(), "l = {l}");
            let d = FacetStrain::new(0.5 * c.sigma_t() / p.e0, 0.0, 0.0);
            let s = FacetState::default();
            assert_eq!(
                elastic_line_update_within(&p, limit, &s, d),
                elastic_line_update(&p, &c, &s, d)
            );
            assert!(elastic_line_update_within(&p, limit, &s, d).is_some());
        }
    }

    thread_local! {
        /// Increments that took the lower bound of the softened boundary in [`tension_shear`]
        /// (this thread).
        pub(super) static LOWER_BOUND_TAKEN: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    /// The tension-shear branch for the increment `d` from `s` (both ends open), as
    /// [`update_single`] calls it, with (`B`) or without the lower-bound test.
    fn tension_branch<const B: bool>(
        p: &MatrixParams,
        c: &FacetConstants,
        s: &FacetState,
        d: FacetStrain,
    ) -> (FacetStress, f64) {
        let strain = s.strain + d;
        let eps_t2 = strain.m * strain.m + strain.l * strain.l;
        let eps_n_max = s.eps_n_max.max(strain.n);
        let eps_t_max_sq = s.eps_t_max_sq.max(eps_t2);
        let (inv_e0, inv_alpha) = (1.0 / p.e0, 1.0 / p.alpha);
        tension_shear::<B>(
            p,
            c,
            s,
            &strain,
            d,
            eps_t2,
            eps_n_max,
            eps_t_max_sq,
            inv_e0,
            inv_alpha,
        )
    }

    /// [`tension_branch`] with and without the lower-bound test.
    fn tension_with_and_without_lower_bound(
        p: &MatrixParams,
        c: &FacetConstants,
        s: &FacetState,
        d: FacetStrain,
    ) -> ((FacetStress, f64), (FacetStress, f64)) {
        (
            tension_branch::<true>(p, c, s, d),
            tension_branch::<false>(p, c, s, d),
        )
    }

    /// The bits of a branch's stresses and dissipation.
    fn bits(x: (FacetStress, f64)) -> [u64; 4] {
        [
            x.0.n.to_bits(),
            x.0.m.to_bits(),
            x.0.l.to_bits(),
            x.1.to_bits(),
        ]
    }

    /// A facet cracked in mixed mode, then unloaded and reloaded inside its softened envelope,
    /// passes the lower-bound test (no boundary evaluated) on the unloading and reloading
    /// increments, and the results are the branches' to the bit; on the boundary it does not.
    #[test]
    fn boundary_lower_bound_unloading_and_reloading_inside_the_envelope_same_bits() {
        let p = paper();
        let c = FacetConstants::new(&p, 10.0);
        let e_lim = c.sigma_t() / p.e0;
        // Up to 3 e_lim in opening and 1.5 e_lim in shear, down to 1 e_lim, back to 2.5 e_lim.
        let mut path = Vec::new();
        for k in 1..=60 {
            let t = k as f64 / 60.0;
            path.push([3.0 * e_lim * t, 1.5 * e_lim * t, 0.0]);
        }
        for k in 1..=40 {
            let t = 1.0 - 0.66 * k as f64 / 40.0;
            path.push([3.0 * e_lim * t, 1.5 * e_lim * t, 0.2 * e_lim * (1.0 - t)]);
        }
        for k in 1..=30 {
            let t = 0.34 + 0.5 * k as f64 / 30.0;
            path.push([3.0 * e_lim * t, 1.5 * e_lim * t, 0.1 * e_lim]);
        }
        LOWER_BOUND_TAKEN.with(|n| n.set(0));
        let mut s = FacetState::default();
        let mut taken_on_loading = 0;
        for (k, e) in path.iter().enumerate() {
            let d = FacetStrain::new(e[0] - s.strain.n, e[1] - s.strain.m, e[2] - s.strain.l);
            if s.strain.n > EPS_N_ZERO {
                let before = LOWER_BOUND_TAKEN.with(|n| n.get());
                let (with, without) = tension_with_and_without_lower_bound(&p, &c, &s, d);
                assert_eq!(
                    bits(with),
                    bits(without),
                    "increment {k}: {with:?}, {without:?}"
                );
                if k < 60 && LOWER_BOUND_TAKEN.with(|n| n.get()) > before {
                    taken_on_loading += 1;
                }
            }
            s = update(&p, &c, &s, d, 0.0).state;
        }
        let taken = LOWER_BOUND_TAKEN.with(|n| n.get());
        // The 40 unloading increments and the reloading ones below the envelope take it.
        assert!(taken >= 40, "the lower bound was taken {taken} times");
        // Loading past the strength stays on the boundary: at most the increments before the
        // strength is reached (no excess yet: those take neither).
        assert_eq!(taken_on_loading, 0);
        assert!(s.dissipated > 0.0);
    }

    fn params_strategy() -> impl Strategy<Value = MatrixParams> {
        (
            1e4..6e4f64,
            0.05..0.6f64,
            1.0..8.0f64,
            1.0..4.0f64,
            prop_oneof![Just(0.0), 0.1..2.0f64],
            prop_oneof![Just(0.0), 0.1..0.9f64],
            20.0..300.0f64,
        )
            .prop_map(
                |(e0, alpha, sigma_t, r_st, r_s, k_t, sigma_c0)| MatrixParams {
                    e0,
                    alpha,
                    sigma_t,
                    r_st,
                    r_s,
                    k_t,
                    sigma_c0,
                    ..paper()
                },
            )
    }

    proptest! {
        /// The lower-bound test changes no bit: along random open paths that crack in mixed
        /// mode (up to 12 times the tensile limit strain), unload and reload, the tension-shear
        /// branch gives the same stresses and dissipation with and without it.
        #[test]
        fn boundary_lower_bound_matches_the_boundary_to_the_bit(
            p in params_strategy(),
            length in 1.0..1000.0f64,
            path in prop::collection::vec((0.01..12.0f64, -12.0..12.0f64, -12.0..12.0f64), 1..40),
        ) {
            let c = FacetConstants::new(&p, length);
            let e_lim = c.sigma_t() / p.e0;
            let mut s = FacetState::default();
            for (n, m, l) in path {
                let d = FacetStrain::new(
                    n * e_lim - s.strain.n,
                    m * e_lim - s.strain.m,
                    l * e_lim - s.strain.l,
                );
                if s.strain.n > EPS_N_ZERO {
                    let (with, without) = tension_with_and_without_lower_bound(&p, &c, &s, d);
                    prop_assert_eq!(bits(with), bits(without), "from {:?} by {:?}", s, d);
                }
                s = update(&p, &c, &s, d, 0.0).state;
            }
        }

        /// Wherever the short cut applies, the branches of the law give the same stresses
        /// (to round-off: 1e-12 of the strength scale), the same history and a dissipation
        /// that is round-off; along random paths in and out of the elastic domain (up to 1.3
        /// times the tensile limit strain in every component, compression to 1.3 sigma_c0).
        #[test]
        fn elastic_line_short_cut_matches_the_branches(
            p in params_strategy(),
            length in 1.0..1000.0f64,
            path in prop::collection::vec(
                (-1.3..1.3f64, -1.3..1.3f64, -1.3..1.3f64, -1.3..0.0f64, any::<bool>()),
                1..40,
            ),
        ) {
            let c = FacetConstants::new(&p, length);
            let e_lim = c.sigma_t() / p.e0;
            let e_c = p.sigma_c0 / p.e0;
            let mut s = FacetState::default();
            for (n, m, l, comp, deep) in path {
                let target_n = if deep { comp * e_c } else { n * e_lim };
                let d = FacetStrain::new(
                    target_n - s.strain.n,
                    m * e_lim - s.strain.m,
                    l * e_lim - s.strain.l,
                );
                let branches = update_branches(&p, &c, &s, d, 0.0);
                if let Some(fast) = elastic_line_update(&p, &c, &s, s.strain + d) {
                    // Round-off scales with the largest stress of the increment.
                    let scale = c
                        .sigma_t()
                        .max(branches.state.stress.n.abs())
                        .max(s.stress.n.abs());
                    // sigma_N also within the closed band's E0 EPS_N_ZERO (the one documented
                    // exception of the short cut).
                    let band = p.e0 * EPS_N_ZERO;
                    for (a, b, tol) in [
                        (fast.state.stress.n, branches.state.stress.n, 1e-12 * scale + band),
                        (fast.state.stress.m, branches.state.stress.m, 1e-12 * scale),
                        (fast.state.stress.l, branches.state.stress.l, 1e-12 * scale),
                    ] {
                        prop_assert!((a - b).abs() <= tol, "{a} vs {b} from {s:?}, {d:?}");
                    }
                    // The same strains and history maxima; an increment across eps_N = 0 adds
                    // its two parts in the branches (a few ulps).
                    for (a, b) in [
                        (fast.state.eps_n_max, branches.state.eps_n_max),
                        (fast.state.eps_t_max_sq, branches.state.eps_t_max_sq),
                        (fast.state.strain.n, branches.state.strain.n),
                        (fast.state.strain.m, branches.state.strain.m),
                        (fast.state.strain.l, branches.state.strain.l),
                    ] {
                        prop_assert!((a - b).abs() <= 1e-15 * a.abs().max(e_lim), "{a} vs {b}");
                    }
                    prop_assert!(
                        branches.dissipation.abs() <= 1e-12 * scale * scale / p.e0,
                        "branches dissipate {} from {s:?}, {d:?}", branches.dissipation
                    );
                    prop_assert_eq!(fast.dissipation, 0.0);
                }
                s = update(&p, &c, &s, d, 0.0).state;
            }
        }
    }
}

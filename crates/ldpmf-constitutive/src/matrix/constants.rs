//! Per-facet constants of the matrix law that depend on the facet's edge length
//! (formulation.md §3.2: H_t and the l >= 0.99 l_t guard).

use super::params::MatrixParams;

/// Edge lengths at or above `LENGTH_GUARD l_t` use the guarded H_t (formulation §3.2, VUEL).
pub const LENGTH_GUARD: f64 = 0.99;

/// Constants of one facet, computed once from the [`MatrixParams`] and the facet's edge length
/// l (mm, centre to centre, formulation §1.5). 40 bytes, `Copy`: store one per facet. Build
/// it from the same [`MatrixParams`] that are passed to [`super::update`] and rebuild it when
/// E0, alpha, sigma_t, l_t or r_st change.
///
/// For l < 0.99 l_t: sigma_t as given and H_t = 2 E0 / (l_t/l - 1). For l >= 0.99 l_t
/// (formulation §3.2 guard, as in the VUEL): H_t = 2 E0 / (1/0.99 - 1) and sigma_t scaled by
/// sqrt(0.99 l_t / l), which keeps the dissipated energy per unit area at G_t. The shear
/// strength sigma_s = r_st sigma_t stays unscaled (VUEL).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetConstants {
    /// Edge length l, mm.
    length_mm: f64,
    /// Tensile strength of this facet (after the guard scaling), MPa.
    sigma_t: f64,
    /// Tensile softening modulus H_t, MPa.
    h_t: f64,
    /// 1/r^2 with r = sigma_s / (sqrt(alpha) sigma_t) the strength ratio of the boundary
    /// sigma_0(omega) (formulation §3.2), dimensionless.
    inv_ratio_sq: f64,
    /// 1/sigma_t of this facet (after the guard scaling), 1/MPa (0 in elastic mode): the
    /// softening exponent H_0 <chi_max - sigma_0/E0>/sigma_0 multiplies by it instead of
    /// dividing.
    inv_sigma_t: f64,
}

impl FacetConstants {
    /// Constants for a facet of edge length `length_mm` (mm). A non-positive or non-finite
    /// length is the caller's geometry bug; it yields non-finite constants (not checked here
    /// because this runs per facet in the assembly; the tessellation guarantees l > 0).
    pub fn new(params: &MatrixParams, length_mm: f64) -> Self {
        let l = length_mm;
        let (sigma_t, h_t) = if l < LENGTH_GUARD * params.l_t {
            (params.sigma_t, 2.0 * params.e0 / (params.l_t / l - 1.0))
        } else {
            (
                params.sigma_t * (LENGTH_GUARD * params.l_t / l).sqrt(),
                2.0 * params.e0 / (1.0 / LENGTH_GUARD - 1.0),
            )
        };
        // r = sigma_s / (sqrt(alpha) sigma_t,facet), sigma_s = r_st sigma_t (unscaled).
        let scale = if params.is_elastic() {
            1.0
        } else {
            params.sigma_t / sigma_t
        };
        let r = params.r_st * scale / params.alpha.sqrt();
        Self {
            length_mm: l,
            sigma_t,
            h_t,
            inv_ratio_sq: 1.0 / (r * r),
            inv_sigma_t: 1.0 / sigma_t,
        }
    }

    /// Edge length l, mm.
    #[inline]
    pub fn length(&self) -> f64 {
        self.length_mm
    }

    /// Tensile strength of this facet after the length guard, MPa.
    #[inline]
    pub fn sigma_t(&self) -> f64 {
        self.sigma_t
    }

    /// Tensile softening modulus H_t = 2 E0 / (l_t/l - 1) (or the guarded value), MPa.
    #[inline]
    pub fn h_t(&self) -> f64 {
        self.h_t
    }

    /// alpha / r_st'^2 where r_st' = sigma_s / sigma_t,facet: the coefficient c of
    /// sigma_0(omega) = sigma_t [-sin w + sqrt(sin^2 w + 4 c cos^2 w)] / (2 c cos^2 w).
    #[inline]
    pub fn inv_ratio_sq(&self) -> f64 {
        self.inv_ratio_sq
    }

    /// 1/sigma_t of this facet (after the length guard), 1/MPa.
    #[inline]
    pub(super) fn inv_sigma_t(&self) -> f64 {
        self.inv_sigma_t
    }
}

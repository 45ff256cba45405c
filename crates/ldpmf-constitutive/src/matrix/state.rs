//! Facet strain, stress and history state of the matrix law (formulation.md §2, §3).

use std::ops::Add;

use super::constants::FacetConstants;
use super::params::MatrixParams;
use crate::frame::FacetVector;

/// Facet strains in the local frame (formulation §2): eps_N = n.[[u_C]]/l,
/// eps_M = m.[[u_C]]/l, eps_L = l_vec.[[u_C]]/l. Dimensionless.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FacetStrain {
    /// Normal strain eps_N (positive = opening).
    pub n: f64,
    /// Tangential strain eps_M along the facet's `m` axis.
    pub m: f64,
    /// Tangential strain eps_L along the facet's `l` axis.
    pub l: f64,
}

impl FacetStrain {
    /// The zero strain.
    pub const ZERO: Self = Self {
        n: 0.0,
        m: 0.0,
        l: 0.0,
    };

    /// From components.
    #[inline]
    pub const fn new(n: f64, m: f64, l: f64) -> Self {
        Self { n, m, l }
    }

    /// Total shear strain eps_T = sqrt(eps_M^2 + eps_L^2) (formulation §3.1).
    #[inline]
    pub fn tangential(&self) -> f64 {
        (self.m * self.m + self.l * self.l).sqrt()
    }

    /// Effective strain chi = sqrt(eps_N^2 + alpha eps_T^2) (formulation §3.1).
    #[inline]
    pub fn effective(&self, alpha: f64) -> f64 {
        (self.n * self.n + alpha * (self.m * self.m + self.l * self.l)).sqrt()
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.n.is_finite() && self.m.is_finite() && self.l.is_finite()
    }
}

impl Add for FacetStrain {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.n + o.n, self.m + o.m, self.l + o.l)
    }
}

/// Facet stresses (tractions) in the local frame, MPa: sigma_N, sigma_M, sigma_L
/// (formulation §3). The traction on the facet is t = sigma_N n + sigma_M m + sigma_L l_vec.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FacetStress {
    /// Normal stress sigma_N, MPa (positive = tension).
    pub n: f64,
    /// Shear stress sigma_M, MPa.
    pub m: f64,
    /// Shear stress sigma_L, MPa.
    pub l: f64,
}

impl FacetStress {
    /// The zero stress.
    pub const ZERO: Self = Self {
        n: 0.0,
        m: 0.0,
        l: 0.0,
    };

    /// From components, MPa.
    #[inline]
    pub const fn new(n: f64, m: f64, l: f64) -> Self {
        Self { n, m, l }
    }

    /// Shear stress magnitude sigma_T = sqrt(sigma_M^2 + sigma_L^2), MPa.
    #[inline]
    pub fn tangential(&self) -> f64 {
        (self.m * self.m + self.l * self.l).sqrt()
    }

    /// Effective stress sigma = sqrt(sigma_N^2 + sigma_T^2/alpha), MPa (formulation §3.2).
    #[inline]
    pub fn effective(&self, alpha: f64) -> f64 {
        (self.n * self.n + (self.m * self.m + self.l * self.l) / alpha).sqrt()
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.n.is_finite() && self.m.is_finite() && self.l.is_finite()
    }
}

impl From<FacetStress> for FacetVector {
    /// The traction vector in the facet frame, MPa.
    #[inline]
    fn from(s: FacetStress) -> Self {
        FacetVector::new(s.n, s.m, s.l)
    }
}

/// History state of one facet (formulation §3): total strain, stress, the strain maxima and
/// the dissipated energy. `Default` is the virgin, unstrained facet. 72 bytes, `Copy`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FacetState {
    /// Total strain, dimensionless.
    pub strain: FacetStrain,
    /// Stress, MPa.
    pub stress: FacetStress,
    /// Largest normal strain eps_N,max reached so far (starts at 0).
    pub eps_n_max: f64,
    /// Square of the largest total shear strain reached so far, eps_T,max^2 (starts at 0):
    /// the law only ever needs the square, so no square root is taken per increment
    /// ([`FacetState::eps_t_max`] gives eps_T,max).
    pub eps_t_max_sq: f64,
    /// Dissipated energy per unit facet volume (A l), MPa = N mm / mm^3 (formulation §3.5;
    /// multiply by A l for N mm).
    pub dissipated: f64,
}

impl FacetState {
    /// Maximum effective strain chi_max = sqrt(eps_N,max^2 + alpha eps_T,max^2)
    /// (formulation §3.1).
    #[inline]
    pub fn chi_max(&self, alpha: f64) -> f64 {
        (self.eps_n_max * self.eps_n_max + alpha * self.eps_t_max_sq).sqrt()
    }

    /// Largest total shear strain reached so far, eps_T,max = sqrt(eps_t_max_sq).
    #[inline]
    pub fn eps_t_max(&self) -> f64 {
        self.eps_t_max_sq.sqrt()
    }

    /// Crack opening (formulation §3.4), mm: w_N = l (eps_N - sigma_N/E_N),
    /// w_M = l (eps_M - sigma_M/E_T), w_L = l (eps_L - sigma_L/E_T) with E_N = E0,
    /// E_T = alpha E0 and l the facet's edge length. Zero while the facet is elastic; it is
    /// what the fibers see.
    #[inline]
    pub fn crack_opening(&self, params: &MatrixParams, c: &FacetConstants) -> FacetVector {
        let l = c.length();
        let e_t = params.e_t();
        FacetVector::new(
            l * (self.strain.n - self.stress.n / params.e0),
            l * (self.strain.m - self.stress.m / e_t),
            l * (self.strain.l - self.stress.l / e_t),
        )
    }

    /// Recoverable elastic energy per unit facet volume, MPa:
    /// sigma_N^2/(2 E0) + sigma_T^2/(2 alpha E0).
    #[inline]
    pub fn elastic_energy(&self, params: &MatrixParams) -> f64 {
        let s = &self.stress;
        0.5 * (s.n * s.n / params.e0 + (s.m * s.m + s.l * s.l) / params.e_t())
    }
}

/// Result of one [`super::update`]: the new state and the energy dissipated in this increment
/// per unit facet volume (MPa = N mm / mm^3), already added to `state.dissipated`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FacetUpdate {
    /// The state at the end of the increment.
    pub state: FacetState,
    /// Dissipated energy of this increment per unit facet volume, MPa.
    pub dissipation: f64,
}

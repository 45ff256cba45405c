//! Vectors in a facet's local frame (N, M, L).

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// Components of a vector in the facet's local frame: `n` along the facet normal (the edge
/// joining the two particles), `m` and `l` in the facet plane (formulation.md §1.5). The type
/// carries no unit of its own: the unit is the caller's and all three components share it —
/// mm for crack openings and displacements, dimensionless for strains and unit fiber
/// directions, N for forces, MPa for tractions (stresses).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct FacetVector {
    /// Normal component, in the caller's unit (mm, N, MPa or dimensionless; see the type).
    pub n: f64,
    /// First tangential component, in the caller's unit (see the type).
    pub m: f64,
    /// Second tangential component, in the caller's unit (see the type).
    pub l: f64,
}

impl FacetVector {
    /// The zero vector.
    pub const ZERO: Self = Self {
        n: 0.0,
        m: 0.0,
        l: 0.0,
    };

    /// From components.
    pub const fn new(n: f64, m: f64, l: f64) -> Self {
        Self { n, m, l }
    }

    /// Dot product; its unit is the product of the two operands' units.
    pub fn dot(self, o: Self) -> f64 {
        self.n * o.n + self.m * o.m + self.l * o.l
    }

    /// Euclidean norm, in the vector's unit.
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// Norm of the tangential part, sqrt(m^2 + l^2), in the vector's unit.
    pub fn tangential_norm(self) -> f64 {
        (self.m * self.m + self.l * self.l).sqrt()
    }

    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.n.is_finite() && self.m.is_finite() && self.l.is_finite()
    }
}

impl Add for FacetVector {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.n + o.n, self.m + o.m, self.l + o.l)
    }
}

impl AddAssign for FacetVector {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl Sub for FacetVector {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.n - o.n, self.m - o.m, self.l - o.l)
    }
}

impl Neg for FacetVector {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.n, -self.m, -self.l)
    }
}

impl Mul<f64> for FacetVector {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self::new(self.n * s, self.m * s, self.l * s)
    }
}

//! The linear four-node tetrahedron (constant strain), small displacements, isotropic
//! elasticity. Standard FE (e.g. Zienkiewicz & Taylor, *The Finite Element Method*, vol. 1,
//! ch. 6; Hughes, *The Finite Element Method*, §3.7):
//!
//! ```text
//! N_a(x) barycentric, ∇N_a constant;  H = Σ_a u_a ⊗ ∇N_a;  ε = sym H
//! θ = ½ curl u = ½ Σ_a ∇N_a × u_a;  σ = λ tr(ε) 1 + 2 μ ε;  f_a = V σ ∇N_a
//! K_ab = V [λ ∇N_a ∇N_bᵀ + μ ∇N_b ∇N_aᵀ + μ (∇N_a·∇N_b) 1]
//! M_ab = ρ V (1 + δ_ab) / 20 · 1 (consistent),  m_a = ρ V / 4 (lumped, row sums)
//! ```
//!
//! Voigt order of the [`Tet4::b_matrix`]: (xx, yy, zz, yz, zx, xy) with engineering shears
//! γ = 2 ε. Node order of the 12-vectors and 12×12 matrices: node-major (u_0x, u_0y, u_0z, u_1x…).

use super::{ElasticMaterial, FeError};
use ldpmf_geometry::tessellation::{signed_tet_volume, volume_to_longest_edge_ratio};
use nalgebra::{Matrix3, Point3, SMatrix, SymmetricEigen, Vector3};

/// A symmetric second-order tensor by its six components: a strain (dimensionless, mm/mm) or
/// a stress (MPa); the shear entries are tensor components (ε_yz, not γ_yz).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SymmetricTensor {
    /// xx component: MPa for a stress, dimensionless (mm/mm) for a strain.
    pub xx: f64,
    /// yy component: MPa for a stress, dimensionless (mm/mm) for a strain.
    pub yy: f64,
    /// zz component: MPa for a stress, dimensionless (mm/mm) for a strain.
    pub zz: f64,
    /// yz component: MPa for a stress, dimensionless (mm/mm) for a strain (tensor shear, not the engineering γ).
    pub yz: f64,
    /// zx component: MPa for a stress, dimensionless (mm/mm) for a strain (tensor shear, not the engineering γ).
    pub zx: f64,
    /// xy component: MPa for a stress, dimensionless (mm/mm) for a strain (tensor shear, not the engineering γ).
    pub xy: f64,
}

impl SymmetricTensor {
    /// The zero tensor.
    pub const ZERO: Self = Self {
        xx: 0.0,
        yy: 0.0,
        zz: 0.0,
        yz: 0.0,
        zx: 0.0,
        xy: 0.0,
    };

    /// Symmetric part of a 3×3 matrix, ½ (H + Hᵀ).
    #[inline]
    pub fn sym(h: &Matrix3<f64>) -> Self {
        Self {
            xx: h[(0, 0)],
            yy: h[(1, 1)],
            zz: h[(2, 2)],
            yz: 0.5 * (h[(1, 2)] + h[(2, 1)]),
            zx: 0.5 * (h[(2, 0)] + h[(0, 2)]),
            xy: 0.5 * (h[(0, 1)] + h[(1, 0)]),
        }
    }

    /// Trace.
    #[inline]
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }

    /// The tensor times a vector, T v.
    #[inline]
    pub fn mul_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.xx * v.x + self.xy * v.y + self.zx * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.zx * v.x + self.yz * v.y + self.zz * v.z,
        )
    }

    /// Scaled by `s`.
    #[inline]
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            xx: self.xx * s,
            yy: self.yy * s,
            zz: self.zz * s,
            yz: self.yz * s,
            zx: self.zx * s,
            xy: self.xy * s,
        }
    }

    /// Double contraction A : B.
    #[inline]
    pub fn contract(&self, o: &Self) -> f64 {
        self.xx * o.xx
            + self.yy * o.yy
            + self.zz * o.zz
            + 2.0 * (self.yz * o.yz + self.zx * o.zx + self.xy * o.xy)
    }

    /// Isotropic Hooke's law σ = λ tr(ε) 1 + 2 μ ε (MPa) applied to this strain.
    #[inline]
    pub fn hooke(&self, material: &ElasticMaterial) -> Self {
        self.hooke_lame(material.lame_lambda(), 2.0 * material.shear_modulus())
    }

    /// Hooke's law with the Lamé constants given: σ = λ tr(ε) 1 + 2μ ε, `lambda` and `two_mu`
    /// in MPa (the hot loop of [`crate::fe::FeMesh::internal_forces`] precomputes them).
    #[inline]
    pub fn hooke_lame(&self, lambda: f64, two_mu: f64) -> Self {
        let p = lambda * self.trace();
        Self {
            xx: p + two_mu * self.xx,
            yy: p + two_mu * self.yy,
            zz: p + two_mu * self.zz,
            yz: two_mu * self.yz,
            zx: two_mu * self.zx,
            xy: two_mu * self.xy,
        }
    }

    /// As a full 3×3 matrix.
    pub fn to_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.xx, self.xy, self.zx, self.xy, self.yy, self.yz, self.zx, self.yz, self.zz,
        )
    }
}

/// Reference geometry of a linear tetrahedron: node 0, the volume and the (constant)
/// shape-function gradients. The node order may be of either orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tet4 {
    /// Position of local node 0, mm (origin of the barycentric map).
    pub origin: Point3<f64>,
    /// Volume V > 0, mm³.
    pub volume: f64,
    /// ∇N_a for the four local nodes, 1/mm (Σ_a ∇N_a = 0).
    pub gradients: [Vector3<f64>; 4],
}

impl Tet4 {
    /// Smallest accepted 6 |V| / L_max³ (L_max the longest edge,
    /// [`volume_to_longest_edge_ratio`]; not the mean-edge sliver ratio of the Delaunay
    /// filter); the regular tetrahedron has 0.707.
    pub const MIN_LONGEST_EDGE_RATIO: f64 = 1e-10;

    /// Geometry of the tetrahedron with nodes `x` (mm); fails on a (nearly) flat one.
    /// `element` only names the element in the error.
    pub fn new(x: &[Point3<f64>; 4], element: usize) -> Result<Self, FeError> {
        let e1 = x[1] - x[0];
        let e2 = x[2] - x[0];
        let e3 = x[3] - x[0];
        let volume = signed_tet_volume(&x[0], &x[1], &x[2], &x[3]);
        let det = 6.0 * volume;
        let ratio = volume_to_longest_edge_ratio(&x[0], &x[1], &x[2], &x[3]);
        if !ratio.is_finite() || ratio < Self::MIN_LONGEST_EDGE_RATIO {
            return Err(FeError::DegenerateElement {
                element,
                nodes: x.map(|p| [p.x, p.y, p.z]),
                volume_mm3: volume.abs(),
                ratio,
            });
        }
        // Rows of J⁻¹ (J = [e1 e2 e3]) are ∇N_1..∇N_3: by the cross-product formula.
        let inv = 1.0 / det;
        let g1 = e2.cross(&e3) * inv;
        let g2 = e3.cross(&e1) * inv;
        let g3 = e1.cross(&e2) * inv;
        let g0 = -(g1 + g2 + g3);
        Ok(Self {
            origin: x[0],
            volume: volume.abs(),
            gradients: [g0, g1, g2, g3],
        })
    }

    /// Barycentric coordinates (the shape functions N_a) of the point `p`; all in [0, 1] when
    /// `p` is inside, Σ N_a = 1 always.
    #[inline]
    pub fn barycentric(&self, p: &Point3<f64>) -> [f64; 4] {
        let r = p - self.origin;
        let n1 = self.gradients[1].dot(&r);
        let n2 = self.gradients[2].dot(&r);
        let n3 = self.gradients[3].dot(&r);
        [1.0 - n1 - n2 - n3, n1, n2, n3]
    }

    /// Distance (mm) by which `p` lies outside the tetrahedron, from its barycentric
    /// coordinates: max_a (−N_a / |∇N_a|) clipped at 0 (|∇N_a| = 1 / height over face a).
    /// Exact when one coordinate is negative, a lower bound near edges and corners.
    #[inline]
    pub fn distance_outside(&self, weights: &[f64; 4]) -> f64 {
        let mut d: f64 = 0.0;
        for (w, g) in weights.iter().zip(&self.gradients) {
            d = d.max(-w / g.norm());
        }
        d
    }

    /// Displacement gradient H = Σ_a u_a ⊗ ∇N_a (H_ij = ∂u_i/∂x_j).
    #[inline]
    pub fn displacement_gradient(&self, u: &[Vector3<f64>; 4]) -> Matrix3<f64> {
        let mut h = Matrix3::zeros();
        for (ua, ga) in u.iter().zip(&self.gradients) {
            h += ua * ga.transpose();
        }
        h
    }

    /// Small strain ε = sym H (constant in the element).
    #[inline]
    pub fn strain(&self, u: &[Vector3<f64>; 4]) -> SymmetricTensor {
        SymmetricTensor::sym(&self.displacement_gradient(u))
    }

    /// Small rotation θ = ½ curl u = ½ Σ_a ∇N_a × u_a, rad (constant in the element).
    #[inline]
    pub fn rotation(&self, u: &[Vector3<f64>; 4]) -> Vector3<f64> {
        let mut c = Vector3::zeros();
        for (ua, ga) in u.iter().zip(&self.gradients) {
            c += ga.cross(ua);
        }
        c * 0.5
    }

    /// Stress σ = λ tr ε 1 + 2 μ ε, MPa.
    #[inline]
    pub fn stress(&self, material: &ElasticMaterial, u: &[Vector3<f64>; 4]) -> SymmetricTensor {
        self.strain(u).hooke(material)
    }

    /// Internal nodal forces f_a = V σ ∇N_a, N (equal to K u).
    #[inline]
    pub fn internal_forces(
        &self,
        material: &ElasticMaterial,
        u: &[Vector3<f64>; 4],
    ) -> [Vector3<f64>; 4] {
        let s = self.stress(material, u).scaled(self.volume);
        self.gradients.map(|g| s.mul_vector(&g))
    }

    /// Strain energy ½ V σ : ε, N mm.
    #[inline]
    pub fn strain_energy(&self, material: &ElasticMaterial, u: &[Vector3<f64>; 4]) -> f64 {
        let e = self.strain(u);
        0.5 * self.volume * e.hooke(material).contract(&e)
    }

    /// The 6×12 strain–displacement matrix (Voigt xx, yy, zz, γ_yz, γ_zx, γ_xy), 1/mm.
    pub fn b_matrix(&self) -> SMatrix<f64, 6, 12> {
        let mut b = SMatrix::<f64, 6, 12>::zeros();
        for (a, g) in self.gradients.iter().enumerate() {
            let c = 3 * a;
            b[(0, c)] = g.x;
            b[(1, c + 1)] = g.y;
            b[(2, c + 2)] = g.z;
            b[(3, c + 1)] = g.z;
            b[(3, c + 2)] = g.y;
            b[(4, c)] = g.z;
            b[(4, c + 2)] = g.x;
            b[(5, c)] = g.y;
            b[(5, c + 1)] = g.x;
        }
        b
    }

    /// The 6×6 isotropic elasticity matrix D in the Voigt order of [`Tet4::b_matrix`], MPa.
    pub fn elasticity_matrix(material: &ElasticMaterial) -> SMatrix<f64, 6, 6> {
        let l = material.lame_lambda();
        let mu = material.shear_modulus();
        let mut d = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..3 {
            for j in 0..3 {
                d[(i, j)] = l;
            }
            d[(i, i)] = l + 2.0 * mu;
            d[(i + 3, i + 3)] = mu;
        }
        d
    }

    /// The 3×3 block K_ab of the stiffness (N/mm):
    /// V [λ ∇N_a ∇N_bᵀ + μ ∇N_b ∇N_aᵀ + μ (∇N_a·∇N_b) 1].
    #[inline]
    pub fn stiffness_block(&self, material: &ElasticMaterial, a: usize, b: usize) -> Matrix3<f64> {
        let l = material.lame_lambda();
        let mu = material.shear_modulus();
        let (ga, gb) = (&self.gradients[a], &self.gradients[b]);
        (ga * gb.transpose() * l
            + gb * ga.transpose() * mu
            + Matrix3::from_diagonal_element(mu * ga.dot(gb)))
            * self.volume
    }

    /// The 12×12 elastic stiffness K = V Bᵀ D B, N/mm (assembled from
    /// [`Tet4::stiffness_block`], equal to V Bᵀ D B).
    pub fn stiffness(&self, material: &ElasticMaterial) -> SMatrix<f64, 12, 12> {
        let mut k = SMatrix::<f64, 12, 12>::zeros();
        for a in 0..4 {
            for b in 0..4 {
                k.fixed_view_mut::<3, 3>(3 * a, 3 * b)
                    .copy_from(&self.stiffness_block(material, a, b));
            }
        }
        k
    }

    /// The 12×12 consistent mass ρ V (1 + δ_ab)/20 · 1, t.
    pub fn consistent_mass(&self, material: &ElasticMaterial) -> SMatrix<f64, 12, 12> {
        let m = material.density_t_per_mm3 * self.volume / 20.0;
        let mut out = SMatrix::<f64, 12, 12>::zeros();
        for a in 0..4 {
            for b in 0..4 {
                let v = if a == b { 2.0 * m } else { m };
                for i in 0..3 {
                    out[(3 * a + i, 3 * b + i)] = v;
                }
            }
        }
        out
    }

    /// Lumped (row-sum) mass of each node, ρ V / 4, t.
    #[inline]
    pub fn lumped_mass(&self, material: &ElasticMaterial) -> f64 {
        material.density_t_per_mm3 * self.volume / 4.0
    }

    /// Largest natural angular frequency ω_max (rad/s) of the free element with the lumped
    /// mass: sqrt of the largest eigenvalue of K / m_a. The central-difference step of this
    /// element alone is stable for Δt < 2/ω_max (and the element bound is an upper bound of
    /// the assembled mesh's ω_max, so the mesh's step is at least the minimum of the elements').
    pub fn max_angular_frequency(&self, material: &ElasticMaterial) -> f64 {
        let m = self.lumped_mass(material);
        let k = self.stiffness(material) / m;
        let eig = SymmetricEigen::new(k.into_owned());
        let max = eig.eigenvalues.iter().cloned().fold(0.0_f64, f64::max);
        max.sqrt()
    }
}

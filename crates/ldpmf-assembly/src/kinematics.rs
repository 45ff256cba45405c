//! Rigid-body facet kinematics (formulation.md §2, small displacements).
//!
//! Every node (particle centre) carries six degrees of freedom q = [u; θ] (mm, rad). The
//! displacement of the rigid body of node K at a point x is the linear field
//!
//! ```text
//! A(x_K, x) q_K = u_K + θ_K × (x − x_K)                                  (§2, first item)
//! ```
//!
//! and a facet between nodes I and J measures the jump of the two fields at its centroid x_C:
//!
//! ```text
//! [[u_C]] = A(x_J, x_C) q_J − A(x_I, x_C) q_I,    ε = (n·[[u_C]], m·[[u_C]], l·[[u_C]]) / ℓ.
//! ```
//!
//! Virtual work A ℓ σ·δε = f·δq gives the facet's loads on its nodes: node J gets the force
//! A t and the moment (x_C − x_J) × A t, node I gets −A t and −(x_C − x_I) × A t, with the
//! traction t = σ_N n + σ_M m + σ_L l (§2, internal work).
//!
//! All geometry is the reference (undeformed) configuration, which is what the Abaqus VUEL of
//! the cross-code benchmark does (`LargeDefFlag = .false.` in `VUEL_LDPM_v2.for`, 2020: A,
//! ℓ and the frame are those of the facet file, and the strain is the sum of B Δq); see
//! `docs/design/kinematics-and-single-tet.md` for the check against the VUEL's facet strains.
//!
//! The functions are small, pure and `#[inline]` on plain data (points, frames, DOF vectors) so
//! that a structure-of-arrays sweep over all facets can call them without allocation.

use ldpmf_constitutive::matrix::{FacetStrain, FacetStress};
use nalgebra::{Point3, SMatrix, Vector3};

/// The six degrees of freedom of a node, q = [u; θ] (formulation.md §0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeDofs {
    /// Translation u, mm.
    pub u: Vector3<f64>,
    /// Rotation vector θ (small rotation), rad.
    pub theta: Vector3<f64>,
}

impl NodeDofs {
    /// Both parts zero.
    pub const ZERO: Self = Self {
        u: Vector3::new(0.0, 0.0, 0.0),
        theta: Vector3::new(0.0, 0.0, 0.0),
    };

    /// From translation (mm) and rotation (rad).
    #[inline]
    pub const fn new(u: Vector3<f64>, theta: Vector3<f64>) -> Self {
        Self { u, theta }
    }

    /// As the 6-vector [u_x, u_y, u_z, θ_x, θ_y, θ_z] (the DOF order of Abaqus and Chrono).
    #[inline]
    pub fn to_vector(self) -> SMatrix<f64, 6, 1> {
        SMatrix::<f64, 6, 1>::new(
            self.u.x,
            self.u.y,
            self.u.z,
            self.theta.x,
            self.theta.y,
            self.theta.z,
        )
    }

    /// From the 6-vector [u; θ].
    #[inline]
    pub fn from_vector(q: &SMatrix<f64, 6, 1>) -> Self {
        Self {
            u: Vector3::new(q[0], q[1], q[2]),
            theta: Vector3::new(q[3], q[4], q[5]),
        }
    }
}

/// A force and a moment acting on a node: the generalized force conjugate to [`NodeDofs`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeLoad {
    /// Force, N.
    pub force: Vector3<f64>,
    /// Moment about the node, N mm.
    pub moment: Vector3<f64>,
}

impl NodeLoad {
    /// No force, no moment.
    pub const ZERO: Self = Self {
        force: Vector3::new(0.0, 0.0, 0.0),
        moment: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Virtual work of this load on a DOF increment, f·δq (N mm).
    #[inline]
    pub fn work(&self, dq: &NodeDofs) -> f64 {
        self.force.dot(&dq.u) + self.moment.dot(&dq.theta)
    }
}

impl std::ops::AddAssign for NodeLoad {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.force += o.force;
        self.moment += o.moment;
    }
}

impl std::ops::Neg for NodeLoad {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            force: -self.force,
            moment: -self.moment,
        }
    }
}

/// The local frame of a facet (formulation.md §1.5): `n` along the edge from node I to node J,
/// `m` and `l` two orthonormal tangential directions (Workbench `p`, `q`, `s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetFrame {
    /// Unit normal N (edge direction I → J).
    pub n: Vector3<f64>,
    /// First tangential unit vector M.
    pub m: Vector3<f64>,
    /// Second tangential unit vector L.
    pub l: Vector3<f64>,
}

impl FacetFrame {
    /// Components (n·v, m·v, l·v) of a global vector in this frame.
    #[inline]
    pub fn project(&self, v: &Vector3<f64>) -> (f64, f64, f64) {
        (self.n.dot(v), self.m.dot(v), self.l.dot(v))
    }

    /// The global vector a n + b m + c l.
    #[inline]
    pub fn combine(&self, a: f64, b: f64, c: f64) -> Vector3<f64> {
        self.n * a + self.m * b + self.l * c
    }

    /// Largest deviation from orthonormality, max |f_a·f_b − δ_ab| over the three vectors.
    pub fn orthonormality_error(&self) -> f64 {
        let v = [self.n, self.m, self.l];
        let mut worst: f64 = 0.0;
        for (a, va) in v.iter().enumerate() {
            for (b, vb) in v.iter().enumerate() {
                let target = if a == b { 1.0 } else { 0.0 };
                worst = worst.max((va.dot(vb) - target).abs());
            }
        }
        worst
    }
}

/// What the kinematics of one facet needs (reference configuration): the two node positions,
/// the centroid, the frame, the edge length and the (projected) area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetGeometry {
    /// Position of node I, mm.
    pub x_i: Point3<f64>,
    /// Position of node J, mm.
    pub x_j: Point3<f64>,
    /// Facet centroid x_C, mm (formulation.md §1.5).
    pub centroid: Point3<f64>,
    /// Local frame (n from I to J).
    pub frame: FacetFrame,
    /// Edge length ℓ = |x_J − x_I|, mm.
    pub length: f64,
    /// Projected facet area A, mm² (the area the mechanics integrates over, §1.5).
    pub area: f64,
}

/// What the facet sweep needs of a facet's geometry, in the form it uses (112 bytes against
/// [`FacetGeometry`]'s 160): the arms r_I = x_C − x_I and r_J = x_C − x_J, the frame's n and m,
/// 1/ℓ and A. The third frame vector is l = n × m, rebuilt where it is used (six products and
/// three differences instead of 24 bytes read per facet and sweep; docs/performance.md, "A
/// leaner facet layout"). Every facet of a model has l = n × m to the bit (the tessellation and
/// `apply_frames` build it so; `FacetArrays::from_tessellation` checks it), so the sweep and
/// [`facet_strain`] / [`nodal_loads`] on the facet's [`FacetGeometry`] give the same bits: both
/// go through [`strain_in_frame`] and [`loads_in_frame`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetKinematics {
    /// x_C − x_I, mm.
    pub r_i: Vector3<f64>,
    /// x_C − x_J, mm.
    pub r_j: Vector3<f64>,
    /// Unit normal N (edge direction I → J).
    pub n: Vector3<f64>,
    /// First tangential unit vector M.
    pub m: Vector3<f64>,
    /// 1/ℓ, 1/mm.
    pub inv_length: f64,
    /// Projected area A, mm².
    pub area: f64,
}

impl From<&FacetGeometry> for FacetKinematics {
    #[inline]
    fn from(g: &FacetGeometry) -> Self {
        Self {
            r_i: g.centroid - g.x_i,
            r_j: g.centroid - g.x_j,
            n: g.frame.n,
            m: g.frame.m,
            inv_length: 1.0 / g.length,
            area: g.area,
        }
    }
}

impl FacetKinematics {
    /// The facet's frame (n, m, l = n × m).
    #[inline(always)]
    pub fn frame(&self) -> FacetFrame {
        FacetFrame {
            n: self.n,
            m: self.m,
            l: self.n.cross(&self.m),
        }
    }

    /// Facet strains from the DOFs of its two nodes (formulation.md §2): ε = (n, m, l)ᵀ [[u_C]]
    /// / ℓ with [[u_C]] = u_J + θ_J × r_J − u_I − θ_I × r_I.
    #[inline]
    pub fn strain(&self, q_i: &NodeDofs, q_j: &NodeDofs) -> FacetStrain {
        strain_in_frame(
            &self.frame(),
            &self.r_i,
            &self.r_j,
            self.inv_length,
            q_i,
            q_j,
        )
    }

    /// The facet's loads on its nodes for the stresses `stress`, MPa (formulation.md §2): node J
    /// gets A t and r_J × A t, node I −A t and −r_I × A t.
    #[inline]
    pub fn nodal_loads(&self, stress: &FacetStress) -> FacetNodalLoads {
        loads_in_frame(&self.frame(), &self.r_i, &self.r_j, self.area, stress)
    }
}

/// Facet strains in the frame `frame` (formulation.md §2): ε = (n, m, l)ᵀ [[u_C]] / ℓ with
/// [[u_C]] = u_J + θ_J × r_J − u_I − θ_I × r_I; `inv_length` = 1/ℓ (1/mm), arms in mm.
#[inline(always)]
pub fn strain_in_frame(
    frame: &FacetFrame,
    r_i: &Vector3<f64>,
    r_j: &Vector3<f64>,
    inv_length: f64,
    q_i: &NodeDofs,
    q_j: &NodeDofs,
) -> FacetStrain {
    let jump = (q_j.u + q_j.theta.cross(r_j)) - (q_i.u + q_i.theta.cross(r_i));
    let (n, m, l) = frame.project(&jump);
    FacetStrain {
        n: n * inv_length,
        m: m * inv_length,
        l: l * inv_length,
    }
}

/// A facet's loads on its two nodes for the stresses `stress` (MPa) in the frame `frame`, area
/// `area` (mm²), arms in mm (formulation.md §2): node J gets A t and r_J × A t, node I −A t and
/// −r_I × A t.
#[inline(always)]
pub fn loads_in_frame(
    frame: &FacetFrame,
    r_i: &Vector3<f64>,
    r_j: &Vector3<f64>,
    area: f64,
    stress: &FacetStress,
) -> FacetNodalLoads {
    let f = traction(frame, stress) * area;
    FacetNodalLoads {
        node_i: NodeLoad {
            force: -f,
            moment: -r_i.cross(&f),
        },
        node_j: NodeLoad {
            force: f,
            moment: r_j.cross(&f),
        },
    }
}

/// The 3×6 matrix A(x_K, x) of the rigid-body field, A q_K = u_K + θ_K × (x − x_K)
/// (formulation.md §2).
pub type AMatrix = SMatrix<f64, 3, 6>;

/// The 3×6 block of the strain–displacement matrix for one node: ε = B_I q_I + B_J q_J.
pub type BBlock = SMatrix<f64, 3, 6>;

/// Displacement of the rigid body of node K (at `x_k`, DOFs `q_k`) at the point `x`, mm:
/// u_K + θ_K × (x − x_K) (formulation.md §2).
#[inline]
pub fn rigid_body_displacement(x_k: &Point3<f64>, q_k: &NodeDofs, x: &Point3<f64>) -> Vector3<f64> {
    q_k.u + q_k.theta.cross(&(x - x_k))
}

/// The matrix A(x_K, x) with A q_K = u_K + θ_K × (x − x_K) (formulation.md §2).
#[inline]
pub fn a_matrix(x_k: &Point3<f64>, x: &Point3<f64>) -> AMatrix {
    let r = x - x_k;
    // θ × r = −[r]× θ, with [r]× the cross-product matrix of r.
    #[rustfmt::skip]
    let a = AMatrix::new(
        1.0, 0.0, 0.0,  0.0,   r.z, -r.y,
        0.0, 1.0, 0.0, -r.z,   0.0,  r.x,
        0.0, 0.0, 1.0,  r.y,  -r.x,  0.0,
    );
    a
}

/// Displacement jump at the facet centroid, [[u_C]] = A(x_J, x_C) q_J − A(x_I, x_C) q_I, mm
/// (formulation.md §2).
#[inline]
pub fn displacement_jump(
    x_i: &Point3<f64>,
    q_i: &NodeDofs,
    x_j: &Point3<f64>,
    q_j: &NodeDofs,
    x_c: &Point3<f64>,
) -> Vector3<f64> {
    rigid_body_displacement(x_j, q_j, x_c) - rigid_body_displacement(x_i, q_i, x_c)
}

/// Facet strains from a displacement jump: ε = (n·[[u]], m·[[u]], l·[[u]]) / ℓ
/// (formulation.md §2). `length` in mm.
#[inline]
pub fn strain_from_jump(frame: &FacetFrame, length: f64, jump: &Vector3<f64>) -> FacetStrain {
    let (n, m, l) = frame.project(jump);
    let inv = 1.0 / length;
    FacetStrain {
        n: n * inv,
        m: m * inv,
        l: l * inv,
    }
}

/// Facet strains from the DOFs of its two nodes (formulation.md §2).
#[inline]
pub fn facet_strain(geometry: &FacetGeometry, q_i: &NodeDofs, q_j: &NodeDofs) -> FacetStrain {
    let g = geometry;
    strain_in_frame(
        &g.frame,
        &(g.centroid - g.x_i),
        &(g.centroid - g.x_j),
        1.0 / g.length,
        q_i,
        q_j,
    )
}

/// Traction vector t = σ_N n + σ_M m + σ_L l in global axes, MPa (formulation.md §2).
#[inline]
pub fn traction(frame: &FacetFrame, stress: &FacetStress) -> Vector3<f64> {
    frame.combine(stress.n, stress.m, stress.l)
}

/// The loads of one facet on its two nodes (formulation.md §2): the internal-force
/// contributions f = ∂W_int/∂q (equal to the reaction a support must supply to hold the node).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FacetNodalLoads {
    /// On node I: −A t and −(x_C − x_I) × A t.
    pub node_i: NodeLoad,
    /// On node J: A t and (x_C − x_J) × A t.
    pub node_j: NodeLoad,
}

/// Loads of a facet with stresses `stress` (MPa) on its nodes: node J gets the force A t (N)
/// and the moment (x_C − x_J) × A t (N mm), node I −A t and −(x_C − x_I) × A t
/// (formulation.md §2; `geometry.area` is the projected area, as in the VUEL).
#[inline]
pub fn nodal_loads(geometry: &FacetGeometry, stress: &FacetStress) -> FacetNodalLoads {
    let g = geometry;
    loads_in_frame(
        &g.frame,
        &(g.centroid - g.x_i),
        &(g.centroid - g.x_j),
        g.area,
        stress,
    )
}

/// The strain–displacement matrix of a facet, ε = B_I q_I + B_J q_J (formulation.md §2):
/// B_J = [n; m; l]ᵀ A(x_J, x_C) / ℓ and B_I = −[n; m; l]ᵀ A(x_I, x_C) / ℓ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BMatrix {
    /// Block of node I, 1/mm (translations) and – (rotations).
    pub node_i: BBlock,
    /// Block of node J.
    pub node_j: BBlock,
}

impl BMatrix {
    /// B of a facet (formulation.md §2).
    #[inline]
    pub fn new(geometry: &FacetGeometry) -> Self {
        let f = &geometry.frame;
        #[rustfmt::skip]
        let p = SMatrix::<f64, 3, 3>::new(
            f.n.x, f.n.y, f.n.z,
            f.m.x, f.m.y, f.m.z,
            f.l.x, f.l.y, f.l.z,
        ) / geometry.length;
        Self {
            node_i: -(p * a_matrix(&geometry.x_i, &geometry.centroid)),
            node_j: p * a_matrix(&geometry.x_j, &geometry.centroid),
        }
    }

    /// ε = B_I q_I + B_J q_J.
    #[inline]
    pub fn strain(&self, q_i: &NodeDofs, q_j: &NodeDofs) -> FacetStrain {
        let e = self.node_i * q_i.to_vector() + self.node_j * q_j.to_vector();
        FacetStrain {
            n: e[0],
            m: e[1],
            l: e[2],
        }
    }

    /// Generalized nodal forces A ℓ Bᵀ σ (equal to [`nodal_loads`]).
    #[inline]
    pub fn nodal_loads(&self, area_times_length: f64, stress: &FacetStress) -> FacetNodalLoads {
        let s = SMatrix::<f64, 3, 1>::new(stress.n, stress.m, stress.l) * area_times_length;
        let fi = self.node_i.transpose() * s;
        let fj = self.node_j.transpose() * s;
        FacetNodalLoads {
            node_i: NodeLoad::from_vector6(&fi),
            node_j: NodeLoad::from_vector6(&fj),
        }
    }

    /// Elastic facet stiffness K_f = A ℓ Bᵀ D B, D = diag(E_N, E_T, E_T) (formulation.md §2),
    /// as the 12×12 matrix on [q_I; q_J]; `e_n`, `e_t` in MPa, N/mm and N units as the DOFs.
    pub fn elastic_stiffness(
        &self,
        area_times_length: f64,
        e_n: f64,
        e_t: f64,
    ) -> SMatrix<f64, 12, 12> {
        let mut b = SMatrix::<f64, 3, 12>::zeros();
        b.fixed_view_mut::<3, 6>(0, 0).copy_from(&self.node_i);
        b.fixed_view_mut::<3, 6>(0, 6).copy_from(&self.node_j);
        let d = SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(e_n, e_t, e_t));
        b.transpose() * d * b * area_times_length
    }
}

impl NodeLoad {
    /// From the 6-vector [F; M].
    #[inline]
    pub fn from_vector6(v: &SMatrix<f64, 6, 1>) -> Self {
        Self {
            force: Vector3::new(v[0], v[1], v[2]),
            moment: Vector3::new(v[3], v[4], v[5]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_geometry() -> FacetGeometry {
        let x_i = Point3::new(0.1, -0.2, 0.3);
        let x_j = Point3::new(1.2, 0.5, -0.1);
        let d = x_j - x_i;
        let length = d.norm();
        let n: Vector3<f64> = d / length;
        let m = n.cross(&Vector3::new(0.3, 0.1, 0.9)).normalize();
        let l = n.cross(&m);
        FacetGeometry {
            x_i,
            x_j,
            centroid: Point3::new(0.7, 0.3, 0.4),
            frame: FacetFrame { n, m, l },
            length,
            area: 0.37,
        }
    }

    #[test]
    fn translation_of_j_along_n_is_normal_strain() {
        let g = sample_geometry();
        let q_j = NodeDofs::new(g.frame.n * 1e-3, Vector3::zeros());
        let e = facet_strain(&g, &NodeDofs::ZERO, &q_j);
        assert!((e.n - 1e-3 / g.length).abs() < 1e-15);
        assert!(e.m.abs() < 1e-15 && e.l.abs() < 1e-15);
    }

    #[test]
    fn b_matrix_matches_direct_strain() {
        let g = sample_geometry();
        let b = BMatrix::new(&g);
        let q_i = NodeDofs::new(
            Vector3::new(1e-3, -2e-3, 5e-4),
            Vector3::new(1e-3, 2e-3, -3e-3),
        );
        let q_j = NodeDofs::new(
            Vector3::new(-3e-4, 1e-3, 2e-3),
            Vector3::new(-2e-3, 5e-4, 1e-3),
        );
        let a = facet_strain(&g, &q_i, &q_j);
        let c = b.strain(&q_i, &q_j);
        assert!(
            (a.n - c.n).abs() < 1e-15 && (a.m - c.m).abs() < 1e-15 && (a.l - c.l).abs() < 1e-15
        );
    }
}

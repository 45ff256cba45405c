//! Cell volume, mass, static moment and inertia of every node (formulation.md §1.6).
//!
//! The cell of node I is the union of the sub-tetrahedra (x_I, v1, v2, v3) over all facets
//! (v1, v2, v3) that touch I. For one sub-tetrahedron of volume V with vertex offsets
//! a_k = v_k - x_I: first moment V (a_1 + a_2 + a_3)/4 and second moments
//! int r_p r_q dV = V X_p^T C X_q, X_p = (a_1p, a_2p, a_3p), C = [[.1,.05,.05],[.05,.1,.05],
//! [.05,.05,.1]]. With density rho: mass m = rho V, static moment S = rho * first moment,
//! inertia about the node J = tr(Sigma) I - Sigma with Sigma = rho * second moments, and the 6x6
//! node mass matrix about x_I [[m I, -[S]x], [[S]x, J]] for the DOFs (u, theta) of the node.
//! This is the layout of the Abaqus/Chrono single-tet mass matrices of the cross-code
//! benchmark (`single-tet/*/matrices/mass_*.csv`).
//!
//! **Oriented sub-tetrahedra.** Each sub-tetrahedron counts with the sign that the same
//! sub-tetrahedron has when built from the ideal points of its tetrahedron (tet centroid, face
//! centroid, edge midpoint), which always form a proper decomposition. For ordinary
//! tetrahedra every sign is +1 and nothing changes. Where the Workbench construction folds —
//! surface nodes whose fictitious diameter 1.1 d0 exceeds the tet's edges, as in four tets at
//! the notch tip of the cross-code TPB mesh — face points leave their faces and the unsigned
//! sub-volumes overlap (they add up to 1.098 times the tet there); the oriented ones still
//! partition the tetrahedron exactly, so cell volumes add up to the lattice volume and masses
//! to rho V. (The unsigned Workbench `Vol` stays in [`Facet::sub_volume`].)

use nalgebra::{Matrix3, Matrix6, Point3, Vector3};

use crate::tessellation::{FACET_FACE, FACET_NODE_I, FACET_NODE_J, Facet, signed_tet_volume};

/// Error of the cell computations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// The facet list is not 12 facets per tetrahedron.
    #[error(
        "{facets} facets for {tets} tetrahedra; expected 12 per tetrahedron. Fix: pass the facets \
         as `tessellate` returns them for these tetrahedra"
    )]
    FacetCount {
        /// Number of facets given.
        facets: usize,
        /// Number of tetrahedra given.
        tets: usize,
    },
    /// A tetrahedron refers to a node that does not exist.
    #[error("tetrahedron {tet} refers to node {node}, but there are only {nodes} nodes")]
    TetNodeIndex {
        /// Tetrahedron index.
        tet: usize,
        /// The bad node index.
        node: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// A facet is not where the Workbench order puts it.
    #[error(
        "facet {facet} does not belong to tetrahedron {tet} in the Workbench order. Fix: pass \
         the facets as `tessellate` returns them"
    )]
    FacetOrder {
        /// Facet index.
        facet: usize,
        /// Tetrahedron expected.
        tet: usize,
    },
    /// The density is not positive and finite.
    #[error("density {density} t/mm^3 is not positive. Fix: give e.g. 2.4e-9 t/mm^3 (2400 kg/m^3)")]
    BadDensity {
        /// The value given, t/mm^3.
        density: f64,
    },
}

/// Geometric (density-free) properties of the cell of a node, about the node position x_I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellProperties {
    /// Cell volume, mm^3.
    pub volume: f64,
    /// First moment int (x - x_I) dV, mm^4.
    pub first_moment: Vector3<f64>,
    /// Second moments int (x - x_I)(x - x_I)^T dV, mm^5 (symmetric).
    pub second_moment: Matrix3<f64>,
}

impl Default for CellProperties {
    fn default() -> Self {
        Self {
            volume: 0.0,
            first_moment: Vector3::zeros(),
            second_moment: Matrix3::zeros(),
        }
    }
}

impl CellProperties {
    /// Adds the sub-tetrahedron (apex, v1, v2, v3) (formulation.md §1.6) with its unsigned
    /// volume.
    #[inline]
    pub fn add_sub_tet(&mut self, apex: &Point3<f64>, v: &[Point3<f64>; 3]) {
        self.add_oriented_sub_tet(apex, v, 1.0);
    }

    /// Adds the sub-tetrahedron (apex, v1, v2, v3) with volume `sign` |V| (`sign` = +1 or
    /// -1, see the module doc: oriented decomposition).
    #[inline]
    pub fn add_oriented_sub_tet(&mut self, apex: &Point3<f64>, v: &[Point3<f64>; 3], sign: f64) {
        let a = [v[0] - apex, v[1] - apex, v[2] - apex];
        let volume = sign * a[0].dot(&a[1].cross(&a[2])).abs() / 6.0;
        let sum = a[0] + a[1] + a[2];
        self.volume += volume;
        self.first_moment += sum * (0.25 * volume);
        // X^T C X = 0.05 (sum_k a_k a_k^T + s s^T), s = a_1 + a_2 + a_3.
        let second = a[0] * a[0].transpose()
            + a[1] * a[1].transpose()
            + a[2] * a[2].transpose()
            + sum * sum.transpose();
        self.second_moment += second * (0.05 * volume);
    }

    /// Centroid of the cell relative to the node, first moment / volume, mm.
    pub fn centroid_offset(&self) -> Vector3<f64> {
        self.first_moment / self.volume
    }

    /// Mass properties for density `rho` (t/mm^3).
    pub fn with_density(&self, rho: f64) -> NodeMass {
        let second_moment = self.second_moment * rho;
        NodeMass {
            mass: rho * self.volume,
            static_moment: self.first_moment * rho,
            second_moment,
            inertia: Matrix3::identity() * second_moment.trace() - second_moment,
        }
    }
}

/// Mass properties of a node (its cell), about the node position (formulation.md §1.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeMass {
    /// Mass m = rho V, t.
    pub mass: f64,
    /// Static moment S = int (x - x_I) dm, t mm.
    pub static_moment: Vector3<f64>,
    /// Second moments Sigma = int (x - x_I)(x - x_I)^T dm, t mm^2.
    pub second_moment: Matrix3<f64>,
    /// Rotational inertia about the node J = tr(Sigma) I - Sigma, t mm^2.
    pub inertia: Matrix3<f64>,
}

/// Diagonal (lumped) node mass: translational mass and the diagonal of the rotational inertia
/// about the node (static-moment coupling and products of inertia dropped), for explicit
/// solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LumpedMass {
    /// Mass for each of u_x, u_y, u_z, t.
    pub mass: f64,
    /// Rotational inertia for theta_x, theta_y, theta_z: (J_xx, J_yy, J_zz), t mm^2.
    pub rotational: Vector3<f64>,
}

impl NodeMass {
    /// The 6x6 mass matrix about the node for the DOFs (u_x, u_y, u_z, theta_x, theta_y,
    /// theta_z): [[m I, -[S]x], [[S]x, J]] with [S]x the cross-product matrix of S
    /// (kinetic energy of the rigid cell, u(x) = u + theta x (x - x_I)).
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        let s = self.static_moment.cross_matrix();
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&s);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia);
        out
    }

    /// Lumped (diagonal) form, see [`LumpedMass`].
    pub fn lumped(&self) -> LumpedMass {
        LumpedMass {
            mass: self.mass,
            rotational: self.inertia.diagonal(),
        }
    }
}

/// Cell properties of every node from the facets of the tessellation: each facet adds its
/// sub-tetrahedron (x_i, T, F, E) to node i and (x_j, T, F, E) to node j, oriented (module
/// doc). `facets` must be as [`crate::tessellation::tessellate`] returns them for `tets`: 12
/// consecutive facets per tetrahedron in the Workbench order. Nodes touched by no facet get
/// zero. Sequential, so the sums do not depend on the number of threads.
pub fn cell_properties(
    nodes: &[Point3<f64>],
    tets: &[[usize; 4]],
    facets: &[Facet],
) -> Result<Vec<CellProperties>, CellError> {
    if facets.len() != 12 * tets.len() {
        return Err(CellError::FacetCount {
            facets: facets.len(),
            tets: tets.len(),
        });
    }
    let mut out = vec![CellProperties::default(); nodes.len()];
    for (t, (tet, block)) in tets.iter().zip(facets.chunks_exact(12)).enumerate() {
        if let Some(&bad) = tet.iter().find(|&&q| q >= nodes.len()) {
            return Err(CellError::TetNodeIndex {
                tet: t,
                node: bad,
                nodes: nodes.len(),
            });
        }
        let x = tet.map(|q| nodes[q]);
        let centroid = Point3::from((x[0].coords + x[1].coords + x[2].coords + x[3].coords) / 4.0);
        for (k, f) in block.iter().enumerate() {
            let (li, lj) = (FACET_NODE_I[k], FACET_NODE_J[k]);
            if f.tet != t || f.i != tet[li] || f.j != tet[lj] {
                return Err(CellError::FacetOrder {
                    facet: 12 * t + k,
                    tet: t,
                });
            }
            // Ideal (always proper) points of the same facet: face centroid and edge midpoint.
            let face = FACET_FACE[k];
            let mut fc = Vector3::zeros();
            for (q, xq) in x.iter().enumerate() {
                if q != face {
                    fc += xq.coords;
                }
            }
            let face_centroid = Point3::from(fc / 3.0);
            let edge_mid = Point3::from((x[li].coords + x[lj].coords) / 2.0);
            for (local, node) in [(li, f.i), (lj, f.j)] {
                let ideal = signed_tet_volume(&x[local], &centroid, &face_centroid, &edge_mid);
                let real =
                    signed_tet_volume(&x[local], &f.vertices[0], &f.vertices[1], &f.vertices[2]);
                let sign = if ideal * real < 0.0 { -1.0 } else { 1.0 };
                out[node].add_oriented_sub_tet(&nodes[node], &f.vertices, sign);
            }
        }
    }
    Ok(out)
}

/// Mass properties of every node for a uniform density `rho` (t/mm^3; 2400 kg/m^3 =
/// 2.4e-9 t/mm^3), see [`cell_properties`].
pub fn node_masses(
    nodes: &[Point3<f64>],
    tets: &[[usize; 4]],
    facets: &[Facet],
    rho: f64,
) -> Result<Vec<NodeMass>, CellError> {
    if !(rho.is_finite() && rho > 0.0) {
        return Err(CellError::BadDensity { density: rho });
    }
    Ok(cell_properties(nodes, tets, facets)?
        .iter()
        .map(|c| c.with_density(rho))
        .collect())
}

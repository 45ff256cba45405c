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

use nalgebra::{Matrix3, Matrix6, Point3, Vector3};

use crate::tessellation::Facet;

/// Error of the cell computations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// A facet refers to a node that does not exist.
    #[error(
        "facet {facet} joins nodes {i} and {j}, but there are only {nodes} nodes. Fix: pass the \
         node list the facets were computed from"
    )]
    NodeIndex {
        /// Facet index.
        facet: usize,
        /// Its node I.
        i: usize,
        /// Its node J.
        j: usize,
        /// Number of nodes.
        nodes: usize,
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
    /// Adds the sub-tetrahedron (apex, v1, v2, v3) (formulation.md §1.6).
    #[inline]
    pub fn add_sub_tet(&mut self, apex: &Point3<f64>, v: &[Point3<f64>; 3]) {
        let a = [v[0] - apex, v[1] - apex, v[2] - apex];
        let volume = a[0].dot(&a[1].cross(&a[2])).abs() / 6.0;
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
/// sub-tetrahedron (x_i, T, F, E) to node i and (x_j, T, F, E) to node j. Nodes touched by no
/// facet get zero. Sequential, so the sums do not depend on the number of threads.
pub fn cell_properties(
    nodes: &[Point3<f64>],
    facets: &[Facet],
) -> Result<Vec<CellProperties>, CellError> {
    let mut out = vec![CellProperties::default(); nodes.len()];
    for (k, f) in facets.iter().enumerate() {
        if f.i >= nodes.len() || f.j >= nodes.len() {
            return Err(CellError::NodeIndex {
                facet: k,
                i: f.i,
                j: f.j,
                nodes: nodes.len(),
            });
        }
        out[f.i].add_sub_tet(&nodes[f.i], &f.vertices);
        out[f.j].add_sub_tet(&nodes[f.j], &f.vertices);
    }
    Ok(out)
}

/// Mass properties of every node for a uniform density `rho` (t/mm^3; 2400 kg/m^3 =
/// 2.4e-9 t/mm^3), see [`cell_properties`].
pub fn node_masses(
    nodes: &[Point3<f64>],
    facets: &[Facet],
    rho: f64,
) -> Result<Vec<NodeMass>, CellError> {
    if !(rho.is_finite() && rho > 0.0) {
        return Err(CellError::BadDensity { density: rho });
    }
    Ok(cell_properties(nodes, facets)?
        .iter()
        .map(|c| c.with_density(rho))
        .collect())
}

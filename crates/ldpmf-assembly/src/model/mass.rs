//! Node masses of the model (formulation.md §1.6): lumped (diagonal) for the explicit solver,
//! the consistent 6×6 rigid-cell matrix per node for modal analysis and implicit solvers.

use ldpmf_geometry::cell::LumpedMass;
use nalgebra::Matrix6;

use super::{DOFS_PER_NODE, Model};

impl Model {
    /// Lumped mass of every node: translational mass (t) and the diagonal of the rotational
    /// inertia about the node (t mm²) (formulation.md §1.6, "Explicit solvers use the diagonal").
    pub fn lumped_masses(&self) -> Vec<LumpedMass> {
        self.masses.iter().map(|m| m.lumped()).collect()
    }

    /// Lumped mass as a flat diagonal, one entry per DOF in the order `6 n + k`
    /// (t for translations, t mm² for rotations).
    pub fn lumped_diagonal(&self) -> Vec<f64> {
        let mut d = Vec::with_capacity(DOFS_PER_NODE * self.n_nodes());
        for m in &self.masses {
            let l = m.lumped();
            d.extend_from_slice(&[
                l.mass,
                l.mass,
                l.mass,
                l.rotational.x,
                l.rotational.y,
                l.rotational.z,
            ]);
        }
        d
    }

    /// The consistent 6×6 mass matrix of every node about its position,
    /// [[m I, −[S]×], [[S]×, J]] (formulation.md §1.6).
    pub fn node_mass_matrices(&self) -> Vec<Matrix6<f64>> {
        self.masses.iter().map(|m| m.mass_matrix()).collect()
    }

    /// Total mass of the model, t.
    pub fn total_mass(&self) -> f64 {
        self.masses.iter().map(|m| m.mass).sum()
    }
}

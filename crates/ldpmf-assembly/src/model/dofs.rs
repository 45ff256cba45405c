//! Degrees of freedom of the model (formulation.md §0, §2): every node carries six DOFs
//! q = [u_x, u_y, u_z, θ_x, θ_y, θ_z] (mm, rad); the flat DOF index of component `k` of node
//! `n` is `6 n + k` (the order of Abaqus, Chrono and OAS).

use crate::kinematics::{NodeDofs, NodeLoad};

/// Number of degrees of freedom per node.
pub const DOFS_PER_NODE: usize = 6;

/// One of the six degrees of freedom of a node (formulation.md §0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dof {
    /// Translation along x, mm.
    Ux,
    /// Translation along y, mm.
    Uy,
    /// Translation along z, mm.
    Uz,
    /// Rotation about x, rad.
    Rx,
    /// Rotation about y, rad.
    Ry,
    /// Rotation about z, rad.
    Rz,
}

impl Dof {
    /// The six DOFs in the order of the flat index.
    pub const ALL: [Dof; 6] = [Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx, Dof::Ry, Dof::Rz];

    /// Position k = 0..6 of this DOF inside a node (flat index `6 n + k`).
    #[inline]
    pub const fn offset(self) -> usize {
        self as usize
    }

    /// The DOF at position `k` (0..6), `None` otherwise.
    pub fn from_offset(k: usize) -> Option<Dof> {
        Self::ALL.get(k).copied()
    }

    /// True for the three translations.
    #[inline]
    pub const fn is_translation(self) -> bool {
        (self as usize) < 3
    }

    /// Short name as in OAS decks and our CSV headers (`ux` … `rz`).
    pub const fn name(self) -> &'static str {
        match self {
            Dof::Ux => "ux",
            Dof::Uy => "uy",
            Dof::Uz => "uz",
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
        }
    }
}

/// Flat DOF index `6 node + dof` (module doc).
#[inline]
pub const fn dof_index(node: usize, dof: Dof) -> usize {
    DOFS_PER_NODE * node + dof.offset()
}

/// Component `dof` of the node's DOFs (mm or rad).
#[inline]
pub fn get(q: &NodeDofs, dof: Dof) -> f64 {
    match dof {
        Dof::Ux => q.u.x,
        Dof::Uy => q.u.y,
        Dof::Uz => q.u.z,
        Dof::Rx => q.theta.x,
        Dof::Ry => q.theta.y,
        Dof::Rz => q.theta.z,
    }
}

/// Sets component `dof` of the node's DOFs (mm or rad).
#[inline]
pub fn set(q: &mut NodeDofs, dof: Dof, value: f64) {
    match dof {
        Dof::Ux => q.u.x = value,
        Dof::Uy => q.u.y = value,
        Dof::Uz => q.u.z = value,
        Dof::Rx => q.theta.x = value,
        Dof::Ry => q.theta.y = value,
        Dof::Rz => q.theta.z = value,
    }
}

/// Component `dof` of a nodal load (force N for translations, moment N mm for rotations).
#[inline]
pub fn load_component(f: &NodeLoad, dof: Dof) -> f64 {
    match dof {
        Dof::Ux => f.force.x,
        Dof::Uy => f.force.y,
        Dof::Uz => f.force.z,
        Dof::Rx => f.moment.x,
        Dof::Ry => f.moment.y,
        Dof::Rz => f.moment.z,
    }
}

/// Node DOFs to the flat vector (length 6 × nodes) in the order of [`dof_index`].
pub fn to_flat(q: &[NodeDofs], out: &mut Vec<f64>) {
    out.clear();
    out.extend(
        q.iter()
            .flat_map(|d| [d.u.x, d.u.y, d.u.z, d.theta.x, d.theta.y, d.theta.z]),
    );
}

/// Flat vector (length 6 × nodes) to node DOFs; a trailing partial node is ignored.
pub fn from_flat(flat: &[f64]) -> Vec<NodeDofs> {
    flat.chunks_exact(DOFS_PER_NODE)
        .map(|c| {
            NodeDofs::new(
                nalgebra::Vector3::new(c[0], c[1], c[2]),
                nalgebra::Vector3::new(c[3], c[4], c[5]),
            )
        })
        .collect()
}

/// Nodal loads to the flat vector (length 6 × nodes).
pub fn loads_to_flat(f: &[NodeLoad]) -> Vec<f64> {
    f.iter()
        .flat_map(|l| {
            [
                l.force.x, l.force.y, l.force.z, l.moment.x, l.moment.y, l.moment.z,
            ]
        })
        .collect()
}

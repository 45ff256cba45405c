//! An FE block: nodes with three translational DOFs, linear tetrahedra, a material per element
//! (the OAS `MechNode` / `MechanicalTet` / `TensMechMaterial` of the cross-code TPB deck).
//!
//! Assembly: the sparse stiffness and consistent mass (faer, 3 n × 3 n, node-major DOFs) from
//! element triplets; the internal forces K u element by element in two parallel passes (rayon):
//! (1) each element's four nodal forces V σ ∇N_a into a [`FeWorkspace`], (2) each node sums
//! those of its elements in a fixed (increasing element) order. No allocation per call, and
//! the sums do not depend on the number of threads (same bits with 1 or 2 threads).

use super::tet4::{SymmetricTensor, Tet4};
use super::{ElasticMaterial, FeError};
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// One linear tetrahedron of a block: four node indices (0-based into the block's nodes) and
/// a material index (0-based into the block's materials).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeElement {
    /// Node indices.
    pub nodes: [usize; 4],
    /// Material index.
    pub material: usize,
}

/// One incidence of a node: element `element`, where the node is local node `local`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Incidence {
    element: u32,
    local: u8,
}

/// Lamé constants of a material, precomputed for the force sweep (MPa).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lame {
    lambda: f64,
    two_mu: f64,
}

/// Scratch memory of [`FeMesh::internal_forces`]: the four nodal forces of every element.
#[derive(Debug, Clone, PartialEq)]
pub struct FeWorkspace {
    /// f_a = V σ ∇N_a per element, N (written for the loaded elements only).
    element_forces: Vec<[Vector3<f64>; 4]>,
    /// Per node: its displacement is not zero.
    node_moving: Vec<bool>,
    /// Per element: one of its nodes moves (its forces are in `element_forces`).
    element_loaded: Vec<bool>,
}

/// An elastic FE block (mm, t, MPa).
#[derive(Debug, Clone, PartialEq)]
pub struct FeMesh {
    nodes: Vec<Point3<f64>>,
    elements: Vec<FeElement>,
    materials: Vec<ElasticMaterial>,
    /// Lamé constants per material (same order as `materials`).
    lame: Vec<Lame>,
    tets: Vec<Tet4>,
    /// CSR over nodes: incidences of node i are `incidences[offsets[i]..offsets[i + 1]]`, in
    /// increasing element order.
    offsets: Vec<usize>,
    incidences: Vec<Incidence>,
}

/// Elements per rayon task in the parallel passes (small blocks stay sequential).
const MIN_CHUNK: usize = 512;

impl FeMesh {
    /// A checked block: finite node coordinates (mm), valid node and material indices,
    /// non-degenerate elements, valid materials.
    pub fn new(
        nodes: Vec<Point3<f64>>,
        elements: Vec<FeElement>,
        materials: Vec<ElasticMaterial>,
    ) -> Result<Self, FeError> {
        for (node, p) in nodes.iter().enumerate() {
            if !p.coords.iter().all(|c| c.is_finite()) {
                return Err(FeError::NonFiniteNode {
                    node,
                    coords: [p.x, p.y, p.z],
                });
            }
        }
        for (i, m) in materials.iter().enumerate() {
            m.validate(i)?;
        }
        if elements.len() > u32::MAX as usize {
            return Err(FeError::BadArgument {
                what: "number of FE elements",
                value: elements.len().to_string(),
                fix: "split the block (at most 2^32 - 1 elements)",
            });
        }
        let mut tets = Vec::with_capacity(elements.len());
        for (e, el) in elements.iter().enumerate() {
            if let Some(&node) = el.nodes.iter().find(|&&n| n >= nodes.len()) {
                return Err(FeError::NodeIndex {
                    element: e,
                    node,
                    nodes: nodes.len(),
                });
            }
            if el.material >= materials.len() {
                return Err(FeError::MaterialIndex {
                    element: e,
                    material: el.material,
                    materials: materials.len(),
                });
            }
            tets.push(Tet4::new(&el.nodes.map(|n| nodes[n]), e)?);
        }
        let mut counts = vec![0usize; nodes.len() + 1];
        for el in &elements {
            for &n in &el.nodes {
                counts[n + 1] += 1;
            }
        }
        for i in 0..nodes.len() {
            counts[i + 1] += counts[i];
        }
        let offsets = counts;
        let mut fill = offsets.clone();
        let mut incidences = vec![
            Incidence {
                element: 0,
                local: 0
            };
            4 * elements.len()
        ];
        for (e, el) in elements.iter().enumerate() {
            for (a, &n) in el.nodes.iter().enumerate() {
                incidences[fill[n]] = Incidence {
                    element: e as u32,
                    local: a as u8,
                };
                fill[n] += 1;
            }
        }
        let lame = materials
            .iter()
            .map(|m| Lame {
                lambda: m.lame_lambda(),
                two_mu: 2.0 * m.shear_modulus(),
            })
            .collect();
        Ok(Self {
            nodes,
            elements,
            materials,
            lame,
            tets,
            offsets,
            incidences,
        })
    }

    /// Node positions, mm.
    pub fn nodes(&self) -> &[Point3<f64>] {
        &self.nodes
    }

    /// Elements.
    pub fn elements(&self) -> &[FeElement] {
        &self.elements
    }

    /// Materials.
    pub fn materials(&self) -> &[ElasticMaterial] {
        &self.materials
    }

    /// Reference geometry of every element (same order as [`FeMesh::elements`]).
    pub fn tets(&self) -> &[Tet4] {
        &self.tets
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of DOFs, 3 × nodes.
    pub fn n_dofs(&self) -> usize {
        3 * self.nodes.len()
    }

    /// Material of element `e`.
    #[inline]
    pub fn material_of(&self, e: usize) -> &ElasticMaterial {
        &self.materials[self.elements[e].material]
    }

    /// Total volume, mm³.
    pub fn volume(&self) -> f64 {
        self.tets.iter().map(|t| t.volume).sum()
    }

    /// Total mass Σ ρ V, t.
    pub fn mass(&self) -> f64 {
        self.tets
            .iter()
            .zip(&self.elements)
            .map(|(t, el)| t.volume * self.materials[el.material].density_t_per_mm3)
            .sum()
    }

    /// The four nodal displacements of element `e` from the block's displacement field.
    #[inline]
    pub fn element_displacements(&self, e: usize, u: &[Vector3<f64>]) -> [Vector3<f64>; 4] {
        self.elements[e].nodes.map(|n| u[n])
    }

    /// Lumped (row-sum) nodal masses Σ ρ V / 4 over the node's elements, t.
    pub fn lumped_masses(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.nodes.len()];
        for (i, mi) in m.iter_mut().enumerate() {
            for inc in &self.incidences[self.offsets[i]..self.offsets[i + 1]] {
                let e = inc.element as usize;
                *mi += self.tets[e].lumped_mass(self.material_of(e));
            }
        }
        m
    }

    fn check_len(&self, what: &'static str, got: usize) -> Result<(), FeError> {
        if got != self.nodes.len() {
            return Err(FeError::Length {
                what,
                expected: self.nodes.len(),
                got,
                per: "FE node",
            });
        }
        Ok(())
    }

    fn sparse_from_blocks(
        &self,
        block: impl Fn(usize, usize, usize) -> nalgebra::Matrix3<f64>,
    ) -> Result<SparseColMat<usize, f64>, FeError> {
        let mut triplets = Vec::with_capacity(self.elements.len() * 144);
        for (e, el) in self.elements.iter().enumerate() {
            for a in 0..4 {
                for b in 0..4 {
                    let k = block(e, a, b);
                    for i in 0..3 {
                        for j in 0..3 {
                            let v = k[(i, j)];
                            if v != 0.0 {
                                triplets.push(Triplet::new(
                                    3 * el.nodes[a] + i,
                                    3 * el.nodes[b] + j,
                                    v,
                                ));
                            }
                        }
                    }
                }
            }
        }
        let n = self.n_dofs();
        SparseColMat::try_new_from_triplets(n, n, &triplets)
            .map_err(|err| FeError::Sparse(format!("{err:?}")))
    }

    /// The assembled elastic stiffness (N/mm), 3 n × 3 n, node-major DOFs. Symmetric
    /// positive semi-definite with six zero eigenvalues for a free connected block.
    pub fn stiffness_matrix(&self) -> Result<SparseColMat<usize, f64>, FeError> {
        self.sparse_from_blocks(|e, a, b| self.tets[e].stiffness_block(self.material_of(e), a, b))
    }

    /// The assembled consistent mass (t), 3 n × 3 n, node-major DOFs.
    pub fn consistent_mass_matrix(&self) -> Result<SparseColMat<usize, f64>, FeError> {
        self.sparse_from_blocks(|e, a, b| {
            let m = self.tets[e].volume * self.material_of(e).density_t_per_mm3 / 20.0;
            nalgebra::Matrix3::from_diagonal_element(if a == b { 2.0 * m } else { m })
        })
    }

    /// Scratch memory for [`FeMesh::internal_forces`] (allocate once, reuse every step).
    pub fn workspace(&self) -> FeWorkspace {
        FeWorkspace {
            element_forces: vec![[Vector3::zeros(); 4]; self.elements.len()],
            node_moving: vec![false; self.nodes.len()],
            element_loaded: vec![false; self.elements.len()],
        }
    }

    /// Internal forces f = K u (N) of the displacement field `u` (mm, one per node), written to
    /// `forces` (overwritten). Parallel (rayon), allocation-free, deterministic: the same bits
    /// with any number of threads.
    pub fn internal_forces(
        &self,
        u: &[Vector3<f64>],
        forces: &mut [Vector3<f64>],
        workspace: &mut FeWorkspace,
    ) -> Result<(), FeError> {
        self.check_len("FE displacements", u.len())?;
        self.check_len("FE forces", forces.len())?;
        if workspace.element_forces.len() != self.elements.len() {
            return Err(FeError::Length {
                what: "FE workspace (make it with FeMesh::workspace)",
                expected: self.elements.len(),
                got: workspace.element_forces.len(),
                per: "FE element",
            });
        }
        self.check_len(
            "FE workspace nodes (make it with FeMesh::workspace)",
            workspace.node_moving.len(),
        )?;
        // An element at rest carries no force (exactly: the law is linear), and a node whose
        // elements are all at rest has none. Skipping them matters for a statically condensed
        // end zone, whose interior is at rest in every stiffness product: only the elements at
        // the interface are read and written.
        let FeWorkspace {
            element_forces,
            node_moving,
            element_loaded,
        } = workspace;
        node_moving
            .par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .zip(u)
            .for_each(|(m, v)| *m = v.x != 0.0 || v.y != 0.0 || v.z != 0.0);
        let moving = &*node_moving;
        element_forces
            .par_iter_mut()
            .zip(element_loaded.par_iter_mut())
            .with_min_len(MIN_CHUNK)
            .enumerate()
            .for_each(|(e, (out, loaded))| {
                *loaded = self.elements[e].nodes.iter().any(|&n| moving[n]);
                if !*loaded {
                    return;
                }
                let ue = self.element_displacements(e, u);
                let t = &self.tets[e];
                let c = self.lame[self.elements[e].material];
                let s = t
                    .strain(&ue)
                    .hooke_lame(c.lambda * t.volume, c.two_mu * t.volume);
                for (o, g) in out.iter_mut().zip(&t.gradients) {
                    *o = s.mul_vector(g);
                }
            });
        let (ef, loaded) = (&*element_forces, &*element_loaded);
        forces
            .par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .enumerate()
            .for_each(|(i, f)| {
                let mut acc = Vector3::zeros();
                for inc in &self.incidences[self.offsets[i]..self.offsets[i + 1]] {
                    if loaded[inc.element as usize] {
                        acc += ef[inc.element as usize][inc.local as usize];
                    }
                }
                *f = acc;
            });
        Ok(())
    }

    /// Stress of every element (MPa) for the displacement field `u` (mm).
    pub fn element_stresses(&self, u: &[Vector3<f64>]) -> Result<Vec<SymmetricTensor>, FeError> {
        self.check_len("FE displacements", u.len())?;
        Ok((0..self.elements.len())
            .map(|e| self.tets[e].stress(self.material_of(e), &self.element_displacements(e, u)))
            .collect())
    }

    /// Strain energy ½ uᵀ K u, N mm.
    pub fn strain_energy(&self, u: &[Vector3<f64>]) -> Result<f64, FeError> {
        self.check_len("FE displacements", u.len())?;
        Ok((0..self.elements.len())
            .map(|e| {
                self.tets[e].strain_energy(self.material_of(e), &self.element_displacements(e, u))
            })
            .sum())
    }

    /// A stable central-difference time step (s) for the block with the lumped mass:
    /// min over elements of 2/ω_max^e ([`Tet4::max_angular_frequency`]); the element bound
    /// (Irons' theorem: ω_max of the assembly ≤ max_e ω_max^e) makes it safe. Multiply by a
    /// safety factor (issue #5: 0.9). Infinite for an empty or massless block.
    pub fn stable_time_step(&self) -> f64 {
        self.tets
            .par_iter()
            .with_min_len(MIN_CHUNK)
            .enumerate()
            .map(|(e, t)| 2.0 / t.max_angular_frequency(self.material_of(e)))
            .reduce(|| f64::INFINITY, f64::min)
    }

    /// Nodes inside the box [min − tol, max + tol] (mm), ascending.
    pub fn nodes_in_box(&self, min: &Point3<f64>, max: &Point3<f64>, tol_mm: f64) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| {
                let p = &self.nodes[i];
                (0..3).all(|k| p[k] >= min[k] - tol_mm && p[k] <= max[k] + tol_mm)
            })
            .collect()
    }

    /// Axis-aligned bounding box (min, max) of the nodes, mm; `None` for no nodes.
    pub fn bounding_box(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = self.nodes.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for p in &self.nodes {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }
}

/// The six tetrahedra of the Kuhn (Freudenthal) split of a unit cube along its main diagonal
/// corner 0 → corner 7 (corner index = x + 2 y + 4 z): for each permutation of the axes, the
/// path 0 → e_p1 → e_p1 + e_p2 → 7. The same split in every cell of a structured grid gives
/// a conforming mesh (matching face diagonals).
const KUHN_TETS: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// A structured tetrahedral mesh of the box [min, max] (mm): `divisions` = (n_x, n_y, n_z)
/// hexahedral cells, each split into 6 tetrahedra of equal volume (Kuhn split along the
/// main diagonal of every cell), one material. Node (i, j, k) has index
/// i + (n_x + 1)(j + (n_y + 1) k) and sits at min + (i Δx, j Δy, k Δz). Every face of the
/// box is a plane of element faces, so LDPM nodes on an interface face can be tied into it
/// (used for the EN 14651 beam ends).
pub fn structured_box(
    min: Point3<f64>,
    max: Point3<f64>,
    divisions: [usize; 3],
    material: ElasticMaterial,
) -> Result<FeMesh, FeError> {
    if divisions.contains(&0) {
        return Err(FeError::BadArgument {
            what: "structured_box divisions",
            value: format!("{divisions:?}"),
            fix: "give at least one cell per direction",
        });
    }
    if !(0..3).all(|k| min[k].is_finite() && max[k].is_finite() && max[k] > min[k]) {
        return Err(FeError::BadArgument {
            what: "structured_box corners (min, max) in mm",
            value: format!("{:?}, {:?}", [min.x, min.y, min.z], [max.x, max.y, max.z]),
            fix: "give finite corners with max > min in x, y and z",
        });
    }
    let [nx, ny, nz] = divisions;
    let id = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    let coord = |k: usize, i: usize, n: usize| {
        if i == n {
            max[k]
        } else {
            min[k] + (max[k] - min[k]) * (i as f64) / (n as f64)
        }
    };
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(Point3::new(
                    coord(0, i, nx),
                    coord(1, j, ny),
                    coord(2, k, nz),
                ));
            }
        }
    }
    let mut elements = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let corner = |c: usize| id(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
                for t in KUHN_TETS {
                    elements.push(FeElement {
                        nodes: t.map(corner),
                        material: 0,
                    });
                }
            }
        }
    }
    FeMesh::new(nodes, elements, vec![material])
}

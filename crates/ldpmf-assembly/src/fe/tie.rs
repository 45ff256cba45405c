//! Hanging-node ties of LDPM nodes (slaves) to an FE block (masters), issue #5.
//!
//! An LDPM node at x_s inside (or on a face of) FE element e follows the FE displacement
//! field: u_s = Σ_a N_a(x_s) u_a, N_a the barycentric coordinates of x_s in e. Written for all
//! ties, q_slave = T u_master with a sparse T; virtual work then sends the slave loads and
//! masses back through the transpose, f_master += Tᵀ f_slave, M_master += Tᵀ M_slave T
//! (row-sum lumped: m_a += N_a m_s, since Σ_b N_b = 1).
//!
//! **Rotations** ([`RotationTie`]). The OAS deck of the cross-code TPB test ties only the three
//! translations: `MechHangingNode::apply` makes one `JointDoF` per direction i < 3 with the
//! element's shape functions as multipliers, so the particle's rotations stay free DOFs,
//! governed by its LDPM facets, and keep their rotational inertia; JAX-LDPM's TPB benchmark
//! (`benchmarks/three_point_bending/example.py`) also ties, returns and lumps only the
//! translational part. That is the default here
//! ([`RotationTie::Free`]) — it reproduces the reference deck, it imposes nothing the
//! continuum does not define (a Cauchy continuum has no independent rotation field), and it
//! does not over-constrain the interface facets: the free rotations are set by the equilibrium
//! of the particle's own facets. The alternative [`RotationTie::HalfCurl`] slaves
//! θ_s = ½ curl u = ½ Σ_a ∇N_a × u_a (constant per linear tet, also linear in the master
//! DOFs); it makes the interface stiffer (rotations jump between neighbouring tets) and is
//! offered for studies only. With `HalfCurl` the slave's moment goes back through the
//! transpose, f_a += ½ m × ∇N_a; its rotational inertia has no row-sum lumped image (the rows
//! of the rotation part of T sum to zero) and is dropped by [`TieSet::add_lumped_masses`].

use super::mesh::FeMesh;
use super::{FeError, Tet4};
use crate::kinematics::{NodeDofs, NodeLoad};
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{Point3, Vector3};

/// What the rotations of a slave LDPM node do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RotationTie {
    /// Rotations stay free DOFs of the LDPM node (OAS `MechHangingNode`; default).
    #[default]
    Free,
    /// θ_slave = ½ curl u of the containing element (constant per linear tet).
    HalfCurl,
}

/// Options of the tie search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TieOptions {
    /// A slave may lie this far outside its element, mm (nodes on faces and round-off of the
    /// m → mm conversion); default 1e-3 mm. Its weights are then the (exact, linear)
    /// extrapolation, not clamped.
    pub tolerance_mm: f64,
    /// The rotation choice.
    pub rotation: RotationTie,
}

impl Default for TieOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-3,
            rotation: RotationTie::Free,
        }
    }
}

impl TieOptions {
    fn validate(&self) -> Result<(), FeError> {
        if !(self.tolerance_mm.is_finite() && self.tolerance_mm >= 0.0) {
            return Err(FeError::BadArgument {
                what: "TieOptions::tolerance_mm",
                value: self.tolerance_mm.to_string(),
                fix: "give a finite tolerance >= 0 in mm (default 1e-3)",
            });
        }
        Ok(())
    }
}

/// One tie: LDPM node `slave` follows FE element `element` with the weights N_a(x_slave) of its
/// nodes `masters`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HangingNode {
    /// The LDPM node index (as given by the caller).
    pub slave: usize,
    /// The FE element index in the block.
    pub element: usize,
    /// The element's FE node indices (masters).
    pub masters: [usize; 4],
    /// Shape functions N_a(x_slave), Σ = 1.
    pub weights: [f64; 4],
    /// ½ ∇N_a, 1/mm: θ_slave = Σ_a `half_gradients[a]` × u_a (used with
    /// [`RotationTie::HalfCurl`]).
    pub half_gradients: [Vector3<f64>; 4],
}

impl HangingNode {
    fn new(mesh: &FeMesh, slave: usize, element: usize, weights: [f64; 4]) -> Self {
        let t: &Tet4 = &mesh.tets()[element];
        Self {
            slave,
            element,
            masters: mesh.elements()[element].nodes,
            weights,
            half_gradients: t.gradients.map(|g| g * 0.5),
        }
    }

    /// Slave translation u_s = Σ_a N_a u_a, mm, from the FE field `u_fe` (one per FE node).
    #[inline]
    pub fn translation(&self, u_fe: &[Vector3<f64>]) -> Vector3<f64> {
        let mut u = Vector3::zeros();
        for (w, &n) in self.weights.iter().zip(&self.masters) {
            u += u_fe[n] * *w;
        }
        u
    }

    /// Slave rotation ½ curl u of the element, rad (for [`RotationTie::HalfCurl`]).
    #[inline]
    pub fn rotation(&self, u_fe: &[Vector3<f64>]) -> Vector3<f64> {
        let mut t = Vector3::zeros();
        for (g, &n) in self.half_gradients.iter().zip(&self.masters) {
            t += g.cross(&u_fe[n]);
        }
        t
    }

    /// Adds Tᵀ of a slave force (N) to the FE forces: f_a += N_a f.
    #[inline]
    pub fn add_force_transpose(&self, force: &Vector3<f64>, f_fe: &mut [Vector3<f64>]) {
        for (w, &n) in self.weights.iter().zip(&self.masters) {
            f_fe[n] += force * *w;
        }
    }

    /// Adds Tᵀ of a slave moment (N mm) to the FE forces (HalfCurl only): f_a += ½ m × ∇N_a.
    #[inline]
    pub fn add_moment_transpose(&self, moment: &Vector3<f64>, f_fe: &mut [Vector3<f64>]) {
        for (g, &n) in self.half_gradients.iter().zip(&self.masters) {
            f_fe[n] += moment.cross(g);
        }
    }
}

/// All hanging-node ties of one FE block.
#[derive(Debug, Clone, PartialEq)]
pub struct TieSet {
    ties: Vec<HangingNode>,
    rotation: RotationTie,
    n_fe_nodes: usize,
}

/// A uniform grid of element bounding boxes for the point location.
struct ElementGrid {
    origin: Point3<f64>,
    cell: f64,
    dims: [usize; 3],
    offsets: Vec<usize>,
    elements: Vec<usize>,
}

impl ElementGrid {
    fn new(mesh: &FeMesh, pad: f64) -> Option<Self> {
        let (lo, hi) = mesh.bounding_box()?;
        let n = mesh.elements().len().max(1) as f64;
        let ext = hi - lo;
        let vol = (ext.x.max(1e-12) * ext.y.max(1e-12) * ext.z.max(1e-12)).max(1e-300);
        let mut cell = (vol / n).cbrt().max(ext.max() / 256.0).max(1e-9);
        if !cell.is_finite() {
            cell = 1.0;
        }
        let origin = lo - Vector3::repeat(pad);
        let dims = [0, 1, 2].map(|k| (((ext[k] + 2.0 * pad) / cell).floor() as usize + 1).max(1));
        let ncell = dims[0] * dims[1] * dims[2];
        let range = |e: usize| {
            let el = &mesh.elements()[e];
            let mut a = mesh.nodes()[el.nodes[0]];
            let mut b = a;
            for &nn in &el.nodes[1..] {
                let p = mesh.nodes()[nn];
                for k in 0..3 {
                    a[k] = a[k].min(p[k]);
                    b[k] = b[k].max(p[k]);
                }
            }
            let i0 = [0, 1, 2].map(|k| Self::clamp_index((a[k] - pad - origin[k]) / cell, dims[k]));
            let i1 = [0, 1, 2].map(|k| Self::clamp_index((b[k] + pad - origin[k]) / cell, dims[k]));
            (i0, i1)
        };
        let mut counts = vec![0usize; ncell + 1];
        let id = |i: usize, j: usize, k: usize| i + dims[0] * (j + dims[1] * k);
        for e in 0..mesh.elements().len() {
            let (i0, i1) = range(e);
            for k in i0[2]..=i1[2] {
                for j in i0[1]..=i1[1] {
                    for i in i0[0]..=i1[0] {
                        counts[id(i, j, k) + 1] += 1;
                    }
                }
            }
        }
        for c in 0..ncell {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut elements = vec![0usize; counts[ncell]];
        for e in 0..mesh.elements().len() {
            let (i0, i1) = range(e);
            for k in i0[2]..=i1[2] {
                for j in i0[1]..=i1[1] {
                    for i in i0[0]..=i1[0] {
                        let c = id(i, j, k);
                        elements[fill[c]] = e;
                        fill[c] += 1;
                    }
                }
            }
        }
        Some(Self {
            origin,
            cell,
            dims,
            offsets: counts,
            elements,
        })
    }

    fn clamp_index(v: f64, n: usize) -> usize {
        if v <= 0.0 {
            0
        } else {
            (v.floor() as usize).min(n - 1)
        }
    }

    /// Candidate elements of the cell containing `p` (none if `p` is outside the grid).
    fn candidates(&self, p: &Point3<f64>) -> &[usize] {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let v = (p[k] - self.origin[k]) / self.cell;
            if !(v >= 0.0 && v < self.dims[k] as f64) {
                return &[];
            }
            idx[k] = (v.floor() as usize).min(self.dims[k] - 1);
        }
        let c = idx[0] + self.dims[0] * (idx[1] + self.dims[1] * idx[2]);
        &self.elements[self.offsets[c]..self.offsets[c + 1]]
    }
}

impl TieSet {
    /// Finds the containing FE element of every slave (LDPM node index, position in mm) with a
    /// uniform grid of element bounding boxes; a slave on a shared face or edge goes to the
    /// element it is least outside of, the lowest index on a tie (deterministic).
    pub fn locate(
        mesh: &FeMesh,
        slaves: &[(usize, Point3<f64>)],
        options: &TieOptions,
    ) -> Result<Self, FeError> {
        options.validate()?;
        let grid = ElementGrid::new(mesh, options.tolerance_mm);
        let mut ties = Vec::with_capacity(slaves.len());
        for &(slave, p) in slaves {
            let mut best: Option<(f64, usize, [f64; 4])> = None;
            if let Some(g) = &grid {
                for &e in g.candidates(&p) {
                    let t = &mesh.tets()[e];
                    let w = t.barycentric(&p);
                    let d = t.distance_outside(&w);
                    let better = match best {
                        None => true,
                        Some((bd, be, _)) => d < bd || (d == bd && e < be),
                    };
                    if better {
                        best = Some((d, e, w));
                    }
                }
            }
            match best {
                Some((d, e, w)) if d <= options.tolerance_mm => {
                    ties.push(HangingNode::new(mesh, slave, e, w));
                }
                _ => {
                    return Err(FeError::NotInMesh {
                        slave,
                        x: p.x,
                        y: p.y,
                        z: p.z,
                        nearest: best.map(|b| b.1),
                        distance_mm: best.map_or(f64::INFINITY, |b| b.0),
                        tolerance_mm: options.tolerance_mm,
                    });
                }
            }
        }
        Ok(Self {
            ties,
            rotation: options.rotation,
            n_fe_nodes: mesh.n_nodes(),
        })
    }

    /// Ties with the element given per slave (LDPM node index, position in mm, element index
    /// local to the block), as in the OAS `MechHangingNode` lines (subtract the number of LDPM
    /// tets, 13247 for the TPB deck, from the OAS element index). Checks that each slave lies
    /// in its element within the tolerance.
    pub fn from_elements(
        mesh: &FeMesh,
        slaves: &[(usize, Point3<f64>, usize)],
        options: &TieOptions,
    ) -> Result<Self, FeError> {
        options.validate()?;
        let mut ties = Vec::with_capacity(slaves.len());
        for &(slave, p, e) in slaves {
            let Some(t) = mesh.tets().get(e) else {
                return Err(FeError::ElementIndex {
                    slave,
                    element: e,
                    elements: mesh.elements().len(),
                });
            };
            let w = t.barycentric(&p);
            let d = t.distance_outside(&w);
            if d.is_nan() || d > options.tolerance_mm {
                return Err(FeError::OutsideElement {
                    slave,
                    element: e,
                    x: p.x,
                    y: p.y,
                    z: p.z,
                    distance_mm: d,
                    tolerance_mm: options.tolerance_mm,
                });
            }
            ties.push(HangingNode::new(mesh, slave, e, w));
        }
        Ok(Self {
            ties,
            rotation: options.rotation,
            n_fe_nodes: mesh.n_nodes(),
        })
    }

    /// The ties, in the order of the slaves given.
    pub fn ties(&self) -> &[HangingNode] {
        &self.ties
    }

    /// Number of ties.
    pub fn len(&self) -> usize {
        self.ties.len()
    }

    /// No ties.
    pub fn is_empty(&self) -> bool {
        self.ties.is_empty()
    }

    /// The rotation choice.
    pub fn rotation(&self) -> RotationTie {
        self.rotation
    }

    /// Slave DOFs per tie: 3 (translations, [`RotationTie::Free`]) or 6 ([u; θ], HalfCurl).
    pub fn slave_dofs_per_tie(&self) -> usize {
        match self.rotation {
            RotationTie::Free => 3,
            RotationTie::HalfCurl => 6,
        }
    }

    fn check(
        &self,
        what: &'static str,
        got: usize,
        expected: usize,
        per: &'static str,
    ) -> Result<(), FeError> {
        if got != expected {
            return Err(FeError::Length {
                what,
                expected,
                got,
                per,
            });
        }
        Ok(())
    }

    /// Slave translations (mm), one per tie in tie order, from the FE field (one per FE node).
    pub fn slave_translations(
        &self,
        u_fe: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) -> Result<(), FeError> {
        self.check("FE displacements", u_fe.len(), self.n_fe_nodes, "FE node")?;
        self.check("slave translations", out.len(), self.ties.len(), "tie")?;
        for (o, t) in out.iter_mut().zip(&self.ties) {
            *o = t.translation(u_fe);
        }
        Ok(())
    }

    /// Slave rotations ½ curl u (rad), one per tie; meaningful for [`RotationTie::HalfCurl`]
    /// (with `Free` the rotations are the LDPM node's own DOFs, and this is only the FE value).
    pub fn slave_rotations(
        &self,
        u_fe: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) -> Result<(), FeError> {
        self.check("FE displacements", u_fe.len(), self.n_fe_nodes, "FE node")?;
        self.check("slave rotations", out.len(), self.ties.len(), "tie")?;
        for (o, t) in out.iter_mut().zip(&self.ties) {
            *o = t.rotation(u_fe);
        }
        Ok(())
    }

    /// Adds Tᵀ of the slave forces (N, one per tie) to the FE forces `f_fe` (one per FE node).
    /// With [`RotationTie::Free`] the slave moments stay on the slave's own rotation DOFs.
    /// Sequential in tie order: deterministic.
    pub fn add_transpose_forces(
        &self,
        slave_forces: &[Vector3<f64>],
        f_fe: &mut [Vector3<f64>],
    ) -> Result<(), FeError> {
        self.check("slave forces", slave_forces.len(), self.ties.len(), "tie")?;
        self.check("FE forces", f_fe.len(), self.n_fe_nodes, "FE node")?;
        for (f, t) in slave_forces.iter().zip(&self.ties) {
            t.add_force_transpose(f, f_fe);
        }
        Ok(())
    }

    /// Adds Tᵀ of the slave moments (N mm, one per tie) to the FE forces; an error with
    /// [`RotationTie::Free`] (the moments belong to the slave's free rotations there).
    pub fn add_transpose_moments(
        &self,
        slave_moments: &[Vector3<f64>],
        f_fe: &mut [Vector3<f64>],
    ) -> Result<(), FeError> {
        if self.rotation == RotationTie::Free {
            return Err(FeError::BadArgument {
                what: "TieSet::add_transpose_moments with rotation",
                value: "Free".to_string(),
                fix: "with free rotations keep the moments on the LDPM node's rotation DOFs; \
                      use RotationTie::HalfCurl to tie them",
            });
        }
        self.check("slave moments", slave_moments.len(), self.ties.len(), "tie")?;
        self.check("FE forces", f_fe.len(), self.n_fe_nodes, "FE node")?;
        for (m, t) in slave_moments.iter().zip(&self.ties) {
            t.add_moment_transpose(m, f_fe);
        }
        Ok(())
    }

    /// Adds the row-sum lumped image of the slave translational masses (t, one per tie),
    /// m_a += N_a m_s, to the FE nodal masses. Rotational inertia is not transferred: it stays
    /// on the slave with `Free`, and has no row-sum image with `HalfCurl` (dropped).
    pub fn add_lumped_masses(
        &self,
        slave_masses: &[f64],
        fe_masses: &mut [f64],
    ) -> Result<(), FeError> {
        self.check("slave masses", slave_masses.len(), self.ties.len(), "tie")?;
        self.check("FE masses", fe_masses.len(), self.n_fe_nodes, "FE node")?;
        for (m, t) in slave_masses.iter().zip(&self.ties) {
            for (w, &n) in t.weights.iter().zip(&t.masters) {
                fe_masses[n] += w * m;
            }
        }
        Ok(())
    }

    fn check_slaves(&self, what: &'static str, n_ldpm: usize) -> Result<(), FeError> {
        if let Some(t) = self.ties.iter().find(|t| t.slave >= n_ldpm) {
            return Err(FeError::Length {
                what,
                expected: t.slave + 1,
                got: n_ldpm,
                per: "LDPM node (the slave index of a tie is beyond the LDPM node array)",
            });
        }
        Ok(())
    }

    /// Imposes the tie on the LDPM DOF array (indexed by LDPM node): `q[slave].u` = Σ N_a u_a,
    /// and with [`RotationTie::HalfCurl`] also `q[slave].θ` = ½ curl u; with `Free` the
    /// rotations are left as they are. Works the same for velocities and accelerations.
    pub fn impose_on_ldpm(
        &self,
        u_fe: &[Vector3<f64>],
        q_ldpm: &mut [NodeDofs],
    ) -> Result<(), FeError> {
        self.check("FE displacements", u_fe.len(), self.n_fe_nodes, "FE node")?;
        self.check_slaves("LDPM DOFs", q_ldpm.len())?;
        for t in &self.ties {
            let q = &mut q_ldpm[t.slave];
            q.u = t.translation(u_fe);
            if self.rotation == RotationTie::HalfCurl {
                q.theta = t.rotation(u_fe);
            }
        }
        Ok(())
    }

    /// Adds Tᵀ of the loads on the slave LDPM nodes (indexed by LDPM node) to the FE forces:
    /// the forces always, the moments with [`RotationTie::HalfCurl`] only (with `Free` the
    /// moments act on the slave's own rotations). Sequential in tie order: deterministic.
    pub fn gather_from_ldpm(
        &self,
        f_ldpm: &[NodeLoad],
        f_fe: &mut [Vector3<f64>],
    ) -> Result<(), FeError> {
        self.check("FE forces", f_fe.len(), self.n_fe_nodes, "FE node")?;
        self.check_slaves("LDPM loads", f_ldpm.len())?;
        for t in &self.ties {
            let f = &f_ldpm[t.slave];
            t.add_force_transpose(&f.force, f_fe);
            if self.rotation == RotationTie::HalfCurl {
                t.add_moment_transpose(&f.moment, f_fe);
            }
        }
        Ok(())
    }

    /// Adds the row-sum lumped image of the slaves' translational masses (t, indexed by LDPM
    /// node) to the FE nodal masses: m_a += N_a m_slave (see [`TieSet::add_lumped_masses`]).
    pub fn gather_masses_from_ldpm(
        &self,
        m_ldpm: &[f64],
        fe_masses: &mut [f64],
    ) -> Result<(), FeError> {
        self.check("FE masses", fe_masses.len(), self.n_fe_nodes, "FE node")?;
        self.check_slaves("LDPM masses", m_ldpm.len())?;
        for t in &self.ties {
            for (w, &n) in t.weights.iter().zip(&t.masters) {
                fe_masses[n] += w * m_ldpm[t.slave];
            }
        }
        Ok(())
    }

    /// The sparse transformation T, slave DOFs = T × FE DOFs: rows `d k .. d k + d` for tie
    /// k (d = [`TieSet::slave_dofs_per_tie`]: u, then θ with HalfCurl), columns the 3 n FE
    /// DOFs (node-major). Forces go back as Tᵀ f, masses as Tᵀ M T.
    pub fn transformation(&self) -> Result<SparseColMat<usize, f64>, FeError> {
        let d = self.slave_dofs_per_tie();
        let mut trip = Vec::with_capacity(self.ties.len() * 12 * (d / 3));
        for (k, t) in self.ties.iter().enumerate() {
            for a in 0..4 {
                let col = 3 * t.masters[a];
                for i in 0..3 {
                    if t.weights[a] != 0.0 {
                        trip.push(Triplet::new(d * k + i, col + i, t.weights[a]));
                    }
                }
                if self.rotation == RotationTie::HalfCurl {
                    // θ = g × u: rows of the cross-product matrix [g]×.
                    let g = t.half_gradients[a];
                    let rows = [[0.0, -g.z, g.y], [g.z, 0.0, -g.x], [-g.y, g.x, 0.0]];
                    for (i, r) in rows.iter().enumerate() {
                        for (j, v) in r.iter().enumerate() {
                            if *v != 0.0 {
                                trip.push(Triplet::new(d * k + 3 + i, col + j, *v));
                            }
                        }
                    }
                }
            }
        }
        SparseColMat::try_new_from_triplets(d * self.ties.len(), 3 * self.n_fe_nodes, &trip)
            .map_err(|err| FeError::Sparse(format!("{err:?}")))
    }
}

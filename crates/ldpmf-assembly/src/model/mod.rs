//! The assembled LDPM model (formulation.md §1.5, §1.6, §2, §3): nodes with six DOFs, facets in
//! structure-of-arrays form, tetrahedra for the volumetric strain, node masses, and the
//! internal-force sweep.
//!
//! ```text
//! f_int(q) = Σ_facets A ℓ Bᵀ σ(ε(q), ε_V(q), history)                    (§2 internal work)
//! ```
//!
//! Usage: [`Model::new`] from nodes, tetrahedra and their tessellation plus the matrix
//! parameters; then either [`Model::internal_forces`] (explicit: computes and commits) or
//! [`Model::trial_forces`] + [`Model::commit`] (implicit: iterate on trials, commit once).
//! Fibers (LDPM-F, formulation.md §4) are optional: [`Model::attach_fibers`] (or
//! [`Model::attach_fiber_crossings`]) adds the geometry crate's fiber–facet crossings, whose
//! bridging forces the sweep then adds to the facets they cross ([`fibers`]).
//!
//! Determinism: the sweep is parallel over facets (rayon) and writes each facet's loads on its
//! two nodes into a per-facet buffer; a second parallel pass sums, for every node, the loads of
//! its facets in ascending facet order (a CSR node → facet list built once, [`NodeFacets`]).
//! The result has the same bits for any number of threads.

pub mod dofs;
pub mod facets;
pub mod fibers;
pub mod incidence;
pub mod mass;
pub mod stiffness;
pub mod sweep;

use ldpmf_constitutive::fiber::FiberError;
use ldpmf_constitutive::matrix::{FacetState, MatrixParams, MatrixParamsError};
use ldpmf_geometry::cell::{CellError, NodeMass};
use ldpmf_geometry::tessellation::Facet;
use nalgebra::Point3;

use crate::kinematics::NodeLoad;
use crate::tetrahedron::{Tetrahedron, TetrahedronError};

pub use dofs::{DOFS_PER_NODE, Dof, dof_index};
pub use facets::{FacetArrays, FacetStates};
pub use fibers::{CrossingResponse, FiberBridging, FiberBridgingError};
pub use incidence::{Incidence, NodeFacetEntry, NodeFacets, NodeTetEntry, NodeTets, TetNodalLoads};

/// Errors building or running a [`Model`].
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The material parameters are inadmissible.
    #[error("model material: {0}")]
    Params(#[from] MatrixParamsError),
    /// A tetrahedron is degenerate or refers to a missing node.
    #[error("model tetrahedron {tet}: {source}")]
    Tetrahedron {
        /// Index of the tetrahedron.
        tet: usize,
        /// What is wrong.
        source: TetrahedronError,
    },
    /// A tetrahedron refers to a node that does not exist.
    #[error(
        "model tetrahedron {tet} refers to node {node} but there are {nodes} nodes: fix the tets \
         file (indices are zero-based)"
    )]
    TetNodeIndex {
        /// Tetrahedron.
        tet: usize,
        /// Bad node index.
        node: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// The facet list does not have 12 facets per tetrahedron.
    #[error(
        "model: {facets} facets for {tets} tetrahedra; the tessellation must give 12 per tet \
         (call ldpmf_geometry::tessellation::tessellate on the same tets)"
    )]
    FacetCount {
        /// Facets given.
        facets: usize,
        /// Tetrahedra given.
        tets: usize,
    },
    /// A facet refers to a missing node or tetrahedron.
    #[error(
        "model facet {facet}: nodes ({node_i}, {node_j}) of {nodes}, tet {tet} of {tets}: the \
         facets do not belong to these nodes/tets; tessellate the same mesh"
    )]
    FacetIndex {
        /// Facet.
        facet: usize,
        /// Node I.
        node_i: usize,
        /// Node J.
        node_j: usize,
        /// Tetrahedron.
        tet: usize,
        /// Number of nodes.
        nodes: usize,
        /// Number of tets.
        tets: usize,
    },
    /// Facet k is not one of the 12 facets of tetrahedron k / 12 between two of its nodes.
    #[error(
        "model facet {facet}: tet {tet}, nodes ({node_i}, {node_j}); facet {facet} must be a \
         facet of tet {expected_tet} (facets 12 t .. 12 t + 11 belong to tet t) between two of \
         its nodes {tet_nodes:?}: pass the facets in the order \
         ldpmf_geometry::tessellation::tessellate returns them for the same tets"
    )]
    FacetOfTet {
        /// Facet.
        facet: usize,
        /// Its tetrahedron as given.
        tet: usize,
        /// Node I.
        node_i: usize,
        /// Node J.
        node_j: usize,
        /// The tetrahedron it must belong to, facet / 12.
        expected_tet: usize,
        /// That tetrahedron's nodes.
        tet_nodes: [usize; 4],
    },
    /// A facet has a non-positive length or a negative area.
    #[error(
        "model facet {facet}: length {length} mm, projected area {area} mm^2; both must be \
         finite, the length > 0: fix the mesh (coincident nodes?)"
    )]
    FacetGeometry {
        /// Facet.
        facet: usize,
        /// Edge length, mm.
        length: f64,
        /// Projected area, mm².
        area: f64,
    },
    /// A facet's frame is not right-handed to the bit: the sweep rebuilds l as n × m
    /// (`FacetKinematics`), so l must be exactly that.
    #[error(
        "model facet {facet}: its frame's l differs from n × m by {difference:e} (largest \
         component); the facet arrays rebuild l = n × m, so the tessellation's frames must be \
         right-handed exactly: build the facets with `tessellate` and set tangential frames \
         with `apply_frames`, which both set l = n × m"
    )]
    FacetFrame {
        /// Facet.
        facet: usize,
        /// Largest |l − n × m| component.
        difference: f64,
    },
    /// Cell masses could not be computed.
    #[error("model masses: {0}")]
    Cell(#[from] CellError),
    /// The fiber crossings could not be converted (formulation.md §4.2).
    #[error("model fibers: {0}")]
    Fibers(#[from] FiberBridgingError),
    /// The fibers were built for another number of facets.
    #[error(
        "model fibers: built for {fiber_facets} facets but the model has {facets}: build them \
         with the model's frames (Model::facet_frames) from crossings of the same tessellation"
    )]
    FiberFacetCount {
        /// Facets the fibers were built for.
        fiber_facets: usize,
        /// Facets of the model.
        facets: usize,
    },
    /// A facet with crossings has no area, so the bridging traction (Σ P_f n'_f)/A is undefined.
    #[error(
        "model facet {facet} has projected area {area} mm^2 but is crossed by {crossings} \
         fiber(s): a crossed facet must have a positive area; recompute the crossings on this \
         tessellation (zero-area facets are never crossed)"
    )]
    FiberFacetArea {
        /// Facet.
        facet: usize,
        /// Its projected area, mm².
        area: f64,
        /// Number of crossings on it.
        crossings: usize,
    },
    /// The fiber law failed on a crossing during a sweep (the lowest failing crossing, which
    /// is on the lowest failing facet).
    #[error("model facet {facet}, fiber crossing {crossing} (fiber {fiber}): {source}")]
    FiberLaw {
        /// Facet.
        facet: usize,
        /// Crossing index in the model's fibers (facet-sorted).
        crossing: usize,
        /// Fiber index.
        fiber: usize,
        /// What the fiber law reported (boxed: keeps [`ModelError`] small).
        source: Box<FiberError>,
    },
    /// A DOF vector or output buffer has the wrong length.
    #[error("model: {what} has {got} entries, expected {expected} (one per node)")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
}

/// The assembled model (module doc).
#[derive(Debug, Clone)]
pub struct Model {
    /// Reference node positions, mm.
    pub nodes: Vec<Point3<f64>>,
    /// Tetrahedra (node indices).
    pub tet_nodes: Vec<[u32; 4]>,
    /// Tetrahedra in the reference configuration (for ε_V).
    pub tets: Vec<Tetrahedron>,
    /// Facet geometry and constants.
    pub facets: FacetArrays,
    /// Facet history states (committed and trial).
    pub states: FacetStates,
    /// Matrix material of all facets (formulation.md §3).
    pub params: MatrixParams,
    /// Mass properties of every node's cell (formulation.md §1.6), density `params.density`.
    pub masses: Vec<NodeMass>,
    /// Node → facet incidence (the node-block tangent).
    pub node_facets: NodeFacets,
    /// Node → tetrahedron incidence for the deterministic gather of the sweep.
    pub node_tets: NodeTets,
    /// Fiber crossings with their history (formulation.md §4), when attached
    /// ([`Model::attach_fibers`]); read them with [`Model::fibers`].
    pub(crate) fibers: Option<FiberBridging>,
    /// Work buffers of the sweep (owned, so that a step allocates nothing).
    pub(crate) buffers: SweepBuffers,
}

/// Buffers owned by the model and reused by every sweep.
#[derive(Debug, Clone, Default)]
pub(crate) struct SweepBuffers {
    /// Volumetric strain of every tetrahedron at the trial displacement.
    pub eps_v: Vec<f64>,
    /// Loads of every tetrahedron's facets on its four nodes.
    pub tet_loads: Vec<TetNodalLoads>,
}

impl Model {
    /// Assembles the model from `nodes` (mm), `tets` and their tessellation `facets`
    /// (12 per tet, as `tessellate` returns them) with one matrix material `params`
    /// (formulation.md §3; density used for the cell masses, §1.6).
    pub fn new(
        nodes: &[Point3<f64>],
        tets: &[[usize; 4]],
        facets: &[Facet],
        params: MatrixParams,
    ) -> Result<Self, ModelError> {
        params.validate()?;
        let mut tet_objs = Vec::with_capacity(tets.len());
        let mut tet_nodes = Vec::with_capacity(tets.len());
        for (k, t) in tets.iter().enumerate() {
            if let Some(&bad) = t.iter().find(|&&q| q >= nodes.len()) {
                return Err(ModelError::TetNodeIndex {
                    tet: k,
                    node: bad,
                    nodes: nodes.len(),
                });
            }
            let x = t.map(|q| nodes[q]);
            tet_objs.push(
                Tetrahedron::new(x).map_err(|source| ModelError::Tetrahedron { tet: k, source })?,
            );
            tet_nodes.push(t.map(|q| q as u32));
        }
        let arrays = FacetArrays::from_tessellation(nodes, tets, facets, &params)?;
        let masses = ldpmf_geometry::cell::node_masses(nodes, tets, facets, params.density)?;
        let node_facets = NodeFacets::new(nodes.len(), &arrays.node_i, &arrays.node_j);
        let node_tets = NodeTets::new(nodes.len(), &tet_nodes);
        let n_f = arrays.len();
        Ok(Self {
            nodes: nodes.to_vec(),
            tet_nodes,
            tets: tet_objs,
            states: FacetStates::new(n_f),
            facets: arrays,
            params,
            masses,
            node_facets,
            node_tets,
            fibers: None,
            buffers: SweepBuffers {
                eps_v: vec![0.0; tets.len()],
                tet_loads: vec![[NodeLoad::ZERO; 4]; tets.len()],
            },
        })
    }

    /// Number of nodes.
    #[inline]
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of DOFs, 6 × nodes.
    #[inline]
    pub fn n_dofs(&self) -> usize {
        DOFS_PER_NODE * self.nodes.len()
    }

    /// Number of facets.
    #[inline]
    pub fn n_facets(&self) -> usize {
        self.facets.len()
    }

    /// Attaches fiber crossings (LDPM-F, formulation.md §4.4): from now on every sweep adds
    /// their bridging forces to the facets they cross (module [`crate::model::fibers`]). Replaces fibers
    /// attached before. Checks that `fibers` was built for this model's number of facets and
    /// that every crossed facet has a positive area.
    pub fn attach_fibers(&mut self, fibers: FiberBridging) -> Result<(), ModelError> {
        if fibers.n_facets() != self.n_facets() {
            return Err(ModelError::FiberFacetCount {
                fiber_facets: fibers.n_facets(),
                facets: self.n_facets(),
            });
        }
        for &f in fibers.facets_with_crossings() {
            let area = self.facets.geometry[f].area;
            if !(area.is_finite() && area > 0.0) {
                return Err(ModelError::FiberFacetArea {
                    facet: f,
                    area,
                    crossings: fibers.crossings_of_facet(f).len(),
                });
            }
        }
        self.fibers = Some(fibers);
        Ok(())
    }

    /// Removes the fibers (returns them with their history).
    pub fn detach_fibers(&mut self) -> Option<FiberBridging> {
        self.fibers.take()
    }

    /// Resets every facet and every fiber crossing to the virgin state.
    pub fn reset_states(&mut self) {
        self.states = FacetStates::new(self.n_facets());
        if let Some(fb) = self.fibers.as_mut() {
            fb.reset();
        }
    }

    /// Committed facet states.
    #[inline]
    pub fn committed_states(&self) -> &[FacetState] {
        &self.states.committed
    }

    /// Recoverable elastic energy of the committed states, Σ A ℓ (σ_N²/2E_N + σ_T²/2E_T),
    /// N mm (sequential sum: thread-independent), plus the energy stored in the fibers'
    /// secants when fibers are attached ([`FiberBridging::elastic_energy`]).
    pub fn elastic_energy(&self) -> f64 {
        let matrix: f64 = self
            .states
            .committed
            .iter()
            .zip(&self.facets.volume)
            .map(|(s, v)| v * s.elastic_energy(&self.params))
            .sum();
        matrix + self.fibers.as_ref().map_or(0.0, |f| f.elastic_energy())
    }

    /// Dissipated energy of the committed states, Σ A ℓ D_f, N mm (formulation.md §3.5),
    /// plus the fibers' debonding and pullout energy when fibers are attached
    /// ([`FiberBridging::dissipated_energy`]).
    pub fn dissipated_energy(&self) -> f64 {
        let matrix: f64 = self
            .states
            .committed
            .iter()
            .zip(&self.facets.volume)
            .map(|(s, v)| v * s.dissipated)
            .sum();
        matrix + self.fibers.as_ref().map_or(0.0, |f| f.dissipated_energy())
    }

    /// Volumetric strain of every tetrahedron at the last trial, (V − V0)/(3 V0).
    pub fn volumetric_strains(&self) -> &[f64] {
        &self.buffers.eps_v
    }
}

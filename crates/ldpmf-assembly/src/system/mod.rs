//! The structural system of a test (issue #6): the LDPM model, optional elastic FE end zones
//! tied to it, rigid plates, supports, a loading pattern scaled by one load factor λ, and
//! gauges — reduced to the independent unknowns q of a static solver.
//!
//! **Component DOFs.** All DOFs of the parts are stacked in one vector z:
//!
//! ```text
//! z = [ LDPM nodes (6 per node) | FE nodes (3 per node) | governing nodes of plates (6 each) ]
//! ```
//!
//! **Kinematic map.** Every component DOF is an affine function of the unknowns and of λ,
//!
//! ```text
//! z = P q + λ g
//! ```
//!
//! with a sparse P ([`KinematicMap`]): a free DOF is its own unknown; a fixed DOF is zero; a
//! loaded DOF is λ × weight (mm or rad per unit λ); an LDPM node tied to an FE element follows
//! the FE field (u_s = Σ N_a u_a, [`crate::fe::TieSet`]); a slave of a rigid plate follows its
//! governing node (u_s = u_g + θ_g × (x_s − x_g), θ_s = θ_g, [`crate::constraint::rigid_row`]).
//! Virtual work sends forces back through the transpose: the residual is r = Pᵀ F(z) and the
//! reaction conjugate to λ is R = gᵀ F(z) (N for a unit-mm pattern), where F stacks the LDPM
//! internal forces, the FE forces K_FE u_FE and zero on the governing nodes. The stiffness in q
//! is Pᵀ K_z P, and its coupling to λ is Pᵀ K_z g ([`operator`]).
//!
//! **Gauges** are linear combinations of component DOFs (`Σ w_k z_k`), e.g. the CMOD
//! `u_x(right lip) − u_x(left lip)`; a gauge at a point that is not a node uses the rigid-body
//! field of the nearest LDPM node ([`Gauge::ldpm_point`]).

pub mod block_tangent;
pub mod condensation;
pub mod fixtures;
pub mod map;
pub mod operator;
pub mod ordering;
pub mod tangent;

use nalgebra::{Point3, Vector3};

use crate::constraint::DofSet;
use crate::fe::{FeMesh, TieSet};
use crate::kinematics::{NodeDofs, NodeLoad};
use crate::model::dofs::Dof;
use crate::model::{Model, ModelError};

pub use block_tangent::BlockTangent;
pub use condensation::StaticCondensation;
pub use map::KinematicMap;
pub use operator::{StiffnessOperator, StiffnessPattern, SystemModuli};
pub use tangent::{FacetTangent, trial_tangents_into};

/// A node of the structural system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SystemNode {
    /// LDPM node (particle or surface node) index.
    Ldpm(usize),
    /// FE end-zone node index (translations only).
    Fe(usize),
    /// Governing (reference) node of a rigid plate.
    Governing(usize),
}

impl std::fmt::Display for SystemNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SystemNode::Ldpm(n) => write!(f, "LDPM node {n}"),
            SystemNode::Fe(n) => write!(f, "FE node {n}"),
            SystemNode::Governing(g) => write!(f, "governing node {g}"),
        }
    }
}

/// One DOF of a system node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SystemDof {
    /// The node.
    pub node: SystemNode,
    /// The DOF (FE nodes: translations only).
    pub dof: Dof,
}

impl SystemDof {
    /// Shorthand.
    pub fn new(node: SystemNode, dof: Dof) -> Self {
        Self { node, dof }
    }
}

impl std::fmt::Display for SystemDof {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} DOF {}", self.node, self.dof.name())
    }
}

/// A rigid plate of the system: `slaves` (LDPM or FE nodes) follow governing node `governing`
/// in the DOFs `dofs` (FE slaves in translations only).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemPlate {
    /// Governing node index (into [`SystemSpec::governing`]).
    pub governing: usize,
    /// Slave nodes (no governing nodes).
    pub slaves: Vec<SystemNode>,
    /// Tied DOFs.
    pub dofs: DofSet,
}

/// A DOF driven by the load factor: z = λ × `weight` (mm or rad per unit λ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadedDof {
    /// The DOF.
    pub dof: SystemDof,
    /// Displacement per unit load factor (e.g. −1 for a platen pushed down by λ mm).
    pub weight: f64,
}

/// A named linear combination of component DOFs, Σ w_k z_k (mm).
#[derive(Debug, Clone, PartialEq)]
pub struct Gauge {
    /// Name (CSV column header), e.g. `cmod_mm`.
    pub name: String,
    /// Terms (DOF, weight).
    pub terms: Vec<(SystemDof, f64)>,
}

impl Gauge {
    /// The displacement component `direction` (unit vector) of the point `point` (mm) moving
    /// with the rigid body of LDPM node `node` at `x_node` (formulation.md §2:
    /// u(x) = u_n + θ_n × (x − x_n)), scaled by `sign`; as gauge terms.
    pub fn ldpm_point_terms(
        node: usize,
        x_node: &Point3<f64>,
        point: &Point3<f64>,
        direction: &Vector3<f64>,
        sign: f64,
    ) -> Vec<(SystemDof, f64)> {
        // d · (u + θ × r) = d · u + θ · (r × d).
        let r = point - x_node;
        let rd = r.cross(direction);
        let mut terms = Vec::with_capacity(6);
        for (k, d) in Dof::ALL.iter().enumerate() {
            let w = if k < 3 { direction[k] } else { rd[k - 3] };
            if w != 0.0 {
                terms.push((SystemDof::new(SystemNode::Ldpm(node), *d), sign * w));
            }
        }
        terms
    }

    /// Gauge of the relative displacement along `direction` of two points, each moving with
    /// its nearest LDPM node: `point_b` minus `point_a` (e.g. the CMOD across a notch mouth).
    pub fn ldpm_relative(
        name: &str,
        nodes: &[Point3<f64>],
        point_a: &Point3<f64>,
        point_b: &Point3<f64>,
        direction: &Vector3<f64>,
    ) -> Result<Gauge, SystemError> {
        let a = nearest_node(nodes, point_a).ok_or(SystemError::NoNodes)?;
        let b = nearest_node(nodes, point_b).ok_or(SystemError::NoNodes)?;
        let mut terms = Self::ldpm_point_terms(b, &nodes[b], point_b, direction, 1.0);
        terms.extend(Self::ldpm_point_terms(
            a, &nodes[a], point_a, direction, -1.0,
        ));
        Ok(Gauge {
            name: name.to_string(),
            terms,
        })
    }

    /// Gauge of one DOF.
    pub fn single(name: &str, dof: SystemDof, weight: f64) -> Gauge {
        Gauge {
            name: name.to_string(),
            terms: vec![(dof, weight)],
        }
    }
}

/// Index of the node nearest to `p` (lowest index on ties), `None` for no nodes.
pub fn nearest_node(nodes: &[Point3<f64>], p: &Point3<f64>) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, x) in nodes.iter().enumerate() {
        let d = (x - p).norm_squared();
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|b| b.0)
}

/// Everything that constrains, loads and measures the system.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SystemSpec {
    /// Governing-node positions, mm.
    pub governing: Vec<Point3<f64>>,
    /// Rigid plates.
    pub plates: Vec<SystemPlate>,
    /// Fixed DOFs (zero displacement).
    pub fixed: Vec<SystemDof>,
    /// The loading pattern, scaled by λ.
    pub loaded: Vec<LoadedDof>,
    /// Gauges.
    pub gauges: Vec<Gauge>,
}

/// Elastic FE end zones tied to the LDPM model.
#[derive(Debug, Clone)]
pub struct EndZones {
    /// The FE block (linear tetrahedra).
    pub mesh: FeMesh,
    /// LDPM nodes tied to it (hanging nodes).
    pub ties: TieSet,
}

/// Errors of the structural system; each names the DOF or node and the fix.
#[derive(Debug, thiserror::Error)]
pub enum SystemError {
    /// A node index is out of range.
    #[error("{what}: {node} does not exist ({count} such nodes); fix the index (zero-based)")]
    NodeIndex {
        /// Where.
        what: String,
        /// The node.
        node: SystemNode,
        /// How many exist.
        count: usize,
    },
    /// Two definitions claim the same DOF.
    #[error("{dof}: {first} and {second} both determine it; remove one of them")]
    Conflict {
        /// The DOF.
        dof: SystemDof,
        /// First claim.
        first: String,
        /// Second claim.
        second: String,
    },
    /// A dependent DOF refers to a DOF that is itself dependent.
    #[error(
        "{dof} follows {master}, which itself follows another DOF (chained constraints are not \
         supported); tie the slave to the independent DOF directly"
    )]
    Chained {
        /// The slave DOF.
        dof: SystemDof,
        /// Its master.
        master: SystemDof,
    },
    /// A rotation of an FE node was used.
    #[error("{dof}: FE nodes have translations only; use ux, uy or uz")]
    FeRotation {
        /// The DOF.
        dof: SystemDof,
    },
    /// A free governing DOF that nothing depends on (singular stiffness).
    #[error(
        "{dof} is free but no slave depends on it, so it has no stiffness; fix it, load it, or \
         tie slaves in that direction"
    )]
    Floating {
        /// The DOF.
        dof: SystemDof,
    },
    /// A gauge, weight or position is not finite.
    #[error("{what} = {value} is not finite; fix the scenario")]
    NotFinite {
        /// Which value.
        what: String,
        /// The value.
        value: f64,
    },
    /// The model has no nodes.
    #[error("the model has no nodes; generate a meso-structure first")]
    NoNodes,
    /// The loading pattern is empty.
    #[error("the loading pattern is empty: give at least one loaded DOF (z = λ × weight)")]
    NoLoad,
    /// The LDPM model failed.
    #[error("{0}")]
    Model(Box<ModelError>),
    /// The FE end zone failed.
    #[error("FE end zone: {0}")]
    Fe(Box<crate::fe::FeError>),
    /// A meso-structure could not be generated (fixtures).
    #[error("meso-structure: {0}")]
    Geometry(Box<ldpmf_geometry::mesostructure::GeometryError>),
    /// The static condensation of the FE end zones failed (a singular FE block).
    #[error("static condensation of the FE end zones: {detail}")]
    Condensation {
        /// What failed.
        detail: String,
    },
    /// A vector has the wrong length.
    #[error("structural system: {what} has {got} entries, expected {expected}")]
    Length {
        /// Which vector.
        what: &'static str,
        /// Given.
        got: usize,
        /// Expected.
        expected: usize,
    },
}

impl From<ModelError> for SystemError {
    fn from(e: ModelError) -> Self {
        SystemError::Model(Box::new(e))
    }
}

impl From<ldpmf_geometry::mesostructure::GeometryError> for SystemError {
    fn from(e: ldpmf_geometry::mesostructure::GeometryError) -> Self {
        SystemError::Geometry(Box::new(e))
    }
}

impl From<crate::fe::FeError> for SystemError {
    fn from(e: crate::fe::FeError) -> Self {
        SystemError::Fe(Box::new(e))
    }
}

/// The assembled structural system (module doc).
#[derive(Debug, Clone)]
pub struct StructuralSystem {
    /// The LDPM model (nonlinear part).
    pub model: Model,
    /// FE end zones, if any.
    pub end_zones: Option<EndZones>,
    /// The definitions.
    pub spec: SystemSpec,
    /// z = P q + λ g.
    pub map: KinematicMap,
    /// Gauge vectors in z (sparse: (z index, weight)), one per [`SystemSpec::gauges`].
    pub gauge_terms: Vec<Vec<(usize, f64)>>,
    buffers: SystemBuffers,
}

/// Work buffers of the residual evaluation.
#[derive(Debug, Clone)]
struct SystemBuffers {
    z: Vec<f64>,
    fz: Vec<f64>,
    u_ldpm: Vec<NodeDofs>,
    f_ldpm: Vec<NodeLoad>,
    fe: EndZoneForces,
}

/// Buffers of the FE end zones' internal forces in component space: the residual and the
/// stiffness products evaluate them the same way ([`EndZoneForces::write_components`]).
#[derive(Debug, Clone)]
pub(crate) struct EndZoneForces {
    /// FE node displacements of the last evaluation, mm.
    u_fe: Vec<Vector3<f64>>,
    f_fe: Vec<Vector3<f64>>,
    workspace: Option<crate::fe::FeWorkspace>,
}

impl EndZoneForces {
    /// Buffers for `n_fe` FE nodes of `end_zones`.
    pub(crate) fn new(end_zones: Option<&EndZones>, n_fe: usize) -> Self {
        Self {
            u_fe: vec![Vector3::zeros(); n_fe],
            f_fe: vec![Vector3::zeros(); n_fe],
            workspace: end_zones.map(|e| e.mesh.workspace()),
        }
    }

    /// The FE forces K_FE u_FE of the component displacements `z` into their slots of `fz`
    /// (N; nothing without end zones), then zero on the governing nodes of `layout`.
    pub(crate) fn write_components(
        &mut self,
        end_zones: Option<&EndZones>,
        layout: &map::Layout,
        z: &[f64],
        fz: &mut [f64],
    ) -> Result<(), SystemError> {
        if let (Some(ez), Some(ws)) = (end_zones, self.workspace.as_mut()) {
            let off = layout.fe_offset();
            for (m, u) in self.u_fe.iter_mut().enumerate() {
                let s = &z[off + 3 * m..off + 3 * m + 3];
                *u = Vector3::new(s[0], s[1], s[2]);
            }
            ez.mesh.internal_forces(&self.u_fe, &mut self.f_fe, ws)?;
            for (m, f) in self.f_fe.iter().enumerate() {
                fz[off + 3 * m..off + 3 * m + 3].copy_from_slice(f.as_slice());
            }
        }
        fz[layout.governing_offset()..].fill(0.0);
        Ok(())
    }
}

impl StructuralSystem {
    /// Builds the system and its kinematic map; checks every index and conflict.
    pub fn new(
        model: Model,
        end_zones: Option<EndZones>,
        spec: SystemSpec,
    ) -> Result<Self, SystemError> {
        if model.n_nodes() == 0 {
            return Err(SystemError::NoNodes);
        }
        if spec.loaded.is_empty() {
            return Err(SystemError::NoLoad);
        }
        let layout = map::Layout {
            n_ldpm: model.n_nodes(),
            n_fe: end_zones.as_ref().map_or(0, |e| e.mesh.n_nodes()),
            n_governing: spec.governing.len(),
        };
        let map = KinematicMap::build(&layout, &model.nodes, end_zones.as_ref(), &spec)?;
        let mut gauge_terms = Vec::with_capacity(spec.gauges.len());
        for g in &spec.gauges {
            let mut t = Vec::with_capacity(g.terms.len());
            for (d, w) in &g.terms {
                if !w.is_finite() {
                    return Err(SystemError::NotFinite {
                        what: format!("gauge {} weight of {d}", g.name),
                        value: *w,
                    });
                }
                t.push((layout.index(d, "gauge")?, *w));
            }
            gauge_terms.push(t);
        }
        let n_fe = layout.n_fe;
        let buffers = SystemBuffers {
            z: vec![0.0; layout.len()],
            fz: vec![0.0; layout.len()],
            u_ldpm: vec![NodeDofs::default(); layout.n_ldpm],
            f_ldpm: vec![NodeLoad::ZERO; layout.n_ldpm],
            fe: EndZoneForces::new(end_zones.as_ref(), n_fe),
        };
        Ok(Self {
            model,
            end_zones,
            spec,
            map,
            gauge_terms,
            buffers,
        })
    }

    /// Number of unknowns q.
    #[inline]
    pub fn n_unknowns(&self) -> usize {
        self.map.n_q
    }

    /// The component layout.
    #[inline]
    pub fn layout(&self) -> &map::Layout {
        &self.map.layout
    }

    /// Residual r = Pᵀ F(P q + λ g) into `residual` (N, N mm; one per unknown) and the reaction
    /// R = gᵀ F (N per unit-mm pattern) at the trial state: the LDPM facets are evaluated from
    /// their committed states and not committed ([`Model::trial_forces`]).
    pub fn trial_residual(
        &mut self,
        q: &[f64],
        lambda: f64,
        residual: &mut [f64],
    ) -> Result<f64, SystemError> {
        self.residual_at(q, lambda, residual, false)
    }

    /// [`StructuralSystem::trial_residual`], then the facet states committed (the explicit
    /// solvers' call, [`Model::internal_forces`]: the facets' trial states are stale afterwards).
    pub fn committing_residual(
        &mut self,
        q: &[f64],
        lambda: f64,
        residual: &mut [f64],
    ) -> Result<f64, SystemError> {
        self.residual_at(q, lambda, residual, true)
    }

    fn residual_at(
        &mut self,
        q: &[f64],
        lambda: f64,
        residual: &mut [f64],
        commit: bool,
    ) -> Result<f64, SystemError> {
        self.check_len("unknowns q", q.len(), self.map.n_q)?;
        self.check_len("residual", residual.len(), self.map.n_q)?;
        self.map.apply(q, lambda, &mut self.buffers.z);
        let lay = self.map.layout;
        let b = &mut self.buffers;
        for (n, u) in b.u_ldpm.iter_mut().enumerate() {
            let z = &b.z[6 * n..6 * n + 6];
            u.u = Vector3::new(z[0], z[1], z[2]);
            u.theta = Vector3::new(z[3], z[4], z[5]);
        }
        if commit {
            self.model.internal_forces(&b.u_ldpm, &mut b.f_ldpm)?;
        } else {
            self.model.trial_forces(&b.u_ldpm, &mut b.f_ldpm)?;
        }
        for (n, f) in b.f_ldpm.iter().enumerate() {
            let o = &mut b.fz[6 * n..6 * n + 6];
            o[0] = f.force.x;
            o[1] = f.force.y;
            o[2] = f.force.z;
            o[3] = f.moment.x;
            o[4] = f.moment.y;
            o[5] = f.moment.z;
        }
        b.fe.write_components(self.end_zones.as_ref(), &lay, &b.z, &mut b.fz)?;
        self.map.transpose_apply(&b.fz, residual);
        Ok(self.map.reaction(&b.fz))
    }

    /// Values of every gauge at the last evaluated (or mapped) state, mm.
    pub fn gauge_values(&self) -> Vec<f64> {
        self.gauge_terms
            .iter()
            .map(|t| t.iter().map(|(i, w)| w * self.buffers.z[*i]).sum())
            .collect()
    }

    /// The component displacements z of the last evaluation (layout of [`map::Layout`]).
    pub fn component_displacements(&self) -> &[f64] {
        &self.buffers.z
    }

    /// LDPM node displacements of the last evaluation.
    pub fn ldpm_displacements(&self) -> &[NodeDofs] {
        &self.buffers.u_ldpm
    }

    /// FE node displacements of the last evaluation (empty without end zones).
    pub fn fe_displacements(&self) -> &[Vector3<f64>] {
        &self.buffers.fe.u_fe
    }

    /// Gauge `k` as a linear function of (q, λ): (c_q sparse, c_λ), from c_z through the map.
    pub fn gauge_in_unknowns(&self, k: usize) -> (Vec<(usize, f64)>, f64) {
        self.map.pull_back(&self.gauge_terms[k])
    }

    /// Strain energy of the FE end zones at the last evaluation, N mm (0 without).
    pub fn fe_strain_energy(&self) -> Result<f64, SystemError> {
        match &self.end_zones {
            Some(ez) => Ok(ez.mesh.strain_energy(&self.buffers.fe.u_fe)?),
            None => Ok(0.0),
        }
    }

    fn check_len(
        &self,
        what: &'static str,
        got: usize,
        expected: usize,
    ) -> Result<(), SystemError> {
        if got != expected {
            return Err(SystemError::Length {
                what,
                got,
                expected,
            });
        }
        Ok(())
    }
}

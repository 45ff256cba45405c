//! Facet data of the assembled model in structure-of-arrays form (formulation.md §1.5, §2,
//! §3): one vector per quantity, indexed by the facet number of the tessellation
//! (`12 t + k` for facet k of tetrahedron t).
//!
//! Geometry and constants never change during a run; the history state exists twice, the
//! committed state (end of the last accepted step) and the trial state (what the last
//! [`super::Model::trial_forces`] computed), so that an implicit solver can iterate without
//! committing. Fiber crossings (formulation.md §4) will add a per-facet crossing list (CSR
//! offsets into a crossing array) next to these vectors; the sweep in `sweep.rs` is written so
//! that the facet's traction can take the bridging term at that point.

use ldpmf_constitutive::matrix::{ElasticLimit, FacetConstants, FacetState, MatrixParams};
use ldpmf_geometry::tessellation::Facet;
use nalgebra::Point3;

use crate::kinematics::{FacetFrame, FacetGeometry, FacetKinematics};

use super::ModelError;

/// Facets per tetrahedron in the LDPM tessellation (formulation.md §1.5): facet `12 t + k`
/// is facet k of tetrahedron t.
pub const FACETS_PER_TET: usize = 12;

/// Tetrahedra per rayon task of the passes over tetrahedra (the sweep and the matrix-free
/// operator): 256 × 12 facets, large enough to amortize scheduling, small enough to balance.
/// The results do not depend on it.
pub(crate) const TET_CHUNK: usize = 256;

/// Geometry and constants of all facets (fixed during a run).
#[derive(Debug, Clone)]
pub struct FacetArrays {
    /// Node I of every facet (index into the model nodes).
    pub node_i: Vec<u32>,
    /// Node J of every facet.
    pub node_j: Vec<u32>,
    /// Positions of node I and node J in the owning tetrahedron's node list (0..4): the sweep
    /// sums a tetrahedron's facet loads on its four nodes (`incidence::TetNodalLoads`).
    pub corners: Vec<[u8; 2]>,
    /// Reference geometry: node positions, centroid, frame, length ℓ (mm), projected area A
    /// (mm²) (formulation.md §1.5).
    pub geometry: Vec<FacetGeometry>,
    /// The same geometry in the sweep's form (arms, frame, 1/ℓ, A), built from `geometry` by
    /// [`FacetArrays::from_tessellation`]: edit neither afterwards.
    pub kinematics: Vec<FacetKinematics>,
    /// Facet volume A ℓ, mm³: the weight of the facet's strain energy and dissipation
    /// (formulation.md §2, internal work).
    pub volume: Vec<f64>,
    /// Length-dependent constants of the matrix law (formulation.md §3.2).
    pub constants: Vec<FacetConstants>,
    /// What the law's elastic-line short cut needs of `constants` (8 bytes per facet; the
    /// sweep reads only these for the facets on the elastic line): built from `constants` by
    /// [`FacetArrays::from_tessellation`]: edit neither afterwards.
    pub elastic_limit: Vec<ElasticLimit>,
}

impl FacetArrays {
    /// Number of facets.
    #[inline]
    pub fn len(&self) -> usize {
        self.node_i.len()
    }

    /// Owning tetrahedron of facet `f` (its volumetric strain is shared, formulation.md §2):
    /// `f / 12`, the order [`FacetArrays::from_tessellation`] checks.
    #[inline]
    pub fn tet_of(f: usize) -> usize {
        f / FACETS_PER_TET
    }

    /// True when there is no facet.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.node_i.is_empty()
    }

    /// From the tessellation (`facets` as [`ldpmf_geometry::tessellation::tessellate`] returns
    /// them: 12 per tetrahedron, in the order of `tets`) over `nodes` (mm): the mechanics
    /// uses the projected facet (normal n along the edge, projected area), as the VUEL does.
    pub fn from_tessellation(
        nodes: &[Point3<f64>],
        tets: &[[usize; 4]],
        facets: &[Facet],
        params: &MatrixParams,
    ) -> Result<Self, ModelError> {
        let n = facets.len();
        let n_tets = tets.len();
        if n != FACETS_PER_TET * n_tets {
            return Err(ModelError::FacetCount {
                facets: n,
                tets: n_tets,
            });
        }
        let mut out = Self {
            node_i: Vec::with_capacity(n),
            node_j: Vec::with_capacity(n),
            corners: Vec::with_capacity(n),
            geometry: Vec::with_capacity(n),
            kinematics: Vec::with_capacity(n),
            volume: Vec::with_capacity(n),
            constants: Vec::with_capacity(n),
            elastic_limit: Vec::with_capacity(n),
        };
        for (k, f) in facets.iter().enumerate() {
            if f.i >= nodes.len() || f.j >= nodes.len() || f.tet >= n_tets {
                return Err(ModelError::FacetIndex {
                    facet: k,
                    node_i: f.i,
                    node_j: f.j,
                    tet: f.tet,
                    nodes: nodes.len(),
                    tets: n_tets,
                });
            }
            let owner = k / FACETS_PER_TET;
            let corner = |q: usize| tets[owner].iter().position(|&c| c == q);
            let corners = match (corner(f.i), corner(f.j)) {
                (Some(ci), Some(cj)) if f.tet == owner && ci != cj => [ci as u8, cj as u8],
                _ => {
                    return Err(ModelError::FacetOfTet {
                        facet: k,
                        tet: f.tet,
                        node_i: f.i,
                        node_j: f.j,
                        expected_tet: owner,
                        tet_nodes: tets[owner],
                    });
                }
            };
            if !(f.length > 0.0 && f.projected_area >= 0.0 && f.length.is_finite()) {
                return Err(ModelError::FacetGeometry {
                    facet: k,
                    length: f.length,
                    area: f.projected_area,
                });
            }
            let rebuilt = f.n.cross(&f.m);
            if rebuilt != f.l {
                return Err(ModelError::FacetFrame {
                    facet: k,
                    difference: (rebuilt - f.l).amax(),
                });
            }
            out.node_i.push(f.i as u32);
            out.node_j.push(f.j as u32);
            out.corners.push(corners);
            out.geometry.push(FacetGeometry {
                x_i: nodes[f.i],
                x_j: nodes[f.j],
                centroid: f.centroid,
                frame: FacetFrame {
                    n: f.n,
                    m: f.m,
                    l: f.l,
                },
                length: f.length,
                area: f.projected_area,
            });
            out.kinematics
                .push(FacetKinematics::from(&out.geometry[out.geometry.len() - 1]));
            out.volume.push(f.projected_area * f.length);
            let constants = FacetConstants::new(params, f.length);
            out.constants.push(constants);
            out.elastic_limit
                .push(ElasticLimit::new(params, &constants));
        }
        Ok(out)
    }
}

/// History states of all facets: committed and trial (module doc).
#[derive(Debug, Clone)]
pub struct FacetStates {
    /// State at the end of the last committed step.
    pub committed: Vec<FacetState>,
    /// State computed by the last trial sweep (equal to `committed` right after a commit).
    pub trial: Vec<FacetState>,
}

impl FacetStates {
    /// `n` virgin facets.
    pub fn new(n: usize) -> Self {
        Self {
            committed: vec![FacetState::default(); n],
            trial: vec![FacetState::default(); n],
        }
    }
}

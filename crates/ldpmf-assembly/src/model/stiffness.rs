//! Elastic and secant stiffness of the model as faer sparse matrices (formulation.md §2:
//! K_f = A ℓ Bᵀ D B, D = diag(E_N, E_T, E_T)), DOF order `6 n + k`.
//!
//! The volumetric coupling of the compressive branch (§3.3) does not enter the elastic range
//! (the law is diag(E0, αE0, αE0) there), so the elastic K is the exact tangent of the sweep
//! for small strains; the finite-difference test in `tests/model_stiffness.rs` checks it.

use faer::sparse::{SparseColMat, Triplet};
use nalgebra::SMatrix;

use crate::kinematics::BMatrix;

use super::{DOFS_PER_NODE, Model};

/// Errors building a sparse matrix.
#[derive(Debug, thiserror::Error)]
pub enum StiffnessError {
    /// faer rejected the triplets (index overflow).
    #[error("sparse stiffness assembly failed: {0:?} (model too large for the index type?)")]
    Creation(faer::sparse::CreationError),
}

/// The facet moduli used for one facet's 12×12 matrix, MPa.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetModuli {
    /// Normal modulus.
    pub normal: f64,
    /// Tangential modulus (both M and L).
    pub tangential: f64,
}

impl Model {
    /// Elastic moduli of every facet: E_N = E0, E_T = α E0 (formulation.md §2).
    fn elastic_moduli(&self) -> impl Iterator<Item = FacetModuli> + '_ {
        let m = FacetModuli {
            normal: self.params.e0,
            tangential: self.params.e_t(),
        };
        std::iter::repeat_n(m, self.n_facets())
    }

    /// Secant moduli of the committed states: σ/ε per component, clamped to [0, elastic]
    /// (elastic where the strain is below 1e-12); tangential from the total shear.
    pub fn secant_moduli(&self) -> Vec<FacetModuli> {
        let e_n = self.params.e0;
        let e_t = self.params.e_t();
        self.states
            .committed
            .iter()
            .map(|s| {
                let sec = |sig: f64, eps: f64, e: f64| {
                    if eps.abs() < 1e-12 {
                        e
                    } else {
                        (sig / eps).clamp(0.0, e)
                    }
                };
                FacetModuli {
                    normal: sec(s.stress.n, s.strain.n, e_n),
                    tangential: sec(s.stress.tangential(), s.strain.tangential(), e_t),
                }
            })
            .collect()
    }

    /// The 12×12 matrix of facet `f` with the given moduli, on [q_I; q_J].
    #[inline]
    pub fn facet_stiffness(&self, f: usize, moduli: FacetModuli) -> SMatrix<f64, 12, 12> {
        BMatrix::new(&self.facets.geometry[f]).elastic_stiffness(
            self.facets.volume[f],
            moduli.normal,
            moduli.tangential,
        )
    }

    fn assemble(
        &self,
        moduli: impl Iterator<Item = FacetModuli>,
    ) -> Result<SparseColMat<usize, f64>, StiffnessError> {
        let n = self.n_dofs();
        let mut trip = Vec::with_capacity(144 * self.n_facets());
        for (f, md) in moduli.enumerate() {
            let k = self.facet_stiffness(f, md);
            let nodes = [
                self.facets.node_i[f] as usize,
                self.facets.node_j[f] as usize,
            ];
            for a in 0..12 {
                let ra = DOFS_PER_NODE * nodes[a / 6] + a % 6;
                for b in 0..12 {
                    let cb = DOFS_PER_NODE * nodes[b / 6] + b % 6;
                    trip.push(Triplet::new(ra, cb, k[(a, b)]));
                }
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &trip).map_err(StiffnessError::Creation)
    }

    /// Elastic stiffness K = Σ_f A ℓ Bᵀ diag(E0, αE0, αE0) B (formulation.md §2), sparse,
    /// N/mm, N and N mm units as the DOFs.
    pub fn elastic_stiffness(&self) -> Result<SparseColMat<usize, f64>, StiffnessError> {
        self.assemble(self.elastic_moduli())
    }

    /// Secant stiffness with [`Model::secant_moduli`] of the committed states.
    pub fn secant_stiffness(&self) -> Result<SparseColMat<usize, f64>, StiffnessError> {
        let m = self.secant_moduli();
        self.assemble(m.into_iter())
    }

    /// Per DOF, the absolute row sum Σ_f Σ_b |K_f[a, b]| of the elastic facet matrices (an
    /// upper bound of the assembled row sum Σ_j |K_ij|): with the lumped mass M_ii, the
    /// Gershgorin bound λ_max(M⁻¹K) ≤ max_i R_i / M_ii gives a safe stable explicit step.
    pub fn elastic_row_abs_sums(&self) -> Vec<f64> {
        let mut r = vec![0.0; self.n_dofs()];
        let e = FacetModuli {
            normal: self.params.e0,
            tangential: self.params.e_t(),
        };
        for f in 0..self.n_facets() {
            let k = self.facet_stiffness(f, e);
            let nodes = [
                self.facets.node_i[f] as usize,
                self.facets.node_j[f] as usize,
            ];
            for a in 0..12 {
                let s: f64 = (0..12).map(|b| k[(a, b)].abs()).sum();
                r[DOFS_PER_NODE * nodes[a / 6] + a % 6] += s;
            }
        }
        r
    }
}

//! The internal-force sweep (formulation.md §2, §3), one pass over the tetrahedra: per
//! tetrahedron its volumetric strain, then per facet of it strain → matrix law → loads on its
//! two nodes, summed on the tetrahedron's four nodes ([`super::TetNodalLoads`]); then a
//! deterministic gather per node over its tetrahedra ([`super::NodeTets`]). Within a
//! tetrahedron the facets go through three short loops: strains and the law's elastic-line
//! short cut (`elastic_line_update`, most facets most of the time), the law's branches for the
//! others, then the loads (docs/performance.md, "The elastic-line short cut and the sweep in
//! three passes").
//!
//! Strains are total: ε = B q from the total DOFs q (reference configuration, as the VUEL with
//! `LargeDefFlag = .false.`), and the law receives the increment ε − ε_committed. The trial
//! state therefore depends only on (committed state, q), which is what an implicit solver needs.
//!
//! Why by tetrahedron: a facet's loads are summed where they are computed. The former
//! per-facet load buffer (96 bytes per facet, written, then read back node by node) and its
//! gather took 22 % of an explicit TPB step; the tetrahedra's loads are 192 bytes per 12
//! facets and a node's gather reads about 19 of them instead of about 110 facet loads
//! (docs/performance.md, "Facet loads summed per tetrahedron": −22 % per step).
//!
//! With fibers attached ([`super::Model::attach_fibers`], formulation.md §4.4), two more
//! passes follow, before the gather: every fiber crossing is updated from its committed state
//! with the facet's trial crack opening and normal strain, and the loads of the bridging
//! traction (Σ P_f n'_f)/A of every crossed facet are added to its tetrahedron's loads in
//! ascending facet order ([`super::fibers`]). (The crossings of a facet are a contiguous range
//! of the crossing arrays; updating them in the facet pass would need one mutable sub-slice
//! per facet, which rayon cannot hand out without allocating or `unsafe`; a pass over the
//! crossings is parallel, allocation-free and costs nothing for facets without fibers.)

use ldpmf_constitutive::matrix::{
    FacetConstants, FacetState, FacetStrain, FacetUpdate, MatrixParams, elastic_line_update,
    elastic_line_update_within, update,
};
use rayon::prelude::*;

use crate::kinematics::{
    FacetGeometry, FacetNodalLoads, NodeDofs, NodeLoad, facet_strain, nodal_loads,
};

use super::facets::{FACETS_PER_TET, FacetArrays, TET_CHUNK};
use super::incidence::add_facet_loads;
use super::{Model, ModelError};

/// One facet of the sweep: total strain from the two nodes' DOFs (formulation.md §2), the
/// matrix law from the committed state (§3), the facet's loads on its nodes (§2). Pure and
/// allocation-free. The loads of the bridging traction of facets with fiber crossings (§4.4)
/// are added by the fiber pass of [`Model::trial_forces`] (module doc).
#[inline]
pub fn facet_response(
    params: &MatrixParams,
    geometry: &FacetGeometry,
    constants: &FacetConstants,
    committed: &FacetState,
    q_i: &NodeDofs,
    q_j: &NodeDofs,
    eps_v: f64,
) -> (FacetUpdate, FacetNodalLoads) {
    let eps = facet_strain(geometry, q_i, q_j);
    let up = elastic_line_update(params, constants, committed, eps)
        .unwrap_or_else(|| branches_response(params, constants, committed, eps, eps_v));
    let loads = nodal_loads(geometry, &up.state.stress);
    (up, loads)
}

/// The law for a facet whose [`elastic_line_update`] gave `None`: [`update`] with the increment
/// to the total strain `eps`, which is then stored exactly as the kinematics gives it (no drift
/// of old + Δ).
#[inline(never)]
fn branches_response(
    params: &MatrixParams,
    constants: &FacetConstants,
    committed: &FacetState,
    eps: FacetStrain,
    eps_v: f64,
) -> FacetUpdate {
    let d = FacetStrain::new(
        eps.n - committed.strain.n,
        eps.m - committed.strain.m,
        eps.l - committed.strain.l,
    );
    let mut up = update(params, constants, committed, d, eps_v);
    up.state.strain = eps;
    up
}

impl Model {
    fn check_lengths(&self, u: &[NodeDofs], out: &[NodeLoad]) -> Result<(), ModelError> {
        let n = self.n_nodes();
        if u.len() != n {
            return Err(ModelError::Length {
                what: "displacement vector",
                got: u.len(),
                expected: n,
            });
        }
        if out.len() != n {
            return Err(ModelError::Length {
                what: "internal-force output",
                got: out.len(),
                expected: n,
            });
        }
        Ok(())
    }

    /// Internal forces at the total DOFs `u` (mm, rad; one per node) into `out` (N, N mm)
    /// WITHOUT committing: the trial states are kept until [`Model::commit`] (formulation.md
    /// §2 internal work, §3 law, §4.4 fiber bridging when fibers are attached).
    /// Allocation-free; same bits with any thread count. A fiber-law failure returns
    /// [`ModelError::FiberLaw`] for the lowest failing crossing (lowest facet); `out` is then
    /// not written.
    pub fn trial_forces(&mut self, u: &[NodeDofs], out: &mut [NodeLoad]) -> Result<(), ModelError> {
        self.sweep(u, out, false)
    }

    /// The sweep of [`Model::trial_forces`]. `in_place`: the new facet states are written over
    /// the committed ones (the explicit solvers' [`Model::internal_forces`]: a state is read
    /// and written in the same place, so its cache line is not fetched a second time for the
    /// write, docs/performance.md); otherwise into the trial states.
    fn sweep(
        &mut self,
        u: &[NodeDofs],
        out: &mut [NodeLoad],
        in_place: bool,
    ) -> Result<(), ModelError> {
        self.check_lengths(u, out)?;
        // 1. Per tetrahedron: its volumetric strain (finite, as the VUEL; tetrahedron.rs), then
        //    its 12 facets (law, loads), their loads summed on its four nodes.
        let params = &self.params;
        let fa = &self.facets;
        let tets = &self.tets;
        let tet_nodes = &self.tet_nodes;
        let (target, committed): (&mut [FacetState], Option<&[FacetState]>) = if in_place {
            (&mut self.states.committed, None)
        } else {
            (&mut self.states.trial, Some(&self.states.committed))
        };
        (
            target.par_chunks_mut(FACETS_PER_TET),
            self.buffers.tet_loads.par_iter_mut(),
            self.buffers.eps_v.par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(TET_CHUNK)
            .enumerate()
            .for_each(|(t, (trial, loads, e))| {
                let q: [&NodeDofs; 4] = tet_nodes[t].map(|n| &u[n as usize]);
                *e = tets[t].volumetric_strain(&q.map(|d| d.u));
                let first = FACETS_PER_TET * t;
                // Three passes over the 12 facets, each without the others' code: strains and
                // the law's elastic-line short cut (most facets); the law's branches for the
                // rest; the loads. The same result as `facet_response` per facet (test
                // `sweep_equals_the_sum_of_the_facet_responses`), about a third faster than
                // one pass with the branches inline (docs/performance.md).
                let mut inelastic = 0u32;
                let mut strains = [FacetStrain::ZERO; FACETS_PER_TET];
                for (k, trial) in trial.iter_mut().enumerate() {
                    let f = first + k;
                    let [ci, cj] = fa.corners[f].map(usize::from);
                    let eps = fa.kinematics[f].strain(q[ci], q[cj]);
                    let old = committed.map_or(&*trial, |c| &c[f]);
                    match elastic_line_update_within(params, fa.elastic_limit[f], old, eps) {
                        Some(up) => *trial = up.state,
                        None => {
                            inelastic |= 1 << k;
                            strains[k] = eps;
                        }
                    }
                }
                while inelastic != 0 {
                    let k = inelastic.trailing_zeros() as usize;
                    inelastic &= inelastic - 1;
                    let f = first + k;
                    let old = committed.map_or(&trial[k], |c| &c[f]);
                    let up = branches_response(params, &fa.constants[f], old, strains[k], *e);
                    trial[k] = up.state;
                }
                let mut acc = [NodeLoad::ZERO; 4];
                for (k, trial) in trial.iter().enumerate() {
                    let f = first + k;
                    let l = fa.kinematics[f].nodal_loads(&trial.stress);
                    add_facet_loads(&mut acc, fa.corners[f], &l);
                }
                *loads = acc;
            });
        // 2. Fibers (formulation.md §4.4): crossings, then the bridging loads of the crossed
        //    facets added to their tetrahedra in ascending facet order.
        if let Some(fibers) = self.fibers.as_mut() {
            let facet_states = if in_place {
                &self.states.committed
            } else {
                &self.states.trial
            };
            fibers.trial_sweep(params, fa, facet_states)?;
            for (&f, l) in fibers.bridging_loads() {
                add_facet_loads(
                    &mut self.buffers.tet_loads[FacetArrays::tet_of(f)],
                    fa.corners[f],
                    l,
                );
            }
        }
        // 3. Gather per node in ascending tetrahedron order (deterministic; incidence.rs).
        self.node_tets.gather(&self.buffers.tet_loads, out);
        Ok(())
    }

    /// Accepts the last trial: committed states ← trial states (facets and fiber crossings).
    pub fn commit(&mut self) {
        std::mem::swap(&mut self.states.committed, &mut self.states.trial);
        // Keep `trial` equal to `committed` so that a commit without a new trial is harmless.
        self.states.trial.copy_from_slice(&self.states.committed);
        if let Some(f) = self.fibers.as_mut() {
            f.commit();
        }
    }

    /// Energy dissipated by the last trial relative to the committed state, Σ A ℓ (D_trial −
    /// D_committed), N mm (sequential sum: thread-independent), fibers included
    /// ([`super::FiberBridging::trial_dissipation`]). Meaningful after [`Model::trial_forces`];
    /// after [`Model::internal_forces`] the facets' trial states are stale.
    pub fn trial_dissipation(&self) -> f64 {
        let s = &self.states;
        let matrix: f64 = s
            .trial
            .iter()
            .zip(&s.committed)
            .zip(&self.facets.volume)
            .map(|((t, c), v)| (t.dissipated - c.dissipated) * v)
            .sum();
        matrix + self.fibers.as_ref().map_or(0.0, |f| f.trial_dissipation())
    }

    /// Internal forces at `u` and commit (the explicit solvers' call): the result of
    /// [`Model::trial_forces`] then [`Model::commit`], with the new facet states written over
    /// the committed ones in the sweep (no trial copy; docs/performance.md, "Facet states
    /// updated in place"). Afterwards the facets' trial states hold stale values until the next
    /// [`Model::trial_forces`], which overwrites every one of them: use [`Model::commit`]'s
    /// path when anything reads the trial states (secant or tangent moduli). The fiber
    /// crossings are committed in full (trial = committed after it), so that
    /// [`Model::add_fiber_secant_moduli`] always sees the committed crossings. On an error
    /// (a fiber-law failure) the facet states are already the new ones: the run cannot go on.
    pub fn internal_forces(
        &mut self,
        u: &[NodeDofs],
        out: &mut [NodeLoad],
    ) -> Result<(), ModelError> {
        self.sweep(u, out, true)?;
        if let Some(f) = self.fibers.as_mut() {
            f.commit();
        }
        Ok(())
    }
}

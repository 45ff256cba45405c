//! Algorithmic tangent of the facet law at the trial state (issue #6): D = ∂σ/∂ε (3×3, MPa)
//! of every facet by one-sided finite differences of the matrix law (formulation.md §3) from
//! its committed state, the volumetric strain held fixed.
//!
//! The law has no closed-form tangent in our implementation; three extra law calls per facet
//! give it to O(h) with h = 1e-6 σ_t/E0 (about 4e-11 for the paper's mix: a stress
//! perturbation of ~1e-6 MPa, far above round-off). Facets whose trial is elastic take the
//! elastic D directly (bitwise, which the block tangent's elastic base relies on,
//! `block_tangent.rs`): see [`on_elastic_line`] (ldpmf-constitutive).
//!
//! **Fibers.** A facet crossed by fibers carries the traction t = σ(ε) + F(w)/A with the crack
//! opening w = ℓ (ε − E⁻¹ σ) (formulation.md §3 item 4, §4.4; E = diag(E0, αE0, αE0)), so its
//! tangent is ∂t/∂ε = D + (ℓ/A) G (I − E⁻¹ D) with G = ∂F/∂w of its crossings (chain rule; the
//! activation factor χ(ε_N) adds its slope, `model::fibers` "Activation window"). Without this term Newton does not see the
//! fibers that carry the post-peak load of a fiber-reinforced beam.

use ldpmf_constitutive::frame::FacetVector;
use ldpmf_constitutive::matrix::{FacetStrain, on_elastic_line, update};
use nalgebra::Matrix3;
use rayon::prelude::*;

use crate::model::{FacetArrays, Model};

/// Facets per rayon task.
const FACET_CHUNK: usize = 2048;

/// The tangent of one facet: rows σ_N, σ_M, σ_L; columns ε_N, ε_M, ε_L (MPa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetTangent {
    /// ∂σ/∂ε, MPa.
    pub stress_per_strain: Matrix3<f64>,
}

impl FacetTangent {
    /// Diagonal tangent diag(normal, tangential, tangential).
    pub fn diagonal(normal: f64, tangential: f64) -> Self {
        Self {
            stress_per_strain: Matrix3::from_diagonal(&nalgebra::Vector3::new(
                normal, tangential, tangential,
            )),
        }
    }
}

/// Writes the tangent of every facet at the last trial of `model` into `out`, with the
/// fibers' part (module doc, "Fibers") when `with_fibers`.
pub fn trial_tangents_into(model: &Model, with_fibers: bool, out: &mut [FacetTangent]) {
    let p = &model.params;
    let elastic = FacetTangent::diagonal(p.e0, p.e_t());
    let h = 1e-6 * p.sigma_t / p.e0;
    let fa = &model.facets;
    let committed = &model.states.committed;
    let trial = &model.states.trial;
    let eps_v = model.volumetric_strains();
    out.par_iter_mut()
        .with_min_len(FACET_CHUNK)
        .enumerate()
        .for_each(|(f, o)| {
            let c = &committed[f];
            let t = &trial[f];
            if p.is_elastic() || on_elastic_line(p, &fa.constants[f], t) {
                *o = elastic;
                return;
            }
            let d0 = FacetStrain::new(
                t.strain.n - c.strain.n,
                t.strain.m - c.strain.m,
                t.strain.l - c.strain.l,
            );
            let ev = eps_v[FacetArrays::tet_of(f)];
            let s0 = t.stress;
            let mut m = Matrix3::zeros();
            for k in 0..3 {
                let mut d = d0;
                match k {
                    0 => d.n += h,
                    1 => d.m += h,
                    _ => d.l += h,
                }
                let s = update(p, &fa.constants[f], c, d, ev).state.stress;
                m[(0, k)] = (s.n - s0.n) / h;
                m[(1, k)] = (s.m - s0.m) / h;
                m[(2, k)] = (s.l - s0.l) / h;
            }
            *o = FacetTangent {
                stress_per_strain: m,
            };
        });
    if with_fibers {
        add_fiber_tangents(model, out);
    }
}

/// Adds the fibers to the tangents of the facets they cross (module doc, "Fibers"):
/// D_total = D + (ℓ/A) G (I − E⁻¹ D), G the crossings' opening stiffness
/// ([`crate::model::fibers::FiberBridging::trial_stiffness`]), plus the activation factor's
/// slope a (N per unit ε_N) in the ε_N column: + a eₙᵀ / A.
fn add_fiber_tangents(model: &Model, out: &mut [FacetTangent]) {
    let Some(fb) = model.fibers() else {
        return;
    };
    let p = &model.params;
    let compliance = Matrix3::from_diagonal(&nalgebra::Vector3::new(
        1.0 / p.e0,
        1.0 / p.e_t(),
        1.0 / p.e_t(),
    ));
    let fa = &model.facets;
    // Sequential and in place: a few hundred facets with crossings, three law calls per
    // crossing (no allocation; the same bits with any thread count).
    for &f in fb.facets_with_crossings() {
        let (g, a) = fb.trial_stiffness(p, f);
        if g == Matrix3::zeros() && a == FacetVector::ZERO {
            continue;
        }
        let d = out[f].stress_per_strain;
        let area = fa.geometry[f].area;
        let scale = fa.constants[f].length() / area;
        let mut t = g * (Matrix3::identity() - compliance * d) * scale;
        // The activation factor's slope: the traction's change with ε_N at a fixed opening.
        t[(0, 0)] += a.n / area;
        t[(1, 0)] += a.m / area;
        t[(2, 0)] += a.l / area;
        out[f].stress_per_strain += t;
    }
}

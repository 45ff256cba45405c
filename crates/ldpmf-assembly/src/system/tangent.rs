//! Algorithmic tangent of the facet law at the trial state (issue #6): D = ∂σ/∂ε (3×3, MPa)
//! of every facet by one-sided finite differences of the matrix law (formulation.md §3) from
//! its committed state, the volumetric strain held fixed.
//!
//! The law has no closed-form tangent in our implementation; three extra law calls per facet
//! give it to O(h) with h = 1e-6 σ_t/E0 (about 4e-11 for the paper's mix: a stress
//! perturbation of ~1e-6 MPa, far above round-off). Facets whose trial is elastic take the
//! elastic D directly (bitwise, which the block tangent's elastic base relies on,
//! `block_tangent.rs`): see [`is_elastic_trial`].
//!
//! **Fibers.** A facet crossed by fibers carries the traction t = σ(ε) + F(w)/A with the crack
//! opening w = ℓ (ε − E⁻¹ σ) (formulation.md §3 item 4, §4.4; E = diag(E0, αE0, αE0)), so its
//! tangent is ∂t/∂ε = D + (ℓ/A) G (I − E⁻¹ D) with G = ∂F/∂w of its crossings (chain rule; the
//! activation factor χ(ε_N) adds its slope, `model::fibers` "Activation window"). Without this term Newton does not see the
//! fibers that carry the post-peak load of a fiber-reinforced beam.

use ldpmf_constitutive::frame::FacetVector;
use ldpmf_constitutive::matrix::{FacetConstants, FacetState, FacetStrain, MatrixParams, update};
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
            if p.is_elastic() || is_elastic_trial(p, &fa.constants[f], t) {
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

/// Relative tolerance of "σ = E ε" in [`is_elastic_trial`]: far above the round-off of an
/// elastic history (a few ulps per step), far below any damage that changes the tangent.
const ELASTIC_LINE_TOLERANCE: f64 = 1e-12;

/// A facet whose trial is on the elastic line of the matrix law (formulation.md §3), whose
/// tangent is therefore diag(E0, αE0, αE0) exactly:
///
/// * it never reached the tensile strength: χ_max E0 ≤ σ_t of the facet (with
///   c = α/r_st'² ≤ 1/2 the tension–shear strength σ_0(ω) is ≥ σ_t at every ω, so the
///   boundary never softened it; larger c: no short cut);
/// * its trial stress is σ = diag(E0, αE0, αE0) ε within [`ELASTIC_LINE_TOLERANCE`]
///   (relative, with an absolute floor of that fraction of σ_t for components near zero): no
///   plastic slip or pore collapse in compression, whose strains leave the line.
///
/// The dissipated energy is not a test: on the elastic line the trapezoidal dissipation is a
/// round-off of either sign, not zero (so `dissipated == 0` marked nearly every facet of a
/// loaded specimen as inelastic).
#[inline]
pub fn is_elastic_trial(p: &MatrixParams, c: &FacetConstants, t: &FacetState) -> bool {
    let sigma_t = c.sigma_t();
    if c.inv_ratio_sq() > 0.5 || t.chi_max(p.alpha) * p.e0 > sigma_t {
        return false;
    }
    let floor = ELASTIC_LINE_TOLERANCE * sigma_t;
    let on_line = |sig: f64, eps: f64, e: f64| {
        let lin = e * eps;
        (sig - lin).abs() <= ELASTIC_LINE_TOLERANCE * lin.abs().max(sig.abs()) + floor
    };
    on_line(t.stress.n, t.strain.n, p.e0)
        && on_line(t.stress.m, t.strain.m, p.e_t())
        && on_line(t.stress.l, t.strain.l, p.e_t())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::fixtures::crosscode_params;

    /// Drives one facet from the virgin state along `path` (total strains), returning the
    /// state after each increment.
    fn drive(p: &MatrixParams, c: &FacetConstants, path: &[[f64; 3]]) -> Vec<FacetState> {
        let mut s = FacetState::default();
        path.iter()
            .map(|e| {
                let d = FacetStrain::new(e[0] - s.strain.n, e[1] - s.strain.m, e[2] - s.strain.l);
                s = update(p, c, &s, d, 0.0).state;
                s
            })
            .collect()
    }

    /// Elastic loading and unloading in tension, shear and compression stays on the elastic
    /// line although the law's trapezoidal dissipation is a non-zero round-off there; a
    /// cracked facet and a facet that slipped in compression are not elastic.
    #[test]
    fn elastic_trial_test_follows_the_law_not_the_dissipation_round_off() {
        let p = crosscode_params();
        let c = FacetConstants::new(&p, 10.0);
        let e_lim = c.sigma_t() / p.e0;
        // Below the strength: a cycle with shear, through compression and back.
        let elastic_path: Vec<[f64; 3]> = (0..200)
            .map(|k| {
                let t = k as f64 / 199.0 * std::f64::consts::TAU;
                [
                    0.6 * e_lim * t.sin(),
                    0.3 * e_lim * (1.3 * t).cos(),
                    0.2 * e_lim * t.cos(),
                ]
            })
            .collect();
        let states = drive(&p, &c, &elastic_path);
        assert!(
            states.iter().any(|s| s.dissipated != 0.0),
            "the round-off this test is about did not occur"
        );
        for (k, s) in states.iter().enumerate() {
            assert!(is_elastic_trial(&p, &c, s), "increment {k}: {s:?}");
        }
        // Past the tensile strength, then unloaded to half: damaged.
        let cracked = drive(&p, &c, &[[2.0 * e_lim, 0.0, 0.0], [1.0 * e_lim, 0.0, 0.0]]);
        assert!(cracked.iter().all(|s| !is_elastic_trial(&p, &c, s)));
        // Strong compression with a large shear: the frictional slip leaves the line.
        let slipped = drive(
            &p,
            &c,
            &[[-2.0 * e_lim, 0.0, 0.0], [-2.0 * e_lim, 40.0 * e_lim, 0.0]],
        );
        assert!(!is_elastic_trial(&p, &c, &slipped[1]), "{:?}", slipped[1]);
    }
}

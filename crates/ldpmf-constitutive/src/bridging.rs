//! Facet traction of LDPM-F: matrix plus bridging fibers, coupled in parallel
//! (paper §2.3; formulation.md §4.4, last item):
//!
//! t = t_matrix + (sum over the facet's crossings of P_f n'_f) / A,
//!
//! with A the projected facet area (mm^2), t in MPa and the fiber forces in N, all in the
//! facet frame (N, M, L). The matrix traction is taken as a plain [`FacetVector`] so that
//! this module does not depend on the matrix law's types.

use crate::fiber::{CrossingGeometry, CrossingState, FiberError, FiberLaw, update_crossing};
use crate::frame::FacetVector;

/// Total facet traction (MPa): `matrix_traction_mpa` plus `fiber_force_sum_n` (N) spread
/// over the projected area `area_mm2` (> 0).
#[inline]
pub fn facet_traction(
    matrix_traction_mpa: FacetVector,
    fiber_force_sum_n: FacetVector,
    area_mm2: f64,
) -> Result<FacetVector, FiberError> {
    if !(area_mm2.is_finite() && area_mm2 > 0.0) {
        return Err(FiberError::InvalidArea { value: area_mm2 });
    }
    Ok(matrix_traction_mpa + fiber_force_sum_n * (1.0 / area_mm2))
}

/// Updates every crossing of one facet and returns the sum of their bridging forces (N).
///
/// `geometries[i]` and `committed[i]` describe crossing i; its trial state is written to
/// `trial[i]` (the committed states are not touched, so a rejected step is simply not
/// committed). The three slices must have equal lengths. Allocation-free.
pub fn update_facet_crossings(
    law: &FiberLaw,
    geometries: &[CrossingGeometry],
    committed: &[CrossingState],
    trial: &mut [CrossingState],
    opening_mm: FacetVector,
    normal_strain: f64,
) -> Result<FacetVector, FiberError> {
    if geometries.len() != committed.len() || committed.len() != trial.len() {
        return Err(FiberError::LengthMismatch {
            geometries: geometries.len(),
            old: committed.len(),
            new: trial.len(),
        });
    }
    let mut sum = FacetVector::ZERO;
    for ((g, old), new) in geometries.iter().zip(committed).zip(trial.iter_mut()) {
        let u = update_crossing(law, g, opening_mm, normal_strain, old)?;
        sum += u.force;
        *new = u.state;
    }
    Ok(sum)
}

/// Convenience: facet traction (MPa) from the matrix traction and the facet's crossings,
/// i.e. [`update_facet_crossings`] followed by [`facet_traction`].
#[allow(clippy::too_many_arguments)]
pub fn facet_traction_with_fibers(
    law: &FiberLaw,
    matrix_traction_mpa: FacetVector,
    area_mm2: f64,
    geometries: &[CrossingGeometry],
    committed: &[CrossingState],
    trial: &mut [CrossingState],
    opening_mm: FacetVector,
    normal_strain: f64,
) -> Result<FacetVector, FiberError> {
    let f = update_facet_crossings(law, geometries, committed, trial, opening_mm, normal_strain)?;
    facet_traction(matrix_traction_mpa, f, area_mm2)
}

//! Lowest natural frequencies of the constrained elastic model: subspace iteration on
//! K φ = ω² M φ with the sparse Cholesky factor of the elastic stiffness (faer) restricted to
//! the free DOFs, lumped mass (formulation.md §1.6); every tied DOF must be fixed (a plate whose
//! governing node is fully fixed), as in the free-vibration test.
//!
//! Y = K⁻¹ M X, then Rayleigh–Ritz with K_r = Yᵀ M X (= Yᵀ K Y) and M_r = Yᵀ M Y.

use ldpmf_assembly::constraint::{Constraints, DofRole};
use ldpmf_assembly::faer::Mat;
use ldpmf_assembly::faer::Side;
use ldpmf_assembly::faer::linalg::solvers::Solve;
use ldpmf_assembly::model::Model;
use ldpmf_assembly::nalgebra::{DMatrix, SymmetricEigen};

use super::CrossError;

/// Result of [`natural_frequencies`].
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Frequencies, Hz, ascending.
    pub frequencies_hz: Vec<f64>,
    /// Free DOFs of the reduced system.
    pub free_dofs: usize,
    /// Iterations done.
    pub iterations: usize,
}

/// The `n_modes` lowest frequencies (Hz) with a subspace of `2 n_modes + 4` vectors, to a
/// relative change below 1e-10 or 200 iterations.
pub fn natural_frequencies(
    model: &Model,
    cons: &Constraints,
    n_modes: usize,
) -> Result<Modes, CrossError> {
    // Free DOFs: role Free. Tied DOFs must belong to fully fixed governing nodes.
    for (g, chunk) in cons.governing_roles.chunks(6).enumerate() {
        if chunk.contains(&DofRole::Free) {
            return Err(format!(
                "modal analysis: governing node {g} has free DOFs; only fully fixed plates are \
                 supported"
            )
            .into());
        }
    }
    let mut map = vec![None; model.n_dofs()];
    let mut n = 0;
    for (i, r) in cons.node_roles.iter().enumerate() {
        if *r == DofRole::Free {
            map[i] = Some(n);
            n += 1;
        }
    }
    let diag = model.lumped_diagonal();
    let m: Vec<f64> = (0..model.n_dofs())
        .filter(|&i| map[i].is_some())
        .map(|i| diag[i])
        .collect();
    let k = model.elastic_stiffness_reduced(&map, n)?;
    let llt = k.sp_cholesky(Side::Lower).map_err(|e| {
        format!("modal analysis: stiffness not positive definite ({e:?}): is the model restrained?")
    })?;
    let p = 2 * n_modes + 4;
    // Deterministic start: smooth-ish patterns.
    let mut x = DMatrix::<f64>::from_fn(n, p, |i, j| {
        (((i + 1) * (j + 3)) as f64 * 0.618_033_988_7).fract() - 0.5
    });
    let mut last = vec![0.0; p];
    let mut iters = 0;
    let mut lam = vec![0.0; p];
    for it in 0..200 {
        iters = it + 1;
        let mx = DMatrix::<f64>::from_fn(n, p, |i, j| m[i] * x[(i, j)]);
        let mut y = Mat::<f64>::from_fn(n, p, |i, j| mx[(i, j)]);
        llt.solve_in_place(y.as_mut());
        let y = DMatrix::<f64>::from_fn(n, p, |i, j| y[(i, j)]);
        let kr = y.transpose() * &mx;
        let kr = (&kr + kr.transpose()) * 0.5;
        let my = DMatrix::<f64>::from_fn(n, p, |i, j| m[i] * y[(i, j)]);
        let mr = y.transpose() * &my;
        let mr = (&mr + mr.transpose()) * 0.5;
        let l = mr
            .clone()
            .cholesky()
            .ok_or("modal analysis: subspace lost rank (Ritz mass not positive definite)")?;
        let linv = l
            .l()
            .try_inverse()
            .ok_or("modal analysis: singular Ritz mass factor")?;
        let a = &linv * kr * linv.transpose();
        let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        let z = DMatrix::<f64>::from_fn(p, p, |i, j| eig.eigenvectors[(i, order[j])]);
        lam = order.iter().map(|&i| eig.eigenvalues[i]).collect();
        let phi = linv.transpose() * z;
        x = y * phi;
        let change = (0..n_modes)
            .map(|j| ((lam[j] - last[j]) / lam[j]).abs())
            .fold(0.0, f64::max);
        last.clone_from(&lam);
        if change < 1e-10 {
            break;
        }
    }
    Ok(Modes {
        frequencies_hz: lam[..n_modes]
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect(),
        free_dofs: n,
        iterations: iters,
    })
}

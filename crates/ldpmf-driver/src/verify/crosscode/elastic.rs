//! Static elastic uniaxial-stress test of a cube (issue #5 acceptance): macroscopic E and ν of
//! the lattice against paper Eq. 1–2 (formulation.md §2: E = E0 (2 + 3α)/(4 + α),
//! ν = (1 − α)/(4 + α); E0 = 51 GPa, α = 0.25 give 33.0 GPa and 0.176).
//!
//! Frictionless platens: every node on the bottom face has u_z = 0, every node on the top face
//! u_z = −δ; all other DOFs free except three rigid-body suppressions (u_x, u_y of the bottom
//! node nearest the face centre, u_y of the bottom node nearest the centre of the x = max
//! edge... chosen by position). The linear system K_ff u_f = −K_fp u_p is solved with faer's
//! sparse Cholesky. E = (F / A) / (δ / H) with F the sum of the top-face reactions;
//! ν = −ε_lat / ε_ax with ε_lat the mean of (mean u_x on x = max − on x = 0)/L and the same in y.

use ldpmf_assembly::faer::Mat;
use ldpmf_assembly::faer::Side;
use ldpmf_assembly::faer::linalg::solvers::Solve;
use ldpmf_assembly::model::Model;
use ldpmf_assembly::nalgebra::Point3;

use super::CrossError;

/// Result of [`uniaxial_stress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticResult {
    /// Apparent Young's modulus, MPa.
    pub e_mpa: f64,
    /// Apparent Poisson's ratio.
    pub nu: f64,
    /// Paper Eq. 1–2 values for the model's E0, α: E (MPa) and ν.
    pub e_theory_mpa: f64,
    /// ν of Eq. 1–2.
    pub nu_theory: f64,
    /// Free DOFs solved.
    pub free_dofs: usize,
}

/// Runs the test on `model` of the box [lo, hi] (mm); `tol` (mm) decides face membership.
pub fn uniaxial_stress(
    model: &Model,
    lo: Point3<f64>,
    hi: Point3<f64>,
    tol: f64,
) -> Result<ElasticResult, CrossError> {
    let n = model.n_nodes();
    let x = &model.nodes;
    let size = hi - lo;
    let strain = 1e-4;
    let delta = strain * size.z;
    let on = |p: &Point3<f64>, k: usize, v: f64| (p[k] - v).abs() <= tol;
    // Prescribed values per DOF (None = free).
    let mut pres: Vec<Option<f64>> = vec![None; 6 * n];
    for i in 0..n {
        if on(&x[i], 2, lo.z) {
            pres[6 * i + 2] = Some(0.0);
        } else if on(&x[i], 2, hi.z) {
            pres[6 * i + 2] = Some(-delta);
        }
    }
    let nearest = |t: Point3<f64>| {
        (0..n)
            .filter(|&i| on(&x[i], 2, lo.z))
            .min_by(|&a, &b| (x[a] - t).norm().total_cmp(&(x[b] - t).norm()))
            .ok_or("elastic cube: no node on the bottom face")
    };
    let c = nearest(Point3::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), lo.z))?;
    let e = nearest(Point3::new(hi.x, 0.5 * (lo.y + hi.y), lo.z))?;
    pres[6 * c] = Some(0.0);
    pres[6 * c + 1] = Some(0.0);
    pres[6 * e + 1] = Some(0.0);
    let mut map = vec![None; 6 * n];
    let mut nf = 0;
    for i in 0..6 * n {
        if pres[i].is_none() {
            map[i] = Some(nf);
            nf += 1;
        }
    }
    let k = model.elastic_stiffness()?;
    let kff = model.elastic_stiffness_reduced(&map, nf)?;
    let up: Vec<f64> = pres.iter().map(|p| p.unwrap_or(0.0)).collect();
    let ku = matvec(&k, &up);
    let mut rhs = Mat::<f64>::zeros(nf, 1);
    for i in 0..6 * n {
        if let Some(r) = map[i] {
            rhs[(r, 0)] = -ku[i];
        }
    }
    let llt = kff
        .sp_cholesky(Side::Lower)
        .map_err(|e| format!("elastic cube: K_ff not positive definite ({e:?})"))?;
    llt.solve_in_place(rhs.as_mut());
    let mut u = up.clone();
    for i in 0..6 * n {
        if let Some(r) = map[i] {
            u[i] = rhs[(r, 0)];
        }
    }
    let f = matvec(&k, &u);
    let force: f64 = (0..n)
        .filter(|&i| on(&x[i], 2, hi.z))
        .map(|i| -f[6 * i + 2])
        .sum();
    let area = size.x * size.y;
    let e_app = force / area / strain;
    let mean = |k: usize, v: f64, comp: usize| {
        let s: Vec<f64> = (0..n)
            .filter(|&i| on(&x[i], k, v))
            .map(|i| u[6 * i + comp])
            .collect();
        s.iter().sum::<f64>() / s.len().max(1) as f64
    };
    let ex = (mean(0, hi.x, 0) - mean(0, lo.x, 0)) / size.x;
    let ey = (mean(1, hi.y, 1) - mean(1, lo.y, 1)) / size.y;
    let nu = 0.5 * (ex + ey) / strain;
    let (e0, a) = (model.params.e0, model.params.alpha);
    Ok(ElasticResult {
        e_mpa: e_app,
        nu,
        e_theory_mpa: e0 * (2.0 + 3.0 * a) / (4.0 + a),
        nu_theory: (1.0 - a) / (4.0 + a),
        free_dofs: nf,
    })
}

/// y = K x for a faer CSC matrix.
pub fn matvec(k: &ldpmf_assembly::faer::sparse::SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let cp = k.symbolic().col_ptr();
    let ri = k.symbolic().row_idx();
    let v = k.val();
    let mut y = vec![0.0; k.nrows()];
    for j in 0..k.ncols() {
        for p in cp[j]..cp[j + 1] {
            y[ri[p]] += v[p] * x[j];
        }
    }
    y
}

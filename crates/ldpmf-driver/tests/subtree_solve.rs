//! `quasi_static::subtree_solve` against faer's sequential solve of the same factor: the same
//! solution (to round-off), the same bits on 1 and 2 threads and with the baseline-CPU build
//! of the kernels (docs/design/quasi-static.md, "Triangular solves by subtrees").

#[path = "support/laplacian.rs"]
mod laplacian;

use ldpmf_assembly::faer::sparse::linalg::SupernodalThreshold;
use ldpmf_assembly::faer::sparse::linalg::cholesky::CholeskySymbolicParams;
use ldpmf_assembly::faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use ldpmf_driver::quasi_static::subtree_solve::SubtreeSolve;

#[test]
fn subtree_solve_equals_faers_solve_and_has_the_same_bits_with_one_and_two_threads() {
    // m = 18: the root separator is wide enough that the top's column blocks run on the pool.
    let k = laplacian::laplacian_3d(18);
    let n = k.nrows();
    let mut f = laplacian::factor(k.as_ref(), laplacian::supernodal());
    let plan = SubtreeSolve::new(&f.symbolic).expect("a supernodal factor");
    assert_eq!(plan.task_count(), 2, "tasks");
    assert!(
        plan.parallel_rectangles() > 0,
        "no rectangle of the top on the pool"
    );
    let r = laplacian::rhs(n);
    let reference = f.faer_solve(&r);
    let one = f.subtree_solve(&plan, &r, 1);
    let two = f.subtree_solve(&plan, &r, 2);
    // The baseline kernels give the bits of the AVX2 ones.
    let baseline = f.subtree_solve(&plan.clone().with_baseline_kernels(), &r, 2);
    let scale = one.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        assert_eq!(one[i].to_bits(), two[i].to_bits(), "unknown {i}");
        assert_eq!(
            one[i].to_bits(),
            baseline[i].to_bits(),
            "unknown {i}: baseline kernels"
        );
        assert!(
            (one[i] - reference[i]).abs() <= 1e-12 * scale,
            "unknown {i}: {} vs faer {}",
            one[i],
            reference[i]
        );
    }
    // And it solves the system: K z = r (K symmetric, its lower triangle stored).
    let mut kz = vec![0.0; n];
    for j in 0..n {
        for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            kz[i] += v * one[j];
            if i != j {
                kz[j] += v * one[i];
            }
        }
    }
    for i in 0..n {
        assert!(
            (kz[i] - r[i]).abs() <= 1e-10,
            "row {i}: {} vs {}",
            kz[i],
            r[i]
        );
    }
}

#[test]
fn subtree_solve_declines_a_simplicial_factor() {
    let k = laplacian::laplacian_3d(4);
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
        ..Default::default()
    };
    let f = laplacian::factor(k.as_ref(), params);
    assert!(SubtreeSolve::new(&f.symbolic).is_none());
}

/// The production arithmetic: an f32 factor, f64 vectors in and out.
#[test]
fn subtree_solve_in_f32_matches_faer_and_has_the_same_bits_with_one_and_two_threads() {
    let k = laplacian::laplacian_3d(16);
    let n = k.nrows();
    let k32: Vec<f32> = k.val().iter().map(|v| *v as f32).collect();
    let mut f = laplacian::factor(
        SparseColMatRef::new(k.symbolic(), &k32),
        CholeskySymbolicParams::default(),
    );
    let plan = SubtreeSolve::new(&f.symbolic).expect("a supernodal factor");
    let r = laplacian::rhs(n);
    let reference = f.faer_solve(&r);
    let (one, two) = (f.subtree_solve(&plan, &r, 1), f.subtree_solve(&plan, &r, 2));
    let scale = one.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        assert_eq!(one[i].to_bits(), two[i].to_bits(), "unknown {i}");
        let faer = reference[i];
        assert!(
            (one[i] - faer).abs() <= 1e-5 * scale,
            "unknown {i}: {} vs faer {faer}",
            one[i]
        );
    }
}

/// A block-diagonal matrix (two grids, no coupling) has a forest of two elimination trees.
#[test]
fn subtree_solve_of_a_forest_matches_faer() {
    let a = laplacian::laplacian_3d(9);
    let m = a.nrows();
    let mut t = Vec::new();
    for j in 0..m {
        for (i, v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
            t.push(Triplet::new(i, j, *v));
            t.push(Triplet::new(m + i, m + j, 1.5 * *v));
        }
    }
    let k = SparseColMat::try_new_from_triplets(2 * m, 2 * m, &t).expect("valid triplets");
    let n = k.nrows();
    let mut f = laplacian::factor(k.as_ref(), laplacian::supernodal());
    let plan = SubtreeSolve::new(&f.symbolic).expect("a supernodal factor");
    let r = laplacian::rhs(n);
    let reference = f.faer_solve(&r);
    let z = f.subtree_solve(&plan, &r, 2);
    let scale = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        assert!(
            (z[i] - reference[i]).abs() <= 1e-12 * scale,
            "unknown {i}: {} vs faer {}",
            z[i],
            reference[i]
        );
    }
}

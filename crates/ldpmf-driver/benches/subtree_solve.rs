//! The preconditioner's triangular solve, f32 factor, one right-hand side: faer's sequential
//! supernodal solve against `quasi_static::subtree_solve` on 1 and 2 threads, on the factor of
//! a 7-point 3D Laplacian (AMD ordering; m³ unknowns, m from `LDPMF_BENCH_M`, default 30).
//! `cargo bench -p ldpmf-driver --bench subtree_solve` (docs/performance.md).

use criterion::{Criterion, criterion_group, criterion_main};
use ldpmf_assembly::faer::dyn_stack::{MemBuffer, MemStack};
use ldpmf_assembly::faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymmetricOrdering, factorize_symbolic_cholesky,
};
use ldpmf_assembly::faer::sparse::{SparseColMat, Triplet};
use ldpmf_assembly::faer::{Conj, Mat, Par, Side};
use ldpmf_driver::quasi_static::subtree_solve::SubtreeSolve;

fn laplacian(m: usize) -> SparseColMat<usize, f32> {
    let id = |i: usize, j: usize, k: usize| (i * m + j) * m + k;
    let mut t = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let a = id(i, j, k);
                t.push(Triplet::new(a, a, 6.1f32));
                if i + 1 < m {
                    t.push(Triplet::new(id(i + 1, j, k), a, -1.0));
                }
                if j + 1 < m {
                    t.push(Triplet::new(id(i, j + 1, k), a, -1.0));
                }
                if k + 1 < m {
                    t.push(Triplet::new(id(i, j, k + 1), a, -1.0));
                }
            }
        }
    }
    let n = m * m * m;
    SparseColMat::try_new_from_triplets(n, n, &t).expect("valid triplets")
}

fn bench(c: &mut Criterion) {
    let m = std::env::var("LDPMF_BENCH_M")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);
    let k = laplacian(m);
    let n = k.nrows();
    let symbolic = factorize_symbolic_cholesky(
        k.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .expect("symbolic analysis");
    let mut values = vec![0.0f32; symbolic.len_val()];
    let mut mem = MemBuffer::new(
        symbolic
            .factorize_numeric_llt_scratch::<f32>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq)),
    );
    symbolic
        .factorize_numeric_llt(
            &mut values,
            k.as_ref(),
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .expect("numeric factorization");
    let r: Vec<f64> = (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect();
    let mut group = c.benchmark_group(format!("triangular_solve_{}k_entries", values.len() / 1000));
    let mut x = Mat::<f32>::zeros(n, 1);
    group.bench_function("faer_sequential", |b| {
        b.iter(|| {
            for (i, v) in r.iter().enumerate() {
                x[(i, 0)] = *v as f32;
            }
            LltRef::new(&symbolic, &values).solve_in_place_with_conj(
                Conj::No,
                x.as_mut(),
                Par::Seq,
                MemStack::new(&mut mem),
            );
        })
    });
    let plan = SubtreeSolve::new(&symbolic).expect("a supernodal factor");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut ws = plan.workspace::<f32>();
        let mut z = vec![0.0; n];
        group.bench_function(format!("subtrees_{threads}_threads"), |b| {
            pool.install(|| b.iter(|| plan.solve(&values, &mut ws, &r, &mut z)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The preconditioner's triangular solve, f32 factor, one right-hand side: faer's sequential
//! supernodal solve against `quasi_static::subtree_solve` on 1 and 2 threads, on the factor of
//! a 7-point 3D Laplacian (AMD ordering; m³ unknowns, m from `LDPMF_BENCH_M`, default 30).
//! `cargo bench -p ldpmf-driver --bench subtree_solve` (docs/performance.md).

#[path = "../tests/support/laplacian.rs"]
mod laplacian;

use criterion::{Criterion, criterion_group, criterion_main};
use ldpmf_assembly::faer::dyn_stack::MemStack;
use ldpmf_assembly::faer::sparse::SparseColMatRef;
use ldpmf_assembly::faer::sparse::linalg::cholesky::{CholeskySymbolicParams, LltRef};
use ldpmf_assembly::faer::{Conj, Mat, Par};
use ldpmf_driver::quasi_static::subtree_solve::SubtreeSolve;

fn bench(c: &mut Criterion) {
    let m = std::env::var("LDPMF_BENCH_M")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);
    let k = laplacian::laplacian_3d(m);
    let n = k.nrows();
    let k32: Vec<f32> = k.val().iter().map(|v| *v as f32).collect();
    let f = laplacian::factor(
        SparseColMatRef::new(k.symbolic(), &k32),
        CholeskySymbolicParams::default(),
    );
    let (symbolic, values, mut mem) = (f.symbolic, f.values, f.scratch);
    let r = laplacian::rhs(n);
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

//! Time of one crossing-fiber update (`update_crossing`, formulation.md §4.4) in its
//! regimes, SF fiber of paper Tables 1/4 (`data/fibers/sf.ron`).
//! Run: `cargo bench -p ldpmf-constitutive --bench crossing_update`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ldpmf_constitutive::fiber::{
    CrossingGeometry, CrossingState, FiberLaw, FiberParams, update_crossing,
};
use ldpmf_constitutive::frame::FacetVector;

fn sf() -> FiberLaw {
    let p = FiberParams::from_ron_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/fibers/sf.ron"),
    )
    .expect("data/fibers/sf.ron");
    FiberLaw::new(&p, None).expect("SF law")
}

/// State after a monotonic path to `w` (normal opening).
fn state_at(law: &FiberLaw, g: &CrossingGeometry, w: f64) -> CrossingState {
    let mut st = CrossingState::default();
    for i in 1..=200 {
        let wi = w * i as f64 / 200.0;
        st = update_crossing(law, g, FacetVector::new(wi, 0.0, 0.0), 1.0, &st)
            .expect("update")
            .state;
    }
    st
}

fn bench(c: &mut Criterion) {
    let law = sf();
    let ortho = CrossingGeometry::new(FacetVector::new(1.0, 0.0, 0.0), 21.5, 28.5).unwrap();
    let t = 32.5f64.to_radians();
    let incl = CrossingGeometry::new(FacetVector::new(t.cos(), t.sin(), 0.0), 21.5, 28.5).unwrap();
    let cases = [
        ("orthogonal_debonding", ortho, 0.04, 0.041),
        ("orthogonal_pullout", ortho, 0.5, 0.501),
        ("inclined_debonding_spalling", incl, 0.04, 0.041),
        ("inclined_pullout", incl, 0.5, 0.501),
        ("inclined_unloading", incl, 0.5, 0.3),
    ];
    for (name, g, w_hist, w) in cases {
        let st = state_at(&law, &g, w_hist);
        let opening = FacetVector::new(w, 0.02 * w, -0.01 * w);
        c.bench_function(&format!("crossing_update/{name}"), |b| {
            b.iter(|| {
                update_crossing(
                    black_box(&law),
                    black_box(&g),
                    black_box(opening),
                    1.0,
                    black_box(&st),
                )
                .expect("update")
            })
        });
    }
    let st = CrossingState::default();
    c.bench_function("crossing_update/inactive_compression", |b| {
        b.iter(|| {
            update_crossing(
                black_box(&law),
                black_box(&incl),
                black_box(FacetVector::new(0.1, 0.0, 0.0)),
                -1e-4,
                black_box(&st),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Cost of one matrix facet update (`ldpmf_constitutive::matrix::update`) on the tension,
//! compression and shear paths: a batch of 1024 facets, each already in the regime of the
//! path, with pre-generated increments; the states are not advanced (stationary regime).
//!
//! Run: `cargo bench -p ldpmf-constitutive --bench facet_update`; ns per update =
//! reported time / 1024.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ldpmf_constitutive::matrix::{FacetConstants, FacetState, FacetStrain, MatrixParams, update};

const BATCH: usize = 1024;

/// Material of the single-tet suite (data/materials/single_tet.ron), inline so the bench does
/// not depend on the working directory.
fn params() -> MatrixParams {
    MatrixParams::from_ron_str(include_str!("../../../data/materials/single_tet.ron"))
        .expect("single_tet.ron is valid")
}

/// Deterministic pseudo-random numbers in [0, 1) (xorshift; no rand dependency needed here).
struct Xs(u64);
impl Xs {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct Batch {
    constants: Vec<FacetConstants>,
    states: Vec<FacetState>,
    increments: Vec<FacetStrain>,
    eps_v: Vec<f64>,
}

/// Loads every facet along `direction(k)` in `steps` steps, then takes a further small step
/// along the same direction as the benchmarked increment.
fn batch(p: &MatrixParams, steps: usize, direction: impl Fn(&mut Xs) -> (FacetStrain, f64)) -> Batch {
    let mut rng = Xs(0x9E37_79B9_7F4A_7C15);
    let mut b = Batch { constants: vec![], states: vec![], increments: vec![], eps_v: vec![] };
    for _ in 0..BATCH {
        let c = FacetConstants::new(p, 0.5 + 10.0 * rng.next());
        let (d, v_rate) = direction(&mut rng);
        let mut s = FacetState::default();
        for k in 1..=steps {
            s = update(p, &c, &s, d, v_rate * k as f64).state;
        }
        b.constants.push(c);
        b.states.push(s);
        b.increments.push(d);
        b.eps_v.push(v_rate * (steps + 1) as f64);
    }
    b
}

fn run(c: &mut Criterion, name: &str, p: &MatrixParams, b: &Batch) {
    let mut group = c.benchmark_group("facet_update");
    group.throughput(Throughput::Elements(BATCH as u64));
    let mut out = vec![FacetState::default(); BATCH];
    group.bench_function(name, |bench| {
        bench.iter(|| {
            let p = black_box(p);
            for i in 0..BATCH {
                out[i] = update(
                    p,
                    &b.constants[i],
                    black_box(&b.states[i]),
                    black_box(b.increments[i]),
                    black_box(b.eps_v[i]),
                )
                .state;
            }
            black_box(&out);
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let p = params();
    let peak = p.sigma_t / p.e0;
    // Tension, pure normal opening, softening branch (past the peak).
    let t = batch(&p, 200, |r| (FacetStrain::new(peak * (0.01 + 0.01 * r.next()), 0.0, 0.0), 0.0));
    run(c, "tension_normal_softening", &p, &t);
    // Tension, mixed mode (random shear), softening: exercises atan2 and powf of H_0(omega).
    let m = batch(&p, 200, |r| {
        let (a, b) = (r.next() - 0.5, r.next() - 0.5);
        (FacetStrain::new(peak * 0.01, peak * 0.01 * a, peak * 0.01 * b), 0.0)
    });
    run(c, "tension_mixed_softening", &p, &m);
    // Compression beyond the pore-collapse stress with volumetric compaction and shear.
    let eps_c0 = p.sigma_c0 / p.e0;
    let k = batch(&p, 200, |r| {
        let s = r.next() - 0.5;
        (FacetStrain::new(-eps_c0 * 0.01, eps_c0 * 0.002 * s, 0.0), -eps_c0 * 0.008)
    });
    run(c, "compression_hardening", &p, &k);
    // Shear sliding on the friction boundary under a small compression.
    let s = batch(&p, 300, |r| {
        let a = r.next() * std::f64::consts::TAU;
        (FacetStrain::new(-1e-7, 1e-5 * a.cos(), 1e-5 * a.sin()), 0.0)
    });
    run(c, "shear_friction", &p, &s);
}

criterion_group!(facet_update, benches);
criterion_main!(facet_update);

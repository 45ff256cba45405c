//! Cost of one matrix facet update (`ldpmf_constitutive::matrix::update`) on the tension,
//! compression and shear paths: a batch of 1024 facets, each already in the regime of the
//! path, with pre-generated increments; the states are not advanced (stationary regime).
//!
//! Run: `cargo bench -p ldpmf-constitutive --bench facet_update`; ns per update =
//! reported time / 1024. Two groups: `facet_update` (wall time, criterion's default) and
//! `facet_update_cpu` (the benchmark thread's CPU time, `CLOCK_THREAD_CPUTIME_ID` on Linux),
//! which is what to quote on a machine shared with other jobs: wall time there also counts
//! the time the thread waits for a core.

use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// CPU time of the calling thread, ns: `clock_gettime(CLOCK_THREAD_CPUTIME_ID)` on Linux
/// (libc is linked by std there), a monotonic wall clock elsewhere.
#[cfg(target_os = "linux")]
fn thread_cpu_ns() -> u64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec; the clock id is a Linux constant.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_ns() -> u64 {
    use std::sync::OnceLock;
    static START: OnceLock<std::time::Instant> = OnceLock::new();
    START
        .get_or_init(std::time::Instant::now)
        .elapsed()
        .as_nanos() as u64
}

/// Criterion measurement: thread CPU time in ns.
struct ThreadCpu;

/// Formats ns values (and elements per CPU-second for throughputs).
struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e-3, "µs")
        } else {
            (1e-6, "ms")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(&self, _typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match t {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => *n,
            _ => 1,
        } as f64;
        values.iter_mut().for_each(|v| *v = n * 1e3 / *v);
        "Melem/s(cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}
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
fn batch(
    p: &MatrixParams,
    steps: usize,
    direction: impl Fn(&mut Xs) -> (FacetStrain, f64),
) -> Batch {
    let mut rng = Xs(0x9E37_79B9_7F4A_7C15);
    let mut b = Batch {
        constants: vec![],
        states: vec![],
        increments: vec![],
        eps_v: vec![],
    };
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

fn run<M: Measurement>(
    c: &mut Criterion<M>,
    group_name: &str,
    name: &str,
    p: &MatrixParams,
    b: &Batch,
) {
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(BATCH as u64));
    let mut out = vec![FacetState::default(); BATCH];
    group.bench_function(name, |bench| {
        bench.iter(|| {
            let p = black_box(p);
            for (i, o) in out.iter_mut().enumerate() {
                *o = update(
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

fn wall(c: &mut Criterion<WallTime>) {
    benches(c, "facet_update");
}

fn cpu(c: &mut Criterion<ThreadCpu>) {
    benches(c, "facet_update_cpu");
}

fn benches<M: Measurement>(c: &mut Criterion<M>, group: &str) {
    let p = params();
    let peak = p.sigma_t / p.e0;
    // Tension, pure normal opening, softening branch (past the peak).
    let t = batch(&p, 200, |r| {
        (
            FacetStrain::new(peak * (0.01 + 0.01 * r.next()), 0.0, 0.0),
            0.0,
        )
    });
    run(c, group, "tension_normal_softening", &p, &t);
    // Tension, mixed mode (random shear), softening: exercises asin and powf of H_0(omega).
    let m = batch(&p, 200, |r| {
        let (a, b) = (r.next() - 0.5, r.next() - 0.5);
        (
            FacetStrain::new(peak * 0.01, peak * 0.01 * a, peak * 0.01 * b),
            0.0,
        )
    });
    run(c, group, "tension_mixed_softening", &p, &m);
    // Tension, mixed mode, cracked and then closing and reopening inside the softened envelope
    // (most cracked facets of a beam once the crack localizes): 200 steps out, 40 back, and
    // the benchmarked increment reopens.
    let mut u = batch(&p, 200, |r| {
        let (a, b) = (r.next() - 0.5, r.next() - 0.5);
        (
            FacetStrain::new(peak * 0.01, peak * 0.01 * a, peak * 0.01 * b),
            0.0,
        )
    });
    for i in 0..BATCH {
        let back = FacetStrain::new(-u.increments[i].n, -u.increments[i].m, -u.increments[i].l);
        for _ in 0..40 {
            u.states[i] = update(&p, &u.constants[i], &u.states[i], back, 0.0).state;
        }
    }
    run(c, group, "tension_mixed_reloading", &p, &u);
    // The two above mixed at random, facet by facet (in a cracking beam about half of the
    // softened facets in tension are on the boundary, docs/design/matrix-law.md decision 15):
    // the branch between them cannot be predicted.
    let mut h = batch(&p, 200, |r| {
        let (a, b) = (r.next() - 0.5, r.next() - 0.5);
        (
            FacetStrain::new(peak * 0.01, peak * 0.01 * a, peak * 0.01 * b),
            0.0,
        )
    });
    let mut coin = Xs(0x2545_F491_4F6C_DD1D);
    for i in 0..BATCH {
        if coin.next() < 0.5 {
            let back = FacetStrain::new(-h.increments[i].n, -h.increments[i].m, -h.increments[i].l);
            for _ in 0..40 {
                h.states[i] = update(&p, &h.constants[i], &h.states[i], back, 0.0).state;
            }
        }
    }
    run(c, group, "tension_mixed_half_reloading", &p, &h);
    // Compression beyond the pore-collapse stress with volumetric compaction and shear.
    let eps_c0 = p.sigma_c0 / p.e0;
    let k = batch(&p, 200, |r| {
        let s = r.next() - 0.5;
        (
            FacetStrain::new(-eps_c0 * 0.01, eps_c0 * 0.002 * s, 0.0),
            -eps_c0 * 0.008,
        )
    });
    run(c, group, "compression_hardening", &p, &k);
    // Shear sliding on the friction boundary under a small compression.
    let s = batch(&p, 300, |r| {
        let a = r.next() * std::f64::consts::TAU;
        (FacetStrain::new(-1e-7, 1e-5 * a.cos(), 1e-5 * a.sin()), 0.0)
    });
    run(c, group, "shear_friction", &p, &s);
}

criterion_group!(facet_update_wall, wall);
criterion_group! {
    name = facet_update_cpu;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = cpu
}
criterion_main!(facet_update_wall, facet_update_cpu);

use ldpmf_constitutive::matrix::*;
use std::hint::black_box;
const BATCH: usize = 1024;
fn params() -> MatrixParams { MatrixParams::from_ron_str(include_str!("../../../data/materials/single_tet.ron")).unwrap() }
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

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat").unwrap().split_whitespace().next().unwrap().parse().unwrap()
}
fn time(name: &str, p: &MatrixParams, b: &Batch) {
    let mut out = vec![FacetState::default(); BATCH];
    let reps = 20000;
    let t0 = cpu_ns(); let w0 = std::time::Instant::now();
    for _ in 0..reps {
        let p = black_box(p);
        for i in 0..BATCH {
            out[i] = update(p, &b.constants[i], black_box(&b.states[i]), black_box(b.increments[i]), black_box(b.eps_v[i])).state;
        }
        black_box(&out);
    }
    let cpu = (cpu_ns() - t0) as f64 / (reps * BATCH) as f64;
    let wall = w0.elapsed().as_nanos() as f64 / (reps * BATCH) as f64;
    println!("{name}: {cpu:.1} ns CPU, {wall:.1} ns wall per update");
}
#[test]
#[ignore]
fn timing() {
    let p = params();
    let peak = p.sigma_t / p.e0;
    let t = batch(&p, 200, |r| (FacetStrain::new(peak * (0.01 + 0.01 * r.next()), 0.0, 0.0), 0.0));
    time("tension_normal_softening", &p, &t);
    let m = batch(&p, 200, |r| { let (a, b) = (r.next() - 0.5, r.next() - 0.5); (FacetStrain::new(peak * 0.01, peak * 0.01 * a, peak * 0.01 * b), 0.0) });
    time("tension_mixed_softening", &p, &m);
    let eps_c0 = p.sigma_c0 / p.e0;
    let k = batch(&p, 200, |r| { let s = r.next() - 0.5; (FacetStrain::new(-eps_c0 * 0.01, eps_c0 * 0.002 * s, 0.0), -eps_c0 * 0.008) });
    time("compression_hardening", &p, &k);
    let s = batch(&p, 300, |r| { let a = r.next() * std::f64::consts::TAU; (FacetStrain::new(-1e-7, 1e-5 * a.cos(), 1e-5 * a.sin()), 0.0) });
    time("shear_friction", &p, &s);
    let e = batch(&p, 10, |r| (FacetStrain::new(peak * 0.01 * r.next(), peak * 0.01 * r.next(), 0.0), 0.0));
    time("tension_elastic_regime", &p, &e);
}

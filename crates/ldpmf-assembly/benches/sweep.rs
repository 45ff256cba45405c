//! Internal-force sweep timing on the cross-code UC mesh (151,644 facets) and TPB LDPM mesh
//! (158,964 facets), with 1 and 2 rayon threads. Needs `../shared/benchmarks/ldpm-crosscode`
//! (skipped when absent). Run: `cargo bench -p ldpmf-assembly --bench sweep`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::Model;
use ldpmf_assembly::nalgebra::Vector3;
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_geometry::tessellation::{TessellationOptions, tessellate};
use ldpmf_geometry::workbench::WorkbenchMesh;

fn model(dir: &Path) -> Option<Model> {
    let mesh = WorkbenchMesh::read_dir(dir).ok()?;
    let opts = TessellationOptions::from_diameters(&mesh.diameters).ok()?;
    let facets = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &opts).ok()?;
    let p = MatrixParams::from_ron_str(include_str!(
        "../../../data/materials/crosscode_specimens.ron"
    ))
    .ok()?;
    Model::new(&mesh.nodes, &mesh.tets, &facets, p).ok()
}

/// CPU time of the calling thread, ns (Linux `CLOCK_THREAD_CPUTIME_ID`).
#[cfg(target_os = "linux")]
fn thread_cpu_ns() -> u64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: valid pointer to a properly laid out timespec; clock id 3 = thread CPU time.
    unsafe { clock_gettime(3, &mut t) };
    (t.sec as u64) * 1_000_000_000 + t.nsec as u64
}

/// Wall-clock fallback off Linux.
#[cfg(not(target_os = "linux"))]
fn thread_cpu_ns() -> u64 {
    use std::time::{SystemTime, UNIX_EPOCH};
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn bench(c: &mut Criterion) {
    let root = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/benchmarks/ldpm-crosscode"
    ));
    for (name, dir) in [("uc", "uc-fixed/mesh"), ("tpb", "tpb/mesh")] {
        let Some(mut m) = model(&root.join(dir)) else {
            eprintln!(
                "sweep bench: {} not found, skipped",
                root.join(dir).display()
            );
            continue;
        };
        // A compressive field (strain ~ -1e-3 along z) with some shear: every facet works.
        let u: Vec<NodeDofs> = m
            .nodes
            .iter()
            .map(|p| {
                NodeDofs::new(
                    Vector3::new(1e-4 * p.y, 2e-4 * p.x, -1e-3 * p.z),
                    Vector3::zeros(),
                )
            })
            .collect();
        let mut f = vec![NodeLoad::ZERO; m.n_nodes()];
        println!("{name}: {} nodes, {} facets", m.n_nodes(), m.n_facets());
        // CPU time of one thread (the loaded shared machine makes wall time meaningless).
        let pool1 = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let cpu_ms = pool1.install(|| {
            m.trial_forces(&u, &mut f).expect("sweep");
            let t0 = thread_cpu_ns();
            for _ in 0..10 {
                m.trial_forces(&u, &mut f).expect("sweep");
            }
            (thread_cpu_ns() - t0) as f64 / 10.0 / 1e6
        });
        println!(
            "{name}: single-thread CPU time per sweep {cpu_ms:.2} ms ({:.1} ns per facet)",
            cpu_ms * 1e6 / m.n_facets() as f64
        );
        elastic_in_place_against_trial(&mut m);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            c.bench_function(
                &format!("sweep_{name}_{}_facets_{threads}_threads", m.n_facets()),
                |b| b.iter(|| pool.install(|| m.trial_forces(&u, &mut f).expect("sweep"))),
            );
        }
    }
}

/// An elastic field that changes from sweep to sweep (the explicit solver's case: almost every
/// facet on the law's elastic-line short cut): `internal_forces` (states updated in place)
/// against `trial_forces` (states written to the trial array), interleaved sweep by sweep on
/// two threads so that the machine's drifts hit both alike; min and median wall time of 40
/// sweeps each.
fn elastic_in_place_against_trial(m: &mut Model) {
    let field = |s: f64| -> Vec<NodeDofs> {
        m.nodes
            .iter()
            .map(|p| {
                NodeDofs::new(
                    s * Vector3::new(1e-7 * p.y, 2e-7 * p.x, -1e-6 * p.z),
                    Vector3::zeros(),
                )
            })
            .collect()
    };
    let (ua, ub) = (field(1.0), field(1.1));
    let mut f = vec![NodeLoad::ZERO; m.n_nodes()];
    let threads = 2;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let (mut in_place, mut trial) = (Vec::new(), Vec::new());
    pool.install(|| {
        for k in 0..41 {
            let u = if k % 2 == 0 { &ua } else { &ub };
            let t0 = std::time::Instant::now();
            m.internal_forces(u, &mut f).expect("sweep");
            let t1 = std::time::Instant::now();
            m.trial_forces(u, &mut f).expect("sweep");
            let t2 = std::time::Instant::now();
            if k > 0 {
                in_place.push((t1 - t0).as_secs_f64() * 1e3);
                trial.push((t2 - t1).as_secs_f64() * 1e3);
            }
        }
    });
    for v in [&mut in_place, &mut trial] {
        v.sort_by(f64::total_cmp);
    }
    println!(
        "elastic sweep, {threads} threads: in place min {:.2} / median {:.2} ms, into the trial states min {:.2} / median {:.2} ms",
        in_place[0], in_place[20], trial[0], trial[20]
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(5));
    targets = bench
}
criterion_main!(benches);

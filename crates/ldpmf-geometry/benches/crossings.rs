//! Fiber-facet crossings at the size of the EN 14651 beam (550 x 150 x 150 mm, notch 25 x 4 mm):
//! a jittered 12.5 mm grid split into 6 tetrahedra per cube and tessellated (about 36 000
//! tetrahedra, 430 000 facets, the order of a d0 = 10 mm particle lattice), SF-35 fibers
//! (L_f = 50 mm, d_f = 1 mm, V_f = 0.45 %: 1419 fibers).
//!
//! `cargo bench -p ldpmf-geometry --bench crossings` (criterion); with one thread:
//! `RAYON_NUM_THREADS=1 cargo bench -p ldpmf-geometry --bench crossings`.

use criterion::{Criterion, criterion_group, criterion_main};
use ldpmf_geometry::crossing::{FacetBvh, find_crossings};
use ldpmf_geometry::fiber::{FiberSpec, generate_fibers};
use ldpmf_geometry::mesostructure::{Mesostructure, MesostructureSpec};
use ldpmf_geometry::specimen::NotchedPrism;
use ldpmf_geometry::tessellation::{Facet, TessellationOptions, tessellate};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn beam_facets() -> Vec<Facet> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let h = 12.5;
    let (nx, ny, nz) = (45usize, 13usize, 13usize); // nodes per axis: 44 x 12 x 12 cubes
    let id = |i: usize, j: usize, k: usize| (i * ny + j) * nz + k;
    let mut nodes = Vec::with_capacity(nx * ny * nz);
    let mut diameters = Vec::with_capacity(nx * ny * nz);
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                let mut jit = || (rng.random::<f64>() - 0.5) * 2.0;
                nodes.push(Point3::new(
                    i as f64 * h + jit(),
                    j as f64 * h + jit(),
                    k as f64 * h + jit(),
                ));
                diameters.push(10.0 + rng.random::<f64>() * 2.0);
            }
        }
    }
    let mut tets = Vec::new();
    for i in 0..nx - 1 {
        for j in 0..ny - 1 {
            for k in 0..nz - 1 {
                let c = |b: usize| id(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
                for p in [[1, 3], [1, 5], [2, 3], [2, 6], [4, 5], [4, 6]] {
                    tets.push([c(0), c(p[0]), c(p[1]), c(7)]);
                }
            }
        }
    }
    tessellate(
        &nodes,
        &diameters,
        &tets,
        &TessellationOptions::new(10.0).unwrap(),
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let facets = beam_facets();
    let beam = NotchedPrism::en14651();
    let spec = FiberSpec::isotropic(50.0, 1.0, 0.0045);
    let fibers = generate_fibers(&spec, &beam, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
    let crossings = find_crossings(&facets, &fibers);
    eprintln!(
        "{} facets, {} fibers, {} crossings, {} rayon threads",
        facets.len(),
        fibers.len(),
        crossings.len(),
        rayon::current_num_threads()
    );
    let mut g = c.benchmark_group("en14651");
    g.sample_size(20);
    g.bench_function("generate_fibers_sf35", |b| {
        b.iter(|| generate_fibers(&spec, &beam, &mut ChaCha8Rng::seed_from_u64(2)).unwrap())
    });
    g.bench_function("bvh_build", |b| {
        b.iter(|| FacetBvh::new(black_box(&facets)))
    });
    let bvh = FacetBvh::new(&facets);
    g.bench_function("bvh_query_sf35", |b| {
        b.iter(|| bvh.find_crossings(black_box(&fibers)))
    });
    g.bench_function("find_crossings_total", |b| {
        b.iter(|| find_crossings(black_box(&facets), black_box(&fibers)))
    });
    g.finish();

    // The real EN 14651 meso-structure (paper mix, SF-35, seed 1), when the generator works.
    let spec: Result<MesostructureSpec, _> = ron::from_str(EN14651_SF35);
    match spec
        .map_err(|e| e.to_string())
        .and_then(|s| Mesostructure::generate(&s).map_err(|e| e.to_string()))
    {
        Ok(meso) => {
            eprintln!(
                "EN 14651 meso-structure: {} nodes, {} facets, {} fibers, {} crossings",
                meso.nodes.len(),
                meso.facets.len(),
                meso.fibers.len(),
                meso.crossings.len()
            );
            let mut best = f64::INFINITY;
            for _ in 0..10 {
                let t = std::time::Instant::now();
                black_box(find_crossings(&meso.facets, &meso.fibers));
                best = best.min(t.elapsed().as_secs_f64());
            }
            eprintln!(
                "find_crossings on the meso-structure: best of 10 = {:.1} ms",
                1e3 * best
            );
            let mut g = c.benchmark_group("en14651_mesostructure");
            g.sample_size(20);
            g.bench_function("find_crossings", |b| {
                b.iter(|| find_crossings(black_box(&meso.facets), black_box(&meso.fibers)))
            });
            g.finish();
        }
        Err(e) => eprintln!("EN 14651 meso-structure not generated ({e}); skipped"),
    }
}

/// `data/scenarios/en14651_sf35.ron` without its description.
const EN14651_SF35: &str = "#![enable(implicit_some, unwrap_variant_newtypes)]
(
    specimen: NotchedPrism(length_mm: 550.0, width_mm: 150.0, height_mm: 150.0,
        notch_width_mm: 4.0, notch_depth_mm: 25.0),
    mix: (cement_kg_m3: 357.0, water_cement_ratio: 0.49, air_fraction: 0.03,
        aggregate_cement_ratio: 5.02, density_kg_m3: 2400.0,
        grading: Fuller(min_diameter_mm: 10.0, max_diameter_mm: 22.0, exponent: 0.5)),
    fibers: (length_mm: 50.0, diameter_mm: 1.0, volume_fraction: 0.0045,
        distribution: Isotropic, inside: Reject),
    seed: 1,
)";

criterion_group!(benches, bench);
criterion_main!(benches);

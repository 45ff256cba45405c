//! Timing of the tessellation on a benchmark specimen mesh (ignored by default; needs the
//! cross-code benchmark at `../shared/benchmarks/ldpm-crosscode` beside the checkout or `$LDPMF_CROSSCODE_DIR`).
//! Run: `cargo test --release -p ldpmf-geometry --test tessellation_timing -- --ignored --nocapture`.

mod tessellation_common;
use tessellation_common as common;

use std::path::PathBuf;
use std::time::Instant;

use ldpmf_geometry::tessellation::{TessellationOptions, tessellate};
use ldpmf_geometry::workbench::WorkbenchMesh;

#[test]
#[ignore = "needs the benchmark meshes; timing only"]
fn tessellation_timing_tpb_mesh() {
    let root = std::env::var_os("LDPMF_CROSSCODE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../../shared/benchmarks/ldpm-crosscode")
        });
    let mesh = WorkbenchMesh::read_dir(&root.join("tpb/mesh")).unwrap();
    let options = TessellationOptions::from_diameters(&mesh.diameters).unwrap();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = Instant::now();
            let facets = pool
                .install(|| tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &options))
                .unwrap();
            best = best.min(start.elapsed().as_secs_f64());
            assert_eq!(facets.len(), 12 * mesh.tets.len());
        }
        println!(
            "{threads} thread(s): {} tets in {:.4} s = {:.3} us/tet",
            mesh.tets.len(),
            best,
            best / mesh.tets.len() as f64 * 1e6
        );
    }
}

#[test]
#[ignore = "timing only"]
fn tessellation_timing_memory_touch() {
    for mb in [35usize, 270] {
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let start = Instant::now();
            let mut v: Vec<u8> = Vec::with_capacity(mb << 20);
            v.resize(mb << 20, 1);
            std::hint::black_box(&v);
            best = best.min(start.elapsed().as_secs_f64());
        }
        println!("fill {mb} MB fresh: {best:.4} s");
    }
}

/// A synthetic mesh of the size of the EN 14651 beam (~100k tets): a jittered 30 x 30 x 19
/// box of 10 mm cubes, 6 tets each.
#[test]
#[ignore = "timing only"]
fn tessellation_timing_100k_tets() {
    let mesh = common::box_mesh([30, 30, 19], 10.0, 0.15, (6.0, 8.0), 11);
    let options = TessellationOptions::from_diameters(&mesh.diameters).unwrap();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = Instant::now();
            let facets = pool
                .install(|| tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &options))
                .unwrap();
            best = best.min(start.elapsed().as_secs_f64());
            assert_eq!(facets.len(), 12 * mesh.tets.len());
        }
        println!(
            "{threads} thread(s): {} tets in {:.4} s = {:.3} us/tet",
            mesh.tets.len(),
            best,
            best / mesh.tets.len() as f64 * 1e6
        );
    }
}

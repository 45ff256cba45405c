//! Shared test helpers: a jittered structured tetrahedral mesh of a box.

#![allow(dead_code)]

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A box [0, nx h] x [0, ny h] x [0, nz h] (mm) split into cubes of edge `h`, each cube into
/// the 6 Kuhn tetrahedra along its main diagonal (a conforming mesh). Interior nodes are moved
/// by up to `jitter * h` per axis; boundary nodes stay on the box. Interior nodes get particle
/// diameters uniform in [d_min, d_max], boundary nodes diameter 0 (surface nodes).
pub struct BoxMesh {
    pub nodes: Vec<Point3<f64>>,
    pub diameters: Vec<f64>,
    pub tets: Vec<[usize; 4]>,
    pub size: [f64; 3],
}

pub fn box_mesh(n: [usize; 3], h: f64, jitter: f64, d: (f64, f64), seed: u64) -> BoxMesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let id = |i: usize, j: usize, k: usize| (k * (n[1] + 1) + j) * (n[0] + 1) + i;
    let mut nodes = Vec::new();
    let mut diameters = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                let interior = i > 0 && i < n[0] && j > 0 && j < n[1] && k > 0 && k < n[2];
                let mut p = Point3::new(i as f64 * h, j as f64 * h, k as f64 * h);
                if interior {
                    for c in 0..3 {
                        p[c] += rng.random_range(-jitter..=jitter) * h;
                    }
                    diameters.push(rng.random_range(d.0..=d.1));
                } else {
                    diameters.push(0.0);
                }
                nodes.push(p);
            }
        }
    }
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                for p in PERMS {
                    let mut c = [i, j, k];
                    let mut t = [id(c[0], c[1], c[2]); 4];
                    for (s, axis) in p.iter().enumerate() {
                        c[*axis] += 1;
                        t[s + 1] = id(c[0], c[1], c[2]);
                    }
                    tets.push(t);
                }
            }
        }
    }
    BoxMesh {
        nodes,
        diameters,
        tets,
        size: [n[0] as f64 * h, n[1] as f64 * h, n[2] as f64 * h],
    }
}

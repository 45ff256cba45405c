//! The hanging-node ties of the cross-code TPB deck (OAS `MechHangingNode`): every one of the
//! 472 LDPM nodes lies in the FE element the deck names (element index − 13247 LDPM tets), and
//! the grid search finds an element that interpolates the same.
//!
//! `tpb_oas_hanging_nodes_in_named_elements` uses the trimmed copy in `tests/fe_data/` (runs
//! everywhere). `tpb_oas_full_fe_block` reads the whole FE block from the benchmark suite
//! (`$LDPMF_CROSSCODE_DIR`, default `../shared/benchmarks/ldpm-crosscode` beside the checkout) and is ignored by
//! default: `cargo test -p ldpmf-assembly --release --test fe_tpb_deck -- --ignored --nocapture`.

use ldpmf_assembly::fe::{ElasticMaterial, FeElement, FeMesh, TieOptions, TieSet};
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

/// Number of LDPM tetrahedra in the TPB deck (`mechElems.inp`): the OAS element index of the
/// FE tets starts after them.
const OAS_ELEMENT_OFFSET: usize = 13_247;
/// First OAS node index of `nodesQuads.inp` (after 2848 particles, 36 × 13247 aux nodes and
/// 3 governing nodes).
const OAS_FE_NODE_BASE: usize = 479_743;

fn mm(v: &[&str]) -> Point3<f64> {
    let p: Vec<f64> = v
        .iter()
        .map(|s| s.parse::<f64>().unwrap() * 1000.0)
        .collect();
    Point3::new(p[0], p[1], p[2])
}

struct Fixture {
    mesh: FeMesh,
    /// (LDPM node, position mm, local element).
    slaves: Vec<(usize, Point3<f64>, usize)>,
}

/// The trimmed fixture: a mini FE block of the named elements only.
fn fixture() -> Fixture {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fe_data/tpb_hanging_nodes.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut node_index: HashMap<usize, usize> = HashMap::new();
    let mut nodes = Vec::new();
    let mut elements = Vec::new();
    let mut element_index: HashMap<usize, usize> = HashMap::new();
    let mut slaves = Vec::new();
    let mut pending: Option<(usize, Point3<f64>, usize)> = None;
    let mut current: Vec<usize> = Vec::new();
    let mut material = 0;
    let mut seen = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f[0] {
            "H" => {
                pending = Some((
                    f[1].parse().unwrap(),
                    mm(&f[2..5]),
                    f[5].parse::<usize>().unwrap(),
                ));
            }
            "E" => {
                current = f[1..5].iter().map(|s| s.parse().unwrap()).collect();
                material = f[5].parse::<usize>().unwrap() - 1;
                seen = 0;
            }
            "N" => {
                let id: usize = f[1].parse().unwrap();
                if let std::collections::hash_map::Entry::Vacant(e) = node_index.entry(id) {
                    e.insert(nodes.len());
                    nodes.push(mm(&f[2..5]));
                }
                seen += 1;
                if seen == 4 {
                    let (slave, x, oas_element) = pending.take().unwrap();
                    let local = *element_index.entry(oas_element).or_insert_with(|| {
                        elements.push(FeElement {
                            nodes: [0, 1, 2, 3].map(|a| node_index[&current[a]]),
                            material,
                        });
                        elements.len() - 1
                    });
                    slaves.push((slave, x, local));
                    current.clear();
                }
            }
            other => panic!("unknown record {other}"),
        }
    }
    let mesh = FeMesh::new(
        nodes,
        elements,
        vec![
            ElasticMaterial::TPB_BEAM_CONCRETE,
            ElasticMaterial::TPB_PLATEN_STEEL,
        ],
    )
    .unwrap();
    Fixture { mesh, slaves }
}

fn linear(p: &Point3<f64>) -> Vector3<f64> {
    Vector3::new(
        1e-3 * p.x - 2e-4 * p.z,
        3e-4 * p.y + 1e-4 * p.x,
        -5e-4 * p.z + 2e-4 * p.y,
    )
}

#[test]
fn tpb_oas_hanging_nodes_in_named_elements() {
    let fx = fixture();
    assert_eq!(fx.slaves.len(), 472);
    let ties = TieSet::from_elements(&fx.mesh, &fx.slaves, &TieOptions::default()).unwrap();
    let mut worst_outside: f64 = 0.0;
    let mut faces = [0usize; 2];
    for ((_, x, e), t) in fx.slaves.iter().zip(ties.ties()) {
        let tet = &fx.mesh.tets()[*e];
        worst_outside = worst_outside.max(tet.distance_outside(&t.weights));
        assert!(
            x.x.abs() < 1e-9 || (x.x - 100.0).abs() < 1e-9,
            "node off the interfaces: {x}"
        );
        faces[usize::from(x.x > 50.0)] += 1;
    }
    println!(
        "472 OAS hanging nodes: {} on x = 0, {} on x = 100 mm; worst distance outside the named \
         element {worst_outside:e} mm",
        faces[0], faces[1]
    );
    assert!(worst_outside < 1e-9);
    // nodes.inp has 237 particles with x = 0 and 235 with x = 0.1 m: every one is tied.
    assert_eq!(faces, [237, 235]);
    // The grid search over the same elements finds elements that interpolate a linear field
    // exactly, like the deck's.
    let pts: Vec<(usize, Point3<f64>)> = fx.slaves.iter().map(|(n, x, _)| (*n, *x)).collect();
    let found = TieSet::locate(&fx.mesh, &pts, &TieOptions::default()).unwrap();
    let u: Vec<Vector3<f64>> = fx.mesh.nodes().iter().map(linear).collect();
    let same = found
        .ties()
        .iter()
        .zip(ties.ties())
        .filter(|(a, b)| a.element == b.element)
        .count();
    for ((_, x), t) in pts.iter().zip(found.ties()) {
        assert!((t.translation(&u) - linear(x)).norm() < 1e-14);
    }
    println!(
        "grid search picks the deck's element for {same} of 472 (others: a neighbour sharing the face)"
    );
}

/// CPU time (s) of the calling thread from /proc/thread-self/stat (utime + stime, clock ticks
/// of 10 ms): immune to the other jobs sharing the cores, unlike the wall clock.
fn thread_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn crosscode_dir() -> PathBuf {
    std::env::var_os("LDPMF_CROSSCODE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../../shared/benchmarks/ldpm-crosscode")
        })
}

#[test]
#[ignore = "reads the full TPB FE block from the benchmark suite (outside the repository)"]
fn tpb_oas_full_fe_block() {
    let dir = crosscode_dir().join("tpb/oas_input");
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let t0 = Instant::now();
    let nodes: Vec<Point3<f64>> = read("nodesQuads.inp")
        .lines()
        .map(|l| mm(&l.split_whitespace().skip(1).take(3).collect::<Vec<_>>()))
        .collect();
    let elements: Vec<FeElement> = read("mechElemsQuads.inp")
        .lines()
        .map(|l| {
            let f: Vec<usize> = l
                .split_whitespace()
                .skip(1)
                .map(|s| s.parse().unwrap())
                .collect();
            FeElement {
                nodes: [0, 1, 2, 3].map(|a| f[a] - OAS_FE_NODE_BASE),
                material: f[4] - 1,
            }
        })
        .collect();
    let particles: Vec<Point3<f64>> = read("nodes.inp")
        .lines()
        .map(|l| mm(&l.split_whitespace().skip(1).take(3).collect::<Vec<_>>()))
        .collect();
    let hanging: Vec<(usize, usize)> = read("hangingNodes.inp")
        .lines()
        .map(|l| {
            let f: Vec<usize> = l
                .split_whitespace()
                .skip(1)
                .map(|s| s.parse().unwrap())
                .collect();
            (f[0], f[1])
        })
        .collect();
    let mesh = FeMesh::new(
        nodes,
        elements,
        vec![
            ElasticMaterial::TPB_BEAM_CONCRETE,
            ElasticMaterial::TPB_PLATEN_STEEL,
        ],
    )
    .unwrap();
    let t_build = t0.elapsed();
    let beam = mesh
        .tets()
        .iter()
        .zip(mesh.elements())
        .filter(|(_, e)| e.material == 0)
        .map(|(t, _)| t.volume)
        .sum::<f64>();
    let platens = mesh.volume() - beam;
    println!(
        "TPB FE block: {} nodes, {} tets; beam volume {beam:.1} mm^3 (expect 1051 x 100 x 200 = \
         21020000), platens {platens:.1} mm^3 (expect 3 x 25 x 100 x 10 = 75000); mass {:.6e} t; \
         built in {:.1} ms",
        mesh.n_nodes(),
        mesh.elements().len(),
        mesh.mass(),
        t_build.as_secs_f64() * 1e3
    );
    let with_elems: Vec<(usize, Point3<f64>, usize)> = hanging
        .iter()
        .map(|&(n, e)| (n, particles[n], e - OAS_ELEMENT_OFFSET))
        .collect();
    let deck = TieSet::from_elements(&mesh, &with_elems, &TieOptions::default()).unwrap();
    let pts: Vec<(usize, Point3<f64>)> = hanging.iter().map(|&(n, _)| (n, particles[n])).collect();
    let t1 = Instant::now();
    let found = TieSet::locate(&mesh, &pts, &TieOptions::default()).unwrap();
    let t_locate = t1.elapsed();
    let same = found
        .ties()
        .iter()
        .zip(deck.ties())
        .filter(|(a, b)| a.element == b.element)
        .count();
    let u: Vec<Vector3<f64>> = mesh.nodes().iter().map(linear).collect();
    let worst = found
        .ties()
        .iter()
        .zip(deck.ties())
        .map(|(a, b)| (a.translation(&u) - b.translation(&u)).norm())
        .fold(0.0, f64::max);
    let dt = mesh.stable_time_step();
    let dt_by_material: Vec<f64> = (0..2)
        .map(|m| {
            mesh.tets()
                .iter()
                .zip(mesh.elements())
                .filter(|(_, e)| e.material == m)
                .map(|(t, e)| 2.0 / t.max_angular_frequency(&mesh.materials()[e.material]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let time_forces = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut f = vec![Vector3::zeros(); mesh.n_nodes()];
            let mut ws = mesh.workspace();
            mesh.internal_forces(&u, &mut f, &mut ws).unwrap();
            let reps = 500;
            let t = Instant::now();
            let c = thread_cpu_seconds();
            for _ in 0..reps {
                mesh.internal_forces(&u, &mut f, &mut ws).unwrap();
            }
            let cpu = (thread_cpu_seconds() - c) / reps as f64;
            (t.elapsed().as_secs_f64() / reps as f64, cpu, f)
        })
    };
    let (t_1, cpu_1, f_1) = time_forces(1);
    let (t_2, _, f_2) = time_forces(2);
    let same_bits = f_1
        .iter()
        .zip(&f_2)
        .all(|(a, b)| (0..3).all(|k| a[k].to_bits() == b[k].to_bits()));
    println!(
        "ties: grid search {:.2} ms for 472 nodes, same element as the deck for {same}, max \
         interpolation difference {worst:e} mm; stable step (lumped, element bound) {dt:e} s \
         (beam tets {:e} s, steel platens {:e} s); internal forces wall {:.3} ms (1 thread; \
         thread CPU time {:.3} ms), {:.3} ms (2 threads), same bits: {same_bits}",
        t_locate.as_secs_f64() * 1e3,
        dt_by_material[0],
        dt_by_material[1],
        t_1 * 1e3,
        cpu_1 * 1e3,
        t_2 * 1e3,
    );
    assert!(same_bits);
    assert!(worst < 1e-12);
    assert!((beam - 21_020_000.0).abs() < 1.0 && (platens - 75_000.0).abs() < 1e-3);
}

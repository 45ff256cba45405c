//! Verification of the matrix law against the Abaqus VUEL facet histories of the LDPM
//! cross-code single-tetrahedron suite (Lale et al., arXiv:2603.13190; data
//! Concrete-Chrono-Development/concrete-calibration, BSD-3).
//!
//! The VUEL's own facet strain histories (eN, eM, eL per facet) are fed as increments into
//! `update` with the tetrahedron's volumetric strain; the stresses must reproduce the VUEL's
//! sN, sM, sL. `single_tet_vuel_regular_case1_strain_replay` runs on the trimmed copy in
//! `data/single-tet-strain/` (always available); `single_tet_vuel_strain_replay_all_cases` reads
//! the full suite from `../shared/benchmarks/ldpm-crosscode` and is ignored by default.

use std::path::{Path, PathBuf};

use ldpmf_constitutive::matrix::{FacetConstants, FacetState, FacetStrain, MatrixParams, update};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn single_tet_params() -> MatrixParams {
    MatrixParams::from_ron_file(&repo_root().join("data/materials/single_tet.ron"))
        .expect("data/materials/single_tet.ron is valid")
}

/// A parsed CSV: header names and rows of numbers.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn parse(text: &str) -> Table {
        let mut lines = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Table { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// Error measures of one replay: relative RMS over all facets and components
/// (||s - s_ref||_2 / ||s_ref||_2) and the largest absolute deviation, MPa.
#[derive(Debug)]
struct ReplayError {
    rel_rms: f64,
    max_abs: f64,
}

/// Feeds the VUEL strain history of `facets` (one facet per entry of `lengths`, 1-based
/// numbers `ids`) into `update`; `eps_v[k]` is the tet's volumetric strain at row k.
fn replay(
    params: &MatrixParams,
    table: &Table,
    ids: &[usize],
    lengths: &[f64],
    eps_v: &[f64],
) -> ReplayError {
    let mut sq_err = 0.0;
    let mut sq_ref = 0.0;
    let mut max_abs: f64 = 0.0;
    for (&f, &len) in ids.iter().zip(lengths) {
        let c = FacetConstants::new(params, len);
        let cols: Vec<usize> = ["sN", "sM", "sL", "eN", "eM", "eL"]
            .iter()
            .map(|n| table.col(&format!("{n}_{f}")))
            .collect();
        let mut state = FacetState::default();
        for (k, row) in table.rows.iter().enumerate() {
            let target = FacetStrain::new(row[cols[3]], row[cols[4]], row[cols[5]]);
            let d = FacetStrain::new(
                target.n - state.strain.n,
                target.m - state.strain.m,
                target.l - state.strain.l,
            );
            state = update(params, &c, &state, d, eps_v[k]).state;
            for (mine, reference) in [
                (state.stress.n, row[cols[0]]),
                (state.stress.m, row[cols[1]]),
                (state.stress.l, row[cols[2]]),
            ] {
                sq_err += (mine - reference).powi(2);
                sq_ref += reference * reference;
                if (mine - reference).abs() > max_abs {
                    max_abs = (mine - reference).abs();
                    if std::env::var_os("LDPMF_REPLAY_DEBUG").is_some() {
                        println!(
                            "  new max: facet {f} row {k} mine {mine} ref {reference} strain {:?}",
                            state.strain
                        );
                    }
                }
            }
        }
    }
    ReplayError {
        rel_rms: (sq_err / sq_ref).sqrt(),
        max_abs,
    }
}

#[test]
fn single_tet_vuel_regular_case1_strain_replay() {
    let params = single_tet_params();
    let dir = repo_root().join("data/single-tet-strain");
    let text = std::fs::read_to_string(dir.join("regular_case1_abaqus_facets.csv")).unwrap();
    let table = Table::parse(&text);
    let ev = table.col("eps_v");
    let eps_v: Vec<f64> = table.rows.iter().map(|r| r[ev]).collect();
    // Facets touching node 2 (the driven node) kept in the trimmed copy: 1 (nodes 1-2),
    // 7 (2-3), 9 and 10 (2-4); every edge of the regular tet is 1 mm long.
    let ids = [1, 7, 9, 10];
    let err = replay(&params, &table, &ids, &[1.0; 4], &eps_v);
    println!(
        "regular case 1: relative RMS {:.4} %, max |error| {:.4} MPa",
        100.0 * err.rel_rms,
        err.max_abs
    );
    // Measured: 0.0008 % and 0.075 MPa (the largest deviation sits at the load reversal
    // t = 0.2 s, whose peak row the decimated data lack).
    assert!(
        err.rel_rms < 1e-4,
        "relative RMS {} exceeds 0.01 %",
        err.rel_rms
    );
    assert!(
        err.max_abs < 0.1,
        "max |error| {} MPa exceeds 0.1 MPa",
        err.max_abs
    );
}

// ---- full suite (needs ../shared) ----------------------------------------------------------

fn read_nodes(path: &Path) -> Vec<[f64; 3]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("//") && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn volume(x: &[[f64; 3]]) -> f64 {
    let a = [x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]];
    let b = [x[2][0] - x[0][0], x[2][1] - x[0][1], x[2][2] - x[0][2]];
    let c = [x[3][0] - x[0][0], x[3][1] - x[0][1], x[3][2] - x[0][2]];
    (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0]))
        .abs()
        / 6.0
}

/// Piecewise-linear amplitude `name` at time t.
fn amplitude(table: &[(String, f64, f64)], name: &str, t: f64) -> f64 {
    let pts: Vec<(f64, f64)> = table
        .iter()
        .filter(|(n, _, _)| n == name)
        .map(|(_, a, b)| (*a, *b))
        .collect();
    if t <= pts[0].0 {
        return pts[0].1;
    }
    for w in pts.windows(2) {
        if t <= w[1].0 {
            return w[0].1 + (w[1].1 - w[0].1) * (t - w[0].0) / (w[1].0 - w[0].0);
        }
    }
    pts.last().unwrap().1
}

/// Volumetric strain history (V - V0)/(3 V0) of the tet from its prescribed nodal translations.
fn eps_v_history(case_dir: &Path, prefix: &str, times: &[f64]) -> (Vec<f64>, Vec<[f64; 3]>) {
    let nodes = read_nodes(&case_dir.join(format!("{prefix}-data-nodes.dat")));
    let amp: Vec<(String, f64, f64)> = std::fs::read_to_string(case_dir.join("amplitude.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].to_string(),
                v[1].parse().unwrap(),
                v[2].parse().unwrap(),
            )
        })
        .collect();
    let bcs: Vec<(usize, usize, f64, String)> = std::fs::read_to_string(case_dir.join("bcs.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .filter_map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[2] == "prescribed").then(|| {
                (
                    v[0].parse().unwrap(),
                    v[1].parse().unwrap(),
                    v[3].parse().unwrap(),
                    v[4].to_string(),
                )
            })
        })
        .collect();
    let v0 = volume(&nodes);
    let eps_v = times
        .iter()
        .map(|&t| {
            let mut x = nodes.clone();
            for (node, dof, value, name) in &bcs {
                if *dof <= 3 {
                    x[node - 1][dof - 1] += value * amplitude(&amp, name, t);
                }
            }
            (volume(&x) - v0) / (3.0 * v0)
        })
        .collect();
    (eps_v, nodes)
}

#[test]
#[ignore = "reads the full single-tet suite from ../shared/benchmarks/ldpm-crosscode"]
fn single_tet_vuel_strain_replay_all_cases() {
    let params = single_tet_params();
    let suite = repo_root().join("../shared/benchmarks/ldpm-crosscode/single-tet");
    // Facet f (1-based) joins these 1-based nodes: the facet-to-edge table of formulation.md
    // §1.5 (zero-based there: I = [0,0,0,0,0,0,1,1,1,1,2,2], J = [1,1,2,2,3,3,2,2,3,3,3,3]),
    // which the benchmark README states for its facet order too. It is repeated here because
    // ldpmf-constitutive must not depend on ldpmf-geometry; it must stay equal (plus one) to
    // `ldpmf_geometry::tessellation::FACET_NODE_I` / `FACET_NODE_J`.
    let pairs = [
        (1, 2),
        (1, 2),
        (1, 3),
        (1, 3),
        (1, 4),
        (1, 4),
        (2, 3),
        (2, 3),
        (2, 4),
        (2, 4),
        (3, 4),
        (3, 4),
    ];
    let mut worst: f64 = 0.0;
    for (geo, prefix, cases) in [
        ("regular", "LDPM_debugRegTet", &[1, 3, 5, 6, 7][..]),
        ("irregular", "LDPM_debugIrregTet", &[1, 3][..]),
    ] {
        for &case in cases {
            let dir = suite.join(geo).join(format!("case{case}"));
            let table =
                Table::parse(&std::fs::read_to_string(dir.join("abaqus_facets.csv")).unwrap());
            let tc = table.col("time");
            let times: Vec<f64> = table.rows.iter().map(|r| r[tc]).collect();
            let (eps_v, nodes) = eps_v_history(&dir, prefix, &times);
            let lengths: Vec<f64> = pairs
                .iter()
                .map(|&(i, j)| {
                    let (a, b): ([f64; 3], [f64; 3]) = (nodes[i - 1], nodes[j - 1]);
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                })
                .collect();
            let ids: Vec<usize> = (1..=12).collect();
            let err = replay(&params, &table, &ids, &lengths, &eps_v);
            println!(
                "{geo} case {case}: relative RMS {:.4} %, max |error| {:.4} MPa",
                100.0 * err.rel_rms,
                err.max_abs
            );
            worst = worst.max(err.rel_rms);
        }
    }
    println!("worst relative RMS {:.4} %", 100.0 * worst);
    // formulation.md §3 reports 0.9 % for a plain implementation; measured here 0.43 %
    // (regular case 5), see docs/design/matrix-law.md.
    assert!(worst < 0.005, "worst relative RMS {worst} exceeds 0.5 %");
}

//! A small hybrid bar: an elastic LDPM block (12-facet tessellation of a few tetrahedra,
//! elastic facet stiffness of formulation.md §2) tied by hanging nodes to FE blocks at both
//! ends, stretched along its axis. The reaction must match the serial-spring estimate
//! 1/k = 1/k_FE,left + 1/k_LDPM + 1/k_FE,right (k_FE = E A / L exactly for linear tets in
//! uniaxial stress; k_LDPM from the LDPM block alone with uniform end displacements and free
//! lateral motion). The estimate is not a bound: in the hybrid the FE interface faces can warp
//! under the uneven particle forces (softer than the uniform end displacement that defines
//! k_LDPM), and they hold the interface nodes laterally to the FE Poisson contraction (stiffer,
//! since the LDPM block's ν is not exactly the FE ν = 0.176 of paper Eq. 2). Both effects are
//! interface effects of a few per cent of the short LDPM block's compliance.

mod fe_common;

use fe_common::{dense, solve_prescribed};
use ldpmf_assembly::fe::{ElasticMaterial, RotationTie, TieOptions, TieSet, structured_box};
use ldpmf_assembly::kinematics::{BMatrix, FacetFrame, FacetGeometry};
use ldpmf_geometry::tessellation::{TessellationOptions, tessellate};
use nalgebra::{DMatrix, DVector, Point3, Vector3};

/// LDPM elastic parameters of the paper: E0 = 51 GPa, α = 0.25 (E = 33.0 GPa, ν = 0.176 by
/// Eq. 1–2, formulation.md §2).
const E0: f64 = 51_000.0;
const ALPHA: f64 = 0.25;
const L_LDPM: f64 = 40.0;
const B: f64 = 20.0;
const H: f64 = 20.0;
const L_FE: f64 = 20.0;

fn fe_material() -> ElasticMaterial {
    let e = E0 * (2.0 + 3.0 * ALPHA) / (4.0 + ALPHA);
    let nu = (1.0 - ALPHA) / (4.0 + ALPHA);
    ElasticMaterial::new(e, nu, 2.4e-9).unwrap()
}

/// The LDPM block: nodes on a 10 mm grid over [0, 40] × [0, 20] × [0, 20] (interior nodes
/// moved off the grid), Kuhn tetrahedra, 12-facet tessellation; returns nodes and the dense
/// 6N × 6N elastic stiffness.
fn ldpm_block() -> (Vec<Point3<f64>>, DMatrix<f64>) {
    let grid = structured_box(
        Point3::origin(),
        Point3::new(L_LDPM, B, H),
        [4, 2, 2],
        fe_material(),
    )
    .unwrap();
    let mut nodes = grid.nodes().to_vec();
    let mut diameters = vec![0.0; nodes.len()];
    for (i, p) in nodes.iter_mut().enumerate() {
        let interior = p.x > 1e-9
            && p.x < L_LDPM - 1e-9
            && p.y > 1e-9
            && p.y < B - 1e-9
            && p.z > 1e-9
            && p.z < H - 1e-9;
        if interior {
            let s = i as f64;
            *p += Vector3::new(0.8 * s.sin(), 0.9 * (1.3 * s).cos(), 0.7 * (0.4 * s).sin());
            diameters[i] = 8.0;
        }
    }
    let tets: Vec<[usize; 4]> = grid.elements().iter().map(|e| e.nodes).collect();
    let facets = tessellate(
        &nodes,
        &diameters,
        &tets,
        &TessellationOptions::new(4.0).unwrap(),
    )
    .unwrap();
    let n = 6 * nodes.len();
    let mut k = DMatrix::zeros(n, n);
    for f in &facets {
        let g = FacetGeometry {
            x_i: nodes[f.i],
            x_j: nodes[f.j],
            centroid: f.centroid,
            frame: FacetFrame {
                n: f.n,
                m: f.m,
                l: f.l,
            },
            length: f.length,
            area: f.projected_area,
        };
        let kf = BMatrix::new(&g).elastic_stiffness(f.projected_area * f.length, E0, ALPHA * E0);
        let dofs: Vec<usize> = (0..6)
            .map(|d| 6 * f.i + d)
            .chain((0..6).map(|d| 6 * f.j + d))
            .collect();
        for (a, &da) in dofs.iter().enumerate() {
            for (b, &db) in dofs.iter().enumerate() {
                k[(da, db)] += kf[(a, b)];
            }
        }
    }
    (nodes, k)
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Supports on the face x = x0 of a node set with `dofs_per_node` DOFs: u_x = value on all
/// nodes; u_y = u_z = 0 at (x0, 0, 0); u_z = 0 at (x0, B, 0).
fn face_supports(
    nodes: &[Point3<f64>],
    dof: impl Fn(usize, usize) -> Option<usize>,
    x0: f64,
    value: f64,
    hold_rigid: bool,
) -> Vec<(usize, f64)> {
    let mut fixed = Vec::new();
    for (i, p) in nodes.iter().enumerate() {
        if !near(p.x, x0) {
            continue;
        }
        if let Some(d) = dof(i, 0) {
            fixed.push((d, value));
        }
        if hold_rigid && near(p.y, 0.0) && near(p.z, 0.0) {
            fixed.extend(dof(i, 1).map(|d| (d, 0.0)));
            fixed.extend(dof(i, 2).map(|d| (d, 0.0)));
        }
        if hold_rigid && near(p.y, B) && near(p.z, 0.0) {
            fixed.extend(dof(i, 2).map(|d| (d, 0.0)));
        }
    }
    fixed
}

fn reaction_x(
    r: &DVector<f64>,
    nodes: &[Point3<f64>],
    dof: impl Fn(usize) -> usize,
    x0: f64,
) -> f64 {
    nodes
        .iter()
        .enumerate()
        .filter(|(_, p)| near(p.x, x0))
        .map(|(i, _)| r[dof(i)])
        .sum()
}

/// Result of one hybrid run: stiffnesses (N/mm) and the two reactions (N).
struct Hybrid {
    k_ldpm: f64,
    k_fe: f64,
    k_serial: f64,
    k_hybrid: f64,
    p_left: f64,
    p_right: f64,
    u_interface_left: f64,
    e_fe: f64,
}

fn hybrid_bar(rotation: RotationTie) -> Hybrid {
    let delta = 0.01; // mm, total stretch of the FE–LDPM–FE bar
    let (ldpm_nodes, k_ldpm) = ldpm_block();
    let nl = ldpm_nodes.len();

    // LDPM block alone: k_LDPM.
    let fixed = [
        face_supports(&ldpm_nodes, |i, c| Some(6 * i + c), 0.0, 0.0, true),
        face_supports(&ldpm_nodes, |i, c| Some(6 * i + c), L_LDPM, delta, false),
    ]
    .concat();
    let (_, r) = solve_prescribed(&k_ldpm, &DVector::zeros(6 * nl), &fixed);
    let p_ldpm = reaction_x(&r, &ldpm_nodes, |i| 6 * i, L_LDPM);
    let k_l = p_ldpm / delta;
    let e_eff = k_l * L_LDPM / (B * H);

    // FE blocks; their interface nodes do not coincide with the LDPM ones (6.67 mm grid).
    let mat = fe_material();
    let left = structured_box(
        Point3::new(-L_FE, 0.0, 0.0),
        Point3::new(0.0, B, H),
        [2, 3, 3],
        mat,
    )
    .unwrap();
    let right = structured_box(
        Point3::new(L_LDPM, 0.0, 0.0),
        Point3::new(L_LDPM + L_FE, B, H),
        [2, 3, 3],
        mat,
    )
    .unwrap();
    let k_fe = mat.young_mpa * B * H / L_FE;
    let k_serial = 1.0 / (2.0 / k_fe + 1.0 / k_l);

    // Ties: LDPM nodes on x = 0 into the left block, on x = L into the right one; rotations
    // free (the OAS choice).
    let on = |x0: f64| -> Vec<(usize, Point3<f64>)> {
        ldpm_nodes
            .iter()
            .enumerate()
            .filter(|(_, p)| near(p.x, x0))
            .map(|(i, p)| (i, *p))
            .collect()
    };
    let opts = TieOptions {
        rotation,
        ..TieOptions::default()
    };
    let tie_l = TieSet::locate(&left, &on(0.0), &opts).unwrap();
    let tie_r = TieSet::locate(&right, &on(L_LDPM), &opts).unwrap();
    let per_tie = tie_l.slave_dofs_per_tie();
    assert_eq!((tie_l.len(), tie_r.len()), (9, 9));

    // Full DOFs: [LDPM 6 nl | left 3 n | right 3 n]; reduced: LDPM DOFs without the slaved
    // ones (translations; also rotations with HalfCurl), then all FE DOFs. q_full = P q_red,
    // with the rows of T for the slaved DOFs: K_red = Pᵀ K P (forces back through Tᵀ).
    let off_l = 6 * nl;
    let off_r = off_l + left.n_dofs();
    let n_full = off_r + right.n_dofs();
    let mut slave_of = vec![None; nl];
    for (set, k) in [(&tie_l, 0usize), (&tie_r, 1usize)] {
        for (t_index, t) in set.ties().iter().enumerate() {
            slave_of[t.slave] = Some((k, t_index));
        }
    }
    let mut red_of_full = vec![usize::MAX; n_full];
    let mut n_red = 0;
    for (d, slot) in red_of_full.iter_mut().enumerate() {
        let is_slave_dof = d < off_l && d % 6 < per_tie && slave_of[d / 6].is_some();
        if !is_slave_dof {
            *slot = n_red;
            n_red += 1;
        }
    }
    let mut p = DMatrix::zeros(n_full, n_red);
    for d in 0..n_full {
        if red_of_full[d] != usize::MAX {
            p[(d, red_of_full[d])] = 1.0;
        }
    }
    let t_l = dense(&tie_l.transformation().unwrap());
    let t_r = dense(&tie_r.transformation().unwrap());
    for (i, s) in slave_of.iter().enumerate() {
        if let Some((block, t_index)) = *s {
            let (t, off) = if block == 0 {
                (&t_l, off_l)
            } else {
                (&t_r, off_r)
            };
            for c in 0..per_tie {
                for j in 0..t.ncols() {
                    let v = t[(per_tie * t_index + c, j)];
                    if v != 0.0 {
                        p[(6 * i + c, red_of_full[off + j])] = v;
                    }
                }
            }
        }
    }
    let mut k_full = DMatrix::zeros(n_full, n_full);
    k_full.view_mut((0, 0), (6 * nl, 6 * nl)).copy_from(&k_ldpm);
    k_full
        .view_mut((off_l, off_l), (left.n_dofs(), left.n_dofs()))
        .copy_from(&dense(&left.stiffness_matrix().unwrap()));
    k_full
        .view_mut((off_r, off_r), (right.n_dofs(), right.n_dofs()))
        .copy_from(&dense(&right.stiffness_matrix().unwrap()));
    let k_red = p.transpose() * &k_full * &p;

    let fixed = [
        face_supports(
            left.nodes(),
            |i, c| Some(red_of_full[off_l + 3 * i + c]),
            -L_FE,
            0.0,
            true,
        ),
        face_supports(
            right.nodes(),
            |i, c| Some(red_of_full[off_r + 3 * i + c]),
            L_LDPM + L_FE,
            delta,
            false,
        ),
    ]
    .concat();
    let (q, r) = solve_prescribed(&k_red, &DVector::zeros(n_red), &fixed);
    let p_right = reaction_x(
        &r,
        right.nodes(),
        |i| red_of_full[off_r + 3 * i],
        L_LDPM + L_FE,
    );
    let p_left = reaction_x(&r, left.nodes(), |i| red_of_full[off_l + 3 * i], -L_FE);
    let q_full = &p * &q;
    let corner = left
        .nodes()
        .iter()
        .position(|p| near(p.x, 0.0) && near(p.y, 0.0) && near(p.z, 0.0))
        .unwrap();
    let _ = e_eff;
    Hybrid {
        k_ldpm: k_l,
        k_fe,
        k_serial,
        k_hybrid: p_right / delta,
        p_left,
        p_right,
        u_interface_left: q_full[off_l + 3 * corner],
        e_fe: mat.young_mpa,
    }
}

#[test]
fn hybrid_bar_axial_stretch_matches_serial_springs() {
    let h = hybrid_bar(RotationTie::Free);
    let (p_left, p_right, k_fe) = (h.p_left, h.p_right, h.k_fe);
    let excess = h.k_hybrid / h.k_serial - 1.0;
    println!(
        "LDPM block alone: k = {:.1} N/mm (E_eff = {:.0} MPa vs Eq. 1 E = {:.0} MPa); \
         FE k = {k_fe:.1} N/mm each; serial estimate {:.1} N/mm; hybrid (free rotations) {:.1} \
         N/mm ({:+.3} %)",
        h.k_ldpm,
        h.k_ldpm * L_LDPM / (B * H),
        h.e_fe,
        h.k_serial,
        h.k_hybrid,
        100.0 * excess
    );
    // Equilibrium through the ties (Tᵀ): the two reactions balance.
    assert!(
        (p_left + p_right).abs() < 1e-9 * p_right.abs(),
        "{p_left} vs {p_right}"
    );
    // Within 2 % of the serial-spring estimate (measured: -0.97 %, see docs/design/fe-end-zones.md).
    assert!(
        excess.abs() < 0.02,
        "hybrid {:+.3} % off the serial estimate",
        100.0 * excess
    );
    // The FE blocks themselves are in uniform axial strain: the interface planes move by the
    // serial-spring amounts.
    let u_interface_left = h.u_interface_left;
    let expect_left = p_right / k_fe;
    assert!(
        (u_interface_left - expect_left).abs() < 0.05 * expect_left,
        "{u_interface_left:e} vs {expect_left:e}"
    );
}

/// The alternative rotation tie θ = ½ curl u: also in equilibrium, and stiffer than free
/// rotations (an extra constraint; minimum potential energy).
#[test]
fn hybrid_bar_half_curl_rotation_tie_is_stiffer_than_free() {
    let free = hybrid_bar(RotationTie::Free);
    let curl = hybrid_bar(RotationTie::HalfCurl);
    println!(
        "hybrid: free rotations {:.1} N/mm, half-curl rotations {:.1} N/mm ({:+.3} % vs free), \
         serial estimate {:.1} N/mm",
        free.k_hybrid,
        curl.k_hybrid,
        100.0 * (curl.k_hybrid / free.k_hybrid - 1.0),
        free.k_serial
    );
    assert!((curl.p_left + curl.p_right).abs() < 1e-9 * curl.p_right.abs());
    assert!(curl.k_hybrid >= free.k_hybrid * (1.0 - 1e-12));
}

//! The EN 14651 beam set-up (`setup::beam`) on a small notched beam (data/scenarios/
//! small_beam_setup_test.ron: 260 x 40 x 60 mm, notch 3 x 12 mm, span 240 mm, S/W = 4):
//! the systems build and their elastic K is positive definite; the elastic stiffness against
//! beam theory (Euler–Bernoulli + Timoshenko shear + the notch compliance of the three-point-bend
//! formulas of Tada, Paris & Irwin, The Stress Analysis of Cracks Handbook, 3rd ed. 2000,
//! p. 2.17, S/W = 4); the hybrid beam (FE end zones) against the all-LDPM beam.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ldpmf_assembly::nalgebra::Point3;
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_driver::scenario::Scenario;
use ldpmf_driver::setup::beam::{beam_mesostructure_spec, eq1_elastic_constants};
use ldpmf_driver::setup::{
    BeamTest, FeEndZones, TieRotation, build_beam, elastic_response, reaction_values,
};
use ldpmf_geometry::mesostructure::Mesostructure;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

/// Paper Table 3 E0, α as a linear-elastic facet material (the elastic checks).
fn elastic_params() -> MatrixParams {
    MatrixParams::elastic(51_000.0, 0.25, 2.4e-9)
}

const SPAN: f64 = 240.0;
const FE_LENGTH: f64 = 90.0;

fn all_ldpm_test() -> BeamTest {
    BeamTest {
        span_mm: SPAN,
        ..BeamTest::default()
    }
}

fn hybrid_test(rotation: TieRotation) -> BeamTest {
    BeamTest {
        span_mm: SPAN,
        end_zones: Some(FeEndZones {
            fe_length_mm: FE_LENGTH,
            element_size_mm: None,
            young_mpa: None,
            poisson: None,
            rotation,
        }),
        ..BeamTest::default()
    }
}

/// What an elastic solve at λ = 1 mm gives.
#[derive(Debug, Clone, Copy)]
struct Run {
    /// Load R, N (λ = 1 mm: the load-point stiffness in N/mm).
    load_n: f64,
    cmod_mm: f64,
    deflection_mm: f64,
    reactions_n: [f64; 2],
    /// max |residual| / max |k_λ|.
    relative_residual: f64,
    /// Mid-span deflection at mid-height on the side faces relative to the supports (mm): the
    /// bending + shear + notch part, without the local indentation under the strips.
    net_deflection_mm: Option<f64>,
    unknowns: usize,
    nodes: usize,
    tied: usize,
}

fn run(test: &BeamTest) -> Run {
    let scenario = Scenario::from_file(&data("scenarios/small_beam_setup_test.ron")).unwrap();
    let spec = beam_mesostructure_spec(&scenario.mesostructure_spec(), test).unwrap();
    let meso = Mesostructure::generate(&spec).unwrap();
    let mut beam = build_beam(&meso, elastic_params(), test).unwrap();
    let r = elastic_response(&mut beam.system, 1.0).unwrap();
    let reactions = reaction_values(&mut beam.system, &beam.support_reactions).unwrap();
    let net = if test.end_zones.is_none() {
        // Side-face nodes at mid-height: mean u_z near x, mm.
        let x = &beam.system.model.nodes;
        let u = beam.system.ldpm_displacements();
        let mean_uz = |xq: f64| {
            let pick: Vec<usize> = (0..x.len())
                .filter(|&n| {
                    (x[n].y.abs() < 1e-6 || (x[n].y - 40.0).abs() < 1e-6)
                        && (x[n].z - 30.0).abs() <= 3.5
                        && (x[n].x - xq).abs() <= 3.5
                })
                .collect();
            assert!(!pick.is_empty(), "no side-face node near x = {xq}");
            pick.iter().map(|&n| u[n].u.z).sum::<f64>() / pick.len() as f64
        };
        let mid = mean_uz(beam.crack_plane_x_mm);
        let sup = 0.5 * (mean_uz(beam.supports_x_mm[0]) + mean_uz(beam.supports_x_mm[1]));
        Some(sup - mid)
    } else {
        None
    };
    Run {
        load_n: r.load_n,
        cmod_mm: r.gauges[beam.cmod],
        deflection_mm: r.gauges[beam.deflection],
        reactions_n: [reactions[0], reactions[1]],
        relative_residual: r.residual_max / r.rhs_max,
        net_deflection_mm: net,
        unknowns: r.n_unknowns,
        nodes: beam.system.model.n_nodes(),
        tied: beam.tied_nodes,
    }
}

fn all_ldpm() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run(&all_ldpm_test()))
}

fn hybrid() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run(&hybrid_test(TieRotation::Free)))
}

/// Every unknown has stiffness (the sparse Cholesky of the elastic K succeeds), the sweep's
/// residual at the solution is round-off, and the two reactions carry half the load each
/// (statically determinate supports, load on the axis of symmetry).
#[test]
fn beam_systems_build_and_elastic_k_is_positive_definite() {
    for (name, r) in [("all-LDPM", all_ldpm()), ("hybrid", hybrid())] {
        println!(
            "{name}: {} LDPM nodes, {} tied, {} unknowns, R = {:.1} N at lambda = 1 mm, \
             reactions {:?} N, relative residual {:.2e}",
            r.nodes, r.tied, r.unknowns, r.load_n, r.reactions_n, r.relative_residual
        );
        assert!(r.load_n > 0.0, "{name}: the beam pushes back");
        assert!(
            r.relative_residual < 1e-9,
            "{name}: {}",
            r.relative_residual
        );
        assert!((r.deflection_mm - 1.0).abs() < 1e-12);
        assert!(r.cmod_mm > 0.0, "{name}: the notch opens");
        let sum = r.reactions_n[0] + r.reactions_n[1];
        assert!(
            (sum - r.load_n).abs() <= 1e-8 * r.load_n,
            "{name}: {sum} vs {}",
            r.load_n
        );
        for rr in r.reactions_n {
            assert!(
                (rr - 0.5 * r.load_n).abs() <= 1e-8 * r.load_n,
                "{name}: {rr}"
            );
        }
    }
    assert_eq!(all_ldpm().tied, 0);
    assert!(hybrid().tied > 0);
}

/// Elastic stiffness of the all-LDPM beam against beam theory with E, ν of paper Eq. 1–2:
/// δ/P = S³/(48 E I) + S/(4 κ G A) (κ = 5/6) + 3 S² V₂(α)/(2 B W² E) and CMOD/P =
/// 4 σ a V₁(α)/(E P) with σ = 3 P S/(2 B W²) (Tada et al., S/W = 4, plane stress, the notch
/// taken as a crack of its depth).
#[test]
fn beam_elastic_stiffness_vs_timoshenko_beam_with_tada_notch_compliance() {
    let r = all_ldpm();
    let (e, nu) = eq1_elastic_constants(&elastic_params());
    let g = e / (2.0 * (1.0 + nu));
    let (s, b, w, a): (f64, f64, f64, f64) = (SPAN, 40.0, 60.0, 12.0);
    let alpha = a / w;
    let i = b * w.powi(3) / 12.0;
    let bending = s.powi(3) / (48.0 * e * i);
    let shear = s / (4.0 * (5.0 / 6.0) * g * b * w);
    let v2 = (alpha / (1.0 - alpha)).powi(2)
        * (5.58 - 19.57 * alpha + 36.82 * alpha.powi(2) - 34.94 * alpha.powi(3)
            + 12.77 * alpha.powi(4));
    let notch = 3.0 * s * s * v2 / (2.0 * b * w * w * e);
    let v1 = 0.76 - 2.28 * alpha + 3.87 * alpha.powi(2) - 2.04 * alpha.powi(3)
        + 0.66 / (1.0 - alpha).powi(2);
    let cmod_per_n = 4.0 * (3.0 * s / (2.0 * b * w * w)) * a * v1 / e;
    let k_theory = 1.0 / (bending + shear + notch);
    let k_no_notch = 1.0 / (bending + shear);
    let k = r.load_n / r.deflection_mm;
    let net = r.net_deflection_mm.unwrap();
    let k_net = r.load_n / net;
    let cmod_model = r.cmod_mm / r.load_n;
    let d = |m: f64, t: f64| 100.0 * (m / t - 1.0);
    println!(
        "E = {e:.0} MPa, nu = {nu:.4}; theory: bending {bending:.4e}, shear {shear:.4e}, notch \
         {notch:.4e} mm/N; k_theory = {k_theory:.0} N/mm (no notch: {k_no_notch:.0})"
    );
    println!(
        "LDPM: load-point k = {k:.0} N/mm ({:+.1} %), net mid-span k = {k_net:.0} N/mm \
         ({:+.1} %), CMOD/P = {cmod_model:.4e} mm/N vs {cmod_per_n:.4e} ({:+.1} %)",
        d(k, k_theory),
        d(k_net, k_theory),
        d(cmod_model, cmod_per_n)
    );
    // Load-point stiffness includes the indentation under the three rigid strips: softer.
    assert!(
        k < k_theory && k > 0.8 * k_theory,
        "load-point k {k} vs {k_theory}"
    );
    assert!(
        (k_net / k_theory - 1.0).abs() < 0.10,
        "net k {k_net} vs {k_theory}"
    );
    assert!(
        (cmod_model / cmod_per_n - 1.0).abs() < 0.10,
        "CMOD/P {cmod_model}"
    );
}

/// The paper (§3): the beam with LDPM at mid-span and elastic FE ends gives the same results
/// as the all-LDPM beam. Elastic load-point stiffness and CMOD of the two small beams (two
/// meso-structures of the same mix, the same seed) agree within 5 %.
#[test]
fn beam_hybrid_fe_ends_vs_all_ldpm_elastic_stiffness() {
    let (a, h) = (all_ldpm(), hybrid());
    let dk = h.load_n / a.load_n - 1.0;
    let dc = h.cmod_mm / a.cmod_mm - 1.0;
    println!(
        "all-LDPM k = {:.0} N/mm, CMOD = {:.5} mm; hybrid (FE ends {FE_LENGTH} mm, Eq. 1-2 \
         E, free rotations) k = {:.0} N/mm ({:+.2} %), CMOD = {:.5} mm ({:+.2} %)",
        a.load_n,
        a.cmod_mm,
        h.load_n,
        100.0 * dk,
        h.cmod_mm,
        100.0 * dc
    );
    assert!(dk.abs() < 0.05, "stiffness differs by {:.2} %", 100.0 * dk);
    assert!(dc.abs() < 0.05, "CMOD differs by {:.2} %", 100.0 * dc);
    let hc = run(&hybrid_test(TieRotation::HalfCurl));
    println!(
        "hybrid with half-curl rotations: k = {:.0} N/mm ({:+.2} % vs all-LDPM)",
        hc.load_n,
        100.0 * (hc.load_n / a.load_n - 1.0)
    );
    assert!(
        hc.load_n >= h.load_n * (1.0 - 1e-9),
        "half-curl ties are not softer"
    );
}

/// Support strips on FE nodes sit on the node row the FE block puts on the support line.
#[test]
fn hybrid_supports_act_on_fe_nodes_on_the_support_line() {
    let test = hybrid_test(TieRotation::Free);
    let scenario = Scenario::from_file(&data("scenarios/small_beam_setup_test.ron")).unwrap();
    let spec = beam_mesostructure_spec(&scenario.mesostructure_spec(), &test).unwrap();
    let region = spec.particle_region.unwrap();
    assert_eq!(region.min_mm, [FE_LENGTH, 0.0, 0.0]);
    assert_eq!(region.max_mm, [260.0 - FE_LENGTH, 40.0, 60.0]);
    let meso = Mesostructure::generate(&spec).unwrap();
    let beam = build_beam(&meso, elastic_params(), &test).unwrap();
    let ez = beam.system.end_zones.as_ref().unwrap();
    for (k, xs) in beam.supports_x_mm.iter().enumerate() {
        let plate = &beam.system.spec.plates[k];
        assert!(!plate.slaves.is_empty());
        let gov = beam.system.spec.governing[plate.governing];
        assert_eq!(gov, Point3::new(*xs, 20.0, 0.0));
        for s in &plate.slaves {
            let ldpmf_assembly::system::SystemNode::Fe(m) = s else {
                panic!("support slave {s} is not an FE node")
            };
            let p = ez.mesh.nodes()[*m];
            assert!(p.z == 0.0 && (p.x - xs).abs() <= 5.0, "{p:?}");
        }
        assert!(
            plate
                .slaves
                .iter()
                .any(|s| matches!(s, ldpmf_assembly::system::SystemNode::Fe(m)
                    if ez.mesh.nodes()[*m].x == *xs))
        );
    }
    assert_eq!(beam.ldpm_x_range_mm, (FE_LENGTH, 260.0 - FE_LENGTH));
    assert_eq!(beam.ligament_z_mm, (12.0, 60.0));
    assert_eq!(beam.ligament_height_mm, 48.0);
    assert_eq!(beam.crack_plane_x_mm, 130.0);
}

/// The full EN 14651 beam (550 x 150 x 150 mm, paper mix, span 500 mm; fibers left out) with
/// FE end zones of 200 mm (data/scenarios/en14651_midspan_sf35.ron's 150 mm LDPM block): size,
/// time and elastic stiffness for the docs. Slow:
/// `cargo test -p ldpmf-driver --release --test setup_beam -- --ignored --nocapture`.
#[test]
#[ignore = "full-size EN 14651 beam: about a minute in release"]
fn en14651_hybrid_beam_elastic_size_and_time() {
    let scenario = Scenario::from_file(&data("scenarios/en14651_midspan_sf35.ron")).unwrap();
    let test = BeamTest {
        end_zones: Some(FeEndZones {
            fe_length_mm: 200.0,
            element_size_mm: None,
            young_mpa: None,
            poisson: None,
            rotation: TieRotation::Free,
        }),
        ..BeamTest::default()
    };
    let mut spec = beam_mesostructure_spec(&scenario.mesostructure_spec(), &test).unwrap();
    spec.fibers = None;
    let t = std::time::Instant::now();
    let meso = Mesostructure::generate(&spec).unwrap();
    let t_gen = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let mut beam = build_beam(&meso, elastic_params(), &test).unwrap();
    let t_build = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let r = elastic_response(&mut beam.system, 0.01).unwrap();
    let t_solve = t.elapsed().as_secs_f64();
    let reactions = reaction_values(&mut beam.system, &beam.support_reactions).unwrap();
    let ez = beam.system.end_zones.as_ref().unwrap();
    println!(
        "EN 14651 hybrid: {} LDPM nodes, {} facets, {} FE nodes, {} FE tets, {} tied; {} \
         unknowns, nnz(L) {}; generate {t_gen:.1} s, build {t_build:.2} s, elastic solve \
         {t_solve:.1} s; k = {:.0} N/mm, CMOD/deflection = {:.4}, reactions {:?} N, relative \
         residual {:.1e}",
        beam.system.model.n_nodes(),
        beam.system.model.n_facets(),
        ez.mesh.n_nodes(),
        ez.mesh.elements().len(),
        beam.tied_nodes,
        r.n_unknowns,
        r.nnz,
        r.load_n / r.lambda,
        r.gauges[beam.cmod] / r.gauges[beam.deflection],
        reactions,
        r.residual_max / (r.rhs_max * r.lambda)
    );
    assert!(r.residual_max < 1e-9 * r.rhs_max * r.lambda);
}

/// The CMOD gauge (module doc of `setup::beam`, "Gauges") averages u_x of the notch-lip nodes
/// within `cmod_gauge_width_mm` of the mid-width: by default half the width, so that the corner
/// particles of the notch mouth on the side faces (three free faces; a freed one drifts without
/// bound, docs/design/bench-paper.md) are not in it. The whole width brings them back, and on an
/// elastic beam, which does not twist, both read the same opening to a few per cent.
#[test]
fn cmod_gauge_averages_the_mid_width_lip_nodes() {
    use ldpmf_assembly::system::SystemNode;
    let scenario = Scenario::from_file(&data("scenarios/small_beam_setup_test.ron")).unwrap();
    let spec = beam_mesostructure_spec(&scenario.mesostructure_spec(), &all_ldpm_test()).unwrap();
    let meso = Mesostructure::generate(&spec).unwrap();
    let width = 40.0;
    let lip_nodes = |test: &BeamTest| -> (Vec<Point3<f64>>, f64) {
        let mut beam = build_beam(&meso, elastic_params(), test).unwrap();
        let x = beam.system.model.nodes.clone();
        let gauge = &beam.system.spec.gauges[beam.cmod];
        let mut pts = Vec::new();
        let (mut plus, mut minus) = (0.0, 0.0);
        for (d, w) in &gauge.terms {
            let SystemNode::Ldpm(n) = d.node else {
                panic!("a CMOD term on an FE node")
            };
            pts.push(x[n]);
            if *w > 0.0 { plus += w } else { minus += w }
        }
        assert!(
            (plus - 1.0).abs() < 1e-12 && (minus + 1.0).abs() < 1e-12,
            "{plus} {minus}"
        );
        let r = elastic_response(&mut beam.system, 1.0).unwrap();
        let cmod = r.gauges[beam.cmod];
        // The lips of the elastic beam move as one edge each: no outlier at the tolerance of
        // `ldpmf run`'s gauge check (0.05 mm + 5 % of the CMOD), the largest offset (measured
        // 5.7 % of the CMOD, a side-face corner) below 10 % of the CMOD, and with a zero
        // tolerance every node but the medians listed, in the gauge exactly when the gauge
        // averages it.
        let check = beam.lip_outliers(0.05 + 0.05 * cmod);
        assert!(check.is_empty(), "{check:?}");
        let all = beam.lip_outliers(0.0);
        assert!(all.len() + 2 >= beam.notch_lips[0].len() + beam.notch_lips[1].len());
        let largest = all.iter().map(|o| o.offset_mm.abs()).fold(0.0, f64::max);
        println!(
            "largest lip offset {largest:.5} mm = {:.2} % of the CMOD",
            100.0 * largest / cmod
        );
        assert!(largest < 0.1 * cmod);
        for o in &all {
            assert_eq!(o.in_gauge, pts.contains(&x[o.node]), "{o:?}");
        }
        (pts, cmod)
    };
    let (mid, cmod_mid) = lip_nodes(&all_ldpm_test());
    let (all, cmod_all) = lip_nodes(&BeamTest {
        cmod_gauge_width_mm: Some(width),
        ..all_ldpm_test()
    });
    println!(
        "mid-width gauge: {} nodes, CMOD {cmod_mid:.6} mm; whole width: {} nodes, CMOD \
         {cmod_all:.6} mm ({:+.2} %)",
        mid.len(),
        all.len(),
        100.0 * (cmod_mid / cmod_all - 1.0)
    );
    assert!(
        mid.len() >= 2,
        "both lips have nodes in the mid-width gauge"
    );
    for p in &mid {
        assert!(p.z.abs() < 1e-9, "{p}");
        assert!(
            (p.y - 0.5 * width).abs() <= 0.25 * width + 1e-9,
            "{p} outside the mid half"
        );
    }
    let on_sides = |pts: &[Point3<f64>]| {
        pts.iter()
            .filter(|p| p.y.abs() < 1e-9 || (p.y - width).abs() < 1e-9)
            .count()
    };
    assert_eq!(
        on_sides(&mid),
        0,
        "no side-face corner in the default gauge"
    );
    assert_eq!(
        on_sides(&all),
        4,
        "the whole-width gauge holds the four corners"
    );
    assert!((cmod_mid / cmod_all - 1.0).abs() < 0.03);
    // A gauge wider than the beam names the field.
    let e = build_beam(
        &meso,
        elastic_params(),
        &BeamTest {
            cmod_gauge_width_mm: Some(2.0 * width),
            ..all_ldpm_test()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("beam.cmod_gauge_width_mm") && e.to_string().contains("80"),
        "{e}"
    );
}

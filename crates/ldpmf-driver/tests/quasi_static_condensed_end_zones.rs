//! The quasi-static solver with the elastic FE end zones statically condensed
//! (`QuasiStaticOptions::condense_end_zones`, `ldpmf_assembly::system::condensation`) against
//! the same run on every unknown: a hybrid notched beam (data/scenarios/
//! small_beam_setup_test.ron, 260 × 40 × 60 mm, 90 mm FE end zones, paper Table 3 matrix)
//! through its peak into softening with the same fixed CMOD increments. The condensation is
//! exact, so both runs converge to the same states within the solver's tolerance; the
//! condensed run's preconditioner factor is smaller and its energy balance (which needs the
//! expanded FE field at every committed step) closes.

use std::path::{Path, PathBuf};

use ldpmf_assembly::system::fixtures::one_and_two_threads;
use ldpmf_constitutive::matrix::MatrixParams;
use ldpmf_driver::quasi_static::{QuasiStaticOptions, QuasiStaticSolver, SolverStats, StepRecord};
use ldpmf_driver::scenario::Scenario;
use ldpmf_driver::setup::beam::beam_mesostructure_spec;
use ldpmf_driver::setup::{BeamSystem, BeamTest, FeEndZones, TieRotation, build_beam};
use ldpmf_geometry::mesostructure::Mesostructure;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

fn hybrid_beam() -> BeamSystem {
    let test = BeamTest {
        span_mm: 240.0,
        end_zones: Some(FeEndZones {
            fe_length_mm: 90.0,
            element_size_mm: None,
            young_mpa: None,
            poisson: None,
            rotation: TieRotation::Free,
        }),
        ..BeamTest::default()
    };
    let scenario = Scenario::from_file(&data("scenarios/small_beam_setup_test.ron")).unwrap();
    let spec = beam_mesostructure_spec(&scenario.mesostructure_spec(), &test).unwrap();
    let meso = Mesostructure::generate(&spec).unwrap();
    let params = MatrixParams::from_ron_file(&data("materials/paper_table3.ron")).unwrap();
    build_beam(&meso, params, &test).unwrap()
}

fn run(condense: bool) -> (Vec<StepRecord>, SolverStats, usize) {
    run_to(condense, 0.04)
}

fn run_to(condense: bool, target_mm: f64) -> (Vec<StepRecord>, SolverStats, usize) {
    let mut b = hybrid_beam();
    let opts = QuasiStaticOptions {
        control_gauge: b.cmod,
        // Fixed increments (never enlarged or reduced), so that both runs visit the same CMODs
        // unless one of them cuts a step; a tight tolerance and an f64 factor so that neither
        // does (with the f32 factor the full system cuts its first step twice,
        // docs/design/quasi-static.md, "Static condensation of the end zones").
        initial_increment_mm: 0.002,
        max_increment_mm: 0.002,
        easy_iterations: 0,
        hard_iterations: usize::MAX,
        tolerance: 1e-4,
        acceptance_tolerance: 1e-4,
        condense_end_zones: condense,
        preconditioner_precision: ldpmf_driver::quasi_static::Precision::F64,
        target_mm,
        ..Default::default()
    };
    let mut solver = QuasiStaticSolver::new(&b.system, opts).unwrap();
    let mut recs = Vec::new();
    let stats = solver
        .run(&mut b.system, |r, _| recs.push(r.clone()))
        .unwrap();
    (recs, stats, b.cmod)
}

#[test]
fn quasi_static_condensed_end_zones_match_the_full_system_through_the_peak() {
    let t0 = std::time::Instant::now();
    let (full, full_stats, cmod) = run(false);
    let t_full = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let (cond, cond_stats, _) = run(true);
    let t_cond = t1.elapsed().as_secs_f64();
    let peak = full.iter().map(|r| r.reaction_n).fold(f64::MIN, f64::max);
    let k_peak = full
        .iter()
        .position(|r| r.reaction_n == peak)
        .unwrap_or_default();
    eprintln!(
        "full: {} steps, factor {} entries, {t_full:.1} s; condensed: {} steps, factor {} \
         entries, {t_cond:.1} s; peak {peak:.1} N",
        full.len(),
        full_stats.factor_entries,
        cond.len(),
        cond_stats.factor_entries
    );
    assert!(
        k_peak > 0 && k_peak + 3 < full.len(),
        "the run passes the peak into softening (peak at step {k_peak} of {})",
        full.len()
    );
    // The same steps, the same states.
    assert_eq!(full.len(), cond.len(), "both runs take the same steps");
    let mut worst: f64 = 0.0;
    for (a, b) in full.iter().zip(&cond) {
        assert!((a.gauges[cmod] - b.gauges[cmod]).abs() < 1e-12);
        worst = worst.max((a.reaction_n - b.reaction_n).abs() / peak);
    }
    eprintln!("largest load difference: {worst:.2e} of the peak");
    assert!(
        worst < 1e-5,
        "load differs by {worst:e} of the peak between condensed and full runs"
    );
    assert!(
        cond_stats.factor_entries < full_stats.factor_entries,
        "condensed factor {} vs full {}",
        cond_stats.factor_entries,
        full_stats.factor_entries
    );
    // The energy balance needs the FE end zones' strain energy at the expanded state.
    for r in &cond {
        assert!(
            r.balance_error_percent().abs() < 0.5,
            "step {}: energy balance {:.3} %",
            r.step,
            r.balance_error_percent()
        );
    }
    let last = cond.last().unwrap();
    assert!((last.gauges[cmod] - 0.04).abs() < 1e-12);
}

#[test]
fn quasi_static_condensed_end_zones_same_bits_with_one_and_two_threads() {
    // Two end-zone blocks, solved in parallel in `expand` and formed in parallel at set-up.
    let (one, two) = one_and_two_threads(|| {
        let (recs, stats, _) = run_to(true, 0.008);
        assert!(stats.steps >= 4);
        recs.iter()
            .map(|r| {
                (
                    r.reaction_n.to_bits(),
                    r.elastic_energy.to_bits(),
                    r.gauges.iter().map(|g| g.to_bits()).collect::<Vec<_>>(),
                )
            })
            .collect::<Vec<_>>()
    })
    .unwrap();
    assert_eq!(one, two);
}

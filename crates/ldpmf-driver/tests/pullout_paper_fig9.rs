//! The paper's single-fiber figures (Jin et al. 2016, Fig. 9 and text; formulation.md §4.5),
//! the same comparison as `cargo xtask verify pullout`. Fiber data: `data/fibers/` (paper
//! Tables 1 and 4). Acceptance (issue #4): the SF opening at complete debonding and the SF
//! load drop within 5 %; every other row is reported (docs/design/fiber-law.md).

use std::path::{Path, PathBuf};

use ldpmf_constitutive::fiber::{FiberLaw, FiberParams};
use ldpmf_driver::verify::pullout::{
    ACCEPTANCE_TOLERANCE, PAPER_READING, Row, fit_reading, half_length_debond_slip,
    orthogonal_debonding_opening, paper_rows, rows_csv,
};

fn fiber(name: &str) -> (FiberParams, FiberLaw) {
    let p = FiberParams::from_ron_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../data/fibers/{name}.ron")),
    )
    .expect("fiber file");
    let l = FiberLaw::new(&p, None).expect("fiber law");
    (p, l)
}

fn rows() -> Vec<Row> {
    let (sp, sl) = fiber("sf");
    let (mp, ml) = fiber("ms2");
    paper_rows(&[(&sp, &sl), (&mp, &ml)], PAPER_READING).expect("rows")
}

fn row<'a>(rows: &'a [Row], fiber: &str, q: &str) -> &'a Row {
    rows.iter()
        .find(|r| r.fiber == fiber && r.quantity == q)
        .expect("row")
}

#[test]
fn paper_fig9_sf_debonding_opening() {
    let rows = rows();
    let r = row(&rows, "SF", "orthogonal_debonding_opening_mm");
    println!(
        "SF opening at complete debonding: paper {} ours {:.5} ({:+.2} %)",
        r.paper,
        r.ours,
        100.0 * r.rel_err()
    );
    assert!(r.rel_err().abs() <= ACCEPTANCE_TOLERANCE, "{r:?}");
}

#[test]
fn paper_fig9_sf_load_drop() {
    let rows = rows();
    let r = row(&rows, "SF", "two_way_load_drop_n");
    println!(
        "SF load drop: paper {} N ours {:.3} N ({:+.2} %)",
        r.paper,
        r.ours,
        100.0 * r.rel_err()
    );
    assert!(r.rel_err().abs() <= ACCEPTANCE_TOLERANCE, "{r:?}");
}

#[test]
fn paper_fig9_all_rows_reported() {
    let rows = rows();
    print!("{}", rows_csv(&rows));
    assert_eq!(rows.len(), 8);
    for r in &rows {
        assert!(r.ours.is_finite() && r.ours > 0.0, "{r:?}");
        assert!(r.passes(), "{r:?}");
    }
}

#[test]
fn paper_text_orthogonal_opening_is_two_vd() {
    // The two-way test of an orthogonal fiber at L_f/2 debonds at w = 2 v_d(L_f/2) (Eq. 16).
    for name in ["sf", "ms2"] {
        let (p, l) = fiber(name);
        let w = orthogonal_debonding_opening(&l, &p.name).unwrap();
        let two_vd = 2.0 * half_length_debond_slip(&l);
        assert!(
            (w - two_vd).abs() <= 1e-9 * two_vd,
            "{name}: {w} vs {two_vd}"
        );
    }
}

#[test]
fn paper_fig9_reading_is_best_of_scan() {
    let (sp, sl) = fiber("sf");
    let (mp, ml) = fiber("ms2");
    let scan = fit_reading(&[(&sp, &sl), (&mp, &ml)]).unwrap();
    let best = scan[0];
    println!(
        "best reading {:?}, RMS {:.4}",
        best.reading, best.rms_rel_err
    );
    assert!((best.reading.short_fraction - PAPER_READING.short_fraction).abs() < 1e-9);
    assert!((best.reading.angle_deg - PAPER_READING.angle_deg).abs() < 1e-9);
}

#[test]
fn pullout_command_writes_csv_and_plots() {
    let out: PathBuf =
        std::env::temp_dir().join(format!("ldpmf_pullout_test_{}", std::process::id()));
    let args = ldpmf_driver::commands::pullout::Args {
        fiber: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/fibers/sf.ron"),
        ls: 25.0,
        ll: 25.0,
        angle: 0.0,
        wmax: 3.0,
        steps: 600,
        sigma_t: None,
        out: out.clone(),
    };
    ldpmf_driver::commands::pullout::run(args).expect("pullout command");
    let csv = std::fs::read_to_string(out.join("pullout.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("w_mm,v_s_mm,v_l_mm,s_f_mm,P_f_N")
    );
    assert_eq!(lines.count(), 601);
    for f in [
        "pullout.png",
        "pullout.svg",
        "pullout_slips.png",
        "pullout_slips.svg",
    ] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `ldpmf pullout` on the fiber file `data/<fiber>` (25 + 25 mm, orthogonal, to 3 mm).
fn pullout_args(fiber: &str, steps: usize, out: &str) -> ldpmf_driver::commands::pullout::Args {
    ldpmf_driver::commands::pullout::Args {
        fiber: Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data")
            .join(fiber),
        ls: 25.0,
        ll: 25.0,
        angle: 0.0,
        wmax: 3.0,
        steps,
        sigma_t: None,
        out: std::env::temp_dir().join(out),
    }
}

#[test]
fn pullout_command_rejects_bad_fiber_file() {
    let args = pullout_args("bad/fiber_negative_tau.ron", 10, "ldpmf_pullout_bad");
    let e = ldpmf_driver::commands::pullout::run(args)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fiber_negative_tau.ron") && e.contains("bond_friction_mpa"),
        "{e}"
    );
}

#[test]
fn pullout_command_rejects_too_many_steps() {
    let steps = ldpmf_driver::verify::pullout::MAX_PULLOUT_STEPS + 1;
    let args = pullout_args("fibers/sf.ron", steps, "ldpmf_pullout_too_many_steps");
    let e = ldpmf_driver::commands::pullout::run(args)
        .unwrap_err()
        .to_string();
    assert!(e.contains("steps") && e.contains("10000001"), "{e}");
}

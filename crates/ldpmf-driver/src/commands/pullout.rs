//! `ldpmf pullout`: the single-fiber two-way pullout test (formulation.md §4.4–4.5).
//!
//! A fiber of the given type crosses a crack; it is inclined by `--angle` degrees to the
//! crack normal (in the (n, m) plane) with embedded lengths `--ls` and `--ll` on the two
//! sides. The crack opens along its normal, w = 0 ... `--wmax` mm in `--steps` steps
//! (displacement control, the crossing state carried from step to step). Writes
//! `pullout.csv` (w, v_s, v_l, s_f, P_f and more) and `pullout.png` / `pullout.svg`
//! (P_f and the slips against w) into `--out`.

use std::fmt::Write as _;
use std::path::PathBuf;

use ldpmf_constitutive::fiber::{FiberLaw, FiberParams};

use crate::plot::{Chart, Series, write_png, write_svg};
use crate::verify::pullout::{monotone_pullout, test_geometry};

/// Arguments of `ldpmf pullout`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fiber parameter file (RON), e.g. data/fibers/sf.ron.
    #[arg(long)]
    pub fiber: PathBuf,
    /// Embedded length of the short side L_s (mm).
    #[arg(long, default_value_t = 25.0)]
    pub ls: f64,
    /// Embedded length of the long side L_l (mm).
    #[arg(long, default_value_t = 25.0)]
    pub ll: f64,
    /// Inclination of the fiber to the crack normal (degrees, 0 <= angle < 90).
    #[arg(long, default_value_t = 0.0)]
    pub angle: f64,
    /// Largest crack opening (mm).
    #[arg(long, default_value_t = 3.0)]
    pub wmax: f64,
    /// Number of opening steps.
    #[arg(long, default_value_t = 3000)]
    pub steps: usize,
    /// Matrix tensile strength sigma_t (MPa), used for spalling only when the fiber file
    /// has `k_sp_sigma_t_mpa: None`.
    #[arg(long)]
    pub sigma_t: Option<f64>,
    /// Output folder (created if missing).
    #[arg(long, default_value = "out/pullout")]
    pub out: PathBuf,
}

/// Runs `ldpmf pullout`.
pub fn run(args: Args) -> crate::CliResult {
    let params = FiberParams::from_ron_file(&args.fiber)?;
    let law = FiberLaw::new(&params, args.sigma_t)?;
    let geometry = test_geometry(args.ls, args.ll, args.angle)?;
    let samples = monotone_pullout(&law, &geometry, args.wmax, args.steps)?;
    std::fs::create_dir_all(&args.out).map_err(|e| {
        format!(
            "cannot create the output folder {}: {e} (give a writable --out)",
            args.out.display()
        )
    })?;

    let mut csv =
        String::from("w_mm,v_s_mm,v_l_mm,s_f_mm,P_f_N,P_N,phi_rad,F_n_N,F_m_N,F_l_N,regime\n");
    for s in &samples {
        let u = &s.update;
        let _ = writeln!(
            csv,
            "{:.9},{:.9},{:.9},{:.9},{:.6},{:.6},{:.9},{:.6},{:.6},{:.6},{:?}",
            s.w_mm,
            u.slip_short_mm,
            u.slip_long_mm,
            u.spalling_mm,
            u.bridging_force_n,
            u.embedded_force_n,
            u.deflection_angle_rad,
            u.force.n,
            u.force.m,
            u.force.l,
            u.regime
        );
    }
    let csv_path = args.out.join("pullout.csv");
    std::fs::write(&csv_path, csv).map_err(|e| {
        format!(
            "cannot write {}: {e} (give a writable --out)",
            csv_path.display()
        )
    })?;

    let title = format!(
        "{} two-way pullout, L_s = {} mm, L_l = {} mm, angle {} deg",
        params.name, args.ls, args.ll, args.angle
    );
    let force = Chart {
        title: title.clone(),
        x_label: "crack opening w (mm)".into(),
        y_label: "bridging force P_f (N)".into(),
        series: vec![Series {
            label: "P_f".into(),
            points: samples
                .iter()
                .map(|s| (s.w_mm, s.update.bridging_force_n))
                .collect(),
        }],
    };
    let slips = Chart {
        title,
        x_label: "crack opening w (mm)".into(),
        y_label: "slip (mm)".into(),
        series: vec![
            Series {
                label: "v_s".into(),
                points: samples
                    .iter()
                    .map(|s| (s.w_mm, s.update.slip_short_mm))
                    .collect(),
            },
            Series {
                label: "v_l".into(),
                points: samples
                    .iter()
                    .map(|s| (s.w_mm, s.update.slip_long_mm))
                    .collect(),
            },
            Series {
                label: "s_f".into(),
                points: samples
                    .iter()
                    .map(|s| (s.w_mm, s.update.spalling_mm))
                    .collect(),
            },
        ],
    };
    let mut labels = true;
    for (chart, stem) in [(&force, "pullout"), (&slips, "pullout_slips")] {
        labels &=
            write_png(chart, &args.out.join(format!("{stem}.png")), (1000, 650))?.labels_drawn;
        labels &=
            write_svg(chart, &args.out.join(format!("{stem}.svg")), (1000, 650))?.labels_drawn;
    }
    let peak = samples
        .iter()
        .map(|s| s.update.bridging_force_n)
        .fold(0.0, f64::max);
    let last = samples.last().map(|s| s.update.regime);
    println!(
        "{}: peak P_f = {peak:.3} N, final regime {last:?}; wrote {} and pullout{{,_slips}}.{{png,svg}}",
        params.name,
        csv_path.display()
    );
    if !labels {
        println!("note: no usable font for text: the plots were drawn without labels");
    }
    Ok(())
}

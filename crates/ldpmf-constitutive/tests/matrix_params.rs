//! Parameter files and validation of the matrix law (`MatrixParams`).

use std::path::{Path, PathBuf};

use ldpmf_constitutive::matrix::{MatrixParams, MatrixParamsError};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

fn single_tet() -> MatrixParams {
    MatrixParams::from_ron_file(&data("materials/single_tet.ron")).unwrap()
}

#[test]
fn material_files_parse_and_validate() {
    let paper = MatrixParams::from_ron_file(&data("materials/paper_table3.ron")).unwrap();
    assert_eq!(paper.e0, 51000.0);
    assert_eq!(paper.sigma_c0, 195.0);
    // Paper Table 3: G_t = 43 N/m = 0.043 N/mm (from sigma_t = 2.21, l_t = 900, E0 = 51 GPa).
    assert!((paper.tensile_fracture_energy() - 0.043).abs() < 0.0005);

    let spec = MatrixParams::from_ron_file(&data("materials/crosscode_specimens.ron")).unwrap();
    // OAS materials.inp: Gt = 49.0833 J/m^2 = 0.0490833 N/mm.
    assert!((spec.tensile_fracture_energy() - 0.0490833).abs() < 1e-6);
    assert_eq!(spec.density, 2.338e-9);

    let tet = single_tet();
    assert_eq!(
        (tet.e0, tet.alpha, tet.sigma_t, tet.l_t),
        (30000.0, 0.2, 3.0, 250.0)
    );
    assert_eq!(
        (tet.kappa_c0, tet.kappa_c1, tet.h_c0_ratio, tet.mu_0),
        (3.0, 0.5, 0.33, 0.4)
    );
}

#[test]
fn omitted_vuel_fields_take_their_defaults() {
    let text = "( density: 2.4e-9, e0: 51000.0, alpha: 0.25, sigma_t: 2.21, l_t: 900.0, r_st: 2.5,
        n_t: 0.2, sigma_c0: 195.0, h_c0_ratio: 0.2, kappa_c0: 2.7, kappa_c1: 1.0, kappa_c2: 5.0,
        mu_0: 0.25, mu_inf: 0.0, sigma_n0: 600.0, e_d_ratio: 1.0 )";
    let p = MatrixParams::from_ron_str(text).unwrap();
    assert_eq!(
        (p.h_c1_ratio, p.kappa_c3, p.beta, p.k_t, p.r_s),
        (0.1, 0.1, 0.0, 0.0, 0.0)
    );
    let full = MatrixParams::from_ron_file(&data("materials/paper_table3.ron")).unwrap();
    assert_eq!(p, full);
}

#[test]
fn ron_round_trip() {
    let p = single_tet();
    let text = ron::to_string(&p).unwrap();
    assert_eq!(MatrixParams::from_ron_str(&text).unwrap(), p);
    let e = MatrixParams::elastic(60273.0, 0.25, 2.338e-9);
    let text = ron::to_string(&e).unwrap();
    assert_eq!(MatrixParams::from_ron_str(&text).unwrap(), e);
}

/// Each file of data/bad/matrix_*.ron is rejected with an error that names the field, and,
/// from a file, the file.
#[test]
fn bad_files_name_the_field() {
    for (file, field) in [
        ("matrix_negative_e0.ron", "e0"),
        ("matrix_alpha_above_one.ron", "alpha"),
        ("matrix_zero_lt.ron", "l_t"),
        ("matrix_missing_field.ron", "sigma_c0"),
        ("matrix_typo_field.ron", "kapa_c2"),
        ("matrix_half_elastic.ron", "sigma_t"),
    ] {
        let path = data(&format!("bad/{file}"));
        let err = MatrixParams::from_ron_file(&path).unwrap_err();
        assert_eq!(err.field(), Some(field), "{file}: {err}");
        let msg = err.to_string();
        assert!(
            msg.contains(field),
            "{file}: message does not name `{field}`: {msg}"
        );
        assert!(
            msg.contains(file),
            "{file}: message does not name the file: {msg}"
        );
        assert!(msg.contains("Fix:"), "{file}: message gives no fix: {msg}");
        // The same text from a string: the field is named, the origin is `<string>`.
        let text = std::fs::read_to_string(&path).unwrap();
        let err = MatrixParams::from_ron_str(&text).unwrap_err();
        assert_eq!(err.field(), Some(field));
    }
}

#[test]
fn invalid_value_message_names_value_and_fix() {
    let err = MatrixParams::from_ron_file(&data("bad/matrix_negative_e0.ron")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("-30000"), "{msg}");
    assert!(matches!(err, MatrixParamsError::InFile { .. }));
    let typo = MatrixParams::from_ron_file(&data("bad/matrix_typo_field.ron")).unwrap_err();
    assert!(
        typo.to_string().contains("kappa_c2"),
        "the fix lists the accepted names: {typo}"
    );
}

#[test]
fn missing_file_names_the_path() {
    let path = data("materials/does_not_exist.ron");
    let err = MatrixParams::from_ron_file(&path).unwrap_err();
    assert!(matches!(err, MatrixParamsError::Io { .. }));
    assert!(err.to_string().contains("does_not_exist.ron"));
    assert_eq!(err.field(), None);
}

#[test]
fn syntax_error_reports_position() {
    let err = MatrixParams::from_ron_str("( density: 2.4e-9, e0: fifty )").unwrap_err();
    match err {
        MatrixParamsError::Parse { line, column, .. } => assert!(line == 1 && column > 1),
        other => panic!("unexpected {other}"),
    }
}

/// validate() rejects every field set to NaN and to an out-of-range value, naming it.
#[test]
fn validate_rejects_each_bad_field() {
    type Setter = fn(&mut MatrixParams, f64);
    let cases: &[(&str, Setter, &[f64])] = &[
        (
            "density",
            |p, v| p.density = v,
            &[0.0, -1e-9, f64::INFINITY],
        ),
        ("e0", |p, v| p.e0 = v, &[0.0, -1.0, f64::INFINITY]),
        ("alpha", |p, v| p.alpha = v, &[0.0, -0.1, 1.01]),
        ("sigma_t", |p, v| p.sigma_t = v, &[0.0, -2.0, f64::INFINITY]),
        ("l_t", |p, v| p.l_t = v, &[0.0, -5.0, f64::INFINITY]),
        ("r_st", |p, v| p.r_st = v, &[0.0, -1.0]),
        ("n_t", |p, v| p.n_t = v, &[-0.1, f64::INFINITY]),
        (
            "sigma_c0",
            |p, v| p.sigma_c0 = v,
            &[0.0, -1.0, f64::INFINITY],
        ),
        ("h_c0_ratio", |p, v| p.h_c0_ratio = v, &[-0.1]),
        ("h_c1_ratio", |p, v| p.h_c1_ratio = v, &[-0.1]),
        ("kappa_c0", |p, v| p.kappa_c0 = v, &[0.5, -1.0]),
        ("kappa_c1", |p, v| p.kappa_c1 = v, &[-0.5]),
        ("kappa_c2", |p, v| p.kappa_c2 = v, &[-1.0]),
        ("kappa_c3", |p, v| p.kappa_c3 = v, &[0.0, -0.1]),
        ("mu_0", |p, v| p.mu_0 = v, &[-0.1]),
        ("mu_inf", |p, v| p.mu_inf = v, &[-0.1]),
        ("sigma_n0", |p, v| p.sigma_n0 = v, &[0.0, -600.0]),
        ("e_d_ratio", |p, v| p.e_d_ratio = v, &[0.0, -1.0]),
        ("beta", |p, v| p.beta = v, &[-0.1, 1.5]),
        ("k_t", |p, v| p.k_t = v, &[-0.1, 1.5]),
        ("r_s", |p, v| p.r_s = v, &[-0.1]),
    ];
    assert_eq!(cases.len(), 21, "every field of MatrixParams is covered");
    for (field, set, bad) in cases {
        for &value in bad.iter().chain(std::iter::once(&f64::NAN)) {
            let mut p = single_tet();
            set(&mut p, value);
            let err = p.validate().unwrap_err();
            assert_eq!(err.field(), Some(*field), "{field} = {value}: {err}");
        }
    }
    assert!(single_tet().validate().is_ok());
}

#[test]
fn elastic_mode_validates_only_with_both_strengths_infinite() {
    let e = MatrixParams::elastic(60273.0, 0.25, 2.338e-9);
    assert!(e.validate().is_ok() && e.is_elastic());
    let mut half = e.clone();
    half.sigma_c0 = 100.0;
    assert_eq!(half.validate().unwrap_err().field(), Some("sigma_t"));
    let mut half = e;
    half.sigma_t = 3.0;
    assert_eq!(half.validate().unwrap_err().field(), Some("sigma_c0"));
    assert!(!single_tet().is_elastic());
}

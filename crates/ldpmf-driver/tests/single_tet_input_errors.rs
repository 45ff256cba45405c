//! Error messages of the single-tetrahedron inputs (cross-code benchmark layout, trimmed copy
//! in `data/single-tet/`): a degenerate tetrahedron names its folder and nodes file, a
//! `params.csv` value that fails `MatrixParams::validate` names the params.csv row and its
//! value, and non-finite numbers in `bcs.csv` / `amplitude.csv` are rejected with file and
//! line.

use std::path::{Path, PathBuf};

use ldpmf_driver::verify::single_tet::{
    PrescribedMotion, SingleTetError, TetGeometry, read_params,
};

fn regular_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/single-tet/regular")
}

/// A fresh scratch folder under the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn single_tet_degenerate_tetrahedron_names_folder_and_nodes_file() {
    let dir = scratch("single_tet_flat_geometry");
    let prefix = "LDPM_debugRegTet";
    for suffix in [
        "-data-facets.dat",
        "-data-facetsVertices.dat",
        "-data-tets.dat",
    ] {
        let name = format!("{prefix}{suffix}");
        std::fs::copy(regular_dir().join(&name), dir.join(&name)).unwrap();
    }
    // Put node 3 into the plane z = 0 of nodes 0..2: a flat tetrahedron.
    let nodes_name = format!("{prefix}-data-nodes.dat");
    let nodes = std::fs::read_to_string(regular_dir().join(&nodes_name)).unwrap();
    let nodes = nodes.replace("0.5 0.2886751346 0.8164965809", "0.5 0.2886751346 0");
    std::fs::write(dir.join(&nodes_name), nodes).unwrap();
    let particles_name = format!("{prefix}-data-particles.dat");
    let particles = std::fs::read_to_string(regular_dir().join(&particles_name)).unwrap();
    let particles = particles.replace(
        "3 0.5 0.28867513459481287 0.8164965809277259 0.6",
        "3 0.5 0.28867513459481287 0.0 0.6",
    );
    std::fs::write(dir.join(&particles_name), particles).unwrap();

    let err = TetGeometry::read(&dir).unwrap_err();
    let SingleTetError::Tetrahedron {
        dir: ref err_dir,
        ref nodes_file,
        nodes,
        ..
    } = err
    else {
        panic!("expected SingleTetError::Tetrahedron, got {err}");
    };
    assert_eq!(err_dir, &dir);
    assert_eq!(nodes_file, &dir.join(&nodes_name));
    assert_eq!(nodes, [0, 1, 2, 3]);
    let message = err.to_string();
    assert!(message.contains(&dir.display().to_string()), "{message}");
    assert!(message.contains(&nodes_name), "{message}");
    assert!(message.contains("coplanar"), "{message}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn single_tet_params_validation_names_csv_row_and_value() {
    let dir = scratch("single_tet_bad_params");
    let text = std::fs::read_to_string(regular_dir().join("case1/params.csv")).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("NormalModulus1,"))
        .expect("NormalModulus1 row");
    let text = text.replace(line, "NormalModulus1,-30000");
    let path = dir.join("params.csv");
    std::fs::write(&path, text).unwrap();
    match read_params(&path) {
        Err(SingleTetError::Param {
            path: p,
            name,
            value,
            ..
        }) => {
            assert_eq!(p, path);
            assert_eq!(name, "NormalModulus1");
            assert_eq!(value, -30000.0);
        }
        other => panic!("expected a Param error, got {other:?}"),
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn single_tet_motion_rejects_non_finite_numbers() {
    let dir = scratch("single_tet_bad_motion");
    let case = regular_dir().join("case1");
    let bcs = std::fs::read_to_string(case.join("bcs.csv")).unwrap();
    let amplitude = std::fs::read_to_string(case.join("amplitude.csv")).unwrap();
    let (bcs_path, amp_path) = (dir.join("bcs.csv"), dir.join("amplitude.csv"));
    std::fs::write(&bcs_path, &bcs).unwrap();
    std::fs::write(&amp_path, &amplitude).unwrap();
    PrescribedMotion::read(&bcs_path, &amp_path).expect("the original files are valid");

    // An amplitude value `NaN` on line 3.
    let mut lines: Vec<String> = amplitude.lines().map(str::to_string).collect();
    let mut c: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    c[2] = "NaN".into();
    lines[2] = c.join(",");
    std::fs::write(&amp_path, lines.join("\n")).unwrap();
    match PrescribedMotion::read(&bcs_path, &amp_path) {
        Err(SingleTetError::Parse { path, line, .. }) => {
            assert_eq!(path, amp_path);
            assert_eq!(line, 3);
        }
        other => panic!("expected a Parse error, got {other:?}"),
    }
    std::fs::write(&amp_path, &amplitude).unwrap();

    // A prescribed scale `inf` in bcs.csv.
    let k = bcs
        .lines()
        .position(|l| l.contains(",prescribed,"))
        .expect("a prescribed row");
    let mut lines: Vec<String> = bcs.lines().map(str::to_string).collect();
    let mut c: Vec<String> = lines[k].split(',').map(str::to_string).collect();
    c[3] = "inf".into();
    lines[k] = c.join(",");
    std::fs::write(&bcs_path, lines.join("\n")).unwrap();
    match PrescribedMotion::read(&bcs_path, &amp_path) {
        Err(SingleTetError::Parse { path, line, .. }) => {
            assert_eq!(path, bcs_path);
            assert_eq!(line, k + 1);
        }
        other => panic!("expected a Parse error, got {other:?}"),
    }
    std::fs::remove_dir_all(dir).ok();
}

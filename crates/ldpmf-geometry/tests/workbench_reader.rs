//! Workbench readers on the single-tet files (`data/single-tet/`, BSD-3, cross-code
//! benchmark) and on the malformed files of `data/bad/workbench_*` (see
//! `data/bad/workbench_README.md`).

use std::path::PathBuf;

use ldpmf_geometry::workbench::{
    WorkbenchError, WorkbenchFile, WorkbenchMesh, find_prefix, read_nodes, read_tets,
};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data")
}

#[test]
fn workbench_reader_single_tet_irregular() {
    let dir = data().join("single-tet/irregular");
    assert_eq!(find_prefix(&dir).unwrap(), "LDPM_debugIrregTet");
    let mesh = WorkbenchMesh::read_dir(&dir).unwrap();
    assert_eq!(mesh.nodes.len(), 4);
    assert_eq!(mesh.nodes[1].coords.as_slice(), &[2.0, 1.5, 3.0]);
    assert_eq!(mesh.diameters, vec![0.6, 0.9, 1.0, 1.2]);
    assert_eq!(mesh.tets, vec![[0, 1, 2, 3]]);
    let facets = mesh.facets.as_ref().unwrap();
    assert_eq!(facets.len(), 12);
    assert_eq!(facets[11].vertex_ids, [33, 34, 35]);
    assert_eq!(facets[0].sub_volume, 0.09212133958);
    assert_eq!(facets[0].projected_area, 0.07896114821);
    assert_eq!(facets[0].material_flag, 0);
    assert_eq!(facets[0].l.z, 0.2919909285);
    let vertices = mesh.facet_vertices.as_ref().unwrap();
    assert_eq!(vertices.len(), 36);
    assert!(mesh.face_facets.is_none());
    // The 12 Vol values add up to the tet volume 1.291667 mm^3 (benchmark README).
    let total: f64 = facets.iter().map(|f| f.sub_volume).sum();
    assert!((total - 1.291_666_666_7).abs() < 1e-8, "{total}");
}

#[test]
fn workbench_reader_missing_file_names_path() {
    let err = WorkbenchMesh::read(&data().join("single-tet/irregular"), "nope").unwrap_err();
    match &err {
        WorkbenchError::Io { path, .. } => assert!(path.ends_with("nope-data-nodes.dat")),
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("nope-data-nodes.dat"));
}

#[test]
fn workbench_reader_bad_number() {
    let err = WorkbenchMesh::read(&data().join("bad"), "workbench_bad_number").unwrap_err();
    match &err {
        WorkbenchError::BadValue {
            path,
            line,
            column,
            field,
            found,
            ..
        } => {
            assert!(path.ends_with("workbench_bad_number-data-nodes.dat"));
            assert_eq!((*line, *column, *field), (4, 2, "Y"));
            assert_eq!(found, "0.86602S4038");
        }
        other => panic!("unexpected {other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.contains(":4:") && text.contains("0.86602S4038"),
        "{text}"
    );
}

#[test]
fn workbench_reader_wrong_column_count() {
    let err = WorkbenchMesh::read(&data().join("bad"), "workbench_wrong_columns").unwrap_err();
    match &err {
        WorkbenchError::ColumnCount {
            path,
            line,
            expected,
            found,
            ..
        } => {
            assert!(path.ends_with("workbench_wrong_columns-data-tets.dat"));
            assert_eq!((*line, *expected, *found), (3, 4, 3));
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn workbench_reader_index_out_of_range() {
    let dir = data().join("bad");
    let err = WorkbenchMesh::read(&dir, "workbench_index_out_of_range").unwrap_err();
    match &err {
        WorkbenchError::IndexOutOfRange {
            line,
            field,
            index,
            len,
            ..
        } => assert_eq!((*line, *field, *index, *len), (2, "Node 4", 4, 4)),
        other => panic!("unexpected {other:?}"),
    }
    // The same through the single-file reader.
    let path = WorkbenchFile::Tets.path(&dir, "workbench_index_out_of_range");
    assert!(matches!(
        read_tets(&path, 4),
        Err(WorkbenchError::IndexOutOfRange { .. })
    ));
    assert_eq!(read_tets(&path, 5).unwrap(), vec![[0, 1, 2, 4]]);
}

#[test]
fn workbench_reader_skips_comments_and_blanks() {
    let dir = std::env::temp_dir().join(format!("ldpmf-wb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("c-data-nodes.dat");
    std::fs::write(
        &path,
        "// header\n\n# other comment\n  1 2 3  \n\t4 5 6\n\n",
    )
    .unwrap();
    let nodes = read_nodes(&path).unwrap();
    assert_eq!(nodes.len(), 2);
    assert_eq!(nodes[1].coords.as_slice(), &[4.0, 5.0, 6.0]);
    std::fs::write(&path, "1 2 nan\n").unwrap();
    assert!(matches!(
        read_nodes(&path),
        Err(WorkbenchError::BadValue { column: 3, .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

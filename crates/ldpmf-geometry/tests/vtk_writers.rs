//! VTU and PVD writers: files are well-formed (read back with vtkio) and hold the right
//! counts and arrays (issue #3 item 8).

use ldpmf_geometry::fiber::Fiber;
use ldpmf_geometry::tessellation::{Facet, TessellationOptions, tessellate};
use ldpmf_geometry::vtk::{
    PvdCollection, VtkError, write_facets, write_fibers, write_particles, write_tetrahedra,
};
use nalgebra::Point3;
use std::path::PathBuf;
use vtkio::Vtk;
use vtkio::model::{Attribute, CellType, DataSet, ElementType, IOBuffer, UnstructuredGridPiece};

fn out(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("vtk_writers");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Read a VTU back and return its (only) piece.
fn read_back(path: &PathBuf) -> UnstructuredGridPiece {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => {
            assert_eq!(pieces.len(), 1);
            pieces
                .into_iter()
                .next()
                .unwrap()
                .into_loaded_piece_data(None)
                .unwrap()
        }
        other => panic!("not an unstructured grid: {other:?}"),
    }
}

/// The named array of `attrs` as f64 values with its number of components.
fn array(attrs: &[Attribute], name: &str) -> (Vec<f64>, u32) {
    for a in attrs {
        if let Attribute::DataArray(d) = a
            && d.name == name
        {
            let comps = match d.elem {
                ElementType::Scalars { num_comp, .. } => num_comp,
                ElementType::Vectors => 3,
                ElementType::Generic(n) => n,
                _ => 0,
            };
            let values = match &d.data {
                IOBuffer::F64(v) => v.clone(),
                other => panic!("{name}: not f64: {other:?}"),
            };
            return (values, comps);
        }
    }
    panic!("no array {name}");
}

/// Nodes (mm), diameters (mm), tetrahedra and their facets.
type Mesh = (Vec<Point3<f64>>, Vec<f64>, Vec<[usize; 4]>, Vec<Facet>);

fn two_tets() -> Mesh {
    let nodes = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(20.0, 0.0, 0.0),
        Point3::new(0.0, 20.0, 0.0),
        Point3::new(0.0, 0.0, 20.0),
        Point3::new(20.0, 20.0, 20.0),
    ];
    let diameters = vec![8.0, 6.0, 7.0, 0.0, 9.0];
    let tets = vec![[0, 1, 2, 3], [1, 2, 3, 4]];
    let facets = tessellate(
        &nodes,
        &diameters,
        &tets,
        &TessellationOptions::new(6.0).unwrap(),
    )
    .unwrap();
    (nodes, diameters, tets, facets)
}

#[test]
fn particles_vtu_holds_points_and_diameters() {
    let (nodes, diameters, _, _) = two_tets();
    let surface: Vec<f64> = diameters
        .iter()
        .map(|&d| if d == 0.0 { 1.0 } else { 0.0 })
        .collect();
    let path = out("particles.vtu");
    write_particles(&path, &nodes, &diameters, &[("surface", &surface)]).unwrap();
    let piece = read_back(&path);
    assert_eq!(piece.num_points(), 5);
    assert_eq!(piece.cells.num_cells(), 5);
    assert!(piece.cells.types.iter().all(|t| *t == CellType::Vertex));
    assert_eq!(array(&piece.data.point, "diameter"), (diameters, 1));
    assert_eq!(array(&piece.data.point, "surface"), (surface, 1));
    let points = piece.points.cast_into::<f64>().unwrap();
    assert_eq!(&points[3..6], &[20.0, 0.0, 0.0]);
}

#[test]
fn facets_vtu_holds_triangles_and_cell_data() {
    let (_, _, _, facets) = two_tets();
    assert_eq!(facets.len(), 24);
    let area: Vec<f64> = facets.iter().map(|f| f.projected_area).collect();
    let normals: Vec<f64> = facets.iter().flat_map(|f| [f.n.x, f.n.y, f.n.z]).collect();
    let path = out("facets.vtu");
    write_facets(
        &path,
        &facets,
        &[("projected_area", &area), ("n", &normals)],
    )
    .unwrap();
    let piece = read_back(&path);
    assert_eq!(piece.num_points(), 72);
    assert_eq!(piece.cells.num_cells(), 24);
    assert!(piece.cells.types.iter().all(|t| *t == CellType::Triangle));
    assert_eq!(array(&piece.data.cell, "projected_area"), (area, 1));
    assert_eq!(array(&piece.data.cell, "n"), (normals, 3));
    let points = piece.points.cast_into::<f64>().unwrap();
    let v = facets[5].vertices[2];
    assert_eq!(&points[3 * 17..3 * 18], &[v.x, v.y, v.z]);
}

#[test]
fn fibers_and_tetrahedra_vtu() {
    let fibers = vec![
        Fiber::new(Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)).unwrap(),
        Fiber::new(Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 0.0, 50.0)).unwrap(),
    ];
    let lengths: Vec<f64> = fibers.iter().map(|f| f.length).collect();
    let path = out("fibers.vtu");
    write_fibers(&path, &fibers, &[("length", &lengths)]).unwrap();
    let piece = read_back(&path);
    assert_eq!(piece.num_points(), 4);
    assert_eq!(piece.cells.num_cells(), 2);
    assert!(piece.cells.types.iter().all(|t| *t == CellType::Line));
    assert_eq!(array(&piece.data.cell, "length"), (lengths, 1));

    let (nodes, diameters, tets, _) = two_tets();
    let volume = vec![1.0, 2.0];
    let path = out("tets.vtu");
    write_tetrahedra(
        &path,
        &nodes,
        &tets,
        &[("diameter", &diameters)],
        &[("volume", &volume)],
    )
    .unwrap();
    let piece = read_back(&path);
    assert_eq!(piece.num_points(), 5);
    assert_eq!(piece.cells.num_cells(), 2);
    assert!(piece.cells.types.iter().all(|t| *t == CellType::Tetra));
    let (connectivity, offsets) = piece.cells.cell_verts.clone().into_xml();
    assert_eq!(connectivity, vec![0, 1, 2, 3, 1, 2, 3, 4]);
    assert_eq!(offsets, vec![4, 8]);
    assert_eq!(array(&piece.data.point, "diameter"), (diameters, 1));
    assert_eq!(array(&piece.data.cell, "volume"), (volume, 1));

    // Empty inputs give valid empty files.
    let path = out("no_fibers.vtu");
    write_fibers(&path, &[], &[]).unwrap();
    assert_eq!(read_back(&path).cells.num_cells(), 0);
}

#[test]
fn bad_arrays_and_indices_are_typed_errors() {
    let (nodes, _, tets, facets) = two_tets();
    let short = vec![1.0; 5];
    let err = write_facets(&out("bad.vtu"), &facets, &[("damage", &short)]).unwrap_err();
    assert!(
        matches!(&err, VtkError::Length { name, found: 5, count: 24, .. } if name == "damage"),
        "{err}"
    );
    assert!(err.to_string().contains("bad.vtu"));
    let ok = vec![0.0; 24];
    let err = write_facets(&out("bad.vtu"), &facets, &[("a", &ok), ("a", &ok)]).unwrap_err();
    assert!(matches!(err, VtkError::Name { .. }), "{err}");
    let err = write_facets(&out("bad.vtu"), &facets, &[("", &ok)]).unwrap_err();
    assert!(matches!(err, VtkError::Name { .. }), "{err}");
    let err = write_tetrahedra(&out("bad.vtu"), &nodes[..4], &tets, &[], &[]).unwrap_err();
    assert!(
        matches!(
            err,
            VtkError::Index {
                cell: 1,
                node: 4,
                nodes: 4,
                ..
            }
        ),
        "{err}"
    );
    let err = write_fibers(&PathBuf::from("/nonexistent-dir-ldpmf/x.vtu"), &[], &[]).unwrap_err();
    assert!(matches!(err, VtkError::Io { .. }), "{err}");
}

#[test]
fn pvd_collection_lists_files_and_times() {
    let (_, _, _, facets) = two_tets();
    let mut pvd = PvdCollection::new();
    for (k, t) in [0.0, 0.5e-3, 1.0e-3].iter().enumerate() {
        let name = format!("facets_{k:03}.vtu");
        let damage = vec![*t; facets.len()];
        write_facets(&out(&name), &facets, &[("damage", &damage)]).unwrap();
        pvd.push(*t, name);
    }
    let path = out("facets.pvd");
    pvd.write(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<?xml version=\"1.0\"?>"));
    assert!(text.contains("<VTKFile type=\"Collection\""));
    assert_eq!(text.matches("<DataSet ").count(), 3);
    assert!(text.contains("timestep=\"0.0005\" group=\"\" part=\"0\" file=\"facets_001.vtu\""));
    // Every referenced file exists and reads back.
    for line in text.lines().filter(|l| l.contains("<DataSet ")) {
        let file = line
            .split("file=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let piece = read_back(&out(file));
        assert_eq!(piece.cells.num_cells(), facets.len());
    }
    let mut bad = PvdCollection::new();
    bad.push(f64::NAN, "x.vtu");
    assert!(matches!(
        bad.write(&out("bad.pvd")),
        Err(VtkError::Time { entry: 0, .. })
    ));
}

//! VTU (VTK XML unstructured grid) writers for ParaView, via vtkio 0.6, and a PVD time-series
//! (collection) writer. Coordinates in mm.
//!
//! All writers take slices, not a meso-structure, so the generator and the solvers share them:
//! - [`write_particles`]: particle centres as vertex cells with point data `diameter` (mm);
//!   in ParaView apply a Glyph filter (sphere, scale by `diameter`, factor 1).
//! - [`write_facets`] (real triangles of the tessellation) / [`write_triangles`] (any
//!   triangles, e.g. the projected ones of [`crate::crossing::ProjectedFacet`]): triangle cells.
//! - [`write_fibers`] / [`write_lines`]: line cells.
//! - [`write_tetrahedra`]: tetra cells over shared nodes.
//! - [`write_points`]: any points with point data.
//! - [`PvdCollection`]: a `.pvd` file listing VTU files with their times (solver output).
//!
//! Data arrays are passed as `(name, values)` pairs. An array with one value per point / cell
//! is written as a scalar; one with three values per point / cell (x, y, z interleaved) as a
//! 3-component vector (e.g. the facet normal or a crack-opening vector). Names must be
//! non-empty, unique within the call, and free of `"`, `<`, `>`, `&`.
//!
//! Files are written uncompressed with base64-encoded little-endian binary arrays (vtkio's
//! XML writer); ParaView 5.x reads them directly.

use nalgebra::Point3;
use std::io::Write;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArrayBase, DataSet, ElementType,
    IOBuffer, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

use crate::fiber::Fiber;
use crate::tessellation::Facet;

/// A named data array: `(name, values)`, one or three values per point or cell.
pub type NamedArray<'a> = (&'a str, &'a [f64]);

/// Errors of the VTU / PVD writers; each names the file and what to fix.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    /// vtkio failed to serialise or write the file.
    #[error(
        "VTU file {path}: cannot write: {source}; check that the directory exists and is writable"
    )]
    Write {
        /// The file.
        path: PathBuf,
        /// The vtkio error.
        source: vtkio::Error,
    },
    /// An I/O error (PVD writer, file creation).
    #[error("file {path}: cannot write: {source}; check that the directory exists and is writable")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A data array has the wrong number of values.
    #[error(
        "VTU file {path}: {kind} data array `{name}` has {found} values; expected {count} (one per \
         {kind}) or {vector} (three per {kind})"
    )]
    Length {
        /// The file.
        path: PathBuf,
        /// "point" or "cell".
        kind: &'static str,
        /// The array name.
        name: String,
        /// Values given.
        found: usize,
        /// Number of points or cells.
        count: usize,
        /// Three times `count`.
        vector: usize,
    },
    /// A data array name is empty, duplicated or contains XML-special characters.
    #[error("VTU file {path}: data array name {name:?} is not usable: {reason}")]
    Name {
        /// The file.
        path: PathBuf,
        /// The name.
        name: String,
        /// Why.
        reason: &'static str,
    },
    /// A cell refers to a point index that does not exist.
    #[error(
        "VTU file {path}: cell {cell} refers to node {node} but there are {nodes} nodes; pass the node array the cells index"
    )]
    Index {
        /// The file.
        path: PathBuf,
        /// The cell.
        cell: usize,
        /// The bad node index.
        node: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// A time of a PVD collection is not finite.
    #[error("PVD file {path}: time {time} of entry {entry} is not finite; give finite times in s")]
    Time {
        /// The file.
        path: PathBuf,
        /// Entry index.
        entry: usize,
        /// The bad time.
        time: f64,
    },
}

/// Build the vtkio attributes of `arrays` for `count` points or cells.
fn attributes(
    path: &Path,
    kind: &'static str,
    count: usize,
    arrays: &[NamedArray<'_>],
    names: &mut Vec<String>,
) -> Result<Vec<Attribute>, VtkError> {
    let mut out = Vec::with_capacity(arrays.len());
    for (name, values) in arrays {
        check_name(path, name, names)?;
        let elem = if values.len() == count {
            ElementType::Scalars {
                num_comp: 1,
                lookup_table: None,
            }
        } else if values.len() == 3 * count {
            ElementType::Vectors
        } else {
            return Err(VtkError::Length {
                path: path.to_path_buf(),
                kind,
                name: (*name).to_string(),
                found: values.len(),
                count,
                vector: 3 * count,
            });
        };
        out.push(Attribute::DataArray(DataArrayBase {
            name: (*name).to_string(),
            elem,
            data: IOBuffer::F64(values.to_vec()),
        }));
    }
    Ok(out)
}

fn check_name(path: &Path, name: &str, names: &mut Vec<String>) -> Result<(), VtkError> {
    let bad = |reason| VtkError::Name {
        path: path.to_path_buf(),
        name: name.to_string(),
        reason,
    };
    if name.is_empty() {
        return Err(bad("empty; give each array a name"));
    }
    if name.contains(['"', '<', '>', '&']) {
        return Err(bad(
            "contains one of \" < > &; use letters, digits, _ and -",
        ));
    }
    if names.iter().any(|n| n == name) {
        return Err(bad("used twice in one file; names must be unique"));
    }
    names.push(name.to_string());
    Ok(())
}

/// Write an unstructured grid: `points` (mm), cells as `(type, vertex indices)` given by
/// `connectivity` (concatenated) and `offsets` (end of each cell), point and cell data.
fn write_grid(
    path: &Path,
    points: Vec<f64>,
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    types: Vec<CellType>,
    point_data: &[NamedArray<'_>],
    cell_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let mut names = Vec::new();
    let n_points = points.len() / 3;
    let point = attributes(path, "point", n_points, point_data, &mut names)?;
    let cell = attributes(path, "cell", types.len(), cell_data, &mut names)?;
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F64(points),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity,
                    offsets,
                },
                types,
            },
            data: Attributes { point, cell },
        }),
    };
    let io = |source| VtkError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    vtk.write_xml(&mut w).map_err(|source| VtkError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    w.flush().map_err(io)
}

fn flatten(points: impl Iterator<Item = Point3<f64>>) -> Vec<f64> {
    points.flat_map(|p| [p.x, p.y, p.z]).collect()
}

/// Write `points` (mm) as vertex cells with `point_data` (one or three values per point).
pub fn write_points(
    path: &Path,
    points: &[Point3<f64>],
    point_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let n = points.len() as u64;
    write_grid(
        path,
        flatten(points.iter().copied()),
        (0..n).collect(),
        (1..=n).collect(),
        vec![CellType::Vertex; points.len()],
        point_data,
        &[],
    )
}

/// Write particles: centres (mm) as vertex cells with point data `diameter` (mm) first, then
/// `point_data` (e.g. `surface` flags as 0/1, cell volume, mass).
pub fn write_particles(
    path: &Path,
    centres: &[Point3<f64>],
    diameters: &[f64],
    point_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let mut data = Vec::with_capacity(point_data.len() + 1);
    data.push(("diameter", diameters));
    data.extend_from_slice(point_data);
    write_points(path, centres, &data)
}

/// Write triangles (mm), three own points per triangle, with `cell_data` (one or three values
/// per triangle).
pub fn write_triangles(
    path: &Path,
    triangles: &[[Point3<f64>; 3]],
    cell_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let n = triangles.len() as u64;
    write_grid(
        path,
        flatten(triangles.iter().flatten().copied()),
        (0..3 * n).collect(),
        (1..=n).map(|k| 3 * k).collect(),
        vec![CellType::Triangle; triangles.len()],
        &[],
        cell_data,
    )
}

/// Write the real facet triangles (T, F, E) of the tessellation (formulation.md §1.5) with
/// `cell_data`, one or three values per facet (area, projected area, crack opening, damage,
/// normal n, ...).
pub fn write_facets(
    path: &Path,
    facets: &[Facet],
    cell_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let triangles: Vec<[Point3<f64>; 3]> = facets.iter().map(|f| f.vertices).collect();
    write_triangles(path, &triangles, cell_data)
}

/// Write segments (mm) as line cells, two own points per segment, with `cell_data`.
pub fn write_lines(
    path: &Path,
    segments: &[[Point3<f64>; 2]],
    cell_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let n = segments.len() as u64;
    write_grid(
        path,
        flatten(segments.iter().flatten().copied()),
        (0..2 * n).collect(),
        (1..=n).map(|k| 2 * k).collect(),
        vec![CellType::Line; segments.len()],
        &[],
        cell_data,
    )
}

/// Write fibers as line cells with `cell_data` (one or three values per fiber, e.g. length,
/// number of crossings, broken flag).
pub fn write_fibers(
    path: &Path,
    fibers: &[Fiber],
    cell_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let segments: Vec<[Point3<f64>; 2]> = fibers.iter().map(|f| [f.a, f.b]).collect();
    write_lines(path, &segments, cell_data)
}

/// Write tetrahedra over shared `nodes` (mm): `tets` are node indices, `point_data` one or
/// three values per node, `cell_data` per tetrahedron. A node index out of range is
/// [`VtkError::Index`].
pub fn write_tetrahedra(
    path: &Path,
    nodes: &[Point3<f64>],
    tets: &[[usize; 4]],
    point_data: &[NamedArray<'_>],
    cell_data: &[NamedArray<'_>],
) -> Result<(), VtkError> {
    let mut connectivity = Vec::with_capacity(4 * tets.len());
    for (cell, tet) in tets.iter().enumerate() {
        for &node in tet {
            if node >= nodes.len() {
                return Err(VtkError::Index {
                    path: path.to_path_buf(),
                    cell,
                    node,
                    nodes: nodes.len(),
                });
            }
            connectivity.push(node as u64);
        }
    }
    write_grid(
        path,
        flatten(nodes.iter().copied()),
        connectivity,
        (1..=tets.len() as u64).map(|k| 4 * k).collect(),
        vec![CellType::Tetra; tets.len()],
        point_data,
        cell_data,
    )
}

/// One entry of a PVD collection: a VTU file at a time (s), optionally one part of several.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Time, s (or any monotone load parameter).
    pub time: f64,
    /// Part number (0 when each time has one file; e.g. 0 facets, 1 particles).
    pub part: usize,
    /// The VTU file, as written into the PVD: relative paths are relative to the PVD file.
    pub file: PathBuf,
}

/// A ParaView time series: a `.pvd` collection of VTU files with their times.
///
/// ```
/// use ldpmf_geometry::fiber::Fiber;
/// use ldpmf_geometry::vtk::{PvdCollection, write_fibers};
/// use nalgebra::Point3;
///
/// let dir = std::env::temp_dir().join("ldpmf_pvd_doc");
/// std::fs::create_dir_all(&dir).unwrap();
/// let fibers = [Fiber::new(Point3::origin(), Point3::new(0.0, 0.0, 50.0)).unwrap()];
/// let mut pvd = PvdCollection::new();
/// for (k, t) in [0.0, 1e-3].iter().enumerate() {
///     let name = format!("fibers_{k:05}.vtu");
///     let force = [1000.0 * t];
///     write_fibers(&dir.join(&name), &fibers, &[("force_N", &force)]).unwrap();
///     pvd.push(*t, name);
/// }
/// pvd.write(&dir.join("fibers.pvd")).unwrap();
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PvdCollection {
    /// The entries, in the order they are written.
    pub entries: Vec<PvdEntry>,
}

impl PvdCollection {
    /// An empty collection.
    pub fn new() -> PvdCollection {
        PvdCollection::default()
    }

    /// Add `file` (relative to the PVD file) at `time` (s), part 0.
    pub fn push(&mut self, time: f64, file: impl Into<PathBuf>) {
        self.push_part(time, 0, file);
    }

    /// Add `file` at `time` (s) as part `part`.
    pub fn push_part(&mut self, time: f64, part: usize, file: impl Into<PathBuf>) {
        self.entries.push(PvdEntry {
            time,
            part,
            file: file.into(),
        });
    }

    /// Write the `.pvd` XML file (VTKFile type="Collection"). Times must be finite.
    pub fn write(&self, path: &Path) -> Result<(), VtkError> {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (entry, e) in self.entries.iter().enumerate() {
            if !e.time.is_finite() {
                return Err(VtkError::Time {
                    path: path.to_path_buf(),
                    entry,
                    time: e.time,
                });
            }
            // Forward slashes so that the collection is portable.
            let file = e.file.to_string_lossy().replace('\\', "/");
            s.push_str(&format!(
                "    <DataSet timestep=\"{:?}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
                e.time,
                e.part,
                xml_escape(&file)
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        std::fs::write(path, s).map_err(|source| VtkError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

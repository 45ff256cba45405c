//! Readers for the Chrono Workbench mesh files (`<prefix>-data-<kind>.dat`).
//!
//! Formats as documented in the `//` header of every file and in the cross-code benchmark
//! README (`ldpm-crosscode/README.md`, "Workbench file formats"); all indices are zero-based
//! and all lengths are mm:
//!
//! | file | one row |
//! |---|---|
//! | `-data-nodes.dat` | `X Y Z` |
//! | `-data-particles.dat` | `n x y z d` (d = 0 for surface and vertex nodes) |
//! | `-data-tets.dat` | four node indices |
//! | `-data-facets.dat` | `Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF` |
//! | `-data-facetsVertices.dat` | `X Y Z` (three rows per facet) |
//! | `-data-faceFacets.dat` | `n x1 y1 z1 x2 y2 z2 x3 y3 z3` |
//!
//! Lines that are blank or start with `//` or `#` are skipped. Every malformed line is a
//! [`WorkbenchError`] naming the file, the line, what was expected and what was found.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};

/// Error of the Workbench readers: names the file, the line (1-based, as an editor shows it),
/// the field, the bad value and how to fix it.
#[derive(Debug, thiserror::Error)]
pub enum WorkbenchError {
    /// The file could not be opened or read.
    #[error(
        "cannot read Workbench file `{path}`: {source}. Fix: check the folder and the prefix \
         (files are named <prefix>-data-<kind>.dat)"
    )]
    Io {
        /// File that failed.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A data line has the wrong number of columns.
    #[error(
        "{path}:{line}: expected {expected} columns `{layout}`, found {found}: `{text}`. Fix: \
         write one row per line with exactly these columns, or comment the line out with `//`"
    )]
    ColumnCount {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Column layout of a row of this file.
        layout: &'static str,
        /// Expected number of columns.
        expected: usize,
        /// Number of columns found.
        found: usize,
        /// The offending line.
        text: String,
    },
    /// A column does not hold the kind of value it must hold.
    #[error(
        "{path}:{line}: column {column} (`{field}`) must be {expected}, found `{found}`. Fix: \
         correct this value"
    )]
    BadValue {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Column number, 1-based.
        column: usize,
        /// Name of the field in the Workbench layout.
        field: &'static str,
        /// What the value must be.
        expected: &'static str,
        /// The text found.
        found: String,
    },
    /// An index refers to a row that does not exist.
    #[error(
        "{path}:{line}: `{field}` = {index} is out of range: there are only {len} {target} \
         (zero-based indices 0..{len}). Fix: check that the files belong to the same mesh"
    )]
    IndexOutOfRange {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Name of the index field.
        field: &'static str,
        /// The index found.
        index: usize,
        /// Number of rows it indexes into.
        len: usize,
        /// What it indexes ("nodes", "facet vertices", ...).
        target: &'static str,
    },
    /// The particle rows are not listed in node order.
    #[error(
        "{path}:{line}: particle node index `n` = {found}, expected {expected} (particles must \
         be listed once per node, in node order). Fix: regenerate or sort the particle file"
    )]
    ParticleOrder {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Expected node index (the row number).
        expected: usize,
        /// Index found.
        found: usize,
    },
    /// Two files of one mesh disagree in their number of rows.
    #[error(
        "`{path}` has {found} {what}, but {expected} were expected from `{other}`. Fix: check \
         that all files of the mesh come from the same Workbench run"
    )]
    CountMismatch {
        /// File with the unexpected count.
        path: PathBuf,
        /// File the expectation comes from.
        other: PathBuf,
        /// What is counted.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Count found.
        found: usize,
    },
    /// A particle centre is not at its node.
    #[error(
        "{path}:{line}: particle {node} is at ({x}, {y}, {z}) mm, {distance:.3e} mm away from \
         node {node} of `{nodes}`. Fix: check that the particle and node files belong to the \
         same mesh"
    )]
    ParticleNotAtNode {
        /// Particle file.
        path: PathBuf,
        /// Nodes file.
        nodes: PathBuf,
        /// Line number in the particle file, 1-based.
        line: usize,
        /// Node index.
        node: usize,
        /// Particle x, mm.
        x: f64,
        /// Particle y, mm.
        y: f64,
        /// Particle z, mm.
        z: f64,
        /// Distance between particle centre and node, mm.
        distance: f64,
    },
    /// No (or more than one) `*-data-nodes.dat` file in a folder.
    #[error(
        "found {found} files named `<prefix>-data-nodes.dat` in `{dir}`, expected exactly one. \
         Fix: give the prefix explicitly"
    )]
    Prefix {
        /// Folder searched.
        dir: PathBuf,
        /// Number of candidate files.
        found: usize,
    },
}

/// One row of `-data-particles.dat`: the particle of node `node`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Node index `n` (zero-based).
    pub node: usize,
    /// Centre, mm.
    pub position: Point3<f64>,
    /// Diameter `d`, mm; 0 for surface and vertex nodes (not aggregate centres).
    pub diameter: f64,
}

/// One row of `-data-facets.dat` (benchmark README, "Workbench file formats").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkbenchFacet {
    /// Owning tetrahedron `Tet`.
    pub tet: usize,
    /// Rows `IDx IDy IDz` of `-data-facetsVertices.dat` holding the triangle (T, F, E).
    pub vertex_ids: [usize; 3],
    /// `Vol`: volume of the two sub-tetrahedra (x_I, facet) and (x_J, facet), mm^3.
    pub sub_volume: f64,
    /// `pArea`: projected facet area, mm^2.
    pub projected_area: f64,
    /// `cx cy cz`: centroid of the (real) triangle, mm.
    pub centroid: Point3<f64>,
    /// `px py pz`: normal direction n (along the edge I -> J).
    pub n: Vector3<f64>,
    /// `qx qy qz`: first tangential direction m.
    pub m: Vector3<f64>,
    /// `sx sy sz`: second tangential direction l.
    pub l: Vector3<f64>,
    /// `mF`: material flag.
    pub material_flag: i64,
}

/// One row of `-data-faceFacets.dat`: a triangle of the specimen surface belonging to the cell
/// of node `node`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceFacet {
    /// Node index `n` (zero-based) whose cell the surface triangle closes.
    pub node: usize,
    /// The three vertices, mm.
    pub vertices: [Point3<f64>; 3],
}

/// The kinds of Workbench files, with their file-name suffix and row layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorkbenchFile {
    /// `-data-nodes.dat`.
    Nodes,
    /// `-data-particles.dat`.
    Particles,
    /// `-data-tets.dat`.
    Tets,
    /// `-data-facets.dat`.
    Facets,
    /// `-data-facetsVertices.dat`.
    FacetVertices,
    /// `-data-faceFacets.dat`.
    FaceFacets,
}

impl WorkbenchFile {
    /// File-name suffix after the prefix, e.g. `-data-nodes.dat`.
    pub fn suffix(self) -> &'static str {
        match self {
            Self::Nodes => "-data-nodes.dat",
            Self::Particles => "-data-particles.dat",
            Self::Tets => "-data-tets.dat",
            Self::Facets => "-data-facets.dat",
            Self::FacetVertices => "-data-facetsVertices.dat",
            Self::FaceFacets => "-data-faceFacets.dat",
        }
    }

    /// Path of this file of the mesh `prefix` in `dir`.
    pub fn path(self, dir: &Path, prefix: &str) -> PathBuf {
        dir.join(format!("{prefix}{}", self.suffix()))
    }
}

/// A Workbench mesh: nodes, per-node particle diameters, tetrahedra, and the optional facet
/// files (absent for the specimen meshes of the cross-code benchmark).
#[derive(Debug, Clone, PartialEq)]
pub struct WorkbenchMesh {
    /// Node positions (`-data-nodes.dat`), mm.
    pub nodes: Vec<Point3<f64>>,
    /// Particle diameter per node (`-data-particles.dat` column `d`), mm; 0 for surface nodes.
    pub diameters: Vec<f64>,
    /// Tetrahedra, four zero-based node indices each.
    pub tets: Vec<[usize; 4]>,
    /// Facet rows of `-data-facets.dat`, if the file exists.
    pub facets: Option<Vec<WorkbenchFacet>>,
    /// Facet vertices of `-data-facetsVertices.dat`, if the file exists, mm.
    pub facet_vertices: Option<Vec<Point3<f64>>>,
    /// Surface triangles of `-data-faceFacets.dat`, if the file exists.
    pub face_facets: Option<Vec<FaceFacet>>,
}

/// Largest distance, mm, accepted between a particle centre and its node, relative to
/// (1 + the largest coordinate magnitude): the node file is printed with 10 significant
/// digits, the particle file with 17.
const PARTICLE_NODE_TOLERANCE: f64 = 1e-7;

impl WorkbenchMesh {
    /// Reads the mesh `prefix` in `dir`: `nodes`, `particles` and `tets` must exist; `facets`,
    /// `facetsVertices` and `faceFacets` are read when present. Checks that there is one particle
    /// per node at the node's position, that tet and facet indices are in range and that there
    /// are 12 facets per tet.
    pub fn read(dir: &Path, prefix: &str) -> Result<Self, WorkbenchError> {
        let nodes_path = WorkbenchFile::Nodes.path(dir, prefix);
        let particles_path = WorkbenchFile::Particles.path(dir, prefix);
        let tets_path = WorkbenchFile::Tets.path(dir, prefix);
        let nodes = read_nodes(&nodes_path)?;
        let particles = read_particles_with_lines(&particles_path)?;
        if particles.len() != nodes.len() {
            return Err(WorkbenchError::CountMismatch {
                path: particles_path,
                other: nodes_path,
                what: "particles",
                expected: nodes.len(),
                found: particles.len(),
            });
        }
        check_particles_at_nodes(&particles_path, &nodes_path, &particles, &nodes)?;
        let diameters = particles.iter().map(|(_, p)| p.diameter).collect();
        let tets = read_tets(&tets_path, nodes.len())?;

        let facets_path = WorkbenchFile::Facets.path(dir, prefix);
        let vertices_path = WorkbenchFile::FacetVertices.path(dir, prefix);
        let face_path = WorkbenchFile::FaceFacets.path(dir, prefix);
        let facet_vertices = if vertices_path.is_file() {
            Some(read_facet_vertices(&vertices_path)?)
        } else {
            None
        };
        let facets = if facets_path.is_file() {
            let n_vertices = facet_vertices.as_ref().map(Vec::len);
            let rows = read_facets(&facets_path, tets.len(), n_vertices)?;
            if rows.len() != 12 * tets.len() {
                return Err(WorkbenchError::CountMismatch {
                    path: facets_path,
                    other: tets_path,
                    what: "facets (12 per tetrahedron)",
                    expected: 12 * tets.len(),
                    found: rows.len(),
                });
            }
            Some(rows)
        } else {
            None
        };
        let face_facets = if face_path.is_file() {
            Some(read_face_facets(&face_path, nodes.len())?)
        } else {
            None
        };
        Ok(Self {
            nodes,
            diameters,
            tets,
            facets,
            facet_vertices,
            face_facets,
        })
    }

    /// Reads the single mesh in `dir`, finding its prefix with [`find_prefix`].
    pub fn read_dir(dir: &Path) -> Result<Self, WorkbenchError> {
        let prefix = find_prefix(dir)?;
        Self::read(dir, &prefix)
    }
}

/// The prefix of the only `<prefix>-data-nodes.dat` file in `dir`.
pub fn find_prefix(dir: &Path) -> Result<String, WorkbenchError> {
    let entries = std::fs::read_dir(dir).map_err(|source| WorkbenchError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let suffix = WorkbenchFile::Nodes.suffix();
    let mut found: Vec<String> = entries
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|name| name.strip_suffix(suffix).map(str::to_owned))
        .collect();
    if found.len() == 1 {
        Ok(found.remove(0))
    } else {
        Err(WorkbenchError::Prefix {
            dir: dir.to_path_buf(),
            found: found.len(),
        })
    }
}

fn check_particles_at_nodes(
    particles_path: &Path,
    nodes_path: &Path,
    particles: &[(usize, Particle)],
    nodes: &[Point3<f64>],
) -> Result<(), WorkbenchError> {
    let scale = nodes
        .iter()
        .flat_map(|p| p.coords.iter().map(|c| c.abs()))
        .fold(0.0_f64, f64::max);
    let tol = PARTICLE_NODE_TOLERANCE * (1.0 + scale);
    for (line, p) in particles {
        let distance = (p.position - nodes[p.node]).norm();
        if distance.is_nan() || distance > tol {
            return Err(WorkbenchError::ParticleNotAtNode {
                path: particles_path.to_path_buf(),
                nodes: nodes_path.to_path_buf(),
                line: *line,
                node: p.node,
                x: p.position.x,
                y: p.position.y,
                z: p.position.z,
                distance,
            });
        }
    }
    Ok(())
}

/// The data lines of a file, comments and blanks skipped.
struct Rows<'a> {
    path: &'a Path,
    layout: &'static str,
    fields: &'static [&'static str],
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
}

/// One data line split into columns.
struct Row<'a> {
    path: &'a Path,
    /// Line number, 1-based.
    line: usize,
    fields: &'static [&'static str],
    cols: Vec<&'a str>,
}

impl<'a> Rows<'a> {
    fn next_row(&mut self) -> Option<Result<Row<'a>, WorkbenchError>> {
        for (k, raw) in self.lines.by_ref() {
            let text = raw.trim();
            if text.is_empty() || text.starts_with("//") || text.starts_with('#') {
                continue;
            }
            let cols: Vec<&str> = text.split_whitespace().collect();
            if cols.len() != self.fields.len() {
                return Some(Err(WorkbenchError::ColumnCount {
                    path: self.path.to_path_buf(),
                    line: k + 1,
                    layout: self.layout,
                    expected: self.fields.len(),
                    found: cols.len(),
                    text: text.to_owned(),
                }));
            }
            return Some(Ok(Row {
                path: self.path,
                line: k + 1,
                fields: self.fields,
                cols,
            }));
        }
        None
    }
}

impl Row<'_> {
    fn bad(&self, column: usize, expected: &'static str, found: &str) -> WorkbenchError {
        WorkbenchError::BadValue {
            path: self.path.to_path_buf(),
            line: self.line,
            column: column + 1,
            field: self.fields[column],
            expected,
            found: found.to_owned(),
        }
    }

    fn real(&self, column: usize) -> Result<f64, WorkbenchError> {
        let text = self.cols[column];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.bad(column, "a finite number", text)),
        }
    }

    fn index(&self, column: usize) -> Result<usize, WorkbenchError> {
        let text = self.cols[column];
        text.parse::<usize>()
            .map_err(|_| self.bad(column, "a non-negative integer index", text))
    }

    fn index_below(
        &self,
        column: usize,
        len: usize,
        target: &'static str,
    ) -> Result<usize, WorkbenchError> {
        let index = self.index(column)?;
        if index >= len {
            return Err(WorkbenchError::IndexOutOfRange {
                path: self.path.to_path_buf(),
                line: self.line,
                field: self.fields[column],
                index,
                len,
                target,
            });
        }
        Ok(index)
    }

    fn point(&self, column: usize) -> Result<Point3<f64>, WorkbenchError> {
        Ok(Point3::new(
            self.real(column)?,
            self.real(column + 1)?,
            self.real(column + 2)?,
        ))
    }
}

fn read_text(path: &Path) -> Result<String, WorkbenchError> {
    std::fs::read_to_string(path).map_err(|source| WorkbenchError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn rows<'a>(
    path: &'a Path,
    text: &'a str,
    layout: &'static str,
    fields: &'static [&'static str],
) -> Rows<'a> {
    Rows {
        path,
        layout,
        fields,
        lines: text.lines().enumerate(),
    }
}

const XYZ: &[&str] = &["X", "Y", "Z"];

/// Reads a file of `X Y Z` rows (`-data-nodes.dat`, `-data-facetsVertices.dat`), mm.
fn read_points(path: &Path) -> Result<Vec<Point3<f64>>, WorkbenchError> {
    let text = read_text(path)?;
    let mut rows = rows(path, &text, "X Y Z", XYZ);
    let mut out = Vec::new();
    while let Some(row) = rows.next_row() {
        out.push(row?.point(0)?);
    }
    Ok(out)
}

/// Reads `-data-nodes.dat` (`X Y Z` per node), mm.
pub fn read_nodes(path: &Path) -> Result<Vec<Point3<f64>>, WorkbenchError> {
    read_points(path)
}

/// Reads `-data-facetsVertices.dat` (`X Y Z`, three rows per facet: T, F, E), mm.
pub fn read_facet_vertices(path: &Path) -> Result<Vec<Point3<f64>>, WorkbenchError> {
    read_points(path)
}

/// Reads `-data-particles.dat` (`n x y z d`). Rows must be in node order (`n` = row number)
/// and `d` must be >= 0. Returns each particle with the 1-based line it was read from.
fn read_particles_with_lines(path: &Path) -> Result<Vec<(usize, Particle)>, WorkbenchError> {
    const FIELDS: &[&str] = &["n", "x", "y", "z", "d"];
    let text = read_text(path)?;
    let mut rows = rows(path, &text, "n x y z d", FIELDS);
    let mut out = Vec::new();
    while let Some(row) = rows.next_row() {
        let row = row?;
        let node = row.index(0)?;
        if node != out.len() {
            return Err(WorkbenchError::ParticleOrder {
                path: path.to_path_buf(),
                line: row.line,
                expected: out.len(),
                found: node,
            });
        }
        let position = row.point(1)?;
        let diameter = row.real(4)?;
        if diameter < 0.0 {
            return Err(row.bad(4, "a diameter >= 0 mm", row.cols[4]));
        }
        out.push((
            row.line,
            Particle {
                node,
                position,
                diameter,
            },
        ));
    }
    Ok(out)
}

/// Reads `-data-particles.dat` (`n x y z d`, mm). Rows must be listed in node order
/// (`n` = 0, 1, 2, ...); `d` >= 0 (0 for surface nodes).
pub fn read_particles(path: &Path) -> Result<Vec<Particle>, WorkbenchError> {
    Ok(read_particles_with_lines(path)?
        .into_iter()
        .map(|(_, p)| p)
        .collect())
}

/// Reads `-data-tets.dat` (four zero-based node indices per row); every index must be below
/// `n_nodes`.
pub fn read_tets(path: &Path, n_nodes: usize) -> Result<Vec<[usize; 4]>, WorkbenchError> {
    const FIELDS: &[&str] = &["Node 1", "Node 2", "Node 3", "Node 4"];
    let text = read_text(path)?;
    let mut rows = rows(path, &text, "Node1 Node2 Node3 Node4", FIELDS);
    let mut out = Vec::new();
    while let Some(row) = rows.next_row() {
        let row = row?;
        out.push([
            row.index_below(0, n_nodes, "nodes")?,
            row.index_below(1, n_nodes, "nodes")?,
            row.index_below(2, n_nodes, "nodes")?,
            row.index_below(3, n_nodes, "nodes")?,
        ]);
    }
    Ok(out)
}

/// Reads `-data-faceFacets.dat` (`n x1 y1 z1 x2 y2 z2 x3 y3 z3`, mm); `n` must be below
/// `n_nodes`.
pub fn read_face_facets(path: &Path, n_nodes: usize) -> Result<Vec<FaceFacet>, WorkbenchError> {
    const FIELDS: &[&str] = &["n", "x1", "y1", "z1", "x2", "y2", "z2", "x3", "y3", "z3"];
    let text = read_text(path)?;
    let mut rows = rows(path, &text, "n x1 y1 z1 x2 y2 z2 x3 y3 z3", FIELDS);
    let mut out = Vec::new();
    while let Some(row) = rows.next_row() {
        let row = row?;
        out.push(FaceFacet {
            node: row.index_below(0, n_nodes, "nodes")?,
            vertices: [row.point(1)?, row.point(4)?, row.point(7)?],
        });
    }
    Ok(out)
}

/// Reads `-data-facets.dat` (`Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF`).
/// `Tet` must be below `n_tets`; `IDx..IDz` below `n_vertices` when that is known (the
/// `-data-facetsVertices.dat` row count).
pub fn read_facets(
    path: &Path,
    n_tets: usize,
    n_vertices: Option<usize>,
) -> Result<Vec<WorkbenchFacet>, WorkbenchError> {
    const FIELDS: &[&str] = &[
        "Tet", "IDx", "IDy", "IDz", "Vol", "pArea", "cx", "cy", "cz", "px", "py", "pz", "qx", "qy",
        "qz", "sx", "sy", "sz", "mF",
    ];
    const LAYOUT: &str = "Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF";
    let text = read_text(path)?;
    let mut rows = rows(path, &text, LAYOUT, FIELDS);
    let mut out = Vec::new();
    while let Some(row) = rows.next_row() {
        let row = row?;
        let vertex_ids = match n_vertices {
            Some(n) => [
                row.index_below(1, n, "facet vertices")?,
                row.index_below(2, n, "facet vertices")?,
                row.index_below(3, n, "facet vertices")?,
            ],
            None => [row.index(1)?, row.index(2)?, row.index(3)?],
        };
        let flag_text = row.cols[18];
        let material_flag = flag_text
            .parse::<i64>()
            .map_err(|_| row.bad(18, "an integer material flag", flag_text))?;
        out.push(WorkbenchFacet {
            tet: row.index_below(0, n_tets, "tetrahedra")?,
            vertex_ids,
            sub_volume: row.real(4)?,
            projected_area: row.real(5)?,
            centroid: row.point(6)?,
            n: row.point(9)?.coords,
            m: row.point(12)?.coords,
            l: row.point(15)?.coords,
            material_flag,
        });
    }
    Ok(out)
}

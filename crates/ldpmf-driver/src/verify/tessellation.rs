//! Verification of the 12-facet tessellation (formulation.md §1.5) and of the cells
//! (§1.6) against the cross-code benchmark (`ldpm-crosscode/README.md`).
//!
//! - Single tetrahedra (regular, irregular): our facets, computed from the Workbench nodes,
//!   particles and tets, reproduce every row of `-data-facets.dat` and
//!   `-data-facetsVertices.dat`. Error measure: position differences (vertices, centroid) over
//!   the tet's mean edge length, unit-vector differences (n) as they are, areas and volumes
//!   relative to the value itself; the tangential frame (q, s of the file) may differ from
//!   ours by an in-plane rotation, so the check is that q, s are orthonormal with our n.
//!   Tolerance [`SINGLE_TET_TOLERANCE`].
//! - Specimen meshes (tpb, uc-fixed, dogbone, uniaxial-strain: nodes, particles, tets only):
//!   sum of cell volumes vs sum of tet volumes within [`CELL_VOLUME_TOLERANCE`], and no facet
//!   with non-positive projected area. The tessellation is timed on one thread and on the
//!   current rayon pool, and the two results must be bit-identical.
//! - Node mass matrices of the single tets against the Abaqus/Chrono 24x24 mass matrices
//!   (`single-tet/*/matrices/mass_*.csv`, printed with 6 digits): [`compare_mass_matrix`].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use ldpmf_geometry::cell::{CellError, cell_properties, node_masses};
use ldpmf_geometry::tessellation::{
    Facet, TangentialFrame, TessellationError, TessellationOptions, apply_frames, tessellate,
    tet_volumes,
};
use ldpmf_geometry::workbench::{WorkbenchError, WorkbenchMesh, find_prefix};

/// Largest accepted error of the single-tet facet comparison (formulation.md §1.5 reproduces
/// the files to about 5e-10, their printed precision).
pub const SINGLE_TET_TOLERANCE: f64 = 1e-8;
/// Largest accepted |sum of cell volumes - sum of tet volumes| / sum of tet volumes.
pub const CELL_VOLUME_TOLERANCE: f64 = 1e-9;
/// Largest accepted error of the node mass matrix against the benchmark matrices (printed with
/// 6 significant digits), relative to the largest entry of the same kind (mass, static moment,
/// inertia).
pub const MASS_MATRIX_TOLERANCE: f64 = 1e-5;

/// The two single-tet geometries: (name, Workbench prefix).
pub const SINGLE_TET_GEOMETRIES: [(&str, &str); 2] = [
    ("regular", "LDPM_debugRegTet"),
    ("irregular", "LDPM_debugIrregTet"),
];
/// The specimen meshes of the benchmark (folder names; the mesh is in `<name>/mesh/`).
pub const SPECIMEN_MESHES: [&str; 4] = ["tpb", "uc-fixed", "dogbone", "uniaxial-strain"];
/// Density of the single-tet benchmark, t/mm^3 (README "Material parameters": 2400 kg/m^3).
pub const SINGLE_TET_DENSITY: f64 = 2.4e-9;

/// Error of the tessellation verification.
#[derive(Debug, thiserror::Error)]
pub enum TessellationVerifyError {
    /// Reading a Workbench file failed.
    #[error(transparent)]
    Workbench(#[from] WorkbenchError),
    /// The tessellation failed.
    #[error(transparent)]
    Tessellation(#[from] TessellationError),
    /// The cell computation failed.
    #[error(transparent)]
    Cell(#[from] CellError),
    /// A reference file is missing or malformed.
    #[error("{path}: {message}")]
    Reference {
        /// File.
        path: PathBuf,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A rayon thread pool could not be built.
    #[error("cannot build a rayon thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// Writing the table failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Result of the facet comparison on one single-tet geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct SingleTetCheck {
    /// Geometry name (`regular`, `irregular`).
    pub mesh: String,
    /// Number of facets compared.
    pub facets: usize,
    /// Largest error over all compared quantities (see the module doc).
    pub max_rel_err: f64,
    /// Which quantity of which facet gave `max_rel_err` (`facet 3 pArea`, 1-based facet).
    pub worst: String,
    /// Largest deviation of the file's frames from orthonormality with our n.
    pub max_frame_err: f64,
}

/// Result of the cell-volume check of one specimen mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecimenCheck {
    /// Mesh name (benchmark folder).
    pub mesh: String,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of tetrahedra.
    pub tets: usize,
    /// Number of facets (12 per tet).
    pub facets: usize,
    /// Inferred d0 (smallest nonzero particle diameter), mm.
    pub d0: f64,
    /// Sum of all cell volumes, mm^3.
    pub cell_volume: f64,
    /// Sum of all tet volumes, mm^3.
    pub tet_volume: f64,
    /// |cell_volume - tet_volume| / tet_volume.
    pub max_rel_err: f64,
    /// Largest |sum of the 12 sub-volumes - tet volume| / tet volume over the tets.
    pub max_tet_rel_err: f64,
    /// Number of tets whose 12 sub-volumes miss the tet volume by more than
    /// [`CELL_VOLUME_TOLERANCE`] (relative): tets where the Workbench construction makes
    /// sub-tetrahedra overlap (particle spheres larger than the edges).
    pub tets_over: usize,
    /// Number of facets with projected area <= 0.
    pub non_positive_areas: usize,
    /// Tessellation wall time on one thread, s.
    pub seconds_one_thread: f64,
    /// Tessellation wall time on the current rayon pool, s.
    pub seconds_pool: f64,
    /// Threads of the current rayon pool.
    pub pool_threads: usize,
    /// Are the 1-thread and pool results bit-identical?
    pub identical_across_threads: bool,
}

/// All results of the verification.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TessellationReport {
    /// The single-tet facet comparisons.
    pub single_tet: Vec<SingleTetCheck>,
    /// The specimen cell-volume checks.
    pub specimens: Vec<SpecimenCheck>,
    /// Node mass matrices vs the benchmark: (geometry, code, error), see
    /// [`compare_mass_matrix`].
    pub mass_matrices: Vec<(String, String, f64)>,
}

/// Records `value` if it is the largest error so far (NaN counts as infinitely large).
fn track(max: &mut f64, worst: &mut String, value: f64, what: impl FnOnce() -> String) {
    let value = if value.is_nan() { f64::INFINITY } else { value };
    if value > *max {
        *max = value;
        *worst = what();
    }
}

/// Compares our tessellation of the single-tet mesh `prefix` in `dir` with its
/// `-data-facets.dat` and `-data-facetsVertices.dat` (see the module doc for the measure).
pub fn check_single_tet(
    dir: &Path,
    prefix: &str,
    name: &str,
) -> Result<SingleTetCheck, TessellationVerifyError> {
    let mesh = WorkbenchMesh::read(dir, prefix)?;
    let missing = |kind: &str| TessellationVerifyError::Reference {
        path: dir.join(format!("{prefix}-data-{kind}.dat")),
        message: "file missing: the single-tet check needs the Workbench facet files".into(),
    };
    let rows = mesh.facets.as_ref().ok_or_else(|| missing("facets"))?;
    let vertices = mesh
        .facet_vertices
        .as_ref()
        .ok_or_else(|| missing("facetsVertices"))?;
    let options = TessellationOptions::from_diameters(&mesh.diameters)?;
    let ours = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &options)?;

    let mut max = 0.0;
    let mut worst = String::from("-");
    let mut max_frame: f64 = 0.0;
    for (k, (f, row)) in ours.iter().zip(rows).enumerate() {
        let t = mesh.tets[f.tet];
        let mut sum = 0.0;
        for a in 0..4 {
            for b in a + 1..4 {
                sum += (mesh.nodes[t[b]] - mesh.nodes[t[a]]).norm();
            }
        }
        let scale = sum / 6.0;
        let id = k + 1;
        if row.tet != f.tet {
            track(&mut max, &mut worst, f64::INFINITY, || {
                format!("facet {id} Tet index")
            });
        }
        for (v, name) in ["T", "F", "E"].iter().enumerate() {
            let d = (vertices[row.vertex_ids[v]] - f.vertices[v]).norm() / scale;
            track(&mut max, &mut worst, d, || {
                format!("facet {id} vertex {name}")
            });
        }
        let d = (row.centroid - f.centroid).norm() / scale;
        track(&mut max, &mut worst, d, || format!("facet {id} centroid"));
        let d = (row.n - f.n).norm();
        track(&mut max, &mut worst, d, || format!("facet {id} n"));
        let d = (row.projected_area - f.projected_area).abs() / row.projected_area.abs();
        track(&mut max, &mut worst, d, || format!("facet {id} pArea"));
        let d = (row.sub_volume - f.sub_volume).abs() / row.sub_volume.abs();
        track(&mut max, &mut worst, d, || format!("facet {id} Vol"));
        // Frame: q, s orthonormal with our n (same plane), right-handed.
        for e in [
            row.m.dot(&f.n),
            row.l.dot(&f.n),
            row.m.dot(&row.l),
            row.m.norm() - 1.0,
            row.l.norm() - 1.0,
            row.l.dot(&f.n.cross(&row.m)) - 1.0,
        ] {
            max_frame = max_frame.max(e.abs());
        }
        // Our own frame must be orthonormal too.
        let own = [
            f.m.dot(&f.n),
            f.l.dot(&f.n),
            f.m.dot(&f.l),
            f.m.norm() - 1.0,
        ];
        for e in own {
            max_frame = max_frame.max(e.abs());
        }
    }
    track(&mut max, &mut worst, max_frame, || {
        "frame q, s vs our n".into()
    });
    // The file's frames must be accepted by `apply_frames`.
    let mut with_file_frames = ours.clone();
    let frames: Vec<TangentialFrame> = rows
        .iter()
        .map(|r| TangentialFrame { m: r.m, l: r.l })
        .collect();
    apply_frames(&mut with_file_frames, &frames, SINGLE_TET_TOLERANCE)?;
    if rows.len() != ours.len() {
        max = f64::INFINITY;
        worst = format!("{} facets in the file, {} computed", rows.len(), ours.len());
    }
    Ok(SingleTetCheck {
        mesh: name.to_owned(),
        facets: ours.len(),
        max_rel_err: max,
        worst,
        max_frame_err: max_frame,
    })
}

/// Tessellates the specimen mesh in `dir` (the only `<prefix>-data-nodes.dat` there) with d0
/// inferred from the particles, and checks the cell volumes (see the module doc).
pub fn check_specimen(dir: &Path, name: &str) -> Result<SpecimenCheck, TessellationVerifyError> {
    let prefix = find_prefix(dir)?;
    let mesh = WorkbenchMesh::read(dir, &prefix)?;
    let options = TessellationOptions::from_diameters(&mesh.diameters)?;
    let run = || tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &options);

    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let _warm = one.install(run)?;
    let start = Instant::now();
    let single = one.install(run)?;
    let seconds_one_thread = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let facets = run()?;
    let seconds_pool = start.elapsed().as_secs_f64();
    let identical_across_threads = bit_identical(&single, &facets);

    let cells = cell_properties(&mesh.nodes, &mesh.tets, &facets)?;
    let cell_volume: f64 = cells.iter().map(|c| c.volume).sum();
    let tet_vol = tet_volumes(&mesh.nodes, &mesh.tets)?;
    let tet_volume: f64 = tet_vol.iter().sum();
    let per_tet: Vec<f64> = facets
        .chunks_exact(12)
        .zip(&tet_vol)
        .map(|(fs, v)| (fs.iter().map(|f| f.sub_volume).sum::<f64>() - v).abs() / v)
        .collect();
    let max_tet_rel_err = per_tet.iter().copied().fold(0.0, f64::max);
    let tets_over = per_tet
        .iter()
        .filter(|e| e.is_nan() || **e > CELL_VOLUME_TOLERANCE)
        .count();
    let non_positive_areas = facets
        .iter()
        .filter(|f| f.projected_area.is_nan() || f.projected_area <= 0.0)
        .count();
    Ok(SpecimenCheck {
        mesh: name.to_owned(),
        nodes: mesh.nodes.len(),
        tets: mesh.tets.len(),
        facets: facets.len(),
        d0: options.d0,
        cell_volume,
        tet_volume,
        max_rel_err: (cell_volume - tet_volume).abs() / tet_volume,
        max_tet_rel_err,
        tets_over,
        non_positive_areas,
        seconds_one_thread,
        seconds_pool,
        pool_threads: rayon::current_num_threads(),
        identical_across_threads,
    })
}

/// Are two facet lists identical bit for bit?
fn bit_identical(a: &[Facet], b: &[Facet]) -> bool {
    let bits = |f: &Facet| {
        let mut v: Vec<u64> = vec![f.tet as u64, f.i as u64, f.j as u64];
        for p in &f.vertices {
            v.extend(p.coords.iter().map(|c| c.to_bits()));
        }
        for x in [f.area, f.projected_area, f.length, f.sub_volume] {
            v.push(x.to_bits());
        }
        for w in [f.centroid.coords, f.n, f.m, f.l] {
            v.extend(w.iter().map(|c| c.to_bits()));
        }
        v
    };
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| bits(x) == bits(y))
}

/// Reads a 24x24 comma-separated matrix (no header).
fn read_matrix(path: &Path) -> Result<Vec<Vec<f64>>, TessellationVerifyError> {
    let text = std::fs::read_to_string(path).map_err(|source| TessellationVerifyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut out = Vec::new();
    for (k, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let row: Result<Vec<f64>, _> = line.split(',').map(|c| c.trim().parse::<f64>()).collect();
        let row = row.map_err(|e| TessellationVerifyError::Reference {
            path: path.to_path_buf(),
            message: format!("line {}: {e}; expected comma-separated numbers", k + 1),
        })?;
        out.push(row);
    }
    if out.len() != 24 || out.iter().any(|r| r.len() != 24) {
        return Err(TessellationVerifyError::Reference {
            path: path.to_path_buf(),
            message: "expected a 24x24 matrix (4 nodes x 6 DOFs, node-major)".into(),
        });
    }
    Ok(out)
}

/// Compares our node mass matrices of the single-tet mesh `prefix` in `dir` (density `rho`,
/// t/mm^3) with the 24x24 matrix in `matrix_csv` (DOFs node-major u_x u_y u_z r_x r_y r_z).
/// Returns the largest difference relative to the largest reference entry of the same kind
/// (the m I blocks, the static-moment blocks, the inertia blocks); the blocks coupling
/// different nodes must be zero in the reference (they count relative to the mass).
pub fn compare_mass_matrix(
    dir: &Path,
    prefix: &str,
    matrix_csv: &Path,
    rho: f64,
) -> Result<f64, TessellationVerifyError> {
    let mesh = WorkbenchMesh::read(dir, prefix)?;
    let reference = read_matrix(matrix_csv)?;
    if mesh.nodes.len() != 4 {
        return Err(TessellationVerifyError::Reference {
            path: matrix_csv.to_path_buf(),
            message: format!(
                "the mesh has {} nodes, a 24x24 matrix needs 4",
                mesh.nodes.len()
            ),
        });
    }
    let options = TessellationOptions::from_diameters(&mesh.diameters)?;
    let facets = tessellate(&mesh.nodes, &mesh.diameters, &mesh.tets, &options)?;
    let masses = node_masses(&mesh.nodes, &mesh.tets, &facets, rho)?;
    // kind of entry (r, c) within a node block: 0 mass, 1 static moment, 2 inertia.
    let kind = |r: usize, c: usize| match (r < 3, c < 3) {
        (true, true) => 0,
        (false, false) => 2,
        _ => 1,
    };
    let mut scale = [0.0_f64; 3];
    for (r, row) in reference.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            if r / 6 == c / 6 {
                let s = &mut scale[kind(r % 6, c % 6)];
                *s = s.max(v.abs());
            }
        }
    }
    let mut max: f64 = 0.0;
    for (r, row) in reference.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let (ours, s) = if r / 6 == c / 6 {
                let m = masses[r / 6].mass_matrix();
                (m[(r % 6, c % 6)], scale[kind(r % 6, c % 6)])
            } else {
                (0.0, scale[0])
            };
            let d = (ours - v).abs() / s;
            max = max.max(if d.is_nan() { f64::INFINITY } else { d });
        }
    }
    Ok(max)
}

/// Runs the whole verification on the benchmark folder `data` (layout of
/// `ldpm-crosscode/`: `single-tet/<geometry>/case1/`, `single-tet/<geometry>/matrices/`,
/// `<specimen>/mesh/`).
pub fn run(data: &Path) -> Result<TessellationReport, TessellationVerifyError> {
    let mut report = TessellationReport::default();
    for (name, prefix) in SINGLE_TET_GEOMETRIES {
        let dir = data.join("single-tet").join(name).join("case1");
        report
            .single_tet
            .push(check_single_tet(&dir, prefix, name)?);
        for code in ["abaqus", "chrono"] {
            let csv = data
                .join("single-tet")
                .join(name)
                .join("matrices")
                .join(format!("mass_{code}.csv"));
            let err = compare_mass_matrix(&dir, prefix, &csv, SINGLE_TET_DENSITY)?;
            report
                .mass_matrices
                .push((name.to_owned(), code.to_owned(), err));
        }
    }
    for name in SPECIMEN_MESHES {
        let dir = data.join(name).join("mesh");
        report.specimens.push(check_specimen(&dir, name)?);
    }
    Ok(report)
}

impl TessellationReport {
    /// Descriptions of every check over its tolerance (empty when all pass).
    pub fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        for s in &self.single_tet {
            if s.max_rel_err.is_nan() || s.max_rel_err > SINGLE_TET_TOLERANCE {
                out.push(format!(
                    "single tet {}: max_rel_err {:.3e} > {SINGLE_TET_TOLERANCE:e} at {}",
                    s.mesh, s.max_rel_err, s.worst
                ));
            }
        }
        for (mesh, code, err) in &self.mass_matrices {
            if err.is_nan() || *err > MASS_MATRIX_TOLERANCE {
                out.push(format!(
                    "single tet {mesh}: mass matrix vs {code} {err:.3e} > {MASS_MATRIX_TOLERANCE:e}"
                ));
            }
        }
        for s in &self.specimens {
            if s.max_rel_err.is_nan() || s.max_rel_err > CELL_VOLUME_TOLERANCE {
                out.push(format!(
                    "{}: cell volume error {:.3e} > {CELL_VOLUME_TOLERANCE:e} ({} tets with \
                     overlapping sub-tetrahedra, worst {:.3e} of the tet volume)",
                    s.mesh, s.max_rel_err, s.tets_over, s.max_tet_rel_err
                ));
            }
            if s.non_positive_areas != 0 {
                out.push(format!(
                    "{}: {} facets with non-positive projected area",
                    s.mesh, s.non_positive_areas
                ));
            }
            if !s.identical_across_threads {
                out.push(format!(
                    "{}: 1-thread and {}-thread tessellations differ",
                    s.mesh, s.pool_threads
                ));
            }
        }
        out
    }

    /// The CSV table `mesh,facets,max_rel_err,non_positive_areas,tets_over,tolerance`: one row
    /// per single-tet geometry (facet comparison; the last-but-one columns empty) and per
    /// specimen mesh (cell-volume check).
    pub fn csv(&self) -> String {
        let mut out =
            String::from("mesh,facets,max_rel_err,non_positive_areas,tets_over,tolerance\n");
        for s in &self.single_tet {
            let _ = writeln!(
                out,
                "single-tet-{},{},{:.6e},,,{SINGLE_TET_TOLERANCE:e}",
                s.mesh, s.facets, s.max_rel_err
            );
        }
        for s in &self.specimens {
            let _ = writeln!(
                out,
                "{},{},{:.6e},{},{},{CELL_VOLUME_TOLERANCE:e}",
                s.mesh, s.facets, s.max_rel_err, s.non_positive_areas, s.tets_over
            );
        }
        out
    }

    /// Writes [`Self::csv`] to `path`, creating its folder.
    pub fn write_csv(&self, path: &Path) -> Result<(), TessellationVerifyError> {
        let io = |source| TessellationVerifyError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        std::fs::write(path, self.csv()).map_err(io)
    }

    /// Human-readable tables.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "single tet vs Workbench facet files (tolerance {SINGLE_TET_TOLERANCE:e})"
        );
        let _ = writeln!(
            out,
            "{:<12} {:>6} {:>12} {:>12}  worst",
            "mesh", "facets", "max_rel_err", "frame_err"
        );
        for s in &self.single_tet {
            let _ = writeln!(
                out,
                "{:<12} {:>6} {:>12.3e} {:>12.3e}  {}",
                s.mesh, s.facets, s.max_rel_err, s.max_frame_err, s.worst
            );
        }
        let _ = writeln!(
            out,
            "\nnode mass matrices vs benchmark 24x24 (tolerance {MASS_MATRIX_TOLERANCE:e})"
        );
        for (mesh, code, err) in &self.mass_matrices {
            let _ = writeln!(out, "{mesh:<12} {code:<8} {err:>12.3e}");
        }
        let _ = writeln!(
            out,
            "\nspecimen meshes: cell volumes (tolerance {CELL_VOLUME_TOLERANCE:e})"
        );
        let _ = writeln!(
            out,
            "{:<16} {:>6} {:>6} {:>7} {:>6} {:>14} {:>11} {:>11} {:>5} {:>6} {:>9} {:>9} {:>5}",
            "mesh",
            "nodes",
            "tets",
            "facets",
            "d0",
            "V_tets mm^3",
            "rel_err",
            "tet_rel",
            "over",
            "A<=0",
            "t_1thr s",
            "t_pool s",
            "same"
        );
        for s in &self.specimens {
            let _ = writeln!(
                out,
                "{:<16} {:>6} {:>6} {:>7} {:>6.3} {:>14.6} {:>11.3e} {:>11.3e} {:>5} {:>6} {:>9.4} {:>9.4} {:>5}",
                s.mesh,
                s.nodes,
                s.tets,
                s.facets,
                s.d0,
                s.tet_volume,
                s.max_rel_err,
                s.max_tet_rel_err,
                s.tets_over,
                s.non_positive_areas,
                s.seconds_one_thread,
                s.seconds_pool,
                s.identical_across_threads
            );
        }
        if let Some(s) = self.specimens.first() {
            let _ = writeln!(out, "(pool: {} rayon threads)", s.pool_threads);
        }
        out
    }
}

//! Reader of the OAS input decks of the LDPM cross-code benchmark
//! (`../shared/benchmarks/ldpm-crosscode/<test>/oas_input/`, BSD-3, Concrete-Chrono-Development/
//! concrete-calibration; file roles in its README "OAS input deck"). SI units in the files
//! (m, N, Pa, kg/m³); this reader converts positions to mm and materials to mm/N/MPa/t, and
//! keeps the functions raw (their unit depends on what references them).
//!
//! Read: master, solver, nodes (count only), govNodes, mechElems (material ids), regions,
//! constraint(s), mechBC, functions, materials, exporters; TPB extras nodesQuads,
//! mechElemsQuads, hangingNodes (reader only). `#` starts a comment anywhere on a line.

use std::path::{Path, PathBuf};

use ldpmf_assembly::constraint::{ConstraintError, DofSet, PiecewiseLinear};
use ldpmf_assembly::model::Dof;
use ldpmf_assembly::nalgebra::Point3;
use ldpmf_constitutive::matrix::MatrixParams;

/// m → mm.
pub const M_TO_MM: f64 = 1e3;
/// Pa → MPa.
pub const PA_TO_MPA: f64 = 1e-6;
/// kg/m³ → t/mm³.
pub const KG_M3_TO_T_MM3: f64 = 1e-12;

/// Errors reading a deck.
#[derive(Debug, thiserror::Error)]
pub enum DeckError {
    /// File missing or unreadable.
    #[error("{path}: cannot read: {source} (is --data the benchmark folder?)")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A line cannot be parsed.
    #[error("{path}:{line}: {problem}; the line is `{text}`")]
    Parse {
        /// File.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What is wrong and how to fix it.
        problem: String,
        /// The line.
        text: String,
    },
    /// A function is invalid.
    #[error("{path}:{line}: {source}")]
    Function {
        /// File.
        path: PathBuf,
        /// Line number (1-based) of the `PWLFunction`.
        line: usize,
        /// Cause.
        source: ConstraintError,
    },
}

/// `solver.inp`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolverSettings {
    /// Solver name (first line).
    pub kind: String,
    /// Time step, s.
    pub time_step_s: f64,
    /// Total time, s.
    pub total_time_s: f64,
}

/// A region of `regions.inp` (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// Axis-aligned box.
    Box {
        /// Lower corner, mm.
        min: Point3<f64>,
        /// Upper corner, mm.
        max: Point3<f64>,
    },
    /// Cylinder between two axis points with a radius (mm).
    Cylinder {
        /// Axis end point (top), mm.
        top: Point3<f64>,
        /// Axis end point (bottom), mm.
        bottom: Point3<f64>,
        /// Radius, mm.
        radius: f64,
    },
}

impl Region {
    /// Is `p` (mm) inside (boundary included)?
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        match self {
            Region::Box { min, max } => (0..3).all(|k| p[k] >= min[k] && p[k] <= max[k]),
            Region::Cylinder {
                top,
                bottom,
                radius,
            } => {
                let axis = top - bottom;
                let len2 = axis.norm_squared();
                let s = (p - bottom).dot(&axis) / len2;
                if !(0.0..=1.0).contains(&s) {
                    return false;
                }
                let foot = bottom + axis * s;
                (p - foot).norm() <= *radius
            }
        }
    }
}

/// Which nodes a rigid plate takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlateNodes {
    /// Nodes inside region k.
    Inside(usize),
    /// Nodes outside region k.
    Outside(usize),
    /// Nodes inside an explicit box (`CoordRigidPlate`), mm.
    Box {
        /// Lower corner, mm.
        min: Point3<f64>,
        /// Upper corner, mm.
        max: Point3<f64>,
    },
}

/// A `RigidPlate` / `CoordRigidPlate` line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateDef {
    /// Global OAS node index of the governing node.
    pub governing: usize,
    /// Which nodes.
    pub nodes: PlateNodes,
    /// Tied DOFs (all six when `dirs` is absent).
    pub dofs: DofSet,
}

/// A `NodalBC` line: function index per DOF (None = not prescribed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodalBc {
    /// Global OAS node index.
    pub node: usize,
    /// Kinematic (displacement, rotation) function per DOF.
    pub kinematic: [Option<usize>; 6],
    /// Static (force, moment) function per DOF.
    pub load: [Option<usize>; 6],
}

/// A material line.
#[derive(Debug, Clone, PartialEq)]
pub enum DeckMaterial {
    /// `LDPMMaterial` converted to mm/N/MPa/t.
    Ldpm(Box<MatrixParams>),
    /// `VectMechMaterial`: elastic lattice.
    ElasticLattice(Box<MatrixParams>),
    /// `TensMechMaterial`: elastic continuum (E MPa, nu, density t/mm³).
    ElasticContinuum {
        /// Young's modulus, MPa.
        e: f64,
        /// Poisson's ratio.
        nu: f64,
        /// Density, t/mm³.
        density: f64,
    },
}

/// What a gauge measures.
#[derive(Debug, Clone, PartialEq)]
pub enum GaugeKind {
    /// `DoFGauge`: a DOF of a node.
    Dof {
        /// Global node index.
        node: usize,
        /// The DOF.
        dof: Dof,
    },
    /// `ForceGauge`: the force/moment component at a node.
    Force {
        /// Global node index.
        node: usize,
        /// The DOF the force is conjugate to.
        dof: Dof,
    },
    /// `DisplacementGauge`: relative displacement of two points along a DOF (mm).
    Relative {
        /// DOF (translation).
        dof: Dof,
        /// First point, mm.
        a: Point3<f64>,
        /// Second point, mm.
        b: Point3<f64>,
    },
}

/// An exporter gauge.
#[derive(Debug, Clone, PartialEq)]
pub struct Gauge {
    /// Its name in the deck (e.g. `u[m]`).
    pub name: String,
    /// What it measures.
    pub kind: GaugeKind,
}

/// A TPB FE tetrahedron (`MechanicalTet`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeTet {
    /// Global node indices.
    pub nodes: [usize; 4],
    /// Material index.
    pub material: usize,
}

/// The whole deck.
#[derive(Debug, Clone, Default)]
pub struct OasDeck {
    /// Folder of the deck.
    pub dir: PathBuf,
    /// `solver.inp`.
    pub solver: SolverSettings,
    /// Number of particle nodes in `nodes.inp` (None when the file is absent).
    pub particle_count: Option<usize>,
    /// Governing nodes, mm.
    pub governing: Vec<Point3<f64>>,
    /// Material index of every LDPM tet of `mechElems.inp` (empty when absent).
    pub tet_materials: Vec<usize>,
    /// Regions.
    pub regions: Vec<Region>,
    /// Rigid plates.
    pub plates: Vec<PlateDef>,
    /// Nodal BCs.
    pub bcs: Vec<NodalBc>,
    /// Functions (raw SI values).
    pub functions: Vec<PiecewiseLinear>,
    /// Materials.
    pub materials: Vec<DeckMaterial>,
    /// Gauges of `glob_response`.
    pub gauges: Vec<Gauge>,
    /// TPB: FE nodes (mm).
    pub fe_nodes: Vec<Point3<f64>>,
    /// TPB: FE tets.
    pub fe_tets: Vec<FeTet>,
    /// TPB: hanging nodes (LDPM node, FE element).
    pub hanging: Vec<(usize, usize)>,
}

struct Lines {
    path: PathBuf,
    rows: Vec<(usize, String)>,
}

impl Lines {
    fn read(path: &Path) -> Result<Self, DeckError> {
        let text = std::fs::read_to_string(path).map_err(|source| DeckError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let rows = text
            .lines()
            .enumerate()
            .filter_map(|(k, l)| {
                let l = l.split('#').next().unwrap_or("").trim();
                (!l.is_empty()).then(|| (k + 1, l.to_string()))
            })
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            rows,
        })
    }

    fn err(&self, line: usize, text: &str, problem: impl Into<String>) -> DeckError {
        DeckError::Parse {
            path: self.path.clone(),
            line,
            problem: problem.into(),
            text: text.to_string(),
        }
    }
}

fn num(lines: &Lines, line: usize, text: &str, tok: &str) -> Result<f64, DeckError> {
    let v = tok
        .parse::<f64>()
        .map_err(|_| lines.err(line, text, format!("`{tok}` is not a number")))?;
    if !v.is_finite() {
        return Err(lines.err(
            line,
            text,
            format!("`{tok}` is not a finite number; write a finite value"),
        ));
    }
    Ok(v)
}

/// A count or a 0-based index: a non-negative integer.
fn index(lines: &Lines, line: usize, text: &str, tok: &str) -> Result<usize, DeckError> {
    tok.parse::<usize>().map_err(|_| {
        lines.err(
            line,
            text,
            format!("`{tok}` is not a non-negative integer (a count or an index)"),
        )
    })
}

fn int(lines: &Lines, line: usize, text: &str, tok: &str) -> Result<i64, DeckError> {
    tok.parse::<i64>()
        .map_err(|_| lines.err(line, text, format!("`{tok}` is not an integer")))
}

fn point_mm(lines: &Lines, line: usize, text: &str, t: &[&str]) -> Result<Point3<f64>, DeckError> {
    if t.len() < 3 {
        return Err(lines.err(line, text, "expected three coordinates (m)"));
    }
    Ok(Point3::new(
        num(lines, line, text, t[0])? * M_TO_MM,
        num(lines, line, text, t[1])? * M_TO_MM,
        num(lines, line, text, t[2])? * M_TO_MM,
    ))
}

fn dof_of(name: &str) -> Option<Dof> {
    Some(match name {
        "ux" | "fx" => Dof::Ux,
        "uy" | "fy" => Dof::Uy,
        "uz" | "fz" => Dof::Uz,
        "rx" | "mx" => Dof::Rx,
        "ry" | "my" => Dof::Ry,
        "rz" | "mz" => Dof::Rz,
        _ => return None,
    })
}

fn dirs(lines: &Lines, line: usize, text: &str, t: &[&str]) -> Result<DofSet, DeckError> {
    match t.iter().position(|&s| s == "dirs") {
        None => Ok(DofSet::ALL),
        Some(k) => {
            if t.len() < k + 8 || t[k + 1] != "6" {
                return Err(lines.err(line, text, "expected `dirs 6 f f f f f f`"));
            }
            let mut f = [false; 6];
            for (j, flag) in f.iter_mut().enumerate() {
                *flag = int(lines, line, text, t[k + 2 + j])? != 0;
            }
            Ok(DofSet::from_flags(f))
        }
    }
}

/// Parameters of an `LDPMMaterial` line (SI) in mm/N/MPa/t (data/materials/crosscode_specimens.ron
/// lists the same conversion).
fn ldpm_material(
    lines: &Lines,
    line: usize,
    text: &str,
    kv: &[(String, f64)],
) -> Result<MatrixParams, DeckError> {
    let get = |k: &str| {
        kv.iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| *v)
            .ok_or_else(|| lines.err(line, text, format!("missing keyword `{k}`")))
    };
    let e0 = get("E0")? * PA_TO_MPA;
    let ft = get("ft")? * PA_TO_MPA;
    let gt = get("Gt")? * 1e-3; // J/m² = N/m → N/mm
    let fs = get("fs")? * PA_TO_MPA;
    let p = MatrixParams {
        density: get("density")? * KG_M3_TO_T_MM3,
        e0,
        alpha: get("alpha")?,
        sigma_t: ft,
        l_t: 2.0 * e0 * gt / (ft * ft),
        r_st: fs / ft,
        n_t: get("nt")?,
        sigma_c0: get("fc0")? * PA_TO_MPA,
        h_c0_ratio: get("Hc0")? * PA_TO_MPA / e0,
        h_c1_ratio: get("Hc1")? * PA_TO_MPA / e0,
        kappa_c0: get("Kc0")?,
        kappa_c1: get("Kc1")?,
        kappa_c2: get("Kc2")?,
        kappa_c3: ldpmf_constitutive::matrix::DEFAULT_KAPPA_C3,
        mu_0: get("mu0")?,
        mu_inf: get("muinf")?,
        sigma_n0: get("fs0")? * PA_TO_MPA,
        e_d_ratio: get("Ed")? * PA_TO_MPA / e0,
        beta: get("beta")?,
        k_t: get("kt")?,
        r_s: get("rs")?,
    };
    Ok(p)
}

fn key_values(
    lines: &Lines,
    line: usize,
    text: &str,
    t: &[&str],
) -> Result<Vec<(String, f64)>, DeckError> {
    t.chunks(2)
        .map(|c| {
            if c.len() != 2 {
                return Err(lines.err(line, text, "keyword without value"));
            }
            Ok((c[0].to_string(), num(lines, line, text, c[1])?))
        })
        .collect()
}

impl OasDeck {
    /// Reads the deck in `dir` (an `oas_input` folder). Files `master.inp` names but that are
    /// absent are looked up in `fallback` (uc-free and free-vibration share the uc-fixed
    /// `nodes.inp`/`mechElems.inp`, README "Shared files"); only `auxNodes.inp` may be missing
    /// (benchmark README), any other missing file is a [`DeckError::Io`] naming it.
    pub fn read(dir: &Path, fallback: Option<&Path>) -> Result<Self, DeckError> {
        Self::read_allowing_missing(dir, fallback, &["auxNodes.inp"])
    }

    /// As [`OasDeck::read`], but the files in `optional` may be missing too (used on the
    /// excerpts in `data/crosscode/`, which leave out the large `nodes.inp`/`mechElems.inp`).
    pub fn read_allowing_missing(
        dir: &Path,
        fallback: Option<&Path>,
        optional: &[&str],
    ) -> Result<Self, DeckError> {
        let master = Lines::read(&dir.join("master.inp"))?;
        let mut deck = OasDeck {
            dir: dir.to_path_buf(),
            ..Default::default()
        };
        let find = |name: &str| -> Option<PathBuf> {
            let p = dir.join(name);
            if p.exists() {
                return Some(p);
            }
            fallback.map(|f| f.join(name)).filter(|p| p.exists())
        };
        for (_, text) in &master.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            let files: Vec<&str> = match t.first().copied() {
                Some("Solver") => t[1..].to_vec(),
                Some(
                    "RegionFiles" | "NodeFiles" | "MatFiles" | "ElemFiles" | "PBlockFiles"
                    | "BCFiles" | "FunctionFiles" | "ExporterFiles",
                ) => t.get(2..).map(|s| s.to_vec()).unwrap_or_default(),
                _ => Vec::new(),
            };
            for f in files {
                let Some(path) = find(f) else {
                    if optional.contains(&f) {
                        continue;
                    }
                    return Err(DeckError::Io {
                        path: dir.join(f),
                        source: std::io::Error::new(
                            std::io::ErrorKind::NotFound,
                            format!(
                                "named in master.inp but missing here{}",
                                fallback
                                    .map(|p| format!(" and in {}", p.display()))
                                    .unwrap_or_default()
                            ),
                        ),
                    });
                };
                let lines = Lines::read(&path)?;
                match f {
                    "solver.inp" => deck.read_solver(&lines)?,
                    "nodes.inp" => {
                        deck.particle_count = Some(
                            lines
                                .rows
                                .iter()
                                .filter(|(_, l)| l.starts_with("Particle"))
                                .count(),
                        )
                    }
                    "govNodes.inp" => deck.read_gov(&lines)?,
                    "mechElems.inp" => deck.read_elems(&lines)?,
                    "mechElemsQuads.inp" => deck.read_fe_elems(&lines)?,
                    "nodesQuads.inp" => deck.read_fe_nodes(&lines)?,
                    "regions.inp" => deck.read_regions(&lines)?,
                    "hangingNodes.inp" => deck.read_hanging(&lines)?,
                    "mechBC.inp" => deck.read_bcs(&lines)?,
                    "functions.inp" => deck.read_functions(&lines)?,
                    "materials.inp" => deck.read_materials(&lines)?,
                    "exporters.inp" => deck.read_exporters(&lines)?,
                    n if n.starts_with("constraint") => deck.read_constraints(&lines)?,
                    _ => {}
                }
            }
        }
        Ok(deck)
    }

    fn read_solver(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (k, (line, text)) in l.rows.iter().enumerate() {
            let t: Vec<&str> = text.split_whitespace().collect();
            if k == 0 {
                self.solver.kind = t[0].to_string();
                continue;
            }
            match (t.first().copied(), t.get(1)) {
                (Some("time_step"), Some(v)) => self.solver.time_step_s = num(l, *line, text, v)?,
                (Some("total_time"), Some(v)) => self.solver.total_time_s = num(l, *line, text, v)?,
                _ => {}
            }
        }
        Ok(())
    }

    fn read_gov(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] == "MechDoF" {
                self.governing.push(point_mm(l, *line, text, &t[1..])?);
            }
        }
        Ok(())
    }

    fn read_elems(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] == "LDPMTetra" {
                let last = t.last().copied().unwrap_or("");
                self.tet_materials.push(index(l, *line, text, last)?);
            }
        }
        Ok(())
    }

    fn read_fe_nodes(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] == "MechNode" {
                self.fe_nodes.push(point_mm(l, *line, text, &t[1..])?);
            }
        }
        Ok(())
    }

    fn read_fe_elems(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] == "MechanicalTet" {
                if t.len() < 6 {
                    return Err(l.err(
                        *line,
                        text,
                        "MechanicalTet needs 4 node indices and a material index",
                    ));
                }
                let mut n = [0usize; 4];
                for (j, x) in n.iter_mut().enumerate() {
                    *x = index(l, *line, text, t[1 + j])?;
                }
                self.fe_tets.push(FeTet {
                    nodes: n,
                    material: index(l, *line, text, t[5])?,
                });
            }
        }
        Ok(())
    }

    fn read_hanging(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] == "MechHangingNode" {
                if t.len() < 3 {
                    return Err(l.err(
                        *line,
                        text,
                        "MechHangingNode needs a node index and an element index",
                    ));
                }
                self.hanging
                    .push((index(l, *line, text, t[1])?, index(l, *line, text, t[2])?));
            }
        }
        Ok(())
    }

    fn read_regions(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            let pos = |key: &str| t.iter().position(|&s| s == key);
            let region = match t[0] {
                "Box" => {
                    let (a, b) = pos("min_point")
                        .zip(pos("max_point"))
                        .ok_or_else(|| l.err(*line, text, "Box needs min_point and max_point"))?;
                    Region::Box {
                        min: point_mm(l, *line, text, &t[a + 1..])?,
                        max: point_mm(l, *line, text, &t[b + 1..])?,
                    }
                }
                "Cylinder" => {
                    let (a, b, c) = match (pos("center_top"), pos("center_bottom"), pos("radius")) {
                        (Some(a), Some(b), Some(c)) => (a, b, c),
                        _ => {
                            return Err(l.err(
                                *line,
                                text,
                                "Cylinder needs center_top, center_bottom and radius",
                            ));
                        }
                    };
                    let r = t
                        .get(c + 1)
                        .ok_or_else(|| l.err(*line, text, "radius without value"))?;
                    Region::Cylinder {
                        top: point_mm(l, *line, text, &t[a + 1..])?,
                        bottom: point_mm(l, *line, text, &t[b + 1..])?,
                        radius: num(l, *line, text, r)? * M_TO_MM,
                    }
                }
                other => {
                    return Err(l.err(
                        *line,
                        text,
                        format!("unknown region type `{other}` (Box or Cylinder)"),
                    ));
                }
            };
            self.regions.push(region);
        }
        Ok(())
    }

    fn read_constraints(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            match t[0] {
                "RigidPlate" | "CoordRigidPlate"
                    if t.len() < if t[0] == "RigidPlate" { 5 } else { 8 } =>
                {
                    return Err(l.err(
                        *line,
                        text,
                        if t[0] == "RigidPlate" {
                            "RigidPlate needs `RigidPlate <gov> inside|outside region <k>`"
                        } else {
                            "CoordRigidPlate needs a governing node and 6 box coordinates \
                             (xmin xmax ymin ymax zmin zmax, m)"
                        },
                    ));
                }
                "RigidPlate" => {
                    let g = index(l, *line, text, t[1])?;
                    let r = index(l, *line, text, t[4])?;
                    let nodes = match t[2] {
                        "inside" => PlateNodes::Inside(r),
                        "outside" => PlateNodes::Outside(r),
                        o => {
                            return Err(l.err(
                                *line,
                                text,
                                format!("`{o}`: expected inside|outside"),
                            ));
                        }
                    };
                    self.plates.push(PlateDef {
                        governing: g,
                        nodes,
                        dofs: dirs(l, *line, text, &t)?,
                    });
                }
                "CoordRigidPlate" => {
                    let g = index(l, *line, text, t[1])?;
                    let v: Vec<f64> = t[2..8]
                        .iter()
                        .map(|s| num(l, *line, text, s).map(|x| x * M_TO_MM))
                        .collect::<Result<_, _>>()?;
                    self.plates.push(PlateDef {
                        governing: g,
                        nodes: PlateNodes::Box {
                            min: Point3::new(v[0], v[2], v[4]),
                            max: Point3::new(v[1], v[3], v[5]),
                        },
                        dofs: dirs(l, *line, text, &t)?,
                    });
                }
                _ => return Err(l.err(*line, text, "expected RigidPlate or CoordRigidPlate")),
            }
        }
        Ok(())
    }

    fn read_bcs(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] != "NodalBC" {
                continue;
            }
            if t.len() < 14 {
                return Err(l.err(*line, text, "NodalBC needs a node and 12 function indices"));
            }
            let f = |k: usize| -> Result<Option<usize>, DeckError> {
                let v = int(l, *line, text, t[k])?;
                Ok(usize::try_from(v).ok()) // negative = no function
            };
            let mut kin = [None; 6];
            let mut st = [None; 6];
            for j in 0..6 {
                kin[j] = f(2 + j)?;
                st[j] = f(8 + j)?;
            }
            self.bcs.push(NodalBc {
                node: index(l, *line, text, t[1])?,
                kinematic: kin,
                load: st,
            });
        }
        Ok(())
    }

    fn read_functions(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            if t[0] != "PWLFunction" {
                continue;
            }
            let n = index(l, *line, text, t.get(1).copied().unwrap_or(""))?;
            let needed = n.checked_mul(2).and_then(|m| m.checked_add(2));
            if needed.is_none_or(|m| t.len() < m) {
                return Err(l.err(
                    *line,
                    text,
                    format!("PWLFunction {n} needs {n} times and {n} values"),
                ));
            }
            let v: Vec<f64> = t[2..2 + 2 * n]
                .iter()
                .map(|s| num(l, *line, text, s))
                .collect::<Result<_, _>>()?;
            let idx = self.functions.len();
            let f =
                PiecewiseLinear::new(idx, v[..n].to_vec(), v[n..].to_vec()).map_err(|source| {
                    DeckError::Function {
                        path: l.path.clone(),
                        line: *line,
                        source,
                    }
                })?;
            self.functions.push(f);
        }
        Ok(())
    }

    fn read_materials(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            let kv = key_values(l, *line, text, &t[1..])?;
            let get = |k: &str| {
                kv.iter()
                    .find(|(n, _)| n == k)
                    .map(|(_, v)| *v)
                    .ok_or_else(|| l.err(*line, text, format!("missing keyword `{k}`")))
            };
            let m = match t[0] {
                "LDPMMaterial" => DeckMaterial::Ldpm(Box::new(ldpm_material(l, *line, text, &kv)?)),
                "VectMechMaterial" => {
                    DeckMaterial::ElasticLattice(Box::new(MatrixParams::elastic(
                        get("E0")? * PA_TO_MPA,
                        get("alpha")?,
                        get("density")? * KG_M3_TO_T_MM3,
                    )))
                }
                "TensMechMaterial" => DeckMaterial::ElasticContinuum {
                    e: get("E")? * PA_TO_MPA,
                    nu: get("nu")?,
                    density: get("density")? * KG_M3_TO_T_MM3,
                },
                o => return Err(l.err(*line, text, format!("unknown material `{o}`"))),
            };
            if let DeckMaterial::Ldpm(p) | DeckMaterial::ElasticLattice(p) = &m {
                p.validate().map_err(|e| {
                    l.err(
                        *line,
                        text,
                        format!("invalid LDPM parameters (converted to mm/N/MPa/t): {e}"),
                    )
                })?;
            }
            self.materials.push(m);
        }
        Ok(())
    }

    fn read_exporters(&mut self, l: &Lines) -> Result<(), DeckError> {
        for (line, text) in &l.rows {
            let t: Vec<&str> = text.split_whitespace().collect();
            let is_gauge = matches!(t[0], "DoFGauge" | "ForceGauge" | "DisplacementGauge");
            if is_gauge && t.len() < 4 {
                return Err(l.err(
                    *line,
                    text,
                    format!("{} needs at least `<response> <name> <dof>`", t[0]),
                ));
            }
            if t.len() < 4 || t[1] != "glob_response" {
                continue;
            }
            let name = t[2].to_string();
            let kind = match t[0] {
                "DoFGauge" | "ForceGauge" if t.len() < 6 => {
                    return Err(l.err(
                        *line,
                        text,
                        format!("{} needs `glob_response <name> <dof> node <index>`", t[0]),
                    ));
                }
                "DisplacementGauge" if t.len() < 10 => {
                    return Err(l.err(
                        *line,
                        text,
                        "DisplacementGauge needs `glob_response <name> <dof>` and two points (m)",
                    ));
                }
                "DoFGauge" | "ForceGauge" => {
                    let dof = dof_of(t[3])
                        .ok_or_else(|| l.err(*line, text, format!("unknown DOF `{}`", t[3])))?;
                    let node = index(l, *line, text, t[5])?;
                    if t[0] == "DoFGauge" {
                        GaugeKind::Dof { node, dof }
                    } else {
                        GaugeKind::Force { node, dof }
                    }
                }
                "DisplacementGauge" => GaugeKind::Relative {
                    dof: dof_of(t[3])
                        .ok_or_else(|| l.err(*line, text, format!("unknown DOF `{}`", t[3])))?,
                    a: point_mm(l, *line, text, &t[4..7])?,
                    b: point_mm(l, *line, text, &t[7..10])?,
                },
                _ => continue,
            };
            self.gauges.push(Gauge { name, kind });
        }
        Ok(())
    }
}

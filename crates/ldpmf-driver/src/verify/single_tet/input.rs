//! Inputs of a single-tetrahedron case: Workbench geometry, material (`params.csv`) and the
//! prescribed motion (`bcs.csv`, `amplitude.csv`), as converted from the Abaqus `1.inp` in the
//! cross-code benchmark (`single-tet/README`, "Loading").

use std::path::{Path, PathBuf};

use ldpmf_assembly::kinematics::{FacetFrame, FacetGeometry, NodeDofs};
use ldpmf_assembly::nalgebra::Vector3;
use ldpmf_assembly::tetrahedron::Tetrahedron;
use ldpmf_constitutive::matrix::{DEFAULT_KAPPA_C3, MatrixParams, MatrixParamsError};
use ldpmf_geometry::tessellation::{FACET_NODE_I, FACET_NODE_J};
use ldpmf_geometry::workbench::{WorkbenchFile, WorkbenchMesh, find_prefix};

use super::SingleTetError;
use super::reference::read_text;

/// Largest accepted |p − (x_J − x_I)/ℓ| between the file's normal and the edge direction
/// (the facet file prints 10 significant digits).
const NORMAL_TOLERANCE: f64 = 1e-7;

/// One facet of the case's tetrahedron, with its local node pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetFacet {
    /// Local index (0-based) of node I in the tetrahedron.
    pub node_i: usize,
    /// Local index of node J.
    pub node_j: usize,
    /// Reference geometry: nodes, centroid, frame (p, q, s of the facet file), length from the
    /// node file, projected area `pArea`.
    pub geometry: FacetGeometry,
}

/// The tetrahedron of a case: reference node positions and its 12 facets.
#[derive(Debug, Clone, PartialEq)]
pub struct TetGeometry {
    /// Folder the Workbench files were read from.
    pub dir: PathBuf,
    /// The tetrahedron (nodes in the order of `-data-tets.dat`, which is node 1..4 here).
    pub tet: Tetrahedron,
    /// The 12 facets in file order.
    pub facets: Vec<TetFacet>,
}

impl TetGeometry {
    /// Reads the single Workbench mesh in `dir` (nodes, particles, tets, facets) and checks
    /// that it is one tetrahedron with 12 facets whose normals follow its edges.
    pub fn read(dir: &Path) -> Result<Self, SingleTetError> {
        let mesh = WorkbenchMesh::read_dir(dir).map_err(|e| SingleTetError::Geometry {
            dir: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let bad = |message: String| SingleTetError::Geometry {
            dir: dir.to_path_buf(),
            message,
        };
        if mesh.tets.len() != 1 {
            return Err(bad(format!(
                "the tets file has {} tetrahedra; a single-tet case needs exactly 1",
                mesh.tets.len()
            )));
        }
        let Some(rows) = mesh.facets.as_ref() else {
            return Err(bad(
                "no `-data-facets.dat`: copy the case's facet file next to the nodes file".into(),
            ));
        };
        let tet_nodes = mesh.tets[0];
        let x = tet_nodes.map(|k| mesh.nodes[k]);
        let tet = Tetrahedron::new(x).map_err(|source| SingleTetError::Tetrahedron {
            dir: dir.to_path_buf(),
            nodes_file: find_prefix(dir).map_or_else(
                |_| dir.to_path_buf(),
                |prefix| WorkbenchFile::Nodes.path(dir, &prefix),
            ),
            nodes: tet_nodes,
            source: Box::new(source),
        })?;
        let mut facets = Vec::with_capacity(12);
        for (f, (row, (&a, &b))) in rows
            .iter()
            .zip(FACET_NODE_I.iter().zip(FACET_NODE_J.iter()))
            .enumerate()
        {
            let (x_i, x_j) = (x[a], x[b]);
            let d = x_j - x_i;
            let length = d.norm();
            let dir_err = (d / length - row.n).norm();
            if dir_err > NORMAL_TOLERANCE {
                return Err(bad(format!(
                    "facet row {} (0-based {f}): normal p = {:?} differs from the edge direction \
                     of nodes {a}->{b} by {dir_err:e}; the rows must be in Workbench order \
                     (pairs 01,01,02,02,03,03,12,12,13,13,23,23)",
                    f + 1,
                    row.n
                )));
            }
            let frame = FacetFrame {
                n: row.n,
                m: row.m,
                l: row.l,
            };
            facets.push(TetFacet {
                node_i: a,
                node_j: b,
                geometry: FacetGeometry {
                    x_i,
                    x_j,
                    centroid: row.centroid,
                    frame,
                    length,
                    area: row.projected_area,
                },
            });
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            tet,
            facets,
        })
    }
}

/// Reads the case's `params.csv` (`name,value`: every `*PARAMETER` of the Abaqus input) into
/// [`MatrixParams`], phase 1 (the single-tet inputs use only it). The mapping follows the order
/// of `Props(1..23)` in the VUEL's `umatLDPM` (`VUEL_LDPM_v2.for`, 2020):
/// Density→density, NormalModulus→e0, Alpha→alpha, TensileStrength→sigma_t,
/// TensileCharacteristicLength→l_t, ShearStrengthRatio→r_st, SofteningExponent→n_t,
/// CompressiveYieldingStrength→sigma_c0, InitialHardeningModulusRatio→h_c0_ratio,
/// TransitionalStrainRatio→kappa_c0, DeviatoricStrainThresholdRatio→kappa_c1,
/// DeviatoricDamageParameter→kappa_c2, InitialFriction→mu_0, AsymptoticFriction→mu_inf,
/// TransitionalStress→sigma_n0, DensificationRatio→e_d_ratio,
/// VolumetricDeviatoricCoupling→beta, TensileUnloading→k_t, ShearSoftening→r_s,
/// FinalHardeningModulusRatio→h_c1_ratio (the VUEL's `dk3`, used as H_c1 = E0 dk3). κ_c3 is
/// not a VUEL input: the VUEL hard-codes ε_V0 = 0.1 ε_c0, i.e. κ_c3 = 0.1. ShearUnloading and
/// CompressiveUnloading are read by the VUEL but not used; they must be 0 here.
/// ElasticAnalysisFlag = 1 gives [`MatrixParams::elastic`].
pub fn read_params(path: &Path) -> Result<MatrixParams, SingleTetError> {
    let text = read_text(path)?;
    let mut values: Vec<(String, f64, usize)> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if k == 0 || line.is_empty() {
            continue;
        }
        let mut it = line.splitn(2, ',');
        let (Some(name), Some(v)) = (it.next(), it.next()) else {
            return Err(SingleTetError::Parse {
                path: path.to_path_buf(),
                line: k + 1,
                message: format!("expected `name,value`, found `{line}`"),
            });
        };
        let value: f64 = v.trim().parse().map_err(|_| SingleTetError::Parse {
            path: path.to_path_buf(),
            line: k + 1,
            message: format!("value of `{name}` is `{v}`, not a number"),
        })?;
        values.push((name.trim().to_string(), value, k + 1));
    }
    let get = |name: &str| -> Result<f64, SingleTetError> {
        values
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, v, _)| *v)
            .ok_or_else(|| SingleTetError::Param {
                path: path.to_path_buf(),
                name: name.to_string(),
                value: f64::NAN,
                fix: "the parameter is missing; add the row `name,value` (see loading.md)".into(),
            })
    };
    for unused in ["ShearUnloading1", "CompressiveUnloading1"] {
        let v = get(unused)?;
        if v != 0.0 {
            return Err(SingleTetError::Param {
                path: path.to_path_buf(),
                name: unused.to_string(),
                value: v,
                fix: "the VUEL ignores this parameter and so does ldpmf; set it to 0".into(),
            });
        }
    }
    let elastic_flag = get("ElasticAnalysisFlag1")?;
    let params = if elastic_flag == 1.0 {
        MatrixParams::elastic(get("NormalModulus1")?, get("Alpha1")?, get("Density1")?)
    } else if elastic_flag == 0.0 {
        MatrixParams {
            density: get("Density1")?,
            e0: get("NormalModulus1")?,
            alpha: get("Alpha1")?,
            sigma_t: get("TensileStrength1")?,
            l_t: get("TensileCharacteristicLength1")?,
            r_st: get("ShearStrengthRatio1")?,
            n_t: get("SofteningExponent1")?,
            sigma_c0: get("CompressiveYieldingStrength1")?,
            h_c0_ratio: get("InitialHardeningModulusRatio1")?,
            h_c1_ratio: get("FinalHardeningModulusRatio1")?,
            kappa_c0: get("TransitionalStrainRatio1")?,
            kappa_c1: get("DeviatoricStrainThresholdRatio1")?,
            kappa_c2: get("DeviatoricDamageParameter1")?,
            kappa_c3: DEFAULT_KAPPA_C3,
            mu_0: get("InitialFriction1")?,
            mu_inf: get("AsymptoticFriction1")?,
            sigma_n0: get("TransitionalStress1")?,
            e_d_ratio: get("DensificationRatio1")?,
            beta: get("VolumetricDeviatoricCoupling1")?,
            k_t: get("TensileUnloading1")?,
            r_s: get("ShearSoftening1")?,
        }
    } else {
        return Err(SingleTetError::Param {
            path: path.to_path_buf(),
            name: "ElasticAnalysisFlag1".into(),
            value: elastic_flag,
            fix: "use 0 (full LDPM law) or 1 (elastic)".into(),
        });
    };
    params.validate().map_err(|e| {
        let field = e.field().unwrap_or("?");
        let name = PARAMS_CSV_NAMES
            .iter()
            .find(|(f, _)| *f == field)
            .map_or_else(
                || format!("{field} (ldpmf default, not a params.csv row)"),
                |(_, csv)| (*csv).to_string(),
            );
        let value = match &e {
            MatrixParamsError::InvalidValue { value, .. } => *value,
            _ => values
                .iter()
                .find(|(n, _, _)| *n == name)
                .map_or(f64::NAN, |(_, v, _)| *v),
        };
        SingleTetError::Param {
            path: path.to_path_buf(),
            name,
            value,
            fix: e.to_string(),
        }
    })?;
    Ok(params)
}

/// The `params.csv` row that sets each [`MatrixParams`] field (the mapping of [`read_params`]),
/// so that a [`MatrixParams::validate`] failure names the row the user must fix.
const PARAMS_CSV_NAMES: [(&str, &str); 20] = [
    ("density", "Density1"),
    ("e0", "NormalModulus1"),
    ("alpha", "Alpha1"),
    ("sigma_t", "TensileStrength1"),
    ("l_t", "TensileCharacteristicLength1"),
    ("r_st", "ShearStrengthRatio1"),
    ("n_t", "SofteningExponent1"),
    ("sigma_c0", "CompressiveYieldingStrength1"),
    ("h_c0_ratio", "InitialHardeningModulusRatio1"),
    ("h_c1_ratio", "FinalHardeningModulusRatio1"),
    ("kappa_c0", "TransitionalStrainRatio1"),
    ("kappa_c1", "DeviatoricStrainThresholdRatio1"),
    ("kappa_c2", "DeviatoricDamageParameter1"),
    ("mu_0", "InitialFriction1"),
    ("mu_inf", "AsymptoticFriction1"),
    ("sigma_n0", "TransitionalStress1"),
    ("e_d_ratio", "DensificationRatio1"),
    ("beta", "VolumetricDeviatoricCoupling1"),
    ("k_t", "TensileUnloading1"),
    ("r_s", "ShearSoftening1"),
];

/// A piecewise-linear amplitude table of total time (Abaqus `*Amplitude`), held constant
/// outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Amplitude {
    /// Name (`Amp-1`, …).
    pub name: String,
    /// (time s, value) pairs, increasing in time.
    pub points: Vec<(f64, f64)>,
}

impl Amplitude {
    /// Value at total time `t` (s), linear interpolation.
    pub fn at(&self, t: f64) -> f64 {
        let p = &self.points;
        match p.iter().position(|&(ti, _)| ti >= t) {
            None => p.last().map_or(0.0, |q| q.1),
            Some(0) => p[0].1,
            Some(k) => {
                let (t0, v0) = p[k - 1];
                let (t1, v1) = p[k];
                if t1 > t0 {
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                } else {
                    v1
                }
            }
        }
    }
}

/// One prescribed degree of freedom: value(t) = scale × amplitude(t).
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedDof {
    /// Local node index, 0-based.
    pub node: usize,
    /// DOF 0..6: u_x, u_y, u_z (mm), θ_x, θ_y, θ_z (rad).
    pub dof: usize,
    /// Scale factor (`value` column).
    pub scale: f64,
    /// Index into [`PrescribedMotion::amplitudes`].
    pub amplitude: usize,
}

/// The motion of the four nodes: every DOF not prescribed is held at 0 (all DOFs of the
/// single-tet cases are constrained).
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedMotion {
    /// Amplitude tables.
    pub amplitudes: Vec<Amplitude>,
    /// Prescribed (non-zero) DOFs.
    pub dofs: Vec<PrescribedDof>,
}

impl PrescribedMotion {
    /// Reads `bcs.csv` (`node,dof,kind,value,amplitude`, nodes and DOFs 1-based) and
    /// `amplitude.csv` (`amplitude,time,value`).
    pub fn read(bcs: &Path, amplitude: &Path) -> Result<Self, SingleTetError> {
        let mut amplitudes: Vec<Amplitude> = Vec::new();
        let text = read_text(amplitude)?;
        for (k, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let c: Vec<&str> = line.split(',').map(str::trim).collect();
            let parse = |s: &str, what: &str| -> Result<f64, SingleTetError> {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| SingleTetError::Parse {
                        path: amplitude.to_path_buf(),
                        line: k + 1,
                        message: format!("{what} `{s}` is not a finite number; write a number"),
                    })
            };
            if c.len() != 3 {
                return Err(SingleTetError::Parse {
                    path: amplitude.to_path_buf(),
                    line: k + 1,
                    message: format!("expected `amplitude,time,value`, found `{line}`"),
                });
            }
            let (t, v) = (parse(c[1], "time")?, parse(c[2], "value")?);
            match amplitudes.iter_mut().find(|a| a.name == c[0]) {
                Some(a) => {
                    if a.points.last().is_some_and(|p| p.0 > t) {
                        return Err(SingleTetError::Parse {
                            path: amplitude.to_path_buf(),
                            line: k + 1,
                            message: format!("time {t} of `{}` decreases; sort the rows", c[0]),
                        });
                    }
                    a.points.push((t, v));
                }
                None => amplitudes.push(Amplitude {
                    name: c[0].to_string(),
                    points: vec![(t, v)],
                }),
            }
        }
        let mut dofs = Vec::new();
        let text = read_text(bcs)?;
        for (k, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let c: Vec<&str> = line.split(',').map(str::trim).collect();
            let err = |message: String| SingleTetError::Parse {
                path: bcs.to_path_buf(),
                line: k + 1,
                message,
            };
            if c.len() != 5 {
                return Err(err(format!(
                    "expected `node,dof,kind,value,amplitude`, found `{line}`"
                )));
            }
            let node: usize = c[0]
                .parse()
                .ok()
                .filter(|n| (1..=4).contains(n))
                .ok_or_else(|| err(format!("node `{}` is not 1..4", c[0])))?;
            let dof: usize = c[1]
                .parse()
                .ok()
                .filter(|n| (1..=6).contains(n))
                .ok_or_else(|| err(format!("dof `{}` is not 1..6", c[1])))?;
            match c[2] {
                "fixed" => {}
                "prescribed" => {
                    let scale: f64 = c[3]
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            err(format!(
                                "value `{}` is not a finite number; write a number",
                                c[3]
                            ))
                        })?;
                    let amplitude =
                        amplitudes
                            .iter()
                            .position(|a| a.name == c[4])
                            .ok_or_else(|| {
                                err(format!(
                                    "amplitude `{}` is not in {}; add its table",
                                    c[4],
                                    amplitude.display()
                                ))
                            })?;
                    dofs.push(PrescribedDof {
                        node: node - 1,
                        dof: dof - 1,
                        scale,
                        amplitude,
                    });
                }
                other => {
                    return Err(err(format!(
                        "kind `{other}` is neither `fixed` nor `prescribed`"
                    )));
                }
            }
        }
        Ok(Self { amplitudes, dofs })
    }

    /// The DOFs of the four nodes at total time `t` (s).
    pub fn node_dofs(&self, t: f64) -> [NodeDofs; 4] {
        let mut q = [NodeDofs::ZERO; 4];
        for d in &self.dofs {
            let v = d.scale * self.amplitudes[d.amplitude].at(t);
            let target = &mut q[d.node];
            match d.dof {
                0..=2 => target.u[d.dof] += v,
                _ => target.theta[d.dof - 3] += v,
            }
        }
        q
    }

    /// Node translations only, mm (for the tetrahedron's volume).
    pub fn node_translations(q: &[NodeDofs; 4]) -> [Vector3<f64>; 4] {
        q.map(|d| d.u)
    }

    /// End of the longest amplitude table, s.
    pub fn end_time(&self) -> f64 {
        self.amplitudes
            .iter()
            .filter_map(|a| a.points.last().map(|p| p.0))
            .fold(0.0, f64::max)
    }

    /// All breakpoints of the amplitude tables, s, sorted.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self
            .amplitudes
            .iter()
            .flat_map(|a| a.points.iter().map(|p| p.0))
            .collect();
        t.sort_by(f64::total_cmp);
        t.dedup();
        t
    }
}

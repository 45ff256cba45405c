//! Explicit central-difference dynamics of a [`StructuralSystem`] (issue #5, TPB part): the
//! LDPM model with FE end zones, hanging-node ties, rigid plates and a load factor λ(t)
//! prescribed as a history (z = P q + λ g, `ldpmf_assembly::system`).
//!
//! **Scheme.** The same half-step-velocity central difference as [`crate::explicit`], on the
//! unknowns q with a lumped mass M_q:
//!
//! ```text
//! r_n = Pᵀ F(P q_n + λ(t_n) g),      R_n = gᵀ F                (StructuralSystem::trial_residual)
//! v_{n+½} = [(1 − c Δt/2) v_{n−½} − Δt M_q⁻¹ r_n] / (1 + c Δt/2)
//! q_{n+1} = q_n + Δt v_{n+½}
//! ```
//!
//! after which the facet states are committed (`Model::commit`). λ has no inertia of its own:
//! the mass coupling Pᵀ M g λ̈ between the unknowns and the prescribed motion is dropped (it
//! only acts while λ̈ ≠ 0, i.e. during the 2 ms ramp of the TPB deck), and R_n is the force the
//! prescribed DOFs exert on the rest of the system (the load of a platen).
//!
//! **Masses** (from the component masses m_i: LDPM `Model::lumped_diagonal`, FE
//! `FeMesh::lumped_masses`, governing nodes none). For every component row i of P with terms
//! (j, w_j), S_i = Σ_k |w_k|:
//! * an unknown j of a governing node receives the exact block m_i w_j w_k for the terms k of the
//!   same governing node (M_g = Σ_s T_sᵀ M_s T_s, 6×6, as in [`crate::explicit`]);
//! * any other unknown receives the row-sum lumped m_i |w_j| S_i: exact (m_i) for an identity
//!   row, N_a m_s for an LDPM node tied to an FE element with N_a ≥ 0 (`fe::TieSet`'s lumping).
//!
//! The lumped M_q dominates the consistent Pᵀ M_z P (M_q − Pᵀ M_z P is positive semi-definite
//! by Cauchy–Schwarz: (Σ_k w_k x_k)² ≤ S Σ_k |w_k| x_k²), so the Rayleigh quotient gives
//! λ_max(K_q, M_q) ≤ λ_max(K_z, M_z) over the component DOFs that some unknown moves.
//!
//! **Stable step.** Gershgorin on the components, λ_max ≤ max_i R_i / m_i with R_i the absolute
//! row sum of the elastic stiffness (LDPM: `Model::elastic_row_abs_sums`; FE: Σ_e Σ_b |K_e[i, b]|
//! of the element matrices), over the component DOFs i whose row of P is not empty; Δt =
//! safety · 2/√λ_max (safety 0.9). Selective mass scaling raises m_i to R_i (Δt_target /
//! (2 safety))² (translations of a node together, as in [`crate::explicit`]), before the lumping
//! to q; the added mass is reported per part (LDPM, every FE material).
//!
//! **Energies** (Belytschko, Liu, Moran, "Nonlinear finite elements", §6.2.3; the definitions
//! of [`crate::explicit`]): with ΔW = F_n · (z_{n+1} − z_{n−1})/2,
//! W_int += r_n · (q_{n+1} − q_{n−1})/2 + R_n (λ_{n+1} − λ_{n−1})/2, W_ext += R_n (λ_{n+1} −
//! λ_{n−1})/2 (= ∫ R dλ), W_damp += c (M v_{n+½}^mid) · (q_{n+1} − q_{n−1})/2 and W_kin =
//! ½ v_{n+½}ᵀ M_q v_{n+½}. The physical check is the split of W_int into the facets' elastic
//! and dissipated energies and the FE strain energy ([`SystemEnergies::internal_split_error_percent`]).
//!
//! Steps are allocation-free; the update over the unknowns is sequential and the residual is
//! thread-independent, so a run has the same bits with any number of rayon threads.

use ldpmf_assembly::constraint::PiecewiseLinear;
use ldpmf_assembly::nalgebra::{Matrix6, Vector6};
use ldpmf_assembly::system::{StructuralSystem, SystemError};

use crate::explicit::{Energies, ExplicitOptions, MassScaling};

/// Errors of the explicit system solver; each names the value and the fix.
#[derive(Debug, thiserror::Error)]
pub enum ExplicitSystemError {
    /// The structural system rejected the call.
    #[error("explicit system solver: {0}")]
    System(Box<SystemError>),
    /// A bad option.
    #[error("explicit system solver option `{field}` = {value}: {fix}")]
    Option {
        /// Field.
        field: &'static str,
        /// Value given.
        value: f64,
        /// What to do.
        fix: &'static str,
    },
    /// A component DOF that some unknown moves has stiffness but no mass.
    #[error(
        "explicit system solver: {dof} is moved by the unknowns and has stiffness {row_sum:e} \
         N/mm but mass {mass:e} t; fix the mesh (a node without a cell or element?) or \
         constrain it"
    )]
    Massless {
        /// The DOF (display form).
        dof: String,
        /// Its mass, t.
        mass: f64,
        /// Its absolute stiffness row sum.
        row_sum: f64,
    },
    /// An unknown without mass (e.g. a free governing rotation about the line of its slaves).
    #[error(
        "explicit system solver: the mass of {what} is singular or zero; fix or load that DOF, \
         or tie slaves that give it inertia"
    )]
    SingularMass {
        /// Which unknown or governing node.
        what: String,
    },
    /// The solution blew up.
    #[error(
        "explicit system solver: non-finite state at step {step} (t = {time:e} s); the step \
         {dt:e} s is probably above the stable limit: lower `safety` or check the masses"
    )]
    Unstable {
        /// Step number.
        step: u64,
        /// Time, s.
        time: f64,
        /// Step, s.
        dt: f64,
    },
}

impl From<SystemError> for ExplicitSystemError {
    fn from(e: SystemError) -> Self {
        Self::System(Box::new(e))
    }
}

/// Mass of one part of the system, t (translational mass, one node counted once).
#[derive(Debug, Clone, PartialEq)]
pub struct PartMass {
    /// Part name (`LDPM`, `FE material k (E = … MPa, ρ = … t/mm³)`).
    pub part: String,
    /// Physical translational mass, t.
    pub physical_t: f64,
    /// Mass added by the scaling, t.
    pub added_t: f64,
    /// Stable step of the part alone with the physical masses (Gershgorin, before the safety
    /// factor), s.
    pub dt_critical_physical_s: f64,
}

/// The lumped mass of the unknowns (module doc).
#[derive(Debug, Clone)]
struct LumpedMass {
    /// Per unknown: the diagonal mass (0 for governing unknowns), t or t mm².
    diag: Vec<f64>,
    /// Per unknown: 1 / diag (0 for governing unknowns).
    inv_diag: Vec<f64>,
    /// Mass blocks of the governing nodes that have unknowns.
    blocks: Vec<GoverningBlock>,
}

/// The mass block of a governing node over its free DOFs.
#[derive(Debug, Clone)]
struct GoverningBlock {
    /// Unknown of each DOF (ux..rz), `usize::MAX` where the DOF is not an unknown.
    unknowns: [usize; 6],
    /// Mass (identity rows/columns where not an unknown).
    mass: Matrix6<f64>,
    /// Its inverse.
    inverse: Matrix6<f64>,
}

/// Energies of a run, N mm (= mJ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SystemEnergies {
    /// External (∫ R dλ), internal, kinetic and damping works as in [`crate::explicit`].
    pub works: Energies,
    /// Energy dissipated by the facets (committed), N mm.
    pub dissipated: f64,
    /// Recoverable elastic energy of the facets (committed), N mm.
    pub elastic_ldpm: f64,
    /// Strain energy of the FE end zones, N mm.
    pub elastic_fe: f64,
}

impl SystemEnergies {
    /// Energy-balance error |W_ext − W_int − W_kin − W_damp| / max(|W_ext|, |W_int|, W_kin), %.
    pub fn balance_error_percent(&self) -> f64 {
        self.works.balance_error_percent()
    }

    /// Consistency of the internal work with the stored and dissipated energies,
    /// |W_int − (E_el,LDPM + E_el,FE + E_diss)| / max(|W_int|, E_el + E_diss), %.
    pub fn internal_split_error_percent(&self) -> f64 {
        let stored = self.elastic_ldpm + self.elastic_fe + self.dissipated;
        let scale = self.works.internal.abs().max(stored.abs());
        if scale <= 0.0 {
            return 0.0;
        }
        100.0 * (self.works.internal - stored).abs() / scale
    }

    /// Balance with the stored energies in place of W_int:
    /// |W_ext − E_el − E_diss − W_kin − W_damp| / max(|W_ext|, W_kin, E_el + E_diss), %.
    pub fn physical_balance_error_percent(&self) -> f64 {
        let stored = self.elastic_ldpm + self.elastic_fe + self.dissipated;
        let scale = self
            .works
            .external
            .abs()
            .max(self.works.kinetic)
            .max(stored.abs());
        if scale <= 0.0 {
            return 0.0;
        }
        100.0 * (self.works.external - stored - self.works.kinetic - self.works.damping).abs()
            / scale
    }
}

/// State and buffers of the explicit integration of a [`StructuralSystem`].
#[derive(Debug, Clone)]
pub struct ExplicitSystemSolver {
    /// Time step, s.
    pub dt: f64,
    /// Stable step of the (possibly scaled) masses before the safety factor, s.
    pub dt_critical: f64,
    /// Stable step of the physical masses before the safety factor, s.
    pub dt_critical_physical: f64,
    /// Mass per part (physical and added by the scaling).
    pub parts: Vec<PartMass>,
    /// Current time t_n, s.
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Unknowns q_n (mm, rad).
    pub q: Vec<f64>,
    /// Half-step velocities v_{n−½} (mm/s, rad/s).
    pub v: Vec<f64>,
    /// Load factor of the last evaluated state λ_n, mm.
    pub lambda: f64,
    /// Reaction R_n = gᵀ F of the last evaluated state (N per unit pattern: the load).
    pub reaction: f64,
    /// Time of the last evaluated state t_n, s.
    pub evaluated_time: f64,
    /// Gauge values at the last evaluated state (order of `SystemSpec::gauges`), mm.
    pub gauges: Vec<f64>,
    /// Work sums.
    pub works: Energies,
    history: PiecewiseLinear,
    damping: f64,
    mass: LumpedMass,
    q_prev: Vec<f64>,
    q_next: Vec<f64>,
    residual: Vec<f64>,
    accel: Vec<f64>,
    lambda_prev: f64,
}

/// Absolute row sums of the elastic component stiffness, per component DOF (N/mm, N mm/rad).
fn component_row_sums(sys: &StructuralSystem) -> Vec<f64> {
    let lay = *sys.layout();
    let mut rows = vec![0.0; lay.len()];
    let ldpm = sys.model.elastic_row_abs_sums();
    rows[..ldpm.len()].copy_from_slice(&ldpm);
    if let Some(ez) = &sys.end_zones {
        let off = lay.fe_offset();
        for (e, el) in ez.mesh.elements().iter().enumerate() {
            let k = ez.mesh.tets()[e].stiffness(ez.mesh.material_of(e));
            for a in 0..12 {
                let s: f64 = (0..12).map(|b| k[(a, b)].abs()).sum();
                rows[off + 3 * el.nodes[a / 3] + a % 3] += s;
            }
        }
    }
    rows
}

/// Component masses (t, t mm²) and the part of every component node (0 = LDPM, 1 + k = FE
/// material k, governing nodes `usize::MAX`).
fn component_masses(sys: &StructuralSystem) -> (Vec<f64>, Vec<usize>) {
    let lay = *sys.layout();
    let mut m = vec![0.0; lay.len()];
    let ldpm = sys.model.lumped_diagonal();
    m[..ldpm.len()].copy_from_slice(&ldpm);
    let mut part = vec![0usize; lay.n_ldpm];
    if let Some(ez) = &sys.end_zones {
        let off = lay.fe_offset();
        let fe = ez.mesh.lumped_masses();
        for (n, mn) in fe.iter().enumerate() {
            m[off + 3 * n..off + 3 * n + 3].fill(*mn);
        }
        // Part of an FE node: the material that gives it the most mass.
        let n_mat = ez.mesh.materials().len();
        let mut by_mat = vec![0.0; n_mat * lay.n_fe];
        for (e, el) in ez.mesh.elements().iter().enumerate() {
            let me = ez.mesh.tets()[e].lumped_mass(ez.mesh.material_of(e));
            for &n in &el.nodes {
                by_mat[n * n_mat + el.material] += me;
            }
        }
        for n in 0..lay.n_fe {
            let row = &by_mat[n * n_mat..(n + 1) * n_mat];
            let best = (0..n_mat).fold(0, |b, k| if row[k] > row[b] { k } else { b });
            part.push(1 + best);
        }
    }
    part.extend(std::iter::repeat_n(usize::MAX, lay.n_governing));
    (m, part)
}

/// Component node of z index `i` and its first z index (layout of `system::map::Layout`).
fn node_of(lay: &ldpmf_assembly::system::map::Layout, i: usize) -> (usize, usize) {
    if i < lay.fe_offset() {
        (i / 6, 6 * (i / 6))
    } else if i < lay.governing_offset() {
        let j = (i - lay.fe_offset()) / 3;
        (lay.n_ldpm + j, lay.fe_offset() + 3 * j)
    } else {
        let j = (i - lay.governing_offset()) / 6;
        (lay.n_ldpm + lay.n_fe + j, lay.governing_offset() + 6 * j)
    }
}

/// Gershgorin bound max R_i / m_i over the component DOFs some unknown moves, restricted to
/// the nodes of `part` (all parts for `None`); errors on a massless DOF with stiffness.
fn gershgorin(
    sys: &StructuralSystem,
    rows: &[f64],
    mass: &[f64],
    part_of: &[usize],
    part: Option<usize>,
) -> Result<f64, ExplicitSystemError> {
    let lay = *sys.layout();
    let mut lam = 0.0_f64;
    for i in 0..lay.len() {
        if sys.map.row(i).next().is_none() {
            continue;
        }
        let (node, _) = node_of(&lay, i);
        if part.is_some_and(|p| part_of[node] != p) {
            continue;
        }
        if rows[i] > 0.0 {
            if mass[i] <= 0.0 {
                return Err(ExplicitSystemError::Massless {
                    dof: lay.dof_at(i).to_string(),
                    mass: mass[i],
                    row_sum: rows[i],
                });
            }
            lam = lam.max(rows[i] / mass[i]);
        }
    }
    Ok(lam)
}

fn part_name(sys: &StructuralSystem, part: usize) -> String {
    match (part, &sys.end_zones) {
        (0, _) => "LDPM".to_string(),
        (p, Some(ez)) => {
            let m = &ez.mesh.materials()[p - 1];
            format!(
                "FE material {} (E = {} MPa, rho = {:e} t/mm3)",
                p - 1,
                m.young_mpa,
                m.density_t_per_mm3
            )
        }
        (p, None) => format!("part {p}"),
    }
}

/// Lumps the component masses `m` onto the unknowns (module doc).
fn lump(sys: &StructuralSystem, m: &[f64]) -> Result<LumpedMass, ExplicitSystemError> {
    let lay = *sys.layout();
    let nq = sys.n_unknowns();
    // Governing node and DOF slot of every unknown.
    let mut gov_slot: Vec<Option<(usize, usize)>> = vec![None; nq];
    let mut block_of = vec![usize::MAX; lay.n_governing];
    let mut blocks: Vec<GoverningBlock> = Vec::new();
    for (j, slot) in gov_slot.iter_mut().enumerate() {
        let i = sys.map.unknown_dof(j);
        if i >= lay.governing_offset() {
            let g = (i - lay.governing_offset()) / 6;
            let k = (i - lay.governing_offset()) % 6;
            if block_of[g] == usize::MAX {
                block_of[g] = blocks.len();
                blocks.push(GoverningBlock {
                    unknowns: [usize::MAX; 6],
                    mass: Matrix6::zeros(),
                    inverse: Matrix6::zeros(),
                });
            }
            blocks[block_of[g]].unknowns[k] = j;
            *slot = Some((block_of[g], k));
        }
    }
    let mut diag = vec![0.0; nq];
    for (i, &mi) in m.iter().enumerate() {
        if mi == 0.0 {
            continue;
        }
        let s: f64 = sys.map.row(i).map(|(_, w)| w.abs()).sum();
        for (j, wj) in sys.map.row(i) {
            match gov_slot[j] {
                None => diag[j] += mi * wj.abs() * s,
                Some((b, kj)) => {
                    for (k, wk) in sys.map.row(i) {
                        match gov_slot[k] {
                            Some((bk, kk)) if bk == b => blocks[b].mass[(kj, kk)] += mi * wj * wk,
                            _ => blocks[b].mass[(kj, kj)] += mi * wj.abs() * wk.abs(),
                        }
                    }
                }
            }
        }
    }
    let mut inv_diag = vec![0.0; nq];
    for j in 0..nq {
        if gov_slot[j].is_none() {
            if diag[j] > 0.0 {
                inv_diag[j] = 1.0 / diag[j];
            } else {
                return Err(ExplicitSystemError::SingularMass {
                    what: format!("unknown {j} ({})", lay.dof_at(sys.map.unknown_dof(j))),
                });
            }
        }
    }
    for (g, &b) in block_of.iter().enumerate() {
        if b == usize::MAX {
            continue;
        }
        let blk = &mut blocks[b];
        for k in 0..6 {
            if blk.unknowns[k] == usize::MAX {
                for l in 0..6 {
                    blk.mass[(k, l)] = 0.0;
                    blk.mass[(l, k)] = 0.0;
                }
                blk.mass[(k, k)] = 1.0;
            }
        }
        let chol = blk
            .mass
            .cholesky()
            .ok_or_else(|| ExplicitSystemError::SingularMass {
                what: format!("governing node {g} (its free DOFs)"),
            })?;
        blk.inverse = chol.inverse();
    }
    Ok(LumpedMass {
        diag,
        inv_diag,
        blocks,
    })
}

impl ExplicitSystemSolver {
    /// Sets up the masses, the stable step and zero initial conditions at t = 0 for the load
    /// history `history` (λ(t), mm; the TPB deck: ramp to 15 mm/s, then constant velocity).
    pub fn new(
        sys: &StructuralSystem,
        history: PiecewiseLinear,
        opts: &ExplicitOptions,
    ) -> Result<Self, ExplicitSystemError> {
        if !(opts.safety > 0.0 && opts.safety <= 1.0) {
            return Err(ExplicitSystemError::Option {
                field: "safety",
                value: opts.safety,
                fix: "use a value in (0, 1], e.g. 0.9",
            });
        }
        if !(opts.damping >= 0.0 && opts.damping.is_finite()) {
            return Err(ExplicitSystemError::Option {
                field: "damping",
                value: opts.damping,
                fix: "use a finite value >= 0 (1/s)",
            });
        }
        let lay = *sys.layout();
        let rows = component_row_sums(sys);
        let (mut m, part_of) = component_masses(sys);
        let n_parts = 1 + sys
            .end_zones
            .as_ref()
            .map_or(0, |e| e.mesh.materials().len());
        let lam_phys = gershgorin(sys, &rows, &m, &part_of, None)?;
        let dt_phys = 2.0 / lam_phys.sqrt();
        let mut parts = Vec::with_capacity(n_parts);
        for p in 0..n_parts {
            let lam = gershgorin(sys, &rows, &m, &part_of, Some(p))?;
            parts.push(PartMass {
                part: part_name(sys, p),
                physical_t: 0.0,
                added_t: 0.0,
                dt_critical_physical_s: 2.0 / lam.sqrt(),
            });
        }
        let m_phys = m.clone();
        match opts.mass_scaling {
            MassScaling::None => {}
            MassScaling::Uniform(s) => {
                if !(s > 0.0 && s.is_finite()) {
                    return Err(ExplicitSystemError::Option {
                        field: "mass_scaling",
                        value: s,
                        fix: "use a finite factor > 0",
                    });
                }
                m.iter_mut().for_each(|x| *x *= s);
            }
            MassScaling::TargetStep(target) => {
                if !(target > 0.0 && target.is_finite()) {
                    return Err(ExplicitSystemError::Option {
                        field: "mass_scaling target step",
                        value: target,
                        fix: "use a finite step > 0 s",
                    });
                }
                let f = (target / (2.0 * opts.safety)).powi(2);
                let raise = |i: usize, m: &[f64]| {
                    if sys.map.row(i).next().is_some() {
                        m[i].max(rows[i] * f)
                    } else {
                        m[i]
                    }
                };
                for n in 0..lay.n_ldpm {
                    let mt = (0..3).map(|k| raise(6 * n + k, &m)).fold(0.0, f64::max);
                    for k in 0..3 {
                        m[6 * n + k] = mt;
                    }
                    for k in 3..6 {
                        m[6 * n + k] = raise(6 * n + k, &m);
                    }
                }
                for n in 0..lay.n_fe {
                    let o = lay.fe_offset() + 3 * n;
                    let mt = (0..3).map(|k| raise(o + k, &m)).fold(0.0, f64::max);
                    m[o..o + 3].fill(mt);
                }
            }
        }
        // Per-part translational mass (first DOF of every LDPM / FE node).
        for node in 0..lay.n_ldpm + lay.n_fe {
            let i = if node < lay.n_ldpm {
                6 * node
            } else {
                lay.fe_offset() + 3 * (node - lay.n_ldpm)
            };
            let p = &mut parts[part_of[node]];
            p.physical_t += m_phys[i];
            p.added_t += m[i] - m_phys[i];
        }
        let lam = gershgorin(sys, &rows, &m, &part_of, None)?;
        let dt_crit = 2.0 / lam.sqrt();
        let dt = match opts.dt {
            Some(dt) if dt > 0.0 && dt <= dt_crit => dt,
            Some(dt) => {
                return Err(ExplicitSystemError::Option {
                    field: "dt",
                    value: dt,
                    fix: "use a step > 0 and not above the stable step (leave it unset to use \
                          safety x stable step)",
                });
            }
            None => opts.safety * dt_crit,
        };
        let mass = lump(sys, &m)?;
        let nq = sys.n_unknowns();
        let lambda0 = history.value(0.0);
        Ok(Self {
            dt,
            dt_critical: dt_crit,
            dt_critical_physical: dt_phys,
            parts,
            time: 0.0,
            step: 0,
            q: vec![0.0; nq],
            v: vec![0.0; nq],
            lambda: lambda0,
            reaction: 0.0,
            evaluated_time: 0.0,
            gauges: vec![0.0; sys.gauge_terms.len()],
            works: Energies::default(),
            history,
            damping: opts.damping,
            mass,
            q_prev: vec![0.0; nq],
            q_next: vec![0.0; nq],
            residual: vec![0.0; nq],
            accel: vec![0.0; nq],
            lambda_prev: lambda0,
        })
    }

    /// Replaces the load history λ(t) (mm) before the first step, e.g. one whose length
    /// depends on [`Self::dt`] ([`constant_rate_history`]); λ_0 is taken from it.
    pub fn set_load_history(
        &mut self,
        history: PiecewiseLinear,
    ) -> Result<(), ExplicitSystemError> {
        if self.step != 0 {
            return Err(ExplicitSystemError::Option {
                field: "load history",
                value: self.step as f64,
                fix: "set the load history before the first step (the value is the steps done)",
            });
        }
        let lambda0 = history.value(0.0);
        self.history = history;
        self.lambda = lambda0;
        self.lambda_prev = lambda0;
        Ok(())
    }

    /// Restarts the integration at rest from the unknowns `q` (mm, rad; the system's facets
    /// must hold the committed state of `q`): v = 0, time 0 of the load history, work sums
    /// zero. The quasi-static solver's dynamic bridge starts here from its committed state.
    pub fn start_at_rest(&mut self, q: &[f64]) -> Result<(), ExplicitSystemError> {
        if q.len() != self.q.len() {
            return Err(ExplicitSystemError::Option {
                field: "start state",
                value: q.len() as f64,
                fix: "give one value per unknown of the system (the value is the length given)",
            });
        }
        self.q.copy_from_slice(q);
        self.q_prev.copy_from_slice(q);
        self.v.fill(0.0);
        self.time = 0.0;
        self.step = 0;
        self.works = Energies::default();
        let lambda0 = self.history.value(0.0);
        self.lambda = lambda0;
        self.lambda_prev = lambda0;
        Ok(())
    }

    /// Kinetic damping: stops every motion now (v = 0, q_{n−1} = q_n) and returns the kinetic
    /// energy taken out, N mm (dynamic relaxation, Cundall's scheme: called at the kinetic
    /// energy's peaks).
    pub fn arrest(&mut self) -> f64 {
        let k = self.works.kinetic;
        self.v.fill(0.0);
        self.q_prev.copy_from_slice(&self.q);
        self.works.kinetic = 0.0;
        k
    }

    /// Holds the load factor from now on at its value at the current time (mm).
    pub fn hold_load(&mut self) {
        self.history = PiecewiseLinear::constant(self.history.value(self.time));
    }

    /// The load factor λ(t) at the current time (the next step's λ_n), mm.
    pub fn current_lambda(&self) -> f64 {
        self.history.value(self.time)
    }

    /// Total added mass over the physical translational mass, fraction.
    pub fn added_mass_fraction(&self) -> f64 {
        let phys: f64 = self.parts.iter().map(|p| p.physical_t).sum();
        let added: f64 = self.parts.iter().map(|p| p.added_t).sum();
        if phys > 0.0 { added / phys } else { 0.0 }
    }

    /// The lumped mass of every unknown that is not a governing DOF (0 for those), t or t mm².
    pub fn unknown_masses(&self) -> &[f64] {
        &self.mass.diag
    }

    /// The load history λ(t), mm.
    pub fn load_history(&self) -> &PiecewiseLinear {
        &self.history
    }

    /// One central-difference step t_n → t_{n+1} (module doc); commits the facet states.
    pub fn step(&mut self, sys: &mut StructuralSystem) -> Result<(), ExplicitSystemError> {
        let dt = self.dt;
        let c = self.damping;
        let (c_old, c_new) = (1.0 - 0.5 * c * dt, 1.0 / (1.0 + 0.5 * c * dt));
        let lambda_n = self.history.value(self.time);
        let lambda_next = self.history.value(self.time + dt);
        // Nothing reads the facets' trial states before the next step: the sweep commits.
        let reaction = sys.committing_residual(&self.q, lambda_n, &mut self.residual)?;
        // Accelerations a = −M⁻¹ r.
        for ((a, r), im) in self
            .accel
            .iter_mut()
            .zip(&self.residual)
            .zip(&self.mass.inv_diag)
        {
            *a = -r * im;
        }
        for blk in &self.mass.blocks {
            let mut f = Vector6::zeros();
            for (k, &j) in blk.unknowns.iter().enumerate() {
                if j != usize::MAX {
                    f[k] = -self.residual[j];
                }
            }
            let a = blk.inverse * f;
            for (k, &j) in blk.unknowns.iter().enumerate() {
                if j != usize::MAX {
                    self.accel[j] = a[k];
                }
            }
        }
        // Velocities, displacements, works over the diagonal unknowns.
        let mut w_int = 0.0;
        let mut w_damp = 0.0;
        let mut kin = 0.0;
        let nq = self.q.len();
        for j in 0..nq {
            let v_old = self.v[j];
            let v_new = (c_old * v_old + dt * self.accel[j]) * c_new;
            let q1 = self.q[j] + dt * v_new;
            let du2 = 0.5 * (q1 - self.q_prev[j]);
            w_int += self.residual[j] * du2;
            let m = self.mass.diag[j];
            if m > 0.0 {
                w_damp += c * m * 0.5 * (v_old + v_new) * du2;
                kin += 0.5 * m * v_new * v_new;
            }
            self.q_next[j] = q1;
            self.accel[j] = v_old; // keep v_{n−½} for the governing blocks below
            self.v[j] = v_new;
        }
        for blk in &self.mass.blocks {
            let mut v_mid = Vector6::zeros();
            let mut v_new = Vector6::zeros();
            let mut du2 = Vector6::zeros();
            for (k, &j) in blk.unknowns.iter().enumerate() {
                if j != usize::MAX {
                    v_new[k] = self.v[j];
                    v_mid[k] = 0.5 * (self.accel[j] + self.v[j]);
                    du2[k] = 0.5 * (self.q_next[j] - self.q_prev[j]);
                }
            }
            // Identity rows of the unused DOFs meet zero vectors: no contribution.
            w_damp += c * (blk.mass * v_mid).dot(&du2);
            kin += 0.5 * v_new.dot(&(blk.mass * v_new));
        }
        let dl2 = 0.5 * (lambda_next - self.lambda_prev);
        w_int += reaction * dl2;
        let w_ext = reaction * dl2;
        if !(w_int.is_finite() && kin.is_finite()) {
            return Err(ExplicitSystemError::Unstable {
                step: self.step,
                time: self.time,
                dt,
            });
        }
        let z = sys.component_displacements();
        for (g, terms) in self.gauges.iter_mut().zip(&sys.gauge_terms) {
            *g = terms.iter().map(|(i, w)| w * z[*i]).sum();
        }
        std::mem::swap(&mut self.q_prev, &mut self.q);
        std::mem::swap(&mut self.q, &mut self.q_next);
        self.works.internal += w_int;
        self.works.external += w_ext;
        self.works.damping += w_damp;
        self.works.kinetic = kin;
        self.reaction = reaction;
        self.lambda = lambda_n;
        self.evaluated_time = self.time;
        self.lambda_prev = lambda_n;
        self.time += dt;
        self.step += 1;
        Ok(())
    }

    /// The energies now: the work sums and the committed facet and FE energies (the FE strain
    /// energy of the last evaluated state), N mm.
    pub fn energies(&self, sys: &StructuralSystem) -> Result<SystemEnergies, ExplicitSystemError> {
        Ok(SystemEnergies {
            works: self.works,
            dissipated: sys.model.dissipated_energy(),
            elastic_ldpm: sys.model.elastic_energy(),
            elastic_fe: sys.fe_strain_energy()?,
        })
    }
}

/// Segments of the velocity ramp of [`constant_rate_history`].
pub const RAMP_SEGMENTS: usize = 64;

/// λ(t) (mm) of a loading device that starts at rest, reaches `rate_mm_per_s` (mm/s, > 0)
/// with a constant acceleration over `ramp_s` (s, >= 0) and then moves at that rate up to
/// `end_s` (s): λ = v t² / (2 t_r) for t < t_r, λ = v (t − t_r / 2) after
/// (docs/design/explicit-run.md). The parabola is sampled at [`RAMP_SEGMENTS`] + 1 times
/// (λ exact there, linear between); beyond `end_s` λ stays constant (`PiecewiseLinear`).
pub fn constant_rate_history(
    rate_mm_per_s: f64,
    ramp_s: f64,
    end_s: f64,
) -> Result<PiecewiseLinear, ExplicitSystemError> {
    let bad = |field: &'static str, value: f64, fix: &'static str| ExplicitSystemError::Option {
        field,
        value,
        fix,
    };
    if !(rate_mm_per_s.is_finite() && rate_mm_per_s > 0.0) {
        return Err(bad(
            "loading rate",
            rate_mm_per_s,
            "use a finite rate > 0 mm/s",
        ));
    }
    if !(ramp_s.is_finite() && ramp_s >= 0.0) {
        return Err(bad("ramp", ramp_s, "use a finite ramp time >= 0 s"));
    }
    if !(end_s.is_finite() && end_s > ramp_s) {
        return Err(bad(
            "end time",
            end_s,
            "use a finite end time beyond the ramp (s)",
        ));
    }
    let mut times = vec![0.0];
    let mut values = vec![0.0];
    if ramp_s > 0.0 {
        for k in 1..=RAMP_SEGMENTS {
            let t = ramp_s * k as f64 / RAMP_SEGMENTS as f64;
            times.push(t);
            values.push(0.5 * rate_mm_per_s * t * t / ramp_s);
        }
    }
    times.push(end_s);
    values.push(rate_mm_per_s * (end_s - 0.5 * ramp_s));
    PiecewiseLinear::new(0, times, values).map_err(|_| {
        bad(
            "load history",
            end_s,
            "the ramp and end times give no valid history; use a ramp shorter than the run",
        )
    })
}

/// The cross-code TPB deck run with [`ExplicitSystemSolver`] (`cargo xtask verify crosscode
/// --test tpb`).
pub mod benchmark {
    use std::time::Instant;

    use ldpmf_assembly::constraint::PiecewiseLinear;

    use super::{ExplicitSystemSolver, PartMass};
    use crate::explicit::ExplicitOptions;
    use crate::history::History;
    use crate::verify::crosscode::deck::M_TO_MM;
    use crate::verify::crosscode::static_system::StaticBenchmark;
    use crate::verify::crosscode::{Benchmark, CrossError};

    /// Options of an explicit system run of a benchmark.
    #[derive(Debug, Clone, PartialEq)]
    pub struct SystemRunOptions {
        /// Solver options (safety, mass scaling, damping).
        pub explicit: ExplicitOptions,
        /// End time, s (None: the deck's total time).
        pub end_time: Option<f64>,
        /// Output interval, s.
        pub output_every: f64,
        /// Print progress to stderr every this many seconds of wall time (0: never).
        pub progress_every_s: f64,
    }

    /// Result of an explicit system run.
    #[derive(Debug, Clone)]
    pub struct SystemRunResult {
        /// History: `time_s, lambda_mm`, every gauge (`u_mm`, `cmod_mm`), `load_N`, energies.
        pub history: History,
        /// Steps done.
        pub steps: u64,
        /// Time step, s.
        pub dt: f64,
        /// Stable step of the physical masses × safety, s.
        pub dt_physical: f64,
        /// Mass per part.
        pub parts: Vec<PartMass>,
        /// Total added mass fraction.
        pub added_mass: f64,
        /// Number of unknowns.
        pub unknowns: usize,
        /// Wall time of the stepping, s.
        pub wall_s: f64,
        /// Mean wall time per step, ms.
        pub ms_per_step: f64,
    }

    /// The load history λ(t) (mm) of the deck's one non-zero prescribed displacement: the deck
    /// function (m) × 1000 × the sign of its peak (the loading pattern of
    /// [`Benchmark::static_system`] has weight = that sign, so λ is the magnitude).
    pub fn load_history(bench: &Benchmark) -> Result<PiecewiseLinear, CrossError> {
        for bc in &bench.deck.bcs {
            for f in bc.kinematic.iter().flatten() {
                let h = &bench.deck.functions[*f];
                let (t, v) = h.points();
                let peak = v
                    .iter()
                    .fold(0.0f64, |m, x| if x.abs() > m.abs() { *x } else { m });
                if peak != 0.0 {
                    let values = v.iter().map(|x| x * M_TO_MM * peak.signum()).collect();
                    return Ok(PiecewiseLinear::new(*f, t.to_vec(), values)?);
                }
            }
        }
        Err("mechBC.inp: no non-zero prescribed displacement history".into())
    }

    /// Column names of the history.
    pub const ENERGY_COLUMNS: [&str; 9] = [
        "W_ext_Nmm",
        "W_int_Nmm",
        "W_kin_Nmm",
        "W_damp_Nmm",
        "W_dissipated_Nmm",
        "W_elastic_Nmm",
        "W_elastic_fe_Nmm",
        "energy_error_percent",
        "internal_split_error_percent",
    ];

    /// Runs the benchmark's structural system explicitly (module doc of [`super`]).
    pub fn run(
        bench: &Benchmark,
        sb: &mut StaticBenchmark,
        opts: &SystemRunOptions,
    ) -> Result<SystemRunResult, CrossError> {
        if !(opts.output_every.is_finite() && opts.output_every > 0.0) {
            return Err(format!(
                "output_every = {} s: must be a finite time > 0 s (e.g. 1e-4)",
                opts.output_every
            )
            .into());
        }
        let history = load_history(bench)?;
        let sys = &mut sb.system;
        let mut solver = ExplicitSystemSolver::new(sys, history, &opts.explicit)?;
        let end = opts.end_time.unwrap_or(bench.deck.solver.total_time_s);
        let mut cols = vec!["time_s".to_string(), "lambda_mm".to_string()];
        cols.extend(sb.gauge_names.iter().cloned());
        cols.push("load_N".to_string());
        cols.extend(ENERGY_COLUMNS.iter().map(|s| s.to_string()));
        let mut out = History::new(cols);
        let sample = |s: &ExplicitSystemSolver,
                      sys: &ldpmf_assembly::system::StructuralSystem|
         -> Result<Vec<f64>, CrossError> {
            let e = s.energies(sys)?;
            let mut row = vec![s.evaluated_time, s.lambda];
            row.extend_from_slice(&s.gauges);
            row.push(s.reaction);
            row.extend_from_slice(&[
                e.works.external,
                e.works.internal,
                e.works.kinetic,
                e.works.damping,
                e.dissipated,
                e.elastic_ldpm,
                e.elastic_fe,
                e.balance_error_percent(),
                e.internal_split_error_percent(),
            ]);
            Ok(row)
        };
        let t0 = Instant::now();
        let mut last_print = Instant::now();
        let mut next_out = opts.output_every;
        while solver.time < end - 0.5 * solver.dt {
            solver.step(sys)?;
            if solver.evaluated_time >= next_out - 1e-12 {
                out.push(sample(&solver, sys)?)?;
                next_out += opts.output_every;
            }
            if opts.progress_every_s > 0.0
                && last_print.elapsed().as_secs_f64() > opts.progress_every_s
            {
                last_print = Instant::now();
                eprintln!(
                    "  t = {:.5} s, step {}, {:.2} ms/step, u {:.4} mm, load {:.1} N, W_ext {:.4e} \
                     W_kin {:.3e} error {:.3} %",
                    solver.evaluated_time,
                    solver.step,
                    1e3 * t0.elapsed().as_secs_f64() / solver.step as f64,
                    solver.lambda,
                    solver.reaction,
                    solver.works.external,
                    solver.works.kinetic,
                    solver.works.balance_error_percent()
                );
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        out.push(sample(&solver, sys)?)?;
        Ok(SystemRunResult {
            history: out,
            steps: solver.step,
            dt: solver.dt,
            dt_physical: solver.dt_critical_physical * opts.explicit.safety,
            parts: solver.parts.clone(),
            added_mass: solver.added_mass_fraction(),
            unknowns: solver.q.len(),
            wall_s: wall,
            ms_per_step: 1e3 * wall / solver.step.max(1) as f64,
        })
    }
}

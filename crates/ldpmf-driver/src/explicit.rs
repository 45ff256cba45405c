//! Explicit central-difference integration of the constrained LDPM model (issue #5).
//!
//! Central difference in half-step velocity form, lumped (diagonal) mass for the model nodes
//! and the 6×6 mass M_g = Σ T_sᵀ M_s T_s for every rigid-plate governing node:
//!
//! ```text
//! a_n = M⁻¹ (f_ext(t_n) − f_int(u_n))
//! v_{n+½} = [(1 − c Δt/2) v_{n−½} + Δt a_n] / (1 + c Δt/2)     (mass-proportional damping c)
//! u_{n+1} = u_n + Δt v_{n+½}
//! ```
//!
//! Prescribed DOFs take their history value at t_{n+1}; tied DOFs follow their governing node
//! (`ldpmf_assembly::constraint`). Every `internal_forces` call commits the facet states.
//!
//! **Stable step.** Gershgorin on the elastic facet matrices: λ_max(M⁻¹K) ≤ max_i R_i / M_ii with
//! R_i = Σ_f Σ_b |K_f[i, b]| over the non-prescribed model DOFs (tied or free; the constrained
//! system is a subspace, so its highest eigenvalue is not larger), Δt = safety · 2 / √λ
//! (safety 0.9 by default). **Mass scaling** (optional): uniform (all masses × s) or selective
//! to a target step (M_ii raised to R_i (Δt_target / (2 safety))², reported as added mass).
//!
//! **Energy balance** (Belytschko, Liu, Moran, "Nonlinear finite elements", §6.2.3): the
//! internal, external (applied forces and the reactions of prescribed DOFs) and damping works
//! are accumulated with ΔW = F_n · (u_{n+1} − u_{n−1}) / 2 = Δt F_n · v_n; the kinetic energy
//! is taken with the half-step velocity, ½ v_{n+½}ᵀ M v_{n+½}. With these definitions the
//! central-difference update conserves W_ext − W_int − W_damp − W_kin exactly for free DOFs
//! (m (v_{n+½} − v_{n−½}) v_n = ½ m (v_{n+½}² − v_{n−½}²)), so the balance error measures the
//! consistency of the reactions, ties and governing nodes, and round-off; error =
//! |W_ext − W_int − W_kin − W_damp| / max(|W_ext|, |W_int|, W_kin). (With v_n instead, the
//! error oscillates by O(ω Δt) for the highest modes: 0.3–7 % in the free-vibration test after
//! a sudden release.) The facets' dissipated and elastic energies (formulation.md §3.5) split
//! W_int: elastic + dissipated ≈ W_int is the physical check (test and history columns).

use std::path::Path;

use ldpmf_assembly::constraint::{Constraints, DofRole};
use ldpmf_assembly::kinematics::{NodeDofs, NodeLoad};
use ldpmf_assembly::model::{Dof, Model, ModelError, dofs};
use ldpmf_assembly::nalgebra::{Matrix6, Vector6};
use ldpmf_geometry::tessellation::Facet;

/// Errors of the explicit solver.
#[derive(Debug, thiserror::Error)]
pub enum ExplicitError {
    /// The model rejected the call.
    #[error("explicit solver: {0}")]
    Model(Box<ModelError>),
    /// Inconsistent constraints.
    #[error("explicit solver: {0}")]
    Constraint(#[from] ldpmf_assembly::constraint::ConstraintError),
    /// A DOF has no mass.
    #[error(
        "explicit solver: model node {node} DOF {dof} is free but has mass {mass} (a node with no \
         cell?); fix the mesh or constrain the node"
    )]
    Massless {
        /// Node.
        node: usize,
        /// DOF.
        dof: &'static str,
        /// Its mass.
        mass: f64,
    },
    /// A bad option.
    #[error("explicit solver option `{field}` = {value}: {fix}")]
    Option {
        /// Field.
        field: &'static str,
        /// Value given.
        value: f64,
        /// What to do.
        fix: &'static str,
    },
    /// The solution blew up.
    #[error(
        "explicit solver: non-finite displacement at step {step} (t = {time:e} s); the step \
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
    /// VTU output failed.
    #[error("explicit solver snapshot: {0}")]
    Vtk(#[from] ldpmf_geometry::vtk::VtkError),
}

impl From<ModelError> for ExplicitError {
    fn from(e: ModelError) -> Self {
        Self::Model(Box::new(e))
    }
}

/// Mass scaling of the explicit solver (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum MassScaling {
    /// Physical masses.
    #[default]
    None,
    /// All masses times the factor (> 0).
    Uniform(f64),
    /// Raise small masses so that the stable step is at least this (s).
    TargetStep(f64),
}

/// Options of [`ExplicitSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExplicitOptions {
    /// Fraction of the stable step used (0.9 by default).
    pub safety: f64,
    /// Fixed step (s) instead of the stable estimate; must not exceed it.
    pub dt: Option<f64>,
    /// Mass scaling.
    pub mass_scaling: MassScaling,
    /// Mass-proportional damping coefficient c, 1/s (0: none).
    pub damping: f64,
}

impl Default for ExplicitOptions {
    fn default() -> Self {
        Self {
            safety: 0.9,
            dt: None,
            mass_scaling: MassScaling::None,
            damping: 0.0,
        }
    }
}

/// Energies of the run, N mm (= mJ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energies {
    /// Work of applied forces and of the reactions at prescribed DOFs.
    pub external: f64,
    /// Work of the internal forces (elastic + dissipated).
    pub internal: f64,
    /// Kinetic energy ½ v_{n+½}ᵀ M v_{n+½} (half-step velocity, module doc).
    pub kinetic: f64,
    /// Work of the damping forces.
    pub damping: f64,
}

impl Energies {
    /// Energy-balance error, |W_ext − W_int − W_kin − W_damp| / max(|W_ext|, |W_int|, W_kin), %.
    pub fn balance_error_percent(&self) -> f64 {
        let scale = self
            .external
            .abs()
            .max(self.internal.abs())
            .max(self.kinetic);
        if scale <= 0.0 {
            return 0.0;
        }
        100.0 * (self.external - self.internal - self.kinetic - self.damping).abs() / scale
    }
}

/// Mass of every governing node DOF block.
type GovMass = Matrix6<f64>;

/// State and buffers of the explicit integration.
#[derive(Debug, Clone)]
pub struct ExplicitSolver {
    /// Time step, s.
    pub dt: f64,
    /// Stable step of the (possibly scaled) masses before the safety factor, s.
    pub dt_critical: f64,
    /// Stable step of the physical masses before the safety factor, s.
    pub dt_critical_physical: f64,
    /// Lumped mass per model DOF (after scaling), flat `6 n + k`.
    pub mass: Vec<f64>,
    /// Added mass by the scaling over the physical translational mass, fraction.
    pub added_mass_fraction: f64,
    /// Mass matrix of every governing node.
    pub governing_mass: Vec<GovMass>,
    /// Current time t_n, s.
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// Displacements u_n of the model nodes.
    pub u: Vec<NodeDofs>,
    /// Half-step velocities v_{n−½} of the model nodes.
    pub v: Vec<NodeDofs>,
    /// Displacements of the governing nodes.
    pub gov_u: Vec<NodeDofs>,
    /// Half-step velocities of the governing nodes.
    pub gov_v: Vec<NodeDofs>,
    /// Internal forces at u_n (last sweep).
    pub f_int: Vec<NodeLoad>,
    /// Internal forces gathered to the governing nodes, Tᵀ f_int (N, N mm).
    pub gov_f_int: Vec<NodeLoad>,
    /// Reactions at the governing nodes' prescribed DOFs at the last step (N, N mm).
    pub gov_reaction: Vec<NodeLoad>,
    /// Energies.
    pub energies: Energies,
    /// Damping coefficient, 1/s.
    damping: f64,
    f_ext: Vec<NodeLoad>,
    gov_f_ext: Vec<NodeLoad>,
    u_prev: Vec<NodeDofs>,
    u_next: Vec<NodeDofs>,
    gov_u_prev: Vec<NodeDofs>,
}

fn vec6(q: &NodeDofs) -> Vector6<f64> {
    Vector6::new(q.u.x, q.u.y, q.u.z, q.theta.x, q.theta.y, q.theta.z)
}
fn load6(f: &NodeLoad) -> Vector6<f64> {
    Vector6::new(
        f.force.x, f.force.y, f.force.z, f.moment.x, f.moment.y, f.moment.z,
    )
}
fn dofs6(v: &Vector6<f64>) -> NodeDofs {
    NodeDofs::from_vector(v)
}

impl ExplicitSolver {
    /// Sets up masses, the stable step and zero initial conditions at t = 0.
    pub fn new(
        model: &Model,
        cons: &Constraints,
        opts: &ExplicitOptions,
    ) -> Result<Self, ExplicitError> {
        if !(opts.safety > 0.0 && opts.safety <= 1.0) {
            return Err(ExplicitError::Option {
                field: "safety",
                value: opts.safety,
                fix: "use a value in (0, 1], e.g. 0.9",
            });
        }
        if !(opts.damping >= 0.0 && opts.damping.is_finite()) {
            return Err(ExplicitError::Option {
                field: "damping",
                value: opts.damping,
                fix: "use a finite value >= 0 (1/s)",
            });
        }
        let mut mass = model.lumped_diagonal();
        let rows = model.elastic_row_abs_sums();
        let active = |i: usize| !matches!(cons.node_roles[i], DofRole::Prescribed(_));
        let lambda = |m: &[f64]| {
            (0..m.len())
                .filter(|&i| active(i) && m[i] > 0.0)
                .map(|i| rows[i] / m[i])
                .fold(0.0_f64, f64::max)
        };
        let phys_trans: f64 = (0..mass.len()).step_by(6).map(|i| mass[i]).sum();
        let dt_phys = 2.0 / lambda(&mass).sqrt();
        match opts.mass_scaling {
            MassScaling::None => {}
            MassScaling::Uniform(s) => {
                if !(s > 0.0 && s.is_finite()) {
                    return Err(ExplicitError::Option {
                        field: "mass_scaling",
                        value: s,
                        fix: "use a finite factor > 0",
                    });
                }
                mass.iter_mut().for_each(|m| *m *= s);
            }
            MassScaling::TargetStep(target) => {
                if !(target > 0.0 && target.is_finite()) {
                    return Err(ExplicitError::Option {
                        field: "mass_scaling target step",
                        value: target,
                        fix: "use a finite step > 0 s",
                    });
                }
                let f = (target / (2.0 * opts.safety)).powi(2);
                for n in 0..model.n_nodes() {
                    // Same translational mass in x, y, z (isotropic inertia of the cell).
                    let mt = (0..3)
                        .map(|k| rows[6 * n + k] * f)
                        .fold(mass[6 * n], f64::max);
                    for k in 0..3 {
                        mass[6 * n + k] = mt;
                    }
                    for k in 3..6 {
                        mass[6 * n + k] = mass[6 * n + k].max(rows[6 * n + k] * f);
                    }
                }
            }
        }
        let scaled_trans: f64 = (0..mass.len()).step_by(6).map(|i| mass[i]).sum();
        for n in 0..model.n_nodes() {
            for d in Dof::ALL {
                let i = dofs::dof_index(n, d);
                if cons.node_roles[i] == DofRole::Free && mass[i] <= 0.0 {
                    return Err(ExplicitError::Massless {
                        node: n,
                        dof: d.name(),
                        mass: mass[i],
                    });
                }
            }
        }
        let governing_mass = cons.governing_masses(&mass);
        cons.check_governing_masses(&governing_mass)?;
        let dt_crit = 2.0 / lambda(&mass).sqrt();
        let dt = match opts.dt {
            Some(dt) if dt > 0.0 && dt <= dt_crit => dt,
            Some(dt) => {
                return Err(ExplicitError::Option {
                    field: "dt",
                    value: dt,
                    fix: "use a step > 0 and not above the stable step (leave it unset to use \
                          safety x stable step)",
                });
            }
            None => opts.safety * dt_crit,
        };
        let nn = model.n_nodes();
        let ng = cons.n_governing();
        Ok(Self {
            dt,
            dt_critical: dt_crit,
            dt_critical_physical: dt_phys,
            mass,
            added_mass_fraction: scaled_trans / phys_trans - 1.0,
            governing_mass,
            time: 0.0,
            step: 0,
            u: vec![NodeDofs::ZERO; nn],
            v: vec![NodeDofs::ZERO; nn],
            gov_u: vec![NodeDofs::ZERO; ng],
            gov_v: vec![NodeDofs::ZERO; ng],
            f_int: vec![NodeLoad::ZERO; nn],
            gov_f_int: vec![NodeLoad::ZERO; ng],
            gov_reaction: vec![NodeLoad::ZERO; ng],
            energies: Energies::default(),
            damping: opts.damping,
            f_ext: vec![NodeLoad::ZERO; nn],
            gov_f_ext: vec![NodeLoad::ZERO; ng],
            u_prev: vec![NodeDofs::ZERO; nn],
            u_next: vec![NodeDofs::ZERO; nn],
            gov_u_prev: vec![NodeDofs::ZERO; ng],
        })
    }

    /// One central-difference step t_n → t_{n+1} (module doc).
    pub fn step(&mut self, model: &mut Model, cons: &Constraints) -> Result<(), ExplicitError> {
        let dt = self.dt;
        let t1 = self.time + dt;
        let c = self.damping;
        let (c_old, c_new) = (1.0 - 0.5 * c * dt, 1.0 / (1.0 + 0.5 * c * dt));
        model.internal_forces(&self.u, &mut self.f_int)?;
        cons.external_loads(self.time, &mut self.f_ext, &mut self.gov_f_ext);
        self.gov_f_int.iter_mut().for_each(|l| *l = NodeLoad::ZERO);
        cons.gather_to_governing(&self.f_int, &mut self.gov_f_int);

        let mut w_int = 0.0;
        let mut w_ext = 0.0;
        let mut w_damp = 0.0;
        let mut kin = 0.0;
        // Model nodes: u_{n+1} into `u_next` (tied DOFs set from the plates below).
        self.u_next.copy_from_slice(&self.u);
        for n in 0..self.u.len() {
            for d in Dof::ALL {
                let i = dofs::dof_index(n, d);
                let role = cons.node_roles[i];
                if let DofRole::Tied(_) = role {
                    continue;
                }
                let m = self.mass[i];
                let u0 = dofs::get(&self.u[n], d);
                let v_old = dofs::get(&self.v[n], d);
                let fi = dofs::load_component(&self.f_int[n], d);
                let fe = dofs::load_component(&self.f_ext[n], d);
                let (u1, v_new, f_applied) = match role {
                    DofRole::Prescribed(k) => {
                        let u1 = cons.prescribed_value(k as usize, t1);
                        let v_new = (u1 - u0) / dt;
                        let v_mid = 0.5 * (v_old + v_new);
                        // Reaction R = M a + c M v + f_int − f_ext; applied total f_ext + R.
                        let r = m * (v_new - v_old) / dt + c * m * v_mid + fi - fe;
                        (u1, v_new, fe + r)
                    }
                    _ => {
                        let a = (fe - fi) / m;
                        let v_new = (c_old * v_old + dt * a) * c_new;
                        (u0 + dt * v_new, v_new, fe)
                    }
                };
                let v_mid = 0.5 * (v_old + v_new);
                let du2 = 0.5 * (u1 - dofs::get(&self.u_prev[n], d));
                w_ext += f_applied * du2;
                w_damp += c * m * v_mid * du2;
                kin += 0.5 * m * v_new * v_new;
                dofs::set(&mut self.u_next[n], d, u1);
                dofs::set(&mut self.v[n], d, v_new);
            }
        }
        // Governing nodes: M_g a = F on the free DOFs given the prescribed accelerations.
        for g in 0..self.gov_u.len() {
            let mg = &self.governing_mass[g];
            let f = load6(&self.gov_f_ext[g]) - load6(&self.gov_f_int[g]);
            let u0 = vec6(&self.gov_u[g]);
            let v_old = vec6(&self.gov_v[g]);
            let mut u1 = u0;
            let mut a = Vector6::zeros();
            let mut free = [false; 6];
            for d in Dof::ALL {
                let k = d.offset();
                match cons.governing_roles[6 * g + k] {
                    DofRole::Prescribed(p) => {
                        u1[k] = cons.prescribed_value(p as usize, t1);
                        a[k] = ((u1[k] - u0[k]) / dt - v_old[k]) / dt;
                    }
                    _ => free[k] = true,
                }
            }
            if free.iter().any(|&f| f) {
                // M_ff a_f = F_f − c (M v)_f − M_fp a_p, solved as a 6×6 system with identity
                // rows for the prescribed DOFs (stack-allocated, no allocation in the step).
                let mv = mg * v_old;
                let ma_p = mg * a;
                let mut m6 = *mg;
                let mut rhs = a;
                for k in 0..6 {
                    if free[k] {
                        rhs[k] = f[k] - c * mv[k] - ma_p[k];
                    } else {
                        for j in 0..6 {
                            m6[(k, j)] = 0.0;
                            m6[(j, k)] = 0.0;
                        }
                        m6[(k, k)] = 1.0;
                    }
                }
                a = m6.lu().solve(&rhs).ok_or(ExplicitError::Unstable {
                    step: self.step,
                    time: self.time,
                    dt,
                })?;
            }
            let mut v_new = Vector6::zeros();
            for k in 0..6 {
                v_new[k] = if free[k] {
                    v_old[k] + dt * a[k]
                } else {
                    (u1[k] - u0[k]) / dt
                };
                if free[k] {
                    u1[k] = u0[k] + dt * v_new[k];
                }
            }
            let v_mid = 0.5 * (v_old + v_new);
            // Reaction on the prescribed DOFs: R = M a + c M v − F.
            let r_full = mg * a + mg * v_mid * c - f;
            let mut r = Vector6::zeros();
            for k in 0..6 {
                if !free[k] {
                    r[k] = r_full[k];
                }
            }
            let du2 = (u1 - vec6(&self.gov_u_prev[g])) * 0.5;
            w_ext += (load6(&self.gov_f_ext[g]) + r).dot(&du2);
            w_damp += c * (mg * v_mid).dot(&du2);
            kin += 0.5 * v_new.dot(&(mg * v_new));
            self.gov_reaction[g] = NodeLoad::from_vector6(&r);
            self.gov_u_prev[g] = dofs6(&u0);
            self.gov_u[g] = dofs6(&u1);
            self.gov_v[g] = dofs6(&v_new);
        }
        cons.apply_ties(&model.nodes, &self.gov_u, &mut self.u_next);
        // Internal work over every model DOF (free, prescribed and tied).
        for n in 0..self.u.len() {
            let du = (vec6(&self.u_next[n]) - vec6(&self.u_prev[n])) * 0.5;
            w_int += load6(&self.f_int[n]).dot(&du);
        }
        std::mem::swap(&mut self.u_prev, &mut self.u);
        std::mem::swap(&mut self.u, &mut self.u_next);
        if !w_ext.is_finite()
            || !self
                .u
                .iter()
                .all(|q| q.u.x.is_finite() && q.theta.x.is_finite())
        {
            return Err(ExplicitError::Unstable {
                step: self.step,
                time: self.time,
                dt,
            });
        }
        self.energies.internal += w_int;
        self.energies.external += w_ext;
        self.energies.damping += w_damp;
        self.energies.kinetic = kin;
        self.time = t1;
        self.step += 1;
        Ok(())
    }

    /// Loads at the governing node `g` the specimen exerts (Tᵀ f_int of the last sweep), N and
    /// N mm: the "load" gauge of a platen.
    pub fn governing_internal_force(&self, g: usize) -> NodeLoad {
        self.gov_f_int[g]
    }

    /// Writes a VTU snapshot: the facet triangles with crack opening (mm, n/m/l components),
    /// normal and shear stress (MPa), dissipated energy density (MPa) and dissipated energy
    /// (N mm); and a second file `<stem>-nodes.vtu` with node displacements (mm) and rotations.
    pub fn write_snapshot(
        &self,
        model: &Model,
        facets: &[Facet],
        path: &Path,
    ) -> Result<(), ExplicitError> {
        let st = model.committed_states();
        let mut opening = Vec::with_capacity(3 * st.len());
        let mut stress = Vec::with_capacity(3 * st.len());
        let mut diss = Vec::with_capacity(st.len());
        let mut diss_e = Vec::with_capacity(st.len());
        for (f, s) in st.iter().enumerate() {
            let w = s.crack_opening(&model.params, &model.facets.constants[f]);
            opening.extend_from_slice(&[w.n, w.m, w.l]);
            stress.extend_from_slice(&[s.stress.n, s.stress.m, s.stress.l]);
            diss.push(s.dissipated);
            diss_e.push(s.dissipated * model.facets.volume[f]);
        }
        ldpmf_geometry::vtk::write_facets(
            path,
            facets,
            &[
                ("crack_opening_nml_mm", &opening),
                ("stress_nml_MPa", &stress),
                ("dissipated_density_MPa", &diss),
                ("dissipated_Nmm", &diss_e),
            ],
        )?;
        let mut disp = Vec::with_capacity(3 * self.u.len());
        let mut rot = Vec::with_capacity(3 * self.u.len());
        for q in &self.u {
            disp.extend_from_slice(&[q.u.x, q.u.y, q.u.z]);
            rot.extend_from_slice(&[q.theta.x, q.theta.y, q.theta.z]);
        }
        let stem = path.with_extension("");
        let node_path = stem.with_file_name(format!(
            "{}-nodes.vtu",
            stem.file_name()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default()
        ));
        ldpmf_geometry::vtk::write_points(
            &node_path,
            &model.nodes,
            &[("displacement_mm", &disp), ("rotation_rad", &rot)],
        )?;
        Ok(())
    }
}

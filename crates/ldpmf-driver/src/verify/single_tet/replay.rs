//! Replay of a prescribed node motion on one tetrahedron: strains from the kinematics of
//! `ldpmf-assembly` (formulation.md §2), stresses from a facet law (§3), nodal loads summed
//! over the 12 facets, sampled at given output times.

use ldpmf_assembly::kinematics::{BMatrix, NodeLoad, nodal_loads};
use ldpmf_constitutive::matrix::{
    FacetConstants, FacetState, FacetStrain, FacetStress, MatrixParams, update,
};

use super::input::{PrescribedMotion, TetGeometry};

/// A facet law as the replay calls it: new state from the old one, the strain increment and
/// the tetrahedron's volumetric strain (total).
pub trait FacetLaw {
    /// One update of facet `facet` (0..12).
    fn update(
        &self,
        facet: usize,
        state: &FacetState,
        d_eps: FacetStrain,
        eps_v: f64,
    ) -> FacetState;
}

/// The LDPM matrix law of `ldpmf-constitutive` with one [`FacetConstants`] per facet.
#[derive(Debug, Clone)]
pub struct LdpmLaw {
    /// Material.
    pub params: MatrixParams,
    /// Per-facet constants (edge length dependent).
    pub constants: Vec<FacetConstants>,
}

impl LdpmLaw {
    /// Constants for the facets of `geometry`.
    pub fn new(params: MatrixParams, geometry: &TetGeometry) -> Self {
        let constants = geometry
            .facets
            .iter()
            .map(|f| FacetConstants::new(&params, f.geometry.length))
            .collect();
        Self { params, constants }
    }
}

impl FacetLaw for LdpmLaw {
    #[inline]
    fn update(
        &self,
        facet: usize,
        state: &FacetState,
        d_eps: FacetStrain,
        eps_v: f64,
    ) -> FacetState {
        update(&self.params, &self.constants[facet], state, d_eps, eps_v).state
    }
}

/// How the tetrahedron's volumetric strain is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VolumetricMeasure {
    /// (V − V0)/(3 V0) with the current volume V (the VUEL, Chrono; the model's choice).
    #[default]
    Finite,
    /// trace of the small strain / 3 (for the comparison in the documentation only).
    Linearized,
}

/// Strain and stress of one facet at an output time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FacetSample {
    /// Total strain (from the kinematics).
    pub strain: FacetStrain,
    /// Stress, MPa.
    pub stress: FacetStress,
}

/// The state of the tetrahedron at an output time.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Total time, s.
    pub time: f64,
    /// The 12 facets in file order.
    pub facets: Vec<FacetSample>,
    /// Internal force and moment on each node (= the reaction that holds it), N and N mm.
    pub nodes: [NodeLoad; 4],
    /// Volumetric strain of the tetrahedron.
    pub eps_v: f64,
}

/// Replays `motion` from t = 0 with steps of at most `max_step_s` (s), also stepping exactly
/// onto every amplitude breakpoint and every time of `sample_times`, and returns the state at
/// each of `sample_times` (in their order; times must be >= 0). Each step evaluates the DOFs
/// at the step's end, the total facet strains ε = B q (reference configuration, as the
/// VUEL), passes Δε and ε_V to the law, and sums the facets' nodal loads at output times.
pub fn replay(
    geometry: &TetGeometry,
    motion: &PrescribedMotion,
    law: &impl FacetLaw,
    sample_times: &[f64],
    max_step_s: f64,
    volumetric: VolumetricMeasure,
) -> Vec<Sample> {
    let mut knots: Vec<f64> = sample_times
        .iter()
        .copied()
        .chain(motion.breakpoints())
        .chain(std::iter::once(0.0))
        .filter(|t| t.is_finite() && *t >= 0.0)
        .collect();
    knots.sort_by(f64::total_cmp);
    knots.dedup();

    let b: Vec<BMatrix> = geometry
        .facets
        .iter()
        .map(|f| BMatrix::new(&f.geometry))
        .collect();
    let n_f = geometry.facets.len();
    let mut states = vec![FacetState::default(); n_f];
    let mut kin = vec![FacetStrain::default(); n_f];
    let mut eps_v = 0.0;
    let mut at_knot: Vec<Option<Sample>> = vec![None; knots.len()];

    let advance = |t: f64, states: &mut [FacetState], kin: &mut [FacetStrain]| -> f64 {
        let q = motion.node_dofs(t);
        let u = PrescribedMotion::node_translations(&q);
        let ev = match volumetric {
            VolumetricMeasure::Finite => geometry.tet.volumetric_strain(&u),
            VolumetricMeasure::Linearized => geometry.tet.volumetric_strain_linearized(&u),
        };
        for (f, facet) in geometry.facets.iter().enumerate() {
            let e = b[f].strain(&q[facet.node_i], &q[facet.node_j]);
            let d = FacetStrain::new(e.n - kin[f].n, e.m - kin[f].m, e.l - kin[f].l);
            states[f] = law.update(f, &states[f], d, ev);
            kin[f] = e;
        }
        ev
    };

    let mut t_prev = 0.0;
    for (k, &t) in knots.iter().enumerate() {
        if t > t_prev {
            let n = ((t - t_prev) / max_step_s).ceil().max(1.0) as usize;
            for s in 1..=n {
                let ts = if s == n {
                    t
                } else {
                    t_prev + (t - t_prev) * s as f64 / n as f64
                };
                eps_v = advance(ts, &mut states, &mut kin);
            }
            t_prev = t;
        }
        let mut nodes = [NodeLoad::ZERO; 4];
        let mut facets = Vec::with_capacity(n_f);
        for (f, facet) in geometry.facets.iter().enumerate() {
            let loads = nodal_loads(&facet.geometry, &states[f].stress);
            nodes[facet.node_i] += loads.node_i;
            nodes[facet.node_j] += loads.node_j;
            facets.push(FacetSample {
                strain: kin[f],
                stress: states[f].stress,
            });
        }
        at_knot[k] = Some(Sample {
            time: t,
            facets,
            nodes,
            eps_v,
        });
    }

    sample_times
        .iter()
        .map(|t| {
            let k = knots
                .binary_search_by(|x| x.total_cmp(&t.max(0.0)))
                .unwrap_or(0);
            at_knot[k].clone().unwrap_or(Sample {
                time: *t,
                facets: vec![FacetSample::default(); n_f],
                nodes: [NodeLoad::ZERO; 4],
                eps_v: 0.0,
            })
        })
        .collect()
}

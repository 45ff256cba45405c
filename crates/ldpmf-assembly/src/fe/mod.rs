//! Elastic finite-element end zones tied master–slave to the LDPM particles (issue #5; the
//! paper models the ends of the EN 14651 beams this way, formulation.md §5.1; the cross-code
//! TPB benchmark does the same with OAS `MechanicalTet` elements and `MechHangingNode` ties).
//!
//! * [`tet4`]: the linear (constant-strain) tetrahedron — shape-function gradients, B matrix,
//!   12×12 isotropic elastic stiffness, consistent and lumped mass, internal forces.
//! * [`mesh`]: an FE block (nodes with 3 translational DOFs, elements, a material per element):
//!   sparse stiffness and mass (faer), allocation-free parallel internal forces with a result
//!   independent of the thread count, stable explicit step, [`mesh::structured_box`].
//! * [`tie`]: hanging-node ties. An LDPM node inside (or on the face of) an FE element follows
//!   the FE field, u_slave = Σ_a N_a(x_slave) u_a; forces and masses go back through Tᵀ.
//!   Rotations of the slave stay free by default (what the OAS deck does); the alternative
//!   θ_slave = ½ curl u (constant per linear tet) is available ([`tie::RotationTie`]).
//!
//! Units: mm, N, MPa, tonne, s (formulation.md §0). DOF order of an FE node: (u_x, u_y, u_z);
//! of an FE block: node-major, DOF 3 a + i for component i of node a.

pub mod mesh;
pub mod tet4;
pub mod tie;

pub use mesh::{FeElement, FeMesh, FeWorkspace, structured_box};
pub use tet4::{SymmetricTensor, Tet4};
pub use tie::{HangingNode, RotationTie, TieOptions, TieSet};

/// Isotropic linear-elastic material of an FE block (OAS `TensMechMaterial`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticMaterial {
    /// Young's modulus E, MPa.
    pub young_mpa: f64,
    /// Poisson's ratio ν, in (−1, 0.5).
    pub poisson: f64,
    /// Mass density ρ, t/mm³ (2400 kg/m³ = 2.4e-9 t/mm³).
    pub density_t_per_mm3: f64,
}

impl ElasticMaterial {
    /// The cross-code TPB beam concrete (`tpb/oas_input/materials.inp`, material 1):
    /// E = 39 GPa, ν = 0.2, ρ = 2338 kg/m³.
    pub const TPB_BEAM_CONCRETE: Self = Self {
        young_mpa: 39_000.0,
        poisson: 0.2,
        density_t_per_mm3: 2.338e-9,
    };

    /// The cross-code TPB steel platens (`tpb/oas_input/materials.inp`, material 2):
    /// E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³.
    pub const TPB_PLATEN_STEEL: Self = Self {
        young_mpa: 200_000.0,
        poisson: 0.3,
        density_t_per_mm3: 7.8e-9,
    };

    /// A checked material: E > 0 (MPa), −1 < ν < 0.5, ρ ≥ 0 (t/mm³), all finite.
    pub fn new(young_mpa: f64, poisson: f64, density_t_per_mm3: f64) -> Result<Self, FeError> {
        let m = Self {
            young_mpa,
            poisson,
            density_t_per_mm3,
        };
        m.validate(0)?;
        Ok(m)
    }

    /// Checks the ranges of [`ElasticMaterial::new`]; `index` names the material in the error.
    pub fn validate(&self, index: usize) -> Result<(), FeError> {
        let bad = |field: &'static str, value: f64, fix: &'static str| FeError::Material {
            material: index,
            field,
            value,
            fix,
        };
        if !(self.young_mpa.is_finite() && self.young_mpa > 0.0) {
            return Err(bad(
                "young_mpa",
                self.young_mpa,
                "give E > 0 in MPa (39 GPa = 39000)",
            ));
        }
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(bad("poisson", self.poisson, "give -1 < nu < 0.5"));
        }
        if !(self.density_t_per_mm3.is_finite() && self.density_t_per_mm3 >= 0.0) {
            return Err(bad(
                "density_t_per_mm3",
                self.density_t_per_mm3,
                "give rho >= 0 in t/mm^3 (2400 kg/m^3 = 2.4e-9)",
            ));
        }
        Ok(())
    }

    /// Lamé's first parameter λ = E ν / ((1 + ν)(1 − 2ν)), MPa.
    #[inline]
    pub fn lame_lambda(&self) -> f64 {
        let (e, nu) = (self.young_mpa, self.poisson);
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }

    /// Shear modulus μ = E / (2 (1 + ν)), MPa.
    #[inline]
    pub fn shear_modulus(&self) -> f64 {
        self.young_mpa / (2.0 * (1.0 + self.poisson))
    }

    /// P-wave (dilatational) speed c_p = sqrt((λ + 2μ)/ρ), mm/s; infinite for ρ = 0.
    pub fn dilatational_wave_speed(&self) -> f64 {
        ((self.lame_lambda() + 2.0 * self.shear_modulus()) / self.density_t_per_mm3).sqrt()
    }
}

/// Errors of the FE end zones. Each names the element, node or field, the bad value and a fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeError {
    /// A material parameter out of range.
    #[error("FE material {material}: field `{field}` = {value:e} is invalid: {fix}")]
    Material {
        /// Index of the material in the block's material list.
        material: usize,
        /// The field.
        field: &'static str,
        /// The value found.
        value: f64,
        /// How to fix it.
        fix: &'static str,
    },
    /// A (nearly) flat tetrahedron.
    #[error(
        "FE tetrahedron {element} with nodes {nodes:?} has volume {volume_mm3:e} mm^3 (relative \
         to its edge length cubed: {ratio:e}): its nodes are (nearly) coplanar; remove the sliver \
         or fix the node coordinates"
    )]
    DegenerateElement {
        /// Element index (0 for a lone [`Tet4`]).
        element: usize,
        /// Node coordinates, mm.
        nodes: [[f64; 3]; 4],
        /// Volume, mm³.
        volume_mm3: f64,
        /// 6 V / L³ with L the longest edge (0.707 for the regular tetrahedron).
        ratio: f64,
    },
    /// A node coordinate is NaN or infinite.
    #[error("FE node {node} has a non-finite coordinate {coords:?} mm; fix the node list")]
    NonFiniteNode {
        /// Node index.
        node: usize,
        /// Its coordinates, mm.
        coords: [f64; 3],
    },
    /// An element refers to a node that does not exist.
    #[error(
        "FE element {element} refers to node {node}, but the block has {nodes} nodes \
         (0-based); fix the connectivity or the node-index offset"
    )]
    NodeIndex {
        /// Element index.
        element: usize,
        /// The bad node index.
        node: usize,
        /// Number of nodes of the block.
        nodes: usize,
    },
    /// An element refers to a material that does not exist.
    #[error(
        "FE element {element} refers to material {material}, but the block has {materials} \
         materials (0-based); fix the material index"
    )]
    MaterialIndex {
        /// Element index.
        element: usize,
        /// The bad material index.
        material: usize,
        /// Number of materials of the block.
        materials: usize,
    },
    /// A slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}; pass one entry per {per}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length found.
        got: usize,
        /// What one entry stands for.
        per: &'static str,
    },
    /// An LDPM node to tie lies in no FE element.
    #[error(
        "LDPM node {slave} at ({x}, {y}, {z}) mm lies in no FE element (nearest element \
         {nearest:?} is {distance_mm:e} mm away, tolerance {tolerance_mm:e} mm); check that the \
         interface nodes lie on the FE block, or raise `TieOptions::tolerance_mm`"
    )]
    NotInMesh {
        /// LDPM node index.
        slave: usize,
        /// Position, mm.
        x: f64,
        /// Position, mm.
        y: f64,
        /// Position, mm.
        z: f64,
        /// Nearest candidate element found by the grid search, if any.
        nearest: Option<usize>,
        /// Distance outside that element, mm.
        distance_mm: f64,
        /// The tolerance used, mm.
        tolerance_mm: f64,
    },
    /// A hanging node given with an element (OAS deck) that does not contain it.
    #[error(
        "hanging node: LDPM node {slave} at ({x}, {y}, {z}) mm is {distance_mm:e} mm outside \
         the FE element {element} it is tied to (tolerance {tolerance_mm:e} mm); check the \
         element-index offset (OAS counts elements after the LDPM tets) or the units (m vs mm)"
    )]
    OutsideElement {
        /// LDPM node index.
        slave: usize,
        /// FE element index (local to the block).
        element: usize,
        /// Position, mm.
        x: f64,
        /// Position, mm.
        y: f64,
        /// Position, mm.
        z: f64,
        /// Distance outside the element, mm.
        distance_mm: f64,
        /// The tolerance used, mm.
        tolerance_mm: f64,
    },
    /// The element index of a hanging node does not exist.
    #[error(
        "hanging node: LDPM node {slave} is tied to FE element {element}, but the block has \
         {elements} elements; check the element-index offset"
    )]
    ElementIndex {
        /// LDPM node index.
        slave: usize,
        /// The bad element index.
        element: usize,
        /// Number of elements of the block.
        elements: usize,
    },
    /// Bad input to [`mesh::structured_box`] or [`TieOptions`].
    #[error("{what} = {value}: {fix}")]
    BadArgument {
        /// Which argument.
        what: &'static str,
        /// Its value, printed.
        value: String,
        /// How to fix it.
        fix: &'static str,
    },
    /// faer could not build a sparse matrix (should not happen: indices are checked).
    #[error("sparse matrix assembly of the FE block failed: {0}")]
    Sparse(String),
}

//! Volumetric strain of a tetrahedron (formulation.md §2, last item; §3 step 3 uses it).
//!
//! ε_V = (V − V0) / (3 V0), shared by the 12 facets of the tetrahedron. V is the volume of
//! the tetrahedron spanned by the *current* node positions x + u (finite, not linearized):
//! this is what the Abaqus VUEL of the cross-code benchmark does (`VUEL_LDPM_v2.for`, 2020:
//! both volumes from the triple product, ε_V set to 0 when |V − V0| is below machine epsilon).
//! Under the 20–33 % compressions of the single-tetrahedron suite the linearized form
//! (trace of the small strain / 3) would differ by a factor up to 1.4; see
//! `docs/design/kinematics-and-single-tet.md`. Rotations of the nodes do not change V.

use ldpmf_geometry::tessellation::signed_tet_volume;
use nalgebra::{Point3, Vector3};

/// Errors of tetrahedron geometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TetrahedronError {
    /// The reference volume is (nearly) zero: the four nodes are coplanar.
    #[error(
        "tetrahedron with nodes {nodes:?} has volume {volume_mm3:e} mm^3 (at most {min_mm3:e}): \
         its nodes are (nearly) coplanar; fix the mesh (remove the sliver) or its node coordinates"
    )]
    Degenerate {
        /// The node positions, mm.
        nodes: [[f64; 3]; 4],
        /// The volume found, mm³.
        volume_mm3: f64,
        /// The smallest volume accepted, mm³.
        min_mm3: f64,
    },
}

/// Signed volume of the tetrahedron (x0, x1, x2, x3), mm³: a thin wrapper over the
/// workspace's one implementation, [`ldpmf_geometry::tessellation::signed_tet_volume`]
/// (det[x1−x0, x2−x0, x3−x0] / 6, positive for a right-handed node order).
#[inline]
pub fn signed_volume(x: &[Point3<f64>; 4]) -> f64 {
    signed_tet_volume(&x[0], &x[1], &x[2], &x[3])
}

/// Volumetric strain from the reference and current volumes (mm³), ε_V = (V − V0)/(3 V0)
/// (formulation.md §2). Both volumes are taken by absolute value, as in the VUEL.
#[inline]
pub fn volumetric_strain_from_volumes(v0: f64, v: f64) -> f64 {
    let (v0, v) = (v0.abs(), v.abs());
    let dv = v - v0;
    if dv.abs() < f64::EPSILON {
        0.0
    } else {
        dv / (3.0 * v0)
    }
}

/// A tetrahedron of the lattice in its reference configuration: the four node positions and
/// the reference volume V0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tetrahedron {
    /// Reference node positions, mm.
    pub nodes: [Point3<f64>; 4],
    /// Reference volume V0 > 0, mm³.
    pub volume0: f64,
}

impl Tetrahedron {
    /// Smallest reference volume accepted, mm³ (the VUEL's guard is 1e-10 mm³).
    pub const MIN_VOLUME_MM3: f64 = 1e-10;

    /// From the four reference node positions (mm); fails on a (nearly) flat tetrahedron.
    pub fn new(nodes: [Point3<f64>; 4]) -> Result<Self, TetrahedronError> {
        let v = signed_volume(&nodes).abs();
        if v.is_nan() || v <= Self::MIN_VOLUME_MM3 {
            return Err(TetrahedronError::Degenerate {
                nodes: nodes.map(|p| [p.x, p.y, p.z]),
                volume_mm3: v,
                min_mm3: Self::MIN_VOLUME_MM3,
            });
        }
        Ok(Self { nodes, volume0: v })
    }

    /// Volume with the nodes displaced by `u` (mm), mm³ (unsigned).
    #[inline]
    pub fn current_volume(&self, u: &[Vector3<f64>; 4]) -> f64 {
        let x = [
            self.nodes[0] + u[0],
            self.nodes[1] + u[1],
            self.nodes[2] + u[2],
            self.nodes[3] + u[3],
        ];
        signed_volume(&x).abs()
    }

    /// Volumetric strain ε_V = (V − V0)/(3 V0) with V the current (finite) volume
    /// (formulation.md §2), for node displacements `u` (mm).
    #[inline]
    pub fn volumetric_strain(&self, u: &[Vector3<f64>; 4]) -> f64 {
        volumetric_strain_from_volumes(self.volume0, self.current_volume(u))
    }

    /// Linearized volumetric strain, trace(ε_small)/3 = (1/(3 V0)) Σ_k (∂V/∂x_k)·u_k. For
    /// comparison only; the model uses [`Tetrahedron::volumetric_strain`].
    pub fn volumetric_strain_linearized(&self, u: &[Vector3<f64>; 4]) -> f64 {
        let x = &self.nodes;
        // ∂V/∂x_k = (area vector of the face opposite k) / 3, pointing towards node k.
        let grad = |a: usize, b: usize, c: usize, k: usize| -> Vector3<f64> {
            let n = (x[b] - x[a]).cross(&(x[c] - x[a])) / 6.0;
            if n.dot(&(x[k] - x[a])) >= 0.0 { n } else { -n }
        };
        let g = [
            grad(1, 2, 3, 0),
            grad(0, 2, 3, 1),
            grad(0, 1, 3, 2),
            grad(0, 1, 2, 3),
        ];
        let dv: f64 = g.iter().zip(u.iter()).map(|(g, u)| g.dot(u)).sum();
        dv / (3.0 * self.volume0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regular() -> Tetrahedron {
        Tetrahedron::new([
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.5, 0.866_025_403_8, 0.0),
            Point3::new(0.5, 0.288_675_134_6, 0.816_496_580_9),
        ])
        .expect("regular tet")
    }

    #[test]
    fn regular_unit_tet_volume() {
        assert!((regular().volume0 - 0.117_851_130_2).abs() < 1e-9);
    }

    #[test]
    fn homogeneous_expansion() {
        let t = regular();
        let e = 0.01;
        let u = t.nodes.map(|p| p.coords * e);
        let exact = ((1.0 + e).powi(3) - 1.0) / 3.0;
        assert!((t.volumetric_strain(&u) - exact).abs() < 1e-14);
        assert!((t.volumetric_strain_linearized(&u) - e).abs() < 1e-14);
    }

    #[test]
    fn flat_tet_is_an_error() {
        let r = Tetrahedron::new([
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ]);
        assert!(matches!(r, Err(TetrahedronError::Degenerate { .. })));
    }
}

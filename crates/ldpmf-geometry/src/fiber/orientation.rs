//! Fiber orientation laws: isotropic (uniform on the unit sphere, formulation.md §4.1) and the
//! Dimroth-Watson axial distribution around a preferred axis.

use nalgebra::{Unit, Vector3};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

use super::FiberError;

/// How fiber directions are drawn. Fibers are undirected: d and -d are the same fiber, so the
/// laws are axial (symmetric under d -> -d).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Orientation {
    /// Uniform on the unit sphere: cos(theta) uniform in [-1, 1], phi uniform in [0, 2 pi)
    /// (formulation.md §4.1; a uniform theta would crowd the poles).
    #[default]
    Isotropic,
    /// Dimroth-Watson distribution around `axis`: probability density on the sphere
    /// f(d) = exp(kappa (axis . d)^2) / C(kappa).
    ///
    /// `kappa` (dimensionless strength): 0 is isotropic; kappa > 0 concentrates the fibers
    /// along the axis (flow alignment, kappa = 10 gives E[(axis.d)^2] = 0.893, isotropic 1/3);
    /// kappa < 0 lays them in the plane normal to the axis (a "girdle", e.g. fibers settled
    /// flat in a slab cast horizontally; kappa = -10 gives E[(axis.d)^2] = 0.0500).
    /// Reference: Watson, G. S. (1965), Equatorial distributions on a sphere, Biometrika 52;
    /// Mardia & Jupp, Directional Statistics (2000), §9.4.2.
    Watson {
        /// Preferred axis (any length > 0, normalised on use).
        axis: [f64; 3],
        /// Concentration kappa, dimensionless, finite.
        kappa: f64,
    },
}

impl Orientation {
    /// Check the parameters (axis non-zero and finite, kappa finite).
    pub fn validate(&self, field: &str) -> Result<(), FiberError> {
        match self {
            Orientation::Isotropic => Ok(()),
            Orientation::Watson { axis, kappa } => {
                unit_axis(axis, &format!("{field}.axis"))?;
                if !kappa.is_finite() {
                    return Err(FiberError::InvalidSpec {
                        field: format!("{field}.kappa"),
                        value: format!("{kappa}"),
                        fix: "kappa must be a finite number (0 isotropic, > 0 along the axis, \
                              < 0 in the plane normal to it)"
                            .into(),
                    });
                }
                Ok(())
            }
        }
    }

    /// Draw one unit direction. Call [`Orientation::validate`] first: an invalid axis falls
    /// back to e_z.
    pub fn sample(&self, rng: &mut dyn RngCore) -> Vector3<f64> {
        match self {
            Orientation::Isotropic => isotropic_direction(rng),
            Orientation::Watson { axis, kappa } => {
                let axis = unit_axis(axis, "axis").unwrap_or(Vector3::z_axis());
                watson_direction(&axis, *kappa, rng)
            }
        }
    }
}

/// The unit vector of `axis`, or a typed error naming `field` when it is zero or not finite.
pub(crate) fn unit_axis(axis: &[f64; 3], field: &str) -> Result<Unit<Vector3<f64>>, FiberError> {
    let v = Vector3::new(axis[0], axis[1], axis[2]);
    let n = v.norm();
    if n.is_finite() && n > 0.0 {
        Ok(Unit::new_unchecked(v / n))
    } else {
        Err(FiberError::InvalidSpec {
            field: field.into(),
            value: format!("{axis:?}"),
            fix: "give a non-zero finite vector, e.g. [0.0, 0.0, 1.0]".into(),
        })
    }
}

/// Uniform direction on the unit sphere: z = cos(theta) uniform in [-1, 1], phi uniform.
#[inline]
pub(crate) fn isotropic_direction(rng: &mut dyn RngCore) -> Vector3<f64> {
    let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(s * phi.cos(), s * phi.sin(), z)
}

/// An orthonormal pair (e1, e2) normal to the unit vector `axis` (deterministic choice).
pub(crate) fn normal_pair(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = axis.cross(&helper).normalize();
    let e2 = axis.cross(&e1);
    (e1, e2)
}

/// Direction from the Dimroth-Watson law: t = |axis . d| has density proportional to
/// exp(kappa t^2) on [0, 1] (the surface measure of the sphere is uniform in t), the sign of t
/// and the azimuth phi are uniform.
pub(crate) fn watson_direction(
    axis: &Vector3<f64>,
    kappa: f64,
    rng: &mut dyn RngCore,
) -> Vector3<f64> {
    let t = watson_abs_cos(kappa, rng);
    let t = if rng.random::<bool>() { t } else { -t };
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let s = (1.0 - t * t).max(0.0).sqrt();
    let (e1, e2) = normal_pair(axis);
    (t * axis + s * (phi.cos() * e1 + phi.sin() * e2)).normalize()
}

/// Sample t in [0, 1] with density proportional to exp(kappa t^2), by rejection:
/// kappa > 0 from the envelope exp(kappa t) (ratio exp(kappa (t^2 - t)) <= 1, acceptance at
/// least 1/2); -1 <= kappa <= 0 from the uniform (acceptance at least 1/e); kappa < -1 from
/// the half-normal with variance 1/(2 |kappa|) truncated to [0, 1] (exact, acceptance at
/// least 0.84).
fn watson_abs_cos(kappa: f64, rng: &mut dyn RngCore) -> f64 {
    if kappa == 0.0 {
        return rng.random::<f64>();
    }
    loop {
        if kappa > 0.0 {
            let u: f64 = rng.random();
            // Inverse CDF of exp(kappa t) on [0, 1], written to avoid overflow of e^kappa.
            let t = 1.0 + (u + (1.0 - u) * (-kappa).exp()).ln() / kappa;
            let t = t.clamp(0.0, 1.0);
            if rng.random::<f64>() < (kappa * (t * t - t)).exp() {
                return t;
            }
        } else if kappa >= -1.0 {
            let t: f64 = rng.random();
            if rng.random::<f64>() < (kappa * t * t).exp() {
                return t;
            }
        } else {
            let sigma = (0.5 / -kappa).sqrt();
            let t = (standard_normal(rng) * sigma).abs();
            if t <= 1.0 {
                return t;
            }
        }
    }
}

/// A standard normal variate (Box-Muller, one of the pair), deterministic in the rng stream.
#[inline]
pub(crate) fn standard_normal(rng: &mut dyn RngCore) -> f64 {
    // 1 - U in (0, 1] keeps the logarithm finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// E[t^2] under density exp(kappa t^2) on [0, 1], by composite Simpson (2000 intervals).
    pub(crate) fn watson_mean_t2(kappa: f64) -> f64 {
        let n = 2000;
        let h = 1.0 / n as f64;
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..=n {
            let t = k as f64 * h;
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let f = (kappa * t * t).exp();
            num += w * t * t * f;
            den += w * f;
        }
        num / den
    }

    #[test]
    fn watson_second_moment_matches_integral() {
        for kappa in [-50.0, -10.0, -3.0, -0.5, 0.0, 0.7, 3.0, 10.0, 200.0] {
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
            let n = 40_000;
            let mut sum = 0.0;
            for _ in 0..n {
                let d = watson_direction(&axis, kappa, &mut rng);
                assert!((d.norm() - 1.0).abs() < 1e-12);
                sum += axis.dot(&d).powi(2);
            }
            let mean = sum / n as f64;
            let exact = watson_mean_t2(kappa);
            // Standard error of t^2 is below 0.3/sqrt(n) = 0.0015: 5 sigma.
            assert!(
                (mean - exact).abs() < 0.0075,
                "kappa {kappa}: sample {mean}, exact {exact}"
            );
        }
        assert!((watson_mean_t2(10.0) - 0.8927).abs() < 1e-3);
        assert!((watson_mean_t2(-10.0) - 0.0500).abs() < 1e-3);
    }
}

//! Mix design → simulated aggregate volume and particle sizes (formulation.md §1.1, §1.2).
//!
//! Mix quantities per cubic metre of concrete in kg/m^3 (as in mix tables), densities in
//! kg/m^3, particle diameters in mm, volumes in mm^3.
//!
//! - Aggregate volume fraction v_a = 1 - c/rho_c - (w/c) c/rho_w - v_air (§1.1); a given a/c
//!   with an aggregate density is a consistency check v_a ~ (a/c) c / rho_agg.
//! - Only particles d0 <= d <= da are simulated: v_a0 = (1 - F(d0)) v_a with F the mass
//!   passing fraction of the grading; for Fuller F(d) = (d/da)^nF, so v_a0 = [1 - (d0/da)^nF]
//!   v_a.
//! - Sizes by the inverse number CDF (§1.2): Fuller d = d0 [1 - P (1 - (d0/da)^q)]^(-1/q),
//!   q = 3 - nF; drawn until the particle volume reaches V_a0 = v_a0 V (the surplus particle
//!   dropped), sorted large to small.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Errors of the mix design. Messages name the field (as in a scenario file), the bad value
/// and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MixError {
    /// A number is out of its range.
    #[error("mix: `{field}` = {value} is invalid: {fix}")]
    Invalid {
        /// Field path, e.g. `mix.water_cement_ratio`.
        field: String,
        /// The value given.
        value: f64,
        /// What to write instead.
        fix: String,
    },
    /// d0 is not smaller than da.
    #[error(
        "mix: d0 > da: the smallest simulated diameter `{field_min}` = {d0} mm is not below the \
         largest `{field_max}` = {da} mm; give d0 < da (paper: d0 = 10, da = 22 mm)"
    )]
    MinAboveMax {
        /// Field of d0.
        field_min: String,
        /// d0, mm.
        d0: f64,
        /// Field of da.
        field_max: String,
        /// da, mm.
        da: f64,
    },
    /// The sieve curve is not a non-decreasing passing curve ending at 100 %.
    #[error("mix: sieve curve point {index} (size {size} mm, passing {passing}): {fix}")]
    SieveCurve {
        /// 0-based index of the point in `mix.grading.sieves`.
        index: usize,
        /// Sieve size, mm.
        size: f64,
        /// Passing mass fraction.
        passing: f64,
        /// What is wrong and how to fix it.
        fix: String,
    },
    /// The volumes of cement, water and air leave no room for aggregate.
    #[error(
        "mix: no room for aggregate: v_a = 1 - c/rho_c - (w/c) c/rho_w - v_air = {v_a:.4}; \
         reduce `mix.cement_kg_m3`, `mix.water_cement_ratio` or `mix.air_fraction`"
    )]
    NoAggregate {
        /// The aggregate volume fraction computed.
        v_a: f64,
    },
}

fn invalid(field: &str, value: f64, fix: &str) -> MixError {
    MixError::Invalid {
        field: field.to_string(),
        value,
        fix: fix.to_string(),
    }
}

fn check_positive(field: &str, value: f64, fix: &str) -> Result<(), MixError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, fix))
    }
}

/// One point of a measured sieve curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SievePoint {
    /// Sieve opening, mm.
    pub size_mm: f64,
    /// Mass fraction passing the sieve, 0..1.
    pub passing: f64,
}

/// The aggregate grading: which particle sizes, in which proportions (formulation.md §1.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Grading {
    /// Fuller curve: mass passing F(d) = (d/da)^nF.
    Fuller {
        /// d0, the smallest simulated diameter, mm.
        min_diameter_mm: f64,
        /// da, the largest diameter, mm.
        max_diameter_mm: f64,
        /// Fuller exponent nF (0.5 in the paper), 0 < nF < 3.
        exponent: f64,
    },
    /// Measured sieve curve: mass passing at each sieve, linear in d between sieves (so the
    /// number density within a sieve interval is proportional to d^-3). The last point must
    /// pass 100 %; its size is da.
    Sieve {
        /// d0, the smallest simulated diameter, mm (inside the curve's size range).
        min_diameter_mm: f64,
        /// Points in increasing size, non-decreasing passing, last passing = 1.
        sieves: Vec<SievePoint>,
    },
}

impl Grading {
    /// The paper's grading (Table 3): Fuller, d0 = 10 mm, da = 22 mm, nF = 0.5.
    pub fn paper() -> Grading {
        Grading::Fuller {
            min_diameter_mm: 10.0,
            max_diameter_mm: 22.0,
            exponent: 0.5,
        }
    }

    /// d0, the smallest simulated diameter, mm.
    pub fn d0(&self) -> f64 {
        match self {
            Grading::Fuller {
                min_diameter_mm, ..
            }
            | Grading::Sieve {
                min_diameter_mm, ..
            } => *min_diameter_mm,
        }
    }

    /// da, the largest diameter, mm.
    pub fn da(&self) -> f64 {
        match self {
            Grading::Fuller {
                max_diameter_mm, ..
            } => *max_diameter_mm,
            Grading::Sieve { sieves, .. } => sieves.last().map_or(f64::NAN, |p| p.size_mm),
        }
    }

    /// Checks the numbers: d0 < da, 0 < nF < 3, a valid sieve curve.
    pub fn validate(&self) -> Result<(), MixError> {
        match self {
            Grading::Fuller {
                min_diameter_mm,
                max_diameter_mm,
                exponent,
            } => {
                check_positive(
                    "mix.grading.min_diameter_mm",
                    *min_diameter_mm,
                    "give d0 in mm, e.g. 10.0",
                )?;
                check_positive(
                    "mix.grading.max_diameter_mm",
                    *max_diameter_mm,
                    "give da in mm, e.g. 22.0",
                )?;
                if !(exponent.is_finite() && *exponent > 0.0 && *exponent < 3.0) {
                    return Err(invalid(
                        "mix.grading.exponent",
                        *exponent,
                        "the Fuller exponent nF must lie in (0, 3); the paper uses 0.5",
                    ));
                }
                if min_diameter_mm >= max_diameter_mm {
                    return Err(MixError::MinAboveMax {
                        field_min: "mix.grading.min_diameter_mm".into(),
                        d0: *min_diameter_mm,
                        field_max: "mix.grading.max_diameter_mm".into(),
                        da: *max_diameter_mm,
                    });
                }
                Ok(())
            }
            Grading::Sieve {
                min_diameter_mm,
                sieves,
            } => {
                check_positive(
                    "mix.grading.min_diameter_mm",
                    *min_diameter_mm,
                    "give d0 in mm, e.g. 4.0",
                )?;
                if sieves.len() < 2 {
                    return Err(invalid(
                        "mix.grading.sieves",
                        sieves.len() as f64,
                        "give at least two sieve points (size_mm, passing)",
                    ));
                }
                for (index, p) in sieves.iter().enumerate() {
                    let bad = |fix: &str| MixError::SieveCurve {
                        index,
                        size: p.size_mm,
                        passing: p.passing,
                        fix: fix.to_string(),
                    };
                    if !(p.size_mm.is_finite() && p.size_mm > 0.0) {
                        return Err(bad("the size must be a positive length in mm"));
                    }
                    if !(p.passing.is_finite() && (0.0..=1.0).contains(&p.passing)) {
                        return Err(bad("passing is a mass fraction in [0, 1] (45 % is 0.45)"));
                    }
                    if index > 0 {
                        let q = &sieves[index - 1];
                        if p.size_mm <= q.size_mm {
                            return Err(bad("sizes must increase from point to point"));
                        }
                        if p.passing < q.passing {
                            return Err(bad("passing must not decrease with the size"));
                        }
                    }
                }
                let last = sieves[sieves.len() - 1];
                if last.passing != 1.0 {
                    return Err(MixError::SieveCurve {
                        index: sieves.len() - 1,
                        size: last.size_mm,
                        passing: last.passing,
                        fix: "the largest sieve must pass everything (passing 1.0)".into(),
                    });
                }
                let da = last.size_mm;
                if *min_diameter_mm >= da {
                    return Err(MixError::MinAboveMax {
                        field_min: "mix.grading.min_diameter_mm".into(),
                        d0: *min_diameter_mm,
                        field_max: "mix.grading.sieves (last size_mm)".into(),
                        da,
                    });
                }
                if *min_diameter_mm < sieves[0].size_mm {
                    return Err(invalid(
                        "mix.grading.min_diameter_mm",
                        *min_diameter_mm,
                        "d0 must lie inside the sieve curve (not below its smallest sieve)",
                    ));
                }
                if self.passing(*min_diameter_mm) >= 1.0 {
                    return Err(invalid(
                        "mix.grading.min_diameter_mm",
                        *min_diameter_mm,
                        "no aggregate is coarser than d0 on this sieve curve; lower d0",
                    ));
                }
                Ok(())
            }
        }
    }

    /// Mass fraction of the aggregate passing a sieve of size `d` (mm).
    pub fn passing(&self, d: f64) -> f64 {
        match self {
            Grading::Fuller {
                max_diameter_mm,
                exponent,
                ..
            } => (d / max_diameter_mm).clamp(0.0, 1.0).powf(*exponent),
            Grading::Sieve { sieves, .. } => {
                if d <= sieves[0].size_mm {
                    return sieves[0].passing;
                }
                for w in sieves.windows(2) {
                    if d <= w[1].size_mm {
                        let t = (d - w[0].size_mm) / (w[1].size_mm - w[0].size_mm);
                        return w[0].passing + t * (w[1].passing - w[0].passing);
                    }
                }
                1.0
            }
        }
    }

    /// Fraction of the aggregate volume that is simulated, 1 - F(d0) (formulation.md §1.1).
    pub fn simulated_fraction(&self) -> f64 {
        1.0 - self.passing(self.d0())
    }

    /// The sieve intervals [a, b] above d0 with their simulated mass fractions and relative
    /// particle numbers (number density proportional to d^-3 inside an interval).
    fn sieve_intervals(&self) -> Vec<SieveInterval> {
        let Grading::Sieve {
            min_diameter_mm,
            sieves,
        } = self
        else {
            return Vec::new();
        };
        let d0 = *min_diameter_mm;
        let mut out = Vec::new();
        for w in sieves.windows(2) {
            if w[1].size_mm <= d0 {
                continue;
            }
            let a = w[0].size_mm.max(d0);
            let b = w[1].size_mm;
            let mass = w[1].passing - self.passing(a);
            if mass <= 0.0 {
                continue;
            }
            // Mass uniform in d over [a, b]: number ~ mass/(b - a) * int 6/(pi d^3) dd.
            let number = mass / (b - a) * 0.5 * (a.powi(-2) - b.powi(-2));
            out.push(SieveInterval { a, b, number });
        }
        out
    }

    /// Number CDF of the simulated particle diameters at `d` (mm): the fraction of simulated
    /// particles (d0 <= d <= da) smaller than `d`. Fuller: [1 - (d0/d)^q] / [1 - (d0/da)^q],
    /// q = 3 - nF (the inverse of formulation.md §1.2).
    pub fn number_cdf(&self, d: f64) -> f64 {
        match self {
            Grading::Fuller {
                min_diameter_mm,
                max_diameter_mm,
                exponent,
            } => {
                let q = 3.0 - exponent;
                let (d0, da) = (*min_diameter_mm, *max_diameter_mm);
                let d = d.clamp(d0, da);
                (1.0 - (d0 / d).powf(q)) / (1.0 - (d0 / da).powf(q))
            }
            Grading::Sieve { .. } => {
                let intervals = self.sieve_intervals();
                let total: f64 = intervals.iter().map(|i| i.number).sum();
                let mut below = 0.0;
                for i in &intervals {
                    if d >= i.b {
                        below += i.number;
                    } else if d > i.a {
                        let g = (i.a.powi(-2) - d.powi(-2)) / (i.a.powi(-2) - i.b.powi(-2));
                        below += g * i.number;
                    }
                }
                below / total
            }
        }
    }

    /// A sampler of the number distribution (inverse CDF), prepared once.
    pub fn sampler(&self) -> SizeSampler {
        match self {
            Grading::Fuller {
                min_diameter_mm,
                max_diameter_mm,
                exponent,
            } => {
                let q = 3.0 - exponent;
                SizeSampler::Fuller {
                    d0: *min_diameter_mm,
                    q,
                    span: 1.0 - (min_diameter_mm / max_diameter_mm).powf(q),
                }
            }
            Grading::Sieve { .. } => {
                let intervals = self.sieve_intervals();
                let total: f64 = intervals.iter().map(|i| i.number).sum();
                let mut cumulative = Vec::with_capacity(intervals.len());
                let mut acc = 0.0;
                for i in &intervals {
                    acc += i.number / total;
                    cumulative.push(acc);
                }
                SizeSampler::Sieve {
                    intervals,
                    cumulative,
                }
            }
        }
    }
}

/// A sieve interval [a, b] (mm) above d0 with its relative particle number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SieveInterval {
    /// Lower size, mm.
    pub a: f64,
    /// Upper size, mm.
    pub b: f64,
    /// Relative particle number (unnormalised).
    pub number: f64,
}

/// Inverse-CDF sampler of particle diameters (formulation.md §1.2).
#[derive(Debug, Clone, PartialEq)]
pub enum SizeSampler {
    /// Fuller: d = d0 [1 - P span]^(-1/q), span = 1 - (d0/da)^q.
    Fuller {
        /// d0, mm.
        d0: f64,
        /// q = 3 - nF.
        q: f64,
        /// 1 - (d0/da)^q.
        span: f64,
    },
    /// Sieve curve: pick the interval by its number fraction, then d^-3 inside it.
    Sieve {
        /// The intervals.
        intervals: Vec<SieveInterval>,
        /// Cumulative number fractions, last = 1.
        cumulative: Vec<f64>,
    },
}

impl SizeSampler {
    /// The diameter (mm) for a uniform number `u` in [0, 1).
    pub fn diameter(&self, u: f64) -> f64 {
        match self {
            SizeSampler::Fuller { d0, q, span } => d0 * (1.0 - u * span).powf(-1.0 / q),
            SizeSampler::Sieve {
                intervals,
                cumulative,
            } => {
                let k = cumulative
                    .iter()
                    .position(|&c| u < c)
                    .unwrap_or(intervals.len() - 1);
                let lo = if k == 0 { 0.0 } else { cumulative[k - 1] };
                let hi = cumulative[k];
                let g = if hi > lo {
                    ((u - lo) / (hi - lo)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let i = &intervals[k];
                let inv_sq = i.a.powi(-2) - g * (i.a.powi(-2) - i.b.powi(-2));
                inv_sq.powf(-0.5)
            }
        }
    }
}

/// The mix design (paper Table 3; formulation.md §1.1). Quantities per m^3 of concrete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixDesign {
    /// Cement content c, kg/m^3.
    pub cement_kg_m3: f64,
    /// Water/cement ratio w/c.
    pub water_cement_ratio: f64,
    /// Entrapped air volume fraction v_air (Workbench default 0.03).
    #[serde(default = "default_air")]
    pub air_fraction: f64,
    /// Cement density rho_c, kg/m^3 (default 3150).
    #[serde(default = "default_cement_density")]
    pub cement_density_kg_m3: f64,
    /// Water density rho_w, kg/m^3 (default 1000).
    #[serde(default = "default_water_density")]
    pub water_density_kg_m3: f64,
    /// Aggregate/cement mass ratio a/c, only for the consistency check (paper: 5.02).
    #[serde(default)]
    pub aggregate_cement_ratio: Option<f64>,
    /// Aggregate density, kg/m^3, for the a/c check (default 2700).
    #[serde(default = "default_aggregate_density")]
    pub aggregate_density_kg_m3: f64,
    /// Concrete density rho, kg/m^3, for the cell masses (paper: 2400).
    #[serde(default = "default_density")]
    pub density_kg_m3: f64,
    /// The grading of the aggregate.
    pub grading: Grading,
}

fn default_air() -> f64 {
    0.03
}
fn default_cement_density() -> f64 {
    3150.0
}
fn default_water_density() -> f64 {
    1000.0
}
fn default_aggregate_density() -> f64 {
    2700.0
}
fn default_density() -> f64 {
    2400.0
}

/// The a/c consistency check: aggregate volume fraction from the mix volumes and from a/c.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AggregateCheck {
    /// v_a from the volumes of cement, water and air.
    pub from_volumes: f64,
    /// v_a ~ (a/c) c / rho_agg.
    pub from_aggregate_cement_ratio: f64,
    /// (from_aggregate_cement_ratio - from_volumes) / from_volumes.
    pub relative_difference: f64,
}

impl MixDesign {
    /// The paper's mix (Table 3): c = 357 kg/m^3, w/c = 0.49, a/c = 5.02, 3 % air, Fuller
    /// d0 = 10 mm, da = 22 mm, nF = 0.5, rho = 2400 kg/m^3.
    pub fn paper() -> MixDesign {
        MixDesign {
            cement_kg_m3: 357.0,
            water_cement_ratio: 0.49,
            air_fraction: default_air(),
            cement_density_kg_m3: default_cement_density(),
            water_density_kg_m3: default_water_density(),
            aggregate_cement_ratio: Some(5.02),
            aggregate_density_kg_m3: default_aggregate_density(),
            density_kg_m3: default_density(),
            grading: Grading::paper(),
        }
    }

    /// Checks every number and that there is room for aggregate.
    pub fn validate(&self) -> Result<(), MixError> {
        check_positive("mix.cement_kg_m3", self.cement_kg_m3, "e.g. 357.0")?;
        check_positive(
            "mix.water_cement_ratio",
            self.water_cement_ratio,
            "e.g. 0.49",
        )?;
        if !(self.air_fraction.is_finite() && (0.0..1.0).contains(&self.air_fraction)) {
            return Err(invalid(
                "mix.air_fraction",
                self.air_fraction,
                "a volume fraction in [0, 1): 3 % is 0.03",
            ));
        }
        check_positive(
            "mix.cement_density_kg_m3",
            self.cement_density_kg_m3,
            "e.g. 3150.0",
        )?;
        check_positive(
            "mix.water_density_kg_m3",
            self.water_density_kg_m3,
            "e.g. 1000.0",
        )?;
        check_positive(
            "mix.aggregate_density_kg_m3",
            self.aggregate_density_kg_m3,
            "e.g. 2700.0",
        )?;
        check_positive("mix.density_kg_m3", self.density_kg_m3, "e.g. 2400.0")?;
        if let Some(ac) = self.aggregate_cement_ratio {
            check_positive(
                "mix.aggregate_cement_ratio",
                ac,
                "e.g. 5.02, or leave it out",
            )?;
        }
        self.grading.validate()?;
        let v_a = self.aggregate_volume_fraction();
        if v_a.is_nan() || v_a <= 0.0 {
            return Err(MixError::NoAggregate { v_a });
        }
        Ok(())
    }

    /// v_a = 1 - c/rho_c - (w/c) c/rho_w - v_air (formulation.md §1.1).
    pub fn aggregate_volume_fraction(&self) -> f64 {
        let c = self.cement_kg_m3;
        1.0 - c / self.cement_density_kg_m3
            - self.water_cement_ratio * c / self.water_density_kg_m3
            - self.air_fraction
    }

    /// v_a0 = (1 - F(d0)) v_a: the simulated (coarse) aggregate volume fraction; Fuller
    /// [1 - (d0/da)^nF] v_a (formulation.md §1.1).
    pub fn simulated_volume_fraction(&self) -> f64 {
        self.grading.simulated_fraction() * self.aggregate_volume_fraction()
    }

    /// The a/c check, if a/c is given.
    pub fn aggregate_check(&self) -> Option<AggregateCheck> {
        let ac = self.aggregate_cement_ratio?;
        let from_volumes = self.aggregate_volume_fraction();
        let from_ac = ac * self.cement_kg_m3 / self.aggregate_density_kg_m3;
        Some(AggregateCheck {
            from_volumes,
            from_aggregate_cement_ratio: from_ac,
            relative_difference: (from_ac - from_volumes) / from_volumes,
        })
    }

    /// Concrete density in t/mm^3 (2400 kg/m^3 = 2.4e-9 t/mm^3).
    pub fn density_t_mm3(&self) -> f64 {
        self.density_kg_m3 * 1e-12
    }
}

/// Particle diameters (mm) for the simulated aggregate volume `target_volume_mm3` = V_a0:
/// drawn by the inverse CDF until their volume sum(pi d^3/6) would exceed the target (that
/// surplus particle is dropped), sorted large to small (formulation.md §1.2). Deterministic for
/// a given rng state.
pub fn draw_diameters(grading: &Grading, target_volume_mm3: f64, rng: &mut impl Rng) -> Vec<f64> {
    let sampler = grading.sampler();
    let mut out = Vec::new();
    let mut volume = 0.0;
    if target_volume_mm3.is_nan() || target_volume_mm3 <= 0.0 {
        return out;
    }
    loop {
        let u: f64 = rng.random();
        let d = sampler.diameter(u);
        let v = particle_volume(d);
        if volume + v > target_volume_mm3 {
            break;
        }
        volume += v;
        out.push(d);
    }
    out.sort_by(|a, b| b.total_cmp(a));
    out
}

/// Mean volume of one drawn particle, mm^3: E[pi d^3 / 6] over the number distribution that
/// [`draw_diameters`] samples, by the midpoint rule on its inverse CDF (4096 points; within a
/// few per cent, enough to estimate a particle count V_a0 / E[v] before drawing).
pub fn mean_particle_volume(grading: &Grading) -> f64 {
    const POINTS: usize = 4096;
    let sampler = grading.sampler();
    let sum: f64 = (0..POINTS)
        .map(|k| particle_volume(sampler.diameter((k as f64 + 0.5) / POINTS as f64)))
        .sum();
    sum / POINTS as f64
}

/// Volume of a sphere of diameter `d` (mm), pi d^3 / 6, mm^3.
#[inline]
pub fn particle_volume(d: f64) -> f64 {
    std::f64::consts::FRAC_PI_6 * d * d * d
}

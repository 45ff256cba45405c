//! Material parameters of the LDPM facet law of the matrix (formulation.md §3; Cusatis et al.
//! 2011; the Abaqus VUEL of the Cusatis group, property list `Props(1..23)`).

use std::path::Path;

use super::error::MatrixParamsError;

/// VUEL default of H_c1/E0 (`FinalHardeningModulusRatio`): 0.1.
pub const DEFAULT_H_C1_RATIO: f64 = 0.1;
/// VUEL value of kappa_c3 = eps_V0/eps_c0 (hard-coded `epsV0 = 0.1 ec` in the VUEL): 0.1.
pub const DEFAULT_KAPPA_C3: f64 = 0.1;

fn default_h_c1_ratio() -> f64 {
    DEFAULT_H_C1_RATIO
}
fn default_kappa_c3() -> f64 {
    DEFAULT_KAPPA_C3
}

/// Parameters of the LDPM facet law of the concrete matrix (formulation.md §3, paper Table 3).
///
/// Units: mm, N, MPa, tonne. Read from RON with [`MatrixParams::from_ron_file`]; the fields
/// `h_c1_ratio`, `kappa_c3`, `beta`, `k_t` and `r_s` may be omitted (VUEL defaults 0.1, 0.1,
/// 0, 0, 0). Unknown fields are rejected, so a typo cannot silently fall back to a default.
///
/// **Elastic mode** (the VUEL's `ElasticAnalysisFlag`): `sigma_t = inf` and `sigma_c0 = inf`
/// (both) make the facet linear elastic, sigma = diag(E0, alpha E0, alpha E0) eps; see
/// [`MatrixParams::elastic`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatrixParams {
    /// Mass density rho, t/mm^3 (2400 kg/m^3 = 2.4e-9 t/mm^3). Not used by the law itself;
    /// carried for the cell masses (formulation §1.6).
    pub density: f64,
    /// Normal modulus E_0 = E_N, MPa (paper Table 3: 51000).
    pub e0: f64,
    /// Shear-normal coupling alpha: E_T = alpha E_0, dimensionless (Table 3: 0.25).
    pub alpha: f64,
    /// Tensile strength sigma_t, MPa (Table 3: 2.21). `inf` (with `sigma_c0 = inf`) = elastic.
    pub sigma_t: f64,
    /// Tensile characteristic length l_t = 2 E0 G_t / sigma_t^2, mm (Table 3: 900).
    pub l_t: f64,
    /// Shear-to-tensile strength ratio r_st = sigma_s / sigma_t (Table 3: 2.5; the VUEL's
    /// `ShearStrengthRatio`).
    pub r_st: f64,
    /// Softening exponent n_t of H_0(omega), dimensionless (Table 3: 0.2).
    pub n_t: f64,
    /// Compressive yield stress sigma_c0, MPa (Table 3: 195). `inf` (with `sigma_t = inf`) =
    /// elastic.
    pub sigma_c0: f64,
    /// Initial hardening modulus ratio H_c0 / E_0 (Table 3: 0.2).
    pub h_c0_ratio: f64,
    /// Final hardening modulus ratio H_c1 / E_0 (VUEL `FinalHardeningModulusRatio`, default
    /// 0.1).
    #[serde(default = "default_h_c1_ratio")]
    pub h_c1_ratio: f64,
    /// Transitional strain ratio kappa_c0 = eps_c1 / eps_c0 (Table 3: 2.7).
    pub kappa_c0: f64,
    /// Deviatoric strain threshold ratio kappa_c1 (Table 3: 1).
    pub kappa_c1: f64,
    /// Deviatoric damage parameter kappa_c2 (Table 3: 5).
    pub kappa_c2: f64,
    /// Volumetric strain ratio kappa_c3 = eps_V0 / eps_c0 (VUEL: 0.1, hard-coded there).
    #[serde(default = "default_kappa_c3")]
    pub kappa_c3: f64,
    /// Initial internal friction coefficient mu_0 (Table 3: 0.25).
    pub mu_0: f64,
    /// Asymptotic internal friction coefficient mu_inf (Table 3: 0).
    pub mu_inf: f64,
    /// Transitional stress sigma_N0 of the friction law, MPa (Table 3: 600).
    pub sigma_n0: f64,
    /// Densification ratio E_d / E_0 (Table 3: 1).
    pub e_d_ratio: f64,
    /// Volumetric-deviatoric coupling beta: eps_DV = eps_V + beta eps_D (VUEL default 0).
    #[serde(default)]
    pub beta: f64,
    /// Tensile unloading parameter k_t in [0, 1] (VUEL `TensileUnloading`, default 0).
    #[serde(default)]
    pub k_t: f64,
    /// Shear softening modulus ratio r_s = H_s / E_0 (VUEL `ShearSoftening`, default 0).
    #[serde(default)]
    pub r_s: f64,
}

/// One admissibility rule: accept `ok`, else report `requirement` and `fix`.
fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
    fix: &'static str,
) -> Result<(), MatrixParamsError> {
    if ok {
        Ok(())
    } else {
        Err(MatrixParamsError::InvalidValue {
            field,
            value,
            requirement,
            fix,
        })
    }
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}
fn non_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl MatrixParams {
    /// A linear-elastic facet set (the VUEL's `ElasticAnalysisFlag = 1`, the OAS
    /// `VectMechMaterial`): E_N = `e0` (MPa), E_T = `alpha e0`, density in t/mm^3. The strengths
    /// are `inf`, the other fields hold harmless admissible values.
    pub fn elastic(e0: f64, alpha: f64, density: f64) -> Self {
        Self {
            density,
            e0,
            alpha,
            sigma_t: f64::INFINITY,
            l_t: 1.0,
            r_st: 1.0,
            n_t: 0.0,
            sigma_c0: f64::INFINITY,
            h_c0_ratio: 0.0,
            h_c1_ratio: 0.0,
            kappa_c0: 1.0,
            kappa_c1: 0.0,
            kappa_c2: 0.0,
            kappa_c3: DEFAULT_KAPPA_C3,
            mu_0: 0.0,
            mu_inf: 0.0,
            sigma_n0: 1.0,
            e_d_ratio: 1.0,
            beta: 0.0,
            k_t: 0.0,
            r_s: 0.0,
        }
    }

    /// True in elastic mode (`sigma_t` and `sigma_c0` both `+inf`).
    #[inline]
    pub fn is_elastic(&self) -> bool {
        self.sigma_t == f64::INFINITY && self.sigma_c0 == f64::INFINITY
    }

    /// Tangential modulus E_T = alpha E_0, MPa (formulation §2).
    #[inline]
    pub fn e_t(&self) -> f64 {
        self.alpha * self.e0
    }

    /// Tensile fracture energy G_t = sigma_t^2 l_t / (2 E0), N/mm (formulation §3; paper Table 3
    /// gives 43 N/m = 0.043 N/mm). Infinite in elastic mode.
    pub fn tensile_fracture_energy(&self) -> f64 {
        self.sigma_t * self.sigma_t * self.l_t / (2.0 * self.e0)
    }

    /// Checks every field against its admissible range, in declaration order, and returns the
    /// first violation naming the field, the value, the rule and the fix. NaN is never
    /// admissible; `inf` only for `sigma_t` and `sigma_c0` together (elastic mode).
    pub fn validate(&self) -> Result<(), MatrixParamsError> {
        let elastic = self.is_elastic();
        check(
            "density",
            self.density,
            positive(self.density),
            "must be finite and > 0 (t/mm^3)",
            "give the density in tonne/mm^3, e.g. 2.4e-9 for 2400 kg/m^3 (1 kg/m^3 = 1e-12 t/mm^3)",
        )?;
        check(
            "e0",
            self.e0,
            positive(self.e0),
            "must be finite and > 0 (MPa)",
            "give the facet normal modulus E0 = E/(1 - 2 nu) in MPa, e.g. 51000.0 (paper Table 3)",
        )?;
        check(
            "alpha",
            self.alpha,
            self.alpha.is_finite() && self.alpha > 0.0 && self.alpha <= 1.0,
            "must satisfy 0 < alpha <= 1 (alpha = (1 - 4 nu)/(1 + nu))",
            "use alpha = E_T/E_0 between 0 and 1, typically 0.2 to 0.3 (paper Table 3: 0.25)",
        )?;
        let inf_rule =
            "may be inf only together with sigma_c0 = inf and sigma_t = inf (elastic mode)";
        let inf_fix = "set both sigma_t and sigma_c0 to inf for an elastic facet, or both finite";
        if !(elastic || self.sigma_t.is_finite()) {
            check(
                "sigma_t",
                self.sigma_t,
                self.sigma_t.is_nan(),
                inf_rule,
                inf_fix,
            )?;
        }
        check(
            "sigma_t",
            self.sigma_t,
            elastic || positive(self.sigma_t),
            "must be finite and > 0 (MPa)",
            "give the facet tensile strength in MPa, e.g. 2.21 (paper Table 3)",
        )?;
        check(
            "l_t",
            self.l_t,
            positive(self.l_t),
            "must be finite and > 0 (mm)",
            "give the tensile characteristic length l_t = 2 E0 G_t / sigma_t^2 in mm, e.g. 900.0 \
             (paper Table 3)",
        )?;
        check(
            "r_st",
            self.r_st,
            positive(self.r_st),
            "must be finite and > 0",
            "give sigma_s/sigma_t, e.g. 2.5 (paper Table 3)",
        )?;
        check(
            "n_t",
            self.n_t,
            non_negative(self.n_t),
            "must be finite and >= 0",
            "give the softening exponent, e.g. 0.2 (paper Table 3)",
        )?;
        if !(elastic || self.sigma_c0.is_finite()) {
            check(
                "sigma_c0",
                self.sigma_c0,
                self.sigma_c0.is_nan(),
                inf_rule,
                inf_fix,
            )?;
        }
        check(
            "sigma_c0",
            self.sigma_c0,
            elastic || positive(self.sigma_c0),
            "must be finite and > 0 (MPa)",
            "give the compressive yield stress in MPa, e.g. 195.0 (paper Table 3)",
        )?;
        check(
            "h_c0_ratio",
            self.h_c0_ratio,
            non_negative(self.h_c0_ratio),
            "must be finite and >= 0",
            "give H_c0/E0, e.g. 0.2 (paper Table 3)",
        )?;
        check(
            "h_c1_ratio",
            self.h_c1_ratio,
            non_negative(self.h_c1_ratio),
            "must be finite and >= 0",
            "give H_c1/E0 or omit the field for the VUEL default 0.1",
        )?;
        check(
            "kappa_c0",
            self.kappa_c0,
            self.kappa_c0.is_finite() && self.kappa_c0 >= 1.0,
            "must be finite and >= 1 (eps_c1 = kappa_c0 eps_c0 >= eps_c0)",
            "give the transitional strain ratio, e.g. 2.7 (paper Table 3)",
        )?;
        check(
            "kappa_c1",
            self.kappa_c1,
            non_negative(self.kappa_c1),
            "must be finite and >= 0",
            "give the deviatoric strain threshold ratio, e.g. 1.0 (paper Table 3)",
        )?;
        check(
            "kappa_c2",
            self.kappa_c2,
            non_negative(self.kappa_c2),
            "must be finite and >= 0",
            "give the deviatoric damage parameter, e.g. 5.0 (paper Table 3)",
        )?;
        check(
            "kappa_c3",
            self.kappa_c3,
            positive(self.kappa_c3),
            "must be finite and > 0 (eps_V0 = kappa_c3 eps_c0 divides)",
            "omit the field for the VUEL value 0.1",
        )?;
        check(
            "mu_0",
            self.mu_0,
            non_negative(self.mu_0),
            "must be finite and >= 0",
            "give the initial friction coefficient, e.g. 0.25 (paper Table 3)",
        )?;
        check(
            "mu_inf",
            self.mu_inf,
            non_negative(self.mu_inf),
            "must be finite and >= 0",
            "give the asymptotic friction coefficient, e.g. 0.0 (paper Table 3)",
        )?;
        check(
            "sigma_n0",
            self.sigma_n0,
            positive(self.sigma_n0),
            "must be finite and > 0 (MPa)",
            "give the transitional stress in MPa, e.g. 600.0 (paper Table 3)",
        )?;
        check(
            "e_d_ratio",
            self.e_d_ratio,
            positive(self.e_d_ratio),
            "must be finite and > 0",
            "give the densification ratio E_d/E0, e.g. 1.0 (paper Table 3)",
        )?;
        check(
            "beta",
            self.beta,
            self.beta.is_finite() && (0.0..=1.0).contains(&self.beta),
            "must satisfy 0 <= beta <= 1",
            "give the volumetric-deviatoric coupling or omit the field for the VUEL default 0",
        )?;
        check(
            "k_t",
            self.k_t,
            self.k_t.is_finite() && (0.0..=1.0).contains(&self.k_t),
            "must satisfy 0 <= k_t <= 1",
            "give the tensile unloading parameter or omit the field for the VUEL default 0",
        )?;
        check(
            "r_s",
            self.r_s,
            non_negative(self.r_s),
            "must be finite and >= 0",
            "give the shear softening modulus ratio H_s/E0 or omit the field for the VUEL default 0",
        )?;
        Ok(())
    }

    /// Parses a RON record `( density: ..., e0: ..., ... )` and validates it. `//` comments are
    /// allowed. Errors name the field (missing, unknown, bad value) and the fix.
    pub fn from_ron_str(text: &str) -> Result<Self, MatrixParamsError> {
        let params = parse(text, "<string>")?;
        params.validate()?;
        Ok(params)
    }

    /// Reads, parses and validates a RON parameter file; every error names the file.
    pub fn from_ron_file(path: &Path) -> Result<Self, MatrixParamsError> {
        let text = std::fs::read_to_string(path).map_err(|source| MatrixParamsError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let params = parse(&text, &path.display().to_string())?;
        params.validate().map_err(|e| MatrixParamsError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(params)
    }
}

/// RON → `MatrixParams` without validation; maps the parser error to [`MatrixParamsError::Parse`].
fn parse(text: &str, origin: &str) -> Result<MatrixParams, MatrixParamsError> {
    ron::from_str::<MatrixParams>(text).map_err(|e| {
        use ron::error::Error as R;
        let (field, fix) = match &e.code {
            R::MissingStructField { field, .. } => (
                Some((*field).to_string()),
                format!(
                    "add `{field}: <value>,` to the record (see data/materials/paper_table3.ron \
                     for a complete example)"
                ),
            ),
            R::NoSuchStructField { found, .. } => (
                Some(found.clone()),
                format!("remove `{found}` or correct its spelling to one of the fields listed"),
            ),
            R::DuplicateStructField { field, .. } => (
                Some((*field).to_string()),
                format!("give `{field}` only once"),
            ),
            _ => (
                None,
                "write a RON record `( density: 2.4e-9, e0: 51000.0, ... )` with floats for every \
                 field (see data/materials/paper_table3.ron)"
                    .to_string(),
            ),
        };
        MatrixParamsError::Parse {
            origin: origin.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            field,
            message: e.code.to_string(),
            fix,
        }
    })
}

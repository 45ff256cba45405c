//! Comparison of a replay with the reference histories: relative RMS per facet (or node) and
//! component.

use super::SingleTetError;
use super::reference::Table;
use super::replay::Sample;

/// Reference peaks below this are treated as zero (rel_rms reported as 0): MPa for stresses,
/// N / N mm for reactions, – for strains (task brief).
pub const ZERO_PEAK: f64 = 1e-6;

/// Which code and which file a row compares with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reference {
    /// Abaqus VUEL facet stresses and strains (`abaqus_facets.csv`).
    Abaqus,
    /// Abaqus nodal reactions RF, RM (`abaqus_nodes.csv`).
    AbaqusNodes,
    /// OAS facet stresses (`oas_facets.csv`, Pa), normal and shear magnitude.
    Oas,
    /// Chrono facet stresses and strains (`chrono_facets.csv`).
    Chrono,
}

impl Reference {
    /// Name in the CSV output.
    pub fn name(self) -> &'static str {
        match self {
            Self::Abaqus => "abaqus",
            Self::AbaqusNodes => "abaqus-nodes",
            Self::Oas => "oas",
            Self::Chrono => "chrono",
        }
    }

    /// File name in the case folder.
    pub fn file(self) -> &'static str {
        match self {
            Self::Abaqus => "abaqus_facets.csv",
            Self::AbaqusNodes => "abaqus_nodes.csv",
            Self::Oas => "oas_facets.csv",
            Self::Chrono => "chrono_facets.csv",
        }
    }
}

/// One compared history.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonRow {
    /// `regular` or `irregular`.
    pub geometry: &'static str,
    /// Case 1..7.
    pub case: u8,
    /// Reference code / file.
    pub reference: Reference,
    /// Facet (1..12) or, for nodal rows, node (1..4), 1-based as in the CSVs.
    pub item: usize,
    /// Component (`sN`, `sM`, `sL`, `sT`, `eN`, …, `RF1`, …, `RM3`).
    pub component: String,
    /// RMS of (ours − reference) over the reference's output times / peak |reference|;
    /// 0 when the peak is below [`ZERO_PEAK`].
    pub rel_rms: f64,
    /// Peak |reference| (unit of the component).
    pub peak: f64,
    /// Acceptance tolerance on `rel_rms`.
    pub tolerance: f64,
}

impl ComparisonRow {
    /// True when within tolerance (NaN fails).
    pub fn passes(&self) -> bool {
        self.rel_rms <= self.tolerance
    }
}

/// Relative RMS of `ours − reference` over the entries where the reference is not NaN,
/// divided by the peak |reference|; 0 when that peak is below [`ZERO_PEAK`]. Returns
/// `(rel_rms, peak)`.
pub fn rel_rms(ours: &[f64], reference: &[f64]) -> (f64, f64) {
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut peak: f64 = 0.0;
    for (&a, &r) in ours.iter().zip(reference) {
        if r.is_nan() {
            continue;
        }
        sum += (a - r) * (a - r);
        n += 1;
        peak = peak.max(r.abs());
    }
    if n == 0 || peak < ZERO_PEAK {
        return (0.0, peak);
    }
    ((sum / n as f64).sqrt() / peak, peak)
}

/// What one component of a reference table is compared with.
type Extract = fn(&Sample, usize) -> f64;

fn facet_components(reference: Reference) -> Vec<(&'static str, Extract, Option<&'static str>)> {
    // (component, ours, how to read the reference: column prefix or None = derived)
    match reference {
        Reference::Abaqus | Reference::Chrono => vec![
            ("sN", |s, f| s.facets[f].stress.n, Some("sN")),
            ("sM", |s, f| s.facets[f].stress.m, Some("sM")),
            ("sL", |s, f| s.facets[f].stress.l, Some("sL")),
            ("eN", |s, f| s.facets[f].strain.n, Some("eN")),
            ("eM", |s, f| s.facets[f].strain.m, Some("eM")),
            ("eL", |s, f| s.facets[f].strain.l, Some("eL")),
        ],
        Reference::Oas => vec![
            ("sN", |s, f| s.facets[f].stress.n, Some("sN")),
            ("sT", |s, f| s.facets[f].stress.tangential(), None),
            ("eN", |s, f| s.facets[f].strain.n, Some("eN")),
            ("eT", |s, f| s.facets[f].strain.tangential(), None),
        ],
        Reference::AbaqusNodes => Vec::new(),
    }
}

/// Compares `ours` (sampled at the table's times, same order) with a facet table. Columns
/// missing from the table (e.g. trimmed strain columns) are skipped; a table without any
/// stress column of a facet is an error.
pub fn compare_facets(
    table: &Table,
    reference: Reference,
    ours: &[Sample],
    geometry: &'static str,
    case: u8,
    tolerance: f64,
) -> Result<Vec<ComparisonRow>, SingleTetError> {
    // OAS stresses are in Pa.
    let scale = if reference == Reference::Oas {
        1e-6
    } else {
        1.0
    };
    let mut rows = Vec::new();
    for f in 0..ours.first().map_or(0, |s| s.facets.len()) {
        let item = f + 1;
        let mut found_stress = false;
        for (component, extract, column) in facet_components(reference) {
            let is_stress = component.starts_with('s');
            let unit = if is_stress { scale } else { 1.0 };
            let reference_values: Option<Vec<f64>> = match column {
                Some(prefix) => table.values(&format!("{prefix}_{item}")),
                None => {
                    // magnitude of the two OAS tangential components
                    let p = &component[..1];
                    match (
                        table.values(&format!("{p}T1_{item}")),
                        table.values(&format!("{p}T2_{item}")),
                    ) {
                        (Some(a), Some(b)) => {
                            Some(a.iter().zip(&b).map(|(x, y)| x.hypot(*y)).collect())
                        }
                        _ => None,
                    }
                }
            };
            let Some(values) = reference_values else {
                continue;
            };
            found_stress |= is_stress;
            let values: Vec<f64> = values.iter().map(|v| v * unit).collect();
            let mine: Vec<f64> = ours.iter().map(|s| extract(s, f)).collect();
            let (rel, peak) = rel_rms(&mine, &values);
            rows.push(ComparisonRow {
                geometry,
                case,
                reference,
                item,
                component: component.to_string(),
                rel_rms: rel,
                peak,
                tolerance,
            });
        }
        if !found_stress {
            return Err(SingleTetError::MissingColumn {
                path: table.path.clone(),
                column: format!("sN_{item}"),
            });
        }
    }
    Ok(rows)
}

/// Compares our nodal loads with `abaqus_nodes.csv` (RF1..3 N, RM1..3 N mm per node; columns
/// that are all `nan`, e.g. the moments of irregular case 6, give no row).
pub fn compare_nodes(
    table: &Table,
    ours: &[Sample],
    geometry: &'static str,
    case: u8,
    tolerance: f64,
) -> Result<Vec<ComparisonRow>, SingleTetError> {
    let mut rows = Vec::new();
    for node in 0..4 {
        for (k, component) in ["RF1", "RF2", "RF3", "RM1", "RM2", "RM3"]
            .iter()
            .enumerate()
        {
            let name = format!("{component}_{}", node + 1);
            let Some(values) = table.values(&name) else {
                return Err(SingleTetError::MissingColumn {
                    path: table.path.clone(),
                    column: name,
                });
            };
            if values.iter().all(|v| v.is_nan()) {
                continue;
            }
            let mine: Vec<f64> = ours
                .iter()
                .map(|s| {
                    let l = &s.nodes[node];
                    if k < 3 { l.force[k] } else { l.moment[k - 3] }
                })
                .collect();
            let (rel, peak) = rel_rms(&mine, &values);
            rows.push(ComparisonRow {
                geometry,
                case,
                reference: Reference::AbaqusNodes,
                item: node + 1,
                component: component.to_string(),
                rel_rms: rel,
                peak,
                tolerance,
            });
        }
    }
    Ok(rows)
}

/// The rows as CSV: `geometry,case,reference,facet,component,rel_rms` (`facet` is the node
/// number for `abaqus-nodes` rows).
pub fn to_csv(rows: &[ComparisonRow]) -> String {
    let mut s = String::from("geometry,case,reference,facet,component,rel_rms\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{:.6e}\n",
            r.geometry,
            r.case,
            r.reference.name(),
            r.item,
            r.component,
            r.rel_rms
        ));
    }
    s
}

/// A summary table: per case and reference, the number of rows, the worst rel_rms (where)
/// and how many rows exceed the tolerance.
pub fn summary(rows: &[ComparisonRow]) -> String {
    let mut keys: Vec<(&'static str, u8, Reference)> = rows
        .iter()
        .map(|r| (r.geometry, r.case, r.reference))
        .collect();
    keys.sort();
    keys.dedup();
    let mut s = format!(
        "{:<10} {:>4} {:<13} {:>5} {:>10} {:<12} {:>6}\n",
        "geometry", "case", "reference", "rows", "worst", "at", "over"
    );
    for (g, c, r) in keys {
        let sel: Vec<&ComparisonRow> = rows
            .iter()
            .filter(|x| x.geometry == g && x.case == c && x.reference == r)
            .collect();
        let worst = sel
            .iter()
            .max_by(|a, b| a.rel_rms.total_cmp(&b.rel_rms))
            .map(|w| (w.rel_rms, format!("{}{}", w.component, w.item)));
        let over = sel.iter().filter(|x| !x.passes()).count();
        let (w, at) = worst.unwrap_or((0.0, String::new()));
        s.push_str(&format!(
            "{:<10} {:>4} {:<13} {:>5} {:>9.4}% {:<12} {:>6}\n",
            g,
            c,
            r.name(),
            sel.len(),
            100.0 * w,
            at,
            over
        ));
    }
    s
}

/// Our sampled history in the layout of `abaqus_facets.csv` (`time`, then per facet f:
/// `sN_f, sM_f, sL_f, eN_f, eM_f, eL_f`; MPa and –), then per node n `RF1_n..RM3_n`
/// (N, N mm) and `epsV`; for plots and diagnostics.
pub fn history_csv(samples: &[Sample]) -> String {
    let n_f = samples.first().map_or(0, |s| s.facets.len());
    let mut s = String::from("time");
    for f in 1..=n_f {
        for c in ["sN", "sM", "sL", "eN", "eM", "eL"] {
            s.push_str(&format!(",{c}_{f}"));
        }
    }
    for n in 1..=4 {
        for c in ["RF1", "RF2", "RF3", "RM1", "RM2", "RM3"] {
            s.push_str(&format!(",{c}_{n}"));
        }
    }
    s.push_str(",epsV\n");
    for x in samples {
        s.push_str(&format!("{}", x.time));
        for f in &x.facets {
            for v in [
                f.stress.n, f.stress.m, f.stress.l, f.strain.n, f.strain.m, f.strain.l,
            ] {
                s.push_str(&format!(",{v:.8e}"));
            }
        }
        for l in &x.nodes {
            for v in [
                l.force.x, l.force.y, l.force.z, l.moment.x, l.moment.y, l.moment.z,
            ] {
                s.push_str(&format!(",{v:.8e}"));
            }
        }
        s.push_str(&format!(",{:.8e}\n", x.eps_v));
    }
    s
}

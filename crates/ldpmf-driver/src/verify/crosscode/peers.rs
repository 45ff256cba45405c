//! The peers' `results/*_data.txt` of the cross-code benchmark: CSV with a header line, the
//! curve in columns 2 and 3 (README "Test descriptions"). Files that stop early are used as far
//! as they go; non-increasing time values (README "Odd time columns") are kept as they are (the
//! peak and band measures used here do not need monotonic time).

use std::path::{Path, PathBuf};

/// One peer's curve.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerCurve {
    /// Implementation name (file stem before `_data`).
    pub name: String,
    /// File.
    pub path: PathBuf,
    /// Column names.
    pub columns: Vec<String>,
    /// Rows (values; NaN where the file writes `nan`, README "unavailable value").
    pub rows: Vec<Vec<f64>>,
}

impl PeerCurve {
    /// Column `k` as a vector.
    pub fn column(&self, k: usize) -> Vec<f64> {
        self.rows
            .iter()
            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
            .collect()
    }

    /// (column a, column b) pairs with both finite.
    pub fn pairs(&self, a: usize, b: usize) -> Vec<(f64, f64)> {
        self.rows
            .iter()
            .filter_map(|r| Some((*r.get(a)?, *r.get(b)?)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect()
    }
}

/// Errors reading the peers' result files.
#[derive(Debug, thiserror::Error)]
pub enum PeersError {
    /// Folder or file unreadable.
    #[error("{path}: cannot read: {source} (is --data the benchmark folder?)")]
    Io {
        /// Folder or file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A cell is neither a number nor `nan`.
    #[error("{path}:{line}: column {column}: `{cell}` is not a number (or `nan`)")]
    Parse {
        /// File.
        path: PathBuf,
        /// Line number (1-based, the header is line 1).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// The cell.
        cell: String,
    },
}

/// Reads every `<dir>/*<suffix>` (e.g. `_data.txt`, `_FFT_data.txt`) except `*_iteration_data.txt`,
/// sorted by name.
pub fn read_peers(dir: &Path, suffix: &str) -> Result<Vec<PeerCurve>, PeersError> {
    let mut out = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| PeersError::Io {
            path: dir.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for path in entries {
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !name.ends_with(suffix) || name.contains("iteration") {
            continue;
        }
        // `X_data.txt` must not also match `X_FFT_data.txt` etc. when the suffix is `_data.txt`.
        let stem = &name[..name.len() - suffix.len()];
        if stem.contains('_') {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(|source| PeersError::Io {
            path: path.clone(),
            source,
        })?;
        let mut lines = text.lines().enumerate();
        let columns = lines
            .next()
            .map(|(_, l)| l)
            .unwrap_or("")
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(k, l)| {
                l.split(',')
                    .enumerate()
                    .map(|(c, s)| {
                        let s = s.trim();
                        // `nan` marks an unavailable value (benchmark README, file format); the
                        // odd time columns (README "Odd time columns") are numeric, only
                        // non-increasing, and are kept as they are.
                        if s.eq_ignore_ascii_case("nan") {
                            return Ok(f64::NAN);
                        }
                        s.parse::<f64>().map_err(|_| PeersError::Parse {
                            path: path.clone(),
                            line: k + 1,
                            column: c + 1,
                            cell: s.to_string(),
                        })
                    })
                    .collect::<Result<Vec<f64>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        out.push(PeerCurve {
            name: stem.to_string(),
            path,
            columns,
            rows,
        });
    }
    Ok(out)
}

/// Largest |y| of a curve.
pub fn peak_abs(points: &[(f64, f64)]) -> f64 {
    points.iter().map(|p| p.1.abs()).fold(0.0, f64::max)
}

/// Linear interpolation of y at x on a curve sorted by x; None outside its range.
pub fn interpolate(points: &[(f64, f64)], x: f64) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    if p.is_empty() || x < p[0].0 || x > p[p.len() - 1].0 {
        return None;
    }
    if p.len() == 1 {
        // x is the curve's only abscissa (the range check above).
        return Some(p[0].1);
    }
    let k = p.partition_point(|q| q.0 <= x).min(p.len() - 1).max(1);
    let (a, b) = (p[k - 1], p[k]);
    Some(if b.0 == a.0 {
        b.1
    } else {
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    })
}

/// Frequency (Hz) of the largest magnitude in [f_lo, f_hi] of an FFT table column.
pub fn fft_peak(peer: &PeerCurve, column: usize, f_lo: f64, f_hi: f64) -> Option<f64> {
    peer.pairs(0, column)
        .into_iter()
        .filter(|(f, _)| *f >= f_lo && *f <= f_hi)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|p| p.0)
}

#[cfg(test)]
mod tests {
    use super::interpolate;

    #[test]
    fn interpolate_inside_outside_and_single_point() {
        let curve = [(2.0, 20.0), (0.0, 0.0), (1.0, 10.0)];
        assert_eq!(interpolate(&curve, 0.5), Some(5.0));
        assert_eq!(interpolate(&curve, 2.0), Some(20.0));
        assert_eq!(interpolate(&curve, 0.0), Some(0.0));
        assert_eq!(interpolate(&curve, -0.1), None);
        assert_eq!(interpolate(&curve, 2.1), None);
        assert_eq!(interpolate(&[], 0.0), None);
        // A peer file with one finite row: its value at its abscissa, nothing elsewhere.
        assert_eq!(interpolate(&[(1.0, 7.0)], 1.0), Some(7.0));
        assert_eq!(interpolate(&[(1.0, 7.0)], 1.5), None);
    }
}

//! Histories as CSV (issue #5): one row per output time, named columns (time s, loads N,
//! displacements mm, gauges, energies N mm = mJ).

use std::io::Write;
use std::path::Path;

/// Errors writing a history.
#[derive(Debug, thiserror::Error)]
pub enum HistoryError {
    /// File could not be written.
    #[error(
        "{path}: cannot write the history: {source} (does the folder exist and is it writable?)"
    )]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A row has the wrong number of values.
    #[error("history row {row} has {got} values for {expected} columns")]
    Width {
        /// Row index.
        row: usize,
        /// Values given.
        got: usize,
        /// Columns.
        expected: usize,
    },
}

/// A table of named columns, one row per output time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    /// Column names with units, e.g. `time_s`, `load_N`.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl History {
    /// Empty history with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            rows: Vec::new(),
        }
    }

    /// Appends a row; its length must match the columns.
    pub fn push(&mut self, row: Vec<f64>) -> Result<(), HistoryError> {
        if row.len() != self.columns.len() {
            return Err(HistoryError::Width {
                row: self.rows.len(),
                got: row.len(),
                expected: self.columns.len(),
            });
        }
        self.rows.push(row);
        Ok(())
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// All values of column `name`.
    pub fn values(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.column(name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Reads a CSV written by [`History::write_csv`] (header line, then numbers).
    pub fn read_csv(path: &Path) -> Result<Self, HistoryError> {
        let text = std::fs::read_to_string(path).map_err(|source| HistoryError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut lines = text.lines();
        let columns: Vec<String> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(|c| c.trim().to_string())
            .collect();
        let mut h = Self::new(columns);
        for l in lines.filter(|l| !l.trim().is_empty()) {
            let row = l
                .split(',')
                .map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN))
                .collect();
            h.push(row)?;
        }
        Ok(h)
    }

    /// Writes the CSV: a header line, then `%.10g`-like values (Rust `{:e}` with 10 digits).
    pub fn write_csv(&self, path: &Path) -> Result<(), HistoryError> {
        let io = |source| HistoryError::Io {
            path: path.display().to_string(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(file);
        writeln!(w, "{}", self.columns.join(",")).map_err(io)?;
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v:.10e}")).collect();
            writeln!(w, "{}", line.join(",")).map_err(io)?;
        }
        w.flush().map_err(io)
    }
}

//! Reference tables of the cross-code benchmark: plain CSV with a one-line header, `nan` for
//! missing values (`single-tet/README`, "Result files and columns").

use std::path::{Path, PathBuf};

use super::SingleTetError;

/// Reads a whole text file, naming it in the error.
pub fn read_text(path: &Path) -> Result<String, SingleTetError> {
    std::fs::read_to_string(path).map_err(|source| SingleTetError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// A numeric CSV table: header names and rows of numbers (`nan` allowed).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File it was read from.
    pub path: PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads a table. Rows must have as many fields as the header; a field that does not parse
    /// as a number is an error naming the line and column.
    pub fn read(path: &Path) -> Result<Self, SingleTetError> {
        let text = read_text(path)?;
        let mut lines = text.lines().enumerate();
        let Some((_, head)) = lines.next() else {
            return Err(SingleTetError::Parse {
                path: path.to_path_buf(),
                line: 1,
                message: "empty file; expected a header line".into(),
            });
        };
        let header: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (k, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let mut row = Vec::with_capacity(header.len());
            for (c, field) in line.split(',').enumerate() {
                let f = field.trim();
                let v = if f.eq_ignore_ascii_case("nan") {
                    f64::NAN
                } else {
                    f.parse().map_err(|_| SingleTetError::Parse {
                        path: path.to_path_buf(),
                        line: k + 1,
                        message: format!(
                            "column `{}`: `{f}` is not a number",
                            header.get(c).map_or("?", String::as_str)
                        ),
                    })?
                };
                row.push(v);
            }
            if row.len() != header.len() {
                return Err(SingleTetError::Parse {
                    path: path.to_path_buf(),
                    line: k + 1,
                    message: format!(
                        "{} fields, the header has {}; every row needs all columns",
                        row.len(),
                        header.len()
                    ),
                });
            }
            rows.push(row);
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Values of a column by name, if it exists.
    pub fn values(&self, name: &str) -> Option<Vec<f64>> {
        self.column(name)
            .map(|c| self.rows.iter().map(|r| r[c]).collect())
    }

    /// The `time` column (s).
    pub fn times(&self) -> Result<Vec<f64>, SingleTetError> {
        self.values("time")
            .ok_or_else(|| SingleTetError::MissingColumn {
                path: self.path.clone(),
                column: "time".into(),
            })
    }
}

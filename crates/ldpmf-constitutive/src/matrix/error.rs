//! Errors of the matrix parameter set ([`super::MatrixParams`]).

use std::path::PathBuf;

/// Why a [`super::MatrixParams`] set was rejected. Every message names the source (string or
/// file), the field, the bad value and the fix.
#[derive(Debug, thiserror::Error)]
pub enum MatrixParamsError {
    /// A parameter lies outside its admissible range (see [`super::MatrixParams::validate`]).
    #[error("matrix parameter `{field}` = {value} is invalid: {requirement}. Fix: {fix}")]
    InvalidValue {
        /// The RON / struct field name, e.g. `e0`.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The rule it breaks, e.g. "must be finite and > 0 (MPa)".
        requirement: &'static str,
        /// What to write instead.
        fix: &'static str,
    },
    /// The RON text is not a valid `MatrixParams` record (syntax error, missing field, unknown
    /// field, wrong type).
    #[error(
        "cannot parse matrix parameters from {origin} at line {line}, column {column}: {message}. \
         Fix: {fix}"
    )]
    Parse {
        /// Where the text came from: a file path or `<string>`.
        origin: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The offending field, when the parser names one (missing, unknown or duplicate field).
        field: Option<String>,
        /// The parser's message.
        message: String,
        /// Suggested fix.
        fix: String,
    },
    /// The parameter file cannot be read.
    #[error(
        "cannot read matrix parameter file `{}`: {source}. Fix: check the path (relative paths \
         are taken from the working directory) and the file permissions",
        path.display()
    )]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// A parameter file parsed but holds an invalid value.
    #[error("in matrix parameter file `{}`: {source}", path.display())]
    InFile {
        /// The file holding the bad value.
        path: PathBuf,
        /// The validation error.
        #[source]
        source: Box<MatrixParamsError>,
    },
}

impl MatrixParamsError {
    /// The name of the offending field, when the error is about one field (invalid value,
    /// missing, unknown or duplicate field). `None` for I/O and plain syntax errors.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::InvalidValue { field, .. } => Some(field),
            Self::Parse { field, .. } => field.as_deref(),
            Self::Io { .. } => None,
            Self::InFile { source, .. } => source.field(),
        }
    }
}

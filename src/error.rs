//! The crate's one error type. Every variant names the offending input (file,
//! line, parameter, value) so a message alone tells the user what to fix.

use std::path::PathBuf;

/// Errors returned by the tunnelscan library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be opened, read or written. The cause is part of the
    /// message and deliberately not a `source()`: a chain printer (`{:#}` of
    /// anyhow) would print it twice.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// A text input (CSV, profile vertices, OBJ, TOML, PCD…) is malformed.
    #[error("{path}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Parse {
        /// The file (or a label such as `<piles>` for in-memory input).
        path: PathBuf,
        /// 1-based line number, when known.
        line: Option<u64>,
        /// What is wrong.
        message: String,
    },
    /// A parameter is out of its valid range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name as the user writes it.
        name: String,
        /// Its value.
        value: String,
        /// The rule it breaks.
        reason: String,
    },
    /// A station lies outside the alignment.
    #[error("station {station} is outside the alignment (valid range {min} .. {max})")]
    StationOutOfRange {
        /// The station asked for.
        station: f64,
        /// First pile's station.
        min: f64,
        /// Last pile's station.
        max: f64,
    },
    /// A point has no foot on the centreline within the alignment's station range.
    #[error("point ({}, {}, {}) projects outside the alignment (valid stations {min} .. {max})", point[0], point[1], point[2])]
    OutsideAlignment {
        /// The point.
        point: [f64; 3],
        /// First station.
        min: f64,
        /// Last station.
        max: f64,
    },
    /// Input geometry is degenerate for the requested operation.
    #[error("degenerate geometry: {0}")]
    Degenerate(String),
    /// An iterative solver did not converge.
    #[error("{what} did not converge after {iterations} iterations")]
    NoConvergence {
        /// The solver.
        what: String,
        /// The iteration cap that was reached.
        iterations: usize,
    },
    /// An error from the LAS/LAZ library.
    #[error("{path}: {message}")]
    Las {
        /// The file.
        path: PathBuf,
        /// The las crate's message.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(name: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { name: name.into(), value: value.to_string(), reason: reason.into() }
    }

    /// Shorthand for [`Error::Parse`].
    pub fn parse(path: impl Into<PathBuf>, line: Option<u64>, message: impl Into<String>) -> Self {
        Error::Parse { path: path.into(), line, message: message.into() }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), cause: source }
    }
}

/// A vector of `n` copies of `value`, allocated fallibly: when the memory is
/// not there, an error naming `what` and the size instead of an abort. For
/// the large buffers whose size comes from input (after its bound is checked).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `what`, the count and the bytes.
pub(crate) fn filled_vec<T: Clone>(n: usize, value: T, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|e| {
        Error::invalid(what, n, format!("cannot allocate {} bytes ({e})", n.saturating_mul(std::mem::size_of::<T>())))
    })?;
    v.resize(n, value);
    Ok(v)
}

//! The crate's error type: user mistakes (exit code 2) are kept apart from
//! I/O and backend failures (exit code 1).

use std::path::PathBuf;

/// Everything that can go wrong in driveby.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter outside its allowed range: names the field, the value and the range.
    #[error("invalid {name} = {value}: {allowed}")]
    Invalid {
        /// The option or study key, as the user spelt it (e.g. `--speed`, `base.speed`).
        name: String,
        /// The offending value, printed.
        value: String,
        /// What is allowed, in words (e.g. "must be > 0 m/s").
        allowed: String,
    },
    /// Malformed input data (CSV, study file) with its location.
    #[error("{0}")]
    Input(String),
    /// The requested computation is not possible with this input (e.g. a scale too small).
    #[error("{0}")]
    Unsupported(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A compute backend (GPU) failed.
    #[error("backend: {0}")]
    Backend(String),
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            name: name.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// Process exit code: 2 for bad user input, 1 for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Invalid { .. } | Error::Input(_) | Error::Unsupported(_) => 2,
            Error::Io { .. } | Error::Backend(_) => 1,
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A number as the messages print it: as Rust prints it where that is
/// short, in e-notation beyond 1e15 or below 1e-6 in magnitude (`1e308`,
/// not 309 digits; `1e-300`, not 300 zeros).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && x != 0.0 && !(1e-6..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Checks that a value is finite and strictly positive.
pub fn positive(name: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            num(value),
            format!("must be a finite number > 0 {unit}"),
        ))
    }
}

/// Checks that a value is finite and ≥ 0.
pub fn non_negative(name: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            num(value),
            format!("must be a finite number >= 0 {unit}"),
        ))
    }
}

/// Checks that a value lies in the half-open range `[lo, hi)`.
pub fn in_range_open(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value >= lo && value < hi {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            num(value),
            format!("must be in [{lo}, {hi})"),
        ))
    }
}

/// Checks that a value lies in the closed range `[lo, hi]`.
pub fn in_range(name: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            num(value),
            format!("must be in [{lo}, {hi}] {unit}"),
        ))
    }
}

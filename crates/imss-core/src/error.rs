//! The error vocabulary shared by every imss crate.

use std::fmt;

/// A number as an error message shows it: as written (`0.25`, `6000`) between `1e-4` and
/// `1e7` in magnitude, in scientific notation outside (`1e308`, not its 309 digits), and
/// `NaN`, `inf`, `-inf` as such.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if !v.is_finite() || a == 0.0 || (1e-4..1e7).contains(&a) { write!(f, "{v}") } else { write!(f, "{v:e}") }
    }
}

/// Why a value given to an imss type or function was rejected.
///
/// Each variant names the offending field, so that a caller (or a scenario file loader) can say
/// exactly what to fix. Crates built on `imss-core` wrap this enum in their own `Error`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value was NaN or infinite. Supply a finite number.
    #[error("`{field}` must be finite, got {}", Shown(*.value))]
    NonFinite {
        /// The name of the field or argument.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A length, rate or count that must be strictly positive was zero or negative.
    #[error("`{field}` must be positive, got {}", Shown(*.value))]
    NonPositive {
        /// The name of the field or argument.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A value lies outside its admissible closed interval, e.g. a probability outside `[0, 1]`.
    #[error("`{field}` must lie in [{}, {}], got {}", Shown(*.min), Shown(*.max), Shown(*.value))]
    OutOfRange {
        /// The name of the field or argument.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The smallest admissible value.
        min: f64,
        /// The largest admissible value.
        max: f64,
    },
    /// A matrix that must be symmetric is not (relative asymmetry above `1e-9`).
    #[error("`{field}` must be symmetric (largest relative asymmetry {asymmetry:e})")]
    NotSymmetric {
        /// The name of the field or argument.
        field: &'static str,
        /// The largest `|A_ij - A_ji| / max|A|` found.
        asymmetry: f64,
    },
    /// A covariance matrix is singular or indefinite: its Cholesky factorisation failed.
    #[error("`{field}` must be positive definite")]
    NotPositiveDefinite {
        /// The name of the field or argument.
        field: &'static str,
    },
    /// Two inputs that must agree in size do not.
    #[error("`{field}` has dimension {found}, expected {expected}")]
    DimensionMismatch {
        /// The name of the field or argument.
        field: &'static str,
        /// The dimension that was expected.
        expected: usize,
        /// The dimension that was found.
        found: usize,
    },
    /// A set or sequence that must have at least one element is empty.
    #[error("`{field}` must not be empty")]
    Empty {
        /// The name of the field or argument.
        field: &'static str,
    },
    /// Time stamps of a sequence do not increase strictly.
    #[error("`{field}`: time {later} at index {index} does not follow {earlier}")]
    NonMonotonicTime {
        /// The name of the sequence.
        field: &'static str,
        /// The index of the offending element.
        index: usize,
        /// The time stamp before it.
        earlier: f64,
        /// The offending time stamp.
        later: f64,
    },
    /// A value is well-formed but its combination with others is inadmissible
    /// (for example, duplicate target identifiers within one time step).
    #[error("`{field}`: {reason}")]
    Invalid {
        /// The name of the field or argument.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An error of a value inside a file or nested structure, named by its full path as the
    /// user wrote it (`model.birth[2].P`), from [`Error::at`].
    #[error("`{path}`: {reason}")]
    At {
        /// The value's path.
        path: String,
        /// What is wrong with it (the inner error without its field name).
        reason: String,
    },
}

impl Error {
    /// The field or argument the error names.
    pub fn field(&self) -> &str {
        match self {
            Self::NonFinite { field, .. }
            | Self::NonPositive { field, .. }
            | Self::OutOfRange { field, .. }
            | Self::NotSymmetric { field, .. }
            | Self::NotPositiveDefinite { field }
            | Self::DimensionMismatch { field, .. }
            | Self::Empty { field }
            | Self::NonMonotonicTime { field, .. }
            | Self::Invalid { field, .. } => field,
            Self::At { path, .. } => path,
        }
    }

    /// The same error named by `path`, the value's place in a file as the user wrote it,
    /// instead of the internal argument name (`model.birth[2].P`, not `gaussian.cov`).
    pub fn at(self, path: impl Into<String>) -> Self {
        let text = self.to_string();
        let prefix = format!("`{}`", self.field());
        let reason = text.strip_prefix(&prefix).map_or(text.as_str(), |r| r.trim_start_matches(':').trim_start());
        Self::At { path: path.into(), reason: reason.to_owned() }
    }
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Argument checks that every crate uses, so that the messages read the same everywhere.
pub mod check {
    use super::{Error, Result};

    /// `value` if it is finite, else [`Error::NonFinite`].
    pub fn finite(field: &'static str, value: f64) -> Result<f64> {
        if value.is_finite() { Ok(value) } else { Err(Error::NonFinite { field, value }) }
    }

    /// `value` if it is finite and strictly positive.
    pub fn positive(field: &'static str, value: f64) -> Result<f64> {
        finite(field, value)?;
        if value > 0.0 { Ok(value) } else { Err(Error::NonPositive { field, value }) }
    }

    /// `value` if it is finite and not negative.
    pub fn non_negative(field: &'static str, value: f64) -> Result<f64> {
        finite(field, value)?;
        if value >= 0.0 { Ok(value) } else { Err(Error::OutOfRange { field, value, min: 0.0, max: f64::INFINITY }) }
    }

    /// `value` if it is a probability, `0 <= value <= 1`.
    pub fn probability(field: &'static str, value: f64) -> Result<f64> {
        in_range(field, value, 0.0, 1.0)
    }

    /// `value` if it is finite and lies in `[min, max]`.
    pub fn in_range(field: &'static str, value: f64, min: f64, max: f64) -> Result<f64> {
        finite(field, value)?;
        if (min..=max).contains(&value) { Ok(value) } else { Err(Error::OutOfRange { field, value, min, max }) }
    }

    /// `Ok(())` if every element of `values` is finite.
    pub fn all_finite<'a>(field: &'static str, values: impl IntoIterator<Item = &'a f64>) -> Result<()> {
        values.into_iter().try_for_each(|&v| finite(field, v).map(drop))
    }

    /// The slice if it is not empty.
    pub fn non_empty<'a, T>(field: &'static str, values: &'a [T]) -> Result<&'a [T]> {
        if values.is_empty() { Err(Error::Empty { field }) } else { Ok(values) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_shown_short() {
        let shown = |v: f64| Shown(v).to_string();
        assert_eq!(shown(f64::MAX), "1.7976931348623157e308");
        assert_eq!(shown(1e308), "1e308");
        assert_eq!(shown(6000.0), "6000");
        assert_eq!(shown(0.25), "0.25");
        assert_eq!(shown(-3e-9), "-3e-9");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
        assert_eq!(shown(0.0), "0");
        let e = Error::OutOfRange { field: "p", value: 1e300, min: 0.0, max: 1.0 };
        assert_eq!(e.to_string(), "`p` must lie in [0, 1], got 1e300");
    }

    #[test]
    fn an_error_is_renamed_to_the_path_in_the_file() {
        let e = Error::NotPositiveDefinite { field: "gaussian.cov" }.at("model.birth[2].P");
        assert_eq!(e.to_string(), "`model.birth[2].P`: must be positive definite");
        assert_eq!(e.field(), "model.birth[2].P");
        let e = Error::Invalid { field: "x", reason: "two targets share id 3".into() }.at("steps[4].truth");
        assert_eq!(e.to_string(), "`steps[4].truth`: two targets share id 3");
    }
}

//! The error type of `gmphd`.

/// Why the tracker rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value is invalid (non-finite, out of range, not positive definite, …); names the field.
    #[error(transparent)]
    Core(#[from] imss_core::Error),
    /// The birth model has no components and no measurement-driven birth: no target could
    /// ever appear.
    #[error("the birth model is empty: give static components or enable measurement-driven birth")]
    EmptyBirth,
    /// A scenario file could not be read.
    #[error("scenario: {0}")]
    Scenario(String),
    /// A saved filter state ([`crate::FilterState`]) that no filter could have been in.
    #[error("filter state: {0}")]
    State(String),
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

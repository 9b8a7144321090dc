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
    /// A scenario file could not be read: the field's path (`model.dim_x`,
    /// `steps[3].measurements`) and what is wrong with it.
    #[error("scenario `{path}`: {reason}")]
    Scenario {
        /// Where in the file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A MOTChallenge text file could not be read: the line (from 1) and what is wrong with it.
    #[error("line {line}: {reason}")]
    MotFile {
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A considered bias ([`crate::Bias`]) or its maps are malformed.
    #[error("bias: {reason}")]
    Bias {
        /// What is wrong.
        reason: &'static str,
    },
    /// A saved filter state ([`crate::FilterState`]) that no filter could have been in.
    #[error("filter state `{field}`: {reason}")]
    State {
        /// The part of the state (`time`, `components`, `pending`, `labels`).
        field: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

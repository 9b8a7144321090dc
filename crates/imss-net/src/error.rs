//! The error type of `imss-net`.

/// Why a node could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Settings that cannot work.
    #[error("settings: {0}")]
    Config(String),
    /// A message that could not be taken.
    #[error(transparent)]
    Reject(#[from] crate::msg::Reject),
    /// The system (scenario, planning, tracking) failed.
    #[error(transparent)]
    System(#[from] imss_system::Error),
    /// The transport failed.
    #[error("transport: {0}")]
    Transport(String),
    /// A checkpoint file that is not one.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

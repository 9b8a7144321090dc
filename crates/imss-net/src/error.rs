//! The error type of `imss-net`.

/// Why a node could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Settings that cannot work: the setting and why.
    #[error("settings `{field}`: {reason}")]
    Config {
        /// The setting (`faults.drop`, `pace`, `node`, `fusion`).
        field: &'static str,
        /// Why it cannot work.
        reason: String,
    },
    /// A message that could not be taken.
    #[error(transparent)]
    Reject(#[from] crate::msg::Reject),
    /// The system (scenario, planning, tracking) failed.
    #[error(transparent)]
    System(#[from] imss_system::Error),
    /// An endpoint beyond loopback without mutual TLS and access control.
    #[error(
        "`{endpoint}` is beyond loopback: a room reachable from other machines needs mutual TLS and its access control (see docs/security.md), or an explicit `insecure`"
    )]
    Insecure {
        /// The endpoint.
        endpoint: String,
    },
    /// The transport failed: in which operation, and what it said.
    #[error("transport ({operation}): {reason}")]
    Transport {
        /// The operation (`open`, `subscribe`, `publish`, `receive`, `close`, `configure`).
        operation: &'static str,
        /// The transport's message.
        reason: String,
    },
    /// No fusion node answered on its heartbeat key in time.
    #[error("no fusion node heard on `{key}` within {timeout:?}")]
    NoFusion {
        /// The key listened to.
        key: String,
        /// How long.
        timeout: std::time::Duration,
    },
    /// A checkpoint that cannot be used: the file and line where known, and why.
    #[error(
        "checkpoint{}{}: {reason}",
        path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default(),
        line.map(|l| format!(" line {l}")).unwrap_or_default()
    )]
    Checkpoint {
        /// The file, where the checkpoint was read from one.
        path: Option<std::path::PathBuf>,
        /// The line (1-based), for a damaged file.
        line: Option<usize>,
        /// Why.
        reason: String,
    },
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

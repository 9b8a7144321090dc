//! The error type of `coverage-ilp`.

/// Why a planning call rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value is invalid (non-finite, non-positive, …); names the field.
    #[error(transparent)]
    Core(#[from] imss_core::Error),
    /// The stereo geometry rejected a camera or pair.
    #[error(transparent)]
    Stereo(#[from] stereo_geom::Error),
    /// A target lies outside the room.
    #[error("target {index} at ({x}, {y}, {z}) lies outside the room")]
    OutsideRoom {
        /// The target's index.
        index: usize,
        /// Coordinates.
        x: f64,
        /// Coordinates.
        y: f64,
        /// Coordinates.
        z: f64,
    },
    /// `B_min > B_max`, or another inverted range.
    #[error("`{field}`: minimum {min} exceeds maximum {max}")]
    InvertedRange {
        /// The range.
        field: &'static str,
        /// Its minimum.
        min: f64,
        /// Its maximum.
        max: f64,
    },
    /// An instance refers to a target or candidate that does not exist.
    #[error("instance: {0}")]
    BadInstance(String),
    /// A step of a moving-camera path that no plan covers.
    #[error("step {step}: no plan covers targets {targets:?}")]
    UncoverableStep {
        /// The step.
        step: usize,
        /// The step's targets no candidate set covers (empty when only the mount conflicts or
        /// the number of pairs make it infeasible).
        targets: Vec<usize>,
    },
    /// The solver failed for a reason other than infeasibility.
    #[error("solver: {0}")]
    Solver(String),
    /// The time limit ran out before the solver had a plan (and no greedy plan exists).
    #[error("the time limit ran out before any plan was found")]
    TimeLimit,
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

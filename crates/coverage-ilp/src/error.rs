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
    /// An instance (or a call's indices into one) that cannot be solved as given: the field
    /// (`covers[3]`, `cost[0]`, `held`) and what is wrong with it.
    #[error("instance `{field}`: {reason}")]
    BadInstance {
        /// Where.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A step of a moving-camera path that no plan covers.
    #[error("step {step}: no plan covers targets {targets:?}")]
    UncoverableStep {
        /// The step.
        step: usize,
        /// The step's targets no candidate set covers (empty when only the mount conflicts or
        /// the number of pairs make it infeasible).
        targets: Vec<usize>,
    },
    /// The MIP solver failed for a reason other than infeasibility or the time limit: what it
    /// said.
    #[error("solver ({backend}): {message}")]
    Solver {
        /// The backend (`microlp`, `highs`).
        backend: &'static str,
        /// The solver's own message.
        message: String,
    },
    /// A model that is feasible by construction came back infeasible (a solver defect).
    #[error("the solver found the {model} model infeasible, which it is not (x = 0 is a solution)")]
    InfeasibleByConstruction {
        /// The model.
        model: &'static str,
    },
    /// The solver's thread ended without an answer.
    #[error("the solver's thread panicked")]
    SolverPanicked,
    /// The moving pairs cannot stand apart: no arrangement respects one pose per mount.
    #[error("no arrangement of the {pairs} pairs respects the one-pose-per-mount rule")]
    NoArrangement {
        /// The moving pairs.
        pairs: usize,
    },
    /// The time limit ran out before the solver had a plan (and no greedy plan exists).
    #[error("the time limit ran out before any plan was found")]
    TimeLimit,
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

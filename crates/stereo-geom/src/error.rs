//! The error type of `stereo-geom`.

/// Why a stereo-geometry call rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A camera, pose or point value is invalid (non-finite, non-positive, …).
    #[error(transparent)]
    Core(#[from] imss_core::Error),
    /// The vergence angles make the optical axes diverge (`θ_l + θ_r < 0`), or an angle is
    /// not in `(-π/2, π/2)`. Use a parallel pair or angles that turn the cameras inwards.
    #[error("vergence angles θ_l = {theta_l} rad, θ_r = {theta_r} rad: {reason}")]
    BadVergence {
        /// Left vergence angle (radians, positive turns towards the right camera).
        theta_l: f64,
        /// Right vergence angle (radians, positive turns towards the left camera).
        theta_r: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The two lens centres coincide, so there is no baseline.
    #[error("the lens centres coincide (baseline {baseline} m)")]
    ZeroBaseline {
        /// The distance between the centres.
        baseline: f64,
    },
    /// The operation has a closed form only for some configurations (e.g. analytic
    /// iso-disparity surfaces for a general pair); use the numerical alternative named.
    #[error("{operation} is not available for a {configuration} pair: {hint}")]
    Unsupported {
        /// What was asked.
        operation: &'static str,
        /// The pair's configuration.
        configuration: &'static str,
        /// What to use instead.
        hint: &'static str,
    },
    /// A grid or sampling specification is empty or inverted.
    #[error("grid `{field}`: {reason}")]
    BadGrid {
        /// The offending axis or argument.
        field: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

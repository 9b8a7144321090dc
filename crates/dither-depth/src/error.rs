//! The error type of `dither-depth`.

/// Why a dithering call rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value is invalid (non-finite, non-positive, …); names the field.
    #[error(transparent)]
    Core(#[from] imss_core::Error),
    /// The stereo geometry rejected its input.
    #[error(transparent)]
    Stereo(#[from] stereo_geom::Error),
    /// A dither shift is not a fraction of a pixel (`0 ≤ δ < p`).
    #[error("dither shift {shift} m is not sub-pixel (pixel pitch {pitch} m)")]
    NotSubPixel {
        /// The shift.
        shift: f64,
        /// The pixel pitch.
        pitch: f64,
    },
    /// A plan with zero stages.
    #[error("a dither plan needs at least one stage per camera")]
    ZeroStages,
    /// The number of observations does not match the plan.
    #[error("{found} observations for a plan of {expected} image pairs")]
    ObservationCount {
        /// Pairs in the plan.
        expected: usize,
        /// Observations given.
        found: usize,
    },
    /// The rough depth does not lie where the pair can see (in front, within the overlap).
    #[error("rough depth {depth} m is outside the pair's range ({reason})")]
    DepthOutOfRange {
        /// The rough depth.
        depth: f64,
        /// Why.
        reason: &'static str,
    },
    /// Every pixel of the image is saturated: no feature can be located.
    #[error("the image is saturated")]
    Saturated,
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

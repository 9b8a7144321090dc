//! The error type of `rfid-lm`.

use imss_core::ReaderId;

/// Why a localisation, calibration or tracking call rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value is invalid (non-finite, out of range, …); names the field.
    #[error(transparent)]
    Core(#[from] imss_core::Error),
    /// The tracker rejected its input.
    #[error(transparent)]
    Tracker(#[from] gmphd::Error),
    /// Fewer readings than unknowns: the position is not determined.
    #[error("{readings} readings cannot determine {unknowns} unknowns")]
    TooFewReadings {
        /// Readings available.
        readings: usize,
        /// Unknowns to solve for.
        unknowns: usize,
    },
    /// Two readers stand at the same place.
    #[error("readers {a:?} and {b:?} coincide")]
    CoincidentReaders {
        /// The first reader.
        a: ReaderId,
        /// The second reader.
        b: ReaderId,
    },
    /// A reading names a reader the layout does not have.
    #[error("reader {0:?} is not in the layout")]
    UnknownReader(ReaderId),
    /// The calibration set does not vary in distance (for the reader named, or overall), so
    /// the exponent cannot be separated from the reference power.
    #[error("calibration data have no spread in distance{}", reader.map(|r| format!(" for reader {}", r.0)).unwrap_or_default())]
    NoSpread {
        /// The reader, for a per-reader calibration.
        reader: Option<ReaderId>,
    },
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

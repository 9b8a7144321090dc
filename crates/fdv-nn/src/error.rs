//! The error type of `fdv-nn`.

/// Why a call rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value is invalid (non-finite, non-positive, empty, …); names the field.
    #[error(transparent)]
    Core(#[from] imss_core::Error),
    /// Two images that must match differ in size.
    #[error("image sizes differ: {a:?} vs {b:?}")]
    SizeMismatch {
        /// The first image's `(width, height)`.
        a: (usize, usize),
        /// The second image's `(width, height)`.
        b: (usize, usize),
    },
    /// A sliding window does not fit in the image.
    #[error("a {window}×{window} window does not fit in a {width}×{height} image")]
    WindowTooLarge {
        /// The window side.
        window: usize,
        /// Image width.
        width: usize,
        /// Image height.
        height: usize,
    },
    /// A quantity is undefined for this input (e.g. the noise of an image smaller than 3 × 3,
    /// or the UQI of two constant windows that differ).
    #[error("{quantity} is undefined: {reason}")]
    Undefined {
        /// The quantity (`correlation`, `noise`, `ensemble`, …).
        quantity: &'static str,
        /// Why.
        reason: String,
    },
    /// A rating lies outside its scale.
    #[error("rating {value} outside the scale [{min}, {max}]")]
    RatingOutOfScale {
        /// The rating.
        value: f64,
        /// Scale minimum.
        min: f64,
        /// Scale maximum.
        max: f64,
    },
    /// Fewer samples (or groups) than the folds need.
    #[error("{samples} samples (or groups) cannot fill {folds} folds")]
    TooFewSamples {
        /// Available samples or groups.
        samples: usize,
        /// Requested folds.
        folds: usize,
    },
    /// Matrices or vectors whose lengths disagree: the field, the length it needs and the
    /// length it has.
    #[error("`{field}`: {found} given where {expected} are needed")]
    Shape {
        /// The field or argument.
        field: &'static str,
        /// The length it needs.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// Cross-validation folds that do not partition the samples.
    #[error("folds: {reason}")]
    BadFolds {
        /// What is wrong.
        reason: &'static str,
    },
    /// An image file could not be read, decoded or encoded.
    #[error("image{}: {reason}", path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default())]
    Image {
        /// The file, when there is one.
        path: Option<std::path::PathBuf>,
        /// What went wrong.
        reason: String,
    },
    /// A CSV file is malformed; names the line.
    #[error("csv line {line}: {message}")]
    Csv {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// `Result` with [`Error`] as the default error type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

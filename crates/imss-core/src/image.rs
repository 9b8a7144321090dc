//! Grey-scale images: one intensity per pixel, row-major, as `f64`.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// A grey-scale image, pixel `(x, y)` at `pixels[y * width + x]`: a camera frame in electrons
/// (`dither-depth`'s renderer), an 8-bit picture on `[0, 255]` (`fdv-nn`'s quality metrics).
/// Never empty; every pixel finite.
///
/// Deserialised through the same checks as [`GrayImage::new`]. Reading and writing image
/// files is `fdv_nn::gray`'s (through the `image` crate), so that this crate stays free of it.
///
/// # Example
/// ```
/// use imss_core::GrayImage;
///
/// let ramp = GrayImage::from_fn(4, 2, |x, y| (10 * x + y) as f64)?;
/// assert_eq!((ramp.width(), ramp.height()), (4, 2));
/// assert_eq!(ramp.at(3, 1), 31.0);
/// assert!(GrayImage::new(2, 2, vec![0.0; 3]).is_err());
/// # Ok::<(), imss_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GrayRepr", into = "GrayRepr")]
pub struct GrayImage {
    width: usize,
    height: usize,
    pixels: Vec<f64>,
}

impl GrayImage {
    /// An image from row-major pixels.
    ///
    /// # Errors
    /// [`Error::Empty`] for a zero width or height; [`Error::DimensionMismatch`] (field
    /// `pixels`) for a pixel count other than `width × height`; [`Error::NonFinite`] for a
    /// non-finite pixel.
    pub fn new(width: usize, height: usize, pixels: Vec<f64>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::Empty { field: "image" });
        }
        let expected = width.checked_mul(height).ok_or(Error::DimensionMismatch {
            field: "pixels",
            expected: usize::MAX,
            found: pixels.len(),
        })?;
        if pixels.len() != expected {
            return Err(Error::DimensionMismatch { field: "pixels", expected, found: pixels.len() });
        }
        check::all_finite("pixels", pixels.iter())?;
        Ok(Self { width, height, pixels })
    }

    /// An image whose pixel `(x, y)` is `f(x, y)`.
    ///
    /// # Errors
    /// As [`GrayImage::new`].
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> f64) -> Result<Self> {
        let pixels = (0..height).flat_map(|y| (0..width).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect();
        Self::new(width, height, pixels)
    }

    /// Width (pixels).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height (pixels).
    pub fn height(&self) -> usize {
        self.height
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[f64] {
        &self.pixels
    }

    /// Pixel `(x, y)` (column `x`, row `y`).
    ///
    /// # Panics
    /// Outside the image, as a slice index does.
    pub fn at(&self, x: usize, y: usize) -> f64 {
        self.pixels[y * self.width + x]
    }

    /// Applies `f` to every pixel (a non-finite result is the caller's to avoid).
    #[must_use]
    pub fn map(&self, f: impl Fn(f64) -> f64) -> Self {
        Self { pixels: self.pixels.iter().map(|&p| f(p)).collect(), ..self.clone() }
    }

    /// The image rounded and clamped to 8 bits, as a display or file would hold it.
    #[must_use]
    pub fn quantised(&self) -> Self {
        self.map(|p| p.round().clamp(0.0, 255.0))
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GrayRepr {
    width: usize,
    height: usize,
    pixels: Vec<f64>,
}

impl TryFrom<GrayRepr> for GrayImage {
    type Error = Error;
    fn try_from(r: GrayRepr) -> Result<Self> {
        Self::new(r.width, r.height, r.pixels)
    }
}

impl From<GrayImage> for GrayRepr {
    fn from(g: GrayImage) -> Self {
        Self { width: g.width, height: g.height, pixels: g.pixels }
    }
}

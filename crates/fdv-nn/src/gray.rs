//! Grey-scale images: intensities as `f64` on `[0, 255]`, row-major, read from and written to
//! PNG or PGM through the `image` crate.

use std::path::Path;

use imss_core::check;

use crate::error::{Error, Result};

/// A grey-scale image, `pixels[y * width + x]`, intensities nominally on `[0, 255]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Gray {
    width: usize,
    height: usize,
    pixels: Vec<f64>,
}

impl Gray {
    /// An image from row-major pixels.
    ///
    /// # Errors
    /// An empty image; a pixel count that is not `width × height`; non-finite pixels.
    pub fn new(width: usize, height: usize, pixels: Vec<f64>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(imss_core::Error::Empty { field: "image" }.into());
        }
        if pixels.len() != width * height {
            return Err(Error::Shape { field: "pixels", expected: width * height, found: pixels.len() });
        }
        check::all_finite("pixels", pixels.iter())?;
        Ok(Self { width, height, pixels })
    }

    /// An image whose pixel `(x, y)` is `f(x, y)`.
    ///
    /// # Errors
    /// As [`Gray::new`].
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

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[f64] {
        &self.pixels
    }

    /// Pixel `(x, y)`.
    pub fn at(&self, x: usize, y: usize) -> f64 {
        self.pixels[y * self.width + x]
    }

    /// Applies `f` to every pixel.
    #[must_use]
    pub fn map(&self, f: impl Fn(f64) -> f64) -> Self {
        Self { pixels: self.pixels.iter().map(|&p| f(p)).collect(), ..self.clone() }
    }

    /// The image rounded and clamped to 8 bits, as a display or file would hold it.
    #[must_use]
    pub fn quantised(&self) -> Self {
        self.map(|p| p.round().clamp(0.0, 255.0))
    }

    /// Checks that `other` has the same size.
    ///
    /// # Errors
    /// [`Error::SizeMismatch`].
    pub fn same_size(&self, other: &Self) -> Result<()> {
        if (self.width, self.height) == (other.width, other.height) {
            Ok(())
        } else {
            Err(Error::SizeMismatch { a: (self.width, self.height), b: (other.width, other.height) })
        }
    }

    /// Converts to an 8-bit `image` buffer (rounded and clamped).
    pub fn to_luma8(&self) -> image::GrayImage {
        let raw = self.pixels.iter().map(|p| p.round().clamp(0.0, 255.0) as u8).collect();
        image::GrayImage::from_raw(self.width as u32, self.height as u32, raw)
            .unwrap_or_else(|| image::GrayImage::new(self.width as u32, self.height as u32))
    }

    /// From an `image` buffer of any colour type (converted to luma).
    ///
    /// # Errors
    /// An empty image.
    pub fn from_dynamic(img: &image::DynamicImage) -> Result<Self> {
        let luma = img.to_luma8();
        let (w, h) = luma.dimensions();
        Self::new(w as usize, h as usize, luma.into_raw().into_iter().map(f64::from).collect())
    }

    /// Reads a PNG or PGM file.
    ///
    /// # Errors
    /// [`Error::Image`] when the file cannot be read or decoded.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let img = image::open(path.as_ref())
            .map_err(|e| Error::Image { path: Some(path.as_ref().to_path_buf()), reason: e.to_string() })?;
        Self::from_dynamic(&img)
    }

    /// Writes a file whose format follows the extension (`.png`, `.pgm`).
    ///
    /// # Errors
    /// [`Error::Image`] when encoding or writing fails.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.to_luma8()
            .save(path.as_ref())
            .map_err(|e| Error::Image { path: Some(path.as_ref().to_path_buf()), reason: e.to_string() })
    }
}

//! Grey-scale image files: [`GrayImage`] (from `imss-core`, intensities nominally on
//! `[0, 255]`) read from and written to PNG or PGM through the `image` crate.

use std::path::Path;

pub use imss_core::GrayImage;

use crate::error::{Error, Result};

/// Checks that `x` and `y` have the same size.
///
/// # Errors
/// [`Error::SizeMismatch`].
pub fn same_size(x: &GrayImage, y: &GrayImage) -> Result<()> {
    if x.size() == y.size() { Ok(()) } else { Err(Error::SizeMismatch { a: x.size(), b: y.size() }) }
}

/// Converts to an 8-bit `image` buffer (rounded and clamped).
pub fn to_luma8(img: &GrayImage) -> image::GrayImage {
    let raw = img.pixels().iter().map(|p| p.round().clamp(0.0, 255.0) as u8).collect();
    let (w, h) = (img.width() as u32, img.height() as u32);
    image::GrayImage::from_raw(w, h, raw).unwrap_or_else(|| image::GrayImage::new(w, h))
}

/// From an `image` buffer of any colour type (converted to luma).
///
/// # Errors
/// An empty image.
pub fn from_dynamic(img: &image::DynamicImage) -> Result<GrayImage> {
    let luma = img.to_luma8();
    let (w, h) = luma.dimensions();
    Ok(GrayImage::new(w as usize, h as usize, luma.into_raw().into_iter().map(f64::from).collect())?)
}

/// Reads a PNG or PGM file.
///
/// # Errors
/// [`Error::Image`] when the file cannot be read or decoded.
pub fn open(path: impl AsRef<Path>) -> Result<GrayImage> {
    let img = image::open(path.as_ref())
        .map_err(|e| Error::Image { path: Some(path.as_ref().to_path_buf()), reason: e.to_string() })?;
    from_dynamic(&img)
}

/// Writes a file whose format follows the extension (`.png`, `.pgm`).
///
/// # Errors
/// [`Error::Image`] when encoding or writing fails.
pub fn save(img: &GrayImage, path: impl AsRef<Path>) -> Result<()> {
    to_luma8(img)
        .save(path.as_ref())
        .map_err(|e| Error::Image { path: Some(path.as_ref().to_path_buf()), reason: e.to_string() })
}

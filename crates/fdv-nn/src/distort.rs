//! Ready-made distortions to build data sets: Gaussian blur, Gaussian noise, JPEG at a given
//! quality, brightness and contrast changes. Every result is quantised to 8 bits (rounded and
//! clamped to `[0, 255]`), as a stored image would be.

use imss_core::check;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::gray::GrayImage;

/// A distortion and its level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Distortion {
    /// Gaussian blur of standard deviation σ (pixels).
    Blur(f64),
    /// Additive white Gaussian noise of standard deviation σ (grey levels).
    Noise(f64),
    /// JPEG compression at a quality of 1–100.
    Jpeg(u8),
    /// A brightness offset (grey levels).
    Brightness(f64),
    /// A contrast factor about the image mean (1 leaves it unchanged).
    Contrast(f64),
}

impl Distortion {
    /// The distortion's kind as a short name (`blur`, `noise`, `jpeg`, `brightness`, `contrast`).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Blur(_) => "blur",
            Self::Noise(_) => "noise",
            Self::Jpeg(_) => "jpeg",
            Self::Brightness(_) => "brightness",
            Self::Contrast(_) => "contrast",
        }
    }

    /// Applies the distortion; `rng` drives the noise.
    ///
    /// # Errors
    /// An invalid level (negative σ, quality outside 1–100, non-finite values).
    pub fn apply<R: Rng + ?Sized>(&self, img: &GrayImage, rng: &mut R) -> Result<GrayImage> {
        match *self {
            Self::Blur(s) => blur(img, s),
            Self::Noise(s) => noise(img, s, rng),
            Self::Jpeg(q) => jpeg(img, q),
            Self::Brightness(b) => brightness(img, b),
            Self::Contrast(c) => contrast(img, c),
        }
    }
}

/// Gaussian blur (separable, mirrored borders, kernel radius `⌈3σ⌉`); σ = 0 copies.
///
/// # Errors
/// A negative or non-finite σ.
pub fn blur(img: &GrayImage, sigma: f64) -> Result<GrayImage> {
    check::non_negative("sigma", sigma)?;
    if sigma == 0.0 {
        return Ok(img.quantised());
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f64> = (-r..=r).map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp()).collect();
    let s: f64 = k.iter().sum();
    let k: Vec<f64> = k.into_iter().map(|v| v / s).collect();
    let (w, h) = (img.width() as isize, img.height() as isize);
    let mirror = |i: isize, n: isize| -> usize {
        // Reflect about the edges (…, 2, 1, 0, 0, 1, 2, …), repeated for kernels wider than the image.
        let period = 2 * n;
        let m = i.rem_euclid(period);
        (if m < n { m } else { period - 1 - m }) as usize
    };
    let pass = |src: &[f64], horizontal: bool| -> Vec<f64> {
        let mut out = vec![0.0; src.len()];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0;
                for (t, &c) in k.iter().enumerate() {
                    let d = t as isize - r;
                    let (sx, sy) =
                        if horizontal { (mirror(x + d, w), y as usize) } else { (x as usize, mirror(y + d, h)) };
                    acc += c * src[sy * w as usize + sx];
                }
                out[y as usize * w as usize + x as usize] = acc;
            }
        }
        out
    };
    let once = pass(img.pixels(), true);
    Ok(GrayImage::new(img.width(), img.height(), pass(&once, false))?.quantised())
}

/// Additive white Gaussian noise.
///
/// # Errors
/// A negative or non-finite σ.
pub fn noise<R: Rng + ?Sized>(img: &GrayImage, sigma: f64, rng: &mut R) -> Result<GrayImage> {
    check::non_negative("sigma", sigma)?;
    let n = Normal::new(0.0, sigma).map_err(|e| Error::Undefined { quantity: "noise", reason: e.to_string() })?;
    let px = img.pixels().iter().map(|&p| p + n.sample(rng)).collect();
    Ok(GrayImage::new(img.width(), img.height(), px)?.quantised())
}

/// JPEG compression and decompression at `quality` (1–100), through the `image` crate.
///
/// # Errors
/// A quality outside 1–100; an encoder or decoder failure.
pub fn jpeg(img: &GrayImage, quality: u8) -> Result<GrayImage> {
    check::in_range("quality", f64::from(quality), 1.0, 100.0)?;
    let mut bytes = Vec::new();
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality);
    crate::gray::to_luma8(img)
        .write_with_encoder(enc)
        .map_err(|e| Error::Image { path: None, reason: e.to_string() })?;
    let back = image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
        .map_err(|e| Error::Image { path: None, reason: e.to_string() })?;
    crate::gray::from_dynamic(&back)
}

/// Adds `offset` grey levels.
///
/// # Errors
/// A non-finite offset.
pub fn brightness(img: &GrayImage, offset: f64) -> Result<GrayImage> {
    check::finite("offset", offset)?;
    Ok(img.map(|p| p + offset).quantised())
}

/// Scales deviations from the image mean by `factor`.
///
/// # Errors
/// A negative or non-finite factor.
pub fn contrast(img: &GrayImage, factor: f64) -> Result<GrayImage> {
    check::non_negative("factor", factor)?;
    let mean = crate::metrics::brightness(img);
    Ok(img.map(|p| mean + factor * (p - mean)).quantised())
}

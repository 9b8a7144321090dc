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

/// Additive white Gaussian noise of standard deviation `σ` on 8-bit images, drawn as what
/// [`noise`] gives for them: for a pixel of integer grey level `$p$`,
/// `$\operatorname{round}(p + n) = p + \operatorname{round}(n)$` (ties have probability
/// zero), so the quantised image is `$\operatorname{clamp}(p + D, 0, 255)$` with `$D$` the rounded
/// noise, of the discrete distribution
/// ```math
/// P(D = d) = \Phi\Big(\frac{d + \frac12}{\sigma}\Big) - \Phi\Big(\frac{d - \frac12}{\sigma}\Big),
/// \qquad |d| \le \lceil 10\sigma \rceil
/// ```
/// (the mass beyond, below `$10^{-23}$`, is under the resolution of a 53-bit uniform), drawn by
/// Walker's alias method (Vose's construction) from one 64-bit draw a pixel: the top bits choose
/// a column of a power-of-two table, the low 53 bits decide between it and its alias. A
/// Gaussian draw a pixel costs several times that. A pixel that is not an integer grey level
/// (or a `σ` whose table would pass 1024 columns) takes [`noise`]'s own draw.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantisedNoise {
    sigma: f64,
    /// `$\lceil 10\sigma \rceil$`: column `$c$` is `$d = c - K$`.
    reach: i64,
    /// Per column, the probability of keeping it (against its alias) and the alias.
    columns: Vec<(f64, u32)>,
    /// Bits of the column index.
    bits: u32,
}

/// Columns of the widest alias table (`$\sigma$` up to about 51 grey levels).
const MAX_COLUMNS: usize = 1024;

impl QuantisedNoise {
    /// The rounded noise's table for `sigma` (grey levels).
    ///
    /// # Errors
    /// A negative or non-finite σ.
    pub fn new(sigma: f64) -> Result<Self> {
        check::non_negative("sigma", sigma)?;
        let reach = (10.0 * sigma).ceil();
        // Checked before the size is formed (a huge σ would overflow it).
        if 2.0 * reach + 1.0 > MAX_COLUMNS as f64 {
            return Ok(Self { sigma, reach: 0, columns: Vec::new(), bits: 0 });
        }
        let reach = reach as i64;
        let values = (2 * reach + 1) as usize;
        let n = values.next_power_of_two();
        // P(D = d) by the complementary error function (accurate in the tails), mirrored; for
        // σ = 0 the one value d = 0 has 1 (erfc(∞) = 0).
        let tail = |t: f64| 0.5 * libm::erfc(t / (sigma * std::f64::consts::SQRT_2));
        let mut p: Vec<f64> = (0..n)
            .map(|c| {
                let a = (c as i64 - reach).unsigned_abs() as f64;
                if c >= values {
                    0.0
                } else if a == 0.0 {
                    1.0 - 2.0 * tail(0.5)
                } else {
                    tail(a - 0.5) - tail(a + 0.5)
                }
            })
            .collect();
        let total: f64 = p.iter().sum();
        p.iter_mut().for_each(|v| *v *= n as f64 / total);
        // Vose: columns below one are filled up by those above.
        let mut columns = vec![(1.0, 0u32); n];
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&c| p[c] < 1.0);
        while let (Some(s), Some(&l)) = (small.pop(), large.last()) {
            columns[s] = (p[s], l as u32);
            p[l] -= 1.0 - p[s];
            if p[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        for c in large.into_iter().chain(small) {
            columns[c] = (1.0, c as u32);
        }
        Ok(Self { sigma, reach, columns, bits: n.trailing_zeros() })
    }

    /// One draw of the rounded noise `$D$`.
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let r = rng.next_u64();
        let c = if self.bits == 0 { 0 } else { (r >> (64 - self.bits)) as usize };
        let u = (r & ((1 << 53) - 1)) as f64 * (1.0 / (1u64 << 53) as f64);
        let (keep, alias) = self.columns[c];
        let column = if u < keep { c } else { alias as usize };
        (column as i64 - self.reach) as f64
    }

    /// `img` with the noise added, quantised.
    ///
    /// # Errors
    /// None beyond [`noise`]'s (an invalid σ is refused by [`QuantisedNoise::new`]).
    pub fn apply<R: Rng + ?Sized>(&self, img: &GrayImage, rng: &mut R) -> Result<GrayImage> {
        if self.columns.is_empty() {
            return noise(img, self.sigma, rng);
        }
        let n =
            Normal::new(0.0, self.sigma).map_err(|e| Error::Undefined { quantity: "noise", reason: e.to_string() })?;
        let px = img
            .pixels()
            .iter()
            .map(|&p| {
                if p.fract() == 0.0 {
                    (p + self.draw(rng)).clamp(0.0, 255.0)
                } else {
                    (p + n.sample(rng)).round().clamp(0.0, 255.0)
                }
            })
            .collect();
        Ok(GrayImage::new(img.width(), img.height(), px)?)
    }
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

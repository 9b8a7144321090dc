//! Quantitative factors: full-reference metrics of a test image `y` against a reference `x`
//! (MSE, PSNR, the Wang–Bovik universal quality index, SSIM) and no-reference features of one
//! image (sharpness, gradient energy, noise, contrast, brightness).
//!
//! **UQI** (Wang & Bovik 2002), per `$B \times B$` window stepped pixel by pixel, averaged over
//! all windows:
//! ```math
//! Q = \frac{4\,\sigma_{xy}\,\bar x\,\bar y}{(\sigma_x^2 + \sigma_y^2)(\bar x^2 + \bar y^2)}
//!   = \frac{\sigma_{xy}}{\sigma_x \sigma_y} \cdot \frac{2 \bar x \bar y}{\bar x^2 + \bar y^2}
//!     \cdot \frac{2 \sigma_x \sigma_y}{\sigma_x^2 + \sigma_y^2},
//! ```
//! with the authors' conventions for degenerate windows: both windows constant gives
//! `$2\bar x\bar y/(\bar x^2+\bar y^2)$` (1 when both are zero).
//!
//! **SSIM** (Wang, Bovik, Sheikh & Simoncelli 2004), with `$C_1 = (K_1 L)^2$`, `$C_2 = (K_2 L)^2$`:
//! ```math
//! \mathrm{SSIM} = \frac{(2\mu_x\mu_y + C_1)(2\sigma_{xy} + C_2)}{(\mu_x^2 + \mu_y^2 + C_1)(\sigma_x^2 + \sigma_y^2 + C_2)},
//! ```
//! averaged over the valid windows: an 11 × 11 Gaussian window of σ 1.5 as in the paper
//! ([`SsimOptions::wang2004`]) or scikit-image's default 7 × 7 uniform window with sample
//! covariances ([`SsimOptions::skimage`]).
//!
//! **PSNR** `$= 10 \log_{10}(255^2/\mathrm{MSE})$` (infinite for identical images).
//! **Noise**: Immerkær's estimator (1996),
//! `$\hat\sigma = \sqrt{\pi/2}\,\frac{1}{6(W-2)(H-2)} \sum |I * N|$` with the mask
//! `$N = [1, -2, 1; -2, 4, -2; 1, -2, 1]$`.
//! **Sharpness**: the variance of the 4-neighbour Laplacian; **gradient energy**: the mean
//! squared Sobel gradient; **contrast**: the RMS contrast (standard deviation of the pixels);
//! **brightness**: the mean.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::filter::{self, Windowed, gaussian};
use crate::gray::{GrayImage, same_size};

/// The UQI window side of Wang & Bovik (2002).
pub const UQI_WINDOW: usize = 8;

/// An offset subtracted before forming window sums, to keep them small (variances and
/// covariances do not depend on it; means add it back).
const OFFSET: f64 = 127.5;

/// Mean squared error.
///
/// # Errors
/// Images of different sizes.
pub fn mse(x: &GrayImage, y: &GrayImage) -> Result<f64> {
    same_size(x, y)?;
    let s: f64 = x.pixels().iter().zip(y.pixels()).map(|(a, b)| (a - b) * (a - b)).sum();
    Ok(s / x.pixels().len() as f64)
}

/// Peak signal-to-noise ratio (dB) for 8-bit images; `+∞` for identical images.
///
/// # Errors
/// Images of different sizes.
pub fn psnr(x: &GrayImage, y: &GrayImage) -> Result<f64> {
    let e = mse(x, y)?;
    Ok(if e == 0.0 { f64::INFINITY } else { 10.0 * (255.0 * 255.0 / e).log10() })
}

fn check_window(img: &GrayImage, window: usize) -> Result<()> {
    if window == 0 || window > img.width() || window > img.height() {
        return Err(Error::WindowTooLarge { window, width: img.width(), height: img.height() });
    }
    Ok(())
}

/// Sums `f` of the windowed moments `[Σx, Σy, Σx², Σy², Σxy]` (offset by [`OFFSET`], weighted by
/// `k ⊗ k`) over every valid window, and returns the sums and the window count.
fn over_windows<const K: usize>(
    x: &GrayImage,
    y: &GrayImage,
    k: &[f64],
    f: impl Fn([f64; 5]) -> Option<[f64; K]> + Sync,
) -> (Option<[f64; K]>, f64) {
    let n = k.len();
    let count = ((x.width() + 1 - n) * (x.height() + 1 - n)) as f64;
    (filter::reduce_windows(x.pixels(), y.pixels(), (x.width(), x.height()), OFFSET, k, f), count)
}

/// The UQI with the 8 × 8 window of the paper.
///
/// # Errors
/// Images of different sizes; an image smaller than the window.
pub fn uqi(x: &GrayImage, y: &GrayImage) -> Result<f64> {
    uqi_with(x, y, UQI_WINDOW)
}

/// The UQI with a `window × window` sliding window.
///
/// # Errors
/// Images of different sizes; a window of zero or larger than the image.
pub fn uqi_with(x: &GrayImage, y: &GrayImage, window: usize) -> Result<f64> {
    same_size(x, y)?;
    check_window(x, window)?;
    let (total, count) = over_windows(x, y, &vec![1.0; window], uqi_of_window(window));
    Ok(total.map_or(f64::NAN, |t| t[0]) / count)
}

/// The UQI of one `window × window` window from its offset sums `[Σx, Σy, Σx², Σy², Σxy]`.
fn uqi_of_window(window: usize) -> impl Fn([f64; 5]) -> Option<[f64; 1]> + Sync {
    let n = (window * window) as f64;
    move |[sx, sy, sxx, syy, sxy]| {
        // Sums of the un-offset values.
        let (tx, ty) = (sx + n * OFFSET, sy + n * OFFSET);
        let cov = n * sxy - sx * sy;
        let var = n * (sxx + syy) - sx * sx - sy * sy;
        let lum = tx * tx + ty * ty;
        Some([if var * lum != 0.0 {
            4.0 * cov * tx * ty / (var * lum)
        } else if var == 0.0 && lum != 0.0 {
            2.0 * tx * ty / lum
        } else {
            1.0
        }])
    }
}

/// A reference image's own window moments for [`uqi`] and [`ssim`] against many images
/// ([`Windows::uqi`], [`Windows::ssim`]: the same values bit for bit, at three fifths of the
/// filtering).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Windows {
    uqi: Option<Windowed>,
    ssim: Option<Windowed>,
}

impl Windows {
    /// The moments of `x` (none for a metric whose window is larger than the image: its call
    /// then gives the metric's own error).
    pub(crate) fn new(x: &GrayImage) -> Self {
        let fits = |n: usize| check_window(x, n).is_ok();
        let of = |k: Vec<f64>| Windowed::new(x.pixels(), (x.width(), x.height()), OFFSET, k);
        let ssim = SsimOptions::wang2004();
        Self {
            uqi: fits(UQI_WINDOW).then(|| of(vec![1.0; UQI_WINDOW])),
            ssim: ssim_kernel(&ssim).ok().filter(|(_, n)| fits(*n)).map(|(k, _)| of(k)),
        }
    }

    /// [`uqi`] of the reference `x` (the image of these moments) and `y`.
    pub(crate) fn uqi(&self, x: &GrayImage, y: &GrayImage) -> Result<f64> {
        match &self.uqi {
            Some(r) => {
                same_size(x, y)?;
                Ok(r.reduce(x.pixels(), y.pixels(), uqi_of_window(r.side())).map_or(f64::NAN, |t| t[0]) / r.windows())
            }
            None => uqi(x, y),
        }
    }

    /// [`ssim`] of the reference `x` (the image of these moments) and `y`.
    pub(crate) fn ssim(&self, x: &GrayImage, y: &GrayImage) -> Result<f64> {
        match &self.ssim {
            Some(r) => {
                same_size(x, y)?;
                let opts = SsimOptions::wang2004();
                let window = ssim_of_window(&opts, r.side());
                Ok(r.reduce(x.pixels(), y.pixels(), window).map_or(f64::NAN, |t| t[0]) / r.windows())
            }
            None => ssim(x, y),
        }
    }
}

/// The three factors of the UQI, each averaged over the windows, and `q`, the mean of their
/// per-window product (equal to [`uqi_with`] when no window is degenerate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UqiComponents {
    /// Loss of correlation `$\sigma_{xy}/(\sigma_x\sigma_y)$`.
    pub correlation: f64,
    /// Luminance distortion `$2\bar x\bar y/(\bar x^2+\bar y^2)$`.
    pub luminance: f64,
    /// Contrast distortion `$2\sigma_x\sigma_y/(\sigma_x^2+\sigma_y^2)$`.
    pub contrast: f64,
    /// The mean of the per-window products.
    pub q: f64,
}

/// The UQI's three factors.
///
/// # Errors
/// As [`uqi_with`]; [`Error::Undefined`] when a window of either image is constant (its
/// correlation is undefined) or both windows are black.
pub fn uqi_components(x: &GrayImage, y: &GrayImage, window: usize) -> Result<UqiComponents> {
    same_size(x, y)?;
    check_window(x, window)?;
    let n = (window * window) as f64;
    let (sums, count) = over_windows(x, y, &vec![1.0 / n.sqrt(); window], |[ox, oy, oxx, oyy, oxy]| {
        // The kernel 1/√n per axis makes these means.
        let (mx, my) = (ox + OFFSET, oy + OFFSET);
        let vx = (oxx - ox * ox).max(0.0);
        let vy = (oyy - oy * oy).max(0.0);
        let cxy = oxy - ox * oy;
        if vx == 0.0 || vy == 0.0 || mx * mx + my * my == 0.0 {
            return None;
        }
        let (c, l, s) =
            (cxy / (vx * vy).sqrt(), 2.0 * mx * my / (mx * mx + my * my), 2.0 * (vx * vy).sqrt() / (vx + vy));
        Some([c, l, s, c * l * s])
    });
    let [c, l, s, q] = sums.ok_or_else(|| Error::Undefined {
        quantity: "UQI",
        reason: "a window is constant: its correlation is undefined".into(),
    })?;
    Ok(UqiComponents { correlation: c / count, luminance: l / count, contrast: s / count, q: q / count })
}

/// The SSIM window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Window {
    /// A normalised Gaussian of `size` taps and standard deviation `sigma`.
    Gaussian {
        /// Taps per side.
        size: usize,
        /// Standard deviation (pixels).
        sigma: f64,
    },
    /// A uniform `size × size` window.
    Uniform(usize),
}

/// SSIM settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SsimOptions {
    /// The window.
    pub window: Window,
    /// `$K_1$`.
    pub k1: f64,
    /// `$K_2$`.
    pub k2: f64,
    /// The dynamic range `$L$`.
    pub data_range: f64,
    /// Use sample (`N − 1`) rather than population variances (uniform windows only).
    pub sample_covariance: bool,
}

impl SsimOptions {
    /// Wang et al. (2004): 11 × 11 Gaussian window, σ 1.5, `K1 = 0.01`, `K2 = 0.03`, `L = 255`.
    pub fn wang2004() -> Self {
        Self {
            window: Window::Gaussian { size: 11, sigma: 1.5 },
            k1: 0.01,
            k2: 0.03,
            data_range: 255.0,
            sample_covariance: false,
        }
    }

    /// scikit-image's `structural_similarity` defaults: 7 × 7 uniform window, sample
    /// covariances, `L = 255`.
    pub fn skimage() -> Self {
        Self { window: Window::Uniform(7), sample_covariance: true, ..Self::wang2004() }
    }
}

impl Default for SsimOptions {
    fn default() -> Self {
        Self::wang2004()
    }
}

/// SSIM with the settings of Wang et al. (2004).
///
/// # Errors
/// As [`ssim_with`].
pub fn ssim(x: &GrayImage, y: &GrayImage) -> Result<f64> {
    ssim_with(x, y, &SsimOptions::wang2004())
}

/// SSIM with explicit settings.
///
/// # Errors
/// Images of different sizes; a window larger than the image; non-positive `L`, a non-finite
/// `K`, or a Gaussian with non-positive σ.
pub fn ssim_with(x: &GrayImage, y: &GrayImage, opts: &SsimOptions) -> Result<f64> {
    same_size(x, y)?;
    let (k, n) = ssim_kernel(opts)?;
    check_window(x, n)?;
    let (total, count) = over_windows(x, y, &k, ssim_of_window(opts, n));
    Ok(total.map_or(f64::NAN, |t| t[0]) / count)
}

/// The SSIM window's kernel (per axis) and side, after checking the settings.
fn ssim_kernel(opts: &SsimOptions) -> Result<(Vec<f64>, usize)> {
    imss_core::check::positive("data_range", opts.data_range)?;
    imss_core::check::non_negative("k1", opts.k1)?;
    imss_core::check::non_negative("k2", opts.k2)?;
    Ok(match opts.window {
        Window::Gaussian { size, sigma } => {
            imss_core::check::positive("sigma", sigma)?;
            (gaussian(size, sigma), size)
        }
        Window::Uniform(size) => (vec![1.0 / size.max(1) as f64; size], size),
    })
}

/// The SSIM of one window of side `n` from its weighted offset moments.
fn ssim_of_window(opts: &SsimOptions, n: usize) -> impl Fn([f64; 5]) -> Option<[f64; 1]> + Sync {
    let np = (n * n) as f64;
    let norm = if opts.sample_covariance && matches!(opts.window, Window::Uniform(_)) && np > 1.0 {
        np / (np - 1.0)
    } else {
        1.0
    };
    let (c1, c2) = ((opts.k1 * opts.data_range).powi(2), (opts.k2 * opts.data_range).powi(2));
    move |[ox, oy, oxx, oyy, oxy]| {
        let (mx, my) = (ox + OFFSET, oy + OFFSET);
        let vx = norm * (oxx - ox * ox);
        let vy = norm * (oyy - oy * oy);
        let cxy = norm * (oxy - ox * oy);
        Some([((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))])
    }
}

fn interior(img: &GrayImage, what: &'static str) -> Result<()> {
    if img.width() < 3 || img.height() < 3 {
        return Err(Error::Undefined { quantity: what, reason: "it needs an image of at least 3 × 3 pixels".into() });
    }
    Ok(())
}

/// Applies a 3 × 3 mask at every interior pixel: per output row, the mask's taps in row-major
/// order, each added across the row (so that every pixel's sum is formed in the same order as
/// pixel by pixel, and the row vectorises); zero taps add nothing and are skipped.
fn mask3(img: &GrayImage, m: [[f64; 3]; 3]) -> Vec<f64> {
    let (w, h) = (img.width(), img.height());
    let p = img.pixels();
    let ow = w - 2;
    let mut out = vec![0.0; ow * (h - 2)];
    for (y, row) in out.chunks_mut(ow).enumerate() {
        for (j, taps) in m.iter().enumerate() {
            let src = &p[(y + j) * w..(y + j + 1) * w];
            for (i, &c) in taps.iter().enumerate() {
                if c != 0.0 {
                    row.iter_mut().zip(&src[i..i + ow]).for_each(|(o, &v)| *o += c * v);
                }
            }
        }
    }
    out
}

fn variance(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    v.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / n
}

/// Sharpness: the variance of the 4-neighbour Laplacian over the interior.
///
/// # Errors
/// An image smaller than 3 × 3.
pub fn sharpness(img: &GrayImage) -> Result<f64> {
    interior(img, "sharpness")?;
    Ok(variance(&mask3(img, [[0.0, 1.0, 0.0], [1.0, -4.0, 1.0], [0.0, 1.0, 0.0]])))
}

/// Gradient energy: the mean of `$g_x^2 + g_y^2$` with Sobel derivatives over the interior.
///
/// # Errors
/// An image smaller than 3 × 3.
pub fn gradient_energy(img: &GrayImage) -> Result<f64> {
    interior(img, "gradient energy")?;
    let gx = mask3(img, [[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]]);
    let gy = mask3(img, [[-1.0, -2.0, -1.0], [0.0, 0.0, 0.0], [1.0, 2.0, 1.0]]);
    Ok(gx.iter().zip(&gy).map(|(a, b)| a * a + b * b).sum::<f64>() / gx.len() as f64)
}

/// Immerkær's noise standard deviation estimate.
///
/// # Errors
/// An image smaller than 3 × 3.
pub fn noise_sigma(img: &GrayImage) -> Result<f64> {
    interior(img, "the noise estimate")?;
    let r = mask3(img, [[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]]);
    Ok((std::f64::consts::FRAC_PI_2).sqrt() * r.iter().map(|v| v.abs()).sum::<f64>() / (6.0 * r.len() as f64))
}

/// RMS contrast: the standard deviation of the pixels.
pub fn contrast(img: &GrayImage) -> f64 {
    variance(img.pixels()).sqrt()
}

/// Brightness: the mean pixel value.
pub fn brightness(img: &GrayImage) -> f64 {
    img.pixels().iter().sum::<f64>() / img.pixels().len() as f64
}

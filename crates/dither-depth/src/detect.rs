//! Sub-pixel feature detection: local maxima above a threshold, located by their
//! background-subtracted intensity centroid.
//!
//! ```math
//! \hat c_x = \frac{\sum_{ij} (s_{ij} - b)_+\, i}{\sum_{ij} (s_{ij} - b)_+}
//! ```
//! over a `(2r + 1)²` window. For spots much smaller than a pixel the centroid is pulled toward
//! the pixel centre ("pixel locking"), a quantisation-like error that dithering averages out.

use imss_core::{PixelPoint, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use imss_core::GrayImage;

/// A detected feature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Sub-pixel position (OpenCV convention: pixel centres at integers).
    pub position: PixelPoint,
    /// Background-subtracted flux in the window (e⁻).
    pub flux: f64,
}

/// Detects every local maximum above `background + threshold` and returns its centroid over a
/// window of half-width `radius` pixels.
///
/// # Errors
/// A fully saturated image ([`Error::Saturated`]);
/// non-finite or negative settings.
pub fn detect(
    image: &GrayImage,
    background: f64,
    threshold: f64,
    radius: usize,
    saturation: f64,
) -> Result<Vec<Detection>> {
    let (w, h) = image.size();
    check::finite("background", background)?;
    check::positive("threshold", threshold)?;
    if image.pixels().iter().all(|&v| v >= saturation) {
        return Err(Error::Saturated);
    }
    let r = radius.max(1);
    let level = background + threshold;
    let mut out = Vec::new();
    for j in 1..h.saturating_sub(1) {
        for i in 1..w.saturating_sub(1) {
            let v = image.at(i, j);
            if v <= level {
                continue;
            }
            // A strict maximum over its 8 neighbours (ties broken towards the first).
            let mut is_max = true;
            'n: for dj in [-1i64, 0, 1] {
                for di in [-1i64, 0, 1] {
                    if di == 0 && dj == 0 {
                        continue;
                    }
                    let u = image.at((i as i64 + di) as usize, (j as i64 + dj) as usize);
                    if u > v || (u == v && (dj < 0 || (dj == 0 && di < 0))) {
                        is_max = false;
                        break 'n;
                    }
                }
            }
            if !is_max {
                continue;
            }
            let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
            for jj in j.saturating_sub(r)..=(j + r).min(h - 1) {
                for ii in i.saturating_sub(r)..=(i + r).min(w - 1) {
                    let q = (image.at(ii, jj) - background).max(0.0);
                    sx += q * ii as f64;
                    sy += q * jj as f64;
                    s += q;
                }
            }
            if s > 0.0 {
                out.push(Detection { position: PixelPoint { col: sx / s, row: sy / s }, flux: s });
            }
        }
    }
    Ok(out)
}

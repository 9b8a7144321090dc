//! Rendering synthetic frames: bright markers with area-integrating pixels, photon (shot)
//! noise and read noise.
//!
//! A marker of radius `σ_w` (the standard deviation of its light profile) at camera depth `z`
//! images as a Gaussian spot of `$\sigma = f \sigma_w / (z p)$` pixels around its projection
//! `$(c_x, c_y)$`. A pixel integrates it over its area exactly,
//! ```math
//! \bar s_{ij} = \Phi_{\text{total}}\,\big[\Phi(\tfrac{i + 1/2 - c_x}{\sigma}) - \Phi(\tfrac{i - 1/2 - c_x}{\sigma})\big]
//! \big[\Phi(\tfrac{j + 1/2 - c_y}{\sigma}) - \Phi(\tfrac{j - 1/2 - c_y}{\sigma})\big],
//! ```
//! then records a Poisson number of photo-electrons of mean `$\bar s_{ij} + b$` (background `b`),
//! Gaussian read noise, and clips at the full well.

use imss_core::nalgebra::Point3;
use imss_core::{Camera, GrayImage, Intrinsics, Pose, Rig, check};
use rand::Rng;
use rand_distr::{Distribution, Normal, Poisson};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// A bright marker in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Position in the rig frame (m).
    pub position: Point3<f64>,
    /// Standard deviation of its light profile (m).
    pub radius: f64,
    /// Photo-electrons it delivers to a sensor in one frame.
    pub flux: f64,
}

/// Sensor noise in electrons.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Read noise (e⁻ rms).
    pub read: f64,
    /// Background per pixel (e⁻).
    pub background: f64,
    /// Full-well capacity (e⁻).
    pub full_well: f64,
    /// Whether to draw shot noise (Poisson) at all.
    pub shot: bool,
}

impl SensorNoise {
    /// No noise at all (the point-level limit).
    pub fn none() -> Self {
        Self { read: 0.0, background: 0.0, full_well: f64::INFINITY, shot: false }
    }
    /// A typical machine-vision sensor: 5 e⁻ read noise, 20 e⁻ background, 20 000 e⁻ full well.
    pub fn typical() -> Self {
        Self { read: 5.0, background: 20.0, full_well: 20_000.0, shot: true }
    }
}

fn phi(x: f64) -> f64 {
    0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2))
}

/// Renders `markers` as seen by a camera (`rig_to_cam`, `cam`).
///
/// # Errors
/// Non-finite marker values, negative flux or radius, negative noise figures.
pub fn render<R: Rng + ?Sized>(
    cam: &Intrinsics,
    rig_to_cam: &Pose<Rig, Camera>,
    markers: &[Marker],
    noise: &SensorNoise,
    rng: &mut R,
) -> Result<GrayImage> {
    check::non_negative("noise.read", noise.read)?;
    check::non_negative("noise.background", noise.background)?;
    if !(noise.full_well > 0.0) {
        return Err(imss_core::Error::NonPositive { field: "noise.full_well", value: noise.full_well }.into());
    }
    let (w, h) = (cam.resolution().0 as usize, cam.resolution().1 as usize);
    let mut mean = vec![noise.background; w * h];
    for m in markers {
        check::all_finite("marker.position", m.position.coords.iter())?;
        check::positive("marker.radius", m.radius)?;
        check::non_negative("marker.flux", m.flux)?;
        let pc = rig_to_cam.transform(&m.position);
        if pc.z <= 0.0 {
            continue;
        }
        let f = cam.focal_length();
        let c = cam.to_pixel(imss_core::ImagePoint::new(f * pc.x / pc.z, f * pc.y / pc.z));
        let s = (f * m.radius / (pc.z * cam.pixel_pitch())).max(1e-3);
        let reach = (4.0 * s + 1.0).ceil() as i64;
        let (ci, cj) = (c.col.round() as i64, c.row.round() as i64);
        let cols: Vec<(usize, f64)> = (ci - reach..=ci + reach)
            .filter(|&i| i >= 0 && (i as usize) < w)
            .map(|i| (i as usize, phi((i as f64 + 0.5 - c.col) / s) - phi((i as f64 - 0.5 - c.col) / s)))
            .collect();
        for j in (cj - reach..=cj + reach).filter(|&j| j >= 0 && (j as usize) < h) {
            let wy = phi((j as f64 + 0.5 - c.row) / s) - phi((j as f64 - 0.5 - c.row) / s);
            for &(i, wx) in &cols {
                mean[j as usize * w + i] += m.flux * wx * wy;
            }
        }
    }
    let read = Normal::new(0.0, noise.read.max(0.0))
        .map_err(|_| imss_core::Error::NonFinite { field: "noise.read", value: noise.read })?;
    let pixels = mean
        .into_iter()
        .map(|mu| {
            let photons = if noise.shot && mu > 0.0 {
                if mu > 1e3 {
                    mu + mu.sqrt() * rng.sample::<f64, _>(rand_distr::StandardNormal)
                } else {
                    Poisson::new(mu).map_or(mu, |p| p.sample(rng))
                }
            } else {
                mu
            };
            let v = photons + if noise.read > 0.0 { read.sample(rng) } else { 0.0 };
            v.clamp(0.0, noise.full_well)
        })
        .collect();
    Ok(GrayImage::new(w, h, pixels)?)
}

//! Procedural test images, so that data sets need no download: gradients, edges, textures
//! (sinusoid sums and fractal value noise) and rendered scenes (a shaded room corner with
//! furniture and a lit sphere). Every image is deterministic in its seed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::gray::GrayImage;

/// A kind of procedural image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pattern {
    /// A linear ramp with a radial vignette.
    Gradient,
    /// A rotated checkerboard with sharp edges.
    Edges,
    /// A sum of oriented sinusoids.
    Sinusoids,
    /// Fractal value noise (five octaves).
    ValueNoise,
    /// A rendered room: walls, a table, a bed and a lit sphere.
    Scene,
}

impl Pattern {
    /// Every pattern.
    pub const ALL: [Pattern; 5] = [Self::Gradient, Self::Edges, Self::Sinusoids, Self::ValueNoise, Self::Scene];

    /// A short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Gradient => "gradient",
            Self::Edges => "edges",
            Self::Sinusoids => "sinusoids",
            Self::ValueNoise => "value-noise",
            Self::Scene => "scene",
        }
    }
}

/// A `size × size` image of `pattern`, varied by `seed`.
///
/// # Errors
/// A zero size.
pub fn render(pattern: Pattern, size: usize, seed: u64) -> Result<GrayImage> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let s = size.max(1) as f64;
    let img = match pattern {
        Pattern::Gradient => {
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let (c, d) = (a.cos(), a.sin());
            GrayImage::from_fn(size, size, |x, y| {
                let (u, v) = (x as f64 / s - 0.5, y as f64 / s - 0.5);
                let ramp = 0.5 + 0.7 * (u * c + v * d);
                let vignette = 1.0 - 0.6 * (u * u + v * v);
                40.0 + 180.0 * (ramp * vignette).clamp(0.0, 1.0)
            })
        }
        Pattern::Edges => {
            let a: f64 = rng.random_range(0.0..1.0);
            let cells: f64 = rng.random_range(4.0..9.0);
            let (c, d) = (a.cos(), a.sin());
            GrayImage::from_fn(size, size, |x, y| {
                let (u, v) = (x as f64 / s * cells, y as f64 / s * cells);
                let (p, q) = (u * c - v * d, u * d + v * c);
                if (p.floor() + q.floor()).rem_euclid(2.0) < 1.0 { 60.0 } else { 200.0 }
            })
        }
        Pattern::Sinusoids => {
            let waves: Vec<(f64, f64, f64, f64)> = (0..4)
                .map(|_| {
                    (
                        rng.random_range(0.0..std::f64::consts::PI),
                        rng.random_range(2.0..16.0),
                        rng.random_range(0.0..std::f64::consts::TAU),
                        rng.random_range(10.0..30.0),
                    )
                })
                .collect();
            GrayImage::from_fn(size, size, |x, y| {
                let (u, v) = (x as f64 / s, y as f64 / s);
                128.0
                    + waves
                        .iter()
                        .map(|&(o, f, ph, amp)| {
                            amp * (std::f64::consts::TAU * f * (u * o.cos() + v * o.sin()) + ph).sin()
                        })
                        .sum::<f64>()
            })
        }
        Pattern::ValueNoise => {
            let grids: Vec<(usize, Vec<f64>)> = (0..5)
                .map(|o| {
                    let n = (4usize << o) + 2;
                    (n, (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect())
                })
                .collect();
            GrayImage::from_fn(size, size, |x, y| {
                let mut v = 0.0;
                for (o, (n, g)) in grids.iter().enumerate() {
                    let cells = (*n - 2) as f64;
                    let (u, w) = (x as f64 / s * cells, y as f64 / s * cells);
                    let (i, j) = (u.floor() as usize, w.floor() as usize);
                    let (fu, fw) = (u - u.floor(), w - w.floor());
                    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
                    let (a, b) = (smooth(fu), smooth(fw));
                    let at = |i: usize, j: usize| g[j.min(n - 1) * n + i.min(n - 1)];
                    let top = at(i, j) * (1.0 - a) + at(i + 1, j) * a;
                    let bottom = at(i, j + 1) * (1.0 - a) + at(i + 1, j + 1) * a;
                    v += (top * (1.0 - b) + bottom * b) * 0.5f64.powi(o as i32);
                }
                128.0 + 70.0 * v
            })
        }
        Pattern::Scene => {
            let light: (f64, f64) = (rng.random_range(-0.7..0.7), rng.random_range(-0.9..-0.3));
            let (cx, cy, r) = (rng.random_range(0.55..0.75), rng.random_range(0.3..0.45), rng.random_range(0.1..0.16));
            let table = (rng.random_range(0.1..0.3), rng.random_range(0.55..0.65));
            GrayImage::from_fn(size, size, |x, y| {
                let (u, v) = (x as f64 / s, y as f64 / s);
                // Back wall above the floor line, floor below, shaded with distance.
                let mut p = if v < 0.55 { 170.0 - 40.0 * v } else { 90.0 + 60.0 * (v - 0.55) };
                // A table: top and two legs.
                let (tx, ty) = table;
                if (tx..tx + 0.3).contains(&u) && (ty..ty + 0.04).contains(&v) {
                    p = 70.0;
                }
                if ((tx + 0.02..tx + 0.05).contains(&u) || (tx + 0.25..tx + 0.28).contains(&u))
                    && (ty..ty + 0.2).contains(&v)
                {
                    p = 55.0;
                }
                // A bed along the bottom right.
                if u > 0.55 && (0.7..0.85).contains(&v) {
                    p = 215.0 - 30.0 * (v - 0.7) / 0.15;
                }
                // A Lambert-shaded sphere.
                let (dx, dy) = ((u - cx) / r, (v - cy) / r);
                let d2 = dx * dx + dy * dy;
                if d2 < 1.0 {
                    let nz = (1.0 - d2).sqrt();
                    let (lx, ly) = light;
                    let lz: f64 = (1.0 - lx * lx - ly * ly).max(0.1f64).sqrt();
                    p = 30.0 + 200.0 * (dx * lx + dy * ly + nz * lz).max(0.0);
                }
                p
            })
        }
    }?;
    Ok(img.quantised())
}

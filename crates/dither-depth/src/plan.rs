//! Dither signals: how many sub-pixel stages each camera takes, and how they are applied.
//!
//! With `N` stages a camera's quantisation grid is offset by `$\delta_k = k p / N$`,
//! `k = 0..N-1`, either by moving its sensor (a sensor shift, independent of depth) or by
//! translating the camera parallel to its image plane by `$\Delta_k = k p Z_0 / (N f)$`, which
//! moves the projection of a point at the rough depth `$Z_0$` by the same `$k p / N$`
//! (Paper II). The two-stage plan for both cameras gives the thesis's four image pairs.

use imss_core::check;
use serde::{Deserialize, Serialize};
use stereo_geom::{Configuration, StereoPair};

use crate::error::{Error, Result};

/// How the dither is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Actuation {
    /// Move each sensor by `$\delta_k$` in its image plane (Paper III's micro-movement).
    SensorShift,
    /// Translate each camera along the baseline by `$\Delta_k = \delta_k Z_0 / f$` (Paper II).
    CameraTranslation,
}

/// Grid offsets per camera, as fractions of a pixel; every combination of a left and a right
/// offset is one image pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DitherPlan {
    left: Vec<f64>,
    right: Vec<f64>,
}

impl DitherPlan {
    /// Uniform stages: offsets `k / N` for `k = 0..N-1`, per camera.
    ///
    /// # Errors
    /// [`Error::ZeroStages`].
    pub fn new(left: usize, right: usize) -> Result<Self> {
        if left == 0 || right == 0 {
            return Err(Error::ZeroStages);
        }
        let uniform = |n: usize| (0..n).map(|k| k as f64 / n as f64).collect();
        Ok(Self { left: uniform(left), right: uniform(right) })
    }
    /// Any offsets, in pixels.
    ///
    /// # Errors
    /// [`Error::ZeroStages`] for an empty list; [`Error::NotSubPixel`] for an offset outside
    /// `[0, 1)` pixel (the shift is reported in pixels, the pitch as 1).
    pub fn with_offsets(left: &[f64], right: &[f64]) -> Result<Self> {
        if left.is_empty() || right.is_empty() {
            return Err(Error::ZeroStages);
        }
        for &o in left.iter().chain(right) {
            check::finite("offset", o)?;
            if !(0.0..1.0).contains(&o) {
                return Err(Error::NotSubPixel { shift: o, pitch: 1.0 });
            }
        }
        Ok(Self { left: left.to_vec(), right: right.to_vec() })
    }
    /// The thesis's scheme: offsets 0 and ½ pixel per camera, four image pairs.
    pub fn four_pairs() -> Self {
        Self { left: vec![0.0, 0.5], right: vec![0.0, 0.5] }
    }
    /// Dithering the left camera only: two image pairs.
    pub fn one_camera() -> Self {
        Self { left: vec![0.0, 0.5], right: vec![0.0] }
    }
    /// `N` uniform stages per camera, `N²` image pairs.
    ///
    /// # Errors
    /// [`Error::ZeroStages`] for `N = 0`.
    pub fn stages(n: usize) -> Result<Self> {
        Self::new(n, n)
    }
    /// Left offsets (pixels).
    pub fn left(&self) -> &[f64] {
        &self.left
    }
    /// Right offsets (pixels).
    pub fn right(&self) -> &[f64] {
        &self.right
    }
    /// The `(left, right)` offsets of every image pair.
    pub fn pairs(&self) -> Vec<(f64, f64)> {
        self.left.iter().flat_map(|&a| self.right.iter().map(move |&b| (a, b))).collect()
    }
    /// Number of image pairs.
    pub fn len(&self) -> usize {
        self.left.len() * self.right.len()
    }
    /// Always false: a plan has at least one pair.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// The effective quantisation step per camera after fusion, as a fraction of a pixel: the
    /// largest gap between consecutive offsets on the unit circle (`1/N` for `N` uniform stages).
    pub fn effective_step(offsets: &[f64]) -> f64 {
        let mut o: Vec<f64> = offsets.to_vec();
        o.sort_by(f64::total_cmp);
        let mut gap: f64 = 1.0 - o[o.len() - 1] + o[0];
        for w in o.windows(2) {
            gap = gap.max(w[1] - w[0]);
        }
        gap
    }
}

/// One image pair of a dithered capture: the pair geometry in force and the offsets applied.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Capture {
    /// The grid offsets `$(\delta_l, \delta_r)$` on the image plane (metres).
    pub offset: (f64, f64),
    /// The pair as it stands for this capture (shifted sensors or moved cameras).
    pub pair: StereoPair,
}

/// A dither design for one parallel (or sensor-shifted) stereo pair.
///
/// # Example
/// ```
/// use dither_depth::{Actuation, Dither, DitherPlan};
/// use dither_depth::stereo_geom::{StereoPair, imss_core::Intrinsics};
/// let pair = StereoPair::parallel(Intrinsics::new(8e-3, 6e-6, 640, 480)?, 0.1)?;
/// let dither = Dither::new(pair, DitherPlan::four_pairs(), Actuation::CameraTranslation)?;
/// let captures = dither.captures(2.0)?;
/// assert_eq!(captures.len(), 4);
/// // Δ = p Z0 / (2 f) = 0.75 mm moves the projection of a point at 2 m by half a pixel.
/// assert!((dither.translation(0.5, 2.0) - 0.75e-3).abs() < 1e-12);
/// # Ok::<(), dither_depth::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Dither {
    pair: StereoPair,
    plan: DitherPlan,
    actuation: Actuation,
    /// Effective quantisation steps after fusion (pixels), left and right.
    steps: (f64, f64),
}

impl Dither {
    /// A design for `pair`.
    ///
    /// # Errors
    /// [`Error::Stereo`] (unsupported) for a pair that is not parallel (a convergent pair would
    /// first be rectified).
    pub fn new(pair: StereoPair, plan: DitherPlan, actuation: Actuation) -> Result<Self> {
        if pair.configuration() != Configuration::Parallel {
            return Err(stereo_geom::Error::Unsupported {
                operation: "dithering",
                configuration: pair.configuration().name(),
                hint: "use a parallel or sensor-shifted pair",
            }
            .into());
        }
        let steps = (DitherPlan::effective_step(plan.left()), DitherPlan::effective_step(plan.right()));
        Ok(Self { pair, plan, actuation, steps })
    }

    /// The undithered pair.
    pub fn pair(&self) -> &StereoPair {
        &self.pair
    }
    /// The plan.
    pub fn plan(&self) -> &DitherPlan {
        &self.plan
    }
    /// The actuation.
    pub fn actuation(&self) -> Actuation {
        self.actuation
    }
    /// The effective quantisation steps after fusion, in pixels: `(left, right)`.
    pub fn effective_steps(&self) -> (f64, f64) {
        self.steps
    }

    /// The camera translation that offsets the projection of a point at `Z0` by `offset`
    /// pixels: `$\Delta = \text{offset}\cdot p Z_0 / f$` (half a pixel: `$p Z_0 / (2 f)$`).
    pub fn translation(&self, offset: f64, z0: f64) -> f64 {
        offset * self.pair.left().pixel_pitch() * z0 / self.pair.left().focal_length()
    }

    /// Checks that a rough depth is usable: finite, positive and inside the pair's overlap.
    ///
    /// # Errors
    /// [`Error::DepthOutOfRange`].
    pub fn check_depth(&self, z0: f64) -> Result<f64> {
        check::finite("rough_depth", z0)?;
        if z0 <= 0.0 {
            return Err(Error::DepthOutOfRange { depth: z0, reason: "not in front of the cameras" });
        }
        if self.pair.common_fov_width(z0)? <= 0.0 {
            return Err(Error::DepthOutOfRange {
                depth: z0,
                reason: "nearer than the start of the common field of view",
            });
        }
        Ok(z0)
    }

    /// The image pairs of the plan for rough depth `Z0` (only used by camera translation).
    ///
    /// # Errors
    /// As [`Dither::check_depth`].
    pub fn captures(&self, z0: f64) -> Result<Vec<Capture>> {
        let z0 = self.check_depth(z0)?;
        let (l, r) = (self.pair.left(), self.pair.right());
        let (pl, pr) = (l.pixel_pitch(), r.pixel_pitch());
        self.plan
            .pairs()
            .into_iter()
            .map(|(fl, fr)| {
                let (dl, dr) = (fl * pl, fr * pr);
                let pair = match self.actuation {
                    Actuation::SensorShift => {
                        let ls = l.with_sensor_shift(l.sensor_shift().x + dl, l.sensor_shift().y)?;
                        let rs = r.with_sensor_shift(r.sensor_shift().x + dr, r.sensor_shift().y)?;
                        StereoPair::parallel_unequal(ls, rs, self.pair.baseline())?
                    }
                    Actuation::CameraTranslation => {
                        // Moving a camera by −Δ along x moves every projection at Z0 by +δ.
                        let (tl, tr) = (dl * z0 / l.focal_length(), dr * z0 / r.focal_length());
                        let b = self.pair.baseline();
                        let left = imss_core::Pose::from_centre(
                            imss_core::nalgebra::Rotation3::identity(),
                            imss_core::nalgebra::Point3::new(-b / 2.0 - tl, 0.0, 0.0),
                        )?;
                        let right = imss_core::Pose::from_centre(
                            imss_core::nalgebra::Rotation3::identity(),
                            imss_core::nalgebra::Point3::new(b / 2.0 - tr, 0.0, 0.0),
                        )?;
                        StereoPair::general(*l, *r, left, right)?
                    }
                };
                Ok(Capture { offset: (dl, dr), pair })
            })
            .collect()
    }
}

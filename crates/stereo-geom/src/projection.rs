//! Projection of rig-frame points into both cameras, continuous and quantised.

use imss_core::nalgebra::Point3;
use imss_core::{ImagePoint, Intrinsics, PixelIndex, check};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::pair::StereoPair;

/// A point's images in both cameras, in image-plane metres (see [`imss_core::ImagePoint`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StereoPoint {
    /// The left image.
    pub left: ImagePoint,
    /// The right image.
    pub right: ImagePoint,
}

impl StereoPoint {
    /// The disparity `$D = u_l - u_r$` (metres on the image plane).
    pub fn disparity(&self) -> f64 {
        self.left.u - self.right.u
    }
}

/// The pixels that record a point in both cameras.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct StereoPixels {
    /// The left pixel.
    pub left: PixelIndex,
    /// The right pixel.
    pub right: PixelIndex,
}

impl StereoPixels {
    /// The integer disparity label `$k = i_l - i_r$` (columns).
    pub fn disparity_label(&self) -> i64 {
        i64::from(self.left.col) - i64::from(self.right.col)
    }
}

impl StereoPair {
    /// The images of `p` (rig frame) in both cameras, or `None` when `p` is not strictly in
    /// front of both lens centres. Images may fall off the sensors; see
    /// [`StereoPair::quantise`] for what a sensor records.
    ///
    /// # Errors
    /// [`imss_core::Error::NonFinite`] (wrapped) for a NaN or infinite coordinate.
    pub fn project(&self, p: &Point3<f64>) -> Result<Option<StereoPoint>> {
        check::all_finite("point", p.coords.iter())?;
        Ok(self.project_unchecked(p))
    }

    /// [`StereoPair::project`] without the finiteness check, for inner loops over points the
    /// caller has validated.
    #[inline]
    pub fn project_unchecked(&self, p: &Point3<f64>) -> Option<StereoPoint> {
        let pl = self.rig_to_left.transform(p);
        let pr = self.rig_to_right.transform(p);
        (pl.z > 0.0 && pr.z > 0.0)
            .then(|| StereoPoint { left: image_of(&self.left, &pl), right: image_of(&self.right, &pr) })
    }

    /// The pixels that record `p`, or `None` when it is behind a camera or off a sensor.
    ///
    /// # Errors
    /// As [`StereoPair::project`].
    pub fn quantise(&self, p: &Point3<f64>) -> Result<Option<StereoPixels>> {
        Ok(self.project(p)?.and_then(|s| self.quantise_images(&s)))
    }

    /// The pixels that record two images, or `None` when either is off its sensor.
    pub fn quantise_images(&self, s: &StereoPoint) -> Option<StereoPixels> {
        Some(StereoPixels { left: self.left.quantise(s.left)?, right: self.right.quantise(s.right)? })
    }

    /// The reconstruction of a quantised observation: both pixel centres.
    pub fn pixel_centres(&self, px: &StereoPixels) -> StereoPoint {
        StereoPoint { left: self.left.pixel_centre(px.left), right: self.right.pixel_centre(px.right) }
    }

    /// Whether `p` is seen by both cameras (in front and on both sensors).
    ///
    /// # Errors
    /// As [`StereoPair::project`].
    pub fn sees(&self, p: &Point3<f64>) -> Result<bool> {
        Ok(self.project(p)?.is_some_and(|s| self.left.on_sensor(s.left) && self.right.on_sensor(s.right)))
    }

    /// The continuous disparity `$D = u_l - u_r$` of `p`, or `None` behind a camera.
    ///
    /// # Errors
    /// As [`StereoPair::project`].
    pub fn disparity(&self, p: &Point3<f64>) -> Result<Option<f64>> {
        Ok(self.project(p)?.map(|s| s.disparity()))
    }
}

#[inline]
fn image_of(c: &Intrinsics, pc: &Point3<f64>) -> ImagePoint {
    let f = c.focal_length();
    ImagePoint { u: f * pc.x / pc.z, v: f * pc.y / pc.z }
}

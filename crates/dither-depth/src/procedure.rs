//! The four-step dithering procedure of Paper II as one call, and point-level simulation.
//!
//! 1. a rough depth `$Z_0$` from the undithered pair;
//! 2. the dither signal from `$Z_0$` (for camera translation, `$\Delta = p Z_0 / (2f)$`);
//! 3. the observations under each dither offset;
//! 4. the final depth from all of them.

use imss_core::nalgebra::Point3;
use serde::{Deserialize, Serialize};
use stereo_geom::StereoPoint;

use crate::combine::DitheredDepth;
use crate::error::{Error, Result};
use crate::plan::{Capture, Dither};

/// What the four steps produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FourStep {
    /// Step 1: the rough depth from the undithered pair.
    pub rough_depth: f64,
    /// Step 2: the captures (offsets and geometry).
    pub captures: Vec<Capture>,
    /// Step 3: one observation per capture.
    pub observations: Vec<StereoPoint>,
    /// Step 4: the final estimate.
    pub estimate: DitheredDepth,
}

impl Dither {
    /// Runs the four steps with `observe`, which returns the observation of the feature in a
    /// given capture (`None` when it is not seen). The first call observes the undithered pair.
    ///
    /// # Errors
    /// [`Error::DepthOutOfRange`] when the feature is not seen or the rough depth is unusable;
    /// the errors of [`Dither::combine`] and of `observe`.
    pub fn four_step<F>(&self, mut observe: F) -> Result<FourStep>
    where
        F: FnMut(&Capture) -> Result<Option<StereoPoint>>,
    {
        let base = Capture { offset: (0.0, 0.0), pair: *self.pair() };
        let first = observe(&base)?.ok_or(Error::DepthOutOfRange {
            depth: f64::NAN,
            reason: "the feature is not seen by the undithered pair",
        })?;
        let rough = self
            .pair()
            .triangulate(&first)?
            .ok_or(Error::DepthOutOfRange { depth: f64::NAN, reason: "no rough depth" })?;
        let captures = self.captures(rough.z)?;
        let observations = captures
            .iter()
            .map(|c| {
                observe(c)?.ok_or(Error::DepthOutOfRange {
                    depth: rough.z,
                    reason: "the feature left the view under the dither",
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let estimate = self.combine(&captures, &observations)?;
        Ok(FourStep { rough_depth: rough.z, captures, observations, estimate })
    }

    /// The point-level simulation: exact projection and pixel quantisation of `p` in each
    /// capture, then the four steps.
    ///
    /// # Errors
    /// As [`Dither::four_step`].
    pub fn estimate_point(&self, p: &Point3<f64>) -> Result<FourStep> {
        self.four_step(|c| Ok(c.pair.quantise(p)?.map(|px| c.pair.pixel_centres(&px))))
    }
}

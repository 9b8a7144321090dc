//! Observing markers in one capture: both views rendered with sensor noise ([`render`]),
//! every blob detected ([`detect`]), and each marker matched to the detection nearest its
//! predicted pixel: the measured stereo points that [`crate::Dither::combine`] takes.
//!
//! The detection threshold is `$6 \max(\sigma_r, 1) + 3 \sqrt{b}$` above the background `b`
//! (read noise `$\sigma_r$` in electrons; shot noise of the background), the centroid window
//! has radius 2 px, and a detection matches a marker when it lies within
//! [`MATCH_RADIUS_PX`] of the pinhole projection of the marker's centre.

use imss_core::ImagePoint;
use rand::Rng;
use stereo_geom::StereoPoint;

use crate::detect::detect;
use crate::error::Result;
use crate::plan::Capture;
use crate::render::{Marker, SensorNoise, render};

/// The largest distance (px) between a detection and a marker's predicted pixel that matches
/// them.
pub const MATCH_RADIUS_PX: f64 = 1.5;

/// The measured image points of every marker in the capture `c` (`None` where a view did not
/// detect it within [`MATCH_RADIUS_PX`]), rendered with `noise` from `rng`; left view first.
///
/// # Errors
/// Invalid noise settings (negative read noise or background, non-positive full well).
///
/// # Example
/// ```
/// use dither_depth::{Actuation, Dither, DitherPlan, Marker, SensorNoise, observe_markers};
/// use dither_depth::stereo_geom::{StereoPair, imss_core::{Intrinsics, nalgebra::Point3}};
/// use rand::SeedableRng;
/// let pair = StereoPair::parallel(Intrinsics::new(8e-3, 6e-6, 640, 480)?, 0.1)?;
/// let dither = Dither::new(pair, DitherPlan::four_pairs(), Actuation::SensorShift)?;
/// let marker = Marker { position: Point3::new(0.02, 0.01, 2.0), radius: 0.3e-3, flux: 4e4 };
/// let noise = SensorNoise { read: 2.0, background: 10.0, full_well: 2e4, shot: true };
/// let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(1);
/// let captures = dither.captures(2.0)?;
/// let seen = observe_markers(&captures[0], &[marker], &noise, &mut rng)?;
/// assert!(seen[0].is_some());
/// # Ok::<(), dither_depth::Error>(())
/// ```
pub fn observe_markers<R: Rng + ?Sized>(
    c: &Capture,
    markers: &[Marker],
    noise: &SensorNoise,
    rng: &mut R,
) -> Result<Vec<Option<StereoPoint>>> {
    let mut side = |left: bool| -> Result<Vec<Option<ImagePoint>>> {
        let (cam, pose) = if left {
            (c.pair.left(), c.pair.rig_to_left().retag())
        } else {
            (c.pair.right(), c.pair.rig_to_right().retag())
        };
        let img = render(cam, &pose, markers, noise, rng)?;
        let threshold = 6.0 * noise.read.max(1.0) + 3.0 * noise.background.sqrt();
        let dets = detect(&img, noise.background, threshold, 2, noise.full_well)?;
        Ok(markers
            .iter()
            .map(|m| {
                let pc = pose.transform(&m.position);
                let f = cam.focal_length();
                let want = cam.to_pixel(ImagePoint::new(f * pc.x / pc.z, f * pc.y / pc.z));
                dets.iter()
                    .filter(|d| (d.position.col - want.col).hypot(d.position.row - want.row) < MATCH_RADIUS_PX)
                    .min_by(|a, b| (a.position.col - want.col).abs().total_cmp(&(b.position.col - want.col).abs()))
                    .map(|d| cam.to_image(d.position))
            })
            .collect())
    };
    let (l, r) = (side(true)?, side(false)?);
    Ok(l.into_iter().zip(r).map(|(a, b)| Some(StereoPoint { left: a?, right: b? })).collect())
}

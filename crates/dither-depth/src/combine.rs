//! Combining the dithered observations into a depth: the shift-compensated average and the
//! set-membership estimate.
//!
//! Each observation records a pixel; its centre, read in the capture's own geometry, is the
//! image-plane coordinate with the dither offset already undone. For `N` uniform offsets the
//! average of a camera's `N` centres is a quantiser of step `p/N` (deterministic dither), so
//! ```math
//! \sigma_u = \frac{p}{N\sqrt{12}},\qquad \sigma_Z \approx \frac{Z^2}{f b}\sqrt{\sigma_{u,l}^2 + \sigma_{u,r}^2}
//! = \frac{Z^2 p}{f b N \sqrt 6}.
//! ```
//! The set-membership estimate intersects the pixel intervals `$[c - p/2,\ c + p/2)$` of each
//! camera (an interval of width `p/N`) and maps the disparity interval to a depth interval, the
//! tightest one consistent with all observations.

use imss_core::nalgebra::{Matrix3, Point3, Vector3};
use imss_core::{ImagePoint, check};
use serde::{Deserialize, Serialize};
use stereo_geom::StereoPoint;

use crate::error::{Error, Result};
use crate::plan::{Actuation, Capture, Dither};

/// A dithered depth estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DitheredDepth {
    /// The shift-compensated average: the point triangulated from every observation.
    pub point: Point3<f64>,
    /// Its predicted standard depth uncertainty from the effective quantisation step.
    pub sigma_z: f64,
    /// The set-membership depth interval `[Z_min, Z_max]` (`None` when the observations are
    /// inconsistent, as image noise can make them).
    pub interval: Option<[f64; 2]>,
}

impl DitheredDepth {
    /// The depth `Z` of the average estimate.
    pub fn depth(&self) -> f64 {
        self.point.z
    }
    /// The centre of the set-membership interval, if any.
    pub fn set_depth(&self) -> Option<f64> {
        self.interval.map(|[a, b]| 0.5 * (a + b))
    }
}

impl Dither {
    /// Combines one observation per capture (image-plane coordinates of the recorded pixel
    /// centres, or of detected features, in each capture's geometry).
    ///
    /// # Errors
    /// [`Error::ObservationCount`] when the counts differ; non-finite observations; no point in
    /// front of the cameras.
    pub fn combine(&self, captures: &[Capture], obs: &[StereoPoint]) -> Result<DitheredDepth> {
        if captures.len() != obs.len() || obs.is_empty() {
            return Err(Error::ObservationCount { expected: captures.len(), found: obs.len() });
        }
        for o in obs {
            check::all_finite("observation", [o.left.u, o.left.v, o.right.u, o.right.v].iter())?;
        }
        let pair = self.pair();
        let (fl, fr, b) = (pair.left().focal_length(), pair.right().focal_length(), pair.baseline());
        let point = match self.actuation() {
            Actuation::SensorShift => {
                let inv_n = 1.0 / obs.len() as f64;
                let sum = obs
                    .iter()
                    .fold([0.0; 4], |s, o| [s[0] + o.left.u, s[1] + o.left.v, s[2] + o.right.u, s[3] + o.right.v]);
                let avg = StereoPoint {
                    left: ImagePoint::new(sum[0] * inv_n, sum[1] * inv_n),
                    right: ImagePoint::new(sum[2] * inv_n, sum[3] * inv_n),
                };
                stereo_geom::triangulate_parallel(fl, fr, b, &avg)
            }
            Actuation::CameraTranslation => multi_view(captures, obs),
        }
        .ok_or(Error::DepthOutOfRange {
            depth: f64::NAN,
            reason: "the observations give no point in front of the cameras",
        })?;
        // Predicted uncertainty from the effective quantisation step per camera.
        let (pl, pr) = (pair.left().pixel_pitch(), pair.right().pixel_pitch());
        let (sl, sr) = (self.effective_steps().0 * pl, self.effective_steps().1 * pr);
        // σ_Z from ∂Z/∂a = −Z²/b, ∂Z/∂c = Z²/b with a = u_l/f_l, c = u_r/f_r (parallel pair).
        let sigma_z = point.z * point.z / b * ((sl / fl).powi(2) + (sr / fr).powi(2)).sqrt() * (1.0 / 12f64.sqrt());
        let interval = self.set_membership(captures, obs, point.z);
        Ok(DitheredDepth { point, sigma_z, interval })
    }

    /// The set-membership depth interval: intersect each camera's pixel intervals (brought to
    /// the reference geometry), then map the disparity interval through `$Z = b/(a - c)$`.
    fn set_membership(&self, captures: &[Capture], obs: &[StereoPoint], z: f64) -> Option<[f64; 2]> {
        let pair = self.pair();
        let (fl, fr, b) = (pair.left().focal_length(), pair.right().focal_length(), pair.baseline());
        let (pl, pr) = (pair.left().pixel_pitch(), pair.right().pixel_pitch());
        let (mut l, mut r) = ([f64::NEG_INFINITY, f64::INFINITY], [f64::NEG_INFINITY, f64::INFINITY]);
        for (c, o) in captures.iter().zip(obs) {
            // A camera moved by −Δ sees the point shifted by f Δ / Z: undo it at the estimate.
            let (cl, cr) = match self.actuation() {
                Actuation::SensorShift => (0.0, 0.0),
                Actuation::CameraTranslation => (
                    fl * (pair.left_centre().x - c.pair.left_centre().x) / z,
                    fr * (pair.right_centre().x - c.pair.right_centre().x) / z,
                ),
            };
            let (ul, ur) = (o.left.u - cl, o.right.u - cr);
            l = [l[0].max(ul - pl / 2.0), l[1].min(ul + pl / 2.0)];
            r = [r[0].max(ur - pr / 2.0), r[1].min(ur + pr / 2.0)];
        }
        if l[0] > l[1] || r[0] > r[1] {
            return None;
        }
        // Normalised disparity a − c with a = u_l / f_l, c = u_r / f_r.
        let (d_lo, d_hi) = (l[0] / fl - r[1] / fr, l[1] / fl - r[0] / fr);
        (d_lo > 0.0).then(|| [b / d_hi, b / d_lo])
    }
}

/// Linear triangulation from every camera of every capture (`2 n` views).
fn multi_view(captures: &[Capture], obs: &[StereoPoint]) -> Option<Point3<f64>> {
    let (mut n, mut r) = (Matrix3::zeros(), Vector3::zeros());
    for (c, o) in captures.iter().zip(obs) {
        for (pose, cam, q) in [
            (c.pair.rig_to_left().isometry(), c.pair.left(), o.left),
            (c.pair.rig_to_right().isometry(), c.pair.right(), o.right),
        ] {
            let rot = pose.rotation.to_rotation_matrix().into_inner();
            let t = pose.translation.vector;
            let (x, y) = (q.u / cam.focal_length(), q.v / cam.focal_length());
            for (coef, row) in [(x, 0usize), (y, 1usize)] {
                // (coef · r3 − r_row) · X + (coef · t3 − t_row) = 0.
                let a = rot.row(2).transpose() * coef - rot.row(row).transpose();
                let rhs = -(coef * t[2] - t[row]);
                n += a * a.transpose();
                r += a * rhs;
            }
        }
    }
    n.try_inverse().map(|inv| Point3::from(inv * r)).filter(|p| p.z > 0.0)
}

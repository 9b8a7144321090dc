//! Rectification of a calibrated pair and its effect on depth uncertainty (Paper XIV).
//!
//! Both cameras are rotated about their lens centres onto a common rotation `$R_{rect}$` whose
//! first axis is the baseline (Fusiello, Trucco & Verri 2000):
//! ```math
//! e_1 = \frac{C_r - C_l}{\lVert C_r - C_l \rVert},\quad
//! e_2 = \frac{k \times e_1}{\lVert k \times e_1 \rVert},\quad e_3 = e_1 \times e_2,
//! ```
//! with `k` the mean optical axis. Pixels map by the homographies
//! `$H = K_{rect} R_{rect} R^\top K^{-1}$`, the new projection matrices are
//! `$P = K_{rect} [R_{rect} \mid -R_{rect} C]$`, and `Q` reprojects `$(x_l, y, d, 1)$` to the
//! rectified rig frame. After rectification the iso-disparity surfaces are planes, but a
//! feature quantised on the *original* sensor carries the original pixel's footprint; the two
//! grids give different depth uncertainties, which [`Rectification::depth_std_comparison`]
//! reports side by side.

use imss_core::nalgebra::{Matrix3, Matrix3x4, Matrix4, Point3, Rotation3, Vector3};
use imss_core::{ImagePoint, Intrinsics, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pair::StereoPair;

/// A rectified version of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rectification {
    rect_from_rig: Rotation3<f64>,
    origin: Point3<f64>,
    original: StereoPair,
    rectified: StereoPair,
}

/// Depth uncertainty at one point evaluated on both pixel grids.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridComparison {
    /// `$\sigma_Z$` with quantisation on the original sensors.
    pub original: f64,
    /// `$\sigma_Z$` with quantisation on the rectified images (pixel pitch `p`).
    pub rectified: f64,
}

impl StereoPair {
    /// Rectifies the pair. The rectified cameras keep the mean focal length and the left
    /// pixel pitch; their sensors are sized to hold the whole warped original images.
    ///
    /// # Errors
    /// [`Error::Unsupported`] when the mean optical axis is parallel to the baseline.
    pub fn rectify(&self) -> Result<Rectification> {
        let (cl, cr) = (self.left_centre(), self.right_centre());
        let e1 = (cr - cl).normalize();
        let k = (self.left_axis() + self.right_axis()).normalize();
        let e2 = k.cross(&e1);
        if !(e2.norm() > 1e-9) {
            return Err(Error::Unsupported {
                operation: "rectification",
                configuration: self.config.name(),
                hint: "the optical axes must not lie along the baseline",
            });
        }
        let e2 = e2.normalize();
        let e3 = e1.cross(&e2);
        let rect_from_rig =
            Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]));
        let f = 0.5 * (self.left.focal_length() + self.right.focal_length());
        let p = self.left.pixel_pitch();
        // Warp each sensor's corners onto the rectified image plane (metres), then size the
        // rectified sensors to hold them; both share the rows.
        let warp_bounds = |cam: &Intrinsics, rot: Rotation3<f64>| -> [f64; 4] {
            let (u0, u1) = cam.u_range();
            let (v0, v1) = cam.v_range();
            let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
            for (u, v) in [(u0, v0), (u1, v0), (u0, v1), (u1, v1)] {
                let dir = rect_from_rig * (rot.inverse() * Vector3::new(u, v, cam.focal_length()));
                let (ur, vr) = (f * dir.x / dir.z, f * dir.y / dir.z);
                b = [b[0].min(ur), b[1].max(ur), b[2].min(vr), b[3].max(vr)];
            }
            b
        };
        let bl = warp_bounds(&self.left, self.rig_to_left.rotation());
        let br = warp_bounds(&self.right, self.rig_to_right.rotation());
        let (v0, v1) = (bl[2].min(br[2]), bl[3].max(br[3]));
        let make = |b: [f64; 4]| -> Result<Intrinsics> {
            let nx = ((b[1] - b[0]) / p).ceil().max(1.0) as u32;
            let ny = ((v1 - v0) / p).ceil().max(1.0) as u32;
            Ok(Intrinsics::new(f, p, nx, ny)?.with_sensor_shift(0.5 * (b[0] + b[1]), 0.5 * (v0 + v1))?)
        };
        let rectified = StereoPair::parallel_unequal(make(bl)?, make(br)?, self.baseline)?;
        let origin = Point3::from((cl.coords + cr.coords) * 0.5);
        Ok(Rectification { rect_from_rig, origin, original: *self, rectified })
    }
}

impl Rectification {
    /// The rotation from the original rig frame to the rectified one.
    pub fn rotation(&self) -> &Rotation3<f64> {
        &self.rect_from_rig
    }

    /// The rectifying rotations of the left and right cameras, `$R_{rect} R^\top$`: each maps
    /// a direction in the original camera frame to the rectified camera frame.
    pub fn camera_rotations(&self) -> (Rotation3<f64>, Rotation3<f64>) {
        (
            self.rect_from_rig * self.original.rig_to_left.rotation().inverse(),
            self.rect_from_rig * self.original.rig_to_right.rotation().inverse(),
        )
    }

    /// The rectified pair: parallel, in the rectified frame with origin at the baseline
    /// midpoint.
    pub fn rectified_pair(&self) -> &StereoPair {
        &self.rectified
    }

    /// A point of the original rig frame in the rectified frame.
    pub fn to_rectified_frame(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rect_from_rig * (p - self.origin))
    }

    /// A point of the rectified frame in the original rig frame.
    pub fn from_rectified_frame(&self, p: &Point3<f64>) -> Point3<f64> {
        self.origin + self.rect_from_rig.inverse() * p.coords
    }

    /// Maps an original left (`left = true`) or right image-plane point to the rectified image
    /// plane (the homography, in metres); `None` if it maps to infinity.
    pub fn rectify_image_point(&self, left: bool, q: ImagePoint) -> Option<ImagePoint> {
        let (cam, rot) = if left {
            (self.original.left, self.original.rig_to_left.rotation())
        } else {
            (self.original.right, self.original.rig_to_right.rotation())
        };
        let dir = self.rect_from_rig * (rot.inverse() * Vector3::new(q.u, q.v, cam.focal_length()));
        let f = self.rectified.left.focal_length();
        (dir.z > 0.0).then(|| ImagePoint::new(f * dir.x / dir.z, f * dir.y / dir.z))
    }

    /// The pixel homographies `$H = K_{rect} R_{rect} R^\top K^{-1}$` (original pixels to
    /// rectified pixels), left and right.
    pub fn homographies(&self) -> (Matrix3<f64>, Matrix3<f64>) {
        let h = |k: Matrix3<f64>, kr: Matrix3<f64>, rot: Rotation3<f64>| -> Matrix3<f64> {
            let k_inv = k.try_inverse().unwrap_or_else(Matrix3::identity);
            kr * self.rect_from_rig.matrix() * rot.inverse().matrix() * k_inv
        };
        (
            h(self.original.left.k_matrix(), self.rectified.left.k_matrix(), self.original.rig_to_left.rotation()),
            h(self.original.right.k_matrix(), self.rectified.right.k_matrix(), self.original.rig_to_right.rotation()),
        )
    }

    /// The rectified projection matrices `$K_{rect} [R_{rect} \mid -R_{rect} C]$`, mapping
    /// points of the *original* rig frame to rectified pixels.
    pub fn projection_matrices(&self) -> (Matrix3x4<f64>, Matrix3x4<f64>) {
        let (pl, pr) = self.rectified.projection_matrices();
        // Rectified frame = R (P - O): compose with that affine map.
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(self.rect_from_rig.matrix());
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(-(self.rect_from_rig * self.origin.coords)));
        (pl * m, pr * m)
    }

    /// The reprojection matrix `Q`: `$[X, Y, Z, W]^\top = Q\,[x_l, y, d, 1]^\top$` with rectified
    /// pixel coordinates and `$d = x_l - x_r$` gives the point `$(X, Y, Z)/W$` in the rectified
    /// frame (origin at the baseline midpoint).
    pub fn q_matrix(&self) -> Matrix4<f64> {
        let (kl, kr) = (self.rectified.left.k_matrix(), self.rectified.right.k_matrix());
        let (cxl, cxr, cy, fp) = (kl[(0, 2)], kr[(0, 2)], kl[(1, 2)], kl[(0, 0)]);
        let (b, dc) = (self.rectified.baseline, cxl - cxr);
        Matrix4::new(1.0, 0.0, -0.5, -cxl + dc / 2.0, 0.0, 1.0, 0.0, -cy, 0.0, 0.0, 0.0, fp, 0.0, 0.0, 1.0 / b, -dc / b)
    }

    /// `$\sigma_Z$` (the original rig's depth axis) at `p` with quantisation on the original
    /// sensors and on the rectified images; `None` when `p` is behind a camera.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn depth_std_comparison(&self, p: &Point3<f64>) -> Result<Option<GridComparison>> {
        check::all_finite("point", p.coords.iter())?;
        let Some(original) = self.original.depth_std(p)? else {
            return Ok(None);
        };
        let Some(c) = self.rectified.quantisation_covariance(&self.to_rectified_frame(p))? else {
            return Ok(None);
        };
        let r = self.rect_from_rig.matrix();
        let back = r.transpose() * c * r;
        Ok(Some(GridComparison { original, rectified: back[(2, 2)].sqrt() }))
    }
}

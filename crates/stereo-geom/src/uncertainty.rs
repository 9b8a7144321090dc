//! Depth-quantisation uncertainty: intervals between iso-disparity surfaces, quantisation
//! cells, and the covariance of a triangulated point.
//!
//! Each image coordinate of a quantised point has a uniform error on `$(-p/2, p/2]$`, of
//! variance `$p^2/12$`. Propagated through the triangulation Jacobian
//! `$J = \partial X / \partial (u_l, v_l, u_r, v_r)$`:
//! ```math
//! \Sigma_X = J\,\mathrm{diag}\!\left(\tfrac{p_l^2}{12}, \tfrac{p_l^2}{12}, \tfrac{p_r^2}{12}, \tfrac{p_r^2}{12}\right) J^\top,
//! \qquad \sigma_Z \approx \frac{Z^2 p}{f b \sqrt 6}\ \text{(parallel pair)}.
//! ```
//! The depth interval between neighbouring quantised iso-disparity planes of a parallel pair is
//! `$\Delta Z \approx p Z^2 / (f b)$`, the maximum depth error; the quantisation cell (the
//! points recorded by the same pixel pair) spans about twice that in depth (Paper I).

use imss_core::check;
use imss_core::nalgebra::{Matrix3, Matrix3x4, Point3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pair::{Configuration, StereoPair};
use crate::projection::StereoPoint;

/// The stretch of the viewing ray between the two quantised iso-disparity surfaces that
/// bracket a point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthInterval {
    /// Crossing with the nearer surface (larger disparity).
    pub near: Point3<f64>,
    /// Crossing with the farther surface.
    pub far: Point3<f64>,
    /// Index `k` of the farther surface; the nearer one is `k + 1`.
    pub k: i64,
    /// `$\lVert far - near \rVert$`: the local depth quantisation step.
    pub length: f64,
}

/// The set of points that the same pixel pair records, in the epipolar plane of a point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuantisationCell {
    /// The four vertices, where the left pixel's boundary planes meet the right pixel's.
    pub vertices: [Point3<f64>; 4],
    /// Extent along the viewing direction from the rig origin.
    pub depth_extent: f64,
    /// Extent across the viewing direction, within the epipolar plane.
    pub width: f64,
}

impl StereoPair {
    /// The local depth quantisation step at `p`: the distance along the viewing ray from the
    /// rig origin through `p` between the quantised iso-disparity surfaces that bracket it.
    /// Closed-form surfaces where they exist, bisection on the disparity otherwise. `None`
    /// when `p` is behind a camera or a bracketing surface is not met.
    ///
    /// # Errors
    /// Non-finite `p`; unequal pixel pitches.
    pub fn depth_interval(&self, p: &Point3<f64>) -> Result<Option<DepthInterval>> {
        let Some(level) = self.disparity_level(p)? else {
            return Ok(None);
        };
        let k = level.floor() as i64;
        let (d_far, d_near) = (self.quantised_disparity(k)?, self.quantised_disparity(k + 1)?);
        let o = Point3::from((self.left_centre().coords + self.right_centre().coords) * 0.5);
        let s_p = (p - o).norm();
        if s_p == 0.0 {
            return Ok(None);
        }
        let dir = (p - o) / s_p;
        let crossing = |d_k: f64| -> Result<Option<f64>> {
            Ok(match self.iso_disparity_at(d_k) {
                Ok(surface) => surface.intersect_ray(&o, &dir, s_p),
                Err(Error::Unsupported { .. }) => self.bisect_disparity(&o, &dir, s_p, d_k),
                Err(e) => return Err(e),
            })
        };
        let (Some(s_far), Some(s_near)) = (crossing(d_far)?, crossing(d_near)?) else {
            return Ok(None);
        };
        let (near, far) = (o + dir * s_near, o + dir * s_far);
        Ok(Some(DepthInterval { near, far, k, length: (far - near).norm() }))
    }

    /// [`StereoPair::depth_interval`] by bisection on the disparity for every configuration;
    /// an independent check of the closed-form surfaces.
    ///
    /// # Errors
    /// As [`StereoPair::depth_interval`].
    pub fn depth_interval_numeric(&self, p: &Point3<f64>) -> Result<Option<DepthInterval>> {
        let Some(level) = self.disparity_level(p)? else {
            return Ok(None);
        };
        let k = level.floor() as i64;
        let o = Point3::from((self.left_centre().coords + self.right_centre().coords) * 0.5);
        let s_p = (p - o).norm();
        if s_p == 0.0 {
            return Ok(None);
        }
        let dir = (p - o) / s_p;
        let far = self.bisect_disparity(&o, &dir, s_p, self.quantised_disparity(k)?);
        let near = self.bisect_disparity(&o, &dir, s_p, self.quantised_disparity(k + 1)?);
        let (Some(s_far), Some(s_near)) = (far, near) else {
            return Ok(None);
        };
        let (near, far) = (o + dir * s_near, o + dir * s_far);
        Ok(Some(DepthInterval { near, far, k, length: (far - near).norm() }))
    }

    /// The ray parameter `s` where `$D(O + s\,d) = D_k$`, searched outwards from `s_p` (the
    /// disparity falls with distance along a ray in front of the cameras).
    fn bisect_disparity(&self, o: &Point3<f64>, d: &Vector3<f64>, s_p: f64, d_k: f64) -> Option<f64> {
        let g = |s: f64| self.project_unchecked(&(o + d * s)).map(|x| x.disparity() - d_k);
        let g_p = g(s_p)?;
        // g decreases with s: for g_p > 0 the root is farther, else nearer.
        let (mut lo, mut hi) = if g_p > 0.0 {
            let mut hi = s_p * 2.0;
            let mut n = 0;
            while g(hi)? > 0.0 {
                hi *= 2.0;
                n += 1;
                if n > 60 {
                    return None;
                }
            }
            (s_p, hi)
        } else {
            let mut lo = s_p / 2.0;
            let mut n = 0;
            while g(lo)? <= 0.0 {
                lo /= 2.0;
                n += 1;
                if n > 60 {
                    return None;
                }
            }
            (lo, s_p)
        };
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(mid)? > 0.0 { lo = mid } else { hi = mid }
        }
        Some(0.5 * (lo + hi))
    }

    /// The quantisation cell of the pixel pair that records `p`, in the epipolar plane
    /// through `p` and both lens centres; `None` when `p` is not seen by both cameras.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn quantisation_cell(&self, p: &Point3<f64>) -> Result<Option<QuantisationCell>> {
        let Some(px) = self.quantise(p)? else {
            return Ok(None);
        };
        let (cl, cr) = (self.left_centre(), self.right_centre());
        let m = (cr - cl).cross(&(p - cl));
        if m.norm() == 0.0 {
            return Ok(None);
        }
        let boundary_plane = |left: bool, index: u32| -> (Vector3<f64>, f64) {
            let (cam, rot, c) = if left {
                (&self.left, self.rig_to_left.rotation(), cl)
            } else {
                (&self.right, self.rig_to_right.rotation(), cr)
            };
            let u = cam.u_range().0 + f64::from(index) * cam.pixel_pitch();
            // The plane through the lens centre containing the camera's y axis and the ray
            // through (u, 0): normal (f, 0, -u) in camera coordinates.
            let n = rot.inverse() * Vector3::new(cam.focal_length(), 0.0, -u);
            (n, n.dot(&c.coords))
        };
        let mut vertices = [Point3::origin(); 4];
        let mut idx = 0;
        for dl in 0..2 {
            for dr in 0..2 {
                let (nl, cl_) = boundary_plane(true, px.left.col + dl);
                let (nr, cr_) = boundary_plane(false, px.right.col + dr);
                let a = Matrix3::from_rows(&[nl.transpose(), nr.transpose(), m.transpose()]);
                let Some(inv) = a.try_inverse() else {
                    return Ok(None);
                };
                vertices[idx] = Point3::from(inv * Vector3::new(cl_, cr_, m.dot(&cl.coords)));
                idx += 1;
            }
        }
        let o = Point3::from((cl.coords + cr.coords) * 0.5);
        let dir = (p - o).normalize();
        let across = m.cross(&dir).normalize();
        let extent = |axis: &Vector3<f64>| {
            let proj = vertices.map(|v| (v - o).dot(axis));
            proj.iter().copied().fold(f64::NEG_INFINITY, f64::max) - proj.iter().copied().fold(f64::INFINITY, f64::min)
        };
        Ok(Some(QuantisationCell { vertices, depth_extent: extent(&dir), width: extent(&across) }))
    }

    /// The Jacobian `$J = \partial X / \partial (u_l, v_l, u_r, v_r)$` of the triangulation
    /// at the exact images of `p`: closed form for parallel pairs, central differences of the
    /// linear method otherwise. `None` behind a camera.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn triangulation_jacobian(&self, p: &Point3<f64>) -> Result<Option<Matrix3x4<f64>>> {
        let Some(s) = self.project(p)? else {
            return Ok(None);
        };
        Ok(match self.config {
            Configuration::Parallel => Some(self.parallel_jacobian(&s)),
            _ => self.numeric_jacobian(&s),
        })
    }

    /// The same Jacobian by central differences for every configuration (a check of the
    /// closed form).
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn triangulation_jacobian_numeric(&self, p: &Point3<f64>) -> Result<Option<Matrix3x4<f64>>> {
        Ok(self.project(p)?.and_then(|s| self.numeric_jacobian(&s)))
    }

    fn parallel_jacobian(&self, s: &StereoPoint) -> Matrix3x4<f64> {
        let (fl, fr, b) = (self.left.focal_length(), self.right.focal_length(), self.baseline);
        let (a, c) = (s.left.u / fl, s.right.u / fr);
        let (bl, br) = (s.left.v / fl, s.right.v / fr);
        let z = b / (a - c);
        let (dz_da, dz_dc) = (-z * z / b, z * z / b);
        let (xm, ym) = ((a + c) / 2.0, (bl + br) / 2.0);
        // Columns: ∂/∂a, ∂/∂β_l, ∂/∂c, ∂/∂β_r, then scaled by 1/f for the image coordinates.
        let j = Matrix3x4::new(
            xm * dz_da + z / 2.0,
            0.0,
            xm * dz_dc + z / 2.0,
            0.0,
            ym * dz_da,
            z / 2.0,
            ym * dz_dc,
            z / 2.0,
            dz_da,
            0.0,
            dz_dc,
            0.0,
        );
        j * SMatrix::<f64, 4, 4>::from_diagonal(&imss_core::nalgebra::Vector4::new(
            1.0 / fl,
            1.0 / fl,
            1.0 / fr,
            1.0 / fr,
        ))
    }

    fn numeric_jacobian(&self, s: &StereoPoint) -> Option<Matrix3x4<f64>> {
        let mut j = Matrix3x4::zeros();
        let x = [s.left.u, s.left.v, s.right.u, s.right.v];
        for i in 0..4 {
            let h = 1e-4 * if i < 2 { self.left.pixel_pitch() } else { self.right.pixel_pitch() };
            let at = |delta: f64| {
                let mut y = x;
                y[i] += delta;
                let o = StereoPoint {
                    left: imss_core::ImagePoint::new(y[0], y[1]),
                    right: imss_core::ImagePoint::new(y[2], y[3]),
                };
                self.linear_or_parallel(&o)
            };
            let (plus, minus) = (at(h)?, at(-h)?);
            j.set_column(i, &((plus - minus) / (2.0 * h)));
        }
        Some(j)
    }

    fn linear_or_parallel(&self, s: &StereoPoint) -> Option<Point3<f64>> {
        match self.config {
            Configuration::Parallel => self.triangulate_unchecked(s),
            _ => self.triangulate_linear(s).ok().flatten(),
        }
    }

    /// The covariance of the triangulated point for independent image-coordinate errors of
    /// variance `var_l` (left) and `var_r` (right), in m²; `None` behind a camera.
    ///
    /// # Errors
    /// Non-finite `p`; a negative or non-finite variance.
    pub fn triangulation_covariance(&self, p: &Point3<f64>, var_l: f64, var_r: f64) -> Result<Option<Matrix3<f64>>> {
        check::non_negative("var_l", var_l)?;
        check::non_negative("var_r", var_r)?;
        let Some(j) = self.triangulation_jacobian(p)? else {
            return Ok(None);
        };
        let w = imss_core::nalgebra::Vector4::new(var_l, var_l, var_r, var_r);
        let cov = j * SMatrix::<f64, 4, 4>::from_diagonal(&w) * j.transpose();
        Ok(Some((cov + cov.transpose()) * 0.5))
    }

    /// The covariance from pixel quantisation alone, `$\mathrm{var} = p^2/12$` per image
    /// coordinate: the measurement covariance a tracker should use for a pixel-accurate
    /// detection.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn quantisation_covariance(&self, p: &Point3<f64>) -> Result<Option<Matrix3<f64>>> {
        let (pl, pr) = (self.left.pixel_pitch(), self.right.pixel_pitch());
        self.triangulation_covariance(p, pl * pl / 12.0, pr * pr / 12.0)
    }

    /// The standard depth uncertainty `$\sigma_Z$` (along the rig's `z` axis) from pixel
    /// quantisation; `$\approx Z^2 p / (f b \sqrt 6)$` for a parallel pair.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn depth_std(&self, p: &Point3<f64>) -> Result<Option<f64>> {
        Ok(self.quantisation_covariance(p)?.map(|c| c[(2, 2)].sqrt()))
    }
}

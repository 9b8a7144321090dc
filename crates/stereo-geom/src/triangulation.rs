//! Triangulation: the closed form for parallel pairs, linear (DLT) and midpoint for any pair.
//!
//! For a parallel pair (lens centres at `(∓b/2, 0, 0)`, equal or unequal focal lengths, any
//! sensor shift) with normalised image coordinates `$a = u_l/f_l$`, `$c = u_r/f_r$`:
//! ```math
//! Z = \frac{b}{a - c},\qquad X = Z\,\frac{a + c}{2},\qquad
//! Y = Z\,\frac{v_l/f_l + v_r/f_r}{2}.
//! ```
//! With equal focal lengths this is `$Z = f b / d$`; for a sensor-shifted pair whose measured
//! (sensor-centred) disparity is `$d' = d - 2h$` it is `$Z = f b / (d' + 2h)$` (Paper III).
//!
//! The linear method stacks `$x\,p_3^\top - p_1^\top$` and `$y\,p_3^\top - p_2^\top$` of both
//! views into `$A\,[X; 1] = 0$` and solves it in the inhomogeneous form, `$X = -(A_3^\top A_3)^{-1}
//! A_3^\top a_4$` (Hartley & Zisserman 2004, §12.2). [`triangulate_dlt_svd`] takes the
//! homogeneous form (the right singular vector of `A` for its smallest singular value), as
//! OpenCV's `triangulatePoints` does. On exact data the two agree; with noise they weigh the
//! algebraic residuals differently, so their estimates differ, with equal accuracy on average.

use imss_core::check;
use imss_core::nalgebra::{Matrix3, Matrix3x4, Matrix4, Point3, Vector2, Vector3, Vector4};

use crate::error::Result;
use crate::pair::{Configuration, StereoPair};
use crate::projection::StereoPoint;

/// The closed-form triangulation of a parallel pair with focal lengths `f_l`, `f_r` and
/// baseline `b`; `None` when the normalised disparity `$a - c$` is not positive (the point
/// would be at or beyond infinity).
///
/// # Example
/// ```
/// use stereo_geom::{StereoPoint, triangulate_parallel};
/// use stereo_geom::imss_core::ImagePoint;
/// // f = 8 mm, b = 0.1 m, a point at (0, 0, 2): u_l = f (b/2) / Z = 2e-4, u_r = -2e-4.
/// let s = StereoPoint { left: ImagePoint::new(2e-4, 0.0), right: ImagePoint::new(-2e-4, 0.0) };
/// let p = triangulate_parallel(8e-3, 8e-3, 0.1, &s).expect("in front");
/// assert!((p.z - 2.0).abs() < 1e-12 && p.x.abs() < 1e-15);
/// ```
#[inline]
pub fn triangulate_parallel(f_l: f64, f_r: f64, b: f64, s: &StereoPoint) -> Option<Point3<f64>> {
    let (a, c) = (s.left.u / f_l, s.right.u / f_r);
    let delta = a - c;
    if !(delta > 0.0) {
        return None;
    }
    let z = b / delta;
    Some(Point3::new(0.5 * z * (a + c), 0.5 * z * (s.left.v / f_l + s.right.v / f_r), z))
}

/// Linear triangulation from two `3 × 4` projection matrices and the two image points in the
/// same units (pixels for OpenCV-style `P = K [R | t]`), inhomogeneous form (see the module
/// docs). `None` when the normal equations are singular (parallel rays, coincident centres).
///
/// No cheirality test is made: the point may be behind a camera, as with OpenCV.
#[inline]
pub fn triangulate_dlt(
    p1: &Matrix3x4<f64>,
    p2: &Matrix3x4<f64>,
    x1: &Vector2<f64>,
    x2: &Vector2<f64>,
) -> Option<Point3<f64>> {
    let rows = dlt_rows(p1, p2, x1, x2);
    // Normal equations N X = r with N = A3ᵀ A3, r = -A3ᵀ a4, accumulated row by row.
    let mut n = Matrix3::zeros();
    let mut r = Vector3::zeros();
    for row in &rows {
        let a = Vector3::new(row[0], row[1], row[2]);
        n += a * a.transpose();
        r -= a * row[3];
    }
    let det = n.determinant();
    let scale = n.diagonal().product();
    if !(det.abs() > 1e-14 * scale.abs()) {
        return None;
    }
    n.try_inverse().map(|inv| Point3::from(inv * r))
}

/// Linear triangulation in the homogeneous form, as OpenCV's `triangulatePoints`: the right
/// singular vector of the `4 × 4` DLT matrix for its smallest singular value. `None` when that vector has a zero last coordinate (a point at infinity).
pub fn triangulate_dlt_svd(
    p1: &Matrix3x4<f64>,
    p2: &Matrix3x4<f64>,
    x1: &Vector2<f64>,
    x2: &Vector2<f64>,
) -> Option<Point3<f64>> {
    let rows = dlt_rows(p1, p2, x1, x2);
    let mut a = Matrix4::zeros();
    for (i, row) in rows.iter().enumerate() {
        a.set_row(i, &row.transpose());
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let (k, _) = svd.singular_values.argmin();
    let x: Vector4<f64> = v_t.row(k).transpose();
    (x[3].abs() > f64::EPSILON * x.norm()).then(|| Point3::new(x[0] / x[3], x[1] / x[3], x[2] / x[3]))
}

/// [`triangulate_dlt`] over many correspondences.
///
/// # Errors
/// [`imss_core::Error::DimensionMismatch`] (wrapped) when the slices differ in length,
/// [`imss_core::Error::NonFinite`] for a non-finite coordinate or matrix entry.
pub fn triangulate_dlt_batch(
    p1: &Matrix3x4<f64>,
    p2: &Matrix3x4<f64>,
    x1: &[Vector2<f64>],
    x2: &[Vector2<f64>],
) -> Result<Vec<Option<Point3<f64>>>> {
    if x1.len() != x2.len() {
        return Err(imss_core::Error::DimensionMismatch { field: "x2", expected: x1.len(), found: x2.len() }.into());
    }
    check::all_finite("p1", p1.iter())?;
    check::all_finite("p2", p2.iter())?;
    check::all_finite("x1", x1.iter().flat_map(|x| x.iter()))?;
    check::all_finite("x2", x2.iter().flat_map(|x| x.iter()))?;
    Ok(x1.iter().zip(x2).map(|(a, b)| triangulate_dlt(p1, p2, a, b)).collect())
}

#[inline]
fn dlt_rows(p1: &Matrix3x4<f64>, p2: &Matrix3x4<f64>, x1: &Vector2<f64>, x2: &Vector2<f64>) -> [Vector4<f64>; 4] {
    let row = |p: &Matrix3x4<f64>, i: usize| -> Vector4<f64> { p.row(i).transpose() };
    [
        row(p1, 2) * x1.x - row(p1, 0),
        row(p1, 2) * x1.y - row(p1, 1),
        row(p2, 2) * x2.x - row(p2, 0),
        row(p2, 2) * x2.y - row(p2, 1),
    ]
}

impl StereoPair {
    /// Triangulates an observation with the best method for the configuration: the closed
    /// form for parallel pairs, the linear method otherwise. `None` when there is no point in
    /// front of both cameras (non-positive disparity, parallel rays).
    ///
    /// # Errors
    /// [`imss_core::Error::NonFinite`] (wrapped) for a non-finite coordinate.
    pub fn triangulate(&self, s: &StereoPoint) -> Result<Option<Point3<f64>>> {
        check_finite(s)?;
        Ok(self.triangulate_unchecked(s))
    }

    /// [`StereoPair::triangulate`] without the finiteness check.
    #[inline]
    pub fn triangulate_unchecked(&self, s: &StereoPoint) -> Option<Point3<f64>> {
        match self.config {
            Configuration::Parallel => {
                triangulate_parallel(self.left.focal_length(), self.right.focal_length(), self.baseline, s)
            }
            _ => self.linear_unchecked(s),
        }
    }

    /// [`StereoPair::triangulate`] over many observations.
    ///
    /// # Errors
    /// As [`StereoPair::triangulate`], for the first bad observation.
    pub fn triangulate_batch(&self, obs: &[StereoPoint]) -> Result<Vec<Option<Point3<f64>>>> {
        obs.iter().try_for_each(check_finite)?;
        Ok(match self.config {
            Configuration::Parallel => {
                let (fl, fr, b) = (self.left.focal_length(), self.right.focal_length(), self.baseline);
                obs.iter().map(|s| triangulate_parallel(fl, fr, b, s)).collect()
            }
            _ => obs.iter().map(|s| self.linear_unchecked(s)).collect(),
        })
    }

    /// Linear (DLT) triangulation for any configuration, in normalised image coordinates;
    /// `None` when the rays are parallel or the point is behind a camera.
    ///
    /// # Errors
    /// As [`StereoPair::triangulate`].
    pub fn triangulate_linear(&self, s: &StereoPoint) -> Result<Option<Point3<f64>>> {
        check_finite(s)?;
        Ok(self.linear_unchecked(s))
    }

    /// Midpoint triangulation: the midpoint of the shortest segment between the two viewing
    /// rays; `None` when the rays are parallel or meet behind a camera.
    ///
    /// # Errors
    /// As [`StereoPair::triangulate`].
    pub fn triangulate_midpoint(&self, s: &StereoPoint) -> Result<Option<Point3<f64>>> {
        check_finite(s)?;
        let (cl, cr) = (self.left_centre(), self.right_centre());
        let dl = self.ray_direction_left(s.left.u, s.left.v);
        let dr = self.ray_direction_right(s.right.u, s.right.v);
        let w0 = cl - cr;
        let (a, b, c) = (dl.dot(&dl), dl.dot(&dr), dr.dot(&dr));
        let (d, e) = (dl.dot(&w0), dr.dot(&w0));
        let denom = a * c - b * b;
        if !(denom > 1e-15 * a * c) {
            return Ok(None);
        }
        let (sl, tr) = ((b * e - c * d) / denom, (a * e - b * d) / denom);
        if sl <= 0.0 || tr <= 0.0 {
            return Ok(None);
        }
        Ok(Some(Point3::from(((cl + dl * sl).coords + (cr + dr * tr).coords) * 0.5)))
    }

    /// The projection matrices `$P = K [R \mid t]$` of both cameras in pixel units (OpenCV's
    /// convention), mapping rig-frame points to pixel coordinates.
    pub fn projection_matrices(&self) -> (Matrix3x4<f64>, Matrix3x4<f64>) {
        (
            projection(
                &self.left.k_matrix(),
                &self.rig_to_left.rotation().into_inner(),
                &self.rig_to_left.translation(),
            ),
            projection(
                &self.right.k_matrix(),
                &self.rig_to_right.rotation().into_inner(),
                &self.rig_to_right.translation(),
            ),
        )
    }

    /// The direction (rig frame) of the left viewing ray through image point `(u, v)`.
    pub fn ray_direction_left(&self, u: f64, v: f64) -> Vector3<f64> {
        self.rig_to_left.rotation().inverse() * Vector3::new(u, v, self.left.focal_length())
    }

    /// The direction (rig frame) of the right viewing ray through image point `(u, v)`.
    pub fn ray_direction_right(&self, u: f64, v: f64) -> Vector3<f64> {
        self.rig_to_right.rotation().inverse() * Vector3::new(u, v, self.right.focal_length())
    }

    fn linear_unchecked(&self, s: &StereoPoint) -> Option<Point3<f64>> {
        let id = Matrix3::identity();
        let pl = projection(&id, &self.rig_to_left.rotation().into_inner(), &self.rig_to_left.translation());
        let pr = projection(&id, &self.rig_to_right.rotation().into_inner(), &self.rig_to_right.translation());
        let (fl, fr) = (self.left.focal_length(), self.right.focal_length());
        let x1 = Vector2::new(s.left.u / fl, s.left.v / fl);
        let x2 = Vector2::new(s.right.u / fr, s.right.v / fr);
        let p = triangulate_dlt(&pl, &pr, &x1, &x2)?;
        let in_front = self.rig_to_left.transform(&p).z > 0.0 && self.rig_to_right.transform(&p).z > 0.0;
        in_front.then_some(p)
    }
}

fn projection(k: &Matrix3<f64>, r: &Matrix3<f64>, t: &Vector3<f64>) -> Matrix3x4<f64> {
    let mut rt = Matrix3x4::zeros();
    rt.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    rt.set_column(3, t);
    k * rt
}

fn check_finite(s: &StereoPoint) -> Result<()> {
    check::all_finite("observation", [s.left.u, s.left.v, s.right.u, s.right.v].iter())?;
    Ok(())
}

//! Cameras on the rail: a pose (position, pan, tilt) and a field of view in spherical
//! coordinates about the optical axis (Paper V).
//!
//! In the camera frame a point has azimuth `$\alpha = \operatorname{atan2}(x_c, z_c)$` and elevation
//! `$\beta = \operatorname{atan2}(y_c, \sqrt{x_c^2 + z_c^2})$`; the camera sees it when
//! `$|\alpha| \le \gamma_h/2$`, `$|\beta| \le \beta_{max}$` and `$\rho_{min} \le \rho \le \rho_{max}$`.
//! We take `$\beta_{max} = \arctan(\tan(\gamma_v/2)\cos(\gamma_h/2))$`, the spherical box inscribed
//! in the rectangular frustum, so that everything the model counts as seen is on the sensor
//! (the paper's spherical box is slightly generous at the corners).

use imss_core::nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use imss_core::{Camera, Intrinsics, Pose, World, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::person::Target;
use crate::space::Space;

/// A camera's optics and the limits of useful viewing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraModel {
    /// The pinhole camera.
    pub intrinsics: Intrinsics,
    /// Nearest useful range (m).
    pub min_range: f64,
    /// Farthest useful range (m).
    pub max_range: f64,
    /// A face counts as seen when the angle between its normal and the direction to the camera
    /// is at most this (radians).
    pub max_view_angle: f64,
}

impl CameraModel {
    /// A camera model.
    ///
    /// # Errors
    /// Non-finite or negative ranges, `min_range > max_range`, a view angle outside `(0, π/2]`.
    pub fn new(intrinsics: Intrinsics, min_range: f64, max_range: f64, max_view_angle: f64) -> Result<Self> {
        check::non_negative("min_range", min_range)?;
        check::positive("max_range", max_range)?;
        if min_range > max_range {
            return Err(Error::InvertedRange { field: "range", min: min_range, max: max_range });
        }
        check::in_range("max_view_angle", max_view_angle, 1e-6, std::f64::consts::FRAC_PI_2)?;
        Ok(Self { intrinsics, min_range, max_range, max_view_angle })
    }

    /// Half the horizontal field of view, `$\gamma_h / 2$` (for a centred sensor).
    pub fn half_azimuth(&self) -> f64 {
        0.5 * self.intrinsics.horizontal_fov()
    }

    /// The elevation limit `$\beta_{max}$` of the inscribed spherical box.
    pub fn half_elevation(&self) -> f64 {
        ((0.5 * self.intrinsics.vertical_fov()).tan() * self.half_azimuth().cos()).atan()
    }
}

/// Where a camera stands and points: `pan` is the azimuth of the optical axis from `+x` towards
/// `+y`, `tilt` its elevation (negative looks down), in the world frame with `z` up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// Lens centre (m).
    pub position: Point3<f64>,
    /// Pan (radians).
    pub pan: f64,
    /// Tilt (radians).
    pub tilt: f64,
}

impl CameraPose {
    /// The camera's axes in the world: `(x_c, y_c, z_c)` = right, down, optical axis.
    pub fn axes(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (sp, cp) = self.pan.sin_cos();
        let (st, ct) = self.tilt.sin_cos();
        let z = Vector3::new(cp * ct, sp * ct, st);
        let x = Vector3::new(sp, -cp, 0.0); // right of the axis, horizontal
        let y = z.cross(&x); // completes a right-handed frame pointing down-ish
        (x, y, z)
    }

    /// The world-to-camera pose (OpenCV camera convention).
    ///
    /// # Errors
    /// Non-finite values.
    pub fn world_to_camera(&self) -> Result<Pose<World, Camera>> {
        let (x, y, z) = self.axes();
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]));
        Ok(Pose::from_centre(r, self.position)?)
    }

    /// The outline of the field of view on the plane `z = height`, for drawing: the spherical
    /// box's edges sampled with `n` rays each, every ray cut where it meets the plane or at the
    /// maximum range, whichever comes first (so the outline stays inside the range sphere).
    pub fn footprint(&self, model: &CameraModel, height: f64, n: usize) -> Vec<Point3<f64>> {
        let (x, y, z) = self.axes();
        let (a, b) = (model.half_azimuth(), model.half_elevation());
        let n = n.max(2);
        let lerp = |u: f64, v: f64, k: usize| u + (v - u) * k as f64 / (n - 1) as f64;
        let edge = |(a0, b0): (f64, f64), (a1, b1): (f64, f64)| (0..n).map(move |k| (lerp(a0, a1, k), lerp(b0, b1, k)));
        edge((-a, -b), (a, -b))
            .chain(edge((a, -b), (a, b)))
            .chain(edge((a, b), (-a, b)))
            .chain(edge((-a, b), (-a, -b)))
            .map(|(al, be)| {
                let d = x * (be.cos() * al.sin()) + y * be.sin() + z * (be.cos() * al.cos());
                let hit = if d.z < -1e-12 { (height - self.position.z) / d.z } else { f64::INFINITY };
                let t = if hit > 0.0 { hit.min(model.max_range) } else { model.max_range };
                self.position + d * t
            })
            .collect()
    }

    /// Whether the camera sees `t` in the model: in the spherical field of view, within range,
    /// facing it (for a face), and not occluded. Each call works out the field of view's
    /// limits and the camera's axes again; [`CameraPose::frustum`] does that once for many
    /// points.
    pub fn sees(&self, model: &CameraModel, t: &Target, space: &Space) -> bool {
        self.frustum(model).sees(t, space)
    }

    /// The camera's view test with its trigonometry done once (see [`Frustum`]).
    pub fn frustum(&self, model: &CameraModel) -> Frustum {
        Frustum {
            position: self.position,
            axes: self.axes(),
            half_azimuth: model.half_azimuth(),
            half_elevation: model.half_elevation(),
            tan_azimuth: Edge::of(model.half_azimuth()),
            tan_elevation: Edge::of(model.half_elevation()),
            range: (model.min_range, model.max_range),
            cos_view: model.max_view_angle.cos(),
        }
    }
}

/// A half angle of the field of view as the tangent test `$|u| \le \tan(h)\,v$` (for `$v > 0$`)
/// decides it away from the edge: `None` where the tangent is not usable (`$h$` at or past a right
/// angle, or not finite), and the arctangent decides.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Edge(Option<f64>);

/// The relative margin within which the tangent test leaves the decision to the arctangent:
/// `atan2` is correct to an ulp or two and the products here to a few, so outside this margin
/// both tests agree (far from any rounding), and [`Frustum::sees`] decides bit for bit as the
/// arctangents do.
const EDGE_MARGIN: f64 = 1e-9;

impl Edge {
    fn of(half: f64) -> Self {
        Self((0.0..std::f64::consts::FRAC_PI_2 - 1e-6).contains(&half).then(|| half.tan()))
    }

    /// Whether `$|\operatorname{atan2}(u, v)| \le h$` (`$v > 0$`), where the tangent test is clear
    /// of the edge: `Some(inside)`, else `None`. `u2` is `$u^2$`, `v2` is `$v^2$`.
    fn decides(self, u2: f64, v2: f64) -> Option<bool> {
        let t = self.0?;
        let (lhs, rhs) = (u2, t * t * v2);
        let gap = lhs - rhs;
        if gap.abs() > EDGE_MARGIN * (lhs + rhs) { Some(gap < 0.0) } else { None }
    }
}

/// A pose's view test under a camera model, with the limits and axes computed once
/// ([`CameraPose::frustum`]): [`Frustum::sees`] decides as the arctangents of the definition
/// do, bit for bit, without the seven arctangents and two sines and cosines a call of building
/// it costs, and away from the field of view's edges without an arctangent at all (the
/// squared tangent tests; at an edge, within a relative `1e-9`, the arctangents decide).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    position: Point3<f64>,
    axes: (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    half_azimuth: f64,
    half_elevation: f64,
    tan_azimuth: Edge,
    tan_elevation: Edge,
    range: (f64, f64),
    cos_view: f64,
}

impl Frustum {
    /// Whether the camera sees `t`: in the spherical field of view, within range, facing it
    /// (for a face), and not occluded.
    pub fn sees(&self, t: &Target, space: &Space) -> bool {
        let d = t.point - self.position;
        let rho = d.norm();
        if rho < self.range.0 || rho > self.range.1 || rho == 0.0 {
            return false;
        }
        let (x, y, z) = &self.axes;
        let (xc, yc, zc) = (d.dot(x), d.dot(y), d.dot(z));
        if zc <= 0.0 {
            return false;
        }
        // The tangent tests (squared: no root, no arctangent) decide away from the edges; at an
        // edge the arctangents of the definition do.
        let (x2, z2) = (xc * xc, zc * zc);
        let azimuth = self.tan_azimuth.decides(x2, z2).unwrap_or_else(|| xc.atan2(zc).abs() <= self.half_azimuth);
        if !azimuth {
            return false;
        }
        let elevation = self
            .tan_elevation
            .decides(yc * yc, x2 + z2)
            .unwrap_or_else(|| yc.atan2(xc.hypot(zc)).abs() <= self.half_elevation);
        if !elevation {
            return false;
        }
        if let Some(n) = t.normal {
            if n.dot(&(-d)) < self.cos_view * rho {
                return false;
            }
        }
        space.clear(&self.position, &t.point)
    }
}

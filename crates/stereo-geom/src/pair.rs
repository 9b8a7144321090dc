//! Stereo pair models: parallel, unequal focal lengths, convergent, sensor-shifted, general.

use imss_core::nalgebra::{Point3, Rotation3, Vector3};
use imss_core::{Intrinsics, Left, Pose, Rig, Right, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How a pair was built; decides which closed forms apply.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Configuration {
    /// Optical axes parallel and perpendicular to the baseline, image planes coplanar, focal
    /// lengths equal or not, any sensor shifts (this includes the sensor-shifted pair).
    Parallel,
    /// Both cameras turned about the vertical axis by `θ_l` (towards the right camera) and
    /// `θ_r` (towards the left camera), lens centres at `(∓b/2, 0, 0)`.
    Convergent {
        /// Left vergence angle (radians).
        theta_l: f64,
        /// Right vergence angle (radians).
        theta_r: f64,
    },
    /// Any two calibrated poses.
    General,
}

impl Configuration {
    /// A short name for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Parallel => "parallel",
            Self::Convergent { .. } => "convergent",
            Self::General => "general",
        }
    }
}

/// A calibrated stereo pair in its rig frame (origin at the baseline midpoint for every
/// constructor but [`StereoPair::general`]; `x` along the baseline, `y` down, `z` the depth).
///
/// # Example
/// ```
/// use stereo_geom::StereoPair;
/// use stereo_geom::imss_core::Intrinsics;
/// let cam = Intrinsics::new(8e-3, 6e-6, 640, 480)?;
/// let pair = StereoPair::sensor_shifted_at(cam, 0.1, 2.0)?; // zero disparity at Z0 = 2 m
/// assert!((pair.sensor_shift() - 2e-4).abs() < 1e-15);      // h = f b / (2 Z0)
/// # Ok::<(), stereo_geom::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PairRepr", into = "PairRepr")]
pub struct StereoPair {
    pub(crate) left: Intrinsics,
    pub(crate) right: Intrinsics,
    pub(crate) rig_to_left: Pose<Rig, Left>,
    pub(crate) rig_to_right: Pose<Rig, Right>,
    pub(crate) config: Configuration,
    pub(crate) baseline: f64,
}

impl StereoPair {
    /// A parallel pair of identical cameras with baseline `b`.
    ///
    /// # Errors
    /// [`imss_core::Error::NonPositive`] (wrapped) for a zero, negative or non-finite `b`.
    pub fn parallel(camera: Intrinsics, baseline: f64) -> Result<Self> {
        Self::parallel_unequal(camera, camera, baseline)
    }

    /// A parallel pair whose cameras may differ (focal length `f_l ≠ f_r`, sensor shifts).
    /// The intrinsics are used as given.
    ///
    /// # Errors
    /// As [`StereoPair::parallel`].
    pub fn parallel_unequal(left: Intrinsics, right: Intrinsics, baseline: f64) -> Result<Self> {
        let b = check::positive("baseline", baseline)?;
        Ok(Self {
            left,
            right,
            rig_to_left: Pose::from_centre(Rotation3::identity(), Point3::new(-b / 2.0, 0.0, 0.0))?,
            rig_to_right: Pose::from_centre(Rotation3::identity(), Point3::new(b / 2.0, 0.0, 0.0))?,
            config: Configuration::Parallel,
            baseline: b,
        })
    }

    /// A sensor-shifted parallel pair (Paper III): each sensor is displaced sideways by `h`
    /// so that both sensor centres view the same point on the symmetry axis. In the virtual
    /// image plane the left sensor centre moves to `u = +h` and the right one to `u = −h`.
    /// Any shift already in `camera` is replaced.
    ///
    /// # Errors
    /// As [`StereoPair::parallel`]; [`Error::BadVergence`] for `h < 0` (axes of view diverge);
    /// [`imss_core::Error::OutOfRange`] when `h` exceeds half the sensor width.
    pub fn sensor_shifted(camera: Intrinsics, baseline: f64, h: f64) -> Result<Self> {
        check::finite("sensor_shift", h)?;
        if h < 0.0 {
            return Err(Error::BadVergence {
                theta_l: -h,
                theta_r: -h,
                reason: "a negative sensor shift turns the views apart",
            });
        }
        let left = camera.with_sensor_shift(h, camera.sensor_shift().y)?;
        let right = camera.with_sensor_shift(-h, camera.sensor_shift().y)?;
        Self::parallel_unequal(left, right, baseline)
    }

    /// A sensor-shifted pair converging at distance `Z0`: `$h = f b / (2 Z_0)$`.
    ///
    /// # Errors
    /// As [`StereoPair::sensor_shifted`], and for a non-positive `Z0`.
    pub fn sensor_shifted_at(camera: Intrinsics, baseline: f64, z0: f64) -> Result<Self> {
        check::positive("baseline", baseline)?;
        let z0 = check::positive("z0", z0)?;
        Self::sensor_shifted(camera, baseline, camera.focal_length() * baseline / (2.0 * z0))
    }

    /// A convergent pair: lens centres at `(∓b/2, 0, 0)`, the left camera turned by `θ_l`
    /// towards `+x`, the right by `θ_r` towards `−x` (rotations about the vertical `y` axis).
    ///
    /// # Errors
    /// [`Error::BadVergence`] when `θ_l + θ_r < 0` (diverging axes) or an angle is outside
    /// `(−π/2, π/2)`; otherwise as [`StereoPair::parallel`].
    pub fn convergent(left: Intrinsics, right: Intrinsics, baseline: f64, theta_l: f64, theta_r: f64) -> Result<Self> {
        let b = check::positive("baseline", baseline)?;
        check::finite("theta_l", theta_l)?;
        check::finite("theta_r", theta_r)?;
        let half_pi = core::f64::consts::FRAC_PI_2;
        if theta_l.abs() >= half_pi || theta_r.abs() >= half_pi {
            return Err(Error::BadVergence { theta_l, theta_r, reason: "each angle must lie in (-π/2, π/2)" });
        }
        if theta_l + theta_r < 0.0 {
            return Err(Error::BadVergence { theta_l, theta_r, reason: "the optical axes diverge" });
        }
        let (sl, cl) = theta_l.sin_cos();
        let (sr, cr) = theta_r.sin_cos();
        // Rows are the camera axes expressed in the rig frame (x right, y down, z forward).
        let r_l = Rotation3::from_matrix_unchecked(imss_core::nalgebra::Matrix3::new(
            cl, 0.0, -sl, 0.0, 1.0, 0.0, sl, 0.0, cl,
        ));
        let r_r = Rotation3::from_matrix_unchecked(imss_core::nalgebra::Matrix3::new(
            cr, 0.0, sr, 0.0, 1.0, 0.0, -sr, 0.0, cr,
        ));
        Ok(Self {
            left,
            right,
            rig_to_left: Pose::from_centre(r_l, Point3::new(-b / 2.0, 0.0, 0.0))?,
            rig_to_right: Pose::from_centre(r_r, Point3::new(b / 2.0, 0.0, 0.0))?,
            config: Configuration::Convergent { theta_l, theta_r },
            baseline: b,
        })
    }

    /// A symmetric convergent pair of identical cameras fixating `(0, 0, Z0)`:
    /// `$\theta = \arctan\frac{b}{2 Z_0}$`.
    ///
    /// # Errors
    /// As [`StereoPair::convergent`], and for a non-positive `Z0`.
    pub fn convergent_fixation(camera: Intrinsics, baseline: f64, z0: f64) -> Result<Self> {
        let b = check::positive("baseline", baseline)?;
        let z0 = check::positive("z0", z0)?;
        let theta = (b / (2.0 * z0)).atan();
        Self::convergent(camera, camera, b, theta, theta)
    }

    /// A general pair from two calibrated poses (rig or world to each camera).
    ///
    /// # Errors
    /// [`Error::ZeroBaseline`] when the lens centres coincide.
    pub fn general(
        left: Intrinsics,
        right: Intrinsics,
        rig_to_left: Pose<Rig, Left>,
        rig_to_right: Pose<Rig, Right>,
    ) -> Result<Self> {
        let baseline = (rig_to_right.origin_of_target() - rig_to_left.origin_of_target()).norm();
        if !(baseline > 0.0) {
            return Err(Error::ZeroBaseline { baseline });
        }
        Ok(Self { left, right, rig_to_left, rig_to_right, config: Configuration::General, baseline })
    }

    /// The left camera's intrinsics.
    pub fn left(&self) -> &Intrinsics {
        &self.left
    }
    /// The right camera's intrinsics.
    pub fn right(&self) -> &Intrinsics {
        &self.right
    }
    /// Rig-to-left-camera pose.
    pub fn rig_to_left(&self) -> &Pose<Rig, Left> {
        &self.rig_to_left
    }
    /// Rig-to-right-camera pose.
    pub fn rig_to_right(&self) -> &Pose<Rig, Right> {
        &self.rig_to_right
    }
    /// The configuration the pair was built as.
    pub fn configuration(&self) -> Configuration {
        self.config
    }
    /// The baseline `b`, the distance between the lens centres.
    pub fn baseline(&self) -> f64 {
        self.baseline
    }
    /// The left lens centre in the rig frame.
    pub fn left_centre(&self) -> Point3<f64> {
        self.rig_to_left.origin_of_target()
    }
    /// The right lens centre in the rig frame.
    pub fn right_centre(&self) -> Point3<f64> {
        self.rig_to_right.origin_of_target()
    }
    /// The sensor shift `h` of a sensor-shifted pair: half the difference of the sensor
    /// centres, `$(h_{x,l} - h_{x,r})/2$` (zero for an ordinary parallel pair).
    pub fn sensor_shift(&self) -> f64 {
        (self.left.sensor_shift().x - self.right.sensor_shift().x) / 2.0
    }
    /// The left optical axis direction in the rig frame.
    pub fn left_axis(&self) -> Vector3<f64> {
        self.rig_to_left.rotation().inverse() * Vector3::z()
    }
    /// The right optical axis direction in the rig frame.
    pub fn right_axis(&self) -> Vector3<f64> {
        self.rig_to_right.rotation().inverse() * Vector3::z()
    }

    /// The disparity offset `$\delta_0$`: the disparity `$D = u_l - u_r$` at which a left and a
    /// right pixel boundary of equal index meet, `$\delta_0 = o_l - o_r$` with
    /// `$o = h_x - N_x p / 2$` the image-plane position of boundary 0. The quantised
    /// iso-disparity surfaces are `$D = k p + \delta_0$`; it is `2h` for a sensor-shifted pair and
    /// zero for centred sensors of equal width.
    pub fn disparity_offset(&self) -> f64 {
        boundary_origin(&self.left) - boundary_origin(&self.right)
    }
}

/// The image-plane `u` of pixel boundary 0 (the left edge of the sensor).
pub(crate) fn boundary_origin(c: &Intrinsics) -> f64 {
    c.u_range().0
}

/// The serialised form: how to rebuild the pair with its constructor, so a file can never
/// describe an inconsistent pair.
#[derive(Serialize, Deserialize)]
#[serde(tag = "configuration", rename_all = "snake_case", deny_unknown_fields)]
enum PairRepr {
    Parallel { left: Intrinsics, right: Intrinsics, baseline: f64 },
    Convergent { left: Intrinsics, right: Intrinsics, baseline: f64, theta_l: f64, theta_r: f64 },
    General { left: Intrinsics, right: Intrinsics, rig_to_left: Pose<Rig, Left>, rig_to_right: Pose<Rig, Right> },
}

impl TryFrom<PairRepr> for StereoPair {
    type Error = Error;
    fn try_from(r: PairRepr) -> Result<Self> {
        match r {
            PairRepr::Parallel { left, right, baseline } => Self::parallel_unequal(left, right, baseline),
            PairRepr::Convergent { left, right, baseline, theta_l, theta_r } => {
                Self::convergent(left, right, baseline, theta_l, theta_r)
            }
            PairRepr::General { left, right, rig_to_left, rig_to_right } => {
                Self::general(left, right, rig_to_left, rig_to_right)
            }
        }
    }
}

impl From<StereoPair> for PairRepr {
    fn from(p: StereoPair) -> Self {
        let (left, right, baseline) = (p.left, p.right, p.baseline);
        match p.config {
            Configuration::Parallel => Self::Parallel { left, right, baseline },
            Configuration::Convergent { theta_l, theta_r } => {
                Self::Convergent { left, right, baseline, theta_l, theta_r }
            }
            Configuration::General => {
                Self::General { left, right, rig_to_left: p.rig_to_left, rig_to_right: p.rig_to_right }
            }
        }
    }
}

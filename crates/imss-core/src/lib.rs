//! The shared vocabulary of the imss toolkit.
//!
//! Small, stable types that every imss crate speaks:
//!
//! | concept | types |
//! | --- | --- |
//! | frames and poses | [`Frame`], [`Pose`], [`World`], [`Rig`], [`Camera`], [`Left`], [`Right`], [`Rectified`] |
//! | pinhole camera | [`Intrinsics`], [`ImagePoint`], [`PixelPoint`], [`PixelIndex`] |
//! | uncertainty | [`Gaussian`] |
//! | space | [`Aabb`] (a room, an obstacle, a volume of interest) |
//! | images | [`GrayImage`] (a camera frame, a picture to assess) |
//! | measurements | [`PositionMeasurement`], [`RssReading`], [`SensorId`], [`ReaderId`], [`TagId`] |
//! | identities | [`Identity`] (a tracker's label, or the tag RFID names) |
//! | ground truth | [`GroundTruth`], [`TruthStep`], [`TruthTarget`], [`TargetId`] |
//! | models | [`MotionModel`], [`MeasurementModel`], [`LinearMeasurement`] |
//! | errors | [`Error`], [`Result`], [`check`] |
//! | settings | [`Checked`], [`Validate`]: every crate's `…Params` → `check()` → `…Config` |
//! | sample summaries | [`stats::mean`], [`stats::rms`], [`stats::quantile`] |
//!
//! Units are SI throughout: metres, seconds, radians; power in dBm. Every constructor that
//! takes user input validates it and returns [`Result`]; deserialisation runs the same
//! validation, so a malformed file is an error, never a panic.
//!
//! The projection model, used by `stereo-geom` and everything above it, is the pinhole
//! ```math
//! u = f\,\frac{x_c}{z_c},\qquad v = f\,\frac{y_c}{z_c},\qquad
//! \mathrm{col} = \frac{u - h_x}{p} + \frac{N_x - 1}{2},
//! ```
//! with `f` the focal length, `p` the pixel pitch, `N_x` the number of columns and `h_x` the
//! sensor shift (J. Chen 2011, §1; Paper III for the shifted sensor).
//!
//! # Example
//! ```
//! use imss_core::{Camera, Intrinsics, Pose, World};
//! use imss_core::nalgebra::{Point3, Rotation3, Vector3};
//!
//! let cam = Intrinsics::new(8e-3, 6e-6, 640, 480)?;
//! // A camera 2 m in front of the world origin, looking back at it.
//! let world_to_cam: Pose<World, Camera> =
//!     Pose::new(Rotation3::identity(), Vector3::new(0.0, 0.0, 2.0))?;
//! let pc = world_to_cam.transform(&Point3::new(0.1, 0.0, 0.0));
//! assert!((cam.focal_length() * pc.x / pc.z - 4e-4).abs() < 1e-15);
//! # Ok::<(), imss_core::Error>(())
//! ```
//!
//! Poses compose only in the right order:
//! ```compile_fail
//! use imss_core::{Camera, Pose, Rig, World};
//! let a: Pose<World, Rig> = Pose::identity();
//! let b: Pose<Rig, Camera> = Pose::identity();
//! let wrong = a * b; // World→Rig after Rig→Camera does not type-check
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    aabb::Aabb,
    camera::{ImagePoint, Intrinsics, PixelIndex, PixelPoint},
    checked::{Checked, Validate},
    error::{Error, Result, Shown, check},
    frame::{Camera, Frame, Left, Pose, Rectified, Rig, Right, World},
    gaussian::{Gaussian, validate_covariance},
    image::GrayImage,
    measurement::{Identity, PositionMeasurement, ReaderId, RssReading, SensorId, TagId},
    model::{LinearMeasurement, MeasurementModel, MotionModel},
    truth::{GroundTruth, TargetId, TruthStep, TruthTarget},
};
pub use nalgebra;

mod aabb;
mod camera;
mod checked;
mod error;
mod frame;
mod gaussian;
mod image;
mod measurement;
mod model;
pub mod stats;
mod truth;

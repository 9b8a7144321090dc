//! Coordinate frames and rigid poses that cannot be composed the wrong way round.
//!
//! A [`Pose<A, B>`] maps coordinates expressed in frame `A` to frame `B`:
//! `$x_B = R\,x_A + t$`. Poses compose like functions, so `b_to_c * a_to_b` is an
//! `A → C` pose and `a_to_b * b_to_c` does not compile.

use core::fmt;
use core::marker::PhantomData;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// A named coordinate frame, used only as a type-level tag.
pub trait Frame: Copy + Default + fmt::Debug + Send + Sync + 'static {
    /// A short name for messages and serialised data.
    const NAME: &'static str;
}

macro_rules! frames {
    ($($(#[$doc:meta])* $name:ident = $text:literal;)*) => {$(
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
        pub struct $name;
        impl Frame for $name {
            const NAME: &'static str = $text;
        }
    )*};
}

frames! {
    /// The room (activity space): metres, `z` up for planning, any right-handed convention.
    World = "world";
    /// A stereo rig: origin at the baseline midpoint, `x` along the baseline (left to right),
    /// `y` down, `z` forward (the depth axis).
    Rig = "rig";
    /// A camera: origin at the lens centre, `x` right, `y` down, `z` along the optical axis.
    Camera = "camera";
    /// The left camera of a stereo pair.
    Left = "left";
    /// The right camera of a stereo pair.
    Right = "right";
    /// A rectified camera (rotated so that epipolar lines are image rows).
    Rectified = "rectified";
}

/// A rigid transformation from frame `A` to frame `B`.
#[derive(Serialize, Deserialize)]
#[serde(try_from = "PoseRepr", into = "PoseRepr", bound = "")]
pub struct Pose<A: Frame, B: Frame> {
    iso: Isometry3<f64>,
    #[serde(skip)]
    _frames: PhantomData<fn(A) -> B>,
}

impl<A: Frame, B: Frame> Pose<A, B> {
    /// The identity: frames `A` and `B` coincide.
    pub fn identity() -> Self {
        Self::from_isometry_unchecked(Isometry3::identity())
    }

    /// A pose from a rotation and a translation, `$x_B = R x_A + t$`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] if any entry is NaN or infinite.
    pub fn new(rotation: Rotation3<f64>, translation: Vector3<f64>) -> Result<Self> {
        check::all_finite("pose.rotation", rotation.matrix().iter())?;
        check::all_finite("pose.translation", translation.iter())?;
        Ok(Self::from_isometry_unchecked(Isometry3::from_parts(
            Translation3::from(translation),
            UnitQuaternion::from_rotation_matrix(&rotation),
        )))
    }

    /// A pose from an `nalgebra` isometry.
    ///
    /// # Errors
    /// [`Error::NonFinite`] if any entry is NaN or infinite.
    pub fn from_isometry(iso: Isometry3<f64>) -> Result<Self> {
        check::all_finite("pose.rotation", iso.rotation.coords.iter())?;
        check::all_finite("pose.translation", iso.translation.vector.iter())?;
        Ok(Self::from_isometry_unchecked(iso))
    }

    /// The pose of a camera-like frame `B` placed at `centre` (in `A`) whose rows of `R` are the
    /// axes of `B` expressed in `A`: `$x_B = R (x_A - C)$`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite input.
    pub fn from_centre(rotation: Rotation3<f64>, centre: Point3<f64>) -> Result<Self> {
        check::all_finite("pose.centre", centre.coords.iter())?;
        let t = -(rotation * centre.coords);
        Self::new(rotation, t)
    }

    fn from_isometry_unchecked(iso: Isometry3<f64>) -> Self {
        Self { iso, _frames: PhantomData }
    }

    /// The underlying isometry.
    pub fn isometry(&self) -> &Isometry3<f64> {
        &self.iso
    }

    /// The rotation `R` of `$x_B = R x_A + t$`.
    pub fn rotation(&self) -> Rotation3<f64> {
        self.iso.rotation.to_rotation_matrix()
    }

    /// The translation `t` of `$x_B = R x_A + t$`.
    pub fn translation(&self) -> Vector3<f64> {
        self.iso.translation.vector
    }

    /// The origin of frame `B` expressed in frame `A` (a camera's centre in the world).
    pub fn origin_of_target(&self) -> Point3<f64> {
        self.iso.inverse_transform_point(&Point3::origin())
    }

    /// The inverse pose, `B → A`.
    pub fn inverse(&self) -> Pose<B, A> {
        Pose::from_isometry_unchecked(self.iso.inverse())
    }

    /// Maps a point from `A` to `B`.
    pub fn transform(&self, p: &Point3<f64>) -> Point3<f64> {
        self.iso.transform_point(p)
    }

    /// Maps a direction (free vector) from `A` to `B`.
    pub fn transform_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.iso.transform_vector(v)
    }

    /// The same transformation read between two other frames. Use it to re-tag a generic
    /// camera pose as `Left` or `Right`.
    pub fn retag<C: Frame, D: Frame>(&self) -> Pose<C, D> {
        Pose::from_isometry_unchecked(self.iso)
    }
}

impl<A: Frame, B: Frame, C: Frame> core::ops::Mul<Pose<A, B>> for Pose<B, C> {
    type Output = Pose<A, C>;
    fn mul(self, rhs: Pose<A, B>) -> Pose<A, C> {
        Pose::from_isometry_unchecked(self.iso * rhs.iso)
    }
}

impl<A: Frame, B: Frame> Clone for Pose<A, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<A: Frame, B: Frame> Copy for Pose<A, B> {}

impl<A: Frame, B: Frame> PartialEq for Pose<A, B> {
    fn eq(&self, other: &Self) -> bool {
        self.iso == other.iso
    }
}

impl<A: Frame, B: Frame> fmt::Debug for Pose<A, B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Pose")
            .field("from", &A::NAME)
            .field("to", &B::NAME)
            .field("rotation", &self.iso.rotation.scaled_axis())
            .field("translation", &self.iso.translation.vector)
            .finish()
    }
}

/// The serialised form of a pose: a rotation vector (axis times angle, radians) and a
/// translation (metres), `$x_B = R x_A + t$`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseRepr {
    rotation: [f64; 3],
    translation: [f64; 3],
}

impl<A: Frame, B: Frame> TryFrom<PoseRepr> for Pose<A, B> {
    type Error = Error;
    fn try_from(r: PoseRepr) -> Result<Self> {
        check::all_finite("pose.rotation", r.rotation.iter())?;
        let rot = Rotation3::from_scaled_axis(Vector3::from(r.rotation));
        Self::new(rot, Vector3::from(r.translation))
    }
}

impl<A: Frame, B: Frame> From<Pose<A, B>> for PoseRepr {
    fn from(p: Pose<A, B>) -> Self {
        Self { rotation: p.iso.rotation.scaled_axis().into(), translation: p.iso.translation.vector.into() }
    }
}

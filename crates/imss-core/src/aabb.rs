//! Axis-aligned boxes: a room, an obstacle, a volume of interest.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// An axis-aligned box `$[lo, hi]$` (m), `hi` above `lo` on every axis: a room, a piece of
/// furniture that occludes, the volume over which a pair's common field of view is measured.
///
/// Deserialised as `{"lo": [x, y, z], "hi": [x, y, z]}`, through the same checks as
/// [`Aabb::new`].
///
/// # Example
/// ```
/// use imss_core::Aabb;
/// use imss_core::nalgebra::Point3;
///
/// let bed = Aabb::new(Point3::new(0.0, 3.9, 0.0), Point3::new(2.0, 5.0, 0.6))?;
/// assert!(bed.contains(&Point3::new(1.0, 4.0, 0.3)));
/// // A camera's ray over the bed to a person beyond it is not blocked; one through it is.
/// let (camera, person) = (Point3::new(1.0, 0.0, 2.5), Point3::new(1.0, 6.0, 1.0));
/// assert!(!bed.blocks(&camera, &person));
/// assert!(bed.blocks(&Point3::new(1.0, 3.0, 0.3), &Point3::new(1.0, 6.0, 0.3)));
/// # Ok::<(), imss_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AabbRepr", into = "AabbRepr")]
pub struct Aabb {
    lo: Point3<f64>,
    hi: Point3<f64>,
}

impl Aabb {
    /// The box between two corners.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite corner; [`Error::NonPositive`] (field
    /// `box.extent`) when `hi` is not above `lo` on every axis.
    pub fn new(lo: Point3<f64>, hi: Point3<f64>) -> Result<Self> {
        check::all_finite("box.lo", lo.coords.iter())?;
        check::all_finite("box.hi", hi.coords.iter())?;
        for i in 0..3 {
            check::positive("box.extent", hi[i] - lo[i])?;
        }
        Ok(Self { lo, hi })
    }

    /// The lower corner.
    pub fn lo(&self) -> Point3<f64> {
        self.lo
    }

    /// The upper corner.
    pub fn hi(&self) -> Point3<f64> {
        self.hi
    }

    /// The edge lengths `hi − lo`.
    pub fn extent(&self) -> Vector3<f64> {
        self.hi - self.lo
    }

    /// Whether `p` lies inside or on the box (within 1 nm).
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.lo[i] - 1e-9 && p[i] <= self.hi[i] + 1e-9)
    }

    /// Whether the open segment from `a` to `b` passes through the box's interior (the slab
    /// test, its ends excluded so that a point on a face does not occlude itself).
    pub fn blocks(&self, a: &Point3<f64>, b: &Point3<f64>) -> bool {
        let d: Vector3<f64> = b - a;
        let (mut t0, mut t1) = (1e-6, 1.0 - 1e-6);
        for i in 0..3 {
            if d[i].abs() < 1e-15 {
                if a[i] <= self.lo[i] || a[i] >= self.hi[i] {
                    return false;
                }
            } else {
                let (mut u, mut v) = ((self.lo[i] - a[i]) / d[i], (self.hi[i] - a[i]) / d[i]);
                if u > v {
                    std::mem::swap(&mut u, &mut v);
                }
                t0 = f64::max(t0, u);
                t1 = f64::min(t1, v);
                if t0 >= t1 {
                    return false;
                }
            }
        }
        true
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AabbRepr {
    lo: Point3<f64>,
    hi: Point3<f64>,
}

impl TryFrom<AabbRepr> for Aabb {
    type Error = Error;
    fn try_from(r: AabbRepr) -> Result<Self> {
        Self::new(r.lo, r.hi)
    }
}

impl From<Aabb> for AabbRepr {
    fn from(b: Aabb) -> Self {
        Self { lo: b.lo, hi: b.hi }
    }
}

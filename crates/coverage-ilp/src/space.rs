//! The activity space: a room (box) with occluding obstacles (boxes), `z` up.

use imss_core::check;
use imss_core::nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// An axis-aligned box `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cuboid {
    /// Lower corner.
    pub lo: Point3<f64>,
    /// Upper corner.
    pub hi: Point3<f64>,
}

impl Cuboid {
    /// A box between two corners.
    ///
    /// # Errors
    /// Non-finite corners; an extent that is not positive on every axis.
    pub fn new(lo: Point3<f64>, hi: Point3<f64>) -> Result<Self> {
        check::all_finite("box.lo", lo.coords.iter())?;
        check::all_finite("box.hi", hi.coords.iter())?;
        for i in 0..3 {
            check::positive("box.extent", hi[i] - lo[i])?;
        }
        Ok(Self { lo, hi })
    }

    /// Whether `p` lies inside or on the box.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.lo[i] - 1e-9 && p[i] <= self.hi[i] + 1e-9)
    }

    /// Whether the open segment from `a` to `b` passes through the box's interior (slab test,
    /// ends excluded so a point on a face does not occlude itself).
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

/// A room with obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Space {
    /// The room, `[0, size]`.
    pub room: Cuboid,
    /// Occluding obstacles inside it.
    pub obstacles: Vec<Cuboid>,
}

impl Space {
    /// A room of `size` (m) with its corner at the origin.
    ///
    /// # Errors
    /// A zero or negative extent (an empty room).
    pub fn new(size: Vector3<f64>, obstacles: Vec<Cuboid>) -> Result<Self> {
        Ok(Self { room: Cuboid::new(Point3::origin(), Point3::from(size))?, obstacles })
    }

    /// Whether the segment `a → b` is free of obstacles.
    pub fn clear(&self, a: &Point3<f64>, b: &Point3<f64>) -> bool {
        !self.obstacles.iter().any(|o| o.blocks(a, b))
    }

    /// Checks that a point lies in the room.
    ///
    /// # Errors
    /// [`Error::OutsideRoom`].
    pub fn check_inside(&self, index: usize, p: &Point3<f64>) -> Result<()> {
        if self.room.contains(p) { Ok(()) } else { Err(Error::OutsideRoom { index, x: p.x, y: p.y, z: p.z }) }
    }
}

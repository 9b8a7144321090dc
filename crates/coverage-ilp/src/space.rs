//! The activity space: a room (box) with occluding obstacles (boxes), `z` up.

use imss_core::Aabb;
use imss_core::nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A room with obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Space {
    /// The room, `[0, size]`.
    pub room: Aabb,
    /// Occluding obstacles inside it.
    pub obstacles: Vec<Aabb>,
}

impl Space {
    /// A room of `size` (m) with its corner at the origin.
    ///
    /// # Errors
    /// A zero or negative extent (an empty room).
    pub fn new(size: Vector3<f64>, obstacles: Vec<Aabb>) -> Result<Self> {
        Ok(Self { room: Aabb::new(Point3::origin(), Point3::from(size))?, obstacles })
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

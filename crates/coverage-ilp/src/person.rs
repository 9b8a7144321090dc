//! The person as a tetrahedron (Papers V and VI): a triangular base on the floor and an apex at
//! head height; its three upward faces must be seen.

use imss_core::check;
use imss_core::nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// What must be seen of a person.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TargetKind {
    /// The three upward faces (centroid and outward normal): seen when facing the camera.
    Faces,
    /// The four vertices.
    Vertices,
}

/// A point to be covered, with the outward normal of its face when it is one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// Where it is.
    pub point: Point3<f64>,
    /// The outward unit normal of its face (`None` for a vertex).
    pub normal: Option<Vector3<f64>>,
    /// The person position it belongs to.
    pub position: usize,
}

/// Tetrahedron dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tetrahedron {
    /// Circumradius of the base triangle (m).
    pub base_radius: f64,
    /// Apex height (m).
    pub height: f64,
}

impl Tetrahedron {
    /// A tetrahedron.
    ///
    /// # Errors
    /// Non-positive dimensions.
    pub fn new(base_radius: f64, height: f64) -> Result<Self> {
        check::positive("base_radius", base_radius)?;
        check::positive("height", height)?;
        Ok(Self { base_radius, height })
    }

    /// The four vertices of a person at `(x, y)` facing `heading` (radians): three on the floor,
    /// the apex above the centre.
    pub fn vertices(&self, x: f64, y: f64, heading: f64) -> [Point3<f64>; 4] {
        let v = |k: f64| {
            let a = heading + k * 2.0 * std::f64::consts::PI / 3.0;
            Point3::new(x + self.base_radius * a.cos(), y + self.base_radius * a.sin(), 0.0)
        };
        [v(0.0), v(1.0), v(2.0), Point3::new(x, y, self.height)]
    }

    /// The targets of a person at `(x, y)` with `heading`, tagged with `position`.
    pub fn targets(&self, x: f64, y: f64, heading: f64, kind: TargetKind, position: usize) -> Vec<Target> {
        let vs = self.vertices(x, y, heading);
        match kind {
            TargetKind::Vertices => vs.iter().map(|p| Target { point: *p, normal: None, position }).collect(),
            TargetKind::Faces => {
                let inner = Point3::from((vs[0].coords + vs[1].coords + vs[2].coords + vs[3].coords) / 4.0);
                (0..3)
                    .map(|k| {
                        let (a, b, apex) = (vs[k], vs[(k + 1) % 3], vs[3]);
                        let g = Point3::from((a.coords + b.coords + apex.coords) / 3.0);
                        let mut n = (b - a).cross(&(apex - a)).normalize();
                        if n.dot(&(g - inner)) < 0.0 {
                            n = -n;
                        }
                        Target { point: g, normal: Some(n), position }
                    })
                    .collect()
            }
        }
    }
}

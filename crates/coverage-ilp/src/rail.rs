//! The rail: a track around the upper walls carrying the cameras (thesis Fig. 1.3), with mounts
//! every `Δ`, a set of pan offsets from the wall's inward normal and a set of tilts; stereo
//! candidates are two mounts on one wall with a baseline in `$[B_{min}, B_{max}]$` and the same
//! pan and tilt (a parallel pair).

use imss_core::check;
use imss_core::nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::camera::CameraPose;
use crate::error::{Error, Result};
use crate::space::Space;

/// One mount point on the rail.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mount {
    /// Index of the wall (0: y = 0, 1: x = max, 2: y = max, 3: x = 0).
    pub wall: usize,
    /// Position (m).
    pub position: Point3<f64>,
    /// Azimuth of the wall's inward normal (radians).
    pub inward: f64,
    /// Arc length along the rail loop (m), counter-clockwise seen from above, from the corner
    /// `(inset, inset)`.
    pub arc: f64,
}

/// The rail and the poses a camera may take on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rail {
    /// Height of the rail (m).
    pub height: f64,
    /// Mount spacing `Δ` (m).
    pub spacing: f64,
    /// Distance of the rail from the walls (m).
    pub inset: f64,
    /// Pan offsets from the inward normal (radians).
    pub pans: Vec<f64>,
    /// Tilts (radians, negative looks down).
    pub tilts: Vec<f64>,
}

impl Rail {
    /// The mounts along all four walls, every `spacing`, corners excluded.
    ///
    /// # Errors
    /// A non-positive spacing; a rail height outside the room; empty pan or tilt sets.
    pub fn mounts(&self, space: &Space) -> Result<Vec<Mount>> {
        check::positive("rail.spacing", self.spacing)?;
        check::non_negative("rail.inset", self.inset)?;
        check::non_empty("rail.pans", &self.pans)?;
        check::non_empty("rail.tilts", &self.tilts)?;
        let (w, d, h) = (space.room.hi().x, space.room.hi().y, space.room.hi().z);
        check::in_range("rail.height", self.height, 0.0, h)?;
        let (i, z) = (self.inset, self.height);
        let along = |len: f64| -> Vec<f64> {
            let n = ((len - 2.0 * i) / self.spacing).floor() as usize;
            (1..=n).map(|k| i + k as f64 * self.spacing).filter(|s| *s < len - i - 1e-9).collect()
        };
        let pi = std::f64::consts::PI;
        let (lw, ld) = (w - 2.0 * i, d - 2.0 * i);
        let mut out = Vec::new();
        for s in along(w) {
            out.push(Mount { wall: 0, position: Point3::new(s, i, z), inward: pi / 2.0, arc: s - i });
        }
        for s in along(d) {
            out.push(Mount { wall: 1, position: Point3::new(w - i, s, z), inward: pi, arc: lw + s - i });
        }
        for s in along(w) {
            out.push(Mount {
                wall: 2,
                position: Point3::new(w - s, d - i, z),
                inward: -pi / 2.0,
                arc: lw + ld + s - i,
            });
        }
        for s in along(d) {
            out.push(Mount { wall: 3, position: Point3::new(i, d - s, z), inward: 0.0, arc: 2.0 * lw + ld + s - i });
        }
        Ok(out)
    }

    /// The length of the rail loop in `space` (m).
    pub fn loop_length(&self, space: &Space) -> f64 {
        2.0 * (space.room.hi().x + space.room.hi().y) - 8.0 * self.inset
    }

    /// The distance along the rail between two mounts (the shorter way round the loop).
    pub fn distance(&self, space: &Space, a: &Mount, b: &Mount) -> f64 {
        let l = self.loop_length(space);
        let d = (a.arc - b.arc).abs() % l;
        d.min(l - d)
    }
}

/// A stereo candidate: two mounts on one wall, one shared pan and tilt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StereoCandidate {
    /// The left and right mounts (indices into the mount list).
    pub mounts: (usize, usize),
    /// The two camera poses.
    pub poses: (CameraPose, CameraPose),
    /// The baseline (m).
    pub baseline: f64,
}

/// Every admissible stereo candidate (the greedy enumeration of Paper V): mounts on the same
/// wall with a baseline in `[b_min, b_max]`, for every pan and tilt of the rail.
///
/// # Errors
/// `b_min > b_max` ([`Error::InvertedRange`]); non-positive or non-finite baselines.
pub fn candidates(mounts: &[Mount], rail: &Rail, b_min: f64, b_max: f64) -> Result<Vec<StereoCandidate>> {
    check::positive("b_min", b_min)?;
    check::positive("b_max", b_max)?;
    if b_min > b_max {
        return Err(Error::InvertedRange { field: "baseline", min: b_min, max: b_max });
    }
    let mut out = Vec::new();
    for (a, ma) in mounts.iter().enumerate() {
        for (b, mb) in mounts.iter().enumerate().skip(a + 1) {
            if ma.wall != mb.wall {
                continue;
            }
            let base: Vector3<f64> = mb.position - ma.position;
            let len = base.norm();
            if len < b_min - 1e-9 || len > b_max + 1e-9 {
                continue;
            }
            for &pan in &rail.pans {
                for &tilt in &rail.tilts {
                    let az = ma.inward + pan;
                    // Order the cameras so that the right one lies to the right of the axis.
                    let right = Vector3::new(az.sin(), -az.cos(), 0.0);
                    let (l, r) = if base.dot(&right) >= 0.0 { ((a, ma), (b, mb)) } else { ((b, mb), (a, ma)) };
                    let pose = |m: &Mount| CameraPose { position: m.position, pan: az, tilt };
                    out.push(StereoCandidate { mounts: (l.0, r.0), poses: (pose(l.1), pose(r.1)), baseline: len });
                }
            }
        }
    }
    Ok(out)
}

//! The rail: a track around the upper walls carrying the cameras (thesis Fig. 1.3), with mounts
//! every `Δ`, a set of pan offsets, a set of tilts and a set of vergences; stereo candidates are
//! two mounts with a baseline in `$[B_{min}, B_{max}]$`, on one wall or (where the rail allows
//! it) on two adjacent walls across a corner (Paper VI's mixed-wall pairs).
//!
//! A pair's azimuth `$\psi_0$` is the horizontal normal of its baseline pointing into the room
//! (for a pair on one wall, the wall's inward normal); with pan offset `$\phi$` and vergence `$v$`
//! the left camera looks along `$\psi_0 + \phi - v/2$` and the right one along
//! `$\psi_0 + \phi + v/2$`: each turned by half the vergence towards the other, so that their axes
//! cross in front of the pair (`$v = 0$`: a parallel pair, Paper V; `$v > 0$`: a convergent pair,
//! Papers I and V).

use imss_core::check;
use imss_core::nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::camera::{CameraModel, CameraPose, Frustum};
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
#[serde(deny_unknown_fields)]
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
    /// Vergences of a pair (radians, in `[0, π/2)`; 0 is a parallel pair). Absent from a file:
    /// parallel pairs only.
    #[serde(default = "parallel")]
    pub vergences: Vec<f64>,
    /// Whether a pair may hang on two adjacent walls, across a corner (absent: no).
    #[serde(default)]
    pub corners: bool,
}

/// The vergences of a rail without any: parallel pairs only.
fn parallel() -> Vec<f64> {
    vec![0.0]
}

impl Rail {
    /// The mounts along all four walls, every `spacing`, corners excluded.
    ///
    /// # Errors
    /// A non-positive spacing; a rail height outside the room; empty pan, tilt or vergence
    /// sets; a pan, tilt or vergence that is not finite; a vergence outside `[0, π/2)`.
    pub fn mounts(&self, space: &Space) -> Result<Vec<Mount>> {
        self.check()?;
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

    /// Checks the spacing, inset and angle sets.
    fn check(&self) -> Result<()> {
        check::positive("rail.spacing", self.spacing)?;
        check::non_negative("rail.inset", self.inset)?;
        check::non_empty("rail.pans", &self.pans)?;
        check::non_empty("rail.tilts", &self.tilts)?;
        check::non_empty("rail.vergences", &self.vergences)?;
        check::all_finite("rail.pans", self.pans.iter())?;
        check::all_finite("rail.tilts", self.tilts.iter())?;
        for &v in &self.vergences {
            check::in_range("rail.vergences", v, 0.0, std::f64::consts::FRAC_PI_2 - 1e-6)?;
        }
        Ok(())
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

/// A stereo candidate: two mounts, a lens, and the two cameras' poses (one tilt, azimuths
/// apart by the vergence).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StereoCandidate {
    /// The left and right mounts (indices into the mount list).
    pub mounts: (usize, usize),
    /// The two camera poses.
    pub poses: (CameraPose, CameraPose),
    /// The baseline (m).
    pub baseline: f64,
    /// The vergence: the right camera's pan minus the left one's (radians, 0 for a parallel
    /// pair).
    #[serde(default)]
    pub vergence: f64,
    /// The lens both cameras carry (an index into [`Planner::models`](crate::Planner::models);
    /// 0 for a planner without a lens set).
    #[serde(default)]
    pub lens: usize,
}

impl StereoCandidate {
    /// The view tests of the two cameras under `model` (see [`Frustum`]), made once for many
    /// points.
    pub fn frustums(&self, model: &CameraModel) -> [Frustum; 2] {
        [self.poses.0.frustum(model), self.poses.1.frustum(model)]
    }

    /// Whether the two cameras hang on different walls (of `mounts`, the list the candidate
    /// indexes; false for mounts it does not have).
    pub fn across_corner(&self, mounts: &[Mount]) -> bool {
        mounts.get(self.mounts.0).zip(mounts.get(self.mounts.1)).is_some_and(|(a, b)| a.wall != b.wall)
    }
}

/// Whether walls `a` and `b` meet at a corner.
fn adjacent(a: usize, b: usize) -> bool {
    (a + 1) % 4 == b || (b + 1) % 4 == a
}

/// Every admissible stereo candidate (the greedy enumeration of Paper V): mounts with a
/// baseline in `[b_min, b_max]` on one wall (or on adjacent walls, when `rail.corners`), for
/// every pan, tilt and vergence of the rail and each of `lenses` lenses (at least one).
///
/// # Errors
/// `b_min > b_max` ([`Error::InvertedRange`]); non-positive or non-finite baselines; an invalid
/// rail (as [`Rail::mounts`]).
pub fn candidates(
    mounts: &[Mount],
    rail: &Rail,
    b_min: f64,
    b_max: f64,
    lenses: usize,
) -> Result<Vec<StereoCandidate>> {
    check::positive("b_min", b_min)?;
    check::positive("b_max", b_max)?;
    if b_min > b_max {
        return Err(Error::InvertedRange { field: "baseline", min: b_min, max: b_max });
    }
    rail.check()?;
    let mut out = Vec::new();
    for (a, ma) in mounts.iter().enumerate() {
        for (b, mb) in mounts.iter().enumerate().skip(a + 1) {
            if ma.wall != mb.wall && !(rail.corners && adjacent(ma.wall, mb.wall)) {
                continue;
            }
            let base: Vector3<f64> = mb.position - ma.position;
            let len = base.norm();
            if len < b_min - 1e-9 || len > b_max + 1e-9 {
                continue;
            }
            // The baseline's horizontal normal on the room's side of both mounts.
            let inwards = Vector3::new(ma.inward.cos() + mb.inward.cos(), ma.inward.sin() + mb.inward.sin(), 0.0);
            let normal = Vector3::new(-base.y, base.x, 0.0);
            let normal = if normal.dot(&inwards) >= 0.0 { normal } else { -normal };
            let psi = normal.y.atan2(normal.x);
            for &pan in &rail.pans {
                let az = psi + pan;
                // Order the cameras so that the right one lies to the right of the axis.
                let right = Vector3::new(az.sin(), -az.cos(), 0.0);
                let (l, r) = if base.dot(&right) >= 0.0 { ((a, ma), (b, mb)) } else { ((b, mb), (a, ma)) };
                for &tilt in &rail.tilts {
                    for &vergence in &rail.vergences {
                        let pose = |m: &Mount, pan: f64| CameraPose { position: m.position, pan, tilt };
                        let poses = (pose(l.1, az - vergence / 2.0), pose(r.1, az + vergence / 2.0));
                        for lens in 0..lenses.max(1) {
                            out.push(StereoCandidate { mounts: (l.0, r.0), poses, baseline: len, vergence, lens });
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

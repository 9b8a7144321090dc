//! The stereo pairs in the loop: each planned candidate becomes a parallel pair of
//! `stereo-geom` in its own rig frame (origin at the baseline midpoint, the cameras' shared
//! axes), and a person's feature point is detected by projecting it into both cameras,
//! quantising to pixels and triangulating the pixel centres — or, with dithering, by the
//! four-step procedure of `dither-depth` over four sub-pixel sensor shifts. Each detection
//! carries its covariance: the quantisation covariance of the pair (pixel variance
//! `$p^2/12$`, or `$p^2/48$` with the dither's halved step) plus the feature's own jitter.

use coverage_ilp::{CameraModel, Space, StereoCandidate, Target};
use dither_depth::{Actuation, Dither, DitherPlan};
use imss_core::nalgebra::{Matrix2, Matrix3, Point3, Vector2, Vector3};
use imss_core::{Intrinsics, PositionMeasurement, SensorId};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use stereo_geom::StereoPair;

use crate::error::Result;
use crate::scenario::ZoneSpec;

/// What one pair can see: the geometry the tracker's detection model needs (no randomness).
#[derive(Debug, Clone)]
pub struct View {
    /// The planned candidate.
    pub candidate: StereoCandidate,
    /// The pair in its rig frame.
    pub pair: StereoPair,
    /// Rig origin in the world (the baseline midpoint).
    pub centre: Point3<f64>,
    /// World-to-rig rotation (rows: the rig's x, y, z axes in the world).
    pub rotation: Matrix3<f64>,
    /// The camera model.
    pub model: CameraModel,
    /// The room.
    pub space: Space,
    /// Masked floor areas.
    pub zones: Vec<ZoneSpec>,
}

impl View {
    /// The view of a planned candidate.
    ///
    /// # Errors
    /// A degenerate baseline.
    pub fn new(
        candidate: StereoCandidate,
        intrinsics: Intrinsics,
        model: CameraModel,
        space: Space,
        zones: Vec<ZoneSpec>,
    ) -> Result<Self> {
        let (x, y, z) = candidate.poses.0.axes();
        let rotation = Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]);
        let centre = Point3::from((candidate.poses.0.position.coords + candidate.poses.1.position.coords) / 2.0);
        let baseline = (candidate.poses.1.position - candidate.poses.0.position).dot(&x);
        let pair = StereoPair::parallel(intrinsics, baseline)?;
        Ok(Self { candidate, pair, centre, rotation, model, space, zones })
    }

    /// World to rig coordinates.
    pub fn to_rig(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * (p - self.centre))
    }

    /// Rig to world coordinates.
    pub fn to_world(&self, q: &Point3<f64>) -> Point3<f64> {
        self.centre + self.rotation.transpose() * q.coords
    }

    /// Whether both cameras see the world point `p`: in the field of view and range,
    /// unoccluded, on both sensors, and outside every privacy zone.
    pub fn sees(&self, p: &Point3<f64>) -> bool {
        if self.zones.iter().any(|z| z.contains(p.x, p.y)) {
            return false;
        }
        let t = Target { point: *p, normal: None, position: 0 };
        self.candidate.poses.0.sees(&self.model, &t, &self.space)
            && self.candidate.poses.1.sees(&self.model, &t, &self.space)
            && matches!(self.pair.quantise(&self.to_rig(p)), Ok(Some(_)))
    }
}

/// Whether the pairs dither (Papers II, III): four image pairs with sub-pixel sensor shifts
/// per detection, halving the depth quantisation step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dithering {
    /// One image pair per detection.
    #[default]
    Off,
    /// The four-step dither of `dither-depth`, by sensor shift.
    On,
}

/// A pair of the loop: its view and, when dithering, the dither procedure.
#[derive(Debug, Clone)]
pub struct CameraPair {
    /// The geometry.
    pub view: View,
    dither: Option<Dither>,
}

/// A stereo pair's detection and what it tells about the detector's accuracy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoDetection {
    /// The floor-plane measurement for the tracker.
    pub measurement: PositionMeasurement<2>,
    /// The triangulated point (world).
    pub point: Point3<f64>,
    /// Its depth error along the pair's axis against the true feature point (m).
    pub depth_error: f64,
}

impl CameraPair {
    /// A pair, dithered or not.
    ///
    /// # Errors
    /// The dither plan rejected for this pair.
    pub fn new(view: View, dithering: Dithering) -> Result<Self> {
        let dither = match dithering {
            Dithering::On => Some(Dither::new(view.pair, DitherPlan::four_pairs(), Actuation::SensorShift)?),
            Dithering::Off => None,
        };
        Ok(Self { view, dither })
    }

    /// Whether the pair dithers.
    pub fn dithers(&self) -> bool {
        self.dither.is_some()
    }

    /// Detects the feature at world point `p` (the caller has checked visibility and drawn the
    /// detection): jitter, projection, quantisation, triangulation (or the four dithered
    /// steps), and the covariance; the measurement is stamped with `time` and `sensor`. `None`
    /// when the jittered point falls off a sensor.
    ///
    /// # Errors
    /// A non-finite point or time.
    pub fn detect<R: Rng + ?Sized>(
        &self,
        time: f64,
        sensor: SensorId,
        p: &Point3<f64>,
        jitter: f64,
        rng: &mut R,
    ) -> Result<Option<StereoDetection>> {
        let v = &self.view;
        let feature = if jitter > 0.0 {
            let n =
                Normal::new(0.0, jitter).map_err(|e| crate::Error::invalid("cameras.feature_noise", e.to_string()))?;
            p + Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng))
        } else {
            *p
        };
        let q = v.to_rig(&feature);
        let pitch = v.pair.left().pixel_pitch();
        let (rig, var) = match &self.dither {
            None => {
                let Some(px) = v.pair.quantise(&q)? else { return Ok(None) };
                let Some(t) = v.pair.triangulate(&v.pair.pixel_centres(&px))? else { return Ok(None) };
                (t, pitch * pitch / 12.0)
            }
            Some(d) => match d.estimate_point(&q) {
                Ok(step) => {
                    // The rough point's lateral coordinates scale with depth along its ray.
                    let Some(px) = v.pair.quantise(&q)? else { return Ok(None) };
                    let Some(rough) = v.pair.triangulate(&v.pair.pixel_centres(&px))? else { return Ok(None) };
                    let z = step.estimate.depth();
                    (Point3::new(rough.x * z / rough.z, rough.y * z / rough.z, z), pitch * pitch / 48.0)
                }
                Err(_) => return Ok(None),
            },
        };
        let Some(cov) = v.pair.triangulation_covariance(&rig, var, var)? else { return Ok(None) };
        let world = v.to_world(&rig);
        let rt = v.rotation.transpose();
        let cw = rt * cov * v.rotation + Matrix3::identity() * (jitter * jitter);
        let off = 0.5 * (cw[(0, 1)] + cw[(1, 0)]);
        let r = Matrix2::new(cw[(0, 0)], off, off, cw[(1, 1)]);
        if r.cholesky().is_none() {
            return Ok(None);
        }
        Ok(Some(StereoDetection {
            measurement: PositionMeasurement::from_parts(time, sensor, Vector2::new(world.x, world.y), r)?,
            point: world,
            depth_error: rig.z - v.to_rig(p).z,
        }))
    }
}

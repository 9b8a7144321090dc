//! The stereo pairs in the loop: each planned candidate becomes a parallel pair of
//! `stereo-geom` in its own rig frame (origin at the baseline midpoint, the cameras' shared
//! axes), and a person's feature point is detected by projecting it into both cameras,
//! quantising to pixels and triangulating the pixel centres — or, with dithering, by the
//! four-step procedure of `dither-depth` over four sub-pixel sensor shifts. Each detection
//! carries its covariance: the quantisation covariance of the pair (pixel variance
//! `$p^2/12$`, or `$p^2/48$` with the dither's halved step) plus the feature's own jitter.

use coverage_ilp::{CameraModel, Frustum, Space, StereoCandidate, Target};
use dither_depth::{Actuation, Dither, DitherPlan};
use imss_core::nalgebra::{DMatrix, DVector, Matrix3, Point3, Rotation3, Vector2, Vector3};
use imss_core::{Intrinsics, PositionMeasurement, SensorId};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use stereo_geom::StereoPair;

use crate::error::Result;
use crate::scenario::ZoneSpec;
use crate::world::{ErrorBudget, PoseError, floor_block};

/// What the world does at one detection beyond the pair's model (see [`crate::WorldSpec`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Imaging {
    /// The feature's jitter about the torso point (m).
    pub(crate) jitter: f64,
    /// The image-location noise in each camera (pixels).
    pub(crate) pixel_noise: f64,
    /// The reported point's offset towards the pair (m).
    pub(crate) torso_offset: f64,
    /// The pair's calibration error.
    pub(crate) error: PoseError,
}

impl Imaging {
    /// The point model: jitter only.
    pub(crate) fn ideal(jitter: f64) -> Self {
        Self { jitter, pixel_noise: 0.0, torso_offset: 0.0, error: PoseError::none() }
    }
}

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
    /// What the detections' errors are budgeted from beyond the quantisation and the
    /// feature's jitter (zero from [`View::new`]; see [`View::with_budget`]).
    pub budget: ErrorBudget,
}

/// The dimension of a pair's static bias `$\beta$` (see [`View::bias_prior`]).
pub const BIAS_DIM: usize = 8;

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
        Ok(Self { candidate, pair, centre, rotation, model, space, zones, budget: ErrorBudget::default() })
    }

    /// The same view with the detections' errors budgeted by `budget`.
    ///
    /// A detection's error has a random part `$R_r$` (quantisation, pixel noise, jitter), new
    /// every frame, which its covariance carries, and a systematic part that is the same frame
    /// after frame: the pair's calibration error and the body offset. That part is the pair's
    /// static bias `$\beta$` of prior [`View::bias_prior`], entering a detection at floor point
    /// `$z$` through [`View::bias_map`] `$G_z$`; the tracker considers it (Schmidt's consider
    /// filter, `gmphd::GmPhd::update_considering`), so that averaging a pair's detections over
    /// many frames does not average the bias away.
    #[must_use]
    pub fn with_budget(self, budget: ErrorBudget) -> Self {
        Self { budget, ..self }
    }

    /// The prior covariance `$B$` of the pair's static bias
    /// `$\beta = (\delta c, \delta\theta, \delta\psi, o)$`: the rig's shift `$\delta c$`
    /// (m) and turn `$\delta\theta$` (rad) by the calibration's stated accuracy, the right
    /// camera's yaw against the left `$\delta\psi$` (rad, the same accuracy) and the body
    /// offset `$o$` (m) along the horizontal viewing direction; `None` when the budget has no
    /// systematic part.
    pub fn bias_prior(&self) -> Option<DMatrix<f64>> {
        let b = &self.budget;
        let (pos, ang) = (b.calibration.position_m, b.calibration.angle_deg.to_radians());
        let d = [pos, pos, pos, ang, ang, ang, ang, b.body_offset];
        d.iter()
            .any(|v| *v > 0.0)
            .then(|| DMatrix::from_diagonal(&DVector::from_iterator(BIAS_DIM, d.iter().map(|v| v * v))))
    }

    /// The map `$G_z$` (2 × [`BIAS_DIM`]) of the pair's bias into the floor position of a
    /// detection at floor point `z` of a feature at `height`: the rig's shift moves the point
    /// by `$-\delta c$`, its turn by `$r \times \delta\theta$` (`$r$` from the rig's centre
    /// to the point), the right camera's yaw along the viewing ray by the triangulation's
    /// derivative in the right image's column times the focal length, and the body offset along
    /// the horizontal direction to the pair. `None` where the pair cannot triangulate the point.
    ///
    /// # Errors
    /// A non-finite point.
    pub fn bias_map(&self, z: &Vector2<f64>, height: f64) -> Result<Option<DMatrix<f64>>> {
        let p = Point3::new(z.x, z.y, height);
        let r = p - self.centre;
        let mut g = DMatrix::zeros(2, BIAS_DIM);
        g[(0, 0)] = -1.0;
        g[(1, 1)] = -1.0;
        // r × δθ = [r]ₓ δθ, its floor rows.
        g[(0, 3)] = 0.0;
        g[(0, 4)] = -r.z;
        g[(0, 5)] = r.y;
        g[(1, 3)] = r.z;
        g[(1, 4)] = 0.0;
        g[(1, 5)] = -r.x;
        let q = self.to_rig(&p);
        let Some(s) = self.pair.project(&q)? else { return Ok(None) };
        let f = self.pair.right().focal_length();
        // A yaw small enough to stay linear, large enough against rounding.
        let eps = 1e-5;
        let mut moved = s;
        moved.right.u += f * eps;
        let (Some(a), Some(b)) = (self.pair.triangulate(&s)?, self.pair.triangulate(&moved)?) else { return Ok(None) };
        let dq = self.rotation.transpose() * ((b - a) / eps);
        g[(0, 6)] = dq.x;
        g[(1, 6)] = dq.y;
        let toward = Vector2::new(self.centre.x - p.x, self.centre.y - p.y);
        if toward.norm() > 1e-9 {
            let u = toward.normalize();
            g[(0, 7)] = u.x;
            g[(1, 7)] = u.y;
        }
        Ok(Some(g))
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
        self.sees_through(&self.frustums(), p)
    }

    /// The two cameras' view tests with their trigonometry done once, for
    /// [`View::sees_through`] on many points.
    pub fn frustums(&self) -> [Frustum; 2] {
        self.candidate.frustums(&self.model)
    }

    /// [`View::sees`] with the cameras' view tests `frustums` from [`View::frustums`] (the same
    /// decision, bit for bit).
    pub fn sees_through(&self, frustums: &[Frustum; 2], p: &Point3<f64>) -> bool {
        if self.zones.iter().any(|z| z.contains(p.x, p.y)) {
            return false;
        }
        let t = Target { point: *p, normal: None, position: 0 };
        frustums.iter().all(|f| f.sees(&t, &self.space)) && matches!(self.pair.sees(&self.to_rig(p)), Ok(true))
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
    /// The floor-plane measurement for the tracker, with the feature's measured height.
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
        self.detect_in(time, sensor, p, &Imaging::ideal(jitter), rng)
    }

    /// [`CameraPair::detect`] in a world that is not the model: the torso's surface facing the
    /// pair, seen by the pair's true (miscalibrated) rig with pixel noise in both images, and
    /// triangulated with its nominal geometry; the covariance from the view's budget.
    pub(crate) fn detect_in<R: Rng + ?Sized>(
        &self,
        time: f64,
        sensor: SensorId,
        p: &Point3<f64>,
        imaging: &Imaging,
        rng: &mut R,
    ) -> Result<Option<StereoDetection>> {
        let v = &self.view;
        let jitter = imaging.jitter;
        let mut feature = if jitter > 0.0 {
            let n =
                Normal::new(0.0, jitter).map_err(|e| crate::Error::invalid("cameras.feature_noise", e.to_string()))?;
            p + Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng))
        } else {
            *p
        };
        let toward = Vector3::new(v.centre.x - p.x, v.centre.y - p.y, 0.0);
        if imaging.torso_offset > 0.0 && toward.norm() > 1e-9 {
            feature += toward.normalize() * imaging.torso_offset;
        }
        let e = &imaging.error;
        let q = if imaging.pixel_noise > 0.0
            || e.right_yaw != 0.0
            || e.shift != Vector3::zeros()
            || e.turn != Rotation3::identity()
        {
            // The true rig: moved by δc, its axes turned by δθ (rows of the world-to-rig rotation).
            let rotation = v.rotation * e.turn.matrix().transpose();
            let q_true = Point3::from(rotation * (feature - (v.centre + e.shift)));
            let Some(mut s) = v.pair.project(&q_true)? else { return Ok(None) };
            if imaging.pixel_noise > 0.0 {
                let n = Normal::new(0.0, imaging.pixel_noise * v.pair.left().pixel_pitch())
                    .map_err(|e| crate::Error::invalid("world.detector.pixel_noise", e.to_string()))?;
                s.left.u += n.sample(rng);
                s.left.v += n.sample(rng);
                s.right.u += n.sample(rng);
                s.right.v += n.sample(rng);
            }
            s.right.u += v.pair.right().focal_length() * e.right_yaw;
            // The point the nominal pair would see in those images.
            let Some(seen) = v.pair.triangulate(&s)? else { return Ok(None) };
            seen
        } else {
            v.to_rig(&feature)
        };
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
        let b = &v.budget;
        let var_l = var + (b.pixel_noise * pitch).powi(2);
        let Some(cov) = v.pair.triangulation_covariance(&rig, var_l, var_l)? else { return Ok(None) };
        let world = v.to_world(&rig);
        let rt = v.rotation.transpose();
        // The random part only: the systematic part is the pair's static bias, which the
        // tracker considers (see `View::with_budget`).
        let full = rt * cov * v.rotation + Matrix3::identity() * (jitter * jitter);
        let r = floor_block(&full);
        if r.cholesky().is_none() || !(full[(2, 2)] > 0.0) {
            return Ok(None);
        }
        Ok(Some(StereoDetection {
            measurement: PositionMeasurement::from_parts(time, sensor, Vector2::new(world.x, world.y), r)?
                .with_height(world.z, full[(2, 2)])?,
            point: world,
            depth_error: rig.z - v.to_rig(p).z,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Scenario, System};

    /// `$G B G^\top$` of the bias map is the budget's closed-form covariance: the pose error's
    /// `$\sigma_c^2 I + \sigma_\theta^2 (|r|^2 I - r r^\top)$`, the body offset along the
    /// viewing direction, and the right camera's yaw through the triangulation's covariance.
    #[test]
    fn the_bias_map_carries_the_budget() {
        let scenario = Scenario::care_home();
        let system = System::new(scenario.clone()).expect("the default room builds");
        let height = scenario.cameras.feature_height;
        let mut checked = 0;
        for v in system.views() {
            let b = v.bias_prior().expect("the care home's budget has a systematic part");
            for (x, y) in [(1.0, 1.0), (2.5, 2.0), (4.0, 3.5)] {
                let p = Point3::new(x, y, height);
                let Some(g) = v.bias_map(&Vector2::new(x, y), height).expect("finite") else { continue };
                let ours = &g * &b * g.transpose();
                let rig = v.to_rig(&p);
                let f = v.pair.right().focal_length();
                let yaw = (f * v.budget.calibration.angle_deg.to_radians()).powi(2);
                let Some(t) = v.pair.triangulation_covariance(&rig, 0.0, yaw).expect("finite") else { continue };
                let rt = v.rotation.transpose();
                let want = floor_block(&v.budget.pose_covariance(&p, &v.centre)) + floor_block(&(rt * t * v.rotation));
                for i in 0..2 {
                    for j in 0..2 {
                        let tol = 1e-3 * want.abs().max() + 1e-12;
                        assert!((ours[(i, j)] - want[(i, j)]).abs() < tol, "{ours} vs {want}");
                    }
                }
                checked += 1;
            }
        }
        assert!(checked >= 3, "only {checked} points checked");
        // An empty budget has no bias.
        let plain = system.views()[0].clone().with_budget(ErrorBudget::default());
        assert!(plain.bias_prior().is_none());
    }
}

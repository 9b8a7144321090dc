//! The world the estimators do not assume: what a real care-home room does to the sensors
//! beyond the models the localiser, the stereo triangulation and the tracker are built on.
//!
//! | effect | in the world ([`WorldSpec`]) | what the estimators are told |
//! | --- | --- | --- |
//! | radio | [`rfid_lm::Channel`]: correlated shadowing, walls and furniture, bodies, per-reader path loss, fading, multipath outliers ([`WorldSpec::radio`]) | log-normal shadowing of `rfid.shadowing_db` around one calibrated path loss; the robust fit of `rfid.robust` |
//! | occlusion | a person hides another from a camera when their body cuts the ray to the other's torso ([`DetectorSpec::occlusion`]) | the pair's field of view and the furniture only |
//! | misses | a pair's misses of one person correlated from frame to frame, lag-one correlation `$\rho$` ([`DetectorSpec::miss_correlation`]) | independent misses, `$p_D$` per frame |
//! | localisation | the torso's image located with `$\sigma_u$` pixels of noise in each camera ([`DetectorSpec::pixel_noise`]), so that depth noise grows as `$z^2/(f b)\,\sigma_u$` | [`ErrorBudget::pixel_noise`] |
//! | body size | the detector reports the torso's surface facing the pair, [`DetectorSpec::torso_offset`] from the body's axis | [`ErrorBudget::body_offset`] |
//! | calibration | each pair's pose off by a drawn position and rotation, and its right camera's yaw off the left's, once per run ([`CalibrationSpec`]) | [`ErrorBudget::calibration`] |
//!
//! A pair's misses follow a two-state Markov chain per person: with `$q = 1 - p_D$` the
//! frame's miss probability,
//!
//! ```math
//! P(\text{miss}_k \mid \text{miss}_{k-1}) = q + \rho (1 - q), \qquad
//! P(\text{miss}_k \mid \text{hit}_{k-1}) = q (1 - \rho),
//! ```
//!
//! whose stationary miss rate is `$q$` and whose lag-one correlation is `$\rho$`; a miss then
//! lasts `$1/((1-\rho)(1-q))$` frames on average (Gilbert 1960's two-state channel).
//!
//! A calibration error moves a pair's true rig by `$\delta c \sim \mathcal N(0, \sigma_c^2 I)$`
//! and turns it by the small rotation `$\delta\theta \sim \mathcal N(0, \sigma_\theta^2 I)$`;
//! its right camera is turned about the rig's vertical by `$\delta\psi \sim \mathcal N(0,
//! \sigma_\theta^2)$`, which shifts the right image by `$f\,\delta\psi$` and so biases the
//! disparity: a depth bias `$z^2 f \delta\psi / (f b)$` that grows with the square of the
//! distance. The pair triangulates with its nominal geometry.
//!
//! [`WorldSpec::ideal`] is the models exactly (every effect off): what a scenario file
//! without a `world` section gets. [`WorldSpec::care_home`] is the default room's.
//!
//! # References
//! - E. N. Gilbert, "Capacity of a burst-noise channel", Bell Syst. Tech. J. 39(5), 1960.
//! - R. Hartley, A. Zisserman, *Multiple View Geometry*, 2nd ed., §12.6 (the depth error of a
//!   stereo pair from its image errors).

use imss_core::nalgebra::{Matrix2, Matrix3, Point3, Rotation3, Vector2, Vector3};
use imss_core::{Aabb, Shown};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use rfid_lm::{ChannelParams, Wall};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The detector's departures from the point model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorSpec {
    /// People hide people: a pair misses a person whose torso another person's body (a
    /// vertical cylinder of `body_radius` and `body_height`) hides from either camera.
    pub occlusion: bool,
    /// A body's radius (m).
    pub body_radius: f64,
    /// A body's height (m).
    pub body_height: f64,
    /// Lag-one correlation `$\rho$` of a pair's misses of one person, in `[0, 1)` (0:
    /// independent frames).
    pub miss_correlation: f64,
    /// Standard deviation of the torso's image location in each camera and axis (pixels).
    pub pixel_noise: f64,
    /// The reported point's distance from the body's axis towards the pair (m): the detector
    /// sees the torso's surface.
    pub torso_offset: f64,
}

/// The calibration errors of the pairs' extrinsics, drawn once per run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    /// Standard deviation of each coordinate of a pair's position (m).
    pub position_m: f64,
    /// Standard deviation of a pair's rotation about each axis, and of its right camera's yaw
    /// against the left (degrees).
    pub angle_deg: f64,
}

/// The error budget the detections' covariances are built from: what the estimator is told
/// of the world (zeros: the quantisation and `cameras.feature_noise` only, the point model).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorBudget {
    /// The detector's image-location noise (pixels, one σ).
    pub pixel_noise: f64,
    /// The reported point's offset from the body's axis, taken as a deviation along the
    /// viewing direction (m).
    pub body_offset: f64,
    /// The calibration's stated accuracy.
    pub calibration: CalibrationSpec,
}

impl ErrorBudget {
    /// The budget of the default care-home room: what its installer measured of the world of
    /// [`WorldSpec::care_home`].
    pub fn care_home() -> Self {
        let w = WorldSpec::care_home();
        Self { pixel_noise: w.detector.pixel_noise, body_offset: w.detector.torso_offset, calibration: w.calibration }
    }
}

/// What the room does beyond the estimators' models (see the [module](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// The radio channel; `None`: the localiser's own model (independent log-normal
    /// shadowing of `rfid.shadowing_db`).
    pub radio: Option<ChannelParams>,
    /// The detector.
    pub detector: DetectorSpec,
    /// The pairs' calibration errors.
    pub calibration: CalibrationSpec,
}

impl Default for WorldSpec {
    fn default() -> Self {
        Self::ideal()
    }
}

impl WorldSpec {
    /// The estimators' models exactly: no effect beyond them.
    pub fn ideal() -> Self {
        Self {
            radio: None,
            detector: DetectorSpec {
                occlusion: false,
                body_radius: 0.2,
                body_height: 1.7,
                miss_correlation: 0.0,
                pixel_noise: 0.0,
                torso_offset: 0.0,
            },
            calibration: CalibrationSpec::default(),
        }
    }

    /// The default care-home room ([`crate::Scenario::care_home`]): [`ChannelParams::room`]
    /// with the bed (6 dB: mattress and frame) and the privacy screen (2 dB) in the paths;
    /// people who hide each other; misses correlated at `$\rho = 0.6$` (a missed person stays
    /// missed for about four frames); half a pixel of localisation noise; the torso's surface
    /// 10 cm in front of the body's axis; pairs calibrated to 5 mm and 0.2°.
    pub fn care_home() -> Self {
        let wall = |lo: [f64; 3], hi: [f64; 3], loss_db: f64| {
            Aabb::new(Point3::from(lo), Point3::from(hi)).map(|extent| Wall { extent, loss_db })
        };
        let walls = [wall([0.3, 3.0, 0.0], [2.3, 4.0, 0.6], 6.0), wall([0.3, 2.85, 0.0], [2.3, 2.95, 1.9], 2.0)]
            .into_iter()
            .flatten()
            .collect();
        Self {
            radio: Some(ChannelParams { walls, ..ChannelParams::room() }),
            detector: DetectorSpec {
                occlusion: true,
                body_radius: 0.2,
                body_height: 1.7,
                miss_correlation: 0.6,
                pixel_noise: 0.5,
                torso_offset: 0.1,
            },
            calibration: CalibrationSpec { position_m: 0.005, angle_deg: 0.2 },
        }
    }

    /// Checks every value, naming the field (`world.detector.pixel_noise`).
    ///
    /// # Errors
    /// [`Error::Invalid`]: a non-finite or negative deviation, offset or loss; a
    /// non-positive body size or decorrelation distance; a probability outside `[0, 1]`; a
    /// miss correlation outside `[0, 1)`.
    pub(crate) fn validate(&self) -> Result<()> {
        if let Some(radio) = &self.radio {
            radio.clone().check().map_err(|e| Error::rfid_at("world.radio", e))?;
        }
        let d = &self.detector;
        positive("world.detector.body_radius", d.body_radius)?;
        positive("world.detector.body_height", d.body_height)?;
        non_negative("world.detector.pixel_noise", d.pixel_noise)?;
        non_negative("world.detector.torso_offset", d.torso_offset)?;
        if !(d.miss_correlation.is_finite() && (0.0..1.0).contains(&d.miss_correlation)) {
            return Err(Error::invalid(
                "world.detector.miss_correlation",
                format!("{} is not a correlation in [0, 1)", Shown(d.miss_correlation)),
            ));
        }
        self.calibration.validate("world.calibration")
    }
}

impl CalibrationSpec {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        non_negative(&format!("{field}.position_m"), self.position_m)?;
        non_negative(&format!("{field}.angle_deg"), self.angle_deg)?;
        if self.angle_deg > 10.0 {
            return Err(Error::invalid(
                format!("{field}.angle_deg"),
                format!("{} ° is not a small calibration error (at most 10 °)", Shown(self.angle_deg)),
            ));
        }
        Ok(())
    }
}

impl ErrorBudget {
    pub(crate) fn validate(&self) -> Result<()> {
        non_negative("cameras.error_budget.pixel_noise", self.pixel_noise)?;
        non_negative("cameras.error_budget.body_offset", self.body_offset)?;
        self.calibration.validate("cameras.error_budget.calibration")
    }

    /// The budget's extra covariance of a detection at world point `p` by a pair centred at
    /// `centre` (world frame, m²): the calibration's pose error moves the point by
    /// `$\delta c + \delta\theta \times r$`, `$r = p - c$`, and the body offset lies along
    /// the horizontal viewing direction. (The tracker's form is the pair's bias map,
    /// [`crate::View::bias_map`]; this closed form checks it.)
    #[cfg(test)]
    pub(crate) fn pose_covariance(&self, p: &Point3<f64>, centre: &Point3<f64>) -> Matrix3<f64> {
        let c = &self.calibration;
        let r = p - centre;
        let a = c.angle_deg.to_radians();
        let mut cov = Matrix3::identity() * c.position_m.powi(2)
            + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * (a * a);
        let h = Vector3::new(r.x, r.y, 0.0);
        if h.norm() > 1e-9 {
            let u = h / h.norm();
            cov += u * u.transpose() * self.body_offset.powi(2);
        }
        cov
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(Error::invalid(field, format!("{} must be positive", Shown(v)))) }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(field, format!("{} must be finite and not negative", Shown(v))))
    }
}

/// One pair's calibration error, drawn once per run: the true rig is the nominal one moved by
/// `shift` and turned by `turn`; the right camera's image is shifted by `$f\,\delta\psi$`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoseError {
    /// `$\delta c$` (world, m).
    pub(crate) shift: Vector3<f64>,
    /// The small rotation of the rig's axes (world frame).
    pub(crate) turn: Rotation3<f64>,
    /// The right camera's yaw against the left `$\delta\psi$` (rad).
    pub(crate) right_yaw: f64,
}

impl PoseError {
    /// No error.
    pub(crate) fn none() -> Self {
        Self { shift: Vector3::zeros(), turn: Rotation3::identity(), right_yaw: 0.0 }
    }

    /// The errors of `n` pairs, from their own stream of `seed`.
    pub(crate) fn draw(spec: &CalibrationSpec, n: usize, seed: u64) -> Vec<Self> {
        let mut rng = ChaCha12Rng::seed_from_u64(seed ^ 0x3c6e_f372_fe94_f82b);
        let a = spec.angle_deg.to_radians();
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        (0..n)
            .map(|_| {
                let shift = Vector3::new(normal(), normal(), normal()) * spec.position_m;
                let turn = Rotation3::new(Vector3::new(normal(), normal(), normal()) * a);
                Self { shift, turn, right_yaw: normal() * a }
            })
            .collect()
    }
}

/// Whether another person's body hides the torso point `p` from the camera at `eye`: a body
/// (a vertical cylinder of `radius` and `height` about a floor point of `others`) that the
/// segment from `eye` to `p` crosses below the body's top, between the two.
pub(crate) fn hidden_from(
    eye: &Point3<f64>,
    p: &Point3<f64>,
    others: &[Vector2<f64>],
    radius: f64,
    height: f64,
) -> bool {
    others.iter().any(|q| body_hides(eye, p, q, radius, height))
}

/// Whether the body about floor point `q` (a vertical cylinder of `radius` and `height`) hides
/// `p` from `eye` (see [`hidden_from`]).
pub(crate) fn body_hides(eye: &Point3<f64>, p: &Point3<f64>, q: &Vector2<f64>, radius: f64, height: f64) -> bool {
    let a = Vector2::new(eye.x, eye.y);
    let d = Vector2::new(p.x - eye.x, p.y - eye.y);
    let len2 = d.norm_squared();
    if len2 < 1e-12 {
        return false;
    }
    // The segment's closest approach to the body's axis, on the floor.
    let t = ((q - a).dot(&d) / len2).clamp(0.0, 1.0);
    if t >= 1.0 - 1e-9 {
        return false;
    }
    let closest = a + d * t;
    // Where the segment is inside the cylinder, its lowest height there.
    let miss = (q - closest).norm();
    if miss >= radius {
        return false;
    }
    let half = (radius * radius - miss * miss).sqrt() / len2.sqrt();
    let t_far = (t + half).min(1.0);
    let z = eye.z + (p.z - eye.z) * t_far;
    z < height
}

/// The Markov chain of a pair's misses of one person: the probability of a hit this frame
/// given last frame's outcome (`p_d` the frame's detection probability, `rho` the lag-one
/// correlation).
pub(crate) fn hit_probability(p_d: f64, rho: f64, missed_last: bool) -> f64 {
    let q = 1.0 - p_d;
    let miss = if missed_last { q + rho * (1.0 - q) } else { q * (1.0 - rho) };
    (1.0 - miss).clamp(0.0, 1.0)
}

/// The 2 × 2 floor block of a 3 × 3 covariance, symmetrised.
pub(crate) fn floor_block(c: &Matrix3<f64>) -> Matrix2<f64> {
    let off = 0.5 * (c[(0, 1)] + c[(1, 0)]);
    Matrix2::new(c[(0, 0)], off, off, c[(1, 1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_miss_chain_keeps_its_rate_and_correlation() {
        use rand::Rng;
        let (p_d, rho) = (0.9, 0.6);
        let mut rng = ChaCha12Rng::seed_from_u64(1);
        let mut missed = false;
        let n = 200_000;
        let (mut misses, mut both) = (0usize, 0usize);
        for _ in 0..n {
            let hit = rng.random_bool(hit_probability(p_d, rho, missed));
            if !hit && missed {
                both += 1;
            }
            missed = !hit;
            misses += usize::from(missed);
        }
        let q = misses as f64 / n as f64;
        assert!((q - 0.1).abs() < 0.005, "miss rate {q}");
        // P(miss, miss) = q (q + ρ(1 − q)); the correlation (P − q²)/(q(1 − q)) is ρ.
        let corr = (both as f64 / n as f64 - q * q) / (q * (1.0 - q));
        assert!((corr - rho).abs() < 0.03, "correlation {corr}");
        assert_eq!(hit_probability(p_d, 0.0, true), hit_probability(p_d, 0.0, false));
    }

    #[test]
    fn a_body_between_hides_and_one_behind_does_not() {
        let eye = Point3::new(0.0, 0.0, 2.8);
        let p = Point3::new(4.0, 0.0, 1.1);
        let r = 0.2;
        assert!(hidden_from(&eye, &p, &[Vector2::new(3.0, 0.0)], r, 1.7));
        assert!(!hidden_from(&eye, &p, &[Vector2::new(5.0, 0.0)], r, 1.7));
        assert!(!hidden_from(&eye, &p, &[Vector2::new(3.0, 0.5)], r, 1.7));
        // Near the camera the ray passes above the body's head.
        assert!(!hidden_from(&eye, &p, &[Vector2::new(0.4, 0.0)], r, 1.7));
    }

    #[test]
    fn the_worlds_check_names_the_field() {
        let mut w = WorldSpec::care_home();
        w.detector.miss_correlation = 1.0;
        assert!(w.validate().unwrap_err().to_string().contains("world.detector.miss_correlation"));
        let mut w = WorldSpec::care_home();
        if let Some(r) = &mut w.radio {
            r.decorrelation_m = 0.0;
        }
        assert!(w.validate().unwrap_err().to_string().contains("world.radio.decorrelation_m"));
        let mut w = WorldSpec::care_home();
        w.calibration.position_m = f64::NAN;
        assert!(w.validate().unwrap_err().to_string().contains("world.calibration.position_m"));
        assert!(WorldSpec::care_home().validate().is_ok());
        assert!(WorldSpec::ideal().validate().is_ok());
    }

    #[test]
    fn a_scenario_file_carries_its_world_and_a_bad_value_names_its_field() {
        use crate::Scenario;
        let text = serde_json::to_string(&Scenario::care_home()).expect("serialises");
        let back = Scenario::from_json(&text).expect("reads back");
        assert_eq!(back.world, WorldSpec::care_home());
        assert_eq!(back.cameras.error_budget, ErrorBudget::care_home());
        for (field, value) in [
            ("shadowing_db", "-4.0"),
            ("body_loss_db", "-1.0"),
            ("outlier_probability", "1.5"),
            ("decorrelation_m", "0.0"),
        ] {
            let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
            v["world"]["radio"][field] = serde_json::from_str(value).expect("number");
            let err = Scenario::from_json(&v.to_string()).expect_err(field).to_string();
            assert!(err.contains(&format!("world.radio.{field}")), "{field}: {err}");
        }
        let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
        v["cameras"]["error_budget"]["pixel_noise"] = serde_json::json!(-0.5);
        let err = Scenario::from_json(&v.to_string()).expect_err("negative").to_string();
        assert!(err.contains("cameras.error_budget.pixel_noise"), "{err}");
        // A file without a world section is the models' world.
        let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
        v.as_object_mut().expect("object").remove("world");
        assert_eq!(Scenario::from_json(&v.to_string()).expect("reads").world, WorldSpec::ideal());
    }
}

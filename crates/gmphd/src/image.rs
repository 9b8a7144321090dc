//! Tracking a detector's boxes in the image plane: one point of each box (the feet or the
//! centre) followed by the labelled GM-PHD filter with a constant-velocity model in pixels,
//! measurement-driven birth, and coasting through missed detections.

use std::collections::BTreeMap;

use imss_core::nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};
use imss_core::{Gaussian, LinearMeasurement, SensorId, check};
use serde::{Deserialize, Serialize};

use crate::birth::MeasurementBirth;
use crate::error::Result;
use crate::filter::GmPhd;
use crate::metrics::sequence::{BoundingBox, TrackBox};
use crate::motchallenge::MotRow;
use crate::motion::{ConstantVelocity, ProcessNoise};
use crate::params::GmPhdParams;
use crate::sensor::{Clutter, Sensor};

/// The point of a box that the tracker follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Anchor {
    /// The centre of the box's lower edge: a standing person's feet, on the floor.
    #[default]
    BottomCentre,
    /// The box's centre.
    Centre,
}

impl Anchor {
    /// The anchor point of a box.
    pub fn of(self, b: &BoundingBox) -> Vector2<f64> {
        let [x, y] = b.point(self == Self::BottomCentre);
        Vector2::new(x, y)
    }

    /// The box of size `(w, h)` whose anchor point is `p`.
    pub fn place(self, p: Vector2<f64>, (width, height): (f64, f64)) -> BoundingBox {
        let top = match self {
            Self::BottomCentre => p.y - height,
            Self::Centre => p.y - 0.5 * height,
        };
        BoundingBox { left: p.x - 0.5 * width, top, width, height }
    }
}

/// The image-plane model, in pixels and seconds, with defaults for people in a 25 frames per
/// second video of about 1920 × 1080 pixels (documented on each field). A model file is this
/// struct as JSON; a field it leaves out keeps its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImageModel {
    /// Frames per second (25).
    pub frame_rate: f64,
    /// Standard deviation of the white acceleration, px/s² (400: a walker turning within a
    /// second at 200 px/s).
    pub sigma_a: f64,
    /// Standard deviation of a detection's anchor point, px (10).
    pub sigma_z: f64,
    /// Detection probability the filter assumes (0.7).
    pub p_d: f64,
    /// False detections per frame, uniform over the detections' extent (1).
    pub clutter_per_frame: f64,
    /// Birth weight of a detection the tracks do not explain (0.05).
    pub birth_weight: f64,
    /// A detection explained less than this share by the tracks proposes a birth (0.5).
    pub birth_threshold: f64,
    /// Standard deviation of a new track's velocity, px/s (200).
    pub birth_sigma_v: f64,
    /// Detections below this confidence are ignored (0: none).
    pub min_conf: f64,
    /// The filter's settings (births always come from the detections); `None` takes
    /// [`GmPhdParams::people`] at `frame_rate` with the χ² gate at 99.9 % (13.8).
    pub filter: Option<GmPhdParams>,
}

impl Default for ImageModel {
    fn default() -> Self {
        Self {
            frame_rate: 25.0,
            sigma_a: 400.0,
            sigma_z: 10.0,
            p_d: 0.7,
            clutter_per_frame: 1.0,
            birth_weight: 0.05,
            birth_threshold: 0.5,
            birth_sigma_v: 200.0,
            min_conf: 0.0,
            filter: None,
        }
    }
}

impl ImageModel {
    /// The filter settings in force.
    ///
    /// # Errors
    /// A frame rate that is not positive and finite.
    pub fn params(&self) -> Result<GmPhdParams> {
        match self.filter {
            Some(p) => Ok(p),
            None => Ok(GmPhdParams::people(self.frame_rate)?.gate(Some(13.8))),
        }
    }
}

/// One track in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImageTrack {
    /// The track number (1, 2, … in order of first report).
    pub track: u64,
    /// Its box: the estimated anchor point with the size of the detections it followed.
    pub bbox: BoundingBox,
    /// Whether the track was missed and its prediction is reported.
    pub coasting: bool,
    /// The weight of its component.
    pub weight: f64,
}

impl ImageTrack {
    /// The track's box under its track number, as scored against ground truth.
    pub fn boxed(&self) -> TrackBox {
        TrackBox { id: self.track, bbox: self.bbox }
    }

    /// The track as a MOTChallenge results row of `frame`.
    pub fn row(&self, frame: u64) -> MotRow {
        MotRow { frame, id: self.track as i64, bbox: self.bbox, conf: self.weight.min(1.0) }
    }
}

/// Tracks the anchor points of a detector's boxes, frame by frame (`detections[k]` holds frame
/// `k + 1`'s rows; frames without detections are empty), and returns per frame the confirmed
/// tracks. Each track's box size is smoothed (half the old, half the new) from the detection
/// nearest its estimate within 3 `sigma_z`, kept while it coasts.
///
/// # Errors
/// A model value that is not positive and finite (rates, deviations), a probability outside
/// `[0, 1]`, invalid filter settings, a detection with a non-finite box or confidence.
///
/// # Example
/// ```
/// use gmphd::{Anchor, BoundingBox, ImageModel, MotRow, track_boxes};
/// // One person walking right at 100 px/s, detected in 2 frames of 3.
/// let frames: Vec<Vec<MotRow>> = (0..50u64)
///     .map(|k| {
///         let bbox = BoundingBox { left: 100.0 + 4.0 * k as f64, top: 300.0, width: 80.0, height: 200.0 };
///         if k % 3 == 2 { vec![] } else { vec![MotRow { frame: k + 1, id: -1, bbox, conf: 0.9 }] }
///     })
///     .collect();
/// let tracks = track_boxes(&ImageModel::default(), Anchor::BottomCentre, &frames)?;
/// // After confirmation, one track in every frame, coasting where the detector missed.
/// assert!(tracks[10..].iter().all(|t| t.len() == 1 && t[0].track == 1));
/// assert!(tracks[10..].iter().any(|t| t[0].coasting));
/// # Ok::<(), gmphd::Error>(())
/// ```
pub fn track_boxes(model: &ImageModel, anchor: Anchor, detections: &[Vec<MotRow>]) -> Result<Vec<Vec<ImageTrack>>> {
    let m = model;
    check::positive("frame_rate", check::finite("frame_rate", m.frame_rate)?)?;
    check::positive("sigma_z", check::finite("sigma_z", m.sigma_z)?)?;
    check::positive("birth_sigma_v", check::finite("birth_sigma_v", m.birth_sigma_v)?)?;
    check::non_negative("sigma_a", check::finite("sigma_a", m.sigma_a)?)?;
    check::non_negative("clutter_per_frame", check::finite("clutter_per_frame", m.clutter_per_frame)?)?;
    check::finite("min_conf", m.min_conf)?;
    for r in detections.iter().flatten() {
        let b = &r.bbox;
        check::all_finite("detection.bbox", [b.left, b.top, b.width, b.height].iter())?;
        check::finite("detection.conf", r.conf)?;
    }
    let used: Vec<Vec<&MotRow>> =
        detections.iter().map(|f| f.iter().filter(|r| r.conf >= m.min_conf).collect()).collect();
    // The clutter region: the detections' anchor points, padded by 5 sigma_z.
    let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
    for r in used.iter().flatten() {
        let p = anchor.of(&r.bbox);
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    if lo.x > hi.x {
        (lo, hi) = (Vector2::zeros(), Vector2::repeat(1.0));
    }
    let pad = Vector2::repeat(5.0 * m.sigma_z);
    let h = Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let measurement = LinearMeasurement::new(h, Matrix2::identity() * m.sigma_z * m.sigma_z)?;
    let clutter = Clutter::uniform(m.clutter_per_frame, lo - pad, hi + pad)?;
    let camera = Sensor::new(SensorId(0), measurement, m.p_d, clutter)?;
    let (sz, sv) = (m.sigma_z * m.sigma_z, m.birth_sigma_v * m.birth_sigma_v);
    let birth_cov = Matrix4::from_diagonal(&Vector4::new(sz, sv, sz, sv));
    let births = MeasurementBirth::new(m.birth_weight, m.birth_threshold, move |z: &Vector2<f64>| {
        Gaussian::new(Vector4::new(z.x, 0.0, z.y, 0.0), birth_cov).expect("a diagonal covariance of positive entries")
    })?;
    let params = m.params()?.measurement_driven_birth(true);
    let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(m.sigma_a))?;
    let mut filter = GmPhd::new(params.check()?, motion, Vec::new())?;
    let mut size: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
    let mut out = Vec::with_capacity(detections.len());
    for (k, frame) in used.iter().enumerate() {
        let z: Vec<Vector2<f64>> = frame.iter().map(|r| anchor.of(&r.bbox)).collect();
        filter.predict_to(k as f64 / m.frame_rate)?;
        let report = filter.update(&camera, &z)?;
        filter.reduce();
        let estimates = filter.extract();
        filter.add_births(births.propose(&report, &z))?;
        let mut tracks = Vec::new();
        for e in estimates.iter().filter(|e| e.confirmed) {
            let Some(n) = e.track else { continue };
            let p = Vector2::new(e.mean[0], e.mean[2]);
            let nearest = frame
                .iter()
                .zip(&z)
                .map(|(r, q)| (r, (q - p).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|(_, d)| *d <= 3.0 * m.sigma_z || !size.contains_key(&n));
            if let Some((r, _)) = nearest.filter(|_| !e.coasting) {
                let new = (r.bbox.width, r.bbox.height);
                let s = size.entry(n).or_insert(new);
                *s = (0.5 * (s.0 + new.0), 0.5 * (s.1 + new.1));
            }
            let Some(&wh) = size.get(&n) else { continue };
            tracks.push(ImageTrack { track: n, bbox: anchor.place(p, wh), coasting: e.coasting, weight: e.weight });
        }
        out.push(tracks);
    }
    Ok(out)
}

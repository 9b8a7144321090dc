//! A scored tracking sequence: per frame the truth's and the tracker's ids and the similarity
//! of every truth–track pair, the input of CLEAR MOT, IDF1 and HOTA (TrackEval's
//! `eval_sequence` data).

use std::collections::BTreeMap;

use imss_core::check;
use serde::{Deserialize, Serialize};

use super::tracks::TrackPoint;
use crate::error::Result;

/// An axis-aligned box in an image, as in the MOTChallenge files: left and top edges, width and
/// height (pixels).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundingBox {
    /// Left edge.
    pub left: f64,
    /// Top edge.
    pub top: f64,
    /// Width (≥ 0).
    pub width: f64,
    /// Height (≥ 0).
    pub height: f64,
}

impl BoundingBox {
    /// Intersection over union, computed as TrackEval's `_calculate_box_ious` (and
    /// py-motmetrics' `boxiou`): the intersection's area over `$A_a + A_b - A_{a\cap b}$`, 0 when
    /// either box has zero area or the union is not positive.
    pub fn iou(&self, other: &Self) -> f64 {
        let eps = f64::EPSILON;
        let (ax1, ay1) = (self.left + self.width, self.top + self.height);
        let (bx1, by1) = (other.left + other.width, other.top + other.height);
        let iw = (ax1.min(bx1) - self.left.max(other.left)).max(0.0);
        let ih = (ay1.min(by1) - self.top.max(other.top)).max(0.0);
        let inter = iw * ih;
        let (area_a, area_b) = ((ax1 - self.left) * (ay1 - self.top), (bx1 - other.left) * (by1 - other.top));
        let union = area_a + area_b - inter;
        if area_a <= eps || area_b <= eps || union <= eps { 0.0 } else { inter / union }
    }

    /// The box's point that a point tracker follows: `bottom` the centre of its lower edge (a
    /// person's feet), otherwise its centre.
    pub fn point(&self, bottom: bool) -> [f64; 2] {
        let y = if bottom { self.top + self.height } else { self.top + 0.5 * self.height };
        [self.left + 0.5 * self.width, y]
    }
}

/// A box of a track or a true target at one frame: the identity or label, and the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackBox {
    /// The identity or label.
    pub id: u64,
    /// The box.
    pub bbox: BoundingBox,
}

/// How two objects are compared: a similarity `s ∈ [0, 1]` (1 the same object) and its distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Measure {
    /// Points: `$s = \max(0, 1 - d / d_0)$`, `d` the Euclidean distance and `$d_0$` the zero
    /// distance (TrackEval's `_calculate_euclidean_similarity`); a similarity threshold `τ`
    /// matches pairs closer than `$(1 - τ)\,d_0$`.
    Euclidean {
        /// The distance at which the similarity reaches 0.
        zero_distance: f64,
    },
    /// Boxes: the intersection over union, [`BoundingBox::iou`]; the distance is `1 - s`
    /// (py-motmetrics' `iou_matrix`).
    Iou,
}

impl Measure {
    /// The distance of a similarity: `$d_0 (1 - s)$` for points, `1 - s` for boxes.
    pub fn distance(&self, s: f64) -> f64 {
        match self {
            Self::Euclidean { zero_distance } => zero_distance * (1.0 - s),
            Self::Iou => 1.0 - s,
        }
    }
}

/// One frame: the dense indices of the truth's and the tracks' ids present, and the similarity
/// of every pair (row-major, truth × tracks).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ScoredFrame {
    pub(crate) truth: Vec<usize>,
    pub(crate) tracks: Vec<usize>,
    pub(crate) similarity: Vec<f64>,
}

impl ScoredFrame {
    pub(crate) fn sim(&self, i: usize, j: usize) -> f64 {
        self.similarity[i * self.tracks.len() + j]
    }
}

/// A tracking sequence ready to be scored by [`clear_mot`](crate::clear_mot),
/// [`identity`](crate::identity) and [`hota`](crate::hota): the ids of the truth and of the
/// tracks made dense (in increasing order, as TrackEval's readers do) and the similarity of every
/// pair in every frame.
///
/// # Example
/// ```
/// use gmphd::{MotSequence, TrackPoint, clear_mot, Convention};
/// use gmphd::nalgebra::Vector2;
/// let p = |id, x: f64| TrackPoint { id, x: Vector2::new(x, 0.0) };
/// let truth = vec![vec![p(1, 0.0)], vec![p(1, 1.0)], vec![p(1, 2.0)]];
/// let tracks = vec![vec![p(7, 0.1)], vec![], vec![p(8, 2.0)]];
/// let seq = MotSequence::points(&truth, &tracks, 2.0)?;
/// let m = clear_mot(&seq, 0.5, Convention::TrackEval)?;
/// assert_eq!((m.tp, m.fn_, m.fp, m.id_switches), (2, 1, 0, 1));
/// assert!((m.mota() - 1.0 / 3.0).abs() < 1e-12); // 1 - (FN + FP + IDSW) / (TP + FN)
/// # Ok::<(), gmphd::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MotSequence {
    pub(crate) measure: Measure,
    pub(crate) frames: Vec<ScoredFrame>,
    pub(crate) truth_ids: Vec<u64>,
    pub(crate) track_ids: Vec<u64>,
}

impl MotSequence {
    /// A sequence of points (any dimension) compared by [`Measure::Euclidean`]: `truth[k]` and
    /// `tracks[k]` are frame `k`'s true targets and track estimates.
    ///
    /// # Errors
    /// No frames, sequences of different lengths, a zero distance that is not positive and
    /// finite, a non-finite coordinate, an id twice in one frame (naming the frame and side).
    pub fn points<const D: usize>(
        truth: &[Vec<TrackPoint<D>>],
        tracks: &[Vec<TrackPoint<D>>],
        zero_distance: f64,
    ) -> Result<Self> {
        check::positive("zero_distance", check::finite("zero_distance", zero_distance)?)?;
        for (side, frames) in [("truth", truth), ("tracks", tracks)] {
            for (k, frame) in frames.iter().enumerate() {
                for p in frame {
                    check::all_finite("x", p.x.iter()).map_err(|e| e.at(format!("{side}[{k}]")))?;
                }
            }
        }
        Self::build(
            truth,
            tracks,
            |a: &TrackPoint<D>| a.id,
            Measure::Euclidean { zero_distance },
            |a, b| (1.0 - (a.x - b.x).norm() / zero_distance).max(0.0),
        )
    }

    /// A sequence of boxes compared by [`Measure::Iou`]: `truth[k]` and `tracks[k]` are frame
    /// `k`'s true boxes and track boxes. A box of zero area overlaps nothing (IoU 0).
    ///
    /// # Errors
    /// No frames, sequences of different lengths, a non-finite edge or size, a negative width or
    /// height, an id twice in one frame (naming the frame and side).
    pub fn boxes(truth: &[Vec<TrackBox>], tracks: &[Vec<TrackBox>]) -> Result<Self> {
        for (side, frames) in [("truth", truth), ("tracks", tracks)] {
            for (k, frame) in frames.iter().enumerate() {
                for b in frame {
                    let at = |e: imss_core::Error| e.at(format!("{side}[{k}]"));
                    let bb = &b.bbox;
                    check::all_finite("bbox", [bb.left, bb.top, bb.width, bb.height].iter()).map_err(at)?;
                    check::non_negative("bbox.width", bb.width).map_err(at)?;
                    check::non_negative("bbox.height", bb.height).map_err(at)?;
                }
            }
        }
        Self::build(truth, tracks, |a: &TrackBox| a.id, Measure::Iou, |a, b| a.bbox.iou(&b.bbox))
    }

    fn build<O>(
        truth: &[Vec<O>],
        tracks: &[Vec<O>],
        id: impl Fn(&O) -> u64,
        measure: Measure,
        similarity: impl Fn(&O, &O) -> f64,
    ) -> Result<Self> {
        check::non_empty("truth", truth)?;
        if truth.len() != tracks.len() {
            return Err(imss_core::Error::DimensionMismatch {
                field: "tracks",
                expected: truth.len(),
                found: tracks.len(),
            }
            .into());
        }
        let dense = |frames: &[Vec<O>], side: &str| -> Result<BTreeMap<u64, usize>> {
            let mut ids = BTreeMap::new();
            for (k, frame) in frames.iter().enumerate() {
                let mut seen = std::collections::BTreeSet::new();
                for o in frame {
                    if !seen.insert(id(o)) {
                        return Err(imss_core::Error::Invalid {
                            field: "id",
                            reason: format!("id {} appears twice in one frame", id(o)),
                        }
                        .at(format!("{side}[{k}]"))
                        .into());
                    }
                    ids.insert(id(o), 0);
                }
            }
            for (n, v) in ids.values_mut().enumerate() {
                *v = n;
            }
            Ok(ids)
        };
        let (ti, hi) = (dense(truth, "truth")?, dense(tracks, "tracks")?);
        let frames = truth
            .iter()
            .zip(tracks)
            .map(|(xs, ys)| ScoredFrame {
                truth: xs.iter().map(|o| ti[&id(o)]).collect(),
                tracks: ys.iter().map(|o| hi[&id(o)]).collect(),
                similarity: xs.iter().flat_map(|x| ys.iter().map(|y| similarity(x, y))).collect(),
            })
            .collect();
        Ok(Self { measure, frames, truth_ids: ti.into_keys().collect(), track_ids: hi.into_keys().collect() })
    }

    /// The measure the similarities come from.
    pub fn measure(&self) -> Measure {
        self.measure
    }

    /// The number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there are no frames (never: construction refuses an empty sequence).
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The distinct true ids, in increasing order.
    pub fn truth_ids(&self) -> &[u64] {
        &self.truth_ids
    }

    /// The distinct track ids, in increasing order.
    pub fn track_ids(&self) -> &[u64] {
        &self.track_ids
    }

    /// The number of true objects over all frames.
    pub fn truth_count(&self) -> usize {
        self.frames.iter().map(|f| f.truth.len()).sum()
    }

    /// The number of track estimates over all frames.
    pub fn track_count(&self) -> usize {
        self.frames.iter().map(|f| f.tracks.len()).sum()
    }
}

/// A threshold on the similarity, in `(0, 1]`.
pub(crate) fn check_threshold(threshold: f64) -> Result<f64> {
    Ok(check::in_range("threshold", check::positive("threshold", threshold)?, 0.0, 1.0)?)
}

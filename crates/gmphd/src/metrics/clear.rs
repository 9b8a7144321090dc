//! CLEAR MOT (Bernardin & Stiefelhagen 2008): MOTA, MOTP and their counts, as TrackEval or
//! py-motmetrics compute them.

use serde::{Deserialize, Serialize};

use super::assignment::assign_pairs;
use super::sequence::{MotSequence, check_threshold};
use crate::error::Result;

/// Whose reading of CLEAR MOT to follow where the two reference implementations differ.
///
/// | | [`Convention::TrackEval`] | [`Convention::PyMotMetrics`] |
/// | --- | --- | --- |
/// | matching in a frame | one optimal assignment maximising `$\sum (1000\,c + s)$` over pairs with `$s \ge τ$`, `c` = 1 for the pair matched in the previous frame | first every pair matched at the target's last match (any frame back) that is still within `τ`; then, for the rest, the most pairs and among those the least total distance |
/// | previous frame | the last frame in which both truth and tracks were present | — |
/// | mostly tracked / lost | tracked ratio `> 0.8` / `< 0.2` | `≥ 0.8` / `< 0.2` |
/// | fragmentation | per target, the times it becomes tracked after not being tracked in the previous frame, less one | per target, the times a tracked frame is followed by a missed one, between its first and last tracked frame |
///
/// Identity switches are counted alike: a target matched to another track than at its last
/// match. MOTA is `$1 - (\mathrm{FN} + \mathrm{FP} + \mathrm{IDSW}) / \max(1, \mathrm{TP} + \mathrm{FN})$`
/// in both (py-motmetrics gives NaN with no truth; here it follows TrackEval).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Convention {
    /// TrackEval's `CLEAR` metric (the MOTChallenge benchmark's).
    #[default]
    TrackEval,
    /// py-motmetrics' `MOTAccumulator` and its metrics.
    PyMotMetrics,
}

/// CLEAR MOT counts of a sequence, and its scores as methods.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearMot {
    /// Matched truth–track pairs (true positives).
    pub tp: usize,
    /// True objects not matched (misses).
    pub fn_: usize,
    /// Track estimates not matched (false positives).
    pub fp: usize,
    /// Identity switches.
    pub id_switches: usize,
    /// Fragmentations (by the convention's rule).
    pub fragmentations: usize,
    /// True targets tracked in most of their frames.
    pub mostly_tracked: usize,
    /// True targets tracked in some of their frames.
    pub partially_tracked: usize,
    /// True targets tracked in few of their frames.
    pub mostly_lost: usize,
    /// Sum of the matched pairs' similarities.
    pub similarity_sum: f64,
    /// Sum of the matched pairs' distances ([`crate::Measure::distance`]).
    pub distance_sum: f64,
    /// Frames.
    pub frames: usize,
}

impl ClearMot {
    fn over(&self, x: f64, n: usize) -> f64 {
        x / (n.max(1) as f64)
    }

    /// `$\mathrm{MOTA} = 1 - (\mathrm{FN} + \mathrm{FP} + \mathrm{IDSW}) / \max(1, \mathrm{TP} + \mathrm{FN})$`.
    pub fn mota(&self) -> f64 {
        self.over(self.tp as f64 - self.fp as f64 - self.id_switches as f64, self.tp + self.fn_)
    }

    /// MODA: MOTA without the identity switches.
    pub fn moda(&self) -> f64 {
        self.over(self.tp as f64 - self.fp as f64, self.tp + self.fn_)
    }

    /// MOTP as TrackEval: the mean similarity of the matched pairs (mean IoU for boxes).
    pub fn motp(&self) -> f64 {
        self.over(self.similarity_sum, self.tp)
    }

    /// MOTP as py-motmetrics and MATLAB's `trackCLEARMetrics`: the mean distance of the matched
    /// pairs (metres for points, `1 - IoU` for boxes).
    pub fn motp_distance(&self) -> f64 {
        self.over(self.distance_sum, self.tp)
    }

    /// sMOTA (TrackEval): `$(\sum s - \mathrm{FP} - \mathrm{IDSW}) / \max(1, \mathrm{TP} + \mathrm{FN})$`.
    pub fn smota(&self) -> f64 {
        self.over(self.similarity_sum - self.fp as f64 - self.id_switches as f64, self.tp + self.fn_)
    }

    /// Recall, `TP / (TP + FN)`.
    pub fn recall(&self) -> f64 {
        self.over(self.tp as f64, self.tp + self.fn_)
    }

    /// Precision, `TP / (TP + FP)`.
    pub fn precision(&self) -> f64 {
        self.over(self.tp as f64, self.tp + self.fp)
    }

    /// The figures under the names the convention's implementation reports them by (TrackEval's
    /// `CLR_TP`, `MOTA`, … or py-motmetrics' `num_detections`, `mota`, …; MOTP as TrackEval's
    /// mean similarity or py-motmetrics' mean distance), for reports and for comparing with them.
    pub fn named(&self, convention: Convention) -> Vec<(&'static str, f64)> {
        let counts = [
            self.tp,
            self.fn_,
            self.fp,
            self.id_switches,
            self.fragmentations,
            self.mostly_tracked,
            self.partially_tracked,
            self.mostly_lost,
        ]
        .map(|c| c as f64);
        let (names, motp): ([&'static str; 12], f64) = match convention {
            Convention::TrackEval => (
                ["CLR_TP", "CLR_FN", "CLR_FP", "IDSW", "Frag", "MT", "PT", "ML", "MOTA", "MOTP", "CLR_Re", "CLR_Pr"],
                self.motp(),
            ),
            Convention::PyMotMetrics => (
                [
                    "num_detections",
                    "num_misses",
                    "num_false_positives",
                    "num_switches",
                    "num_fragmentations",
                    "mostly_tracked",
                    "partially_tracked",
                    "mostly_lost",
                    "mota",
                    "motp",
                    "recall",
                    "precision",
                ],
                self.motp_distance(),
            ),
        };
        let values = counts.into_iter().chain([self.mota(), motp, self.recall(), self.precision()]);
        names.into_iter().zip(values).collect()
    }
}

/// CLEAR MOT of a sequence: pairs with similarity at least `threshold` may match (TrackEval's
/// default 0.5: IoU ≥ 0.5 for boxes, half the zero distance for points), under `convention`.
///
/// # Errors
/// A threshold outside `(0, 1]`.
pub fn clear_mot(seq: &MotSequence, threshold: f64, convention: Convention) -> Result<ClearMot> {
    let tau = check_threshold(threshold)?;
    Ok(match convention {
        Convention::TrackEval => trackeval(seq, tau),
        Convention::PyMotMetrics => motmetrics(seq, tau),
    })
}

fn empty(seq: &MotSequence) -> ClearMot {
    ClearMot {
        tp: 0,
        fn_: 0,
        fp: 0,
        id_switches: 0,
        fragmentations: 0,
        mostly_tracked: 0,
        partially_tracked: 0,
        mostly_lost: 0,
        similarity_sum: 0.0,
        distance_sum: 0.0,
        frames: seq.len(),
    }
}

fn trackeval(seq: &MotSequence, tau: f64) -> ClearMot {
    let eps = f64::EPSILON;
    let n_gt = seq.truth_ids.len();
    let mut r = empty(seq);
    let (gt_dets, tr_dets) = (seq.truth_count(), seq.track_count());
    if tr_dets == 0 || gt_dets == 0 {
        r.fn_ = gt_dets;
        r.fp = tr_dets;
        r.mostly_lost = if tr_dets == 0 { n_gt } else { 0 };
        return r;
    }
    let mut gt_count = vec![0usize; n_gt];
    let mut gt_matched = vec![0usize; n_gt];
    let mut gt_frag = vec![0usize; n_gt];
    let mut prev_id: Vec<Option<usize>> = vec![None; n_gt];
    let mut prev_step: Vec<Option<usize>> = vec![None; n_gt];
    for f in &seq.frames {
        let (n, m) = (f.truth.len(), f.tracks.len());
        if n == 0 {
            r.fp += m;
            continue;
        }
        if m == 0 {
            r.fn_ += n;
            f.truth.iter().for_each(|&g| gt_count[g] += 1);
            continue;
        }
        let mut score = vec![0.0; n * m];
        for i in 0..n {
            for j in 0..m {
                let s = f.sim(i, j);
                if s >= tau - eps {
                    let cont = if prev_step[f.truth[i]] == Some(f.tracks[j]) { 1000.0 } else { 0.0 };
                    score[i * m + j] = cont + s;
                }
            }
        }
        let neg: Vec<f64> = score.iter().map(|s| -s).collect();
        let pairs: Vec<(usize, usize)> =
            assign_pairs(&neg, n, m).into_iter().filter(|&(i, j)| score[i * m + j] > eps).collect();
        for &(i, j) in &pairs {
            let (g, t) = (f.truth[i], f.tracks[j]);
            if prev_id[g].is_some_and(|p| p != t) {
                r.id_switches += 1;
            }
        }
        f.truth.iter().for_each(|&g| gt_count[g] += 1);
        let was: Vec<bool> = prev_step.iter().map(Option::is_none).collect();
        prev_step.iter_mut().for_each(|p| *p = None);
        for &(i, j) in &pairs {
            let (g, t) = (f.truth[i], f.tracks[j]);
            gt_matched[g] += 1;
            prev_id[g] = Some(t);
            prev_step[g] = Some(t);
            let s = f.sim(i, j);
            r.similarity_sum += s;
            r.distance_sum += seq.measure.distance(s);
        }
        for g in 0..n_gt {
            if was[g] && prev_step[g].is_some() {
                gt_frag[g] += 1;
            }
        }
        r.tp += pairs.len();
        r.fn_ += n - pairs.len();
        r.fp += m - pairs.len();
    }
    let ratios: Vec<f64> =
        (0..n_gt).filter(|&g| gt_count[g] > 0).map(|g| gt_matched[g] as f64 / gt_count[g] as f64).collect();
    r.mostly_tracked = ratios.iter().filter(|&&x| x > 0.8).count();
    r.partially_tracked = ratios.iter().filter(|&&x| x >= 0.2).count() - r.mostly_tracked;
    r.mostly_lost = n_gt - r.mostly_tracked - r.partially_tracked;
    r.fragmentations = gt_frag.iter().filter(|&&c| c > 0).map(|c| c - 1).sum();
    r
}

fn motmetrics(seq: &MotSequence, tau: f64) -> ClearMot {
    let n_gt = seq.truth_ids.len();
    let mut r = empty(seq);
    // The track each target was last matched to; per target, its frames as tracked or missed.
    let mut last: Vec<Option<usize>> = vec![None; n_gt];
    let mut history: Vec<Vec<bool>> = vec![Vec::new(); n_gt];
    for f in &seq.frames {
        let (n, m) = (f.truth.len(), f.tracks.len());
        let valid = |i: usize, j: usize| f.sim(i, j) >= tau;
        let mut row_done = vec![false; n];
        let mut col_done = vec![false; m];
        let mut matched = Vec::new();
        // 1. Carry the established pairs forward.
        for i in 0..n {
            if let Some(h) = last[f.truth[i]] {
                if let Some(j) = (0..m).find(|&j| f.tracks[j] == h && !col_done[j]) {
                    if valid(i, j) {
                        row_done[i] = true;
                        col_done[j] = true;
                        matched.push((i, j));
                    }
                }
            }
        }
        // 2. The rest: the most pairs, then the least total distance.
        let rows: Vec<usize> = (0..n).filter(|&i| !row_done[i]).collect();
        let cols: Vec<usize> = (0..m).filter(|&j| !col_done[j]).collect();
        if rows.iter().any(|&i| cols.iter().any(|&j| valid(i, j))) {
            // A forbidden pair costs more than any assignment of allowed ones (py-motmetrics'
            // `add_expensive_edges`): the most pairs first, then the least distance.
            let big = 2.0 * (rows.len().min(cols.len()) as f64) * (seq.measure.distance(0.0) + 1.0) + 1.0;
            let cost: Vec<f64> = rows
                .iter()
                .flat_map(|&i| {
                    cols.iter().map(move |&j| if valid(i, j) { seq.measure.distance(f.sim(i, j)) } else { big })
                })
                .collect();
            for (a, b) in assign_pairs(&cost, rows.len(), cols.len()) {
                let (i, j) = (rows[a], cols[b]);
                if !valid(i, j) {
                    continue;
                }
                let (g, t) = (f.truth[i], f.tracks[j]);
                if last[g].is_some_and(|h| h != t) {
                    r.id_switches += 1;
                }
                matched.push((i, j));
                row_done[i] = true;
            }
        }
        for &(i, j) in &matched {
            let (g, t) = (f.truth[i], f.tracks[j]);
            last[g] = Some(t);
            let s = f.sim(i, j);
            r.similarity_sum += s;
            r.distance_sum += seq.measure.distance(s);
        }
        for i in 0..n {
            history[f.truth[i]].push(row_done[i]);
        }
        r.tp += matched.len();
        r.fn_ += n - matched.len();
        r.fp += m - matched.len();
    }
    for h in &history {
        let ratio = h.iter().filter(|&&t| t).count() as f64 / h.len().max(1) as f64;
        if ratio >= 0.8 {
            r.mostly_tracked += 1;
        } else if ratio >= 0.2 {
            r.partially_tracked += 1;
        } else {
            r.mostly_lost += 1;
        }
        if let (Some(a), Some(b)) = (h.iter().position(|&t| t), h.iter().rposition(|&t| t)) {
            r.fragmentations += h[a..=b].windows(2).filter(|w| w[0] && !w[1]).count();
        }
    }
    r
}

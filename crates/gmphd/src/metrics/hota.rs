//! HOTA, higher-order tracking accuracy (Luiten et al. 2021), as TrackEval computes it.

use serde::{Deserialize, Serialize};

use super::assignment::assign_pairs;
use super::sequence::MotSequence;

/// The localisation thresholds `α = 0.05, 0.10, …, 0.95` at which HOTA is evaluated.
pub fn hota_alphas() -> [f64; 19] {
    // As NumPy's `arange(0.05, 0.99, 0.05)`: start + k · (second − start).
    let step = (0.05 + 0.05) - 0.05;
    core::array::from_fn(|k| 0.05 + k as f64 * step)
}

/// HOTA and its parts at each threshold of [`hota_alphas`]; the methods average over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hota {
    /// `$\mathrm{HOTA}_α = \sqrt{\mathrm{DetA}_α\,\mathrm{AssA}_α}$`.
    pub hota: Vec<f64>,
    /// Detection accuracy `$|\mathrm{TP}| / (|\mathrm{TP}| + |\mathrm{FN}| + |\mathrm{FP}|)$`.
    pub det_a: Vec<f64>,
    /// Association accuracy: the mean over true positives `c` of
    /// `$|\mathrm{TPA}(c)| / (|\mathrm{TPA}(c)| + |\mathrm{FNA}(c)| + |\mathrm{FPA}(c)|)$`.
    pub ass_a: Vec<f64>,
    /// Detection recall.
    pub det_re: Vec<f64>,
    /// Detection precision.
    pub det_pr: Vec<f64>,
    /// Association recall.
    pub ass_re: Vec<f64>,
    /// Association precision.
    pub ass_pr: Vec<f64>,
    /// Localisation accuracy: the mean similarity of the true positives.
    pub loc_a: Vec<f64>,
    /// True positives.
    pub tp: Vec<usize>,
    /// False negatives.
    pub fn_: Vec<usize>,
    /// False positives.
    pub fp: Vec<usize>,
}

impl Hota {
    fn mean(v: &[f64]) -> f64 {
        v.iter().sum::<f64>() / v.len() as f64
    }

    /// HOTA, the mean over the thresholds (TrackEval's summary figure).
    pub fn score(&self) -> f64 {
        Self::mean(&self.hota)
    }

    /// DetA, the mean over the thresholds.
    pub fn det_a(&self) -> f64 {
        Self::mean(&self.det_a)
    }

    /// AssA, the mean over the thresholds.
    pub fn ass_a(&self) -> f64 {
        Self::mean(&self.ass_a)
    }

    /// LocA, the mean over the thresholds.
    pub fn loc_a(&self) -> f64 {
        Self::mean(&self.loc_a)
    }

    /// The per-threshold figures under TrackEval's names (`HOTA`, `DetA`, `AssA`, `DetRe`,
    /// `DetPr`, `AssRe`, `AssPr`, `LocA`, `HOTA_TP`, `HOTA_FN`, `HOTA_FP`).
    pub fn named(&self) -> Vec<(&'static str, Vec<f64>)> {
        let counts = |v: &[usize]| v.iter().map(|&c| c as f64).collect();
        vec![
            ("HOTA", self.hota.clone()),
            ("DetA", self.det_a.clone()),
            ("AssA", self.ass_a.clone()),
            ("DetRe", self.det_re.clone()),
            ("DetPr", self.det_pr.clone()),
            ("AssRe", self.ass_re.clone()),
            ("AssPr", self.ass_pr.clone()),
            ("LocA", self.loc_a.clone()),
            ("HOTA_TP", counts(&self.tp)),
            ("HOTA_FN", counts(&self.fn_)),
            ("HOTA_FP", counts(&self.fp)),
        ]
    }
}

/// HOTA of a sequence (Luiten et al. 2021) as TrackEval's `HOTA.eval_sequence`: in each frame
/// one optimal assignment maximising `$\sum A_{ij} s_{ij}$`, where `$A_{ij}$` is the global
/// alignment of the two ids (their soft co-occurrence, Jaccard-normalised over the sequence)
/// and `$s_{ij}$` the similarity; at each `α` the pairs with `$s \ge α$` are the true
/// positives. A sequence with no tracks or no truth scores 0 with `LocA` 1, as TrackEval.
pub fn hota(seq: &MotSequence) -> Hota {
    let eps = f64::EPSILON;
    let alphas = hota_alphas();
    let a_n = alphas.len();
    let (n, m) = (seq.truth_ids.len(), seq.track_ids.len());
    let mut r = Hota {
        hota: vec![0.0; a_n],
        det_a: vec![0.0; a_n],
        ass_a: vec![0.0; a_n],
        det_re: vec![0.0; a_n],
        det_pr: vec![0.0; a_n],
        ass_re: vec![0.0; a_n],
        ass_pr: vec![0.0; a_n],
        loc_a: vec![0.0; a_n],
        tp: vec![0; a_n],
        fn_: vec![0; a_n],
        fp: vec![0; a_n],
    };
    let (gt_dets, tr_dets) = (seq.truth_count(), seq.track_count());
    if tr_dets == 0 || gt_dets == 0 {
        r.fn_ = vec![gt_dets; a_n];
        r.fp = vec![tr_dets; a_n];
        r.loc_a = vec![1.0; a_n];
        return r;
    }
    let mut potential = vec![0.0; n * m];
    let mut gt_count = vec![0.0; n];
    let mut tr_count = vec![0.0; m];
    for f in &seq.frames {
        let (fn_, fm) = (f.truth.len(), f.tracks.len());
        let rows: Vec<f64> = (0..fn_).map(|i| (0..fm).map(|j| f.sim(i, j)).sum()).collect();
        let cols: Vec<f64> = (0..fm).map(|j| (0..fn_).map(|i| f.sim(i, j)).sum()).collect();
        for i in 0..fn_ {
            for j in 0..fm {
                let s = f.sim(i, j);
                let denom = cols[j] + rows[i] - s;
                if denom > eps {
                    potential[f.truth[i] * m + f.tracks[j]] += s / denom;
                }
            }
        }
        f.truth.iter().for_each(|&g| gt_count[g] += 1.0);
        f.tracks.iter().for_each(|&t| tr_count[t] += 1.0);
    }
    let alignment: Vec<f64> =
        (0..n * m).map(|k| potential[k] / (gt_count[k / m] + tr_count[k % m] - potential[k])).collect();
    let mut matches = vec![vec![0.0; n * m]; a_n];
    let mut loc_sum = vec![0.0; a_n];
    for f in &seq.frames {
        let (fn_, fm) = (f.truth.len(), f.tracks.len());
        if fn_ == 0 || fm == 0 {
            r.fp.iter_mut().for_each(|x| *x += fm);
            r.fn_.iter_mut().for_each(|x| *x += fn_);
            continue;
        }
        let neg: Vec<f64> = (0..fn_)
            .flat_map(|i| (0..fm).map(move |j| (i, j)))
            .map(|(i, j)| -(alignment[f.truth[i] * m + f.tracks[j]] * f.sim(i, j)))
            .collect();
        let pairs = assign_pairs(&neg, fn_, fm);
        for (a, alpha) in alphas.iter().enumerate() {
            let mut k = 0;
            for &(i, j) in &pairs {
                let s = f.sim(i, j);
                if s >= alpha - eps {
                    k += 1;
                    loc_sum[a] += s;
                    matches[a][f.truth[i] * m + f.tracks[j]] += 1.0;
                }
            }
            r.tp[a] += k;
            r.fn_[a] += fn_ - k;
            r.fp[a] += fm - k;
        }
    }
    for a in 0..a_n {
        let tp = (r.tp[a] as f64).max(1.0);
        let (mut ass_a, mut ass_re, mut ass_pr) = (0.0, 0.0, 0.0);
        for (k, &c) in matches[a].iter().enumerate() {
            if c > 0.0 {
                let (g, t) = (gt_count[k / m], tr_count[k % m]);
                ass_a += c * c / (g + t - c).max(1.0);
                ass_re += c * c / g.max(1.0);
                ass_pr += c * c / t.max(1.0);
            }
        }
        r.ass_a[a] = ass_a / tp;
        r.ass_re[a] = ass_re / tp;
        r.ass_pr[a] = ass_pr / tp;
        r.loc_a[a] = loc_sum[a].max(1e-10) / (r.tp[a] as f64).max(1e-10);
        let (tp_, fn_, fp_) = (r.tp[a] as f64, r.fn_[a] as f64, r.fp[a] as f64);
        r.det_re[a] = tp_ / (tp_ + fn_).max(1.0);
        r.det_pr[a] = tp_ / (tp_ + fp_).max(1.0);
        r.det_a[a] = tp_ / (tp_ + fn_ + fp_).max(1.0);
        r.hota[a] = (r.det_a[a] * r.ass_a[a]).sqrt();
    }
    r
}

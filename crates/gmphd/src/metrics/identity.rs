//! The identity metrics IDF1, IDP, IDR (Ristani et al. 2016).

use serde::{Deserialize, Serialize};

use super::assignment::assign_pairs;
use super::clear::Convention;
use super::sequence::{MotSequence, check_threshold};
use crate::error::Result;

/// Identity counts of a sequence (Ristani et al. 2016), and its scores as methods.
///
/// Each true id is matched to at most one track id for the whole sequence, so as to maximise
/// the identity true positives `IDTP`: the frames in which the two are present together with a
/// similarity at least the threshold. TrackEval and py-motmetrics agree here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// Identity true positives.
    pub idtp: usize,
    /// Identity false positives: track detections not on their matched true id.
    pub idfp: usize,
    /// Identity false negatives: true detections not on their matched track id.
    pub idfn: usize,
}

impl Identity {
    /// `$\mathrm{IDF1} = \mathrm{IDTP} / \max(1, \mathrm{IDTP} + \frac12 \mathrm{IDFP} + \frac12 \mathrm{IDFN})$`.
    pub fn idf1(&self) -> f64 {
        self.idtp as f64 / (self.idtp as f64 + 0.5 * self.idfp as f64 + 0.5 * self.idfn as f64).max(1.0)
    }

    /// Identity precision, `IDTP / (IDTP + IDFP)`.
    pub fn idp(&self) -> f64 {
        self.idtp as f64 / ((self.idtp + self.idfp) as f64).max(1.0)
    }

    /// Identity recall, `IDTP / (IDTP + IDFN)`.
    pub fn idr(&self) -> f64 {
        self.idtp as f64 / ((self.idtp + self.idfn) as f64).max(1.0)
    }

    /// The figures under the names the convention's implementation reports them by
    /// (TrackEval's `IDTP`, `IDF1`, … or py-motmetrics' `idtp`, `idf1`, …).
    pub fn named(&self, convention: Convention) -> Vec<(&'static str, f64)> {
        let names = match convention {
            Convention::TrackEval => ["IDTP", "IDFP", "IDFN", "IDF1", "IDP", "IDR"],
            Convention::PyMotMetrics => ["idtp", "idfp", "idfn", "idf1", "idp", "idr"],
        };
        let values = [self.idtp as f64, self.idfp as f64, self.idfn as f64, self.idf1(), self.idp(), self.idr()];
        names.into_iter().zip(values).collect()
    }
}

/// The identity metrics of a sequence, pairs with similarity at least `threshold` counting.
///
/// # Errors
/// A threshold outside `(0, 1]`.
pub fn identity(seq: &MotSequence, threshold: f64) -> Result<Identity> {
    let tau = check_threshold(threshold)?;
    let (n, m) = (seq.truth_ids.len(), seq.track_ids.len());
    let mut together = vec![0.0; n * m];
    for f in &seq.frames {
        for (i, &g) in f.truth.iter().enumerate() {
            for (j, &t) in f.tracks.iter().enumerate() {
                if f.sim(i, j) >= tau {
                    together[g * m + t] += 1.0;
                }
            }
        }
    }
    let neg: Vec<f64> = together.iter().map(|c| -c).collect();
    let idtp = assign_pairs(&neg, n, m).into_iter().map(|(g, t)| together[g * m + t] as usize).sum::<usize>();
    Ok(Identity { idtp, idfp: seq.track_count() - idtp, idfn: seq.truth_count() - idtp })
}

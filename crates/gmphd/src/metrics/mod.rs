//! Performance metrics for multi-target tracking.

pub(crate) mod assignment;
pub(crate) mod clear;
pub(crate) mod consistency;
pub(crate) mod hota;
pub(crate) mod identity;
pub(crate) mod ospa;
pub(crate) mod sequence;
pub(crate) mod tracks;

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// The field's three figures of a sequence at TrackEval's defaults (similarity threshold 0.5,
/// [`clear::Convention::TrackEval`]): CLEAR MOT, the identity metrics and HOTA.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotScores {
    /// CLEAR MOT.
    pub clear: clear::ClearMot,
    /// IDF1, IDP, IDR.
    pub identity: identity::Identity,
    /// HOTA.
    pub hota: hota::Hota,
}

impl MotScores {
    /// The scores of a sequence at TrackEval's default threshold, 0.5.
    pub fn of(seq: &sequence::MotSequence) -> Self {
        Self::at(seq, 0.5).expect("0.5 is a valid threshold")
    }

    /// The scores of a sequence with CLEAR MOT and IDF1 at a similarity `threshold` (HOTA has
    /// its own thresholds).
    ///
    /// # Errors
    /// A threshold outside `(0, 1]`.
    pub fn at(seq: &sequence::MotSequence, threshold: f64) -> Result<Self> {
        Ok(Self {
            clear: clear::clear_mot(seq, threshold, clear::Convention::TrackEval)?,
            identity: identity::identity(seq, threshold)?,
            hota: hota::hota(seq),
        })
    }
}

//! Naming floor tracks by their tags: the tracker of one floor plane that both the RFID
//! tracker ([`crate::RfidTracker`] with [`crate::Labelling::Anonymous`]) and the system's
//! fusion tracker run, written once.
//!
//! The floor filter's pieces: state `$[x, \dot x, y, \dot y]$`, every measurement a floor
//! position `$z = (x, y)$` that brings its own covariance ([`floor_model`]), and a birth at
//! each unexplained measurement ([`floor_birth`]).
//!
//! **Votes.** Each estimate takes a vote for the tag of the fix nearest to it, by the
//! Mahalanobis distance `$d^2 = (z - Hx)^\top (HPH^\top + R)^{-1} (z - Hx)$` gated at
//! [`NamingParams::gate`] (`$\chi^2_2$`, 9 by default: 98.9 %); older votes fade by
//! [`NamingParams::memory`] per scan (`$w \leftarrow m\,w$`).
//!
//! **Names.** A label is named after tag `$T$` once `$T$`'s vote weight reaches
//! [`NamingParams::votes`] and is more than half of the label's votes. With an exclusive
//! [`NamingParams::hold`] of `$h$` seconds, a tag names at most one track (a person is one
//! track): not while another label reported within the last `$h$` seconds holds it. Without
//! one, two tracks near one fix may both carry its tag, as Paper IV's association allows.
//! With [`Renaming::Never`] a name, once given, stays with its label;
//! with [`Renaming::ByMajority`] a named label whose votes come to favour another tag by the
//! same rule takes that tag (a label that passed to another person where people met).
//!
//! Paper IV attaches tags to the anonymous GM-PHD labels by association; the vote weights, the
//! hold and the renaming rule are this crate's, stated here.

use std::collections::{BTreeMap, BTreeSet};

use gmphd::{Estimate, MeasurementBirth};
use imss_core::nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};
use imss_core::{Checked, Gaussian, LinearMeasurement, PositionMeasurement, SensorId, TagId, Validate, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The sensor that RFID fixes come from as floor measurements (stereo pairs are sensors
/// `0, 1, …`).
pub const RFID_SENSOR: SensorId = SensorId(1000);

/// The floor measurement model `$z = Hx$`, `$H$` taking `$(x, y)$` of `$[x, \dot x, y, \dot y]$`;
/// its noise is a placeholder, as every floor measurement brings its own covariance.
///
/// # Errors
/// None in practice (the model is fixed); the `Result` is the model constructor's.
pub fn floor_model() -> Result<LinearMeasurement<4, 2>> {
    let h = Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    Ok(LinearMeasurement::new(h, Matrix2::identity())?)
}

/// Measurement-driven birth on the floor: an unexplained measurement `$z$` proposes a
/// component of weight `weight` at `$[z_x, 0, z_y, 0]$` with position variance
/// `position_var` (m²) and velocity variance `velocity_var` (m²/s²).
///
/// # Errors
/// A weight outside `$(0, 1]$`; a variance that is not positive and finite.
pub fn floor_birth(weight: f64, position_var: f64, velocity_var: f64) -> Result<MeasurementBirth<4, 2>> {
    check::positive("position_var", position_var)?;
    check::positive("velocity_var", velocity_var)?;
    let cov = Matrix4::from_diagonal(&Vector4::new(position_var, velocity_var, position_var, velocity_var));
    Ok(MeasurementBirth::new(weight, 0.5, move |z: &Vector2<f64>| {
        // The covariance is positive definite by the checks above.
        Gaussian::new_unchecked(Vector4::new(z.x, 0.0, z.y, 0.0), cov)
    })?)
}

/// Whether a named label can take another tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Renaming {
    /// A name stays with its label (a new label can take a tag over only from a track gone
    /// for [`NamingParams::hold`]).
    Never,
    /// A named label takes the tag its votes now favour, by the naming rule.
    ByMajority,
}

/// How tag votes name tracks; [`NamingParams::check`] gives a [`Naming`] config.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamingParams {
    /// The vote weight a tag needs to name a label (with every vote kept, a count of fixes).
    pub votes: f64,
    /// The share of a label's votes kept from one scan to the next, in `[0, 1]` (`1`: every
    /// vote since the label was born counts).
    pub memory: f64,
    /// With `Some(h)`, a tag names one track at a time, and a label keeps its tag from others
    /// for `h` seconds after it was last reported; with `None`, tags are not exclusive.
    pub hold: Option<f64>,
    /// The Mahalanobis gate of a vote (`$\chi^2$` with 2 degrees of freedom).
    pub gate: f64,
    /// Whether a named label can take another tag.
    pub renaming: Renaming,
}

impl NamingParams {
    /// The system's fusion tracker: three votes name a label, every vote kept, names stick,
    /// a tag names one track and is held for 1.5 s after its track was last reported.
    pub fn sticky() -> Self {
        Self { votes: 3.0, memory: 1.0, hold: Some(1.5), gate: 9.0, renaming: Renaming::Never }
    }

    /// The anonymous RFID tracker of Paper IV: one vote names a label, votes fade by 0.7 a
    /// scan (half of them forgotten in two scans), a label takes the tag its recent votes
    /// favour, and tags are not exclusive.
    pub fn fading() -> Self {
        Self { votes: 1.0, memory: 0.7, hold: None, gate: 9.0, renaming: Renaming::ByMajority }
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// A vote weight or gate that is not positive and finite, a memory outside `[0, 1]`, a
    /// negative or non-finite hold.
    pub fn check(self) -> Result<Naming> {
        Checked::new(self)
    }
}

impl Validate for NamingParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        check::positive("naming.votes", self.votes)?;
        check::probability("naming.memory", self.memory)?;
        if let Some(h) = self.hold {
            check::non_negative("naming.hold", h)?;
        }
        check::positive("naming.gate", self.gate)?;
        Ok(())
    }
}

/// Checked [`NamingParams`] (from [`NamingParams::check`]); reads as [`NamingParams`].
pub type Naming = Checked<NamingParams>;

/// The votes and names of a floor tracker's labels (a checkpoint: serialisable).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TagVotes {
    naming: Naming,
    /// Per label, the vote weight of each tag.
    votes: BTreeMap<u64, BTreeMap<TagId, f64>>,
    /// The tag each named label carries.
    named: BTreeMap<u64, TagId>,
    /// When each label was last reported.
    last_seen: BTreeMap<u64, f64>,
}

impl TagVotes {
    /// No votes yet.
    pub fn new(naming: Naming) -> Self {
        Self { naming, votes: BTreeMap::new(), named: BTreeMap::new(), last_seen: BTreeMap::new() }
    }

    /// Whether the state could be a tracker's (finite, non-negative votes and finite times),
    /// for a checkpoint read back.
    pub fn is_valid(&self) -> bool {
        self.votes.values().flat_map(|v| v.values()).all(|w| w.is_finite() && *w >= 0.0)
            && self.last_seen.values().all(|t| t.is_finite())
    }

    /// One scan's votes: the old ones fade by the memory, then each estimate (state
    /// `$[x, \dot x, y, \dot y]$`) takes a vote for the tag of the fix nearest to it within
    /// the gate.
    pub fn vote(&mut self, est: &[Estimate<4>], fixes: &[PositionMeasurement<2>]) {
        let keep = self.naming.memory;
        if keep < 1.0 {
            self.votes.values_mut().flat_map(|v| v.values_mut()).for_each(|w| *w *= keep);
        }
        for e in est {
            let p = Vector2::new(e.mean[0], e.mean[2]);
            let pc = Matrix2::new(e.cov[(0, 0)], e.cov[(0, 2)], e.cov[(2, 0)], e.cov[(2, 2)]);
            let nearest = fixes
                .iter()
                .filter_map(|f| {
                    let tag = f.tag()?;
                    let d = f.z() - p;
                    let d2 = d.dot(&((pc + f.r()).try_inverse()? * d));
                    (d2 < self.naming.gate).then_some((tag, d2))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((tag, _)) = nearest {
                *self.votes.entry(e.label.0).or_default().entry(tag).or_insert(0.0) += 1.0;
            }
        }
    }

    /// The tag of each of `labels`, reported at `time` (see the module documentation).
    pub fn name(&mut self, time: f64, labels: &[u64]) -> Vec<Option<TagId>> {
        let p = *self.naming.params();
        let current: BTreeSet<u64> = labels.iter().copied().collect();
        for &l in &current {
            self.last_seen.insert(l, time);
        }
        // A holder keeps its tag while it was reported within the hold time.
        let exclusive = p.hold.is_some();
        let hold = p.hold.unwrap_or(0.0);
        let alive = |l: &u64| exclusive && self.last_seen.get(l).is_some_and(|t| time - t <= hold);
        let mut held: BTreeMap<TagId, u64> =
            self.named.iter().filter(|(l, _)| alive(l)).map(|(l, t)| (*t, *l)).collect();
        for &label in &current {
            let named = self.named.get(&label).copied();
            if named.is_some() && p.renaming == Renaming::Never {
                continue;
            }
            let Some(v) = self.votes.get(&label) else { continue };
            let total: f64 = v.values().sum();
            let Some((&tag, &w)) = v.iter().max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0))) else { continue };
            if named == Some(tag) || w < p.votes || 2.0 * w <= total || held.contains_key(&tag) {
                continue;
            }
            if exclusive {
                if let Some(old) = named {
                    held.remove(&old);
                }
                self.named.retain(|_, t| *t != tag);
                held.insert(tag, label);
            }
            self.named.insert(label, tag);
        }
        labels.iter().map(|l| self.named.get(l).copied()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gmphd::Label;
    use imss_core::SensorId;

    fn estimate(label: u64, x: f64, y: f64) -> Estimate<4> {
        Estimate {
            label: Label(label),
            mean: Vector4::new(x, 0.0, y, 0.0),
            cov: Matrix4::identity() * 0.05,
            weight: 1.0,
            confirmed: true,
            coasting: false,
            track: Some(label),
        }
    }

    fn fix(tag: u64, x: f64, y: f64) -> PositionMeasurement<2> {
        PositionMeasurement::from_parts(0.0, SensorId(0), Vector2::new(x, y), Matrix2::identity() * 0.05)
            .expect("valid")
            .with_tag(TagId(tag))
    }

    #[test]
    fn three_fixes_name_a_label_and_the_name_sticks() {
        let mut v = TagVotes::new(NamingParams::sticky().check().expect("valid"));
        let est = [estimate(1, 1.0, 1.0), estimate(2, 4.0, 4.0)];
        for k in 0..2 {
            v.vote(&est, &[fix(7, 1.1, 0.9)]);
            assert_eq!(v.name(f64::from(k), &[1, 2]), [None, None], "scan {k}: too few votes");
        }
        v.vote(&est, &[fix(7, 1.1, 0.9), fix(8, 9.0, 9.0)]);
        assert_eq!(v.name(2.0, &[1, 2]), [Some(TagId(7)), None], "the far fix is gated out");
        // Tag 7 now votes for label 2 many times: names stick.
        let moved = [estimate(1, 1.0, 1.0), estimate(2, 4.0, 4.0)];
        for k in 3..10 {
            v.vote(&moved, &[fix(7, 4.0, 4.0)]);
            assert_eq!(v.name(f64::from(k), &[1, 2]), [Some(TagId(7)), None], "held by label 1");
        }
    }

    #[test]
    fn fading_votes_rename_a_label() {
        let mut v = TagVotes::new(NamingParams::fading().check().expect("valid"));
        let est = [estimate(1, 1.0, 1.0)];
        for k in 0..10 {
            v.vote(&est, &[fix(3, 1.0, 1.0)]);
            v.name(f64::from(k), &[1]);
        }
        let mut last = None;
        for k in 10..14 {
            v.vote(&est, &[fix(4, 1.0, 1.0)]);
            last = v.name(f64::from(k), &[1])[0];
        }
        assert_eq!(last, Some(TagId(4)), "recent votes win");
        let json = serde_json::to_string(&v).expect("ser");
        assert_eq!(serde_json::from_str::<TagVotes>(&json).expect("de"), v);
    }

    #[test]
    fn exclusive_tags_name_one_label_at_a_time() {
        // Two labels on one spot both take the fix's vote.
        let est = [estimate(1, 1.0, 1.0), estimate(2, 1.2, 1.0)];
        let exclusive = NamingParams { votes: 1.0, ..NamingParams::sticky() };
        let mut v = TagVotes::new(exclusive.check().expect("valid"));
        v.vote(&est, &[fix(5, 1.05, 1.0)]);
        assert_eq!(v.name(0.0, &[1, 2]), [Some(TagId(5)), None], "the first label holds it");
        let mut shared = TagVotes::new(NamingParams::fading().check().expect("valid"));
        shared.vote(&est, &[fix(5, 1.05, 1.0)]);
        assert_eq!(shared.name(0.0, &[1, 2]), [Some(TagId(5)), Some(TagId(5))], "not exclusive");
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = [
            NamingParams { votes: 0.0, ..NamingParams::sticky() },
            NamingParams { memory: 1.5, ..NamingParams::sticky() },
            NamingParams { hold: Some(f64::NAN), ..NamingParams::sticky() },
            NamingParams { gate: -1.0, ..NamingParams::sticky() },
        ];
        for (p, field) in bad.iter().zip(["naming.votes", "naming.memory", "naming.hold", "naming.gate"]) {
            let e = p.check().expect_err("rejected");
            assert!(e.to_string().contains(field), "{e}");
        }
        let json = r#"{"votes": 3, "memory": 2, "hold": null, "gate": 9, "renaming": "never"}"#;
        assert!(serde_json::from_str::<Naming>(json).is_err(), "a checkpoint with a bad memory");
        assert!(floor_birth(0.1, 0.0, 0.5).is_err());
    }
}

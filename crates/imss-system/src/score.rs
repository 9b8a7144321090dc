//! Scoring: the tracks of a run against the truth — OSPA and GOSPA per frame (`$c$` from the
//! scenario, `$p = 2$`), label switches, the labels each person was given, and per person the
//! share of frames tracked and the mean error of the matched estimates (optimal assignment
//! within the cut-off).

use std::collections::BTreeMap;

use gmphd::scenario::MotSummary;
use gmphd::{MotScores, MotSequence, TrackPoint, gospa, label_statistics, ospa};
use imss_core::nalgebra::{Matrix2, Vector2};
use imss_core::{Identity, PositionMeasurement};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::events::{Event, Recogniser};
use crate::fusion::{Mode, Track, Tracker};
use crate::scenario::Scenario;
use crate::simulate::{Hidden, SensorFrame, Streams};
use crate::system::System;
use crate::vision::View;

/// The score of one tracker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeScore {
    /// Mean OSPA over the frames (m).
    pub mean_ospa: f64,
    /// Mean GOSPA over the frames (m).
    pub mean_gospa: f64,
    /// OSPA per frame.
    pub ospa: Vec<f64>,
    /// GOSPA per frame (`$\alpha = 2$`).
    pub gospa: Vec<f64>,
    /// Label switches over all people.
    pub switches: usize,
    /// Per person (by name), the labels assigned, in order of first use.
    pub labels: BTreeMap<String, Vec<Identity>>,
    /// Per frame, the reported tracks.
    pub tracks: Vec<Vec<Track>>,
    /// Per frame and person, the identity of the estimate matched to them (optimal
    /// assignment, within the OSPA cut-off).
    pub assigned: Vec<Vec<Option<Identity>>>,
    /// Per person (by name): the share of frames with an estimate matched to them, and the
    /// mean distance of the matched estimates (m).
    pub per_person: BTreeMap<String, PersonScore>,
    /// Pair frames the quality gate dropped.
    pub gated: usize,
    /// CLEAR MOT, IDF1 and HOTA (TrackEval's conventions; Euclidean similarity of zero
    /// distance twice the OSPA cut-off, so that pairs within the cut-off match).
    #[serde(default)]
    pub mot: Option<gmphd::scenario::MotSummary>,
    /// Per frame, the normalised estimation error squared `$e^\top P^{-1} e$` of each
    /// person's matched estimate against the truth (`$e$` the floor error, `$P$` the track's
    /// covariance; Bar-Shalom et al. 2001, §5.4): χ² with two degrees of freedom for a
    /// consistent tracker.
    #[serde(default)]
    pub nees: Vec<Vec<f64>>,
    /// Per frame, the tracker's normalised innovations squared ([`Tracker::innovations`]).
    #[serde(default)]
    pub nis: Vec<Vec<f64>>,
    /// The events recognised from the tracks ([`crate::events`]), in the order reported.
    #[serde(default)]
    pub events: Vec<Event>,
}

/// How well one person was tracked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonScore {
    /// Share of frames with an estimate matched within the OSPA cut-off.
    pub tracked: f64,
    /// Mean distance of the matched estimates (m).
    pub mean_error: f64,
}

impl ModeScore {
    /// Whether person `h.person` carries the same identity before and after the hidden
    /// stretch: the identity they were matched to most often in the `window` frames before it
    /// equals the one most often matched in the `window` frames after it (`None` when either
    /// side has no match or the stretch runs to the end).
    pub fn kept_through(&self, h: &Hidden, window: usize) -> Option<bool> {
        let before = self.dominant(h.person, h.start.saturating_sub(window)..h.start)?;
        let after = self.dominant(h.person, h.end..(h.end + window).min(self.assigned.len()))?;
        Some(before == after)
    }

    /// The identity matched to person `person` most often over `frames` (ties to the lower
    /// identity); `None` when they were matched to none.
    pub fn dominant(&self, person: usize, frames: std::ops::Range<usize>) -> Option<Identity> {
        let mut count: BTreeMap<Identity, usize> = BTreeMap::new();
        for k in frames {
            if let Some(id) = self.assigned[k][person] {
                *count.entry(id).or_insert(0) += 1;
            }
        }
        count.into_iter().max_by_key(|(id, n)| (*n, std::cmp::Reverse(*id))).map(|(id, _)| id)
    }
}

/// Per truth point, the label of the estimate assigned to it within `gate` and its distance.
fn assigned_labels(
    truth: &[Vector2<f64>],
    est: &[(Identity, Vector2<f64>)],
    gate: f64,
) -> (Vec<Option<Identity>>, Vec<Option<f64>>) {
    let (mut ids, mut dists) = (vec![None; truth.len()], vec![None; truth.len()]);
    if truth.is_empty() || est.is_empty() {
        return (ids, dists);
    }
    let big = 10.0 * gate;
    let d = |i: usize, j: usize| (truth[i] - est[j].1).norm().min(big);
    let pairs: Vec<(usize, usize)> = if truth.len() <= est.len() {
        let cost: Vec<f64> =
            (0..truth.len()).flat_map(|i| (0..est.len()).map(move |j| (i, j))).map(|(i, j)| d(i, j)).collect();
        gmphd::assign(&cost, truth.len(), est.len()).into_iter().enumerate().collect()
    } else {
        let cost: Vec<f64> =
            (0..est.len()).flat_map(|j| (0..truth.len()).map(move |i| (i, j))).map(|(i, j)| d(i, j)).collect();
        gmphd::assign(&cost, est.len(), truth.len()).into_iter().enumerate().map(|(j, i)| (i, j)).collect()
    };
    for (i, j) in pairs {
        if d(i, j) <= gate {
            ids[i] = Some(est[j].0);
            dists[i] = Some(d(i, j));
        }
    }
    (ids, dists)
}

impl System {
    /// Tracks `streams` with the sensors of `mode`, gated at the scenario's `quality.gate`,
    /// and scores the result.
    ///
    /// # Errors
    /// A tracker failure.
    pub fn track(&self, streams: &Streams, mode: Mode) -> Result<ModeScore> {
        self.track_with(streams, mode, self.scenario.quality.gate)
    }

    /// Tracks `streams` with the sensors of `mode`, dropping pair frames whose quality index
    /// is below `gate` (`None` keeps every frame), and scores the result.
    ///
    /// # Errors
    /// A gate outside the 1–5 scale; a tracker failure.
    pub fn track_with(&self, streams: &Streams, mode: Mode, gate: Option<f64>) -> Result<ModeScore> {
        let s = &self.scenario;
        let mut scorer = Scorer::new(s)?;
        self.follow(streams, mode, gate, |f, est, tracker| {
            let drops = if mode == Mode::Rfid { 0 } else { self.gate_drops(f, gate) };
            scorer.push(f, est, s.tracker.ospa_cutoff, drops, tracker.innovations())
        })?;
        scorer.finish(s)
    }

    /// The events recognised in `streams` tracked with the sensors of `mode`, gated at the
    /// scenario's `quality.gate`: the loop as it runs in the room, without the truth's scores
    /// ([`System::track`] recognises the same events and scores the tracks too).
    ///
    /// # Errors
    /// A tracker failure.
    pub fn events(&self, streams: &Streams, mode: Mode) -> Result<Vec<Event>> {
        let mut recogniser = Recogniser::new(&self.scenario)?;
        let mut events = Vec::new();
        self.follow(streams, mode, self.scenario.quality.gate, |f, est, _| {
            events.extend(recogniser.step_tracks(f.time, est));
            Ok(())
        })?;
        Ok(events)
    }

    /// Tracks `streams` frame by frame, giving `each` the frame, its tracks and the tracker.
    fn follow(
        &self,
        streams: &Streams,
        mode: Mode,
        gate: Option<f64>,
        mut each: impl FnMut(&SensorFrame, &[Track], &Tracker) -> Result<()>,
    ) -> Result<()> {
        if let Some(g) = gate.filter(|g| !(1.0..=5.0).contains(g)) {
            return Err(Error::invalid("quality.gate", format!("{g} is outside the 1–5 scale")));
        }
        let n = streams.frames.first().map_or(0, |f| f.vision.len());
        let views: Vec<View> = self.views.iter().take(n).cloned().collect();
        if views.len() != n {
            return Err(Error::invalid("streams", format!("{n} pairs for a plan of {}", self.views.len())));
        }
        let mut tracker = Tracker::new(&self.scenario, &views, mode)?;
        for f in &streams.frames {
            let vision = if mode == Mode::Rfid { vec![None; n] } else { self.gated(f, gate) };
            let est = tracker.step(f.time, &vision, f.rfid.as_deref())?;
            each(f, &est, &tracker)?;
        }
        Ok(())
    }

    /// The frame's pair detections as the tracker gets them: `None` for a pair without a frame
    /// or whose quality index is below `gate`.
    pub(crate) fn gated<'f>(
        &self,
        frame: &'f SensorFrame,
        gate: Option<f64>,
    ) -> Vec<Option<&'f [PositionMeasurement<2>]>> {
        frame
            .vision
            .iter()
            .zip(&frame.quality)
            .map(|(ms, q)| ms.as_deref().filter(|_| gate.is_none_or(|g| *q >= g)))
            .collect()
    }

    /// Pair frames of `frame` the gate drops.
    pub(crate) fn gate_drops(&self, frame: &SensorFrame, gate: Option<f64>) -> usize {
        frame.vision.iter().zip(&frame.quality).filter(|(ms, q)| ms.is_some() && gate.is_some_and(|g| **q < g)).count()
    }
}

/// The per-frame scores of a tracker, accumulated, and the events recognised from its tracks.
pub(crate) struct Scorer {
    recogniser: Recogniser,
    events: Vec<Event>,
    ospa: Vec<f64>,
    gospa: Vec<f64>,
    tracks: Vec<Vec<Track>>,
    assigned: Vec<Vec<Option<Identity>>>,
    /// The identities seen, numbered in order of first report (the metrics take numbers).
    numbers: BTreeMap<Identity, u64>,
    errors: Vec<Vec<Option<f64>>>,
    truth: Vec<Vec<TrackPoint<2>>>,
    est: Vec<Vec<TrackPoint<2>>>,
    gated: usize,
    nees: Vec<Vec<f64>>,
    nis: Vec<Vec<f64>>,
}

impl Scorer {
    pub(crate) fn new(s: &Scenario) -> Result<Self> {
        Ok(Self {
            recogniser: Recogniser::new(s)?,
            events: Vec::new(),
            ospa: Vec::new(),
            gospa: Vec::new(),
            tracks: Vec::new(),
            assigned: Vec::new(),
            numbers: BTreeMap::new(),
            errors: Vec::new(),
            truth: Vec::new(),
            est: Vec::new(),
            gated: 0,
            nees: Vec::new(),
            nis: Vec::new(),
        })
    }

    pub(crate) fn push(&mut self, f: &SensorFrame, est: &[Track], c: f64, gated: usize, nis: &[f64]) -> Result<()> {
        self.nis.push(nis.to_vec());
        self.events.extend(self.recogniser.step_tracks(f.time, est));
        // Only the people in the room are scored (someone away through a door is not missed).
        let here: Vec<usize> = (0..f.truth.len()).filter(|i| f.present.get(*i).copied().unwrap_or(true)).collect();
        let xs: Vec<Vector2<f64>> = here.iter().map(|i| f.truth[*i]).collect();
        let ys: Vec<Vector2<f64>> = est.iter().map(|e| Vector2::new(e.x, e.y)).collect();
        self.ospa.push(ospa(&xs, &ys, c, 2.0)?.total);
        self.gospa.push(gospa(&xs, &ys, c, 2.0)?.total);
        self.truth.push(here.iter().zip(&xs).map(|(i, x)| TrackPoint { id: *i as u64, x: *x }).collect());
        let numbers = &mut self.numbers;
        let ids: Vec<u64> = est
            .iter()
            .map(|e| {
                let n = numbers.len() as u64;
                *numbers.entry(e.id).or_insert(n)
            })
            .collect();
        self.est.push(ids.iter().zip(&ys).map(|(id, y)| TrackPoint { id: *id, x: *y }).collect());
        self.tracks.push(est.to_vec());
        let labelled: Vec<(Identity, Vector2<f64>)> = est.iter().zip(&ys).map(|(e, y)| (e.id, *y)).collect();
        let (ids, dists) = assigned_labels(&xs, &labelled, c);
        let nees = ids
            .iter()
            .zip(&xs)
            .filter_map(|(id, x)| {
                let t = est.iter().find(|e| Some(e.id) == *id)?;
                let p = Matrix2::new(t.cov[0][0], t.cov[0][1], t.cov[1][0], t.cov[1][1]);
                let e = Vector2::new(t.x, t.y) - x;
                p.cholesky().map(|ch| e.dot(&ch.solve(&e)))
            })
            .collect();
        self.nees.push(nees);
        // Back to every person's slot.
        let (mut all_ids, mut all_dists) = (vec![None; f.truth.len()], vec![None; f.truth.len()]);
        for ((i, id), d) in here.iter().zip(ids).zip(dists) {
            all_ids[*i] = id;
            all_dists[*i] = d;
        }
        self.assigned.push(all_ids);
        self.errors.push(all_dists);
        self.gated += gated;
        Ok(())
    }

    pub(crate) fn finish(self, s: &Scenario) -> Result<ModeScore> {
        let c = s.tracker.ospa_cutoff;
        let stats = label_statistics(&self.truth, &self.est, c)?;
        let mot = if self.truth.is_empty() {
            None
        } else {
            let seq = MotSequence::points(&self.truth, &self.est, 2.0 * c)?;
            Some(MotSummary::of(&MotScores::of(&seq), 2.0 * c))
        };
        let identity: BTreeMap<u64, Identity> = self.numbers.iter().map(|(id, n)| (*n, *id)).collect();
        let labels = stats
            .per_target
            .iter()
            .map(|(i, l)| (s.people[*i as usize].name.clone(), l.iter().map(|n| identity[n]).collect()))
            .collect();
        let n = self.ospa.len().max(1) as f64;
        let per_person = s
            .people
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let hits: Vec<f64> = self.errors.iter().filter_map(|e| e[i]).collect();
                let mean_error = if hits.is_empty() { f64::NAN } else { hits.iter().sum::<f64>() / hits.len() as f64 };
                (p.name.clone(), PersonScore { tracked: hits.len() as f64 / n, mean_error })
            })
            .collect();
        Ok(ModeScore {
            mean_ospa: self.ospa.iter().sum::<f64>() / n,
            mean_gospa: self.gospa.iter().sum::<f64>() / n,
            ospa: self.ospa,
            gospa: self.gospa,
            switches: stats.switches,
            labels,
            tracks: self.tracks,
            assigned: self.assigned,
            per_person,
            gated: self.gated,
            mot,
            nees: self.nees,
            nis: self.nis,
            events: self.events,
        })
    }
}

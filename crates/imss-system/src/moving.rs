//! The moving loop: fewer pairs ride the rail and follow the tracked people. Every replan,
//! `coverage-ilp`'s [`coverage_ilp::Planner::retarget_weighted`] covers as many tracked
//! positions as it can, then as much free floor, with the least rail travel; a pair delivers
//! no frames while it travels. What the cameras see depends on what the tracker believes.

use coverage_ilp::{Built, Demand, Instance, StereoCandidate};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::fusion::{Mode, Tracker};
use crate::score::{ModeScore, Scorer};
use crate::simulate::{Simulator, Streams};
use crate::system::System;
use crate::vision::{CameraPair, Dithering};

/// What covering a tracked person is worth when the moving pairs are retargeted (m of rail
/// travel): more than any move.
pub const TRACKED_WORTH: f64 = 1000.0;

/// What covering one free-floor planning point (0.5 m grid) is worth (m of rail travel).
pub const FLOOR_WORTH: f64 = 0.02;

/// A pair's move along the rail in a moving-camera run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Move {
    /// When it set off (s).
    pub time: f64,
    /// The physical pair.
    pub pair: usize,
    /// Where it stood.
    pub from: StereoCandidate,
    /// Where it goes.
    pub to: StereoCandidate,
    /// Rail distance of both cameras together (m).
    pub distance: f64,
    /// Travel time: the longer camera's distance at rail speed (s).
    pub seconds: f64,
}

/// A closed-loop run with moving cameras.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingRun {
    /// What the sensors reported.
    pub streams: Streams,
    /// The fused tracker's score.
    pub score: ModeScore,
    /// Every move of a pair.
    pub moves: Vec<Move>,
    /// Per frame, the candidate each pair stands at or travels to.
    pub poses: Vec<Vec<StereoCandidate>>,
}

impl System {
    /// The closed loop with moving cameras: `moving.pairs` pairs start at the plan that covers
    /// the most of the floor, and every `moving.replan_seconds` they are retargeted to the fused
    /// tracker's confirmed positions ([`coverage_ilp::Planner::retarget_weighted`]: the most tracked
    /// positions covered, then the most free floor, then the least rail movement). A moving
    /// pair delivers no frames until it arrives.
    ///
    /// # Errors
    /// Invalid settings; planner or tracker failures.
    pub fn run_moving(&self, dithering: Dithering) -> Result<MovingRun> {
        let s = &self.scenario;
        let mut rail = self.rail_start()?;
        let views = rail.held().iter().map(|&c| self.candidate_view(c)).collect::<Result<Vec<_>>>()?;
        let mut pairs: Vec<Option<CameraPair>> =
            views.iter().map(|v| CameraPair::new(v.clone(), dithering).map(Some)).collect::<Result<_>>()?;
        let mut tracker = Tracker::new(s, &views, Mode::Fused)?;
        let mut sim = Simulator::new(self, rail.pairs())?;
        let mut scorer = Scorer::new(s)?;
        let (mut frames, mut moves, mut poses) = (Vec::new(), Vec::new(), Vec::new());
        let replan_every = self.replan_every();
        for k in 0..s.frames() {
            let time = k as f64 / s.frame_rate;
            for (j, pair) in pairs.iter_mut().enumerate() {
                if pair.is_none() && rail.standing(j, time) {
                    let v = self.candidate_view(rail.held()[j])?;
                    tracker.set_view(j, Some(&v))?;
                    *pair = Some(CameraPair::new(v, dithering)?);
                }
            }
            let slots: Vec<Option<&CameraPair>> = pairs.iter().map(Option::as_ref).collect();
            let frame = sim.frame(k, &slots)?;
            let est = tracker.step(time, &self.gated(&frame, s.quality.gate), frame.rfid.as_deref())?;
            scorer.push(
                &frame,
                &est,
                s.tracker.ospa_cutoff,
                self.gate_drops(&frame, s.quality.gate),
                tracker.innovations(),
            )?;
            frames.push(frame);
            poses.push(rail.held().iter().map(|&c| self.built.candidates[c]).collect());
            if k % replan_every != replan_every - 1 {
                continue;
            }
            for (j, to) in self.retarget(&rail, &est)?.into_iter().enumerate() {
                if let Some(m) = self.send(&mut rail, j, to, time)? {
                    moves.push(m);
                    pairs[j] = None;
                    tracker.set_view(j, None)?;
                }
            }
        }
        let streams = Streams { frames, depth_errors: sim.depth_errors, dithering };
        Ok(MovingRun { score: scorer.finish(s)?, streams, moves, poses })
    }

    /// The tracked positions' instance joined with the free floor's, and what covering each is
    /// worth in rail travel: a tracked position [`TRACKED_WORTH`], a floor point
    /// [`FLOOR_WORTH`]; so the pairs cover the people first and, with what they can spare, the
    /// floor where new people appear, without wandering for a few floor points.
    pub(crate) fn with_floor(&self, tracked: Built) -> (Built, Vec<f64>) {
        let (m, floor) = (tracked.instance.targets, &self.built.instance);
        let covers = tracked
            .instance
            .covers
            .iter()
            .zip(&floor.covers)
            .map(|(a, b)| a.iter().copied().chain(b.iter().map(|t| t + m as u32)).collect())
            .collect();
        let demand =
            Demand::PerTarget((0..m).map(|_| 1).chain((0..floor.targets).map(|t| floor.demand.of(t))).collect());
        let weights = (0..m).map(|_| TRACKED_WORTH).chain((0..floor.targets).map(|_| FLOOR_WORTH)).collect();
        let instance = Instance { targets: m + floor.targets, covers, demand, ..tracked.instance };
        (Built { instance, ..tracked }, weights)
    }
}

//! The loop's pieces for running it live, apart (`imss-net`): the moving pairs' rail (where
//! each pair stands or travels to), the policy that retargets them to the fused tracks, and a
//! live simulator that takes the pairs where they are frame by frame. [`System::run_moving`]
//! is built from these; so is a distributed loop whose fusion node sends rail commands to
//! camera nodes.
//!
//! **Policy** ([`System::retarget`]): every `moving.replan_seconds`, the confirmed tracks'
//! floor positions (those that can be planned for) become targets, joined with the free floor;
//! `coverage-ilp`'s [`coverage_ilp::Planner::retarget_weighted`] covers the most tracked
//! positions (1000 m of rail travel each), then the most floor (0.02 m per point), traded
//! against the pairs' rail travel. With no track to plan for, the pairs stay.
//!
//! **Travel** ([`System::send`]): a pair sent from candidate `$a$` to `$b$` sets off at once
//! and arrives after the longer of its two cameras' rail distances at `moving.rail_speed`; it
//! delivers no frames until then.

use coverage_ilp::{SolveParams, StereoCandidate, Target};
use imss_core::nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fusion::Track;
use crate::moving::Move;
use crate::simulate::{SensorFrame, Simulator};
use crate::system::System;
use crate::vision::{CameraPair, View};

/// The moving pairs: per pair, the candidate ([`System::candidates`]) it stands at or travels
/// to, and when it gets there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailState {
    held: Vec<usize>,
    arrive: Vec<f64>,
}

impl RailState {
    /// The number of moving pairs.
    pub fn pairs(&self) -> usize {
        self.held.len()
    }

    /// Per pair, the candidate it stands at or travels to.
    pub fn held(&self) -> &[usize] {
        &self.held
    }

    /// Whether a rail (perhaps read back from a checkpoint) fits `system`: `pairs` pairs at
    /// candidates it has, with finite arrival times.
    pub fn fits(&self, system: &System, pairs: usize) -> bool {
        self.held.len() == pairs
            && self.arrive.len() == pairs
            && self.held.iter().all(|&c| c < system.candidates().len())
            && self.arrive.iter().all(|a| a.is_finite())
    }

    /// Whether pair `j` stands at its candidate at `time` (s); `false` for a pair it does not
    /// have.
    pub fn standing(&self, j: usize, time: f64) -> bool {
        self.arrive.get(j).is_some_and(|&a| time + 1e-9 >= a)
    }
}

/// The sensors simulated frame by frame with the pairs wherever they are (the simulator of
/// [`System::simulate`], one frame at a time). The draws do not depend on where the pairs are
/// or whether they deliver, except the detection jitter of the pairs that see someone.
pub struct Sensors<'a>(Simulator<'a>);

impl Sensors<'_> {
    /// Frame `k` as seen by the pairs in `slots` (`None`: a pair that delivers no frame).
    /// Frames must be taken in order from 0.
    ///
    /// # Errors
    /// Another number of slots than the simulator was made for; sensor failures.
    pub fn frame(&mut self, k: usize, slots: &[Option<&CameraPair>]) -> Result<SensorFrame> {
        if slots.len() != self.0.pairs() {
            return Err(Error::invalid("slots", format!("{} slots for {} pairs", slots.len(), self.0.pairs())));
        }
        self.0.frame(k, slots)
    }

    /// The depth errors of every detection so far (m).
    pub fn depth_errors(&self) -> &[f64] {
        &self.0.depth_errors
    }
}

impl System {
    /// Every candidate pair on the rail: the moving pairs' universe, indexed as in [`RailState`].
    pub fn candidates(&self) -> &[StereoCandidate] {
        &self.built.candidates
    }

    /// The index of the candidate with these mounts and the left camera's pan and tilt (rad).
    pub fn candidate_at(&self, mounts: [usize; 2], pan: f64, tilt: f64) -> Option<usize> {
        self.built.candidates.iter().position(|c| {
            c.mounts == (mounts[0], mounts[1])
                && (c.poses.0.pan - pan).abs() < 1e-9
                && (c.poses.0.tilt - tilt).abs() < 1e-9
        })
    }

    /// The view of candidate `c`.
    ///
    /// # Errors
    /// A candidate the rail does not have.
    pub fn candidate_view(&self, c: usize) -> Result<View> {
        let candidate = *self
            .built
            .candidates
            .get(c)
            .ok_or_else(|| Error::invalid("candidate", format!("{c} of {}", self.built.candidates.len())))?;
        self.view_of(candidate)
    }

    /// Frames between retargetings (`moving.replan_seconds` at the frame rate, at least 1).
    pub fn replan_every(&self) -> usize {
        (self.scenario.moving.replan_seconds * self.scenario.frame_rate).round().max(1.0) as usize
    }

    /// The simulated sensors with `pairs` pair slots, frame by frame.
    ///
    /// # Errors
    /// Invalid sensor settings.
    pub fn sensors(&self, pairs: usize) -> Result<Sensors<'_>> {
        Ok(Sensors(Simulator::new(self, pairs)?))
    }

    /// Where the `moving.pairs` moving pairs start: the candidates that cover the most of the
    /// floor; when fewer are useful than there are pairs, the rest wait at mounts of their own.
    ///
    /// # Errors
    /// Planner failures.
    pub fn rail_start(&self) -> Result<RailState> {
        let n = self.scenario.moving.pairs;
        let mut held = coverage_ilp::max_coverage(&self.built.instance, n, 20.0)?.selected;
        for (c, candidate) in self.built.candidates.iter().enumerate() {
            if held.len() >= n {
                break;
            }
            let m = candidate.mounts;
            let free = held.iter().all(|&h| {
                let o = self.built.candidates[h].mounts;
                ![o.0, o.1].contains(&m.0) && ![o.0, o.1].contains(&m.1)
            });
            if free {
                held.push(c);
            }
        }
        let arrive = vec![0.0; held.len()];
        Ok(RailState { held, arrive })
    }

    /// Where the pairs of `rail` should go, given the fused tracks `est` (see the module
    /// documentation); per pair, a candidate (its present one when it stays).
    ///
    /// # Errors
    /// Planner failures.
    pub fn retarget(&self, rail: &RailState, est: &[Track]) -> Result<Vec<usize>> {
        let s = &self.scenario;
        let targets: Vec<Target> = est
            .iter()
            .filter(|e| self.plannable(e.x, e.y))
            .enumerate()
            .map(|(i, e)| Target { point: Point3::new(e.x, e.y, s.cameras.feature_height), normal: None, position: i })
            .collect();
        if targets.is_empty() {
            return Ok(rail.held.clone());
        }
        let (built, weights) = self.with_floor(self.planner.build(targets, 1)?);
        let opts = SolveParams { backend: crate::system::PLAN_BACKEND, ..SolveParams::within(5.0) }.check()?;
        Ok(self.planner.retarget_weighted(&built, &rail.held, &weights, &opts)?.pairs)
    }

    /// Sends pair `j` of `rail` to candidate `to` at `time` (s): the move, or `None` when it is
    /// there already.
    ///
    /// # Errors
    /// A pair or candidate that does not exist; a non-finite time.
    pub fn send(&self, rail: &mut RailState, j: usize, to: usize, time: f64) -> Result<Option<Move>> {
        if j >= rail.held.len() || to >= self.built.candidates.len() || !time.is_finite() {
            return Err(Error::invalid("rail", format!("pair {j} to candidate {to} at {time} s")));
        }
        if rail.held[j] == to {
            return Ok(None);
        }
        let (from, to_c) = (self.built.candidates[rail.held[j]], self.built.candidates[to]);
        let (first, second) = self.planner.pair_travel(&self.built.mounts, &from, &to_c);
        let seconds = first.max(second) / self.scenario.moving.rail_speed;
        rail.held[j] = to;
        rail.arrive[j] = time + seconds;
        Ok(Some(Move { time, pair: j, from, to: to_c, distance: first + second, seconds }))
    }
}

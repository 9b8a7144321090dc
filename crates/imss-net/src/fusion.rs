//! The fusion node's logic, apart from any transport: it takes message bytes as they arrive and
//! the wall-clock time, and gives back the tracks of each frame once that frame is complete.
//!
//! **Reorder window.** Messages are buffered by frame. Frame `$k$` is processed, in order, once
//! every sensor expected at `$k$` (each camera pair; the RFID node on its scan frames) has
//! delivered it, or has since delivered a message `$W$` frames later (the message for `$k$` is
//! then lost), or is stale (nothing heard from it for `stale_after` seconds); and some sensor
//! has delivered frame `$k$` or later, so that a node that hears nobody does not run ahead. A
//! stale sensor rejoins with its next message. (A sensor never heard is stale only `join_grace`
//! seconds after the first message of any sensor, so that a node slower to start than the
//! others does not miss the start.) A pair that delivered nothing for a frame, or a frame whose
//! quality index is below the gate, does not update the filter (as in the in-process loop).
//!
//! **Rejections, counted and logged, never fatal:** malformed bytes, another version, invalid
//! values, another room, duplicates (a sensor's second message for a frame), late messages (for
//! a frame already processed), and messages more than `horizon` frames ahead of the next frame
//! to process (far-future timestamps, or a flood that would fill the buffer). Each is counted
//! ([`Counters`]), kept among the last [`RECENT`] ([`FusionCore::rejections`]), and logged as
//! a `tracing` warning (target `imss_net::fusion`): the first ten of each kind, then every
//! thousandth, so that a flood cannot flood the log.
//!
//! **Moving pairs** ([`FusionParams::moving`]): the pairs are the scenario's moving pairs,
//! starting where `imss_system::System::rail_start` puts them. A camera node reports where its
//! pair stood with each frame, or that it is travelling; the tracker's view of the pair
//! follows the report. After every `replan_every`-th frame the node retargets the pairs to its
//! confirmed tracks (`imss_system::System::retarget`, the in-process loop's policy) and emits
//! a [`Body::Rail`] command for every pair.
//!
//! **Checkpoint.** A [`Snapshot`] of the node's state (the tracker's components, label counter
//! and identities; the rail) and the inputs of every frame processed since
//! ([`FusionCore::checkpoint`]; on disk by the node, [`crate::Checkpoint`]). A fusion node
//! restarted from them ([`FusionCore::resume`]) restores the state, replays the frames through
//! the tracker (and the rail policy) and reaches the state of the node that stopped, so its
//! labels continue without duplicates. [`FusionCore::compact`] takes a new snapshot and
//! forgets the frames, bounding the replay.
//!
//! **Events.** Each frame's tracks go through an event recogniser
//! (`imss_system::events::Recogniser`, with the scenario's places and settings); the events it
//! reports in a frame are published after the frame's tracks as one [`Body::Events`] of
//! [`Alert`]s, numbered by frame and place in the frame. The recogniser's state is part of the
//! snapshot and the replay runs it too, so a node restarted mid-fall neither loses the alarm
//! nor raises it again (a frame fused but not yet checkpointed when the node died is fused and
//! published again, its alerts under the same identities). [`FusionCore::recent_alerts`] are
//! those of the last [`RESEND`] seconds, which the node sends again with its heartbeat.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use imss_core::{Checked, PositionMeasurement, Validate};
use imss_system::live::RailState;
use imss_system::{Mode, Recogniser, RecogniserState, System, Track, Tracker, TrackerState};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::msg::{Alert, AlertId, Body, Envelope, Keys, NodeId, RESEND, RailPose, Reject, VERSION, decode};

/// How many recent rejections [`FusionCore::rejections`] keeps.
pub const RECENT: usize = 64;

/// The fusion logic's parameters (checked by [`FusionParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FusionParams {
    /// Reorder window `$W$` (frames).
    pub window: u64,
    /// Seconds of silence after which a sensor is stale.
    pub stale_after: f64,
    /// Seconds after the first sensor is heard for the others to be heard, before a sensor
    /// never heard is stale.
    #[serde(default = "default_grace")]
    pub join_grace: f64,
    /// How far ahead of the next frame to process a message may be (frames; the default is
    /// a minute at 25 frames per second). This bounds the buffer.
    pub horizon: u64,
    /// Whether the room runs the scenario's moving pairs (and this node sends them rail
    /// commands) rather than its planned fixed pairs.
    #[serde(default)]
    pub moving: bool,
}

fn default_grace() -> f64 {
    5.0
}

/// Checked fusion parameters (from [`FusionParams::check`]); reads as [`FusionParams`].
pub type FusionConfig = Checked<FusionParams>;

impl Default for FusionParams {
    fn default() -> Self {
        Self { window: 10, stale_after: 1.0, join_grace: default_grace(), horizon: 1500, moving: false }
    }
}

impl FusionParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field: a zero window, a horizon not beyond the window, a
    /// stale time that is not positive and finite, a negative or infinite join grace.
    pub fn check(self) -> Result<FusionConfig> {
        Checked::new(self)
    }
}

impl Validate for FusionParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(Error::Config { field, reason });
        if self.window == 0 {
            return bad("window", "the reorder window must hold at least one frame".into());
        }
        if self.horizon <= self.window {
            return bad("horizon", format!("{} frames must exceed the window of {}", self.horizon, self.window));
        }
        if !(self.stale_after > 0.0 && self.stale_after.is_finite()) {
            return bad("stale_after", format!("{} s must be positive and finite", self.stale_after));
        }
        if !(self.join_grace >= 0.0 && self.join_grace.is_finite()) {
            return bad("join_grace", format!("{} s must be non-negative and finite", self.join_grace));
        }
        Ok(())
    }
}

/// What the fusion node has counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Messages received.
    pub received: u64,
    /// Messages accepted into the buffer.
    pub accepted: u64,
    /// Rejected: not JSON or not an envelope.
    pub malformed: u64,
    /// Rejected: another version.
    pub version: u64,
    /// Rejected: invalid values.
    pub invalid: u64,
    /// Rejected: another room, or a node that does not belong to it.
    pub foreign: u64,
    /// Rejected: a sensor's second message for a frame.
    pub duplicate: u64,
    /// Rejected: for a frame already processed.
    pub late: u64,
    /// Rejected: too far ahead.
    pub future: u64,
    /// Sensor messages never received for a processed frame.
    pub missing: u64,
    /// Times a sensor went stale.
    pub stale: u64,
    /// Frames processed.
    pub frames: u64,
}

/// A message the fusion node took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Taken {
    /// Its frame.
    pub frame: u64,
    /// When its sender published it (s since the Unix epoch).
    pub sent: f64,
    /// Whether it was a heartbeat.
    pub heartbeat: bool,
}

/// What a camera pair delivered for a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PairInput {
    /// A frame.
    Frame {
        /// Its detections.
        points: Vec<PositionMeasurement<2>>,
        /// Its quality index.
        quality: f64,
        /// Where the pair stood (moving pairs): the candidate's index.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// No frame: the pair was travelling.
    Travelling,
}

/// The inputs of one processed frame (the checkpoint's unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameInput {
    /// The frame.
    pub frame: u64,
    /// Per pair, what it delivered.
    pub vision: Vec<Option<PairInput>>,
    /// The RFID fixes, on scan frames when they arrived.
    pub rfid: Option<Vec<PositionMeasurement<2>>>,
}

/// The fusion node's state between frames (from [`FusionCore::snapshot`]): the tracker's
/// state, the moving pairs' rail as commanded and the views the tracker has of them, the
/// counters. With the frames processed after it, a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Snapshot {
    /// The room.
    pub room: String,
    /// A fingerprint of the scenario (64-bit FNV-1a of its JSON): a checkpoint is only
    /// resumed by a node of the same scenario.
    pub scenario: u64,
    /// The next frame to process.
    pub next: u64,
    tracker: TrackerState,
    rail: Option<(RailState, Vec<Option<usize>>)>,
    /// The event recogniser's state.
    events: RecogniserState,
    /// The alerts of the last [`RESEND`] seconds.
    alerts: Vec<Alert>,
    counters: Counters,
    seq: u64,
}

impl Snapshot {
    /// The tracker's state: its filter's labels and label counter tell which identities a
    /// node resumed from this snapshot may report.
    pub fn tracker(&self) -> &TrackerState {
        &self.tracker
    }
}

/// The scenario's fingerprint: 64-bit FNV-1a of its JSON.
fn fingerprint(system: &System) -> u64 {
    serde_json::to_vec(&system.scenario())
        .unwrap_or_default()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// A rejected message, as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// When (s of the node's clock).
    pub time: f64,
    /// The counter it went to (`malformed`, `version`, `invalid`, `foreign`, `duplicate`,
    /// `late`, `future`).
    pub kind: &'static str,
    /// The sender, when the message said.
    pub node: Option<NodeId>,
    /// Why.
    pub reason: Reject,
}

/// A rail command: a pair and the candidate it should go to.
type Command = (u32, usize);

#[derive(Debug, Clone, Default)]
struct Slot {
    vision: BTreeMap<u32, PairInput>,
    rfid: Option<Vec<PositionMeasurement<2>>>,
}

/// The fusion node's state.
pub struct FusionCore<'s> {
    system: &'s System,
    keys: Keys,
    config: FusionConfig,
    tracker: Tracker,
    recogniser: Recogniser,
    /// The alerts of the last [`RESEND`] seconds, oldest first.
    alerts: VecDeque<Alert>,
    pairs: u32,
    gate: Option<f64>,
    /// Moving pairs: the rail as commanded, and the candidate each pair's view is at.
    rail: Option<(RailState, Vec<Option<usize>>)>,
    next: u64,
    pending: BTreeMap<u64, Slot>,
    latest: BTreeMap<NodeId, u64>,
    heard: BTreeMap<NodeId, f64>,
    stale: BTreeSet<NodeId>,
    started: f64,
    /// When the first sensor was heard.
    first_heard: Option<f64>,
    /// The scenario's fingerprint, for snapshots.
    fingerprint: u64,
    log: Vec<FrameInput>,
    counters: Counters,
    recent: VecDeque<Rejection>,
    seq: u64,
}

/// A checkpoint that does not fit this node (no file or line: the contents are wrong).
fn checkpoint(reason: impl Into<String>) -> Error {
    Error::Checkpoint { path: None, line: None, reason: reason.into() }
}

impl<'s> FusionCore<'s> {
    /// A fusion node for `system`'s room, started at wall time `now` (s).
    ///
    /// # Errors
    /// An invalid room name; tracker or planner failures.
    pub fn new(system: &'s System, room: &str, config: FusionConfig, now: f64) -> Result<Self> {
        let scenario = &system.scenario();
        let (tracker, rail) = if config.moving {
            let rail = system.rail_start()?;
            let views =
                rail.held().iter().map(|&c| system.candidate_view(c)).collect::<imss_system::Result<Vec<_>>>()?;
            let at = rail.held().iter().map(|&c| Some(c)).collect();
            (Tracker::new(scenario, &views, Mode::Fused)?, Some((rail, at)))
        } else {
            (Tracker::new(scenario, system.views(), Mode::Fused)?, None)
        };
        Ok(Self {
            pairs: rail.as_ref().map_or(system.views().len(), |(r, _)| r.pairs()) as u32,
            tracker,
            recogniser: Recogniser::new(scenario)?,
            alerts: VecDeque::new(),
            rail,
            gate: scenario.quality.gate,
            keys: Keys::new(room)?,
            system,
            config,
            next: 0,
            pending: BTreeMap::new(),
            latest: BTreeMap::new(),
            heard: BTreeMap::new(),
            stale: BTreeSet::new(),
            started: now,
            first_heard: None,
            fingerprint: fingerprint(system),
            log: Vec::new(),
            counters: Counters::default(),
            recent: VecDeque::new(),
            seq: 0,
        })
    }

    /// A fusion node restarted from a checkpoint: the saved state, if any, then the frames
    /// processed after it, replayed through the tracker (their tracks and rail commands are
    /// not published again).
    ///
    /// # Errors
    /// As [`FusionCore::new`]; [`Error::Checkpoint`] for a snapshot of another room layout or
    /// a state no node could have been in, or frames that do not follow it one by one.
    pub fn resume(
        system: &'s System,
        room: &str,
        config: FusionConfig,
        now: f64,
        snapshot: Option<Snapshot>,
        log: Vec<FrameInput>,
    ) -> Result<Self> {
        let mut core = Self::new(system, room, config, now)?;
        if let Some(snap) = snapshot {
            core.restore(snap)?;
        }
        for input in log {
            if input.frame != core.next || input.vision.len() != core.pairs as usize {
                return Err(checkpoint(format!(
                    "frame {} does not follow frame {} with {} pairs",
                    input.frame,
                    core.next as i64 - 1,
                    core.pairs
                )));
            }
            core.step(input)?;
        }
        Ok(core)
    }

    fn restore(&mut self, snap: Snapshot) -> Result<()> {
        let bad = |what: &str| Err(checkpoint(what));
        if snap.room != self.keys.room || snap.scenario != self.fingerprint {
            return Err(checkpoint(format!(
                "a checkpoint of room `{}` and scenario {:016x}, not `{}` and {:016x}",
                snap.room, snap.scenario, self.keys.room, self.fingerprint
            )));
        }
        match (&mut self.rail, snap.rail) {
            (None, None) => {}
            (Some(rail), Some((saved, views))) => {
                let system = self.system;
                if !saved.fits(system, self.pairs as usize)
                    || views.len() != self.pairs as usize
                    || views.iter().flatten().any(|&c| c >= system.candidates().len())
                {
                    return bad("a rail of another room");
                }
                for (j, v) in views.iter().enumerate() {
                    let view = v.map(|c| system.candidate_view(c)).transpose()?;
                    self.tracker.set_view(j, view.as_ref())?;
                }
                *rail = (saved, views);
            }
            _ => return bad("a snapshot of a room with fixed pairs for moving ones, or the reverse"),
        }
        self.tracker.restore(snap.tracker)?;
        self.recogniser.restore(snap.events);
        self.alerts = snap.alerts.into();
        self.next = snap.next;
        self.counters = snap.counters;
        self.seq = snap.seq;
        self.log.clear();
        Ok(())
    }

    /// The node's state now: where a checkpoint can start from.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            room: self.keys.room.clone(),
            scenario: self.fingerprint,
            next: self.next,
            tracker: self.tracker.state(),
            rail: self.rail.clone(),
            events: self.recogniser.state(),
            alerts: self.alerts.iter().cloned().collect(),
            counters: self.counters,
            seq: self.seq,
        }
    }

    /// The node's state now, forgetting the processed frames' inputs (which it makes
    /// unnecessary for a restart): bounds both the memory and a restart's replay.
    pub fn compact(&mut self) -> Snapshot {
        self.log.clear();
        self.snapshot()
    }

    /// The counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The next frame to process.
    pub fn next_frame(&self) -> u64 {
        self.next
    }

    /// The inputs of the frames processed since the last [`FusionCore::compact`] (or the
    /// start).
    pub fn checkpoint(&self) -> &[FrameInput] {
        &self.log
    }

    /// The alerts of the frames of the last [`RESEND`] seconds up to the last one processed,
    /// oldest first (sent again with the node's heartbeat).
    pub fn recent_alerts(&self) -> impl Iterator<Item = &Alert> {
        self.alerts.iter()
    }

    /// The most recent rejections (at most [`RECENT`]), oldest first.
    pub fn rejections(&self) -> impl Iterator<Item = &Rejection> {
        self.recent.iter()
    }

    /// Whether every frame of the run has been processed.
    pub fn done(&self) -> bool {
        self.next >= self.system.scenario().frames() as u64
    }

    /// The sensors currently stale.
    pub fn stale(&self) -> Vec<NodeId> {
        self.stale.iter().copied().collect()
    }

    fn expected(&self, k: u64) -> Vec<NodeId> {
        let mut s: Vec<NodeId> = (0..self.pairs).map(NodeId::Camera).collect();
        if k.is_multiple_of(self.system.scenario().scan_every() as u64) {
            s.push(NodeId::Rfid);
        }
        s
    }

    /// Takes one message's bytes at wall time `now`; a rejection is counted, logged and
    /// returned. Returns what was taken: the frame and the sender's publishing time.
    ///
    /// # Errors
    /// The [`Reject`] of a message that is not taken.
    pub fn receive(&mut self, bytes: &[u8], now: f64) -> std::result::Result<Taken, Reject> {
        self.receive_from(None, bytes, now)
    }

    /// [`FusionCore::receive`] of a message that arrived on `key`: a message whose `node` is
    /// not the node that publishes on `key` is refused as foreign (with the room's access
    /// control binding each certificate to its key, a camera cannot speak for another).
    ///
    /// # Errors
    /// As [`FusionCore::receive`].
    pub fn receive_on(&mut self, key: &str, bytes: &[u8], now: f64) -> std::result::Result<Taken, Reject> {
        self.receive_from(Some(key), bytes, now)
    }

    fn receive_from(&mut self, key: Option<&str>, bytes: &[u8], now: f64) -> std::result::Result<Taken, Reject> {
        self.counters.received += 1;
        let (kind, node, reason) = match self.take(key, bytes, now) {
            Ok(taken) => {
                self.counters.accepted += 1;
                return Ok(taken);
            }
            Err(e) => e,
        };
        let c = &mut self.counters;
        let count = match kind {
            "malformed" => &mut c.malformed,
            "version" => &mut c.version,
            "foreign" => &mut c.foreign,
            "duplicate" => &mut c.duplicate,
            "late" => &mut c.late,
            "future" => &mut c.future,
            _ => &mut c.invalid,
        };
        *count += 1;
        let n = *count;
        if n <= 10 || n % 1000 == 0 {
            tracing::warn!(target: "imss_net::fusion", room = %self.keys.room, ?node, kind, count = n, "rejected: {reason}");
        }
        if self.recent.len() == RECENT {
            self.recent.pop_front();
        }
        self.recent.push_back(Rejection { time: now, kind, node, reason: reason.clone() });
        Err(reason)
    }

    /// [`FusionCore::receive`] without the bookkeeping of rejections: the counter a rejection
    /// goes to, and its sender when known.
    fn take(
        &mut self,
        key: Option<&str>,
        bytes: &[u8],
        now: f64,
    ) -> std::result::Result<Taken, (&'static str, Option<NodeId>, Reject)> {
        let m = decode(bytes, self.system.scenario().frame_rate).map_err(|e| {
            let kind = match e {
                Reject::Malformed { .. } => "malformed",
                Reject::Version(_) => "version",
                _ => "invalid",
            };
            (kind, None, e)
        })?;
        let node = Some(m.node);
        let reject = |kind, field, message: String| Err((kind, node, Reject::Invalid { field, message }));
        let belongs = match m.node {
            NodeId::Camera(n) => n < self.pairs,
            NodeId::Rfid => true,
            NodeId::Fusion => false,
        };
        if m.room != self.keys.room || !belongs {
            return reject("foreign", "node", format!("{:?} of room `{}`", m.node, m.room));
        }
        if let Some(k) = key.filter(|&k| k != self.keys.sensor(m.node)) {
            return reject("foreign", "node", format!("{:?} speaking on `{k}`", m.node));
        }
        if m.frame >= self.next + self.config.horizon {
            return reject("future", "frame", format!("{} is beyond the horizon", m.frame));
        }
        // Heard: the sensor is alive, whatever its message.
        self.first_heard.get_or_insert(now);
        self.heard.insert(m.node, now);
        self.stale.remove(&m.node);
        let latest = self.latest.entry(m.node).or_insert(m.frame);
        *latest = (*latest).max(m.frame);
        let taken = Taken { frame: m.frame, sent: m.sent, heartbeat: matches!(m.body, Body::Heartbeat) };
        if taken.heartbeat {
            return Ok(taken);
        }
        if m.frame < self.next {
            return reject("late", "frame", format!("{} was already processed", m.frame));
        }
        let (n, input) = match (m.body, m.node) {
            (Body::Detections { points, quality, at }, NodeId::Camera(n)) => {
                (n, PairInput::Frame { points, quality, at: self.candidate(at).map_err(|e| ("invalid", node, e))? })
            }
            (Body::Travelling { to }, NodeId::Camera(n)) if self.rail.is_some() => {
                self.candidate(Some(to)).map_err(|e| ("invalid", node, e))?;
                (n, PairInput::Travelling)
            }
            (Body::Fixes { points }, NodeId::Rfid) => {
                let slot = self.pending.entry(m.frame).or_default();
                if slot.rfid.is_some() {
                    return reject("duplicate", "seq", format!("a second scan {}", m.frame));
                }
                slot.rfid = Some(points);
                return Ok(taken);
            }
            _ => return reject("foreign", "body", "not a message this node takes".into()),
        };
        let slot = self.pending.entry(m.frame).or_default();
        if slot.vision.contains_key(&n) {
            return reject("duplicate", "seq", format!("a second frame {}", m.frame));
        }
        slot.vision.insert(n, input);
        Ok(taken)
    }

    /// The candidate a moving pair reports it stands at; `None` for a fixed pair.
    fn candidate(&self, at: Option<RailPose>) -> std::result::Result<Option<usize>, Reject> {
        match (at, self.rail.is_some()) {
            (None, false) => Ok(None),
            (Some(p), true) => p.candidate(self.system).map(Some).ok_or_else(|| Reject::Invalid {
                field: "body.at",
                message: format!("{p:?} is not a candidate of this rail"),
            }),
            (None, true) => {
                Err(Reject::Invalid { field: "body.at", message: "a moving pair must say where it stood".into() })
            }
            (Some(_), false) => {
                Err(Reject::Invalid { field: "body.at", message: "this room's pairs are fixed".into() })
            }
        }
    }

    fn is_stale(&mut self, node: NodeId, now: f64) -> bool {
        let silent = match self.heard.get(&node) {
            Some(&t) => now - t - self.config.stale_after,
            None => {
                now - self.first_heard.unwrap_or(self.started) - self.config.stale_after.max(self.config.join_grace)
            }
        };
        let stale = silent > 0.0;
        if stale && self.stale.insert(node) {
            self.counters.stale += 1;
        }
        stale
    }

    fn complete(&mut self, k: u64, now: f64) -> bool {
        // Never run ahead of the freshest data: when every sensor is silent, nothing advances.
        if self.latest.values().all(|&l| l < k) {
            return false;
        }
        let slot = self.pending.get(&k).cloned().unwrap_or_default();
        self.expected(k).into_iter().all(|s| {
            let have = match s {
                NodeId::Camera(n) => slot.vision.contains_key(&n),
                _ => slot.rfid.is_some(),
            };
            have || self.latest.get(&s).is_some_and(|&l| l >= k + self.config.window) || self.is_stale(s, now)
        })
    }

    /// Fuses one frame; returns its tracks, the events recognised in them and, after a replan
    /// frame of moving pairs, where each pair should go.
    fn step(&mut self, input: FrameInput) -> Result<(Vec<Track>, Vec<Alert>, Vec<Command>)> {
        let system = self.system;
        if let Some((_, views)) = &mut self.rail {
            // The tracker's view of a moving pair follows what the pair reports.
            for (j, v) in input.vision.iter().enumerate() {
                let now = match v {
                    Some(PairInput::Frame { at, .. }) => *at,
                    Some(PairInput::Travelling) => None,
                    None => continue,
                };
                if now != views[j] {
                    let view = now.map(|c| system.candidate_view(c)).transpose()?;
                    self.tracker.set_view(j, view.as_ref())?;
                    views[j] = now;
                }
            }
        }
        let vision: Vec<Option<&[PositionMeasurement<2>]>> = input
            .vision
            .iter()
            .map(|v| match v {
                Some(PairInput::Frame { points, quality, .. }) if self.gate.is_none_or(|g| *quality >= g) => {
                    Some(points.as_slice())
                }
                _ => None,
            })
            .collect();
        let time = input.frame as f64 / system.scenario().frame_rate;
        let est = self.tracker.step(time, &vision, input.rfid.as_deref())?;
        let alerts: Vec<Alert> = (0u32..)
            .zip(self.recogniser.step_tracks(time, &est))
            .map(|(n, event)| Alert { id: AlertId { frame: input.frame, n }, event })
            .collect();
        while self.alerts.front().is_some_and(|a| time - a.id.frame as f64 / system.scenario().frame_rate > RESEND) {
            self.alerts.pop_front();
        }
        self.alerts.extend(alerts.iter().cloned());
        let every = system.replan_every() as u64;
        let mut commands = Vec::new();
        if let Some((rail, _)) = &mut self.rail {
            if input.frame % every == every - 1 {
                for (j, to) in system.retarget(rail, &est)?.into_iter().enumerate() {
                    system.send(rail, j, to, time)?;
                    commands.push((j as u32, to));
                }
            }
        }
        self.next = input.frame + 1;
        self.counters.frames += 1;
        self.log.push(input);
        Ok((est, alerts, commands))
    }

    /// Processes every frame that is complete at wall time `now` (or, with `flush`, every
    /// frame of the run, as at its end) and returns, in frame order, each frame's track
    /// message, its events' message when it has any, and, after a replan frame of moving
    /// pairs, a rail command for every pair.
    ///
    /// # Errors
    /// Tracker or planner failures.
    pub fn poll(&mut self, now: f64, flush: bool) -> Result<Vec<Envelope>> {
        let mut out = Vec::new();
        while !self.done() && (flush || self.complete(self.next, now)) {
            let k = self.next;
            let slot = self.pending.remove(&k).unwrap_or_default();
            let expected = self.expected(k);
            let vision: Vec<Option<PairInput>> = (0..self.pairs).map(|n| slot.vision.get(&n).cloned()).collect();
            let rfid = if expected.contains(&NodeId::Rfid) { slot.rfid } else { None };
            self.counters.missing += vision.iter().filter(|v| v.is_none()).count() as u64
                + u64::from(expected.contains(&NodeId::Rfid) && rfid.is_none());
            let (tracks, alerts, commands) = self.step(FrameInput { frame: k, vision, rfid })?;
            out.push(self.envelope(k, Body::Tracks { tracks }));
            if !alerts.is_empty() {
                out.push(self.envelope(k, Body::Events { events: alerts }));
            }
            for (pair, c) in commands {
                if let Some(to) = RailPose::of(self.system, c) {
                    out.push(self.envelope(k, Body::Rail { pair, to }));
                }
            }
        }
        Ok(out)
    }

    fn envelope(&mut self, frame: u64, body: Body) -> Envelope {
        self.seq += 1;
        Envelope {
            v: VERSION,
            room: self.keys.room.clone(),
            node: NodeId::Fusion,
            seq: self.seq - 1,
            frame,
            time: frame as f64 / self.system.scenario().frame_rate,
            sent: 0.0,
            body,
        }
    }
}

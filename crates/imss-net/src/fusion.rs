//! The fusion node's logic, apart from any transport: it takes message bytes as they arrive and
//! the wall-clock time, and gives back the tracks of each frame once that frame is complete.
//!
//! **Reorder window.** Messages are buffered by frame. Frame `$k$` is processed, in order, once
//! every sensor expected at `$k$` (each camera pair; the RFID node on its scan frames) has
//! delivered it, or has since delivered a message `$W$` frames later (the message for `$k$` is
//! then lost), or is stale (nothing heard from it for `stale_after` seconds); and some sensor
//! has delivered frame `$k$` or later, so that a node that hears nobody does not run ahead. A
//! stale sensor rejoins with its next message. A pair that delivered nothing for a frame, or a frame whose
//! quality index is below the gate, does not update the filter (as in the in-process loop).
//!
//! **Rejections, counted, never fatal:** malformed bytes, another version, invalid values,
//! another room, duplicates (a sensor's second message for a frame), late messages (for a frame
//! already processed), and messages more than `horizon` frames ahead of the next frame to
//! process (far-future timestamps, or a flood that would fill the buffer).
//!
//! **Checkpoint.** Every processed frame's inputs are kept ([`FusionCore::checkpoint`]); a
//! fusion node restarted from them ([`FusionCore::resume`]) replays them through a fresh
//! tracker and reaches the same state, so its labels continue without duplicates.

use std::collections::{BTreeMap, BTreeSet};

use imss_system::nalgebra::{Matrix2, Vector2};
use imss_system::{Measurement, Mode, Scenario, System, Tracker};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::msg::{Body, Envelope, FloorPoint, Keys, NodeId, Reject, TrackPoint, VERSION, decode};

/// The fusion node's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FusionConfig {
    /// Reorder window `$W$` (frames).
    pub window: u64,
    /// Seconds of silence after which a sensor is stale.
    pub stale_after: f64,
    /// How far ahead of the next frame to process a message may be (frames; the default is
    /// a minute at 25 frames per second). This bounds the buffer.
    pub horizon: u64,
}

impl Default for FusionConfig {
    fn default() -> Self {
        Self { window: 10, stale_after: 1.0, horizon: 1500 }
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

/// What a camera pair delivered for a frame: its detections and quality index.
type PairFrame = (Vec<FloorPoint>, f64);

/// The inputs of one processed frame (the checkpoint's unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameInput {
    /// The frame.
    pub frame: u64,
    /// Per pair, what it delivered.
    pub vision: Vec<Option<PairFrame>>,
    /// The RFID fixes, on scan frames when they arrived.
    pub rfid: Option<Vec<FloorPoint>>,
}

#[derive(Debug, Clone, Default)]
struct Slot {
    vision: BTreeMap<u32, PairFrame>,
    rfid: Option<Vec<FloorPoint>>,
}

/// The fusion node's state.
pub struct FusionCore {
    scenario: Scenario,
    keys: Keys,
    config: FusionConfig,
    tracker: Tracker,
    pairs: u32,
    gate: Option<f64>,
    next: u64,
    pending: BTreeMap<u64, Slot>,
    latest: BTreeMap<NodeId, u64>,
    heard: BTreeMap<NodeId, f64>,
    stale: BTreeSet<NodeId>,
    started: f64,
    log: Vec<FrameInput>,
    counters: Counters,
    seq: u64,
}

fn measurement(p: &FloorPoint) -> Measurement {
    let [xx, xy, yy] = p.r;
    Measurement { z: Vector2::new(p.z[0], p.z[1]), r: Matrix2::new(xx, xy, xy, yy), tag: p.tag }
}

/// A measurement on the wire.
pub fn floor_point(m: &Measurement) -> FloorPoint {
    FloorPoint { z: [m.z.x, m.z.y], r: [m.r[(0, 0)], 0.5 * (m.r[(0, 1)] + m.r[(1, 0)]), m.r[(1, 1)]], tag: m.tag }
}

impl FusionCore {
    /// A fusion node for `system`'s room, started at wall time `now` (s).
    ///
    /// # Errors
    /// An invalid room name or settings; tracker failures.
    pub fn new(system: &System, room: &str, config: FusionConfig, now: f64) -> Result<Self> {
        if config.window == 0 || config.horizon <= config.window || !(config.stale_after > 0.0) {
            return Err(Error::Config(format!("{config:?}: need 0 < window < horizon and stale_after > 0")));
        }
        let scenario = system.scenario.clone();
        Ok(Self {
            tracker: Tracker::new(&scenario, system.views(), Mode::Fused)?,
            pairs: system.views().len() as u32,
            gate: scenario.quality.gate,
            keys: Keys::new(room)?,
            scenario,
            config,
            next: 0,
            pending: BTreeMap::new(),
            latest: BTreeMap::new(),
            heard: BTreeMap::new(),
            stale: BTreeSet::new(),
            started: now,
            log: Vec::new(),
            counters: Counters::default(),
            seq: 0,
        })
    }

    /// A fusion node restarted from a checkpoint: the frames are replayed through a fresh
    /// tracker (their tracks are not published again).
    ///
    /// # Errors
    /// As [`FusionCore::new`]; a checkpoint whose frames are not consecutive from 0.
    pub fn resume(system: &System, room: &str, config: FusionConfig, now: f64, log: Vec<FrameInput>) -> Result<Self> {
        let mut core = Self::new(system, room, config, now)?;
        for (k, input) in log.into_iter().enumerate() {
            if input.frame != k as u64 || input.vision.len() != core.pairs as usize {
                return Err(Error::Config(format!("checkpoint frame {k} is out of order or shape")));
            }
            core.step(input)?;
        }
        Ok(core)
    }

    /// The counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The next frame to process.
    pub fn next_frame(&self) -> u64 {
        self.next
    }

    /// The processed frames' inputs.
    pub fn checkpoint(&self) -> &[FrameInput] {
        &self.log
    }

    /// Whether every frame of the run has been processed.
    pub fn done(&self) -> bool {
        self.next >= self.scenario.frames() as u64
    }

    /// The sensors currently stale.
    pub fn stale(&self) -> Vec<NodeId> {
        self.stale.iter().copied().collect()
    }

    fn expected(&self, k: u64) -> Vec<NodeId> {
        let mut s: Vec<NodeId> = (0..self.pairs).map(NodeId::Camera).collect();
        if k % self.scenario.scan_every() as u64 == 0 {
            s.push(NodeId::Rfid);
        }
        s
    }

    /// Takes one message's bytes at wall time `now`; a rejection is counted and returned.
    /// Returns what was taken: the frame and the sender's publishing time.
    ///
    /// # Errors
    /// The [`Reject`] of a message that is not taken.
    pub fn receive(&mut self, bytes: &[u8], now: f64) -> std::result::Result<Taken, Reject> {
        self.counters.received += 1;
        let m = match decode(bytes, self.scenario.frame_rate) {
            Ok(m) => m,
            Err(e) => {
                match e {
                    Reject::Malformed { .. } => self.counters.malformed += 1,
                    Reject::Version(_) => self.counters.version += 1,
                    _ => self.counters.invalid += 1,
                }
                return Err(e);
            }
        };
        let belongs = match m.node {
            NodeId::Camera(n) => n < self.pairs,
            NodeId::Rfid => true,
            NodeId::Fusion => false,
        };
        if m.room != self.keys.room || !belongs {
            self.counters.foreign += 1;
            return Err(Reject::Invalid { field: "node", message: format!("{:?} of room `{}`", m.node, m.room) });
        }
        if m.frame >= self.next + self.config.horizon {
            self.counters.future += 1;
            return Err(Reject::Invalid { field: "frame", message: format!("{} is beyond the horizon", m.frame) });
        }
        // Heard: the sensor is alive, whatever its message.
        self.heard.insert(m.node, now);
        self.stale.remove(&m.node);
        let latest = self.latest.entry(m.node).or_insert(m.frame);
        *latest = (*latest).max(m.frame);
        let late = m.frame < self.next;
        let taken = Taken { frame: m.frame, sent: m.sent, heartbeat: matches!(m.body, Body::Heartbeat) };
        match (m.body, m.node) {
            (Body::Heartbeat, _) => {}
            (_, _) if late => {
                self.counters.late += 1;
                return Err(Reject::Invalid { field: "frame", message: format!("{} was already processed", m.frame) });
            }
            (Body::Detections { points, quality }, NodeId::Camera(n)) => {
                let slot = self.pending.entry(m.frame).or_default();
                if slot.vision.contains_key(&n) {
                    self.counters.duplicate += 1;
                    return Err(Reject::Invalid { field: "seq", message: format!("a second frame {}", m.frame) });
                }
                slot.vision.insert(n, (points, quality));
            }
            (Body::Fixes { points }, NodeId::Rfid) => {
                let slot = self.pending.entry(m.frame).or_default();
                if slot.rfid.is_some() {
                    self.counters.duplicate += 1;
                    return Err(Reject::Invalid { field: "seq", message: format!("a second scan {}", m.frame) });
                }
                slot.rfid = Some(points);
            }
            _ => {
                self.counters.foreign += 1;
                return Err(Reject::Invalid { field: "body", message: "not a message this node takes".into() });
            }
        }
        self.counters.accepted += 1;
        Ok(taken)
    }

    fn is_stale(&mut self, node: NodeId, now: f64) -> bool {
        let since = self.heard.get(&node).copied().unwrap_or(self.started);
        let stale = now - since > self.config.stale_after;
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

    fn step(&mut self, input: FrameInput) -> Result<Vec<TrackPoint>> {
        let owned: Vec<Option<Vec<Measurement>>> = input
            .vision
            .iter()
            .map(|v| {
                v.as_ref()
                    .filter(|(_, q)| self.gate.is_none_or(|g| *q >= g))
                    .map(|(ps, _)| ps.iter().map(measurement).collect())
            })
            .collect();
        let vision: Vec<Option<&[Measurement]>> = owned.iter().map(|v| v.as_deref()).collect();
        let rfid: Option<Vec<Measurement>> = input.rfid.as_ref().map(|ps| ps.iter().map(measurement).collect());
        let time = input.frame as f64 / self.scenario.frame_rate;
        let tracks = self.tracker.step(time, &vision, rfid.as_deref())?;
        self.next = input.frame + 1;
        self.counters.frames += 1;
        self.log.push(input);
        Ok(tracks.iter().map(|t| TrackPoint { id: t.id, x: t.x, y: t.y }).collect())
    }

    /// Processes every frame that is complete at wall time `now` (or, with `flush`, every
    /// frame of the run, as at its end) and returns their track messages, in frame order.
    ///
    /// # Errors
    /// Tracker failures.
    pub fn poll(&mut self, now: f64, flush: bool) -> Result<Vec<Envelope>> {
        let mut out = Vec::new();
        while !self.done() && (flush || self.complete(self.next, now)) {
            let k = self.next;
            let slot = self.pending.remove(&k).unwrap_or_default();
            let expected = self.expected(k);
            let vision: Vec<Option<PairFrame>> = (0..self.pairs).map(|n| slot.vision.get(&n).cloned()).collect();
            let rfid = if expected.contains(&NodeId::Rfid) { slot.rfid } else { None };
            self.counters.missing += vision.iter().filter(|v| v.is_none()).count() as u64
                + u64::from(expected.contains(&NodeId::Rfid) && rfid.is_none());
            let tracks = self.step(FrameInput { frame: k, vision, rfid })?;
            out.push(Envelope {
                v: VERSION,
                room: self.keys.room.clone(),
                node: NodeId::Fusion,
                seq: self.seq,
                frame: k,
                time: k as f64 / self.scenario.frame_rate,
                sent: 0.0,
                body: Body::Tracks { tracks },
            });
            self.seq += 1;
        }
        Ok(out)
    }
}

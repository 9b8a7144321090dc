//! The nodes: a camera pair and the RFID readers replay the scenario's simulated sensors
//! (the same streams as the in-process loop, from the same seed) and publish them frame by
//! frame; the fusion node subscribes to every sensor of its room, fuses, and publishes tracks.
//!
//! A sensor node can be paced (`pace` simulated seconds per wall second; 0 for as fast as
//! possible), can stop and resume at given frames (a node killed and restarted), and can inject
//! the faults of a real network ([`Faults`]): lost, duplicated and reordered messages, drawn
//! from a seeded generator.

use std::time::{Duration, Instant};

use imss_system::{Streams, System};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::bus::Bus;
use crate::error::{Error, Result};
use crate::fusion::{Counters, FusionConfig, FusionCore, floor_point};
use crate::msg::{Body, Envelope, Keys, NodeId, TrackPoint, VERSION, encode, wall_clock};

/// Faults a sensor node injects into what it sends.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Faults {
    /// Probability that a message is lost.
    pub drop: f64,
    /// Probability that a message is held back and sent after the next one.
    pub reorder: f64,
    /// Probability that a message is sent twice.
    pub duplicate: f64,
    /// Seed of the fault draws.
    pub seed: u64,
}

impl Faults {
    fn validate(&self) -> Result<()> {
        for (name, p) in [("drop", self.drop), ("reorder", self.reorder), ("duplicate", self.duplicate)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::Config(format!("faults.{name} = {p} is not a probability")));
            }
        }
        Ok(())
    }
}

/// How a sensor node runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorOptions {
    /// Simulated seconds per wall second (0: as fast as possible).
    pub pace: f64,
    /// The first frame sent.
    pub from: u64,
    /// One past the last frame sent (`None`: to the end of the run).
    pub to: Option<u64>,
    /// Injected faults.
    pub faults: Faults,
    /// Frames past the last one that the closing heartbeat announces (the fusion node's
    /// reorder window), so that the fusion node need not wait for a stale timeout.
    pub closing: u64,
}

impl Default for SensorOptions {
    fn default() -> Self {
        Self { pace: 0.0, from: 0, to: None, faults: Faults::default(), closing: 10 }
    }
}

/// What a sensor node sent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorReport {
    /// Messages published (duplicates included).
    pub sent: u64,
    /// Bytes published.
    pub bytes: u64,
    /// Messages the fault injector dropped.
    pub dropped: u64,
}

/// Waits until the fusion node of `keys`' room is heard (its heartbeat on
/// `imss/<room>/fusion/0`, which the bus must subscribe to): then the routes both ways exist
/// and nothing published is lost for want of a subscriber. Returns the frame the fusion node
/// is at, where a node that (re)joins a running room starts.
///
/// # Errors
/// [`Error::Transport`] when nothing is heard within `timeout`.
pub fn await_fusion<B: Bus>(bus: &B, keys: &Keys, timeout: Duration) -> Result<u64> {
    let start = Instant::now();
    let key = keys.sensor(NodeId::Fusion);
    while start.elapsed() < timeout {
        if let Some((k, bytes)) = bus.recv(Duration::from_millis(20))? {
            if k == key {
                let frame = serde_json::from_slice::<Envelope>(&bytes).map_or(0, |e| e.frame);
                return Ok(frame);
            }
        }
    }
    Err(Error::Transport(format!("no fusion node heard on `{key}` within {timeout:?}")))
}

/// Sends with faults: a message held back for reordering goes out after the next one.
struct Sender<'a, B: Bus> {
    bus: &'a B,
    key: String,
    rng: StdRng,
    faults: Faults,
    held: Option<Vec<u8>>,
    report: SensorReport,
}

impl<B: Bus> Sender<'_, B> {
    fn send(&mut self, bytes: Vec<u8>) -> Result<()> {
        let f = self.faults;
        let (lost, hold, twice) =
            (self.rng.random_bool(f.drop), self.rng.random_bool(f.reorder), self.rng.random_bool(f.duplicate));
        if lost {
            self.report.dropped += 1;
        } else if hold && self.held.is_none() {
            self.held = Some(bytes);
            return Ok(());
        } else {
            self.put(bytes.clone())?;
            if twice {
                self.put(bytes)?;
            }
        }
        if let Some(h) = self.held.take() {
            self.put(h)?;
        }
        Ok(())
    }

    fn put(&mut self, bytes: Vec<u8>) -> Result<()> {
        self.report.sent += 1;
        self.report.bytes += bytes.len() as u64;
        self.bus.publish(&self.key, bytes)
    }

    fn flush(&mut self) -> Result<()> {
        if let Some(h) = self.held.take() {
            self.put(h)?;
        }
        Ok(())
    }
}

/// Runs a sensor node: camera pair `NodeId::Camera(n)` or `NodeId::Rfid`, publishing its part
/// of `streams` on `bus`.
///
/// # Errors
/// A pair the plan does not have, invalid options, transport failures.
pub fn run_sensor<B: Bus>(
    bus: &B,
    keys: &Keys,
    node: NodeId,
    streams: &Streams,
    opts: &SensorOptions,
) -> Result<SensorReport> {
    opts.faults.validate()?;
    if !(opts.pace >= 0.0 && opts.pace.is_finite()) {
        return Err(Error::Config(format!("pace {} must be finite and non-negative", opts.pace)));
    }
    let pairs = streams.frames.first().map_or(0, |f| f.vision.len()) as u32;
    match node {
        NodeId::Camera(n) if n >= pairs => return Err(Error::Config(format!("no pair {n} (the plan has {pairs})"))),
        NodeId::Fusion => return Err(Error::Config("the fusion node is not a sensor".into())),
        _ => {}
    }
    let salt = match node {
        NodeId::Camera(n) => u64::from(n) + 1,
        _ => 0x5f,
    };
    let mut tx = Sender {
        bus,
        key: keys.sensor(node),
        rng: StdRng::seed_from_u64(opts.faults.seed ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15)),
        faults: opts.faults,
        held: None,
        report: SensorReport::default(),
    };
    let to = opts.to.unwrap_or(streams.frames.len() as u64).min(streams.frames.len() as u64);
    let start = Instant::now();
    let first_time = streams.frames.get(opts.from as usize).map_or(0.0, |f| f.time);
    let mut seq = 0;
    let mut envelope = |frame: u64, time: f64, body: Body| {
        let e = Envelope { v: VERSION, room: keys.room.clone(), node, seq, frame, time, sent: wall_clock(), body };
        seq += 1;
        encode(&e)
    };
    for k in opts.from..to {
        let f = &streams.frames[k as usize];
        if opts.pace > 0.0 {
            let due = Duration::from_secs_f64((f.time - first_time) / opts.pace);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        let body = match node {
            NodeId::Camera(n) => f.vision[n as usize].as_ref().map(|ms| Body::Detections {
                points: ms.iter().map(floor_point).collect(),
                quality: f.quality[n as usize],
            }),
            _ => f.rfid.as_ref().map(|ms| Body::Fixes { points: ms.iter().map(floor_point).collect() }),
        };
        if let Some(body) = body {
            let bytes = envelope(k, f.time, body);
            tx.send(bytes)?;
        }
    }
    tx.flush()?;
    // The closing heartbeat: nothing more will come for the frames before it.
    if to == streams.frames.len() as u64 {
        let fps = streams.frames.get(1).map_or(1.0, |f| 1.0 / f.time.max(1e-12));
        let last = to - 1 + opts.closing;
        let bytes = envelope(last, last as f64 / fps, Body::Heartbeat);
        tx.put(bytes)?;
    }
    Ok(tx.report)
}

/// What the fusion node produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FusionReport {
    /// Per frame, the tracks published.
    pub tracks: Vec<Vec<TrackPoint>>,
    /// The counters.
    pub counters: Counters,
    /// Wall seconds from start to the last frame.
    pub seconds: f64,
    /// Per frame, wall seconds from the publishing of the last sensor message the frame
    /// received to the publishing of its tracks (the sensors' and the fusion node's clocks are
    /// the machine's).
    pub latency: Vec<f64>,
}

/// Runs a fusion node on `bus` until every frame is processed or `timeout` passes with nothing
/// received (then the rest is flushed); publishes each frame's tracks, and a heartbeat every
/// 100 ms on `imss/<room>/fusion/0` (what [`await_fusion`] waits for).
///
/// # Errors
/// Invalid settings; transport or tracker failures (never a rejected message).
pub fn run_fusion<B: Bus>(
    bus: &B,
    system: &System,
    keys: &Keys,
    config: FusionConfig,
    timeout: Duration,
    resume: Option<Vec<crate::fusion::FrameInput>>,
) -> Result<(FusionReport, FusionCore)> {
    let start = Instant::now();
    let now = || start.elapsed().as_secs_f64();
    let mut core = match resume {
        Some(log) => FusionCore::resume(system, &keys.room, config, now(), log)?,
        None => FusionCore::new(system, &keys.room, config, now())?,
    };
    let mut tracks = Vec::new();
    let mut latency = Vec::new();
    let mut last_sent: std::collections::BTreeMap<u64, f64> = std::collections::BTreeMap::new();
    let mut idle = Instant::now();
    let fps = system.scenario.frame_rate;
    let mut beat: Option<Instant> = None;
    let mut beats = 0;
    while !core.done() {
        if beat.is_none_or(|b| b.elapsed() > Duration::from_millis(100)) {
            let frame = core.next_frame();
            let e = Envelope {
                v: VERSION,
                room: keys.room.clone(),
                node: NodeId::Fusion,
                seq: beats,
                frame,
                time: frame as f64 / fps,
                sent: wall_clock(),
                body: Body::Heartbeat,
            };
            bus.publish(&keys.sensor(NodeId::Fusion), encode(&e))?;
            beats += 1;
            beat = Some(Instant::now());
        }
        let flush = idle.elapsed() > timeout;
        if let Some((_, bytes)) = bus.recv(Duration::from_millis(2))? {
            idle = Instant::now();
            // A rejected message is counted by the core; the node keeps serving.
            if let Ok(m) = core.receive(&bytes, now()) {
                if !m.heartbeat {
                    let t = last_sent.entry(m.frame).or_insert(m.sent);
                    *t = t.max(m.sent);
                }
            }
        }
        for mut e in core.poll(now(), flush)? {
            e.sent = wall_clock();
            if let Some(s) = last_sent.remove(&e.frame) {
                latency.push(e.sent - s);
            }
            if let Body::Tracks { tracks: ts } = &e.body {
                tracks.push(ts.clone());
            }
            bus.publish(&keys.tracks(), encode(&e))?;
        }
    }
    Ok((FusionReport { tracks, counters: core.counters(), seconds: now(), latency }, core))
}

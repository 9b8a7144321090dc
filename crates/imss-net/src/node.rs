//! The nodes: a camera pair and the RFID readers replay the scenario's simulated sensors
//! (the same streams as the in-process loop, from the same seed) and publish them frame by
//! frame; the fusion node subscribes to every sensor of its room, fuses, and publishes tracks.
//!
//! A sensor node can be paced (`pace` simulated seconds per wall second; 0 for as fast as
//! possible), can stop and resume at given frames (a node killed and restarted), and can inject
//! the faults of a real network ([`Faults`]): lost, duplicated and reordered messages, drawn
//! from a seeded generator.
//!
//! **Moving pairs** ([`run_moving_sensor`]): a camera node of a moving pair simulates the room
//! frame by frame with the pairs where the fusion node's rail commands have sent them (every
//! sensor node simulates the whole room from the scenario's seed, so that its draws are those of
//! the in-process loop), reports where its pair stood, or that it travels, and waits at each
//! replan for the commands (up to `rail_wait`; then it goes on where it is).
//!
//! **The fusion node** ([`run_fusion`]) appends every processed frame to its checkpoint file
//! ([`Checkpoint`]) when given one and resumes from it when it exists: a fusion process killed
//! and restarted continues the same tracks under the same labels.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use imss_system::{CameraPair, SensorFrame, Streams, System, Track};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde::{Deserialize, Serialize};

use crate::bus::{Bus, Delivery};
use crate::checkpoint::{Checkpoint, Durability};
use crate::error::{Error, Result};
use crate::fusion::{Counters, FusionConfig, FusionCore};
use crate::msg::{Alert, Body, Envelope, Keys, NodeId, RailPose, VERSION, decode, encode, wall_clock};
use imss_core::{Checked, Validate};
use imss_system::Dithering;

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

impl Validate for Faults {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        for (name, p) in
            [("faults.drop", self.drop), ("faults.reorder", self.reorder), ("faults.duplicate", self.duplicate)]
        {
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::Config { field: name, reason: format!("{p} is not a probability") });
            }
        }
        Ok(())
    }
}

/// How a sensor node runs (checked by [`SensorParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorParams {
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
    /// A moving camera pair: how long to wait at each replan for the fusion node's rail
    /// commands (wall s; 0: never wait, take them as they come).
    pub rail_wait: f64,
    /// At the end of the run, how long to wait for the fusion node to report (in its
    /// heartbeat) that it has fused the last frame, before the node ends and its session
    /// closes (wall s; 0: end at once). A QUIC link drops what it has not yet delivered
    /// when its session closes, which would lose the last frame. The bus must subscribe to
    /// the fusion node's heartbeat ([`Keys::sensor`] of [`NodeId::Fusion`]) for the wait to
    /// end early.
    #[serde(default = "default_linger")]
    pub linger: f64,
    /// With a pace: the wall-clock time (s since the Unix epoch) at which the run's time 0 is
    /// due, shared by a room's sensors as real cameras share a trigger, so that sensors
    /// started at different moments send each frame together (`None`: the run's clock starts
    /// when the node starts; a node started after its first frame is due sends the frames
    /// due at once).
    #[serde(default)]
    pub epoch: Option<f64>,
}

fn default_linger() -> f64 {
    2.0
}

/// Checked sensor-node parameters (from [`SensorParams::check`]); reads as [`SensorParams`].
pub type SensorConfig = Checked<SensorParams>;

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            pace: 0.0,
            from: 0,
            to: None,
            faults: Faults::default(),
            closing: 10,
            rail_wait: 2.0,
            linger: default_linger(),
            epoch: None,
        }
    }
}

impl SensorParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field: a fault probability outside `[0, 1]`, a negative or
    /// non-finite pace, rail wait or linger, a last frame before the first.
    pub fn check(self) -> Result<SensorConfig> {
        Checked::new(self)
    }
}

impl Validate for SensorParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        self.faults.validate()?;
        for (name, v) in [("pace", self.pace), ("rail_wait", self.rail_wait), ("linger", self.linger)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(Error::Config { field: name, reason: format!("{v} must be finite and non-negative") });
            }
        }
        if let Some(e) = self.epoch.filter(|e| !(e.is_finite() && *e > 0.0)) {
            return Err(Error::Config { field: "epoch", reason: format!("{e} must be a finite time after 1970") });
        }
        if let Some(to) = self.to.filter(|&to| to < self.from) {
            return Err(Error::Config {
                field: "to",
                reason: format!("frame {to} is before the first, {}", self.from),
            });
        }
        Ok(())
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
    /// Rail commands taken (moving pairs).
    pub commands: u64,
    /// Messages received and rejected (logged).
    pub rejected: u64,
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
    Err(Error::NoFusion { key: key.to_string(), timeout })
}

/// Sends with faults: a message held back for reordering goes out after the next one.
struct Sender<'a, B: Bus> {
    bus: &'a B,
    key: String,
    rng: ChaCha12Rng,
    faults: Faults,
    held: Option<Vec<u8>>,
    report: SensorReport,
}

impl<'a, B: Bus> Sender<'a, B> {
    fn new(bus: &'a B, keys: &Keys, node: NodeId, faults: Faults) -> Self {
        let salt = match node {
            NodeId::Camera(n) => u64::from(n) + 1,
            _ => 0x5f,
        };
        Self {
            bus,
            key: keys.sensor(node),
            rng: ChaCha12Rng::seed_from_u64(faults.seed ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15)),
            faults,
            held: None,
            report: SensorReport::default(),
        }
    }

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

/// What sensor `node` reports of `frame`: a camera pair's detections and quality index (with
/// where it stood, `at`, for a moving pair) or, travelling, where it goes; the RFID node's
/// fixes on scan frames. `None` when there is nothing to send.
pub fn sensor_body(frame: &SensorFrame, node: NodeId, at: Option<RailPose>) -> Option<Body> {
    match node {
        NodeId::Camera(n) => {
            let n = n as usize;
            match (frame.vision.get(n)?, at) {
                (Some(ms), at) => Some(Body::Detections { points: ms.clone(), quality: frame.quality[n], at }),
                (None, Some(to)) => Some(Body::Travelling { to }),
                (None, None) => None,
            }
        }
        NodeId::Rfid => frame.rfid.as_ref().map(|ms| Body::Fixes { points: ms.clone() }),
        NodeId::Fusion => None,
    }
}

/// Envelopes of one sensor, numbered in order.
struct Stamp<'k> {
    keys: &'k Keys,
    node: NodeId,
    seq: u64,
}

impl Stamp<'_> {
    fn envelope(&mut self, frame: u64, time: f64, body: Body) -> Vec<u8> {
        let e = Envelope {
            v: VERSION,
            room: self.keys.room.clone(),
            node: self.node,
            seq: self.seq,
            frame,
            time,
            sent: wall_clock(),
            body,
        };
        self.seq += 1;
        encode(&e)
    }
}

/// The instant the run's time `first` is due: now, or from the shared `epoch` (at which time
/// 0 is due) at `pace`.
fn clock(opts: &SensorConfig, first: f64) -> (Instant, f64) {
    let now = Instant::now();
    let Some(epoch) = opts.epoch.filter(|_| opts.pace > 0.0) else { return (now, first) };
    // Time 0 is due `epoch − now` from now (before now when negative).
    let ahead = epoch - wall_clock();
    let zero = if ahead >= 0.0 {
        now + Duration::from_secs_f64(ahead)
    } else {
        now.checked_sub(Duration::from_secs_f64(-ahead)).unwrap_or(now)
    };
    (zero, 0.0)
}

/// Sleeps until frame time `time` is due at `pace` (simulated s per wall s) from `start`,
/// when time `first` was due at `start` (which may lie ahead).
fn pace_to(pace: f64, start: Instant, first: f64, time: f64) {
    if pace > 0.0 {
        let due = start + Duration::from_secs_f64(((time - first) / pace).max(0.0));
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
}

/// Runs a sensor node: camera pair `NodeId::Camera(n)` or `NodeId::Rfid`, publishing its part
/// of `streams` (the fixed pairs' simulated run) on `bus`. What the node hears (the fusion
/// node's heartbeats) is taken and dropped every frame: a subscription left to fill would
/// block Zenoh's receiving thread.
///
/// # Errors
/// A pair the plan does not have, invalid options, transport failures.
pub fn run_sensor<B: Bus>(
    bus: &B,
    keys: &Keys,
    node: NodeId,
    streams: &Streams,
    opts: &SensorConfig,
) -> Result<SensorReport> {
    let pairs = streams.frames.first().map_or(0, |f| f.vision.len()) as u32;
    check_sensor(node, pairs)?;
    let mut tx = Sender::new(bus, keys, node, opts.faults);
    let frames = streams.frames.len() as u64;
    let to = opts.to.unwrap_or(frames).min(frames);
    let fps = streams.frames.get(1).map_or(1.0, |f| 1.0 / f.time.max(1e-12));
    let mut stamp = Stamp { keys, node, seq: 0 };
    let (start, first) = clock(opts, streams.frames.get(opts.from as usize).map_or(0.0, |f| f.time));
    for k in opts.from..to {
        let f = &streams.frames[k as usize];
        while bus.recv(Duration::ZERO)?.is_some() {}
        pace_to(opts.pace, start, first, f.time);
        if let Some(body) = sensor_body(f, node, None) {
            tx.send(stamp.envelope(k, f.time, body))?;
        }
    }
    close(&mut tx, &mut stamp, to, frames, fps, opts)?;
    Ok(tx.report)
}

fn check_sensor(node: NodeId, pairs: u32) -> Result<()> {
    match node {
        NodeId::Camera(n) if n >= pairs => {
            Err(Error::Config { field: "node", reason: format!("no pair {n} (the room has {pairs})") })
        }
        NodeId::Fusion => Err(Error::Config { field: "node", reason: "the fusion node is not a sensor".into() }),
        _ => Ok(()),
    }
}

/// Sends what is held back and, at the end of the run, the closing heartbeat (nothing more
/// will come for the frames before it); then waits up to `linger` for the fusion node to
/// have fused the last frame.
fn close<B: Bus>(
    tx: &mut Sender<'_, B>,
    stamp: &mut Stamp<'_>,
    to: u64,
    frames: u64,
    fps: f64,
    opts: &SensorConfig,
) -> Result<()> {
    tx.flush()?;
    if to == frames && frames > 0 {
        let last = to - 1 + opts.closing;
        tx.put(stamp.envelope(last, last as f64 / fps, Body::Heartbeat))?;
        let start = Instant::now();
        let linger = Duration::from_secs_f64(opts.linger);
        let fusion = stamp.keys.sensor(NodeId::Fusion);
        while start.elapsed() < linger {
            let Some((key, bytes)) = tx.bus.recv(linger.saturating_sub(start.elapsed()))? else { break };
            if key == fusion && decode(&bytes, fps).is_ok_and(|e| e.frame >= frames) {
                break;
            }
        }
    }
    Ok(())
}

/// Runs a sensor node of a room with moving pairs (see the module documentation): camera
/// pair `NodeId::Camera(n)` of the scenario's `moving.pairs`, or `NodeId::Rfid`. `bus` must
/// subscribe to the room's rail commands ([`Keys::rail`]).
///
/// # Errors
/// A pair the room does not have, invalid options, simulation or transport failures.
pub fn run_moving_sensor<B: Bus>(
    bus: &B,
    keys: &Keys,
    node: NodeId,
    system: &System,
    opts: &SensorConfig,
) -> Result<SensorReport> {
    let mut rail = system.rail_start()?;
    check_sensor(node, rail.pairs() as u32)?;
    let standing = |c: usize| -> Result<CameraPair> { Ok(CameraPair::new(system.candidate_view(c)?, Dithering::Off)?) };
    let mut pairs: Vec<Option<CameraPair>> =
        rail.held().iter().map(|&c| standing(c).map(Some)).collect::<Result<_>>()?;
    let mut sensors = system.sensors(rail.pairs())?;
    let mut tx = Sender::new(bus, keys, node, opts.faults);
    let fps = system.scenario().frame_rate;
    let frames = system.scenario().frames() as u64;
    let to = opts.to.unwrap_or(frames).min(frames);
    let mut stamp = Stamp { keys, node, seq: 0 };
    let every = system.replan_every() as u64;
    let camera = matches!(node, NodeId::Camera(_));
    // Per frame of the fusion node, per pair, the commanded candidate.
    let mut commands: BTreeMap<u64, BTreeMap<u32, usize>> = BTreeMap::new();
    let (start, first) = clock(opts, opts.from as f64 / fps);
    for k in 0..to {
        let replanned = k > 0 && (k - 1) % every == every - 1;
        if camera && replanned && k > opts.from && opts.rail_wait > 0.0 {
            // Lock step: the commands decided after frame k - 1 apply from frame k.
            tx.flush()?;
            let deadline = Instant::now() + Duration::from_secs_f64(opts.rail_wait);
            while commands.get(&(k - 1)).map_or(0, BTreeMap::len) < rail.pairs() && Instant::now() < deadline {
                take_commands(
                    bus,
                    keys,
                    system,
                    rail.pairs(),
                    &mut commands,
                    deadline - Instant::now(),
                    &mut tx.report,
                )?;
            }
        }
        // Every node drains what it hears (a full subscription would block the transport);
        // the RFID node's draws do not depend on where the pairs are.
        take_commands(bus, keys, system, rail.pairs(), &mut commands, Duration::ZERO, &mut tx.report)?;
        let due: Vec<u64> = commands.range(..k).map(|(&f, _)| f).collect();
        for f in due {
            let time = f.max(k.saturating_sub(1)) as f64 / fps;
            for (j, c) in commands.remove(&f).unwrap_or_default() {
                if system.send(&mut rail, j as usize, c, time)?.is_some() {
                    pairs[j as usize] = None;
                }
            }
        }
        let time = k as f64 / fps;
        for (j, pair) in pairs.iter_mut().enumerate() {
            if pair.is_none() && rail.standing(j, time) {
                *pair = Some(standing(rail.held()[j])?);
            }
        }
        let slots: Vec<Option<&CameraPair>> = pairs.iter().map(Option::as_ref).collect();
        let f = sensors.frame(k as usize, &slots)?;
        if k < opts.from {
            continue;
        }
        pace_to(opts.pace, start, first, f.time);
        let at = match node {
            NodeId::Camera(n) => RailPose::of(system, rail.held()[n as usize]),
            _ => None,
        };
        if let Some(body) = sensor_body(&f, node, at) {
            tx.send(stamp.envelope(k, f.time, body))?;
        }
    }
    close(&mut tx, &mut stamp, to, frames, fps, opts)?;
    Ok(tx.report)
}

/// Takes the rail commands on `bus` (waiting up to `wait` for the first), rejecting and
/// logging anything else.
fn take_commands<B: Bus>(
    bus: &B,
    keys: &Keys,
    system: &System,
    pairs: usize,
    commands: &mut BTreeMap<u64, BTreeMap<u32, usize>>,
    wait: Duration,
    report: &mut SensorReport,
) -> Result<()> {
    let rail = keys.rail();
    let mut timeout = wait;
    while let Some((key, bytes)) = bus.recv(timeout)? {
        timeout = Duration::ZERO;
        if key != rail {
            continue;
        }
        let command =
            decode(&bytes, system.scenario().frame_rate).map_err(|e| e.to_string()).and_then(|m| match m.body {
                Body::Rail { pair, .. } if pair as usize >= pairs => Err(format!("no moving pair {pair}")),
                Body::Rail { pair, to } if m.node == NodeId::Fusion && m.room == keys.room => to
                    .candidate(system)
                    .map(|c| (m.frame, pair, c))
                    .ok_or_else(|| format!("{to:?} is not a candidate of this rail")),
                _ => Err(format!("not a rail command of room `{}`", keys.room)),
            });
        match command {
            Ok((frame, pair, c)) => {
                report.commands += 1;
                commands.entry(frame).or_default().insert(pair, c);
            }
            Err(why) => {
                report.rejected += 1;
                tracing::warn!(target: "imss_net::node", room = %keys.room, "rail command rejected: {why}");
            }
        }
    }
    Ok(())
}

/// What the fusion node produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FusionReport {
    /// The first frame this node processed (after the frames it resumed from its checkpoint).
    pub first: u64,
    /// Per frame from `first`, the tracks published.
    pub tracks: Vec<Vec<Track>>,
    /// The rail commands sent: frame, pair, where to.
    pub rail: Vec<(u64, u32, RailPose)>,
    /// The alerts published (each once, in order; not their repeats).
    #[serde(default)]
    pub alerts: Vec<Alert>,
    /// The counters.
    pub counters: Counters,
    /// Wall seconds from start to the last frame.
    pub seconds: f64,
    /// Per frame, wall seconds from the publishing of the last sensor message the frame
    /// received to the publishing of its tracks (the sensors' and the fusion node's clocks are
    /// the machine's).
    pub latency: Vec<f64>,
}

/// How the fusion node runs (checked by [`FusionNodeParams::check`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FusionNodeParams {
    /// The fusion logic's parameters, checked.
    pub fusion: FusionConfig,
    /// With nothing received for this long, the rest of the run is flushed and the node ends.
    pub idle: Duration,
    /// The checkpoint file: resumed from when it exists, appended to as frames are fused.
    pub checkpoint: Option<PathBuf>,
    /// How far each batch appended to the checkpoint is taken: to the operating system, or
    /// synced to the disk.
    pub durability: Durability,
    /// A new snapshot every this many frames (0: never), which bounds the checkpoint, the
    /// memory and a restart's replay.
    pub snapshot_every: u64,
    /// Stop, as if killed, once this frame is processed (at the end of its batch; for tests
    /// of a restart).
    pub stop_after: Option<u64>,
    /// How tracks, events and heartbeats are published (droppable by default: see
    /// [`Delivery`]; the events are sent again for [`RESEND`](crate::RESEND) seconds, which mends a loss).
    pub tracks: Delivery,
}

/// Checked fusion-node parameters (from [`FusionNodeParams::check`]); reads as
/// [`FusionNodeParams`].
pub type FusionNodeConfig = Checked<FusionNodeParams>;

impl FusionNodeParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`Error::Config`] for a zero idle time.
    pub fn check(self) -> Result<FusionNodeConfig> {
        Checked::new(self)
    }
}

impl Validate for FusionNodeParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        if self.idle.is_zero() {
            return Err(Error::Config { field: "idle", reason: "a zero idle time ends the node at once".into() });
        }
        Ok(())
    }
}

impl Default for FusionNodeParams {
    fn default() -> Self {
        Self {
            fusion: FusionConfig::default(),
            idle: Duration::from_secs(5),
            checkpoint: None,
            durability: Durability::Process,
            snapshot_every: 250,
            stop_after: None,
            tracks: Delivery::Droppable,
        }
    }
}

/// A message of the fusion node's own (not a frame's output), numbered `seq`, about `frame`,
/// sent now.
fn own(keys: &Keys, seq: u64, frame: u64, fps: f64, body: Body) -> Envelope {
    Envelope {
        v: VERSION,
        room: keys.room.clone(),
        node: NodeId::Fusion,
        seq,
        frame,
        time: frame as f64 / fps,
        sent: wall_clock(),
        body,
    }
}

/// The fusion node's heartbeat number `seq`: the next frame it will fuse.
fn heartbeat(keys: &Keys, seq: u64, frame: u64, fps: f64) -> Envelope {
    own(keys, seq, frame, fps, Body::Heartbeat)
}

/// Runs a fusion node on `bus` until every frame is processed or `opts.idle` passes with
/// nothing received (then the rest is flushed); publishes each frame's tracks on
/// [`Keys::tracks`], its events on [`Keys::events`] (and every second the alerts of the last
/// [`RESEND`](crate::RESEND) seconds again), rail commands on [`Keys::rail`], and a heartbeat every 100 ms
/// on `imss/<room>/fusion/0` (what [`await_fusion`] waits for). Tracks and heartbeats go out as
/// `opts.tracks` says, by default droppable ([`Delivery`]): a congested or cut link towards a
/// viewer on another floor loses them there rather than holding up the room.
/// Once every frame is fused it sends one last heartbeat, whose frame is past the run's last
/// (what a sensor waits for before it ends, [`SensorParams::linger`]).
///
/// # Errors
/// Invalid settings; a checkpoint that cannot be read or written; transport, tracker or
/// planner failures (never a rejected message).
pub fn run_fusion<B: Bus>(bus: &B, system: &System, keys: &Keys, opts: &FusionNodeConfig) -> Result<FusionReport> {
    let start = Instant::now();
    let now = || start.elapsed().as_secs_f64();
    let (mut checkpoint, mut core) = match &opts.checkpoint {
        Some(path) => {
            let (mut file, saved) = Checkpoint::open_with(path, opts.durability)?;
            let fresh = saved.snapshot.is_none() && saved.frames.is_empty();
            let core = FusionCore::resume(system, &keys.room, opts.fusion, now(), saved.snapshot, saved.frames)?;
            if fresh {
                // A new file starts with a snapshot: the room and scenario it belongs to.
                file.rewrite(core.snapshot())?;
            }
            (Some(file), core)
        }
        None => (None, FusionCore::new(system, &keys.room, opts.fusion, now())?),
    };
    let first = core.next_frame();
    let mut written = core.checkpoint().len();
    let (mut tracks, mut rail, mut latency, mut alerts) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut last_sent: BTreeMap<u64, f64> = BTreeMap::new();
    let mut idle = Instant::now();
    let fps = system.scenario().frame_rate;
    let mut beat: Option<Instant> = None;
    let mut beats = 0;
    while !core.done() {
        if beat.is_none_or(|b| b.elapsed() > Duration::from_millis(100)) {
            let beat_now = encode(&heartbeat(keys, beats, core.next_frame(), fps));
            opts.tracks.publish(bus, &keys.sensor(NodeId::Fusion), beat_now)?;
            if beats % 10 == 0 {
                resend(bus, system, keys, opts.tracks, &core, beats)?;
            }
            beats += 1;
            beat = Some(Instant::now());
        }
        let flush = idle.elapsed() > opts.idle;
        if let Some((key, bytes)) = bus.recv(Duration::from_millis(2))? {
            idle = Instant::now();
            // A rejected message is counted and logged by the core; the node keeps serving.
            if let Ok(m) = core.receive_on(&key, &bytes, now()) {
                if !m.heartbeat {
                    let t = last_sent.entry(m.frame).or_insert(m.sent);
                    *t = t.max(m.sent);
                }
            }
        }
        let out = core.poll(now(), flush)?;
        for mut e in out {
            e.sent = wall_clock();
            match &e.body {
                Body::Tracks { tracks: ts } => {
                    if let Some(s) = last_sent.remove(&e.frame) {
                        latency.push(e.sent - s);
                    }
                    tracks.push(ts.clone());
                    opts.tracks.publish(bus, &keys.tracks(), encode(&e))?;
                }
                Body::Events { events } => {
                    alerts.extend(events.iter().cloned());
                    opts.tracks.publish(bus, &keys.events(), encode(&e))?;
                }
                Body::Rail { pair, to } => {
                    rail.push((e.frame, *pair, *to));
                    bus.publish(&keys.rail(), encode(&e))?;
                }
                _ => {}
            }
        }
        // Checkpointed after publishing: a frame in the checkpoint has been sent (one sent but
        // not checkpointed is fused and sent again after a restart).
        if let Some(file) = &mut checkpoint {
            file.append(&core.checkpoint()[written..])?;
        }
        written = core.checkpoint().len();
        if opts.snapshot_every > 0 && written as u64 >= opts.snapshot_every {
            let snapshot = core.compact();
            if let Some(file) = &mut checkpoint {
                file.rewrite(snapshot)?;
            }
            written = 0;
        }
        if opts.stop_after.is_some_and(|s| core.next_frame() > s) {
            break;
        }
    }
    if core.done() {
        resend(bus, system, keys, opts.tracks, &core, beats)?;
        // The last heartbeat: every frame is fused (the sensors waiting to end may go).
        opts.tracks.publish(
            bus,
            &keys.sensor(NodeId::Fusion),
            encode(&heartbeat(keys, beats, core.next_frame(), fps)),
        )?;
    }
    let seconds = now();
    if let Some(file) = checkpoint {
        file.finish()?;
    }
    Ok(FusionReport { first, tracks, rail, alerts, counters: core.counters(), seconds, latency })
}

/// Sends the alerts of the last [`RESEND`](crate::RESEND) seconds again (as of the last frame fused), as
/// the heartbeat numbered `seq` does.
fn resend<B: Bus>(
    bus: &B,
    system: &System,
    keys: &Keys,
    delivery: Delivery,
    core: &FusionCore<'_>,
    seq: u64,
) -> Result<()> {
    let events: Vec<Alert> = core.recent_alerts().cloned().collect();
    if events.is_empty() {
        return Ok(());
    }
    let frame = core.next_frame().saturating_sub(1);
    let e = own(keys, seq, frame, system.scenario().frame_rate, Body::Events { events });
    delivery.publish(bus, &keys.events(), encode(&e))
}

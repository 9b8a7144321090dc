//! A whole room as nodes over Zenoh on loopback, in one process: the fusion node and every
//! sensor node in threads of their own, each with its own Zenoh session (peers on loopback
//! TCP, or QUIC with mutual TLS and the room's access control: [`NetPlan::secure`]; scouting
//! off), exactly as the separate processes of `imss node all` talk. With faults
//! (lost and reordered messages), a camera node killed and restarted, and the fusion node
//! killed and restarted from its checkpoint file.
//!
//! This is how the distributed pipeline is checked against the in-process loop: run
//! [`room_over_zenoh`] and compare its [`FusionReport::tracks`] with
//! [`imss_system::System::track`]'s; [`duplicated`] and [`foreign_to`] check a restarted
//! fusion node's labels, [`events_against`] the events it published.
//!
//! ```no_run
//! use imss_net::loopback::{NetPlan, room_over_zenoh};
//! use imss_system::{Dithering, Mode, Scenario, System};
//! let mut scenario = Scenario::care_home();
//! scenario.duration = 10.0;
//! let system = System::new(scenario)?;
//! let streams = system.simulate(Dithering::Off)?;
//! let run = room_over_zenoh(&system, &streams, "room-1", NetPlan::default())?;
//! let local = system.track(&streams, Mode::Fused)?;
//! assert_eq!(run.fusion.tracks.len(), local.tracks.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeSet;
use std::net::TcpListener;
use std::path::PathBuf;
use std::time::Duration;

use imss_core::Identity;
use imss_system::gmphd::Label;
use imss_system::{Streams, System, Track};

use crate::error::Result;
use crate::security::{Policy, Role, TlsFiles, write_room_certificates};
use crate::{
    BusParams, Checkpoint, Delivery, Faults, FusionNodeParams, FusionParams, FusionReport, Keys, NodeId, SensorConfig,
    SensorParams, SensorReport, SessionMode, Snapshot, ZenohBus, await_fusion, run_fusion, run_moving_sensor,
    run_sensor,
};

/// How one distributed run goes; the default is a lossless run at 40 times real time.
#[derive(Debug, Clone, Copy)]
pub struct NetPlan {
    /// Faults on every sensor.
    pub faults: Faults,
    /// Simulated seconds per wall second.
    pub pace: f64,
    /// Camera 0 killed at this time for this long (s of the run).
    pub kill: Option<(f64, f64)>,
    /// The fusion node's stale timeout (wall s).
    pub stale_after: f64,
    /// The fusion node killed after this time for this long (s of the run), then restarted
    /// from its checkpoint.
    pub fusion_kill: Option<(f64, f64)>,
    /// The scenario's moving pairs, steered by rail commands (the sensors simulate the room
    /// live; `streams` is not used).
    pub moving: bool,
    /// The fusion node restarted without its checkpoint (the file deleted while it is down):
    /// the control of the restart claims.
    pub forget: bool,
    /// Mutual TLS over QUIC with the room's access control, with throwaway certificates
    /// written to the system's temporary folder (removed at the end); plain TCP otherwise.
    pub secure: bool,
    /// How the fusion node publishes its tracks and heartbeats.
    pub tracks: Delivery,
}

impl Default for NetPlan {
    fn default() -> Self {
        Self {
            faults: Faults::default(),
            pace: 40.0,
            kill: None,
            stale_after: 5.0,
            fusion_kill: None,
            moving: false,
            forget: false,
            secure: false,
            tracks: Delivery::Droppable,
        }
    }
}

/// What a distributed run gave.
pub struct NetRun {
    /// The fusion node's report (of both fusion processes, when it was restarted: the tracks
    /// of every frame, the counters and latencies of the second).
    pub fusion: FusionReport,
    /// The frame the restarted fusion node resumed at.
    pub resumed: Option<u64>,
    /// The snapshot in the checkpoint file when the fusion node was killed.
    pub at_kill: Option<Snapshot>,
    /// Per sensor, what it sent.
    pub sensors: Vec<(NodeId, SensorReport)>,
}

/// A free loopback port.
pub(crate) fn free_port() -> Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// The fusion node's session of `room`, listening on a free loopback port: another port when
/// the one found free is taken before Zenoh binds it (an ephemeral port of another session's
/// connection, with many rooms at once).
fn listen(room: &Room) -> Result<(String, ZenohBus)> {
    if let Some((router, _)) = &room.via {
        return Ok((router.clone(), fusion_session(router, room)?));
    }
    retry(8, Duration::ZERO, || {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
        let bus = fusion_session(&endpoint, room)?;
        Ok((endpoint, bus))
    })
}

/// A room's keys, when it is secured its certificates' folder and policy, and the routers
/// its nodes are clients of: the fusion node's and the sensors' (none: the fusion node
/// listens, and the sensors are its peers).
struct Room {
    keys: Keys,
    secure: Option<(PathBuf, Policy)>,
    via: Option<(String, String)>,
}

impl Room {
    /// `base`, secured with the certificate of `role` and the room's policy
    /// ([`BusParams::secured`], which also turns its `tcp/` endpoints into `quic/`).
    fn session(&self, base: BusParams, role: &Role) -> BusParams {
        match &self.secure {
            Some((dir, policy)) => base.secured(TlsFiles::in_folder(dir, &self.keys, role), policy.clone()),
            None => base,
        }
    }
}

/// `f` until it succeeds, at most `tries` times with `pause` between: its last error.
fn retry<T>(tries: usize, pause: Duration, mut f: impl FnMut() -> Result<T>) -> Result<T> {
    let mut last = f();
    for _ in 1..tries {
        if last.is_ok() {
            break;
        }
        std::thread::sleep(pause);
        last = f();
    }
    last
}

/// A node's session: a client of the room's router, or connecting to (`listens`: listening
/// on) `endpoint`.
fn base(room: &Room, endpoint: &str, listens: bool) -> BusParams {
    match &room.via {
        Some((fusion, sensors)) => {
            let router = if listens { fusion } else { sensors };
            BusParams { mode: SessionMode::Client, ..BusParams::connecting(router) }
        }
        None if listens => BusParams::listening(endpoint),
        None => BusParams::connecting(endpoint),
    }
}

fn fusion_session(endpoint: &str, room: &Room) -> Result<ZenohBus> {
    let name = &room.keys.room;
    ZenohBus::open(
        &room.session(base(room, endpoint, true), &Role::Fusion).check()?,
        &[format!("imss/{name}/camera/*"), format!("imss/{name}/rfid/*")],
    )
}

/// A path `imss-<kind>-<process>-<run>-<name>` in the temporary folder, of this process and run
/// alone: runs of rooms of one name side by side (a building run three times at once) keep
/// their files apart.
pub(crate) fn scratch(kind: &str, name: &str) -> std::path::PathBuf {
    static RUN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let run = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!("imss-{kind}-{}-{run}-{name}", std::process::id()))
}

/// Runs the room of `system` as nodes over Zenoh on loopback, each in its own thread and
/// session.
///
/// # Errors
/// Transport failures; a sensor that never hears the fusion node.
pub fn room_over_zenoh(system: &System, streams: &Streams, room: &str, plan: NetPlan) -> Result<NetRun> {
    let keys = Keys::new(room)?;
    let cameras = if plan.moving { system.scenario().moving.pairs } else { system.views().len() };
    let certificates = scratch("certs", room);
    let secure = if plan.secure {
        let policy = Policy::new(&keys, cameras as u32, &[])?;
        write_room_certificates(&certificates, &policy, &[])?;
        Some((certificates.clone(), policy))
    } else {
        None
    };
    let room = Room { keys, secure, via: None };
    let run = run_room(system, streams, &room, plan, cameras);
    let _ = std::fs::remove_dir_all(&certificates);
    run
}

/// Runs the room of `system` as nodes over Zenoh, the fusion node a client of the router at
/// `fusion`, the sensors of the one at `sensors` (plain TCP; a building's floors,
/// [`crate::building`]).
pub(crate) fn room_via(
    system: &System,
    streams: &Streams,
    room: &str,
    plan: NetPlan,
    (fusion, sensors): (&str, &str),
) -> Result<NetRun> {
    let room = Room { keys: Keys::new(room)?, secure: None, via: Some((fusion.to_owned(), sensors.to_owned())) };
    run_room(system, streams, &room, plan, system.views().len())
}

fn run_room(system: &System, streams: &Streams, room: &Room, plan: NetPlan, cameras: usize) -> Result<NetRun> {
    let keys = &room.keys;
    let (endpoint, first_bus) = listen(room)?;
    let fps = system.scenario().frame_rate;
    let checkpoint = scratch("validate", &format!("{}.jsonl", keys.room));
    let _ = std::fs::remove_file(&checkpoint);
    let fusion =
        FusionParams { stale_after: plan.stale_after, moving: plan.moving, ..FusionParams::default() }.check()?;
    let params = FusionNodeParams {
        fusion,
        idle: Duration::from_secs(5),
        checkpoint: Some(checkpoint.clone()),
        snapshot_every: 120,
        stop_after: plan.fusion_kill.map(|(at, _)| (at * fps) as u64),
        tracks: plan.tracks,
        ..FusionNodeParams::default()
    };
    let (opts, again) = (params.clone().check()?, FusionNodeParams { stop_after: None, ..params }.check()?);
    let nodes: Vec<NodeId> = (0..cameras as u32).map(NodeId::Camera).chain([NodeId::Rfid]).collect();
    let connect = |node: NodeId| -> Result<(ZenohBus, u64)> {
        let params = room.session(base(room, &endpoint, false), &Role::of(node));
        let bus = ZenohBus::open(&params.check()?, &[keys.sensor(NodeId::Fusion), keys.rail()])?;
        let live = await_fusion(&bus, keys, Duration::from_secs(20))?;
        Ok((bus, live))
    };
    let sense = |bus: &ZenohBus, node: NodeId, opts: &SensorConfig| -> Result<SensorReport> {
        Ok(if plan.moving {
            run_moving_sensor(bus, keys, node, system, opts)?
        } else {
            run_sensor(bus, keys, node, streams, opts)?
        })
    };
    let run = std::thread::scope(|scope| {
        let fusion = scope.spawn(|| -> Result<(FusionReport, Option<u64>, Option<Snapshot>)> {
            let first = run_fusion(&first_bus, system, keys, &opts)?;
            let Some((_, gone)) = plan.fusion_kill else { return Ok((first, None, None)) };
            // Killed: the session closes; a new process comes back on the same port later
            // and resumes from the checkpoint.
            first_bus.close()?;
            let at_kill = Checkpoint::read(&checkpoint)?.snapshot;
            if plan.forget {
                std::fs::remove_file(&checkpoint)?;
            }
            std::thread::sleep(Duration::from_secs_f64(gone / plan.pace));
            // The same port again (the old listener may take a moment to let go of it).
            let bus = retry(21, Duration::from_millis(100), || fusion_session(&endpoint, room))?;
            let mut second = run_fusion(&bus, system, keys, &again)?;
            let resumed = second.first;
            let mut tracks = first.tracks;
            tracks.truncate(resumed as usize);
            tracks.append(&mut second.tracks);
            second.tracks = tracks;
            second.first = 0;
            Ok((second, Some(resumed), at_kill))
        });
        let senders: Vec<_> = nodes
            .iter()
            .map(|&node| {
                let (connect, sense) = (&connect, &sense);
                scope.spawn(move || -> Result<(NodeId, SensorReport)> {
                    let opts = SensorParams { pace: plan.pace, faults: plan.faults, ..SensorParams::default() };
                    let (bus, _) = connect(node)?;
                    let Some((at, gone)) = plan.kill.filter(|_| node == NodeId::Camera(0)) else {
                        return Ok((node, sense(&bus, node, &opts.check()?)?));
                    };
                    // Killed: the session closes mid-run; a new one comes back later.
                    let (stop, back) = ((at * fps) as u64, ((at + gone) * fps) as u64);
                    let mut first = sense(&bus, node, &SensorParams { to: Some(stop), ..opts }.check()?)?;
                    bus.close()?;
                    std::thread::sleep(Duration::from_secs_f64(gone / plan.pace));
                    let (bus, live) = connect(node)?;
                    let second = sense(&bus, node, &SensorParams { from: back.max(live), ..opts }.check()?)?;
                    first.sent += second.sent;
                    first.bytes += second.bytes;
                    first.dropped += second.dropped;
                    Ok((node, first))
                })
            })
            .collect();
        let sensors = senders
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
            .collect::<Result<Vec<_>>>()?;
        // A panic in a node's thread is a bug: it goes on in the caller's.
        let (fusion, resumed, at_kill) = fusion.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        Ok(NetRun { fusion, resumed, at_kill, sensors })
    });
    let _ = std::fs::remove_file(&checkpoint);
    run
}

/// Frames of `net` whose tracks differ from `local`'s (frames one has and the other lacks
/// included): a distributed run against its in-process run.
pub fn differing(net: &[Vec<Track>], local: &[Vec<Track>]) -> usize {
    net.iter().zip(local).filter(|(a, b)| a != b).count() + net.len().abs_diff(local.len())
}

/// Frames in which two tracks carry the same identity.
pub fn duplicated(tracks: &[Vec<Track>]) -> usize {
    tracks
        .iter()
        .filter(|ts| {
            let mut ids: Vec<Identity> = ts.iter().map(|t| t.id).collect();
            ids.sort_unstable();
            ids.windows(2).any(|w| w[0] == w[1])
        })
        .count()
}

/// Identities other than tags' seen from frame `resumed` on that a node resumed from a
/// filter state holding the labels `held`, the last issued `last`, cannot report: at or below
/// `last` and not held. A restored filter reports only the labels it holds and new ones above
/// its counter; a node restarted without its checkpoint issues labels from 1 again.
fn foreign_labels(tracks: &[Vec<Track>], resumed: usize, held: &BTreeSet<Label>, last: Label) -> usize {
    let foreign: BTreeSet<u64> = tracks
        .iter()
        .skip(resumed)
        .flatten()
        .filter_map(|t| match t.id {
            Identity::Label(id) => Some(id),
            Identity::Tag(_) => None,
        })
        .filter(|&id| id <= last.0 && !held.contains(&Label(id)))
        .collect();
    foreign.len()
}

/// Identities other than tags' in `tracks` from frame `resumed` on that a node resumed from
/// `snapshot` cannot report: at or below its filter's last label and not held by it.
pub fn foreign_to(snapshot: &Snapshot, tracks: &[Vec<Track>], resumed: usize) -> usize {
    let filter = snapshot.tracker().filter();
    foreign_labels(tracks, resumed, &filter.labels(), filter.last_label())
}

/// A distributed run's events against its in-process run's ([`events_against`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventsAgainst {
    /// In-process events observed: one each (in time order), identical when the run was
    /// lossless, else of the same kind and person starting within
    /// `[start − EARLY, start + window]` of it ([`imss_system::EARLY`],
    /// [`imss_system::EventKind::window`]).
    pub matched: usize,
    /// The in-process run's events.
    pub local: usize,
    /// Observed events the in-process run has not, reported after a fusion restart and
    /// repeating no other observed event: the restarted node saw other tracks, since the
    /// sensors' messages of the time it was down are lost.
    pub new: usize,
    /// Observed events neither matched nor new: an event before the restart (or in a run
    /// without one) the in-process run has not, or a repeat (the same kind and person starting
    /// within the kind's window of another observed event), an alarm raised twice.
    pub stray: usize,
}

impl EventsAgainst {
    /// Every in-process event observed, and nothing else but new events after a restart.
    pub fn whole(&self) -> bool {
        self.matched == self.local && self.stray == 0
    }
}

/// Matches the events a distributed run published (`observed`) with its in-process run's
/// (`local`): identically when `exact` (nothing was lost), else by kind, person and the
/// matching window; `restart` is the time (s) from which a restarted fusion node reported.
pub fn events_against(
    observed: &[&imss_system::Event],
    local: &[imss_system::Event],
    exact: bool,
    restart: Option<f64>,
) -> EventsAgainst {
    use imss_system::{EARLY, Event};
    let mut taken = vec![false; observed.len()];
    let mut matched = 0;
    for e in local {
        let same = |o: &Event| {
            if exact {
                o == e
            } else {
                o.kind == e.kind
                    && o.person == e.person
                    && o.start >= e.start - EARLY
                    && o.start <= e.start + e.kind.window()
            }
        };
        if let Some(i) = (0..observed.len()).find(|&i| !taken[i] && same(observed[i])) {
            taken[i] = true;
            matched += 1;
        }
    }
    let repeats = |o: &Event| {
        observed
            .iter()
            .filter(|p| p.kind == o.kind && p.person == o.person && (p.start - o.start).abs() <= o.kind.window())
            .count()
            > 1
    };
    let new = observed
        .iter()
        .zip(&taken)
        .filter(|&(o, &t)| !t && restart.is_some_and(|r| o.reported >= r) && !repeats(o))
        .count();
    let unmatched = taken.iter().filter(|t| !**t).count();
    EventsAgainst { matched, local: local.len(), new, stray: unmatched - new }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imss_core::TagId;

    /// Tracks of the given labels; `0` stands for a track named by tag 1.
    fn frame(ids: &[u64]) -> Vec<Track> {
        let id = |l: u64| if l == 0 { Identity::Tag(TagId(1)) } else { Identity::Label(l) };
        ids.iter()
            .map(|&l| Track {
                id: id(l),
                label: l,
                x: 1.0,
                y: 1.0,
                cov: [[0.01, 0.0], [0.0, 0.01]],
                height: 1.1,
                height_var: 0.01,
                height_seen: true,
            })
            .collect()
    }

    #[test]
    fn foreign_labels_tell_a_fresh_counter_from_a_restored_one() {
        // Labels 1 and 2 early; 3 alive at the restart at frame 300, 4 born unconfirmed just
        // before it; the counter stands at 4.
        let mut tracks: Vec<Vec<Track>> = (0..20).map(|_| frame(&[1, 2])).collect();
        tracks.extend((20..300).map(|_| frame(&[3])));
        let held: BTreeSet<Label> = [Label(3), Label(4)].into();
        // Restored: 3 goes on, 4 is confirmed, a new person is 5; a tag's identity is not a label.
        let mut restored = tracks.clone();
        restored.extend((300..400).map(|_| frame(&[3, 4, 5, 0])));
        assert_eq!(foreign_labels(&restored, 300, &held, Label(4)), 0);
        // A fresh counter: the new people are 1 and 2 again.
        tracks.extend((300..400).map(|_| frame(&[2, 1])));
        assert_eq!(foreign_labels(&tracks, 300, &held, Label(4)), 2);
        // Before the restart any label goes.
        assert_eq!(foreign_labels(&tracks, 400, &held, Label(4)), 0);
    }

    fn event(kind: imss_system::EventKind, person: u64, start: f64, reported: f64) -> imss_system::Event {
        imss_system::Event {
            kind,
            start,
            reported,
            person: Identity::Label(person),
            label: person,
            place: [1.0, 1.0],
            zone: None,
            confidence: 1.0,
            evidence: imss_system::Evidence::default(),
        }
    }

    #[test]
    fn events_after_a_restart_may_be_new_but_never_repeats() {
        use imss_system::EventKind::{CarerPresent, Fall};
        let local = [event(Fall, 1, 10.0, 11.0), event(Fall, 2, 20.0, 21.0)];
        let all: Vec<&imss_system::Event> = local.iter().collect();
        // Lossless: identical, each once.
        assert!(events_against(&all, &local, true, None).whole());
        let later = event(Fall, 2, 20.5, 21.5);
        let moved = [&local[0], &later];
        assert_eq!(events_against(&moved, &local, true, None).matched, 1);
        // Lost messages: within the window is a match; one lost is not whole.
        assert!(events_against(&moved, &local, false, Some(15.0)).whole());
        let lost = events_against(&all[..1], &local, false, Some(15.0));
        assert_eq!((lost.matched, lost.whole()), (1, false));
        // After the restart at 15 s a new event of another kind or person is allowed...
        let carer = event(CarerPresent, 3, 16.0, 21.0);
        let with_new = [&local[0], &local[1], &carer];
        let check = events_against(&with_new, &local, false, Some(15.0));
        assert_eq!((check.new, check.stray, check.whole()), (1, 0, true));
        // ... but not without a restart, nor before it.
        assert_eq!(events_against(&with_new, &local, false, None).stray, 1);
        assert!(!events_against(&with_new, &local, false, Some(25.0)).whole());
        // A fall raised twice (the repeat reported after the restart) is a stray.
        let twice = event(Fall, 2, 20.4, 22.0);
        let repeated = [&local[0], &local[1], &twice];
        let check = events_against(&repeated, &local, false, Some(15.0));
        assert_eq!((check.matched, check.new, check.stray, check.whole()), (2, 0, 1, false));
    }
}

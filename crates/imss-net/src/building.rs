//! A building in one process: a Zenoh router per floor (on loopback), each floor's rooms run
//! as in [`crate::loopback`] with every node a client of its floor's router, the floors
//! chained through [`Relay`]s (floor f's router dials floor f − 1's through one), and a
//! building-level viewer on floor 0's router recording every room's tracks. The link between
//! floors 1 and 0 is cut for a while and restored.
//!
//! ```text
//!  viewer ── floor 0 router ══relay══ floor 1 router ══relay══ …
//!              │                        │
//!        rooms of floor 0          rooms of floor 1
//! ```
//!
//! What a cut may cost: nothing within a room (each room's fused tracks equal its in-process
//! run), and at the viewer only the tracks of the rooms beyond the cut published while it was
//! down ([`unseen`]: from [`IN_FLIGHT`] before it to [`RECONNECT`] after it). `imss node
//! building` runs the same building as separate processes in network namespaces.
//!
//! ```no_run
//! use imss_net::building::{BuildingPlan, building_over_zenoh, unseen};
//! use imss_system::{Dithering, Scenario, System};
//! let rooms = (0..4)
//!     .map(|i| {
//!         let mut s = Scenario::care_home();
//!         (s.duration, s.seed) = (12.0, 2011 + i);
//!         let system = System::new(s)?;
//!         let streams = system.simulate(Dithering::Off)?;
//!         Ok((system, streams))
//!     })
//!     .collect::<Result<Vec<_>, imss_system::Error>>()?;
//! let plan = BuildingPlan { floors: 2, rooms: 2, cut: (4.0, 5.0), ..BuildingPlan::default() };
//! let run = building_over_zenoh(&rooms, &plan)?;
//! for r in &run.rooms {
//!     let (lost, outside) = unseen(&r.received, r.run.fusion.tracks.len(), r.floor, Some(run.cut));
//!     assert_eq!(outside, 0, "{}: {lost} lost, all within the cut", r.name);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use imss_system::{Streams, System, Track};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::loopback::{NetPlan, NetRun, free_port, room_via};
use crate::relay::Relay;
use crate::{Body, Bus, BusParams, Delivery, Keys, NodeId, SessionMode, ZenohBus, decode, wall_clock};

/// Tracks published this long before the cut (wall s) may be lost with it: in flight, or in
/// the send buffer of a connection the cut ends.
pub const IN_FLIGHT: f64 = 0.5;

/// Time the routers may take to find each other again after the link is restored (wall s):
/// Zenoh dials a lost router again every quarter second (`connect/retry`), then declares
/// its subscriptions anew.
pub const RECONNECT: f64 = 3.0;

/// The key the viewer hears a probe on, proving the route from a floor before the rooms start.
const PROBE: &str = "imss/building-probe";

/// The link cut, in wall time (s since the Unix epoch).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cut {
    /// When the link went down.
    pub down: f64,
    /// When it came up again.
    pub up: f64,
}

/// What a viewer received of one room: per frame, the tracks, their publishing time and the
/// receipt's (wall s).
pub type Received = BTreeMap<u64, (Vec<Track>, f64, f64)>;

/// Of a room's `frames`, how many the viewer did not receive, and how many of those the cut
/// does not excuse: a frame is excused when the room is beyond the cut (`floor ≥ 1`) and the
/// received frames around it were published within the cut (from [`IN_FLIGHT`] before it to
/// [`RECONNECT`] after it).
pub fn unseen(received: &Received, frames: usize, floor: usize, cut: Option<Cut>) -> (usize, usize) {
    let excused = |k: u64| {
        let Some(c) = cut.filter(|_| floor >= 1) else { return false };
        let before = received.range(..k).next_back().map_or(c.down, |(_, v)| v.1);
        let after = received.range(k..).next().map_or(f64::INFINITY, |(_, v)| v.1);
        before >= c.down - IN_FLIGHT && after <= c.up + RECONNECT
    };
    let lost: Vec<u64> = (0..frames as u64).filter(|k| !received.contains_key(k)).collect();
    let outside = lost.iter().filter(|&&k| !excused(k)).count();
    (lost.len(), outside)
}

/// Whether a track message published at `sent` by a room of `floor` was touched by `cut`
/// (published from [`IN_FLIGHT`] before it to [`RECONNECT`] after it, beyond it).
pub fn touched(cut: Option<Cut>, floor: usize, sent: f64) -> bool {
    cut.is_some_and(|c| floor >= 1 && sent >= c.down - IN_FLIGHT && sent <= c.up + RECONNECT)
}

/// How the building runs.
#[derive(Debug, Clone, Copy)]
pub struct BuildingPlan {
    /// Floors (a router each; at least 2 for a cut).
    pub floors: usize,
    /// Rooms per floor.
    pub rooms: usize,
    /// Simulated seconds per wall second.
    pub pace: f64,
    /// The link between floors 1 and 0 cut at this simulated time (s) for this long
    /// (simulated s).
    pub cut: (f64, f64),
    /// How the fusion nodes publish their tracks and heartbeats.
    pub tracks: Delivery,
    /// The link restored after the cut (`false`: cut to the end, the negative control of the
    /// viewer's losses).
    pub restore: bool,
    /// Room `f1-r0`'s fusion node a client of floor 0's router while its sensors are clients
    /// of floor 1's, so that the cut runs through the room (the negative control of the
    /// rooms' tracks).
    pub across: bool,
}

impl Default for BuildingPlan {
    fn default() -> Self {
        Self {
            floors: 2,
            rooms: 2,
            pace: 1.0,
            cut: (4.0, 5.0),
            tracks: Delivery::Droppable,
            restore: true,
            across: false,
        }
    }
}

/// One room's result.
pub struct RoomRun {
    /// Its name, `f<floor>-r<room>`.
    pub name: String,
    /// Its floor.
    pub floor: usize,
    /// Its distributed run (fusion report and sensors).
    pub run: NetRun,
    /// What the building's viewer received of it.
    pub received: Received,
}

/// What a building run gave.
pub struct BuildingRun {
    /// Per room, floor by floor.
    pub rooms: Vec<RoomRun>,
    /// The link cut.
    pub cut: Cut,
}

/// The rooms' names, floor by floor, with their floors: `f<floor>-r<room>`.
pub fn room_names(floors: usize, rooms: usize) -> Vec<(usize, String)> {
    (0..floors).flat_map(|f| (0..rooms).map(move |r| (f, format!("f{f}-r{r}")))).collect()
}

/// A router session listening on a free loopback port (and dialling `up`): its endpoint.
fn router(up: Option<&str>) -> Result<(String, ZenohBus)> {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut p = BusParams { mode: SessionMode::Router, ..BusParams::listening(&endpoint) };
    if let Some(up) = up {
        p.connect = vec![up.to_owned()];
    }
    Ok((endpoint.clone(), ZenohBus::open(&p.check()?, &[])?))
}

/// The socket address of a `tcp/127.0.0.1:PORT` endpoint.
fn address(endpoint: &str) -> Result<SocketAddr> {
    endpoint
        .trim_start_matches("tcp/")
        .parse()
        .map_err(|e| Error::Config { field: "endpoint", reason: format!("{endpoint}: {e}") })
}

/// Runs the building: `rooms` (a system and its streams per room, floor by floor, `floors ×
/// rooms` of them), cuts the link between floors 1 and 0 and restores it.
///
/// # Errors
/// Sizes that do not match; transport failures; a room that fails.
pub fn building_over_zenoh(rooms: &[(System, Streams)], plan: &BuildingPlan) -> Result<BuildingRun> {
    let (at, gone) = plan.cut;
    if plan.floors < 2 || plan.rooms == 0 || rooms.len() != plan.floors * plan.rooms {
        return Err(Error::Config {
            field: "rooms",
            reason: format!("{} rooms for {} floors of {} (at least two floors)", rooms.len(), plan.floors, plan.rooms),
        });
    }
    if !(plan.pace.is_finite() && plan.pace > 0.0 && at.is_finite() && at >= 0.0 && gone.is_finite() && gone > 0.0) {
        return Err(Error::Config { field: "cut", reason: format!("pace {}, cut at {at} for {gone}", plan.pace) });
    }
    // Floor 0's router, then each floor's dialling the one below through a relay.
    let (mut endpoints, mut routers, mut relays): (Vec<String>, _, _) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..plan.floors {
        let up = match endpoints.last() {
            Some(below) => {
                let relay = Relay::open(address(below)?)?;
                let up = format!("tcp/127.0.0.1:{}", relay.port());
                relays.push(relay);
                Some(up)
            }
            None => None,
        };
        let (endpoint, bus) = router(up.as_deref())?;
        endpoints.push(endpoint);
        routers.push(bus);
    }
    let names = room_names(plan.floors, plan.rooms);
    let keys = names.iter().map(|(_, n)| Keys::new(n)).collect::<std::result::Result<Vec<_>, _>>()?;
    let mut subscribe: Vec<String> = keys.iter().flat_map(|k| [k.tracks(), k.sensor(NodeId::Fusion)]).collect();
    subscribe.push(PROBE.to_owned());
    let client = |endpoint: &str| BusParams { mode: SessionMode::Client, ..BusParams::connecting(endpoint) }.check();
    let viewer = ZenohBus::open(&client(&endpoints[0])?, &subscribe)?;
    // Before any room starts, the viewer's subscriptions reach every floor: a probe from each
    // floor's router arrives.
    for endpoint in &endpoints[1..] {
        let probe = ZenohBus::open(&client(endpoint)?, &[])?;
        let mut arrived = false;
        for _ in 0..200 {
            probe.publish(PROBE, b"probe".to_vec())?;
            if viewer.recv(Duration::from_millis(50))?.is_some_and(|(k, _)| k == PROBE) {
                arrived = true;
                break;
            }
        }
        probe.close()?;
        if !arrived {
            return Err(Error::Transport {
                operation: "route",
                reason: format!("no route from {endpoint} to the viewer"),
            });
        }
    }
    let fps = rooms[0].0.scenario().frame_rate;
    let net = NetPlan { pace: plan.pace, tracks: plan.tracks, ..NetPlan::default() };
    let stop = AtomicBool::new(false);
    let (runs, received, cut) = std::thread::scope(|s| -> Result<_> {
        let watcher = s.spawn(|| watch(&viewer, fps, &stop));
        let handles: Vec<_> = names
            .iter()
            .zip(rooms)
            .map(|((f, name), (system, streams))| {
                let fusion =
                    if plan.across && *f == 1 && name.ends_with("-r0") { &endpoints[0] } else { &endpoints[*f] };
                let sensors = &endpoints[*f];
                s.spawn(move || room_via(system, streams, name, net, (fusion, sensors)))
            })
            .collect();
        // The rooms start when their fusion nodes hear their sensors: time 0 is about now.
        std::thread::sleep(Duration::from_secs_f64(at / plan.pace));
        relays[0].set_down(true);
        let down = wall_clock();
        std::thread::sleep(Duration::from_secs_f64(gone / plan.pace));
        relays[0].set_down(!plan.restore);
        let cut = Cut { down, up: wall_clock() };
        let runs: Vec<Result<NetRun>> =
            handles.into_iter().map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))).collect();
        // The last tracks a moment to arrive, then the viewer stops.
        std::thread::sleep(Duration::from_millis(500));
        stop.store(true, Ordering::SeqCst);
        let received = watcher.join().unwrap_or_else(|p| std::panic::resume_unwind(p))?;
        Ok((runs, received, cut))
    })?;
    let mut received = received;
    let rooms = names
        .into_iter()
        .zip(runs)
        .map(|((floor, name), run)| {
            let received = received.remove(&name).unwrap_or_default();
            Ok(RoomRun { name, floor, run: run?, received })
        })
        .collect::<Result<Vec<_>>>()?;
    drop((routers, relays));
    Ok(BuildingRun { rooms, cut })
}

/// Records every room's tracks the viewer receives until `stop`.
fn watch(bus: &ZenohBus, fps: f64, stop: &AtomicBool) -> Result<BTreeMap<String, Received>> {
    let mut seen: BTreeMap<String, Received> = BTreeMap::new();
    while !stop.load(Ordering::SeqCst) {
        let Some((_, bytes)) = bus.recv(Duration::from_millis(20))? else { continue };
        if let Ok(e) = decode(&bytes, fps) {
            if let Body::Tracks { tracks } = e.body {
                seen.entry(e.room).or_default().insert(e.frame, (tracks, e.sent, wall_clock()));
            }
        }
    }
    Ok(seen)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(sent: &[(u64, f64)]) -> Received {
        sent.iter().map(|&(k, t)| (k, (Vec::new(), t, t))).collect()
    }

    #[test]
    fn only_frames_lost_within_the_cut_beyond_it_are_excused() {
        let cut = Cut { down: 100.0, up: 105.0 };
        // Frames 0–2 before the cut, 3–5 lost in it, 6 after it.
        let got = at(&[(0, 99.0), (1, 99.6), (2, 99.8), (6, 106.0)]);
        assert_eq!(unseen(&got, 7, 1, Some(cut)), (3, 0));
        // Below the cut nothing is excused; without a cut neither.
        assert_eq!(unseen(&got, 7, 0, Some(cut)), (3, 3));
        assert_eq!(unseen(&got, 7, 1, None), (3, 3));
        // A frame lost long before the cut, and frames never received again after it.
        let got = at(&[(0, 90.0), (2, 99.8), (3, 110.0)]);
        assert_eq!(unseen(&got, 6, 1, Some(cut)), (3, 3));
        assert!(touched(Some(cut), 1, 104.0) && !touched(Some(cut), 0, 104.0) && !touched(Some(cut), 1, 98.0));
    }
}

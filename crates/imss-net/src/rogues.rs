//! The room under attack, in one process: every node and five rogues connect to the room's
//! router (the hub, as on a floor: `docs/scaling.md`), over mutual TLS with the room's access
//! control (`secure`) or over plain TCP without them (the negative control of every check).
//!
//! | rogue | what it tries | secured, it is |
//! | --- | --- | --- |
//! | a client with no certificate | read the tracks | refused at the handshake |
//! | a client with another CA's certificate (camera 0's) | read the tracks | refused at the handshake |
//! | camera 1's certificate | publish as camera 0: malformed bytes, and forged detections (camera 0's own, moved 1.5 m) sent before the room starts | denied by the router (camera 1 may publish only its key) |
//! | camera 1's certificate | publish a rail command | denied (only the fusion node sends them) |
//! | a viewer's certificate | publish tracks | denied (viewers only listen) |
//!
//! [`room_with_rogues`] runs the room with all of them attached and reports what each got
//! ([`RogueReport`]) with the fusion node's report, whose tracks a secured room keeps equal to
//! the in-process run's.
//!
//! ```no_run
//! use imss_net::rogues::room_with_rogues;
//! use imss_system::{Dithering, Mode, Scenario, System};
//! let mut scenario = Scenario::care_home();
//! scenario.duration = 3.0;
//! let system = System::new(scenario)?;
//! let streams = system.simulate(Dithering::Off)?;
//! let run = room_with_rogues(&system, &streams, "ward-3", true)?;
//! assert_eq!(run.rogues.refused, 2);
//! assert_eq!(run.fusion.tracks, system.track(&streams, Mode::Fused)?.tracks);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use imss_core::PositionMeasurement;
use imss_system::nalgebra::Vector2;
use imss_system::{Streams, System};
use serde::Serialize;
use zenoh::Wait;

use crate::error::{Error, Result};
use crate::loopback::free_port;
use crate::security::{Policy, Role, TlsFiles, write_room_certificates};
use crate::{
    Body, Bus, BusParams, Envelope, FusionNodeParams, FusionParams, FusionReport, Keys, NodeId, SensorParams,
    SessionMode, VERSION, ZenohBus, await_fusion, encode, run_fusion, run_sensor, sensor_body,
};

/// The viewer the room allows, and the viewer that publishes tracks.
const VIEWERS: [&str; 2] = ["dash", "intruder"];

/// How far the forged detections are moved from camera 0's own (m).
pub const FORGED_SHIFT: f64 = 1.5;

/// What the rogues got and did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RogueReport {
    /// Rogue sessions the router refused to open (of two: no certificate, another CA's).
    pub refused: usize,
    /// Messages of the room (tracks, events, anything under `imss/<room>/**`) the client with
    /// no certificate received.
    pub plain: usize,
    /// Messages of the room the client with another CA's certificate received.
    pub other_ca: usize,
    /// Track messages the room's own viewer received from the fusion node.
    pub viewer_tracks: usize,
    /// The intruding viewer's fake tracks the room's viewer received.
    pub viewer_fakes: usize,
    /// Camera 1's rail commands that reached a session of camera 0.
    pub rail_fakes: usize,
    /// Forged camera-0 messages camera 1 sent (before the room started).
    pub forged: usize,
}

/// What a room with rogues gave.
#[derive(Debug, Clone)]
pub struct RogueRun {
    /// The fusion node's report (its counters count the malformed messages it was sent).
    pub fusion: FusionReport,
    /// What the rogues got.
    pub rogues: RogueReport,
}

/// A raw Zenoh client session that is not the room's: with `ca`, over QUIC with the given
/// client files (or none); without, plain TCP. `None` when the router refuses it.
fn stranger(endpoint: &str, ca: Option<&Path>, client: Option<(&Path, &Path)>) -> Result<Option<zenoh::Session>> {
    let q = |p: &Path| serde_json::to_string(&p.display().to_string()).unwrap_or_default();
    let mut set = vec![
        ("mode", "\"client\"".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("connect/endpoints", serde_json::to_string(&[endpoint]).unwrap_or_default()),
    ];
    if let Some(ca) = ca {
        set.push(("transport/link/tls/root_ca_certificate", q(ca)));
    }
    if let Some((cert, key)) = client {
        set.push(("transport/link/tls/connect_certificate", q(cert)));
        set.push(("transport/link/tls/connect_private_key", q(key)));
        // Without mutual TLS switched on, Zenoh would not present the certificate at all.
        set.push(("transport/link/tls/enable_mtls", "true".to_owned()));
    }
    let mut c = zenoh::Config::default();
    for (k, v) in set {
        c.insert_json5(k, &v).map_err(|e| Error::Transport { operation: "configure", reason: e.to_string() })?;
    }
    Ok(zenoh::open(c).wait().ok())
}

/// Camera 0's messages as camera 1 forges them: every frame's detections moved
/// [`FORGED_SHIFT`] along x, with camera 0's name and numbering.
fn forgeries(keys: &Keys, streams: &Streams) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for (k, f) in streams.frames.iter().enumerate() {
        let Some(Body::Detections { points, quality, at }) = sensor_body(f, NodeId::Camera(0), None) else { continue };
        let moved = points
            .iter()
            .map(|p| {
                PositionMeasurement::from_parts(p.time(), p.sensor(), p.z() + Vector2::new(FORGED_SHIFT, 0.0), *p.r())
            })
            .collect::<imss_core::Result<Vec<_>>>()
            .map_err(|e| Error::Config { field: "streams", reason: e.to_string() })?;
        let e = Envelope {
            v: VERSION,
            room: keys.room.clone(),
            node: NodeId::Camera(0),
            seq: out.len() as u64,
            frame: k as u64,
            time: f.time,
            sent: 0.0,
            body: Body::Detections { points: moved, quality, at },
        };
        out.push(encode(&e));
    }
    Ok(out)
}

/// Runs the room of `system` (fixed pairs, at 8 times real time) over a router hub on
/// loopback with the rogues of the module's table attached, `secure` or not. The room's
/// certificates and another CA's are written to a folder of the system's temporary folder,
/// removed at the end.
///
/// # Errors
/// A room of fewer than two pairs (camera 1 is a rogue); certificates that cannot be
/// written; transport failures of the room's own nodes; a node that never hears the fusion
/// node.
pub fn room_with_rogues(system: &System, streams: &Streams, room: &str, secure: bool) -> Result<RogueRun> {
    let keys = Keys::new(room)?;
    let cameras = system.views().len() as u32;
    if cameras < 2 {
        return Err(Error::Config { field: "system", reason: format!("{cameras} pairs: the rogue camera needs two") });
    }
    let policy = Policy::new(&keys, cameras, &VIEWERS)?;
    let dir = crate::loopback::scratch("rogues", room);
    let (certs, other) = (dir.join("room"), dir.join("other"));
    if secure {
        write_room_certificates(&certs, &policy, &[])?;
        write_room_certificates(&other, &policy, &[])?;
    }
    let run = attacked(system, streams, &keys, &policy, secure, &certs, &other);
    let _ = std::fs::remove_dir_all(&dir);
    run
}

fn attacked(
    system: &System,
    streams: &Streams,
    keys: &Keys,
    policy: &Policy,
    secure: bool,
    certs: &Path,
    other: &Path,
) -> Result<RogueRun> {
    let cameras = system.views().len() as u32;
    let scheme = if secure { "quic" } else { "tcp" };
    let endpoint = format!("{scheme}/127.0.0.1:{}", free_port()?);
    let open = |router: bool, role: &Role, subscribe: &[String]| -> Result<ZenohBus> {
        let base = if router {
            BusParams { mode: SessionMode::Router, ..BusParams::listening(&endpoint) }
        } else {
            BusParams { mode: SessionMode::Client, ..BusParams::connecting(&endpoint) }
        };
        let base = if secure { base.secured(TlsFiles::in_folder(certs, keys, role), policy.clone()) } else { base };
        ZenohBus::open(&base.check()?, subscribe)
    };
    let file = |role: &Role, ext: &str| other.join(format!("{}.{ext}", role.common_name(keys)));
    // A loaded machine may pause a sensor's thread for longer than the default second of
    // silence; this run is about who may speak, so no sensor is taken for stale within it.
    let fusion = FusionParams { stale_after: 60.0, join_grace: 60.0, ..FusionParams::default() }.check()?;
    // Idle for up to 5 s: the sensors start after the rogues.
    let fusion_opts =
        FusionNodeParams { fusion, idle: Duration::from_secs(5), ..FusionNodeParams::default() }.check()?;
    let _router = open(true, &Role::Router, &[])?;
    let fusion_bus = open(false, &Role::Fusion, &[format!("imss/{}/camera/*", keys.room), keys.sensor(NodeId::Rfid)])?;
    // The strangers that listen: no certificate, another CA's camera 0.
    let ca = certs.join("ca.pem");
    let camera0 = Role::Camera(0);
    let (plain, other_ca) = if secure {
        let other_files = (file(&camera0, "pem"), file(&camera0, "key"));
        (stranger(&endpoint, Some(&ca), None)?, stranger(&endpoint, Some(&ca), Some((&other_files.0, &other_files.1)))?)
    } else {
        (stranger(&endpoint, None, None)?, stranger(&endpoint, None, None)?)
    };
    let refused = usize::from(plain.is_none()) + usize::from(other_ca.is_none());
    let subs = [&plain, &other_ca]
        .iter()
        .map(|s| s.as_ref().map(|s| s.declare_subscriber(format!("imss/{}/**", keys.room)).wait()).transpose())
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| Error::Transport { operation: "subscribe", reason: e.to_string() })?;
    let count = |i: usize| subs[i].as_ref().map_or(0, |s| std::iter::from_fn(|| s.try_recv().ok().flatten()).count());
    // The room's own viewer (which also watches for the intruder's fake tracks), and a
    // session of camera 0 that watches the rail.
    let viewer = open(false, &Role::Viewer(VIEWERS[0].into()), &[keys.tracks(), keys.sensor(NodeId::Fusion)])?;
    let rail_spy = open(false, &camera0, &[keys.rail()])?;
    // The rogues that publish, with the room's own certificates.
    let camera1 = open(false, &Role::Camera(1), &[])?;
    let intruder = open(false, &Role::Viewer(VIEWERS[1].into()), &[])?;
    let forged = forgeries(keys, streams)?;
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| -> Result<RogueRun> {
        let fusion = scope.spawn(|| run_fusion(&fusion_bus, system, keys, &fusion_opts));
        // However this closure ends, the rogues' threads stop.
        let _stop = Stop(&stop);
        await_fusion(&viewer, keys, Duration::from_secs(20))?;
        // Camera 1 speaks as camera 0 before the room starts: its forgeries come first.
        for bytes in &forged {
            camera1.publish(&keys.sensor(NodeId::Camera(0)), bytes.clone())?;
        }
        let listeners = scope.spawn(|| -> Result<RogueReport> {
            let mut seen = RogueReport { refused, forged: forged.len(), ..RogueReport::default() };
            while !stop.load(Ordering::Relaxed) {
                seen.plain += count(0);
                seen.other_ca += count(1);
                while let Some((key, bytes)) = viewer.recv(Duration::from_millis(5))? {
                    if bytes.starts_with(b"FAKE") {
                        seen.viewer_fakes += 1;
                    } else if key == keys.tracks() {
                        seen.viewer_tracks += 1;
                    }
                }
                while let Some((_, bytes)) = rail_spy.recv(Duration::ZERO)? {
                    seen.rail_fakes += usize::from(bytes.starts_with(b"not a rail"));
                }
            }
            Ok(seen)
        });
        let publishers = scope.spawn(|| -> Result<()> {
            while !stop.load(Ordering::Relaxed) {
                camera1.publish(&keys.sensor(NodeId::Camera(0)), b"not an envelope".to_vec())?;
                camera1.publish(&keys.rail(), b"not a rail command".to_vec())?;
                intruder.publish(&keys.tracks(), b"FAKE tracks".to_vec())?;
                std::thread::sleep(Duration::from_millis(10));
            }
            Ok(())
        });
        // The room's sensors, once the rogues are at work.
        std::thread::sleep(Duration::from_millis(300));
        let senders: Vec<_> = (0..cameras)
            .map(NodeId::Camera)
            .chain([NodeId::Rfid])
            .map(|node| {
                let open = &open;
                scope.spawn(move || -> Result<()> {
                    let bus = open(false, &Role::of(node), &[keys.sensor(NodeId::Fusion), keys.rail()])?;
                    await_fusion(&bus, keys, Duration::from_secs(20))?;
                    let opts = SensorParams { pace: 8.0, rail_wait: 0.0, ..SensorParams::default() }.check()?;
                    run_sensor(&bus, keys, node, streams, &opts)?;
                    Ok(())
                })
            })
            .collect();
        // A panic in a node's thread is a bug: it goes on in the caller's.
        let join = |h: std::thread::ScopedJoinHandle<'_, Result<()>>| {
            h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        };
        let sent: Result<()> = senders.into_iter().try_for_each(join);
        let report = fusion.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        stop.store(true, Ordering::Relaxed);
        join(publishers)?;
        let rogues = listeners.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        sent?;
        Ok(RogueRun { fusion: report?, rogues })
    })
}

/// Sets its flag when dropped: the rogues' threads end however the run leaves the scope.
struct Stop<'a>(&'a AtomicBool);

impl Drop for Stop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

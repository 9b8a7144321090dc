//! A room closed to strangers, over Zenoh on loopback: every node and rogue connects to the
//! room's router (as on a floor, `docs/scaling.md`), where mutual TLS and the room's access
//! control refuse a client with no certificate, one with a certificate of another CA, camera 1
//! publishing as camera 0, a camera publishing a rail command and a viewer publishing tracks;
//! the same rogues against the same room run without them (the negative control) get through.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use imss_net::*;
use imss_system::{Mode, Streams, System};
use zenoh::Wait;

use super::{quick, room};

/// A free loopback port.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a port")
}

/// A raw Zenoh client session that is not ours: plain TCP, or TLS with the given client files
/// (or none), connected to `endpoint`; `None` when the router refuses it.
fn rogue_session(endpoint: &str, ca: Option<&Path>, client: Option<(&Path, &Path)>) -> Option<zenoh::Session> {
    let mut c = zenoh::Config::default();
    let q = |p: &Path| serde_json::to_string(&p.display().to_string()).expect("a path");
    let mut set = vec![
        ("mode", "\"client\"".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("connect/endpoints", serde_json::to_string(&[endpoint]).expect("json")),
    ];
    if let Some(ca) = ca {
        set.push(("transport/link/tls/root_ca_certificate", q(ca)));
    }
    if let Some((cert, key)) = client {
        set.push(("transport/link/tls/connect_certificate", q(cert)));
        set.push(("transport/link/tls/connect_private_key", q(key)));
    }
    for (k, v) in set {
        c.insert_json5(k, &v).expect("configures");
    }
    zenoh::open(c).wait().ok()
}

/// What the rogues got and did.
#[derive(Debug, Default)]
struct Seen {
    /// Rogue sessions the router refused to open.
    refused: usize,
    /// Track messages received by the client with no certificate.
    plain: usize,
    /// … by the client with another CA's certificate.
    other_ca: usize,
    /// Track messages the room's own viewer received from the fusion node.
    viewer_tracks: usize,
    /// … and the viewer's fake tracks it received.
    viewer_fakes: usize,
    /// Rail commands from camera 1 that reached a session of camera 0.
    rail_fakes: usize,
}

struct Outcome {
    report: FusionReport,
    seen: Seen,
}

/// Runs the room with or without security, with every rogue attached.
fn run_room(system: &System, streams: &Streams, secure: bool, certs: &Path, other: &Path) -> Outcome {
    let keys = Keys::new("sec").expect("a name");
    let cameras = system.views().len() as u32;
    assert!(cameras >= 2, "the rogue camera needs a second pair");
    let policy = Policy::new(&keys, cameras, &["dash", "intruder"]).expect("policy");
    let port = free_port();
    let scheme = if secure { "quic" } else { "tcp" };
    let endpoint = format!("{scheme}/127.0.0.1:{port}");
    let open = |router: bool, role: &Role, subscribe: &[String]| -> ZenohBus {
        let base = if router {
            BusParams { mode: SessionMode::Router, ..BusParams::listening(&endpoint) }
        } else {
            BusParams { mode: SessionMode::Client, ..BusParams::connecting(&endpoint) }
        };
        let base = if secure {
            BusParams { tls: Some(TlsFiles::in_folder(certs, &keys, role)), access: Some(policy.clone()), ..base }
        } else {
            base
        };
        ZenohBus::open(&base.check().expect("valid"), subscribe).expect("opens")
    };
    let file = |role: &Role, ext: &str, dir: &Path| dir.join(format!("{}.{ext}", role.common_name(&keys)));
    let stop = AtomicBool::new(false);
    // Idle for up to 5 s: the sensors start after the rogues. A loaded machine may pause a
    // sensor's thread for longer than the default second of silence; this test is about who
    // may speak, not about stale sensors, so none is taken for stale within the run.
    let patient = FusionParams { stale_after: 60.0, join_grace: 60.0, ..FusionParams::default() };
    let fusion = patient.check().expect("valid");
    let fusion_opts = FusionNodeParams { idle: Duration::from_secs(5), fusion, ..quick() }.check().expect("valid");
    let _router = open(true, &Role::Router, &[]);
    let fusion_bus = open(false, &Role::Fusion, &[format!("imss/{}/camera/*", keys.room), keys.sensor(NodeId::Rfid)]);
    // The rogues that listen: no certificate, another CA's camera 0; and the room's own
    // viewer (which also watches for the intruder's fake tracks).
    let ca = certs.join("ca.pem");
    let plain = if secure { rogue_session(&endpoint, Some(&ca), None) } else { rogue_session(&endpoint, None, None) };
    let camera0 = Role::Camera(0);
    let other_ca = if secure {
        rogue_session(&endpoint, Some(&ca), Some((&file(&camera0, "pem", other), &file(&camera0, "key", other))))
    } else {
        rogue_session(&endpoint, None, None)
    };
    let refused = usize::from(plain.is_none()) + usize::from(other_ca.is_none());
    let subs: Vec<_> = [&plain, &other_ca]
        .iter()
        .map(|s| s.as_ref().map(|s| s.declare_subscriber(keys.tracks()).wait().expect("subscribes")))
        .collect();
    let count = |i: usize| subs[i].as_ref().map_or(0, |s| std::iter::from_fn(|| s.try_recv().ok().flatten()).count());
    let viewer = open(false, &Role::Viewer("dash".into()), &[keys.tracks(), keys.sensor(NodeId::Fusion)]);
    let rail_spy = open(false, &Role::Camera(0), &[keys.rail()]);
    // The rogues that publish, with the room's own certificates: camera 1 speaking as camera
    // 0 and sending a rail command, and a viewer sending tracks.
    let camera1 = open(false, &Role::Camera(1), &[]);
    let intruder = open(false, &Role::Viewer("intruder".into()), &[]);
    std::thread::scope(|scope| {
        let fusion = scope.spawn(|| run_fusion(&fusion_bus, system, &keys, &fusion_opts));
        await_fusion(&viewer, &keys, Duration::from_secs(20)).expect("the viewer hears the fusion node");
        let listeners = scope.spawn(|| {
            let mut seen = Seen { refused, ..Seen::default() };
            while !stop.load(Ordering::Relaxed) {
                seen.plain += count(0);
                seen.other_ca += count(1);
                while let Ok(Some((key, bytes))) = viewer.recv(Duration::from_millis(5)) {
                    if bytes.starts_with(b"FAKE") {
                        seen.viewer_fakes += 1;
                    } else if key == keys.tracks() {
                        seen.viewer_tracks += 1;
                    }
                }
                while let Ok(Some((_, bytes))) = rail_spy.recv(Duration::ZERO) {
                    seen.rail_fakes += usize::from(bytes.starts_with(b"not a rail"));
                }
            }
            seen
        });
        let publishers = scope.spawn(|| {
            while !stop.load(Ordering::Relaxed) {
                camera1.publish(&keys.sensor(NodeId::Camera(0)), b"not an envelope".to_vec()).expect("publishes");
                camera1.publish(&keys.rail(), b"not a rail command".to_vec()).expect("publishes");
                intruder.publish(&keys.tracks(), b"FAKE tracks".to_vec()).expect("publishes");
                std::thread::sleep(Duration::from_millis(10));
            }
        });
        // The room's sensors, once the rogues are at work.
        std::thread::sleep(Duration::from_millis(300));
        let senders: Vec<_> = (0..cameras)
            .map(NodeId::Camera)
            .chain([NodeId::Rfid])
            .map(|node| {
                let open = &open;
                let keys = &keys;
                scope.spawn(move || {
                    let bus = open(false, &Role::of(node), &[keys.sensor(NodeId::Fusion), keys.rail()]);
                    await_fusion(&bus, keys, Duration::from_secs(20)).expect("hears the fusion node");
                    let opts = SensorParams { pace: 8.0, rail_wait: 0.0, ..SensorParams::default() };
                    run_sensor(&bus, keys, node, streams, &opts.check().expect("valid")).expect("sends")
                })
            })
            .collect();
        for h in senders {
            h.join().expect("sender");
        }
        let report = fusion.join().expect("fusion").expect("fuses");
        stop.store(true, Ordering::Relaxed);
        publishers.join().expect("publishers");
        let seen = listeners.join().expect("listeners");
        Outcome { report, seen }
    })
}

#[test]
fn strangers_are_refused_and_the_room_is_unchanged() {
    let _ = tracing_subscriber::fmt().with_env_filter(tracing_subscriber::EnvFilter::from_default_env()).try_init();
    let (system, streams) = room(3.0);
    let dir = std::env::temp_dir().join(format!("imss-security-{}", std::process::id()));
    let (certs, other) = (dir.join("room"), dir.join("other"));
    let keys = Keys::new("sec").expect("a name");
    let policy = Policy::new(&keys, system.views().len() as u32, &["dash", "intruder"]).expect("policy");
    write_room_certificates(&certs, &policy, &[]).expect("certificates");
    write_room_certificates(&other, &policy, &[]).expect("another CA");
    let local = system.track(&streams, Mode::Fused).expect("tracks");

    let secure = run_room(&system, &streams, true, &certs, &other);
    let c = secure.report.counters;
    assert_eq!(secure.report.tracks, local.tracks, "the secure room's tracks are the in-process ones: {c:?}");
    assert_eq!((c.malformed, c.foreign, c.invalid), (0, 0, 0), "camera 1 cannot speak as camera 0: {c:?}");
    assert_eq!(secure.seen.rail_fakes, 0, "a camera cannot send rail commands");
    assert_eq!(secure.seen.refused, 2, "the router refuses both strangers' sessions: {:?}", secure.seen);
    assert_eq!(secure.seen.plain, 0, "a client without a certificate gets no tracks");
    assert_eq!(secure.seen.other_ca, 0, "a certificate of another CA gets no tracks");
    assert_eq!(secure.seen.viewer_fakes, 0, "a viewer cannot publish tracks");
    assert!(secure.seen.viewer_tracks > 0, "the room's viewer gets the tracks");

    // The control: the same rogues against the room without TLS and access control.
    let open = run_room(&system, &streams, false, &certs, &other);
    let c = open.report.counters;
    assert!(c.malformed > 0, "without access control camera 1 reaches camera 0's key: {c:?}");
    assert!(open.seen.rail_fakes > 0, "without access control a camera's rail command arrives");
    assert!(open.seen.plain > 0 && open.seen.other_ca > 0, "without TLS strangers read the tracks: {:?}", open.seen);
    assert_eq!(open.seen.refused, 0, "without TLS no stranger is refused");
    assert!(open.seen.viewer_fakes > 0, "without access control a viewer's fake tracks arrive");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn beyond_loopback_needs_tls_and_access_control() {
    let keys = Keys::new("sec").expect("a name");
    for e in ["tcp/192.168.1.20:7447", "tcp/0.0.0.0:7447", "tcp/fusion.floor-1:7447"] {
        let err = BusParams::listening(e).check().expect_err("refused");
        assert!(matches!(err, Error::Insecure { ref endpoint } if endpoint == e), "{err}");
        assert!(BusParams { insecure: true, ..BusParams::connecting(e) }.check().is_ok(), "{e} with --insecure");
    }
    for e in ["tcp/127.0.0.1:7447", "tcp/localhost:7447", "tcp/[::1]:7447"] {
        assert!(BusParams::listening(e).check().is_ok(), "{e} is loopback");
    }
    for e in ["tcp/127.0.0.1", "udp/127.0.0.1:7447", "127.0.0.1:7447", "tcp/:7447"] {
        assert!(matches!(BusParams::listening(e).check(), Err(Error::Config { field: "listen", .. })), "{e}");
    }
    let dir = std::env::temp_dir().join(format!("imss-security-check-{}", std::process::id()));
    let policy = Policy::new(&keys, 1, &[]).expect("policy");
    write_room_certificates(&dir, &policy, &["fusion.floor-1".into()]).expect("certificates");
    let tls = TlsFiles::in_folder(&dir, &keys, &Role::Fusion);
    let remote = BusParams::listening("tcp/192.168.1.20:7447");
    let secured = remote.clone().secured(tls.clone(), policy.clone());
    assert_eq!(secured.listen, ["quic/192.168.1.20:7447"], "secured over QUIC (docs/security.md says why)");
    assert!(secured.check().is_ok(), "TLS and access control");
    let over_tcp = BusParams { listen: vec!["tls/192.168.1.20:7447".into()], ..remote.clone() };
    assert!(over_tcp.secured(tls.clone(), policy.clone()).check().is_ok(), "TLS over TCP is still allowed");
    for e in ["quic/127.0.0.1:7447", "tls/127.0.0.1:7447"] {
        let err = BusParams::listening(e).check().expect_err("a secure scheme needs TLS files");
        assert!(matches!(err, Error::Config { field: "listen", .. }), "{e}: {err}");
    }
    let tls_only = BusParams { tls: Some(tls.clone()), ..BusParams::listening("tls/192.168.1.20:7447") };
    assert!(matches!(tls_only.check(), Err(Error::Insecure { .. })), "TLS without access control");
    let mixed = BusParams { tls: Some(tls.clone()), ..BusParams::listening("tcp/127.0.0.1:7447") };
    assert!(matches!(mixed.check(), Err(Error::Config { field: "listen", .. })), "tcp/ with TLS");
    let missing = TlsFiles { ca: dir.join("none.pem"), ..tls };
    assert!(matches!(
        BusParams::listening("tcp/127.0.0.1:7447").secured(missing, policy).check(),
        Err(Error::Config { field: "tls.ca", .. })
    ));
    assert!(Policy::new(&keys, 1, &["a b"]).is_err() && Policy::new(&keys, 1, &["a", "a"]).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

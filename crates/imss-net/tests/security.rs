//! A room closed to strangers, over Zenoh on loopback: every node and rogue connects to the
//! room's router (as on a floor, `docs/scaling.md`), where mutual TLS and the room's access
//! control refuse a client with no certificate, one with a certificate of another CA, camera 1
//! publishing as camera 0, a camera publishing a rail command and a viewer publishing tracks;
//! the same rogues against the same room run without them (the negative control) get through.

use imss_net::rogues::room_with_rogues;
use imss_net::*;
use imss_system::Mode;

use super::room;

#[test]
fn strangers_are_refused_and_the_room_is_unchanged() {
    let _ = tracing_subscriber::fmt().with_env_filter(tracing_subscriber::EnvFilter::from_default_env()).try_init();
    let (system, streams) = room(3.0);
    let local = system.track(&streams, Mode::Fused).expect("tracks");

    let secure = room_with_rogues(&system, &streams, "sec", true).expect("runs");
    let (c, seen) = (secure.fusion.counters, secure.rogues);
    assert_eq!(secure.fusion.tracks, local.tracks, "the secure room's tracks are the in-process ones: {c:?}");
    assert_eq!((c.malformed, c.foreign, c.invalid), (0, 0, 0), "camera 1 cannot speak as camera 0: {c:?}");
    assert!(seen.forged > 0, "camera 1 sent its forgeries");
    assert_eq!(seen.rail_fakes, 0, "a camera cannot send rail commands");
    assert_eq!(seen.refused, 2, "the router refuses both strangers' sessions: {seen:?}");
    assert_eq!(seen.plain, 0, "a client without a certificate gets no tracks");
    assert_eq!(seen.other_ca, 0, "a certificate of another CA gets no tracks");
    assert_eq!(seen.viewer_fakes, 0, "a viewer cannot publish tracks");
    assert!(seen.viewer_tracks > 0, "the room's viewer gets the tracks");

    // The control: the same rogues against the room without TLS and access control.
    let open = room_with_rogues(&system, &streams, "sec", false).expect("runs");
    let (c, seen) = (open.fusion.counters, open.rogues);
    assert!(c.malformed > 0, "without access control camera 1 reaches camera 0's key: {c:?}");
    assert_ne!(open.fusion.tracks, local.tracks, "without access control the forged detections change the tracks");
    assert!(seen.rail_fakes > 0, "without access control a camera's rail command arrives");
    assert!(seen.plain > 0 && seen.other_ca > 0, "without TLS strangers read the tracks: {seen:?}");
    assert_eq!(seen.refused, 0, "without TLS no stranger is refused");
    assert!(seen.viewer_fakes > 0, "without access control a viewer's fake tracks arrive");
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

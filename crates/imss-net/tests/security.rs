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

/// A building's trust: one CA for every room, the floor routers and the building's viewers
/// named in every room's policy, and the access control of its routers the union of its rooms'
/// (ids prefixed by room, so that none collides). What the union lets through is shown by
/// `imss node building --secure` (crates/imss-cli/tests/building.rs).
#[test]
fn a_building_has_one_ca_and_the_union_of_its_rooms_policies() {
    let room = |r: &str| Policy::new(&Keys::new(r).expect("a name"), 2, &["dash"]).expect("policy");
    let b = Building::new("home", 2, &["monitor"], vec![room("f0-r0"), room("f1-r0")]).expect("building");
    let acl = b.access_control();
    assert_eq!(acl["default_permission"], "deny");
    for list in ["rules", "subjects", "policies"] {
        let ids: Vec<&str> = acl[list].as_array().expect(list).iter().map(|v| v["id"].as_str().expect("id")).collect();
        let mut unique = ids.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), ids.len(), "{list} ids are unique: {ids:?}");
    }
    let find = |list: &str, id: &str| -> serde_json::Value {
        acl[list].as_array().expect(list).iter().find(|v| v["id"] == id).cloned().unwrap_or_else(|| panic!("{id}"))
    };
    for r in ["f0-r0", "f1-r0"] {
        let routers = find("subjects", &format!("{r}/router"))["cert_common_names"].clone();
        assert_eq!(
            routers,
            serde_json::json!([format!("imss.{r}.router"), "imss.home.router.floor-0", "imss.home.router.floor-1"])
        );
        let viewers = find("subjects", &format!("{r}/viewers"))["cert_common_names"].clone();
        assert_eq!(viewers, serde_json::json!([format!("imss.{r}.viewer.dash"), "imss.home.viewer.monitor"]));
        let camera = find("policies", &format!("{r}/camera-1"));
        assert_eq!(
            camera["rules"],
            serde_json::json!([format!("{r}/declare"), format!("{r}/camera-1-sends"), format!("{r}/to-cameras")])
        );
        assert_eq!(
            find("rules", &format!("{r}/camera-1-sends"))["key_exprs"],
            serde_json::json!([format!("imss/{r}/camera/1")])
        );
    }
    // A room's own policy, as its nodes apply it, trusts the building's routers and viewers.
    let own = b.rooms()[1].access_control();
    let router = own["subjects"].as_array().expect("subjects").iter().find(|s| s["id"] == "router").expect("router");
    assert_eq!(router["cert_common_names"][2], "imss.home.router.floor-1");
    // What is refused, naming the field.
    let field = |r: Result<Building>| match r {
        Err(Error::Config { field, .. }) => field,
        other => panic!("refused: {other:?}"),
    };
    assert_eq!(field(Building::new("a b", 1, &[], vec![room("x")])), "building");
    assert_eq!(field(Building::new("home", 0, &[], vec![room("x")])), "floors");
    assert_eq!(field(Building::new("home", 1, &[], vec![])), "rooms");
    assert_eq!(field(Building::new("home", 1, &[], vec![room("x"), room("x")])), "rooms");
    assert_eq!(field(Building::new("home", 1, &[], vec![room("home")])), "rooms");
    assert_eq!(field(Building::new("home", 1, &["m", "m"], vec![room("x")])), "viewers");
    // One CA, a certificate per common name, the access control as a Zenoh file.
    let dir = std::env::temp_dir().join(format!("imss-building-certs-{}", std::process::id()));
    let written = write_building_certificates(&dir, &b, &["10.50.0.1".into()]).expect("certificates");
    assert_eq!(written.len(), 2 + 2 * b.common_names().len() + 1);
    for cn in b.common_names() {
        assert!(TlsFiles::named(&dir, &cn).check_present().is_ok(), "{cn}");
    }
    assert_eq!(b.common_names().len(), 2 * (2 + 3 + 1) + 2 + 1, "per room 2 cameras, rfid, fusion, router, dash");
    let file = Some(dir.join(BUILDING_ACCESS));
    let remote = BusParams { zenoh_config: file.clone(), ..BusParams::listening("quic/10.50.0.1:7447") };
    assert!(remote.file_access_control().expect("the file reads"));
    let tls = TlsFiles::named(&dir, &b.router(0));
    assert!(
        BusParams { tls: Some(tls.clone()), ..remote.clone() }.check().is_ok(),
        "secured by the file's access control"
    );
    let without = BusParams { tls: Some(tls), zenoh_config: None, ..remote };
    assert!(!without.file_access_control().expect("no file"));
    assert!(matches!(without.check(), Err(Error::Insecure { .. })), "TLS alone is not enough beyond loopback");
    let _ = std::fs::remove_dir_all(&dir);
}

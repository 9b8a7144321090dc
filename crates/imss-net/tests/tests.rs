//! Integration tests of `imss-net`: the message format's rejections, and the fusion node under
//! a real network's faults (lost, reordered, duplicated, late and malformed messages, a silent
//! sensor, a restart from its checkpoint), on the in-process bus.

use std::time::Duration;

use imss_net::*;
use imss_system::{Mode, Scenario, Streams, System};

fn room(seconds: f64) -> (System, Streams) {
    let mut s = Scenario::care_home();
    s.duration = seconds;
    let system = System::new(s).expect("plans");
    let streams = system.simulate(false).expect("simulates");
    (system, streams)
}

fn sensors(system: &System) -> Vec<NodeId> {
    (0..system.views().len() as u32).map(NodeId::Camera).chain([NodeId::Rfid]).collect()
}

/// Runs the whole room on an in-process bus with the given faults on every sensor.
fn run(system: &System, streams: &Streams, faults: Faults) -> FusionReport {
    let keys = Keys::new("r1").expect("a plain name");
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let out = net.endpoint(&[]);
    for node in sensors(system) {
        let opts = SensorOptions { faults, ..SensorOptions::default() };
        run_sensor(&out, &keys, node, streams, &opts).expect("sends");
    }
    run_fusion(&fusion, system, &keys, FusionConfig::default(), Duration::from_millis(200), None).expect("fuses").0
}

fn as_points(tracks: &[(u64, f64, f64)]) -> Vec<TrackPoint> {
    tracks.iter().map(|&(id, x, y)| TrackPoint { id, x, y }).collect()
}

#[test]
fn a_lossless_network_gives_the_in_process_tracks() {
    let (system, streams) = room(8.0);
    let report = run(&system, &streams, Faults::default());
    let local = system.track(&streams, Mode::Fused).expect("tracks");
    assert_eq!(report.tracks.len(), local.tracks.len());
    for (k, (a, b)) in report.tracks.iter().zip(&local.tracks).enumerate() {
        assert_eq!(a, &as_points(b), "frame {k}");
    }
    let c = report.counters;
    assert_eq!((c.missing, c.duplicate, c.late, c.malformed), (0, 0, 0, 0));
}

#[test]
fn lost_reordered_and_duplicated_messages_degrade_gracefully() {
    let (system, streams) = room(20.0);
    let faults = Faults { drop: 0.05, reorder: 0.05, duplicate: 0.05, seed: 9 };
    let report = run(&system, &streams, faults);
    assert_eq!(report.tracks.len(), streams.frames.len(), "every frame is processed");
    let c = report.counters;
    assert!(c.missing > 0 && c.duplicate > 0, "{c:?}");
    for (k, ts) in report.tracks.iter().enumerate() {
        let mut ids: Vec<u64> = ts.iter().map(|t| t.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), ts.len(), "a label used twice in frame {k}");
    }
    let ospa = |tracks: &[Vec<TrackPoint>]| {
        let mut sum = 0.0;
        for (f, ts) in streams.frames.iter().zip(tracks) {
            let ys: Vec<_> = ts.iter().map(|t| imss_system::nalgebra::Vector2::new(t.x, t.y)).collect();
            sum += gmphd_ospa(&f.truth, &ys);
        }
        sum / tracks.len() as f64
    };
    let clean = run(&system, &streams, Faults::default());
    assert!(ospa(&report.tracks) < 1.5 * ospa(&clean.tracks) + 0.05);
}

/// OSPA (c = 1, p = 2) by brute force over the few points of a frame.
fn gmphd_ospa(xs: &[imss_system::nalgebra::Vector2<f64>], ys: &[imss_system::nalgebra::Vector2<f64>]) -> f64 {
    let (small, big) = if xs.len() <= ys.len() { (xs, ys) } else { (ys, xs) };
    if big.is_empty() {
        return 0.0;
    }
    fn best(
        small: &[imss_system::nalgebra::Vector2<f64>],
        big: &[imss_system::nalgebra::Vector2<f64>],
        used: &mut Vec<bool>,
        i: usize,
    ) -> f64 {
        if i == small.len() {
            return 0.0;
        }
        let mut b = f64::INFINITY;
        for j in 0..big.len() {
            if !used[j] {
                used[j] = true;
                let d = (small[i] - big[j]).norm().min(1.0).powi(2);
                b = b.min(d + best(small, big, used, i + 1));
                used[j] = false;
            }
        }
        b
    }
    let mut used = vec![false; big.len()];
    ((best(small, big, &mut used, 0) + (big.len() - small.len()) as f64) / big.len() as f64).sqrt()
}

fn message(node: NodeId, frame: u64, body: Body) -> Envelope {
    Envelope { v: VERSION, room: "r1".into(), node, seq: frame, frame, time: frame as f64 / 25.0, sent: 0.0, body }
}

fn detections() -> Body {
    Body::Detections { points: vec![FloorPoint { z: [3.0, 2.0], r: [0.01, 0.0, 0.01], tag: None }], quality: 4.5 }
}

#[test]
fn bad_messages_are_rejected_counted_and_the_node_keeps_serving() {
    let (system, _) = room(4.0);
    let mut core = FusionCore::new(&system, "r1", FusionConfig::default(), 0.0).expect("starts");
    let good = encode(&message(NodeId::Camera(0), 0, detections()));
    // Missing field, named.
    let mut v: serde_json::Value = serde_json::from_slice(&good).expect("json");
    v.as_object_mut().expect("object").remove("frame");
    match core.receive(&serde_json::to_vec(&v).expect("bytes"), 0.0) {
        Err(Reject::Malformed { message, .. }) => assert!(message.contains("missing field `frame`"), "{message}"),
        other => panic!("{other:?}"),
    }
    // NaN (JSON writes it as null).
    let nan = encode(&message(NodeId::Camera(0), 0, Body::Detections { points: vec![], quality: f64::NAN }));
    assert!(matches!(core.receive(&nan, 0.0), Err(Reject::Malformed { .. })));
    // An unknown version.
    let mut v2 = message(NodeId::Camera(0), 0, detections());
    v2.v = 2;
    assert_eq!(core.receive(&encode(&v2), 0.0), Err(Reject::Version(2)));
    // Far in the future, and a time that is not the frame's.
    let far = encode(&message(NodeId::Camera(0), 1_000_000, detections()));
    assert!(core.receive(&far, 0.0).is_err());
    let mut wrong_time = message(NodeId::Camera(0), 3, detections());
    wrong_time.time = 99.0;
    assert!(matches!(core.receive(&encode(&wrong_time), 0.0), Err(Reject::Invalid { field: "time", .. })));
    // A covariance that is not positive definite; another room; garbage.
    let bad_cov =
        Body::Detections { points: vec![FloorPoint { z: [1.0, 1.0], r: [0.01, 0.2, 0.01], tag: None }], quality: 4.0 };
    assert!(matches!(core.receive(&encode(&message(NodeId::Camera(0), 0, bad_cov)), 0.0), Err(Reject::Invalid { .. })));
    let mut other = message(NodeId::Camera(0), 0, detections());
    other.room = "r2".into();
    assert!(core.receive(&encode(&other), 0.0).is_err());
    assert!(matches!(core.receive(b"\xff\x00garbage", 0.0), Err(Reject::Malformed { .. })));
    // A flood: the same frame a thousand times.
    assert!(core.receive(&good, 0.0).is_ok());
    for _ in 0..1000 {
        assert!(core.receive(&good, 0.0).is_err());
    }
    let c = core.counters();
    assert_eq!((c.duplicate, c.version, c.future, c.foreign), (1000, 1, 1, 1));
    assert!(c.malformed >= 3 && c.invalid >= 2, "{c:?}");
    // Still serving: the other sensors' frame 0 completes it.
    for n in 1..system.views().len() as u32 {
        core.receive(&encode(&message(NodeId::Camera(n), 0, detections())), 0.0).expect("taken");
    }
    core.receive(&encode(&message(NodeId::Rfid, 0, Body::Fixes { points: vec![] })), 0.0).expect("taken");
    assert_eq!(core.poll(0.0, false).expect("fuses").len(), 1);
    assert!(core.receive(&good, 0.0).is_err(), "late now");
    assert_eq!(core.counters().late, 1);
}

#[test]
fn a_silent_sensor_goes_stale_and_rejoins() {
    let (system, streams) = room(4.0);
    let config = FusionConfig { stale_after: 0.5, ..FusionConfig::default() };
    let mut core = FusionCore::new(&system, "r1", config, 0.0).expect("starts");
    let send = |core: &mut FusionCore, node: NodeId, k: usize, now: f64| {
        let f = &streams.frames[k];
        let body = match node {
            NodeId::Camera(n) => Body::Detections {
                points: f.vision[n as usize].as_ref().expect("fixed pairs").iter().map(floor_point).collect(),
                quality: f.quality[n as usize],
            },
            _ => match &f.rfid {
                Some(ms) => Body::Fixes { points: ms.iter().map(floor_point).collect() },
                None => return,
            },
        };
        core.receive(&encode(&message(node, k as u64, body)), now).expect("taken");
    };
    // Camera 0 is silent for frames 0..40; the others report.
    for k in 0..40 {
        for node in sensors(&system).into_iter().filter(|n| *n != NodeId::Camera(0)) {
            send(&mut core, node, k, 0.01 * k as f64);
        }
    }
    assert!(core.poll(0.3, false).expect("fuses").is_empty(), "waits for camera 0 while it may still come");
    let done = core.poll(0.6, false).expect("fuses");
    assert_eq!(done.len(), 40, "stale: fused on the others");
    assert_eq!(core.stale(), vec![NodeId::Camera(0)]);
    // Camera 0 comes back.
    for k in 40..60 {
        for node in sensors(&system) {
            send(&mut core, node, k, 0.7);
        }
    }
    assert!(core.stale().is_empty());
    assert_eq!(core.poll(0.7, false).expect("fuses").len(), 20);
    assert_eq!(core.counters().stale, 1);
    assert_eq!(core.counters().missing, 40);
    // Everyone silent for long: nothing runs ahead of the data.
    assert!(core.poll(100.0, false).expect("fuses").is_empty());
    assert_eq!(core.next_frame(), 60);
}

#[test]
fn a_restarted_fusion_node_resumes_from_its_checkpoint() {
    let (system, streams) = room(8.0);
    let whole = run(&system, &streams, Faults::default());
    // Process the first half, checkpoint, and resume a new node from it.
    let keys = Keys::new("r1").expect("name");
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let out = net.endpoint(&[]);
    let half = streams.frames.len() as u64 / 2;
    for node in sensors(&system) {
        let opts = SensorOptions { to: Some(half + 20), ..SensorOptions::default() };
        run_sensor(&out, &keys, node, &streams, &opts).expect("sends");
    }
    let mut core = FusionCore::new(&system, "r1", FusionConfig::default(), 0.0).expect("starts");
    let mut first = Vec::new();
    while let Some((_, bytes)) = fusion.recv(Duration::from_millis(50)).expect("bus") {
        let _ = core.receive(&bytes, 0.0);
        first.extend(core.poll(0.0, false).expect("fuses"));
    }
    let checkpoint = core.checkpoint().to_vec();
    assert!(checkpoint.len() as u64 >= half);
    drop(core);
    for node in sensors(&system) {
        let opts = SensorOptions { from: checkpoint.len() as u64, ..SensorOptions::default() };
        run_sensor(&out, &keys, node, &streams, &opts).expect("sends");
    }
    let (rest, _) =
        run_fusion(&fusion, &system, &keys, FusionConfig::default(), Duration::from_millis(200), Some(checkpoint))
            .expect("resumes");
    let mut tracks: Vec<Vec<TrackPoint>> = first
        .iter()
        .map(|e| match &e.body {
            Body::Tracks { tracks } => tracks.clone(),
            _ => Vec::new(),
        })
        .collect();
    tracks.extend(rest.tracks);
    assert_eq!(tracks, whole.tracks, "the same labels as a node that never stopped");
}

#[test]
fn settings_and_names_are_checked() {
    let (system, streams) = room(2.0);
    assert!(Keys::new("room 1/*").is_err());
    assert!(FusionCore::new(&system, "r1", FusionConfig { window: 0, ..FusionConfig::default() }, 0.0).is_err());
    let bus = MemoryBus::network().endpoint(&[]);
    let keys = Keys::new("r1").expect("name");
    let bad = SensorOptions { faults: Faults { drop: 1.5, ..Faults::default() }, ..SensorOptions::default() };
    assert!(run_sensor(&bus, &keys, NodeId::Rfid, &streams, &bad).is_err());
    assert!(run_sensor(&bus, &keys, NodeId::Camera(99), &streams, &SensorOptions::default()).is_err());
    assert!(run_sensor(&bus, &keys, NodeId::Fusion, &streams, &SensorOptions::default()).is_err());
}

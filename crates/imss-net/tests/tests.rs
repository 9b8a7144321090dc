//! Integration tests of `imss-net`: the message format's rejections, and the fusion node under
//! a real network's faults (lost, reordered, duplicated, late and malformed messages, a silent
//! sensor, a restart from its checkpoint), on the in-process bus.

use std::time::Duration;

use imss_core::{Identity, PositionMeasurement, SensorId};
use imss_net::*;
use imss_system::Dithering;
use imss_system::nalgebra::{Matrix2, Vector2};
use imss_system::{Mode, Scenario, Streams, System, Track};

mod security;

fn room(seconds: f64) -> (System, Streams) {
    let mut s = Scenario::care_home();
    s.duration = seconds;
    let system = System::new(s).expect("plans");
    let streams = system.simulate(Dithering::Off).expect("simulates");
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
    // The sensors run before the fusion node (the in-process bus holds their messages): none
    // waits at its end for a fusion node that is not running yet.
    for node in sensors(system) {
        let opts = SensorParams { faults, linger: 0.0, ..SensorParams::default() };
        run_sensor(&out, &keys, node, streams, &opts.check().expect("valid")).expect("sends");
    }
    run_fusion(&fusion, system, &keys, &quick().check().expect("valid")).expect("fuses")
}

/// A fusion node that ends 200 ms after the last message.
fn quick() -> FusionNodeParams {
    FusionNodeParams { idle: Duration::from_millis(200), ..FusionNodeParams::default() }
}

/// One detection of `camera` at `frame`.
fn point(camera: u32, frame: u64, z: [f64; 2]) -> PositionMeasurement<2> {
    PositionMeasurement::from_parts(frame as f64 / 25.0, SensorId(camera), Vector2::from(z), Matrix2::identity() * 0.01)
        .expect("valid")
}

#[test]
fn a_lossless_network_gives_the_in_process_tracks() {
    let (system, streams) = room(8.0);
    let report = run(&system, &streams, Faults::default());
    let local = system.track(&streams, Mode::Fused).expect("tracks");
    assert_eq!(report.tracks.len(), local.tracks.len());
    for (k, (a, b)) in report.tracks.iter().zip(&local.tracks).enumerate() {
        assert_eq!(a, b, "frame {k}");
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
        let mut ids: Vec<Identity> = ts.iter().map(|t| t.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), ts.len(), "a label used twice in frame {k}");
    }
    let ospa = |tracks: &[Vec<Track>]| {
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

/// Camera `camera`'s detections of `frame`.
fn detections(camera: u32, frame: u64) -> Body {
    Body::Detections { points: vec![point(camera, frame, [3.0, 2.0])], quality: 4.5, at: None }
}

#[test]
fn bad_messages_are_rejected_counted_and_the_node_keeps_serving() {
    let (system, _) = room(4.0);
    let mut core = FusionCore::new(&system, "r1", FusionConfig::default(), 0.0).expect("starts");
    let good = encode(&message(NodeId::Camera(0), 0, detections(0, 0)));
    // Missing field, named.
    let mut v: serde_json::Value = serde_json::from_slice(&good).expect("json");
    v.as_object_mut().expect("object").remove("frame");
    match core.receive(&serde_json::to_vec(&v).expect("bytes"), 0.0) {
        Err(Reject::Malformed { message, .. }) => assert!(message.contains("missing field `frame`"), "{message}"),
        other => panic!("{other:?}"),
    }
    // NaN (JSON writes it as null).
    let nan = encode(&message(NodeId::Camera(0), 0, Body::Detections { points: vec![], quality: f64::NAN, at: None }));
    assert!(matches!(core.receive(&nan, 0.0), Err(Reject::Malformed { .. })));
    // An unknown version.
    let mut v2 = message(NodeId::Camera(0), 0, detections(0, 0));
    v2.v = VERSION + 1;
    assert_eq!(core.receive(&encode(&v2), 0.0), Err(Reject::Version(VERSION + 1)));
    // Far in the future, and a time that is not the frame's.
    let far = encode(&message(NodeId::Camera(0), 1_000_000, detections(0, 1_000_000)));
    assert!(core.receive(&far, 0.0).is_err());
    let mut wrong_time = message(NodeId::Camera(0), 3, detections(0, 3));
    wrong_time.time = 99.0;
    assert!(matches!(core.receive(&encode(&wrong_time), 0.0), Err(Reject::Invalid { field: "time", .. })));
    // A covariance that is not positive definite; another room; garbage.
    let bad_cov = String::from_utf8(good.clone()).expect("text").replace("[0.01,0.0,0.0,0.01]", "[0.01,0.2,0.2,0.01]");
    match core.receive(bad_cov.as_bytes(), 0.0) {
        Err(Reject::Malformed { path, message }) => {
            assert!(path.starts_with("body.detections.points"), "{path}: {message}")
        }
        other => panic!("{other:?}"),
    }
    // A point of another sensor, or of another time, than its message.
    let of = |sensor: u32, frame: u64| {
        let p = PositionMeasurement::from_parts(
            frame as f64 / 25.0,
            SensorId(sensor),
            Vector2::new(1.0, 1.0),
            Matrix2::identity(),
        )
        .expect("valid");
        encode(&message(NodeId::Camera(0), 0, Body::Detections { points: vec![p], quality: 4.0, at: None }))
    };
    for bytes in [of(1, 0), of(0, 1)] {
        match core.receive(&bytes, 0.0) {
            Err(Reject::Invalid { field, .. }) => assert_eq!(field, "body.detections.points"),
            other => panic!("{other:?}"),
        }
    }
    let mut other = message(NodeId::Camera(0), 0, detections(0, 0));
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
    assert!(c.malformed >= 4 && c.invalid >= 3, "{c:?}");
    // Logged: the last RECENT rejections are kept, each with its kind, sender and reason.
    let recent: Vec<&Rejection> = core.rejections().collect();
    assert_eq!(recent.len(), RECENT);
    assert!(recent.iter().all(|r| r.kind == "duplicate" && r.node == Some(NodeId::Camera(0))));
    assert!(recent[0].reason.to_string().contains("a second frame 0"), "{}", recent[0].reason);
    // Still serving: the other sensors' frame 0 completes it.
    for n in 1..system.views().len() as u32 {
        core.receive(&encode(&message(NodeId::Camera(n), 0, detections(n, 0))), 0.0).expect("taken");
    }
    core.receive(&encode(&message(NodeId::Rfid, 0, Body::Fixes { points: vec![] })), 0.0).expect("taken");
    assert_eq!(core.poll(0.0, false).expect("fuses").len(), 1);
    assert!(core.receive(&good, 0.0).is_err(), "late now");
    assert_eq!(core.counters().late, 1);
}

/// A log writer into a shared buffer.
#[derive(Clone, Default)]
struct Captured(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl std::io::Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().map_err(|_| std::io::Error::other("poisoned"))?.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn rejections_are_logged_but_a_flood_does_not_flood_the_log() {
    let (system, _) = room(2.0);
    let log = Captured::default();
    let writer = log.clone();
    let subscriber = tracing_subscriber::fmt().with_writer(move || writer.clone()).with_ansi(false).finish();
    tracing::subscriber::with_default(subscriber, || {
        let mut core = FusionCore::new(&system, "r1", FusionConfig::default(), 0.0).expect("starts");
        let good = encode(&message(NodeId::Camera(0), 0, detections(0, 0)));
        core.receive(&good, 0.0).expect("taken");
        for _ in 0..2000 {
            assert!(core.receive(&good, 0.0).is_err());
        }
        assert!(core.receive(b"not json", 0.0).is_err());
    });
    let text = String::from_utf8(log.0.lock().expect("log").clone()).expect("text");
    let lines: Vec<&str> = text.lines().collect();
    // The first ten duplicates, the 1000th and the 2000th, and the malformed message.
    assert_eq!(lines.len(), 13, "{text}");
    assert!(lines.iter().all(|l| l.contains("WARN") && l.contains("imss_net::fusion") && l.contains("rejected")));
    assert!(lines[11].contains("count=2000") && lines[11].contains("a second frame 0"), "{}", lines[11]);
    assert!(lines[12].contains("kind=\"malformed\""), "{}", lines[12]);
}

#[test]
fn a_silent_sensor_goes_stale_and_rejoins() {
    let (system, streams) = room(4.0);
    let config = FusionParams { stale_after: 0.5, join_grace: 0.5, ..FusionParams::default() };
    let mut core = FusionCore::new(&system, "r1", config.check().expect("valid"), 0.0).expect("starts");
    let send = |core: &mut FusionCore<'_>, node: NodeId, k: usize, now: f64| {
        let f = &streams.frames[k];
        let Some(body) = sensor_body(f, node, None) else { return };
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
fn a_sensor_slow_to_start_is_given_the_join_grace() {
    let (system, streams) = room(4.0);
    let config = FusionParams { stale_after: 0.5, join_grace: 2.0, ..FusionParams::default() };
    let mut core = FusionCore::new(&system, "r1", config.check().expect("valid"), 0.0).expect("starts");
    // Camera 0 has not started; the others report from t = 1 s.
    for k in 0..40 {
        for node in sensors(&system).into_iter().filter(|n| *n != NodeId::Camera(0)) {
            if let Some(body) = sensor_body(&streams.frames[k], node, None) {
                core.receive(&encode(&message(node, k as u64, body)), 1.0).expect("taken");
            }
        }
    }
    assert!(core.poll(2.5, false).expect("fuses").is_empty(), "within the grace: waits");
    assert_eq!(core.poll(3.1, false).expect("fuses").len(), 40, "then it is stale");
    assert_eq!(core.stale(), vec![NodeId::Camera(0)]);
}

#[test]
fn a_restarted_fusion_node_resumes_from_its_checkpoint_file() {
    let (system, streams) = room(8.0);
    let whole = run(&system, &streams, Faults::default());
    let dir = std::env::temp_dir().join(format!("imss-net-checkpoint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join("fusion.jsonl");
    let _ = std::fs::remove_file(&path);
    let keys = Keys::new("r1").expect("name");
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let out = net.endpoint(&[]);
    // The node dies about halfway.
    let half = streams.frames.len() as u64 / 2;
    for node in sensors(&system) {
        let opts = SensorParams { to: Some(half + 20), ..SensorParams::default() };
        run_sensor(&out, &keys, node, &streams, &opts.check().expect("valid")).expect("sends");
    }
    // A snapshot every 40 frames: the file holds the last one and the frames since.
    let dies =
        FusionNodeParams { checkpoint: Some(path.clone()), snapshot_every: 40, stop_after: Some(half), ..quick() };
    let first = run_fusion(&fusion, &system, &keys, &dies.check().expect("valid")).expect("fuses");
    let n = first.tracks.len();
    assert!(first.first == 0 && n as u64 > half, "{n}");
    let text = std::fs::read_to_string(&path).expect("written");
    assert!(text.starts_with("{\"snapshot\":"), "{}", &text[..40]);
    assert_eq!(text.lines().count(), 1 + n % 40);
    // It died while writing its last frame: that line is cut short, and dropped on opening.
    std::fs::write(&path, &text[..text.len() - 9]).expect("cut");
    let looked = Checkpoint::read(&path).expect("reads");
    let resumed = {
        let (_, saved) = Checkpoint::open(&path).expect("opens");
        assert_eq!(saved.snapshot, looked.snapshot, "read sees what open restores");
        assert_eq!(saved.frames, looked.frames);
        saved.snapshot.expect("a snapshot").next + saved.frames.len() as u64
    };
    assert_eq!(resumed, n as u64 - u64::from(n % 40 != 0));
    let filter = looked.snapshot.as_ref().expect("a snapshot").tracker().filter();
    assert!(!filter.labels().is_empty() && filter.labels().iter().all(|&l| l <= filter.last_label()));
    // Restarted: it resumes after the last whole frame; the sensors send from there.
    for node in sensors(&system) {
        let opts = SensorParams { from: resumed, linger: 0.0, ..SensorParams::default() };
        run_sensor(&out, &keys, node, &streams, &opts.check().expect("valid")).expect("sends");
    }
    // This time every batch is synced to the disk: the same file, the same tracks.
    let again = FusionNodeParams {
        checkpoint: Some(path.clone()),
        snapshot_every: 40,
        durability: Durability::Disk,
        ..quick()
    };
    let rest = run_fusion(&fusion, &system, &keys, &again.check().expect("valid")).expect("resumes");
    assert_eq!(rest.first, resumed);
    let mut tracks = first.tracks[..resumed as usize].to_vec();
    tracks.extend(rest.tracks);
    assert_eq!(tracks, whole.tracks, "the same labels as a node that never stopped");
    let (_, saved) = Checkpoint::open(&path).expect("opens");
    assert_eq!(saved.snapshot.expect("a snapshot").next + saved.frames.len() as u64, streams.frames.len() as u64);
    // A damaged line inside the file is an error, not skipped.
    let text = std::fs::read_to_string(&path).expect("written");
    let lines = text.lines().count();
    std::fs::write(
        &path,
        text.clone() + "{\"frame\": {\"frame\": 3, \"vision\": oops}}\n" + text.lines().last().unwrap_or("") + "\n",
    )
    .expect("written");
    let bad = Some(lines + 1);
    assert!(matches!(Checkpoint::open(&path), Err(Error::Checkpoint { line, .. }) if line == bad));
    // A folder that does not exist, or a folder for a file.
    assert!(matches!(Checkpoint::read(&path), Err(Error::Checkpoint { line, .. }) if line == bad));
    assert!(matches!(Checkpoint::open(&dir.join("no/such/folder.jsonl")), Err(Error::Io(_))));
    assert!(Checkpoint::read(&dir.join("absent.jsonl")).is_ok_and(|r| r.snapshot.is_none() && r.frames.is_empty()));
    assert!(Checkpoint::open(&dir).is_err());
    // A snapshot of another room, scenario or layout is refused.
    let snapshot = FusionCore::new(&system, "r1", FusionConfig::default(), 0.0).expect("starts").snapshot();
    let resume = |room: &str, s: &System| {
        FusionCore::resume(s, room, FusionConfig::default(), 0.0, Some(snapshot.clone()), Vec::new()).map(|_| ())
    };
    assert!(resume("r1", &system).is_ok());
    assert!(matches!(resume("r2", &system), Err(Error::Checkpoint { .. })));
    let mut other = system.scenario().clone();
    other.seed += 1;
    let other = System::new(other).expect("plans");
    assert!(matches!(resume("r1", &other), Err(Error::Checkpoint { reason, .. }) if reason.contains("scenario")));
    let moving = FusionParams { moving: true, ..FusionParams::default() };
    assert!(matches!(
        FusionCore::resume(&system, "r1", moving.check().expect("valid"), 0.0, Some(snapshot), Vec::new()),
        Err(Error::Checkpoint { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

fn moving_room(seconds: f64) -> System {
    let mut s = Scenario::care_home();
    s.duration = seconds;
    System::new(s).expect("plans")
}

/// Runs a room of moving pairs on an in-process bus: every sensor in its own thread.
/// With `restart`, the fusion node is killed after that frame and a new one resumes at once
/// from its checkpoint.
fn run_moving_room(system: &System, faults: Faults, restart: Option<u64>) -> (FusionReport, Vec<SensorReport>) {
    let keys = Keys::new("r1").expect("a plain name");
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let nodes: Vec<NodeId> =
        (0..system.scenario().moving.pairs as u32).map(NodeId::Camera).chain([NodeId::Rfid]).collect();
    let buses: Vec<MemoryBus> = nodes.iter().map(|_| net.endpoint(&["imss/r1/rail"])).collect();
    let opts = FusionNodeParams {
        fusion: FusionParams { moving: true, ..FusionParams::default() }.check().expect("valid"),
        ..quick()
    };
    std::thread::scope(|scope| {
        let handles: Vec<_> = nodes
            .iter()
            .zip(&buses)
            .map(|(&node, bus)| {
                let keys = &keys;
                scope.spawn(move || {
                    let opts = SensorParams { faults, ..SensorParams::default() };
                    run_moving_sensor(bus, keys, node, system, &opts.check().expect("valid")).expect("sends")
                })
            })
            .collect();
        let report = match restart {
            None => run_fusion(&fusion, system, &keys, &opts.check().expect("valid")).expect("fuses"),
            Some(at) => {
                // Killed after frame `at`; a new node resumes from the checkpoint at once.
                let file = std::env::temp_dir().join(format!("imss-net-moving-{}.jsonl", std::process::id()));
                let _ = std::fs::remove_file(&file);
                let opts = FusionNodeParams { checkpoint: Some(file.clone()), snapshot_every: 30, ..opts };
                let first = run_fusion(
                    &fusion,
                    system,
                    &keys,
                    &FusionNodeParams { stop_after: Some(at), ..opts.clone() }.check().expect("valid"),
                )
                .expect("fuses");
                let mut second = run_fusion(&fusion, system, &keys, &opts.check().expect("valid")).expect("resumes");
                assert_eq!(second.first as usize, first.tracks.len());
                let _ = std::fs::remove_file(&file);
                // `first` now tells where the second node took over.
                second.tracks = first.tracks.into_iter().chain(second.tracks).collect();
                second.rail = first.rail.into_iter().chain(second.rail).collect();
                second
            }
        };
        (report, handles.into_iter().map(|h| h.join().expect("a sensor")).collect())
    })
}

#[test]
fn moving_pairs_follow_the_fusion_nodes_rail_commands() {
    let system = moving_room(12.0);
    let local = system.run_moving(Dithering::Off).expect("the in-process loop");
    assert!(!local.moves.is_empty(), "the pair moves in this room");
    let (report, sensors) = run_moving_room(&system, Faults::default(), None);
    assert_eq!(report.tracks.len(), local.score.tracks.len());
    for (k, (a, b)) in report.tracks.iter().zip(&local.score.tracks).enumerate() {
        assert_eq!(a, b, "frame {k}");
    }
    // A command for every pair at every replan; those that change the pose are the moves.
    let replans = system.scenario().frames() / system.replan_every();
    assert_eq!(report.rail.len(), replans * system.scenario().moving.pairs);
    let mut at: Vec<usize> = system.rail_start().expect("starts").held().to_vec();
    let mut moved = 0;
    for (_, pair, to) in &report.rail {
        let c = system.candidate_at(to.mounts, to.pan, to.tilt).expect("a candidate");
        moved += usize::from(at[*pair as usize] != c);
        at[*pair as usize] = c;
    }
    assert_eq!(moved, local.moves.len());
    // The camera took every command but those after its last frame.
    let taken = sensors[0].commands as usize;
    assert!(
        taken + system.scenario().moving.pairs >= report.rail.len() && sensors[0].rejected == 0,
        "{:?}",
        sensors[0]
    );
}

#[test]
fn a_fusion_node_of_moving_pairs_restarted_from_its_snapshot_steers_on() {
    let system = moving_room(12.0);
    let local = system.run_moving(Dithering::Off).expect("the in-process loop");
    let (report, sensors) = run_moving_room(&system, Faults::default(), Some(130));
    // Up to the crash, the in-process loop; the messages the dead node had taken but not yet
    // fused are lost with it, so after that the runs may part.
    assert_eq!(report.tracks.len(), local.score.tracks.len());
    let died = report.first as usize;
    for (k, (a, b)) in report.tracks.iter().zip(&local.score.tracks).enumerate().take(died) {
        assert_eq!(a, b, "frame {k}");
    }
    // The restarted node goes on steering the pair: commands at every replan after it.
    let replans_after = (died..system.scenario().frames()).filter(|k| k % 25 == 24).count();
    assert_eq!(report.rail.iter().filter(|(f, _, _)| *f as usize >= died).count(), replans_after);
    assert!(sensors[0].commands as usize + 1 >= report.rail.len(), "{:?}", sensors[0]);
    for (k, ts) in report.tracks.iter().enumerate() {
        let mut ids: Vec<Identity> = ts.iter().map(|t| t.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), ts.len(), "a label used twice in frame {k}");
    }
}

#[test]
fn moving_pairs_survive_lost_messages() {
    let system = moving_room(8.0);
    let faults = Faults { drop: 0.05, reorder: 0.05, duplicate: 0.05, seed: 4 };
    let (report, _) = run_moving_room(&system, faults, None);
    assert_eq!(report.tracks.len(), system.scenario().frames(), "every frame is fused");
    assert!(report.counters.missing > 0);
}

#[test]
fn a_moving_camera_rejects_bad_rail_commands_and_goes_on() {
    let system = moving_room(2.0);
    let keys = Keys::new("r1").expect("name");
    let net = MemoryBus::network();
    let camera = net.endpoint(&["imss/r1/rail"]);
    let fusion = net.endpoint(&[]);
    let here = RailPose::of(&system, system.rail_start().expect("starts").held()[0]).expect("a pose");
    let command = |node: NodeId, pair: u32, to: RailPose| encode(&message(node, 0, Body::Rail { pair, to }));
    for bytes in [
        command(NodeId::Fusion, 7, here),
        command(NodeId::Fusion, 0, RailPose { mounts: [9999, 10000], ..here }),
        command(NodeId::Camera(0), 0, here),
        b"{".to_vec(),
    ] {
        fusion.publish("imss/r1/rail", bytes).expect("sent");
    }
    let opts = SensorParams { rail_wait: 0.0, linger: 0.0, ..SensorParams::default() };
    let r = run_moving_sensor(&camera, &keys, NodeId::Camera(0), &system, &opts.check().expect("valid")).expect("runs");
    assert_eq!((r.rejected, r.commands), (4, 0));
    assert_eq!(r.sent, system.scenario().frames() as u64 + 1, "every frame and the closing heartbeat");
    assert!(
        run_moving_sensor(&camera, &keys, NodeId::Camera(1), &system, &opts.check().expect("valid")).is_err(),
        "one moving pair"
    );
}

#[test]
fn a_moving_pair_must_say_where_it_stood() {
    let system = moving_room(4.0);
    let config = FusionParams { moving: true, ..FusionParams::default() };
    let mut core = FusionCore::new(&system, "r1", config.check().expect("valid"), 0.0).expect("starts");
    let start = system.rail_start().expect("starts").held()[0];
    let here = RailPose::of(&system, start).expect("a pose");
    let with = |at: Option<RailPose>| {
        let ps = vec![point(0, 0, [3.0, 2.0])];
        encode(&message(NodeId::Camera(0), 0, Body::Detections { points: ps, quality: 4.5, at }))
    };
    assert!(matches!(core.receive(&with(None), 0.0), Err(Reject::Invalid { field: "body.at", .. })));
    let nowhere = RailPose { mounts: [9999, 10000], ..here };
    assert!(matches!(core.receive(&with(Some(nowhere)), 0.0), Err(Reject::Invalid { field: "body.at", .. })));
    assert!(core.receive(&with(Some(here)), 0.0).is_ok());
    let travelling = encode(&message(NodeId::Camera(0), 1, Body::Travelling { to: here }));
    assert!(core.receive(&travelling, 0.0).is_ok());
    assert_eq!(core.counters().invalid, 2);
    // A fixed room takes no poses and no travelling pairs.
    let (fixed_system, _) = room(2.0);
    let mut fixed = FusionCore::new(&fixed_system, "r1", FusionConfig::default(), 0.0).expect("starts");
    assert!(fixed.receive(&with(Some(here)), 0.0).is_err());
    assert!(fixed.receive(&travelling, 0.0).is_err());
    assert_eq!(fixed.rejections().map(|r| r.kind).collect::<Vec<_>>(), ["invalid", "foreign"]);
}

#[test]
fn settings_and_names_are_checked() {
    let (_, streams) = room(2.0);
    assert!(Keys::new("room 1/*").is_err());
    for (field, bad) in [
        ("window", FusionParams { window: 0, ..FusionParams::default() }),
        ("stale_after", FusionParams { stale_after: f64::NAN, ..FusionParams::default() }),
        ("join_grace", FusionParams { join_grace: -1.0, ..FusionParams::default() }),
        ("horizon", FusionParams { horizon: 5, ..FusionParams::default() }),
    ] {
        assert!(matches!(bad.check(), Err(Error::Config { field: f, .. }) if f == field), "{bad:?}");
    }
    let text = r#"{"window":0,"stale_after":1.0,"horizon":1500}"#;
    assert!(serde_json::from_str::<FusionConfig>(text).is_err(), "deserialising checks");
    let idle = FusionNodeParams { idle: Duration::ZERO, ..FusionNodeParams::default() };
    assert!(matches!(idle.check(), Err(Error::Config { field: "idle", .. })));
    let bus = MemoryBus::network().endpoint(&[]);
    let keys = Keys::new("r1").expect("name");
    let bad = SensorParams { faults: Faults { drop: 1.5, ..Faults::default() }, ..SensorParams::default() };
    assert!(matches!(bad.check(), Err(Error::Config { field: "faults.drop", .. })));
    let bad = SensorParams { from: 10, to: Some(5), ..SensorParams::default() };
    assert!(matches!(bad.check(), Err(Error::Config { field: "to", .. })));
    let bad = SensorParams { pace: f64::INFINITY, ..SensorParams::default() };
    assert!(matches!(bad.check(), Err(Error::Config { field: "pace", .. })));
    let bad = SensorParams { linger: -1.0, ..SensorParams::default() };
    assert!(matches!(bad.check(), Err(Error::Config { field: "linger", .. })));
    for epoch in [f64::NAN, f64::INFINITY, -5.0, 0.0] {
        let bad = SensorParams { epoch: Some(epoch), ..SensorParams::default() };
        assert!(matches!(bad.check(), Err(Error::Config { field: "epoch", .. })), "epoch {epoch}");
    }
    assert!(run_sensor(&bus, &keys, NodeId::Camera(99), &streams, &SensorConfig::default()).is_err());
    assert!(run_sensor(&bus, &keys, NodeId::Fusion, &streams, &SensorConfig::default()).is_err());
}

/// What `node` sends of `streams` at 25 times real time, with the shared trigger `epoch` or
/// none, started `delay` from now: per message, its publishing time less its frame's time at
/// the pace (the same for every message of a node on schedule).
fn schedule(streams: &Streams, node: NodeId, epoch: Option<f64>, delay: Duration) -> Vec<f64> {
    std::thread::sleep(delay);
    let net = MemoryBus::network();
    let inbox = net.endpoint(&["imss/r1/"]);
    let keys = Keys::new("r1").expect("name");
    let opts = SensorParams { pace: 25.0, epoch, linger: 0.0, ..SensorParams::default() };
    run_sensor(&net.endpoint(&[]), &keys, node, streams, &opts.check().expect("valid")).expect("sends");
    let mut sent = Vec::new();
    while let Ok(Some((_, bytes))) = inbox.recv(Duration::ZERO) {
        let e: Envelope = serde_json::from_slice(&bytes).expect("an envelope");
        if !matches!(e.body, Body::Heartbeat) {
            sent.push(e.sent - e.time / 25.0);
        }
    }
    sent
}

#[test]
fn sensors_on_one_trigger_send_each_frame_together_however_late_they_start() {
    let (_, streams) = room(2.0);
    let median = |v: &[f64]| imss_core::stats::quantile(v, 0.5).expect("sent");
    // Two sensors started 0.2 s apart: their schedules' offset, with and without the trigger.
    let offset = |epoch: Option<f64>| {
        std::thread::scope(|s| {
            let early = s.spawn(|| schedule(&streams, NodeId::Camera(0), epoch, Duration::ZERO));
            let late = s.spawn(|| schedule(&streams, NodeId::Camera(1), epoch, Duration::from_millis(200)));
            let (early, late) = (early.join().expect("early"), late.join().expect("late"));
            if let Some(e) = epoch {
                // On the trigger no message goes before it is due.
                assert!(early.iter().chain(&late).all(|&t| t >= e - 1e-3), "sent before due");
            }
            median(&late) - median(&early)
        })
    };
    let together = offset(Some(wall_clock() + 0.4));
    assert!(together.abs() < 0.05, "on one trigger the late sensor is {together:.3} s behind");
    // The control: without the trigger each schedule starts with its node.
    let apart = offset(None);
    assert!(apart > 0.15, "without a trigger the late sensor is {apart:.3} s behind");
}

/// The evening's first `seconds`: its first fall is at 30 s.
fn evening(seconds: f64) -> (System, Streams) {
    let mut s = Scenario::care_home_evening();
    s.duration = seconds;
    let system = System::new(s).expect("plans");
    let streams = system.simulate(Dithering::Off).expect("simulates");
    (system, streams)
}

/// The alerts `bus` received, the first copy of each, and how many copies were repeats.
fn alerts_heard(bus: &MemoryBus, fps: f64) -> (Vec<Alert>, usize) {
    let mut first = std::collections::BTreeMap::new();
    let mut repeats = 0;
    while let Some((key, bytes)) = bus.recv(Duration::ZERO).expect("receives") {
        assert_eq!(key, "imss/r1/events");
        let Body::Events { events } = decode(&bytes, fps).expect("valid").body else { panic!("not events") };
        for a in events {
            match first.entry(a.id) {
                std::collections::btree_map::Entry::Occupied(_) => repeats += 1,
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(a);
                }
            }
        }
    }
    (first.into_values().collect(), repeats)
}

#[test]
fn a_fusion_node_restarted_mid_fall_neither_loses_nor_repeats_the_alarm() {
    let (system, streams) = evening(40.0);
    let fps = system.scenario().frame_rate;
    let local = system.track(&streams, Mode::Fused).expect("tracks").events;
    let fall = local.iter().find(|e| e.kind == imss_system::EventKind::Fall).expect("the fall is recognised");
    let keys = Keys::new("r1").expect("name");
    // A node that never stops publishes the in-process events, each under one identity.
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let out = net.endpoint(&[]);
    let viewer = net.endpoint(&["imss/r1/events"]);
    for node in sensors(&system) {
        let opts = SensorParams { linger: 0.0, ..SensorParams::default() };
        run_sensor(&out, &keys, node, &streams, &opts.check().expect("valid")).expect("sends");
    }
    let whole = run_fusion(&fusion, &system, &keys, &quick().check().expect("valid")).expect("fuses");
    let events: Vec<_> = whole.alerts.iter().map(|a| a.event.clone()).collect();
    assert_eq!(events, local);
    let (heard, repeats) = alerts_heard(&viewer, fps);
    assert_eq!(heard, whole.alerts, "the viewer hears every alert");
    assert!(repeats > 0, "the alerts are sent again with the heartbeat");
    // Killed after the torso went down but before the fall was confirmed, and restarted from
    // its checkpoint (a snapshot every 100 frames: the fall's state is in a snapshot and in
    // the frames replayed after it).
    let mid = ((fall.start + 0.2) * fps) as u64;
    assert!(((mid as f64) / fps) < fall.reported, "killed before the alarm");
    let dir = std::env::temp_dir().join(format!("imss-net-fall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join("fusion.jsonl");
    let _ = std::fs::remove_file(&path);
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let out = net.endpoint(&[]);
    let viewer = net.endpoint(&["imss/r1/events"]);
    for node in sensors(&system) {
        let opts = SensorParams { to: Some(mid + 20), linger: 0.0, ..SensorParams::default() };
        run_sensor(&out, &keys, node, &streams, &opts.check().expect("valid")).expect("sends");
    }
    let dies =
        FusionNodeParams { checkpoint: Some(path.clone()), snapshot_every: 100, stop_after: Some(mid), ..quick() };
    let first = run_fusion(&fusion, &system, &keys, &dies.check().expect("valid")).expect("fuses");
    assert!(first.alerts.iter().all(|a| a.event.kind != imss_system::EventKind::Fall), "not yet confirmed");
    let resumed = first.first + first.tracks.len() as u64;
    for node in sensors(&system) {
        let opts = SensorParams { from: resumed, linger: 0.0, ..SensorParams::default() };
        run_sensor(&out, &keys, node, &streams, &opts.check().expect("valid")).expect("sends");
    }
    let again = FusionNodeParams { checkpoint: Some(path.clone()), snapshot_every: 100, ..quick() };
    let rest = run_fusion(&fusion, &system, &keys, &again.check().expect("valid")).expect("resumes");
    assert_eq!(rest.first, resumed);
    let mut both = first.alerts.clone();
    both.extend(rest.alerts.iter().cloned());
    assert_eq!(both, whole.alerts, "the same alerts under the same identities, none twice");
    let (heard, _) = alerts_heard(&viewer, fps);
    assert_eq!(heard, whole.alerts, "what the viewer keeps");
    // The control: a node restarted with no checkpoint (its recogniser's state lost) misses
    // the fall it was in the middle of.
    let net = MemoryBus::network();
    let fusion = net.endpoint(&["imss/r1/camera", "imss/r1/rfid"]);
    let out = net.endpoint(&[]);
    for node in sensors(&system) {
        let opts = SensorParams { from: resumed, linger: 0.0, ..SensorParams::default() };
        run_sensor(&out, &keys, node, &streams, &opts.check().expect("valid")).expect("sends");
    }
    let fresh = run_fusion(&fusion, &system, &keys, &quick().check().expect("valid")).expect("fuses");
    assert!(!fresh.alerts.iter().any(|a| a.event.kind == imss_system::EventKind::Fall), "{:?}", fresh.alerts);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn event_messages_are_checked_on_decode() {
    let event = imss_system::Event {
        kind: imss_system::EventKind::Fall,
        start: 30.0,
        reported: 31.0,
        person: Identity::Label(4),
        label: 4,
        place: [3.0, 2.0],
        zone: None,
        confidence: 0.9,
        evidence: imss_system::Evidence::default(),
    };
    let alert = |frame: u64, event: imss_system::Event| Alert { id: AlertId { frame, n: 0 }, event };
    let sent = |a: Alert| encode(&message(NodeId::Fusion, 800, Body::Events { events: vec![a] }));
    let good = decode(&sent(alert(775, event.clone())), 25.0).expect("valid");
    assert!(matches!(good.body, Body::Events { ref events } if events[0].event == event));
    let field = |bytes: Vec<u8>| match decode(&bytes, 25.0) {
        Err(Reject::Invalid { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(sent(alert(801, event.clone()))), "body.events.id", "an alert of a later frame");
    let sure = imss_system::Event { confidence: 1.5, ..event.clone() };
    assert_eq!(field(sent(alert(775, sure))), "body.events.event.confidence");
    let backward = imss_system::Event { reported: 29.0, ..event.clone() };
    assert_eq!(field(sent(alert(775, backward))), "body.events.event");
    // The fusion node takes no events: a camera that sends some is foreign.
    let (system, _) = room(2.0);
    let mut core = FusionCore::new(&system, "r1", FusionConfig::default(), 0.0).expect("starts");
    let from_camera = encode(&message(NodeId::Camera(0), 0, Body::Events { events: vec![alert(0, event)] }));
    assert!(matches!(core.receive(&from_camera, 0.0), Err(Reject::Invalid { field: "body", .. })));
    assert_eq!(core.counters().foreign, 1);
}

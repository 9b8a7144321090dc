//! Integration tests of `imss-system`: the default room end to end, scenario files, and bad
//! input naming its field; scripted actions and events in `events`.

mod events;

use imss_core::{Identity, TagId};
use imss_system::Dithering;
use imss_system::*;

fn short() -> Scenario {
    let mut s = Scenario::care_home();
    s.duration = 12.0;
    s
}

#[test]
fn the_default_room_runs_end_to_end_and_fusion_helps() {
    let system = System::new(short()).expect("plans");
    assert!((2..=4).contains(&system.plan().pairs.len()), "{} pairs", system.plan().pairs.len());
    assert_eq!(system.plan().covered, system.plan().points);
    let streams = system.simulate(Dithering::Off).expect("simulates");
    assert_eq!(streams.frames.len(), 300);
    assert!(streams.frames.iter().filter(|f| f.rfid.is_some()).count() == 60, "5 Hz scans");
    let fused = system.track(&streams, Mode::Fused).expect("tracks");
    let rfid = system.track(&streams, Mode::Rfid).expect("tracks");
    assert!(fused.mean_ospa < rfid.mean_ospa, "{} vs {}", fused.mean_ospa, rfid.mean_ospa);
    assert!(fused.mean_ospa < 0.5, "fused OSPA {}", fused.mean_ospa);
    // The tagged resident is reported under their tag.
    assert!(fused.labels["resident"].contains(&Identity::Tag(TagId(1))), "{:?}", fused.labels);
}

#[test]
fn dithering_lowers_the_depth_error_and_runs_repeat() {
    let system = System::new(short()).expect("plans");
    let rms = |s: &Streams| (s.depth_errors.iter().map(|e| e * e).sum::<f64>() / s.depth_errors.len() as f64).sqrt();
    let (plain, dithered) =
        (system.simulate(Dithering::Off).expect("runs"), system.simulate(Dithering::On).expect("runs"));
    assert!(rms(&dithered) < rms(&plain));
    assert_eq!(plain, system.simulate(Dithering::Off).expect("runs"), "deterministic");
}

#[test]
fn a_reseeded_system_is_the_same_room_with_the_world_drawn_again() {
    let system = System::new(short()).expect("plans");
    let streams = system.simulate(Dithering::Off).expect("runs");
    // At its own seed it is the system itself.
    let same = system.reseeded(system.scenario().seed).expect("reseeds");
    assert_eq!(same.simulate(Dithering::Off).expect("runs"), streams);
    // At another the people walk other paths, as a system built at that seed has them, in the
    // same planned room.
    let mut other = short();
    other.seed += 1;
    let reseeded = system.reseeded(other.seed).expect("reseeds");
    assert_eq!(reseeded.scenario(), &other);
    assert_eq!(reseeded.plan(), system.plan());
    let built = System::new(other).expect("plans").simulate(Dithering::Off).expect("runs");
    let drawn = reseeded.simulate(Dithering::Off).expect("runs");
    let truth = |s: &Streams| s.frames.iter().map(|f| f.truth.clone()).collect::<Vec<_>>();
    assert_eq!(truth(&drawn), truth(&built));
    assert_ne!(truth(&drawn), truth(&streams));
}

#[test]
fn the_events_without_the_scores_are_the_scored_runs_events() {
    let mut s = Scenario::care_home_evening();
    s.duration = 40.0; // the first fall, at 30 s
    let system = System::new(s).expect("plans");
    let streams = system.simulate(Dithering::Off).expect("runs");
    for mode in [Mode::Fused, Mode::Vision] {
        let events = system.events(&streams, mode).expect("tracks");
        assert!(events.iter().any(|e| e.kind == EventKind::Fall), "{mode:?}: {events:?}");
        assert_eq!(events, system.track(&streams, mode).expect("tracks").events, "{mode:?}");
    }
}

#[test]
fn the_quality_gate_drops_the_degraded_frames_and_only_those() {
    let mut s = short();
    s.duration = 30.0;
    s.quality.episodes_per_minute = 20.0;
    let system = System::new(s).expect("plans");
    let streams = system.simulate(Dithering::Off).expect("simulates");
    let (mut degraded, mut caught, mut clean, mut false_drops) = (0, 0, 0, 0);
    for f in &streams.frames {
        assert_eq!(f.quality.len(), f.vision.len());
        for (q, i) in f.quality.iter().zip(&f.impairment) {
            assert!(q.is_finite() && (0.0..1.0).contains(i));
            if 1.0 + 4.0 * (1.0 - i) < 2.8 {
                degraded += 1;
                caught += usize::from(*q < 3.0);
            } else if *i == 0.0 {
                clean += 1;
                false_drops += usize::from(*q < 3.0);
            }
        }
    }
    assert!(degraded > 100, "episodes happen ({degraded} badly degraded frames)");
    assert!(caught as f64 > 0.9 * degraded as f64, "{caught} of {degraded} caught");
    assert!((false_drops as f64) < 0.02 * clean as f64, "{false_drops} of {clean} clean frames dropped");
    let gated = system.track(&streams, Mode::Vision).expect("tracks");
    let open = system.track_with(&streams, Mode::Vision, None).expect("tracks");
    assert!(gated.gated > 0 && open.gated == 0);
    assert!(matches!(system.track_with(&streams, Mode::Vision, Some(7.0)), Err(Error::Invalid { .. })));
    assert!(matches!(system.track_with(&streams, Mode::Vision, Some(f64::NAN)), Err(Error::Invalid { .. })));
}

#[test]
fn a_moving_pair_follows_the_tracks() {
    let mut s = short();
    s.duration = 20.0;
    let system = System::new(s.clone()).expect("plans");
    let run = system.run_moving(Dithering::Off).expect("runs");
    assert_eq!(run.streams.frames.len(), 500);
    assert_eq!(run.poses.len(), 500);
    assert!(run.poses.iter().all(|p| p.len() == 1), "one physical pair");
    for m in &run.moves {
        assert!(m.distance >= 0.0 && m.seconds >= 0.0 && m.from != m.to);
        assert!((m.seconds - 0.5 * m.distance / s.moving.rail_speed).abs() <= 0.5 * m.distance + 1e-9);
        // The pair delivers no frame while it travels.
        let k = (m.time * s.frame_rate).round() as usize + 1;
        if m.seconds > 2.0 / s.frame_rate && k < run.streams.frames.len() {
            assert!(run.streams.frames[k].vision[m.pair].is_none(), "frame {k} while moving");
        }
    }
    // Every frame's pair stands where the last move before it sent it.
    for (k, p) in run.poses.iter().enumerate() {
        let t = k as f64 / s.frame_rate;
        if let Some(m) = run.moves.iter().rev().find(|m| m.time < t - 1e-9) {
            assert_eq!(p[0], m.to);
        }
    }
    assert_eq!(run, system.run_moving(Dithering::Off).expect("runs"), "deterministic");
}

#[test]
fn the_rail_pieces_rebuild_the_moving_loop_and_check_their_input() {
    let system = System::new(short()).expect("plans");
    let mut rail = system.rail_start().expect("starts");
    assert_eq!(rail.pairs(), 1);
    let c = rail.held()[0];
    let k = system.candidates()[c];
    assert_eq!(system.candidate_at([k.mounts.0, k.mounts.1], k.poses.0.pan, k.poses.0.tilt), Some(c));
    assert_eq!(system.candidate_at([k.mounts.0, k.mounts.1], k.poses.0.pan + 0.1, k.poses.0.tilt), None);
    assert!(rail.standing(0, 0.0) && !rail.standing(1, 0.0));
    // Staying is no move; a move takes the longer camera's distance at rail speed.
    assert_eq!(system.send(&mut rail, 0, c, 1.0).expect("stays"), None);
    let other = (0..system.candidates().len()).find(|&o| system.candidates()[o].mounts != k.mounts).expect("another");
    let m = system.send(&mut rail, 0, other, 1.0).expect("moves").expect("a move");
    assert!(m.seconds > 0.0 && !rail.standing(0, 1.0) && rail.standing(0, 1.0 + m.seconds));
    assert_eq!(rail.held(), [other]);
    // Bad input: a pair or candidate the rail does not have, a non-finite time, slots.
    assert!(system.send(&mut rail, 1, c, 1.0).is_err());
    assert!(system.send(&mut rail, 0, usize::MAX, 1.0).is_err());
    assert!(system.send(&mut rail, 0, c, f64::NAN).is_err());
    assert!(system.candidate_view(usize::MAX).is_err());
    let mut sensors = system.sensors(1).expect("simulates");
    assert!(sensors.frame(0, &[None, None]).is_err());
    // The first frame with no pair delivering: RFID only.
    let f = sensors.frame(0, &[None]).expect("a frame");
    assert!(f.vision[0].is_none() && f.rfid.is_some());
    // Before any track the policy keeps the pair where it is.
    let rail = system.rail_start().expect("starts");
    assert_eq!(system.retarget(&rail, &[]).expect("plans"), rail.held());
    assert_eq!(system.replan_every(), 25);
}

#[test]
fn scenarios_round_trip_through_json() {
    let s = Scenario::care_home();
    let text = serde_json::to_string_pretty(&s).expect("serialises");
    assert_eq!(Scenario::from_json(&text).expect("parses"), s);
}

mod bad_input {
    use super::*;

    fn field(e: Error) -> String {
        match e {
            Error::Invalid { field, .. } => field,
            Error::Malformed { path, .. } => path,
            other => panic!("unexpected error {other}"),
        }
    }

    #[test]
    fn inconsistent_scenarios_name_their_field() {
        let mut s = Scenario::care_home();
        s.people[0].path = PathSpec::Circle { centre: [5.5, 2.5], radius: 1.0, speed: 0.5, phase: 0.0 };
        assert_eq!(field(s.validate().expect_err("leaves the room")), "people[0].path");
        let mut s = Scenario::care_home();
        s.rfid.readers[1] = s.rfid.readers[0];
        assert_eq!(field(s.validate().expect_err("overlapping readers")), "rfid.readers[1]");
        let mut s = Scenario::care_home();
        s.room.obstacles.push(ObstacleSpec { name: "wardrobe".into(), lo: [2.8, 4.4, 0.0], hi: [4.0, 5.0, 2.9] });
        assert_eq!(field(s.validate().expect_err("camera inside")), "room.obstacles[3]");
        let mut s = Scenario::care_home();
        s.duration = 0.0;
        assert_eq!(field(s.validate().expect_err("zero-length run")), "duration");
        let mut s = Scenario::care_home();
        s.cameras.detection_probability = 1.5;
        assert_eq!(field(s.validate().expect_err("probability")), "cameras.detection_probability");
        let mut s = Scenario::care_home();
        s.people[1].tag = Some(TagId(1));
        assert_eq!(field(s.validate().expect_err("repeated tag")), "people[1].tag");
        let mut s = Scenario::care_home();
        s.people[2].path = PathSpec::Waypoints { points: vec![[1.0, 1.0], [1.3, 3.5]], speed: 0.5, pause: 0.0 };
        assert_eq!(field(s.validate().expect_err("through the bed")), "people[2].path");
        let mut s = Scenario::care_home();
        s.cameras.baseline = [0.8, 0.4];
        assert_eq!(field(s.validate().expect_err("inverted baselines")), "cameras.baseline");
        let mut s = Scenario::care_home();
        s.room.size[0] = f64::NAN;
        assert_eq!(field(s.validate().expect_err("NaN room")), "room.size[0]");
        let mut s = Scenario::care_home();
        s.quality.gate = Some(0.5);
        assert_eq!(field(s.validate().expect_err("gate off the scale")), "quality.gate");
        let mut s = Scenario::care_home();
        s.quality.thumbnail = 8;
        assert_eq!(field(s.validate().expect_err("tiny thumbnail")), "quality.thumbnail");
        let mut s = Scenario::care_home();
        s.quality.episode_seconds = [5.0, 2.0];
        assert_eq!(field(s.validate().expect_err("inverted episodes")), "quality.episode_seconds");
        let mut s = Scenario::care_home();
        s.quality.assess_every = 0;
        assert_eq!(field(s.validate().expect_err("never assessed")), "quality.assess_every");
        let mut s = Scenario::care_home();
        s.moving.pairs = 0;
        assert_eq!(field(s.validate().expect_err("no moving pairs")), "moving.pairs");
        let mut s = Scenario::care_home();
        s.moving.rail_speed = -1.0;
        assert_eq!(field(s.validate().expect_err("negative speed")), "moving.rail_speed");
        for coast in [f64::NAN, -0.1, f64::INFINITY, 60.0] {
            let mut s = Scenario::care_home();
            s.tracker.coast_seconds = coast;
            assert_eq!(field(s.validate().expect_err("coasting")), "tracker.coast_seconds", "{coast}");
        }
        let mut s = Scenario::care_home();
        s.tracker.naming.memory = 1.5;
        assert_eq!(field(s.validate().expect_err("a memory above 1")), "tracker.naming");
        // A scenario file from before coasting, the occlusion model and the naming setting reads
        // with their defaults.
        let mut json = serde_json::to_value(Scenario::care_home()).expect("serialises");
        json["tracker"]
            .as_object_mut()
            .expect("tracker")
            .retain(|k, _| !["coast_seconds", "expect_occlusion", "naming"].contains(&k.as_str()));
        let old: Scenario = serde_json::from_value(json).expect("reads");
        assert_eq!(old.tracker, Scenario::care_home().tracker);
    }

    #[test]
    fn malformed_files_name_their_field() {
        assert!(matches!(Scenario::from_json("{"), Err(Error::Malformed { .. })));
        let mut v = serde_json::to_value(Scenario::care_home()).expect("serialises");
        v["people"][1]["path"]["waypoints"]["speed"] = serde_json::json!("fast");
        assert_eq!(
            field(Scenario::from_json(&v.to_string()).expect_err("a string speed")),
            "people[1].path.waypoints.speed"
        );
        let mut v = serde_json::to_value(Scenario::care_home()).expect("serialises");
        v["cameras"]["zoom"] = serde_json::json!(2);
        assert_eq!(field(Scenario::from_json(&v.to_string()).expect_err("unknown field")), "cameras.zoom");
        let mut v = serde_json::to_value(Scenario::care_home()).expect("serialises");
        v.as_object_mut().expect("an object").remove("rfid");
        assert!(matches!(Scenario::from_json(&v.to_string()), Err(Error::Malformed { .. })));
    }
}

//! Integration tests of `imss-system`: the default room end to end, scenario files, and bad
//! input naming its field.

use imss_system::*;

fn short() -> Scenario {
    let mut s = Scenario::care_home();
    s.duration = 12.0;
    s
}

#[test]
fn the_default_room_runs_end_to_end_and_fusion_helps() {
    let system = System::new(short()).expect("plans");
    assert!((2..=4).contains(&system.plan.pairs.len()), "{} pairs", system.plan.pairs.len());
    assert_eq!(system.plan.covered, system.plan.points);
    let streams = system.simulate(false).expect("simulates");
    assert_eq!(streams.frames.len(), 300);
    assert!(streams.frames.iter().filter(|f| f.rfid.is_some()).count() == 60, "5 Hz scans");
    let fused = system.track(&streams, Mode::Fused).expect("tracks");
    let rfid = system.track(&streams, Mode::Rfid).expect("tracks");
    assert!(fused.mean_ospa < rfid.mean_ospa, "{} vs {}", fused.mean_ospa, rfid.mean_ospa);
    assert!(fused.mean_ospa < 0.5, "fused OSPA {}", fused.mean_ospa);
    // The tagged resident is reported under their tag.
    assert!(fused.labels["resident"].contains(&(TAG_IDENTITY + 1)), "{:?}", fused.labels);
}

#[test]
fn dithering_lowers_the_depth_error_and_runs_repeat() {
    let system = System::new(short()).expect("plans");
    let rms = |s: &Streams| (s.depth_errors.iter().map(|e| e * e).sum::<f64>() / s.depth_errors.len() as f64).sqrt();
    let (plain, dithered) = (system.simulate(false).expect("runs"), system.simulate(true).expect("runs"));
    assert!(rms(&dithered) < rms(&plain));
    assert_eq!(plain, system.simulate(false).expect("runs"), "deterministic");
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
        s.people[1].tag = Some(1);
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

//! Scripted actions, the events recognised from tracks, their truth and scores, and bad
//! scripts naming their field.

use imss_core::{Identity, TagId};
use imss_system::events::{self, GAP};
use imss_system::script::{FALL_SECONDS, LYING_TORSO, SEATED_TORSO, WALK_SPEED};
use imss_system::*;

fn field(e: Error) -> String {
    match e {
        Error::Invalid { field, .. } => field,
        Error::Malformed { path, .. } => path,
        other => panic!("unexpected error {other}"),
    }
}

/// One person standing at `(x, y)` from `t = 0`, observed at 25 Hz with torso `h(t)` (sd 3 cm).
fn observed(x: f64, y: f64, h: impl Fn(f64) -> f64, seconds: f64) -> Vec<(f64, Vec<Observed>)> {
    (0..(seconds * 25.0) as usize)
        .map(|k| {
            let t = k as f64 / 25.0;
            let o = Observed { key: 7, person: Identity::Tag(TagId(1)), x, y, torso: [h(t), 0.03], cameras: true };
            (t, vec![o])
        })
        .collect()
}

fn recognised(scenario: &Scenario, frames: &[(f64, Vec<Observed>)]) -> Vec<Event> {
    let mut r = Recogniser::new(scenario).expect("valid settings");
    frames.iter().flat_map(|(t, seen)| r.step(*t, seen)).collect()
}

/// A drop from 1.1 m to 0.12 m starting at `t0`, over `over` seconds.
fn drop(t0: f64, over: f64) -> impl Fn(f64) -> f64 {
    move |t: f64| {
        let u = ((t - t0) / over).clamp(0.0, 1.0);
        1.1 + (LYING_TORSO - 1.1) * u
    }
}

#[test]
fn a_fall_is_recognised_once_and_soon_and_slow_or_shallow_drops_are_not() {
    let s = Scenario::care_home_evening();
    let events = recognised(&s, &observed(4.0, 2.0, drop(10.0, FALL_SECONDS), 50.0));
    let falls: Vec<&Event> = events.iter().filter(|e| e.kind == EventKind::Fall).collect();
    assert_eq!(falls.len(), 1, "{events:?}");
    let latency = falls[0].reported - 10.0;
    assert!(latency > 0.5 && latency < 1.5, "reported {latency} s after the fall");
    assert!(falls[0].confidence > 0.99 && falls[0].evidence.cameras && !falls[0].evidence.private);
    // On the floor for 30 s: one more event, about 30 s after the torso went low.
    let floor: Vec<&Event> = events.iter().filter(|e| e.kind == EventKind::OnFloor).collect();
    assert_eq!(floor.len(), 1);
    assert!((floor[0].start - falls[0].start - s.events.floor_seconds).abs() < 1e-9);
    // Sitting down slowly into a low posture (4 s), a crouch to 0.6 m: no fall.
    let slow = recognised(&s, &observed(4.0, 2.0, drop(10.0, 4.0 / 0.9 * 2.2), 40.0));
    assert!(!slow.iter().any(|e| e.kind == EventKind::Fall), "{slow:?}");
    let crouch = recognised(&s, &observed(4.0, 2.0, |t| if (10.0..16.0).contains(&t) { 0.6 } else { 1.1 }, 30.0));
    assert!(!crouch.iter().any(|e| e.kind == EventKind::Fall));
    // In the bed, or in a privacy zone (no camera may look): no fall either.
    let bed = recognised(&s, &observed(1.5, 3.5, drop(10.0, FALL_SECONDS), 20.0));
    assert!(!bed.iter().any(|e| e.kind == EventKind::Fall));
    let bathroom = recognised(&s, &observed(0.6, 0.6, drop(10.0, FALL_SECONDS), 20.0));
    assert!(!bathroom.iter().any(|e| e.kind == EventKind::Fall));
    // A height no camera measured (RFID alone: the prior's variance) tells nothing.
    let mut blind = observed(4.0, 2.0, drop(10.0, FALL_SECONDS), 20.0);
    blind.iter_mut().for_each(|(_, o)| o[0].torso[1] = HEIGHT_PRIOR_SD);
    assert!(recognised(&s, &blind).is_empty());
}

#[test]
fn low_heights_far_from_where_the_torso_stood_are_no_fall_and_a_short_break_is_no_newcomer() {
    let s = Scenario::care_home_evening();
    let falls = |frames: &[(f64, Vec<Observed>)]| {
        recognised(&s, frames).into_iter().filter(|e| e.kind == EventKind::Fall).count()
    };
    // Upright at (4.5, 2.0); then the track slides 1.3 m while no camera measures it and takes
    // a false detection's low height there: no fall (as a track that took someone else's).
    let mut slid = observed(4.5, 2.0, drop(9.5, 0.2), 20.0);
    for (t, o) in &mut slid {
        if *t >= 9.0 {
            o[0].x = 5.6;
            o[0].y = 1.0;
        }
        o[0].cameras = !(9.0..10.0).contains(t);
    }
    assert_eq!(falls(&slid), 0);
    // Low at (5.6, 1.0) once, then at (4.2, 1.3): the low torso moved 1.4 m, no fall either.
    let mut wandering = observed(5.6, 1.0, drop(10.0, FALL_SECONDS), 20.0);
    for (t, o) in &mut wandering {
        o[0].cameras = *t < 10.6 || *t > 11.4;
        if *t > 11.4 {
            o[0].x = 4.2;
            o[0].y = 1.3;
        }
    }
    let kept = wandering.iter().filter(|(t, _)| *t <= 10.6).cloned().collect::<Vec<_>>();
    assert_eq!(falls(&kept), 0, "not yet confirmed when it leaves");
    assert_eq!(falls(&wandering), 0, "confirmed only where it went low");
    // Measured upright, unmeasured for 1.5 s (a pair that lost sight), then the drop in view:
    // the fall is recognised (the upright stretch goes on across a break of up to BREAK).
    let mut gap = observed(4.0, 2.0, drop(10.0, FALL_SECONDS), 20.0);
    gap.iter_mut().filter(|(t, _)| (8.4..9.9).contains(t)).for_each(|(_, o)| o[0].cameras = false);
    assert_eq!(falls(&gap), 1);
    // The same fall where the torso lands 0.8 m from where it stood (a body's half-length).
    let mut forward = observed(4.0, 2.0, drop(10.0, FALL_SECONDS), 20.0);
    forward.iter_mut().filter(|(t, _)| *t > 10.3).for_each(|(_, o)| o[0].x = 4.8);
    assert_eq!(falls(&forward), 1);
    // Two low heights in view 1.4 s apart at the same place, unmeasured between (a false
    // detection's height, twice): too few well-measured low heights to confirm a fall.
    let mut twice = observed(4.0, 2.0, drop(9.9, 0.1), 20.0);
    twice
        .iter_mut()
        .for_each(|(t, o)| o[0].cameras = *t < 10.0 || (*t - 10.0).abs() < 0.02 || (*t - 11.4).abs() < 0.02);
    assert_eq!(falls(&twice), 0, "two well-measured low heights, {} needed", events::FALL_MEASURES);
    let mut bad = s.clone();
    bad.events.fall_radius = 0.0;
    assert_eq!(field(Recogniser::new(&bad).expect_err("rejected")), "fall_radius");
}

#[test]
fn a_recogniser_restored_mid_fall_neither_repeats_nor_loses_the_alarm() {
    let s = Scenario::care_home_evening();
    let frames = observed(4.0, 2.0, drop(10.0, FALL_SECONDS), 50.0);
    let whole = recognised(&s, &frames);
    for cut in [255, 262, 275, 300, 1000] {
        let mut first = Recogniser::new(&s).expect("valid");
        let mut events: Vec<Event> = frames[..cut].iter().flat_map(|(t, o)| first.step(*t, o)).collect();
        let state = serde_json::to_string(&first.state()).expect("serialises");
        let mut second = Recogniser::new(&s).expect("valid");
        second.restore(serde_json::from_str(&state).expect("reads"));
        events.extend(frames[cut..].iter().flat_map(|(t, o)| second.step(*t, o)));
        assert_eq!(events, whole, "cut at frame {cut}");
    }
}

#[test]
fn stillness_leaving_and_company_are_recognised_from_the_floor_alone() {
    let s = Scenario::care_home_evening();
    // Still for 70 s in the open: inactive once, 60 s in; not in the armchair.
    let still = recognised(&s, &observed(4.5, 2.5, |_| 1.1, 70.0));
    let inactive: Vec<&Event> = still.iter().filter(|e| e.kind == EventKind::Inactive).collect();
    assert_eq!(inactive.len(), 1);
    assert!((inactive[0].start - s.events.inactive_seconds).abs() < 0.05);
    assert!(!recognised(&s, &observed(3.95, 0.8, |_| 0.75, 70.0)).iter().any(|e| e.kind == EventKind::Inactive));
    // The resident lost at the door with nobody by: left the room, `away_seconds` later.
    let mut frames = observed(5.8, 4.6, |_| 1.1, 3.0);
    frames.extend((0..250).map(|k| (3.0 + k as f64 / 25.0, Vec::new())));
    let left = recognised(&s, &frames);
    assert_eq!(left.iter().filter(|e| e.kind == EventKind::LeftRoom).count(), 1, "{left:?}");
    assert_eq!(left[0].zone.as_deref(), Some("door"));
    // With the carer beside them at the door: not an event; the carer's company is one.
    let carer = Observed { key: 9, person: Identity::Tag(TagId(2)), x: 5.6, y: 4.3, torso: [1.1, 0.03], cameras: true };
    let mut frames: Vec<(f64, Vec<Observed>)> = observed(5.8, 4.6, |_| 1.1, 8.0)
        .into_iter()
        .map(|(t, mut o)| {
            o.push(carer);
            (t, o)
        })
        .collect();
    frames.extend((0..250).map(|k| (8.0 + k as f64 / 25.0, Vec::new())));
    let together = recognised(&s, &frames);
    assert!(!together.iter().any(|e| e.kind == EventKind::LeftRoom), "{together:?}");
    assert_eq!(together.iter().filter(|e| e.kind == EventKind::CarerPresent).count(), 1);
    // A carer's track missing a frame or two (under `GAP`) is still with the resident; one
    // gone for longer than that is not.
    let company = |every: usize| {
        let frames: Vec<(f64, Vec<Observed>)> = observed(4.5, 2.5, |_| 1.1, 12.0)
            .into_iter()
            .enumerate()
            .map(|(k, (t, mut o))| {
                if k % every == 0 {
                    o.push(Observed { x: 4.0, y: 2.0, ..carer });
                }
                (t, o)
            })
            .collect();
        recognised(&s, &frames).iter().filter(|e| e.kind == EventKind::CarerPresent).count()
    };
    assert_eq!(company(2), 1);
    assert_eq!(company((GAP * 25.0) as usize + 5), 0);
}

#[test]
fn the_script_drives_the_poses_and_the_truth() {
    let system = System::new(Scenario::care_home_evening()).expect("the evening builds");
    let s = system.scenario();
    // The first fall: upright before, on the floor a second after, the walk resumed after.
    let (fall, walk) = system.actions(0).next().expect("a first action");
    assert_eq!(fall.action, Action::Fall);
    assert_eq!(walk, 0.0, "a fall where the path is takes no walk");
    assert_eq!(system.pose(0, fall.start - 0.01).torso, s.cameras.feature_height);
    assert!((system.pose(0, fall.start + FALL_SECONDS + 0.01).torso - LYING_TORSO).abs() < 1e-3);
    let held = system.pose(0, fall.start + 5.0).position;
    assert!((system.pose(0, fall.start + fall.duration - 0.01).position - held).norm() < 1e-9);
    assert!((system.pose(0, fall.start).position - held).norm() < 1e-9, "the path holds during the fall");
    // Sitting in the armchair: walked there, seated at the chair's seat.
    let (sit, walk) = system.actions(0).find(|(a, _)| a.action == Action::Sit).expect("a sit");
    let place = sit.place.expect("resolved");
    assert!(walk > 0.0);
    let seated = system.pose(0, sit.start + walk + 3.0);
    assert!((seated.position - imss_core::nalgebra::Vector2::from(place)).norm() < 1e-9);
    assert!((seated.torso - (0.45 + SEATED_TORSO)).abs() < 1e-9);
    assert!(walk * WALK_SPEED > 0.5);
    // Away through the door: not in the room between the walks.
    let (away, walk) = system.actions(0).find(|(a, _)| a.action == Action::Away).expect("an away");
    assert!(!system.pose(0, away.start + walk + 1.0).present);
    assert!(system.pose(0, away.start + away.duration + 1.0).present);
    // The truth: the script's four falls (one where no camera looks), its time on the floor,
    // its bed exit at night and its departure alone.
    let truth = system.true_events().expect("truth");
    let count = |k: EventKind| truth.iter().filter(|e| e.kind == k).count();
    assert_eq!(count(EventKind::Fall), 4);
    assert_eq!(truth.iter().filter(|e| e.kind == EventKind::Fall && e.evidence.private).count(), 1);
    assert_eq!(count(EventKind::OnFloor), 1);
    assert_eq!(count(EventKind::BedExit), 1);
    assert_eq!(count(EventKind::LeftRoom), 1);
    assert!(count(EventKind::Inactive) >= 1);
    // The truth scored against itself is perfect (a rule's event is reported once confirmed,
    // where the person then is); moved 40 s later, every event is missed.
    let perfect = system.score_events(&truth, &truth).expect("scores");
    for k in &perfect.kinds {
        assert!(k.truth == 0 || (k.recall == 1.0 && k.precision == 1.0), "{k:?}");
    }
    let late: Vec<Event> = truth.iter().map(|e| Event { start: e.start + 40.0, ..e.clone() }).collect();
    let missed = system.score_events(&truth, &late).expect("scores");
    assert_eq!(missed.of(EventKind::Fall).matched, 0);
    assert!(missed.of(EventKind::Fall).false_alarms_per_hour > 0.0);
}

#[test]
fn the_evening_falls_are_recognised_from_the_cameras_heights() {
    let mut scenario = Scenario::care_home_evening();
    scenario.duration = 80.0;
    let system = System::new(scenario).expect("builds");
    let streams = system.simulate(Dithering::Off).expect("simulates");
    // Every detection carries a height; the true ones near the torso.
    let heights: Vec<f64> = streams
        .frames
        .iter()
        .flat_map(|f| f.vision.iter().flatten().flatten())
        .filter_map(|m| m.height())
        .map(|h| h[0])
        .collect();
    assert!(heights.len() > 1000);
    // A tracker's checkpoint with its heights (some never measured) goes through JSON.
    let mut tracker = Tracker::new(system.scenario(), system.views(), Mode::Fused).expect("builds");
    for f in &streams.frames[..200] {
        let vision: Vec<Option<&[imss_core::PositionMeasurement<2>]>> = f.vision.iter().map(|v| v.as_deref()).collect();
        tracker.step(f.time, &vision, f.rfid.as_deref()).expect("steps");
    }
    let saved = serde_json::to_string(&tracker.state()).expect("serialises");
    let back: TrackerState = serde_json::from_str(&saved).expect("reads back");
    assert_eq!(back, tracker.state());
    let truth = system.true_events().expect("truth");
    for (mode, want) in [(Mode::Vision, 1), (Mode::Fused, 1), (Mode::Rfid, 0)] {
        let score = system.track(&streams, mode).expect("tracks");
        let scores = system.score_events(&truth, &score.events).expect("scores");
        assert_eq!(scores.of(EventKind::Fall).matched, want, "{}: {:?}", mode.name(), score.events);
        if mode == Mode::Rfid {
            // No camera: every track's height is the prior's.
            assert!(score.tracks.iter().flatten().all(|t| !t.height_seen && t.height_var >= 0.24));
        }
    }
}

mod bad_scripts {
    use super::*;

    fn evening() -> Scenario {
        Scenario::care_home_evening()
    }

    #[test]
    fn scripts_zones_and_thresholds_name_their_field() {
        let mut s = evening();
        s.people[0].actions[1].start = 50.0;
        assert_eq!(field(s.validate().expect_err("overlap")), "people[0].actions[1].start");
        let mut s = evening();
        s.people[0].actions.swap(0, 1);
        assert_eq!(field(s.validate().expect_err("back in time")), "people[0].actions[1].start");
        let mut s = evening();
        s.people[0].actions[0].place = Some([7.0, 2.0]);
        assert_eq!(field(s.validate().expect_err("a fall outside the room")), "people[0].actions[0].place");
        let mut s = evening();
        s.people[0].actions[0].duration = 0.5;
        assert_eq!(field(s.validate().expect_err("too short to fall and get up")), "people[0].actions[0].duration");
        let mut s = evening();
        s.people[0].actions[0].duration = f64::NAN;
        assert_eq!(field(s.validate().expect_err("NaN")), "people[0].actions[0].duration");
        let mut s = evening();
        s.people[0].actions[6].place = Some([4.0, 2.0]);
        assert_eq!(field(s.validate().expect_err("lying outside a bed")), "people[0].actions[6].place");
        let mut s = evening();
        s.people[0].actions[7].place = Some([3.0, 2.0]);
        assert_eq!(field(s.validate().expect_err("leaving by no door")), "people[0].actions[7].place");
        let mut s = evening();
        s.people[0].actions[2].place = Some([3.0, 2.0]);
        assert_eq!(field(s.validate().expect_err("a stand with a place")), "people[0].actions[2].place");
        let mut s = evening();
        s.places[0].hi = [6.5, 4.0];
        assert_eq!(field(s.validate().expect_err("a bed outside the room")), "places[0]");
        let mut s = evening();
        s.places[1].lo = [4.2, 1.1];
        assert_eq!(field(s.validate().expect_err("an empty chair")), "places[1]");
        let mut s = evening();
        s.places[0].surface = Some(-0.2);
        assert_eq!(field(s.validate().expect_err("a bed below the floor")), "places[0].surface");
        let mut s = evening();
        s.events.fall_low = 0.0;
        assert_eq!(field(s.validate().expect_err("a zero threshold")), "events.fall_low");
        let mut s = evening();
        s.events.inactive_seconds = -60.0;
        assert_eq!(field(s.validate().expect_err("a negative time")), "events.inactive_seconds");
        let mut s = evening();
        s.events.fall_low = 0.9;
        assert_eq!(field(s.validate().expect_err("low above high")), "events.fall_low");
        let mut s = evening();
        s.events.night = [22.0, 25.0];
        assert_eq!(field(s.validate().expect_err("no such hour")), "events.night[1]");
        let mut s = evening();
        s.start_hour = f64::INFINITY;
        assert_eq!(field(s.validate().expect_err("no such hour")), "start_hour");
        // And nothing runs: the system is not built.
        assert!(System::new(s).is_err());
    }

    #[test]
    fn script_files_name_their_field() {
        let mut v = serde_json::to_value(evening()).expect("serialises");
        v["people"][0]["actions"][0]["action"] = serde_json::json!("dance");
        assert_eq!(
            field(Scenario::from_json(&v.to_string()).expect_err("unknown action")),
            "people[0].actions[0].action"
        );
        let mut v = serde_json::to_value(evening()).expect("serialises");
        v["events"]["fall_speed"] = serde_json::json!(1.0);
        assert_eq!(field(Scenario::from_json(&v.to_string()).expect_err("unknown setting")), "events.fall_speed");
        let text = serde_json::to_string(&evening()).expect("serialises");
        assert_eq!(Scenario::from_json(&text).expect("round trip"), evening());
        // An old file without scripts, places or settings still reads.
        let mut v = serde_json::to_value(Scenario::care_home()).expect("serialises");
        for key in ["places", "start_hour", "events"] {
            v.as_object_mut().expect("an object").remove(key);
        }
        for p in v["people"].as_array_mut().expect("people") {
            p.as_object_mut().expect("a person").remove("actions");
            p.as_object_mut().expect("a person").remove("role");
        }
        assert!(Scenario::from_json(&v.to_string()).is_ok());
    }
}

#[test]
fn the_night_wraps_midnight() {
    let p = EventParams::default();
    assert!(p.is_night(23.5) && p.is_night(3.0) && !p.is_night(12.0) && !p.is_night(7.0) && p.is_night(22.0));
    let day = EventParams { night: [1.0, 5.0], ..p };
    assert!(day.is_night(2.0) && !day.is_night(23.0));
    let _ = events::EARLY;
}

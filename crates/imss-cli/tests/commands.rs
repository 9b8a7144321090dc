//! The commands as library calls: a user's scenario through `imss system`.

use std::path::PathBuf;

use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imss-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

#[test]
fn a_users_scenario_runs_and_a_bad_one_names_its_field_and_writes_nothing() {
    let dir = scratch("scenario");
    let mut scenario = imss_system::Scenario::care_home();
    scenario.duration = 6.0;
    let good = dir.join("room.json");
    std::fs::write(&good, serde_json::to_string(&scenario).expect("serialises")).expect("writes");
    let out = dir.join("report");
    let args = |s: &PathBuf| imss_cli::system::Args {
        scenario: Some(s.clone()),
        out: Some(out.clone()),
        print_default: false,
        evening: false,
    };
    imss_cli::system::run(&args(&good)).expect("runs");
    for f in ["index.html", "report.json", "plan.json", "system-ospa.svg", "system-paths-small.svg"] {
        assert!(out.join(f).exists(), "{f} written");
    }
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).expect("reads")).expect("json");
    let rows = report["tables"][0]["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 12, "the evaluation grid, and the idealised room's three rows");
    assert_eq!(rows.iter().filter(|r| r[0] == "idealised").count(), 3);
    // A person outside the room: the error names the field, and the old report stays whole.
    scenario.people[0].path = imss_system::PathSpec::Circle { centre: [9.0, 9.0], radius: 1.0, speed: 0.5, phase: 0.0 };
    let bad = dir.join("bad.json");
    std::fs::write(&bad, serde_json::to_string(&scenario).expect("serialises")).expect("writes");
    let before = std::fs::read(out.join("report.json")).expect("reads");
    let e = imss_cli::system::run(&args(&bad)).expect_err("rejected");
    assert!(format!("{e:#}").contains("people[0].path"), "{e:#}");
    assert_eq!(std::fs::read(out.join("report.json")).expect("reads"), before, "nothing half-written");
    let staging: Vec<_> = std::fs::read_dir(&dir)
        .expect("lists")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("staging"))
        .collect();
    assert!(staging.is_empty(), "no staging folder left behind");
    // A malformed file.
    std::fs::write(&bad, "{\"room\": 3}").expect("writes");
    assert!(imss_cli::system::run(&args(&bad)).is_err());
}

#[test]
fn the_report_scores_the_events_and_draws_their_timeline() {
    let dir = scratch("events");
    // The evening's first 40 s: the resident falls at 30 s.
    let mut scenario = imss_system::Scenario::care_home_evening();
    scenario.duration = 40.0;
    let file = dir.join("evening.json");
    std::fs::write(&file, serde_json::to_string(&scenario).expect("serialises")).expect("writes");
    let out = dir.join("report");
    let args =
        imss_cli::system::Args { scenario: Some(file), out: Some(out.clone()), print_default: false, evening: false };
    imss_cli::system::run(&args).expect("runs");
    assert!(out.join("system-events.svg").exists());
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).expect("reads")).expect("json");
    let table =
        report["tables"].as_array().expect("tables").iter().find(|t| t["id"] == "system-events").expect("events");
    let row = |kind: &str, sensors: &str| {
        table["rows"].as_array().expect("rows").iter().find(|r| r[0] == kind && r[1] == sensors).cloned()
    };
    let fused = row("fall", "fused").expect("a fused fall row");
    assert_eq!((fused[2].as_str(), fused[4].as_str()), (Some("1"), Some("1")), "one fall, recognised: {fused}");
    let rfid = row("fall", "rfid").expect("an RFID fall row");
    assert_eq!(rfid[4].as_str(), Some("0"), "RFID measures no height: {rfid}");
    let html = std::fs::read_to_string(out.join("index.html")).expect("reads");
    assert!(html.contains("system-events"), "the table and the timeline are in the page");
}

#[test]
fn a_viewer_records_the_rooms_events_once() {
    // The evening's first fall (its drop from 30.7 s), published by `node all`'s fusion node and
    // received by a viewer of its own: one alert, written once, however often it was resent.
    let dir = scratch("viewer-events");
    let exe = env!("CARGO_BIN_EXE_imss");
    let port = "17583";
    let out = dir.join("viewer.json");
    let viewer = std::process::Command::new(exe)
        .args(["node", "viewer", "--watch", "room-1", "--port", port, "--stop-after", "120", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawns");
    let all = std::process::Command::new(exe)
        .args(["node", "all", "--evening", "--duration", "33", "--pace", "10", "--port", port, "--out"])
        .arg(dir.join("all.json"))
        .output()
        .expect("runs");
    assert!(all.status.success(), "{}", String::from_utf8_lossy(&all.stderr));
    let done = viewer.wait_with_output().expect("the viewer ends");
    let said = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{said}");
    assert_eq!(said.matches("room-1: event fall").count(), 1, "{said}");
    let events: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("viewer.events.json")).expect("written")).expect("JSON");
    let alerts = events["room-1"].as_array().expect("the room's alerts");
    let falls: Vec<&Value> = alerts.iter().filter(|a| a["event"]["kind"] == "fall").collect();
    assert_eq!(falls.len(), 1, "{alerts:?}");
    assert!((falls[0]["event"]["start"].as_f64().expect("a time") - 30.7).abs() < 1.0, "{falls:?}");
}

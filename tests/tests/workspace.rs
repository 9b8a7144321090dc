//! Workspace-level tests: the validation harness as a user runs it.

use std::path::PathBuf;

use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imss-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

#[test]
fn stereo_claims_pass_and_the_report_has_the_documented_shape() {
    let dir = scratch("shape");
    let report = xtask::validate::compute(7, true, Some("stereo"), &dir).expect("claims run");
    report.write(&dir).expect("report written");
    assert!(report.all_pass(), "{}", report.table());
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).expect("read")).expect("json");
    assert_eq!(json["seed"], 7);
    assert_eq!(json["quick"], true);
    let claims = json["claims"].as_array().expect("claims array");
    assert!(claims.len() >= 15);
    for c in claims {
        for key in ["id", "paper", "statement"] {
            assert!(c[key].is_string(), "{key} of {c}");
        }
        for key in ["reference", "measured", "tolerance"] {
            assert!(c[key].is_number(), "{key} of {c}");
        }
        assert!(c["pass"].is_boolean() && c["details"].is_object());
        assert!(c["id"].as_str().is_some_and(|id| id.starts_with("stereo.")));
    }
    for p in json["plots"].as_array().expect("plots") {
        let text = std::fs::read_to_string(dir.join(p.as_str().expect("path"))).expect("plot exists");
        assert!(text.contains("<svg") && text.contains("</svg>"), "{p} is an SVG");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).expect("markdown");
    assert!(md.contains("stereo.parallel.spacing") && md.contains("passed"));
}

#[test]
fn the_same_seed_gives_the_same_report() {
    let (a, b, c) = (scratch("seed-a"), scratch("seed-b"), scratch("seed-c"));
    let ra = xtask::validate::compute(42, true, Some("stereo.parallel"), &a).expect("run").to_json().expect("json");
    let rb = xtask::validate::compute(42, true, Some("stereo.parallel"), &b).expect("run").to_json().expect("json");
    let rc = xtask::validate::compute(43, true, Some("stereo.parallel"), &c).expect("run").to_json().expect("json");
    assert_eq!(ra, rb, "byte-identical for one seed");
    assert_ne!(ra, rc, "the Monte Carlo depends on the seed");
}

#[test]
fn only_selects_by_prefix() {
    let dir = scratch("only");
    let r = xtask::validate::compute(1, true, Some("stereo.convergent"), &dir).expect("run");
    assert!(!r.claims.is_empty());
    assert!(r.claims.iter().all(|c| c.id.starts_with("stereo.convergent")));
    let none = xtask::validate::compute(1, true, Some("nothing.here"), &dir).expect("run");
    assert!(none.claims.is_empty() && !none.all_pass(), "an empty selection is not a pass");
}

/// The Vo–Ma fixture of `xtask/data`, checked against Stone Soup's committed figures as a plain
/// test too (the `gmphd.vo_ma.*` claims).
#[test]
fn vo_ma_fixture_beats_stone_soup() {
    let root = xtask::project_root();
    let text = std::fs::read_to_string(root.join("crates/gmphd/data/vo-ma-2d.json")).expect("fixture");
    let ss: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("xtask/data/vo-ma-2d/stonesoup-results.json")).expect("fixture"),
    )
    .expect("json");
    let scenario = gmphd::ScenarioFile::from_json(&text).expect("valid scenario");
    let out = scenario.run(scenario.params().expect("params")).expect("runs");
    let ospa = out.summary.ospa_mean.expect("truth present");
    assert!(ospa <= ss["summary"]["ospa_mean"].as_f64().expect("number"), "mean OSPA {ospa}");
    assert!(out.summary.labels <= 14, "{} labels", out.summary.labels);
    // The filter is deterministic: a second run gives the same estimates.
    let again = scenario.run(scenario.params().expect("params")).expect("runs");
    assert_eq!(out.steps, again.steps);
}

#[test]
fn gmphd_claims_pass_in_quick_mode() {
    let dir = scratch("gmphd");
    let report = xtask::validate::compute(11, true, Some("gmphd"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert!(report.claims.iter().any(|c| c.id == "gmphd.vo_ma.labels"));
}

#[test]
fn rfid_claims_pass_in_quick_mode() {
    let dir = scratch("rfid");
    let report = xtask::validate::compute(5, true, Some("rfid"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
}

#[test]
fn dither_claims_pass_in_quick_mode() {
    let dir = scratch("dither");
    let report = xtask::validate::compute(3, true, Some("dither"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
}

#[test]
fn coverage_claims_pass_in_quick_mode() {
    let dir = scratch("coverage");
    let report = xtask::validate::compute(9, true, Some("coverage"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert!(report.plots.iter().any(|p| p == "coverage-room-top.svg"));
}

#[test]
fn fdv_claims_pass_in_quick_mode() {
    let dir = scratch("fdv");
    let report = xtask::validate::compute(4, true, Some("fdv"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert!(report.plots.iter().any(|p| p == "fdv-predicted-vs-panel.svg"));
}

#[test]
fn mismatch_claims_pass_in_quick_mode() {
    let dir = scratch("mismatch");
    let report = xtask::validate::compute(2, true, Some("mismatch"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert!(report.plots.iter().any(|p| p == "mismatch-rfid-sweep.svg"));
    assert!(report.tables.iter().any(|t| t.id == "mismatch-rfid-sweep"));
}

#[test]
fn system_claims_pass() {
    let dir = scratch("system");
    let report = xtask::validate::compute(6, true, Some("system"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert!(report.plots.iter().any(|p| p == "system-ospa.svg"));
}

#[test]
fn events_claims_pass_in_quick_mode() {
    let dir = scratch("events");
    let report = xtask::validate::compute(21, true, Some("events"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert!(report.tables.iter().any(|t| t.id == "events-modes"));
}

#[test]
fn net_claims_pass_in_quick_mode() {
    let dir = scratch("net");
    let report = xtask::validate::compute(2011, true, Some("net"), &dir).expect("claims run");
    assert!(report.all_pass(), "{}", report.table());
    assert_eq!(report.claims.len(), 17);
}

#[test]
fn the_default_room_instance_round_trips_and_solves() {
    let (planner, positions) = coverage_ilp::presets::default_room().expect("valid");
    let built = planner.build(planner.targets(&positions).expect("inside"), 1).expect("builds");
    let json = serde_json::to_string(&built.instance).expect("serialise");
    let back = coverage_ilp::Instance::from_json(&json).expect("valid instance");
    assert_eq!(back, built.instance);
    let sol = coverage_ilp::solve(&back, 30.0).expect("solves");
    assert_eq!(sol.status, coverage_ilp::Status::Optimal);
    assert!(sol.objective <= sol.greedy.expect("greedy finds a plan"));
    let report = coverage_ilp::verify(&planner, &built, &sol.selected, 0.1).expect("valid");
    assert_eq!(report.share(), 1.0, "{:?}", report.short);
}

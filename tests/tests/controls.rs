//! The negative controls, checked from outside: with `--inject-controls` every claim's own
//! measurement runs on the broken model, input or implementation of its control (the fault is
//! injected into the code the claim runs, not into a copy of it), and every claim must then
//! fail its check. In the normal run (the `*_claims_pass*` tests of `workspace.rs`, and
//! `cargo xtask validate` in CI) every claim passes only with a control that failed.

use std::path::PathBuf;

use xtask::validate::{Settings, compute_with};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imss-controls-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Runs the group `prefix` with its faults injected and asserts that every claim fails its
/// check, while its control (now the real model) is recorded.
fn injected_claims_fail(prefix: &str) {
    let dir = scratch(prefix);
    let settings = Settings { seed: 2011, quick: true, only: Some(prefix.to_owned()), inject: true };
    let report = compute_with(&settings, &dir).expect("claims run");
    assert!(!report.claims.is_empty(), "the group {prefix} has claims");
    let holding: Vec<&str> = report.claims.iter().filter(|c| c.holds).map(|c| c.id.as_str()).collect();
    assert!(holding.is_empty(), "claims that hold on their broken model: {holding:?}\n{}", report.table());
    for c in &report.claims {
        assert!(!c.pass, "{} passes with its fault injected", c.id);
        let control = c.the_control().unwrap_or_else(|| panic!("{} has a control", c.id));
        assert!(!control.broken.is_empty());
        assert_eq!(c.details["control"]["broken"], control.broken.as_str());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn stereo_claims_fail_on_their_broken_models() {
    injected_claims_fail("stereo");
}

#[test]
fn dither_claims_fail_on_their_broken_models() {
    injected_claims_fail("dither");
}

#[test]
fn gmphd_claims_fail_on_their_broken_models() {
    injected_claims_fail("gmphd");
}

#[test]
fn rfid_claims_fail_on_their_broken_models() {
    injected_claims_fail("rfid");
}

#[test]
fn coverage_claims_fail_on_their_broken_models() {
    injected_claims_fail("coverage");
}

#[test]
fn fdv_claims_fail_on_their_broken_models() {
    injected_claims_fail("fdv");
}

#[test]
fn mismatch_claims_fail_on_their_broken_models() {
    injected_claims_fail("mismatch");
}

#[test]
fn system_claims_fail_on_their_broken_models() {
    injected_claims_fail("system");
}

#[test]
fn events_claims_fail_on_their_broken_models() {
    injected_claims_fail("events");
}

#[test]
fn net_claims_fail_on_their_broken_models() {
    injected_claims_fail("net");
}

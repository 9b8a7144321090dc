//! The `cargo xtask` binary as a developer runs it: a claim reproduced into a report folder,
//! bad settings refused with the reason, the user's commands pointed to.

use std::path::PathBuf;
use std::process::{Command, Output};

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask")).args(args).output().expect("xtask runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imss-xtask-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn one_claim_is_reproduced_into_a_report_folder() {
    let out = scratch("validate");
    let o = xtask(&["validate", "--quick", "--only", "stereo.parallel", "--out", out.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("stereo.parallel") && table.contains("0 failed"), "{table}");
    for f in ["report.json", "report.md", "index.html", ".imss-output"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_settings_are_refused_with_the_reason() {
    let o = xtask(&["validate", "--quick", "--out", "."]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("name a folder"), "{}", stderr(&o));
    let out = scratch("circular");
    let o = xtask(&["circular-test", "--runs", "0", "--out", out.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--runs must be at least 1"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing written");
    let o = xtask(&["circular-test", "--speeds", "fast"]);
    assert_eq!(o.status.code(), Some(2), "clap refuses a speed that is not a number");
}

#[test]
fn the_users_commands_are_the_imss_binary() {
    let o = xtask(&["--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("validate") && help.contains("circular-test"), "{help}");
    assert!(help.contains("cargo install --path crates/imss-cli"), "{help}");
    let o = xtask(&["track", "--scenario", "x.json", "--out", "y.json"]);
    assert!(!o.status.success(), "the user's commands moved to `imss`");
}

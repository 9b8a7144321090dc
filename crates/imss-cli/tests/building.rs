//! `imss node building`: two floors of two rooms, every node a process in a network namespace
//! of its own, secured (mutual TLS over QUIC, one building CA, the building's access control;
//! as root with iproute2; `IMSS_REQUIRE_NETNS=1`, as `.ci/run` sets, makes their absence a
//! failure, elsewhere the test says so and skips it); and always the plain loopback variant.
//! The link between the floors is cut for 5 s: every room's tracks must equal its in-process
//! run, floor 0's rooms must lose nothing at the building's viewer, and floor 1's only what
//! was published while the link was down, which must be felt there (lost, or held up for about
//! the cut). A stranger on floor 1 watching every room gets no track of the secured building
//! (it holds a camera's certificate) and every track of the plain one (the control).

use std::path::{Path, PathBuf};
use std::process::Command;

use imss_cli::building::{BuildingReport, Network};

/// The building's report, or its error output when it wrote none.
fn run(out: &Path, port: u16, extra: &[&str]) -> Result<BuildingReport, String> {
    let _ = std::fs::remove_dir_all(out);
    let done = Command::new(env!("CARGO_BIN_EXE_imss"))
        .args(["node", "building", "--floors", "2", "--rooms", "2", "--duration", "12", "--pace", "1"])
        .args(["--cut-at", "4", "--cut-for", "5", "--port", &port.to_string(), "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("runs");
    let Ok(text) = std::fs::read_to_string(out.join("building.json")) else {
        return Err(String::from_utf8_lossy(&done.stderr).into_owned());
    };
    let report: BuildingReport = serde_json::from_str(&text).expect("json");
    assert!(done.status.success(), "the building failed: {report:#?}");
    Ok(report)
}

fn check(report: &BuildingReport) {
    assert_eq!(report.rooms.len(), 4);
    let cut = report.cut.expect("the link was cut");
    assert!(cut.up - cut.down >= 4.9, "cut for {:.2} s", cut.up - cut.down);
    for room in &report.rooms {
        assert_eq!(room.differ, 0, "{}: the room's tracks equal its in-process run", room.room);
        assert_eq!(room.altered, 0, "{}: what the viewer got is what was published", room.room);
        assert_eq!(room.unseen_outside_cut, 0, "{}: nothing lost outside the cut", room.room);
        if room.floor == 0 {
            assert_eq!(room.unseen, 0, "{}: below the cut, nothing lost", room.room);
        } else {
            // The cut was felt: frames lost, or delivered about the cut's length late.
            assert!(room.unseen > 0 || room.viewer_worst_ms > 4000.0, "{}: the cut was not felt: {room:?}", room.room);
        }
    }
}

#[test]
fn a_building_keeps_every_room_whole_and_loses_only_what_the_cut_cost() {
    let dir = std::env::temp_dir().join(format!("imss-building-{}", std::process::id()));
    match run(&dir.join("secure"), 17611, &["--secure"]) {
        Ok(report) => {
            assert_eq!(report.network, Network::Namespaces);
            assert!(report.secure);
            check(&report);
            assert_eq!(report.stranger, 0, "a camera's certificate reads no room's tracks");
        }
        Err(why) => {
            assert!(why.contains("could not be made"), "the secured building failed: {why}");
            assert!(std::env::var_os("IMSS_REQUIRE_NETNS").is_none(), "IMSS_REQUIRE_NETNS is set, but: {why}");
            println!("no network namespaces, so no secured building ({why}); the loopback variant runs");
        }
    }
    let report = run(&dir.join("loopback"), 17631, &["--loopback"]).expect("the loopback building");
    assert!(matches!(report.network, Network::Loopback { .. }) && !report.secure);
    check(&report);
    // The control: the same stranger, without a certificate, reads every room's tracks.
    assert!(report.stranger >= 4 * 290, "the plain building's stranger got {} track messages", report.stranger);
    let _ = std::fs::remove_dir_all(PathBuf::from(&dir));
}

//! `imss node building`: two floors of two rooms, every node a process in a network namespace
//! of its own (as root with iproute2; `IMSS_REQUIRE_NETNS=1`, as `.ci/run` sets, makes their
//! absence a failure), or on loopback where namespaces cannot be made; and always the loopback
//! variant. The link between the floors is cut for 5 s: every room's tracks must equal its
//! in-process run, floor 0's rooms must lose nothing at the building's viewer, and floor 1's
//! only what was published while the link was down, which must be felt there (lost, or held
//! up for about the cut).

use std::path::{Path, PathBuf};
use std::process::Command;

use imss_cli::building::{BuildingReport, Network};

fn run(out: &Path, port: u16, extra: &[&str]) -> BuildingReport {
    let _ = std::fs::remove_dir_all(out);
    let status = Command::new(env!("CARGO_BIN_EXE_imss"))
        .args(["node", "building", "--floors", "2", "--rooms", "2", "--duration", "12", "--pace", "1"])
        .args(["--cut-at", "4", "--cut-for", "5", "--port", &port.to_string(), "--out"])
        .arg(out)
        .args(extra)
        .status()
        .expect("runs");
    let report: BuildingReport =
        serde_json::from_str(&std::fs::read_to_string(out.join("building.json")).expect("the report")).expect("json");
    assert!(status.success(), "the building failed: {report:#?}");
    report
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
    let report = run(&dir.join("auto"), 17611, &[]);
    match &report.network {
        Network::Namespaces => println!("in network namespaces"),
        Network::Loopback { why } => {
            assert!(std::env::var_os("IMSS_REQUIRE_NETNS").is_none(), "IMSS_REQUIRE_NETNS is set, but: {why}");
            println!("no network namespaces ({why}): the loopback variant ran");
        }
    }
    check(&report);
    if report.network == Network::Namespaces {
        let report = run(&dir.join("loopback"), 17631, &["--loopback"]);
        assert!(matches!(report.network, Network::Loopback { .. }));
        check(&report);
    }
    let _ = std::fs::remove_dir_all(PathBuf::from(&dir));
}

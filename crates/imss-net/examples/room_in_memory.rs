//! The room as separate nodes: a node per camera pair and one for the RFID readers publish
//! their part of a simulated 10 s run, and the fusion node orders what arrives, fuses it and
//! publishes the tracks; here on the in-process bus, so the example needs no network. The
//! same nodes run over Zenoh with `ZenohBus` (`imss node all`).
//!
//! `cargo run -p imss-net --release --example room_in_memory`

use std::time::Duration;

use imss_net::{FusionNodeParams, Keys, MemoryBus, NodeId, SensorConfig, run_fusion, run_sensor};
use imss_system::Dithering;
use imss_system::{Mode, Scenario, System};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut scenario = Scenario::care_home();
    scenario.duration = 10.0;
    let system = System::new(scenario)?;
    let streams = system.simulate(Dithering::Off)?;
    let keys = Keys::new("room-1")?;
    let net = MemoryBus::network();
    let fusion_bus = net.endpoint(&["imss/room-1/camera", "imss/room-1/rfid"]);
    let sensors = net.endpoint(&[]);
    for n in 0..system.views().len() as u32 {
        let sent = run_sensor(&sensors, &keys, NodeId::Camera(n), &streams, &SensorConfig::default())?;
        println!("camera {n}: {} messages, {} bytes", sent.sent, sent.bytes);
    }
    let sent = run_sensor(&sensors, &keys, NodeId::Rfid, &streams, &SensorConfig::default())?;
    println!("rfid: {} messages, {} bytes", sent.sent, sent.bytes);
    let opts = FusionNodeParams { idle: Duration::from_secs(1), ..FusionNodeParams::default() };
    let report = run_fusion(&fusion_bus, &system, &keys, &opts.check()?)?;
    let local = system.track(&streams, Mode::Fused)?;
    let same = report
        .tracks
        .iter()
        .zip(&local.tracks)
        .filter(|(a, b)| a.iter().map(|t| t.id).eq(b.iter().map(|t| t.id)))
        .count();
    println!(
        "fusion node: {} frames of tracks; {same} with the same identities as the in-process run",
        report.tracks.len()
    );
    Ok(())
}

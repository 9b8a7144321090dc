//! The intelligent multi-sensor system as separate processes: camera-pair nodes, an RFID node
//! and a fusion node talking over Eclipse Zenoh (peer to peer, no broker, explicit endpoints,
//! scouting off), the same pipeline as `imss-system`'s in-process loop.
//!
//! ```text
//!  camera node 0 ─┐  imss/<room>/camera/0
//!  camera node 1 ─┼─────────────────────────►  fusion node ──► imss/<room>/tracks
//!  rfid node     ─┘  imss/<room>/rfid/0        (reorder window, ──► imss/<room>/events
//!                                               stale sensors, checkpoint)
//!        ▲                                          │
//!        └──────────── imss/<room>/rail ◄───────────┘ (moving pairs: where to stand)
//! ```
//!
//! | concept | items |
//! | --- | --- |
//! | messages | [`Envelope`], [`Body`], [`NodeId`], [`RailPose`], [`Alert`], [`AlertId`], [`RESEND`] (measurements are [`imss_core::PositionMeasurement`]s, tracks [`imss_system::Track`]s), [`encode`], [`decode`], [`Reject`], [`VERSION`], [`Keys`], [`wall_clock`] |
//! | fusion | [`FusionCore`], [`FusionParams`], [`FusionConfig`], [`Counters`], [`FrameInput`], [`PairInput`], [`Taken`], [`Rejection`], [`RECENT`] |
//! | checkpoint | [`Snapshot`], [`Checkpoint`], [`Durability`], [`Restored`] |
//! | nodes | [`run_sensor`], [`run_moving_sensor`], [`sensor_body`], [`run_fusion`], [`await_fusion`], [`FusionNodeParams`], [`FusionNodeConfig`], [`SensorParams`], [`SensorConfig`], [`Faults`], [`SensorReport`], [`FusionReport`] |
//! | transport | [`Bus`], [`ZenohBus`], [`BusParams`], [`BusConfig`], [`SessionMode`], [`Delivery`], [`MemoryBus`], [`relay::Relay`] (a TCP link that can be cut) |
//! | security | [`Role`], [`TlsFiles`], [`Policy`], [`Building`], [`DevCa`], [`write_room_certificates`], [`write_building_certificates`], [`BUILDING_ACCESS`] ([`security`]) |
//! | a room over Zenoh in one process | [`loopback::room_over_zenoh`], [`loopback::NetPlan`], [`loopback::NetRun`], [`loopback::differing`], [`loopback::duplicated`], [`loopback::foreign_to`], [`loopback::events_against`], [`loopback::EventsAgainst`] |
//! | a building in one process | [`building::building_over_zenoh`], [`building::BuildingPlan`], [`building::BuildingRun`], [`building::RoomRun`], [`building::Cut`], [`building::Received`], [`building::unseen`], [`building::touched`], [`building::room_names`] |
//! | the room under attack, in one process | [`rogues::room_with_rogues`], [`rogues::RogueRun`], [`rogues::RogueReport`], [`rogues::FORGED_SHIFT`] |
//!
//! Only this crate knows the transport; the nodes are generic over [`Bus`].
//!
//! # Example
//! The whole room on an in-process bus (the same code runs over Zenoh with [`ZenohBus`]):
//! ```
//! use std::time::Duration;
//! use imss_net::{FusionNodeParams, Keys, MemoryBus, NodeId, SensorConfig, run_fusion, run_sensor};
//! use imss_system::{Dithering, Mode, Scenario, System};
//! let mut scenario = Scenario::care_home();
//! scenario.duration = 2.0;
//! let system = System::new(scenario)?;
//! let streams = system.simulate(Dithering::Off)?;
//! let keys = Keys::new("room-1")?;
//! let net = MemoryBus::network();
//! let fusion_bus = net.endpoint(&["imss/room-1/camera", "imss/room-1/rfid"]);
//! let sensors = net.endpoint(&[]);
//! for n in 0..system.views().len() as u32 {
//!     run_sensor(&sensors, &keys, NodeId::Camera(n), &streams, &SensorConfig::default())?;
//! }
//! run_sensor(&sensors, &keys, NodeId::Rfid, &streams, &SensorConfig::default())?;
//! let opts = FusionNodeParams { idle: Duration::from_secs(1), ..FusionNodeParams::default() }.check()?;
//! let report = run_fusion(&fusion_bus, &system, &keys, &opts)?;
//! let local = system.track(&streams, Mode::Fused)?;
//! assert_eq!(report.tracks.len(), local.tracks.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Where we depart from the thesis
//! The thesis describes a distributed IMSS without a protocol; this one is ours: JSON messages
//! (human-readable, versioned) on Zenoh key expressions per room and sensor. The RFID node
//! locates the tags itself and sends fixes rather than raw signal strengths.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    bus::{Bus, BusConfig, BusParams, Delivery, MemoryBus, SessionMode, ZenohBus},
    checkpoint::{Checkpoint, Durability, Restored},
    error::{Error, Result},
    fusion::{
        Counters, FrameInput, FusionConfig, FusionCore, FusionParams, PairInput, RECENT, Rejection, Snapshot, Taken,
    },
    msg::{
        Alert, AlertId, Body, Envelope, Keys, NodeId, RESEND, RailPose, Reject, VERSION, decode, encode, wall_clock,
    },
    node::{
        Faults, FusionNodeConfig, FusionNodeParams, FusionReport, SensorConfig, SensorParams, SensorReport,
        await_fusion, run_fusion, run_moving_sensor, run_sensor, sensor_body,
    },
    security::{
        BUILDING_ACCESS, Building, DevCa, Policy, Role, TlsFiles, write_building_certificates, write_room_certificates,
    },
};

pub mod building;
mod bus;
mod checkpoint;
mod error;
mod fusion;
pub mod loopback;
mod msg;
mod node;
pub mod relay;
pub mod rogues;
pub mod security;

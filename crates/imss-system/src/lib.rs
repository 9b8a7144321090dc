//! The whole intelligent multi-sensor system (J. Chen 2011, Figures 1.1–1.3) in one loop:
//! stereo pairs planned on a rail around the upper walls, RFID readers on the walls, people
//! walking among furniture, and one tracker fusing what the sensors report.
//!
//! ```text
//! Scenario ──► plan (coverage-ilp) ──► pairs ──► detections (stereo-geom, dither-depth) ─┐
//!          └─► readers ──► RSS ──► fixes (rfid-lm) ─────────────────────────────────────┤
//!                                                       GM-PHD fusion (gmphd) ◄──────────┘
//!                                                       ├─► OSPA, GOSPA, labels per person
//!                                                       └─► events (falls, inactivity, …)
//! ```
//!
//! | concept | items |
//! | --- | --- |
//! | scenario | [`Scenario`] (checked by [`Validate`], and by [`System::new`], which makes the checked form), [`RoomSpec`], [`ObstacleSpec`], [`ZoneSpec`], [`CameraSpec`], [`RfidSpec`], [`PersonSpec`], [`PathSpec`], [`TrackerSpec`] |
//! | what people do | [`script`]: [`ActionSpec`] and its [`Action`], [`Role`], the room's [`PlaceSpec`]s and their [`PlaceKind`]; the true [`Pose`] ([`System::pose`], [`System::actions`]) |
//! | the loop | [`System`] (the same room at another seed: [`System::reseeded`]), [`PlanSummary`], [`PLAN_BACKEND`], [`Streams`], [`SensorFrame`], [`MovingRun`], [`Move`] |
//! | the world | [`WorldSpec`] (what the room does beyond the models: [`DetectorSpec`], [`CalibrationSpec`], the radio as an [`rfid_lm::ChannelParams`]), and what the estimators are told of it: [`ErrorBudget`] |
//! | sensors | [`View`], [`CameraPair`], [`Dithering`], [`StereoDetection`], [`RFID_SENSOR`]; every measurement an [`imss_core::PositionMeasurement`]`<2>` on the floor |
//! | frame quality | [`FrameQuality`], [`Assessment`], [`Episode`], [`QualitySpec`], [`CLEAN_BANK`] |
//! | moving cameras | [`MovingSpec`], [`System::run_moving`], [`System::run_standing`], [`TRACKED_WORTH`], [`FLOOR_WORTH`], built from [`live::RailState`], [`System::rail_start`], [`System::retarget`], [`System::send`], [`System::candidates`], [`System::candidate_at`], [`System::candidate_view`], [`System::replan_every`], and the live simulator [`live::Sensors`] ([`System::sensors`]) |
//! | fusion | [`Tracker`], [`Track`] (its identity an [`imss_core::Identity`], its torso height from [`HEIGHT_PRIOR_SD`], [`HEIGHT_DIFFUSION`], [`HEIGHT_FRESH`]), [`Mode`], [`LABEL_MEMORY`]; the bodies the pairs expect to hide people: [`BODY_RADIUS`], [`BODY_HEIGHT`]; checkpoints: [`TrackerState`] (its filter part a [`gmphd::FilterState`]) |
//! | events | [`events`]: [`Recogniser`] (its settings [`EventParams`], its checkpoint [`RecogniserState`]) turns [`Observed`] tracks into [`Event`]s of each [`EventKind`] with their [`Evidence`] (as the room runs, without scores: [`System::events`]; recorded tracks at once: [`recognise`]; a fall's confirmation: [`events::FALL_MEASURES`]); the truth ([`System::true_events`]) and the scores ([`System::score_events`]: [`EventScores`], [`EventScore`], matching from [`EARLY`] before) |
//! | scores | [`ModeScore`], [`PersonScore`], [`Hidden`]; the whole grid of sensor choices: [`Evaluation`], its [`Choice`]s and their [`Cameras`] |
//!
//! # Example
//! ```
//! use imss_system::{Dithering, Mode, Scenario, System};
//! let mut scenario = Scenario::care_home();
//! scenario.duration = 4.0; // a short run
//! let system = System::new(scenario)?;
//! let streams = system.simulate(Dithering::Off)?;
//! let fused = system.track(&streams, Mode::Fused)?;
//! assert_eq!(fused.ospa.len(), 100);
//! # Ok::<(), imss_system::Error>(())
//! ```
//!
//! Events: a scripted fall in the evening room, recognised from the tracks' torso heights.
//! ```
//! use imss_system::{Dithering, EventKind, Mode, Scenario, System};
//! let mut scenario = Scenario::care_home_evening();
//! scenario.duration = 40.0; // the first fall, at 30 s
//! let system = System::new(scenario)?;
//! let streams = system.simulate(Dithering::Off)?;
//! let fused = system.track(&streams, Mode::Fused)?;
//! let scores = system.score_events(&system.true_events()?, &fused.events)?;
//! assert_eq!(scores.of(EventKind::Fall).matched, 1);
//! assert!(scores.of(EventKind::Fall).latency_median < 3.0);
//! # Ok::<(), imss_system::Error>(())
//! ```
//!
//! # Where we depart from the thesis
//! The thesis' IMSS is described, not specified: the detector is simulated at the level of a
//! feature point (the torso), the RFID channel by log-distance path loss, and the intelligent
//! agent's decisions by the planner and the tracker. The quality index of a camera frame is
//! computed on a thumbnail of the pair's reference view as the frame's condition degrades it,
//! by a network trained on quantitative factors only (no panel rates live frames); a clean
//! frame's index is drawn from a bank of clean thumbnails assessed when the system is built
//! ([`CLEAN_BANK`] per pair), a degraded frame's is assessed; a pair in transit on
//! the rail delivers no frames, and pan and tilt changes are instantaneous.
//!
//! # In a room that is not the model
//! [`Scenario::care_home`] simulates a world the estimators do not assume ([`WorldSpec`]):
//! correlated radio shadowing with walls, bodies and multipath outliers, people who hide each
//! other, misses correlated in time, pixel noise, the torso's surface for its axis and
//! calibration errors drawn per run. The localiser fits robustly ([`rfid_lm::RobustParams`])
//! and each detection's covariance carries the random part of the installer's [`ErrorBudget`];
//! its systematic part (calibration, body offset) is each pair's static bias, which the tracker
//! considers (Schmidt's consider filter, [`View::with_budget`], [`View::bias_prior`],
//! [`View::bias_map`]).
//! [`Scenario::idealised`] is the same room as the models see it. In the realistic room
//! (`cargo xtask validate`, claims `mismatch.tracking.nees`, `mismatch.tracking.nis` and `mismatch.system.fusion`)
//! the fused tracker's NEES and NIS stay in their χ² bands over Monte Carlo runs, while fusion no longer
//! beats vision clearly: the room's RFID fixes are metres off.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    error::{Error, Result},
    evaluation::{Cameras, Choice, Evaluation},
    events::{
        EARLY, Event, EventKind, EventParams, EventScore, EventScores, Evidence, Observed, Recogniser, RecogniserState,
        recognise,
    },
    fusion::{
        BODY_HEIGHT, BODY_RADIUS, HEIGHT_DIFFUSION, HEIGHT_FRESH, HEIGHT_PRIOR_SD, LABEL_MEMORY, Mode, RFID_SENSOR,
        Track, Tracker, TrackerState,
    },
    moving::{FLOOR_WORTH, Move, MovingRun, TRACKED_WORTH},
    quality::{Assessment, CLEAN_BANK, Episode, FrameQuality},
    scenario::{CameraSpec, ObstacleSpec, PathSpec, PersonSpec, RfidSpec, RoomSpec, Scenario, TrackerSpec, ZoneSpec},
    scenario::{MovingSpec, QualitySpec},
    score::{ModeScore, PersonScore},
    script::{Action, ActionSpec, PlaceKind, PlaceSpec, Pose, Role},
    simulate::{Hidden, SensorFrame, Streams},
    system::{PLAN_BACKEND, PlanSummary, System},
    vision::{BIAS_DIM, CameraPair, Dithering, StereoDetection, View},
    world::{CalibrationSpec, DetectorSpec, ErrorBudget, WorldSpec},
};
pub use gmphd;
pub use imss_core::{self, Validate, nalgebra};

mod error;
mod evaluation;
pub mod events;
mod fusion;
pub mod limits;
pub mod live;
mod moving;
mod paths;
mod quality;
mod scenario;
mod score;
pub mod script;
mod simulate;
mod system;
mod vision;
pub mod world;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

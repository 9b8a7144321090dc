//! The scenario format: a room with obstacles, cameras on a rail, RFID readers, people with
//! paths and tags, and the run's duration, rates and seed. JSON, with unknown fields rejected
//! and every error naming its field (`people[2].path.speed`); [`Scenario::care_home`] is the
//! built-in default.
//!
//! ```json
//! {
//!   "room": {"size": [6, 5, 3], "obstacles": [{"name": "bed", "lo": [0.2, 3.2, 0], "hi": [2.2, 4.8, 0.6]}]},
//!   "cameras": {"focal_length": 0.0036, "pixel_pitch": 6e-6, "width": 640, "height": 480, …},
//!   "rfid": {"readers": [[0, 0, 2.5], …], "p0_dbm": -40, "exponent": 2.2, "shadowing_db": 2, …},
//!   "people": [{"name": "A", "tag": 1, "path": {"circle": {"centre": [3, 2.5], "radius": 1, "speed": 0.6}}}],
//!   "duration": 120, "frame_rate": 25, "seed": 2011
//! }
//! ```

use imss_core::nalgebra::{Point3, Vector2};
use imss_core::{Shown, TagId, Validate};
use rfid_lm::RobustParams;
use rfid_lm::naming::NamingParams;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::events::EventParams;
use crate::script::{ActionSpec, PlaceSpec, Role};
use crate::world::{ErrorBudget, WorldSpec};

/// An axis-aligned obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// A name for reports (e.g. `bed`).
    pub name: String,
    /// Lower corner (m).
    pub lo: [f64; 3],
    /// Upper corner (m).
    pub hi: [f64; 3],
}

/// The room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomSpec {
    /// Width, depth, height (m); the floor is `[0, w] × [0, d]`.
    pub size: [f64; 3],
    /// Occluding furniture.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}

/// The cameras, their rail and the detector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Focal length (m).
    pub focal_length: f64,
    /// Pixel pitch (m).
    pub pixel_pitch: f64,
    /// Sensor width (pixels).
    pub width: u32,
    /// Sensor height (pixels).
    pub height: u32,
    /// Useful range (m).
    pub range: [f64; 2],
    /// Rail height (m).
    pub rail_height: f64,
    /// Mount spacing on the rail (m).
    pub rail_spacing: f64,
    /// Pan offsets from the wall normal (degrees).
    pub pans_deg: Vec<f64>,
    /// Tilts (degrees, negative looks down).
    pub tilts_deg: Vec<f64>,
    /// Baseline range (m).
    pub baseline: [f64; 2],
    /// Depth-quantisation step demanded at the planning points (m).
    pub accuracy: f64,
    /// Height of the tracked feature above the floor (m), e.g. the torso.
    pub feature_height: f64,
    /// Detection probability of a visible person in one frame.
    pub detection_probability: f64,
    /// Mean false detections per pair and frame.
    pub clutter_per_frame: f64,
    /// Standard deviation of the detected feature about the person's centre (m): body shape
    /// and detector jitter.
    pub feature_noise: f64,
    /// Dither the pairs (four sub-pixel sensor shifts per detection, Papers II and III).
    #[serde(default)]
    pub dither: bool,
    /// What the detections' covariances are built from beyond the quantisation and
    /// `feature_noise` (zeros when absent: the point model).
    #[serde(default)]
    pub error_budget: ErrorBudget,
}

/// The RFID readers and the radio channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RfidSpec {
    /// Reader antenna positions (m).
    pub readers: Vec<[f64; 3]>,
    /// Received power at the reference distance (dBm).
    pub p0_dbm: f64,
    /// Path-loss exponent.
    pub exponent: f64,
    /// Log-normal shadowing (dB).
    pub shadowing_db: f64,
    /// Reader sensitivity (dBm).
    pub sensitivity_dbm: f64,
    /// Probability that a reader misses a tag in one scan.
    pub miss_probability: f64,
    /// Scans per second.
    pub rate: f64,
    /// Height of the tags (m).
    pub tag_height: f64,
    /// How the localiser treats readings the model does not explain (the plain fit when
    /// absent).
    #[serde(default)]
    pub robust: RobustParams,
}

/// How a person moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// The circular test motion (Paper VII): centre, radius (m), speed (m/s), start angle (rad).
    Circle {
        /// Centre `(x, y)`.
        centre: [f64; 2],
        /// Radius (m).
        radius: f64,
        /// Speed (m/s).
        speed: f64,
        /// Start angle (radians).
        #[serde(default)]
        phase: f64,
    },
    /// Straight legs between waypoints at constant speed, pausing `pause` seconds at each,
    /// back and forth when the end is reached.
    Waypoints {
        /// The waypoints `(x, y)`.
        points: Vec<[f64; 2]>,
        /// Speed (m/s).
        speed: f64,
        /// Pause at each waypoint (s).
        #[serde(default)]
        pause: f64,
    },
    /// A random walk: constant speed, heading diffusing with `turn_std` rad/√s, reflected at
    /// a margin of 0.5 m from the walls.
    RandomWalk {
        /// Start `(x, y)`.
        start: [f64; 2],
        /// Speed (m/s).
        speed: f64,
        /// Heading diffusion (rad/√s).
        turn_std: f64,
    },
}

/// A floor rectangle the cameras must not watch (a privacy zone, e.g. the bed side): it is left
/// out of the planning and detections inside it are masked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneSpec {
    /// A name for reports.
    pub name: String,
    /// Lower corner `(x, y)`.
    pub lo: [f64; 2],
    /// Upper corner `(x, y)`.
    pub hi: [f64; 2],
}

impl ZoneSpec {
    /// Whether the floor point `(x, y)` lies in the zone.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.lo[0] && x <= self.hi[0] && y >= self.lo[1] && y <= self.hi[1]
    }
}

/// A person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonSpec {
    /// A name for reports.
    pub name: String,
    /// The RFID tag carried, if any.
    #[serde(default)]
    pub tag: Option<TagId>,
    /// The motion.
    pub path: PathSpec,
    /// Who they are ([`Role::Visitor`] when absent).
    #[serde(default)]
    pub role: Role,
    /// What they do besides walking, in time order ([`crate::script`]).
    #[serde(default)]
    pub actions: Vec<ActionSpec>,
}

/// The tracker's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerSpec {
    /// White-acceleration process noise (m/s²).
    pub sigma_a: f64,
    /// Survival probability per frame.
    pub survival: f64,
    /// Birth weight of an unexplained measurement.
    pub birth_weight: f64,
    /// RFID detection probability per scan.
    pub rfid_detection_probability: f64,
    /// RFID false fixes per scan.
    pub rfid_clutter: f64,
    /// Factor on the RFID fix covariance.
    pub rfid_inflation: f64,
    /// OSPA cut-off (m).
    pub ospa_cutoff: f64,
    /// Whether the tracker considers each pair's static bias (its calibration error and the
    /// body offset, from the error budget; see [`crate::View::with_budget`]). Off, it takes
    /// the detections' errors as white, which makes its tracks over-confident wherever the
    /// budget has a systematic part.
    #[serde(default = "considering")]
    pub consider_bias: bool,
    /// Whether the pairs' detection models expect the last frame's other tracks to hide a
    /// person behind them (bodies of [`crate::BODY_RADIUS`] and [`crate::BODY_HEIGHT`]; see
    /// [`crate::Tracker`]). Off, a pair expects to see everyone in its view, and its misses of
    /// a hidden person wear that person's track away.
    #[serde(default = "considering")]
    pub expect_occlusion: bool,
    /// How long a confirmed track the filter stops extracting is still reported, coasting on
    /// its prediction (s; 0: not at all). The pairs are applied one after another (the
    /// iterated corrector), so a track the last pair to update missed falls below the
    /// extraction threshold for that frame although the others saw it; coasting reports it
    /// through such a frame ([`gmphd::Deletion::Misses`]). The default, 0.2 s (5 frames at
    /// 25 fps), bridges the correlated misses of a pair (about 3 frames at the care home's
    /// `$\rho = 0.6$`); on the evening it cut the frames without any track from 9914 to 1573
    /// of 360 000 and the mean OSPA from 0.55 to 0.48 m (24 seeds), with the same fall recall;
    /// 0.4 s cut the OSPA further but lost a fall.
    #[serde(default = "coasting")]
    pub coast_seconds: f64,
    /// How the RFID fixes name the tracks by their tags ([`rfid_lm::naming`]); by default
    /// [`NamingParams::sticky`].
    #[serde(default = "NamingParams::sticky")]
    pub naming: NamingParams,
}

fn ten_o_clock() -> f64 {
    10.0
}

fn considering() -> bool {
    true
}

fn coasting() -> f64 {
    0.2
}

impl Default for TrackerSpec {
    fn default() -> Self {
        Self {
            sigma_a: 0.6,
            survival: 0.999,
            birth_weight: 0.05,
            rfid_detection_probability: 0.85,
            rfid_clutter: 0.05,
            rfid_inflation: 1.5,
            ospa_cutoff: 1.0,
            consider_bias: true,
            expect_occlusion: true,
            coast_seconds: coasting(),
            naming: NamingParams::sticky(),
        }
    }
}

/// The image quality of the camera frames and the quality-index gate (Paper VIII in the loop).
///
/// Each pair now and then suffers a degradation episode (a Poisson process per pair): one of
/// `fdv-nn`'s distortions (blur, noise, JPEG, brightness, contrast) at one of its three harsher
/// grades. Every `assess_every` frames each pair's frame is scored: a `thumbnail`-pixel patch of
/// the pair's reference view of the empty room, as the frame degrades it, gives the
/// quantitative factors, and the FDV network (trained on `fdv-nn`'s generated panel set) turns
/// them into a quality index on the panel's 1–5 scale. Frames whose QI is below `gate` are
/// dropped before the tracker sees them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QualitySpec {
    /// Degradation episodes per pair and minute (0 for none).
    pub episodes_per_minute: f64,
    /// Shortest and longest episode (s).
    pub episode_seconds: [f64; 2],
    /// Frames between two quality assessments of a pair.
    pub assess_every: usize,
    /// Side of the thumbnail the quality index is computed on (pixels, at least 16).
    pub thumbnail: usize,
    /// Drop a pair's frames while its QI is below this (1–5); `None` keeps every frame.
    pub gate: Option<f64>,
}

impl Default for QualitySpec {
    fn default() -> Self {
        Self { episodes_per_minute: 1.5, episode_seconds: [2.0, 6.0], assess_every: 5, thumbnail: 48, gate: Some(3.0) }
    }
}

/// The cameras' movement on the rail when they follow the tracked people (Paper V's moving
/// cameras in the loop).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingSpec {
    /// Physical pairs on the rail.
    pub pairs: usize,
    /// Seconds between two replans from the tracked positions.
    pub replan_seconds: f64,
    /// Rail speed of a camera (m/s); a pair delivers no frames while it moves.
    pub rail_speed: f64,
}

impl Default for MovingSpec {
    fn default() -> Self {
        Self { pairs: 1, replan_seconds: 1.0, rail_speed: 1.0 }
    }
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The room.
    pub room: RoomSpec,
    /// Floor areas the cameras must not watch.
    #[serde(default)]
    pub privacy_zones: Vec<ZoneSpec>,
    /// The room's places: beds, chairs, doors, bathrooms, hazards.
    #[serde(default)]
    pub places: Vec<PlaceSpec>,
    /// The time of day at the run's start (hours, 0–24; 10 when absent).
    #[serde(default = "ten_o_clock")]
    pub start_hour: f64,
    /// The event recogniser's settings ([`EventParams::default`] when absent).
    #[serde(default)]
    pub events: EventParams,
    /// The cameras.
    pub cameras: CameraSpec,
    /// The RFID system.
    pub rfid: RfidSpec,
    /// The people.
    pub people: Vec<PersonSpec>,
    /// The tracker.
    #[serde(default)]
    pub tracker: TrackerSpec,
    /// Frame quality and its gate.
    #[serde(default)]
    pub quality: QualitySpec,
    /// Moving cameras.
    #[serde(default)]
    pub moving: MovingSpec,
    /// What the room does beyond the estimators' models ([`WorldSpec::ideal`] when absent).
    #[serde(default)]
    pub world: WorldSpec,
    /// Length of the run (s).
    pub duration: f64,
    /// Camera frames per second.
    pub frame_rate: f64,
    /// Seed of every random generator.
    pub seed: u64,
}

fn finite(field: &str, v: f64) -> Result<()> {
    if v.is_finite() { Ok(()) } else { Err(Error::invalid(field, format!("{} is not finite", Shown(v)))) }
}

fn positive(field: &str, v: f64) -> Result<()> {
    finite(field, v)?;
    if v > 0.0 { Ok(()) } else { Err(Error::invalid(field, format!("{} must be positive", Shown(v)))) }
}

fn at_most(field: &str, v: f64, bound: f64, unit: &str) -> Result<()> {
    if v <= bound {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("{} {unit} is above the bound of {bound} {unit} (imss_system::limits)", Shown(v)),
        ))
    }
}

fn count_at_most(field: &str, n: usize, bound: usize) -> Result<()> {
    if n <= bound {
        Ok(())
    } else {
        Err(Error::invalid(field, format!("{n} is above the bound of {bound} (imss_system::limits)")))
    }
}

fn probability(field: &str, v: f64) -> Result<()> {
    finite(field, v)?;
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(Error::invalid(field, format!("{} is not a probability", Shown(v))))
    }
}

impl Scenario {
    /// Parses and validates a scenario.
    ///
    /// # Errors
    /// [`Error::Malformed`] (with the path of the offending field) for JSON that does not
    /// match the format; [`Error::Invalid`] from [`Scenario::validate`](Validate::validate).
    pub fn from_json(text: &str) -> Result<Self> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let s: Self = serde_path_to_error::deserialize(de)
            .map_err(|e| Error::Malformed { path: e.path().to_string(), message: e.inner().to_string() })?;
        s.validate()?;
        Ok(s)
    }

    /// The built-in default: a 6 × 5 × 3 m care-home room with a bed, a table and a privacy
    /// screen by the bed; cameras on a rail at 2.8 m; six RFID readers; three people for two
    /// minutes at 25 frames per second: a resident walking the circular test motion (tagged),
    /// a carer walking between the door, the bed side behind the screen and the table (tagged),
    /// and a visitor without a tag wandering. The bed side is a privacy zone: no camera watches
    /// it, so the carer is out of every camera's view while there.
    ///
    /// The room is not the estimators' model ([`WorldSpec::care_home`]): correlated radio
    /// shadowing with walls, bodies and outliers, people hiding each other, correlated misses,
    /// pixel noise, the torso's surface for its axis and calibration errors. The localiser is
    /// calibrated to the room's total shadowing (4.5 dB) and fits robustly
    /// ([`RobustParams::room`]); the detections' covariances carry the installer's error
    /// budget ([`ErrorBudget::care_home`]). [`Scenario::idealised`] is the same room as the
    /// models see it.
    pub fn care_home() -> Self {
        let mut s = Self::idealised();
        s.world = WorldSpec::care_home();
        s.cameras.error_budget = ErrorBudget::care_home();
        s.rfid.shadowing_db = 4.5;
        s.rfid.robust = RobustParams::room();
        s
    }

    /// The room of [`Scenario::care_home`] from 21:54 into the night, for ten minutes of
    /// scripted events ([`crate::events`]): a bed, an armchair, a door and a bathroom (a
    /// privacy zone, like the bed side); the resident falls twice in the cameras' view (once
    /// lying on the floor for longer than `floor_seconds`), crouches, stands still for over a
    /// minute, sits in the armchair, falls in the bathroom where no camera looks, goes to bed
    /// after 22:00 and gets up again, and leaves through the door with no carer by; the carer
    /// walks between the table and the bed side; the visitor wanders, crouches and falls.
    pub fn care_home_evening() -> Self {
        use crate::script::{Action, PlaceKind};
        let mut s = Self::care_home();
        let place = |name: &str, kind, lo, hi, surface| PlaceSpec { name: name.into(), kind, lo, hi, surface };
        s.places = vec![
            place("bed", PlaceKind::Bed, [0.3, 3.0], [2.3, 4.0], Some(0.6)),
            place("armchair", PlaceKind::Chair, [3.7, 0.5], [4.2, 1.1], Some(0.45)),
            place("door", PlaceKind::Door, [5.5, 4.2], [6.0, 5.0], None),
            place("bathroom", PlaceKind::Bathroom, [0.0, 0.0], [1.2, 1.2], None),
        ];
        s.privacy_zones.push(ZoneSpec { name: "bathroom".into(), lo: [0.0, 0.0], hi: [1.2, 1.2] });
        s.start_hour = 21.9;
        s.duration = 600.0;
        let act = |action, start, duration, place| ActionSpec { action, start, duration, place };
        s.people[0].actions = vec![
            act(Action::Fall, 30.0, 40.0, None),
            act(Action::Crouch, 100.0, 6.0, None),
            act(Action::Stand, 120.0, 70.0, None),
            act(Action::Sit, 220.0, 60.0, Some([3.95, 0.8])),
            act(Action::Fall, 300.0, 15.0, None),
            act(Action::Fall, 340.0, 40.0, Some([0.6, 0.6])),
            act(Action::Lie, 400.0, 130.0, Some([1.8, 3.5])),
            act(Action::Away, 560.0, 30.0, Some([5.75, 4.6])),
        ];
        s.people[1].path = PathSpec::Waypoints {
            points: vec![[4.8, 2.0], [2.8, 4.5], [1.3, 4.55], [2.8, 4.5]],
            speed: 0.7,
            pause: 6.0,
        };
        s.people[2].actions = vec![act(Action::Crouch, 150.0, 6.0, None), act(Action::Fall, 450.0, 20.0, None)];
        s
    }

    /// [`Scenario::care_home_evening`] without its falls: normal activity (walking, standing,
    /// crouching, sitting, lying in bed, leaving), in which every fall alarm is false.
    pub fn care_home_normal_evening() -> Self {
        let mut s = Self::care_home_evening();
        for p in &mut s.people {
            p.actions.retain(|a| a.action != crate::script::Action::Fall);
        }
        s
    }

    /// The care-home room of [`Scenario::care_home`] exactly as the estimators model it
    /// ([`WorldSpec::ideal`]): independent shadowing of 2 dB around the calibrated path loss,
    /// point detections with independent misses, perfect calibration, the plain fit.
    pub fn idealised() -> Self {
        Self {
            room: RoomSpec {
                size: [6.0, 5.0, 3.0],
                obstacles: vec![
                    ObstacleSpec { name: "bed".into(), lo: [0.3, 3.0, 0.0], hi: [2.3, 4.0, 0.6] },
                    ObstacleSpec { name: "privacy screen".into(), lo: [0.3, 2.85, 0.0], hi: [2.3, 2.95, 1.9] },
                    ObstacleSpec { name: "table".into(), lo: [4.3, 0.6, 0.0], hi: [5.3, 1.4, 0.75] },
                ],
            },
            privacy_zones: vec![ZoneSpec { name: "bed side".into(), lo: [0.0, 2.9], hi: [2.6, 5.0] }],
            places: Vec::new(),
            start_hour: 10.0,
            events: EventParams::default(),
            cameras: CameraSpec {
                focal_length: 3.6e-3,
                pixel_pitch: 6e-6,
                width: 640,
                height: 480,
                range: [0.3, 9.0],
                rail_height: 2.8,
                rail_spacing: 0.5,
                pans_deg: vec![-45.0, 0.0, 45.0],
                tilts_deg: vec![-35.0],
                baseline: [0.3, 0.6],
                accuracy: 0.15,
                feature_height: 1.1,
                detection_probability: 0.9,
                clutter_per_frame: 0.2,
                feature_noise: 0.03,
                dither: false,
                error_budget: ErrorBudget::default(),
            },
            rfid: RfidSpec {
                readers: vec![
                    [0.0, 0.0, 2.5],
                    [3.0, 0.0, 2.5],
                    [6.0, 0.0, 2.5],
                    [0.0, 5.0, 2.5],
                    [3.0, 5.0, 2.5],
                    [6.0, 5.0, 2.5],
                ],
                p0_dbm: -40.0,
                exponent: 2.2,
                shadowing_db: 2.0,
                sensitivity_dbm: -90.0,
                miss_probability: 0.05,
                rate: 5.0,
                tag_height: 1.0,
                robust: RobustParams::default(),
            },
            people: vec![
                PersonSpec {
                    name: "resident".into(),
                    tag: Some(TagId(1)),
                    path: PathSpec::Circle { centre: [3.6, 2.6], radius: 0.9, speed: 0.5, phase: 0.0 },
                    role: Role::Resident,
                    actions: Vec::new(),
                },
                PersonSpec {
                    name: "carer".into(),
                    tag: Some(TagId(2)),
                    path: PathSpec::Waypoints {
                        points: vec![[5.5, 4.5], [2.8, 4.5], [1.3, 4.55], [2.8, 4.5], [4.8, 2.0]],
                        speed: 0.7,
                        pause: 6.0,
                    },
                    role: Role::Carer,
                    actions: Vec::new(),
                },
                PersonSpec {
                    name: "visitor".into(),
                    tag: None,
                    path: PathSpec::RandomWalk { start: [2.0, 1.5], speed: 0.4, turn_std: 0.5 },
                    role: Role::Visitor,
                    actions: Vec::new(),
                },
            ],
            tracker: TrackerSpec::default(),
            quality: QualitySpec::default(),
            moving: MovingSpec::default(),
            world: WorldSpec::ideal(),
            duration: 120.0,
            frame_rate: 25.0,
            seed: 2011,
        }
    }

    /// The obstacles as the planner's boxes.
    pub(crate) fn space(&self) -> Result<coverage_ilp::Space> {
        let obstacles = self
            .room
            .obstacles
            .iter()
            .map(|o| coverage_ilp::Aabb::new(Point3::from(o.lo), Point3::from(o.hi)))
            .collect::<imss_core::Result<Vec<_>>>()?;
        Ok(coverage_ilp::Space::new(imss_core::nalgebra::Vector3::from(self.room.size), obstacles)?)
    }

    /// The rail the cameras ride on (5 cm from the walls).
    pub(crate) fn rail(&self) -> Result<coverage_ilp::Rail> {
        let deg = std::f64::consts::PI / 180.0;
        Ok(coverage_ilp::Rail {
            height: self.cameras.rail_height,
            spacing: self.cameras.rail_spacing,
            inset: 0.05,
            pans: self.cameras.pans_deg.iter().map(|p| p * deg).collect(),
            tilts: self.cameras.tilts_deg.iter().map(|t| t * deg).collect(),
            vergences: vec![0.0],
            corners: false,
        })
    }

    /// Person `i`'s script on `path`; errors name `people[i].actions[k]`.
    pub(crate) fn script(&self, i: usize, path: crate::paths::Path) -> Result<crate::script::Script> {
        let p = &self.people[i];
        let [w, d, _] = self.room.size;
        crate::script::Script::new(path, &p.actions, self.cameras.feature_height, [w, d], &self.places).map_err(|e| {
            match e {
                Error::Invalid { field, message } => Error::invalid(format!("people[{i}].{field}"), message),
                other => other,
            }
        })
    }

    /// Camera frames between two RFID scans (a scan completes in frames `0, n, 2n, …`).
    pub fn scan_every(&self) -> usize {
        (self.frame_rate / self.rfid.rate).round().max(1.0) as usize
    }

    /// Number of camera frames.
    pub fn frames(&self) -> usize {
        (self.duration * self.frame_rate).round().max(1.0) as usize
    }

    /// The floor's corners.
    pub(crate) fn floor(&self) -> (Vector2<f64>, Vector2<f64>) {
        (Vector2::zeros(), Vector2::new(self.room.size[0], self.room.size[1]))
    }
}

/// A scenario is the parameters of a [`System`](crate::System), its checked form:
/// [`System::new`](crate::System::new) runs this check (and plans the cameras).
impl Validate for Scenario {
    type Error = Error;
    /// Checks every value and their consistency.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the field: non-finite or non-positive sizes and rates, a zero
    /// duration, probabilities outside `[0, 1]`, obstacles outside the room, readers closer than
    /// 10 cm to each other, a rail mount inside an obstacle, a person whose path leaves the room
    /// or enters an obstacle, repeated tags.
    fn validate(&self) -> Result<()> {
        use crate::limits::*;
        for (i, v) in self.room.size.iter().enumerate() {
            positive(&format!("room.size[{i}]"), *v)?;
            at_most(&format!("room.size[{i}]"), *v, if i < 2 { MAX_ROOM_SIDE } else { MAX_ROOM_HEIGHT }, "m")?;
        }
        let [w, d, h] = self.room.size;
        let c = &self.cameras;
        positive("cameras.rail_spacing", c.rail_spacing)?;
        let least = 2.0 * (w + d) / MAX_MOUNTS as f64;
        if c.rail_spacing < least {
            return Err(Error::invalid(
                "cameras.rail_spacing",
                format!(
                    "{} m would put more than {MAX_MOUNTS} mounts on the rail around a {w} × {d} m room (the bound of one run): at least {least:.3} m",
                    c.rail_spacing
                ),
            ));
        }
        for (field, angles) in [("cameras.pans_deg", &c.pans_deg), ("cameras.tilts_deg", &c.tilts_deg)] {
            if angles.is_empty() {
                return Err(Error::invalid(field, "no angles: a mount needs at least one"));
            }
            for v in angles.iter() {
                finite(field, *v)?;
            }
        }
        count_at_most("cameras.pans_deg", c.pans_deg.len(), MAX_ANGLES)?;
        count_at_most("cameras.tilts_deg", c.tilts_deg.len(), MAX_ANGLES)?;
        count_at_most("cameras.width", c.width as usize, MAX_PIXELS)?;
        count_at_most("cameras.height", c.height as usize, MAX_PIXELS)?;
        finite("cameras.clutter_per_frame", c.clutter_per_frame)?;
        at_most("cameras.clutter_per_frame", c.clutter_per_frame, MAX_CLUTTER_PER_FRAME, "false alarms a frame")?;
        positive("duration", self.duration)?;
        at_most("duration", self.duration, MAX_DURATION, "s")?;
        positive("frame_rate", self.frame_rate)?;
        at_most("frame_rate", self.frame_rate, MAX_FRAME_RATE, "frames/s")?;
        if self.duration * self.frame_rate > MAX_FRAMES {
            return Err(Error::invalid(
                "duration",
                format!(
                    "{} s at {} frames/s is {:.0} frames, above the bound of {MAX_FRAMES:.0} per run",
                    self.duration,
                    self.frame_rate,
                    self.duration * self.frame_rate
                ),
            ));
        }
        count_at_most("people", self.people.len(), MAX_PEOPLE)?;
        count_at_most("rfid.readers", self.rfid.readers.len(), MAX_READERS)?;
        positive("rfid.rate", self.rfid.rate)?;
        at_most("rfid.rate", self.rfid.rate, MAX_RFID_RATE, "scans/s")?;
        count_at_most("quality.thumbnail", self.quality.thumbnail, MAX_THUMBNAIL)?;
        for (i, o) in self.room.obstacles.iter().enumerate() {
            for k in 0..3 {
                finite(&format!("room.obstacles[{i}].lo"), o.lo[k])?;
                finite(&format!("room.obstacles[{i}].hi"), o.hi[k])?;
                if o.hi[k] <= o.lo[k] {
                    return Err(Error::invalid(format!("room.obstacles[{i}]"), format!("`{}` has no extent", o.name)));
                }
                if o.lo[k] < -1e-9 || o.hi[k] > self.room.size[k] + 1e-9 {
                    return Err(Error::invalid(
                        format!("room.obstacles[{i}]"),
                        format!("`{}` leaves the room", o.name),
                    ));
                }
            }
        }
        for (i, z) in self.privacy_zones.iter().enumerate() {
            if !z.lo.iter().chain(&z.hi).all(|v| v.is_finite()) || z.lo[0] >= z.hi[0] || z.lo[1] >= z.hi[1] {
                return Err(Error::invalid(format!("privacy_zones[{i}]"), format!("`{}` is not a rectangle", z.name)));
            }
        }
        for (i, p) in self.places.iter().enumerate() {
            let field = format!("places[{i}]");
            if !p.lo.iter().chain(&p.hi).all(|v| v.is_finite()) || p.lo[0] >= p.hi[0] || p.lo[1] >= p.hi[1] {
                return Err(Error::invalid(field, format!("`{}` is not a rectangle", p.name)));
            }
            if p.lo[0] < -1e-9 || p.lo[1] < -1e-9 || p.hi[0] > w + 1e-9 || p.hi[1] > d + 1e-9 {
                return Err(Error::invalid(field, format!("`{}` does not lie in the {w} × {d} m room", p.name)));
            }
            if let Some(v) = p.surface.filter(|v| !(v.is_finite() && *v > 0.0 && *v < h)) {
                return Err(Error::invalid(
                    format!("{field}.surface"),
                    format!("{} m is not a height inside the room", Shown(v)),
                ));
            }
        }
        if !(self.start_hour.is_finite() && (0.0..24.0).contains(&self.start_hour)) {
            return Err(Error::invalid("start_hour", format!("{} is not an hour of the day", Shown(self.start_hour))));
        }
        self.events.check().map_err(|e| match e {
            Error::Invalid { field, message } => Error::invalid(format!("events.{field}"), message),
            other => other,
        })?;
        positive("cameras.focal_length", c.focal_length)?;
        positive("cameras.pixel_pitch", c.pixel_pitch)?;
        if c.width == 0 || c.height == 0 {
            return Err(Error::invalid("cameras.width", "an empty sensor"));
        }
        positive("cameras.range[1]", c.range[1])?;
        finite("cameras.range[0]", c.range[0])?;
        positive("cameras.accuracy", c.accuracy)?;
        positive("cameras.feature_height", c.feature_height)?;
        probability("cameras.detection_probability", c.detection_probability)?;
        finite("cameras.feature_noise", c.feature_noise)?;
        if c.clutter_per_frame < 0.0 {
            return Err(Error::invalid(
                "cameras.clutter_per_frame",
                format!("{} is a negative rate", c.clutter_per_frame),
            ));
        }
        if c.feature_noise < 0.0 {
            return Err(Error::invalid(
                "cameras.feature_noise",
                format!("{} is a negative deviation", c.feature_noise),
            ));
        }
        if !(0.0..h).contains(&c.rail_height) {
            return Err(Error::invalid(
                "cameras.rail_height",
                format!("{} is not inside the room's height {h}", c.rail_height),
            ));
        }
        if c.baseline[0] > c.baseline[1] || c.baseline[0] <= 0.0 {
            return Err(Error::invalid(
                "cameras.baseline",
                format!("{:?} is not a range of positive lengths", c.baseline),
            ));
        }
        // A mount inside an obstacle (a camera inside a wardrobe).
        let space = self.space()?;
        let mounts = self.rail()?.mounts(&space)?;
        if mounts.is_empty() {
            return Err(Error::invalid(
                "cameras.rail_spacing",
                format!("{} m leaves no mount on the rail around a {w} × {d} m room", c.rail_spacing),
            ));
        }
        if self.moving.pairs > mounts.len() {
            return Err(Error::invalid(
                "moving.pairs",
                format!("{} pairs do not fit on a rail of {} mounts", self.moving.pairs, mounts.len()),
            ));
        }
        for m in mounts {
            if let Some(i) = space.obstacles.iter().position(|o| o.contains(&m.position)) {
                return Err(Error::invalid(
                    format!("room.obstacles[{i}]"),
                    format!(
                        "`{}` encloses the rail mount at ({:.2}, {:.2}, {:.2}): a camera would sit inside it",
                        self.room.obstacles[i].name, m.position.x, m.position.y, m.position.z
                    ),
                ));
            }
        }
        let r = &self.rfid;
        if r.readers.len() < 3 {
            return Err(Error::invalid("rfid.readers", "at least three readers are needed for a 2-D fix"));
        }
        for (i, a) in r.readers.iter().enumerate() {
            for v in a {
                finite(&format!("rfid.readers[{i}]"), *v)?;
            }
            if let Some(j) =
                r.readers[..i].iter().position(|b| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>() < 0.01)
            {
                return Err(Error::invalid(format!("rfid.readers[{i}]"), format!("overlaps rfid.readers[{j}]")));
            }
        }
        finite("rfid.p0_dbm", r.p0_dbm)?;
        positive("rfid.exponent", r.exponent)?;
        positive("rfid.shadowing_db", r.shadowing_db)?;
        finite("rfid.sensitivity_dbm", r.sensitivity_dbm)?;
        probability("rfid.miss_probability", r.miss_probability)?;
        positive("rfid.tag_height", r.tag_height)?;
        r.robust.check().map_err(|e| Error::rfid_at("rfid.robust", e))?;
        c.error_budget.validate()?;
        self.world.validate()?;
        if self.people.is_empty() {
            return Err(Error::invalid("people", "no people"));
        }
        let t = &self.tracker;
        positive("tracker.sigma_a", t.sigma_a)?;
        probability("tracker.survival", t.survival)?;
        probability("tracker.birth_weight", t.birth_weight)?;
        probability("tracker.rfid_detection_probability", t.rfid_detection_probability)?;
        finite("tracker.rfid_clutter", t.rfid_clutter)?;
        positive("tracker.rfid_inflation", t.rfid_inflation)?;
        positive("tracker.ospa_cutoff", t.ospa_cutoff)?;
        if let Err(e) = t.naming.check() {
            return Err(Error::invalid("tracker.naming", e.to_string()));
        }
        if !(t.coast_seconds.is_finite() && (0.0..=crate::LABEL_MEMORY).contains(&t.coast_seconds)) {
            return Err(Error::invalid(
                "tracker.coast_seconds",
                format!(
                    "{} is not a time from 0 to the label memory's {} s",
                    Shown(t.coast_seconds),
                    crate::LABEL_MEMORY
                ),
            ));
        }
        let q = &self.quality;
        finite("quality.episodes_per_minute", q.episodes_per_minute)?;
        if q.episodes_per_minute < 0.0 {
            return Err(Error::invalid("quality.episodes_per_minute", "a negative rate"));
        }
        positive("quality.episode_seconds[0]", q.episode_seconds[0])?;
        if !(q.episode_seconds[1].is_finite() && q.episode_seconds[1] >= q.episode_seconds[0]) {
            return Err(Error::invalid("quality.episode_seconds", format!("{:?} is not a range", q.episode_seconds)));
        }
        if q.assess_every == 0 {
            return Err(Error::invalid("quality.assess_every", "must be at least one frame"));
        }
        if q.thumbnail < 16 {
            return Err(Error::invalid(
                "quality.thumbnail",
                format!("{} pixels is below the 16 the metrics need", q.thumbnail),
            ));
        }
        if let Some(g) = q.gate {
            if !(1.0..=5.0).contains(&g) {
                return Err(Error::invalid("quality.gate", format!("{g} is outside the 1–5 scale")));
            }
        }
        let m = &self.moving;
        if m.pairs == 0 {
            return Err(Error::invalid("moving.pairs", "no pairs"));
        }
        positive("moving.replan_seconds", m.replan_seconds)?;
        positive("moving.rail_speed", m.rail_speed)?;
        for (i, p) in self.people.iter().enumerate() {
            if let Some(tag) = p.tag {
                if self.people[..i].iter().any(|q| q.tag == Some(tag)) {
                    return Err(Error::invalid(format!("people[{i}].tag"), format!("tag {} is carried twice", tag.0)));
                }
            }
            let path = crate::paths::Path::new(&p.path, self, i).map_err(|e| match e {
                Error::Invalid { field, message } => Error::invalid(format!("people[{i}].path.{field}"), message),
                other => other,
            })?;
            self.script(i, path.clone())?;
            // Sample the path: inside the room and outside every obstacle.
            let steps = ((self.duration * 10.0).ceil() as usize).max(1);
            for k in 0..=steps {
                let time = self.duration * k as f64 / steps as f64;
                let q = path.position(time);
                if q.x < 0.0 || q.y < 0.0 || q.x > w || q.y > d {
                    return Err(Error::invalid(
                        format!("people[{i}].path"),
                        format!("`{}` is outside the room at t = {time:.1} s ({:.2}, {:.2})", p.name, q.x, q.y),
                    ));
                }
                if let Some(o) = self
                    .room
                    .obstacles
                    .iter()
                    .find(|o| q.x > o.lo[0] && q.x < o.hi[0] && q.y > o.lo[1] && q.y < o.hi[1])
                {
                    return Err(Error::invalid(
                        format!("people[{i}].path"),
                        format!("`{}` walks through `{}` at t = {time:.1} s", p.name, o.name),
                    ));
                }
            }
        }
        Ok(())
    }
}

//! The messages between the nodes, versioned, as JSON on the wire, validated on decode.
//!
//! Every message is an [`Envelope`]: the format version ([`VERSION`]), the room, the sending
//! node, its sequence number, the camera frame the content belongs to and that frame's time,
//! and a [`Body`]:
//!
//! | body | from | carries |
//! | --- | --- | --- |
//! | [`Body::Detections`] | a camera node | one pair's detections of one frame, each an [`imss_core::PositionMeasurement`] with its covariance, the frame's quality index, and where a moving pair stood |
//! | [`Body::Travelling`] | a moving camera node | no frame: the pair is on its way along the rail |
//! | [`Body::Fixes`] | the RFID node | one scan's tag fixes (located on the RFID node by Levenberg–Marquardt) with their covariances and tags |
//! | [`Body::Tracks`] | the fusion node | the confirmed tracks of one frame ([`imss_system::Track`], each with its [`imss_core::Identity`]) |
//! | [`Body::Rail`] | the fusion node | a rail command: where a moving pair should stand from the next frame on (sent for every pair at every replan, so that a lost command is mended by the next) |
//! | [`Body::Events`] | the fusion node | the events recognised (`imss_system::events`), each an [`Alert`] with its identity: the frame it was recognised at and its place in that frame's list; an alert is sent when recognised and again with the fusion heartbeat for [`RESEND`] seconds, so that a viewer drops a repeat by its identity and a droppable message lost to congestion is mended |
//! | [`Body::Heartbeat`] | every node | that it is alive, and the last frame it has sent |
//!
//! [`decode`] rejects, with a [`Reject`] saying why: bytes that are not JSON or miss a field
//! (naming it), another version, non-finite numbers (JSON has no NaN: a NaN sent by a
//! careless encoder arrives as `null` and is rejected as malformed), covariances that are not
//! symmetric positive definite, a time that disagrees with the frame index, a measurement of
//! another sensor or another time than its message's, unknown fields.
//!
//! Version 2 carries measurements as `imss_core::PositionMeasurement` (time, sensor, mean and
//! covariance, tag) and tracks as `imss_system::Track` (identity `{"label": n}` or
//! `{"tag": n}`); version 1's packed track identities (a tag as `2³² + tag`) are gone.
//! Version 4: a detection's covariance is the random part of its error only; the pair's
//! static bias (calibration, body offset) is considered by the fusion node's tracker
//! (`imss_system::View::with_budget`), where version 3 spread it over each detection.
//! Version 5: a detection carries the feature's measured height (`height: [mean, var]`) and
//! a track its torso height, variance and whether a camera measured it
//! (`height`, `height_var`, `height_seen`), from which the fusion node's events are told.
//! Version 6: the fusion node publishes its events ([`Body::Events`]).

use imss_core::{PositionMeasurement, SensorId};
use imss_system::{Event, RFID_SENSOR, System, Track};
use serde::{Deserialize, Serialize};

/// The format version this crate writes and accepts.
pub const VERSION: u16 = 6;

/// For how long after its frame an alert is sent again with the fusion heartbeat (simulated s).
pub const RESEND: f64 = 10.0;

/// Which node sent a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum NodeId {
    /// Camera pair `n`.
    Camera(u32),
    /// The RFID readers' node.
    Rfid,
    /// The fusion node.
    Fusion,
}

/// Where a moving pair stands: its cameras' rail mounts and the left camera's pan and tilt
/// (a candidate of the room's rail, `imss_system::System::candidate_at`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailPose {
    /// The rail mounts of the left and right cameras.
    pub mounts: [usize; 2],
    /// Pan (rad).
    pub pan: f64,
    /// Tilt (rad).
    pub tilt: f64,
}

/// What a message carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Body {
    /// One pair's detections of one frame.
    Detections {
        /// The detections, clutter included.
        points: Vec<PositionMeasurement<2>>,
        /// The frame's quality index (1–5).
        quality: f64,
        /// Where a moving pair stood (absent for a fixed pair).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<RailPose>,
    },
    /// A moving pair has no frame: it travels along the rail.
    Travelling {
        /// Where it goes.
        to: RailPose,
    },
    /// One RFID scan's fixes.
    Fixes {
        /// The fixes.
        points: Vec<PositionMeasurement<2>>,
    },
    /// The fusion node's confirmed tracks of one frame.
    Tracks {
        /// The tracks.
        tracks: Vec<Track>,
    },
    /// Where moving pair `pair` should stand from the frame after the envelope's on.
    Rail {
        /// The pair.
        pair: u32,
        /// Where.
        to: RailPose,
    },
    /// The fusion node's events.
    Events {
        /// The alerts: each a recognised event with its identity.
        events: Vec<Alert>,
    },
    /// The node is alive.
    Heartbeat,
}

/// Which event an alert is: the frame it was recognised at, and its place among that frame's
/// events. A fusion node restarted from its checkpoint recognises the same events under the
/// same identities, so that a viewer keeps the first copy of each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlertId {
    /// The frame whose tracks it was recognised from.
    pub frame: u64,
    /// Its place in that frame's list (from 0).
    pub n: u32,
}

/// A recognised event as the fusion node publishes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alert {
    /// Which event.
    pub id: AlertId,
    /// What happened, when, to whom and where.
    pub event: Event,
}

/// One message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Envelope {
    /// The format version.
    pub v: u16,
    /// The room.
    pub room: String,
    /// The sender.
    pub node: NodeId,
    /// The sender's sequence number (from 0, one per message).
    pub seq: u64,
    /// The camera frame the content belongs to.
    pub frame: u64,
    /// That frame's time (s).
    pub time: f64,
    /// Wall-clock time of publishing (s since the Unix epoch; 0 when unknown), for latency.
    #[serde(default)]
    pub sent: f64,
    /// The content.
    pub body: Body,
}

/// The wall-clock time now, in seconds since the Unix epoch.
pub fn wall_clock() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

impl RailPose {
    /// Where candidate `c` of `system`'s rail ([`System::candidates`]) stands.
    pub fn of(system: &System, c: usize) -> Option<Self> {
        let k = system.candidates().get(c)?;
        Some(Self { mounts: [k.mounts.0, k.mounts.1], pan: k.poses.0.pan, tilt: k.poses.0.tilt })
    }

    /// The candidate of `system`'s rail it stands at, if any (the inverse of [`RailPose::of`]).
    pub fn candidate(&self, system: &System) -> Option<usize> {
        system.candidate_at(self.mounts, self.pan, self.tilt)
    }

    fn finite(&self) -> bool {
        self.pan.is_finite() && self.tilt.is_finite()
    }
}

/// Why a message was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Reject {
    /// Not JSON, or not an envelope; names the field.
    #[error("malformed at `{path}`: {message}")]
    Malformed {
        /// Where (e.g. `body.detections.quality`).
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A version this node does not speak.
    #[error("version {0} (this node speaks {VERSION})")]
    Version(u16),
    /// A value that cannot be right; names the field.
    #[error("`{field}`: {message}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// The version alone, read before the rest so that a newer format is rejected as such.
#[derive(Deserialize)]
struct Versioned {
    v: u16,
}

/// Encodes a message.
pub fn encode(m: &Envelope) -> Vec<u8> {
    // An envelope of plain data always serialises.
    serde_json::to_vec(m).unwrap_or_default()
}

fn invalid(field: &'static str, message: impl Into<String>) -> Reject {
    Reject::Invalid { field, message: message.into() }
}

/// Every point of a sensor's message was measured at the message's frame by that sensor.
fn check_points(m: &Envelope, points: &[PositionMeasurement<2>], field: &'static str) -> Result<(), Reject> {
    let sensor = match m.node {
        NodeId::Camera(n) => SensorId(n),
        NodeId::Rfid => RFID_SENSOR,
        NodeId::Fusion => return Err(invalid(field, "the fusion node sends no measurements")),
    };
    for p in points {
        if p.sensor() != sensor {
            return Err(invalid(field, format!("a point of sensor {} in a message of {:?}", p.sensor().0, m.node)));
        }
        if (p.time() - m.time).abs() > 1e-9 * (1.0 + m.time.abs()) {
            return Err(invalid(field, format!("a point of {} s in a message of {} s", p.time(), m.time)));
        }
    }
    Ok(())
}

/// Decodes and validates a message of a room run at `frame_rate` frames per second.
///
/// # Errors
/// See the module documentation.
pub fn decode(bytes: &[u8], frame_rate: f64) -> Result<Envelope, Reject> {
    let malformed = |e: serde_json::Error| Reject::Malformed { path: String::new(), message: e.to_string() };
    let v: Versioned = serde_json::from_slice(bytes).map_err(malformed)?;
    if v.v != VERSION {
        return Err(Reject::Version(v.v));
    }
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let m: Envelope = serde_path_to_error::deserialize(de)
        .map_err(|e| Reject::Malformed { path: e.path().to_string(), message: e.inner().to_string() })?;
    if !m.time.is_finite() {
        return Err(invalid("time", "not finite"));
    }
    if !(m.sent.is_finite() && m.sent >= 0.0) {
        return Err(invalid("sent", "not a wall-clock time"));
    }
    if (m.time - m.frame as f64 / frame_rate).abs() > 1e-6 * (1.0 + m.time.abs()) {
        return Err(invalid("time", format!("{} s is not the time of frame {}", m.time, m.frame)));
    }
    match &m.body {
        Body::Detections { points, quality, at } => {
            if !quality.is_finite() {
                return Err(invalid("body.detections.quality", "not finite"));
            }
            if at.is_some_and(|p| !p.finite()) {
                return Err(invalid("body.detections.at", "a non-finite angle"));
            }
            check_points(&m, points, "body.detections.points")?;
        }
        Body::Fixes { points } => check_points(&m, points, "body.fixes.points")?,
        Body::Tracks { tracks } => {
            if !tracks.iter().all(|t| t.x.is_finite() && t.y.is_finite()) {
                return Err(invalid("body.tracks.tracks", "a non-finite position"));
            }
            if !tracks.iter().all(|t| t.cov.iter().flatten().all(|v| v.is_finite())) {
                return Err(invalid("body.tracks.cov", "a non-finite covariance"));
            }
        }
        Body::Rail { to, .. } | Body::Travelling { to } => {
            if !to.finite() {
                return Err(invalid("body.to", "a non-finite angle"));
            }
        }
        Body::Events { events } => {
            for a in events {
                let e = &a.event;
                if a.id.frame > m.frame {
                    return Err(invalid("body.events.id", format!("frame {} is after the message's", a.id.frame)));
                }
                if ![e.start, e.reported, e.place[0], e.place[1]].iter().all(|v| v.is_finite()) || e.start > e.reported
                {
                    return Err(invalid("body.events.event", "a non-finite or backward time or place"));
                }
                if !(0.0..=1.0).contains(&e.confidence) {
                    return Err(invalid("body.events.event.confidence", format!("{} is not in [0, 1]", e.confidence)));
                }
            }
        }
        Body::Heartbeat => {}
    }
    Ok(m)
}

/// Whether `name` is a plain name (letters, digits, `-`, `_`; not empty): a room's, or a
/// viewer's, as it appears in key expressions and certificate names.
pub(crate) fn plain_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// The key expressions of a room: `imss/<room>/<kind>/<node>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    /// The room.
    pub room: String,
}

impl Keys {
    /// The keys of `room` (letters, digits, `-` and `_` only).
    ///
    /// # Errors
    /// A room name with other characters (they have meaning in key expressions).
    pub fn new(room: &str) -> Result<Self, Reject> {
        if !plain_name(room) {
            return Err(invalid("room", format!("`{room}` is not a plain name")));
        }
        Ok(Self { room: room.to_owned() })
    }

    /// Where a sensor publishes.
    pub fn sensor(&self, node: NodeId) -> String {
        match node {
            NodeId::Camera(n) => format!("imss/{}/camera/{n}", self.room),
            NodeId::Rfid => format!("imss/{}/rfid/0", self.room),
            NodeId::Fusion => format!("imss/{}/fusion/0", self.room),
        }
    }

    /// Every node of the room that publishes on `imss/<room>/<kind>/<n>` (the sensors and the
    /// fusion heartbeat; the fusion node subscribes to `camera/*` and `rfid/*` only).
    pub fn sensors(&self) -> String {
        format!("imss/{}/*/*", self.room)
    }

    /// Where the fusion node publishes tracks.
    pub fn tracks(&self) -> String {
        format!("imss/{}/tracks", self.room)
    }

    /// Where the fusion node publishes its events.
    pub fn events(&self) -> String {
        format!("imss/{}/events", self.room)
    }

    /// Where the fusion node sends rail commands.
    pub fn rail(&self) -> String {
        format!("imss/{}/rail", self.room)
    }
}

//! Recognition and decision (the thesis's fifth and sixth functions, Chapter 1): care-home
//! events from the fused tracks, the room's places and the time of day.
//!
//! | event | recognised when | from |
//! | --- | --- | --- |
//! | [`EventKind::Fall`] | the torso was above `fall_high` for `fall_upright` until at most `fall_window` before it went below `fall_low` within `fall_radius` of where it stood, measured without a break of more than [`BREAK`] from then on, and stays below for `fall_confirm` within `fall_radius` of where it went low, measured well ([`FALL_MEASURES`]) at least so many times, outside a bed and the privacy zones | the height (cameras) |
//! | [`EventKind::OnFloor`] | after a fall, still below `fall_low` `floor_seconds` later | the height |
//! | [`EventKind::Inactive`] | within `inactive_radius` of one point for `inactive_seconds`, outside beds and chairs | the floor track (any sensor) |
//! | [`EventKind::BedExit`] | out of a bed (by `bed_margin`) after `bed_seconds` in it, at night | the floor track |
//! | [`EventKind::LeftRoom`] | a resident's track lost for `away_seconds` at a door with no carer within `carer_radius` | the track and its tag |
//! | [`EventKind::Entered`] | inside a bathroom or hazard for `enter_seconds`, after being outside | the floor track |
//! | [`EventKind::CarerPresent`] | a carer within `carer_radius` of a resident for `carer_seconds` | the tracks and their tags |
//!
//! An event's time ([`Event::start`]) is when its condition became true (a fall: when the torso
//! went below `fall_low`; an inactivity: when the stillness had lasted `inactive_seconds`); it
//! is reported ([`Event::reported`]) once confirmed. Where the person is in a privacy zone the
//! event says so ([`Evidence::private`]): no camera looked, and what it tells comes from the
//! radio alone. A fall there is the honest hard case: without a height, none is recognised.
//!
//! The truth ([`truth`]) is the script's: its falls, the time on the floor, its departures
//! through the door; the events that are defined by the floor positions alone (inactivity, bed
//! exit, entering, a carer present) are these rules applied to the true poses. Scores
//! ([`EventScore`]) match a recognised event to a true one of the same kind and person whose
//! start lies within `[start − EARLY, start + window]` ([`EventKind::window`]), one to one in
//! time order; a recognised event is the person's nearest to its place when reported (within
//! [`MATCH_RADIUS`]: an alarm at the right place and time is a right alarm), and whether it
//! also named them right (their tag) is scored apart.

//!
//! # Where we depart, and references
//! The thesis names recognition and decision as the system's last two functions but specifies
//! no detector; the rules and their defaults ([`EventParams`]) are ours. The fall rule follows
//! the phases of a fall of Noury et al. (2008): upright before, a critical phase of under a
//! second, a post-fall phase on the floor. The tracker's state stays on the floor plane; the
//! torso height is a Kalman filter of its own per track ([`crate::Track::height`]), fed by the
//! stereo detections gated to the track, and the pairs' detection model still sees a person at
//! the standing feature height.
//!
//! - N. Noury et al., "A proposal for the classification and evaluation of fall detectors",
//!   IRBM 29 (2008).

use std::collections::BTreeMap;

use imss_core::nalgebra::{Point3, Vector2};
use imss_core::{Identity, Shown, TagId};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fusion::Track;
use crate::scenario::{Scenario, ZoneSpec};
use crate::script::{Action, FALL_SECONDS, PlaceKind, PlaceSpec, Role};

/// How long a track may go unreported and still count as where it was last seen (s).
pub const GAP: f64 = 1.0;

/// The longest break in a track's height measurements through a fall's drop (s): a drop
/// across a longer one is a jump (a false detection's height), not a fall seen through. A
/// second, because a pair that loses sight of the falling torso can drop the track for the
/// half second of the drop itself.
pub const BREAK: f64 = 2.0;

/// How many well-measured low heights (a standard deviation of at most half `height_sd`: a
/// camera measured it in that frame) confirm a fall, besides its time low: one false
/// detection's low height taken by a track whose measurements had stopped is no fall.
pub const FALL_MEASURES: u32 = 5;

/// How near a reborn track must be to the one it continues (m).
pub const CONTINUE_RADIUS: f64 = 0.5;

/// How far from a person a recognised event's place may be and still be theirs (m).
pub const MATCH_RADIUS: f64 = 1.0;

/// How early a recognised event may start before the true one and still match it (s).
pub const EARLY: f64 = 2.0;

/// The event recogniser's settings, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EventParams {
    /// Torso height a fall starts above (m; 0.8).
    pub fall_high: f64,
    /// Torso height a fall ends below (m; 0.4): a seated (0.75) or crouching (0.6) torso
    /// stays above it, one on the floor (0.12) is well below.
    pub fall_low: f64,
    /// The drop from `fall_high` to `fall_low` within (s; 2): a fall's critical phase lasts
    /// under a second (Noury et al. 2008); sitting down slowly into a low posture takes longer.
    pub fall_window: f64,
    /// Time the torso stays low before a fall is reported (s; 0.5).
    pub fall_confirm: f64,
    /// Time the torso must have been measured upright (above `fall_high`, without a gap of
    /// more than [`BREAK`]) before the drop (s; 0.5): a track born of false detections seldom
    /// holds a height that long.
    pub fall_upright: f64,
    /// How far from where it was last measured upright the torso may land, and how far a low
    /// torso may move while it is confirmed (m; 1): a torso falls within about half a body's
    /// length of where the person stood, and lies still; a track whose low heights are
    /// further apart took them from false detections or from someone else.
    pub fall_radius: f64,
    /// Time on the floor after a fall that raises [`EventKind::OnFloor`] (s; 30).
    pub floor_seconds: f64,
    /// Radius of stillness (m; 0.5).
    pub inactive_radius: f64,
    /// Stillness outside beds and chairs that raises [`EventKind::Inactive`] (s; 60).
    pub inactive_seconds: f64,
    /// The night, from and to (hours; 22 to 7).
    pub night: [f64; 2],
    /// Time in a bed before leaving it counts as a bed exit (s; 30).
    pub bed_seconds: f64,
    /// How far out of the bed's rectangle a bed exit is (m; 0.3).
    pub bed_margin: f64,
    /// Time a track is lost at a door before the person has left (s; 5).
    pub away_seconds: f64,
    /// How near a door a lost track's last position must be (m; 0.5).
    pub door_margin: f64,
    /// A carer this near a resident is with them (m; 1.5).
    pub carer_radius: f64,
    /// Time inside a zone before it is an event (s; 1).
    pub enter_seconds: f64,
    /// Time a carer is with a resident before it is an event (s; 5).
    pub carer_seconds: f64,
    /// The largest height standard deviation that tells a posture (m; 0.2): a track whose
    /// height no camera measured (RFID alone) has its prior's, and tells none.
    pub height_sd: f64,
}

impl Default for EventParams {
    fn default() -> Self {
        Self {
            fall_high: 0.8,
            fall_low: 0.4,
            fall_window: 2.0,
            fall_confirm: 0.5,
            fall_upright: 0.5,
            fall_radius: 1.0,
            floor_seconds: 30.0,
            inactive_radius: 0.5,
            inactive_seconds: 60.0,
            night: [22.0, 7.0],
            bed_seconds: 30.0,
            bed_margin: 0.3,
            away_seconds: 5.0,
            door_margin: 0.5,
            carer_radius: 1.5,
            enter_seconds: 1.0,
            carer_seconds: 5.0,
            height_sd: 0.2,
        }
    }
}

impl EventParams {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the setting: a time or length that is not positive, a fall
    /// whose low height is not below its high one, a night hour outside 0–24.
    pub fn check(&self) -> Result<Self> {
        for (field, v) in [
            ("fall_high", self.fall_high),
            ("fall_low", self.fall_low),
            ("fall_window", self.fall_window),
            ("fall_confirm", self.fall_confirm),
            ("fall_upright", self.fall_upright),
            ("fall_radius", self.fall_radius),
            ("floor_seconds", self.floor_seconds),
            ("inactive_radius", self.inactive_radius),
            ("inactive_seconds", self.inactive_seconds),
            ("bed_seconds", self.bed_seconds),
            ("bed_margin", self.bed_margin),
            ("away_seconds", self.away_seconds),
            ("door_margin", self.door_margin),
            ("carer_radius", self.carer_radius),
            ("enter_seconds", self.enter_seconds),
            ("carer_seconds", self.carer_seconds),
            ("height_sd", self.height_sd),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(field, format!("{} must be positive", Shown(v))));
            }
        }
        if self.fall_low >= self.fall_high {
            return Err(Error::invalid(
                "fall_low",
                format!("{} m is not below fall_high ({} m)", self.fall_low, self.fall_high),
            ));
        }
        for (k, h) in self.night.iter().enumerate() {
            if !(h.is_finite() && (0.0..=24.0).contains(h)) {
                return Err(Error::invalid(format!("night[{k}]"), format!("{} is not an hour of the day", Shown(*h))));
            }
        }
        Ok(*self)
    }

    /// Whether the hour `hour` (0–24, wrapped) is at night.
    pub fn is_night(&self, hour: f64) -> bool {
        let h = hour.rem_euclid(24.0);
        let [from, to] = self.night;
        if from <= to { h >= from && h < to } else { h >= from || h < to }
    }
}

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A fall.
    Fall,
    /// Lying on the floor for longer than `floor_seconds` after a fall.
    OnFloor,
    /// No movement outside beds and chairs for longer than `inactive_seconds`.
    Inactive,
    /// Out of bed at night.
    BedExit,
    /// A resident left the room without a carer.
    LeftRoom,
    /// Into a bathroom or a hazard.
    Entered,
    /// A carer with a resident.
    CarerPresent,
}

impl EventKind {
    /// Every kind.
    pub const ALL: [EventKind; 7] =
        [Self::Fall, Self::OnFloor, Self::Inactive, Self::BedExit, Self::LeftRoom, Self::Entered, Self::CarerPresent];

    /// A short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Fall => "fall",
            Self::OnFloor => "on_floor",
            Self::Inactive => "inactive",
            Self::BedExit => "bed_exit",
            Self::LeftRoom => "left_room",
            Self::Entered => "entered",
            Self::CarerPresent => "carer_present",
        }
    }

    /// How late a recognised event may start after the true one and still match it (s).
    pub fn window(&self) -> f64 {
        match self {
            Self::Fall | Self::Entered => 10.0,
            Self::OnFloor | Self::BedExit | Self::LeftRoom | Self::CarerPresent => 15.0,
            Self::Inactive => 30.0,
        }
    }
}

/// What an event was recognised from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Evidence {
    /// A camera measured the person's height within the last [`crate::HEIGHT_FRESH`] seconds.
    pub cameras: bool,
    /// The track is named by its RFID tag.
    pub rfid: bool,
    /// The person was in a privacy zone: no camera looked.
    pub private: bool,
}

/// A recognised (or true) event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// When its condition became true (s).
    pub start: f64,
    /// When it was reported (s).
    pub reported: f64,
    /// Who: the tag once RFID named the track, else its label (for a true event, the
    /// person's tag, or `Label(i)` for person `i` without one).
    pub person: Identity,
    /// The tracker's label (the person's index for a true event).
    pub label: u64,
    /// Where the person was when it was reported (floor, m).
    pub place: [f64; 2],
    /// The place of the room it concerns (a bed, a door, a bathroom), by name.
    pub zone: Option<String>,
    /// How sure (0–1): for a fall, the probability under the track's height estimate that the
    /// torso is below `fall_low`; 1 for an event of the floor positions.
    pub confidence: f64,
    /// What it was recognised from.
    pub evidence: Evidence,
}

/// What the recogniser is told of one person (a track, or a true pose) at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observed {
    /// A key that stays with the person from frame to frame (a GM-PHD label).
    pub key: u64,
    /// Who.
    pub person: Identity,
    /// Floor position (m).
    pub x: f64,
    /// Floor position (m).
    pub y: f64,
    /// Torso height and its standard deviation (m).
    pub torso: [f64; 2],
    /// Whether a camera measured the height within the last [`crate::HEIGHT_FRESH`] seconds.
    pub cameras: bool,
}

impl Observed {
    /// A reported track, as the recogniser sees it.
    pub fn of(track: &Track) -> Self {
        Self {
            key: track.label,
            person: track.id,
            x: track.x,
            y: track.y,
            torso: [track.height, track.height_var.max(0.0).sqrt()],
            cameras: track.height_seen,
        }
    }
}

/// What the recogniser keeps of one person.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Followed {
    person: Identity,
    last: f64,
    x: f64,
    y: f64,
    cameras: bool,
    /// The last stretch of well-measured heights above `fall_high`: its first and last time.
    upright: Option<(f64, f64)>,
    /// Where the torso was last measured upright.
    #[serde(default)]
    upright_at: [f64; 2],
    /// Since when the height has been measured without a break of more than [`BREAK`], and
    /// when last.
    measured_since: Option<f64>,
    measured_last: f64,
    /// Since when the torso is low (and whether it dropped quickly).
    low_since: Option<(f64, bool)>,
    /// Where it went low.
    #[serde(default)]
    low_at: [f64; 2],
    /// How many well-measured low heights since then.
    #[serde(default)]
    low_measures: u32,
    /// The fall reported, and whether its time on the floor was.
    fallen: Option<(f64, bool)>,
    /// Since when the torso is above `fall_high` again.
    up_since: Option<f64>,
    /// The stillness's anchor `(time, x, y)` and whether it was reported.
    still: (f64, f64, f64, bool),
    /// The bed it is in, since when.
    bed: Option<(usize, f64)>,
    /// The zone it is in, since when, and whether that was reported.
    zone: Option<(usize, f64, bool)>,
    /// The resident it is with (a carer's key), since when, and whether that was reported.
    with: BTreeMap<u64, (f64, bool)>,
    /// Whether its leaving was reported.
    left: bool,
}

/// The event recogniser: fed one frame of tracks at a time, it reports each event once.
#[derive(Debug, Clone)]
pub struct Recogniser {
    params: EventParams,
    places: Vec<PlaceSpec>,
    zones: Vec<ZoneSpec>,
    roles: BTreeMap<TagId, Role>,
    start_hour: f64,
    /// The room's floor `[w, d]` (m).
    floor: [f64; 2],
    followed: BTreeMap<u64, Followed>,
}

/// What a [`Recogniser`] carries from one frame to the next (a checkpoint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecogniserState {
    followed: BTreeMap<u64, Followed>,
}

impl Recogniser {
    /// A recogniser for the scenario's room: its places, privacy zones, the people's roles by
    /// tag, its clock and its event settings.
    ///
    /// # Errors
    /// Settings that do not pass [`EventParams::check`].
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let roles = scenario.people.iter().filter_map(|p| p.tag.map(|t| (t, p.role))).collect();
        Ok(Self {
            params: scenario.events.check()?,
            places: scenario.places.clone(),
            zones: scenario.privacy_zones.clone(),
            roles,
            start_hour: scenario.start_hour,
            floor: [scenario.room.size[0], scenario.room.size[1]],
            followed: BTreeMap::new(),
        })
    }

    /// The recogniser's state (see [`RecogniserState`]).
    pub fn state(&self) -> RecogniserState {
        RecogniserState { followed: self.followed.clone() }
    }

    /// Puts the recogniser in a saved state: it neither repeats the events reported before
    /// the save nor loses an open one.
    pub fn restore(&mut self, state: RecogniserState) {
        self.followed = state.followed;
    }

    fn role(&self, id: Identity) -> Option<Role> {
        id.tag().and_then(|t| self.roles.get(&t).copied())
    }

    fn place_at(&self, x: f64, y: f64, kinds: &[PlaceKind], margin: f64) -> Option<usize> {
        self.places.iter().position(|p| {
            kinds.contains(&p.kind)
                && x >= p.lo[0] - margin
                && x <= p.hi[0] + margin
                && y >= p.lo[1] - margin
                && y <= p.hi[1] + margin
        })
    }

    /// [`Recogniser::step`] on one frame's tracks.
    pub fn step_tracks(&mut self, time: f64, tracks: &[Track]) -> Vec<Event> {
        let seen: Vec<Observed> = tracks.iter().map(Observed::of).collect();
        self.step(time, &seen)
    }

    /// One frame at `time`: the people observed (tracks, via [`Observed::of`]); returns the
    /// events recognised in it.
    pub fn step(&mut self, time: f64, seen: &[Observed]) -> Vec<Event> {
        let p = self.params;
        let mut out = Vec::new();
        // Lost tracks: a resident gone at a door, with no carer by.
        let lost: Vec<u64> = self
            .followed
            .iter()
            .filter(|(k, f)| !f.left && !seen.iter().any(|o| o.key == **k) && time - f.last >= p.away_seconds)
            .map(|(k, _)| *k)
            .collect();
        for key in lost {
            let f = &self.followed[&key];
            let door = self.place_at(f.x, f.y, &[PlaceKind::Door], p.door_margin);
            let carer_near = self.followed.values().any(|c| {
                self.role(c.person) == Some(Role::Carer)
                    && (c.last - f.last).abs() <= 1.0
                    && (c.x - f.x).hypot(c.y - f.y) <= p.carer_radius
            });
            if let (Some(d), Some(Role::Resident), false) = (door, self.role(f.person), carer_near) {
                out.push(self.event(EventKind::LeftRoom, f.last, time, key, f, Some(d), 1.0));
            }
            if let Some(f) = self.followed.get_mut(&key) {
                f.left = true;
            }
        }
        // Forget what is long gone.
        let keep = p.away_seconds + p.inactive_seconds;
        self.followed.retain(|_, f| time - f.last <= keep);
        for o in seen {
            if self.followed.get(&o.key).is_none_or(|f| time - f.last > GAP) {
                // A track reborn under a new label, or under an old one given back from long
                // ago (the tracker lost it for a moment, as when a pair loses sight of a
                // falling torso), continues the one it replaces: a track last seen under
                // `GAP` ago within `CONTINUE_RADIUS`, not seen now.
                let before = self
                    .followed
                    .iter()
                    .filter(|(k, f)| {
                        !f.left
                            && f.last < time
                            && time - f.last <= GAP
                            && (f.x - o.x).hypot(f.y - o.y) <= CONTINUE_RADIUS
                            && !seen.iter().any(|q| q.key == **k)
                    })
                    .min_by(|a, b| {
                        let d = |f: &Followed| (f.x - o.x).hypot(f.y - o.y);
                        d(a.1).total_cmp(&d(b.1))
                    })
                    .map(|(k, _)| *k);
                if let Some(k) = before
                    && let Some(old) = self.followed.remove(&k)
                {
                    self.followed.insert(o.key, old);
                }
            }
            let f = self.followed.entry(o.key).or_insert_with(|| Followed {
                person: o.person,
                last: time,
                x: o.x,
                y: o.y,
                cameras: o.cameras,
                upright: None,
                upright_at: [o.x, o.y],
                measured_since: None,
                measured_last: time,
                low_since: None,
                low_at: [o.x, o.y],
                low_measures: 0,
                fallen: None,
                up_since: None,
                still: (time, o.x, o.y, false),
                bed: None,
                zone: None,
                with: BTreeMap::new(),
                left: false,
            });
            if f.left {
                // Back in the room: a new stay.
                *f = Followed { left: false, still: (time, o.x, o.y, false), bed: None, zone: None, ..f.clone() };
            }
            f.person = o.person;
            f.last = time;
            f.x = o.x;
            f.y = o.y;
            f.cameras = o.cameras;
        }
        for o in seen {
            let in_bed = self.place_at(o.x, o.y, &[PlaceKind::Bed], 0.0);
            let near_bed = self.place_at(o.x, o.y, &[PlaceKind::Bed], p.bed_margin);
            let seated = self.place_at(o.x, o.y, &[PlaceKind::Bed, PlaceKind::Chair], p.bed_margin);
            let zone = self.place_at(o.x, o.y, &[PlaceKind::Bathroom, PlaceKind::Hazard], 0.0);
            let night = p.is_night(self.start_hour + time / 3600.0);
            let private = self.zones.iter().any(|z| z.contains(o.x, o.y));
            let on_floor = o.x >= 0.0 && o.y >= 0.0 && o.x <= self.floor[0] && o.y <= self.floor[1];
            // A carer's track may miss a frame or two: where it was last seen (within a
            // second) stands for where it is.
            let carers: Vec<(u64, f64, f64)> = self
                .followed
                .iter()
                .filter(|(_, c)| self.role(c.person) == Some(Role::Carer) && time - c.last <= GAP && !c.left)
                .map(|(k, c)| (*k, c.x, c.y))
                .collect();
            let resident = self.role(o.person) == Some(Role::Resident);
            let Some(mut f) = self.followed.remove(&o.key) else { continue };
            // Falls, from the torso height: not where no camera may look (a height there is
            // a false detection's), nor off the floor.
            let measured = o.torso[1] <= p.height_sd && o.cameras && !private && on_floor;
            if measured && o.torso[0] > p.fall_high {
                // A stretch goes on across a break in the measurements no longer than a
                // fall's drop may have ([`BREAK`]): a pair that loses sight of someone for a
                // moment, or a track lost and reborn, does not make them a newcomer.
                f.upright = match f.upright {
                    Some((start, last)) if time - last <= BREAK => Some((start, time)),
                    _ => Some((time, time)),
                };
                f.upright_at = [o.x, o.y];
            }
            // Measured without a break of more than `BREAK` since when (a drop seen through,
            // not a jump).
            if measured {
                if f.measured_since.is_none() || time - f.measured_last > BREAK {
                    f.measured_since = Some(time);
                }
                f.measured_last = time;
            }
            let low = measured && o.torso[0] < p.fall_low;
            let far = |at: [f64; 2]| (at[0] - o.x).hypot(at[1] - o.y) > p.fall_radius;
            if low {
                if f.low_since.is_none() || far(f.low_at) {
                    // Upright for `fall_upright` until at most `fall_window` before, near
                    // here, and measured without a break from then on (a low torso that moved
                    // further than `fall_radius` starts again where it is now).
                    let quick = !far(f.upright_at)
                        && f.upright.is_some_and(|(start, last)| {
                            last - start >= p.fall_upright
                                && time - last <= p.fall_window
                                && f.measured_since.is_some_and(|m| m <= last)
                        });
                    f.low_since = Some((time, quick));
                    f.low_at = [o.x, o.y];
                    f.low_measures = 0;
                }
                if o.torso[1] <= 0.5 * p.height_sd {
                    f.low_measures += 1;
                }
                f.up_since = None;
            } else if measured {
                f.low_since = None;
                // Up again (for `fall_confirm`): the next fall is a new one.
                if o.torso[0] > p.fall_high {
                    let up = *f.up_since.get_or_insert(time);
                    if time - up >= p.fall_confirm {
                        f.fallen = None;
                    }
                } else {
                    f.up_since = None;
                }
            }
            if let (true, Some((since, quick))) = (low, f.low_since) {
                if quick
                    && f.fallen.is_none()
                    && in_bed.is_none()
                    && time - since >= p.fall_confirm
                    && f.low_measures >= FALL_MEASURES
                {
                    let conf = normal_cdf((p.fall_low - o.torso[0]) / o.torso[1].max(1e-6));
                    out.push(self.event(EventKind::Fall, since, time, o.key, &f, None, conf));
                    f.fallen = Some((since, false));
                }
                if let Some((fell, false)) = f.fallen
                    && time - fell >= p.floor_seconds
                {
                    out.push(self.event(EventKind::OnFloor, fell + p.floor_seconds, time, o.key, &f, None, 1.0));
                    f.fallen = Some((fell, true));
                }
            }
            // Inactivity, from the floor position.
            let (t0, ax, ay, reported) = f.still;
            if (o.x - ax).hypot(o.y - ay) > p.inactive_radius || seated.is_some() {
                f.still = (time, o.x, o.y, false);
            } else if !reported && time - t0 >= p.inactive_seconds {
                out.push(self.event(EventKind::Inactive, t0 + p.inactive_seconds, time, o.key, &f, None, 1.0));
                f.still.3 = true;
            }
            // Bed exit at night.
            match (f.bed, in_bed, near_bed) {
                (None, Some(b), _) => f.bed = Some((b, time)),
                (Some((b, since)), _, None) => {
                    if night && time - since >= p.bed_seconds {
                        out.push(self.event(EventKind::BedExit, time, time, o.key, &f, Some(b), 1.0));
                    }
                    f.bed = None;
                }
                _ => {}
            }
            // Into a bathroom or a hazard.
            match (f.zone, zone) {
                (Some((z, since, false)), Some(now)) if z == now => {
                    if time - since >= p.enter_seconds {
                        out.push(self.event(EventKind::Entered, since, time, o.key, &f, Some(z), 1.0));
                        f.zone = Some((z, since, true));
                    }
                }
                (Some((z, _, _)), Some(now)) if z == now => {}
                (_, Some(now)) => f.zone = Some((now, time, false)),
                (_, None) => f.zone = None,
            }
            // A carer with a resident.
            if resident {
                let near: Vec<u64> = carers
                    .iter()
                    .filter(|(_, x, y)| (x - o.x).hypot(y - o.y) <= p.carer_radius)
                    .map(|(k, _, _)| *k)
                    .collect();
                f.with.retain(|k, _| near.contains(k));
                for k in near {
                    let (since, reported) = *f.with.entry(k).or_insert((time, false));
                    if !reported && time - since >= p.carer_seconds {
                        out.push(self.event(EventKind::CarerPresent, since, time, o.key, &f, None, 1.0));
                        f.with.insert(k, (since, true));
                    }
                }
            }
            self.followed.insert(o.key, f);
        }
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn event(
        &self,
        kind: EventKind,
        start: f64,
        reported: f64,
        key: u64,
        f: &Followed,
        zone: Option<usize>,
        c: f64,
    ) -> Event {
        Event {
            kind,
            start,
            reported,
            person: f.person,
            label: key,
            place: [f.x, f.y],
            zone: zone.map(|z| self.places[z].name.clone()),
            confidence: c,
            evidence: Evidence {
                cameras: f.cameras,
                rfid: f.person.tag().is_some(),
                private: self.zones.iter().any(|z| z.contains(f.x, f.y)),
            },
        }
    }
}

/// The standard normal distribution function (Abramowitz & Stegun 7.1.26 through `erf`).
fn normal_cdf(z: f64) -> f64 {
    let x = z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    0.5 * (1.0 + if x >= 0.0 { erf } else { -erf })
}

/// The events a recogniser with `scenario`'s settings finds in recorded tracks: `tracks[k]`
/// are frame `k`'s (at `k / frame_rate`), as [`crate::ModeScore::tracks`] holds them. The same
/// events as the run recognised as it went, or, with other settings, what they would have
/// found in the same tracks.
///
/// # Errors
/// Settings that do not pass [`EventParams::check`].
pub fn recognise(scenario: &Scenario, tracks: &[Vec<Track>]) -> Result<Vec<Event>> {
    let mut r = Recogniser::new(scenario)?;
    let mut out = Vec::new();
    for (k, frame) in tracks.iter().enumerate() {
        out.extend(r.step_tracks(k as f64 / scenario.frame_rate, frame));
    }
    Ok(out)
}

/// The kinds whose truth is the rules applied to the true poses (the others are the script's).
const RULED: [EventKind; 4] = [EventKind::Inactive, EventKind::BedExit, EventKind::Entered, EventKind::CarerPresent];

/// The true events of the system's scenario: the script's falls, times on the floor and
/// departures (a resident's `away` with no carer within `carer_radius`), and the rules of the
/// floor positions (inactivity, bed exit, entering, a carer present) applied to the true poses
/// at the frame rate; only the events that start within the run. Each event's `person` is the
/// person's tag, or `Label(i)` for person `i` without one; its `label` is `i`; its evidence
/// says whether it happened in a privacy zone, and whether the person's torso was in some
/// pair's view ([`crate::View::sees`]): for a fall (and its time on the floor), 2 s and 1 s
/// before the drop, at its start and half a second after it, when a recogniser of heights
/// can tell it; for the others, at its start.
///
/// # Errors
/// Event settings that do not pass [`EventParams::check`].
pub fn truth(system: &crate::System) -> Result<Vec<Event>> {
    let s = system.scenario();
    let p = s.events.check()?;
    let who = |i: usize| s.people[i].tag.map_or(Identity::Label(i as u64), Identity::Tag);
    let mut out = Vec::new();
    for (i, person) in s.people.iter().enumerate() {
        for (a, walk) in system.actions(i) {
            let place = a.place.unwrap_or_default();
            let event = |kind, start| Event {
                kind,
                start,
                reported: start,
                person: who(i),
                label: i as u64,
                place,
                zone: None,
                confidence: 1.0,
                evidence: Evidence::default(),
            };
            let begins = a.start + walk;
            match a.action {
                Action::Fall => {
                    out.push(event(EventKind::Fall, begins));
                    let on_floor = a.duration - 2.0 * walk - FALL_SECONDS - a.action.get_up();
                    if on_floor >= p.floor_seconds {
                        out.push(event(EventKind::OnFloor, begins + p.floor_seconds));
                    }
                }
                Action::Away if person.role == Role::Resident => {
                    let with_carer = s.people.iter().enumerate().any(|(j, c)| {
                        let pose = system.pose(j, begins);
                        c.role == Role::Carer && (pose.position - Vector2::from(place)).norm() <= p.carer_radius
                    });
                    if !with_carer {
                        let door =
                            s.places.iter().find(|d| d.kind == PlaceKind::Door && d.contains(place[0], place[1]));
                        out.push(Event { zone: door.map(|d| d.name.clone()), ..event(EventKind::LeftRoom, begins) });
                    }
                }
                _ => {}
            }
        }
    }
    let mut rules = Recogniser::new(s)?;
    for k in 0..s.frames() {
        let time = k as f64 / s.frame_rate;
        let seen: Vec<Observed> = (0..s.people.len())
            .filter_map(|i| {
                let pose = system.pose(i, time);
                pose.present.then_some(Observed {
                    key: i as u64,
                    person: who(i),
                    x: pose.position.x,
                    y: pose.position.y,
                    torso: [pose.torso, 0.01],
                    cameras: true,
                })
            })
            .collect();
        out.extend(rules.step(time, &seen).into_iter().filter(|e| RULED.contains(&e.kind)));
    }
    // Whether no camera could look, and whether one did: the person's torso in some pair's
    // view (a fall's before, at and after its drop: the recogniser needs the person upright
    // and on the floor in view).
    let seen_at = |i: usize, t: f64| {
        let pose = system.pose(i, t.clamp(0.0, s.duration));
        let q = Point3::new(pose.position.x, pose.position.y, pose.torso);
        pose.present && system.views().iter().any(|v| v.sees(&q))
    };
    for e in &mut out {
        let i = e.label as usize;
        let times: &[f64] = match e.kind {
            EventKind::Fall | EventKind::OnFloor => &[-2.0, -1.0, 0.0, FALL_SECONDS + 0.5],
            _ => &[0.0],
        };
        // A time on the floor is anchored at its fall.
        let anchor = if e.kind == EventKind::OnFloor { e.start - p.floor_seconds } else { e.start };
        e.evidence = Evidence {
            cameras: times.iter().all(|dt| seen_at(i, anchor + dt)),
            private: s.privacy_zones.iter().any(|z| z.contains(e.place[0], e.place[1])),
            ..Evidence::default()
        };
    }
    // A script may go on past the run (a scenario shortened by its duration).
    out.retain(|e| e.start < s.duration);
    out.sort_by(|a, b| a.start.total_cmp(&b.start));
    Ok(out)
}

impl crate::System {
    /// The run's true events ([`truth`]).
    ///
    /// # Errors
    /// As [`truth`].
    pub fn true_events(&self) -> Result<Vec<Event>> {
        truth(self)
    }

    /// Scores `recognised` against `truth` (both of this system's run, e.g.
    /// [`crate::ModeScore::events`] and [`crate::System::true_events`]) with [`score`].
    ///
    /// # Errors
    /// As [`score`].
    pub fn score_events(&self, truth: &[Event], recognised: &[Event]) -> Result<EventScores> {
        let s = self.scenario();
        let tags: Vec<Option<TagId>> = s.people.iter().map(|p| p.tag).collect();
        score(truth, recognised, s.duration / 3600.0, &tags, |i, t| {
            let q = self.pose(i, t).position;
            Some([q.x, q.y])
        })
    }
}

/// The scores of one kind of event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventScore {
    /// The kind.
    pub kind: EventKind,
    /// True events.
    pub truth: usize,
    /// Recognised events.
    pub recognised: usize,
    /// Recognised events matched to a true one (one to one).
    pub matched: usize,
    /// `matched / recognised` (NaN for none recognised).
    pub precision: f64,
    /// `matched / truth` (NaN for no true event).
    pub recall: f64,
    /// Median of the matched events' report time after the true start (s; NaN for none).
    pub latency_median: f64,
    /// 95th percentile of that latency (s; NaN for none).
    pub latency_p95: f64,
    /// Recognised events matched to none, per hour of the run.
    pub false_alarms_per_hour: f64,
    /// The share of the matched events that named their person right: the person's tag, or
    /// an anonymous label for a person who carries none (NaN for none matched).
    pub named: f64,
}

/// Recognised events against the truth, per kind ([`EventKind::ALL`] order), and which matched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventScores {
    /// Per kind.
    pub kinds: Vec<EventScore>,
    /// The hours the run lasted.
    pub hours: f64,
    /// The matches: `(index into the truth, index into the recognised events)`.
    pub matches: Vec<(usize, usize)>,
    /// Each match's kind and latency: its report after the true start (s).
    pub latencies: Vec<(EventKind, f64)>,
    /// Per recognised event, the person it was of: the one nearest its place when it was
    /// reported, within [`MATCH_RADIUS`] (`None`: nobody there, a false alarm).
    #[serde(default)]
    pub owners: Vec<Option<usize>>,
}

impl EventScores {
    /// The score of one kind.
    pub fn of(&self, kind: EventKind) -> &EventScore {
        self.kinds.iter().find(|k| k.kind == kind).unwrap_or(&self.kinds[0])
    }
}

/// Scores `recognised` against `truth` over a run of `hours`: a recognised event is of the
/// person nearest to its place when it was reported (within [`MATCH_RADIUS`]; `position(i, t)` is
/// person `i`'s true floor position at `t`), and whether it named them right is scored apart
/// ([`EventScore::named`], against the people's `tags`).
///
/// # Errors
/// A run of no length.
pub fn score(
    truth: &[Event],
    recognised: &[Event],
    hours: f64,
    tags: &[Option<TagId>],
    position: impl Fn(usize, f64) -> Option<[f64; 2]>,
) -> Result<EventScores> {
    if !(hours.is_finite() && hours > 0.0) {
        return Err(Error::invalid("hours", format!("{} is not a run's length", Shown(hours))));
    }
    // Who was there: the person nearest to the event's place when it was reported (where
    // the recogniser saw them).
    let person_of = |e: &Event| -> Option<usize> {
        (0..tags.len())
            .filter_map(|i| position(i, e.reported).map(|q| (i, (q[0] - e.place[0]).hypot(q[1] - e.place[1]))))
            .filter(|(_, d)| *d <= MATCH_RADIUS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    };
    let truth_person = |e: &Event| -> usize { e.label as usize };
    let mut taken = vec![false; recognised.len()];
    let mut matches = Vec::new();
    let mut order: Vec<usize> = (0..truth.len()).collect();
    order.sort_by(|a, b| truth[*a].start.total_cmp(&truth[*b].start));
    let owners: Vec<Option<usize>> = recognised.iter().map(person_of).collect();
    for ti in order {
        let t = &truth[ti];
        let best = recognised
            .iter()
            .enumerate()
            .filter(|(ri, r)| {
                !taken[*ri]
                    && r.kind == t.kind
                    && owners[*ri] == Some(truth_person(t))
                    && r.start >= t.start - EARLY
                    && r.start <= t.start + t.kind.window()
            })
            .min_by(|a, b| (a.1.start - t.start).abs().total_cmp(&(b.1.start - t.start).abs()));
        if let Some((ri, _)) = best {
            taken[ri] = true;
            matches.push((ti, ri));
        }
    }
    let kinds = EventKind::ALL
        .iter()
        .map(|&kind| {
            let n_true = truth.iter().filter(|e| e.kind == kind).count();
            let n_rec = recognised.iter().filter(|e| e.kind == kind).count();
            let lat: Vec<f64> = matches
                .iter()
                .filter(|(ti, _)| truth[*ti].kind == kind)
                .map(|(ti, ri)| recognised[*ri].reported - truth[*ti].start)
                .collect();
            let m = lat.len();
            let named = matches
                .iter()
                .filter(|(ti, ri)| {
                    truth[*ti].kind == kind && {
                        let i = truth[*ti].label as usize;
                        match recognised[*ri].person {
                            Identity::Tag(t) => tags.get(i) == Some(&Some(t)),
                            Identity::Label(_) => tags.get(i) == Some(&None),
                        }
                    }
                })
                .count();
            let q = |p: f64| imss_core::stats::quantile(&lat, p).unwrap_or(f64::NAN);
            let ratio = |a: usize, b: usize| if b == 0 { f64::NAN } else { a as f64 / b as f64 };
            EventScore {
                kind,
                truth: n_true,
                recognised: n_rec,
                matched: m,
                precision: ratio(m, n_rec),
                recall: ratio(m, n_true),
                latency_median: q(0.5),
                latency_p95: q(0.95),
                false_alarms_per_hour: (n_rec - m) as f64 / hours,
                named: ratio(named, m),
            }
        })
        .collect();
    let latencies =
        matches.iter().map(|(ti, ri)| (truth[*ti].kind, recognised[*ri].reported - truth[*ti].start)).collect();
    Ok(EventScores { kinds, hours, matches, latencies, owners })
}

//! What people do besides walking: scripted actions on their paths (stand, sit, lie in bed,
//! fall, crouch, leave the room), each with its time and place, the torso height each implies,
//! and the room's places (beds, chairs, doors, bathrooms, hazards) that give events their
//! meaning.
//!
//! An action holds the person's path: its clock stops for the action's length, so the walk
//! resumes where it paused. Over an action the person walks from the path's point to the
//! action's place (if it names one) at [`WALK_SPEED`], the torso goes to the posture's height
//! over the posture's transition time, holds, gets up over [`GET_UP_SECONDS`] and walks back
//! (a fall's drop takes [`FALL_SECONDS`]; someone `away` is out of the room between the walks). Torso heights are those of a
//! person whose standing torso is at `cameras.feature_height` `$h_s$`:
//!
//! | action | torso held at | transition in |
//! | --- | --- | --- |
//! | `stand` | `$h_s$` | — |
//! | `sit` | seat + [`SEATED_TORSO`] (a chair's seat [`CHAIR_SEAT`] unless its place says) | [`SIT_SECONDS`] |
//! | `lie` | the bed's surface + [`LYING_TORSO`] | [`LIE_SECONDS`] |
//! | `crouch` | [`CROUCH_TORSO`] (picking something up: the fall detector's hard negative) | [`SIT_SECONDS`] |
//! | `fall` | the floor + [`LYING_TORSO`], until the action ends | [`FALL_SECONDS`] |
//! | `away` | not in the room (through a door) | — |

use imss_core::Shown;
use imss_core::nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::paths::Path;

/// A chair's seat height when its place does not give one (m).
pub const CHAIR_SEAT: f64 = 0.45;
/// A bed's surface when its place does not give one (m).
pub const BED_SURFACE: f64 = 0.5;
/// The torso's centre above the seat of a seated person (m).
pub const SEATED_TORSO: f64 = 0.3;
/// The torso's centre above the surface a person lies on (m).
pub const LYING_TORSO: f64 = 0.12;
/// The torso's centre of a crouching person (m).
pub const CROUCH_TORSO: f64 = 0.6;
/// A fall's drop from standing to the floor (s): about a second (Bourke et al. 2007 measured
/// 0.5–1 s of free fall and impact).
pub const FALL_SECONDS: f64 = 1.0;
/// Sitting (or crouching) down (s).
pub const SIT_SECONDS: f64 = 1.5;
/// Lying down in bed (s).
pub const LIE_SECONDS: f64 = 3.0;
/// Getting up at an action's end (s).
pub const GET_UP_SECONDS: f64 = 2.0;
/// The walk to an action's place, and back (m/s).
pub const WALK_SPEED: f64 = 0.8;

/// A scripted action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// Stand still.
    Stand,
    /// Sit, on a chair or the bed (its place, when given, must lie in one).
    Sit,
    /// Lie in bed (its place must lie in a bed).
    Lie,
    /// Crouch, and get up again (not a fall).
    Crouch,
    /// Fall to the floor, and lie there until the action ends.
    Fall,
    /// Leave the room (its place, or the path's point at its start, must lie in a door).
    Away,
}

impl Action {
    /// The file's name of the action.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Stand => "stand",
            Self::Sit => "sit",
            Self::Lie => "lie",
            Self::Crouch => "crouch",
            Self::Fall => "fall",
            Self::Away => "away",
        }
    }

    /// The time its posture takes to reach (s).
    pub fn transition(&self) -> f64 {
        match self {
            Self::Stand | Self::Away => 0.0,
            Self::Sit | Self::Crouch => SIT_SECONDS,
            Self::Lie => LIE_SECONDS,
            Self::Fall => FALL_SECONDS,
        }
    }

    /// The time getting up takes at its end (s).
    pub fn get_up(&self) -> f64 {
        match self {
            Self::Stand | Self::Away => 0.0,
            _ => GET_UP_SECONDS,
        }
    }
}

/// One action of a person's script.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSpec {
    /// What the person does.
    pub action: Action,
    /// When it starts (s from the run's start).
    pub start: f64,
    /// How long it lasts, getting up included (s).
    pub duration: f64,
    /// Where it happens `(x, y)`; the path's point at its start when absent (a `stand` takes
    /// none: one stands where the path is).
    #[serde(default)]
    pub place: Option<[f64; 2]>,
}

/// What a place of the room is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaceKind {
    /// A bed (lying there is not a fall; leaving it at night is an event).
    Bed,
    /// A chair or sofa (sitting still there is not inactivity).
    Chair,
    /// A door out of the room.
    Door,
    /// A bathroom (entering it is an event).
    Bathroom,
    /// A hazard (a kitchen corner, stairs: entering it is an event).
    Hazard,
}

impl PlaceKind {
    /// The file's name of the kind.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Bed => "bed",
            Self::Chair => "chair",
            Self::Door => "door",
            Self::Bathroom => "bathroom",
            Self::Hazard => "hazard",
        }
    }
}

/// A place of the room: a floor rectangle with a meaning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaceSpec {
    /// A name for reports.
    pub name: String,
    /// What it is.
    pub kind: PlaceKind,
    /// Lower corner `(x, y)` (m).
    pub lo: [f64; 2],
    /// Upper corner `(x, y)` (m).
    pub hi: [f64; 2],
    /// The surface one sits or lies on (m): a bed's top, a chair's seat; [`BED_SURFACE`] and
    /// [`CHAIR_SEAT`] when absent.
    #[serde(default)]
    pub surface: Option<f64>,
}

impl PlaceSpec {
    /// Whether the floor point `(x, y)` lies in the place.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.lo[0] && x <= self.hi[0] && y >= self.lo[1] && y <= self.hi[1]
    }

    /// The surface height (m).
    pub fn surface(&self) -> f64 {
        self.surface.unwrap_or(match self.kind {
            PlaceKind::Bed => BED_SURFACE,
            _ => CHAIR_SEAT,
        })
    }

    /// The place's centre.
    pub fn centre(&self) -> [f64; 2] {
        [(self.lo[0] + self.hi[0]) / 2.0, (self.lo[1] + self.hi[1]) / 2.0]
    }
}

/// Who a person is in the care home.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A resident: the person events are about.
    Resident,
    /// A carer (a resident leaving with one is not an event).
    Carer,
    /// Anybody else.
    #[default]
    Visitor,
}

/// What a person is doing at a time, as the simulated sensors see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Floor position (m).
    pub position: Vector2<f64>,
    /// Torso centre above the floor (m).
    pub torso: f64,
    /// Whether the person is in the room.
    pub present: bool,
    /// The action under way, if any.
    pub action: Option<Action>,
}

/// A checked action with its resolved place and held height.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Act {
    spec: ActionSpec,
    /// The path clock at the action's start.
    clock: f64,
    /// The torso height held.
    held: f64,
    /// The walk from the path to the place, and back at the end (s).
    walk: f64,
}

/// A person's path and script.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Script {
    path: Path,
    acts: Vec<Act>,
    standing: f64,
}

/// The smooth step of a transition over `[0, 1]`.
fn ease(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

impl Script {
    /// Checks and resolves `actions` on `path` for a person whose standing torso is at
    /// `standing`, in a room of floor `size` with `places`; errors name the field under
    /// `actions[k]`.
    pub(crate) fn new(
        path: Path,
        actions: &[ActionSpec],
        standing: f64,
        size: [f64; 2],
        places: &[PlaceSpec],
    ) -> Result<Self> {
        let mut acts: Vec<Act> = Vec::with_capacity(actions.len());
        let mut paused = 0.0;
        for (k, a) in actions.iter().enumerate() {
            let field = |f: &str| format!("actions[{k}].{f}");
            if !a.start.is_finite() || a.start < 0.0 {
                return Err(Error::invalid(field("start"), format!("{} is not a time of the run", Shown(a.start))));
            }
            if !a.duration.is_finite() || a.duration <= 0.0 {
                return Err(Error::invalid(field("duration"), format!("{} must be positive", Shown(a.duration))));
            }
            if let Some(prev) = acts.last() {
                let end = prev.spec.start + prev.spec.duration;
                if a.start < end {
                    return Err(Error::invalid(
                        field("start"),
                        format!(
                            "{} s is before actions[{}] ends at {end} s: actions may not overlap or go back in time",
                            a.start,
                            k - 1
                        ),
                    ));
                }
            }
            let clock = a.start - paused;
            paused += a.duration;
            let from = path.position(clock);
            let at = match a.place {
                Some(_) if a.action == Action::Stand => {
                    return Err(Error::invalid(field("place"), "one stands where the path is: a stand takes no place"));
                }
                Some(p) => {
                    if !p.iter().all(|v| v.is_finite()) {
                        return Err(Error::invalid(field("place"), "not finite"));
                    }
                    Vector2::from(p)
                }
                None => from,
            };
            if at.x < 0.0 || at.y < 0.0 || at.x > size[0] || at.y > size[1] {
                return Err(Error::invalid(
                    field("place"),
                    format!("({:.2}, {:.2}) is outside the room: a {} must happen in it", at.x, at.y, a.action.name()),
                ));
            }
            let under = |kinds: &[PlaceKind]| places.iter().find(|p| kinds.contains(&p.kind) && p.contains(at.x, at.y));
            let held = match a.action {
                Action::Stand | Action::Away => standing,
                Action::Crouch => CROUCH_TORSO.min(standing),
                Action::Fall => LYING_TORSO,
                Action::Sit => {
                    under(&[PlaceKind::Chair, PlaceKind::Bed]).map_or(CHAIR_SEAT, |p| p.surface()) + SEATED_TORSO
                }
                Action::Lie => match under(&[PlaceKind::Bed]) {
                    Some(bed) => bed.surface() + LYING_TORSO,
                    None => {
                        return Err(Error::invalid(
                            field("place"),
                            format!("({:.2}, {:.2}) is in no bed: one lies in a bed (or falls)", at.x, at.y),
                        ));
                    }
                },
            };
            if a.action == Action::Away && under(&[PlaceKind::Door]).is_none() {
                return Err(Error::invalid(
                    field("place"),
                    format!("({:.2}, {:.2}) is in no door: one leaves the room through a door", at.x, at.y),
                ));
            }
            let walk = (at - from).norm() / WALK_SPEED;
            let least = 2.0 * walk + a.action.transition() + a.action.get_up();
            if a.duration < least {
                return Err(Error::invalid(
                    field("duration"),
                    format!(
                        "{} s is shorter than {least:.1} s, the time to walk there, {} and get up and walk back",
                        a.duration,
                        a.action.name()
                    ),
                ));
            }
            acts.push(Act { spec: ActionSpec { place: Some([at.x, at.y]), ..*a }, clock, held, walk });
        }
        Ok(Self { path, acts, standing })
    }

    /// The action under way at `t`.
    fn act(&self, t: f64) -> Option<&Act> {
        let i = self.acts.partition_point(|a| a.spec.start <= t);
        self.acts[..i].last().filter(|a| t < a.spec.start + a.spec.duration)
    }

    /// The path clock at `t`: the time walked, the actions' lengths taken out.
    fn clock(&self, t: f64) -> f64 {
        let mut c = t;
        for a in &self.acts {
            if a.spec.start >= t {
                break;
            }
            c -= (t - a.spec.start).min(a.spec.duration);
        }
        c
    }

    /// The true pose at `t`: during an action, the walk to its place, the posture's
    /// transition, the hold, getting up, and the walk back to the path.
    pub(crate) fn pose(&self, t: f64) -> Pose {
        let Some(a) = self.act(t) else {
            return Pose {
                position: self.path.position(self.clock(t)),
                torso: self.standing,
                present: true,
                action: None,
            };
        };
        let from = self.path.position(a.clock);
        let place = a.spec.place.map_or(from, Vector2::from);
        let (since, left) = (t - a.spec.start, a.spec.start + a.spec.duration - t);
        let (t_in, t_out) = (a.spec.action.transition(), a.spec.action.get_up());
        let walked = if a.walk > 0.0 { (since / a.walk).min(left / a.walk).clamp(0.0, 1.0) } else { 1.0 };
        // Into the posture once there, and out of it before walking back.
        let share = if t_out > 0.0 && left - a.walk < t_out {
            ease((left - a.walk) / t_out)
        } else if t_in > 0.0 {
            ease((since - a.walk) / t_in)
        } else {
            1.0
        };
        let away = a.spec.action == Action::Away && since >= a.walk && left > a.walk;
        Pose {
            position: from + (place - from) * walked,
            torso: self.standing + (a.held - self.standing) * share,
            present: !away,
            action: Some(a.spec.action),
        }
    }

    /// The resolved actions: each spec with its place filled in, and the walk to its place (s).
    pub(crate) fn actions(&self) -> impl Iterator<Item = (&ActionSpec, f64)> {
        self.acts.iter().map(|a| (&a.spec, a.walk))
    }
}

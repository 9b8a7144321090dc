//! Upper bounds of one run, checked by [`System::new`](crate::System::new)
//! before any work: every field that scales the work has one, high enough for a floor of a
//! care home, low enough that a slip (millimetres for metres, a rate for a period) is caught
//! with an error naming the field and the bound, not a run that never ends.

/// Longest side of the room (m): a care-home floor's corridor.
pub const MAX_ROOM_SIDE: f64 = 100.0;
/// Highest ceiling (m).
pub const MAX_ROOM_HEIGHT: f64 = 10.0;
/// Most rail mounts (the rail's length over `cameras.rail_spacing`).
pub const MAX_MOUNTS: usize = 2000;
/// Most pan or tilt angles per mount.
pub const MAX_ANGLES: usize = 72;
/// Widest or tallest camera sensor (pixels).
pub const MAX_PIXELS: usize = 16_384;
/// Most false alarms per frame and pair.
pub const MAX_CLUTTER_PER_FRAME: f64 = 100.0;
/// Longest run (s): a day.
pub const MAX_DURATION: f64 = 86_400.0;
/// Highest frame rate (frames per second).
pub const MAX_FRAME_RATE: f64 = 240.0;
/// Most frames of one run (`duration × frame_rate`): a day at 25 frames per second.
pub const MAX_FRAMES: f64 = 2_160_000.0;
/// Most people in the room.
pub const MAX_PEOPLE: usize = 100;
/// Fastest walking speed of a person's path (m/s): a sprint.
pub const MAX_SPEED: f64 = 10.0;
/// Most RFID readers.
pub const MAX_READERS: usize = 256;
/// Highest RFID read rate (scans per second).
pub const MAX_RFID_RATE: f64 = 100.0;
/// Largest thumbnail of the quality index (pixels a side).
pub const MAX_THUMBNAIL: usize = 1024;

//! MOTChallenge text files: detections, ground truth and tracker results, one box per line.
//!
//! ```text
//! frame, id, bb_left, bb_top, bb_width, bb_height, conf, x, y, z
//! ```
//! Frames count from 1; a detection's id is −1 (ignored on reading); ground truth and results
//! carry the target's or track's id. Ground truth (`gt.txt`) uses `conf` as its *consider*
//! flag (0: ignore the line) and may add a class and a visibility; results write −1 for the
//! world coordinates `x, y, z`. Fields are separated by commas (spaces around them allowed);
//! lines may end in CRLF; empty lines are skipped.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::metrics::sequence::{BoundingBox, TrackBox};

/// One line of a MOTChallenge file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotRow {
    /// The frame (from 1).
    pub frame: u64,
    /// The target's or track's id (−1 for a detection).
    pub id: i64,
    /// The box.
    pub bbox: BoundingBox,
    /// The detector's confidence, or ground truth's consider flag.
    pub conf: f64,
}

fn bad(line: usize, reason: impl Into<String>) -> Error {
    Error::MotFile { line, reason: reason.into() }
}

/// Reads the rows of a MOTChallenge file, in file order.
///
/// # Errors
/// [`Error::MotFile`] naming the line (from 1): fewer than seven fields, a field that is not a
/// number, a frame that is not a positive whole number, an id that is not whole, a non-finite
/// box or confidence, a negative width or height.
pub fn read_mot(text: &str) -> Result<Vec<MotRow>> {
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        let line = line.trim_end_matches('\r').trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() < 7 {
            return Err(bad(n, format!("{} fields; a MOTChallenge line has at least 7", fields.len())));
        }
        let num = |i: usize, name: &str| -> Result<f64> {
            fields[i].parse::<f64>().map_err(|_| bad(n, format!("{name} `{}` is not a number", fields[i])))
        };
        let frame = num(0, "frame")?;
        if !(frame >= 1.0 && frame.fract() == 0.0 && frame < 1e15) {
            return Err(bad(n, format!("frame `{}` is not a whole number from 1", fields[0])));
        }
        let id = num(1, "id")?;
        if !(id.is_finite() && id.fract() == 0.0 && id.abs() < 1e15) {
            return Err(bad(n, format!("id `{}` is not a whole number", fields[1])));
        }
        let (left, top, width, height, conf) =
            (num(2, "bb_left")?, num(3, "bb_top")?, num(4, "bb_width")?, num(5, "bb_height")?, num(6, "conf")?);
        for (name, v) in
            [("bb_left", left), ("bb_top", top), ("bb_width", width), ("bb_height", height), ("conf", conf)]
        {
            if !v.is_finite() {
                return Err(bad(n, format!("{name} is not finite")));
            }
        }
        if width < 0.0 || height < 0.0 {
            return Err(bad(n, format!("a box of negative size ({width} × {height})")));
        }
        rows.push(MotRow { frame: frame as u64, id: id as i64, bbox: BoundingBox { left, top, width, height }, conf });
    }
    Ok(rows)
}

/// Writes rows as a MOTChallenge results file (`frame,id,left,top,width,height,conf,-1,-1,-1`),
/// sorted by frame and id, as py-motmetrics and TrackEval read them.
pub fn write_mot(rows: &[MotRow]) -> String {
    write_rows(rows, |r| format!("{:.4},-1,-1,-1", r.conf))
}

/// The rows sorted by frame and id, each as its frame, id and box and then `tail(row)`.
fn write_rows(rows: &[MotRow], tail: impl Fn(&MotRow) -> String) -> String {
    let mut sorted = rows.to_vec();
    sorted.sort_by_key(|r| (r.frame, r.id));
    let mut out = String::with_capacity(48 * sorted.len());
    for r in sorted {
        let b = r.bbox;
        let end = tail(&r);
        out.push_str(&format!(
            "{},{},{:.2},{:.2},{:.2},{:.2},{end}\n",
            r.frame, r.id, b.left, b.top, b.width, b.height
        ));
    }
    out
}

/// Writes rows as a MOTChallenge ground-truth file (`frame,id,left,top,width,height,1,1,1`:
/// considered, class pedestrian, fully visible), sorted by frame and id.
pub fn write_mot_truth(rows: &[MotRow]) -> String {
    write_rows(rows, |_| "1,1,1".to_owned())
}

/// The rows grouped by frame, frames `1..=last` in order (missing frames empty), where `last`
/// is the larger of `at_least` and the last frame in the rows.
pub fn by_frame(rows: &[MotRow], at_least: u64) -> Vec<Vec<MotRow>> {
    let last = rows.iter().map(|r| r.frame).max().unwrap_or(0).max(at_least);
    let mut frames: BTreeMap<u64, Vec<MotRow>> = (1..=last).map(|f| (f, Vec::new())).collect();
    for r in rows {
        frames.entry(r.frame).or_default().push(*r);
    }
    frames.into_values().collect()
}

/// Ground truth as boxes per frame (`1..=frames`): lines whose consider flag is 0 are left out.
///
/// # Errors
/// A negative id, or an id twice in one frame (naming the frame).
pub fn truth_boxes(rows: &[MotRow], frames: u64) -> Result<Vec<Vec<TrackBox>>> {
    by_frame(rows, frames)
        .into_iter()
        .map(|f| {
            let mut seen = std::collections::BTreeSet::new();
            f.iter()
                .filter(|r| r.conf != 0.0)
                .map(|r| {
                    if r.id < 0 || !seen.insert(r.id) {
                        let why = if r.id < 0 { "a negative id" } else { "one id twice" };
                        let reason = format!("frame {} has {why} ({})", r.frame, r.id);
                        return Err(imss_core::Error::Invalid { field: "ground truth", reason }.into());
                    }
                    Ok(TrackBox { id: r.id as u64, bbox: r.bbox })
                })
                .collect()
        })
        .collect()
}

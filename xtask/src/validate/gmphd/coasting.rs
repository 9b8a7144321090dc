//! Claims `gmphd.coasting.*`: a detector that misses 35 % of the people, tracked in the image
//! plane with and without coasting, and by Stone Soup's GM-PHD on the same detections.

use anyhow::{Context as _, Result};
use gmphd::{Anchor, Deletion, ImageModel, MotRow, MotScores, MotSequence, TrackBox};
use serde_json::json;

use super::super::stats::bootstrap_interval;
use super::super::{Check, Claim, Context};
use crate::walkers::Walkers;

/// The committed sequence and Stone Soup's tracks on it (`xtask/peers/stonesoup_mot.py`).
const DET: &str = include_str!("../../../data/mot-people/det.txt");
const GT: &str = include_str!("../../../data/mot-people/gt.txt");
const STONE_SOUP: &str = include_str!("../../../data/mot-people/stonesoup-res.txt");

/// The pixel model with coasting (the default) or with the same filter deleting at the first
/// miss.
fn model(coast: bool) -> Result<ImageModel> {
    let base = ImageModel::default();
    let plain = base.params()?.deletion(Deletion::Misses { max: 0 });
    Ok(if coast { base } else { ImageModel { filter: Some(plain), ..base } })
}

/// CLEAR MOT, IDF1 and HOTA of tracks against ground truth (boxes, IoU ≥ 0.5).
fn scores(gt: &[MotRow], tracks: &[Vec<TrackBox>]) -> Result<MotScores> {
    let truth = gmphd::truth_boxes(gt, tracks.len() as u64)?;
    Ok(MotScores::of(&MotSequence::boxes(&truth, tracks)?))
}

fn tracked(model: &ImageModel, gt: &[MotRow], det: &[MotRow]) -> Result<MotScores> {
    let last = gt.iter().map(|r| r.frame).max().unwrap_or(0);
    let frames = gmphd::by_frame(det, last);
    let tracks = gmphd::track_boxes(model, Anchor::BottomCentre, &frames)?;
    let boxes: Vec<Vec<TrackBox>> = tracks.iter().map(|f| f.iter().map(gmphd::ImageTrack::boxed).collect()).collect();
    scores(gt, &boxes)
}

/// The three claims.
pub(super) fn claims(ctx: &mut Context) -> Result<Vec<Claim>> {
    let gt = gmphd::read_mot(GT).context("the committed ground truth")?;
    let det = gmphd::read_mot(DET).context("the committed detections")?;
    let ss_rows = gmphd::read_mot(STONE_SOUP).context("Stone Soup's committed tracks")?;
    let last = gt.iter().map(|r| r.frame).max().unwrap_or(0);
    let ss_tracks: Vec<Vec<TrackBox>> = gmphd::by_frame(&ss_rows, last)
        .into_iter()
        .map(|f| f.into_iter().map(|r| TrackBox { id: r.id.max(0) as u64, bbox: r.bbox }).collect())
        .collect();
    let ss = scores(&gt, &ss_tracks)?;
    let plain = tracked(&model(false)?, &gt, &det)?;
    let (coast, control) = ctx.controlled(|broken| tracked(&model(!broken)?, &gt, &det))?;
    let bound_mota = plain.clear.mota().max(ss.clear.mota());
    let bound_idf1 = plain.identity.idf1().max(ss.identity.idf1());
    let figures = |s: &MotScores| super::mot_json(s);
    let committed = |id: &str, what: &str, bound: f64, measured: f64, control: f64| {
        Claim::new(
            id,
            "VII (track management on the labelled filter)",
            &format!(
                "on the committed sequence (8 people, 300 frames, 35 % missed, 9 px noise, 0.3 false alarms per frame), {what} of the tracker with coasting (the pixel defaults: 0.4 s) is above both the same filter without coasting and Stone Soup 1.9.1's GM-PHD on the same detections"
            ),
            "the same filter deleting at the first miss, and Stone Soup 1.9.1 (xtask/peers/stonesoup_mot.py, committed tracks); boxes scored at IoU ≥ 0.5",
            Check::Above(bound),
            measured,
        )
        .samples(last as usize)
        .with("coasting", figures(&coast))
        .with("without_coasting", figures(&plain))
        .with("stone_soup", figures(&ss))
        .control("the deletion rule set to zero misses (today's filter)", control)
    };
    let mut claims = vec![
        committed("gmphd.coasting.mota", "MOTA", bound_mota, coast.clear.mota(), control.clear.mota()),
        committed("gmphd.coasting.idf1", "IDF1", bound_idf1, coast.identity.idf1(), control.identity.idf1()),
    ];
    // Monte Carlo over seeds: the paired gain of coasting, as designed and with occlusions
    // (misses correlated in time, 0.2–0.8 s, once every 4 s per person) the filter does not model.
    let seeds = ctx.size(12, 5);
    let base = ctx.seed_for("gmphd.coasting.monte_carlo");
    let gain = |walkers: Walkers, coast_rule: bool| -> Result<Vec<(f64, f64)>> {
        (0..seeds as u64)
            .map(|i| {
                let (gt, det) = walkers.generate(base + i);
                let on = tracked(&model(coast_rule)?, &gt, &det)?;
                let off = tracked(&model(false)?, &gt, &det)?;
                Ok((on.clear.mota() - off.clear.mota(), on.identity.idf1() - off.identity.idf1()))
            })
            .collect()
    };
    let occluded = Walkers { occlusions_per_s: 0.25, ..Walkers::default() };
    let (gains, control_gains) = ctx.controlled(|broken| gain(Walkers::default(), !broken))?;
    let occluded_gains = gain(occluded, true)?;
    let interval = |g: &[(f64, f64)], pick: fn(&(f64, f64)) -> f64| {
        bootstrap_interval(g, 2000, 0.95, base, |s| s.iter().map(|x| pick(x)).sum::<f64>() / s.len() as f64)
    };
    let mean = |g: &[(f64, f64)], pick: fn(&(f64, f64)) -> f64| g.iter().map(pick).sum::<f64>() / g.len() as f64;
    let (lo, hi) = interval(&gains, |g| g.0);
    let (control_lo, _) = interval(&control_gains, |g| g.0);
    claims.push(
        Claim::new(
            "gmphd.coasting.monte_carlo",
            "VII (track management on the labelled filter)",
            "over seeded sequences like the committed one, the MOTA gain of coasting over the same filter without it is positive (lower end of its 95 % bootstrap interval over seeds above 0)",
            "the same filter deleting at the first miss, on the same detections",
            Check::Above(0.0),
            lo,
        )
        .samples(seeds)
        .with("mota_gain_mean", json!(mean(&gains, |g| g.0)))
        .with("mota_gain_interval", json!([lo, hi]))
        .with("idf1_gain_mean", json!(mean(&gains, |g| g.1)))
        .with("idf1_gain_interval", json!(interval(&gains, |g| g.1)))
        .with("occluded_mota_gain_mean", json!(mean(&occluded_gains, |g| g.0)))
        .with("occluded_mota_gain_interval", json!(interval(&occluded_gains, |g| g.0)))
        .with("occluded_idf1_gain_mean", json!(mean(&occluded_gains, |g| g.1)))
        .with(
            "occlusions",
            json!("0.25 per person and second, 5–20 frames each: misses correlated in time, not in the filter's model"),
        )
        .control("the deletion rule set to zero misses", control_lo),
    );
    Ok(claims)
}

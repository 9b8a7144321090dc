//! Claims `gmphd.metrics.*` against the field's reference implementations: CLEAR MOT, IDF1 and
//! HOTA equal py-motmetrics' and TrackEval's committed figures on the same sequences.

use anyhow::{Context as _, Result};
use gmphd::nalgebra::Vector2;
use gmphd::{BoundingBox, Convention, MotSequence, TrackBox, TrackPoint, clear_mot, hota, identity};
use serde::Deserialize;
use serde_json::{Value, json};

use super::super::{Check, Claim, Context, worst};

/// The sequences and both peers' figures (`xtask/peers/mot_metrics.py`).
const FIXTURE: &str = include_str!("../../../../crates/gmphd/tests/data/mot-peers.json");

#[derive(Deserialize)]
struct Fixture {
    peers: Value,
    zero_distance: f64,
    sequences: Vec<Sequence>,
}

#[derive(Deserialize)]
struct Sequence {
    kind: String,
    frames: Vec<Frame>,
    trackeval: Value,
    motmetrics: Value,
}

/// A frame's rows: `[id, x, y]` for points, `[id, left, top, width, height]` for boxes.
#[derive(Deserialize)]
struct Frame {
    truth: Vec<Vec<f64>>,
    tracks: Vec<Vec<f64>>,
}

impl Sequence {
    /// The scored sequence, its last `drop` frames left out (the controls' broken input).
    fn scored(&self, zero_distance: f64, drop: usize) -> Result<MotSequence> {
        let frames = &self.frames[..self.frames.len() - drop];
        Ok(if self.kind == "points" {
            let side = |pick: fn(&Frame) -> &Vec<Vec<f64>>| -> Vec<Vec<TrackPoint<2>>> {
                frames
                    .iter()
                    .map(|f| {
                        pick(f).iter().map(|r| TrackPoint { id: r[0] as u64, x: Vector2::new(r[1], r[2]) }).collect()
                    })
                    .collect()
            };
            MotSequence::points(&side(|f| &f.truth), &side(|f| &f.tracks), zero_distance)?
        } else {
            let side = |pick: fn(&Frame) -> &Vec<Vec<f64>>| -> Vec<Vec<TrackBox>> {
                frames
                    .iter()
                    .map(|f| {
                        pick(f)
                            .iter()
                            .map(|r| TrackBox {
                                id: r[0] as u64,
                                bbox: BoundingBox { left: r[1], top: r[2], width: r[3], height: r[4] },
                            })
                            .collect()
                    })
                    .collect()
            };
            MotSequence::boxes(&side(|f| &f.truth), &side(|f| &f.tracks))?
        })
    }
}

/// The largest difference between our figures and a peer's (a missing figure is infinitely far).
fn farthest(ours: &[(&str, f64)], peer: &Value) -> f64 {
    ours.iter().fold(0.0, |d, (key, x)| worst(d, peer[*key].as_f64().map_or(f64::INFINITY, |p| (x - p).abs())))
}

fn hota_distance(h: &gmphd::Hota, peer: &Value) -> f64 {
    let mut d = 0.0f64;
    for (key, ours) in h.named() {
        for (a, x) in ours.iter().enumerate() {
            d = worst(d, peer[key][a].as_f64().map_or(f64::INFINITY, |p| (x - p).abs()));
        }
    }
    d
}

/// The four peer claims.
pub(super) fn claims(ctx: &mut Context) -> Result<Vec<Claim>> {
    let fixture: Fixture = serde_json::from_str(FIXTURE).context("the committed peer fixture")?;
    let z = fixture.zero_distance;
    let frames: usize = fixture.sequences.iter().map(|s| s.frames.len()).sum();
    let (mut te, mut te_ctl, mut mm, mut mm_ctl, mut id, mut id_ctl, mut ho, mut ho_ctl) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for s in &fixture.sequences {
        let seq = s.scored(z, 0)?;
        // CLEAR MOT: each convention against its own peer; the control swaps them.
        let (own_te, other_te) = ctx.pick(Convention::TrackEval, Convention::PyMotMetrics);
        // Figures computed by one convention's rules, under another's names.
        let scored = |rules: Convention, names: Convention| -> Result<Vec<(&str, f64)>> {
            Ok(clear_mot(&seq, 0.5, rules)?.named(names))
        };
        te = worst(te, farthest(&scored(own_te, Convention::TrackEval)?, &s.trackeval["clear"]));
        te_ctl = worst(te_ctl, farthest(&scored(other_te, Convention::TrackEval)?, &s.trackeval["clear"]));
        let (own_mm, other_mm) = ctx.pick(Convention::PyMotMetrics, Convention::TrackEval);
        mm = worst(mm, farthest(&scored(own_mm, Convention::PyMotMetrics)?, &s.motmetrics));
        mm_ctl = worst(mm_ctl, farthest(&scored(other_mm, Convention::PyMotMetrics)?, &s.motmetrics));
        // IDF1 against both peers; the control counts pairs at a threshold 10 % higher.
        let (t_real, t_broken) = ctx.pick(0.5, 0.55);
        let both = |t: f64| -> Result<f64> {
            let i = identity(&seq, t)?;
            let te_side = farthest(&i.named(Convention::TrackEval), &s.trackeval["identity"]);
            Ok(te_side.max(farthest(&i.named(Convention::PyMotMetrics), &s.motmetrics)))
        };
        id = worst(id, both(t_real)?);
        id_ctl = worst(id_ctl, both(t_broken)?);
        // HOTA; the control scores the sequence without its last frame.
        let (d_real, d_broken) = ctx.pick(0, 1);
        ho = worst(ho, hota_distance(&hota(&s.scored(z, d_real)?), &s.trackeval["hota"]));
        ho_ctl = worst(ho_ctl, hota_distance(&hota(&s.scored(z, d_broken)?), &s.trackeval["hota"]));
    }
    let source = "xtask/peers/mot_metrics.py → crates/gmphd/tests/data/mot-peers.json";
    let n = fixture.sequences.len();
    let claim = |id: &str, statement: &str, reference: &str, measured: f64| {
        Claim::new(id, "metrics (the field's references)", statement, reference, Check::AtMost(1e-9), measured)
            .samples(frames)
            .with("sequences", json!(n))
            .with("peers", fixture.peers.clone())
            .with("fixture", json!(source))
    };
    Ok(vec![
        claim(
            "gmphd.metrics.clear_mot_trackeval",
            "CLEAR MOT under Convention::TrackEval (TP, FN, FP, IDSW, Frag, MT, PT, ML, MOTA, MOTP, recall, precision) equals TrackEval's on nine sequences of points and boxes (max |difference|)",
            "TrackEval 1.3.0's CLEAR (threshold 0.5), committed figures",
            te,
        )
        .control("the same sequences scored under py-motmetrics' convention", te_ctl),
        claim(
            "gmphd.metrics.clear_mot_motmetrics",
            "CLEAR MOT under Convention::PyMotMetrics (detections, misses, false positives, switches, fragmentations, MT, PT, ML, MOTA, MOTP as mean distance, recall, precision) equals py-motmetrics' (max |difference|)",
            "py-motmetrics 1.4.0 (MOTAccumulator, threshold at similarity 0.5), committed figures",
            mm,
        )
        .control("the same sequences scored under TrackEval's convention", mm_ctl),
        claim(
            "gmphd.metrics.idf1",
            "IDTP, IDFP, IDFN, IDF1, IDP, IDR equal both TrackEval's Identity and py-motmetrics' (max |difference| over both)",
            "TrackEval 1.3.0 and py-motmetrics 1.4.0, committed figures",
            id,
        )
        .control("pairs counted at a similarity threshold of 0.55 where the peers used 0.5", id_ctl),
        claim(
            "gmphd.metrics.hota",
            "HOTA, DetA, AssA, DetRe, DetPr, AssRe, AssPr, LocA at all 19 thresholds α equal TrackEval's (max |difference|)",
            "TrackEval 1.3.0's HOTA, committed figures",
            ho,
        )
        .control("each sequence scored without its last frame", ho_ctl),
    ])
}

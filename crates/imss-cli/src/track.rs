//! `imss track`: run the GM-PHD filter on a scenario file, or on a detector's boxes in the
//! MOTChallenge text layout, and write its tracks (and, with ground truth, their scores).

use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
use gmphd::{Anchor, ImageModel, MotScores, MotSequence, ScenarioFile, TrackBox};
use serde::Serialize;

/// Command-line options of `imss track`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// A scenario in the Vo–Ma JSON layout (see the `gmphd::scenario` docs).
    #[arg(long, conflicts_with = "mot_det", required_unless_present = "mot_det")]
    pub scenario: Option<PathBuf>,
    /// A detector's output in the MOTChallenge text layout (`frame, id, left, top, width,
    /// height, conf, …`; the id column ignored): track the chosen point of each box.
    #[arg(long)]
    pub mot_det: Option<PathBuf>,
    /// Ground truth in the MOTChallenge layout (`gt.txt`): score the tracks by CLEAR MOT, IDF1,
    /// HOTA (boxes, IoU ≥ 0.5, TrackEval's conventions) and OSPA (points, c = 100 px).
    #[arg(long, requires = "mot_det")]
    pub mot_gt: Option<PathBuf>,
    /// Which point of a box to track.
    #[arg(long, value_enum, default_value = "bottom-centre", requires = "mot_det")]
    pub point: Point,
    /// The image-plane model as JSON (`gmphd::ImageModel`; fields left out keep their pixel
    /// defaults: 25 frames per second, σ_a 400 px/s², σ_z 10 px, p_D 0.7, coasting 0.4 s).
    #[arg(long, requires = "mot_det")]
    pub model: Option<PathBuf>,
    /// Where to write the tracks in the MOTChallenge layout, for py-motmetrics or TrackEval.
    #[arg(long, requires = "mot_det")]
    pub mot_out: Option<PathBuf>,
    /// Where to write the per-step estimates and the summary (JSON).
    #[arg(long)]
    pub out: PathBuf,
}

/// The tracked point of a box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Point {
    /// The centre of the lower edge (the feet).
    BottomCentre,
    /// The centre.
    Centre,
}

/// Runs the filter and writes the output.
///
/// # Errors
/// An unreadable or invalid input, or an unwritable output.
pub fn run(args: &Args) -> Result<()> {
    match (&args.scenario, &args.mot_det) {
        (Some(path), None) => scenario(path, &args.out),
        (None, Some(det)) => detections(args, det),
        _ => bail!("give either --scenario or --mot-det"),
    }
}

fn read(path: &PathBuf) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

fn scenario(path: &PathBuf, out_path: &PathBuf) -> Result<()> {
    let scenario = ScenarioFile::from_json(&read(path)?).with_context(|| format!("in {}", path.display()))?;
    let out = scenario.run(scenario.params()?)?;
    let json = serde_json::to_string_pretty(&out)?;
    std::fs::write(out_path, json + "\n").with_context(|| format!("writing {}", out_path.display()))?;
    let s = &out.summary;
    let mot = s
        .mot
        .as_ref()
        .map_or(String::new(), |m| format!(", MOTA {:.3}, IDF1 {:.3}, HOTA {:.3}", m.mota, m.idf1, m.hota));
    println!(
        "{} scans: mean OSPA {}, mean GOSPA {}{mot}, {} labels, {:.1} µs per scan",
        out.steps.len(),
        s.ospa_mean.map_or("n/a".into(), |v| format!("{v:.3}")),
        s.gospa_mean.map_or("n/a".into(), |v| format!("{v:.3}")),
        s.labels,
        1e6 * s.seconds_per_step
    );
    Ok(())
}

/// What `imss track --mot-det` writes to `--out`.
#[derive(Debug, Serialize)]
struct DetectionRun {
    model: ImageModel,
    point: &'static str,
    frames: usize,
    detections: usize,
    tracks: usize,
    coasting_reports: usize,
    scores: Option<Scores>,
    per_frame: Vec<Vec<gmphd::ImageTrack>>,
}

/// The scores of a run against ground truth.
#[derive(Debug, Serialize)]
struct Scores {
    mota: f64,
    motp_iou: f64,
    idf1: f64,
    hota: f64,
    det_a: f64,
    ass_a: f64,
    id_switches: usize,
    fragmentations: usize,
    ospa_mean_px: f64,
}

fn detections(args: &Args, det_path: &PathBuf) -> Result<()> {
    let model: ImageModel = match &args.model {
        Some(p) => serde_json::from_str(&read(p)?).with_context(|| format!("in {}", p.display()))?,
        None => ImageModel::default(),
    };
    let anchor = match args.point {
        Point::BottomCentre => Anchor::BottomCentre,
        Point::Centre => Anchor::Centre,
    };
    let rows = gmphd::read_mot(&read(det_path)?).with_context(|| format!("in {}", det_path.display()))?;
    let truth_rows = match &args.mot_gt {
        Some(p) => Some(gmphd::read_mot(&read(p)?).with_context(|| format!("in {}", p.display()))?),
        None => None,
    };
    let last = truth_rows.iter().flatten().map(|r| r.frame).max().unwrap_or(0);
    let frames = gmphd::by_frame(&rows, last);
    if frames.is_empty() {
        bail!("{} has no detections (and there is no ground truth to say how many frames)", det_path.display());
    }
    let tracks = gmphd::track_boxes(&model, anchor, &frames)?;
    let results: Vec<gmphd::MotRow> =
        tracks.iter().enumerate().flat_map(|(k, f)| f.iter().map(move |t| t.row(k as u64 + 1))).collect();
    if let Some(path) = &args.mot_out {
        std::fs::write(path, gmphd::write_mot(&results)).with_context(|| format!("writing {}", path.display()))?;
    }
    let scores = match &truth_rows {
        Some(gt) => Some(score(gt, &tracks, anchor)?),
        None => None,
    };
    let run = DetectionRun {
        model,
        point: if anchor == Anchor::BottomCentre { "bottom-centre" } else { "centre" },
        frames: frames.len(),
        detections: rows.len(),
        tracks: results.iter().map(|r| r.id).collect::<std::collections::BTreeSet<_>>().len(),
        coasting_reports: tracks.iter().flatten().filter(|t| t.coasting).count(),
        scores,
        per_frame: tracks,
    };
    let json = serde_json::to_string_pretty(&run)?;
    std::fs::write(&args.out, json + "\n").with_context(|| format!("writing {}", args.out.display()))?;
    print!(
        "{} frames, {} detections: {} tracks ({} coasting reports)",
        run.frames, run.detections, run.tracks, run.coasting_reports
    );
    match &run.scores {
        Some(s) => println!(
            "; MOTA {:.3}, MOTP {:.3} (IoU), IDF1 {:.3}, HOTA {:.3}, {} ID switches, mean OSPA {:.1} px",
            s.mota, s.motp_iou, s.idf1, s.hota, s.id_switches, s.ospa_mean_px
        ),
        None => println!(),
    }
    Ok(())
}

/// The OSPA cut-off of `imss track --mot-gt`, px.
const OSPA_C_PX: f64 = 100.0;

fn score(gt: &[gmphd::MotRow], tracks: &[Vec<gmphd::ImageTrack>], anchor: Anchor) -> Result<Scores> {
    let truth = gmphd::truth_boxes(gt, tracks.len() as u64)?;
    let est: Vec<Vec<TrackBox>> = tracks.iter().map(|f| f.iter().map(gmphd::ImageTrack::boxed).collect()).collect();
    let s = MotScores::of(&MotSequence::boxes(&truth, &est)?);
    let point = |b: &gmphd::BoundingBox| anchor.of(b);
    let mut ospa = 0.0;
    for (t, e) in truth.iter().zip(&est) {
        let x: Vec<_> = t.iter().map(|b| point(&b.bbox)).collect();
        let y: Vec<_> = e.iter().map(|b| point(&b.bbox)).collect();
        ospa += gmphd::ospa(&x, &y, OSPA_C_PX, 1.0)?.total;
    }
    Ok(Scores {
        mota: s.clear.mota(),
        motp_iou: s.clear.motp(),
        idf1: s.identity.idf1(),
        hota: s.hota.score(),
        det_a: s.hota.det_a(),
        ass_a: s.hota.ass_a(),
        id_switches: s.clear.id_switches,
        fragmentations: s.clear.fragmentations,
        ospa_mean_px: ospa / truth.len().max(1) as f64,
    })
}

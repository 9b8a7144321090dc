//! Claims `mismatch.tracking.*` and `mismatch.system.*`: the whole loop in the realistic
//! care-home room ([`Scenario::care_home`], whose world is [`imss_system::WorldSpec::care_home`])
//! next to the same room as the models see it ([`Scenario::idealised`]).
//!
//! Frames are correlated in time (a track's error persists) and each Monte Carlo run draws
//! its own calibration errors, which bias the whole run. The NEES share is therefore judged
//! per run, with the t interval of its mean over the runs (the pooled share over 5 s blocks,
//! with Kish's design effect, is reported beside it); the fusion ratio's interval is a block
//! bootstrap over [`BLOCK_SECONDS`] blocks.

use anyhow::Result;
use gmphd::Consistency;
use imss_system::{Dithering, Mode, ModeScore, Scenario, Streams, System};
use serde_json::{Value, json};

use super::{Check, Claim, Context, stats};

/// The length of the blocks of frames the intervals resample (s).
const BLOCK_SECONDS: f64 = 5.0;

/// The band probability of the consistency tests.
const LEVEL: f64 = 0.95;

/// The non-inferiority margin of fusion against the better single sensor: fused OSPA at most
/// this factor of it.
const MARGIN: f64 = 1.05;

/// One room's runs: the three sensor choices on one stream.
struct Runs {
    streams: Streams,
    scores: Vec<(Mode, ModeScore)>,
}

impl Runs {
    fn of(system: &System) -> Result<Self> {
        let streams = system.simulate(Dithering::Off)?;
        let scores = Mode::ALL.iter().map(|&m| Ok((m, system.track(&streams, m)?))).collect::<Result<_>>()?;
        Ok(Self { streams, scores })
    }

    fn score(&self, mode: Mode) -> &ModeScore {
        &self.scores.iter().find(|(m, _)| *m == mode).expect("every mode is run").1
    }

    /// The room's figures for the report: per sensor choice OSPA, MOTA, IDF1, HOTA, switches,
    /// NEES and NIS.
    fn summary(&self) -> Result<Value> {
        let mut out = serde_json::Map::new();
        for (m, s) in &self.scores {
            let nees = Consistency::of(&s.nees, 2, LEVEL).ok();
            let nis = Consistency::of(&s.nis, 2, LEVEL).ok();
            out.insert(
                m.name().into(),
                json!({
                    "mean_ospa": s.mean_ospa,
                    "switches": s.switches,
                    "mota": s.mot.as_ref().map(|x| x.mota),
                    "idf1": s.mot.as_ref().map(|x| x.idf1),
                    "hota": s.mot.as_ref().map(|x| x.hota),
                    "nees_mean": nees.as_ref().map(|c| c.mean),
                    "nees_inside": nees.as_ref().map(|c| c.inside),
                    "nis_mean": nis.as_ref().map(|c| c.mean),
                    "nis_inside": nis.as_ref().map(|c| c.inside),
                }),
            );
        }
        Ok(Value::Object(out))
    }
}

/// The frames of one block.
fn block_frames(scenario: &Scenario) -> usize {
    ((BLOCK_SECONDS * scenario.frame_rate).round() as usize).max(1)
}

/// The share of frames whose average NEES lies inside its per-frame χ² band, with Kish's
/// design effect over blocks of frames: `(share, frames with a value, deff)`.
fn nees_inside(values: &[Vec<f64>], block: usize) -> Result<(f64, usize, f64)> {
    let c = Consistency::of(values, 2, LEVEL)?;
    let inside: Vec<Option<bool>> =
        c.per_step.iter().zip(&c.bands).map(|(m, (lo, hi))| (!m.is_nan()).then(|| lo <= m && m <= hi)).collect();
    let clusters: Vec<(usize, usize)> = stats::blocks(&inside, block)
        .iter()
        .map(|b| (b.iter().filter(|v| **v == Some(true)).count(), b.iter().filter(|v| v.is_some()).count()))
        .filter(|(_, n)| *n > 0)
        .collect();
    let n = clusters.iter().map(|c| c.1).sum();
    Ok((c.inside, n, stats::design_effect(&clusters)))
}

/// Per block, `(fused, better single sensor)` summed OSPA: the groups of the fusion ratio's
/// bootstrap.
fn ospa_blocks(runs: &Runs, fused: &ModeScore, block: usize) -> Vec<(f64, f64, f64)> {
    let (v, r) = (runs.score(Mode::Vision), runs.score(Mode::Rfid));
    (0..fused.ospa.len())
        .collect::<Vec<_>>()
        .chunks(block)
        .map(|ks| {
            let sum = |s: &ModeScore| ks.iter().map(|&k| s.ospa[k]).sum::<f64>();
            (sum(fused), sum(v), sum(r))
        })
        .collect()
}

/// The pooled ratio of fused OSPA to the better single sensor's (the better chosen on the
/// whole run, as a user would choose it).
fn ratio<'a>(blocks: impl IntoIterator<Item = &'a (f64, f64, f64)>) -> f64 {
    let (f, v, r) = blocks.into_iter().fold((0.0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
    f / super::super::least(v, r)
}

/// The vision detections of `streams` with their covariances divided by `factor`.
fn understated(streams: &Streams, factor: f64) -> Streams {
    let mut out = streams.clone();
    for f in &mut out.frames {
        for ms in f.vision.iter_mut().flatten() {
            for m in ms.iter_mut() {
                if let Ok(deflated) = m.with_covariance(m.r() / factor) {
                    *m = deflated;
                }
            }
        }
    }
    out
}

/// A consistency claim's per-run shares inside the band, measured and control (swapped
/// under fault injection), with the half-width of the t interval of the measured mean.
struct PerRun {
    share: f64,
    control: f64,
    half: f64,
    shares: Vec<f64>,
    control_shares: Vec<f64>,
}

/// Per frame, the NEES values of every run pooled (Bar-Shalom's average over Monte Carlo runs).
fn pooled(runs: &[Vec<Vec<f64>>]) -> Vec<Vec<f64>> {
    let frames = runs.iter().map(Vec::len).max().unwrap_or(0);
    (0..frames).map(|k| runs.iter().filter_map(|r| r.get(k)).flatten().copied().collect()).collect()
}

/// Runs every `mismatch.tracking.*` and `mismatch.system.*` claim.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let duration = if ctx.quick { 40.0 } else { 120.0 };
    let monte_carlo = ctx.size(8, 3);
    let room = |seed: u64| {
        let mut s = Scenario::care_home();
        s.seed = seed;
        s.duration = duration;
        s
    };
    let real = room(ctx.seed_for("mismatch.system.scenario"));
    let mut ideal = Scenario::idealised();
    ideal.seed = real.seed;
    ideal.duration = duration;
    let block = block_frames(&real);
    let system = System::new(real.clone())?;
    let runs = Runs::of(&system)?;
    let idealised = Runs::of(&System::new(ideal)?)?;
    let fused = runs.score(Mode::Fused);
    let mut claims = Vec::new();

    // 1. NEES and NIS of the fused tracker over Monte Carlo runs (each its own calibration
    //    errors, radio channel and detections). The control tracks the same streams with the
    //    pairs' static biases not considered: the detections' systematic errors (calibration,
    //    body offset) taken for white noise, which the filter then averages away.
    let white = |scenario: &Scenario| -> Result<System> {
        let mut s = scenario.clone();
        s.tracker.consider_bias = false;
        Ok(System::new(s)?)
    };
    //    The NIS does not show a bias the track shares with the detections, so its control
    //    understates the detections' own (random) covariance four times instead.
    let ignoring = white(&real)?.track(&runs.streams, Mode::Fused)?;
    let overconfident = system.track(&understated(&runs.streams, 4.0), Mode::Fused)?;
    let (mut nees, mut nees_control) = (vec![fused.nees.clone()], vec![ignoring.nees]);
    let (mut nis, mut nis_control) = (vec![fused.nis.clone()], vec![overconfident.nis]);
    for r in 1..monte_carlo {
        let scenario = room(ctx.seed_for(&format!("mismatch.tracking.{r}")));
        let sys = System::new(scenario.clone())?;
        let streams = sys.simulate(Dithering::Off)?;
        let own = sys.track(&streams, Mode::Fused)?;
        nees.push(own.nees);
        nees_control.push(white(&scenario)?.track(&streams, Mode::Fused)?.nees);
        nis.push(own.nis);
        nis_control.push(sys.track(&understated(&streams, 4.0), Mode::Fused)?.nis);
    }
    let mean = |v: &[Vec<f64>]| Consistency::of(v, 2, LEVEL).map(|c| c.mean).unwrap_or(f64::NAN);
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    // The runs are the independent units (each draws its own calibration errors, which bias
    // a whole run): the share inside the single-run band per run, and the t interval of its
    // mean over the runs. The interval's spread is the room's own (its runs' shares),
    // whichever side is measured, so that a broken model's wider spread cannot widen the
    // check it is judged by.
    let per_run = |values: &[Vec<Vec<f64>>], broken: &[Vec<Vec<f64>>]| -> Result<PerRun> {
        let shares = |runs: &[Vec<Vec<f64>>]| -> Result<Vec<f64>> {
            runs.iter().map(|v| Ok(Consistency::of(v, 2, LEVEL)?.inside)).collect()
        };
        let (own, control) = (shares(values)?, shares(broken)?);
        let own_mean = mean_of(&own);
        let sd = (own.iter().map(|x| (x - own_mean).powi(2)).sum::<f64>() / (own.len().max(2) - 1) as f64).sqrt();
        let half = stats::t_quantile(0.975, (monte_carlo.max(2) - 1) as f64) * sd / (monte_carlo as f64).sqrt();
        let (a, b) = ctx.pick(own, control);
        Ok(PerRun { share: mean_of(&a), control: mean_of(&b), half, shares: a, control_shares: b })
    };
    let nees_runs = per_run(&nees, &nees_control)?;
    let nis_runs = per_run(&nis, &nis_control)?;
    let means = |v: &[Vec<Vec<f64>>]| v.iter().map(|r| mean(r)).collect::<Vec<f64>>();
    let (nees_means, nis_means) = (means(&nees), means(&nis));
    let (nees, nees_control) = (pooled(&nees), pooled(&nees_control));
    let (nis, nis_control) = (pooled(&nis), pooled(&nis_control));
    let (measured, control) = ctx.pick(&nees, &nees_control);
    let (pooled_share, n, deff) = nees_inside(measured, block)?;
    const CONTROL: &str = "the pairs' static biases not considered (tracker.consider_bias = false): the detections' calibration and body-offset errors taken for white noise";
    claims.push(
        Claim::new(
            "mismatch.tracking.nees",
            "VII, IX",
            "the realistic care-home room (correlated radio shadowing with walls, bodies and outliers; people hiding each other; correlated misses; pixel noise; the torso's surface for its axis; calibration errors drawn per run): share of frames whose NEES of the fused tracker's matched estimates (2 degrees of freedom, against the truth) lies inside its 95 % χ² band, per Monte Carlo run, averaged over the runs; 0.95 within the t interval of that mean over the runs (the runs are the independent units: each draws its own calibration errors)",
            "Bar-Shalom, Li & Kirubarajan 2001, §5.4: a consistent filter's NEES is χ² with 2 degrees of freedom per estimate; 95 % of frames inside the 95 % band",
            Check::Absolute { reference: LEVEL, tolerance: nees_runs.half },
            nees_runs.share,
        )
        .samples(n)
        .with("runs", json!(monte_carlo))
        .with("share_per_run", json!(nees_runs.shares))
        .with("control_share_per_run", json!(nees_runs.control_shares))
        .with("pooled_over_runs", json!({"share": pooled_share, "design_effect_5s_blocks": deff, "note": "the NEES averaged over the runs per frame against the χ²/runs band: the runs' calibration biases do not average out in three or eight runs, so this share is reported, not judged"}))
        .with("mean_nees_per_run", json!(nees_means))
        .with("mean_nees", json!({"realistic": mean(measured), "idealised": mean(&idealised.score(Mode::Fused).nees), "biases_ignored": mean(control)}))
        .with("error_budget", json!(real.cameras.error_budget))
        .with("world", json!(real.world))
        .control(CONTROL, nees_runs.control),
    );
    let (measured, control) = ctx.pick(&nis, &nis_control);
    claims.push(
        Claim::new(
            "mismatch.tracking.nis",
            "VII, IX",
            "the realistic care-home room: share of frames whose mean NIS of the fused tracker (per sensor update, each track's nearest measurement within the 0.999 gate; 2 degrees of freedom; the innovation covariance with the consider terms of each pair's static bias) lies inside its 95 % χ² band, per Monte Carlo run, averaged over the runs; 0.95 within the t interval of that mean over the runs",
            "Bar-Shalom, Li & Kirubarajan 2001, §5.4: a consistent filter's NIS is χ² with 2 degrees of freedom per innovation; 95 % of frames inside the 95 % band",
            Check::Absolute { reference: LEVEL, tolerance: nis_runs.half },
            nis_runs.share,
        )
        .samples(measured.iter().filter(|v| !v.is_empty()).count())
        .with("runs", json!(monte_carlo))
        .with("share_per_run", json!(nis_runs.shares))
        .with("control_share_per_run", json!(nis_runs.control_shares))
        .with("mean_nis_per_run", json!(nis_means))
        .with("mean_nis", json!({"realistic": mean(measured), "idealised": mean(&idealised.score(Mode::Fused).nis), "vision_understated_4x": mean(control)}))
        .with("note", json!("the nearest measurement is the one scored, which biases the NIS low where measurements crowd, and the gate thins its top: both make the mean slightly below 2"))
        .control("the vision detections' (random) covariances understated four times", nis_runs.control),
    );

    // 2. Fusion against the better single sensor, in the realistic room: non-inferiority
    //    within 5 %, judged by the upper end of the 95 % block-bootstrap interval of the
    //    pooled ratio. The control fuses misregistered, overconfident RFID fixes
    //    (`misregistered`).
    let mut overconfident = runs.streams.clone();
    for f in &mut overconfident.frames {
        if let Some(fixes) = &mut f.rfid {
            for m in fixes.iter_mut() {
                if let Ok(broken) = crate::validate::misregistered(m) {
                    *m = broken;
                }
            }
        }
    }
    let fused_control = system.track(&overconfident, Mode::Fused)?;
    let (real_fused, broken_fused) = ctx.pick(fused, &fused_control);
    let boot = ctx.seed_for("mismatch.system.fusion.bootstrap");
    let interval = |s: &ModeScore| {
        stats::bootstrap_interval(&ospa_blocks(&runs, s, block), 2000, 0.95, boot, |b| ratio(b.iter().copied()))
    };
    let (lo, hi) = interval(real_fused);
    let (_, control_hi) = interval(broken_fused);
    let ideal_blocks = ospa_blocks(&idealised, idealised.score(Mode::Fused), block);
    claims.push(
        Claim::new(
            "mismatch.system.fusion",
            "IV, VII",
            "the realistic care-home room: mean OSPA of fused tracking / the better of vision-only and RFID-only (c = 1 m, p = 2), upper end of its 95 % bootstrap interval over 5 s blocks; fusion must not be worse than the better sensor by more than 5 % (in this room it does not beat vision clearly: see the pooled ratio and the idealised room's)",
            "a fused tracker must never lose to its better sensor; the idealised room's claim (system.fusion.ospa) asks it to win by 10 %",
            Check::AtMost(MARGIN),
            hi,
        )
        .samples(fused.ospa.len())
        .with("pooled_ratio", json!(ratio(&ospa_blocks(&runs, fused, block))))
        .with("interval_95", json!([lo, hi]))
        .with("idealised_pooled_ratio", json!(ratio(&ideal_blocks)))
        .with("realistic", runs.summary()?)
        .with("idealised", idealised.summary()?)
        .control("the RFID fixes 2 m off along x and their covariance understated a hundred times", control_hi),
    );
    Ok(claims)
}

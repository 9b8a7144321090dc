//! Claims `events.*`: recognition and decision (the thesis's Chapter 1, functions five and
//! six) in the realistic care-home room of [`Scenario::care_home_evening`] — falls recognised
//! from the tracks' torso heights, how soon, how seldom falsely, and what each sensor kind
//! adds, and what the pairs' model of people hiding one another (`tracker.expect_occlusion`)
//! is worth; the scores of every event kind per sensor kind go to the table `events-modes`.

use anyhow::Result;
use imss_cli::report::Table;
use imss_system::events::{EventScores, recognise};
use imss_system::imss_core::PositionMeasurement;
use imss_system::{Dithering, Event, EventKind, Mode, ModeScore, Scenario, Streams, System};
use serde_json::json;

use super::parallel;
use super::stats::bootstrap_interval;
use super::{Check, Claim, Context};

/// The recall of falls in the cameras' view a care home needs (issue 21).
const FALL_RECALL: f64 = 0.95;

/// The median time from a fall to its alarm a care home needs (s).
const FALL_LATENCY: f64 = 3.0;

/// False fall alarms per day of normal activity a care home accepts.
const FALSE_FALLS_PER_DAY: f64 = 1.0;

/// `streams` with every detection's height removed: the height channel switched off.
fn without_heights(streams: &Streams) -> Result<Streams> {
    let mut out = streams.clone();
    for f in &mut out.frames {
        for ms in f.vision.iter_mut().flatten() {
            for m in ms.iter_mut() {
                *m = PositionMeasurement::from_parts(m.time(), m.sensor(), *m.z(), *m.r())?;
            }
        }
    }
    Ok(out)
}

/// Whether a true event happened in the cameras' view: outside every privacy zone, and for a
/// fall (or its time on the floor) with the person in some pair's view before, at and after
/// the drop (`imss_system::events::truth`).
fn seen(e: &Event) -> bool {
    !e.evidence.private && (e.evidence.cameras || !matches!(e.kind, EventKind::Fall | EventKind::OnFloor))
}

/// The events of the truth that happen in the cameras' view ([`seen`]).
fn in_view(truth: &[Event]) -> Vec<Event> {
    truth.iter().filter(|e| seen(e)).cloned().collect()
}

/// One seed's run of the evening: its truth and, per sensor kind, the recognised events'
/// scores; and the controls' scores for fused sensing.
struct Evening {
    truth: Vec<Event>,
    modes: Vec<(Mode, EventScores)>,
    /// Fused, on the height-stripped streams.
    no_height: EventScores,
    /// Fused, with a recogniser that confirms a fall only after 5 s.
    slow: EventScores,
    /// The private falls recognised (in any mode).
    private_falls: usize,
    /// Fused, with pairs that expect nobody hidden (`tracker.expect_occlusion` off).
    unaware: EventScores,
    /// Fused mean OSPA (m) with pairs that expect nobody hidden minus with pairs that expect
    /// the other tracks to hide people, in the evening's world and in the same evening where
    /// people hide nobody (`[world][real, broken]`, see [`occlusion_gain`]).
    occlusion_gain: [[f64; 2]; 2],
}

/// The fused mean OSPA of `scenario`'s run with the pairs unaware of people hiding one another
/// minus that of the run with them aware (m), on `streams` (simulated for it when `None`); and
/// the same with the aware side broken (its bodies hiding nobody: the unaware model, tracked
/// again); and the unaware run.
fn occlusion_gain(scenario: &Scenario, streams: Option<&Streams>) -> Result<([f64; 2], ModeScore)> {
    let aware = System::new(scenario.clone())?;
    let simulated;
    let streams = match streams {
        Some(s) => s,
        None => {
            simulated = aware.simulate(Dithering::Off)?;
            &simulated
        }
    };
    let mut blind = scenario.clone();
    blind.tracker.expect_occlusion = false;
    let unaware = System::new(blind)?;
    let (on, off) = (aware.track(streams, Mode::Fused)?, unaware.track(streams, Mode::Fused)?);
    let broken = unaware.track(streams, Mode::Fused)?;
    Ok(([off.mean_ospa - on.mean_ospa, off.mean_ospa - broken.mean_ospa], off))
}

fn evening(seed: u64) -> Result<Evening> {
    let mut scenario = Scenario::care_home_evening();
    scenario.seed = seed;
    let system = System::new(scenario.clone())?;
    let streams = system.simulate(Dithering::Off)?;
    let truth = system.true_events()?;
    let visible = in_view(&truth);
    let mut modes = Vec::new();
    let mut fused = None;
    let mut private_falls = 0;
    for mode in Mode::ALL {
        let score = system.track(&streams, mode)?;
        private_falls += score.events.iter().filter(|e| e.kind == EventKind::Fall && e.evidence.private).count();
        modes.push((mode, system.score_events(&visible, &score.events)?));
        if mode == Mode::Fused {
            fused = Some(score);
        }
    }
    let fused = fused.ok_or_else(|| anyhow::anyhow!("no fused run"))?;
    let stripped = without_heights(&streams)?;
    let blind = system.track(&stripped, Mode::Fused)?;
    let no_height = system.score_events(&visible, &blind.events)?;
    let mut slow_scenario = scenario.clone();
    slow_scenario.events.fall_confirm = 5.0;
    let slow = system.score_events(&visible, &recognise(&slow_scenario, &fused.tracks)?)?;
    let (gain, unaware) = occlusion_gain(&scenario, Some(&streams))?;
    let unaware = system.score_events(&visible, &unaware.events)?;
    let mut open = scenario.clone();
    open.world.detector.occlusion = false;
    let (open_gain, _) = occlusion_gain(&open, None)?;
    Ok(Evening { truth, modes, no_height, slow, private_falls, unaware, occlusion_gain: [gain, open_gain] })
}

/// Matched, true and recognised counts of `kind`, summed over `scores`.
fn pooled<'a>(scores: impl Iterator<Item = &'a EventScores>, kind: EventKind) -> (usize, usize, usize) {
    scores.fold((0, 0, 0), |(m, t, r), s| {
        let k = s.of(kind);
        (m + k.matched, t + k.truth, r + k.recognised)
    })
}

/// The matched falls' latencies (s), pooled.
fn latencies<'a>(scores: impl Iterator<Item = &'a EventScores>, kind: EventKind) -> Vec<f64> {
    scores.flat_map(|s| s.latencies.iter().filter(|(k, _)| *k == kind).map(|(_, l)| *l).collect::<Vec<_>>()).collect()
}

fn median(v: &[f64]) -> f64 {
    imss_system::imss_core::stats::quantile(v, 0.5).unwrap_or(f64::NAN)
}

/// The one-sided 95 % upper bound on a Poisson rate from `n` events in `exposure` units: the
/// `$\lambda$` with `$P(X \le n; \lambda) = 0.05$`, by bisection.
fn poisson_upper(n: usize, exposure: f64) -> f64 {
    let cdf = |lambda: f64| {
        let (mut term, mut sum) = ((-lambda).exp(), 0.0);
        for k in 0..=n {
            if k > 0 {
                term *= lambda / k as f64;
            }
            sum += term;
        }
        sum
    };
    let (mut lo, mut hi) = (0.0, 10.0 + 10.0 * n as f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) > 0.05 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi / exposure
}

/// The evening without its falls ([`Scenario::care_home_normal_evening`]), for the
/// false-alarm rate.
fn normal_day(seed: u64) -> Result<(System, Streams)> {
    let mut scenario = Scenario::care_home_normal_evening();
    scenario.seed = seed;
    let system = System::new(scenario)?;
    let streams = system.simulate(Dithering::Off)?;
    Ok((system, streams))
}

/// Runs every `events.*` claim and writes the table of the event scores per sensor kind.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let seeds = ctx.size(8, 3);
    let evening_seeds: Vec<u64> = (0..seeds).map(|k| ctx.seed_for(&format!("events.evening.{k}"))).collect();
    let runs = parallel::runs(seeds, |k| evening(evening_seeds[k]))?;
    let fused = || runs.iter().map(|r| &r.modes.iter().find(|(m, _)| *m == Mode::Fused).expect("three modes").1);
    let mode_scores =
        |mode: Mode| runs.iter().map(move |r| &r.modes.iter().find(|(m, _)| *m == mode).expect("three").1);
    let recall = |(m, t, _): (usize, usize, usize)| if t == 0 { f64::NAN } else { m as f64 / t as f64 };
    // Falls in view: recall, and its control on the height-stripped streams.
    let falls = pooled(fused(), EventKind::Fall);
    let (fall_recall, fall_control) =
        ctx.pick(recall(falls), recall(pooled(runs.iter().map(|r| &r.no_height), EventKind::Fall)));
    let lat = latencies(fused(), EventKind::Fall);
    let slow_lat = latencies(runs.iter().map(|r| &r.slow), EventKind::Fall);
    let (fall_latency, latency_control) = ctx.pick(median(&lat), median(&slow_lat));
    let p95 = imss_system::imss_core::stats::quantile(&lat, 0.95).unwrap_or(f64::NAN);
    let private_truth: usize =
        runs.iter().map(|r| r.truth.iter().filter(|e| e.kind == EventKind::Fall && e.evidence.private).count()).sum();
    let private_seen: usize = runs.iter().map(|r| r.private_falls).sum();
    let unseen_falls: usize = runs
        .iter()
        .map(|r| r.truth.iter().filter(|e| e.kind == EventKind::Fall && !e.evidence.private && !seen(e)).count())
        .sum();
    let unaware_recall = recall(pooled(runs.iter().map(|r| &r.unaware), EventKind::Fall));
    // What the pairs' occlusion model is worth where people hide one another, beyond what it
    // is worth where they hide nobody: the paired OSPA gains over the seeds.
    let boot = ctx.seed_for("events.occlusion.bootstrap");
    let gains = |world: usize, side: usize| runs.iter().map(|r| r.occlusion_gain[world][side]).collect::<Vec<f64>>();
    let interval =
        |g: &[f64]| bootstrap_interval(g, 2000, 0.95, boot, |s| s.iter().copied().sum::<f64>() / s.len() as f64);
    let mean = |g: &[f64]| g.iter().sum::<f64>() / g.len().max(1) as f64;
    let beyond = |side: usize| gains(0, side).iter().zip(gains(1, side)).map(|(a, b)| a - b).collect::<Vec<f64>>();
    let (beyond_real, beyond_broken) = ctx.pick(beyond(0), beyond(1));
    let (occluding, open) = (gains(0, 0), gains(1, 0));
    let per_mode_fall: Vec<(Mode, f64)> =
        Mode::ALL.iter().map(|&m| (m, recall(pooled(mode_scores(m), EventKind::Fall)))).collect();
    let fall_of = |m: Mode| per_mode_fall.iter().find(|(k, _)| *k == m).map_or(f64::NAN, |(_, r)| *r);
    let (fusion_gain, fusion_control) = ctx.pick(
        fall_of(Mode::Fused) - fall_of(Mode::Vision),
        recall(pooled(runs.iter().map(|r| &r.no_height), EventKind::Fall)) - fall_of(Mode::Vision),
    );
    // False falls in normal activity, per day; the control takes a seated torso for a fall.
    let normal = ctx.size(144, 6);
    let normal_seeds: Vec<u64> = (0..normal).map(|k| ctx.seed_for(&format!("events.normal.{k}"))).collect();
    let days = parallel::runs(normal, |k| {
        let (system, streams) = normal_day(normal_seeds[k])?;
        let score = system.track(&streams, Mode::Fused)?;
        let falls = score.events.iter().filter(|e| e.kind == EventKind::Fall).count();
        let mut careless = system.scenario().clone();
        careless.events.fall_high = 1.0;
        careless.events.fall_low = 0.8;
        careless.events.fall_window = 4.0;
        let control = recognise(&careless, &score.tracks)?.iter().filter(|e| e.kind == EventKind::Fall).count();
        Ok((falls, control, system.scenario().duration / 3600.0))
    })?;
    let false_falls: usize = days.iter().map(|d| d.0).sum();
    let false_control: usize = days.iter().map(|d| d.1).sum();
    let hours: f64 = days.iter().map(|d| d.2).sum();
    let per_day = |n: usize| n as f64 / hours * 24.0;
    let (false_rate, false_rate_control) = ctx.pick(per_day(false_falls), per_day(false_control));
    // The table: every kind, every sensor kind, pooled over the seeds.
    let mut rows = Vec::new();
    for mode in Mode::ALL {
        for kind in EventKind::ALL {
            let (m, t, r) = pooled(mode_scores(mode), kind);
            let l = latencies(mode_scores(mode), kind);
            let h: f64 = mode_scores(mode).map(|s| s.hours).sum();
            let cell = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "–".into() };
            rows.push(vec![
                mode.name().to_owned(),
                kind.name().to_owned(),
                t.to_string(),
                r.to_string(),
                m.to_string(),
                cell(if r == 0 { f64::NAN } else { m as f64 / r as f64 }),
                cell(recall((m, t, r))),
                cell(median(&l)),
                cell(imss_system::imss_core::stats::quantile(&l, 0.95).unwrap_or(f64::NAN)),
                cell((r - m) as f64 / h),
            ]);
        }
    }
    ctx.figures.tables.push(Table {
        id: "events-modes".into(),
        title: format!(
            "Events in the care-home evening ({seeds} seeds of 10 min; events in the cameras' view), per sensor kind: a recognised event matches a true one of the same kind and person (the one nearest its place, within 1 m) starting from 2 s before to the kind's window after it"
        ),
        header: ["sensing", "event", "true", "recognised", "matched", "precision", "recall", "latency median (s)", "latency p95 (s)", "false alarms / h"]
            .map(String::from)
            .to_vec(),
        rows,
    });
    Ok(vec![
        Claim::new(
            "events.fall.recall",
            "Chapter 1 (recognition)",
            "fused sensing in the realistic care-home evening: share of the scripted falls in the cameras' view (the person in some pair's view before, at and after the drop) recognised (the same person, from 2 s before to 10 s after the fall), pooled over the seeds",
            "a care home's need (issue 21): at least 0.95",
            Check::AtLeast(FALL_RECALL),
            fall_recall,
        )
        .samples(falls.1)
        .with("falls", json!({"true": falls.1, "recognised": falls.2, "matched": falls.0}))
        .with("per_mode_recall", json!(per_mode_fall.iter().map(|(m, r)| (m.name(), *r)).collect::<std::collections::BTreeMap<_, _>>()))
        .with("occlusion_unaware_recall", json!({"recall": unaware_recall, "note": "the same streams tracked with pairs that expect nobody hidden (tracker.expect_occlusion off)"}))
        .with("private", json!({"falls": private_truth, "recognised": private_seen, "note": "falls in the private bathroom, where no camera looks: the radio tells no height, so none is recognised (the honest hard case)"}))
        .with("out_of_view", json!({"falls": unseen_falls, "note": "falls outside the privacy zones where no pair saw the person 2 s and 1 s before the drop, at it, and half a second after it (e.g. a visitor who falls as they walk into view): not counted in the recall, since a recogniser of heights needs the person upright and on the floor in view"}))
        .control("the detections' height channel switched off (the tracks keep their prior height)", fall_control),
        Claim::new(
            "events.fall.latency",
            "Chapter 1 (recognition)",
            "fused sensing: median time from a fall's start to its alarm, over the matched falls (s)",
            "a care home's need (issue 21): under 3 s",
            Check::Below(FALL_LATENCY),
            fall_latency,
        )
        .samples(lat.len())
        .with("p95_s", json!(p95))
        .control("a recogniser that confirms a fall only after 5 s on the floor", latency_control),
        Claim::new(
            "events.fall.false_alarms",
            "Chapter 1 (decision)",
            "fused sensing: false fall alarms per simulated day of normal activity (the evening without its falls: walking, standing, crouching, sitting, lying in bed, leaving)",
            "a care home's need (issue 21): at most one a day",
            Check::AtMost(FALSE_FALLS_PER_DAY),
            false_rate,
        )
        .with("hours", json!(hours))
        .with("false_falls", json!(false_falls))
        .with("upper_95_per_day", json!(poisson_upper(false_falls, hours / 24.0)))
        .with("note", json!("the point estimate; the 95 % upper bound needs about three simulated days without an alarm to fall below one a day (the full run simulates one)"))
        .control("a recogniser that takes a seated or crouching torso for a fall (low 0.8 m, high 1.0 m, within 4 s)", false_rate_control),
        Claim::new(
            "events.fall.fusion",
            "Chapter 1, IV",
            "fall recall of fused sensing minus that of vision alone: RFID adds no height (its tracks carry the prior's variance), so fusion recognises falls as well as vision and no better; RFID alone recognises none",
            "fusion must not lose falls vision finds: difference at least −0.05",
            Check::AtLeast(-0.05),
            fusion_gain,
        )
        .with("per_mode_recall", json!(per_mode_fall.iter().map(|(m, r)| (m.name(), *r)).collect::<std::collections::BTreeMap<_, _>>()))
        .control("fused sensing on the height-stripped detections", fusion_control),
        Claim::new(
            "events.occlusion.ospa",
            "VII, IX (the detection model)",
            "fused sensing in the evening: the mean OSPA (m) of the tracker whose pairs expect nobody hidden minus that of the tracker whose pairs expect the last frame's other tracks to hide people behind them (bodies of 0.2 m radius, 1.7 m tall), on the same detections, where people hide one another from the cameras less the same gain where they hide nobody (the part of the gain that is the occlusion's); the lower end of its 95 % bootstrap interval over the seeds",
            "the same tracker with the occlusion-unaware detection model, in the same evening with people hiding nobody: the gain must be the occlusion's beyond the seeds' spread (above 0)",
            Check::Above(0.0),
            interval(&beyond_real).0,
        )
        .samples(runs.len())
        .with("gain_mean_m", json!(mean(&occluding)))
        .with("gain_interval_m", json!(interval(&occluding)))
        .with("no_occlusion_world", json!({"gain_mean_m": mean(&open), "gain_interval_m": interval(&open), "note": "what the model gains (or costs) where its bodies hide no one in the world: it lowers a pair's detection probability behind every other track, which softens every miss there, whatever its cause; the claim counts only the gain beyond it"}))
        .with("fall_recall", json!({"aware": fall_of(Mode::Fused), "unaware": unaware_recall}))
        .control("the aware side's bodies hiding nobody (the unaware model against itself)", interval(&beyond_broken).0),
    ])
}

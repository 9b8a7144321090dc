//! Claims `system.*`: the whole loop on the built-in care-home room — fusion against each
//! sensor kind alone, identity through an occlusion thanks to RFID, dithering in the loop, and
//! determinism.

use anyhow::Result;
use imss_system::{Mode, ModeScore, MovingRun, Scenario, Streams, System, TAG_IDENTITY};
use plotters::prelude::*;
use serde_json::json;

use super::{Check, Claim, Context, Table};
use crate::plot::{err, palette};

/// Scenario seeds of the occlusion sweep.
const SWEEP: usize = 12;

/// Scenario seeds of the moving-camera sweep.
const MOVING_SWEEP: usize = 6;

/// Person-frames in some pair's view.
fn seen(s: &Streams) -> usize {
    s.frames.iter().map(|f| f.seen.iter().filter(|v| **v).count()).sum()
}

/// Every run of one scenario that the report shows: the three sensor choices on the plain
/// streams, the gate turned off, dithering, and one moving pair against the same pair standing.
pub struct Runs {
    /// The streams without dithering.
    pub plain: Streams,
    /// The streams with dithering.
    pub dithered: Streams,
    /// Vision, RFID and fused tracking of `plain`, gated.
    pub scores: Vec<(Mode, ModeScore)>,
    /// Vision and fused tracking of `plain` without the quality gate.
    pub ungated: [ModeScore; 2],
    /// The closed loop with `moving.pairs` moving pairs.
    pub moving: MovingRun,
    /// The same pairs standing at their first pose.
    pub still: MovingRun,
}

impl Runs {
    /// Runs everything for `system`.
    ///
    /// # Errors
    /// Invalid scenarios; planner or tracker failures.
    pub fn new(system: &System) -> Result<Self> {
        let plain = system.simulate(false)?;
        let dithered = system.simulate(true)?;
        let scores = Mode::ALL.iter().map(|&m| Ok((m, system.track(&plain, m)?))).collect::<Result<_>>()?;
        let ungated = [system.track_with(&plain, Mode::Vision, None)?, system.track_with(&plain, Mode::Fused, None)?];
        let moving = system.run_moving(false)?;
        let still = standing(&system.scenario)?;
        Ok(Self { plain, dithered, scores, ungated, moving, still })
    }

    /// The score of one mode on the plain streams.
    pub fn score(&self, m: Mode) -> &ModeScore {
        self.scores.iter().find(|(k, _)| *k == m).map(|(_, s)| s).unwrap_or(&self.scores[0].1)
    }

    /// Writes the system plots and the evaluation table into `ctx`.
    ///
    /// # Errors
    /// A plot that cannot be written.
    pub fn draw(&self, ctx: &mut Context, system: &System) -> Result<()> {
        let fused = self.score(Mode::Fused);
        plot_ospa(ctx, &self.scores, system.scenario.frame_rate)?;
        plot_tracks(ctx, system, &self.plain, fused)?;
        plot_small_multiples(ctx, system, &self.plain, fused)?;
        plot_quality(ctx, system, &self.plain)?;
        plot_moving(ctx, &self.moving, &self.still, system.scenario.frame_rate)?;
        let [uv, uf] = &self.ungated;
        ctx.tables.push(evaluation(system, &self.dithered, &self.scores, [uv, uf], [&self.moving, &self.still])?);
        Ok(())
    }
}

/// The moving pairs of `scenario` standing still at their first pose.
fn standing(scenario: &Scenario) -> Result<MovingRun> {
    let mut still = scenario.clone();
    still.moving.replan_seconds = 2.0 * scenario.duration;
    Ok(System::new(still)?.run_moving(false)?)
}

/// Runs every `system.*` claim and writes the system plots and the evaluation table.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut scenario = Scenario::care_home();
    scenario.seed = ctx.seed_for("system.scenario");
    let system = System::new(scenario.clone())?;
    let runs = Runs::new(&system)?;
    runs.draw(ctx, &system)?;
    let Runs { plain, dithered, moving, still, .. } = &runs;
    let (vision, rfid, fused) = (runs.score(Mode::Vision), runs.score(Mode::Rfid), runs.score(Mode::Fused));
    let [ungated_vision, ungated_fused] = &runs.ungated;
    let mut claims = vec![
        Claim::new(
            "system.plan.pairs",
            "V",
            "The care-home room is covered by 2–4 stereo pairs (planned by ILP for the free floor)",
            "the issue's design range",
            Check::Absolute { reference: 3.0, tolerance: 1.0 },
            system.plan.pairs.len() as f64,
        )
        .with("plan", json!(system.plan)),
        Claim::new(
            "system.fusion.ospa",
            "IV, VII",
            "Mean OSPA of fused tracking / the better of vision-only and RFID-only (c = 1 m, p = 2)",
            "fusion must beat either sensor kind alone",
            Check::AtMost(0.9),
            fused.mean_ospa / vision.mean_ospa.min(rfid.mean_ospa),
        )
        .with("mean_ospa", json!({"vision": vision.mean_ospa, "rfid": rfid.mean_ospa, "fused": fused.mean_ospa}))
        .with("mean_gospa", json!({"vision": vision.mean_gospa, "rfid": rfid.mean_gospa, "fused": fused.mean_gospa}))
        .with("switches", json!({"vision": vision.switches, "rfid": rfid.switches, "fused": fused.switches}))
        .with("per_person", json!({"vision": vision.per_person, "rfid": rfid.per_person, "fused": fused.per_person})),
    ];
    claims.extend(occlusion(ctx, &system, plain, [vision, ungated_vision], [fused, ungated_fused])?);
    let rms =
        |s: &Streams| (s.depth_errors.iter().map(|e| e * e).sum::<f64>() / s.depth_errors.len().max(1) as f64).sqrt();
    claims.push(
        Claim::new(
            "system.dither.depth",
            "II, III",
            "RMS depth error of the loop's vision detections, dithered / plain (four sub-pixel sensor shifts)",
            "dithering halves the quantisation part of the error",
            Check::AtMost(0.95),
            rms(dithered) / rms(plain),
        )
        .with(
            "rms_depth_error_m",
            json!({"plain": rms(plain), "dithered": rms(dithered), "detections": plain.depth_errors.len()}),
        ),
    );
    // The quality gate: which frames it drops.
    let gate = scenario.quality.gate.unwrap_or(3.0);
    let gs = gate_stats(plain, gate);
    claims.push(
        Claim::new(
            "system.quality.recall",
            "VIII",
            "Share of the degraded pair frames (the panel's latent quality below the gate) that the FDV quality gate drops",
            "the network's QI follows the panel's scale",
            Check::AtLeast(0.9),
            gs.recall(),
        )
        .with("gate", json!(gate))
        .with("degraded_frames", json!(gs.degraded))
        .with("episodes", json!(scenario.quality)),
    );
    claims.push(
        Claim::new(
            "system.quality.false_drops",
            "VIII",
            "Share of the clean pair frames (no degradation) that the gate drops",
            "a gate that drops good frames costs detections",
            Check::AtMost(0.02),
            gs.false_drops(),
        )
        .with("clean_frames", json!(gs.clean)),
    );
    // Moving cameras: one pair that follows the tracked people against the same pair standing
    // still at its best floor-covering pose, over several scenario seeds.
    let (mut seen_moving, mut seen_still, mut per_seed) = (0usize, 0usize, Vec::new());
    let seeds = MOVING_SWEEP;
    for k in 0..seeds {
        let mut s = scenario.clone();
        s.seed = ctx.seed_for(&format!("system.moving.{k}"));
        let (m, st) = if k == 0 {
            s.seed = scenario.seed;
            (moving.clone(), still.clone())
        } else {
            (System::new(s.clone())?.run_moving(false)?, standing(&s)?)
        };
        let (a, b) = (seen(&m.streams), seen(&st.streams));
        seen_moving += a;
        seen_still += b;
        let travel: f64 = m.moves.iter().map(|v| v.distance).sum();
        per_seed.push(
            json!({"seed": s.seed, "seen_moving": a, "seen_still": b, "moves": m.moves.len(), "rail_travel_m": travel,
            "mean_ospa_moving": m.score.mean_ospa, "mean_ospa_still": st.score.mean_ospa}),
        );
    }
    claims.push(
        Claim::new(
            "system.moving.seen",
            "V",
            "Person-frames in the cameras' view: one pair moving on the rail after the fused tracks / the same pair standing at its best pose (pooled over scenario seeds; the tracking cost of the moves is in the details and the evaluation table)",
            "the thesis' moving cameras follow the people; a pair sees nothing while it travels",
            Check::AtLeast(1.0),
            seen_moving as f64 / seen_still.max(1) as f64,
        )
        .with("per_seed", json!(per_seed))
        .with("fixed_plan_seen", json!(seen(plain)))
        .with("moving", json!(scenario.moving)),
    );
    // Determinism: a second system from the same scenario gives the same scores.
    let again = System::new(scenario)?;
    let second = again.track(&again.simulate(false)?, Mode::Fused)?;
    let differ = usize::from(serde_json::to_string(&second)? != serde_json::to_string(fused)?);
    claims.push(Claim::new(
        "system.deterministic",
        "closed form",
        "The same seed gives the same run (fused scores and tracks serialised byte for byte; runs that differ)",
        "seeded generators, ordered reductions",
        Check::AtMost(0.0),
        differ as f64,
    ));
    Ok(claims)
}

/// How the gate sorted the pair frames.
struct GateStats {
    degraded: usize,
    degraded_dropped: usize,
    clean: usize,
    clean_dropped: usize,
}

impl GateStats {
    fn recall(&self) -> f64 {
        self.degraded_dropped as f64 / self.degraded.max(1) as f64
    }

    fn false_drops(&self) -> f64 {
        self.clean_dropped as f64 / self.clean.max(1) as f64
    }
}

/// A frame is degraded when the panel's latent quality `$1 + 4(1 - i)$` is below the gate.
fn gate_stats(streams: &Streams, gate: f64) -> GateStats {
    let mut g = GateStats { degraded: 0, degraded_dropped: 0, clean: 0, clean_dropped: 0 };
    for f in &streams.frames {
        for (q, i) in f.quality.iter().zip(&f.impairment) {
            let dropped = *q < gate;
            if 1.0 + 4.0 * (1.0 - i) < gate {
                g.degraded += 1;
                g.degraded_dropped += usize::from(dropped);
            } else if *i == 0.0 {
                g.clean += 1;
                g.clean_dropped += usize::from(dropped);
            }
        }
    }
    g
}

/// The evaluation grid: every sensor choice, with and without dithering and the quality gate,
/// with the fixed plan and with a moving pair.
fn evaluation(
    system: &System,
    dithered: &Streams,
    scores: &[(Mode, ModeScore)],
    ungated: [&ModeScore; 2],
    moving: [&MovingRun; 2],
) -> Result<Table> {
    let people: Vec<String> = system.scenario.people.iter().map(|p| p.name.clone()).collect();
    let mut header: Vec<String> =
        ["cameras", "dither", "gate", "sensors", "mean OSPA (m)", "mean GOSPA (m)", "label switches"]
            .map(str::to_owned)
            .to_vec();
    header.extend(people.iter().map(|p| format!("{p}: tracked / error (m)")));
    let row = |cameras: &str, dither: &str, gate: &str, sensors: &str, s: &ModeScore| {
        let mut r = vec![
            cameras.to_owned(),
            dither.to_owned(),
            gate.to_owned(),
            sensors.to_owned(),
            format!("{:.3}", s.mean_ospa),
            format!("{:.3}", s.mean_gospa),
            s.switches.to_string(),
        ];
        r.extend(people.iter().map(|p| {
            s.per_person
                .get(p)
                .map_or("–".to_owned(), |q| format!("{:.0} % / {:.3}", 100.0 * q.tracked, q.mean_error))
        }));
        r
    };
    let fixed = format!("{} fixed pairs", system.plan.pairs.len());
    let mut rows: Vec<Vec<String>> =
        scores.iter().map(|(m, s)| row(&fixed, "no", "QI ≥ 3", m.name(), s)).collect::<Vec<_>>();
    rows.push(row(&fixed, "no", "none", "vision", ungated[0]));
    rows.push(row(&fixed, "no", "none", "fused", ungated[1]));
    for m in [Mode::Vision, Mode::Fused] {
        rows.push(row(&fixed, "yes", "QI ≥ 3", m.name(), &system.track(dithered, m)?));
    }
    let n = system.scenario.moving.pairs;
    rows.push(row(&format!("{n} moving"), "no", "QI ≥ 3", "fused", &moving[0].score));
    rows.push(row(&format!("{n} standing"), "no", "QI ≥ 3", "fused", &moving[1].score));
    Ok(Table {
        id: "system-evaluation".into(),
        title: "The care-home room: every sensor choice, with and without dithering and the quality gate, fixed and moving cameras".into(),
        header,
        rows,
    })
}

/// The carer walks behind the screen into the bed-side privacy zone: out of every camera's
/// view. Over several scenario seeds, how often does the fused tracker give them the same
/// identity before and after, and how often does vision alone?
fn occlusion(
    ctx: &mut Context,
    system: &System,
    plain: &Streams,
    vision0: [&ModeScore; 2],
    fused0: [&ModeScore; 2],
) -> Result<Vec<Claim>> {
    let carer = system.scenario.people.iter().position(|p| p.name == "carer").unwrap_or(1);
    let fps = system.scenario.frame_rate;
    let window = (2.0 * fps) as usize;
    let longest = plain.hidden(carer, 1).iter().map(|h| h.end - h.start).max().unwrap_or(0) as f64 / fps;
    let (mut kept, mut kept_vision, mut stretches) = (0usize, 0usize, 0usize);
    let mut per_seed = Vec::new();
    // Label switches of vision-only tracking with and without the quality gate, and the fused
    // OSPA either way, pooled with the main run's.
    let (mut sw_gated, mut sw_ungated) = (vision0[0].switches, vision0[1].switches);
    let mut ospa_pairs = vec![
        json!({"vision": [vision0[0].mean_ospa, vision0[1].mean_ospa], "fused": [fused0[0].mean_ospa, fused0[1].mean_ospa]}),
    ];
    for k in 0..ctx.size(SWEEP, 3) {
        let mut s = Scenario::care_home();
        s.seed = ctx.seed_for(&format!("system.occlusion.{k}"));
        let sys = System::new(s)?;
        let streams = sys.simulate(false)?;
        let hidden = streams.hidden(carer, window);
        let fused = sys.track(&streams, Mode::Fused)?;
        let vision = sys.track(&streams, Mode::Vision)?;
        let ungated = sys.track_with(&streams, Mode::Vision, None)?;
        sw_gated += vision.switches;
        sw_ungated += ungated.switches;
        ospa_pairs.push(json!({"vision": [vision.mean_ospa, ungated.mean_ospa]}));
        let f = hidden.iter().filter(|h| fused.kept_through(h, window) == Some(true)).count();
        let v = hidden.iter().filter(|h| vision.kept_through(h, window) == Some(true)).count();
        kept += f;
        kept_vision += v;
        stretches += hidden.len();
        per_seed.push(json!({"stretches": hidden.len(), "fused_kept": f, "vision_kept": v}));
    }
    let share = |n: usize| if stretches == 0 { f64::NAN } else { n as f64 / stretches as f64 };
    Ok(vec![
        Claim::new(
            "system.occlusion.hidden",
            "IV",
            "The carer is out of every camera's view behind the screen for a stretch (longest, s)",
            "the scenario's privacy zone and screen",
            Check::AtLeast(5.0),
            longest,
        ),
        Claim::new(
            "system.occlusion.identity",
            "IV",
            "Share of the carer's hidden stretches after which fused tracking gives the same identity as before (the scenario seeds)",
            "RFID keeps following and naming the tagged person where no camera sees; not every time (see the issue notes)",
            Check::AtLeast(0.7),
            share(kept),
        )
        .with("stretches", json!(stretches))
        .with("per_seed", json!(per_seed)),
        Claim::new(
            "system.occlusion.rfid_gain",
            "IV",
            "The same share, fused minus vision only",
            "without RFID the hidden person comes back under a new label",
            Check::AtLeast(0.4),
            share(kept) - share(kept_vision),
        )
        .with("vision_only_share", json!(share(kept_vision))),
        Claim::new(
            "system.quality.switches",
            "VIII, VII",
            "Vision-only label switches with the FDV quality gate / without it (pooled over the scenario seeds)",
            "degraded frames breed clutter tracks and label changes",
            Check::AtMost(0.8),
            sw_gated as f64 / sw_ungated.max(1) as f64,
        )
        .with("switches", json!({"gated": sw_gated, "ungated": sw_ungated}))
        .with("mean_ospa_gated_ungated", json!(ospa_pairs)),
    ])
}

fn plot_ospa(ctx: &mut Context, scores: &[(Mode, ModeScore)], fps: f64) -> Result<()> {
    let path = ctx.plot_path("system-ospa.svg");
    let root = SVGBackend::new(&path, (760, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = scores.first().map_or(1, |s| s.1.ospa.len());
    let w = (2.0 * fps) as usize;
    let smooth = |v: &[f64]| -> Vec<(f64, f64)> {
        (0..v.len())
            .step_by(5)
            .map(|k| {
                let (lo, hi) = (k.saturating_sub(w / 2), (k + w / 2).min(v.len()));
                (k as f64 / fps, v[lo..hi].iter().sum::<f64>() / (hi - lo) as f64)
            })
            .collect()
    };
    let panels = root.split_evenly((2, 1));
    let top = scores.iter().flat_map(|(_, s)| smooth(&s.gospa)).map(|p| p.1).fold(1.0, f64::max);
    for (area, (metric, ceiling)) in panels.iter().zip([("OSPA", 1.05), ("GOSPA", top * 1.05)]) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{metric} over time in the room (c = 1 m, p = 2; 2 s moving average)"), ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..n as f64 / fps, 0.0..ceiling)
            .map_err(err)?;
        chart.configure_mesh().x_desc("time (s)").y_desc(format!("{metric} (m)")).draw().map_err(err)?;
        for (i, (mode, s)) in scores.iter().enumerate() {
            let c = palette(i);
            let (series, mean) = if metric == "OSPA" { (&s.ospa, s.mean_ospa) } else { (&s.gospa, s.mean_gospa) };
            chart
                .draw_series(LineSeries::new(smooth(series), c.stroke_width(2)))
                .map_err(err)?
                .label(format!("{} (mean {mean:.3})", mode.name()))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2)));
        }
        chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

fn plot_tracks(ctx: &mut Context, system: &System, streams: &Streams, fused: &ModeScore) -> Result<()> {
    let path = ctx.plot_path("system-tracks.svg");
    let [w, d, _] = system.scenario.room.size;
    let root = SVGBackend::new(&path, (720, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Care-home room: true paths (lines), fused tracks by identity (dots), cameras, screen and bed",
            ("sans-serif", 13),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..w, 0.0..d)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(err)?;
    draw_room(&mut chart, system)?;
    for (i, person) in system.scenario.people.iter().enumerate() {
        let c = palette(i);
        let pts: Vec<(f64, f64)> = streams.frames.iter().map(|f| (f.truth[i].x, f.truth[i].y)).collect();
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(err)?
            .label(person.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2)));
    }
    let mut ids: Vec<u64> = fused.tracks.iter().flatten().map(|t| t.0).collect();
    ids.sort_unstable();
    ids.dedup();
    for id in &ids {
        let c = identity_colour(*id);
        chart
            .draw_series(
                fused
                    .tracks
                    .iter()
                    .step_by(5)
                    .flatten()
                    .filter(|t| t.0 == *id)
                    .map(|t| Circle::new((t.1, t.2), 1, c.filled())),
            )
            .map_err(err)?;
    }
    for v in system.views() {
        let (a, b) = (v.candidate.poses.0.position, v.candidate.poses.1.position);
        chart.draw_series([PathElement::new(vec![(a.x, a.y), (b.x, b.y)], BLACK.stroke_width(4))]).map_err(err)?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The floor of the room with its privacy zones and obstacles, into `chart`.
fn draw_room<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    system: &System,
) -> Result<()> {
    for z in &system.scenario.privacy_zones {
        chart
            .draw_series([Rectangle::new([(z.lo[0], z.lo[1]), (z.hi[0], z.hi[1])], RGBColor(255, 235, 200).filled())])
            .map_err(err)?;
    }
    for o in &system.scenario.room.obstacles {
        chart
            .draw_series([Rectangle::new([(o.lo[0], o.lo[1]), (o.hi[0], o.hi[1])], RGBColor(150, 150, 150).filled())])
            .map_err(err)?;
    }
    Ok(())
}

/// The colour of a track identity: a tag's own colour, grey for an unnamed label.
fn identity_colour(id: u64) -> RGBColor {
    if id >= TAG_IDENTITY { palette((id - TAG_IDENTITY) as usize + 3) } else { RGBColor(90, 90, 90) }
}

/// Small multiples: the run cut into six stretches, each with the true paths (lines) and the
/// fused tracks by identity (dots) of that stretch only.
fn plot_small_multiples(ctx: &mut Context, system: &System, streams: &Streams, fused: &ModeScore) -> Result<()> {
    let path = ctx.plot_path("system-paths-small.svg");
    let [w, d, _] = system.scenario.room.size;
    let root = SVGBackend::new(&path, (960, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (title, body) = root.split_vertically(28);
    title
        .draw(&Text::new(
            "True paths (lines, by person) and fused tracks (dots, by identity; grey: no tag), 20 s per panel",
            (10, 8),
            ("sans-serif", 14),
        ))
        .map_err(err)?;
    let panels = body.split_evenly((2, 3));
    let n = streams.frames.len();
    let per = n.div_ceil(panels.len());
    for (p, area) in panels.iter().enumerate() {
        let range = p * per..((p + 1) * per).min(n);
        if range.is_empty() {
            continue;
        }
        let (t0, t1) = (streams.frames[range.start].time, streams.frames[range.end - 1].time);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{t0:.0}–{t1:.0} s"), ("sans-serif", 12))
            .margin(6)
            .x_label_area_size(18)
            .y_label_area_size(24)
            .build_cartesian_2d(0.0..w, 0.0..d)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(4)
            .y_labels(4)
            .label_style(("sans-serif", 9))
            .draw()
            .map_err(err)?;
        draw_room(&mut chart, system)?;
        for i in 0..system.scenario.people.len() {
            let pts: Vec<(f64, f64)> =
                streams.frames[range.clone()].iter().map(|f| (f.truth[i].x, f.truth[i].y)).collect();
            chart.draw_series(LineSeries::new(pts, palette(i).stroke_width(2))).map_err(err)?;
        }
        chart
            .draw_series(
                fused.tracks[range.clone()]
                    .iter()
                    .step_by(5)
                    .flatten()
                    .map(|t| Circle::new((t.1, t.2), 1, identity_colour(t.0).filled())),
            )
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Each pair's quality index over time, with the gate and the degraded stretches.
fn plot_quality(ctx: &mut Context, system: &System, streams: &Streams) -> Result<()> {
    let path = ctx.plot_path("system-quality.svg");
    let pairs = streams.frames.first().map_or(0, |f| f.quality.len());
    let root = SVGBackend::new(&path, (760, 120 + 150 * pairs as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (title, body) = root.split_vertically(28);
    title
        .draw(&Text::new(
            "FDV quality index of each pair's frames (blue), the panel's latent quality (red; shaded: degraded), gate (dashed)",
            (10, 8),
            ("sans-serif", 13),
        ))
        .map_err(err)?;
    let gate = system.scenario.quality.gate;
    let end = streams.frames.last().map_or(1.0, |f| f.time);
    for (j, area) in body.split_evenly((pairs.max(1), 1)).iter().enumerate().take(pairs) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("pair {j}"), ("sans-serif", 12))
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(35)
            .build_cartesian_2d(0.0..end, 1.0..5.2)
            .map_err(err)?;
        chart.configure_mesh().disable_mesh().y_desc("QI").x_desc("time (s)").draw().map_err(err)?;
        let dt = 1.0 / system.scenario.frame_rate;
        chart
            .draw_series(
                streams
                    .frames
                    .iter()
                    .filter(|f| f.impairment[j] > 0.0)
                    .map(|f| Rectangle::new([(f.time, 1.0), (f.time + dt, 5.2)], RGBColor(252, 215, 215).filled())),
            )
            .map_err(err)?;
        let latent: Vec<(f64, f64)> =
            streams.frames.iter().map(|f| (f.time, 1.0 + 4.0 * (1.0 - f.impairment[j]))).collect();
        chart.draw_series(LineSeries::new(latent, RGBColor(190, 40, 40).stroke_width(1))).map_err(err)?;
        let line: Vec<(f64, f64)> = streams.frames.iter().map(|f| (f.time, f.quality[j].clamp(1.0, 5.2))).collect();
        chart.draw_series(LineSeries::new(line, palette(0).stroke_width(1))).map_err(err)?;
        if let Some(g) = gate {
            chart.draw_series(DashedLineSeries::new([(0.0, g), (end, g)], 4, 4, BLACK.stroke_width(1))).map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// People in view over time (2 s means), one pair moving against the same pair standing.
fn plot_moving(ctx: &mut Context, moving: &MovingRun, still: &MovingRun, fps: f64) -> Result<()> {
    let path = ctx.plot_path("system-moving.svg");
    let root = SVGBackend::new(&path, (760, 340)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let people = moving.streams.frames.first().map_or(1, |f| f.seen.len()) as f64;
    let end = moving.streams.frames.last().map_or(1.0, |f| f.time);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "People in some camera's view: one moving pair (ticks: moves) and the same pair standing",
            ("sans-serif", 13),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..end, 0.0..people + 0.2)
        .map_err(err)?;
    chart.configure_mesh().x_desc("time (s)").y_desc("people seen").draw().map_err(err)?;
    let w = (2.0 * fps) as usize;
    for (i, (name, run)) in [("moving", moving), ("standing", still)].into_iter().enumerate() {
        let n = run.streams.frames.len();
        let counts: Vec<f64> =
            run.streams.frames.iter().map(|f| f.seen.iter().filter(|v| **v).count() as f64).collect();
        let smooth: Vec<(f64, f64)> = (0..n)
            .step_by(5)
            .map(|k| {
                let (lo, hi) = (k.saturating_sub(w / 2), (k + w / 2).min(n));
                (run.streams.frames[k].time, counts[lo..hi].iter().sum::<f64>() / (hi - lo) as f64)
            })
            .collect();
        let c = palette(i);
        chart
            .draw_series(LineSeries::new(smooth, c.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2)));
    }
    chart
        .draw_series(
            moving.moves.iter().map(|m| PathElement::new(vec![(m.time, 0.0), (m.time, 0.25)], BLACK.stroke_width(1))),
        )
        .map_err(err)?;
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

//! `imss system`: the whole loop on a user's scenario file (or the built-in care-home
//! room) — planning, simulated sensors, vision/RFID/fused tracking, the quality gate, dithering
//! and a moving pair — written as a report folder (`report.json`, `report.md`, `index.html`
//! and the plots) that appears only when complete. The report has the evaluation grid, the
//! events recognised per sensor kind against the scenario's scripted truth (table
//! `system-events`), and a timeline of the true and the recognised events per person.
//!
//! `--evening` runs the built-in care-home evening (scripted falls, bed, leaving the room)
//! rather than the care-home room.
//!
//! `--print-default` writes the built-in scenario as JSON, the starting point for one's own.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use imss_core::Identity;
use imss_system::{Cameras, Evaluation, EventKind, Mode, ModeScore, MovingRun, Scenario, Streams, System};
use plotters::prelude::*;

use crate::output::OutputFolder;
use crate::plot::{err, palette};
use crate::report::{Figures, SystemReport, Table};

/// Command-line options of `imss system`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The scenario file (JSON); the built-in care-home room when absent.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// The built-in care-home evening (scripted falls, bed, leaving the room) rather than
    /// the care-home room.
    #[arg(long, conflicts_with = "scenario")]
    pub evening: bool,
    /// Output folder (default: `imss-system` in the current folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the built-in scenario as JSON and exit.
    #[arg(long, conflicts_with_all = ["scenario", "out"])]
    pub print_default: bool,
}

/// Runs the task.
///
/// # Errors
/// An unreadable, malformed or inconsistent scenario (naming the field); run failures. The
/// output folder is left as it was.
pub fn run(args: &Args) -> Result<()> {
    if args.print_default {
        let s = if args.evening { Scenario::care_home_evening() } else { Scenario::care_home() };
        println!("{}", serde_json::to_string_pretty(&s)?);
        return Ok(());
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("imss-system"));
    let folder = OutputFolder::claim(&out)?;
    let scenario = match &args.scenario {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
            Scenario::from_json(&text).with_context(|| format!("in {}", path.display()))?
        }
        None if args.evening => Scenario::care_home_evening(),
        None => Scenario::care_home(),
    };
    let seed = scenario.seed;
    let report = folder.write("imss system", |dir| {
        let bar = crate::progress::bar(Evaluation::STEPS + 2);
        bar.set_message("planning the pairs");
        let system = System::new(scenario)?;
        let evaluation = Evaluation::with_progress(&system, |name| {
            bar.inc(1);
            bar.set_message(name.to_owned());
        })?;
        bar.set_message("drawing the report");
        bar.inc(1);
        let mut figures = Figures::new(dir);
        draw(&mut figures, &system, &evaluation)?;
        bar.finish_and_clear();
        std::fs::write(dir.join("plan.json"), serde_json::to_string_pretty(&system.plan())? + "\n")?;
        let report = SystemReport::new(seed, figures);
        report.write(dir)?;
        Ok(report)
    })?;
    for t in &report.tables {
        print!("{}", t.markdown());
    }
    println!("report: {}", out.join("index.html").display());
    Ok(())
}

/// The evaluation grid as a table: every sensor choice, with and without dithering and the
/// quality gate, with the fixed plan and with the moving pairs, and per person the share of
/// frames tracked and the mean error.
pub fn evaluation_table(system: &System, evaluation: &Evaluation) -> Table {
    let people: Vec<String> = system.scenario().people.iter().map(|p| p.name.clone()).collect();
    let mut header: Vec<String> = [
        "world",
        "cameras",
        "dither",
        "gate",
        "sensors",
        "mean OSPA (m)",
        "mean GOSPA (m)",
        "MOTA",
        "IDF1",
        "HOTA",
        "label switches",
    ]
    .map(str::to_owned)
    .to_vec();
    header.extend(people.iter().map(|p| format!("{p}: tracked / error (m)")));
    let rows = evaluation
        .rows()
        .iter()
        .map(|c| {
            let s = c.score;
            let mut r = vec![
                if c.idealised { "idealised" } else { "scenario" }.to_owned(),
                match c.cameras {
                    Cameras::Fixed(n) => format!("{n} fixed pairs"),
                    Cameras::Moving(n) => format!("{n} moving"),
                    Cameras::Standing(n) => format!("{n} standing"),
                },
                if c.dithered { "yes" } else { "no" }.to_owned(),
                c.gate.map_or("none".to_owned(), |g| format!("QI ≥ {g}")),
                c.mode.name().to_owned(),
                format!("{:.3}", s.mean_ospa),
                format!("{:.3}", s.mean_gospa),
                s.mot.as_ref().map_or("–".to_owned(), |m| format!("{:.3}", m.mota)),
                s.mot.as_ref().map_or("–".to_owned(), |m| format!("{:.3}", m.idf1)),
                s.mot.as_ref().map_or("–".to_owned(), |m| format!("{:.3}", m.hota)),
                s.switches.to_string(),
            ];
            r.extend(people.iter().map(|p| {
                s.per_person.get(p).map_or("–".to_owned(), |q| {
                    // Never tracked: no error to show.
                    let error =
                        if q.mean_error.is_finite() { format!("{:.3}", q.mean_error) } else { "–".to_owned() };
                    format!("{:.0} % / {error}", 100.0 * q.tracked)
                })
            }));
            r
        })
        .collect();
    Table {
        id: "system-evaluation".into(),
        title: "The room: every sensor choice, with and without dithering and the quality gate, fixed and moving cameras, in the scenario's world and (when that is not the models') in the same room as the estimators model it".into(),
        header,
        rows,
    }
}

/// Writes the system plots (tracks, OSPA and GOSPA over time, paths in small multiples, the
/// quality index, the moving pairs) and the evaluation table into `figures`.
///
/// # Errors
/// A plot that cannot be written.
pub fn draw(figures: &mut Figures, system: &System, evaluation: &Evaluation) -> Result<()> {
    let fused = evaluation.score(Mode::Fused);
    let fps = system.scenario().frame_rate;
    plot_ospa(figures, &evaluation.scores, fps)?;
    plot_tracks(figures, system, &evaluation.plain, fused)?;
    plot_small_multiples(figures, system, &evaluation.plain, fused)?;
    plot_quality(figures, system, &evaluation.plain)?;
    plot_moving(figures, &evaluation.moving, &evaluation.still, fps)?;
    plot_events(figures, system, evaluation)?;
    figures.tables.push(evaluation_table(system, evaluation));
    figures.tables.push(events_table(evaluation));
    Ok(())
}

/// A number of the events table: `–` for none (NaN).
fn cell(v: f64, digits: usize) -> String {
    if v.is_finite() { format!("{v:.digits$}") } else { "–".to_owned() }
}

/// The events recognised from the tracks of each sensor kind against the run's truth: per
/// kind of event that happened or was recognised, precision, recall, latency and false
/// alarms (`imss_system::events::score`).
pub fn events_table(evaluation: &Evaluation) -> Table {
    let header = [
        "event",
        "sensors",
        "true",
        "recognised",
        "matched",
        "precision",
        "recall",
        "latency median (s)",
        "latency p95 (s)",
        "false alarms / h",
        "named right",
    ]
    .map(str::to_owned)
    .to_vec();
    let mut rows = Vec::new();
    for kind in EventKind::ALL {
        for (mode, scores) in &evaluation.events {
            let k = scores.of(kind);
            if k.truth == 0 && k.recognised == 0 {
                continue;
            }
            rows.push(vec![
                kind.name().to_owned(),
                mode.name().to_owned(),
                k.truth.to_string(),
                k.recognised.to_string(),
                k.matched.to_string(),
                cell(k.precision, 2),
                cell(k.recall, 2),
                cell(k.latency_median, 1),
                cell(k.latency_p95, 1),
                cell(k.false_alarms_per_hour, 1),
                cell(k.named, 2),
            ]);
        }
    }
    Table {
        id: "system-events".into(),
        title: "Events recognised from each sensor kind's tracks against the scenario's scripted truth: a recognised event matches a true one of the same kind and person (the one nearest its place when reported, within 1 m) starting from 2 s before to the kind's window after it; kinds that neither happened nor were recognised are left out".into(),
        header,
        rows,
    }
}

/// The timeline of the events per person: true events (rings) and those recognised from the
/// fused tracks (dots; grey on the bottom row when no one was there), coloured by kind.
fn plot_events(figures: &mut Figures, system: &System, evaluation: &Evaluation) -> Result<()> {
    let path = figures.plot_path("system-events.svg");
    let people = &system.scenario().people;
    let rows = people.len() + 1;
    let root = SVGBackend::new(&path, (900, 120 + 40 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let end = system.scenario().duration;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Events per person: true (rings) and recognised from the fused tracks (dots), by kind; bottom row: recognised with no one there",
            ("sans-serif", 13),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(110)
        .build_cartesian_2d(0.0..end, -0.5..rows as f64 - 0.5)
        .map_err(err)?;
    let names: Vec<String> = people.iter().map(|p| p.name.clone()).chain(["(no one)".to_owned()]).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("time (s)")
        .y_labels(rows)
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .draw()
        .map_err(err)?;
    let kind_colour = |k: EventKind| palette(EventKind::ALL.iter().position(|&a| a == k).unwrap_or(0));
    let fused = evaluation.events.iter().find(|(m, _)| *m == Mode::Fused).map(|(_, s)| s);
    let recognised = &evaluation.score(Mode::Fused).events;
    let row_of = |i: Option<usize>| i.map_or(people.len(), |i| i) as f64;
    for kind in EventKind::ALL {
        let c = kind_colour(kind);
        let truth = evaluation.truth.iter().filter(|e| e.kind == kind);
        chart
            .draw_series(
                truth.map(|e| Circle::new((e.start, row_of(Some(e.label as usize)) + 0.12), 6, c.stroke_width(2))),
            )
            .map_err(err)?
            .label(kind.name())
            .legend(move |(x, y)| Circle::new((x + 7, y), 5, c.filled()));
        let found = recognised.iter().enumerate().filter(|(_, e)| e.kind == kind);
        chart
            .draw_series(found.map(|(r, e)| {
                let owner = fused.and_then(|s| s.owners.get(r).copied().flatten());
                Circle::new((e.reported, row_of(owner) - 0.12), 4, c.filled())
            }))
            .map_err(err)?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.85)).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

fn plot_ospa(figures: &mut Figures, scores: &[(Mode, ModeScore)], fps: f64) -> Result<()> {
    let path = figures.plot_path("system-ospa.svg");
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

fn plot_tracks(figures: &mut Figures, system: &System, streams: &Streams, fused: &ModeScore) -> Result<()> {
    let path = figures.plot_path("system-tracks.svg");
    let [w, d, _] = system.scenario().room.size;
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
    for (i, person) in system.scenario().people.iter().enumerate() {
        let c = palette(i);
        let pts: Vec<(f64, f64)> = streams.frames.iter().map(|f| (f.truth[i].x, f.truth[i].y)).collect();
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(err)?
            .label(person.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2)));
    }
    let mut ids: Vec<Identity> = fused.tracks.iter().flatten().map(|t| t.id).collect();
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
                    .filter(|t| t.id == *id)
                    .map(|t| Circle::new((t.x, t.y), 1, c.filled())),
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
    for z in &system.scenario().privacy_zones {
        chart
            .draw_series([Rectangle::new([(z.lo[0], z.lo[1]), (z.hi[0], z.hi[1])], RGBColor(255, 235, 200).filled())])
            .map_err(err)?;
    }
    for o in &system.scenario().room.obstacles {
        chart
            .draw_series([Rectangle::new([(o.lo[0], o.lo[1]), (o.hi[0], o.hi[1])], RGBColor(150, 150, 150).filled())])
            .map_err(err)?;
    }
    Ok(())
}

/// The colour of a track identity: a tag's own colour, grey for an unnamed label.
fn identity_colour(id: Identity) -> RGBColor {
    match id {
        Identity::Tag(t) => palette(t.0 as usize + 3),
        Identity::Label(_) => RGBColor(90, 90, 90),
    }
}

/// Small multiples: the run cut into six stretches, each with the true paths (lines) and the
/// fused tracks by identity (dots) of that stretch only.
fn plot_small_multiples(figures: &mut Figures, system: &System, streams: &Streams, fused: &ModeScore) -> Result<()> {
    let path = figures.plot_path("system-paths-small.svg");
    let [w, d, _] = system.scenario().room.size;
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
        for i in 0..system.scenario().people.len() {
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
                    .map(|t| Circle::new((t.x, t.y), 1, identity_colour(t.id).filled())),
            )
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Each pair's quality index over time, with the gate and the degraded stretches.
fn plot_quality(figures: &mut Figures, system: &System, streams: &Streams) -> Result<()> {
    let path = figures.plot_path("system-quality.svg");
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
    let gate = system.scenario().quality.gate;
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
        let dt = 1.0 / system.scenario().frame_rate;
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
fn plot_moving(figures: &mut Figures, moving: &MovingRun, still: &MovingRun, fps: f64) -> Result<()> {
    let path = figures.plot_path("system-moving.svg");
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

//! `cargo xtask circular-test`: the Paper VII evaluation of the GM-PHD tracker on the 3-D
//! circular-motion test signal, swept over target speed and angular velocity.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use gmphd::imss_core::{Gaussian, LinearMeasurement, SensorId};
use gmphd::nalgebra::{SMatrix, SVector, Vector3, Vector6};
use gmphd::{
    CircularRun, CircularScenario, Clutter, ConstantVelocity, GmPhd, GmPhdParams, ProcessNoise, Sensor, TrackPoint,
};
use plotters::prelude::*;
use serde::Serialize;

use crate::plot::{colour_bar, err, palette, ramp};

/// Command-line options of `cargo xtask circular-test`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Target speeds to sweep (m/s), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0.25, 0.5, 1.0, 1.5, 2.0])]
    pub speeds: Vec<f64>,
    /// Angular velocities to sweep (rad/s), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0.25, 0.5, 1.0, 2.0, 3.0])]
    pub omegas: Vec<f64>,
    /// Monte Carlo runs per cell.
    #[arg(long, default_value_t = 10)]
    pub runs: usize,
    /// Duration of each run (s), at 25 frames per second.
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Seed of every generator.
    #[arg(long, default_value_t = 2011)]
    pub seed: u64,
    /// Scale of the stereo-like measurement noise σ = (2, 5, 2) cm.
    #[arg(long, default_value_t = 1.0)]
    pub noise: f64,
    /// Detection probability.
    #[arg(long, default_value_t = 0.95)]
    pub p_d: f64,
    /// The filter's white-acceleration process noise `q` (m²/s³ per axis).
    #[arg(long, default_value_t = PROCESS_NOISE)]
    pub process_noise: f64,
    /// Output folder (default: `target/imss-report/circular`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The filter's default process noise (continuous white acceleration, m²/s³).
pub const PROCESS_NOISE: f64 = 2.0;

/// OSPA cut-off (m) and order for the room-scale test.
pub const OSPA_C: f64 = 1.0;
/// OSPA order.
pub const OSPA_P: f64 = 1.0;

/// One cell of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Speed `v` (m/s).
    pub v: f64,
    /// Angular velocity `ω` (rad/s).
    pub omega: f64,
    /// Radius `v / ω` (m).
    pub radius: f64,
    /// Mean OSPA over runs and scans (m).
    pub ospa_mean: f64,
    /// 95th percentile of the per-scan OSPA (m).
    pub ospa_p95: f64,
    /// Mean absolute cardinality error per scan.
    pub cardinality_error: f64,
    /// Label switches, summed over runs.
    pub label_switches: usize,
    /// Runs in which each target kept exactly one label throughout.
    pub runs_labels_preserved: usize,
    /// Runs.
    pub runs: usize,
}

/// The outcome of one run.
pub struct RunResult {
    /// Per-scan OSPA.
    pub ospa: Vec<f64>,
    /// Per-scan estimated minus true cardinality.
    pub cardinality: Vec<i64>,
    /// The estimates, labelled.
    pub estimates: Vec<Vec<TrackPoint<3>>>,
    /// The truth, by identity.
    pub truth: Vec<Vec<TrackPoint<3>>>,
    /// Label statistics.
    pub labels: gmphd::LabelStats,
}

/// The tracker used for the room: constant velocity with continuous white acceleration
/// (q = 2 m²/s³), the stereo-like measurement model, one broad birth term at the room
/// centre, no gating (two targets and little clutter: gating would only save time, and a
/// 99.9 % gate still drops about one true detection per run of a thousand target-scans).
///
/// # Errors
/// Invalid scenario values.
pub fn track(scenario: &CircularScenario, run: &CircularRun) -> Result<RunResult> {
    track_with(scenario, run, PROCESS_NOISE)
}

/// [`track`] with the filter's process noise `q` (continuous white acceleration, m²/s³).
///
/// # Errors
/// Invalid scenario values or a non-positive `q`.
pub fn track_with(scenario: &CircularScenario, run: &CircularRun, q: f64) -> Result<RunResult> {
    let motion = ConstantVelocity::<6>::new(ProcessNoise::ContinuousAcceleration(q))?;
    let mut h = SMatrix::<f64, 3, 6>::zeros();
    h[(0, 0)] = 1.0;
    h[(1, 2)] = 1.0;
    h[(2, 4)] = 1.0;
    let n = scenario.noise;
    let r =
        SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(n[0] * n[0], n[1] * n[1], n[2] * n[2]).map(|x| x.max(1e-8)));
    let clutter =
        Clutter::uniform(scenario.clutter_rate, Vector3::from(scenario.region_lo), Vector3::from(scenario.region_hi))?;
    let sensor = Sensor::new(SensorId(0), LinearMeasurement::new(h, r)?, scenario.p_d, clutter)?;
    let birth = Gaussian::new(
        Vector6::new(2.5, 0.0, 2.5, 0.0, 1.5, 0.0),
        SMatrix::<f64, 6, 6>::from_diagonal(&Vector6::new(2.5, 2.0, 2.5, 2.0, 1.0, 0.5).map(|s| s * s)),
    )?;
    let params = GmPhdParams::default().check()?;
    let mut filter = GmPhd::new(params, motion, vec![(0.02, birth)])?;
    let (mut ospa, mut cardinality, mut estimates, mut truth) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for ((t, zs), step) in run.times.iter().zip(&run.measurements).zip(run.truth.steps()) {
        let est = filter.step(*t, &sensor, zs)?;
        let pos = |x: &SVector<f64, 6>| Vector3::new(x[0], x[2], x[4]);
        let e: Vec<TrackPoint<3>> = est.iter().map(|e| TrackPoint { id: e.label.0, x: pos(&e.mean) }).collect();
        let x: Vec<TrackPoint<3>> = step.targets.iter().map(|t| TrackPoint { id: t.id.0, x: pos(&t.state) }).collect();
        let xs: Vec<_> = x.iter().map(|p| p.x).collect();
        let ys: Vec<_> = e.iter().map(|p| p.x).collect();
        ospa.push(gmphd::ospa(&xs, &ys, OSPA_C, OSPA_P)?.total);
        cardinality.push(e.len() as i64 - x.len() as i64);
        estimates.push(e);
        truth.push(x);
    }
    let labels = gmphd::label_statistics(&truth, &estimates, 0.5)?;
    Ok(RunResult { ospa, cardinality, estimates, truth, labels })
}

/// Runs one cell: `runs` Monte Carlo runs of the two-target scenario at `(v, ω)`.
///
/// # Errors
/// Invalid settings.
pub fn cell(v: f64, omega: f64, args: &Args, seed: u64) -> Result<(Cell, RunResult)> {
    let mut scenario = CircularScenario::two_targets(v, omega, args.duration)?;
    scenario.noise = scenario.noise.map(|s| s * args.noise);
    scenario.p_d = args.p_d;
    let (mut all, mut card, mut switches, mut preserved) = (Vec::new(), 0.0, 0, 0);
    let mut first = None;
    for r in 0..args.runs {
        let run = scenario.generate(seed.wrapping_add(r as u64))?;
        let res = track_with(&scenario, &run, args.process_noise)?;
        all.extend(res.ospa.iter().copied());
        card += res.cardinality.iter().map(|c| c.unsigned_abs() as f64).sum::<f64>() / res.cardinality.len() as f64;
        switches += res.labels.switches;
        if res.labels.switches == 0
            && res.labels.per_target.values().all(|l| l.len() == 1)
            && res.labels.per_target.len() == 2
        {
            preserved += 1;
        }
        if first.is_none() {
            first = Some(res);
        }
    }
    let mut sorted = all.clone();
    sorted.sort_by(f64::total_cmp);
    let p95 = sorted[((sorted.len() as f64 * 0.95).ceil() as usize).saturating_sub(1).min(sorted.len() - 1)];
    let cell = Cell {
        v,
        omega,
        radius: v / omega,
        ospa_mean: all.iter().sum::<f64>() / all.len() as f64,
        ospa_p95: p95,
        cardinality_error: card / args.runs as f64,
        label_switches: switches,
        runs_labels_preserved: preserved,
        runs: args.runs,
    };
    Ok((cell, first.context("at least one run")?))
}

/// Runs the whole sweep, prints the table, writes JSON and plots.
///
/// # Errors
/// Invalid settings or unwritable output.
pub fn run(args: &Args) -> Result<()> {
    anyhow::ensure!(args.runs > 0, "--runs must be at least 1");
    anyhow::ensure!(!args.speeds.is_empty() && !args.omegas.is_empty(), "the grid must not be empty");
    let out = args.out.clone().unwrap_or_else(|| crate::project_root().join("target/imss-report/circular"));
    let folder = crate::output::OutputFolder::claim(&out)?;
    let bar = indicatif::ProgressBar::new((args.speeds.len() * args.omegas.len()) as u64);
    let mut cells = Vec::new();
    let mut example = None;
    for (i, &v) in args.speeds.iter().enumerate() {
        for (j, &w) in args.omegas.iter().enumerate() {
            let (c, first) = cell(v, w, args, args.seed.wrapping_add((1000 * i + j) as u64 * 7919))?;
            if (v - 1.0).abs() < 1e-9 && (w - 1.0).abs() < 1e-9 || example.is_none() {
                example = Some((v, w, first));
            }
            cells.push(c);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    println!(
        "{:>6} {:>6} {:>7} {:>10} {:>10} {:>8} {:>9} {:>10}",
        "v", "ω", "r", "OSPA mean", "OSPA p95", "|ΔN|", "switches", "preserved"
    );
    for c in &cells {
        println!(
            "{:>6.2} {:>6.2} {:>7.3} {:>10.4} {:>10.4} {:>8.4} {:>9} {:>7}/{}",
            c.v,
            c.omega,
            c.radius,
            c.ospa_mean,
            c.ospa_p95,
            c.cardinality_error,
            c.label_switches,
            c.runs_labels_preserved,
            c.runs
        );
    }
    let json = serde_json::json!({
        "seed": args.seed, "runs": args.runs, "duration_s": args.duration, "noise_scale": args.noise,
        "p_d": args.p_d, "ospa": {"c": OSPA_C, "p": OSPA_P}, "cells": cells,
    });
    folder.write("cargo xtask circular-test", |dir| {
        std::fs::write(dir.join("circular.json"), serde_json::to_string_pretty(&json)? + "\n")?;
        if let Some((v, w, ex)) = &example {
            plot_ospa_over_time(&dir.join("circular-ospa-time.svg"), ex, *v, *w)?;
            plot_tracks(&dir.join("circular-tracks.svg"), ex, *v, *w)?;
        }
        plot_heat_map(&dir.join("circular-ospa-heatmap.svg"), &cells, &args.speeds, &args.omegas)
    })?;
    println!("written: {}", out.display());
    Ok(())
}

/// OSPA against time for one run.
///
/// # Errors
/// When drawing fails.
pub fn plot_ospa_over_time(path: &std::path::Path, r: &RunResult, v: f64, w: f64) -> Result<()> {
    let root = SVGBackend::new(path, (800, 360)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = r.ospa.len();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("OSPA over time (c = {OSPA_C} m, p = {OSPA_P}), v = {v} m/s, ω = {w} rad/s"),
            ("sans-serif", 14),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..(n as f64 * 0.04), 0.0..OSPA_C)
        .map_err(err)?;
    chart.configure_mesh().x_desc("t (s)").y_desc("OSPA (m)").draw().map_err(err)?;
    chart
        .draw_series(LineSeries::new(r.ospa.iter().enumerate().map(|(k, o)| (k as f64 * 0.04, *o)), palette(0)))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Top view of true paths (grey) and estimates coloured by label.
///
/// # Errors
/// When drawing fails.
pub fn plot_tracks(path: &std::path::Path, r: &RunResult, v: f64, w: f64) -> Result<()> {
    let root = SVGBackend::new(path, (640, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let radius = v / w;
    let (lo, hi) = (2.5 - radius - 0.5, 2.5 + radius + 0.5);
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Tracks by label (top view), v = {v} m/s, ω = {w} rad/s"), ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(lo..hi, lo..hi)
        .map_err(err)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(err)?;
    chart
        .draw_series(
            r.truth.iter().flatten().map(|p| Circle::new((p.x[0], p.x[1]), 1, RGBColor(180, 180, 180).filled())),
        )
        .map_err(err)?;
    let labels: Vec<u64> = {
        let mut l: Vec<u64> = r.estimates.iter().flatten().map(|p| p.id).collect();
        l.sort_unstable();
        l.dedup();
        l
    };
    for (i, label) in labels.iter().enumerate() {
        let c = palette(i);
        chart
            .draw_series(
                r.estimates
                    .iter()
                    .flatten()
                    .filter(|p| p.id == *label)
                    .map(|p| Circle::new((p.x[0], p.x[1]), 2, c.filled())),
            )
            .map_err(err)?
            .label(format!("label {label}"))
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Mean OSPA as a heat map over the speed × angular-velocity grid.
///
/// # Errors
/// When drawing fails.
pub fn plot_heat_map(path: &std::path::Path, cells: &[Cell], speeds: &[f64], omegas: &[f64]) -> Result<()> {
    let root = SVGBackend::new(path, (760, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(640);
    let hi = cells.iter().map(|c| c.ospa_mean).fold(1e-9, f64::max);
    let lo = cells.iter().map(|c| c.ospa_mean).fold(hi, f64::min);
    let span = (hi - lo).max(1e-9);
    let mut chart = ChartBuilder::on(&left)
        .caption("Mean OSPA (m) over speed and angular velocity", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-0.5..omegas.len() as f64 - 0.5, -0.5..speeds.len() as f64 - 0.5)
        .map_err(err)?;
    let (o, s) = (omegas.to_vec(), speeds.to_vec());
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("ω (rad/s)")
        .y_desc("v (m/s)")
        .x_labels(omegas.len())
        .y_labels(speeds.len())
        .x_label_formatter(&move |x| label_at(&o, *x))
        .y_label_formatter(&move |y| label_at(&s, *y))
        .draw()
        .map_err(err)?;
    for c in cells {
        let i = omegas.iter().position(|w| *w == c.omega).unwrap_or(0) as f64;
        let j = speeds.iter().position(|v| *v == c.v).unwrap_or(0) as f64;
        let rect = Rectangle::new([(i - 0.5, j - 0.5), (i + 0.5, j + 0.5)], ramp((c.ospa_mean - lo) / span).filled());
        chart.draw_series(std::iter::once(rect)).map_err(err)?;
        let text = Text::new(format!("{:.3}", c.ospa_mean), (i - 0.2, j), ("sans-serif", 12).into_font().color(&BLACK));
        chart.draw_series(std::iter::once(text)).map_err(err)?;
    }
    colour_bar(&right, lo, hi, "OSPA (m)")?;
    root.present().map_err(err)?;
    Ok(())
}

/// The grid value nearest to a chart coordinate (cells are centred on integers).
fn label_at(values: &[f64], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() < 1e-6 && i >= 0.0 {
        values.get(i as usize).map(|v| format!("{v}")).unwrap_or_default()
    } else {
        String::new()
    }
}

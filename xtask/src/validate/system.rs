//! Claims `system.*`: the whole loop on the built-in care-home room — fusion against each
//! sensor kind alone, identity through an occlusion thanks to RFID, dithering in the loop, and
//! determinism.

use anyhow::Result;
use imss_system::{Mode, ModeScore, Scenario, Streams, System, TAG_IDENTITY};
use plotters::prelude::*;
use serde_json::json;

use super::{Check, Claim, Context};
use crate::plot::{err, palette};

/// Scenario seeds of the occlusion sweep.
const SWEEP: usize = 12;

/// Runs every `system.*` claim and writes the system plots.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut scenario = Scenario::care_home();
    scenario.seed = ctx.seed_for("system.scenario");
    let system = System::new(scenario.clone())?;
    let plain = system.simulate(false)?;
    let dithered = system.simulate(true)?;
    let scores: Vec<(Mode, ModeScore)> =
        Mode::ALL.iter().map(|&m| Ok((m, system.track(&plain, m)?))).collect::<Result<_>>()?;
    let score = |m: Mode| scores.iter().find(|(k, _)| *k == m).map(|(_, s)| s).expect("every mode is scored");
    let (vision, rfid, fused) = (score(Mode::Vision), score(Mode::Rfid), score(Mode::Fused));
    plot_ospa(ctx, &scores, scenario.frame_rate)?;
    plot_tracks(ctx, &system, &plain, fused)?;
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
        .with("switches", json!({"vision": vision.switches, "rfid": rfid.switches, "fused": fused.switches})),
    ];
    claims.extend(occlusion(ctx, &system, &plain)?);
    let rms =
        |s: &Streams| (s.depth_errors.iter().map(|e| e * e).sum::<f64>() / s.depth_errors.len().max(1) as f64).sqrt();
    claims.push(
        Claim::new(
            "system.dither.depth",
            "II, III",
            "RMS depth error of the loop's vision detections, dithered / plain (four sub-pixel sensor shifts)",
            "dithering halves the quantisation part of the error",
            Check::AtMost(0.95),
            rms(&dithered) / rms(&plain),
        )
        .with(
            "rms_depth_error_m",
            json!({"plain": rms(&plain), "dithered": rms(&dithered), "detections": plain.depth_errors.len()}),
        ),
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

/// The carer walks behind the screen into the bed-side privacy zone: out of every camera's
/// view. Over several scenario seeds, how often does the fused tracker give them the same
/// identity before and after, and how often does vision alone?
fn occlusion(ctx: &mut Context, system: &System, plain: &Streams) -> Result<Vec<Claim>> {
    let carer = system.scenario.people.iter().position(|p| p.name == "carer").unwrap_or(1);
    let fps = system.scenario.frame_rate;
    let window = (2.0 * fps) as usize;
    let longest = plain.hidden(carer, 1).iter().map(|h| h.end - h.start).max().unwrap_or(0) as f64 / fps;
    let (mut kept, mut kept_vision, mut stretches) = (0usize, 0usize, 0usize);
    let mut per_seed = Vec::new();
    for k in 0..SWEEP {
        let mut s = Scenario::care_home();
        s.seed = ctx.seed_for(&format!("system.occlusion.{k}"));
        let sys = System::new(s)?;
        let streams = sys.simulate(false)?;
        let hidden = streams.hidden(carer, window);
        let fused = sys.track(&streams, Mode::Fused)?;
        let vision = sys.track(&streams, Mode::Vision)?;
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
            "Share of the carer's hidden stretches after which fused tracking gives the same identity as before (12 seeds)",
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
    ])
}

fn plot_ospa(ctx: &mut Context, scores: &[(Mode, ModeScore)], fps: f64) -> Result<()> {
    let path = ctx.plot_path("system-ospa.svg");
    let root = SVGBackend::new(&path, (760, 380)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = scores.first().map_or(1, |s| s.1.ospa.len());
    let mut chart = ChartBuilder::on(&root)
        .caption("OSPA over time in the care-home room (2 s moving average)", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..n as f64 / fps, 0.0..1.05)
        .map_err(err)?;
    chart.configure_mesh().x_desc("time (s)").y_desc("OSPA (m)").draw().map_err(err)?;
    let w = (2.0 * fps) as usize;
    for (i, (mode, s)) in scores.iter().enumerate() {
        let c = palette(i);
        let smooth: Vec<(f64, f64)> = (0..s.ospa.len())
            .step_by(5)
            .map(|k| {
                let lo = k.saturating_sub(w / 2);
                let hi = (k + w / 2).min(s.ospa.len());
                (k as f64 / fps, s.ospa[lo..hi].iter().sum::<f64>() / (hi - lo) as f64)
            })
            .collect();
        chart
            .draw_series(LineSeries::new(smooth, c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{} (mean {:.3})", mode.name(), s.mean_ospa))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(err)?;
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
        let c = if *id >= TAG_IDENTITY { palette((*id - TAG_IDENTITY) as usize + 3) } else { RGBColor(90, 90, 90) };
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

//! Claims `system.*`: the whole loop on the built-in care-home room — fusion against each
//! sensor kind alone, identity through an occlusion thanks to RFID, dithering in the loop, and
//! determinism.

use anyhow::Result;
use imss_system::{Evaluation, Mode, ModeScore, Scenario, SensorFrame, Streams, System};
use serde_json::json;

use super::{Check, Claim, Context, stats};
use imss_system::Dithering;

/// Scenario seeds of the occlusion sweep.
const SWEEP: usize = 12;

/// Scenario seeds of the moving-camera sweep.
const MOVING_SWEEP: usize = 6;

/// Person-frames in some pair's view.
fn seen(s: &Streams) -> usize {
    s.frames.iter().map(|f| f.seen.iter().filter(|v| **v).count()).sum()
}

/// `streams` with `f` applied to every frame: a broken input for a control.
fn altered(streams: &Streams, mut f: impl FnMut(usize, &mut SensorFrame)) -> Streams {
    let mut out = streams.clone();
    out.frames.iter_mut().enumerate().for_each(|(k, frame)| f(k, frame));
    out
}

/// The loop's depth-error budget: the RMS depth error a plain and a four-pair dithered pair
/// should show, from the feature's jitter (its depth component, `$j$`, grown by
/// `$1 + 6 i$` in a frame of impairment `$i$`, as the simulator draws it) and the quantisation
/// error of a parallel pair at each person's depth in each pair that sees them,
/// `$\sigma_q = Z^2 p / (f b \sqrt 6)$` (Paper I), which dithering halves (Paper II); each
/// person-pair-frame weighted by its detection probability:
/// `$\sqrt{\overline{j^2 + \sigma_q^2}}$` and `$\sqrt{\overline{j^2 + \sigma_q^2/4}}$`.
/// Returns those two and the RMS quantisation part.
fn depth_budget(system: &System, streams: &Streams) -> (f64, f64, f64) {
    let cams = &system.scenario().cameras;
    let (mut plain, mut dithered, mut q2, mut weight) = (0.0, 0.0, 0.0, 0.0);
    for f in streams.frames.iter().step_by(5) {
        for (v, i) in system.views().iter().zip(&f.impairment) {
            let j = cams.feature_noise * (1.0 + 6.0 * i);
            let w = cams.detection_probability * (1.0 - 0.6 * i);
            for t in &f.truth {
                let p = imss_system::nalgebra::Point3::new(t.x, t.y, cams.feature_height);
                if !v.sees(&p) {
                    continue;
                }
                let z = v.to_rig(&p).z;
                let (fl, b, pitch) = (v.pair.left().focal_length(), v.pair.baseline(), v.pair.left().pixel_pitch());
                let q = (z * z * pitch / (fl * b * 6f64.sqrt())).powi(2);
                plain += w * (j * j + q);
                dithered += w * (j * j + q / 4.0);
                q2 += w * q;
                weight += w;
            }
        }
    }
    let w = weight.max(f64::MIN_POSITIVE);
    ((plain / w).sqrt(), (dithered / w).sqrt(), (q2 / w).sqrt())
}

/// Runs every `system.*` claim and writes the system plots and the evaluation table, in the
/// idealised care-home room ([`Scenario::idealised`]); the realistic room's claims are
/// `mismatch.*`.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut scenario = Scenario::idealised();
    scenario.seed = ctx.seed_for("system.scenario");
    let system = System::new(scenario.clone())?;
    let runs = Evaluation::new(&system)?;
    imss_cli::system::draw(&mut ctx.figures, &system, &runs)?;
    let Evaluation { plain, dithered, moving, still, .. } = &runs;
    let (vision, rfid, fused) = (runs.score(Mode::Vision), runs.score(Mode::Rfid), runs.score(Mode::Fused));
    let [ungated_vision, ungated_fused] = &runs.ungated;
    // The plan: every planning point of the free floor covered, by a plan the ILP proved the
    // fewest pairs (NaN otherwise). The control plans for cameras whose useful range is
    // mistyped as a third of theirs.
    let coverage_of = |p: &imss_system::PlanSummary| {
        if p.optimal { p.covered as f64 / p.points.max(1) as f64 } else { f64::NAN }
    };
    let mut short = scenario.clone();
    short.cameras.range[1] /= 3.0;
    let short_plan = System::new(short).map_or(f64::NAN, |s| coverage_of(s.plan()));
    let (plan_share, plan_control) = ctx.pick(coverage_of(system.plan()), short_plan);
    // Fusion: its control fuses misregistered, overconfident RFID fixes (`misregistered`; fixes
    // that were only overconfident stopped failing once the plan's pairs saw better).
    let overconfident = altered(plain, |_, f| {
        if let Some(fixes) = &mut f.rfid {
            for m in fixes.iter_mut() {
                if let Ok(broken) = crate::validate::misregistered(m) {
                    *m = broken;
                }
            }
        }
    });
    let ratio = |f: &imss_system::ModeScore| f.mean_ospa / super::least(vision.mean_ospa, rfid.mean_ospa);
    let fused_control = system.track(&overconfident, Mode::Fused)?;
    let (fusion_ratio, fusion_control) = ctx.pick(ratio(fused), ratio(&fused_control));
    let mut claims = vec![
        Claim::new(
            "system.plan.pairs",
            "V",
            "The planned pairs cover every planning point of the care-home room's free floor, and the ILP proved them the fewest (covered share; NaN unless proven optimal)",
            "Paper V's covering ILP; the planning points (0.5 m grid of the free floor)",
            Check::Absolute { reference: 1.0, tolerance: 0.0 },
            plan_share,
        )
        .with("pairs", json!(system.plan().pairs.len()))
        .with("design_brief_range", json!([2, 4]))
        .with("plan", json!(system.plan()))
        .control("the cameras' useful range mistyped as a third of theirs (3 m for 9 m)", plan_control),
        Claim::new(
            "system.fusion.ospa",
            "IV, VII",
            "the idealised care-home room (the models' world; the realistic room is mismatch.system.fusion): mean OSPA of fused tracking / the better of vision-only and RFID-only (c = 1 m, p = 2)",
            "fusion must beat either sensor kind alone",
            Check::AtMost(0.9),
            fusion_ratio,
        )
        .samples(fused.ospa.len())
        .with("mean_ospa", json!({"vision": vision.mean_ospa, "rfid": rfid.mean_ospa, "fused": fused.mean_ospa}))
        .with("mean_gospa", json!({"vision": vision.mean_gospa, "rfid": rfid.mean_gospa, "fused": fused.mean_gospa}))
        .with("switches", json!({"vision": vision.switches, "rfid": rfid.switches, "fused": fused.switches}))
        .with("mot", json!({"vision": vision.mot, "rfid": rfid.mot, "fused": fused.mot}))
        .with("per_person", json!({"vision": vision.per_person, "rfid": rfid.per_person, "fused": fused.per_person}))
        .control("the RFID fixes 2 m off along x and their covariance understated a hundred times", fusion_control),
    ];
    claims.extend(occlusion(ctx, &system, plain, [vision, ungated_vision], [fused, ungated_fused])?);
    let rms =
        |s: &Streams| (s.depth_errors.iter().map(|e| e * e).sum::<f64>() / s.depth_errors.len().max(1) as f64).sqrt();
    // Dithering in the loop, against the loop's error budget; the control switches the loop's
    // dithering off (the dithered run's streams are the plain ones).
    let (plain_budget, dithered_budget, quantisation) = depth_budget(&system, plain);
    let predicted = dithered_budget / plain_budget;
    let (dither_ratio, dither_control) = ctx.pick(rms(dithered) / rms(plain), rms(plain) / rms(plain));
    claims.push(
        Claim::new(
            "system.dither.depth",
            "II, III",
            "RMS depth error of the loop's vision detections, dithered / plain (four sub-pixel sensor shifts), against the loop's error budget: the feature's jitter (3 cm, more in degraded frames) plus the quantisation error at each person's depth, which dithering halves",
            "error budget √(j² + σ_q²/4) / √(j² + σ_q²) (Papers I, II); the thesis's factor 2 applies to the quantisation part only",
            Check::Absolute { reference: predicted, tolerance: 0.02 },
            dither_ratio,
        )
        .with("tolerance_reason", json!("the budget is first order in the quantisation and samples every fifth frame: 0.02 of the ratio"))
        .samples(plain.depth_errors.len())
        .with(
            "rms_depth_error_m",
            json!({"plain": rms(plain), "dithered": rms(dithered), "detections": plain.depth_errors.len()}),
        )
        .with(
            "budget_m",
            json!({"plain": plain_budget, "dithered": dithered_budget, "jitter": system.scenario().cameras.feature_noise, "quantisation_rms": quantisation}),
        )
        .control("the loop's dithering switched off", dither_control),
    );
    // The quality gate: which frames it drops. The control gates each frame by the quality of
    // the frame half a run away (a stale or misrouted quality stream).
    let gate = scenario.quality.gate.unwrap_or(3.0);
    let n_frames = plain.frames.len();
    let stale = altered(plain, |k, f| f.quality = plain.frames[(k + n_frames / 2) % n_frames].quality.clone());
    let (gated_real, gated_broken) = ctx.pick(plain, &stale);
    let (gs, gs_control) = (gate_stats(gated_real, gate), gate_stats(gated_broken, gate));
    let stale_words = "each frame gated by the quality index of the frame half a run away (a stale quality stream)";
    claims.push(
        Claim::new(
            "system.quality.recall",
            "VIII",
            "Share of the degraded pair frames (the panel's latent quality below the gate) that the FDV quality gate drops",
            "the network's QI follows the panel's scale",
            Check::AtLeast(0.9),
            gs.recall(),
        )
        .samples(gs.degraded)
        .with("gate", json!(gate))
        .with("episodes", json!(scenario.quality))
        .control(stale_words, gs_control.recall()),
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
        .samples(gs.clean)
        .control(stale_words, gs_control.false_drops()),
    );
    // Moving cameras: one pair that follows the tracked people against the same pair standing
    // still at its best floor-covering pose, over several scenario seeds. Its control gives
    // the rail speed in the wrong unit (5 cm/s for 1 m/s), so that every move takes the pair
    // out of service for most of a minute.
    let (mut seeds_seen, mut per_seed) = (Vec::new(), Vec::new());
    for k in 0..MOVING_SWEEP {
        let mut s = scenario.clone();
        s.seed = ctx.seed_for(&format!("system.moving.{k}"));
        let (m, st) = if k == 0 {
            s.seed = scenario.seed;
            (moving.clone(), still.clone())
        } else {
            {
                let system = System::new(s.clone())?;
                (system.run_moving(Dithering::Off)?, system.run_standing()?)
            }
        };
        let mut slow = s.clone();
        slow.moving.rail_speed = s.moving.rail_speed / 20.0;
        let r = System::new(slow)?.run_moving(Dithering::Off)?;
        let (a, b, c) = (seen(&m.streams), seen(&st.streams), seen(&r.streams));
        let travel: f64 = m.moves.iter().map(|v| v.distance).sum();
        per_seed.push(
            json!({"seed": s.seed, "seen_moving": a, "seen_still": b, "seen_slow_rail": c, "moves": m.moves.len(), "rail_travel_m": travel,
            "mean_ospa_moving": m.score.mean_ospa, "mean_ospa_still": st.score.mean_ospa}),
        );
        let (real, broken) = ctx.pick(a, c);
        seeds_seen.push((real as f64, broken as f64, b as f64));
    }
    // Non-inferiority with its sampling error: the lower end of the 95 % bootstrap interval over
    // the seeds of the pooled ratio must exceed 0.95.
    let boot = ctx.seed_for("system.moving.bootstrap");
    let lower = |pick: fn(&(f64, f64, f64)) -> f64| {
        stats::bootstrap_interval(&seeds_seen, 2000, 0.95, boot, |s| {
            s.iter().map(|x| pick(x)).sum::<f64>() / s.iter().map(|x| x.2).sum::<f64>()
        })
    };
    let (interval, interval_control) = (lower(|x| x.0), lower(|x| x.1));
    let pooled = seeds_seen.iter().map(|x| x.0).sum::<f64>() / seeds_seen.iter().map(|x| x.2).sum::<f64>();
    claims.push(
        Claim::new(
            "system.moving.seen",
            "V",
            "Person-frames in the cameras' view: one pair moving on the rail after the fused tracks sees no fewer than 95 % of what the same pair standing at its best pose sees (lower end of the 95 % bootstrap interval over scenario seeds of the pooled ratio; the tracking cost of the moves is in the details and the evaluation table)",
            "the thesis' moving cameras follow the people; a pair sees nothing while it travels. Whether it sees more is not resolved by these seeds: see the interval",
            Check::Above(0.95),
            interval.0,
        )
        .samples(seeds_seen.len())
        .with("pooled_ratio", json!(pooled))
        .with("interval_95", json!([interval.0, interval.1]))
        .with("per_seed", json!(per_seed))
        .with("fixed_plan_seen", json!(seen(plain)))
        .with("moving", json!(scenario.moving))
        .control("the rail speed given in the wrong unit (5 cm/s for 1 m/s)", interval_control.0),
    );
    // Determinism: a second system from the same scenario gives the same scores; its control
    // runs the second system from the next seed.
    let mut other = scenario.clone();
    other.seed = scenario.seed.wrapping_add(1);
    let (again, again_control) = ctx.pick(scenario, other);
    let differs = |s: Scenario| -> Result<usize> {
        let sys = System::new(s)?;
        let second = sys.track(&sys.simulate(Dithering::Off)?, Mode::Fused)?;
        Ok(usize::from(serde_json::to_string(&second)? != serde_json::to_string(fused)?))
    };
    claims.push(
        Claim::new(
            "system.deterministic",
            "closed form",
            "The same seed gives the same run (fused scores and tracks serialised byte for byte; runs that differ)",
            "seeded generators, ordered reductions",
            Check::AtMost(0.0),
            differs(again)? as f64,
        )
        .control("the second run from the next seed", differs(again_control)? as f64),
    );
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

/// Frames of the hidden stretch `h` in which `score` places the person within the OSPA
/// cut-off under the identity they carried most in the `window` frames before it.
fn placed(score: &ModeScore, h: &imss_system::Hidden, window: usize) -> usize {
    let Some(before) = score.dominant(h.person, h.start.saturating_sub(window)..h.start) else {
        return 0;
    };
    (h.start..h.end).filter(|&k| score.assigned[k][h.person] == Some(before)).count()
}

/// The carer walks behind the screen into the bed-side privacy zone: out of every camera's
/// view. Over several scenario seeds: in how many of those frames does the fused output
/// still place them (within the OSPA cut-off, under the identity they had before), against
/// vision alone and against RFID blind to them while hidden; and how often does the identity
/// after the stretch equal the one before?
fn occlusion(
    ctx: &mut Context,
    system: &System,
    plain: &Streams,
    vision0: [&ModeScore; 2],
    fused0: [&ModeScore; 2],
) -> Result<Vec<Claim>> {
    let carer = system.scenario().people.iter().position(|p| p.name == "carer").unwrap_or(1);
    let tag = system.scenario().people[carer].tag;
    let fps = system.scenario().frame_rate;
    let window = (2.0 * fps) as usize;
    let longest = plain.hidden(carer, 1).iter().map(|h| h.end - h.start).max().unwrap_or(0) as f64 / fps;
    let (mut kept, mut kept_vision, mut stretches) = (0usize, 0usize, 0usize);
    let (mut hidden_frames, mut placed_fused, mut placed_vision, mut placed_blind) = (0usize, 0usize, 0usize, 0usize);
    let mut per_seed = Vec::new();
    // Label switches of vision-only tracking with and without the quality gate, and the fused
    // OSPA either way, pooled with the main run's.
    let (mut sw_gated, mut sw_ungated) = (vision0[0].switches, vision0[1].switches);
    let mut ospa_pairs = vec![
        json!({"vision": [vision0[0].mean_ospa, vision0[1].mean_ospa], "fused": [fused0[0].mean_ospa, fused0[1].mean_ospa]}),
    ];
    for k in 0..ctx.size(SWEEP, 3) {
        let mut s = Scenario::idealised();
        s.seed = ctx.seed_for(&format!("system.occlusion.{k}"));
        let sys = System::new(s)?;
        let streams = sys.simulate(Dithering::Off)?;
        let hidden = streams.hidden(carer, window);
        let fused = sys.track(&streams, Mode::Fused)?;
        let vision = sys.track(&streams, Mode::Vision)?;
        let ungated = sys.track_with(&streams, Mode::Vision, None)?;
        // RFID blind to the carer while hidden: their tag's fixes removed in those frames.
        let blind_streams = altered(&streams, |k, f| {
            if hidden.iter().any(|h| (h.start..h.end).contains(&k))
                && let Some(fixes) = &mut f.rfid
            {
                fixes.retain(|m| m.tag() != tag || tag.is_none());
            }
        });
        let blind = sys.track(&blind_streams, Mode::Fused)?;
        sw_gated += vision.switches;
        sw_ungated += ungated.switches;
        ospa_pairs.push(json!({"vision": [vision.mean_ospa, ungated.mean_ospa]}));
        let f = hidden.iter().filter(|h| fused.kept_through(h, window) == Some(true)).count();
        let v = hidden.iter().filter(|h| vision.kept_through(h, window) == Some(true)).count();
        kept += f;
        kept_vision += v;
        stretches += hidden.len();
        let frames: usize = hidden.iter().map(|h| h.end - h.start).sum();
        let (pf, pv, pb) = (
            hidden.iter().map(|h| placed(&fused, h, window)).sum::<usize>(),
            hidden.iter().map(|h| placed(&vision, h, window)).sum::<usize>(),
            hidden.iter().map(|h| placed(&blind, h, window)).sum::<usize>(),
        );
        hidden_frames += frames;
        placed_fused += pf;
        placed_vision += pv;
        placed_blind += pb;
        per_seed.push(json!({"stretches": hidden.len(), "fused_kept": f, "vision_kept": v, "hidden_frames": frames,
            "placed_fused": pf, "placed_vision": pv, "placed_rfid_blind": pb}));
    }
    let share = |n: usize| if stretches == 0 { f64::NAN } else { n as f64 / stretches as f64 };
    let frame_share = |n: usize| if hidden_frames == 0 { f64::NAN } else { n as f64 / hidden_frames as f64 };
    let (placed_real, placed_broken) = ctx.pick(placed_fused, placed_blind);
    let (kept_real, kept_broken) = ctx.pick(kept, kept_vision);
    let blind_words = "RFID blind to the carer while hidden (their tag's fixes removed in those frames)";
    Ok(vec![
        Claim::new(
            "system.occlusion.hidden",
            "IV",
            "While the carer is hidden from every camera (behind the screen, in the privacy zone), the share of those frames in which the fused output still places them within the OSPA cut-off (1 m) under the identity they had before the stretch",
            "RFID keeps following the tagged person where no camera sees: most (more than half) of the hidden frames",
            Check::Above(0.5),
            frame_share(placed_real),
        )
        .samples(hidden_frames)
        .with("longest_hidden_s", json!(longest))
        .with("vision_only_share", json!(frame_share(placed_vision)))
        .control(blind_words, frame_share(placed_broken)),
        Claim::new(
            "system.occlusion.identity",
            "IV",
            "Share of the carer's hidden stretches after which fused tracking gives the same identity as before (the scenario seeds)",
            "RFID keeps following and naming the tagged person where no camera sees; not every time (see the issue notes)",
            Check::AtLeast(0.7),
            share(kept_real),
        )
        .samples(stretches)
        .with("per_seed", json!(per_seed))
        .control("RFID off (vision only)", share(kept_broken)),
        Claim::new(
            "system.occlusion.rfid_gain",
            "IV",
            "The share of hidden frames in which the carer is placed under their identity: fused minus vision only",
            "without RFID a hidden person is placed by no camera; the gain is RFID's",
            Check::AtLeast(0.4),
            frame_share(placed_real) - frame_share(placed_vision),
        )
        .samples(hidden_frames)
        .with("vision_only_share", json!(frame_share(placed_vision)))
        .control(blind_words, frame_share(placed_broken) - frame_share(placed_vision)),
        Claim::new(
            "system.quality.switches",
            "VIII, VII",
            "Vision-only label switches with the FDV quality gate / without it (pooled over the scenario seeds)",
            "degraded frames breed clutter tracks and label changes",
            Check::AtMost(0.8),
            {
                let (g, u) = ctx.pick(sw_gated, sw_ungated);
                g as f64 / u.max(1) as f64
            },
        )
        .with("switches", json!({"gated": sw_gated, "ungated": sw_ungated}))
        .with("mean_ospa_gated_ungated", json!(ospa_pairs))
        .control("the gate switched off (every frame kept)", {
            let (_, u) = ctx.pick(sw_gated, sw_ungated);
            u as f64 / sw_ungated.max(1) as f64
        }),
    ])
}

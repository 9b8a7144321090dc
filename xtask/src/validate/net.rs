//! Claims `net.*`: the care-home room as separate nodes (a Zenoh session each, peers on
//! loopback TCP, scouting off) against the in-process loop: the same tracks without loss,
//! graceful degradation with lost and reordered messages, a camera node killed and
//! restarted, the fusion node killed and restarted from its checkpoint, moving pairs
//! steered by the fusion node's rail commands, the room closed to strangers (mutual TLS
//! and access control against five rogues, each check's control the same rogue against the
//! room without them), and a building of two floors whose link is cut (the controls: a room
//! across the cut, a link never restored).

use anyhow::{Context as _, Result};
use imss_core::stats::quantile;
use imss_net::Faults;
use imss_net::building::{BuildingPlan, BuildingRun, building_over_zenoh, unseen};
use imss_net::loopback::{NetPlan, NetRun, differing, duplicated, foreign_to, room_over_zenoh};
use imss_net::rogues::{FORGED_SHIFT, RogueRun, room_with_rogues};
use imss_system::Track;
use imss_system::nalgebra::Vector2;
use imss_system::{Mode, Scenario, Streams, System};
use serde_json::json;

use super::{Check, Claim, Context};
use imss_system::Dithering;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

/// Mean OSPA (c from the scenario, p = 2) of `tracks` against the truth of `streams`.
fn mean_ospa(system: &System, streams: &Streams, tracks: &[Vec<Track>]) -> Result<f64> {
    let c = system.scenario().tracker.ospa_cutoff;
    let mut sum = 0.0;
    for (f, ts) in streams.frames.iter().zip(tracks) {
        let ys: Vec<Vector2<f64>> = ts.iter().map(|t| Vector2::new(t.x, t.y)).collect();
        sum += gmphd::ospa(&f.truth, &ys, c, 2.0)?.total;
    }
    Ok(sum / tracks.len().max(1) as f64)
}

/// Mean OSPA of `tracks` against the truth of `streams` over the frames `window`.
fn window_ospa(
    system: &System,
    streams: &Streams,
    tracks: &[Vec<Track>],
    window: std::ops::Range<usize>,
) -> Result<f64> {
    let c = system.scenario().tracker.ospa_cutoff;
    let mut sum = 0.0;
    let n = window.len();
    for k in window {
        let ys: Vec<Vector2<f64>> = tracks.get(k).into_iter().flatten().map(|t| Vector2::new(t.x, t.y)).collect();
        sum += gmphd::ospa(&streams.frames[k].truth, &ys, c, 2.0)?.total;
    }
    Ok(sum / n.max(1) as f64)
}

/// The in-process fused tracks of `streams` with `blank` frames' sensor data taken away
/// (`camera`: that pair's frames only; `None`: every sensor), the frames the distributed run
/// could not have had: what the best node can do through the outage.
fn blanked(
    system: &System,
    streams: &Streams,
    blank: std::ops::Range<usize>,
    camera: Option<usize>,
) -> Result<Vec<Vec<Track>>> {
    let mut s = streams.clone();
    for f in &mut s.frames[blank] {
        match camera {
            Some(j) => f.vision[j] = None,
            None => {
                f.vision.iter_mut().for_each(|v| *v = None);
                f.rfid = None;
            }
        }
    }
    let score = system.track(&s, Mode::Fused)?;
    Ok(score.tracks)
}

/// `tracks` one frame late: the control of an off-by-one frame join.
fn one_frame_late(tracks: &[Vec<Track>]) -> Vec<Vec<Track>> {
    std::iter::once(Vec::new()).chain(tracks[..tracks.len().saturating_sub(1)].iter().cloned()).collect()
}

/// `tracks` with the frames of `window` left empty: a node that publishes nothing there.
fn emptied(tracks: &[Vec<Track>], window: std::ops::Range<usize>) -> Vec<Vec<Track>> {
    tracks.iter().enumerate().map(|(k, t)| if window.contains(&k) { Vec::new() } else { t.clone() }).collect()
}

/// Runs every `net.*` claim.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    // The room as the models see it, as the `system.*` claims: these claims measure what the
    // transport does to the tracks (lost, late, duplicated messages), and in the realistic
    // room a lost frame's cost is lost among the world's own errors (the control "a node that
    // publishes nothing for a frame missing a message" then costs 22 % rather than the 25 %
    // the check separates at). The realistic room's loop is judged by `mismatch.*`.
    let mut scenario = Scenario::idealised();
    scenario.seed = ctx.seed_for("system.scenario");
    if ctx.quick {
        scenario.duration = 40.0;
    }
    let system = System::new(scenario.clone())?;
    let streams = system.simulate(Dithering::Off)?;
    let local = system.track(&streams, Mode::Fused)?;
    let local_tracks = local.tracks.clone();
    let clean = NetPlan::default();
    let lossless = room_over_zenoh(&system, &streams, "lossless", clean).context("the lossless run")?;
    let differ = |net: &[Vec<Track>]| {
        net.iter().zip(&local_tracks).filter(|(a, b)| a.iter().map(|t| t.id).ne(b.iter().map(|t| t.id))).count()
            + net.len().abs_diff(local_tracks.len())
    };
    // The lossless controls: the network's tracks joined to the in-process frames one frame late.
    let late = one_frame_late(&lossless.fusion.tracks);
    let (net_tracks, late_tracks) = ctx.pick(&lossless.fusion.tracks, &late);
    let same_ids = differ(net_tracks);
    let ospa_local = mean_ospa(&system, &streams, &local_tracks)?;
    let ospa_net = mean_ospa(&system, &streams, &lossless.fusion.tracks)?;
    let ospa_late = mean_ospa(&system, &streams, late_tracks)?;
    let late_words = "the network's tracks joined to the in-process frames one frame late (an off-by-one join)";
    let lat = &lossless.fusion.latency;
    let bytes: Vec<_> = lossless
        .sensors
        .iter()
        .map(|(n, r)| json!({"node": format!("{n:?}"), "messages": r.sent, "bytes": r.bytes, "bytes_per_message": r.bytes as f64 / r.sent.max(1) as f64}))
        .collect();
    let mut claims = vec![
        Claim::new(
            "net.lossless.labels",
            "the distributed IMSS",
            "Frames whose fused tracks over Zenoh (separate sessions, loopback TCP) carry other identities than the in-process run's",
            "the same scenario and seed give the same tracks",
            Check::AtMost(0.0),
            same_ids as f64,
        )
        .with("frames", json!(local_tracks.len()))
        .with("counters", json!(lossless.fusion.counters))
        .with("sensors", json!(bytes))
        .with(
            "latency_s",
            json!({"p50": quantile(lat, 0.5)?, "p99": quantile(lat, 0.99)?, "pace": clean.pace}),
        )
        .control(late_words, differ(late_tracks) as f64),
        Claim::new(
            "net.lossless.ospa",
            "the distributed IMSS",
            "|mean OSPA over Zenoh − mean OSPA in process| (m)",
            "the issue: below 1e-9",
            Check::AtMost(1e-9),
            (mean_ospa(&system, &streams, net_tracks)? - ospa_local).abs(),
        )
        .with("mean_ospa", json!({"net": ospa_net, "in_process": ospa_local}))
        .control(late_words, (ospa_late - ospa_local).abs()),
    ];
    let faults = Faults { drop: 0.05, reorder: 0.05, duplicate: 0.0, seed: ctx.seed_for("net.faults") };
    let lossy = room_over_zenoh(&system, &streams, "lossy", NetPlan { faults, ..clean }).context("the lossy run")?;
    let ospa_lossy = mean_ospa(&system, &streams, &lossy.fusion.tracks)?;
    // The lossy controls: a node that publishes nothing for a frame missing a message (each of
    // the sensors' messages lost with the run's 5 %, seeded), and tracks merged with those of a
    // second, stale node still publishing the previous frame.
    let sensors = lossy.sensors.len() as i32;
    let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for("net.lossy.control"));
    let dropping: Vec<Vec<Track>> = lossy
        .fusion
        .tracks
        .iter()
        .map(|t| if rng.random::<f64>() < 1.0 - 0.95f64.powi(sensors) { Vec::new() } else { t.clone() })
        .collect();
    let stale_twin: Vec<Vec<Track>> = lossy
        .fusion
        .tracks
        .iter()
        .zip(one_frame_late(&lossy.fusion.tracks))
        .map(|(a, b)| a.iter().cloned().chain(b).collect())
        .collect();
    let (lossy_tracks, dropping) = ctx.pick(&lossy.fusion.tracks, &dropping);
    let (dup_tracks, stale_twin) = ctx.pick(&lossy.fusion.tracks, &stale_twin);
    let ospa_lossy_measured = mean_ospa(&system, &streams, lossy_tracks)?;
    claims.push(
        Claim::new(
            "net.lossy.ospa",
            "the distributed IMSS",
            "Mean OSPA with 5 % of messages lost and 5 % reordered / without",
            "graceful degradation: a lost frame is a missed update, not a failure",
            Check::AtMost(1.25),
            ospa_lossy_measured / ospa_net,
        )
        .samples(lossy.fusion.tracks.len())
        .with("mean_ospa", json!({"lossy": ospa_lossy, "lossless": ospa_net}))
        .with("counters", json!(lossy.fusion.counters))
        .with("dropped", json!(lossy.sensors.iter().map(|(_, r)| r.dropped).sum::<u64>()))
        .control(
            "a node that publishes nothing for a frame missing a message (5 % per sensor, seeded)",
            mean_ospa(&system, &streams, dropping)? / ospa_net,
        ),
    );
    claims.push(
        Claim::new(
            "net.lossy.duplicates",
            "the distributed IMSS",
            "Frames of the lossy run in which one identity is reported twice",
            "labels stay unique under loss and reordering",
            Check::AtMost(0.0),
            duplicated(dup_tracks) as f64,
        )
        .samples(lossy.fusion.tracks.len())
        .control(
            "the tracks merged with a stale second node's (the previous frame's tracks)",
            duplicated(stale_twin) as f64,
        ),
    );
    let kill = NetPlan { pace: 10.0, kill: Some((15.0, 10.0)), stale_after: 0.4, ..clean };
    let restarted = room_over_zenoh(&system, &streams, "restart", kill).context("the restart run")?;
    let c = restarted.fusion.counters;
    let ospa_restart = mean_ospa(&system, &streams, &restarted.fusion.tracks)?;
    // What a user loses: the extra OSPA over the outage and 5 s after it (frames without tracks
    // count with the cut-off), against the uninterrupted run, beyond what the in-process
    // tracker loses without camera 0's frames of the outage.
    let fps = system.scenario().frame_rate;
    // The outage lasts from the kill until camera 0 sends again: at least the 10 s it was
    // down, longer when the room ran ahead meanwhile (the frames it never sent are `missing`).
    let n = streams.frames.len();
    let from = (15.0 * fps) as usize;
    let outage = from..(from + (c.missing as usize).max((10.0 * fps) as usize)).min(n);
    let to = (outage.end + (5.0 * fps) as usize).min(n);
    let reference = blanked(&system, &streams, outage.clone(), Some(0))?;
    let lost_ref = window_ospa(&system, &streams, &reference, from..to)?
        - window_ospa(&system, &streams, &local_tracks, from..to)?;
    let silent = emptied(&restarted.fusion.tracks, outage.clone());
    let (restart_tracks, silent) = ctx.pick(&restarted.fusion.tracks, &silent);
    let lost = |t: &[Vec<Track>]| -> Result<f64> {
        Ok(window_ospa(&system, &streams, t, from..to)?
            - window_ospa(&system, &streams, &lossless.fusion.tracks, from..to)?)
    };
    let empty_frames = restarted
        .fusion
        .tracks
        .iter()
        .zip(&streams.frames)
        .filter(|(t, f)| t.is_empty() && !f.truth.is_empty())
        .count();
    claims.push(
        Claim::new(
            "net.restart.frames",
            "the distributed IMSS",
            "Camera node 0 killed at 15 s for 10 s and restarted: the extra mean OSPA over the outage (until it sends again) and 5 s after it, against the uninterrupted run, beyond the in-process tracker's without camera 0's frames of the outage (m)",
            "the in-process loop on the same streams with camera 0 blanked over the outage; 5 cm allowed for the frames lost around the kill and the return",
            Check::AtMost(0.05),
            lost(restart_tracks)? - lost_ref,
        )
        .samples(to - from)
        .with("extra_ospa_m", json!({"net": lost(&restarted.fusion.tracks)?, "in_process_without_camera_0": lost_ref}))
        .with("outage_frames", json!(outage.len()))
        .with("frames_without_tracks_while_people_present", json!(empty_frames))
        .with("stale_events", json!(c.stale))
        .with("missing_sensor_frames", json!(c.missing))
        .with("mean_ospa", json!({"restart": ospa_restart, "lossless": ospa_net}))
        .with("duplicated_label_frames", json!(duplicated(&restarted.fusion.tracks)))
        .control("a node that publishes nothing while a sensor is stale (the outage's frames empty)", lost(silent)? - lost_ref),
    );
    let (stale, no_kill) = ctx.pick(c.stale, lossless.fusion.counters.stale);
    claims.push(
        Claim::new(
            "net.restart.stale",
            "the distributed IMSS",
            "Times the fusion node marked a sensor stale in the restart run",
            "the killed camera goes stale at least once",
            Check::AtLeast(1.0),
            stale as f64,
        )
        .control("the same count where no camera was killed (the lossless run)", no_kill as f64),
    );
    claims.extend(fusion_restart(ctx, &system, &streams, clean, &lossless.fusion.tracks, &local_tracks)?);
    claims.push(moving(ctx, &system, &streams, clean)?);
    claims.extend(security(ctx, &system, &streams, &local_tracks)?);
    claims.extend(building(ctx)?);
    Ok(claims)
}

/// How long the building claims cut the link between floors (s at real time): longer than
/// Zenoh's lease (10 s), so that the routers give the link up.
const CUT: f64 = 12.0;

/// Claims `net.building.*`: two floors of two rooms (`imss_net::building`, every node a
/// client of its floor's router, the floors joined by a TCP link), the link between them cut
/// for [`CUT`] s and restored. The controls: one room's fusion node on the other side of the
/// cut from its sensors; the link never restored.
fn building(ctx: &Context) -> Result<Vec<Claim>> {
    let (mut systems, mut locals) = (Vec::new(), Vec::new());
    for i in 0..4 {
        let mut s = Scenario::care_home();
        s.seed = ctx.seed_for(&format!("net.building.{i}"));
        s.duration = 4.0 + CUT + 8.0;
        let system = System::new(s)?;
        let streams = system.simulate(Dithering::Off)?;
        locals.push(system.track(&streams, Mode::Fused)?.tracks);
        systems.push((system, streams));
    }
    let plan = BuildingPlan { cut: (4.0, CUT), ..BuildingPlan::default() };
    let building = building_over_zenoh(&systems, &plan).context("the building")?;
    let across = building_over_zenoh(&systems, &BuildingPlan { across: true, ..plan })
        .context("the building with a room across the cut")?;
    let never = building_over_zenoh(&systems, &BuildingPlan { restore: false, ..plan })
        .context("the building whose link is not restored")?;
    let (run, across) = ctx.pick(&building, &across);
    let (cut_run, never) = ctx.pick(&building, &never);
    let differ = |b: &BuildingRun| -> usize {
        b.rooms.iter().zip(&locals).map(|(r, local)| differing(&r.run.fusion.tracks, local)).sum()
    };
    let lost = |b: &BuildingRun| -> Vec<(usize, usize)> {
        b.rooms.iter().map(|r| unseen(&r.received, r.run.fusion.tracks.len(), r.floor, Some(b.cut))).collect()
    };
    let outside = |b: &BuildingRun| lost(b).iter().map(|l| l.1).sum::<usize>();
    let p99 = |b: &BuildingRun| {
        let v: Vec<f64> = b.rooms.iter().flat_map(|r| r.run.fusion.latency.iter().copied()).collect();
        1e3 * quantile(&v, 0.99).unwrap_or(f64::NAN)
    };
    let across_words = "room f1-r0's fusion node a client of floor 0's router, its sensors of floor 1's: the cut runs through the room";
    let never_words = "the link never restored after the cut";
    let frames: usize = locals.iter().map(Vec::len).sum();
    let source = "issue 23: a cut between floors costs nothing within a room, and at a viewer across it only what was published while it was down";
    Ok(vec![
        Claim::new(
            "net.building.rooms",
            "the distributed IMSS",
            &format!("Frames of four rooms on two floors (each room's nodes clients of its floor's Zenoh router, the floors joined by a TCP link) whose fused tracks differ from their in-process runs, with the link between the floors cut for {CUT} s (longer than Zenoh's 10-s lease) and restored"),
            source,
            Check::AtMost(0.0),
            differ(run) as f64,
        )
        .samples(frames)
        .with("fusion_p99_ms", json!({"run": p99(run), "control": p99(across)}))
        .control(across_words, differ(across) as f64),
        Claim::new(
            "net.building.cut",
            "the distributed IMSS",
            "Frames of those rooms whose tracks the building's viewer (a client of floor 0's router) did not receive outside the cut (from 0.5 s before it to 3 s after it, the routers' reconnection)",
            source,
            Check::AtMost(0.0),
            outside(cut_run) as f64,
        )
        .samples(frames)
        .with("lost_per_room", json!({"run": lost(cut_run), "control": lost(never)}))
        .with("cut_s", json!(cut_run.cut.up - cut_run.cut.down))
        .control(never_words, outside(never) as f64),
    ])
}

/// Claims `net.security.*`: the room over a router hub with the rogues of
/// `imss_net::rogues` attached, secured (mutual TLS over QUIC, the room's access control);
/// each control is the same rogue against the same room without them.
fn security(ctx: &Context, system: &System, streams: &Streams, local: &[Vec<Track>]) -> Result<Vec<Claim>> {
    let secured = room_with_rogues(system, streams, "secured", true).context("the secured room with rogues")?;
    let open = room_with_rogues(system, streams, "open", false).context("the open room with rogues")?;
    let (run, control) = ctx.pick(&secured, &open);
    let differ = |r: &RogueRun| differing(&r.fusion.tracks, local);
    let admitted = |r: &RogueRun| 2usize.saturating_sub(r.rogues.refused);
    let words = "the same rogue against the room without TLS and access control";
    let claim = |id: &str, statement: &str, source: &str, measure: &dyn Fn(&RogueRun) -> usize| {
        Claim::new(id, "the distributed IMSS", statement, source, Check::AtMost(0.0), measure(run) as f64)
            .control(words, measure(control) as f64)
    };
    let source = "issue 23: the room is closed to strangers (docs/security.md)";
    Ok(vec![
        claim(
            "net.security.strangers",
            "Sessions the room's router admits of two strangers: a client with no certificate, one with another CA's certificate",
            source,
            &admitted,
        )
        .with("refused", json!({"secured": secured.rogues.refused, "open": open.rogues.refused})),
        claim(
            "net.security.stranger_tracks",
            "Track messages the two strangers receive",
            source,
            &|r: &RogueRun| r.rogues.plain + r.rogues.other_ca,
        )
        .with("room_viewer_tracks", json!({"secured": secured.rogues.viewer_tracks, "open": open.rogues.viewer_tracks})),
        claim(
            "net.security.impersonation",
            "Malformed messages camera 1's certificate gets to the fusion node on camera 0's key",
            source,
            &|r: &RogueRun| (r.fusion.counters.malformed + r.fusion.counters.foreign) as usize,
        )
        .with("counters", json!({"secured": secured.fusion.counters, "open": open.fusion.counters})),
        claim(
            "net.security.tracks",
            &format!("Frames whose fused tracks differ from the in-process run's, with camera 1's certificate forging camera 0's detections (moved {FORGED_SHIFT} m) before the room starts and the other rogues at work"),
            "the tracks equal the run without the rogues (the in-process run)",
            &differ,
        )
        .samples(local.len())
        .with("forged_messages", json!(secured.rogues.forged)),
        claim(
            "net.security.rail",
            "Rail commands camera 1's certificate gets to a session of camera 0",
            source,
            &|r: &RogueRun| r.rogues.rail_fakes,
        ),
        claim(
            "net.security.viewer_publishes",
            "Fake track messages a viewer's certificate gets to the room's viewer",
            source,
            &|r: &RogueRun| r.rogues.viewer_fakes,
        ),
    ])
}

/// The fusion node killed at 20 s for 3 s and restarted (from its checkpoint file unless
/// `forget`): the tracks, the frame it resumed at and the labels it could not have had.
fn restart_run(system: &System, streams: &Streams, clean: NetPlan, forget: bool) -> Result<(NetRun, usize)> {
    let plan = NetPlan { pace: 10.0, stale_after: 0.4, fusion_kill: Some((20.0, 3.0)), forget, ..clean };
    let room = if forget { "fusion-forget" } else { "fusion-restart" };
    let run = room_over_zenoh(system, streams, room, plan).with_context(|| format!("the {room} run"))?;
    let at_kill = run.at_kill.as_ref().context("no snapshot in the checkpoint when the fusion node was killed")?;
    let foreign = foreign_to(at_kill, &run.fusion.tracks, run.resumed.unwrap_or(0) as usize);
    Ok((run, foreign))
}

/// Claims `net.fusion_restart.*`: the fusion node killed at 20 s for 3 s and restarted from
/// its checkpoint file; and, as the control, restarted without it.
fn fusion_restart(
    ctx: &Context,
    system: &System,
    streams: &Streams,
    clean: NetPlan,
    uninterrupted: &[Vec<Track>],
    local: &[Vec<Track>],
) -> Result<Vec<Claim>> {
    let ((run, foreign), (control, control_foreign)) =
        ctx.controlled(|forget| restart_run(system, streams, clean, forget))?;
    // The label claim swaps the two runs under fault injection; the frames claim measures the
    // run restarted from its checkpoint either way, and breaks its tracks instead.
    let restored = if ctx.inject { &control } else { &run };
    let tracks = &restored.fusion.tracks;
    let ospa = mean_ospa(system, streams, tracks)?;
    let ospa_net = mean_ospa(system, streams, uninterrupted)?;
    let c = restored.fusion.counters;
    // What a user loses: the extra OSPA from the kill to 2 s after the restarted node hears the
    // sensors again, against the uninterrupted run, beyond what the in-process tracker loses
    // when it hears nothing for as long. How long that was depends on the machine's load: the
    // restarted node counts the camera messages it never received (`missing`), whole frames
    // of every camera while it was down.
    let fps = system.scenario().frame_rate;
    let n = streams.frames.len();
    let cameras = system.views().len().max(1) as u64;
    let kill = (20.0 * fps) as usize;
    let deaf = (c.missing / cameras) as usize;
    let back = (kill + deaf.max((3.0 * fps) as usize)).min(n);
    let window = kill..(back + (2.0 * fps) as usize).min(n);
    let reference = blanked(system, streams, kill..back, None)?;
    let lost_ref = window_ospa(system, streams, &reference, window.clone())?
        - window_ospa(system, streams, local, window.clone())?;
    let lost = |t: &[Vec<Track>]| -> Result<f64> {
        Ok(window_ospa(system, streams, t, window.clone())?
            - window_ospa(system, streams, uninterrupted, window.clone())?)
    };
    // The control leaves the tracks empty from the kill to the window's end: a node that
    // neither fills the frames it missed nor resumes its tracks. (Emptying the missed frames
    // alone was too weak a break on a loaded machine: the longer the node is deaf, the more
    // the deaf in-process reference loses as well, and at 0.048 m it passed.)
    let silent = emptied(tracks, kill..window.end);
    let (measured_tracks, silent) = ctx.pick(tracks, &silent);
    Ok(vec![
        Claim::new(
            "net.fusion_restart.frames",
            "the distributed IMSS",
            "The fusion node killed at 20 s and restarted 3 s later from its checkpoint file: the extra mean OSPA from the kill to 2 s after it hears the sensors again, against the uninterrupted run, beyond the in-process tracker's when it hears nothing for as long (m)",
            "the in-process loop with every sensor blanked while the node is down; 5 cm allowed for the messages queued around the kill",
            Check::AtMost(0.05),
            lost(measured_tracks)? - lost_ref,
        )
        .samples(window.len())
        .with("extra_ospa_m", json!({"net": lost(tracks)?, "in_process_deaf_while_down": lost_ref}))
        .with("deaf_frames", json!(back - kill))
        .with("frames_with_tracks", json!(tracks.len()))
        .with("resumed_at_frame", json!(restored.resumed))
        .with("missing_sensor_frames_after_restart", json!(c.missing))
        .with("mean_ospa", json!({"fusion_restart": ospa, "lossless": ospa_net}))
        .control("the tracks left empty from the kill to the window's end (a restart that neither fills the missed frames from the checkpoint nor resumes its tracks)", lost(silent)? - lost_ref),
        Claim::new(
            "net.fusion_restart.labels",
            "the distributed IMSS",
            "Frames with a label twice, plus labels after the restart that the checkpoint neither held nor could issue (at or below its label counter)",
            "the issue: tracks resume from a checkpoint without duplicate labels",
            Check::AtMost(0.0),
            (duplicated(&run.fusion.tracks) + foreign) as f64,
        )
        .with("duplicated_label_frames", json!(duplicated(&run.fusion.tracks)))
        .with("foreign_labels", json!(foreign))
        .with("control_resumed_at_frame", json!(control.resumed))
        .control(
            "the node restarted without its checkpoint (the file deleted while it is down)",
            (duplicated(&control.fusion.tracks) + control_foreign) as f64,
        ),
    ])
}

/// Claim `net.moving.same`: moving pairs steered over Zenoh by the fusion node's rail
/// commands give the in-process closed loop's tracks and moves.
fn moving(ctx: &Context, system: &System, streams: &Streams, clean: NetPlan) -> Result<Claim> {
    let local = system.run_moving(Dithering::Off)?;
    let run =
        room_over_zenoh(system, streams, "moving", NetPlan { moving: true, ..clean }).context("the moving run")?;
    let local_tracks = local.score.tracks.clone();
    let differ = |net: &[Vec<Track>]| differing(net, &local_tracks);
    let count_moves = |commands: &[(u64, u32, imss_net::RailPose)]| -> Result<usize> {
        let mut at: Vec<usize> = system.rail_start()?.held().to_vec();
        let mut moves = 0;
        for (_, pair, to) in commands {
            let c = to.candidate(system).context("a rail command to no candidate")?;
            moves += usize::from(at[*pair as usize] != c);
            at[*pair as usize] = c;
        }
        Ok(moves)
    };
    // The control: the rail commands after the first dropped (a camera that ignores its
    // commands after the first move), and the tracks one frame late.
    let first_only: Vec<(u64, u32, imss_net::RailPose)> = run.fusion.rail.iter().take(1).cloned().collect();
    let late = one_frame_late(&run.fusion.tracks);
    let (tracks, late) = ctx.pick(&run.fusion.tracks, &late);
    let (commands, first_only) = ctx.pick(&run.fusion.rail[..], &first_only[..]);
    let moves = count_moves(commands)?;
    let control = differ(late) + count_moves(first_only)?.abs_diff(local.moves.len());
    Ok(Claim::new(
        "net.moving.same",
        "the distributed IMSS",
        "Frames whose fused tracks differ from the in-process closed loop's, plus moves that differ in number, when the fusion node steers the moving pair over Zenoh",
        "the issue: the fusion node sends rail commands from the moving-camera plan; lossless, the loop is the in-process one",
        Check::AtMost(0.0),
        (differ(tracks) + moves.abs_diff(local.moves.len())) as f64,
    )
    .samples(local_tracks.len())
    .with("frames", json!(local_tracks.len()))
    .with("moves", json!({"net": moves, "in_process": local.moves.len()}))
    .with("rail_commands", json!(run.fusion.rail.len()))
    .with("commands_taken", json!(run.sensors.iter().map(|(_, r)| r.commands).sum::<u64>()))
    .control("the fusion node's rail commands after the first dropped, and its tracks one frame late", control as f64))
}

//! Claims `dither.*`: the dithering algorithm of Papers II and III at point and image level.

use anyhow::Result;
use dither_depth::{Actuation, DepthDifference, Dither, DitherPlan, Marker, SensorNoise, observe_markers};
use imss_core::Intrinsics;
use imss_core::nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde_json::json;
use stereo_geom::{StereoPair, StereoPoint};

use super::{Check, Claim, Context, least};

mod figures;
use figures::{plot_errors, plot_frames};

fn camera() -> Result<Intrinsics> {
    Ok(Intrinsics::new(8e-3, 6e-6, 640, 480)?)
}

/// Quantisation errors `(plain, dithered)` of `n` points around depth `z0`, normalised to `z0`.
fn point_errors(
    pair: &StereoPair,
    plan: DitherPlan,
    actuation: Actuation,
    z0: f64,
    n: usize,
    rng: &mut ChaCha12Rng,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let dither = Dither::new(*pair, plan, actuation)?;
    let (mut plain, mut dith) = (Vec::with_capacity(n), Vec::with_capacity(n));
    while plain.len() < n {
        let q = super::stereo::sample_near_depth(pair, z0, rng)?;
        let z = q.z;
        let Some(px) = pair.quantise(&q)? else { continue };
        let Some(est) = pair.triangulate(&pair.pixel_centres(&px))? else { continue };
        let Ok(res) = dither.estimate_point(&q) else { continue };
        let scale = (z0 / z).powi(2);
        plain.push((est.z - z) * scale);
        dith.push((res.estimate.depth() - z) * scale);
    }
    Ok((plain, dith))
}

/// A polyline for a plot.
type Curve = Vec<(f64, f64)>;

/// The (RMS, maximum) gains at one depth: of the real dither and of its control's.
type Gains = ((f64, f64), (f64, f64));

/// The RMS of `v` (NaN for an empty or non-finite sample, which fails every check).
fn rms(v: &[f64]) -> f64 {
    imss_core::stats::rms(v).unwrap_or(f64::NAN)
}
fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, e| super::worst(m, e.abs()))
}

/// Runs every `dither.*` claim and writes the dithering plots.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let pair = StereoPair::parallel(camera()?, 0.1)?;
    let n = ctx.size(40_000, 5_000);
    let mut claims = Vec::new();

    // The controls' dither: the actuator never moves (every offset zero), so the "dithered"
    // image pairs repeat the plain one.
    let stuck = |n: usize| DitherPlan::with_offsets(&vec![0.0; n], &vec![0.0; n]);

    // Four pairs, parallel pair, 1–5 m.
    let mut rows = Vec::new();
    let mut curves = (Vec::new(), Vec::new());
    let mut hist = (Vec::new(), Vec::new());
    let mut gains = Vec::new();
    for z0 in [1.0, 2.0, 3.0, 4.0, 5.0] {
        let seed = ctx.seed_for(&format!("dither.point.{z0}"));
        let ((plain, dith), (plain_c, dith_c)) = ctx.controlled(|broken| {
            let plan = if broken { stuck(2)? } else { DitherPlan::four_pairs() };
            point_errors(&pair, plan, Actuation::SensorShift, z0, n, &mut ChaCha12Rng::seed_from_u64(seed))
        })?;
        let gain = |p: &[f64], d: &[f64]| (rms(p) / rms(d), max_abs(p) / max_abs(d));
        gains.push((gain(&plain, &dith), gain(&plain_c, &dith_c)));
        rows.push(json!({"z_m": z0, "rms_plain_m": rms(&plain), "rms_dithered_m": rms(&dith), "max_plain_m": max_abs(&plain), "max_dithered_m": max_abs(&dith)}));
        curves.0.push((z0, 1e3 * rms(&plain)));
        curves.1.push((z0, 1e3 * rms(&dith)));
        if z0 == 2.0 {
            hist = (plain, dith);
        }
    }
    let smallest = |f: &dyn Fn(&Gains) -> f64| gains.iter().map(f).fold(f64::INFINITY, least);
    let stuck_words = "the actuator never moves: every dither offset zero";
    claims.push(
        Claim::new(
            "dither.point.rms_gain",
            "II",
            "point level, parallel pair, 1–5 m: four-pair dithering reduces the RMS depth quantisation error by at least 1.8 (smallest gain over the depths)",
            "thesis: by half",
            Check::AtLeast(1.8),
            smallest(&|g| g.0.0),
        )
        .samples(5 * n)
        .with("depths", json!(rows))
        .with("points_per_depth", json!(n))
        .control(stuck_words, smallest(&|g| g.1.0)),
    );
    claims.push(
        Claim::new(
            "dither.point.max_gain",
            "II",
            "point level, parallel pair, 1–5 m: four-pair dithering reduces the maximum depth quantisation error by at least 1.8 (smallest gain)",
            "thesis: by half",
            Check::AtLeast(1.8),
            smallest(&|g| g.0.1),
        )
        .samples(5 * n)
        .control(stuck_words, smallest(&|g| g.1.1)),
    );

    // One camera only; the control dithers both cameras (four pairs), whose gain is 2.
    let seed = ctx.seed_for("dither.one_camera");
    let predicted = ((1.0f64 / 6.0) / (5.0 / 48.0)).sqrt();
    let (one, both) = ctx.controlled(|broken| {
        let plan = if broken { DitherPlan::four_pairs() } else { DitherPlan::one_camera() };
        let (plain, d) =
            point_errors(&pair, plan, Actuation::SensorShift, 2.0, n, &mut ChaCha12Rng::seed_from_u64(seed))?;
        Ok(rms(&plain) / rms(&d))
    })?;
    claims.push(
        Claim::new(
            "dither.point.one_camera",
            "II",
            "dithering one camera only (two image pairs) gives the intermediate RMS gain predicted by uniform(p) ⊕ uniform(p/2): √((1/6)/(5/48)) = 1.265",
            "closed form",
            Check::Relative { reference: predicted, tolerance: 0.05 },
            one,
        )
        .samples(n)
        .control("the right camera dithered too (the plan's right offsets not left at zero)", both),
    );

    // N stages; the control's actuator stays at the first stage's offset.
    let m = ctx.size(20_000, 3_000);
    let stage_seeds: Vec<u64> = (1..=8usize).map(|k| ctx.seed_for(&format!("dither.stages.{k}"))).collect();
    let ((slope, stage_rms), (slope_c, _)) = ctx.controlled(|broken| {
        let mut pts = Vec::new();
        for (k, &seed) in stage_seeds.iter().enumerate() {
            let stages = k + 1;
            let plan = if broken { stuck(stages)? } else { DitherPlan::stages(stages)? };
            let (_, d) =
                point_errors(&pair, plan, Actuation::SensorShift, 2.0, m, &mut ChaCha12Rng::seed_from_u64(seed))?;
            pts.push(((stages as f64).ln(), rms(&d).ln()));
        }
        let k = pts.len() as f64;
        let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / k, pts.iter().map(|p| p.1).sum::<f64>() / k);
        let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
            / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
        Ok((slope, pts.iter().map(|p| p.1.exp()).collect::<Vec<_>>()))
    })?;
    claims.push(
        Claim::new(
            "dither.point.n_stage_exponent",
            "II (generalised)",
            "N-stage dithering, N = 1…8 per camera: the RMS error falls as 1/N (fitted exponent of RMS against N)",
            "deterministic dither: quantiser step p/N",
            Check::Absolute { reference: -1.0, tolerance: 0.05 },
            slope,
        )
        .samples(8 * m)
        .with("rms_m", json!(stage_rms))
        .control(stuck_words, slope_c),
    );

    // Camera translation and the sensor-shifted pair.
    let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for("dither.translation"));
    let (plain_t, trans) =
        point_errors(&pair, DitherPlan::four_pairs(), Actuation::CameraTranslation, 2.0, n / 4, &mut rng)?;
    let shifted = StereoPair::sensor_shifted_at(camera()?, 0.1, 2.0)?;
    let seed = ctx.seed_for("dither.shifted");
    let ((gain_s, max_gain_s), (gain_c, _)) = ctx.controlled(|broken| {
        let plan = if broken { stuck(2)? } else { DitherPlan::four_pairs() };
        let (p, d) =
            point_errors(&shifted, plan, Actuation::SensorShift, 2.0, n, &mut ChaCha12Rng::seed_from_u64(seed))?;
        Ok((rms(&p) / rms(&d), max_abs(&p) / max_abs(&d)))
    })?;
    claims.push(
        Claim::new(
            "dither.shifted.gain",
            "III",
            "sensor-shifted pair (Z0 = 2 m) dithered by micro-movement of its shifted sensors: the same ≥ 1.8 RMS gain as the parallel pair, with no rectification step",
            "thesis statement",
            Check::AtLeast(1.8),
            gain_s,
        )
        .samples(n)
        .with("max_gain", json!(max_gain_s))
        .with("camera_translation_gain_parallel_2m", json!(rms(&plain_t) / rms(&trans)))
        .control(stuck_words, gain_c),
    );

    claims.push(differential(ctx, &pair)?);
    claims.extend(image_level(ctx, &pair)?);
    plot_errors(ctx, &curves, &hist)?;
    Ok(claims)
}

fn differential(ctx: &mut Context, pair: &StereoPair) -> Result<Claim> {
    let dither = Dither::new(*pair, DitherPlan::four_pairs(), Actuation::SensorShift)?;
    // The control: the actuator is stuck at zero while the combiner assumes the half-pixel
    // offsets it commanded.
    let stuck = Dither::new(*pair, DitherPlan::with_offsets(&[0.0, 0.0], &[0.0, 0.0])?, Actuation::SensorShift)?;
    let estimate = |q: &Point3<f64>, broken: bool| -> Result<dither_depth::DitheredDepth> {
        if !broken {
            return Ok(dither.estimate_point(q)?.estimate);
        }
        let assumed = dither.captures(q.z)?;
        let actual = stuck.captures(q.z)?;
        let obs = actual
            .iter()
            .map(|c| -> Result<StereoPoint> {
                let px = c.pair.quantise(q)?.ok_or_else(|| anyhow::anyhow!("the target is in view"))?;
                Ok(c.pair.pixel_centres(&px))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(dither.combine(&assumed, &obs)?)
    };
    let seed = ctx.seed_for("dither.differential");
    let s = 0.005; // 5 mm, below the 30 mm plane spacing at 2 m
    let trials = ctx.size(20_000, 3_000);
    let ((rms_norm, resolved, resolved_plain), (control, ..)) = ctx.controlled(|broken| {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let (mut z2, mut resolved, mut resolved_plain) = (0.0, 0usize, 0usize);
        for _ in 0..trials {
            let z = 2.0 + rng.random_range(-0.1..0.1);
            let a = Point3::new(rng.random_range(-0.3..-0.05), rng.random_range(-0.1..0.1), z);
            let b = Point3::new(rng.random_range(0.05..0.3), rng.random_range(-0.1..0.1), z + s);
            let (ea, eb) = (estimate(&a, broken)?, estimate(&b, broken)?);
            let d = DepthDifference::between(&ea, &eb);
            z2 += d.normalised_error(s).powi(2);
            resolved += usize::from(d.difference > 0.0);
            let plain = |q: &Point3<f64>| -> Result<f64> {
                let px = pair.quantise(q)?.ok_or_else(|| anyhow::anyhow!("in view"))?;
                Ok(pair.triangulate(&pair.pixel_centres(&px))?.map_or(f64::NAN, |p| p.z))
            };
            resolved_plain += usize::from(plain(&b)? - plain(&a)? > 0.0);
        }
        Ok(((z2 / trials as f64).sqrt(), resolved, resolved_plain))
    })?;
    Ok(Claim::new(
        "dither.differential.consistency",
        "II",
        "differential depth: two targets 5 mm apart in depth at 2 m; the measured differences agree with the separation within the predicted uncertainty (RMS of (ΔZ − s)/σ_ΔZ)",
        "predicted σ_ΔZ = √(σ₁² + σ₂²)",
        Check::Absolute { reference: 1.0, tolerance: 0.15 },
        rms_norm,
    )
    .samples(trials)
    .with("sign_resolved_dithered", json!(resolved as f64 / trials as f64))
    .with("sign_resolved_plain", json!(resolved_plain as f64 / trials as f64))
    .control("the actuator stuck at zero while the combiner assumes the commanded half-pixel offsets", control))
}

/// Markers on a plane at `z0`, jittered so that their sub-pixel phases vary.
fn markers(rng: &mut ChaCha12Rng, z0: f64, flux: f64) -> Vec<Marker> {
    let mut out = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            let x = -0.3 + 0.06 * i as f64 + rng.random_range(-0.01..0.01);
            let y = -0.22 + 0.045 * j as f64 + rng.random_range(-0.01..0.01);
            out.push(Marker { position: Point3::new(x, y, z0 + rng.random_range(-0.03..0.03)), radius: 0.3e-3, flux });
        }
    }
    out
}

/// RMS depth errors of rendered markers at noise `noise` and flux `flux`: one image pair,
/// four undithered pairs averaged (the fair baseline: as many frames, no offsets), and four
/// dithered pairs.
struct ImageErrors {
    plain: f64,
    repeated: f64,
    dithered: f64,
    markers: usize,
}

fn image_errors(
    pair: &StereoPair,
    plan: DitherPlan,
    frames: usize,
    flux: f64,
    noise: &SensorNoise,
    rng: &mut ChaCha12Rng,
) -> Result<ImageErrors> {
    let dither = Dither::new(*pair, plan, Actuation::SensorShift)?;
    let repeat = Dither::new(*pair, DitherPlan::with_offsets(&[0.0, 0.0], &[0.0, 0.0])?, Actuation::SensorShift)?;
    let z0 = 2.0;
    let (captures, repeats) = (dither.captures(z0)?, repeat.captures(z0)?);
    let (mut sp, mut sr, mut sd, mut n) = (0.0, 0.0, 0.0, 0usize);
    for _ in 0..frames {
        let ms = markers(rng, z0, flux);
        let per: Vec<Vec<Option<StereoPoint>>> =
            captures.iter().map(|c| observe_markers(c, &ms, noise, rng)).collect::<dither_depth::Result<_>>()?;
        let rep: Vec<Vec<Option<StereoPoint>>> =
            repeats.iter().map(|c| observe_markers(c, &ms, noise, rng)).collect::<dither_depth::Result<_>>()?;
        for (k, m) in ms.iter().enumerate() {
            let (Some(obs), Some(robs)) = (
                per.iter().map(|o| o[k]).collect::<Option<Vec<_>>>(),
                rep.iter().map(|o| o[k]).collect::<Option<Vec<_>>>(),
            ) else {
                continue;
            };
            let Some(plain) = pair.triangulate(&robs[0])? else { continue };
            let (Ok(est), Ok(avg)) = (dither.combine(&captures, &obs), repeat.combine(&repeats, &robs)) else {
                continue;
            };
            sp += (plain.z - m.position.z).powi(2);
            sr += (avg.depth() - m.position.z).powi(2);
            sd += (est.depth() - m.position.z).powi(2);
            n += 1;
        }
    }
    let r = |s: f64| (s / n.max(1) as f64).sqrt();
    Ok(ImageErrors { plain: r(sp), repeated: r(sr), dithered: r(sd), markers: n })
}

fn image_level(ctx: &mut Context, pair: &StereoPair) -> Result<Vec<Claim>> {
    let frames = ctx.size(12, 3);
    let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for("dither.image"));
    // Moderate noise: a typical sensor, markers of 20 000 e⁻.
    let noise = SensorNoise::typical();
    let seed = ctx.seed_for("dither.image.gain");
    let (e, control) = ctx.controlled(|broken| {
        let plan = if broken { DitherPlan::with_offsets(&[0.0, 0.0], &[0.0, 0.0])? } else { DitherPlan::four_pairs() };
        image_errors(pair, plan, frames, 20_000.0, &noise, &mut ChaCha12Rng::seed_from_u64(seed))
    })?;
    // Raise the read noise (and dim the markers) until dithering gains nothing over as many
    // undithered frames.
    let mut sweep = Vec::new();
    let mut vanishes = None;
    for (read, flux) in [
        (2.0, 40_000.0),
        (5.0, 20_000.0),
        (20.0, 10_000.0),
        (50.0, 6_000.0),
        (100.0, 5_000.0),
        (200.0, 4_000.0),
        (300.0, 4_000.0),
    ] {
        let nz = SensorNoise { read, ..noise };
        let x = image_errors(pair, DitherPlan::four_pairs(), frames.div_ceil(2), flux, &nz, &mut rng)?;
        if x.markers == 0 {
            continue;
        }
        let snr = flux / (flux + 25.0 * (read * read + noise.background)).sqrt();
        let over_repeats = x.repeated / x.dithered;
        sweep.push(json!({"read_noise_e": read, "flux_e": flux, "snr": snr, "rms_plain_m": x.plain, "rms_repeated_m": x.repeated,
            "rms_dithered_m": x.dithered, "gain_over_one_pair": x.plain / x.dithered, "gain_over_repeats": over_repeats, "markers": x.markers}));
        if vanishes.is_none() && over_repeats < 1.1 {
            vanishes = Some(json!({"read_noise_e": read, "flux_e": flux, "snr": snr}));
        }
    }
    plot_frames(ctx, pair)?;
    Ok(vec![
        Claim::new(
            "dither.image.gain",
            "II",
            "image level: rendered markers (σ 0.3 mm at 2 m, area-integrating pixels, shot noise, 5 e⁻ read noise, 20 e⁻ background), centroid detection: four dithered pairs keep an RMS depth gain of at least 1.5 over four undithered pairs (as many frames, averaged: the fair baseline)",
            "issue target",
            Check::AtLeast(1.5),
            e.repeated / e.dithered,
        )
        .samples(e.markers)
        .control("the actuator never moves: the four \"dithered\" pairs repeat the plain one", control.repeated / control.dithered)
        .with("gain_over_one_pair", json!(e.plain / e.dithered))
        .with("rms_one_pair_m", json!(e.plain))
        .with("rms_four_undithered_pairs_m", json!(e.repeated))
        .with("rms_four_dithered_pairs_m", json!(e.dithered))
        .with("gain_over_four_undithered_pairs", json!(e.repeated / e.dithered))
        .with("markers", json!(e.markers))
        .with("note", json!("half-pixel offsets cancel the first harmonic of the centroid's pixel-locking error, so for small bright spots the gain exceeds the factor 2 of pure quantisation"))
        .with("noise_sweep", json!(sweep))
        .with("gain_over_repeats_below_1_1_at", vanishes.unwrap_or(json!(null))),
    ])
}

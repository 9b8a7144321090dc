//! Claims `stereo.*`: Paper I's iso-disparity geometry, Paper III's sensor-shifted pair and
//! Paper XIV's rectification effect, against closed forms and Monte Carlo.

use anyhow::{Context as _, Result};
use imss_core::Intrinsics;
use imss_core::nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde_json::json;
use stereo_geom::{IsoDisparitySurface, StereoPair};

use super::{Check, Claim, Context, least, worst};

mod figures;
use figures::{plot_common_fov, plot_floor_uncertainty, plot_iso_disparity};

/// The reference camera of the methods notes: f = 8 mm, 6 µm pixels, VGA.
fn camera() -> Result<Intrinsics> {
    Ok(Intrinsics::new(8e-3, 6e-6, 640, 480)?)
}

/// A random point seen by a parallel pair near depth `z0`: depth uniform over a window of at
/// least two plane spacings (so the disparity phases mix), lateral position inside the overlap.
pub(super) fn sample_near_depth(pair: &StereoPair, z0: f64, rng: &mut ChaCha12Rng) -> Result<Point3<f64>> {
    let (f, b, p) = (pair.left().focal_length(), pair.baseline(), pair.left().pixel_pitch());
    let w = (0.05 * z0).max(2.0 * p * z0 * z0 / (f * b));
    let z = z0 + rng.random_range(-w..w);
    let half = 0.4 * pair.common_fov_width(z)?;
    Ok(Point3::new(rng.random_range(-half..half), rng.random_range(-0.1..0.1) * z, z))
}

/// Runs every `stereo.*` claim and writes the stereo plots.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut claims = Vec::new();
    claims.extend(parallel(ctx)?);
    claims.push(unequal(ctx)?);
    claims.extend(convergent(ctx)?);
    claims.extend(shifted(ctx)?);
    claims.push(rectification(ctx)?);
    claims.extend(consistency(ctx)?);
    plot_iso_disparity(ctx)?;
    plot_floor_uncertainty(ctx)?;
    plot_common_fov(ctx)?;
    Ok(claims)
}

/// The largest distance of a pixel-boundary intersection of `raster` from the analytic
/// quantised iso-disparity surface of its index difference computed for `model`, relative to
/// its depth; and how many were checked. `model` is `raster` itself, or a mis-calibrated copy
/// of it for a control.
fn boundary_residual(raster: &StereoPair, model: &StereoPair, z_max: f64) -> Result<(f64, usize)> {
    let n = i64::from(raster.left().resolution().0);
    let (mut worst_rel, mut count) = (0.0f64, 0usize);
    for m_l in (0..=n).step_by(8) {
        for m_r in (0..=n).step_by(5) {
            let Some(p) = raster.boundary_intersection(m_l, m_r) else {
                continue;
            };
            if p.z > z_max {
                continue;
            }
            let Ok(surface) = model.iso_disparity(m_l - m_r) else {
                continue;
            };
            worst_rel = worst(worst_rel, surface.distance(&p) / p.z);
            count += 1;
        }
    }
    Ok((worst_rel, count))
}

/// The reference camera with its focal length scaled by `s` (a calibration error).
fn camera_scaled(s: f64) -> Result<Intrinsics> {
    Ok(Intrinsics::new(8e-3 * s, 6e-6, 640, 480)?)
}

fn parallel(ctx: &mut Context) -> Result<Vec<Claim>> {
    let pair = StereoPair::parallel(camera()?, 0.1)?;
    // The control's model: the same pair with its focal length 10 % off.
    let off = StereoPair::parallel(camera_scaled(1.1)?, 0.1)?;
    let (f, b, p) = (8e-3, 0.1, 6e-6);
    let mut claims = Vec::new();

    let ((worst_rel, count), (control, _)) =
        ctx.controlled(|broken| boundary_residual(&pair, if broken { &off } else { &pair }, 20.0))?;
    claims.push(
        Claim::new(
            "stereo.parallel.planes",
            "I",
            "parallel pair: the quantised iso-disparity surfaces (through pixel-boundary intersections) are the planes Z_k = f b/(k p)",
            "closed form",
            Check::AtMost(1e-12),
            worst_rel,
        )
        .samples(count)
        .with("measure", json!("max distance / depth"))
        .control("the analytic planes of a pair whose focal length is 10 % off", control),
    );

    let spacing_error = |model: &StereoPair| -> Result<f64> {
        let z = |k: i64| -> Result<f64> {
            Ok(match model.iso_disparity(k)? {
                IsoDisparitySurface::Plane { normal, offset } => offset / normal[2],
                IsoDisparitySurface::Cylinder(_) => f64::NAN,
            })
        };
        let mut w = 0.0f64;
        for k in 1..=500i64 {
            let spacing = z(k)? - z(k + 1)?;
            let closed = f * b / (p * (k * (k + 1)) as f64);
            w = worst(w, (spacing / closed - 1.0).abs());
        }
        Ok(w)
    };
    let (spacing, control) = ctx.controlled(|broken| spacing_error(if broken { &off } else { &pair }))?;
    claims.push(
        Claim::new(
            "stereo.parallel.spacing",
            "I",
            "parallel pair: the spacing Z_k - Z_{k+1} equals f b/(p k (k+1)), k = 1..500",
            "closed form",
            Check::AtMost(1e-12),
            spacing,
        )
        .control("the planes of a pair whose focal length is 10 % off, against the same closed form", control),
    );

    let n = ctx.size(200_000, 20_000);
    // The control triangulates with a focal length 2 % off (a calibration error).
    let miscalibrated = StereoPair::parallel(camera_scaled(1.02)?, 0.1)?;
    for z0 in [1.0f64, 2.0, 3.0, 4.0, 5.0] {
        let sigma = z0 * z0 * p / (f * b * 6f64.sqrt());
        let seed = ctx.seed_for(&format!("stereo.rms.{z0}"));
        // A depth window over several plane spacings mixes the disparity phases; errors are
        // normalised to z0 by (z0/Z)², the first-order growth of σ_Z.
        let ((rms, max), (control, _)) = ctx.controlled(|broken| {
            let estimator = if broken { &miscalibrated } else { &pair };
            let mut rng = ChaCha12Rng::seed_from_u64(seed);
            let (mut se, mut max, mut used) = (0.0, 0.0f64, 0usize);
            while used < n {
                let q = sample_near_depth(&pair, z0, &mut rng)?;
                let z = q.z;
                let Some(px) = pair.quantise(&q)? else {
                    continue;
                };
                let Some(est) = estimator.triangulate(&pair.pixel_centres(&px))? else {
                    continue;
                };
                let e = (est.z - z) * (z0 / z).powi(2);
                se += e * e;
                max = worst(max, e.abs());
                used += 1;
            }
            Ok(((se / used.max(1) as f64).sqrt(), max))
        })?;
        claims.push(
            Claim::new(
                &format!("stereo.parallel.rms_depth_{z0:.0}m"),
                "I",
                &format!(
                    "parallel pair at {z0} m: Monte Carlo RMS depth error of quantised triangulation is Z² p/(f b √6)"
                ),
                "closed form σ_Z = Z² p/(f b √6)",
                Check::Relative { reference: sigma, tolerance: 0.05 },
                rms,
            )
            .samples(n)
            .with("max_error_m", json!(max))
            .with("plane_spacing_m", json!(p * z0 * z0 / (f * b)))
            .with("camera", json!({"f_m": f, "pixel_m": p, "baseline_m": b}))
            .control("triangulated with a focal length 2 % off (a calibration error)", control),
        );
    }
    Ok(claims)
}

fn unequal(ctx: &Context) -> Result<Claim> {
    let right = Intrinsics::new(12e-3, 6e-6, 640, 480)?;
    let pair = StereoPair::parallel_unequal(camera()?, right, 0.1)?;
    let off = StereoPair::parallel_unequal(camera()?, Intrinsics::new(13.2e-3, 6e-6, 640, 480)?, 0.1)?;
    let (fl, fr, b) = (8e-3, 12e-3, 0.1);
    // The closed form's line, from the true focal lengths.
    let x_line = -b * (fl + fr) / (2.0 * (fl - fr));
    let ks: Vec<i64> = (-200..=600).step_by(3).collect();
    let ((line, boundary, count), (control, ..)) = ctx.controlled(|broken| {
        let model = if broken { &off } else { &pair };
        let mut line = 0.0f64;
        for &k in &ks {
            let s = model.iso_disparity(k)?;
            for y in [-2.0, 0.0, 1.0, 3.0] {
                line = worst(line, s.distance(&Point3::new(x_line, y, 0.0)));
            }
        }
        let (boundary, count) = boundary_residual(&pair, model, 20.0)?;
        Ok((worst(line, boundary), boundary, count))
    })?;
    Ok(Claim::new(
        "stereo.unequal.common_line",
        "I",
        "f_l ≠ f_r: every iso-disparity plane contains the line Z = 0, X = -b (f_l+f_r)/(2 (f_l-f_r)), and the pixel-boundary intersections lie on those planes (the larger of the line's distance and the boundary residual / depth)",
        "closed form",
        Check::AtMost(1e-12),
        line,
    )
    .samples(count)
    .with("planes_checked", json!(ks.len()))
    .with("common_line_x_m", json!(x_line))
    .with("boundary_intersections_max_rel_distance", json!(boundary))
    .with("focal_lengths_m", json!([fl, fr]))
    .control("the planes of a pair whose right focal length is 10 % off (13.2 mm)", control))
}

fn convergent(ctx: &Context) -> Result<Vec<Claim>> {
    let (b, z0) = (0.3, 2.0);
    let pair = StereoPair::convergent_fixation(camera()?, b, z0)?;
    let mut claims = Vec::new();

    // Vieth–Müller: the closed-form circle through (∓b/2, 0) and (0, Z0), with
    // tan θ = b/(2 Z0): centre (b/2) cot 2θ, radius b/(2 sin 2θ).
    let theta = (b / (2.0 * z0)).atan();
    let (zc, radius) = (b / 2.0 / (2.0 * theta).tan(), b / (2.0 * (2.0 * theta).sin()));
    let verged_off = StereoPair::convergent_fixation(camera()?, b, 1.1 * z0)?;
    let circle_error = |model: &StereoPair| -> Result<(f64, [f64; 2], f64)> {
        let IsoDisparitySurface::Cylinder(c0) = model.iso_disparity(0)? else {
            anyhow::bail!("a convergent pair's surfaces are cylinders")
        };
        let e0 = c0.ellipse().ok_or_else(|| anyhow::anyhow!("the zero-disparity conic is not an ellipse"))?;
        let err = [e0.centre[0].abs(), (e0.centre[1] - zc).abs(), (e0.semi_axis_1 - radius).abs()]
            .into_iter()
            .chain([(e0.semi_axis_2 - radius).abs()])
            .fold(0.0, worst);
        Ok((err, e0.centre, e0.semi_axis_1))
    };
    let ((err, centre, r1), (control, ..)) =
        ctx.controlled(|broken| circle_error(if broken { &verged_off } else { &pair }))?;
    claims.push(
        Claim::new(
            "stereo.convergent.vieth_mueller",
            "I",
            "convergent pair: the zero-disparity curve is the circle through both lens centres and the fixation point (largest deviation of its centre and semi-axes from the closed form, m)",
            "thesis statement; closed form centre (0, (b/2) cot 2θ), radius b/(2 sin 2θ)",
            Check::AtMost(1e-12),
            err,
        )
        .with("closed_form", json!({"centre_z_m": zc, "radius_m": radius}))
        .with("centre_m", json!(centre))
        .with("radius_m", json!(r1))
        .control("the zero-disparity conic of a pair converged on 2.2 m instead of 2 m", control),
    );

    let wide = StereoPair::convergent_fixation(camera()?, 1.1 * b, z0)?;
    let ((measured, not_ellipse, boundary, count), (control, ..)) = ctx.controlled(|broken| {
        let model = if broken { &wide } else { &pair };
        let (mut not_ellipse, mut through) = (0usize, 0.0f64);
        for k in (-120..=120i64).filter(|k| *k != 0) {
            let IsoDisparitySurface::Cylinder(c) = model.iso_disparity(k)? else {
                continue;
            };
            if c.ellipse().is_none() {
                not_ellipse += 1;
            }
            through = worst(through, worst(c.distance(-b / 2.0, 0.0), c.distance(b / 2.0, 0.0)));
        }
        let (boundary, count) = boundary_residual(&pair, model, 20.0)?;
        Ok((worst(through, boundary) + not_ellipse as f64, not_ellipse, boundary, count))
    })?;
    claims.push(
        Claim::new(
            "stereo.convergent.ellipses",
            "I",
            "convergent pair: the k ≠ 0 iso-disparity curves are ellipses through both lens centres, and the pixel-boundary intersections lie on them (largest distance, m or per depth, plus curves that are not ellipses)",
            "thesis statement",
            Check::AtMost(1e-12),
            measured,
        )
        .samples(count)
        .with("curves_checked", json!((-120..=120i64).filter(|k| *k != 0).count()))
        .with("not_ellipses", json!(not_ellipse))
        .with("boundary_intersections_max_rel_distance", json!(boundary))
        .control("the analytic conics of a pair whose baseline is 10 % longer (0.33 m)", control),
    );

    // Rasterise i_l - i_r on a grid and locate every label change by bisection. Between labels
    // k and k + 1 the continuous disparity level lies in [k, k + 1] (floor(a) - floor(b) is
    // floor(a - b) or one more), so the boundary lies between the analytic conics of levels k
    // and k + 1. The level at a boundary point comes from the conics alone: their value is
    // linear in the disparity D, so the root between D_k and D_{k+1} is the conics' level.
    let label = |x: f64, z: f64| pair.disparity_label(&Point3::new(x, 0.0, z));
    let mut boundary_points = Vec::new();
    for ix in 0..41 {
        let x = -0.4 + 0.02 * ix as f64;
        for iz in 0..3000 {
            let (za, zb) = (0.8 + 0.001 * iz as f64, 0.8 + 0.001 * (iz + 1) as f64);
            let (Some(la), Some(lb)) = (label(x, za)?, label(x, zb)?) else {
                continue;
            };
            if la == lb || (la - lb).abs() > 1 {
                continue;
            }
            let (mut lo, mut hi) = (za, zb);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if label(x, mid)? == Some(la) { lo = mid } else { hi = mid }
            }
            let Some(l_hi) = label(x, hi)? else { continue };
            if (la - l_hi).abs() != 1 {
                continue;
            }
            boundary_points.push((x, 0.5 * (lo + hi), la.min(l_hi)));
        }
    }
    let excursion = |model: &StereoPair| -> Result<f64> {
        let mut w = 0.0f64;
        for &(x, z, k) in &boundary_points {
            let (IsoDisparitySurface::Cylinder(ck), IsoDisparitySurface::Cylinder(ck1)) =
                (model.iso_disparity(k)?, model.iso_disparity(k + 1)?)
            else {
                anyhow::bail!("a convergent pair's surfaces are cylinders")
            };
            let (qa, qb) = (ck.eval(x, z), ck1.eval(x, z));
            let level = k as f64 + qa / (qa - qb);
            w = worst(w, worst(worst(k as f64 - level, level - k as f64 - 1.0), 0.0));
        }
        Ok(w)
    };
    let (measured, control) = ctx.controlled(|broken| excursion(if broken { &wide } else { &pair }))?;
    claims.push(
        Claim::new(
            "stereo.convergent.raster",
            "I",
            "convergent pair: every boundary of the rasterised disparity labels i_l - i_r lies between the analytic conics of its two labels (largest excursion outside them, in pixels of disparity)",
            "closed form (the conics of Paper I, re-derived)",
            Check::AtMost(1e-6),
            measured,
        )
        .samples(boundary_points.len())
        .with("grid", json!({"x_m": [-0.4, 0.4, 0.02], "z_m": [0.8, 3.8, 0.001]}))
        .control("the analytic conics of a pair whose baseline is 10 % longer (0.33 m)", control),
    );
    Ok(claims)
}

/// The sensor-centred coordinate of a pixel centre, `$(i - (N-1)/2)\,p$`: what a camera whose
/// sensor is shifted reports, measured on its own sensor.
fn sensor_coordinate(cam: &Intrinsics, col: u32) -> f64 {
    (f64::from(col) - (f64::from(cam.resolution().0) - 1.0) / 2.0) * cam.pixel_pitch()
}

fn shifted(ctx: &mut Context) -> Result<Vec<Claim>> {
    let (f, b, z0) = (8e-3, 0.1, 2.0);
    let cam = camera()?;
    let pair = StereoPair::sensor_shifted_at(cam, b, z0)?;
    let plain = StereoPair::parallel(cam, b)?;
    let h = pair.sensor_shift();
    let n = ctx.size(100_000, 10_000);
    let seed = ctx.seed_for("stereo.shifted");
    // Paper III's depth from the pixels of the shifted sensors: each camera reports its pixel
    // in its own sensor's coordinates, so the disparity d carries -2h, and Z = f b/(d + 2h).
    // It must equal the triangulation of the same pixels; the control uses h of the wrong sign.
    let (depth, control) = ctx.controlled(|broken| {
        let sign = if broken { -1.0 } else { 1.0 };
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let (mut w, mut used) = (0.0f64, 0usize);
        while used < n {
            let q = Point3::new(rng.random_range(-0.5..0.5), rng.random_range(-0.3..0.3), rng.random_range(0.3..6.0));
            let Some(px) = pair.quantise(&q)? else { continue };
            let Some(tri) = pair.triangulate(&pair.pixel_centres(&px))? else { continue };
            let d = sensor_coordinate(pair.left(), px.left.col) - sensor_coordinate(pair.right(), px.right.col);
            let z = f * b / (d + sign * 2.0 * h);
            w = worst(w, (z / tri.z - 1.0).abs());
            used += 1;
        }
        Ok(w)
    })?;
    let mut claims = vec![
        Claim::new(
            "stereo.shifted.depth_exact",
            "III",
            "sensor-shifted pair: Z = f b/(d + 2h), with d the disparity of the pixels as each shifted sensor reports them, equals the triangulated depth of those pixels (max relative difference)",
            "closed form",
            Check::AtMost(1e-12),
            depth,
        )
        .samples(n)
        .with("h_m", json!(h))
        .control("Z = f b/(d − 2h): the sensor shift of the wrong sign", control),
    ];
    // No rectification: corresponding points share a row, the rectifying rotation is the
    // identity, and the shift makes the disparity vanish at Z0 on the axis. The control reaches
    // zero disparity at Z0 by toeing the cameras in instead, which needs rectification.
    let toed_in = StereoPair::convergent_fixation(cam, b, z0)?;
    let ((rows, rect_angle, at_z0), (control, ..)) = ctx.controlled(|broken| {
        let model = if broken { &toed_in } else { &pair };
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let mut rows = 0.0f64;
        for _ in 0..n / 10 {
            let q = Point3::new(rng.random_range(-0.5..0.5), rng.random_range(-0.3..0.3), rng.random_range(0.3..6.0));
            let Some(s) = model.project(&q)? else { continue };
            rows = worst(rows, (s.left.v - s.right.v).abs() / cam.pixel_pitch());
        }
        let angle = model.rectify()?.rotation().angle();
        let axis = model
            .project(&Point3::new(0.0, 0.0, z0))?
            .ok_or_else(|| anyhow::anyhow!("the axis point lies in front"))?;
        let at_z0 = (axis.left.u - model.left().sensor_shift().x - (axis.right.u - model.right().sensor_shift().x))
            .abs()
            / cam.pixel_pitch();
        Ok((worst(worst(rows, angle), at_z0), angle, at_z0))
    })?;
    claims.push(
        Claim::new(
            "stereo.shifted.no_rectification",
            "III",
            "sensor-shifted pair: corresponding points share an image row and the rectifying rotation is the identity, while the sensors' disparity vanishes at Z0 (the largest of the row difference in px, the rotation angle in rad and the disparity at Z0 in px)",
            "thesis statement",
            Check::AtMost(1e-9),
            rows,
        )
        .with("rectifying_rotation_rad", json!(rect_angle))
        .with("sensor_disparity_at_z0_px", json!(at_z0))
        .control("zero disparity at Z0 by toeing the cameras in (a convergent pair fixating Z0) instead of shifting the sensors", control),
    );
    let depths = [0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0, 5.0, 6.0];
    let mut ratios = Vec::new();
    let mut closed_diff = 0.0f64;
    let w = cam.sensor_width();
    for z in depths {
        let (a, p) = (pair.common_fov_width(z)?, plain.common_fov_width(z)?);
        let closed = if z <= z0 { z * (w + 2.0 * h) / f - b } else { b + z * (w - 2.0 * h) / f };
        closed_diff = worst(closed_diff, (a - closed).abs());
        ratios.push(json!({"z_m": z, "sensor_shifted_m": a, "parallel_m": p, "ratio": a / p}));
    }
    // The control shifts the sensors outwards (h of the wrong sign).
    let outward = StereoPair::parallel_unequal(cam.with_sensor_shift(-h, 0.0)?, cam.with_sensor_shift(h, 0.0)?, b)?;
    let (min_below, control) = ctx.controlled(|broken| {
        let model = if broken { &outward } else { &pair };
        let mut least_ratio = f64::INFINITY;
        for &z in depths.iter().filter(|z| **z < 2.0 * z0) {
            least_ratio = least(least_ratio, model.common_fov_width(z)? / plain.common_fov_width(z)?);
        }
        Ok(least_ratio)
    })?;
    claims.push(
        Claim::new(
            "stereo.shifted.fov_wider",
            "III",
            "sensor-shifted pair: its common field of view is wider than the plain parallel pair's up to 2 Z0 (smallest width ratio below 2 Z0)",
            "thesis statement; closed-form widths",
            Check::AtLeast(1.0 + 1e-6),
            min_below,
        )
        .with("z0_m", json!(z0))
        .with("widths", json!(ratios))
        .with("closed_form_max_difference_m", json!(closed_diff))
        .with("area_ratio_to_2z0", json!(pair.common_fov_area(2.0 * z0)? / plain.common_fov_area(2.0 * z0)?))
        .control("the sensors shifted outwards (h of the wrong sign)", control),
    );
    Ok(claims)
}

/// `$\sigma_Z$` at `q` in the original and the rectified pixel grid, propagated independently
/// of the rectified pair: the rectified pixels' quantisation noise `$p_r^2/12$` is mapped back
/// to each original image through the inverse of the rectifying homography's Jacobian `$A$`
/// (central differences of [`stereo_geom::Rectification::rectify_image_point`]), then through
/// the original pair's triangulation Jacobian. With `homography = false` (the control) `$A$` is
/// taken as the identity: the resampling's local stretch is left out.
fn propagated_sigmas(
    pair: &StereoPair,
    rect: &stereo_geom::Rectification,
    q: &Point3<f64>,
    homography: bool,
) -> Result<Option<(f64, f64)>> {
    use imss_core::ImagePoint;
    use imss_core::nalgebra::{Matrix2, Matrix4};
    let (Some(j), Some(s)) = (pair.triangulation_jacobian(q)?, pair.project(q)?) else {
        return Ok(None);
    };
    let p = pair.left().pixel_pitch();
    let pr = rect.rectified_pair().left().pixel_pitch();
    let block = |left: bool, at: ImagePoint| -> Option<Matrix2<f64>> {
        if !homography {
            return Some(Matrix2::identity() * (pr * pr / 12.0));
        }
        let eps = 1e-7;
        let map = |du: f64, dv: f64| rect.rectify_image_point(left, ImagePoint::new(at.u + du, at.v + dv));
        let (xp, xm, yp, ym) = (map(eps, 0.0)?, map(-eps, 0.0)?, map(0.0, eps)?, map(0.0, -eps)?);
        let a = Matrix2::new(
            (xp.u - xm.u) / (2.0 * eps),
            (yp.u - ym.u) / (2.0 * eps),
            (xp.v - xm.v) / (2.0 * eps),
            (yp.v - ym.v) / (2.0 * eps),
        );
        let inv = a.try_inverse()?;
        Some(inv * inv.transpose() * (pr * pr / 12.0))
    };
    let (Some(bl), Some(br)) = (block(true, s.left), block(false, s.right)) else {
        return Ok(None);
    };
    let mut cov_r = Matrix4::zeros();
    cov_r.fixed_view_mut::<2, 2>(0, 0).copy_from(&bl);
    cov_r.fixed_view_mut::<2, 2>(2, 2).copy_from(&br);
    let cov_o = Matrix4::identity() * (p * p / 12.0);
    let sz = |c: &Matrix4<f64>| (j * c * j.transpose())[(2, 2)].sqrt();
    Ok(Some((sz(&cov_o), sz(&cov_r))))
}

fn rectification(ctx: &mut Context) -> Result<Claim> {
    // A strongly convergent pair (b = 0.4 m fixating 1.2 m, θ = 9.5°): rectification changes
    // σ_Z there by 2–5 %, which the Monte Carlo resolves.
    let pair = StereoPair::convergent_fixation(camera()?, 0.4, 1.2)?;
    let rect = pair.rectify()?;
    let rp = *rect.rectified_pair();
    let n = ctx.size(100_000, 20_000);
    let points = [(0.0, 0.0, 0.8), (0.0, 0.0, 1.0), (0.0, 0.0, 1.4), (0.12, 0.08, 1.0), (-0.15, 0.0, 1.2)];
    let mut rows = Vec::new();
    let mut mc = Vec::new();
    let mut used_total = 0usize;
    for (i, &(x0, y0, z0)) in points.iter().enumerate() {
        let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for(&format!("stereo.rect.{i}")));
        let centre = Point3::new(x0, y0, z0);
        let cmp = rect.depth_std_comparison(&centre)?.ok_or_else(|| anyhow::anyhow!("centre not in front"))?;
        // Monte Carlo in both grids; each error normalised by the independently propagated σ
        // at its point, so that the points' small spread in depth does not matter.
        let (mut se_o, mut se_r, mut used) = (0.0, 0.0, 0usize);
        let mut tries = 0usize;
        while used < n && tries < 20 * n {
            tries += 1;
            let q = centre
                + Vector3::new(
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                );
            let Some(px) = pair.quantise(&q)? else {
                continue;
            };
            let q_r = rect.to_rectified_frame(&q);
            let Some(px_r) = rp.quantise(&q_r)? else {
                continue;
            };
            let Some(est_o) = pair.triangulate(&pair.pixel_centres(&px))? else {
                continue;
            };
            let Some(est_r) = rp.triangulate(&rp.pixel_centres(&px_r))? else {
                continue;
            };
            let est_r = rect.from_rectified_frame(&est_r);
            let Some((s_o, _)) = propagated_sigmas(&pair, &rect, &q, true)? else {
                continue;
            };
            se_o += ((est_o.z - q.z) / s_o).powi(2);
            se_r += ((est_r.z - q.z) / s_o).powi(2);
            used += 1;
        }
        used_total += used;
        let (r_o, r_r) = ((se_o / used.max(1) as f64).sqrt(), (se_r / used.max(1) as f64).sqrt());
        let with = propagated_sigmas(&pair, &rect, &centre, true)?.context("centre in front")?;
        let without = propagated_sigmas(&pair, &rect, &centre, false)?.context("centre in front")?;
        mc.push((r_r / r_o, with.1 / with.0, without.1 / without.0));
        rows.push(json!({
            "point_m": [x0, y0, z0],
            "sigma_original_m": with.0,
            "sigma_rectified_m": with.1,
            "difference_percent": 100.0 * (with.1 / with.0 - 1.0),
            "monte_carlo_difference_percent": 100.0 * (r_r / r_o - 1.0),
            "crate_difference_percent": 100.0 * (cmp.rectified / cmp.original - 1.0),
            "samples": used,
        }));
    }
    // The measured difference (rectified σ / original σ, by Monte Carlo) against the
    // propagated prediction; the control leaves the homography's stretch out of it.
    let (measured, control) = ctx.controlled(|broken| {
        Ok(mc.iter().map(|&(m, with, without)| (m / if broken { without } else { with } - 1.0).abs()).fold(0.0, worst))
    })?;
    Ok(Claim::new(
        "stereo.rectification.depth_uncertainty",
        "XIV",
        "convergent pair: the difference in depth uncertainty between the original and the rectified pixel grid (σ_rect/σ_orig by Monte Carlo) matches its prediction by propagating the quantisation through the rectifying homography (worst relative error over five points)",
        "first-order propagation of p²/12 per image coordinate through the homography's Jacobian and the triangulation",
        Check::AtMost(0.02),
        measured,
    )
    .samples(used_total)
    .with("tolerance_reason", json!("about three standard errors of the quick run's Monte Carlo ratio (20 000 samples a point)"))
    .with("points", json!(rows))
    .with("samples_per_point", json!(n))
    .with("rectified_sensor_px", json!(rp.left().resolution()))
    .control("the prediction without the homography (the rectified pixels' noise taken as the original images')", control))
}

fn consistency(ctx: &mut Context) -> Result<Vec<Claim>> {
    let cam = camera()?;
    let right = Intrinsics::new(12e-3, 6e-6, 640, 480)?;
    let build = |b: f64| -> Result<[StereoPair; 4]> {
        Ok([
            StereoPair::parallel(cam, b)?,
            StereoPair::parallel_unequal(cam, right, b)?,
            StereoPair::sensor_shifted_at(cam, b, 2.0)?,
            StereoPair::convergent_fixation(cam, 3.0 * b, 2.0)?,
        ])
    };
    let pairs = build(0.1)?;
    // The control's estimators assume a baseline 1 % longer than the rig has.
    let off = build(0.101)?;
    let trials = ctx.size(20_000, 2_000);
    let seed = ctx.seed_for("stereo.consistency");
    let ((worst_tri, worst_interval, n), (control_tri, control_interval, _)) = ctx.controlled(|broken| {
        let models = if broken { &off } else { &pairs };
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let (mut worst_tri, mut worst_interval, mut n) = (0.0f64, 0.0f64, 0usize);
        for _ in 0..trials {
            let q = Point3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.1..0.1), rng.random_range(0.8..5.0));
            for (pair, model) in pairs.iter().zip(models) {
                let Some(s) = pair.project(&q)? else { continue };
                for est in [model.triangulate(&s)?, model.triangulate_linear(&s)?, model.triangulate_midpoint(&s)?]
                    .into_iter()
                    .flatten()
                {
                    worst_tri = worst(worst_tri, (est - q).norm() / q.z);
                }
                if let (Some(a), Some(b)) = (model.depth_interval(&q)?, pair.depth_interval_numeric(&q)?) {
                    worst_interval = worst(worst_interval, (a.length / b.length - 1.0).abs());
                }
                n += 1;
            }
        }
        Ok((worst_tri, worst_interval, n))
    })?;
    Ok(vec![
        Claim::new(
            "stereo.triangulation.round_trip",
            "closed form",
            "closed-form, linear (DLT) and midpoint triangulation all invert projection (max error / depth)",
            "exact inverse",
            Check::AtMost(1e-9),
            worst_tri,
        )
        .samples(n)
        .control("triangulated by pairs whose baseline is 1 % longer than the projecting rig's", control_tri),
        Claim::new(
            "stereo.uncertainty.closed_vs_bisection",
            "I",
            "the depth interval between neighbouring iso-disparity surfaces from the closed-form surfaces equals the bisection on the disparity",
            "independent numerical method",
            Check::AtMost(1e-8),
            worst_interval,
        )
        .samples(n)
        .control("the closed-form interval of pairs whose baseline is 1 % longer", control_interval),
    ])
}

// ---------------------------------------------------------------------------------------------
// Plots.

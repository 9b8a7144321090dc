//! Claims `stereo.*`: Paper I's iso-disparity geometry, Paper III's sensor-shifted pair and
//! Paper XIV's rectification effect, against closed forms and Monte Carlo.

use anyhow::Result;
use imss_core::Intrinsics;
use imss_core::nalgebra::{Point3, Vector3};
use plotters::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::json;
use stereo_geom::{Axis, IsoDisparitySurface, MapQuantity, StereoPair};

use super::{Check, Claim, Context};
use crate::plot::{colour_bar, err, palette, ramp};

/// The reference camera of the methods notes: f = 8 mm, 6 µm pixels, VGA.
fn camera() -> Result<Intrinsics> {
    Ok(Intrinsics::new(8e-3, 6e-6, 640, 480)?)
}

/// A random point seen by a parallel pair near depth `z0`: depth uniform over a window of at
/// least two plane spacings (so the disparity phases mix), lateral position inside the overlap.
pub(super) fn sample_near_depth(pair: &StereoPair, z0: f64, rng: &mut StdRng) -> Result<Point3<f64>> {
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
    claims.push(unequal()?);
    claims.extend(convergent()?);
    claims.extend(shifted(ctx)?);
    claims.push(rectification(ctx)?);
    claims.extend(consistency(ctx)?);
    plot_iso_disparity(ctx)?;
    plot_floor_uncertainty(ctx)?;
    plot_common_fov(ctx)?;
    Ok(claims)
}

/// The largest distance of a pixel-boundary intersection from the analytic quantised
/// iso-disparity surface of its index difference, relative to its depth; and how many were
/// checked.
fn boundary_residual(pair: &StereoPair, z_max: f64) -> Result<(f64, usize)> {
    let n = i64::from(pair.left().resolution().0);
    let (mut worst, mut count) = (0.0f64, 0usize);
    for m_l in (0..=n).step_by(8) {
        for m_r in (0..=n).step_by(5) {
            let Some(p) = pair.boundary_intersection(m_l, m_r) else {
                continue;
            };
            if p.z > z_max {
                continue;
            }
            let Ok(surface) = pair.iso_disparity(m_l - m_r) else {
                continue;
            };
            worst = worst.max(surface.distance(&p) / p.z);
            count += 1;
        }
    }
    Ok((worst, count))
}

fn parallel(ctx: &mut Context) -> Result<Vec<Claim>> {
    let pair = StereoPair::parallel(camera()?, 0.1)?;
    let (f, b, p) = (8e-3, 0.1, 6e-6);
    let mut claims = Vec::new();

    let (worst, count) = boundary_residual(&pair, 20.0)?;
    claims.push(
        Claim::new(
            "stereo.parallel.planes",
            "I",
            "parallel pair: the quantised iso-disparity surfaces (through pixel-boundary intersections) are the planes Z_k = f b/(k p)",
            "closed form",
            Check::AtMost(1e-12),
            worst,
        )
        .with("intersections_checked", json!(count))
        .with("measure", json!("max distance / depth")),
    );

    let mut worst = 0.0f64;
    for k in 1..=500i64 {
        let z = |k: i64| -> Result<f64> {
            Ok(match pair.iso_disparity(k)? {
                IsoDisparitySurface::Plane { normal, offset } => offset / normal[2],
                IsoDisparitySurface::Cylinder(_) => f64::NAN,
            })
        };
        let spacing = z(k)? - z(k + 1)?;
        let closed = f * b / (p * (k * (k + 1)) as f64);
        worst = worst.max((spacing / closed - 1.0).abs());
    }
    claims.push(Claim::new(
        "stereo.parallel.spacing",
        "I",
        "parallel pair: the spacing Z_k - Z_{k+1} equals f b/(p k (k+1)), k = 1..500",
        "closed form",
        Check::AtMost(1e-12),
        worst,
    ));

    let n = ctx.size(200_000, 20_000);
    for z0 in [1.0f64, 2.0, 3.0, 4.0, 5.0] {
        let mut rng = StdRng::seed_from_u64(ctx.seed_for(&format!("stereo.rms.{z0}")));
        let sigma = z0 * z0 * p / (f * b * 6f64.sqrt());
        // A depth window over several plane spacings mixes the disparity phases; errors are
        // normalised to z0 by (z0/Z)², the first-order growth of σ_Z.
        let (mut se, mut max, mut used) = (0.0, 0.0f64, 0usize);
        while used < n {
            let q = sample_near_depth(&pair, z0, &mut rng)?;
            let z = q.z;
            let Some(px) = pair.quantise(&q)? else {
                continue;
            };
            let Some(est) = pair.triangulate(&pair.pixel_centres(&px))? else {
                continue;
            };
            let e = (est.z - z) * (z0 / z).powi(2);
            se += e * e;
            max = max.max(e.abs());
            used += 1;
        }
        let rms = (se / n as f64).sqrt();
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
            .with("samples", json!(n))
            .with("max_error_m", json!(max))
            .with("plane_spacing_m", json!(p * z0 * z0 / (f * b)))
            .with("camera", json!({"f_m": f, "pixel_m": p, "baseline_m": b})),
        );
    }
    Ok(claims)
}

fn unequal() -> Result<Claim> {
    let right = Intrinsics::new(12e-3, 6e-6, 640, 480)?;
    let pair = StereoPair::parallel_unequal(camera()?, right, 0.1)?;
    let (fl, fr, b) = (8e-3, 12e-3, 0.1);
    let x_line = -b * (fl + fr) / (2.0 * (fl - fr));
    let mut worst = 0.0f64;
    let ks: Vec<i64> = (-200..=600).step_by(3).collect();
    for &k in &ks {
        let s = pair.iso_disparity(k)?;
        for y in [-2.0, 0.0, 1.0, 3.0] {
            worst = worst.max(s.distance(&Point3::new(x_line, y, 0.0)));
        }
    }
    let (boundary, count) = boundary_residual(&pair, 20.0)?;
    Ok(Claim::new(
        "stereo.unequal.common_line",
        "I",
        "f_l ≠ f_r: every iso-disparity plane contains the line Z = 0, X = -b (f_l+f_r)/(2 (f_l-f_r))",
        "closed form",
        Check::AtMost(1e-12),
        worst,
    )
    .with("planes_checked", json!(ks.len()))
    .with("common_line_x_m", json!(x_line))
    .with("boundary_intersections_max_rel_distance", json!(boundary))
    .with("boundary_intersections_checked", json!(count))
    .with("focal_lengths_m", json!([fl, fr])))
}

fn convergent() -> Result<Vec<Claim>> {
    let (b, z0) = (0.3, 2.0);
    let pair = StereoPair::convergent_fixation(camera()?, b, z0)?;
    let mut claims = Vec::new();

    let IsoDisparitySurface::Cylinder(c0) = pair.iso_disparity(0)? else {
        anyhow::bail!("a convergent pair's surfaces are cylinders")
    };
    let e0 = c0.ellipse().ok_or_else(|| anyhow::anyhow!("the zero-disparity conic is not an ellipse"))?;
    let through = [(-b / 2.0, 0.0), (b / 2.0, 0.0), (0.0, z0)].map(|(x, z)| c0.distance(x, z));
    let worst = through.iter().copied().fold(0.0, f64::max).max((e0.semi_axis_1 - e0.semi_axis_2).abs());
    claims.push(
        Claim::new(
            "stereo.convergent.vieth_mueller",
            "I",
            "convergent pair: the zero-disparity curve is the circle through both lens centres and the fixation point",
            "thesis statement; closed form centre (b/2) cot 2θ, radius b/(2 sin 2θ)",
            Check::AtMost(1e-12),
            worst,
        )
        .with("centre_z_m", json!(e0.centre[1]))
        .with("radius_m", json!(e0.semi_axis_1))
        .with("distances_m", json!(through)),
    );

    let (mut not_ellipse, mut worst, mut checked) = (0usize, 0.0f64, 0usize);
    for k in (-120..=120i64).filter(|k| *k != 0) {
        let IsoDisparitySurface::Cylinder(c) = pair.iso_disparity(k)? else {
            continue;
        };
        checked += 1;
        if c.ellipse().is_none() {
            not_ellipse += 1;
        }
        worst = worst.max(c.distance(-b / 2.0, 0.0)).max(c.distance(b / 2.0, 0.0));
    }
    let (boundary, count) = boundary_residual(&pair, 20.0)?;
    claims.push(
        Claim::new(
            "stereo.convergent.ellipses",
            "I",
            "convergent pair: the k ≠ 0 iso-disparity curves are ellipses through both lens centres",
            "thesis statement",
            Check::AtMost(1e-12),
            worst + not_ellipse as f64,
        )
        .with("curves_checked", json!(checked))
        .with("not_ellipses", json!(not_ellipse))
        .with("boundary_intersections_max_rel_distance", json!(boundary))
        .with("boundary_intersections_checked", json!(count)),
    );

    // Rasterise i_l - i_r on a grid; locate every label change by bisection and check that it
    // lies between the analytic curves of levels k and k + 1.
    let label = |x: f64, z: f64| pair.disparity_label(&Point3::new(x, 0.0, z));
    let (mut crossings, mut bracketed) = (0usize, 0usize);
    let mut worst_gap = 0.0f64;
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
            let Some(level) = pair.disparity_level(&Point3::new(x, 0.0, 0.5 * (lo + hi)))? else {
                continue;
            };
            let k = la.min(l_hi) as f64;
            crossings += 1;
            if level > k - 1e-6 && level < k + 1.0 + 1e-6 {
                bracketed += 1;
            }
            worst_gap = worst_gap.max((k - level).max(level - k - 1.0));
        }
    }
    claims.push(
        Claim::new(
            "stereo.convergent.raster",
            "I",
            "convergent pair: every boundary of the rasterised disparity labels i_l - i_r lies between the analytic ellipses of its two labels",
            "closed form (the conics of Paper I, re-derived)",
            Check::AtLeast(1.0),
            if crossings == 0 { 0.0 } else { bracketed as f64 / crossings as f64 },
        )
        .with("crossings", json!(crossings))
        .with("worst_excursion_levels", json!(worst_gap))
        .with("grid", json!({"x_m": [-0.4, 0.4, 0.02], "z_m": [0.8, 3.8, 0.001]})),
    );
    Ok(claims)
}

fn shifted(ctx: &mut Context) -> Result<Vec<Claim>> {
    let (f, b, z0) = (8e-3, 0.1, 2.0);
    let cam = camera()?;
    let pair = StereoPair::sensor_shifted_at(cam, b, z0)?;
    let plain = StereoPair::parallel(cam, b)?;
    let h = pair.sensor_shift();
    let mut rng = StdRng::seed_from_u64(ctx.seed_for("stereo.shifted"));
    let (mut worst_z, mut worst_rows, mut n) = (0.0f64, 0.0f64, 0usize);
    while n < ctx.size(100_000, 10_000) {
        let q = Point3::new(rng.random_range(-0.5..0.5), rng.random_range(-0.3..0.3), rng.random_range(0.3..6.0));
        let Some(s) = pair.project(&q)? else { continue };
        let d_sensor = (s.left.u - h) - (s.right.u + h);
        worst_z = worst_z.max((f * b / (d_sensor + 2.0 * h) / q.z - 1.0).abs());
        worst_rows = worst_rows.max((s.left.v - s.right.v).abs() / cam.pixel_pitch());
        n += 1;
    }
    let mut claims = vec![
        Claim::new(
            "stereo.shifted.depth_exact",
            "III",
            "sensor-shifted pair: Z = f b/(d + 2h) is exact on noise-free data",
            "closed form",
            Check::AtMost(1e-12),
            worst_z,
        )
        .with("points", json!(n))
        .with("h_m", json!(h)),
    ];
    let rect_angle = pair.rectify()?.rotation().angle();
    claims.push(
        Claim::new(
            "stereo.shifted.no_rectification",
            "III",
            "sensor-shifted pair: corresponding points share an image row, so no rectification is needed",
            "thesis statement",
            Check::AtMost(1e-9),
            worst_rows.max(rect_angle),
        )
        .with("max_row_difference_px", json!(worst_rows))
        .with("rectifying_rotation_rad", json!(rect_angle)),
    );
    let depths = [0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0, 5.0, 6.0];
    let mut ratios = Vec::new();
    let mut closed_diff = 0.0f64;
    let w = cam.sensor_width();
    for z in depths {
        let (a, p) = (pair.common_fov_width(z)?, plain.common_fov_width(z)?);
        let closed = if z <= z0 { z * (w + 2.0 * h) / f - b } else { b + z * (w - 2.0 * h) / f };
        closed_diff = closed_diff.max((a - closed).abs());
        ratios.push(json!({"z_m": z, "sensor_shifted_m": a, "parallel_m": p, "ratio": a / p}));
    }
    let min_below = depths
        .iter()
        .filter(|z| **z < 2.0 * z0)
        .map(|&z| Ok(pair.common_fov_width(z)? / plain.common_fov_width(z)?))
        .collect::<Result<Vec<f64>>>()?
        .into_iter()
        .fold(f64::INFINITY, f64::min);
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
        .with("area_ratio_to_2z0", json!(pair.common_fov_area(2.0 * z0)? / plain.common_fov_area(2.0 * z0)?)),
    );
    Ok(claims)
}

fn rectification(ctx: &mut Context) -> Result<Claim> {
    let pair = StereoPair::convergent_fixation(camera()?, 0.3, 2.0)?;
    let rect = pair.rectify()?;
    let rp = *rect.rectified_pair();
    let n = ctx.size(40_000, 5_000);
    let mut rows = Vec::new();
    let mut worst = 0.0f64;
    for (i, &(x0, y0, z0)) in
        [(0.0, 0.0, 1.5), (0.0, 0.0, 2.0), (0.0, 0.0, 3.0), (0.3, 0.2, 2.0), (-0.4, 0.0, 2.5)].iter().enumerate()
    {
        let mut rng = StdRng::seed_from_u64(ctx.seed_for(&format!("stereo.rect.{i}")));
        let centre = Point3::new(x0, y0, z0);
        let cmp = rect.depth_std_comparison(&centre)?.ok_or_else(|| anyhow::anyhow!("centre not in front"))?;
        let (mut se_o, mut se_r, mut used) = (0.0, 0.0, 0usize);
        while used < n {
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
            let Some(c) = rect.depth_std_comparison(&q)? else {
                continue;
            };
            se_o += ((est_o.z - q.z) / c.original).powi(2);
            se_r += ((est_r.z - q.z) / c.rectified).powi(2);
            used += 1;
        }
        let (r_o, r_r) = ((se_o / n as f64).sqrt(), (se_r / n as f64).sqrt());
        worst = worst.max((r_o - 1.0).abs()).max((r_r - 1.0).abs());
        rows.push(json!({
            "point_m": [x0, y0, z0],
            "sigma_original_m": cmp.original,
            "sigma_rectified_m": cmp.rectified,
            "difference_percent": 100.0 * (cmp.rectified / cmp.original - 1.0),
            "mc_rms_over_sigma_original": r_o,
            "mc_rms_over_sigma_rectified": r_r,
        }));
    }
    Ok(Claim::new(
        "stereo.rectification.depth_uncertainty",
        "XIV",
        "convergent pair: depth uncertainty in the original versus the rectified pixel grid, side by side; each grid's Monte Carlo RMS matches its predicted σ_Z (worst |RMS/σ - 1|)",
        "first-order propagation of p²/12 per image coordinate",
        Check::AtMost(0.05),
        worst,
    )
    .with("points", json!(rows))
    .with("samples_per_point", json!(n))
    .with("rectified_sensor_px", json!(rp.left().resolution())))
}

fn consistency(ctx: &mut Context) -> Result<Vec<Claim>> {
    let cam = camera()?;
    let pairs = [
        StereoPair::parallel(cam, 0.1)?,
        StereoPair::parallel_unequal(cam, Intrinsics::new(12e-3, 6e-6, 640, 480)?, 0.1)?,
        StereoPair::sensor_shifted_at(cam, 0.1, 2.0)?,
        StereoPair::convergent_fixation(cam, 0.3, 2.0)?,
    ];
    let mut rng = StdRng::seed_from_u64(ctx.seed_for("stereo.consistency"));
    let (mut worst_tri, mut worst_interval, mut n) = (0.0f64, 0.0f64, 0usize);
    for _ in 0..ctx.size(20_000, 2_000) {
        let q = Point3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.1..0.1), rng.random_range(0.8..5.0));
        for pair in &pairs {
            let Some(s) = pair.project(&q)? else { continue };
            for est in [pair.triangulate(&s)?, pair.triangulate_linear(&s)?, pair.triangulate_midpoint(&s)?]
                .into_iter()
                .flatten()
            {
                worst_tri = worst_tri.max((est - q).norm() / q.z);
            }
            if let (Some(a), Some(b)) = (pair.depth_interval(&q)?, pair.depth_interval_numeric(&q)?) {
                worst_interval = worst_interval.max((a.length / b.length - 1.0).abs());
            }
            n += 1;
        }
    }
    Ok(vec![
        Claim::new(
            "stereo.triangulation.round_trip",
            "closed form",
            "closed-form, linear (DLT) and midpoint triangulation all invert projection (max error / depth)",
            "exact inverse",
            Check::AtMost(1e-9),
            worst_tri,
        )
        .with("projections", json!(n)),
        Claim::new(
            "stereo.uncertainty.closed_vs_bisection",
            "I",
            "the depth interval between neighbouring iso-disparity surfaces from the closed-form surfaces equals the bisection on the disparity",
            "independent numerical method",
            Check::AtMost(1e-8),
            worst_interval,
        ),
    ])
}

// ---------------------------------------------------------------------------------------------
// Plots.

fn plot_iso_disparity(ctx: &mut Context) -> Result<()> {
    // Coarse pixels (64 × 60 µm, same sensor) so that individual surfaces can be seen.
    let coarse = Intrinsics::new(8e-3, 60e-6, 64, 48)?;
    let configs: [(&str, &str, StereoPair); 4] = [
        ("parallel", "parallel, f_l = f_r", StereoPair::parallel(coarse, 0.1)?),
        (
            "unequal",
            "parallel, f_l = 8 mm, f_r = 12 mm",
            StereoPair::parallel_unequal(coarse, Intrinsics::new(12e-3, 60e-6, 64, 48)?, 0.1)?,
        ),
        ("convergent", "convergent, fixation 2 m, b = 0.3 m", StereoPair::convergent_fixation(coarse, 0.3, 2.0)?),
        ("shifted", "sensor-shifted, Z0 = 2 m", StereoPair::sensor_shifted_at(coarse, 0.1, 2.0)?),
    ];
    for (name, title, pair) in configs {
        let path = ctx.plot_path(&format!("stereo-iso-{name}.svg"));
        let root = SVGBackend::new(&path, (720, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Quantised iso-disparity surfaces: {title} (64 px of 60 µm)"), ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-1.2..1.2, 0.0..4.0)
            .map_err(err)?;
        chart.configure_mesh().x_desc("X (m)").y_desc("Z (m)").draw().map_err(err)?;
        let fov = pair.common_fov_polygon(4.0)?;
        chart
            .draw_series(std::iter::once(Polygon::new(
                fov.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                RGBColor(200, 220, 240).mix(0.5),
            )))
            .map_err(err)?;
        let inside = |x: f64, z: f64| pair.quantise(&Point3::new(x, 0.0, z)).ok().flatten().is_some();
        for k in -200..=200i64 {
            let Ok(surface) = pair.iso_disparity(k) else {
                continue;
            };
            let pts = surface.trace(-1.2, 1.2, 400);
            // Draw the visible runs only.
            let mut run: Vec<(f64, f64)> = Vec::new();
            let colour = if k == 0 { RED } else { BLUE };
            for p in pts.iter().chain(pts.first().filter(|_| matches!(surface, IsoDisparitySurface::Cylinder(_)))) {
                if inside(p[0], p[1]) && p[1] <= 4.0 {
                    run.push((p[0], p[1]));
                } else if !run.is_empty() {
                    chart
                        .draw_series(LineSeries::new(std::mem::take(&mut run), colour.stroke_width(1)))
                        .map_err(err)?;
                }
            }
            if !run.is_empty() {
                chart.draw_series(LineSeries::new(run, colour.stroke_width(1))).map_err(err)?;
            }
        }
        let centres = [pair.left_centre(), pair.right_centre()];
        chart.draw_series(centres.iter().map(|c| Circle::new((c.x, c.z), 4, BLACK.filled()))).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(())
}

fn plot_floor_uncertainty(ctx: &mut Context) -> Result<()> {
    // A pair at the middle of one wall of a 5 × 5 m room, looking across it horizontally.
    let cam = Intrinsics::new(3.6e-3, 6e-6, 640, 480)?;
    let pair = StereoPair::parallel(cam, 0.2)?;
    let step = if ctx.quick { 0.1 } else { 0.05 };
    let n = (5.0 / step) as usize;
    let map = pair.uncertainty_map(
        Axis::new("x", -2.5 + step / 2.0, 2.5 - step / 2.0, n)?,
        Axis::at("y", 0.0)?,
        Axis::new("z", step / 2.0, 5.0 - step / 2.0, n)?,
        MapQuantity::DepthStd,
    )?;
    let hi = map.values.iter().flatten().copied().fold(0.0, f64::max) * 1000.0;
    let path = ctx.plot_path("stereo-uncertainty-floor.svg");
    let root = SVGBackend::new(&path, (760, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(640);
    let mut chart = ChartBuilder::on(&left)
        .caption("σ_Z over the floor of a 5 × 5 m room (f 3.6 mm, 6 µm, b 0.2 m, pair at (2.5, 0))", ("sans-serif", 14))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..5.0, 0.0..5.0)
        .map_err(err)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m), away from the wall").draw().map_err(err)?;
    let mut cells = Vec::new();
    for iz in 0..n {
        for ix in 0..n {
            let (x, y) = (map.x.value(ix) + 2.5, map.z.value(iz));
            let colour = match map.get(ix, 0, iz) {
                Some(v) => ramp(v * 1000.0 / hi),
                None => RGBColor(225, 225, 225),
            };
            cells.push(Rectangle::new(
                [(x - step / 2.0, y - step / 2.0), (x + step / 2.0, y + step / 2.0)],
                colour.filled(),
            ));
        }
    }
    chart.draw_series(cells).map_err(err)?;
    chart.draw_series([(2.4, 0.0), (2.6, 0.0)].map(|p| Circle::new(p, 4, BLACK.filled()))).map_err(err)?;
    colour_bar(&right, 0.0, hi, "σ_Z (mm)")?;
    root.present().map_err(err)?;
    Ok(())
}

fn plot_common_fov(ctx: &mut Context) -> Result<()> {
    let cam = camera()?;
    let pairs = [
        ("parallel", StereoPair::parallel(cam, 0.1)?),
        ("sensor-shifted, Z0 = 2 m", StereoPair::sensor_shifted_at(cam, 0.1, 2.0)?),
        ("convergent, fixation 2 m", StereoPair::convergent_fixation(cam, 0.1, 2.0)?),
    ];
    let path = ctx.plot_path("stereo-common-fov.svg");
    let root = SVGBackend::new(&path, (1100, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (a, b) = root.split_horizontally(550);
    let mut chart = ChartBuilder::on(&a)
        .caption("Common field of view in the optical-axis plane (f 8 mm, 640 × 6 µm, b 0.1 m)", ("sans-serif", 13))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-1.5..1.5, 0.0..5.0)
        .map_err(err)?;
    chart.configure_mesh().x_desc("X (m)").y_desc("Z (m)").draw().map_err(err)?;
    for (i, (name, pair)) in pairs.iter().enumerate() {
        let poly: Vec<(f64, f64)> = pair.common_fov_polygon(5.0)?.iter().map(|p| (p[0], p[1])).collect();
        let c = palette(i);
        let mut closed = poly.clone();
        closed.extend(poly.first().copied());
        chart
            .draw_series(std::iter::once(PathElement::new(closed, c.stroke_width(2))))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).draw().map_err(err)?;
    let mut chart = ChartBuilder::on(&b)
        .caption("Common width against depth", ("sans-serif", 13))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..5.0, 0.0..2.5)
        .map_err(err)?;
    chart.configure_mesh().x_desc("Z (m)").y_desc("width (m)").draw().map_err(err)?;
    for (i, (name, pair)) in pairs.iter().enumerate() {
        let pts = (1..=250).map(|j| {
            let z = 0.02 * j as f64;
            (z, pair.common_fov_width(z).unwrap_or(0.0))
        });
        let c = palette(i);
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

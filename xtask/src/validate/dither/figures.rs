//! The figures of the `dither.*` claims: plots written beside the report, computed from the
//! claims' own measurements (nothing here decides a claim).

use anyhow::Result;
use dither_depth::{Marker, SensorNoise, render};
use imss_cli::plot::{colour_bar, err, palette, ramp};
use imss_core::ImagePoint;
use imss_core::nalgebra::Point3;
use plotters::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use stereo_geom::StereoPair;

use super::{Context, Curve};

pub(super) fn plot_errors(ctx: &mut Context, curves: &(Curve, Curve), hist: &(Vec<f64>, Vec<f64>)) -> Result<()> {
    let path = ctx.plot_path("dither-error-vs-depth.svg");
    let root = SVGBackend::new(&path, (1100, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (a, b) = root.split_horizontally(550);
    let hi = curves.0.iter().map(|p| p.1).fold(0.0, f64::max) * 1.1;
    let mut chart = ChartBuilder::on(&a)
        .caption("RMS depth quantisation error (f 8 mm, 6 µm, b 0.1 m)", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.8..5.2, 0.0..hi)
        .map_err(err)?;
    chart.configure_mesh().x_desc("Z (m)").y_desc("RMS error (mm)").draw().map_err(err)?;
    for (i, (name, pts)) in [("one image pair", &curves.0), ("four dithered pairs", &curves.1)].into_iter().enumerate()
    {
        let c = palette(i);
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    // Histograms at 2 m.
    let bins = 60;
    let lim = 0.035;
    let count = |v: &[f64]| {
        let mut h = vec![0usize; bins];
        for e in v {
            let k = ((e + lim) / (2.0 * lim) * bins as f64).floor();
            if (0.0..bins as f64).contains(&k) {
                h[k as usize] += 1;
            }
        }
        h
    };
    let (hp, hd) = (count(&hist.0), count(&hist.1));
    let top = hp.iter().chain(&hd).copied().max().unwrap_or(1) as f64 / hist.0.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&b)
        .caption("Depth error distribution at 2 m", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(-1e3 * lim..1e3 * lim, 0.0..top * 1.1)
        .map_err(err)?;
    chart.configure_mesh().x_desc("error (mm)").y_desc("share").draw().map_err(err)?;
    for (i, (name, h)) in [("one image pair", hp), ("four dithered pairs", hd)].into_iter().enumerate() {
        let c = palette(i);
        let n = hist.0.len().max(1) as f64;
        let pts: Vec<(f64, f64)> = h
            .iter()
            .enumerate()
            .map(|(k, &v)| (1e3 * (-lim + (k as f64 + 0.5) * 2.0 * lim / bins as f64), v as f64 / n))
            .collect();
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

pub(super) fn plot_frames(ctx: &mut Context, pair: &StereoPair) -> Result<()> {
    // A crop around one marker at sensor shifts 0 and ½ pixel.
    let path = ctx.plot_path("dither-frames.svg");
    let root = SVGBackend::new(&path, (900, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (a, rest) = root.split_horizontally(400);
    let (b, bar) = rest.split_horizontally(400);
    let m = [Marker { position: Point3::new(0.0123, 0.0071, 2.0), radius: 0.6e-3, flux: 20_000.0 }];
    let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for("dither.frames"));
    let cam = pair.left();
    let mut crops = Vec::new();
    for shift in [0.0, 0.5] {
        let shifted = cam.with_sensor_shift(cam.sensor_shift().x + shift * cam.pixel_pitch(), cam.sensor_shift().y)?;
        let img = render(&shifted, &pair.rig_to_left().retag(), &m, &SensorNoise::typical(), &mut rng)?;
        let pc = pair.rig_to_left().transform(&m[0].position);
        let f = cam.focal_length();
        let c = shifted.to_pixel(ImagePoint::new(f * pc.x / pc.z, f * pc.y / pc.z));
        crops.push((shift, img, c.col.round() as i64, c.row.round() as i64));
    }
    let hi = crops
        .iter()
        .flat_map(|(_, img, ci, cj)| {
            (-3..=3).flat_map(move |dj| (-3..=3).map(move |di| img.at((ci + di) as usize, (cj + dj) as usize)))
        })
        .fold(1.0, f64::max);
    for (area, (shift, img, ci, cj)) in [&a, &b].into_iter().zip(&crops) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("left frame, sensor shift {shift} px"), ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(-3.5..3.5, -3.5..3.5)
            .map_err(err)?;
        chart.configure_mesh().disable_mesh().x_desc("column − c").y_desc("row − c").draw().map_err(err)?;
        chart
            .draw_series((-3..=3).flat_map(|dj| (-3..=3).map(move |di| (di, dj))).map(|(di, dj)| {
                let v = img.at((ci + di) as usize, (cj + dj) as usize);
                Rectangle::new(
                    [(di as f64 - 0.5, dj as f64 - 0.5), (di as f64 + 0.5, dj as f64 + 0.5)],
                    ramp(v / hi).filled(),
                )
            }))
            .map_err(err)?;
    }
    colour_bar(&bar, 0.0, hi, "e⁻")?;
    root.present().map_err(err)?;
    Ok(())
}

//! The figures of the `stereo.*` claims: plots written beside the report, computed from the
//! claims' own measurements (nothing here decides a claim).

use anyhow::Result;
use imss_cli::plot::{colour_bar, err, palette, ramp};
use imss_core::Intrinsics;
use imss_core::nalgebra::Point3;
use plotters::prelude::*;
use stereo_geom::{Axis, IsoDisparitySurface, MapQuantity, StereoPair};

use super::{Context, camera};

pub(super) fn plot_iso_disparity(ctx: &mut Context) -> Result<()> {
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

pub(super) fn plot_floor_uncertainty(ctx: &mut Context) -> Result<()> {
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

pub(super) fn plot_common_fov(ctx: &mut Context) -> Result<()> {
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

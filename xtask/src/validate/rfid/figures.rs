//! The figures of the `rfid.*` claims: plots written beside the report, computed from the
//! claims' own measurements (nothing here decides a claim).

use anyhow::Result;
use gmphd::TrackPoint;
use imss_cli::plot::{colour_bar, err, palette, ramp};
use imss_core::nalgebra::{Point3, Vector2};
use plotters::prelude::*;
use rfid_lm::{Layout, crlb_rmse};

use super::{Context, ROOM, TAG_HEIGHT, layouts};

pub(super) fn plot_crlb(ctx: &mut Context) -> Result<()> {
    for (name, layout) in layouts()? {
        let step = 0.1;
        let cells: Vec<(f64, f64, f64)> = (0..60)
            .flat_map(|i| (0..50).map(move |j| (step * (i as f64 + 0.5), step * (j as f64 + 0.5))))
            .filter_map(|(x, y)| crlb_rmse::<2>(&layout, &Point3::new(x, y, TAG_HEIGHT)).map(|v| (x, y, v)))
            .collect();
        let hi = cells.iter().map(|c| c.2).fold(0.0, f64::max);
        let lo = cells.iter().map(|c| c.2).fold(hi, f64::min);
        let caption = format!("√CRLB (m) of a tag at 1 m, {name} readers (σ 2 dB, n 2.2)");
        plot_room_map(
            ctx,
            &format!("rfid-crlb-{name}-readers.svg"),
            &caption,
            &layout,
            &cells,
            step,
            (lo, hi),
            "√CRLB (m)",
        )?;
    }
    Ok(())
}

pub(super) fn plot_efficiency(ctx: &mut Context, name: &str, layout: &Layout, cells: &[(f64, f64, f64)]) -> Result<()> {
    let hi = cells.iter().map(|c| c.2).fold(1.0, f64::max);
    let lo = cells.iter().map(|c| c.2).fold(hi, f64::min).min(1.0);
    let caption = format!("Solver efficiency RMSE / √CRLB over the room, {name} readers");
    plot_room_map(
        ctx,
        &format!("rfid-efficiency-{name}-readers.svg"),
        &caption,
        layout,
        cells,
        0.5,
        (lo, hi),
        "RMSE / √CRLB",
    )
}

/// A heat map of `(x, y, value)` cells of side `step` over the room floor, with the readers and a
/// colour bar over `range`.
#[allow(clippy::too_many_arguments)]
pub(super) fn plot_room_map(
    ctx: &mut Context,
    file: &str,
    caption: &str,
    layout: &Layout,
    cells: &[(f64, f64, f64)],
    step: f64,
    (lo, hi): (f64, f64),
    label: &str,
) -> Result<()> {
    let path = ctx.plot_path(file);
    let root = SVGBackend::new(&path, (700, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(590);
    let mut chart = ChartBuilder::on(&left)
        .caption(caption, ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..ROOM.0, 0.0..ROOM.1)
        .map_err(err)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(err)?;
    let h = step / 2.0;
    chart
        .draw_series(cells.iter().map(|&(x, y, v)| {
            Rectangle::new([(x - h, y - h), (x + h, y + h)], ramp((v - lo) / (hi - lo).max(1e-12)).filled())
        }))
        .map_err(err)?;
    draw_readers(&mut chart, layout)?;
    colour_bar(&right, lo, hi, label)?;
    root.present().map_err(err)?;
    Ok(())
}

pub(super) type RoomChart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

pub(super) fn draw_readers(chart: &mut RoomChart<'_, '_>, layout: &Layout) -> Result<()> {
    chart
        .draw_series(
            layout.readers().iter().map(|r| TriangleMarker::new((r.position.x, r.position.y), 8, BLACK.filled())),
        )
        .map_err(err)?;
    Ok(())
}

pub(super) fn plot_paths(
    ctx: &mut Context,
    layout: &Layout,
    paths: &[Vec<Vector2<f64>>],
    est: &[Vec<TrackPoint<2>>],
) -> Result<()> {
    let path = ctx.plot_path("rfid-tracks.svg");
    let root = SVGBackend::new(&path, (700, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Three tagged people: true paths (lines) and GM-PHD tracks by label (dots)", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..ROOM.0, 0.0..ROOM.1)
        .map_err(err)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(err)?;
    for (i, p) in paths.iter().enumerate() {
        chart.draw_series(LineSeries::new(p.iter().map(|v| (v.x, v.y)), palette(i).stroke_width(2))).map_err(err)?;
    }
    let mut labels: Vec<u64> = est.iter().flatten().map(|e| e.id).collect();
    labels.sort_unstable();
    labels.dedup();
    for (i, l) in labels.iter().enumerate() {
        let c = palette(i + 3);
        chart
            .draw_series(
                est.iter().flatten().filter(|e| e.id == *l).map(|e| Circle::new((e.x.x, e.x.y), 2, c.filled())),
            )
            .map_err(err)?
            .label(format!("label {l}"))
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    draw_readers(&mut chart, layout)?;
    chart.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

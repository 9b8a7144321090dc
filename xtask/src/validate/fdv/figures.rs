//! The figures of the `fdv.*` claims: plots written beside the report, computed from the
//! claims' own measurements (nothing here decides a claim).

use anyhow::Result;
use fdv_nn::Dataset;
use imss_cli::plot::{err, palette};
use plotters::prelude::*;

use super::{Context, kinds};

pub(super) fn plot_predictions(ctx: &mut Context, set: &Dataset, value: &[f64], u: &[f64]) -> Result<()> {
    let path = ctx.plot_path("fdv-predicted-vs-panel.svg");
    let root = SVGBackend::new(&path, (640, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Held-out QI (± standard uncertainty) against the panel mean, by distortion", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.8..5.2, 0.5..5.5)
        .map_err(err)?;
    chart.configure_mesh().x_desc("panel mean").y_desc("predicted QI").draw().map_err(err)?;
    chart.draw_series([PathElement::new(vec![(1.0, 1.0), (5.0, 5.0)], BLACK.mix(0.5))]).map_err(err)?;
    let kinds = kinds(set);
    for (k, kind) in kinds.iter().enumerate() {
        let c = palette(k);
        let idx: Vec<usize> =
            (0..value.len()).filter(|&i| set.info[i].as_ref().is_some_and(|f| &f.kind == kind)).collect();
        chart
            .draw_series(idx.iter().map(|&i| {
                PathElement::new(vec![(set.target[i], value[i] - u[i]), (set.target[i], value[i] + u[i])], c.mix(0.35))
            }))
            .map_err(err)?;
        chart
            .draw_series(idx.iter().map(|&i| Circle::new((set.target[i], value[i]), 2, c.filled())))
            .map_err(err)?
            .label(kind.clone())
            .legend(move |(x, y)| Circle::new((x + 6, y), 4, c.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

pub(super) fn plot_levels(ctx: &mut Context, set: &Dataset, value: &[f64]) -> Result<()> {
    let path = ctx.plot_path("fdv-qi-vs-level.svg");
    let root = SVGBackend::new(&path, (640, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Mean QI per distortion grade: predicted (lines) and panel (crosses)", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(-0.2..4.2, 1.0..5.0)
        .map_err(err)?;
    chart.configure_mesh().x_desc("distortion grade (0 mildest)").y_desc("QI").draw().map_err(err)?;
    for (k, kind) in kinds(set).iter().enumerate() {
        let c = palette(k);
        let mean_at = |grade: usize, v: &dyn Fn(usize) -> f64| {
            let idx: Vec<usize> = (0..value.len())
                .filter(|&i| set.info[i].as_ref().is_some_and(|f| &f.kind == kind && f.grade == grade))
                .collect();
            idx.iter().map(|&i| v(i)).sum::<f64>() / idx.len().max(1) as f64
        };
        let pred: Vec<(f64, f64)> = (0..5).map(|g| (g as f64, mean_at(g, &|i| value[i]))).collect();
        let panel: Vec<(f64, f64)> = (0..5).map(|g| (g as f64, mean_at(g, &|i| set.target[i]))).collect();
        chart
            .draw_series(LineSeries::new(pred, c.stroke_width(2)))
            .map_err(err)?
            .label(kind.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2)));
        chart.draw_series(panel.iter().map(|&p| Cross::new(p, 5, c.stroke_width(2)))).map_err(err)?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.8)).draw().map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

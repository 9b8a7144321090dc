//! The figures of the `gmphd.*` claims: plots written beside the report, computed from the
//! claims' own measurements (nothing here decides a claim).

use anyhow::Result;
use imss_cli::plot::{err, palette};
use plotters::prelude::*;
use serde_json::Value;

use super::Context;

pub(super) fn plot_vo_ma(ctx: &mut Context, out: &gmphd::TrackOutput, ss: &Value) -> Result<()> {
    let path = ctx.plot_path("gmphd-vo-ma-ospa.svg");
    let root = SVGBackend::new(&path, (820, 380)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Vo–Ma scenario: OSPA per scan (c = 100 m, p = 1), imss vs Stone Soup", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(1.0..100.0, 0.0..100.0)
        .map_err(err)?;
    chart.configure_mesh().x_desc("scan").y_desc("OSPA (m)").draw().map_err(err)?;
    let ours: Vec<(f64, f64)> = out.steps.iter().map(|s| (s.k as f64, s.ospa.unwrap_or(f64::NAN))).collect();
    let theirs: Vec<(f64, f64)> = ss["ospa"]
        .as_array()
        .map(|a| a.iter().enumerate().map(|(i, v)| ((i + 1) as f64, v.as_f64().unwrap_or(f64::NAN))).collect())
        .unwrap_or_default();
    for (i, (name, pts)) in [("Stone Soup 1.9.1", theirs), ("imss gmphd", ours)].into_iter().enumerate() {
        let c = palette(i);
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

//! SVG views of a camera plan: the room from above (a heat map of how many pairs see each floor
//! cell, the cameras and their field-of-view footprints, the people) and from the side; a
//! floor of rooms from above ([`write_floor`]).

use std::path::Path;

use anyhow::Result;
use coverage_ilp::presets::Position;
use coverage_ilp::{Built, Floor, FloorBuilt, FloorMap, Planner, on_floor};
use imss_core::Aabb;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::plot::{colour_bar, err, palette, ramp};

/// Height of the heat map's sample points and of the footprints: a person's face centroids.
const FACE_HEIGHT: f64 = 0.6;

/// What a view shows: the `selected` candidates of `built` and the `people`.
pub struct Scene<'a> {
    /// The room, cameras and rail.
    pub planner: &'a Planner,
    /// Mounts and candidates.
    pub built: &'a Built,
    /// The chosen candidates.
    pub selected: &'a [usize],
    /// People to draw.
    pub people: &'a [Position],
    /// The title's start.
    pub caption: &'a str,
}

/// A chart of the floor in metres.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws `map` (cell (0, 0) at `origin` on the chart) on the colour scale `0..=hi` pairs.
fn draw_map(chart: &mut Chart<'_, '_>, map: &FloorMap, origin: (f64, f64), hi: f64) -> Result<()> {
    let (ox, oy) = origin;
    chart
        .draw_series((0..map.ny).flat_map(|iy| (0..map.nx).map(move |ix| (ix, iy))).map(|(ix, iy)| {
            let (x0, y0) = (ox + ix as f64 * map.cell, oy + iy as f64 * map.cell);
            let v = f64::from(map.at(ix, iy)) / hi;
            Rectangle::new([(x0, y0), (x0 + map.cell, y0 + map.cell)], ramp(v).filled())
        }))
        .map_err(err)?;
    Ok(())
}

/// Draws `boxes` as seen from above, shifted by `origin`, filled with `fill`.
fn draw_boxes(chart: &mut Chart<'_, '_>, boxes: &[Aabb], origin: (f64, f64), fill: RGBAColor) -> Result<()> {
    let (ox, oy) = origin;
    chart
        .draw_series(
            boxes.iter().map(|b| {
                Rectangle::new([(ox + b.lo().x, oy + b.lo().y), (ox + b.hi().x, oy + b.hi().y)], fill.filled())
            }),
        )
        .map_err(err)?;
    Ok(())
}

/// Writes the `top` and `side` SVG views of `scene`.
///
/// # Errors
/// When drawing or writing fails, or the map cannot be computed.
pub fn write(scene: &Scene<'_>, top: &Path, side: &Path) -> Result<()> {
    write_top(scene, top)?;
    write_side(scene, side)
}

fn write_top(scene: &Scene<'_>, path: &Path) -> Result<()> {
    let Scene { planner, built, selected, people, caption } = *scene;
    let room = planner.space.room.hi();
    let map = planner.floor_map(built, selected, 0.1, FACE_HEIGHT)?;
    let hi = f64::from(map.counts.iter().copied().max().unwrap_or(0).max(1));
    let width = 620.0_f64.min(620.0 * room.x / room.y);
    let (w, h) = (width as u32 + 150, (width * room.y / room.x) as u32 + 90);
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(w - 100);
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("{caption}: from above, pairs seeing each cell at {FACE_HEIGHT} m"), ("sans-serif", 13))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..room.x, 0.0..room.y)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(err)?;
    draw_map(&mut chart, &map, (0.0, 0.0), hi)?;
    draw_boxes(&mut chart, &planner.space.obstacles, (0.0, 0.0), RGBColor(120, 120, 120).to_rgba())?;
    for (i, &s) in selected.iter().enumerate() {
        let c = &built.candidates[s];
        let colour = palette(i);
        let model = planner.model_of(c)?;
        // Both cameras' footprints (turned towards each other when the pair converges).
        for pose in [c.poses.0, c.poses.1] {
            let outline: Vec<(f64, f64)> = pose
                .footprint(&model, FACE_HEIGHT, 12)
                .iter()
                .map(|p| (p.x.clamp(0.0, room.x), p.y.clamp(0.0, room.y)))
                .collect();
            let mut closed = outline.clone();
            closed.extend(outline.first().copied());
            chart.draw_series([PathElement::new(closed, colour.mix(0.7).stroke_width(1))]).map_err(err)?;
        }
        let (a, b) = (c.poses.0.position, c.poses.1.position);
        chart
            .draw_series([PathElement::new(vec![(a.x, a.y), (b.x, b.y)], colour.stroke_width(4))])
            .map_err(err)?
            .label(format!(
                "pair {s}: B {:.2} m, pan {:.0}°, vergence {:.0}°, tilt {:.0}°, f {:.1} mm",
                c.baseline,
                (0.5 * (c.poses.0.pan + c.poses.1.pan)).to_degrees(),
                c.vergence.to_degrees(),
                c.poses.0.tilt.to_degrees(),
                model.intrinsics.focal_length() * 1e3
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], colour.stroke_width(4)));
        chart.draw_series([a, b].map(|p| Circle::new((p.x, p.y), 4, colour.filled()))).map_err(err)?;
    }
    for &(x, y, heading) in people {
        let v = planner.person.vertices(x, y, heading);
        let tri: Vec<(f64, f64)> = v[..3].iter().chain(&v[..1]).map(|p| (p.x, p.y)).collect();
        chart.draw_series([PathElement::new(tri, BLACK.stroke_width(2))]).map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.7))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()
        .map_err(err)?;
    colour_bar(&right, 0.0, hi, "pairs")?;
    root.present().map_err(err)?;
    Ok(())
}

fn write_side(scene: &Scene<'_>, path: &Path) -> Result<()> {
    let Scene { planner, built, selected, people, caption } = *scene;
    let room = planner.space.room.hi();
    let root = SVGBackend::new(path, (700, (520.0 * room.z / room.x).max(260.0) as u32 + 60)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{caption}: from the side (y towards the viewer), optical axes and elevation limits of the cameras looking along x"), ("sans-serif", 13))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..room.x, 0.0..room.z)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("x (m)").y_desc("z (m)").draw().map_err(err)?;
    for o in &planner.space.obstacles {
        chart
            .draw_series([Rectangle::new(
                [(o.lo().x, o.lo().z), (o.hi().x, o.hi().z)],
                RGBColor(160, 160, 160).filled(),
            )])
            .map_err(err)?;
    }
    chart
        .draw_series([PathElement::new(
            vec![(0.0, planner.rail.height), (room.x, planner.rail.height)],
            BLACK.mix(0.4),
        )])
        .map_err(err)?;
    let reach = planner.camera.max_range.min(room.x.hypot(room.z));
    for (i, &s) in selected.iter().enumerate() {
        let c = &built.candidates[s];
        let colour = palette(i);
        let half_elevation = planner.model_of(c)?.half_elevation();
        for pose in [c.poses.0, c.poses.1] {
            let (_, _, axis) = pose.axes();
            let horizontal = axis.x.hypot(axis.y).max(1e-9);
            chart.draw_series([Circle::new((pose.position.x, pose.position.z), 4, colour.filled())]).map_err(err)?;
            if (axis.x / horizontal).abs() < 0.3 {
                continue; // looking along y: its rays would collapse onto a vertical line
            }
            // The elevation limits in the optical axis' vertical plane, projected onto x–z.
            for dt in [-half_elevation, 0.0, half_elevation] {
                let e = pose.tilt + dt;
                let d = (axis.x / horizontal * e.cos(), e.sin());
                let t = if d.1 < 0.0 { (pose.position.z / -d.1).min(reach) } else { reach };
                let end = (pose.position.x + d.0 * t, pose.position.z + d.1 * t);
                let style = if dt == 0.0 { colour.stroke_width(2) } else { colour.mix(0.6).stroke_width(1) };
                chart
                    .draw_series([PathElement::new(vec![(pose.position.x, pose.position.z), end], style)])
                    .map_err(err)?;
            }
        }
    }
    for &(x, y, heading) in people {
        let v = planner.person.vertices(x, y, heading);
        let xs = v[..3].iter().map(|p| p.x);
        let (lo, hi) = (xs.clone().fold(f64::INFINITY, f64::min), xs.fold(f64::NEG_INFINITY, f64::max));
        let outline = vec![(lo, 0.0), (v[3].x, v[3].z), (hi, 0.0), (lo, 0.0)];
        chart.draw_series([PathElement::new(outline, BLACK.stroke_width(2))]).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Writes the top view of a floor plan: each room's heat map of pairs seeing a floor cell,
/// the rooms' walls and obstacles, private rooms (demand 0) shaded, privacy zones in red, and
/// each pair's cameras.
///
/// # Errors
/// When drawing or writing fails, or a room's map cannot be computed.
pub fn write_floor(floor: &Floor, built: &FloorBuilt, selected: &[usize], caption: &str, path: &Path) -> Result<()> {
    let per_room = built.split(selected)?;
    let (mut x1, mut y1) = (0.0_f64, 0.0_f64);
    for r in &floor.rooms {
        let (_, _, a, b) = r.footprint();
        (x1, y1) = (x1.max(a), y1.max(b));
    }
    let mut maps = Vec::new();
    for ((r, b), chosen) in floor.rooms.iter().zip(&built.rooms).zip(&per_room) {
        maps.push(match b {
            Some(b) => Some(r.planner.floor_map(b, chosen, 0.1, FACE_HEIGHT)?),
            None => None,
        });
    }
    let hi = maps.iter().flatten().flat_map(|m| m.counts.iter().copied()).max().unwrap_or(0).max(1);
    let hi = f64::from(hi);
    let width = 720.0_f64.min(720.0 * x1 / y1);
    let (w, h) = (width as u32 + 150, (width * y1 / x1) as u32 + 90);
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(w - 100);
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("{caption}: pairs seeing each cell at {FACE_HEIGHT} m"), ("sans-serif", 13))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..x1, 0.0..y1)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(err)?;
    for (((r, map), b), chosen) in floor.rooms.iter().zip(&maps).zip(&built.rooms).zip(&per_room) {
        let (ox, oy, ex, ey) = r.footprint();
        match (map, b) {
            (Some(map), Some(b)) => {
                draw_map(&mut chart, map, (ox, oy), hi)?;
                for (i, &s) in chosen.iter().enumerate() {
                    let c = &b.candidates[s];
                    let colour = palette(i);
                    let ends = [c.poses.0.position, c.poses.1.position].map(|p| {
                        let q = on_floor(r, &p);
                        (q.x, q.y)
                    });
                    chart.draw_series([PathElement::new(ends.to_vec(), colour.stroke_width(3))]).map_err(err)?;
                    chart.draw_series(ends.map(|e| Circle::new(e, 3, colour.filled()))).map_err(err)?;
                }
            }
            _ => {
                chart
                    .draw_series([Rectangle::new([(ox, oy), (ex, ey)], RGBColor(200, 200, 200).filled())])
                    .map_err(err)?;
            }
        }
        draw_boxes(&mut chart, &r.planner.space.obstacles, (ox, oy), RGBColor(90, 90, 90).to_rgba())?;
        draw_boxes(&mut chart, &r.privacy, (ox, oy), RGBColor(220, 60, 60).mix(0.35))?;
        chart.draw_series([Rectangle::new([(ox, oy), (ex, ey)], BLACK.stroke_width(2))]).map_err(err)?;
        let label =
            if r.demand == 0 { format!("{} (private)", r.name) } else { format!("{} (k = {})", r.name, r.demand) };
        chart.draw_series([Text::new(label, (ox + 0.1, ey - 0.15), ("sans-serif", 11).into_font())]).map_err(err)?;
    }
    colour_bar(&right, 0.0, hi, "pairs")?;
    root.present().map_err(err)?;
    Ok(())
}

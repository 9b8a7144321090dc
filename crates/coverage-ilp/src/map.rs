//! How many of a plan's pairs see each floor cell: the heat map of the plan views.
//!
//! A cell counts a pair when both cameras see the point above the cell's centre at the given
//! height (in the field of view, in range, unoccluded; no facing test, it is a point) and the
//! pair's depth quantisation step there is within the required accuracy.

use imss_core::check;
use imss_core::nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::instance::{Built, Planner};
use crate::person::Target;

/// Pairs per floor cell, row-major from the origin (`counts[iy * nx + ix]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorMap {
    /// Cell size (m).
    pub cell: f64,
    /// Cells along `x`.
    pub nx: usize,
    /// Cells along `y`.
    pub ny: usize,
    /// Height of the sampled points (m).
    pub height: f64,
    /// Pairs seeing each cell.
    pub counts: Vec<u32>,
}

impl FloorMap {
    /// The count of cell `(ix, iy)`.
    pub fn at(&self, ix: usize, iy: usize) -> u32 {
        self.counts[iy * self.nx + ix]
    }
}

impl Planner {
    /// The floor map of the `selected` candidates of `built`, at `height`, in cells of `cell`.
    ///
    /// # Errors
    /// A non-positive cell; a height outside the room; a selected candidate or lens that
    /// `built` or the lens set does not have.
    pub fn floor_map(&self, built: &Built, selected: &[usize], cell: f64, height: f64) -> Result<FloorMap> {
        check::positive("cell", cell)?;
        check::in_range("height", height, 0.0, self.space.room.hi().z)?;
        let nx = (self.space.room.hi().x / cell).ceil() as usize;
        let ny = (self.space.room.hi().y / cell).ceil() as usize;
        let models = self.models()?;
        let chosen = selected
            .iter()
            .map(|&s| {
                let c = built.candidates.get(s).ok_or_else(|| {
                    crate::instance::bad("selected", format!("candidate {s} of {}", built.candidates.len()))
                })?;
                let model =
                    models.get(c.lens).ok_or_else(|| crate::instance::bad("lens", format!("lens {}", c.lens)))?;
                Ok((c.frustums(model), self.pair(c, model)?))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut counts = vec![0u32; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let p = Point3::new(
                    ((ix as f64 + 0.5) * cell).min(self.space.room.hi().x),
                    ((iy as f64 + 0.5) * cell).min(self.space.room.hi().y),
                    height,
                );
                let t = Target { point: p, normal: None, position: 0 };
                counts[iy * nx + ix] =
                    chosen.iter().filter(|(frustums, pair)| self.covers_with(frustums, pair, &t)).count() as u32;
            }
        }
        Ok(FloorMap { cell, nx, ny, height, counts })
    }
}

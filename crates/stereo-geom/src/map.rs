//! Uncertainty maps over a plane or a volume of the rig frame.

use imss_core::check;
use imss_core::nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pair::StereoPair;

/// `n` evenly spaced samples from `min` to `max` inclusive (`n = 1`: just `min`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    min: f64,
    max: f64,
    n: usize,
}

impl Axis {
    /// An axis of `n` samples over `[min, max]`.
    ///
    /// # Errors
    /// [`Error::BadGrid`] for `n = 0` or `max < min` (or `max == min` with `n > 1`);
    /// non-finite bounds.
    pub fn new(field: &'static str, min: f64, max: f64, n: usize) -> Result<Self> {
        check::finite(field, min)?;
        check::finite(field, max)?;
        if n == 0 {
            return Err(Error::BadGrid { field, reason: "needs at least one sample" });
        }
        if max < min || (n > 1 && max == min) {
            return Err(Error::BadGrid { field, reason: "max must exceed min" });
        }
        Ok(Self { min, max, n })
    }

    /// A single sample at `value`.
    ///
    /// # Errors
    /// Non-finite value.
    pub fn at(field: &'static str, value: f64) -> Result<Self> {
        Self::new(field, value, value, 1)
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: an axis has at least one sample.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The `i`-th sample.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 { self.min } else { self.min + (self.max - self.min) * i as f64 / (self.n - 1) as f64 }
    }

    /// The sample spacing (zero for one sample).
    pub fn step(&self) -> f64 {
        if self.n == 1 { 0.0 } else { (self.max - self.min) / (self.n - 1) as f64 }
    }

    /// All samples.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.n).map(|i| self.value(i))
    }
}

/// Which uncertainty a map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MapQuantity {
    /// [`StereoPair::depth_std`]: the standard depth uncertainty.
    DepthStd,
    /// [`StereoPair::depth_interval`]: the distance between neighbouring iso-disparity surfaces.
    DepthInterval,
    /// The depth extent of the [`StereoPair::quantisation_cell`].
    CellDepth,
}

/// Values on a grid of the rig frame, `None` where the point is not seen by both cameras.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UncertaintyMap {
    /// The `x` axis.
    pub x: Axis,
    /// The `y` axis (one sample for a plane).
    pub y: Axis,
    /// The `z` axis.
    pub z: Axis,
    /// What the values are.
    pub quantity: MapQuantity,
    /// Values in `x`-fastest, then `z`, then `y` order.
    pub values: Vec<Option<f64>>,
}

impl UncertaintyMap {
    /// The value at sample `(ix, iy, iz)`.
    pub fn get(&self, ix: usize, iy: usize, iz: usize) -> Option<f64> {
        self.values[(iy * self.z.len() + iz) * self.x.len() + ix]
    }
}

impl StereoPair {
    /// The chosen uncertainty at every grid point seen by both cameras.
    ///
    /// # Errors
    /// As the per-point functions (unequal pixel pitches for [`MapQuantity::DepthInterval`]).
    pub fn uncertainty_map(&self, x: Axis, y: Axis, z: Axis, quantity: MapQuantity) -> Result<UncertaintyMap> {
        let mut values = Vec::with_capacity(x.len() * y.len() * z.len());
        for yv in y.values() {
            for zv in z.values() {
                for xv in x.values() {
                    let p = Point3::new(xv, yv, zv);
                    let value = if self.quantise(&p)?.is_none() {
                        None
                    } else {
                        match quantity {
                            MapQuantity::DepthStd => self.depth_std(&p)?,
                            MapQuantity::DepthInterval => self.depth_interval(&p)?.map(|d| d.length),
                            MapQuantity::CellDepth => self.quantisation_cell(&p)?.map(|c| c.depth_extent),
                        }
                    };
                    values.push(value);
                }
            }
        }
        Ok(UncertaintyMap { x, y, z, quantity, values })
    }
}

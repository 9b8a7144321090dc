//! Pinhole stereo geometry and its depth-quantisation uncertainty.
//!
//! A stereo pair measures depth through the disparity `$D = u_l - u_r$` of a point's images.
//! With pixels of pitch `p` the disparity is quantised, and the depth-reconstruction
//! uncertainty at a point is the distance between the neighbouring *quantised iso-disparity
//! surfaces* (J. Chen, Paper I, SPIE 6739, 2007). For a parallel pair
//! ```math
//! Z = \frac{f b}{D},\qquad Z_k = \frac{f b}{k p},\qquad
//! Z_k - Z_{k+1} = \frac{f b}{p\,k(k+1)},\qquad \sigma_Z \approx \frac{Z^2 p}{f b \sqrt 6}.
//! ```
//!
//! | concept | items |
//! | --- | --- |
//! | pair models | [`StereoPair`] (`parallel`, `parallel_unequal`, `convergent`, `convergent_fixation`, `sensor_shifted`, `sensor_shifted_at`, `general`), [`Configuration`] |
//! | projection | [`StereoPair::project`], [`StereoPair::quantise`], [`StereoPoint`], [`StereoPixels`] |
//! | triangulation | [`StereoPair::triangulate`], [`triangulate_parallel`], [`triangulate_dlt`], [`triangulate_dlt_svd`], [`StereoPair::triangulate_midpoint`] |
//! | iso-disparity | [`StereoPair::iso_disparity`], [`IsoDisparitySurface`], [`Conic`], [`Ellipse`] |
//! | uncertainty | [`StereoPair::depth_interval`], [`StereoPair::quantisation_cell`], [`StereoPair::depth_std`], [`StereoPair::quantisation_covariance`], [`StereoPair::uncertainty_map`] |
//! | field of view | [`StereoPair::common_fov_width`], [`StereoPair::common_fov_area`], [`StereoPair::common_fov_volume`] |
//! | rectification | [`StereoPair::rectify`], [`Rectification`] (Paper XIV) |
//!
//! Everything is in the pair's rig frame: origin at the baseline midpoint, `x` along the
//! baseline from left to right, `y` down, `z` forward. Units are metres and radians.
//!
//! # Example
//! ```
//! use stereo_geom::StereoPair;
//! use stereo_geom::imss_core::{Intrinsics, nalgebra::Point3};
//!
//! let cam = Intrinsics::new(8e-3, 6e-6, 640, 480)?; // f = 8 mm, 6 µm pixels
//! let pair = StereoPair::parallel(cam, 0.1)?;      // b = 10 cm
//! let p = Point3::new(0.05, 0.02, 2.0);
//!
//! // Quantise on both sensors, then triangulate the pixel centres.
//! let px = pair.quantise(&p)?.expect("seen by both cameras");
//! let q = pair.triangulate(&pair.pixel_centres(&px))?.expect("in front");
//! let sigma = pair.depth_std(&p)?.expect("in front");
//! assert!((sigma - 2.0f64.powi(2) * 6e-6 / (8e-3 * 0.1 * 6f64.sqrt())).abs() < 1e-4);
//! assert!((q.z - p.z).abs() < 0.03); // within one plane spacing, p Z² / (f b) = 30 mm
//! # Ok::<(), stereo_geom::Error>(())
//! ```
//!
//! # Where we depart from the thesis
//! - Paper I's own equations are not available; the conic coefficients and the sensor-shifted
//!   formulas are re-derived (`docs/stereo-geometry.md` in the repository) and checked
//!   numerically and against closed forms by `cargo xtask validate`.
//! - The quantised iso-disparity surfaces are anchored at the pixel boundaries,
//!   `$D_k = k p + \delta_0$`, which is exact for any principal point and sensor shift.
//! - Depth uncertainty is evaluated along the ray from the baseline midpoint.
//!
//! # References
//! - J. Chen, *An Intelligent Multi Sensor System for a Human Activities Space*, BTH 2011,
//!   Papers I, III and XIV.
//! - M. Pollefeys, S. Sinha, "Iso-disparity surfaces for general stereo configurations",
//!   ECCV 2004.
//! - A. Fusiello, E. Trucco, A. Verri, "A compact algorithm for rectification of stereo pairs",
//!   Machine Vision and Applications 12, 2000.
//! - R. Hartley, A. Zisserman, *Multiple View Geometry*, 2nd ed., 2004, §12.2.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use crate::{
    error::{Error, Result},
    iso_disparity::{Conic, Ellipse, IsoDisparitySurface},
    map::{Axis, MapQuantity, UncertaintyMap},
    pair::{Configuration, StereoPair},
    projection::{StereoPixels, StereoPoint},
    rectification::{GridComparison, Rectification},
    triangulation::{triangulate_dlt, triangulate_dlt_batch, triangulate_dlt_svd, triangulate_parallel},
    uncertainty::{DepthInterval, QuantisationCell},
};
pub use imss_core::{self, Aabb, nalgebra};

mod error;
mod fov;
mod iso_disparity;
mod map;
mod pair;
mod projection;
mod rectification;
mod triangulation;
mod uncertainty;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

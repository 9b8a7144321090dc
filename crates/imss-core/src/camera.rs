//! Pinhole intrinsics, image-plane and pixel coordinates.
//!
//! Three coordinate kinds are kept apart:
//! - [`ImagePoint`] `(u, v)`: metres on the (virtual, front) image plane, measured from the
//!   optical axis: `$u = f x_c / z_c$`, `$v = f y_c / z_c$`.
//! - [`PixelPoint`] `(col, row)`: continuous pixel coordinates in OpenCV's convention, the
//!   centre of pixel `(i, j)` at `(i, j)`.
//! - [`PixelIndex`]: the integer pixel that records the light, what a real sensor returns.
//!
//! A sensor of `N_x × N_y` pixels of pitch `p` is centred at `(h_x, h_y)` on the image plane
//! (the *sensor shift*, zero for an ordinary camera), so
//! ```math
//! \mathrm{col} = \frac{u - h_x}{p} + \frac{N_x - 1}{2}, \qquad
//! c_x = \frac{N_x - 1}{2} - \frac{h_x}{p}.
//! ```

use nalgebra::{Matrix3, Vector2};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// A point on the image plane in metres, measured from the optical axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImagePoint {
    /// Horizontal coordinate `$u = f x_c / z_c$` (metres).
    pub u: f64,
    /// Vertical coordinate `$v = f y_c / z_c$` (metres, downwards).
    pub v: f64,
}

impl ImagePoint {
    /// A point from its coordinates.
    pub const fn new(u: f64, v: f64) -> Self {
        Self { u, v }
    }
}

/// Continuous pixel coordinates, the centre of pixel `(i, j)` at `(i, j)` (OpenCV convention).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PixelPoint {
    /// Column coordinate.
    pub col: f64,
    /// Row coordinate.
    pub row: f64,
}

/// The integer pixel a sensor reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PixelIndex {
    /// Column index, `0 ≤ col < N_x`.
    pub col: u32,
    /// Row index, `0 ≤ row < N_y`.
    pub row: u32,
}

/// Pinhole camera intrinsics with square pixels and an optional sensor shift.
///
/// All lengths are in metres.
///
/// # Example
/// ```
/// use imss_core::{ImagePoint, Intrinsics};
/// let cam = Intrinsics::new(8e-3, 6e-6, 640, 480)?;
/// assert!((cam.focal_length_px() - 1333.333).abs() < 1e-3);
/// let px = cam.quantise(ImagePoint::new(0.0, 0.0)).expect("on the sensor");
/// assert_eq!((px.col, px.row), (320, 240)); // the axis falls on a pixel corner; ties go up
/// # Ok::<(), imss_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "IntrinsicsRepr", into = "IntrinsicsRepr")]
pub struct Intrinsics {
    f: f64,
    p: f64,
    nx: u32,
    ny: u32,
    shift: Vector2<f64>,
}

impl Intrinsics {
    /// Intrinsics from focal length `f`, pixel pitch `p` (metres) and resolution.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::NonPositive`] for a bad length, [`Error::NonPositive`]
    /// for a zero resolution.
    pub fn new(focal_length: f64, pixel_pitch: f64, width: u32, height: u32) -> Result<Self> {
        check::positive("focal_length", focal_length)?;
        check::positive("pixel_pitch", pixel_pitch)?;
        check::positive("width", f64::from(width))?;
        check::positive("height", f64::from(height))?;
        Ok(Self { f: focal_length, p: pixel_pitch, nx: width, ny: height, shift: Vector2::zeros() })
    }

    /// The same camera with its sensor centre moved to `(h_x, h_y)` on the image plane (metres).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite shift; [`Error::OutOfRange`] when the shift moves
    /// the optical axis off the sensor (`|h| > W/2`), which no real sensor-shifted camera does.
    pub fn with_sensor_shift(self, h_x: f64, h_y: f64) -> Result<Self> {
        let (w2, h2) = (self.sensor_width() / 2.0, self.sensor_height() / 2.0);
        check::in_range("sensor_shift.x", h_x, -w2, w2)?;
        check::in_range("sensor_shift.y", h_y, -h2, h2)?;
        Ok(Self { shift: Vector2::new(h_x, h_y), ..self })
    }

    /// Focal length `f` (metres).
    pub fn focal_length(&self) -> f64 {
        self.f
    }
    /// Pixel pitch `p` (metres).
    pub fn pixel_pitch(&self) -> f64 {
        self.p
    }
    /// Resolution `(N_x, N_y)` in pixels.
    pub fn resolution(&self) -> (u32, u32) {
        (self.nx, self.ny)
    }
    /// Sensor width `$W = N_x p$`.
    pub fn sensor_width(&self) -> f64 {
        f64::from(self.nx) * self.p
    }
    /// Sensor height `$H = N_y p$`.
    pub fn sensor_height(&self) -> f64 {
        f64::from(self.ny) * self.p
    }
    /// Sensor shift `$(h_x, h_y)$`: the sensor centre on the image plane (metres).
    pub fn sensor_shift(&self) -> Vector2<f64> {
        self.shift
    }
    /// Focal length in pixels, `f / p`.
    pub fn focal_length_px(&self) -> f64 {
        self.f / self.p
    }
    /// Principal point `(c_x, c_y)` in pixels (OpenCV convention).
    pub fn principal_point(&self) -> PixelPoint {
        PixelPoint {
            col: (f64::from(self.nx) - 1.0) / 2.0 - self.shift.x / self.p,
            row: (f64::from(self.ny) - 1.0) / 2.0 - self.shift.y / self.p,
        }
    }
    /// The calibration matrix `K` in pixel units.
    pub fn k_matrix(&self) -> Matrix3<f64> {
        let fp = self.focal_length_px();
        let c = self.principal_point();
        Matrix3::new(fp, 0.0, c.col, 0.0, fp, c.row, 0.0, 0.0, 1.0)
    }
    /// The horizontal extent of the sensor on the image plane, `[u_min, u_max]`.
    pub fn u_range(&self) -> (f64, f64) {
        let w2 = self.sensor_width() / 2.0;
        (self.shift.x - w2, self.shift.x + w2)
    }
    /// The vertical extent of the sensor on the image plane, `[v_min, v_max]`.
    pub fn v_range(&self) -> (f64, f64) {
        let h2 = self.sensor_height() / 2.0;
        (self.shift.y - h2, self.shift.y + h2)
    }
    /// Horizontal field of view (radians), `$\arctan\frac{W/2 + h_x}{f} + \arctan\frac{W/2 - h_x}{f}$`.
    pub fn horizontal_fov(&self) -> f64 {
        let (a, b) = self.u_range();
        (b / self.f).atan() - (a / self.f).atan()
    }
    /// Vertical field of view (radians).
    pub fn vertical_fov(&self) -> f64 {
        let (a, b) = self.v_range();
        (b / self.f).atan() - (a / self.f).atan()
    }

    /// Continuous pixel coordinates of an image-plane point.
    pub fn to_pixel(&self, q: ImagePoint) -> PixelPoint {
        let c = self.principal_point();
        PixelPoint { col: q.u / self.p + c.col, row: q.v / self.p + c.row }
    }

    /// The image-plane point of continuous pixel coordinates.
    pub fn to_image(&self, px: PixelPoint) -> ImagePoint {
        let c = self.principal_point();
        ImagePoint { u: (px.col - c.col) * self.p, v: (px.row - c.row) * self.p }
    }

    /// The pixel that records an image-plane point, or `None` off the sensor (or for NaN).
    ///
    /// The pixel covers `[i - ½, i + ½)` in continuous pixel coordinates, so its index is
    /// `$\lfloor \mathrm{col} + \tfrac12 \rfloor$`.
    pub fn quantise(&self, q: ImagePoint) -> Option<PixelIndex> {
        let px = self.to_pixel(q);
        let (c, r) = ((px.col + 0.5).floor(), (px.row + 0.5).floor());
        (within(c, self.nx) && within(r, self.ny)).then_some(PixelIndex { col: c as u32, row: r as u32 })
    }

    /// The image-plane point at the centre of a pixel: the reconstruction of a quantised point.
    pub fn pixel_centre(&self, i: PixelIndex) -> ImagePoint {
        self.to_image(PixelPoint { col: f64::from(i.col), row: f64::from(i.row) })
    }

    /// Whether an image-plane point falls on the sensor: [`Intrinsics::quantise`] is `Some`.
    pub fn on_sensor(&self, q: ImagePoint) -> bool {
        // `$\lfloor y \rfloor \ge 0 \iff y \ge 0$` and `$\lfloor y \rfloor < n \iff y < n$` for an
        // integer `n`: the same decision as the pixel index's, without the rounding.
        let px = self.to_pixel(q);
        within(px.col + 0.5, self.nx) && within(px.row + 0.5, self.ny)
    }
}

/// Whether `$0 \le x < n$` (NaN fails both comparisons, and so is off the sensor).
fn within(x: f64, n: u32) -> bool {
    x >= 0.0 && x < f64::from(n)
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct IntrinsicsRepr {
    focal_length: f64,
    pixel_pitch: f64,
    width: u32,
    height: u32,
    #[serde(default)]
    sensor_shift: [f64; 2],
}

impl TryFrom<IntrinsicsRepr> for Intrinsics {
    type Error = Error;
    fn try_from(r: IntrinsicsRepr) -> Result<Self> {
        Intrinsics::new(r.focal_length, r.pixel_pitch, r.width, r.height)?
            .with_sensor_shift(r.sensor_shift[0], r.sensor_shift[1])
    }
}

impl From<Intrinsics> for IntrinsicsRepr {
    fn from(c: Intrinsics) -> Self {
        Self { focal_length: c.f, pixel_pitch: c.p, width: c.nx, height: c.ny, sensor_shift: c.shift.into() }
    }
}

//! Iso-disparity surfaces: where the disparity `$D = u_l - u_r$` takes one value.
//!
//! The *quantised* iso-disparity surfaces are those through the intersections of left and
//! right pixel-boundary rays of equal index difference `k`, `$D_k = k p + \delta_0$` (see
//! [`StereoPair::disparity_offset`]); the depth quantisation uncertainty at a point is the
//! distance between its two neighbours (Paper I). In closed form:
//!
//! - parallel pair, equal `f`: the planes `$Z_k = f b / D_k$`, spacing
//!   `$Z_k - Z_{k+1} = f b / (p\,k (k+1))$` for `$\delta_0 = 0$`;
//! - parallel pair, `$f_l \ne f_r$`: the planes `$D Z = (f_l - f_r) X + (f_l + f_r) b / 2$`, which
//!   all contain the line `$Z = 0,\ X = -\frac{b (f_l + f_r)}{2 (f_l - f_r)}$`;
//! - sensor-shifted pair: the planes `$Z_k = f b / (k p + 2h)$`;
//! - convergent pair: the cylinders (vertical generators) over the conics
//!   `$A X^2 + B X Z + C Z^2 + E Z + F = 0$` in the optical-axis plane, with
//!
//! ```math
//! \begin{aligned}
//! A &= D s_l s_r - f_l s_r c_l - f_r s_l c_r, &
//! B &= (f_l - f_r)\cos(\theta_l - \theta_r) - D \sin(\theta_l - \theta_r),\\
//! C &= -D c_l c_r - f_l s_l c_r - f_r s_r c_l, &
//! E &= \tfrac{b}{2}\left[(f_l + f_r)\cos(\theta_l + \theta_r) - D \sin(\theta_l + \theta_r)\right],
//! \end{aligned}
//! ```
//! `$F = -A b^2/4$` (`$s = \sin\theta$`, `$c = \cos\theta$`): ellipses through both lens centres,
//! and for `$D = 0$` with a symmetric pair the Vieth–Müller circle through the lens centres and
//! the fixation point.

use imss_core::nalgebra::{Matrix2, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pair::{Configuration, StereoPair};

/// A conic `$A X^2 + B XZ + C Z^2 + D X + E Z + F = 0$` in the rig's `X–Z` plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Conic {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub e: f64,
    pub f: f64,
}

/// An ellipse by its five parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ellipse {
    /// Centre `$(X_c, Z_c)$`.
    pub centre: [f64; 2],
    /// Semi-axis along the rotated first axis.
    pub semi_axis_1: f64,
    /// Semi-axis along the rotated second axis.
    pub semi_axis_2: f64,
    /// Angle of the first axis from `+X` towards `+Z` (radians).
    pub orientation: f64,
}

impl Ellipse {
    /// `n` points evenly spaced in the parameter, as `[X, Z]`.
    pub fn sample(&self, n: usize) -> Vec<[f64; 2]> {
        let (s, c) = self.orientation.sin_cos();
        (0..n)
            .map(|i| {
                let t = core::f64::consts::TAU * i as f64 / n as f64;
                let (x1, z1) = (self.semi_axis_1 * t.cos(), self.semi_axis_2 * t.sin());
                [self.centre[0] + c * x1 - s * z1, self.centre[1] + s * x1 + c * z1]
            })
            .collect()
    }
}

impl Conic {
    /// The conic's value at `(X, Z)`; zero on the curve.
    pub fn eval(&self, x: f64, z: f64) -> f64 {
        self.a * x * x + self.b * x * z + self.c * z * z + self.d * x + self.e * z + self.f
    }

    /// The first-order distance of `(X, Z)` from the curve, `$|Q| / \lVert\nabla Q\rVert$`.
    pub fn distance(&self, x: f64, z: f64) -> f64 {
        let gx = 2.0 * self.a * x + self.b * z + self.d;
        let gz = self.b * x + 2.0 * self.c * z + self.e;
        self.eval(x, z).abs() / gx.hypot(gz)
    }

    /// `$B^2 - 4AC$`: negative for an ellipse.
    pub fn discriminant(&self) -> f64 {
        self.b * self.b - 4.0 * self.a * self.c
    }

    /// The five ellipse parameters, or `None` when the conic is not a real ellipse.
    pub fn ellipse(&self) -> Option<Ellipse> {
        if !(self.discriminant() < 0.0) {
            return None;
        }
        let m = Matrix2::new(2.0 * self.a, self.b, self.b, 2.0 * self.c);
        let centre = m.try_inverse()? * -imss_core::nalgebra::Vector2::new(self.d, self.e);
        let fc = self.eval(centre.x, centre.y);
        let q = Matrix2::new(self.a, self.b / 2.0, self.b / 2.0, self.c);
        let eig = q.symmetric_eigen();
        let (l1, l2) = (eig.eigenvalues[0], eig.eigenvalues[1]);
        let (r1, r2) = (-fc / l1, -fc / l2);
        if !(r1 > 0.0 && r2 > 0.0) {
            return None;
        }
        let v = eig.eigenvectors.column(0);
        Some(Ellipse {
            centre: [centre.x, centre.y],
            semi_axis_1: r1.sqrt(),
            semi_axis_2: r2.sqrt(),
            orientation: v[1].atan2(v[0]),
        })
    }
}

/// An iso-disparity surface in the rig frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum IsoDisparitySurface {
    /// The plane `$n \cdot P = c$` (`n` of unit length).
    Plane {
        /// Unit normal.
        normal: [f64; 3],
        /// Offset `c`.
        offset: f64,
    },
    /// The cylinder with vertical generators over a conic in the `X–Z` plane.
    Cylinder(Conic),
}

impl IsoDisparitySurface {
    /// The signed (plane) or first-order (cylinder) distance of a point from the surface.
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        match self {
            Self::Plane { normal, offset } => (Vector3::from(*normal).dot(&p.coords) - offset).abs(),
            Self::Cylinder(c) => c.distance(p.x, p.z),
        }
    }

    /// Where the ray `$O + s\,d$` (`$s > 0$`) meets the surface; of several crossings, the one
    /// closest to `s_hint`. `None` when it does not meet it.
    pub fn intersect_ray(&self, o: &Point3<f64>, d: &Vector3<f64>, s_hint: f64) -> Option<f64> {
        match self {
            Self::Plane { normal, offset } => {
                let n = Vector3::from(*normal);
                let s = (offset - n.dot(&o.coords)) / n.dot(d);
                (s.is_finite() && s > 0.0).then_some(s)
            }
            Self::Cylinder(c) => {
                // Q(o + s d) = α s² + β s + γ.
                let (ox, oz, dx, dz) = (o.x, o.z, d.x, d.z);
                let alpha = c.a * dx * dx + c.b * dx * dz + c.c * dz * dz;
                let beta = 2.0 * c.a * ox * dx + c.b * (ox * dz + oz * dx) + 2.0 * c.c * oz * dz + c.d * dx + c.e * dz;
                let gamma = c.eval(ox, oz);
                let roots = solve_quadratic(alpha, beta, gamma);
                roots
                    .into_iter()
                    .flatten()
                    .filter(|s| *s > 0.0)
                    .min_by(|a, b| (a - s_hint).abs().total_cmp(&(b - s_hint).abs()))
            }
        }
    }

    /// Points of the surface's trace in the `X–Z` plane for `X` in `[x_min, x_max]` (plane),
    /// or around the whole ellipse (cylinder), as `[X, Z]` polylines; for plots.
    pub fn trace(&self, x_min: f64, x_max: f64, n: usize) -> Vec<[f64; 2]> {
        match self {
            Self::Plane { normal, offset } => {
                if normal[2] == 0.0 {
                    return Vec::new();
                }
                (0..n.max(2))
                    .map(|i| {
                        let x = x_min + (x_max - x_min) * i as f64 / (n.max(2) - 1) as f64;
                        [x, (offset - normal[0] * x) / normal[2]]
                    })
                    .collect()
            }
            Self::Cylinder(c) => c.ellipse().map(|e| e.sample(n)).unwrap_or_default(),
        }
    }
}

fn solve_quadratic(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    if a.abs() <= 1e-300 {
        return [(b != 0.0).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    // The numerically stable pair of roots.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [Some(q / a), (q != 0.0).then(|| c / q)]
}

impl StereoPair {
    /// The iso-disparity surface `$u_l - u_r = D$` for a continuous disparity `D` (metres).
    ///
    /// # Errors
    /// [`Error::Unsupported`] for a general pair (use [`StereoPair::disparity_label`] on a
    /// raster); [`imss_core::Error::NonFinite`] (wrapped) for a non-finite `D`.
    pub fn iso_disparity_at(&self, disparity: f64) -> Result<IsoDisparitySurface> {
        imss_core::check::finite("disparity", disparity)?;
        let (fl, fr, b) = (self.left.focal_length(), self.right.focal_length(), self.baseline);
        match self.config {
            Configuration::Parallel => {
                // D Z - (f_l - f_r) X = (f_l + f_r) b / 2.
                let n = Vector3::new(-(fl - fr), 0.0, disparity);
                let norm = n.norm();
                if norm == 0.0 {
                    return Err(Error::Unsupported {
                        operation: "the zero-disparity surface",
                        configuration: "parallel equal-focal",
                        hint: "it lies at infinity",
                    });
                }
                Ok(IsoDisparitySurface::Plane { normal: (n / norm).into(), offset: (fl + fr) * b / 2.0 / norm })
            }
            Configuration::Convergent { theta_l, theta_r } => {
                let dd = disparity;
                let (sl, cl) = theta_l.sin_cos();
                let (sr, cr) = theta_r.sin_cos();
                let a = dd * sl * sr - fl * sr * cl - fr * sl * cr;
                let bb = (fl - fr) * (theta_l - theta_r).cos() - dd * (theta_l - theta_r).sin();
                let c = -dd * cl * cr - fl * sl * cr - fr * sr * cl;
                let e = b / 2.0 * ((fl + fr) * (theta_l + theta_r).cos() - dd * (theta_l + theta_r).sin());
                Ok(IsoDisparitySurface::Cylinder(Conic { a, b: bb, c, d: 0.0, e, f: -a * b * b / 4.0 }))
            }
            Configuration::General => Err(Error::Unsupported {
                operation: "analytic iso-disparity surfaces",
                configuration: "general",
                hint: "rasterise with StereoPair::disparity_label",
            }),
        }
    }

    /// The quantised iso-disparity surface of index `k`, `$D_k = k p + \delta_0$`.
    ///
    /// # Errors
    /// As [`StereoPair::iso_disparity_at`]; [`Error::Unsupported`] when the two cameras have
    /// different pixel pitches (the boundary intersections then form no single family).
    pub fn iso_disparity(&self, k: i64) -> Result<IsoDisparitySurface> {
        self.iso_disparity_at(self.quantised_disparity(k)?)
    }

    /// `$D_k = k p + \delta_0$`.
    ///
    /// # Errors
    /// [`Error::Unsupported`] for unequal pixel pitches.
    pub fn quantised_disparity(&self, k: i64) -> Result<f64> {
        let p = self.left.pixel_pitch();
        if p != self.right.pixel_pitch() {
            return Err(Error::Unsupported {
                operation: "quantised iso-disparity surfaces",
                configuration: "unequal-pitch",
                hint: "use cameras with equal pixel pitch",
            });
        }
        Ok(k as f64 * p + self.disparity_offset())
    }

    /// The continuous disparity level `$(D - \delta_0)/p$` of `p`: between the quantised
    /// surfaces `floor` and `floor + 1`. `None` behind a camera.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn disparity_level(&self, p: &Point3<f64>) -> Result<Option<f64>> {
        Ok(self.disparity(p)?.map(|d| (d - self.disparity_offset()) / self.left.pixel_pitch()))
    }

    /// The integer label `$i_l - i_r$` of the pixels recording `p`, or `None` when it is not
    /// seen by both cameras. Rasterising it over a grid draws the quantised iso-disparity
    /// regions of any pair, general ones included.
    ///
    /// # Errors
    /// Non-finite `p`.
    pub fn disparity_label(&self, p: &Point3<f64>) -> Result<Option<i64>> {
        Ok(self.quantise(p)?.map(|px| px.disparity_label()))
    }

    /// Where the left pixel-boundary ray `m_l` meets the right pixel-boundary ray `m_r` in the
    /// rig's `X–Z` plane (`Y = 0`), boundary `m` lying at `$u = o + m p$`; `None` when the rays
    /// do not meet in front of both cameras. These points are the vertices of the quantisation
    /// cells, and lie on the quantised iso-disparity surface `$k = m_l - m_r$`.
    pub fn boundary_intersection(&self, m_l: i64, m_r: i64) -> Option<Point3<f64>> {
        let ul = self.left.u_range().0 + m_l as f64 * self.left.pixel_pitch();
        let ur = self.right.u_range().0 + m_r as f64 * self.right.pixel_pitch();
        let (cl, cr) = (self.left_centre(), self.right_centre());
        let dl = self.ray_direction_left(ul, 0.0);
        let dr = self.ray_direction_right(ur, 0.0);
        // Solve cl + s dl = cr + t dr in X and Z.
        let m = Matrix2::new(dl.x, -dr.x, dl.z, -dr.z);
        let rhs = imss_core::nalgebra::Vector2::new(cr.x - cl.x, cr.z - cl.z);
        let st = m.try_inverse()? * rhs;
        (st.x > 0.0 && st.y > 0.0).then(|| {
            let p = cl + dl * st.x;
            Point3::new(p.x, 0.0, p.z)
        })
    }
}

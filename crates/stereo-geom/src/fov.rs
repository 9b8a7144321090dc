//! The common field of view of a pair: width at a depth, area in the optical-axis plane,
//! volume within a box.
//!
//! Volumes are exact: the box is clipped by the eight half-spaces as a convex polyhedron.
//!
//! A camera sees `P` when `$u_{min} z_c \le f x_c \le u_{max} z_c$` and
//! `$v_{min} z_c \le f y_c \le v_{max} z_c$` with `$(x_c, y_c, z_c) = R (P - C)$`: four
//! half-spaces through the lens centre. The common field of view is the intersection of both
//! cameras' eight, so in any plane `Y = const` it is a convex polygon, clipped exactly
//! (Sutherland–Hodgman). For a parallel pair of sensor width `W` the common width at depth `Z`
//! is `$Z W / f - b$`; a sensor-shifted pair converging at `$Z_0$` gains `$Z b / Z_0$` for
//! `$Z \le Z_0$` and stays wider up to `$2 Z_0$` (Paper III).

use imss_core::nalgebra::{Point3, Rotation3, Vector3};
use imss_core::{Aabb, Intrinsics, check};

use crate::error::Result;
use crate::pair::StereoPair;

/// A half-plane `$a X + b Z \le c$` in a plane `Y = const`.
#[derive(Debug, Clone, Copy)]
struct HalfPlane {
    a: f64,
    b: f64,
    c: f64,
}

impl HalfPlane {
    fn value(&self, p: [f64; 2]) -> f64 {
        self.a * p[0] + self.b * p[1] - self.c
    }
}

/// Which sides of the frustum to use.
#[derive(Clone, Copy, PartialEq)]
enum Sides {
    Horizontal,
    All,
}

/// The normals `n` of one camera's frustum half-spaces `$n \cdot (P - C) \le 0$`.
fn frustum_normals(cam: &Intrinsics, rot: &Rotation3<f64>, sides: Sides) -> Vec<Vector3<f64>> {
    let m = rot.matrix();
    let (rx, ry, rz) = (m.row(0).transpose(), m.row(1).transpose(), m.row(2).transpose());
    let f = cam.focal_length();
    let (u0, u1) = cam.u_range();
    let (v0, v1) = cam.v_range();
    let mut normals: Vec<Vector3<f64>> = vec![rx * f - rz * u1, rz * u0 - rx * f];
    if sides == Sides::All {
        normals.push(ry * f - rz * v1);
        normals.push(rz * v0 - ry * f);
    }
    normals
}

/// The frustum half-spaces of one camera restricted to the plane `Y = y`.
fn frustum(cam: &Intrinsics, rot: &Rotation3<f64>, c: &Point3<f64>, y: f64, sides: Sides) -> Vec<HalfPlane> {
    frustum_normals(cam, rot, sides)
        .into_iter()
        .map(|n| HalfPlane { a: n.x, b: n.z, c: n.dot(&c.coords) - n.y * y })
        .collect()
}

fn clip(poly: &[[f64; 2]], h: &HalfPlane) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let (vp, vq) = (h.value(p), h.value(q));
        if vp <= 0.0 {
            out.push(p);
        }
        if (vp < 0.0 && vq > 0.0) || (vp > 0.0 && vq < 0.0) {
            let t = vp / (vp - vq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
    out
}

fn area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    (0..n).map(|i| poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1]).sum::<f64>().abs() / 2.0
}

impl StereoPair {
    fn section(&self, y: f64, rect: [[f64; 2]; 2]) -> Vec<[f64; 2]> {
        let [lo, hi] = rect;
        let mut poly = vec![[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
        let halves = frustum(&self.left, &self.rig_to_left.rotation(), &self.left_centre(), y, Sides::Horizontal)
            .into_iter()
            .chain(frustum(&self.right, &self.rig_to_right.rotation(), &self.right_centre(), y, Sides::Horizontal));
        for h in halves {
            poly = clip(&poly, &h);
            if poly.len() < 3 {
                return Vec::new();
            }
        }
        poly
    }

    /// The common field of view in the rig's `X–Z` plane (`Y = 0`) up to depth `z_max`, as a
    /// convex polygon of `[X, Z]` vertices (horizontal sensor limits only).
    ///
    /// # Errors
    /// Non-positive or non-finite `z_max`.
    pub fn common_fov_polygon(&self, z_max: f64) -> Result<Vec<[f64; 2]>> {
        let z_max = check::positive("z_max", z_max)?;
        let half = 100.0 * (z_max + self.baseline);
        Ok(self.section(0.0, [[-half, 0.0], [half, z_max]]))
    }

    /// The area of [`StereoPair::common_fov_polygon`] (m²).
    ///
    /// # Errors
    /// As [`StereoPair::common_fov_polygon`].
    pub fn common_fov_area(&self, z_max: f64) -> Result<f64> {
        Ok(area(&self.common_fov_polygon(z_max)?))
    }

    /// The width of the common field of view along `X` at depth `Z` in the `X–Z` plane.
    ///
    /// # Errors
    /// Non-positive or non-finite `z`.
    pub fn common_fov_width(&self, z: f64) -> Result<f64> {
        let z = check::positive("z", z)?;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let halves = frustum(&self.left, &self.rig_to_left.rotation(), &self.left_centre(), 0.0, Sides::Horizontal)
            .into_iter()
            .chain(frustum(&self.right, &self.rig_to_right.rotation(), &self.right_centre(), 0.0, Sides::Horizontal));
        for h in halves {
            // a X ≤ c - b Z.
            let rhs = h.c - h.b * z;
            if h.a > 0.0 {
                hi = hi.min(rhs / h.a);
            } else if h.a < 0.0 {
                lo = lo.max(rhs / h.a);
            } else if rhs < 0.0 {
                return Ok(0.0);
            }
        }
        Ok((hi - lo).max(0.0))
    }

    /// The volume of the common field of view inside `aabb` (m³), exactly: the box clipped
    /// by the eight frustum half-spaces as a convex polyhedron.
    ///
    /// # Errors
    /// None at present; the `Result` leaves room for validated options.
    pub fn common_fov_volume(&self, aabb: &Aabb) -> Result<f64> {
        let mut poly = polyhedron::Polyhedron::from_box(aabb.lo(), aabb.hi());
        for (cam, rot, c) in [
            (&self.left, self.rig_to_left.rotation(), self.left_centre()),
            (&self.right, self.rig_to_right.rotation(), self.right_centre()),
        ] {
            for n in frustum_normals(cam, &rot, Sides::All) {
                poly = poly.clip(&n, n.dot(&c.coords));
            }
        }
        Ok(poly.volume())
    }
}

mod polyhedron {
    //! Convex polyhedra as face lists, clipped by half-spaces.
    use imss_core::nalgebra::{Point3, Vector3};

    pub(super) struct Polyhedron {
        faces: Vec<Vec<Point3<f64>>>,
    }

    impl Polyhedron {
        pub(super) fn from_box(lo: Point3<f64>, hi: Point3<f64>) -> Self {
            let v = |i: usize| {
                Point3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                )
            };
            let quads = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
            Self { faces: quads.iter().map(|q| q.iter().map(|&i| v(i)).collect()).collect() }
        }

        /// The part with `$n \cdot x \le c$`.
        pub(super) fn clip(self, n: &Vector3<f64>, c: f64) -> Self {
            let scale = n.norm();
            let eps = 1e-12 * scale * (1.0 + c.abs() / scale);
            let mut faces = Vec::with_capacity(self.faces.len() + 1);
            let mut cut: Vec<Point3<f64>> = Vec::new();
            // A face lying in the plane already closes the cut.
            let mut closed = false;
            for face in self.faces {
                closed |= face.iter().all(|p| (n.dot(&p.coords) - c).abs() <= eps);
                let mut out = Vec::with_capacity(face.len() + 2);
                for i in 0..face.len() {
                    let (p, q) = (face[i], face[(i + 1) % face.len()]);
                    let (vp, vq) = (n.dot(&p.coords) - c, n.dot(&q.coords) - c);
                    if vp <= eps {
                        out.push(p);
                        if vp.abs() <= eps {
                            cut.push(p);
                        }
                    }
                    if (vp < -eps && vq > eps) || (vp > eps && vq < -eps) {
                        let x = p + (q - p) * (vp / (vp - vq));
                        out.push(x);
                        cut.push(x);
                    }
                }
                if out.len() >= 3 {
                    faces.push(out);
                }
            }
            if !closed && cut.len() >= 3 {
                let centre = cut.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / cut.len() as f64;
                let e1 = n.cross(&if n.x.abs() < 0.9 * scale { Vector3::x() } else { Vector3::y() }).normalize();
                let e2 = n.cross(&e1).normalize();
                cut.sort_by(|a, b| {
                    let ang = |p: &Point3<f64>| (p.coords - centre).dot(&e2).atan2((p.coords - centre).dot(&e1));
                    ang(a).total_cmp(&ang(b))
                });
                cut.dedup_by(|a, b| (*a - *b).norm() <= 1e-12 * (1.0 + b.coords.norm()));
                if cut.len() >= 3 {
                    faces.push(cut);
                }
            }
            Self { faces }
        }

        pub(super) fn volume(&self) -> f64 {
            let (sum, count) =
                self.faces.iter().flatten().fold((Vector3::zeros(), 0usize), |(s, k), p| (s + p.coords, k + 1));
            if count == 0 {
                return 0.0;
            }
            let r = sum / count as f64;
            self.faces
                .iter()
                .map(|f| {
                    (1..f.len().saturating_sub(1))
                        .map(|i| (f[0].coords - r).dot(&(f[i].coords - r).cross(&(f[i + 1].coords - r))).abs() / 6.0)
                        .sum::<f64>()
                })
                .sum()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::polyhedron::Polyhedron;
    use imss_core::nalgebra::{Point3, Vector3};

    #[test]
    fn box_and_half_box_volumes() {
        let b = Polyhedron::from_box(Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 2.0, 3.0));
        assert!((b.volume() - 6.0).abs() < 1e-12, "{}", b.volume());
        let half = b.clip(&Vector3::new(1.0, 0.0, 0.0), 0.5);
        assert!((half.volume() - 3.0).abs() < 1e-12, "{}", half.volume());
        // A corner cut off by x + y + z ≤ 1 leaves the unit tetrahedron.
        let t = Polyhedron::from_box(Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 1.0, 1.0))
            .clip(&Vector3::new(1.0, 1.0, 1.0), 1.0);
        assert!((t.volume() - 1.0 / 6.0).abs() < 1e-12, "{}", t.volume());
    }

    #[test]
    fn pyramid_with_apex_on_the_box() {
        let mut p = Polyhedron::from_box(Point3::new(-1.0, -1.0, 0.0), Point3::new(1.0, 1.0, 1.0));
        for n in [
            Vector3::new(1.0, 0.0, -1.0),
            Vector3::new(-1.0, 0.0, -1.0),
            Vector3::new(0.0, 1.0, -1.0),
            Vector3::new(0.0, -1.0, -1.0),
        ] {
            p = p.clip(&n, 0.0);
        }
        assert!((p.volume() - 4.0 / 3.0).abs() < 1e-12, "{}", p.volume());
        // Clipping again by a plane through an existing face changes nothing.
        let again = p.clip(&Vector3::new(1.0, 0.0, -1.0), 0.0);
        assert!((again.volume() - 4.0 / 3.0).abs() < 1e-12, "{}", again.volume());
    }
}

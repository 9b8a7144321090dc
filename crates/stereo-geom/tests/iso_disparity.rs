//! The analytic iso-disparity surfaces against pixel-boundary intersections and closed forms.

use stereo_geom::imss_core::nalgebra::Point3;
use stereo_geom::{IsoDisparitySurface, StereoPair};

use crate::fixtures::*;

/// Every intersection of left boundary `m_l` with right boundary `m_r` lies on surface
/// `m_l - m_r`.
fn boundary_intersections_lie_on_surfaces(pair: &StereoPair, tol: f64) {
    let mut checked = 0;
    for m_l in (0..=640).step_by(16) {
        for m_r in (0..=640).step_by(7) {
            let Some(p) = pair.boundary_intersection(m_l, m_r) else {
                continue;
            };
            if p.z > 20.0 {
                continue;
            }
            let surface = match pair.iso_disparity(m_l - m_r) {
                Ok(s) => s,
                Err(_) => continue, // k with the surface at infinity
            };
            assert!(
                surface.distance(&p) < tol,
                "{:?} k={} at {p}: {}",
                pair.configuration(),
                m_l - m_r,
                surface.distance(&p)
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} intersections checked");
}

#[test]
fn boundary_intersections_are_on_the_analytic_surfaces() {
    for pair in [parallel(), unequal(), shifted(), convergent()] {
        boundary_intersections_lie_on_surfaces(&pair, 1e-9);
    }
}

#[test]
fn parallel_planes_and_their_spacing() {
    let pair = parallel();
    let (f, b, p) = (8e-3, 0.1, 6e-6);
    for k in 1..200i64 {
        let z_k = match pair.iso_disparity(k).expect("plane") {
            IsoDisparitySurface::Plane { normal, offset } => {
                assert!(normal[0].abs() < 1e-15 && normal[1] == 0.0, "fronto-parallel");
                offset / normal[2]
            }
            other => panic!("expected a plane, got {other:?}"),
        };
        assert!((z_k - f * b / (k as f64 * p)).abs() < 1e-12 * z_k);
        let spacing = f * b / (p * (k * (k + 1)) as f64);
        let z_next = f * b / ((k + 1) as f64 * p);
        assert!(((z_k - z_next) - spacing).abs() < 1e-12 * spacing);
    }
}

#[test]
fn unequal_focal_planes_share_the_common_line() {
    let pair = unequal();
    let (fl, fr, b) = (8e-3, 12e-3, 0.1);
    let x_line = -b * (fl + fr) / (2.0 * (fl - fr));
    for k in -50..400i64 {
        let s = pair.iso_disparity(k).expect("plane");
        for y in [-1.0, 0.0, 2.5] {
            assert!(s.distance(&Point3::new(x_line, y, 0.0)) < 1e-12, "k = {k}");
        }
    }
}

#[test]
fn vieth_mueller_circle_and_ellipses() {
    let pair = convergent();
    let (b, z0): (f64, f64) = (0.3, 2.0);
    let IsoDisparitySurface::Cylinder(c0) = pair.iso_disparity(0).expect("conic") else { panic!("a cylinder") };
    let e0 = c0.ellipse().expect("an ellipse");
    assert!((e0.semi_axis_1 - e0.semi_axis_2).abs() < 1e-12, "a circle");
    // Through both lens centres and the fixation point; centre (b/2) cot 2θ, radius b / (2 sin 2θ).
    let theta = (b / (2.0 * z0)).atan();
    assert!((e0.centre[1] - b / 2.0 / (2.0 * theta).tan()).abs() < 1e-12);
    assert!((e0.semi_axis_1 - b / (2.0 * (2.0 * theta).sin())).abs() < 1e-12);
    for (x, z) in [(-b / 2.0, 0.0), (b / 2.0, 0.0), (0.0, z0)] {
        assert!(c0.distance(x, z) < 1e-12);
    }
    for k in [-40i64, -5, -1, 1, 5, 40] {
        let IsoDisparitySurface::Cylinder(c) = pair.iso_disparity(k).expect("conic") else { panic!("a cylinder") };
        assert!(c.discriminant() < 0.0, "k = {k} is an ellipse");
        assert!(c.distance(-b / 2.0, 0.0) < 1e-12 && c.distance(b / 2.0, 0.0) < 1e-12);
        let e = c.ellipse().expect("an ellipse");
        assert!((e.semi_axis_1 - e.semi_axis_2).abs() > 1e-6, "k = {k} is not a circle");
    }
    // The worked example of the methods notes: D = -p crosses the axis at 2.0101 m.
    let s = pair.iso_disparity(-1).expect("conic");
    let t = s.intersect_ray(&Point3::origin(), &stereo_geom::nalgebra::Vector3::z(), 2.0).expect("crossing");
    assert!((t - 2.0101).abs() < 1e-4, "{t}");
}

#[test]
fn rasterised_labels_are_bracketed_by_the_analytic_curves() {
    // Label k = i_l - i_r changes to k + 1 only between the curves of levels k and k + 1.
    let pair = convergent();
    let label = |x: f64, z: f64| pair.disparity_label(&Point3::new(x, 0.0, z)).expect("finite");
    let (mut crossings, mut double) = (0, 0);
    for ix in 0..60 {
        let x = -0.3 + 0.01 * ix as f64;
        for iz in 0..4000 {
            let (z0, z1) = (1.0 + 0.0005 * iz as f64, 1.0 + 0.0005 * (iz + 1) as f64);
            let (Some(l0), Some(l1)) = (label(x, z0), label(x, z1)) else {
                continue;
            };
            if l0 == l1 {
                continue;
            }
            if (l0 - l1).abs() > 1 {
                double += 1; // two boundaries inside one grid step
                continue;
            }
            // Locate the boundary by bisection on the raster, then compare with the curves.
            let (mut lo, mut hi) = (z0, z1);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if label(x, mid) == Some(l0) { lo = mid } else { hi = mid }
            }
            // The labels either side of the located boundary (the raster zigzags, so this need
            // not be l1).
            let Some(l_hi) = label(x, hi) else { continue };
            let level = pair.disparity_level(&Point3::new(x, 0.0, 0.5 * (lo + hi))).expect("finite").expect("in front");
            let k = l0.min(l_hi) as f64;
            assert_eq!((l0 - l_hi).abs(), 1);
            assert!(level > k - 1e-6 && level < k + 1.0 + 1e-6, "level {level} between labels {l0} and {l_hi}");
            crossings += 1;
        }
    }
    assert!(crossings > 1000 && double * 20 < crossings, "{crossings} crossings, {double} double");
}

//! Common field of view against the closed forms of Paper III's geometry.

use approx::assert_relative_eq;
use stereo_geom::Aabb;
use stereo_geom::imss_core::nalgebra::Point3;

use crate::fixtures::*;

#[test]
fn widths_match_the_closed_forms() {
    let (par, sh) = (parallel(), shifted());
    let (f, b, w, z0) = (8e-3, 0.1, 3.84e-3, 2.0);
    let h = f * b / (2.0 * z0);
    for z in [0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0] {
        assert_relative_eq!(par.common_fov_width(z).expect("z > 0"), (z * w / f - b).max(0.0), epsilon = 1e-12);
        let expect = if z <= z0 { z * (w + 2.0 * h) / f - b } else { b + z * (w - 2.0 * h) / f };
        assert_relative_eq!(sh.common_fov_width(z).expect("z > 0"), expect.max(0.0), epsilon = 1e-12);
    }
    // The table of the methods notes (f = 8 mm, 640 × 6 µm, b = 0.1 m, Z0 = 2 m).
    for (z, p, s) in [(0.5, 0.140, 0.165), (1.0, 0.380, 0.430), (2.0, 0.860, 0.960), (4.0, 1.820, 1.820)] {
        assert_relative_eq!(par.common_fov_width(z).expect("z"), p, epsilon = 1e-9);
        assert_relative_eq!(sh.common_fov_width(z).expect("z"), s, epsilon = 1e-9);
    }
}

#[test]
fn area_is_the_integral_of_the_width() {
    for pair in [parallel(), shifted(), convergent()] {
        let z_max = 4.0;
        let n = 4000;
        let dz = z_max / n as f64;
        let riemann: f64 = (0..n).map(|i| pair.common_fov_width((i as f64 + 0.5) * dz).expect("z") * dz).sum();
        assert_relative_eq!(pair.common_fov_area(z_max).expect("z"), riemann, max_relative = 1e-5);
    }
}

#[test]
fn volume_of_a_parallel_pair_matches_the_pyramid_closed_form() {
    // A parallel pair's common volume up to Z is a frustum difference: the region
    // |x| ≤ Z W/(2f) - b/2, |y| ≤ Z H/(2f) for Z ≥ b f / W, inside a box large enough.
    let pair = parallel();
    let (f, b, w, h) = (8e-3, 0.1, 3.84e-3, 2.88e-3);
    let z_max = 3.0;
    let bx = Aabb::new(Point3::new(-5.0, -5.0, 0.0), Point3::new(5.0, 5.0, z_max)).expect("box");
    let z_min = b * f / w;
    // ∫ (Z W/f - b)(Z H/f) dZ from z_min to z_max.
    let prim = |z: f64| (w * h / (f * f)) * z.powi(3) / 3.0 - b * h / f * z * z / 2.0;
    let exact = prim(z_max) - prim(z_min);
    assert_relative_eq!(pair.common_fov_volume(&bx).expect("volume"), exact, max_relative = 1e-9);
    assert!(shifted().common_fov_volume(&bx).expect("volume") > exact, "sensor shift widens the overlap");
}

proptest::proptest! {
    /// `sees` decides as `quantise` does (both images on their sensors), at the field of
    /// view's edges too.
    #[test]
    fn sees_is_quantise_is_some(x in -2.0..2.0f64, y in -1.5..1.5f64, z in -0.5..6.0f64) {
        let p = Point3::new(x, y, z);
        for pair in [parallel(), convergent(), shifted(), unequal()] {
            proptest::prop_assert_eq!(pair.sees(&p).expect("finite"), pair.quantise(&p).expect("finite").is_some());
        }
    }
}

#[test]
fn sees_rejects_a_non_finite_point() {
    assert!(parallel().sees(&Point3::new(f64::NAN, 0.0, 1.0)).is_err());
}

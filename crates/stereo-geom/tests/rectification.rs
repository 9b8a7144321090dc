//! Rectification: rows agree, Q reprojects, and the uncertainty comparison is sane.

use approx::assert_relative_eq;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use stereo_geom::imss_core::nalgebra::{Point3, Vector3};

use crate::fixtures::*;

#[test]
fn rectified_images_share_rows_and_reproject_through_q() {
    let pair = convergent();
    let rect = pair.rectify().expect("rectifiable");
    let rp = rect.rectified_pair();
    let (hl, hr) = rect.homographies();
    let (pl, pr) = rect.projection_matrices();
    let q = rect.q_matrix();
    let mut rng = ChaCha12Rng::seed_from_u64(2);
    for _ in 0..500 {
        let p = Point3::new(rng.random_range(-0.4..0.4), rng.random_range(-0.3..0.3), rng.random_range(1.0..4.0));
        let s = pair.project(&p).expect("finite").expect("in front");
        let (l, r) = (
            rect.rectify_image_point(true, s.left).expect("maps"),
            rect.rectify_image_point(false, s.right).expect("maps"),
        );
        assert!((l.v - r.v).abs() < 1e-12, "rows differ");
        // The homographies agree with the metric mapping.
        let warp = |h: &stereo_geom::nalgebra::Matrix3<f64>,
                    cam: &stereo_geom::imss_core::Intrinsics,
                    q: stereo_geom::imss_core::ImagePoint| {
            let px = cam.to_pixel(q);
            let x = h * Vector3::new(px.col, px.row, 1.0);
            (x.x / x.z, x.y / x.z)
        };
        let (xl, yl) = warp(&hl, pair.left(), s.left);
        let (xr, _) = warp(&hr, pair.right(), s.right);
        let exp_l = rp.left().to_pixel(l);
        assert!((xl - exp_l.col).abs() < 1e-7 && (yl - exp_l.row).abs() < 1e-7);
        // The projection matrices agree too.
        let hp = pl * p.to_homogeneous();
        assert!((hp.x / hp.z - xl).abs() < 1e-7);
        let hpr = pr * p.to_homogeneous();
        assert!((hpr.x / hpr.z - xr).abs() < 1e-7);
        // Q reprojects to the rectified frame.
        let x4 = q * stereo_geom::nalgebra::Vector4::new(xl, yl, xl - xr, 1.0);
        let back = rect.from_rectified_frame(&Point3::new(x4.x / x4.w, x4.y / x4.w, x4.z / x4.w));
        assert!((back - p).norm() < 1e-7 * p.z, "{back} vs {p}");
    }
}

#[test]
fn rectified_pair_triangulates_the_same_point() {
    let pair = convergent();
    let rect = pair.rectify().expect("rectifiable");
    let p = Point3::new(0.1, -0.05, 2.5);
    let s = pair.project(&p).expect("finite").expect("in front");
    let l = rect.rectify_image_point(true, s.left).expect("maps");
    let r = rect.rectify_image_point(false, s.right).expect("maps");
    let q = rect
        .rectified_pair()
        .triangulate(&stereo_geom::StereoPoint { left: l, right: r })
        .expect("finite")
        .expect("point");
    assert!((rect.from_rectified_frame(&q) - p).norm() < 1e-9);
}

#[test]
fn grid_comparison_is_close_near_the_centre_and_differs_off_axis() {
    let pair = convergent();
    let rect = pair.rectify().expect("rectifiable");
    let c = rect.depth_std_comparison(&Point3::new(0.0, 0.0, 2.0)).expect("finite").expect("in front");
    assert_relative_eq!(c.original, c.rectified, max_relative = 0.02);
    let off = rect.depth_std_comparison(&Point3::new(0.25, 0.15, 2.0)).expect("finite").expect("in front");
    assert!((off.original - off.rectified).abs() / off.original > 1e-3, "{off:?}");
    assert!(pair.rectify().is_ok() && parallel().rectify().is_ok());
}

//! Projection and triangulation round trips, and the methods agreeing with each other.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use stereo_geom::imss_core::Pose;
use stereo_geom::imss_core::nalgebra::{Point3, Rotation3, Vector2};
use stereo_geom::{StereoPair, triangulate_dlt, triangulate_dlt_svd};

use crate::fixtures::*;

fn general() -> StereoPair {
    let cam = camera();
    let l: Pose<stereo_geom::imss_core::Rig, stereo_geom::imss_core::Left> =
        Pose::from_centre(Rotation3::from_euler_angles(0.02, 0.08, 0.01), Point3::new(-0.15, 0.0, 0.0)).expect("pose");
    let r: Pose<stereo_geom::imss_core::Rig, stereo_geom::imss_core::Right> =
        Pose::from_centre(Rotation3::from_euler_angles(-0.01, -0.07, 0.0), Point3::new(0.15, 0.02, 0.01))
            .expect("pose");
    StereoPair::general(cam, cam, l, r).expect("pair")
}

proptest! {
    #[test]
    fn every_method_inverts_projection(x in -0.3..0.3f64, y in -0.2..0.2f64, z in 0.8..6.0f64) {
        let p = Point3::new(x, y, z);
        for pair in [parallel(), unequal(), shifted(), convergent(), general()] {
            let s = pair.project(&p).expect("finite").expect("in front");
            // Relative tolerance: the normal equations square the conditioning (~Z/b).
            let tol = 1e-9 * z * z;
            for q in [
                pair.triangulate(&s).expect("finite"),
                pair.triangulate_linear(&s).expect("finite"),
                pair.triangulate_midpoint(&s).expect("finite"),
            ] {
                let q = q.expect("a point");
                prop_assert!((q - p).norm() < tol, "{:?}: {} vs {}", pair.configuration(), q, p);
            }
        }
    }

    #[test]
    fn epipolar_constraint_holds_for_parallel_pairs(x in -0.3..0.3f64, y in -0.2..0.2f64, z in 0.8..6.0f64) {
        // A parallel (or sensor-shifted) pair needs no rectification: both images share a row.
        for pair in [parallel(), shifted()] {
            let s = pair.project(&Point3::new(x, y, z)).expect("finite").expect("in front");
            prop_assert!((s.left.v - s.right.v).abs() < 1e-15);
        }
    }
}

#[test]
fn sensor_shifted_depth_formula_is_exact() {
    // Z = f b / (d' + 2h) with d' the sensor-centred disparity.
    let pair = shifted();
    let (f, b, h) = (8e-3, 0.1, pair.sensor_shift());
    let mut rng = ChaCha12Rng::seed_from_u64(3);
    for _ in 0..1000 {
        let p = Point3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.1..0.1), rng.random_range(0.5..4.0));
        let s = pair.project(&p).expect("finite").expect("in front");
        let d_sensor = (s.left.u - h) - (s.right.u + h);
        let z = f * b / (d_sensor + 2.0 * h);
        assert!((z - p.z).abs() < 1e-12 * p.z, "{z} vs {}", p.z);
    }
}

#[test]
fn dlt_forms_agree_with_each_other_and_with_pixels() {
    let pair = general();
    let (pl, pr) = pair.projection_matrices();
    let mut rng = ChaCha12Rng::seed_from_u64(11);
    for _ in 0..500 {
        let p = Point3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2), rng.random_range(1.0..5.0));
        let to_px = |m: &stereo_geom::nalgebra::Matrix3x4<f64>| {
            let h = m * p.to_homogeneous();
            Vector2::new(h.x / h.z, h.y / h.z)
        };
        let (x1, x2) = (to_px(&pl), to_px(&pr));
        let a = triangulate_dlt(&pl, &pr, &x1, &x2).expect("point");
        let b = triangulate_dlt_svd(&pl, &pr, &x1, &x2).expect("point");
        assert!((a - p).norm() < 1e-8 && (b - p).norm() < 1e-8, "{a} {b} {p}");
        // Pixel projection agrees with the metric image coordinates.
        let s = pair.project(&p).expect("finite").expect("in front");
        let px = pair.left().to_pixel(s.left);
        assert!((px.col - x1.x).abs() < 1e-9 && (px.row - x1.y).abs() < 1e-9);
    }
}

#[test]
fn noisy_dlt_forms_are_equally_accurate() {
    // With 0.5 px noise the two linear forms weigh the algebraic residuals differently, so
    // their estimates differ, but neither is systematically worse.
    let pair = general();
    let (pl, pr) = pair.projection_matrices();
    let mut rng = ChaCha12Rng::seed_from_u64(5);
    let (mut se_a, mut se_b) = (0.0, 0.0);
    for _ in 0..2000 {
        let p = Point3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2), rng.random_range(1.0..5.0));
        let noisy = |m: &stereo_geom::nalgebra::Matrix3x4<f64>, rng: &mut ChaCha12Rng| {
            let h = m * p.to_homogeneous();
            Vector2::new(h.x / h.z + rng.random_range(-0.5..0.5), h.y / h.z + rng.random_range(-0.5..0.5))
        };
        let (x1, x2) = (noisy(&pl, &mut rng), noisy(&pr, &mut rng));
        se_a += (triangulate_dlt(&pl, &pr, &x1, &x2).expect("point") - p).norm_squared();
        se_b += (triangulate_dlt_svd(&pl, &pr, &x1, &x2).expect("point") - p).norm_squared();
    }
    let ratio = (se_a / se_b).sqrt();
    assert!((0.9..1.1).contains(&ratio), "RMS error ratio {ratio}");
}

#[test]
fn batch_equals_single() {
    let pair = parallel();
    let mut rng = ChaCha12Rng::seed_from_u64(1);
    let obs: Vec<_> = (0..100)
        .map(|_| {
            let p = Point3::new(rng.random_range(-0.2..0.2), 0.0, rng.random_range(1.0..3.0));
            pair.project(&p).expect("finite").expect("in front")
        })
        .collect();
    let batch = pair.triangulate_batch(&obs).expect("finite");
    for (s, b) in obs.iter().zip(batch) {
        assert_eq!(pair.triangulate(s).expect("finite"), b);
    }
}

#[test]
fn public_types_are_send_sync() {
    fn check<T: Send + Sync + Unpin>() {}
    check::<StereoPair>();
    check::<stereo_geom::Rectification>();
    check::<stereo_geom::UncertaintyMap>();
    check::<stereo_geom::Error>();
}

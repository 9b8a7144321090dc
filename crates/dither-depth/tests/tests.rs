//! Integration tests of `dither-depth`: the dither designs, the combination, rendering and
//! detection, and bad input.

use approx::assert_relative_eq;
use dither_depth::imss_core::{GrayImage, ImagePoint, Intrinsics};
use dither_depth::nalgebra::Point3;
use dither_depth::stereo_geom::{StereoPair, StereoPoint};
use dither_depth::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

fn pair() -> StereoPair {
    StereoPair::parallel(Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid"), 0.1).expect("valid")
}

#[test]
fn four_pairs_halve_the_error_at_point_level() {
    let p = pair();
    let d = Dither::new(p, DitherPlan::four_pairs(), Actuation::SensorShift).expect("valid");
    let mut rng = ChaCha12Rng::seed_from_u64(1);
    let (mut sp, mut sd) = (0.0, 0.0);
    for _ in 0..4000 {
        let q = Point3::new(rng.random_range(-0.2..0.2), 0.0, rng.random_range(1.8..2.2));
        let plain = p
            .triangulate(&p.pixel_centres(&p.quantise(&q).expect("finite").expect("seen")))
            .expect("finite")
            .expect("in front");
        let est = d.estimate_point(&q).expect("seen").estimate;
        sp += (plain.z - q.z).powi(2);
        sd += (est.depth() - q.z).powi(2);
        // The set-membership interval always contains the truth.
        let [lo, hi] = est.interval.expect("consistent without noise");
        assert!(lo <= q.z + 1e-12 && q.z <= hi + 1e-12, "{lo} {} {hi}", q.z);
    }
    let gain = (sp / sd).sqrt();
    assert!(gain > 1.85 && gain < 2.15, "gain {gain}");
}

#[test]
fn camera_translation_matches_sensor_shift() {
    let p = pair();
    let t = Dither::new(p, DitherPlan::four_pairs(), Actuation::CameraTranslation).expect("valid");
    let s = Dither::new(p, DitherPlan::four_pairs(), Actuation::SensorShift).expect("valid");
    let mut rng = ChaCha12Rng::seed_from_u64(2);
    let (mut st, mut ss) = (0.0, 0.0);
    for _ in 0..2000 {
        let q = Point3::new(rng.random_range(-0.2..0.2), 0.0, rng.random_range(1.8..2.2));
        st += (t.estimate_point(&q).expect("seen").estimate.depth() - q.z).powi(2);
        ss += (s.estimate_point(&q).expect("seen").estimate.depth() - q.z).powi(2);
    }
    assert_relative_eq!((st / ss).sqrt(), 1.0, max_relative = 0.15);
    // The camera moves by Δ = p Z0 / (2 f) for half a pixel.
    let caps = t.captures(2.0).expect("valid");
    let moved = caps.iter().map(|c| (c.pair.left_centre().x - p.left_centre().x).abs()).fold(0.0, f64::max);
    assert_relative_eq!(moved, 6e-6 * 2.0 / (2.0 * 8e-3), epsilon = 1e-15);
}

#[test]
fn predicted_sigma_halves() {
    let p = pair();
    let d = Dither::new(p, DitherPlan::four_pairs(), Actuation::SensorShift).expect("valid");
    let q = Point3::new(0.01, 0.0, 3.0);
    let est = d.estimate_point(&q).expect("seen").estimate;
    assert_relative_eq!(
        est.sigma_z,
        0.5 * p.depth_std(&est.point).expect("finite").expect("in front"),
        max_relative = 1e-9
    );
    assert_eq!(DitherPlan::effective_step(DitherPlan::stages(4).expect("valid").left()), 0.25);
    assert_eq!(DitherPlan::effective_step(&[0.0, 0.0]), 1.0);
}

#[test]
fn rendering_integrates_the_flux_and_detection_finds_the_centroid() {
    let p = pair();
    let cam = p.left();
    let m = Marker { position: Point3::new(0.0123, -0.004, 2.0), radius: 2e-3, flux: 50_000.0 };
    let img = render(cam, &p.rig_to_left().retag(), &[m], &SensorNoise::none(), &mut ChaCha12Rng::seed_from_u64(0))
        .expect("valid");
    let total: f64 = img.pixels().iter().sum();
    assert_relative_eq!(total, 50_000.0, max_relative = 1e-4);
    let dets = detect(&img, 0.0, 10.0, 6, f64::INFINITY).expect("valid");
    assert_eq!(dets.len(), 1);
    let pc = p.rig_to_left().transform(&m.position);
    let want = cam.to_pixel(ImagePoint::new(8e-3 * pc.x / pc.z, 8e-3 * pc.y / pc.z));
    assert!(
        (dets[0].position.col - want.col).abs() < 0.01 && (dets[0].position.row - want.row).abs() < 0.01,
        "{:?} vs {want:?}",
        dets[0]
    );
}

mod bad_input {
    use super::*;

    #[test]
    fn plans_and_shifts() {
        assert!(matches!(DitherPlan::new(0, 2), Err(Error::ZeroStages)));
        assert!(matches!(DitherPlan::stages(0), Err(Error::ZeroStages)));
        assert!(matches!(DitherPlan::with_offsets(&[0.0, 1.0], &[0.0]), Err(Error::NotSubPixel { .. })));
        assert!(matches!(DitherPlan::with_offsets(&[-0.1], &[0.0]), Err(Error::NotSubPixel { .. })));
        assert!(matches!(DitherPlan::with_offsets(&[], &[0.0]), Err(Error::ZeroStages)));
        assert!(DitherPlan::with_offsets(&[f64::NAN], &[0.0]).is_err());
    }

    #[test]
    fn rough_depth_and_observations() {
        let d = Dither::new(pair(), DitherPlan::four_pairs(), Actuation::CameraTranslation).expect("valid");
        assert!(matches!(d.captures(-1.0), Err(Error::DepthOutOfRange { .. })));
        assert!(matches!(d.captures(0.05), Err(Error::DepthOutOfRange { .. })), "before the overlap starts");
        assert!(d.captures(f64::NAN).is_err());
        let caps = d.captures(2.0).expect("valid");
        let o = StereoPoint { left: ImagePoint::new(1e-4, 0.0), right: ImagePoint::new(-1e-4, 0.0) };
        assert!(matches!(d.combine(&caps, &[o; 3]), Err(Error::ObservationCount { expected: 4, found: 3 })));
        let bad = StereoPoint { left: ImagePoint::new(f64::NAN, 0.0), right: ImagePoint::new(0.0, 0.0) };
        assert!(d.combine(&caps, &[bad; 4]).is_err());
        let convergent =
            StereoPair::convergent_fixation(Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid"), 0.1, 2.0)
                .expect("valid");
        assert!(Dither::new(convergent, DitherPlan::four_pairs(), Actuation::SensorShift).is_err());
        assert!(d.estimate_point(&Point3::new(0.0, 0.0, -2.0)).is_err(), "not seen");
    }

    #[test]
    fn empty_and_saturated_images() {
        assert!(GrayImage::new(0, 10, vec![]).is_err(), "an empty image");
        assert!(GrayImage::new(2, 2, vec![0.0; 3]).is_err(), "a pixel short");
        let full = GrayImage::new(4, 4, vec![100.0; 16]).expect("valid");
        assert!(matches!(detect(&full, 0.0, 1.0, 1, 100.0), Err(Error::Saturated)));
        let dark = GrayImage::new(4, 4, vec![0.0; 16]).expect("valid");
        assert!(detect(&dark, 0.0, 1.0, 1, 100.0).expect("valid").is_empty());
        assert!(detect(&dark, 0.0, 0.0, 1, 100.0).is_err(), "threshold must be positive");
        let p = pair();
        let m = Marker { position: Point3::new(0.0, 0.0, 2.0), radius: -1.0, flux: 1.0 };
        assert!(
            render(p.left(), &p.rig_to_left().retag(), &[m], &SensorNoise::none(), &mut ChaCha12Rng::seed_from_u64(0))
                .is_err()
        );
    }
}

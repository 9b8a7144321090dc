//! Every rejected input gives a typed error or `None`, never a panic.

use stereo_geom::imss_core::nalgebra::{Point3, Rotation3};
use stereo_geom::imss_core::{self, ImagePoint, Intrinsics, Pose};
use stereo_geom::{Aabb, Axis, Error, StereoPair, StereoPoint};

use crate::fixtures::*;

fn core_err(e: Error) -> imss_core::Error {
    match e {
        Error::Core(c) => c,
        other => panic!("expected a core error, got {other:?}"),
    }
}

#[test]
fn bad_camera_values_are_rejected() {
    for f in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(Intrinsics::new(f, 6e-6, 640, 480).is_err(), "focal length {f}");
        assert!(Intrinsics::new(8e-3, f, 640, 480).is_err(), "pixel pitch {f}");
    }
    assert!(matches!(Intrinsics::new(8e-3, 6e-6, 0, 480), Err(imss_core::Error::NonPositive { field: "width", .. })));
    assert!(matches!(Intrinsics::new(8e-3, 6e-6, 640, 0), Err(imss_core::Error::NonPositive { field: "height", .. })));
    assert!(camera().with_sensor_shift(1.0, 0.0).is_err(), "shift beyond the sensor");
}

#[test]
fn bad_baselines_are_rejected() {
    for b in [0.0, -0.1, f64::NAN, f64::NEG_INFINITY] {
        let e = core_err(StereoPair::parallel(camera(), b).unwrap_err());
        assert!(matches!(
            e,
            imss_core::Error::NonPositive { field: "baseline", .. }
                | imss_core::Error::NonFinite { field: "baseline", .. }
        ));
        assert!(StereoPair::convergent_fixation(camera(), b, 2.0).is_err());
        assert!(StereoPair::sensor_shifted_at(camera(), b, 2.0).is_err());
    }
    let p: Pose<imss_core::Rig, imss_core::Camera> =
        Pose::from_centre(Rotation3::identity(), Point3::origin()).expect("pose");
    assert!(matches!(StereoPair::general(camera(), camera(), p.retag(), p.retag()), Err(Error::ZeroBaseline { .. })));
}

#[test]
fn diverging_vergence_is_rejected() {
    assert!(matches!(StereoPair::convergent(camera(), camera(), 0.3, -0.1, -0.1), Err(Error::BadVergence { .. })));
    assert!(matches!(StereoPair::convergent(camera(), camera(), 0.3, 1.6, 0.0), Err(Error::BadVergence { .. })));
    assert!(matches!(StereoPair::sensor_shifted(camera(), 0.1, -1e-4), Err(Error::BadVergence { .. })));
    assert!(StereoPair::convergent(camera(), camera(), 0.3, f64::NAN, 0.1).is_err());
    assert!(StereoPair::convergent_fixation(camera(), 0.3, 0.0).is_err());
    // Parallel axes (θ_l + θ_r = 0) are allowed.
    assert!(StereoPair::convergent(camera(), camera(), 0.3, 0.1, -0.1).is_ok());
}

#[test]
fn points_behind_or_off_the_sensor_have_no_answer() {
    let pair = parallel();
    assert_eq!(pair.project(&Point3::new(0.0, 0.0, -1.0)).expect("finite"), None);
    assert_eq!(pair.quantise(&Point3::new(0.0, 0.0, -1.0)).expect("finite"), None);
    assert_eq!(pair.quantise(&Point3::new(50.0, 0.0, 1.0)).expect("finite"), None, "off the sensor");
    assert_eq!(pair.depth_std(&Point3::new(0.0, 0.0, -2.0)).expect("finite"), None);
    assert_eq!(pair.quantisation_cell(&Point3::new(50.0, 0.0, 1.0)).expect("finite"), None);
    assert_eq!(pair.depth_interval(&Point3::new(0.0, 0.0, -2.0)).expect("finite"), None);
}

#[test]
fn nan_coordinates_are_errors() {
    let pair = parallel();
    for p in [Point3::new(f64::NAN, 0.0, 1.0), Point3::new(0.0, f64::INFINITY, 1.0)] {
        assert!(pair.project(&p).is_err());
        assert!(pair.quantise(&p).is_err());
        assert!(pair.depth_std(&p).is_err());
        assert!(pair.depth_interval(&p).is_err());
        assert!(pair.quantisation_cell(&p).is_err());
    }
    let bad = StereoPoint { left: ImagePoint::new(f64::NAN, 0.0), right: ImagePoint::new(0.0, 0.0) };
    assert!(pair.triangulate(&bad).is_err());
    assert!(pair.triangulate_linear(&bad).is_err());
    assert!(pair.triangulate_midpoint(&bad).is_err());
    assert!(pair.triangulate_batch(&[bad]).is_err());
    assert!(pair.iso_disparity_at(f64::NAN).is_err());
    // Intrinsics::quantise of NaN is None rather than a bogus pixel.
    assert_eq!(camera().quantise(ImagePoint::new(f64::NAN, 0.0)), None);
}

#[test]
fn zero_or_negative_disparity_has_no_point() {
    let pair = parallel();
    let s = |d: f64| StereoPoint { left: ImagePoint::new(d / 2.0, 0.0), right: ImagePoint::new(-d / 2.0, 0.0) };
    assert_eq!(pair.triangulate(&s(0.0)).expect("finite"), None);
    assert_eq!(pair.triangulate(&s(-1e-5)).expect("finite"), None);
    assert_eq!(pair.triangulate_midpoint(&s(0.0)).expect("finite"), None, "parallel rays");
}

#[test]
fn unsupported_closed_forms_say_what_to_use() {
    let cam = camera();
    let l: Pose<imss_core::Rig, imss_core::Left> =
        Pose::from_centre(Rotation3::from_euler_angles(0.0, 0.1, 0.02), Point3::new(-0.1, 0.0, 0.0)).expect("pose");
    let r: Pose<imss_core::Rig, imss_core::Right> =
        Pose::from_centre(Rotation3::from_euler_angles(0.01, -0.1, 0.0), Point3::new(0.1, 0.01, 0.0)).expect("pose");
    let general = StereoPair::general(cam, cam, l, r).expect("pair");
    assert!(matches!(general.iso_disparity(1), Err(Error::Unsupported { .. })));
    // The numerical path still answers.
    assert!(general.depth_interval(&Point3::new(0.0, 0.0, 2.0)).expect("finite").is_some());
    let other_pitch = Intrinsics::new(8e-3, 5e-6, 640, 480).expect("camera");
    let mixed = StereoPair::parallel_unequal(cam, other_pitch, 0.1).expect("pair");
    assert!(matches!(mixed.iso_disparity(3), Err(Error::Unsupported { .. })));
    assert!(matches!(parallel().iso_disparity(0), Err(Error::Unsupported { .. })), "Z_0 is at infinity");
}

#[test]
fn bad_grids_are_rejected() {
    assert!(matches!(Axis::new("x", 0.0, 1.0, 0), Err(Error::BadGrid { .. })));
    assert!(matches!(Axis::new("x", 1.0, 0.0, 3), Err(Error::BadGrid { .. })));
    assert!(Axis::new("x", f64::NAN, 1.0, 3).is_err());
    assert!(Aabb::new(Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 1.0)).is_err());
    let pair = parallel();
    assert!(pair.common_fov_area(0.0).is_err());
    assert!(pair.common_fov_width(-1.0).is_err());
    assert!(pair.triangulation_covariance(&Point3::new(0.0, 0.0, 1.0), -1.0, 0.0).is_err());
}

#[test]
fn malformed_serialised_cameras_are_errors() {
    let good = serde_json::to_string(&camera()).expect("serialise");
    let back: Intrinsics = serde_json::from_str(&good).expect("round trip");
    assert_eq!(back, camera());
    for bad in [
        r#"{"focal_length": -0.008, "pixel_pitch": 6e-6, "width": 640, "height": 480}"#,
        r#"{"focal_length": 0.008, "pixel_pitch": 0.0, "width": 640, "height": 480}"#,
        r#"{"focal_length": 0.008, "pixel_pitch": 6e-6, "width": 640}"#,
        r#"{"focal_length": 0.008, "pixel_pitch": 6e-6, "width": 640, "height": 480, "zoom": 2}"#,
    ] {
        assert!(serde_json::from_str::<Intrinsics>(bad).is_err(), "{bad}");
    }
    let pair = convergent();
    let json = serde_json::to_string(&pair).expect("serialise");
    let back: StereoPair = serde_json::from_str(&json).expect("round trip");
    assert!((back.baseline() - pair.baseline()).abs() < 1e-15);
}

#[test]
fn malformed_serialised_pairs_are_errors() {
    let cam = serde_json::to_string(&camera()).expect("serialise");
    for bad in [
        format!(r#"{{"configuration": "parallel", "left": {cam}, "right": {cam}, "baseline": -0.1}}"#),
        format!(
            r#"{{"configuration": "convergent", "left": {cam}, "right": {cam}, "baseline": 0.3, "theta_l": -0.2, "theta_r": 0.0}}"#
        ),
        format!(r#"{{"configuration": "wobbly", "left": {cam}, "right": {cam}, "baseline": 0.3}}"#),
        format!(r#"{{"configuration": "parallel", "left": {cam}, "baseline": 0.3}}"#),
    ] {
        assert!(serde_json::from_str::<StereoPair>(&bad).is_err(), "{bad}");
    }
}

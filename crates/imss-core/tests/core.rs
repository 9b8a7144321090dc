//! Integration tests of `imss-core`: invariants of the shared types and rejection of bad input.

use approx::assert_relative_eq;
use imss_core::nalgebra::{Matrix2, Matrix3, Point3, Rotation3, SMatrix, Vector2, Vector3};
use imss_core::{
    Aabb, Camera, Error, Gaussian, GrayImage, GroundTruth, Identity, ImagePoint, Intrinsics, LinearMeasurement,
    MeasurementModel, MotionModel, PixelIndex, Pose, PositionMeasurement, ReaderId, Rig, RssReading, SensorId, TagId,
    TargetId, TruthStep, TruthTarget, World,
};
use proptest::prelude::*;

proptest! {
    #[test]
    fn pose_inverse_and_composition(rx in -3.0..3.0f64, ry in -3.0..3.0f64, rz in -3.0..3.0f64,
                                    tx in -5.0..5.0f64, px in -5.0..5.0f64, pz in -5.0..5.0f64) {
        let a: Pose<World, Rig> = Pose::new(Rotation3::new(Vector3::new(rx, ry, rz)), Vector3::new(tx, 1.0, -2.0)).expect("finite");
        let b: Pose<Rig, Camera> = Pose::new(Rotation3::new(Vector3::new(rz, rx, 0.3)), Vector3::new(0.1, tx, 0.5)).expect("finite");
        let p = Point3::new(px, 0.5, pz);
        let ab = b * a;
        prop_assert!((ab.transform(&p) - b.transform(&a.transform(&p))).norm() < 1e-9);
        prop_assert!((a.inverse().transform(&a.transform(&p)) - p).norm() < 1e-9);
        // Serialisation keeps the pose.
        let back: Pose<World, Rig> = serde_json::from_str(&serde_json::to_string(&a).expect("ser")).expect("de");
        prop_assert!((back.transform(&p) - a.transform(&p)).norm() < 1e-9);
    }

    #[test]
    fn pixel_round_trip(u in -1.9e-3..1.9e-3f64, v in -1.4e-3..1.4e-3f64, h in -1e-3..1e-3f64) {
        let cam = Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid").with_sensor_shift(h, 0.0).expect("valid");
        let q = ImagePoint::new(u + h, v);
        let back = cam.to_image(cam.to_pixel(q));
        prop_assert!((back.u - q.u).abs() < 1e-15 && (back.v - q.v).abs() < 1e-15);
        let px = cam.quantise(q).expect("on the sensor");
        let c = cam.pixel_centre(px);
        // The centre is within half a pixel on each axis.
        prop_assert!((c.u - q.u).abs() <= 3e-6 + 1e-15 && (c.v - q.v).abs() <= 3e-6 + 1e-15);
    }
}

proptest! {
    /// `on_sensor` decides as `quantise` does, near the sensor's edges too.
    #[test]
    fn on_sensor_is_quantise_is_some(u in -2.2e-3..2.2e-3f64, v in -1.7e-3..1.7e-3f64, h in -1e-3..1e-3f64) {
        let cam = Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid").with_sensor_shift(h, 0.0).expect("valid");
        let q = ImagePoint::new(u, v);
        prop_assert_eq!(cam.on_sensor(q), cam.quantise(q).is_some());
    }
}

#[test]
fn on_sensor_at_the_edges() {
    let cam = Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid");
    // The edges in continuous pixel coordinates, and points a nanopixel either side of them.
    for (col, row) in [(-0.5, 0.0), (639.5, 0.0), (0.0, -0.5), (0.0, 479.5), (319.5, 239.5)] {
        for (dc, dr) in [(0.0, 0.0), (-1e-9, 0.0), (1e-9, 0.0), (0.0, -1e-9), (0.0, 1e-9)] {
            let q = cam.to_image(imss_core::PixelPoint { col: col + dc, row: row + dr });
            assert_eq!(cam.on_sensor(q), cam.quantise(q).is_some(), "at ({}, {})", col + dc, row + dr);
        }
    }
    assert!(cam.on_sensor(ImagePoint::new(-1.92e-3, -1.44e-3)));
    assert!(!cam.on_sensor(ImagePoint::new(1.92e-3, 0.0)), "the right edge belongs to no pixel");
    assert!(!cam.on_sensor(ImagePoint::new(f64::NAN, 0.0)));
    assert!(!cam.on_sensor(ImagePoint::new(0.0, f64::INFINITY)));
}

#[test]
fn pose_from_centre_puts_the_centre_at_the_origin() {
    let c = Point3::new(1.0, 2.0, 3.0);
    let pose: Pose<World, Camera> = Pose::from_centre(Rotation3::from_euler_angles(0.1, 0.2, 0.3), c).expect("finite");
    assert!(pose.transform(&c).coords.norm() < 1e-12);
    assert!((pose.origin_of_target() - c).norm() < 1e-12);
    assert!(Pose::<World, Camera>::from_centre(Rotation3::identity(), Point3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert!(Pose::<World, Camera>::new(Rotation3::identity(), Vector3::new(0.0, f64::INFINITY, 0.0)).is_err());
    let bad = r#"{"rotation": [0.0, 0.0], "translation": [0.0, 0.0, 0.0]}"#;
    assert!(serde_json::from_str::<Pose<World, Camera>>(bad).is_err());
}

#[test]
fn intrinsics_describe_the_sensor() {
    let cam = Intrinsics::new(8e-3, 6e-6, 640, 480).expect("valid");
    assert_relative_eq!(cam.sensor_width(), 3.84e-3, epsilon = 1e-15);
    assert_relative_eq!(cam.horizontal_fov(), 2.0 * (1.92f64 / 8.0).atan(), epsilon = 1e-15);
    let k = cam.k_matrix();
    assert_relative_eq!(k[(0, 2)], 319.5);
    assert_eq!(cam.quantise(ImagePoint::new(-1.92e-3, -1.44e-3)), Some(PixelIndex { col: 0, row: 0 }));
    assert_eq!(cam.quantise(ImagePoint::new(1.92e-3, 0.0)), None, "the right edge belongs to no pixel");
    let shifted = cam.with_sensor_shift(6e-4, 0.0).expect("valid");
    assert_relative_eq!(shifted.principal_point().col, 219.5, epsilon = 1e-9);
    assert_eq!(shifted.quantise(ImagePoint::new(6e-4, 0.0)).map(|p| p.col), Some(320));
}

#[test]
fn gaussian_validation() {
    let ok = Gaussian::new(Vector2::new(1.0, 0.0), Matrix2::new(2.0, 0.5, 0.5, 1.0)).expect("valid");
    assert_relative_eq!(
        ok.pdf(&Vector2::new(1.0, 0.0)),
        1.0 / (2.0 * std::f64::consts::PI * 1.75f64.sqrt()),
        epsilon = 1e-12
    );
    assert!(matches!(
        Gaussian::new(Vector2::zeros(), Matrix2::new(1.0, 0.5, 0.4, 1.0)),
        Err(Error::NotSymmetric { .. })
    ));
    assert!(matches!(
        Gaussian::new(Vector2::zeros(), Matrix2::new(1.0, 2.0, 2.0, 1.0)),
        Err(Error::NotPositiveDefinite { .. })
    ));
    assert!(matches!(Gaussian::new(Vector2::new(f64::NAN, 0.0), Matrix2::identity()), Err(Error::NonFinite { .. })));
    assert!(matches!(
        Gaussian::new(Vector2::zeros(), Matrix2::new(f64::INFINITY, 0.0, 0.0, 1.0)),
        Err(Error::NonFinite { .. })
    ));
    let json = r#"{"mean": [0.0, 0.0], "cov": [1.0, 0.0, 0.0, -1.0]}"#;
    assert!(serde_json::from_str::<Gaussian<2>>(json).is_err(), "indefinite covariance in a file");
    let round: Gaussian<2> = serde_json::from_str(&serde_json::to_string(&ok).expect("ser")).expect("de");
    assert_eq!(round, ok);
}

#[test]
fn measurements_validate() {
    assert!(PositionMeasurement::from_parts(f64::NAN, SensorId(0), Vector3::zeros(), Matrix3::identity()).is_err());
    assert!(PositionMeasurement::from_parts(0.0, SensorId(0), Vector3::zeros(), Matrix3::zeros()).is_err());
    let m = PositionMeasurement::from_parts(1.5, SensorId(2), Vector3::new(1.0, 2.0, 3.0), Matrix3::identity() * 0.01)
        .expect("valid");
    assert_eq!(m.sensor(), SensorId(2));
    assert_eq!(m.tag(), None);
    let fix = PositionMeasurement::from_parts(0.5, SensorId(9), Vector2::new(1.0, 2.0), Matrix2::identity() * 0.04)
        .expect("valid")
        .with_tag(TagId(4));
    let json = serde_json::to_string(&fix).expect("ser");
    assert_eq!(serde_json::from_str::<PositionMeasurement<2>>(&json).expect("de"), fix);
    let untagged = json.replace(r#","tag":4"#, "");
    assert_eq!(serde_json::from_str::<PositionMeasurement<2>>(&untagged).expect("de").tag(), None);
    let singular = json.replace("0.04", "0.0");
    assert!(serde_json::from_str::<PositionMeasurement<2>>(&singular).is_err(), "singular covariance in a file");
    // The height channel: checked, carried through a file, absent from a fix without one.
    assert_eq!(fix.height(), None);
    assert!(fix.with_height(f64::NAN, 0.01).is_err());
    assert!(fix.with_height(1.0, 0.0).is_err(), "a zero variance");
    assert!(fix.with_height(1.0, f64::INFINITY).is_err());
    let seen = fix.with_height(1.1, 0.0025).expect("valid");
    assert_eq!(seen.height(), Some([1.1, 0.0025]));
    let json = serde_json::to_string(&seen).expect("ser");
    assert_eq!(serde_json::from_str::<PositionMeasurement<2>>(&json).expect("de"), seen);
    let flat = json.replace("0.0025", "-1.0");
    assert!(serde_json::from_str::<PositionMeasurement<2>>(&flat).is_err(), "a negative height variance in a file");
    assert!(RssReading::new(0.0, ReaderId(1), TagId(9), f64::NEG_INFINITY).is_err());
    let r = RssReading::new(0.0, ReaderId(1), TagId(9), -61.5).expect("valid");
    let back: RssReading = serde_json::from_str(&serde_json::to_string(&r).expect("ser")).expect("de");
    assert_eq!(back, r);
    assert!(serde_json::from_str::<RssReading>(r#"{"time": 0, "reader": 1, "tag": 2}"#).is_err(), "missing field");
}

#[test]
fn boxes_validate_and_occlude() {
    let p = Point3::new;
    assert!(Aabb::new(p(0.0, 0.0, 0.0), p(1.0, 0.0, 1.0)).is_err(), "a flat box");
    assert!(Aabb::new(p(0.0, f64::NAN, 0.0), p(1.0, 1.0, 1.0)).is_err());
    assert!(Aabb::new(p(2.0, 0.0, 0.0), p(1.0, 1.0, 1.0)).is_err(), "inverted corners");
    let b = Aabb::new(p(1.0, 1.0, 0.0), p(2.0, 2.0, 1.0)).expect("valid");
    assert_eq!(b.extent(), Vector3::new(1.0, 1.0, 1.0));
    assert!(b.contains(&p(1.5, 1.5, 0.5)) && !b.contains(&p(2.5, 1.5, 0.5)));
    assert!(b.blocks(&p(0.0, 1.5, 0.5), &p(3.0, 1.5, 0.5)), "through the box");
    assert!(!b.blocks(&p(0.0, 1.5, 1.5), &p(3.0, 1.5, 1.5)), "over it");
    assert!(!b.blocks(&p(0.0, 1.5, 0.5), &p(1.0, 1.5, 0.5)), "ending on its face");
    let json = serde_json::to_string(&b).expect("ser");
    assert_eq!(serde_json::from_str::<Aabb>(&json).expect("de"), b);
    let flat = r#"{"lo": [0, 0, 0], "hi": [1, 0, 1]}"#;
    let e = serde_json::from_str::<Aabb>(flat).expect_err("a flat box in a file");
    assert!(e.to_string().contains("box.extent"), "{e}");
}

#[test]
fn grey_images_validate() {
    assert!(matches!(GrayImage::new(0, 3, vec![]), Err(Error::Empty { .. })));
    assert!(matches!(
        GrayImage::new(2, 2, vec![0.0; 3]),
        Err(Error::DimensionMismatch { field: "pixels", expected: 4, found: 3 })
    ));
    assert!(matches!(GrayImage::new(1, 2, vec![0.0, f64::NAN]), Err(Error::NonFinite { .. })));
    assert!(GrayImage::new(usize::MAX, 2, vec![0.0]).is_err(), "a size that overflows");
    let img = GrayImage::from_fn(3, 2, |x, y| (x + 3 * y) as f64 * 100.0).expect("valid");
    assert_eq!((img.size(), img.at(2, 1)), ((3, 2), 500.0));
    assert_eq!(img.quantised().at(2, 1), 255.0, "clamped to 8 bits");
    let json = serde_json::to_string(&img).expect("ser");
    assert_eq!(serde_json::from_str::<GrayImage>(&json).expect("de"), img);
    assert!(serde_json::from_str::<GrayImage>(r#"{"width": 2, "height": 2, "pixels": [1, 2, 3]}"#).is_err());
}

#[test]
fn identities_are_labels_or_tags() {
    let (l, t) = (Identity::Label(7), Identity::Tag(TagId(7)));
    assert_ne!(l, t, "a label and a tag of the same number are different people");
    assert_eq!((l.tag(), t.tag()), (None, Some(TagId(7))));
    assert_eq!(serde_json::to_string(&[l, t]).expect("ser"), r#"[{"label":7},{"tag":7}]"#);
    assert_eq!(serde_json::from_str::<Identity>(r#"{"tag":2}"#).expect("de"), Identity::Tag(TagId(2)));
    assert!(serde_json::from_str::<Identity>(r#"{"name":2}"#).is_err());
    assert_eq!(format!("{l}, {t}"), "label 7, tag 7");
}

#[test]
fn ground_truth_validation() {
    let t = |id: u64| TruthTarget { id: TargetId(id), state: Vector2::new(0.0, 0.0) };
    assert!(GroundTruth::new(vec![TruthStep { time: 0.0, targets: vec![t(1), t(1)] }]).is_err(), "duplicate id");
    assert!(GroundTruth::<2>::new(vec![TruthStep { time: f64::NAN, targets: vec![] }]).is_err());
    let bad_state = TruthTarget { id: TargetId(1), state: Vector2::new(f64::NAN, 0.0) };
    assert!(GroundTruth::new(vec![TruthStep { time: 0.0, targets: vec![bad_state] }]).is_err());
    let steps = vec![TruthStep { time: 0.0, targets: vec![t(1)] }, TruthStep { time: 0.0, targets: vec![t(2)] }];
    assert!(matches!(GroundTruth::new(steps), Err(Error::NonMonotonicTime { index: 1, .. })));
    let json = r#"[{"time": 1.0, "targets": []}, {"time": 0.5, "targets": []}]"#;
    assert!(serde_json::from_str::<GroundTruth<2>>(json).is_err());
}

struct ConstantVelocity1d {
    q: f64,
}
impl MotionModel<2> for ConstantVelocity1d {
    fn transition(&self, dt: f64) -> SMatrix<f64, 2, 2> {
        Matrix2::new(1.0, dt, 0.0, 1.0)
    }
    fn process_noise(&self, dt: f64) -> SMatrix<f64, 2, 2> {
        let g = Vector2::new(dt * dt / 2.0, dt);
        g * g.transpose() * self.q
    }
}

#[test]
fn models_predict_as_kalman() {
    let m = ConstantVelocity1d { q: 0.5 };
    let g = Gaussian::new(Vector2::new(0.0, 1.0), Matrix2::identity()).expect("valid");
    let p = m.predict(&g, 2.0);
    assert_relative_eq!(p.mean()[0], 2.0);
    // F P Fᵀ + Q with F = [[1,2],[0,1]], g = (2, 2): [[5,2],[2,1]] + 0.5 [[4,4],[4,4]].
    assert_relative_eq!(*p.cov(), Matrix2::new(7.0, 4.0, 4.0, 3.0), epsilon = 1e-12);
    let h = LinearMeasurement::<2, 1>::new(SMatrix::<f64, 1, 2>::new(1.0, 0.0), SMatrix::<f64, 1, 1>::new(0.25))
        .expect("valid");
    let s = h.innovation(&p);
    assert_relative_eq!(s.cov()[(0, 0)], 7.25);
    assert!(
        LinearMeasurement::<2, 1>::new(SMatrix::<f64, 1, 2>::new(1.0, 0.0), SMatrix::<f64, 1, 1>::new(0.0)).is_err()
    );
}

//! Integration tests of `gmphd`: closed forms, invariants, metrics and bad input.
#![allow(non_snake_case)]

use approx::assert_relative_eq;
use gmphd::imss_core::{Gaussian, LinearMeasurement, MeasurementModel, SensorId};
use gmphd::nalgebra::{Matrix2, Matrix2x4, Matrix4, SMatrix, SVector, Vector2, Vector4};
use gmphd::*;
use proptest::prelude::*;

fn h2() -> Matrix2x4<f64> {
    Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

fn sensor(p_d: f64, clutter: f64, r: f64) -> Sensor<4, 2, LinearMeasurement<4, 2>> {
    Sensor::new(
        SensorId(0),
        LinearMeasurement::new(h2(), Matrix2::identity() * r).expect("valid"),
        p_d,
        Clutter::uniform(clutter, Vector2::new(-100.0, -100.0), Vector2::new(100.0, 100.0)).expect("valid"),
    )
    .expect("valid")
}

fn birth() -> Vec<(f64, Gaussian<4>)> {
    vec![(
        0.1,
        Gaussian::new(Vector4::zeros(), Matrix4::from_diagonal(&Vector4::new(100.0, 10.0, 100.0, 10.0)))
            .expect("valid"),
    )]
}

fn filter() -> GmPhd<4, ConstantVelocity<4>> {
    let motion = ConstantVelocity::new(ProcessNoise::DiscreteAcceleration(0.5)).expect("valid");
    GmPhd::new(GmPhdParams::default().check().expect("valid"), motion, birth()).expect("valid")
}

mod bad_input {
    use super::*;

    #[test]
    fn probabilities_and_thresholds_are_checked() {
        assert!(GmPhdParams::default().survival(-0.1).check().is_err());
        assert!(GmPhdParams::default().survival(f64::NAN).check().is_err());
        assert!(GmPhdParams::default().prune(2.0).check().is_err());
        assert!(GmPhdParams::default().merge(-1.0).check().is_err());
        assert!(GmPhdParams::default().cap(0).check().is_err());
        assert!(GmPhdParams::default().gate(Some(0.0)).check().is_err());
        assert!(GmPhdParams::default().confirm(0).check().is_err());
        let m = LinearMeasurement::new(h2(), Matrix2::identity()).expect("valid");
        let c = Clutter::uniform(1.0, Vector2::zeros(), Vector2::new(1.0, 1.0)).expect("valid");
        assert!(Sensor::new(SensorId(0), m, 1.2, c.clone()).is_err());
        assert!(Sensor::new(SensorId(0), m, -0.2, c).is_err());
    }

    #[test]
    fn negative_clutter_and_bad_regions_are_rejected() {
        assert!(Clutter::uniform(-1.0, Vector2::zeros(), Vector2::new(1.0, 1.0)).is_err());
        assert!(Clutter::uniform(1.0, Vector2::zeros(), Vector2::new(1.0, 0.0)).is_err());
        assert!(Clutter::uniform(f64::INFINITY, Vector2::zeros(), Vector2::new(1.0, 1.0)).is_err());
    }

    #[test]
    fn covariances_must_be_spd() {
        assert!(LinearMeasurement::new(h2(), Matrix2::new(1.0, 2.0, 2.0, 1.0)).is_err());
        assert!(Gaussian::new(Vector4::zeros(), Matrix4::zeros()).is_err());
        let bad_q = Matrix4::from_diagonal(&Vector4::new(1.0, -1.0, 1.0, 1.0));
        assert!(LinearMotion::new(Matrix4::identity(), bad_q).is_err());
        assert!(ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(-1.0)).is_err());
        assert!(ConstantVelocity::<3>::new(ProcessNoise::DiscreteAcceleration(1.0)).is_err(), "odd state size");
    }

    #[test]
    fn empty_birth_is_an_error_unless_births_come_from_measurements() {
        let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(1.0)).expect("valid");
        assert!(matches!(
            GmPhd::new(GmPhdParams::default().check().expect("valid"), motion, vec![]),
            Err(Error::EmptyBirth)
        ));
        let cfg = GmPhdParams::default().measurement_driven_birth(true).check().expect("valid");
        assert!(GmPhd::new(cfg, motion, vec![]).is_ok());
        let negative = vec![(-0.1, birth()[0].1)];
        assert!(GmPhd::new(GmPhdParams::default().check().expect("valid"), motion, negative).is_err());
    }

    #[test]
    fn time_must_increase_and_measurements_be_finite() {
        let mut f = filter();
        let s = sensor(0.9, 1.0, 1.0);
        f.step(1.0, &s, &[]).expect("first scan");
        assert!(matches!(f.step(1.0, &s, &[]), Err(Error::Core(gmphd::imss_core::Error::NonMonotonicTime { .. }))));
        assert!(f.step(0.5, &s, &[]).is_err());
        assert!(f.predict_to(f64::NAN).is_err());
        assert!(f.predict(-1.0).is_err());
        f.predict_to(2.0).expect("later");
        assert!(f.update(&s, &[Vector2::new(f64::NAN, 0.0)]).is_err());
    }

    #[test]
    fn scenario_files_name_the_bad_field() {
        let good = include_str!("data/tiny-scenario.json");
        let s = ScenarioFile::from_json(good).expect("valid");
        assert_eq!(s.steps.len(), 3);
        let cases = [
            (good.replace("\"p_d\": 0.9", "\"p_d\": 1.9"), "model.p_d"),
            (good.replace("\"clutter_rate\": 1.0", "\"clutter_rate\": -1.0"), "model.clutter_rate"),
            (good.replace("\"t\": 2.0", "\"t\": 0.5"), "steps[1].t"),
            (good.replace("\"z\": [1.0, 1.0]", "\"z\": [1.0]"), "steps[1].measurements[0].z"),
            (good.replace("\"merge\"", "\"merj\""), "unknown field `merj`"),
            (good.replace("\"P\": [[100, 0", "\"P\": [[-100, 0"), "model.birth[0].P"),
            (good.replace("\"R\": [[1.0, 0.0], [0.0, 1.0]]", "\"R\": [[1.0, 0.0]]"), "model.R"),
            (good.replace("\"p_s\": 0.99,", ""), "p_s"),
            (good.replace("\"dim_x\": 4", "\"dim_x\": \"four\""), "dim_x"),
        ];
        for (text, field) in cases {
            let err = ScenarioFile::from_json(&text).expect_err(field).to_string();
            assert!(err.contains(field), "{field}: {err}");
        }
        let empty_birth = good.replace(
            r#""birth": [{"w": 0.1, "m": [0, 0, 0, 0], "P": [[100, 0, 0, 0], [0, 10, 0, 0], [0, 0, 100, 0], [0, 0, 0, 10]]}]"#,
            r#""birth": []"#,
        );
        assert!(matches!(ScenarioFile::from_json(&empty_birth), Err(Error::EmptyBirth)));
        let bad_cov = good.replace("[0, 10, 0, 0], [0, 0, 100, 0]", "[0, -10, 0, 0], [0, 0, 100, 0]");
        // Caught when the file is read, not when the filter runs.
        let err = ScenarioFile::from_json(&bad_cov).expect_err("an indefinite birth covariance").to_string();
        assert!(err.contains("model.birth[0].P"), "{err}");
    }

    #[test]
    fn scenario_files_set_track_management_and_measurement_birth() {
        let good = include_str!("data/tiny-scenario.json");
        let filter = r#""extract_w": 0.5}"#;
        let managed = good.replace(
            filter,
            r#""extract_w": 0.5, "label_memory": 4, "confirm": 3, "confirm_within": 5,
               "deletion": {"rule": "m_of_n", "m": 2, "n": 4}}"#,
        );
        let p = ScenarioFile::from_json(&managed).expect("valid").params().expect("valid");
        assert_eq!((p.label_memory, p.confirm, p.confirm_within), (4, 3, Some(5)));
        assert_eq!(p.deletion, Deletion::MOfN { m: 2, n: 4 });
        let out = ScenarioFile::from_json(good).expect("valid");
        let mot = out.run(out.params().expect("valid")).expect("runs").summary.mot.expect("truth and ospa: scored");
        assert_eq!(mot.zero_distance, 10.0, "the OSPA cut-off by default");
        assert!((0.0..=1.0).contains(&mot.idf1) && mot.mota <= 1.0);
        // Measurement-driven birth with no static birth term.
        let adaptive = good.replace(
            r#""birth": [{"w": 0.1, "m": [0, 0, 0, 0], "P": [[100, 0, 0, 0], [0, 10, 0, 0], [0, 0, 100, 0], [0, 0, 0, 10]]}]"#,
            r#""birth": [], "birth_from_measurements": {"w": 0.2, "threshold": 0.5, "P": [[1, 0, 0, 0], [0, 4, 0, 0], [0, 0, 1, 0], [0, 0, 0, 4]]}"#,
        );
        let s = ScenarioFile::from_json(&adaptive).expect("valid");
        let out = s.run(s.params().expect("valid")).expect("runs");
        assert!(out.steps[0].estimates.is_empty(), "births come from the first scan's measurements");
        assert!(!out.steps[2].estimates.is_empty(), "and become tracks: {:?}", out.steps[2]);
        for (text, field) in [
            (adaptive.replace(r#""w": 0.2"#, r#""w": 1.2"#), "model.birth_from_measurements.w"),
            (adaptive.replace(r#""P": [[1, 0, 0, 0]"#, r#""P": [[-1, 0, 0, 0]"#), "model.birth_from_measurements.P"),
            (managed.replace(r#""m": 2, "n": 4"#, r#""m": 5, "n": 4"#), "model.filter.deletion.n"),
            (managed.replace(r#""rule": "m_of_n""#, r#""rule": "never""#), "deletion"),
            (
                good.replace(r#""position_idx": [0, 2]}"#, r#""position_idx": [0, 2]}, "mot": {"zero_distance": 0}"#),
                "model.mot.zero_distance",
            ),
        ] {
            let err = ScenarioFile::from_json(&text).and_then(|s| s.params()).expect_err(field).to_string();
            assert!(err.contains(field), "{field}: {err}");
        }
    }
}

mod filter {
    use super::*;

    #[test]
    fn one_detection_without_clutter_is_a_kalman_update() {
        // With p_D = 1, a clutter intensity far below the likelihood and one component, the
        // updated component is the Kalman posterior and carries all the weight.
        let mut f = filter();
        let s = sensor(1.0, 1e-9, 2.0);
        f.predict_to(0.0).expect("clock");
        let z = Vector2::new(3.0, -4.0);
        f.update(&s, &[z]).expect("update");
        let (m0, P0) = (*birth()[0].1.mean(), *birth()[0].1.cov());
        let H = h2();
        let R = Matrix2::identity() * 2.0;
        let S = H * P0 * H.transpose() + R;
        let K = P0 * H.transpose() * S.try_inverse().expect("invertible");
        let m = m0 + K * (z - H * m0);
        let P = (Matrix4::identity() - K * H) * P0;
        let c = &f.components()[0];
        assert_relative_eq!(c.mean, m, epsilon = 1e-12);
        assert_relative_eq!(c.cov, P, epsilon = 1e-9);
        assert_relative_eq!(c.weight, 1.0, epsilon = 1e-6);
        assert_eq!(f.components().len(), 1, "p_D = 1 leaves no missed-detection term");
    }

    #[test]
    fn tracks_one_target_and_keeps_its_label_through_misses() {
        let mut f = filter();
        let s = sensor(0.9, 0.5, 1.0);
        let mut labels = std::collections::BTreeSet::new();
        for k in 0..60 {
            let t = k as f64;
            let truth = Vector2::new(-30.0 + t, 10.0 - 0.5 * t);
            // Missed every 7th scan, and twice in a row at 30–31.
            let z = if k % 7 == 3 || k == 30 || k == 31 { vec![] } else { vec![truth + Vector2::new(0.3, -0.2)] };
            let est = f.step(t, &s, &z).expect("step");
            if k > 2 {
                assert!(est.len() <= 1);
                labels.extend(est.iter().map(|e| e.label));
                if let Some(e) = est.first() {
                    assert!((Vector2::new(e.mean[0], e.mean[2]) - truth).norm() < 3.0);
                }
            }
        }
        assert_eq!(labels.len(), 1, "{labels:?}");
    }

    #[test]
    fn state_dependent_detection_leaves_unseen_targets_alone() {
        let mut f = filter();
        // A sensor blind for x > 0.
        let s = sensor(0.95, 0.1, 1.0).with_detection(|x| if x[0] > 0.0 { 0.0 } else { 0.95 });
        f.predict_to(0.0).expect("clock");
        f.update(&s, &[Vector2::new(-1.0, 0.0)]).expect("update");
        f.reduce();
        let before: f64 = f.cardinality();
        // Move the target into the blind zone: no detections are expected; the weight decays only
        // by the survival probability.
        let mut ff = f.clone();
        ff.predict(1.0).expect("predict");
        let w_pred = ff.cardinality();
        ff.update(&s.clone().with_detection(|_| 0.0), &[]).expect("update");
        assert_relative_eq!(ff.cardinality(), w_pred, epsilon = 1e-12);
        assert!(before > 0.9);
    }

    #[test]
    fn two_sensors_update_in_turn() {
        // Each sensor alone detects half the time; together the target is confirmed sooner.
        let mut f = filter();
        let a = sensor(0.5, 0.1, 1.0);
        let b = Sensor { id: SensorId(1), ..sensor(0.5, 0.1, 1.0) };
        f.predict_to(0.0).expect("clock");
        f.update(&a, &[Vector2::new(1.0, 1.0)]).expect("a");
        f.update(&b, &[Vector2::new(1.2, 0.9)]).expect("b");
        f.reduce();
        let est = f.extract();
        assert_eq!(est.len(), 1);
        assert!((est[0].mean[0] - 1.1).abs() < 0.3);
    }

    #[test]
    fn extended_update_with_a_range_bearing_sensor() {
        #[derive(Clone, Copy)]
        struct RangeBearing;
        impl MeasurementModel<4, 2> for RangeBearing {
            fn predict_measurement(&self, x: &SVector<f64, 4>) -> SVector<f64, 2> {
                Vector2::new(x[0].hypot(x[2]), x[2].atan2(x[0]))
            }
            fn jacobian(&self, x: &SVector<f64, 4>) -> SMatrix<f64, 2, 4> {
                let r2 = x[0] * x[0] + x[2] * x[2];
                let r = r2.sqrt();
                Matrix2x4::new(x[0] / r, 0.0, x[2] / r, 0.0, -x[2] / r2, 0.0, x[0] / r2, 0.0)
            }
            fn noise(&self, _x: &SVector<f64, 4>) -> SMatrix<f64, 2, 2> {
                Matrix2::new(0.25, 0.0, 0.0, 1e-4)
            }
        }
        let clutter = Clutter::uniform(0.2, Vector2::new(0.0, -3.2), Vector2::new(100.0, 3.2)).expect("valid");
        let s = Sensor::new(SensorId(0), RangeBearing, 0.95, clutter).expect("valid");
        let prior = Gaussian::new(
            Vector4::new(20.0, 0.0, 20.0, 0.0),
            Matrix4::from_diagonal(&Vector4::new(25.0, 4.0, 25.0, 4.0)),
        )
        .expect("valid");
        let motion = ConstantVelocity::new(ProcessNoise::DiscreteAcceleration(0.2)).expect("valid");
        let mut f =
            GmPhd::new(GmPhdParams::default().check().expect("valid"), motion, vec![(0.2, prior)]).expect("valid");
        let mut last = None;
        for k in 0..30 {
            let t = k as f64;
            let truth = Vector2::new(18.0 + 0.5 * t, 22.0);
            let z = Vector2::new(truth.norm(), truth.y.atan2(truth.x));
            let est = f.step(t, &s, &[z]).expect("step");
            last = est.first().map(|e| (Vector2::new(e.mean[0], e.mean[2]) - truth).norm());
        }
        assert!(last.expect("tracked") < 1.0, "{last:?}");
    }

    proptest! {
        #[test]
        fn covariances_stay_spd_and_weights_finite(seed in 0u64..500, r in 1e-3..1e3f64, clutter in 0.0..20.0f64) {
            let mut f = filter();
            let s = sensor(0.9, clutter, r);
            let mut state = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
            let mut rand = move || { state = state.wrapping_mul(6364136223846793005).wrapping_add(1); (state >> 11) as f64 / (1u64 << 53) as f64 };
            for k in 0..30 {
                let zs: Vec<Vector2<f64>> = (0..(rand() * 6.0) as usize).map(|_| Vector2::new(rand() * 200.0 - 100.0, rand() * 200.0 - 100.0)).collect();
                f.step(k as f64, &s, &zs).expect("step");
                for c in f.components() {
                    prop_assert!(c.weight.is_finite() && c.weight >= 0.0);
                    prop_assert!((c.cov - c.cov.transpose()).amax() <= 1e-9 * c.cov.amax());
                    prop_assert!(c.cov.cholesky().is_some());
                }
            }
        }
    }

    #[test]
    fn estimates_carry_unique_labels() {
        let mut f = filter();
        let s = sensor(0.95, 2.0, 1.0);
        for k in 0..40 {
            let t = k as f64;
            let zs = vec![Vector2::new(t, 0.0), Vector2::new(-t, 0.5 * t), Vector2::new(0.3 * t, -t)];
            let est = f.step(t, &s, &zs).expect("step");
            let mut labels: Vec<_> = est.iter().map(|e| e.label).collect();
            labels.sort();
            let n = labels.len();
            labels.dedup();
            assert_eq!(labels.len(), n, "duplicate labels at scan {k}");
        }
    }
}

mod consider {
    use super::*;
    use gmphd::nalgebra::DMatrix;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    const R: f64 = 0.01;
    const B: f64 = 0.09;

    fn bias() -> Bias {
        Bias::new(7, DMatrix::identity(2, 2) * B).expect("valid")
    }

    /// Position NEES of the heaviest component at the last of `scans` scans of one target
    /// seen by one source whose errors hold a static bias `b ~ N(0, B I)` besides white noise
    /// `R I`, mean over `runs` Monte Carlo runs; `considering` the bias or not.
    fn mean_nees(considering: bool, runs: usize, scans: usize) -> f64 {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(11);
        let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
        let s = sensor(1.0, 1e-9, R);
        let maps = vec![DMatrix::identity(2, 2)];
        let mut total = 0.0;
        for _ in 0..runs {
            let mut f = filter();
            let b = Vector2::new(g(), g()) * B.sqrt();
            let mut last = None;
            for k in 0..scans {
                let t = k as f64;
                let truth = Vector2::new(1.0 + 0.2 * t, 2.0 - 0.1 * t);
                f.predict_to(t).expect("clock");
                let z = truth + b + Vector2::new(g(), g()) * R.sqrt();
                let r = [Matrix2::identity() * R];
                if considering {
                    f.update_considering(&s, &[z], &r, &bias(), &maps).expect("update");
                } else {
                    f.update_with_noise(&s, &[z], &r).expect("update");
                }
                f.reduce();
                let c = f.components().iter().max_by(|a, b| a.weight.total_cmp(&b.weight)).expect("a component");
                let e = Vector2::new(c.mean[0], c.mean[2]) - truth;
                let p = Matrix2::new(c.cov[(0, 0)], c.cov[(0, 2)], c.cov[(2, 0)], c.cov[(2, 2)]);
                last = Some(e.dot(&(p.try_inverse().expect("invertible") * e)));
            }
            total += last.expect("scans");
        }
        total / runs as f64
    }

    #[test]
    fn the_covariance_stays_honest_under_a_static_bias() {
        // 400 runs: the mean of χ²₂ has a standard error of 0.1.
        let considered = mean_nees(true, 400, 20);
        assert!((considered - 2.0).abs() < 0.35, "consider filter: mean NEES {considered}");
        // The control: the bias taken for white noise is averaged away, and the covariance
        // claims R/n where the error is B.
        let ignored = mean_nees(false, 400, 20);
        assert!(ignored > 10.0, "the bias ignored: mean NEES {ignored}");
    }

    #[test]
    fn a_zero_bias_is_the_plain_update_and_the_cross_covariance_follows_the_closed_form() {
        let s = sensor(1.0, 1e-9, R);
        let (mut a, mut b) = (filter(), filter());
        let zero = Bias::new(1, DMatrix::zeros(2, 2)).expect("a zero prior is allowed");
        let maps = vec![DMatrix::identity(2, 2)];
        for k in 0..5 {
            let z = [Vector2::new(0.3 * k as f64, -0.2 * k as f64)];
            let r = [Matrix2::identity() * R];
            a.predict_to(k as f64).expect("clock");
            b.predict_to(k as f64).expect("clock");
            a.update_with_noise(&s, &z, &r).expect("update");
            b.update_considering(&s, &z, &r, &zero, &maps).expect("update");
        }
        for (x, y) in a.components().iter().zip(b.components()) {
            assert_relative_eq!(x.mean, y.mean, epsilon = 1e-9);
            assert_relative_eq!(x.cov, y.cov, epsilon = 1e-9);
            assert_relative_eq!(x.weight, y.weight, epsilon = 1e-9);
        }
        // One update from an uncorrelated prior: C = −K G B, with K = P Hᵀ S⁻¹ and
        // S = H P Hᵀ + G B Gᵀ + R.
        let mut f = filter();
        f.predict_to(0.0).expect("clock");
        let z = [Vector2::new(3.0, -4.0)];
        f.update_considering(&s, &z, &[Matrix2::identity() * R], &bias(), &maps).expect("update");
        let P0 = *birth()[0].1.cov();
        let H = h2();
        let S = H * P0 * H.transpose() + Matrix2::identity() * (B + R);
        let K = P0 * H.transpose() * S.try_inverse().expect("invertible");
        let want = -K * Matrix2::identity() * B;
        let c = f.components().iter().max_by(|a, b| a.weight.total_cmp(&b.weight)).expect("a component");
        let got = c.cross_covariance(7).expect("updated by source 7");
        for i in 0..4 {
            for j in 0..2 {
                assert_relative_eq!(got[(i, j)], want[(i, j)], epsilon = 1e-9);
            }
        }
        assert_relative_eq!(c.cov, P0 - K * S * K.transpose(), epsilon = 1e-9);
    }

    /// A second source's cross-covariance joins the first's (before it, by id) without
    /// disturbing it: an update by source 3 through a zero map carries source 7's `$C$` through
    /// `$(I - K H) C$` and starts its own at zero; a checkpoint keeps both.
    #[test]
    fn a_second_source_joins_the_first_without_disturbing_it() {
        let s = sensor(1.0, 1e-9, R);
        let mut f = filter();
        f.predict_to(0.0).expect("clock");
        let z = [Vector2::new(0.5, -0.5)];
        let r = [Matrix2::identity() * R];
        f.update_considering(&s, &z, &r, &bias(), &[DMatrix::identity(2, 2)]).expect("update");
        f.predict_to(1.0).expect("clock");
        let before = f.components().iter().find(|c| c.cross_covariance(7).is_some()).expect("source 7's").clone();
        let three = Bias::new(3, DMatrix::identity(3, 3) * B).expect("valid");
        f.update_considering(&s, &z, &r, &three, &[DMatrix::zeros(2, 3)]).expect("update");
        let H = h2();
        let S = H * before.cov * H.transpose() + Matrix2::identity() * R;
        let K = before.cov * H.transpose() * S.try_inverse().expect("invertible");
        let C7 = before.cross_covariance(7).expect("source 7's").into_owned();
        let C7 = SMatrix::<f64, 4, 2>::from_fn(|i, j| C7[(i, j)]);
        let want = (Matrix4::identity() - K * H) * C7;
        let after = f
            .components()
            .iter()
            .filter(|c| c.label == before.label)
            .max_by(|a, b| a.weight.total_cmp(&b.weight))
            .expect("its detection term");
        let got = after.cross_covariance(7).expect("source 7's, still");
        let zero = after.cross_covariance(3).expect("source 3's, now");
        assert_eq!((got.nrows(), got.ncols(), zero.nrows(), zero.ncols()), (4, 2, 4, 3));
        for i in 0..4 {
            for j in 0..2 {
                assert_relative_eq!(got[(i, j)], want[(i, j)], epsilon = 1e-12);
            }
        }
        assert!(zero.iter().all(|v| *v == 0.0), "a zero map adds no correlation: {zero}");
        let text = serde_json::to_string(&f.state()).expect("serialises");
        let mut g = filter();
        g.restore(serde_json::from_str(&text).expect("reads back")).expect("restores");
        assert_eq!(f.state(), g.state());
        // A checkpoint whose cross-covariance has another row count than the state is refused.
        let bad = text.replacen("],4,2]", "],2,4]", 1);
        assert_ne!(bad, text, "the checkpoint holds a 4 × 2 matrix");
        assert!(serde_json::from_str::<FilterState<4>>(&bad).is_err());
    }

    #[test]
    fn a_checkpoint_keeps_the_cross_covariances() {
        let s = sensor(0.9, 0.1, R);
        let maps = vec![DMatrix::identity(2, 2)];
        let mut f = filter();
        for k in 0..4 {
            f.predict_to(k as f64).expect("clock");
            f.update_considering(&s, &[Vector2::new(k as f64, 1.0)], &[Matrix2::identity() * R], &bias(), &maps)
                .expect("update");
            f.reduce();
        }
        let text = serde_json::to_string(&f.state()).expect("serialises");
        let mut g = filter();
        g.restore(serde_json::from_str(&text).expect("reads back")).expect("restores");
        assert!(g.components().iter().any(|c| c.cross_covariance(7).is_some()));
        for k in 4..7 {
            let z = [Vector2::new(k as f64, 1.0)];
            for h in [&mut f, &mut g] {
                h.predict_to(k as f64).expect("clock");
                h.update_considering(&s, &z, &[Matrix2::identity() * R], &bias(), &maps).expect("update");
                h.reduce();
            }
        }
        assert_eq!(f.state(), g.state());
    }

    #[test]
    fn malformed_biases_and_maps_are_rejected() {
        assert!(matches!(Bias::new(0, DMatrix::zeros(0, 0)), Err(Error::Bias { .. })));
        assert!(matches!(Bias::new(0, DMatrix::zeros(2, 3)), Err(Error::Bias { .. })));
        assert!(matches!(Bias::new(0, DMatrix::from_element(2, 2, f64::NAN)), Err(Error::Bias { .. })));
        assert!(matches!(Bias::new(0, DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0])), Err(Error::Bias { .. })));
        assert!(matches!(Bias::new(0, DMatrix::from_diagonal_element(2, 2, -1.0)), Err(Error::Bias { .. })));
        let s = sensor(0.9, 0.1, R);
        let mut f = filter();
        f.predict_to(0.0).expect("clock");
        let z = [Vector2::new(1.0, 1.0)];
        let r = [Matrix2::identity() * R];
        assert!(f.update_considering(&s, &z, &r, &bias(), &[]).is_err(), "one map per measurement");
        let wrong = vec![DMatrix::identity(3, 2)];
        assert!(matches!(f.update_considering(&s, &z, &r, &bias(), &wrong), Err(Error::Bias { .. })));
        let nan = vec![DMatrix::from_element(2, 2, f64::NAN)];
        assert!(matches!(f.update_considering(&s, &z, &r, &bias(), &nan), Err(Error::Bias { .. })));
        assert!(f.update_considering(&s, &z, &[], &bias(), &[DMatrix::identity(2, 2)]).is_err());
    }
}

mod metrics {
    use super::*;

    fn v(x: f64, y: f64) -> SVector<f64, 2> {
        Vector2::new(x, y)
    }

    #[test]
    fn ospa_closed_forms() {
        let e: Vec<SVector<f64, 2>> = vec![];
        assert_eq!(ospa(&e, &e, 10.0, 1.0).expect("valid").total, 0.0);
        assert_eq!(ospa(&[v(0.0, 0.0)], &e, 10.0, 1.0).expect("valid").total, 10.0);
        // One pair at distance 3 and one extra point: ((3 + 10) / 2).
        let o = ospa(&[v(0.0, 0.0)], &[v(3.0, 0.0), v(50.0, 50.0)], 10.0, 1.0).expect("valid");
        assert_relative_eq!(o.total, 6.5);
        // Order 2: sqrt((9 + 100) / 2).
        assert_relative_eq!(
            ospa(&[v(0.0, 0.0)], &[v(3.0, 0.0), v(50.0, 50.0)], 10.0, 2.0).expect("valid").total,
            (109.0f64 / 2.0).sqrt()
        );
        // The optimal assignment, not the greedy one.
        let x = [v(0.0, 0.0), v(2.0, 0.0)];
        let y = [v(1.1, 0.0), v(3.1, 0.0)];
        assert_relative_eq!(ospa(&x, &y, 10.0, 1.0).expect("valid").total, 1.1, epsilon = 1e-12);
        assert!(ospa(&x, &y, 0.0, 1.0).is_err() && ospa(&x, &y, 1.0, 0.5).is_err());
    }

    #[test]
    fn gospa_splits_into_its_parts() {
        let truth = [v(0.0, 0.0), v(10.0, 0.0), v(20.0, 0.0)];
        let est = [v(1.0, 0.0), v(10.0, 2.0), v(100.0, 100.0), v(200.0, 0.0)];
        let g = gospa(&truth, &est, 5.0, 2.0).expect("valid");
        assert_eq!((g.n_missed, g.n_false), (1, 2));
        assert_relative_eq!(g.localisation, 1.0 + 4.0);
        assert_relative_eq!(g.missed, 12.5);
        assert_relative_eq!(g.false_, 25.0);
        assert_relative_eq!(g.total.powi(2), g.localisation + g.missed + g.false_, epsilon = 1e-12);
    }

    #[test]
    fn ospa2_and_label_statistics() {
        let track = |id: u64, dx: f64| -> Vec<Vec<TrackPoint<2>>> {
            (0..10).map(|k| vec![TrackPoint { id, x: v(k as f64 + dx, 0.0) }]).collect()
        };
        let truth = track(1, 0.0);
        assert!(ospa2(&truth, &track(7, 0.0), 5.0, 1.0, 4).expect("valid").iter().all(|d| *d == 0.0));
        let shifted = ospa2(&truth, &track(7, 1.0), 5.0, 1.0, 4).expect("valid");
        assert!(shifted.iter().all(|d| (d - 1.0).abs() < 1e-12));
        // A label switch half way, and a break in the track.
        let mut est = track(7, 0.2);
        for step in est.iter_mut().skip(5) {
            step[0].id = 8;
        }
        est[2].clear();
        let stats = label_statistics(&truth, &est, 1.0).expect("valid");
        assert_eq!((stats.switches, stats.fragmentations, stats.distinct_labels), (1, 1, 2));
        assert_eq!(stats.per_target[&1], vec![7, 8]);
        assert!(ospa2(&truth, &est[..5], 5.0, 1.0, 4).is_err());
    }
}

mod circular {
    use super::*;
    use gmphd::circular::{Geometry, Sweep};
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn the_test_signal_moves_on_its_circle() {
        let sc = CircularScenario::two_targets(1.5, 0.75, 20.0).expect("valid");
        assert_eq!(sc.steps, 500);
        let t0 = sc.targets[0];
        assert_relative_eq!(t0.speed(), 1.5, epsilon = 1e-12);
        for k in 0..100 {
            let x = t0.state(k as f64 * 0.1).expect("alive");
            assert_relative_eq!((x[0] - 2.5).hypot(x[2] - 2.5), 2.0, epsilon = 1e-12);
            assert_relative_eq!(x[1].hypot(x[3]), 1.5, epsilon = 1e-12);
        }
        let a = sc.generate(3).expect("valid");
        let b = sc.generate(3).expect("valid");
        assert_eq!(a, b, "seeded");
        assert_eq!(a.truth.len(), 500);
        assert!(CircularScenario::two_targets(0.0, 1.0, 1.0).is_err());
        let mut bad = sc.clone();
        bad.p_d = 2.0;
        assert!(bad.generate(1).is_err());
    }

    #[test]
    fn crossing_targets_meet_at_both_intersections_at_one_height() {
        let (v, omega) = (1.0, 0.5);
        let sc = CircularScenario::crossing(v, omega, 40.0).expect("valid");
        let r = v / omega;
        let (a, b) = (sc.targets[0], sc.targets[1]);
        assert_eq!(a.height, b.height);
        assert_relative_eq!(a.centre[0] - b.centre[0], -r, epsilon = 1e-12);
        let distance = |t: f64| {
            let (x, y) = (a.state(t).expect("alive"), b.state(t).expect("alive"));
            ((x[0] - y[0]).hypot(x[2] - y[2]), x[2])
        };
        // They meet at ω t = 90° (the upper intersection), 330° (the lower) and 450°.
        for (turn, side) in [(90f64, 1.0), (330.0, -1.0), (450.0, 1.0)] {
            let (d, y) = distance(turn.to_radians() / omega);
            assert!(d < 1e-9, "meet at {turn}°: {d}");
            assert_relative_eq!(y, 2.5 + side * r * 3f64.sqrt() / 2.0, epsilon = 1e-9);
        }
        // Never elsewhere: halfway between two meetings they are apart.
        assert!(distance(210f64.to_radians() / omega).0 > r);
        // Crossing at 120°: the velocities' directions differ by 120°.
        let (x, y) = (a.state(FRAC_PI_2 / omega).expect("alive"), b.state(FRAC_PI_2 / omega).expect("alive"));
        let cos = (x[1] * y[1] + x[3] * y[3]) / (v * v);
        assert_relative_eq!(cos, -0.5, epsilon = 1e-9);
        let cell = Sweep { runs: 2, duration: 10.0, ..Sweep::default() }.cell(v, omega, 3).expect("valid");
        assert!(cell.0.encounters >= 2, "{} encounters", cell.0.encounters);
        assert!(cell.0.motp_distance > 0.0 && cell.0.motp_distance < 0.2);
        assert!(CircularScenario::crossing(1.0, -1.0, 1.0).is_err());
        // A sweep written before the geometry existed ran the passing pair.
        let old = r#"{"runs": 2, "duration": 4.0, "noise_scale": 1.0, "p_d": 0.95, "process_noise": 2.0}"#;
        assert_eq!(serde_json::from_str::<Sweep>(old).expect("reads").geometry, Geometry::Passing);
        assert!(CircularScenario::of(Geometry::Crossing, 1.0, 1.0, f64::NAN).is_err());
    }
}

#[test]
fn public_types_are_send_sync() {
    fn check<T: Send + Sync + Unpin>() {}
    check::<GmPhd<4, ConstantVelocity<4>>>();
    check::<Sensor<4, 2, LinearMeasurement<4, 2>>>();
    check::<Error>();
    check::<ScenarioFile>();
}

#[test]
fn measurement_driven_birth_finds_a_target_far_from_any_static_birth() {
    let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(0.5)).expect("valid");
    let cfg = GmPhdParams::default().measurement_driven_birth(true).check().expect("valid");
    let mut f = GmPhd::new(cfg, motion, vec![]).expect("valid");
    let rule = MeasurementBirth::new(0.1, 0.5, |z: &SVector<f64, 2>| {
        Gaussian::new(Vector4::new(z.x, 0.0, z.y, 0.0), Matrix4::from_diagonal(&Vector4::new(1.0, 4.0, 1.0, 4.0)))
            .expect("valid")
    })
    .expect("valid");
    assert!(MeasurementBirth::<4, 2>::new(1.5, 0.5, |_| unreachable!()).is_err());
    let s = sensor(0.95, 0.5, 0.25);
    let mut found = 0;
    for k in 0..20 {
        let t = k as f64;
        let zs = vec![Vector2::new(70.0 + 0.5 * t, -60.0)];
        f.predict_to(t).expect("clock");
        let report = f.update(&s, &zs).expect("update");
        f.add_births(rule.propose(&report, &zs)).expect("births");
        f.reduce();
        let est = f.extract();
        if k >= 3 {
            assert_eq!(est.len(), 1, "scan {k}");
            found += 1;
        }
        // Once tracked, the measurement is explained and proposes no more births.
        if k >= 5 {
            assert!(report.explained[0] > 0.5, "scan {k}: {:?}", report.explained);
        }
    }
    assert_eq!(found, 17);
}

#[test]
fn per_measurement_noise_equals_the_model_noise_when_equal() {
    let s = sensor(0.9, 1.0, 2.0);
    let zs = [Vector2::new(1.0, 2.0), Vector2::new(-3.0, 0.5), Vector2::new(40.0, -10.0)];
    let (mut a, mut b) = (filter(), filter());
    for f in [&mut a, &mut b] {
        f.predict_to(0.0).expect("clock");
    }
    a.update(&s, &zs).expect("update");
    b.update_with_noise(&s, &zs, &[Matrix2::identity() * 2.0; 3]).expect("update");
    assert_eq!(a.components().len(), b.components().len());
    for (x, y) in a.components().iter().zip(b.components()) {
        assert_relative_eq!(x.weight, y.weight, epsilon = 1e-12);
        assert_relative_eq!(x.mean, y.mean, epsilon = 1e-12);
    }
    // A larger noise on one fix widens its update.
    let mut c = filter();
    c.predict_to(0.0).expect("clock");
    c.update_with_noise(&s, &zs[..1], &[Matrix2::identity() * 50.0]).expect("update");
    assert!(c.components().iter().any(|k| k.cov[(0, 0)] > a.components()[1].cov[(0, 0)]));
    assert!(c.update_with_noise(&s, &zs, &[Matrix2::identity(); 2]).is_err(), "count mismatch");
    assert!(c.update_with_noise(&s, &zs[..1], &[Matrix2::zeros()]).is_err(), "singular");
}

#[test]
fn a_filter_restored_from_a_saved_state_continues_exactly() {
    let s = sensor(0.95, 0.5, 0.25);
    let scan = |k: usize| {
        let t = k as f64;
        vec![Vector2::new(10.0 + t, -5.0), Vector2::new(-20.0, 3.0 * t.sin()), Vector2::new(40.0 - t, 40.0)]
    };
    let step = |f: &mut GmPhd<4, ConstantVelocity<4>>, k: usize| {
        f.predict_to(k as f64).expect("clock");
        f.update(&s, &scan(k)).expect("update");
        f.reduce();
        f.extract()
    };
    let mut whole = filter();
    let mut first = filter();
    for k in 0..15 {
        step(&mut whole, k);
        step(&mut first, k);
    }
    // Saved as JSON, as a checkpoint file holds it, and read back into a fresh filter.
    let text = serde_json::to_string(&first.state()).expect("serialises");
    let mut restored = filter();
    restored.restore(serde_json::from_str(&text).expect("parses")).expect("restores");
    assert_eq!(restored.state(), whole.state());
    let saved = first.state();
    assert!(saved.labels().iter().all(|&l| l <= saved.last_label()) && !saved.labels().is_empty());
    for k in 15..30 {
        let out = step(&mut restored, k);
        assert_eq!(out, step(&mut whole, k), "scan {k}");
        // A label after the restore is one the state held, or a new one above its counter.
        assert!(out.iter().all(|e| saved.labels().contains(&e.label) || e.label > saved.last_label()));
    }
    // A state no filter could have been in.
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("parses");
    v["next_label"] = serde_json::json!(0);
    let bad: FilterState<4> = serde_json::from_value(v).expect("parses");
    assert!(matches!(filter().restore(bad), Err(Error::State { .. })));
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("parses");
    v["components"][0]["weight"] = serde_json::json!(-1.0);
    let bad: FilterState<4> = serde_json::from_value(v).expect("parses");
    assert!(filter().restore(bad).is_err());
}

/// CLEAR MOT, IDF1 and HOTA against the committed figures of py-motmetrics and TrackEval
/// (`xtask/peers/mot_metrics.py`), and their bad input.
mod mot_metrics {
    use super::*;
    use serde_json::Value;

    /// The fixture's sequences: name, scored sequence, TrackEval's and py-motmetrics' figures.
    fn fixture() -> Vec<(String, MotSequence, Value, Value)> {
        let d: Value = serde_json::from_str(include_str!("data/mot-peers.json")).expect("fixture");
        let zero = d["zero_distance"].as_f64().expect("zero distance");
        let rows = |frame: &Value, side: &str| -> Vec<Vec<f64>> {
            frame[side]
                .as_array()
                .expect("rows")
                .iter()
                .map(|r| r.as_array().expect("row").iter().map(|x| x.as_f64().expect("number")).collect())
                .collect()
        };
        d["sequences"]
            .as_array()
            .expect("sequences")
            .iter()
            .map(|s| {
                let frames = s["frames"].as_array().expect("frames");
                let seq = if s["kind"] == "points" {
                    let side = |name| -> Vec<Vec<TrackPoint<2>>> {
                        frames
                            .iter()
                            .map(|f| {
                                rows(f, name)
                                    .iter()
                                    .map(|r| TrackPoint { id: r[0] as u64, x: Vector2::new(r[1], r[2]) })
                                    .collect()
                            })
                            .collect()
                    };
                    MotSequence::points(&side("truth"), &side("tracks"), zero).expect("points")
                } else {
                    let side = |name| -> Vec<Vec<TrackBox>> {
                        frames
                            .iter()
                            .map(|f| {
                                rows(f, name)
                                    .iter()
                                    .map(|r| TrackBox {
                                        id: r[0] as u64,
                                        bbox: BoundingBox { left: r[1], top: r[2], width: r[3], height: r[4] },
                                    })
                                    .collect()
                            })
                            .collect()
                    };
                    MotSequence::boxes(&side("truth"), &side("tracks")).expect("boxes")
                };
                let name = s["name"].as_str().expect("name").to_owned();
                (name, seq, s["trackeval"].clone(), s["motmetrics"].clone())
            })
            .collect()
    }

    fn close(name: &str, what: &str, ours: f64, peer: &Value) {
        let peer = peer.as_f64().unwrap_or_else(|| panic!("{name}: {what} missing"));
        assert!((ours - peer).abs() <= 1e-9, "{name}: {what} = {ours}, the peer's {peer}");
    }

    #[test]
    fn the_fixture_covers_the_hard_cases() {
        let f = fixture();
        assert!(f.iter().map(|(_, s, _, _)| s.len()).sum::<usize>() >= 300, "a few hundred frames");
        let te = |key: &str| f.iter().map(|(_, _, t, _)| t["clear"][key].as_f64().expect("figure")).sum::<f64>();
        assert!(te("IDSW") > 10.0 && te("Frag") > 10.0 && te("CLR_FP") > 10.0, "switches, gaps, false tracks");
        // The two conventions differ on these sequences, so that each is tested for its own.
        let differ = f.iter().any(|(_, _, t, m)| {
            t["clear"]["Frag"].as_f64() != m["num_fragmentations"].as_f64()
                || t["clear"]["MT"].as_f64() != m["mostly_tracked"].as_f64()
        });
        assert!(differ, "the fixture must tell TrackEval's fragmentation or MT rule from py-motmetrics'");
    }

    #[test]
    fn clear_mot_and_idf1_equal_each_peer_under_its_convention() {
        for (name, seq, te, mm) in fixture() {
            for (convention, clear_peer, identity_peer) in
                [(Convention::TrackEval, &te["clear"], &te["identity"]), (Convention::PyMotMetrics, &mm, &mm)]
            {
                let c = clear_mot(&seq, 0.5, convention).expect("valid");
                for (what, ours) in c.named(convention) {
                    close(&name, what, ours, &clear_peer[what]);
                }
                for (what, ours) in identity(&seq, 0.5).expect("valid").named(convention) {
                    close(&name, what, ours, &identity_peer[what]);
                }
            }
            // TrackEval's further figures.
            let c = clear_mot(&seq, 0.5, Convention::TrackEval).expect("valid");
            close(&name, "MODA", c.moda(), &te["clear"]["MODA"]);
            close(&name, "sMOTA", c.smota(), &te["clear"]["sMOTA"]);
        }
    }

    #[test]
    fn hota_equals_trackeval() {
        for (name, seq, te, _) in fixture() {
            for (what, ours) in hota(&seq).named() {
                for (a, x) in ours.iter().enumerate() {
                    close(&name, &format!("{what}[{a}]"), *x, &te["hota"][what][a]);
                }
            }
        }
    }

    #[test]
    fn a_perfect_tracker_scores_one_and_a_broken_one_does_not() {
        let p = |id, x: f64, y: f64| TrackPoint { id, x: Vector2::new(x, y) };
        let truth: Vec<Vec<TrackPoint<2>>> =
            (0..20).map(|k| vec![p(1, k as f64, 0.0), p(2, 0.0, k as f64 + 5.0)]).collect();
        let seq = MotSequence::points(&truth, &truth, 1.0).expect("valid");
        let s = MotScores::of(&seq);
        assert_eq!((s.clear.mota(), s.identity.idf1(), s.hota.score()), (1.0, 1.0, 1.0));
        // The control: the same tracks with their ids exchanged half way.
        let swapped: Vec<Vec<TrackPoint<2>>> = truth
            .iter()
            .enumerate()
            .map(|(k, f)| f.iter().map(|q| TrackPoint { id: if k < 10 { q.id } else { 3 - q.id }, ..*q }).collect())
            .collect();
        let s = MotScores::of(&MotSequence::points(&truth, &swapped, 1.0).expect("valid"));
        assert_eq!(s.clear.id_switches, 2);
        assert!(s.clear.mota() < 1.0 && s.identity.idf1() <= 0.5 + 1e-12 && s.hota.score() < 0.75);
    }

    #[test]
    fn bad_input_is_refused_or_documented() {
        let p = |id, x: f64| TrackPoint { id, x: Vector2::new(x, 0.0) };
        let empty: Vec<Vec<TrackPoint<2>>> = vec![];
        assert!(MotSequence::points(&empty, &empty, 1.0).is_err(), "an empty sequence");
        let one = vec![vec![p(1, 0.0)]];
        assert!(MotSequence::points(&one, &[], 1.0).is_err(), "different lengths");
        for z in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(MotSequence::points(&one, &one, z).is_err(), "zero distance {z}");
        }
        let dup = vec![vec![p(1, 0.0), p(1, 3.0)]];
        let e = MotSequence::points(&dup, &one, 1.0).expect_err("duplicate ids");
        assert!(e.to_string().contains("truth[0]") && e.to_string().contains("twice"), "{e}");
        assert!(MotSequence::points(&[vec![p(1, f64::NAN)]], &one, 1.0).is_err(), "a NaN coordinate");
        let seq = MotSequence::points(&one, &one, 1.0).expect("valid");
        for t in [0.0, -0.5, 1.5, f64::NAN] {
            assert!(clear_mot(&seq, t, Convention::TrackEval).is_err(), "threshold {t}");
            assert!(identity(&seq, t).is_err(), "threshold {t}");
        }
        // Frames with no detections, and sequences with no truth or no tracks: documented zeros.
        let none: Vec<Vec<TrackPoint<2>>> = vec![vec![], vec![]];
        let some = vec![vec![p(1, 0.0)], vec![]];
        let s = MotScores::of(&MotSequence::points(&some, &none, 1.0).expect("valid"));
        assert_eq!(
            (s.clear.fn_, s.clear.mota(), s.identity.idf1(), s.hota.score(), s.hota.loc_a()),
            (1, 0.0, 0.0, 0.0, 1.0)
        );
        let s = MotScores::of(&MotSequence::points(&none, &none, 1.0).expect("valid"));
        assert!(MotScores::at(&MotSequence::points(&none, &none, 1.0).expect("valid"), 0.0).is_err());
        assert_eq!((s.clear.mota(), s.clear.motp(), s.identity.idf1()), (0.0, 0.0, 0.0));
        // Boxes: zero area overlaps nothing; a negative or non-finite size is refused.
        let b = |id, w: f64| TrackBox { id, bbox: BoundingBox { left: 0.0, top: 0.0, width: w, height: 10.0 } };
        let s = MotSequence::boxes(&[vec![b(1, 0.0)]], &[vec![b(1, 0.0)]]).expect("zero area is valid");
        assert_eq!(clear_mot(&s, 0.5, Convention::TrackEval).expect("valid").tp, 0);
        for w in [-1.0, f64::NAN, f64::INFINITY] {
            let e = MotSequence::boxes(&[vec![b(1, 10.0)]], &[vec![b(2, w)]]).expect_err("bad box");
            assert!(e.to_string().contains("tracks[0]"), "{e}");
        }
    }
}

/// Track management: coasting through misses, the deletion rules, M-of-N confirmation and the
/// track numbers users see.
mod coasting {
    use super::*;

    fn with(params: GmPhdParams) -> GmPhd<4, ConstantVelocity<4>> {
        let motion = ConstantVelocity::new(ProcessNoise::DiscreteAcceleration(0.5)).expect("valid");
        GmPhd::new(params.check().expect("valid"), motion, birth()).expect("valid")
    }

    /// One target on a line, missed at the scans `missed`: per scan, the estimates.
    fn run(params: GmPhdParams, missed: impl Fn(usize) -> bool) -> Vec<Vec<Estimate<4>>> {
        let mut f = with(params);
        let s = sensor(0.9, 0.5, 1.0);
        (0..40)
            .map(|k| {
                let t = k as f64;
                let z = if missed(k) { vec![] } else { vec![Vector2::new(-20.0 + t, 5.0 - 0.25 * t)] };
                f.step(t, &s, &z).expect("step")
            })
            .collect()
    }

    fn gap(k: usize) -> bool {
        (10..15).contains(&k)
    }

    #[test]
    fn no_coasting_is_the_plain_filter() {
        let plain = run(GmPhdParams::default(), gap);
        let zero = run(GmPhdParams::default().deletion(Deletion::Misses { max: 0 }), gap);
        assert_eq!(plain, zero);
        assert!((10..15).all(|k| plain[k].is_empty()), "the plain filter drops the missed target");
        assert!(plain.iter().flatten().all(|e| !e.coasting));
    }

    #[test]
    fn a_confirmed_track_coasts_until_its_misses_run_out() {
        let est = run(GmPhdParams::default().deletion(Deletion::Misses { max: 3 }), gap);
        let label = est[9][0].label;
        for (k, scan) in est.iter().enumerate().take(13).skip(10) {
            assert_eq!(scan.len(), 1, "scan {k}");
            let e = &scan[0];
            assert!(e.coasting && e.confirmed && e.label == label, "scan {k}: {e:?}");
            // Its prediction: on the line, to within the growing uncertainty.
            let truth = Vector2::new(-20.0 + k as f64, 5.0 - 0.25 * k as f64);
            assert!((Vector2::new(e.mean[0], e.mean[2]) - truth).norm() < 3.0);
        }
        assert!(est[13].is_empty() && est[14].is_empty(), "deleted after three misses");
        assert!(est[16].iter().any(|e| e.label == label && !e.coasting), "and given back on return");
        // Long enough a rule coasts through the whole gap.
        let est = run(GmPhdParams::default().deletion(Deletion::Misses { max: 5 }), gap);
        assert!((10..15).all(|k| est[k].len() == 1 && est[k][0].coasting));
        assert!((5..40).all(|k| est[k].iter().all(|e| e.label == label)), "one label throughout");
    }

    #[test]
    fn the_m_of_n_and_weight_rules() {
        // 3 of the last 5: the window holds the 3 last hits for two missed scans.
        let est = run(GmPhdParams::default().deletion(Deletion::MOfN { m: 3, n: 5 }), gap);
        assert!(est[10][0].coasting && est[11][0].coasting && est[12].is_empty(), "{:?}", &est[10..13]);
        // The label's weight after one miss is about 0.1 · 0.99, after two 0.01.
        let est = run(GmPhdParams::default().deletion(Deletion::Weight { min: 0.05 }), gap);
        assert!(est[10].len() == 1 && est[10][0].coasting && est[10][0].weight < 0.12, "{:?}", est[10]);
        assert!(est[11].is_empty());
    }

    #[test]
    fn m_of_n_confirmation() {
        // Detected every other scan: extracted at every detection, never twice in two scans.
        let every_other = |k: usize| k % 2 == 1;
        let m_of_m = run(GmPhdParams::default(), every_other);
        assert!(m_of_m.iter().flatten().any(|e| e.confirmed), "two extractions since birth confirm");
        let windowed = run(GmPhdParams::default().confirm_within(Some(2)), every_other);
        assert!(windowed.iter().flatten().all(|e| !e.confirmed && e.track.is_none()));
        let wider = run(GmPhdParams::default().confirm_within(Some(3)), every_other);
        assert!(wider.iter().flatten().any(|e| e.confirmed), "two in three scans");
    }

    #[test]
    fn users_see_compact_track_numbers() {
        // Two targets far apart, born at different scans, with clutter: labels are sparse, the
        // numbers 1 and 2 in order of first report.
        let mut f = with(GmPhdParams::default());
        let s = sensor(0.95, 1.0, 1.0);
        let mut seen = std::collections::BTreeMap::new();
        for k in 0..30 {
            let t = k as f64;
            let mut z = vec![Vector2::new(-30.0 + t, 0.0)];
            if k >= 10 {
                z.push(Vector2::new(20.0, 30.0 - t));
            }
            for e in f.step(t, &s, &z).expect("step").into_iter().filter(|e| e.confirmed) {
                seen.insert(e.track.expect("a confirmed track has a number"), e.label);
            }
        }
        let numbers: Vec<u64> = seen.keys().copied().collect();
        assert_eq!(numbers, vec![1, 2], "{seen:?}");
        assert!(seen.values().any(|l| l.0 > 2), "the labels themselves are sparse: {seen:?}");
    }

    #[test]
    fn the_rules_read_from_json_and_bad_ones_are_refused() {
        let p: GmPhdParams =
            serde_json::from_str(r#"{"deletion": {"rule": "m_of_n", "m": 3, "n": 5}, "confirm_within": 4}"#)
                .expect("parses");
        assert_eq!((p.deletion, p.confirm_within), (Deletion::MOfN { m: 3, n: 5 }, Some(4)));
        let back: GmPhdParams = serde_json::from_str(&serde_json::to_string(&p).expect("json")).expect("parses");
        assert_eq!(back, p);
        assert!(serde_json::from_str::<GmPhdParams>(r#"{"deletion": {"rule": "misses", "most": 3}}"#).is_err());
        for bad in [
            Deletion::MOfN { m: 0, n: 5 },
            Deletion::MOfN { m: 4, n: 3 },
            Deletion::MOfN { m: 3, n: 65 },
            Deletion::Weight { min: 0.0 },
            Deletion::Weight { min: 1.5 },
            Deletion::Weight { min: f64::NAN },
        ] {
            let e = GmPhdParams::default().deletion(bad).check().expect_err("refused");
            assert!(e.to_string().contains("deletion."), "{bad:?}: {e}");
        }
        assert!(GmPhdParams::default().confirm(3).confirm_within(Some(2)).check().is_err());
        assert!(GmPhdParams::default().confirm_within(Some(65)).check().is_err());
        for rate in [0.0, -25.0, f64::NAN, f64::INFINITY] {
            assert!(GmPhdParams::people(rate).is_err(), "frame rate {rate}");
        }
        let p = GmPhdParams::people(25.0).expect("valid");
        assert_eq!((p.deletion, p.label_memory), (Deletion::Misses { max: 10 }, 20));
    }
}

/// MOTChallenge files and the image-plane tracker.
mod motchallenge {
    use super::*;

    #[test]
    fn rows_read_back_as_written_and_group_by_frame() {
        let text = "3,-1,10.5,20,30,60,0.9,-1,-1,-1\n1,-1,0,0,5,5,0.5,-1,-1,-1\n";
        let rows = read_mot(text).expect("valid");
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].bbox, BoundingBox { left: 10.5, top: 20.0, width: 30.0, height: 60.0 });
        let again = read_mot(&write_mot(&rows)).expect("valid");
        assert_eq!(again[0], rows[1], "written sorted by frame");
        let frames = by_frame(&rows, 5);
        assert_eq!(frames.iter().map(Vec::len).collect::<Vec<_>>(), vec![1, 0, 1, 0, 0]);
        let e = read_mot("1,-1,0,0,5,5,0.5\n2,-1,0,0,-5,5,0.5\n").expect_err("negative width");
        assert!(matches!(e, Error::MotFile { line: 2, .. }), "{e}");
        let truth =
            read_mot(&write_mot_truth(&[MotRow { frame: 1, id: 4, bbox: rows[0].bbox, conf: 1.0 }])).expect("gt");
        assert_eq!(truth_boxes(&truth, 2).expect("valid")[0][0].id, 4);
    }

    #[test]
    fn the_tracker_refuses_bad_models_and_detections() {
        let b = BoundingBox { left: 0.0, top: 0.0, width: 10.0, height: 20.0 };
        let frames = vec![vec![MotRow { frame: 1, id: -1, bbox: b, conf: 1.0 }]];
        for m in [
            ImageModel { frame_rate: 0.0, ..ImageModel::default() },
            ImageModel { sigma_z: f64::NAN, ..ImageModel::default() },
            ImageModel { p_d: 1.5, ..ImageModel::default() },
            ImageModel { birth_weight: -0.1, ..ImageModel::default() },
        ] {
            assert!(track_boxes(&m, Anchor::Centre, &frames).is_err(), "{m:?}");
        }
        let nan = vec![vec![MotRow { frame: 1, id: -1, bbox: BoundingBox { left: f64::NAN, ..b }, conf: 1.0 }]];
        assert!(track_boxes(&ImageModel::default(), Anchor::Centre, &nan).is_err());
        assert!(track_boxes(&ImageModel::default(), Anchor::Centre, &[]).expect("no frames").is_empty());
        let b2 = Anchor::BottomCentre.place(Vector2::new(5.0, 20.0), (10.0, 20.0));
        assert_eq!(b2, b);
    }
}

/// NEES, NIS and their χ² bands.
mod consistency {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn chi_square_quantiles_equal_scipys() {
        let d: serde_json::Value = serde_json::from_str(include_str!("data/scipy-chi2.json")).expect("fixture");
        let cases = d["quantiles"].as_array().expect("quantiles");
        assert_eq!(cases.len(), 50);
        for c in cases {
            let (p, k, x) = (c["p"].as_f64().expect("p"), c["dof"].as_u64().expect("dof"), c["x"].as_f64().expect("x"));
            let ours = chi2_quantile(p, k as usize).expect("valid");
            assert!((ours - x).abs() <= 1e-9 * x.abs().max(1e-3), "χ²({k}) at {p}: {ours}, SciPy {x}");
        }
        let (lo, hi) = chi2_band(2, 50, 0.95).expect("valid");
        assert!(lo < 2.0 && 2.0 < hi && (hi - lo) < 1.2, "({lo}, {hi})");
    }

    /// A Kalman filter on a random walk observed directly, its NEES per step over `runs` runs,
    /// with the filter's covariance scaled by `scale` (1: the truth).
    fn kalman_nees(runs: usize, steps: usize, scale: f64) -> Vec<Vec<f64>> {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(7);
        let (q, r) = (0.5f64, 2.0f64);
        let mut out = vec![Vec::new(); steps];
        for _ in 0..runs {
            let (mut x, mut m, mut p) =
                (Vector2::<f64>::zeros(), Vector2::<f64>::zeros(), Matrix2::<f64>::identity() * 0.0);
            for slot in out.iter_mut() {
                let w: f64 = StandardNormal.sample(&mut rng);
                let v: f64 = StandardNormal.sample(&mut rng);
                let w2: f64 = StandardNormal.sample(&mut rng);
                let v2: f64 = StandardNormal.sample(&mut rng);
                x += Vector2::new(w, w2) * q.sqrt();
                let z = x + Vector2::new(v, v2) * r.sqrt();
                p += Matrix2::identity() * q;
                let k = p * (p + Matrix2::identity() * r).try_inverse().expect("invertible");
                m += k * (z - m);
                p = (Matrix2::identity() - k) * p;
                slot.push(nees(&(m - x), &(p * scale)).expect("valid"));
            }
        }
        out
    }

    #[test]
    fn a_consistent_kalman_filter_is_inside_its_bands_and_a_mis_set_one_is_not() {
        // NEES is correlated over time: judged per step, over the runs.
        let good = Consistency::of(&kalman_nees(50, 100, 1.0), 2, 0.95).expect("valid");
        assert!(good.inside > 0.85, "{} of the steps inside their bands", good.inside);
        assert!((good.mean - 2.0).abs() < 0.15, "mean NEES {}", good.mean);
        // The control: the filter's covariance a quarter of the truth (overconfident).
        let bad = Consistency::of(&kalman_nees(50, 100, 0.25), 2, 0.95).expect("valid");
        assert!(!bad.mean_inside() && bad.inside < 0.05, "{} in {:?}, {} inside", bad.mean, bad.band, bad.inside);
        // Independent χ²(2) values (as a consistent filter's NIS): the overall mean too.
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(3);
        let white: Vec<Vec<f64>> = (0..100)
            .map(|_| {
                (0..20)
                    .map(|_| {
                        let (a, b): (f64, f64) = (StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng));
                        a * a + b * b
                    })
                    .collect()
            })
            .collect();
        let nis = Consistency::of(&white, 2, 0.95).expect("valid");
        assert!(nis.mean_inside() && nis.inside > 0.85, "{} in {:?}, {} inside", nis.mean, nis.band, nis.inside);
    }

    #[test]
    fn bad_input_is_refused() {
        let e = Vector2::new(1.0, 0.0);
        assert!(nees(&Vector2::new(f64::NAN, 0.0), &Matrix2::identity()).is_err());
        assert!(nees(&e, &Matrix2::zeros()).is_err(), "singular");
        assert!(nees(&e, &Matrix2::new(1.0, 2.0, 0.0, 1.0)).is_err(), "not symmetric");
        assert!(nees(&e, &(Matrix2::identity() * -1.0)).is_err(), "negative definite");
        for (p, k) in [(0.0, 2), (1.0, 2), (f64::NAN, 2), (0.5, 0)] {
            assert!(chi2_quantile(p, k).is_err(), "p {p}, dof {k}");
        }
        assert!(chi2_band(2, 0, 0.95).is_err() && chi2_band(2, 5, 1.0).is_err());
        assert!(Consistency::of(&[vec![], vec![]], 2, 0.95).is_err(), "no values");
        assert!(Consistency::of(&[vec![-1.0]], 2, 0.95).is_err(), "negative");
        assert!(Consistency::of(&[vec![f64::INFINITY]], 2, 0.95).is_err(), "infinite");
        let c = Consistency::of(&[vec![], vec![2.0]], 2, 0.95).expect("a step without values is fine");
        assert!(c.per_step[0].is_nan() && c.inside == 1.0);
    }
}

//! Integration tests of `fdv-nn`: factors, distortions, the network and its training, the
//! quality index, data sets and bad input.

use fdv_nn::nalgebra::{DMatrix, DVector};
use fdv_nn::*;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

fn scene(size: usize) -> GrayImage {
    procedural::render(Pattern::Scene, size, 3).expect("renders")
}

#[test]
fn stronger_distortions_lower_the_full_reference_metrics() {
    let x = procedural::render(Pattern::ValueNoise, 64, 5).expect("renders");
    let mut rng = ChaCha12Rng::seed_from_u64(1);
    for kind in data::levels() {
        let scores: Vec<(f64, f64)> = kind
            .iter()
            .map(|d| {
                let y = d.apply(&x, &mut rng).expect("distorts");
                (ssim(&x, &y).expect("same size"), psnr(&x, &y).expect("same size"))
            })
            .collect();
        let ordered = |v: Vec<f64>| v.windows(2).filter(|w| w[1] <= w[0] + 0.02).count();
        // Brightness and contrast grades alternate in sign; their magnitude still grows.
        assert!(ordered(scores.iter().map(|s| s.0).collect()) >= 3, "{kind:?}: {scores:?}");
    }
}

#[test]
fn no_reference_features_respond_to_their_distortion() {
    let x = scene(96);
    let mut rng = ChaCha12Rng::seed_from_u64(2);
    let blurred = distort::blur(&x, 2.0).expect("valid");
    assert!(sharpness(&blurred).expect("big enough") < 0.5 * sharpness(&x).expect("big enough"));
    assert!(gradient_energy(&blurred).expect("big enough") < gradient_energy(&x).expect("big enough"));
    let flat = GrayImage::from_fn(128, 128, |i, _| 60.0 + i as f64).expect("valid");
    let noisy = distort::noise(&flat, 8.0, &mut rng).expect("valid");
    let est = noise_sigma(&noisy).expect("big enough");
    assert!((est - 8.0).abs() < 0.8, "Immerkær estimate {est}");
    assert!((brightness(&distort::brightness(&flat, 20.0).expect("valid")) - brightness(&flat) - 20.0).abs() < 1e-9);
    assert!((contrast(&distort::contrast(&flat, 0.5).expect("valid")) / contrast(&flat) - 0.5).abs() < 0.02);
    let q = |quality| ssim(&x, &distort::jpeg(&x, quality).expect("encodes")).expect("same size");
    assert!(q(90) > q(30) && q(30) > q(5));
}

#[test]
fn a_reference_scores_as_the_metrics_do_bit_for_bit() {
    let mut rng = ChaCha12Rng::seed_from_u64(8);
    // A thumbnail, a non-square image, and one large enough to be filtered in parallel.
    for (w, h) in [(16, 16), (48, 48), (61, 37), (150, 140)] {
        let x = GrayImage::from_fn(w, h, |i, j| ((i * 7 + j * 13) % 40) as f64 * 5.0 + (i % 3) as f64)
            .expect("valid")
            .quantised();
        let reference = data::Reference::new(&x).expect("big enough");
        for d in [Distortion::Noise(2.0), Distortion::Blur(1.5), Distortion::Brightness(-30.0)] {
            let y = d.apply(&x, &mut rng).expect("distorts");
            let want = [
                psnr(&x, &y).expect("same size").min(60.0),
                uqi(&x, &y).expect("same size"),
                ssim(&x, &y).expect("same size"),
                (sharpness(&y).expect("big enough") + 1.0).ln() - (sharpness(&x).expect("big enough") + 1.0).ln(),
                noise_sigma(&y).expect("big enough"),
                (contrast(&y) + 1.0) / (contrast(&x) + 1.0),
                brightness(&y) - brightness(&x),
            ];
            let got = reference.quantitative(&y).expect("same size");
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{w} × {h}, {d:?}: {got:?} vs {want:?}");
        }
        let other = GrayImage::from_fn(w + 1, h, |_, _| 1.0).expect("valid");
        assert!(reference.quantitative(&other).is_err());
    }
    // An image smaller than the SSIM window: the metric's own error.
    let small = GrayImage::from_fn(10, 10, |i, j| (i * j) as f64).expect("valid");
    let reference = data::Reference::new(&small).expect("big enough for the masks");
    assert!(reference.quantitative(&small).is_err());
    // The masks sum each pixel's taps in row-major order, as pixel by pixel.
    let y = distort::noise(&scene(33), 5.0, &mut rng).expect("valid");
    let (w, p) = (y.width(), y.pixels());
    let mut laplacian = Vec::new();
    for r in 1..y.height() - 1 {
        for c in 1..w - 1 {
            let at = |dr: usize, dc: usize| p[(r + dr - 1) * w + c + dc - 1];
            laplacian.push(at(0, 1) + at(1, 0) + -4.0 * at(1, 1) + at(1, 2) + at(2, 1));
        }
    }
    let mean = laplacian.iter().sum::<f64>() / laplacian.len() as f64;
    let var = laplacian.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / laplacian.len() as f64;
    assert_eq!(sharpness(&y).expect("big enough").to_bits(), var.to_bits());
}

#[test]
fn quantised_noise_draws_what_rounded_gaussian_noise_gives() {
    let mut rng = ChaCha12Rng::seed_from_u64(12);
    // A flat image well inside [0, 255]: every pixel's change is the rounded noise D.
    let flat = GrayImage::from_fn(200, 200, |_, _| 100.0).expect("valid");
    for sigma in [0.7, 2.0, 6.5] {
        let fast = distort::QuantisedNoise::new(sigma).expect("valid");
        let reach = (10.0 * sigma).ceil() as i64;
        let mut counts = [std::collections::BTreeMap::new(), std::collections::BTreeMap::new()];
        for _ in 0..5 {
            let a = fast.apply(&flat, &mut rng).expect("valid");
            let b = distort::noise(&flat, sigma, &mut rng).expect("valid");
            for (k, img) in [a, b].iter().enumerate() {
                for &p in img.pixels() {
                    assert_eq!(p.fract(), 0.0);
                    *counts[k].entry((p - 100.0) as i64).or_insert(0usize) += 1;
                }
            }
        }
        // Both against the discrete distribution: a chi-square over the cells of at least 5
        // expected draws (the rest pooled), far below its 0.999 quantile.
        let n = 5.0 * 40_000.0;
        let phi = |t: f64| 0.5 * (1.0 + libm::erf(t / (sigma * std::f64::consts::SQRT_2)));
        for (k, c) in counts.iter().enumerate() {
            assert!(c.keys().all(|d| d.abs() <= reach), "{sigma}: {c:?}");
            let (mut chi2, mut cells, mut rest) = (0.0, 0, (0.0, 0.0));
            for d in -reach..=reach {
                let expected = n * (phi(d as f64 + 0.5) - phi(d as f64 - 0.5));
                let seen = *c.get(&d).unwrap_or(&0) as f64;
                if expected >= 5.0 {
                    chi2 += (seen - expected).powi(2) / expected;
                    cells += 1;
                } else {
                    rest = (rest.0 + seen, rest.1 + expected);
                }
            }
            if rest.1 > 0.0 {
                chi2 += (rest.0 - rest.1).powi(2) / rest.1.max(1.0);
            }
            // The 0.999 quantile of chi-square with up to 60 degrees of freedom is below 100.
            assert!(chi2 < 100.0, "σ {sigma}, sampler {k}: chi-square {chi2} over {cells} cells");
        }
    }
    // σ 0 leaves an 8-bit image as it is; edges clamp; a non-integer image takes the Gaussian
    // draw and is quantised; a bad σ is refused.
    let x = scene(20);
    assert_eq!(distort::QuantisedNoise::new(0.0).expect("valid").apply(&x, &mut rng).expect("valid"), x);
    let black = GrayImage::from_fn(30, 30, |_, _| 0.0).expect("valid");
    let y = distort::QuantisedNoise::new(3.0).expect("valid").apply(&black, &mut rng).expect("valid");
    assert!(y.pixels().iter().all(|&p| (0.0..=255.0).contains(&p)) && y.pixels().iter().any(|&p| p > 0.0));
    let half = GrayImage::from_fn(30, 30, |_, _| 99.5).expect("valid");
    let y = distort::QuantisedNoise::new(2.0).expect("valid").apply(&half, &mut rng).expect("valid");
    assert!(y.pixels().iter().all(|p| p.fract() == 0.0));
    assert!(distort::QuantisedNoise::new(-1.0).is_err() && distort::QuantisedNoise::new(f64::NAN).is_err());
    // A σ past the widest table takes the Gaussian draw.
    for sigma in [80.0, 1e300] {
        let wide = distort::QuantisedNoise::new(sigma).expect("valid").apply(&flat, &mut rng).expect("valid");
        assert!(wide.pixels().iter().all(|p| p.fract() == 0.0 && (0.0..=255.0).contains(p)));
    }
}

#[test]
fn uqi_components_multiply_to_the_index() {
    let x = scene(40);
    let y = distort::noise(&x, 6.0, &mut ChaCha12Rng::seed_from_u64(3)).expect("valid");
    let c = uqi_components(&x, &y, 8).expect("no constant window");
    assert!(c.correlation <= 1.0 && c.luminance <= 1.0 && c.contrast <= 1.0);
    assert!((c.q - uqi(&x, &y).expect("same size")).abs() < 1e-9);
}

#[test]
fn gaussian_ssim_equals_a_direct_weighted_window() {
    // One 11 × 11 window: the Gaussian-weighted moments by hand.
    let x = procedural::render(Pattern::Sinusoids, 11, 4).expect("renders");
    let y = x.map(|v| 0.8 * v + 20.0 + (v * 0.37).sin() * 5.0);
    let k: Vec<f64> = (0..11).map(|i| (-((i as f64 - 5.0).powi(2)) / 4.5).exp()).collect();
    let s: f64 = k.iter().sum();
    let w = |i: usize, j: usize| k[i] * k[j] / (s * s);
    let e = |f: &dyn Fn(usize, usize) -> f64| {
        (0..11).flat_map(|j| (0..11).map(move |i| (i, j))).map(|(i, j)| w(i, j) * f(i, j)).sum::<f64>()
    };
    let (mx, my) = (e(&|i, j| x.at(i, j)), e(&|i, j| y.at(i, j)));
    let vx = e(&|i, j| (x.at(i, j) - mx).powi(2));
    let vy = e(&|i, j| (y.at(i, j) - my).powi(2));
    let cxy = e(&|i, j| (x.at(i, j) - mx) * (y.at(i, j) - my));
    let (c1, c2) = (6.5025, 58.5225);
    let direct = ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
    assert!((ssim(&x, &y).expect("fits") - direct).abs() < 1e-12);
}

#[test]
fn images_round_trip_through_png_and_pgm() {
    let dir = std::env::temp_dir().join(format!("fdv-nn-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let x = scene(33);
    for ext in ["png", "pgm"] {
        let path = dir.join(format!("scene.{ext}"));
        fdv_nn::gray::save(&x, &path).expect("writes");
        assert_eq!(fdv_nn::gray::open(&path).expect("reads"), x);
    }
    assert!(matches!(fdv_nn::gray::open(dir.join("missing.png")), Err(Error::Image { .. })));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn membership_functions_and_panels() {
    let v = LinguisticVariable::three("sharpness", ["blurred", "soft", "sharp"], 0.0, 1.0).expect("valid");
    assert_eq!(v.fuzzify(0.5), vec![0.0, 1.0, 0.0]);
    assert_eq!(v.describe(0.9), "sharp");
    assert!((v.centroid("soft").expect("a term") - 0.5).abs() < 1e-12);
    assert!((Membership::Trapezoidal(0.0, 1.0, 2.0, 3.0).centroid() - 1.5).abs() < 1e-12);
    assert!((Membership::Triangular(0.0, 0.0, 3.0).centroid() - 1.0).abs() < 1e-12);
    assert!(v.centroid("crisp").is_err());
    let p = Scale { min: 1.0, max: 5.0 }.summarise(&[3.0, 4.0, 5.0]).expect("valid");
    assert_eq!((p.mean, p.spread, p.raters), (4.0, 1.0, 3));
    assert!((p.uncertainty() - 1.0 / 3f64.sqrt()).abs() < 1e-12);
}

fn smooth_set(n: usize) -> (DMatrix<f64>, DVector<f64>) {
    let x = DMatrix::from_fn(n, 2, |i, j| ((i * (j + 3)) as f64 * 0.731).sin());
    let y = DVector::from_iterator(n, (0..n).map(|i| (2.0 * x[(i, 0)]).tanh() + 0.5 * x[(i, 1)] * x[(i, 1)]));
    (x, y)
}

#[test]
fn both_optimisers_fit_a_smooth_function_better_than_a_line() {
    let (x, y) = smooth_set(200);
    let lin = Ridge { alpha: 0.0 }.fit(&x, &y).expect("fits").predict(&x).expect("predicts");
    let lin_err = rmse(lin.as_slice(), y.as_slice()).expect("same length");
    for method in [
        Method::LevenbergMarquardt { max_iterations: 300 },
        Method::Adam { learning_rate: 0.01, epochs: 1500, batch: 32 },
    ] {
        let regularisation = Regularisation::Fixed { weight_decay: 1e-4 };
        let t = TrainingParams { method, regularisation, early_stopping: None, ..TrainingParams::default() };
        let net = t.fit(&x, &y).expect("fits");
        let err = rmse(net.predict(&x).expect("predicts").as_slice(), y.as_slice()).expect("same length");
        assert!(err < 0.3 * lin_err, "{method:?}: {err} vs linear {lin_err}");
        assert_eq!(t.fit(&x, &y).expect("fits"), net, "seeded: the same network twice");
    }
}

#[test]
fn early_stopping_with_levenberg_marquardt_fits_without_restarting_the_solver() {
    // Noisy targets and a wide network: the held-out error stops the run; the solver is
    // watched, not restarted, so the fit is as good as a fixed number of steps and stays seeded.
    let (x, mut y) = smooth_set(200);
    for i in 0..y.len() {
        y[i] += 0.3 * ((i * 7919) as f64).sin();
    }
    let (xt, yt) = (x.rows(0, 150).into_owned(), y.rows(0, 150).into_owned());
    let (xh, yh) = (x.rows(150, 50).into_owned(), y.rows(150, 50).into_owned());
    let lin = Ridge { alpha: 0.0 }.fit(&xt, &yt).expect("fits").predict(&xh).expect("predicts");
    let lin_err = rmse(lin.as_slice(), yh.as_slice()).expect("same length");
    let t = TrainingParams {
        hidden: vec![16],
        method: Method::LevenbergMarquardt { max_iterations: 400 },
        regularisation: Regularisation::Fixed { weight_decay: 1e-6 },
        early_stopping: Some(EarlyStopping { validation: 0.2, patience: 2, every: 5 }),
        ..TrainingParams::default()
    };
    let net = t.fit(&xt, &yt).expect("fits");
    let err = rmse(net.predict(&xh).expect("predicts").as_slice(), yh.as_slice()).expect("same length");
    assert!(err.is_finite() && err < lin_err, "early-stopped network {err} vs linear {lin_err}");
    assert_eq!(t.fit(&xt, &yt).expect("fits"), net, "seeded: the same network twice");
}

/// `n` items in groups of three: a linear truth plus noise of deviation `noise`, or a smooth
/// nonlinear one.
fn grouped_set(n: usize, linear: bool, noise: f64) -> (DMatrix<f64>, DVector<f64>, Vec<usize>) {
    let x = DMatrix::from_fn(n, 3, |i, j| ((i * (j + 3)) as f64 * 0.731 + j as f64).sin() * 1.5);
    let mut rng = ChaCha12Rng::seed_from_u64(17);
    let normal = rand_distr::Normal::new(0.0, noise.max(1e-12)).expect("valid deviation");
    let y = DVector::from_fn(n, |i, _| {
        let t = if linear {
            0.6 * x[(i, 0)] - 0.4 * x[(i, 1)] + 0.2 * x[(i, 2)]
        } else {
            (2.0 * x[(i, 0)]).tanh() + 0.5 * x[(i, 1)] * x[(i, 1)] - 0.3 * (x[(i, 2)] * 2.0).sin()
        };
        t + rand_distr::Distribution::sample(&normal, &mut rng)
    });
    (x, y, (0..n).map(|i| i / 3).collect())
}

#[test]
fn bayesian_regularisation_holds_a_wide_network_on_a_small_noisy_set() {
    // 60 noisy items and 8 hidden units (41 parameters): with almost no decay the network
    // fits the noise; the evidence sets a prior that keeps it near the linear truth.
    let (x, y, _) = grouped_set(60, true, 0.6);
    let (xh, yh, _) = grouped_set(600, true, 0.0);
    let held = |regularisation| {
        let t = TrainingParams { regularisation, ..TrainingParams::default() };
        let net = t.fit(&x, &y).expect("fits");
        (rmse(net.predict(&xh).expect("predicts").as_slice(), yh.as_slice()).expect("same length"), net)
    };
    let (loose, _) = held(Regularisation::Fixed { weight_decay: 1e-6 });
    let (bayes, net) = held(Regularisation::Evidence);
    let ev = net.evidence.expect("Bayesian regularisation reports its evidence");
    assert!(bayes < 0.6 * loose, "Bayesian {bayes} vs unregularised {loose}");
    assert!(ev.gamma < 0.6 * 41.0, "fewer effective parameters than the 41: γ = {}", ev.gamma);
}

#[test]
fn the_evidence_chooses_the_linear_model_for_linear_noisy_data_and_a_network_otherwise() {
    let search = ModelSearch::default();
    let base = TrainingParams::default();
    let (x, y, g) = grouped_set(60, true, 0.6);
    let lin = search.select(&base, &x, &y, &g).expect("selects");
    assert!(lin.linear(), "linear noisy data: {:?}", lin.candidates);
    let (x, y, g) = grouped_set(150, false, 0.05);
    let nonlin = search.select(&base, &x, &y, &g).expect("selects");
    assert!(!nonlin.linear(), "a smooth nonlinear truth: {:?}", nonlin.candidates);
    assert_eq!(nonlin.candidates.len(), 4);
    // The inner grouped cross-validation agrees.
    let cv = ModelSearch { criterion: Criterion::GroupedCv { folds: 5 }, ..ModelSearch::default() };
    assert!(!cv.select(&base, &x, &y, &g).expect("selects").linear());
    let (x, y, g) = grouped_set(60, true, 0.6);
    assert!(cv.select(&base, &x, &y, &g).expect("selects").linear());
}

#[test]
fn a_panel_studys_factors_come_from_the_images_not_from_the_panel() {
    let spec = PanelSpec { sources: 10, ..PanelSpec::small_noisy() };
    let a = spec.generate(3).expect("generates");
    assert_eq!(a, spec.generate(3).expect("generates"), "deterministic");
    assert_eq!((a.target.len(), a.groups.iter().max().copied()), (30, Some(9)));
    // Another panel of the same images: the same factors, other scores.
    let other = PanelSpec { raters: 20, item_effect: 0.0, disagreement: 0.2, rater_bias: 0.0, ..spec };
    let b = other.generate(3).expect("generates");
    assert_eq!(a.features, b.features, "the factors depend on the images only");
    assert_ne!(a.target, b.target);
    // The item effect no factor sees lowers what any model of the factors can reach.
    let fit = |s: &Dataset| {
        let p =
            Ridge { alpha: 1e-3 }.fit(&s.features, &s.target).expect("fits").predict(&s.features).expect("predicts");
        pearson(p.as_slice(), s.target.as_slice()).expect("defined")
    };
    let big = PanelSpec { sources: 60, ..spec };
    let clean = PanelSpec { item_effect: 0.0, disagreement: 0.3, raters: 20, ..big };
    assert!(fit(&big.generate(5).expect("generates")) + 0.2 < fit(&clean.generate(5).expect("generates")));
    // Pooled sets.
    let both = Dataset::concat(&[a.clone(), b.clone()]).expect("joins");
    assert_eq!(both.target.len(), 60);
    assert_eq!(both.subset(&(30..60).collect::<Vec<_>>()).features, b.features);
}

#[test]
fn degenerate_sets_give_an_error_or_the_documented_behaviour() {
    let (x, y, g) = grouped_set(45, true, 0.3);
    let t = TrainingParams::default();
    let search = ModelSearch::default();
    // A constant factor keeps scale 1 (it standardises to zero) and a copied factor is only
    // collinear: both train, and the prior holds the copies' weights together.
    let mut with_constant = x.clone().insert_column(3, 4.0);
    let net = t.fit(&with_constant, &y).expect("a constant factor trains");
    assert!(net.predict(&with_constant).expect("predicts").iter().all(|v| v.is_finite()));
    with_constant.set_column(3, &x.column(0).into_owned());
    let copied = with_constant;
    assert!(search.select(&t, &copied, &y, &g).expect("a copied factor selects").linear(), "linear data");
    // Every score equal: the network predicts that score; correlation is undefined and says so.
    let flat = DVector::from_element(45, 3.0);
    let net = t.fit(&x, &flat).expect("equal scores train");
    assert!(net.predict(&x).expect("predicts").iter().all(|v| (v - 3.0).abs() < 1e-6));
    let folds = group_kfold(&g, 5, 1).expect("folds");
    assert!(matches!(
        cross_validate(&x, &flat, &folds, |a, b, c| t.fit(a, b)?.predict(c)),
        Err(Error::Undefined { .. })
    ));
    let e = Ensemble { training: t.clone(), members: 3, search: Some(search.clone()) };
    let model = e.fit_grouped(&x, &flat, &g).expect("equal scores fit");
    assert!(model.predict(&x).expect("predicts").iter().all(|p| p.value.is_finite() && p.interval.is_finite()));
    // Fewer groups than folds.
    let few: Vec<usize> = (0..45).map(|i| i % 3).collect();
    assert!(matches!(group_kfold(&few, 5, 1), Err(Error::TooFewSamples { samples: 3, folds: 5 })));
    let cv = ModelSearch { criterion: Criterion::GroupedCv { folds: 5 }, ..search };
    assert!(matches!(cv.select(&t, &x, &y, &few), Err(Error::TooFewSamples { .. })));
}

#[test]
fn the_ensemble_is_deterministic_and_gives_uncertainties() {
    let (x, y) = smooth_set(120);
    let e = Ensemble { training: TrainingParams::default(), members: 4, search: None };
    let a = e.fit(&x, &y).expect("fits");
    assert_eq!(a, e.fit(&x, &y).expect("fits"));
    let p = a.predict(&x).expect("predicts");
    assert!(p.iter().all(|q| q.uncertainty >= q.spread && q.uncertainty > 0.0));
    let imp = permutation_importance(|m| a.predict_values(m), &x, &y, 3, 1).expect("valid");
    assert!(imp[0] > 0.0 && imp[1] > 0.0);
    // The value is the mean of networks trained on all the data, the best by evidence of twice
    // as many initialisations; the bootstrap members only spread it.
    assert_eq!(a.value_networks.len(), 4);
    let evidence = |n: &fdv_nn::Network| n.evidence.expect("Bayesian").log_evidence;
    assert!(a.value_networks.windows(2).all(|w| evidence(&w[0]) >= evidence(&w[1])));
    let mean: DVector<f64> =
        a.value_networks.iter().map(|n| n.predict(&x).expect("predicts")).sum::<DVector<f64>>() / 4.0;
    assert!(p.iter().zip(mean.iter()).all(|(q, v)| (q.value - v).abs() < 1e-12));
    // The value's error by the .632+ bootstrap lies between its training error and the
    // out-of-bag error.
    let train = ((&mean - &y).norm_squared() / y.len() as f64).sqrt();
    let r = a.value_residual.expect("estimated");
    assert!(train <= r && r <= a.residual, "{train} ≤ {r} ≤ {}", a.residual);
    // A linear model has one optimum: one fit gives its value.
    let linear =
        Ensemble { training: TrainingParams { hidden: vec![], ..TrainingParams::default() }, members: 4, search: None };
    assert_eq!(linear.fit(&x, &y).expect("fits").value_networks.len(), 1);
}

#[test]
fn grouped_folds_keep_groups_whole() {
    let groups: Vec<usize> = (0..50).map(|i| i / 5).collect();
    let folds = group_kfold(&groups, 4, 9).expect("enough groups");
    let mut seen = [0; 50];
    for f in &folds {
        for &i in f {
            seen[i] += 1;
            assert!(f.iter().all(|&j| groups[j] != groups[i] || f.contains(&j)));
        }
        let gs: std::collections::BTreeSet<usize> = f.iter().map(|&i| groups[i]).collect();
        for g in gs {
            assert_eq!(f.iter().filter(|&&i| groups[i] == g).count(), 5, "group {g} split");
        }
    }
    assert!(seen.iter().all(|&s| s == 1));
    assert_eq!(kfold(10, 3, 1).expect("valid").iter().map(Vec::len).sum::<usize>(), 10);
}

#[test]
fn the_generated_set_is_deterministic_and_csv_round_trips() {
    let a = data::generate(24, 1, 5).expect("generates");
    assert_eq!(a, data::generate(24, 1, 5).expect("generates"));
    assert_eq!(a.features.ncols(), data::FACTORS.len());
    assert_eq!(a.target.len(), 5 * 25);
    assert!(a.target.iter().all(|t| (1.0..=5.0).contains(t)));
    let mut csv = String::from("group,qi,spread,");
    csv += &a.names.join(",");
    csv += "\n";
    for i in 0..a.target.len() {
        let f: Vec<String> = a.features.row(i).iter().map(|v| format!("{v:e}")).collect();
        csv += &format!("{},{:e},{:e},{}\n", a.groups[i], a.target[i], a.spread[i], f.join(","));
    }
    let b = Dataset::from_csv(&csv).expect("parses");
    assert_eq!(
        (b.features.clone(), b.target.clone(), b.groups.clone()),
        (a.features.clone(), a.target.clone(), a.groups.clone())
    );
}

mod bad_input {
    use super::*;

    #[test]
    fn images() {
        let a = scene(16);
        let b = scene(17);
        assert!(matches!(uqi(&a, &b), Err(Error::SizeMismatch { .. })));
        assert!(matches!(ssim(&a, &b), Err(Error::SizeMismatch { .. })));
        assert!(mse(&a, &b).is_err() && psnr(&a, &b).is_err());
        assert!(GrayImage::new(0, 5, vec![]).is_err(), "empty image");
        assert!(GrayImage::new(2, 2, vec![1.0; 3]).is_err(), "wrong pixel count");
        assert!(GrayImage::new(1, 1, vec![f64::NAN]).is_err(), "NaN pixel");
        let tiny = GrayImage::new(5, 5, vec![10.0; 25]).expect("valid");
        assert!(matches!(uqi(&tiny, &tiny), Err(Error::WindowTooLarge { .. })));
        assert!(matches!(ssim(&tiny, &tiny), Err(Error::WindowTooLarge { .. })));
        assert!(sharpness(&GrayImage::new(2, 2, vec![0.0; 4]).expect("valid")).is_err());
        // Constant images: the index follows Wang & Bovik's convention, its factors are undefined.
        let flat = GrayImage::new(8, 8, vec![100.0; 64]).expect("valid");
        assert_eq!(uqi(&flat, &flat).expect("defined"), 1.0);
        assert!(matches!(uqi_components(&flat, &flat, 8), Err(Error::Undefined { .. })));
        assert!(matches!(pearson(&[1.0, 1.0], &[1.0, 2.0]), Err(Error::Undefined { .. })));
        assert!(
            distort::blur(&a, -1.0).is_err()
                && distort::jpeg(&a, 0).is_err()
                && distort::contrast(&a, f64::NAN).is_err()
        );
        assert!(ssim_with(&a, &a, &SsimOptions { data_range: 0.0, ..SsimOptions::default() }).is_err());
    }

    #[test]
    fn ratings_folds_and_training_sets() {
        let scale = Scale { min: 1.0, max: 5.0 };
        assert!(matches!(scale.summarise(&[3.0, 6.0]), Err(Error::RatingOutOfScale { .. })));
        assert!(scale.summarise(&[]).is_err() && scale.summarise(&[f64::NAN]).is_err());
        assert!(matches!(kfold(3, 5, 0), Err(Error::TooFewSamples { samples: 3, folds: 5 })));
        assert!(matches!(group_kfold(&[0, 0, 1, 1], 3, 0), Err(Error::TooFewSamples { samples: 2, folds: 3 })));
        assert!(kfold(10, 1, 0).is_err());
        let (x, mut y) = smooth_set(20);
        let t = TrainingParams::default();
        assert!(t.fit(&x, &DVector::zeros(5)).is_err(), "shapes");
        y[3] = f64::INFINITY;
        assert!(t.fit(&x, &y).is_err(), "non-finite target");
        let (mut x2, y2) = smooth_set(20);
        x2[(0, 1)] = f64::NAN;
        assert!(t.fit(&x2, &y2).is_err() && Ridge { alpha: 1.0 }.fit(&x2, &y2).is_err(), "non-finite feature");
        assert!(TrainingParams { hidden: vec![0], ..TrainingParams::default() }.fit(&x2, &y2).is_err());
        assert!(
            Ensemble { training: t.clone(), members: 1, search: None }
                .fit(&smooth_set(20).0, &smooth_set(20).1)
                .is_err()
        );
        let net = t.fit(&smooth_set(20).0, &smooth_set(20).1).expect("fits");
        assert!(net.predict(&DMatrix::zeros(2, 3)).is_err(), "wrong input count");
        // Bayesian regularisation needs LM and no early stopping.
        let adam = Method::Adam { learning_rate: 0.01, epochs: 10, batch: 8 };
        assert!(TrainingParams { method: adam, ..t.clone() }.check().is_err());
        let stop = Some(EarlyStopping { validation: 0.2, patience: 2, every: 5 });
        assert!(TrainingParams { early_stopping: stop, ..t.clone() }.check().is_err());
        let negative = Regularisation::Fixed { weight_decay: -1.0 };
        assert!(TrainingParams { regularisation: negative, ..t.clone() }.check().is_err());
        // Model searches.
        let (x, y) = smooth_set(20);
        let groups: Vec<usize> = (0..20).map(|i| i / 2).collect();
        let search = ModelSearch::default();
        assert!(ModelSearch { hidden: vec![], ..search.clone() }.select(&t, &x, &y, &groups).is_err(), "no candidate");
        let restarts = Criterion::Evidence { restarts: 0 };
        assert!(ModelSearch { criterion: restarts, ..search.clone() }.select(&t, &x, &y, &groups).is_err());
        let folds = Criterion::GroupedCv { folds: 1 };
        assert!(ModelSearch { criterion: folds, ..search.clone() }.select(&t, &x, &y, &groups).is_err());
        let many = Criterion::GroupedCv { folds: 11 };
        assert!(ModelSearch { criterion: many, ..search.clone() }.select(&t, &x, &y, &groups).is_err(), "groups");
        let decays = ModelSearch {
            weight_decays: vec![f64::NAN],
            criterion: Criterion::GroupedCv { folds: 2 },
            ..search.clone()
        };
        assert!(decays.select(&t, &x, &y, &groups).is_err(), "NaN decay");
        assert!(search.select(&t, &x, &y, &groups[..5]).is_err(), "groups of the wrong length");
        // Panel studies.
        let spec = PanelSpec::small_noisy();
        for bad in [
            PanelSpec { size: 8, ..spec },
            PanelSpec { sources: 0, ..spec },
            PanelSpec { raters: 0, ..spec },
            PanelSpec { distortions: Some(0), ..spec },
            PanelSpec { distortions: Some(26), ..spec },
            PanelSpec { item_effect: -1.0, ..spec },
            PanelSpec { disagreement: f64::NAN, ..spec },
            PanelSpec { scale_use: f64::INFINITY, ..spec },
        ] {
            assert!(bad.generate(1).is_err(), "{bad:?}");
        }
        assert!(Dataset::concat(&[]).is_err());
        let mut renamed = data::generate(16, 1, 1).expect("generates");
        renamed.names[0] = "other".into();
        assert!(Dataset::concat(&[data::generate(16, 1, 1).expect("generates"), renamed]).is_err());
        assert!(LinguisticVariable::new("v", &[("a", Membership::Triangular(2.0, 1.0, 3.0))]).is_err());
        assert!(LinguisticVariable::three("v", ["a", "b", "c"], 1.0, 1.0).is_err());
    }

    #[test]
    fn csv_files() {
        assert!(matches!(Dataset::from_csv(""), Err(Error::Core(_))));
        assert!(matches!(Dataset::from_csv("qi,a\n1,2\n"), Err(Error::Csv { line: 1, .. })));
        assert!(matches!(Dataset::from_csv("group,qi,a\n1,2\n"), Err(Error::Csv { line: 2, .. })));
        assert!(matches!(Dataset::from_csv("group,qi,a\n1,2,3\n1,x,3\n"), Err(Error::Csv { line: 3, .. })));
        assert!(matches!(Dataset::from_csv("group,qi,a\n1,2,inf\n"), Err(Error::Csv { line: 2, .. })));
        assert!(matches!(Dataset::from_csv("group,qi,a\n"), Err(Error::Core(_))));
        assert!(Dataset::from_csv("group,qi\n1,2\n").is_err(), "no factors");
        assert!(
            matches!(Dataset::from_csv("group,qi,fold,a\n1,2,-1,3\n"), Err(Error::Csv { line: 2, .. })),
            "negative fold"
        );
        let given = Dataset::from_csv("group,qi,fold,a\n1,2,1,3\n2,3,0,4\n").expect("valid");
        assert_eq!((given.fold, given.names), (Some(vec![1, 0]), vec!["a".to_owned()]));
        // Errors name the line and the column.
        let e = Dataset::from_csv("group,qi,psnr\nlena,3.5,31\nlena,x,30\n").expect_err("not a number").to_string();
        assert!(e.contains("line 3") && e.contains("`qi`"), "{e}");
        let e = Dataset::from_csv("group,qi,psnr\r\nlena,3.5,31\r\nlena,3.1\r\n").expect_err("ragged").to_string();
        assert!(e.contains("line 3") && e.contains("2 cells for 3 columns"), "{e}");
        let e = Dataset::from_csv("group,qi,psnr\n\"lena,3.5,31\n").expect_err("open quote").to_string();
        assert!(e.contains("line"), "{e}");
        assert!(matches!(Dataset::from_csv("group,qi,psnr\n,3.5,31\n"), Err(Error::Csv { line: 2, .. })), "no group");
        assert!(matches!(Dataset::from_csv("group,,psnr\na,3.5,31\n"), Err(Error::Csv { line: 1, .. })), "no name");
    }

    #[test]
    fn csv_files_from_spreadsheets_and_pandas() {
        // A spreadsheet's export: byte-order mark, CRLF, quoted names with commas, a blank line.
        let sheet = "\u{feff}group,qi,\"psnr, dB\",ssim\r\n\"lena, 512\",3.5,31.2,0.91\r\n\r\nbaboon,2.5,28.0,0.80\r\n\"lena, 512\",4.0,33.0,0.95\r\n";
        let d = Dataset::from_csv(sheet).expect("reads");
        assert_eq!(d.names, vec!["psnr, dB".to_owned(), "ssim".to_owned()]);
        assert_eq!(d.groups, vec![0, 1, 0]);
        assert_eq!(d.group_names, vec!["lena, 512".to_owned(), "baboon".to_owned()]);
        assert_eq!(d.target.as_slice(), &[3.5, 2.5, 4.0]);
        // pandas' to_csv: an unnamed index column first.
        let pandas = ",group,qi,psnr\n0,7,3.5,31\n1,7,2.0,25\n2,9,4.5,36\n";
        let p = Dataset::from_csv(pandas).expect("reads");
        assert_eq!((p.names.clone(), p.groups.clone()), (vec!["psnr".to_owned()], vec![7, 7, 9]));
        assert!(p.group_names.is_empty(), "numbered groups keep their numbers");
        let named = "Unnamed: 0,group,qi,psnr\n0,a,3.5,31\n1,b,2.0,25\n";
        assert_eq!(Dataset::from_csv(named).expect("reads").names, vec!["psnr".to_owned()]);
    }
}

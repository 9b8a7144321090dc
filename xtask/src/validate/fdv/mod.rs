//! Claims `fdv.*`: the quantitative factors against their definitions and closed forms, the
//! network against a linear baseline under grouped cross-validation, and the calibration of the
//! quality index's uncertainty (Paper VIII).

use anyhow::Result;
use fdv_nn::nalgebra::DVector;
use fdv_nn::{
    Dataset, Ensemble, GrayImage, Pattern, Ridge, SsimOptions, TrainingParams, Window, cross_validate, data,
    group_kfold, permutation_importance, procedural, psnr, rmse, ssim_with, uqi, uqi_with,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde_json::json;

use super::{Check, Claim, Context, stats, worst};

mod figures;
use figures::{plot_levels, plot_predictions};

const FOLDS: usize = 5;

/// The network claims' control.
const MISALIGNED: &str = "the network trained on targets shuffled against their rows (a join on the wrong key)";

/// Runs every `fdv.*` claim and writes the FDV plots.
pub fn run(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut claims = metric_claims(ctx)?;
    claims.extend(model_claims(ctx)?);
    Ok(claims)
}

/// The per-window UQI straight from its definition (population moments), averaged over windows.
fn uqi_direct(x: &GrayImage, y: &GrayImage, b: usize) -> f64 {
    let (mut total, mut count) = (0.0, 0usize);
    for oy in 0..=x.height() - b {
        for ox in 0..=x.width() - b {
            let px: Vec<f64> = (0..b * b).map(|k| x.at(ox + k % b, oy + k / b)).collect();
            let py: Vec<f64> = (0..b * b).map(|k| y.at(ox + k % b, oy + k / b)).collect();
            let n = (b * b) as f64;
            let (mx, my) = (px.iter().sum::<f64>() / n, py.iter().sum::<f64>() / n);
            let vx = px.iter().map(|v| (v - mx).powi(2)).sum::<f64>() / n;
            let vy = py.iter().map(|v| (v - my).powi(2)).sum::<f64>() / n;
            let cxy = px.iter().zip(&py).map(|(a, c)| (a - mx) * (c - my)).sum::<f64>() / n;
            total += 4.0 * cxy * mx * my / ((vx + vy) * (mx * mx + my * my));
            count += 1;
        }
    }
    total / count as f64
}

/// SSIM of one uniform window from its definition.
fn ssim_direct(x: &GrayImage, y: &GrayImage, sample: bool) -> f64 {
    let n = x.pixels().len() as f64;
    let norm = if sample { n - 1.0 } else { n };
    let (mx, my) = (x.pixels().iter().sum::<f64>() / n, y.pixels().iter().sum::<f64>() / n);
    let vx = x.pixels().iter().map(|v| (v - mx).powi(2)).sum::<f64>() / norm;
    let vy = y.pixels().iter().map(|v| (v - my).powi(2)).sum::<f64>() / norm;
    let cxy = x.pixels().iter().zip(y.pixels()).map(|(a, b)| (a - mx) * (b - my)).sum::<f64>() / norm;
    let (c1, c2) = ((0.01f64 * 255.0).powi(2), (0.03f64 * 255.0).powi(2));
    ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
}

fn metric_claims(ctx: &mut Context) -> Result<Vec<Claim>> {
    let mut rng = ChaCha12Rng::seed_from_u64(ctx.seed_for("fdv.metrics"));
    let images: Vec<GrayImage> = Pattern::ALL
        .iter()
        .enumerate()
        .map(|(i, &p)| procedural::render(p, 48, i as u64 + 1))
        .collect::<Result<_, _>>()?;
    // Each measurement with its control, `[real, broken]` (swapped under fault injection).
    let swap = |real: f64, broken: f64| -> [f64; 2] {
        let (a, b) = ctx.pick(real, broken);
        [a, b]
    };
    let fold = |acc: &mut [f64; 2], v: [f64; 2]| {
        acc[0] = worst(acc[0], v[0]);
        acc[1] = worst(acc[1], v[1]);
    };
    let (mut identity, mut symmetry, mut direct, mut affine) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
    let (mut direct_cases, mut affine_cases) = (0usize, 0usize);
    for x in &images {
        let brighter = x.map(|v| v + 1.0);
        fold(&mut identity, swap((uqi(x, x)? - 1.0).abs(), (uqi(x, &brighter)? - 1.0).abs()));
        let y = fdv_nn::Distortion::Noise(8.0).apply(x, &mut rng)?;
        fold(&mut symmetry, swap((uqi(x, &y)? - uqi(&y, x)?).abs(), (uqi(x, &y)? - uqi_with(&y, x, 7)?).abs()));
        // Against the per-window definition (10 × 10 crops: nine 8 × 8 windows).
        let crop = |g: &GrayImage| GrayImage::from_fn(10, 10, |i, j| g.at(i + 7, j + 5));
        let (cx, cy) = (crop(x)?, crop(&y)?);
        if fdv_nn::contrast(&cx) > 1.0 && fdv_nn::contrast(&cy) > 1.0 {
            let d = uqi_direct(&cx, &cy, 8);
            fold(&mut direct, swap((uqi_with(&cx, &cy, 8)? - d).abs(), (uqi_with(&cx, &cy, 7)? - d).abs()));
            direct_cases += 1;
        }
        // y = a x + b on one window: Q = [2 x̄ ȳ / (x̄² + ȳ²)] · [2a / (1 + a²)].
        let (a, b) = (rng.random_range(0.3..0.9), rng.random_range(5.0..40.0));
        let window = GrayImage::from_fn(8, 8, |i, j| x.at(i + 20, j + 20))?;
        if fdv_nn::contrast(&window) > 1.0 {
            let lin = window.map(|v| a * v + b);
            let (mx, my) = (fdv_nn::brightness(&window), fdv_nn::brightness(&lin));
            let closed = 2.0 * mx * my / (mx * mx + my * my) * 2.0 * a / (1.0 + a * a);
            // The control's closed form forgets the offset b in the mean (ȳ taken as a x̄).
            let no_offset = 2.0 * mx * (a * mx) / (mx * mx + a * a * mx * mx) * 2.0 * a / (1.0 + a * a);
            let q = uqi_with(&window, &lin, 8)?;
            fold(&mut affine, swap((q - closed).abs(), (q - no_offset).abs()));
            affine_cases += 1;
        }
    }
    // SSIM and PSNR on hand-computed cases: one 7 × 7 uniform window; a constant offset.
    let (mut ssim_err, mut psnr_err) = ([0.0; 2], [0.0; 2]);
    for _ in 0..20 {
        let x = GrayImage::from_fn(7, 7, |_, _| rng.random_range(0.0..255.0))?;
        let y = GrayImage::new(
            7,
            7,
            x.pixels().iter().map(|v| (v + rng.random_range(-30.0..30.0)).clamp(0.0, 255.0)).collect(),
        )?;
        for sample in [false, true] {
            let opts = |sample_covariance| SsimOptions {
                window: Window::Uniform(7),
                sample_covariance,
                ..SsimOptions::wang2004()
            };
            // The control mixes the moments: the library's sample-moment SSIM against the
            // population definition and the other way round.
            let d = ssim_direct(&x, &y, sample);
            fold(
                &mut ssim_err,
                swap((ssim_with(&x, &y, &opts(sample))? - d).abs(), (ssim_with(&x, &y, &opts(!sample))? - d).abs()),
            );
        }
        let delta: f64 = rng.random_range(1.0..20.0);
        let x = GrayImage::from_fn(16, 16, |i, j| 100.0 + (i + j) as f64)?;
        let shifted = x.map(|v| v + delta);
        let closed = |d: f64| 10.0 * (255.0f64 * 255.0 / (d * d)).log10();
        let measured = psnr(&x, &shifted)?;
        fold(&mut psnr_err, swap((measured - closed(delta)).abs(), (measured - closed(delta + 1.0)).abs()));
    }
    for x in &images {
        let s = ssim_with(x, x, &SsimOptions::wang2004())?;
        fold(&mut ssim_err, swap((s - 1.0).abs(), 0.0));
    }
    let tol = Check::AtMost(1e-12);
    // A comparison that ran on too few cases proves nothing.
    let enough = |v: f64, cases: usize| if cases >= 3 { v } else { f64::NAN };
    let [identity, identity_c] = identity;
    let [symmetry, symmetry_c] = symmetry;
    let [direct, direct_c] = direct;
    let [affine, affine_c] = affine;
    let [ssim_err, ssim_c] = ssim_err;
    let [psnr_err, psnr_c] = psnr_err;
    Ok(vec![
        Claim::new(
            "fdv.uqi.identity",
            "closed form",
            "UQI of an image with itself is 1 (max |Q − 1| over the procedural images)",
            "Wang & Bovik 2002",
            tol,
            identity,
        )
        .samples(images.len())
        .control("the second copy brightened by one grey level, Q(x, x + 1)", identity_c),
        Claim::new(
            "fdv.uqi.symmetry",
            "closed form",
            "UQI is symmetric, Q(x, y) = Q(y, x) (max difference)",
            "Wang & Bovik 2002",
            tol,
            symmetry,
        )
        .samples(images.len())
        .control("the two orders computed with different windows (8 and 7 pixels)", symmetry_c),
        Claim::new(
            "fdv.uqi.definition",
            "closed form",
            "UQI equals the per-window definition averaged over nine 8 × 8 windows (max difference)",
            "direct moments per window",
            Check::AtMost(1e-9),
            enough(direct, direct_cases),
        )
        .samples(direct_cases)
        .control("the library's UQI on 7 × 7 windows against the 8 × 8 definition", enough(direct_c, direct_cases)),
        Claim::new(
            "fdv.uqi.affine",
            "closed form",
            "For y = a x + b in one window, Q = [2x̄ȳ/(x̄² + ȳ²)] · [2a/(1 + a²)] (max difference)",
            "closed form (correlation 1)",
            Check::AtMost(1e-9),
            enough(affine, affine_cases),
        )
        .samples(affine_cases)
        .control("the closed form without the offset b in the mean (ȳ taken as a x̄)", enough(affine_c, affine_cases)),
        Claim::new(
            "fdv.ssim.definition",
            "closed form",
            "SSIM equals its definition on one 7 × 7 window (population and sample moments), and SSIM(x, x) = 1 (max difference)",
            "Wang et al. 2004",
            Check::AtMost(1e-9),
            ssim_err,
        )
        .samples(40 + images.len())
        .control("the moments mixed up: sample-moment SSIM against the population definition and back", ssim_c),
        Claim::new(
            "fdv.psnr.definition",
            "closed form",
            "PSNR of a constant offset δ is 10 log10(255²/δ²) (max difference, dB)",
            "definition",
            tol,
            psnr_err,
        )
        .samples(20)
        .control("against the closed form of an offset one grey level larger (δ + 1)", psnr_c),
    ])
}

/// Out-of-fold predictions with uncertainties, from ensembles trained without each fold.
fn held_out(set: &Dataset, folds: &[Vec<usize>], ensemble: &Ensemble) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = set.target.len();
    let (mut value, mut u) = (vec![0.0; n], vec![0.0; n]);
    for test in folds {
        let train: Vec<usize> = (0..n).filter(|i| !test.contains(i)).collect();
        let yt = DVector::from_iterator(train.len(), train.iter().map(|&i| set.target[i]));
        let groups: Vec<usize> = train.iter().map(|&i| set.groups[i]).collect();
        let model = ensemble.fit_grouped(&set.features.select_rows(&train), &yt, &groups)?;
        for (k, p) in model.predict(&set.features.select_rows(test))?.into_iter().enumerate() {
            value[test[k]] = p.value;
            u[test[k]] = p.uncertainty;
        }
    }
    Ok((value, u))
}

fn model_claims(ctx: &mut Context) -> Result<Vec<Claim>> {
    let set = data::generate(64, 3, ctx.seed_for("fdv.data"))?;
    let folds = group_kfold(&set.groups, FOLDS, ctx.seed_for("fdv.folds"))?;
    let training = TrainingParams { seed: ctx.seed_for("fdv.training"), ..TrainingParams::default() };
    let ridge = Ridge { alpha: 1e-3 };
    let lin = cross_validate(&set.features, &set.target, &folds, |x, y, t| ridge.fit(x, y)?.predict(t))?;
    // The network's control is trained on targets shuffled against their rows (a join on the
    // wrong key).
    let shuffle_seed = ctx.seed_for("fdv.misaligned");
    let misaligned = |y: &DVector<f64>| {
        use rand::seq::SliceRandom;
        let mut order: Vec<usize> = (0..y.len()).collect();
        order.shuffle(&mut ChaCha12Rng::seed_from_u64(shuffle_seed));
        DVector::from_fn(y.len(), |i, _| y[order[i]])
    };
    let (nn, nn_broken) = ctx.controlled(|broken| {
        Ok(cross_validate(&set.features, &set.target, &folds, |x, y, t| {
            if broken { training.fit(x, &misaligned(y))?.predict(t) } else { training.fit(x, y)?.predict(t) }
        })?)
    })?;
    // "Must beat" with its sampling error: the 95 % bootstrap interval over image sources
    // (groups) of the network's correlation minus ridge's; its lower end must exceed zero.
    let mut sources: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, g) in set.groups.iter().enumerate() {
        sources.entry(*g).or_default().push(i);
    }
    let sources: Vec<Vec<usize>> = sources.into_values().collect();
    let seed = ctx.seed_for("fdv.bootstrap");
    let lower = |net: &fdv_nn::CvScores, corr: fn(&[f64], &[f64]) -> fdv_nn::Result<f64>| {
        stats::bootstrap_interval(&sources, 1000, 0.95, seed, |groups| {
            let items: Vec<usize> = groups.iter().flat_map(|g| g.iter().copied()).collect();
            let pick = |v: &[f64]| items.iter().map(|&i| v[i]).collect::<Vec<_>>();
            let y = pick(set.target.as_slice());
            match (corr(&pick(&net.predictions), &y), corr(&pick(&lin.predictions), &y)) {
                (Ok(a), Ok(b)) => a - b,
                _ => f64::NAN,
            }
        })
        .0
    };
    let ensemble = Ensemble { training: training.clone(), members: 10, search: None };
    let (value, u) = held_out(&set, &folds, &ensemble)?;
    // The calibration control understates every uncertainty by half.
    let covered = |scale: f64| {
        value.iter().zip(&u).zip(set.target.iter()).filter(|((v, u), t)| (*v - *t).abs() <= scale * **u).count() as f64
            / value.len() as f64
    };
    let (scale, scale_broken) = ctx.pick(1.0, 0.5);
    let (coverage, coverage_broken) = (covered(scale), covered(scale_broken));
    // The held-out errors of one source image's items are correlated (they share the source's
    // content and its fold), so the items are no independent binomial trials: the tolerance is
    // the half-width of the 99 % bootstrap interval of the covered share over the sources,
    // never less than the binomial interval of the items.
    let inside: Vec<bool> =
        value.iter().zip(&u).zip(set.target.iter()).map(|((v, u), t)| (*v - *t).abs() <= *u).collect();
    let (lo, hi) = stats::bootstrap_interval(&sources, 2000, 0.99, ctx.seed_for("fdv.calibration"), |groups| {
        let (hit, all) = groups
            .iter()
            .flat_map(|g| g.iter())
            .fold((0usize, 0usize), |(h, a), &i| (h + usize::from(inside[i]), a + 1));
        hit as f64 / all as f64
    });
    let binomial_items = stats::binomial_half_width(0.683, value.len(), 2.576);
    let binomial = worst(binomial_items, (hi - lo) / 2.0);
    let ens_rmse = rmse(&value, set.target.as_slice())?;
    let panel_u: f64 = (set.spread.iter().zip(&set.raters).map(|(s, r)| s * s / *r as f64).sum::<f64>()
        / set.spread.len() as f64)
        .sqrt();
    let mean_u = u.iter().sum::<f64>() / u.len() as f64;
    // Which factors matter: permutation importance of a model trained on the first four folds,
    // scored on the fifth.
    let train: Vec<usize> = folds[..FOLDS - 1].iter().flatten().copied().collect();
    let test = &folds[FOLDS - 1];
    let yt = DVector::from_iterator(train.len(), train.iter().map(|&i| set.target[i]));
    let model = training.fit(&set.features.select_rows(&train), &yt)?;
    let yv = DVector::from_iterator(test.len(), test.iter().map(|&i| set.target[i]));
    let importance = permutation_importance(
        |x| model.predict(x),
        &set.features.select_rows(test),
        &yv,
        5,
        ctx.seed_for("fdv.importance"),
    )?;
    let importance: serde_json::Map<String, serde_json::Value> =
        set.names.iter().zip(&importance).map(|(n, v)| (n.clone(), json!(v))).collect();
    plot_predictions(ctx, &set, &value, &u)?;
    plot_levels(ctx, &set, &value)?;
    let summary = json!({
        "items": set.target.len(), "groups": FOLDS, "factors": set.names,
        "ridge": {"rmse": lin.rmse, "pearson": lin.pearson, "spearman": lin.spearman},
        "network": {"rmse": nn.rmse, "pearson": nn.pearson, "spearman": nn.spearman},
        "ensemble_rmse": ens_rmse,
    });
    Ok(vec![
        Claim::new(
            "fdv.nn.rmse",
            "VIII",
            "Grouped 5-fold CV (no image in both train and test): network RMSE / linear-regression RMSE",
            "the network must beat the ridge baseline",
            Check::AtMost(0.9),
            nn.rmse / lin.rmse,
        )
        .samples(set.target.len())
        .with("scores", summary)
        .control(MISALIGNED, nn_broken.rmse / lin.rmse),
        Claim::new(
            "fdv.nn.pearson",
            "VIII",
            "Grouped CV: Pearson correlation with the panel mean, network − linear (lower end of the 95 % bootstrap interval over image sources)",
            "the network must beat the ridge baseline beyond the sampling error",
            Check::Above(0.0),
            lower(&nn, fdv_nn::pearson),
        )
        .samples(sources.len())
        .with("difference", json!(nn.pearson - lin.pearson))
        .control(MISALIGNED, lower(&nn_broken, fdv_nn::pearson)),
        Claim::new(
            "fdv.nn.spearman",
            "VIII",
            "Grouped CV: Spearman correlation with the panel mean, network − linear (lower end of the 95 % bootstrap interval over image sources)",
            "the network must beat the ridge baseline beyond the sampling error",
            Check::Above(0.0),
            lower(&nn, fdv_nn::spearman),
        )
        .samples(sources.len())
        .with("difference", json!(nn.spearman - lin.spearman))
        .control(MISALIGNED, lower(&nn_broken, fdv_nn::spearman)),
        Claim::new(
            "fdv.qi.calibration",
            "VIII",
            "Share of held-out panel means within ± the predicted standard uncertainty (bootstrap ensemble)",
            "a standard uncertainty covers about 68.3 %; the tolerance is the half-width of the 99 % bootstrap interval over the image sources (whose items share their held-out error), at least the 99 % binomial interval of the items",
            Check::Absolute { reference: 0.683, tolerance: binomial },
            coverage,
        )
        .samples(value.len())
        .with("sources", json!(sources.len()))
        .with("bootstrap_99_over_sources", json!([lo, hi]))
        .with("binomial_99_half_width_by_items", json!(binomial_items))
        .with("within_binomial_by_items", json!((coverage - 0.683).abs() <= binomial_items))
        .control("every uncertainty understated by half", coverage_broken)
        .with("mean_uncertainty", json!(mean_u))
        .with("ensemble_rmse", json!(ens_rmse))
        .with("panel_uncertainty_of_mean", json!(panel_u))
        .with("permutation_importance", json!(importance)),
    ])
}

fn kinds(set: &Dataset) -> Vec<String> {
    let mut k: Vec<String> = set.info.iter().flatten().map(|i| i.kind.clone()).collect();
    k.dedup();
    k.sort();
    k.dedup();
    k
}

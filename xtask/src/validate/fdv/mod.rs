//! Claims `fdv.*`: the quantitative factors against their definitions and closed forms, the
//! network against a linear baseline under grouped cross-validation, and the calibration of the
//! quality index's uncertainty (Paper VIII).

use anyhow::{Context as _, Result};
use fdv_nn::nalgebra::DVector;
use fdv_nn::{
    Criterion, Dataset, Ensemble, GrayImage, ModelSearch, PanelSpec, Pattern, Ridge, SsimOptions, TrainingParams,
    Window, cross_validate, group_kfold, permutation_importance, procedural, psnr, rmse, ssim_with, uqi, uqi_with,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use serde_json::json;

use super::{Check, Claim, Context, stats, worst};

mod figures;
use figures::{plot_levels, plot_predictions};

const FOLDS: usize = 5;

/// The large preset's control.
const MISALIGNED: &str = "the network trained on targets shuffled against their rows (a join on the wrong key)";

/// The small preset's control.
const NO_PRIOR: &str = "the prior switched off: 8 hidden units, weight decay 1e-6, no model search (it overfits)";

/// How a study's control breaks the quality index.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Broken {
    /// Training targets shuffled against their rows.
    Shuffled,
    /// No prior: a wide network, almost no decay, no model search.
    NoPrior,
}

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

/// Out-of-fold quality indices of one preset: the ensemble's values and interval half-widths
/// and the hidden sizes its model search chose per fold.
#[derive(Clone)]
struct HeldOut {
    value: Vec<f64>,
    u: Vec<f64>,
    chosen: Vec<Vec<usize>>,
}

/// Out-of-fold predictions with uncertainties, from ensembles trained without each fold;
/// with `shuffle`, the training targets are first shuffled against their rows (the control: a
/// join on the wrong key; the held-out items are still scored against their own targets).
fn held_out(set: &Dataset, folds: &[Vec<usize>], ensemble: &Ensemble, shuffle: Option<u64>) -> Result<HeldOut> {
    let mut y = set.target.clone();
    if let Some(seed) = shuffle {
        use rand::seq::SliceRandom;
        let mut order: Vec<usize> = (0..y.len()).collect();
        order.shuffle(&mut ChaCha12Rng::seed_from_u64(seed));
        y = DVector::from_fn(y.len(), |i, _| set.target[order[i]]);
    }
    let cv = ensemble.cross_validate(&set.features, &y, &set.groups, folds)?;
    let chosen = cv
        .selections
        .iter()
        .map(|s| s.as_ref().map_or_else(|| ensemble.training.hidden.clone(), |s| s.chosen.hidden.clone()))
        .collect();
    Ok(HeldOut { value: cv.values(), u: cv.predictions.iter().map(|p| p.interval).collect(), chosen })
}

/// One preset over `seeds` generated sets, pooled (each set's sources kept apart): ridge's
/// and the quality network's grouped cross-validated predictions, and the network's on
/// shuffled training targets (the control).
struct Study {
    set: Dataset,
    ridge: Vec<f64>,
    nn: HeldOut,
    broken: HeldOut,
    sources: Vec<Vec<usize>>,
    seeds: usize,
}

fn study(ctx: &Context, name: &str, spec: &PanelSpec, seeds: usize, members: usize, control: Broken) -> Result<Study> {
    let sets = (0..seeds as u64)
        .map(|k| {
            let set = spec.generate(ctx.seed_for(&format!("fdv.{name}.data")).wrapping_add(k))?;
            let folds = group_kfold(&set.groups, FOLDS, ctx.seed_for("fdv.folds").wrapping_add(k))?;
            Ok((set, folds))
        })
        .collect::<Result<Vec<_>>>()?;
    study_of(ctx, sets, members, Some(control))
}

/// [`study`] on given sets and their folds; without a `control`, the study's broken
/// predictions are its own (nothing is judged against them).
fn study_of(
    ctx: &Context,
    sets: Vec<(Dataset, Vec<Vec<usize>>)>,
    members: usize,
    control: Option<Broken>,
) -> Result<Study> {
    let seeds = sets.len();
    let training = TrainingParams { seed: ctx.seed_for("fdv.training"), ..TrainingParams::default() };
    let search = ModelSearch { criterion: Criterion::Evidence { restarts: ctx.size(3, 2) }, ..ModelSearch::default() };
    let ensemble = Ensemble { training: training.clone(), members, search: Some(search) };
    let loose = TrainingParams {
        hidden: vec![8],
        regularisation: fdv_nn::Regularisation::Fixed { weight_decay: 1e-6 },
        ..training
    };
    let unregularised = Ensemble { training: loose, members, search: None };
    let ridge = Ridge { alpha: 1e-3 };
    let mut parts: Vec<(Dataset, Vec<f64>, HeldOut, HeldOut)> = Vec::with_capacity(seeds);
    for (k, (set, folds)) in (0u64..).zip(sets) {
        let lin = cross_validate(&set.features, &set.target, &folds, |x, y, t| ridge.fit(x, y)?.predict(t))?;
        let shuffle = ctx.seed_for("fdv.misaligned").wrapping_add(k);
        let (nn, broken) = match control {
            None => {
                let nn = held_out(&set, &folds, &ensemble, None)?;
                (nn.clone(), nn)
            }
            Some(control) => ctx.controlled(|broken| match (broken, control) {
                (false, _) => held_out(&set, &folds, &ensemble, None),
                (true, Broken::Shuffled) => held_out(&set, &folds, &ensemble, Some(shuffle)),
                (true, Broken::NoPrior) => held_out(&set, &folds, &unregularised, None),
            })?,
        };
        parts.push((set, lin.predictions, nn, broken));
    }
    // Pool the sets, numbering the sources of set k after those of the sets before it.
    let mut offset = 0;
    let mut sets = Vec::with_capacity(seeds);
    let (mut ridge, mut nn, mut broken) = (
        Vec::new(),
        HeldOut { value: vec![], u: vec![], chosen: vec![] },
        HeldOut { value: vec![], u: vec![], chosen: vec![] },
    );
    for (mut set, lin, a, b) in parts {
        let next = offset + set.groups.iter().max().map_or(0, |g| g + 1);
        set.groups.iter_mut().for_each(|g| *g += offset);
        offset = next;
        sets.push(set);
        ridge.extend(lin);
        for (pool, part) in [(&mut nn, a), (&mut broken, b)] {
            pool.value.extend(part.value);
            pool.u.extend(part.u);
            pool.chosen.extend(part.chosen);
        }
    }
    let set = Dataset::concat(&sets)?;
    let mut by_source: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, g) in set.groups.iter().enumerate() {
        by_source.entry(*g).or_default().push(i);
    }
    Ok(Study { set, ridge, nn, broken, sources: by_source.into_values().collect(), seeds })
}

impl Study {
    /// The `level` bootstrap interval over the sources of `stat(network, ridge, target)` on
    /// the resampled items.
    fn interval(&self, net: &[f64], seed: u64, stat: impl Fn(&[f64], &[f64], &[f64]) -> f64) -> (f64, f64) {
        stats::bootstrap_interval(&self.sources, 1000, 0.95, seed, |groups| {
            let items: Vec<usize> = groups.iter().flat_map(|g| g.iter().copied()).collect();
            let pick = |v: &[f64]| items.iter().map(|&i| v[i]).collect::<Vec<_>>();
            stat(&pick(net), &pick(&self.ridge), &pick(self.set.target.as_slice()))
        })
    }

    /// How often each hidden size was chosen over the folds and seeds.
    fn chosen(&self) -> serde_json::Value {
        let mut count: std::collections::BTreeMap<String, usize> = Default::default();
        for h in &self.nn.chosen {
            *count.entry(if h.is_empty() { "linear".to_owned() } else { format!("{h:?}") }).or_default() += 1;
        }
        json!(count)
    }

    fn scores(&self) -> Result<serde_json::Value> {
        let t = self.set.target.as_slice();
        let score = |p: &[f64]| -> Result<serde_json::Value> {
            Ok(json!({"rmse": rmse(p, t)?, "pearson": fdv_nn::pearson(p, t)?, "spearman": fdv_nn::spearman(p, t)?}))
        };
        Ok(json!({
            "items": t.len(), "sources": self.sources.len(), "sets": self.seeds, "folds": FOLDS,
            "factors": self.set.names, "ridge": score(&self.ridge)?, "network": score(&self.nn.value)?,
            "chosen_hidden_units": self.chosen(),
        }))
    }

    /// The calibration claim of this study's uncertainties.
    fn calibration(&self, ctx: &Context, id: &str, which: &str) -> Result<Claim> {
        // The real quality index: under `--inject-controls` the study's `nn` is the model
        // claims' broken one, and this claim's own control is a different fault.
        let real = if ctx.inject { &self.broken } else { &self.nn };
        let (value, u, set) = (&real.value, &real.u, &self.set);
        // The calibration control understates every uncertainty by half.
        let covered = |scale: f64| {
            value.iter().zip(u).zip(set.target.iter()).filter(|((v, u), t)| (*v - *t).abs() <= scale * **u).count()
                as f64
                / value.len() as f64
        };
        let (scale, scale_broken) = ctx.pick(1.0, 0.5);
        // The held-out errors of one source's items are correlated (they share its content and
        // its fold): the tolerance is the half-width of the 99 % bootstrap interval of the
        // covered share over the sources, never less than the binomial interval of the items.
        let inside: Vec<bool> =
            value.iter().zip(u).zip(set.target.iter()).map(|((v, u), t)| (*v - *t).abs() <= *u).collect();
        let (lo, hi) = stats::bootstrap_interval(&self.sources, 2000, 0.99, ctx.seed_for(id), |groups| {
            let (hit, all) = groups
                .iter()
                .flat_map(|g| g.iter())
                .fold((0usize, 0usize), |(h, a), &i| (h + usize::from(inside[i]), a + 1));
            hit as f64 / all as f64
        });
        let binomial_items = stats::binomial_half_width(0.683, value.len(), 2.576);
        let binomial = worst(binomial_items, (hi - lo) / 2.0);
        let coverage = covered(scale);
        let panel_u: f64 = (set.spread.iter().zip(&set.raters).map(|(s, r)| s * s / *r as f64).sum::<f64>()
            / set.spread.len() as f64)
            .sqrt();
        Ok(Claim::new(
            id,
            "VIII",
            &format!("{which}: share of held-out panel means within the quality index's 68.3 % interval ± k u (standard uncertainty u of the bootstrap ensemble over sources, coverage factor k from its out-of-bag errors; grouped 5-fold CV)"),
            "the interval's stated coverage, 68.3 %; the tolerance is the half-width of the 99 % bootstrap interval over the sources (whose items share their held-out error), at least the 99 % binomial interval of the items",
            Check::Absolute { reference: 0.683, tolerance: binomial },
            coverage,
        )
        .samples(value.len())
        .with("sources", json!(self.sources.len()))
        .with("bootstrap_99_over_sources", json!([lo, hi]))
        .with("binomial_99_half_width_by_items", json!(binomial_items))
        .with("within_binomial_by_items", json!((coverage - 0.683).abs() <= binomial_items))
        .control("every interval understated by half", covered(scale_broken))
        .with("mean_interval", json!(u.iter().sum::<f64>() / u.len() as f64))
        .with("panel_uncertainty_of_mean", json!(panel_u)))
    }
}

fn difference(corr: fn(&[f64], &[f64]) -> fdv_nn::Result<f64>) -> impl Fn(&[f64], &[f64], &[f64]) -> f64 {
    move |a, b, t| match (corr(a, t), corr(b, t)) {
        (Ok(a), Ok(b)) => a - b,
        _ => f64::NAN,
    }
}

fn rmse_of(a: &[f64], t: &[f64]) -> f64 {
    rmse(a, t).unwrap_or(f64::NAN)
}

fn model_claims(ctx: &mut Context) -> Result<Vec<Claim>> {
    let members = ctx.size(10, 6);
    let small = study(ctx, "small", &PanelSpec::small_noisy(), ctx.size(8, 4), members, Broken::NoPrior)?;
    let large = study(ctx, "large", &PanelSpec::large_clean(), ctx.size(2, 1), members, Broken::Shuffled)?;
    // The committed panels and scikit-learn's figures on them, read once for both presets.
    let peers = crate::peers::quality::recorded()?;
    let seed = ctx.seed_for("fdv.bootstrap");
    // Small noisy sets: the network must not lose to ridge beyond the sampling error.
    let rmse_gap = |s: &Study, net: &[f64]| s.interval(net, seed, |a, b, t| rmse_of(a, t) - rmse_of(b, t));
    let pearson_gap = |s: &Study, net: &[f64]| s.interval(net, seed, difference(fdv_nn::pearson));
    let small_scores = small.scores()?;
    let (small_rmse, small_rmse_c) = (rmse_gap(&small, &small.nn.value), rmse_gap(&small, &small.broken.value));
    let (small_r, small_r_c) = (pearson_gap(&small, &small.nn.value), pearson_gap(&small, &small.broken.value));
    // Large clean sets: the network must clearly beat ridge.
    let ratio = |s: &Study, net: &[f64]| s.interval(net, seed, |a, b, t| rmse_of(a, t) / rmse_of(b, t));
    let spearman_gap = |s: &Study, net: &[f64]| s.interval(net, seed, difference(fdv_nn::spearman));
    let large_scores = large.scores()?;
    let (large_ratio, large_ratio_c) = (ratio(&large, &large.nn.value), ratio(&large, &large.broken.value));
    let (large_r, large_r_c) = (pearson_gap(&large, &large.nn.value), pearson_gap(&large, &large.broken.value));
    let (large_s, large_s_c) = (spearman_gap(&large, &large.nn.value), spearman_gap(&large, &large.broken.value));
    let small_label = "the small noisy preset (PanelSpec::small_noisy: 40 sources × 3 distortions, 6 raters who disagree, an item effect no factor sees)";
    let large_label = "the large clean preset (PanelSpec::large_clean: 200 sources × 5 distortions, 15 raters)";
    plot_predictions(ctx, &large.set, &large.nn.value, &large.nn.u)?;
    plot_levels(ctx, &large.set, &large.nn.value)?;
    // Which factors matter: permutation importance of a model trained on all but the last
    // fifth of the large set's sources, scored on that fifth.
    let importance = {
        let cut = large.sources.len() * 4 / 5;
        let train: Vec<usize> = large.sources[..cut].iter().flatten().copied().collect();
        let test: Vec<usize> = large.sources[cut..].iter().flatten().copied().collect();
        let pick = |idx: &[usize]| DVector::from_iterator(idx.len(), idx.iter().map(|&i| large.set.target[i]));
        let training = TrainingParams { seed: ctx.seed_for("fdv.training"), ..TrainingParams::default() };
        let model = training.fit(&large.set.features.select_rows(&train), &pick(&train))?;
        let imp = permutation_importance(
            |x| model.predict(x),
            &large.set.features.select_rows(&test),
            &pick(&test),
            5,
            ctx.seed_for("fdv.importance"),
        )?;
        large.set.names.iter().zip(&imp).map(|(n, v)| (n.clone(), json!(v))).collect::<serde_json::Map<_, _>>()
    };
    Ok(vec![
        Claim::new(
            "fdv.nn.small_rmse",
            "VIII",
            &format!("{small_label}, pooled over its generated sets: grouped 5-fold CV RMSE of the quality index (networks whose model — hidden units, the linear model among them — is chosen by the evidence inside each training fold) minus ridge's, lower end of the 95 % bootstrap interval over sources"),
            "no worse than ridge within the sampling error: the interval reaches zero or below",
            Check::AtMost(0.0),
            small_rmse.0,
        )
        .samples(small.sources.len())
        .with("interval_95", json!(small_rmse))
        .with("scores", small_scores)
        .control(NO_PRIOR, small_rmse_c.0),
        Claim::new(
            "fdv.nn.small_pearson",
            "VIII",
            &format!("{small_label}: Pearson correlation with the panel mean, quality index minus ridge, upper end of the 95 % bootstrap interval over sources"),
            "no lower than ridge's within the sampling error: the interval reaches zero or above",
            Check::AtLeast(0.0),
            small_r.1,
        )
        .samples(small.sources.len())
        .with("interval_95", json!(small_r))
        .with("chosen_hidden_units", small.chosen())
        .control(NO_PRIOR, small_r_c.1),
        Claim::new(
            "fdv.nn.large_rmse",
            "VIII",
            &format!("{large_label}: grouped 5-fold CV RMSE of the quality index / ridge's, upper end of the 95 % bootstrap interval over sources"),
            "clearly better than ridge: at least 10 % lower RMSE",
            Check::AtMost(0.9),
            large_ratio.1,
        )
        .samples(large.sources.len())
        .with("interval_95", json!(large_ratio))
        .with("scores", large_scores)
        .control(MISALIGNED, large_ratio_c.1),
        Claim::new(
            "fdv.nn.large_pearson",
            "VIII",
            &format!("{large_label}: Pearson correlation with the panel mean, quality index minus ridge, lower end of the 95 % bootstrap interval over sources"),
            "the network must beat the ridge baseline beyond the sampling error",
            Check::Above(0.0),
            large_r.0,
        )
        .samples(large.sources.len())
        .with("interval_95", json!(large_r))
        .control(MISALIGNED, large_r_c.0),
        Claim::new(
            "fdv.nn.large_spearman",
            "VIII",
            &format!("{large_label}: Spearman correlation with the panel mean, quality index minus ridge, lower end of the 95 % bootstrap interval over sources"),
            "the network must beat the ridge baseline beyond the sampling error",
            Check::Above(0.0),
            large_s.0,
        )
        .samples(large.sources.len())
        .with("interval_95", json!(large_s))
        .with("permutation_importance", json!(importance))
        .control(MISALIGNED, large_s_c.0),
        sklearn_claim(ctx, &peers, "small", Broken::NoPrior)?,
        sklearn_claim(ctx, &peers, "large", Broken::Shuffled)?,
        small.calibration(ctx, "fdv.qi.calibration_small", "the small noisy preset")?,
        large.calibration(ctx, "fdv.qi.calibration_large", "the large clean preset")?,
    ])
}

/// The quality index beside scikit-learn's `MLPRegressor` on the committed panels
/// (`xtask/peers/data/quality-*.csv`, written by `cargo xtask peers quality`) and their folds,
/// scikit-learn's held-out predictions from `xtask/peers/sklearn_mlp.py`: per preset, the
/// claim that the quality index's held-out RMSE is at least as good as that of scikit-learn's
/// best `MLPRegressor` configuration, with every configuration's figures and the gap's 95 %
/// bootstrap interval over sources in its details. The control is the preset's broken model
/// (`control`) on the same panels.
fn sklearn_claim(
    ctx: &Context,
    (recorded, figures): &(Vec<crate::peers::quality::Recorded>, crate::peers::quality::Sklearn),
    preset: &str,
    control: Broken,
) -> Result<Claim> {
    let members = ctx.size(10, 6);
    let panels: Vec<&crate::peers::quality::Recorded> = recorded.iter().filter(|r| r.preset == preset).collect();
    let Some(first) = panels.first() else {
        anyhow::bail!("no committed {preset} panel for the scikit-learn comparison")
    };
    let sets = panels
        .iter()
        .map(|r| Ok((r.set.clone(), r.set.folds().context("a committed panel without its folds")?)))
        .collect::<Result<Vec<_>>>()?;
    let study = study_of(ctx, sets, members, Some(control))?;
    let t = study.set.target.as_slice();
    // Each configuration's pooled held-out predictions, in the pooled set's order.
    let pooled = |config: &str| -> Vec<f64> {
        panels.iter().flat_map(|r| r.sklearn.configs[config].predictions.iter().copied()).collect()
    };
    let mut peers: Vec<(String, f64, f64)> = first
        .sklearn
        .configs
        .keys()
        .map(|c| {
            let p = pooled(c);
            (c.clone(), rmse_of(&p, t), fdv_nn::pearson(&p, t).unwrap_or(f64::NAN))
        })
        .collect();
    peers.sort_by(|a, b| a.1.total_cmp(&b.1));
    let Some((best, best_rmse, _)) = peers.iter().find(|p| p.0.starts_with("MLPRegressor")).cloned() else {
        anyhow::bail!("the committed figures hold no MLPRegressor")
    };
    let best_pred = pooled(&best);
    let gap = |ours: &[f64]| rmse_of(ours, t) - best_rmse;
    let paired = stats::bootstrap_interval(&study.sources, 1000, 0.95, ctx.seed_for("fdv.bootstrap"), |groups| {
        let items: Vec<usize> = groups.iter().flat_map(|g| g.iter().copied()).collect();
        let pick = |v: &[f64]| items.iter().map(|&i| v[i]).collect::<Vec<_>>();
        rmse_of(&pick(&study.nn.value), &pick(t)) - rmse_of(&pick(&best_pred), &pick(t))
    });
    let table: serde_json::Map<String, serde_json::Value> = peers
        .iter()
        .map(|(c, r, p)| {
            let seconds: f64 = panels.iter().map(|x| x.sklearn.configs[c].fit_seconds).sum();
            (c.clone(), json!({"rmse": r, "pearson": p, "fit_seconds": seconds}))
        })
        .collect();
    let broken = match control {
        Broken::NoPrior => NO_PRIOR,
        Broken::Shuffled => MISALIGNED,
    };
    let label = format!(
        "the committed {preset} panels ({} of them, {} items, {} sources)",
        panels.len(),
        t.len(),
        study.sources.len()
    );
    Ok(Claim::new(
        &format!("fdv.nn.sklearn_{preset}"),
        "VIII",
        &format!("{label}, each on its own committed folds: grouped 5-fold CV RMSE of the quality index minus that of scikit-learn's best MLPRegressor configuration on the same folds ({best})"),
        &format!("scikit-learn {}'s committed held-out predictions (xtask/peers/sklearn_mlp.py, xtask/peers/figures/sklearn_mlp.json): RMSE {best_rmse:.4}; at least as good: the gap at most zero", figures.sklearn),
        Check::AtMost(0.0),
        gap(&study.nn.value),
    )
    .samples(study.sources.len())
    .with("quality_index_rmse", json!(rmse_of(&study.nn.value, t)))
    .with("sklearn_best_rmse", json!(best_rmse))
    .with("interval_95_over_sources", json!(paired))
    .with("quality_index_chosen_hidden_units", study.chosen())
    .with("ridge_rmse", json!(rmse_of(&study.ridge, t)))
    .with("panels", json!(panels.iter().map(|r| r.sklearn.file.clone()).collect::<Vec<_>>()))
    .with("sklearn", json!(table))
    .control(broken, gap(&study.broken.value)))
}

fn kinds(set: &Dataset) -> Vec<String> {
    let mut k: Vec<String> = set.info.iter().flatten().map(|i| i.kind.clone()).collect();
    k.dedup();
    k.sort();
    k.dedup();
    k
}

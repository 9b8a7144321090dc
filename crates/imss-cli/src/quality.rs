//! `imss quality`: the quality index on a user's data, and the exports that the
//! side-by-side comparisons with scikit-image and scikit-learn read.
//!
//! - `--csv FILE`: grouped cross-validation of the quality index (networks whose model, the
//!   linear one among the candidates, is chosen by the evidence inside each training fold, with
//!   a bootstrap ensemble for the uncertainty) against ridge regression on a CSV of factors and panel scores (columns `group`, `qi`,
//!   optional `spread`/`raters`/`fold`, any number of factor columns), the model chosen on the
//!   whole file, and the permutation importance of each factor; `--predictions FILE` writes each
//!   item's held-out prediction with its standard uncertainty and 68.3 % interval.
//! - `--export FILE`: the generated data set as such a CSV, with a `fold` column giving the
//!   grouped 5-fold split used here.
//! - `--metrics X Y`: the full-reference metrics of image `Y` against `X`, as JSON.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result, bail};
use fdv_nn::{
    Dataset, Ensemble, ModelSearch, PanelSpec, Ridge, Selection, SsimOptions, TrainingParams, cross_validate,
    group_kfold, pearson, permutation_importance, rmse, spearman,
};

/// Members of the quality index's bootstrap ensemble.
const MEMBERS: usize = 10;

/// Command-line options of `imss quality`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Cross-validate the default network on this CSV of factors and panel scores.
    #[arg(long, conflicts_with_all = ["export", "metrics"])]
    pub csv: Option<PathBuf>,
    /// Write the generated data set (with its fold split) to this CSV.
    #[arg(long, conflicts_with = "metrics")]
    pub export: Option<PathBuf>,
    /// Print the metrics of the second image against the first (PNG or PGM), as JSON. The
    /// PSNR of identical images is infinite and written as the string "inf".
    #[arg(long, num_args = 2, value_names = ["REFERENCE", "TEST"])]
    pub metrics: Option<Vec<PathBuf>>,
    /// Folds of the grouped cross-validation (2 to 100).
    #[arg(long, default_value_t = 5, value_parser = folds)]
    pub folds: usize,
    /// Seed of the generated set, the folds and the network.
    #[arg(long, default_value_t = 2011)]
    pub seed: u64,
    /// With `--export`: which generated panel.
    #[arg(long, value_enum, default_value_t = Preset::EveryLevel, requires = "export")]
    pub preset: Preset,
    /// With `--csv`: write each item's held-out prediction, standard uncertainty and 68.3 %
    /// interval to this CSV.
    #[arg(long, requires = "csv")]
    pub predictions: Option<PathBuf>,
}

/// The generated panels `--export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// Every pattern at every graded level, 3 variants each, 12 raters
    /// (`PanelSpec::every_level(64, 3)`).
    EveryLevel,
    /// A small noisy panel: 40 sources × 3 distortions, 6 raters who disagree
    /// (`PanelSpec::small_noisy`).
    Small,
    /// A large clean panel: 200 sources × 5 distortions, 15 raters (`PanelSpec::large_clean`).
    Large,
}

impl Preset {
    fn spec(self) -> PanelSpec {
        match self {
            Self::EveryLevel => PanelSpec::every_level(64, 3),
            Self::Small => PanelSpec::small_noisy(),
            Self::Large => PanelSpec::large_clean(),
        }
    }
}

fn folds(text: &str) -> std::result::Result<usize, String> {
    let k: usize = text.parse().map_err(|_| format!("`{text}` is not a count"))?;
    let max = fdv_nn::data::MAX_FOLDS;
    if (2..=max).contains(&k) { Ok(k) } else { Err(format!("{k} folds: give 2 to {max}")) }
}

/// Runs the task.
///
/// # Errors
/// Unreadable or malformed files; too few groups for the folds.
pub fn run(args: &Args) -> Result<()> {
    if let Some(paths) = &args.metrics {
        let x = fdv_nn::gray::open(&paths[0])?;
        let y = fdv_nn::gray::open(&paths[1])?;
        let psnr = fdv_nn::psnr(&x, &y)?;
        // Identical images: infinite PSNR, which JSON has no number for.
        let psnr = if psnr.is_finite() { serde_json::json!(psnr) } else { serde_json::json!("inf") };
        let out = serde_json::json!({
            "mse": fdv_nn::mse(&x, &y)?, "psnr": psnr, "uqi": fdv_nn::uqi(&x, &y)?,
            "ssim_wang2004": fdv_nn::ssim(&x, &y)?, "ssim_skimage": fdv_nn::ssim_with(&x, &y, &SsimOptions::skimage())?,
        });
        println!("{out}");
        return Ok(());
    }
    if let Some(path) = &args.export {
        let set = args.preset.spec().generate(args.seed)?;
        let folds = group_kfold(&set.groups, args.folds, args.seed)?;
        let set = set.with_folds(&folds);
        let csv = set.to_csv();
        std::fs::write(path, csv).with_context(|| format!("writing {}", path.display()))?;
        println!(
            "{} items, {} factors, {} folds written to {}",
            set.target.len(),
            set.names.len(),
            args.folds,
            path.display()
        );
        return Ok(());
    }
    let Some(path) = &args.csv else { bail!("give --csv FILE, --export FILE or --metrics X Y") };
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let set = Dataset::from_csv(&text).with_context(|| format!("in {}", path.display()))?;
    report(&set, args)
}

/// A chosen model in words: its hidden units (or the linear model) and its evidence.
fn describe(sel: &Selection) -> String {
    let best = sel.candidates.iter().map(|c| c.score).fold(f64::NEG_INFINITY, f64::max);
    let shape = if sel.linear() { "linear".to_owned() } else { format!("{:?} hidden units", sel.chosen.hidden) };
    format!("{shape} (log evidence {best:.1})")
}

fn report(set: &Dataset, args: &Args) -> Result<()> {
    // The file's own split when it has one, else grouped folds.
    let folds = match set.folds() {
        Some(f) => f,
        None => group_kfold(&set.groups, args.folds, args.seed)?,
    };
    let training = TrainingParams { seed: args.seed, ..TrainingParams::default() };
    let ensemble = Ensemble { training, members: MEMBERS, search: Some(ModelSearch::default()) };
    // A spinner while the folds train (on a terminal only).
    let bar = crate::progress::spinner(format!("cross-validating over {} folds", folds.len()));
    let start = Instant::now();
    let n = set.target.len();
    let held = ensemble.cross_validate(&set.features, &set.target, &set.groups, &folds)?;
    let chosen: Vec<String> = held.selections.iter().map(|s| s.as_ref().map(describe).unwrap_or_default()).collect();
    let seconds = start.elapsed().as_secs_f64();
    let value = held.values();
    let t = set.target.as_slice();
    let ridge = Ridge { alpha: 1e-3 };
    let lin = cross_validate(&set.features, &set.target, &folds, |x, y, t| ridge.fit(x, y)?.predict(t))?;
    let whole = ensemble.fit_grouped(&set.features, &set.target, &set.groups)?;
    let importance = permutation_importance(|x| whole.predict_values(x), &set.features, &set.target, 5, args.seed)?;
    bar.finish_and_clear();
    let split = if set.fold.is_some() { "the file's" } else { "grouped" };
    println!(
        "{} items, {} factors, {split} {}-fold CV ({seconds:.3} s for the quality index's folds)",
        set.target.len(),
        set.names.len(),
        folds.len()
    );
    println!(
        "  quality index: RMSE {:.4}, Pearson {:.4}, Spearman {:.4}",
        rmse(&value, t)?,
        pearson(&value, t)?,
        spearman(&value, t)?
    );
    println!("  ridge:   RMSE {:.4}, Pearson {:.4}, Spearman {:.4}", lin.rmse, lin.pearson, lin.spearman);
    println!("  model chosen per fold: {}", chosen.join("; "));
    if let Some(sel) = &whole.selection {
        println!("model chosen on the whole file: {}", describe(sel));
        if sel.linear() {
            println!("  the evidence prefers the linear model: the factors hold too little signal for a network");
        }
    }
    let covered = held.predictions.iter().zip(t).filter(|(p, y)| (p.value - **y).abs() <= p.interval).count();
    println!("  held-out items within their 68.3 % interval: {:.1} %", 100.0 * covered as f64 / n as f64);
    if let Some(out) = &args.predictions {
        let mut csv = String::from("item,group,fold,qi,predicted,uncertainty,interval_68\n");
        for (i, (p, k)) in held.predictions.iter().zip(&held.fold).enumerate() {
            let group = set.group_names.get(set.groups[i]).cloned().unwrap_or_else(|| set.groups[i].to_string());
            let group = if group.contains([',', '"']) { format!("\"{}\"", group.replace('"', "\"\"")) } else { group };
            writeln!(csv, "{i},{group},{k},{},{},{},{}", t[i], p.value, p.uncertainty, p.interval)?;
        }
        std::fs::write(out, csv).with_context(|| format!("writing {}", out.display()))?;
        println!("held-out predictions written to {}", out.display());
    }
    println!("permutation importance (rise in RMSE, in-sample):");
    let mut order: Vec<usize> = (0..importance.len()).collect();
    order.sort_by(|&a, &b| importance[b].total_cmp(&importance[a]));
    for j in order {
        println!("  {:24} {:.4}", set.names[j], importance[j]);
    }
    Ok(())
}

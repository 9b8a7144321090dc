//! `imss quality`: the quality index on a user's data, and the exports that the
//! side-by-side comparisons with scikit-image and scikit-learn read.
//!
//! - `--csv FILE`: grouped cross-validation of the default network against ridge regression on
//!   a CSV of factors and panel scores (columns `group`, `qi`, optional `spread`/`raters`, any
//!   number of factor columns), with the permutation importance of each factor.
//! - `--export FILE`: the generated data set as such a CSV, with a `fold` column giving the
//!   grouped 5-fold split used here.
//! - `--metrics X Y`: the full-reference metrics of image `Y` against `X`, as JSON.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result, bail};
use fdv_nn::{Dataset, Ridge, SsimOptions, TrainingParams, cross_validate, data, group_kfold, permutation_importance};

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
        let set = data::generate(64, 3, args.seed)?;
        let folds = group_kfold(&set.groups, args.folds, args.seed)?;
        let mut csv = format!("fold,group,qi,spread,{}\n", set.names.join(","));
        for i in 0..set.target.len() {
            let fold = folds.iter().position(|f| f.contains(&i)).unwrap_or(0);
            let row: Vec<String> = set.features.row(i).iter().map(|v| format!("{v:e}")).collect();
            writeln!(csv, "{fold},{},{:e},{:e},{}", set.groups[i], set.target[i], set.spread[i], row.join(","))?;
        }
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

fn report(set: &Dataset, args: &Args) -> Result<()> {
    // The file's own split when it has one, else grouped folds.
    let folds = match &set.fold {
        Some(f) => {
            let k = f.iter().copied().max().unwrap_or(0) + 1;
            (0..k).map(|j| (0..f.len()).filter(|&i| f[i] == j).collect()).collect()
        }
        None => group_kfold(&set.groups, args.folds, args.seed)?,
    };
    let training = TrainingParams { seed: args.seed, ..TrainingParams::default() };
    // A spinner while the folds train (on a terminal only).
    let bar = crate::progress::spinner(format!("cross-validating over {} folds", folds.len()));
    let start = Instant::now();
    let nn = cross_validate(&set.features, &set.target, &folds, |x, y, t| training.fit(x, y)?.predict(t))?;
    let seconds = start.elapsed().as_secs_f64();
    let ridge = Ridge { alpha: 1e-3 };
    let lin = cross_validate(&set.features, &set.target, &folds, |x, y, t| ridge.fit(x, y)?.predict(t))?;
    let model = training.fit(&set.features, &set.target)?;
    let importance = permutation_importance(|x| model.predict(x), &set.features, &set.target, 5, args.seed)?;
    bar.finish_and_clear();
    let split = if set.fold.is_some() { "the file's" } else { "grouped" };
    println!(
        "{} items, {} factors, {split} {}-fold CV ({seconds:.3} s for the network's folds)",
        set.target.len(),
        set.names.len(),
        folds.len()
    );
    println!("  network: RMSE {:.4}, Pearson {:.4}, Spearman {:.4}", nn.rmse, nn.pearson, nn.spearman);
    println!("  ridge:   RMSE {:.4}, Pearson {:.4}, Spearman {:.4}", lin.rmse, lin.pearson, lin.spearman);
    println!("permutation importance (rise in RMSE, in-sample):");
    let mut order: Vec<usize> = (0..importance.len()).collect();
    order.sort_by(|&a, &b| importance[b].total_cmp(&importance[a]));
    for j in order {
        println!("  {:24} {:.4}", set.names[j], importance[j]);
    }
    Ok(())
}

//! The quality panels of the comparison with scikit-learn's `MLPRegressor`
//! (`xtask/peers/sklearn_mlp.py`), and scikit-learn's figures on them.
//!
//! The panels are generated once (`cargo xtask peers quality`) and committed in
//! `xtask/peers/data/` with their fold splits, so that scikit-learn and the quality index see
//! the same items in the same folds; scikit-learn's held-out predictions are committed in
//! `xtask/peers/figures/sklearn_mlp.json`.

use std::collections::BTreeMap;

use anyhow::{Context as _, Result, bail};
use fdv_nn::{Dataset, PanelSpec, group_kfold};
use serde::Deserialize;

/// The default seed of the committed panels.
pub const SEED: u64 = 19;

/// Folds of each panel's grouped split.
pub const FOLDS: usize = 5;

/// The presets and how many panels of each: the small noisy preset's sampling error is large,
/// so four panels are pooled.
fn presets() -> [(&'static str, PanelSpec, u64); 2] {
    [("small", PanelSpec::small_noisy(), 4), ("large", PanelSpec::large_clean(), 1)]
}

/// The panels, named `quality-<preset>-<k>`, each with its grouped 5-fold split in
/// [`Dataset::fold`].
///
/// # Errors
/// What the panel generator or the split rejects.
pub fn generate(seed: u64) -> Result<Vec<(String, Dataset)>> {
    let mut out = Vec::new();
    for (p, (preset, spec, count)) in presets().into_iter().enumerate() {
        for k in 0..count {
            let s = seed.wrapping_mul(1000).wrapping_add(100 * p as u64 + k);
            let set = spec.generate(s)?;
            let folds = group_kfold(&set.groups, FOLDS, s)?;
            out.push((format!("quality-{preset}-{k}"), set.with_folds(&folds)));
        }
    }
    Ok(out)
}

/// scikit-learn's figures (`xtask/peers/figures/sklearn_mlp.json`).
#[derive(Debug, Clone, Deserialize)]
pub struct Sklearn {
    /// scikit-learn's version.
    pub sklearn: String,
    /// NumPy's version.
    pub numpy: String,
    /// One entry per panel file.
    pub sets: Vec<SklearnSet>,
}

/// scikit-learn's held-out predictions on one panel, per configuration.
#[derive(Debug, Clone, Deserialize)]
pub struct SklearnSet {
    /// The panel's file name.
    pub file: String,
    /// Items in the file.
    pub items: usize,
    /// Each configuration by name.
    pub configs: BTreeMap<String, SklearnFit>,
}

/// One configuration's held-out result.
#[derive(Debug, Clone, Deserialize)]
pub struct SklearnFit {
    /// Held-out RMSE.
    pub rmse: f64,
    /// Held-out Pearson correlation.
    pub pearson: f64,
    /// Fit time summed over the folds (s).
    pub fit_seconds: f64,
    /// Each item's held-out prediction, in file order.
    pub predictions: Vec<f64>,
    /// The tuned configuration's choice per fold.
    #[serde(default)]
    pub chosen: Option<serde_json::Value>,
}

/// A committed panel with scikit-learn's figures on it.
pub struct Recorded {
    /// `small` or `large`.
    pub preset: String,
    /// The panel, with its split.
    pub set: Dataset,
    /// scikit-learn's predictions.
    pub sklearn: SklearnSet,
}

/// The committed panels and scikit-learn's figures on them, checked to belong together.
///
/// # Errors
/// A missing or malformed file; figures that do not hold a prediction of every item.
pub fn recorded() -> Result<(Vec<Recorded>, Sklearn)> {
    let root = crate::project_root().join("xtask/peers");
    let path = root.join("figures/sklearn_mlp.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let figures: Sklearn = serde_path_to_error::deserialize(de).with_context(|| format!("in {}", path.display()))?;
    let mut out = Vec::new();
    for s in &figures.sets {
        let data = root.join("data").join(&s.file);
        let csv = std::fs::read_to_string(&data).with_context(|| format!("reading {}", data.display()))?;
        let set = Dataset::from_csv(&csv).with_context(|| format!("in {}", data.display()))?;
        if set.fold.is_none()
            || s.items != set.target.len()
            || s.configs.values().any(|c| c.predictions.len() != s.items)
        {
            bail!(
                "{} does not hold scikit-learn's fits of {}: run xtask/peers/sklearn_mlp.py again",
                path.display(),
                s.file
            );
        }
        let preset = s.file.trim_start_matches("quality-").split('-').next().unwrap_or_default().to_owned();
        out.push(Recorded { preset, set, sklearn: s.clone() });
    }
    Ok((out, figures))
}

//! The covering instances of the comparison with HiGHS (`xtask/peers/highs_cover.py`), and
//! HiGHS's figures on them.
//!
//! The instances are the scaling family (`coverage_ilp::presets::scaling`): rooms of 5, 7, 10
//! and 14 m, one or two tilts, demand 1 or 2. `cargo xtask peers coverage --out DIR` writes them
//! as instance files (`scaling-<width>-<tilts>-<k>.json`, the format of `imss plan
//! --instance`); the script solves each with HiGHS (highspy, one thread, 120 s) and its
//! figures are committed in `xtask/peers/figures/highs_cover.json`; the claim
//! `coverage.solver.highs` solves the same instances, rebuilt from the same function.

use anyhow::{Context as _, Result, bail};
use coverage_ilp::Instance;
use coverage_ilp::presets::scaling;
use serde::Deserialize;

/// The family's members `(width (m), tilts, k)`, in the order of the figures: each room of
/// 5, 7, 10 and 14 m with one and two tilts, each with k = 1 and 2.
pub fn family() -> Vec<(f64, usize, u32)> {
    [5.0, 7.0, 10.0, 14.0]
        .into_iter()
        .flat_map(|w| [1, 2].into_iter().flat_map(move |t| [1, 2].into_iter().map(move |k| (w, t, k))))
        .collect()
}

/// An instance's file name (without `.json`).
pub fn name(width: f64, tilts: usize, k: u32) -> String {
    format!("scaling-{width}-{tilts}-{k}")
}

/// The family's instances, named.
///
/// # Errors
/// What the planner rejects (never, for these constants).
pub fn generate() -> Result<Vec<(String, Instance)>> {
    family().into_iter().map(|(w, t, k)| Ok((name(w, t, k), scaling(w, t, k)?))).collect()
}

/// HiGHS's figures (`xtask/peers/figures/highs_cover.json`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Highs {
    /// What the file holds.
    pub about: String,
    /// HiGHS's version.
    pub highs: String,
    /// Its time limit per instance (s).
    pub time_limit: f64,
    /// One entry per instance.
    pub instances: Vec<HighsRun>,
}

/// HiGHS on one instance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HighsRun {
    /// The instance's name.
    pub name: String,
    /// Candidates and targets as given (before any presolve).
    pub candidates: usize,
    /// Targets.
    pub targets: usize,
    /// HiGHS's model status (`Optimal`, `Time limit reached`, ...).
    pub status: String,
    /// The best plan's cost.
    pub objective: f64,
    /// HiGHS's dual bound.
    pub bound: f64,
    /// Wall-clock seconds (best of the runs).
    pub seconds: f64,
}

impl HighsRun {
    /// Whether HiGHS proved its plan optimal.
    pub fn optimal(&self) -> bool {
        self.status == "Optimal"
    }
}

/// The committed figures, checked against the family's names (in order).
///
/// # Errors
/// A missing or malformed file, or one for other instances.
pub fn recorded() -> Result<Highs> {
    let path = crate::project_root().join("xtask/peers/figures/highs_cover.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let highs: Highs = serde_path_to_error::deserialize(de).with_context(|| format!("in {}", path.display()))?;
    let names: Vec<String> = family().into_iter().map(|(w, t, k)| name(w, t, k)).collect();
    if highs.instances.iter().map(|r| &r.name).ne(names.iter()) {
        bail!("{} does not hold HiGHS's runs of the family: run xtask/peers/highs_cover.py again", path.display());
    }
    Ok(highs)
}

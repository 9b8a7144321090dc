//! Data sets of factors and panel scores: the generated one that ships with the code
//! (procedural images, graded distortions, a simulated panel) and a loader for a user's CSV.
//!
//! # The simulated panel
//! Each distorted item has a latent quality on the 1–5 scale, `$q^* = 1 + 4(1 - i)$`, with one
//! impairment `$i \in [0, 1)$` per distortion, depending on its level and on the content of the
//! reference `$x$` (masking):
//! - blur σ: `$i = (1 - e^{-(\sigma/2)^2})(0.5 + 0.5 \tanh(G_x/2000))$`, `$G_x$` the gradient energy;
//! - noise σ: `$i = \tanh(\sigma / (10 + C_x/4))$`, `$C_x$` the RMS contrast;
//! - JPEG quality `$Q$`: `$i = e^{-Q/12}$`;
//! - brightness offset `$b$`: `$i = 0.8 \tanh(|b|/80)$`;
//! - contrast factor `$c$`: `$i = 0.8 \tanh(1.2\,|\ln c|)$`.
//!
//! Twelve raters score every item: rater `$r$` has a bias `$\beta_r \sim N(0, 0.25^2)$` and each
//! score is `$\mathrm{clamp}(\mathrm{round}(q^* + \beta_r + \varepsilon), 1, 5)$`,
//! `$\varepsilon \sim N(0, 0.45^2)$`; the item's target is the panel mean and its spread the
//! raters' standard deviation. Three expert raters describe *sharpness* (blurred / soft / sharp)
//! and *noisiness* (clean / grainy / noisy) in words, from the perceived impairment plus
//! `$N(0, 0.12^2)$`; the terms' centroids, averaged, are the qualitative inputs.

use imss_core::nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::distort::Distortion;
use crate::error::{Error, Result};
use crate::fuzzy::{LinguisticVariable, Scale};
use crate::gray::GrayImage;
use crate::metrics;
use crate::procedural::{Pattern, render};

/// What an item is (for plots by distortion).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ItemInfo {
    /// The distortion kind, e.g. `blur`.
    pub kind: String,
    /// Its level (σ, quality, offset or factor).
    pub level: f64,
    /// The level's rank within its kind, 0 the mildest.
    pub grade: usize,
}

/// Factors (one row per item), panel scores and groups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// Factor names, one per column.
    pub names: Vec<String>,
    /// Factors, items × factors.
    pub features: DMatrix<f64>,
    /// The panel's score of each item.
    pub target: DVector<f64>,
    /// The panel's spread per item (standard deviation across raters).
    pub spread: Vec<f64>,
    /// Raters per item.
    pub raters: Vec<usize>,
    /// The group of each item (its source image): grouped cross-validation keeps groups whole.
    pub groups: Vec<usize>,
    /// What each item is, when known.
    pub info: Vec<Option<ItemInfo>>,
    /// A given cross-validation fold per item (the CSV's optional `fold` column).
    pub fold: Option<Vec<usize>>,
}

/// The factor names of the generated set, in column order.
pub const FACTORS: [&str; 9] = [
    "psnr",
    "uqi",
    "ssim",
    "log_sharpness_ratio",
    "noise_sigma",
    "contrast_ratio",
    "brightness_shift",
    "panel_sharpness",
    "panel_noisiness",
];

/// The graded levels of each distortion in the generated set, mildest first.
pub fn levels() -> Vec<Vec<Distortion>> {
    vec![
        [0.6, 1.0, 1.6, 2.5, 4.0].map(Distortion::Blur).to_vec(),
        [3.0, 6.0, 12.0, 20.0, 35.0].map(Distortion::Noise).to_vec(),
        [70, 40, 20, 10, 5].map(Distortion::Jpeg).to_vec(),
        [15.0, -25.0, 40.0, -55.0, 70.0].map(Distortion::Brightness).to_vec(),
        [0.85, 1.3, 0.6, 1.7, 0.35].map(Distortion::Contrast).to_vec(),
    ]
}

/// The simulated panel's latent impairment `$i \in [0, 1)$` of distortion `d` applied to
/// `reference` (the formulas at the top of this module); the latent quality is `$1 + 4(1 - i)$`.
///
/// # Errors
/// A reference too small for its gradient energy.
pub fn impairment(d: &Distortion, reference: &GrayImage) -> Result<f64> {
    Ok(match *d {
        Distortion::Blur(s) => {
            (1.0 - (-(s / 2.0).powi(2)).exp()) * (0.5 + 0.5 * (metrics::gradient_energy(reference)? / 2000.0).tanh())
        }
        Distortion::Noise(s) => (s / (10.0 + metrics::contrast(reference) / 4.0)).tanh(),
        Distortion::Jpeg(q) => (-f64::from(q) / 12.0).exp(),
        Distortion::Brightness(b) => 0.8 * (b.abs() / 80.0).tanh(),
        Distortion::Contrast(c) => 0.8 * (1.2 * c.ln().abs()).tanh(),
    })
}

fn level_of(d: &Distortion) -> f64 {
    match *d {
        Distortion::Blur(v) | Distortion::Noise(v) | Distortion::Brightness(v) | Distortion::Contrast(v) => v,
        Distortion::Jpeg(q) => f64::from(q),
    }
}

/// The quantitative factors of `y` against `x` (the first seven of [`FACTORS`]).
///
/// # Errors
/// Images of different sizes or smaller than the SSIM window.
pub fn quantitative(x: &GrayImage, y: &GrayImage) -> Result<[f64; 7]> {
    let sharp = |g: &GrayImage| metrics::sharpness(g).map(|s| (s + 1.0).ln());
    Ok([
        metrics::psnr(x, y)?.min(60.0),
        metrics::uqi(x, y)?,
        metrics::ssim(x, y)?,
        sharp(y)? - sharp(x)?,
        metrics::noise_sigma(y)?,
        (metrics::contrast(y) + 1.0) / (metrics::contrast(x) + 1.0),
        metrics::brightness(y) - metrics::brightness(x),
    ])
}

/// The generated data set: every [`Pattern`] with `variants` seeds at `size × size`, each with
/// every graded distortion of [`levels`], scored by the simulated panel; deterministic in `seed`.
///
/// # Errors
/// `size` below 16 or zero variants.
pub fn generate(size: usize, variants: usize, seed: u64) -> Result<Dataset> {
    if size < 16 {
        return Err(Error::WindowTooLarge { window: 11, width: size, height: size });
    }
    imss_core::check::positive("variants", variants as f64)?;
    let sharpness = LinguisticVariable::three("sharpness", ["blurred", "soft", "sharp"], 0.0, 1.0)?;
    let noisiness = LinguisticVariable::three("noisiness", ["clean", "grainy", "noisy"], 0.0, 1.0)?;
    let scale = Scale { min: 1.0, max: 5.0 };
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let bias =
        Normal::new(0.0, 0.25).map_err(|e| Error::Undefined { quantity: "rater noise", reason: e.to_string() })?;
    let rater_bias: Vec<f64> = (0..12).map(|_| bias.sample(&mut rng)).collect();
    let references: Vec<(usize, GrayImage)> = Pattern::ALL
        .iter()
        .flat_map(|&p| (0..variants).map(move |v| (p, v)))
        .enumerate()
        .map(|(g, (p, v))| Ok((g, render(p, size, seed.wrapping_mul(31).wrapping_add((g * 7919 + v) as u64))?)))
        .collect::<Result<_>>()?;
    let jobs: Vec<(usize, usize, Distortion, usize)> = references
        .iter()
        .flat_map(|(g, _)| {
            levels()
                .into_iter()
                .flat_map(move |kind| kind.into_iter().enumerate().map(move |(grade, d)| (*g, grade, d)))
        })
        .enumerate()
        .map(|(i, (g, grade, d))| (i, g, d, grade))
        .collect();
    let rows: Vec<(Vec<f64>, f64, f64, usize, ItemInfo)> = jobs
        .par_iter()
        .map(|&(i, g, d, grade)| {
            let mut rng = ChaCha12Rng::seed_from_u64(seed ^ (0x9e37_79b9_7f4a_7c15u64.wrapping_mul(i as u64 + 1)));
            let x = &references[g].1;
            let y = d.apply(x, &mut rng)?;
            let imp = impairment(&d, x)?;
            let q = 1.0 + 4.0 * (1.0 - imp);
            let noise = Normal::new(0.0, 0.45)
                .map_err(|e| Error::Undefined { quantity: "rater noise", reason: e.to_string() })?;
            let ratings: Vec<f64> =
                rater_bias.iter().map(|b| (q + b + noise.sample(&mut rng)).round().clamp(1.0, 5.0)).collect();
            let panel = scale.summarise(&ratings)?;
            // Experts' words for what they perceive.
            let perceived_blur = if matches!(d, Distortion::Blur(_)) { imp } else { 0.05 };
            let perceived_noise = match d {
                Distortion::Noise(_) => imp,
                Distortion::Jpeg(_) => 0.5 * imp,
                _ => 0.05,
            };
            let words = |v: &LinguisticVariable, truth: f64, rng: &mut ChaCha12Rng| -> Result<f64> {
                let mut s = 0.0;
                for _ in 0..3 {
                    let seen = (truth + 0.12 * rng.sample::<f64, _>(rand_distr::StandardNormal)).clamp(0.0, 1.0);
                    s += v.centroid(v.describe(seen))?;
                }
                Ok(s / 3.0)
            };
            let mut f = quantitative(x, &y)?.to_vec();
            f.push(words(&sharpness, 1.0 - perceived_blur, &mut rng)?);
            f.push(words(&noisiness, perceived_noise, &mut rng)?);
            Ok((f, panel.mean, panel.spread, g, ItemInfo { kind: d.kind().to_owned(), level: level_of(&d), grade }))
        })
        .collect::<Result<_>>()?;
    let n = rows.len();
    Ok(Dataset {
        names: FACTORS.iter().map(|s| (*s).to_owned()).collect(),
        features: DMatrix::from_fn(n, FACTORS.len(), |i, j| rows[i].0[j]),
        target: DVector::from_iterator(n, rows.iter().map(|r| r.1)),
        spread: rows.iter().map(|r| r.2).collect(),
        raters: vec![12; n],
        groups: rows.iter().map(|r| r.3).collect(),
        info: rows.into_iter().map(|r| Some(r.4)).collect(),
        fold: None,
    })
}

/// The most rows of one CSV file.
pub const MAX_ROWS: usize = 1_000_000;
/// The most columns of one CSV file.
pub const MAX_COLUMNS: usize = 10_000;
/// The most folds of a split given in a CSV file's `fold` column.
pub const MAX_FOLDS: usize = 100;

impl Dataset {
    /// Reads a CSV of factors and panel scores: a header row, then one row per item. Columns
    /// `group` (the item's source, an integer) and `qi` (the panel score) are required;
    /// `spread` (the panel's standard deviation), `raters` and `fold` (a given cross-validation
    /// split, 0-based) are optional; every other column is a factor.
    ///
    /// A UTF-8 byte-order mark is skipped. At most [`MAX_ROWS`] rows and [`MAX_COLUMNS`]
    /// columns.
    ///
    /// # Errors
    /// [`Error::Csv`] naming the line for a missing, unnamed or repeated column, a ragged row,
    /// a value that is not a finite number, a negative `spread`, `raters` not a positive
    /// integer, fold ids that are not `0..k` (every id used, `2 ≤ k ≤` [`MAX_FOLDS`]); an empty
    /// file.
    pub fn from_csv(text: &str) -> Result<Self> {
        // A spreadsheet's UTF-8 byte-order mark is not part of the first column's name.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or(imss_core::Error::Empty { field: "csv" })?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        if cols.len() > MAX_COLUMNS {
            return Err(Error::Csv {
                line: 1,
                message: format!("{} columns is above the bound of {MAX_COLUMNS}", cols.len()),
            });
        }
        for (c, name) in cols.iter().enumerate() {
            if name.is_empty() {
                return Err(Error::Csv { line: 1, message: format!("column {} has no name", c + 1) });
            }
            if cols[..c].contains(name) {
                return Err(Error::Csv { line: 1, message: format!("column `{name}` appears twice") });
            }
        }
        let find = |name: &str| cols.iter().position(|c| *c == name);
        let group = find("group").ok_or(Error::Csv { line: 1, message: "no `group` column".into() })?;
        let qi = find("qi").ok_or(Error::Csv { line: 1, message: "no `qi` column".into() })?;
        let (spread, raters, fold) = (find("spread"), find("raters"), find("fold"));
        let reserved = [Some(group), Some(qi), spread, raters, fold];
        let factor_cols: Vec<usize> = (0..cols.len()).filter(|&c| !reserved.contains(&Some(c))).collect();
        if factor_cols.is_empty() {
            return Err(Error::Csv { line: 1, message: "no factor columns".into() });
        }
        let mut rows = Vec::new();
        for (k, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let line = k + 1;
            if rows.len() == MAX_ROWS {
                return Err(Error::Csv { line, message: format!("more than {MAX_ROWS} rows, the bound of one file") });
            }
            if cells.len() != cols.len() {
                return Err(Error::Csv { line, message: format!("{} cells for {} columns", cells.len(), cols.len()) });
            }
            let num = |c: usize| -> Result<f64> {
                cells[c].parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| Error::Csv {
                    line,
                    message: format!("`{}` in column `{}` is not a finite number", cells[c], cols[c]),
                })
            };
            let int = |c: usize| {
                cells[c].parse::<usize>().map_err(|_| Error::Csv {
                    line,
                    message: format!("`{}` in column `{}` is not a non-negative integer", cells[c], cols[c]),
                })
            };
            let g = int(group)?;
            let k = fold.map(int).transpose()?;
            let f: Vec<f64> = factor_cols.iter().map(|&c| num(c)).collect::<Result<_>>()?;
            let r = match raters {
                Some(c) => match int(c)? {
                    0 => return Err(Error::Csv { line, message: "`raters` must be at least 1".into() }),
                    r => r,
                },
                None => 1,
            };
            let sd = spread.map(&num).transpose()?.unwrap_or(0.0);
            if sd < 0.0 {
                return Err(Error::Csv { line, message: format!("`spread` {sd} is a negative standard deviation") });
            }
            rows.push((f, num(qi)?, sd, r, g, k));
        }
        if rows.is_empty() {
            return Err(imss_core::Error::Empty { field: "csv rows" }.into());
        }
        if fold.is_some() {
            // A given split: fold ids 0, 1, …, k − 1, each used, k from 2 to MAX_FOLDS.
            let used: std::collections::BTreeSet<usize> = rows.iter().filter_map(|r| r.5).collect();
            let k = used.len();
            if !(2..=MAX_FOLDS).contains(&k) || used.iter().copied().ne(0..k) {
                let shown: Vec<String> = used.iter().take(8).map(usize::to_string).collect();
                return Err(Error::Csv {
                    line: 1,
                    message: format!(
                        "column `fold` holds the ids {{{}{}}}: a split is 0, 1, …, k − 1 with every id used and 2 ≤ k ≤ {MAX_FOLDS}",
                        shown.join(", "),
                        if used.len() > 8 { ", …" } else { "" }
                    ),
                });
            }
        }
        let n = rows.len();
        Ok(Self {
            names: factor_cols.iter().map(|&c| cols[c].to_owned()).collect(),
            features: DMatrix::from_fn(n, factor_cols.len(), |i, j| rows[i].0[j]),
            target: DVector::from_iterator(n, rows.iter().map(|r| r.1)),
            spread: rows.iter().map(|r| r.2).collect(),
            raters: rows.iter().map(|r| r.3).collect(),
            groups: rows.iter().map(|r| r.4).collect(),
            info: vec![None; n],
            fold: fold.map(|_| rows.iter().map(|r| r.5.unwrap_or(0)).collect()),
        })
    }

    /// The rows `idx` as a new data set.
    pub fn subset(&self, idx: &[usize]) -> Self {
        Self {
            names: self.names.clone(),
            features: self.features.select_rows(idx),
            target: DVector::from_iterator(idx.len(), idx.iter().map(|&i| self.target[i])),
            spread: idx.iter().map(|&i| self.spread[i]).collect(),
            raters: idx.iter().map(|&i| self.raters[i]).collect(),
            groups: idx.iter().map(|&i| self.groups[i]).collect(),
            info: idx.iter().map(|&i| self.info[i].clone()).collect(),
            fold: self.fold.as_ref().map(|f| idx.iter().map(|&i| f[i]).collect()),
        }
    }
}

//! Data sets of factors and panel scores: the generated one that ships with the code
//! (procedural images, graded distortions, a simulated panel) and a loader for a user's CSV.
//!
//! # The simulated panel study ([`PanelSpec`])
//! The world and the measurement are kept apart. Each source image is rendered from a
//! [`Pattern`] and a seed; each of its distortions (a graded level of [`levels`]) makes the
//! distorted image, and the *hidden* impairment `$i \in [0, 1)$` of that distortion on that
//! content sets the item's latent quality `$q^* = 1 + 4(1 - i)$` (masking by content):
//! - blur σ: `$i = (1 - e^{-(\sigma/2)^2})(0.5 + 0.5 \tanh(G_x/2000))$`, `$G_x$` the gradient energy;
//! - noise σ: `$i = \tanh(\sigma / (10 + C_x/4))$`, `$C_x$` the RMS contrast;
//! - JPEG quality `$Q$`: `$i = e^{-Q/12}$`;
//! - brightness offset `$b$`: `$i = 0.8 \tanh(|b|/80)$`;
//! - contrast factor `$c$`: `$i = 0.8 \tanh(1.2\,|\ln c|)$`.
//!
//! Every factor is *computed from the images*, never copied from `$i$`: the seven
//! [`quantitative`] metrics, and the experts' words for *sharpness* (blurred / soft / sharp)
//! and *noisiness* (clean / grainy / noisy), which three experts give from what the distorted
//! image shows (its measured loss of sharpness `$\ell = \ln\frac{s_y+1}{s_x+1}$` seen as the
//! blur `$1 - e^{\min(\ell, 0)}$`, its measured noise `$\sigma_y$` seen as `$\tanh(\sigma_y/20)$`)
//! through their own perception noise `$N(0, \sigma_e^2)$`; the terms' centroids, averaged,
//! are the qualitative inputs.
//!
//! The panel's raters differ as real ones do: rater `$r$` has a bias `$b_r \sim N(0, \sigma_b^2)$`
//! and a scale use `$s_r = e^{N(0, \sigma_s^2)}$` (how far from the middle of the scale they
//! go), each item carries an effect `$u_i \sim N(0, \sigma_u^2)$` that no factor sees (content,
//! taste) and each rating its own disagreement `$\varepsilon \sim N(0, \sigma_\varepsilon^2)$`:
//! ```math
//! \text{score}_{ri} = \operatorname{clamp}\big(\operatorname{round}(3 + s_r (q^*_i + u_i - 3) + b_r + \varepsilon_{ri}),\ 1,\ 5\big) ;
//! ```
//! the item's target is the panel mean and its spread the raters' standard deviation.
//! [`PanelSpec::large_clean`] and [`PanelSpec::small_noisy`] are the two regimes users meet.

use imss_core::nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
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
    /// The text of each group id, when the groups were named (a CSV's `group` column of text);
    /// empty when they are numbers.
    #[serde(default)]
    pub group_names: Vec<String>,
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
    Reference::new(x)?.quantitative(y)
}

/// A reference image with its own factors computed once (its log sharpness, contrast and
/// brightness, and the window moments UQI and SSIM take of it), for scoring many images
/// against it: [`Reference::quantitative`] gives what [`quantitative`] does, bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    image: GrayImage,
    windows: metrics::Windows,
    log_sharpness: f64,
    contrast: f64,
    brightness: f64,
}

impl Reference {
    /// The reference `x`.
    ///
    /// # Errors
    /// An image too small for the sharpness mask.
    pub fn new(x: &GrayImage) -> Result<Self> {
        Ok(Self {
            image: x.clone(),
            windows: metrics::Windows::new(x),
            log_sharpness: log_sharpness(x)?,
            contrast: metrics::contrast(x),
            brightness: metrics::brightness(x),
        })
    }

    /// The image.
    pub fn image(&self) -> &GrayImage {
        &self.image
    }

    /// The quantitative factors of `y` against the reference (see [`quantitative`]).
    ///
    /// # Errors
    /// An image of another size, or smaller than the SSIM window.
    pub fn quantitative(&self, y: &GrayImage) -> Result<[f64; 7]> {
        let x = &self.image;
        Ok([
            metrics::psnr(x, y)?.min(60.0),
            self.windows.uqi(x, y)?,
            self.windows.ssim(x, y)?,
            log_sharpness(y)? - self.log_sharpness,
            metrics::noise_sigma(y)?,
            (metrics::contrast(y) + 1.0) / (self.contrast + 1.0),
            metrics::brightness(y) - self.brightness,
        ])
    }
}

/// `$\ln(1 + \text{sharpness})$`.
fn log_sharpness(g: &GrayImage) -> Result<f64> {
    metrics::sharpness(g).map(|s| (s + 1.0).ln())
}

/// A generated panel study (see the [module](self)): the sources, their distortions, the
/// raters and the experts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanelSpec {
    /// Image side (pixels), at least 16.
    pub size: usize,
    /// Source images; source `g` is [`Pattern::ALL`]`[g mod 5]` with its own seed.
    pub sources: usize,
    /// Distortions per source, drawn without repeats from the 25 graded levels of
    /// [`levels`]; `None`: every level.
    pub distortions: Option<usize>,
    /// Raters, each scoring every item.
    pub raters: usize,
    /// `$\sigma_b$`: the spread of the raters' biases (score points).
    pub rater_bias: f64,
    /// `$\sigma_s$`: the spread of the log of the raters' scale use.
    pub scale_use: f64,
    /// `$\sigma_\varepsilon$`: each rating's own disagreement (score points).
    pub disagreement: f64,
    /// `$\sigma_u$`: the items' effect no factor sees (score points).
    pub item_effect: f64,
    /// `$\sigma_e$`: the experts' perception noise (on the `[0, 1]` scale of the words).
    pub expert_noise: f64,
}

impl PanelSpec {
    /// Every pattern with `variants` seeds, every graded level, twelve raters who differ only
    /// by a bias (`$\sigma_b = 0.25$`, `$\sigma_\varepsilon = 0.45$`), no item effect, experts
    /// to 0.12: the set [`generate`] makes.
    pub fn every_level(size: usize, variants: usize) -> Self {
        Self {
            size,
            sources: Pattern::ALL.len() * variants,
            distortions: None,
            raters: 12,
            rater_bias: 0.25,
            scale_use: 0.0,
            disagreement: 0.45,
            item_effect: 0.0,
            expert_noise: 0.12,
        }
    }

    /// A large clean set: 200 sources of 32 × 32, five distortions each (1000 items), 15
    /// raters with biases (0.25), scale use (0.15) and disagreement (0.45), a small item
    /// effect (0.15), experts to 0.12.
    pub fn large_clean() -> Self {
        Self {
            size: 32,
            sources: 200,
            distortions: Some(5),
            raters: 15,
            rater_bias: 0.25,
            scale_use: 0.15,
            disagreement: 0.45,
            item_effect: 0.15,
            expert_noise: 0.12,
        }
    }

    /// A small noisy set like the real ones users bring: 40 sources, three distortions each
    /// (120 items), six raters who disagree (bias 0.4, scale use 0.3, disagreement 0.9), an
    /// item effect of 0.9 score points that no factor sees, experts to 0.25: a linear model's
    /// grouped cross-validated Pearson correlation is then near 0.4.
    pub fn small_noisy() -> Self {
        Self {
            size: 32,
            sources: 40,
            distortions: Some(3),
            raters: 6,
            rater_bias: 0.4,
            scale_use: 0.3,
            disagreement: 0.9,
            item_effect: 1.3,
            expert_noise: 0.25,
        }
    }

    /// Checks the values, naming the field.
    ///
    /// # Errors
    /// A size below 16; no source, distortion or rater; more distortions than the 25 levels;
    /// a negative or non-finite spread.
    pub fn check(&self) -> Result<()> {
        if self.size < 16 {
            return Err(Error::WindowTooLarge { window: 11, width: self.size, height: self.size });
        }
        imss_core::check::positive("sources", self.sources as f64)?;
        imss_core::check::positive("raters", self.raters as f64)?;
        if let Some(k) = self.distortions {
            imss_core::check::in_range("distortions", k as f64, 1.0, LEVELS as f64)?;
        }
        for (field, v) in [
            ("rater_bias", self.rater_bias),
            ("scale_use", self.scale_use),
            ("disagreement", self.disagreement),
            ("item_effect", self.item_effect),
            ("expert_noise", self.expert_noise),
        ] {
            imss_core::check::non_negative(field, v)?;
        }
        Ok(())
    }

    /// The study, deterministic in `seed`.
    ///
    /// # Errors
    /// What [`PanelSpec::check`] rejects.
    pub fn generate(&self, seed: u64) -> Result<Dataset> {
        self.check()?;
        let sharpness = LinguisticVariable::three("sharpness", ["blurred", "soft", "sharp"], 0.0, 1.0)?;
        let noisiness = LinguisticVariable::three("noisiness", ["clean", "grainy", "noisy"], 0.0, 1.0)?;
        let scale = Scale { min: 1.0, max: 5.0 };
        let normal = |sd: f64, what: &'static str| {
            Normal::new(0.0, sd).map_err(|e| Error::Undefined { quantity: what, reason: e.to_string() })
        };
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let mut raters_rng = ChaCha12Rng::seed_from_u64(seed ^ 0x6a09_e667_f3bc_c908);
        let bias = normal(self.rater_bias, "rater bias")?;
        let slope = normal(self.scale_use, "scale use")?;
        let raters: Vec<(f64, f64)> =
            (0..self.raters).map(|_| (bias.sample(&mut raters_rng), slope.sample(&mut raters_rng).exp())).collect();
        let every: Vec<(Distortion, usize)> =
            levels().into_iter().flat_map(|kind| kind.into_iter().enumerate().map(|(g, d)| (d, g))).collect();
        let mut jobs = Vec::new();
        let mut references = Vec::with_capacity(self.sources);
        for g in 0..self.sources {
            let pattern = Pattern::ALL[g % Pattern::ALL.len()];
            let variant = g / Pattern::ALL.len();
            let image_seed = seed.wrapping_mul(31).wrapping_add(((g % Pattern::ALL.len()) * 7919 + variant) as u64);
            references.push(render(pattern, self.size, image_seed)?);
            let chosen: Vec<usize> = match self.distortions {
                None => (0..every.len()).collect(),
                Some(k) => {
                    let mut idx = rand::seq::index::sample(&mut rng, every.len(), k).into_vec();
                    idx.sort_unstable();
                    idx
                }
            };
            jobs.extend(chosen.into_iter().map(|d| (g, every[d].0, every[d].1)));
        }
        let (item_effect, disagreement, expert) = (
            normal(self.item_effect, "item effect")?,
            normal(self.disagreement, "rater disagreement")?,
            normal(self.expert_noise, "expert noise")?,
        );
        let rows: Vec<(Vec<f64>, f64, f64, usize, ItemInfo)> = jobs
            .par_iter()
            .enumerate()
            .map(|(i, &(g, d, grade))| {
                // Two streams per item: the world's (the distortion, what the experts see) and
                // the panel's, so that the factors do not depend on the panel.
                let item = 0x9e37_79b9_7f4a_7c15u64.wrapping_mul(i as u64 + 1);
                let mut rng = ChaCha12Rng::seed_from_u64(seed ^ item);
                let mut panel_rng = ChaCha12Rng::seed_from_u64(seed ^ item ^ 0x2545_f491_4f6c_dd1d);
                let x = &references[g];
                let y = d.apply(x, &mut rng)?;
                let q = 1.0 + 4.0 * (1.0 - impairment(&d, x)?) + item_effect.sample(&mut panel_rng);
                let ratings: Vec<f64> = raters
                    .iter()
                    .map(|(b, s)| {
                        (3.0 + s * (q - 3.0) + b + disagreement.sample(&mut panel_rng)).round().clamp(1.0, 5.0)
                    })
                    .collect();
                let panel = scale.summarise(&ratings)?;
                let mut f = quantitative(x, &y)?.to_vec();
                // The experts' words for what the distorted image shows.
                let (seen_blur, seen_noise) = (1.0 - f[3].min(0.0).exp(), (f[4] / 20.0).tanh());
                let mut words = |v: &LinguisticVariable, shown: f64| -> Result<f64> {
                    let mut s = 0.0;
                    for _ in 0..3 {
                        s += v.centroid(v.describe((shown + expert.sample(&mut rng)).clamp(0.0, 1.0)))?;
                    }
                    Ok(s / 3.0)
                };
                let (sharp, noisy) = (words(&sharpness, 1.0 - seen_blur)?, words(&noisiness, seen_noise)?);
                f.extend([sharp, noisy]);
                Ok((f, panel.mean, panel.spread, g, ItemInfo { kind: d.kind().to_owned(), level: level_of(&d), grade }))
            })
            .collect::<Result<_>>()?;
        let n = rows.len();
        Ok(Dataset {
            names: FACTORS.iter().map(|s| (*s).to_owned()).collect(),
            features: DMatrix::from_fn(n, FACTORS.len(), |i, j| rows[i].0[j]),
            target: DVector::from_iterator(n, rows.iter().map(|r| r.1)),
            spread: rows.iter().map(|r| r.2).collect(),
            raters: vec![self.raters; n],
            groups: rows.iter().map(|r| r.3).collect(),
            group_names: Vec::new(),
            info: rows.into_iter().map(|r| Some(r.4)).collect(),
            fold: None,
        })
    }
}

/// The number of graded distortion levels of [`levels`].
const LEVELS: usize = 25;

/// The generated data set: every [`Pattern`] with `variants` seeds at `size × size`, each with
/// every graded distortion of [`levels`], scored by the simulated panel
/// ([`PanelSpec::every_level`]); deterministic in `seed`.
///
/// # Errors
/// `size` below 16 or zero variants.
pub fn generate(size: usize, variants: usize, seed: u64) -> Result<Dataset> {
    imss_core::check::positive("variants", variants as f64)?;
    PanelSpec::every_level(size, variants).generate(seed)
}

/// The most rows of one CSV file.
pub const MAX_ROWS: usize = 1_000_000;
/// The most columns of one CSV file.
pub const MAX_COLUMNS: usize = 10_000;
/// The most folds of a split given in a CSV file's `fold` column.
pub const MAX_FOLDS: usize = 100;

impl Dataset {
    /// Reads a CSV of factors and panel scores (by the `csv` crate): a header row, then one
    /// row per item. Columns `group` (the item's source: any text, e.g. an image's name, or a
    /// number) and `qi` (the panel score) are required; `spread` (the panel's standard
    /// deviation), `raters` and `fold` (a given cross-validation split, 0-based) are optional;
    /// every other column is a factor.
    ///
    /// Fields may be quoted (`"a, b"`), lines end in LF or CRLF, a UTF-8 byte-order mark is
    /// skipped, blank lines are ignored, and a first column without a name (or named
    /// `Unnamed: 0`), the index pandas' `to_csv` writes, is dropped. Groups that are all
    /// non-negative integers keep their numbers; otherwise each distinct text becomes a group
    /// id in order of first appearance, its text in [`Dataset::group_names`]. At most
    /// [`MAX_ROWS`] rows and [`MAX_COLUMNS`] columns.
    ///
    /// # Errors
    /// [`Error::Csv`] naming the line (and the column) for a missing, unnamed or repeated
    /// column, a ragged row, an unclosed quote or invalid UTF-8, a value that is not a finite
    /// number, a negative `spread`, `raters` not a positive integer, fold ids that are not
    /// `0..k` (every id used, `2 ≤ k ≤` [`MAX_FOLDS`]); an empty file.
    pub fn from_csv(text: &str) -> Result<Self> {
        // A spreadsheet's UTF-8 byte-order mark is not part of the first column's name.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(imss_core::Error::Empty { field: "csv" }.into());
        }
        // The 1-based line of a record that starts at a byte offset: the csv crate's offset (and
        // line count) can fall on the terminator before the record (CRLF).
        let bytes = text.as_bytes();
        let line_of = |byte: u64| {
            let mut b = (byte as usize).min(bytes.len());
            while b < bytes.len() && matches!(bytes[b], b'\r' | b'\n') {
                b += 1;
            }
            1 + bytes[..b].iter().filter(|&&c| c == b'\n').count()
        };
        let at = |e: &csv::Error| e.position().map_or(1, |p| line_of(p.byte()));
        let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
        let header = reader.headers().map_err(|e| Error::Csv { line: at(&e), message: e.to_string() })?.clone();
        let mut cols: Vec<&str> = header.iter().collect();
        // pandas writes its index as a first column without a name.
        let index = matches!(cols.first(), Some(&"") | Some(&"Unnamed: 0")) && cols.len() > 1;
        if index {
            cols.remove(0);
        }
        let skip = usize::from(index);
        if cols.len() > MAX_COLUMNS {
            return Err(Error::Csv {
                line: 1,
                message: format!("{} columns is above the bound of {MAX_COLUMNS}", cols.len()),
            });
        }
        for (c, name) in cols.iter().enumerate() {
            if name.is_empty() {
                return Err(Error::Csv { line: 1, message: format!("column {} has no name", c + 1 + skip) });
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
        let mut group_text: Vec<String> = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| Error::Csv {
                line: at(&e),
                message: match e.kind() {
                    csv::ErrorKind::UnequalLengths { len, .. } => {
                        format!("{} cells for {} columns", (*len as usize).saturating_sub(skip), cols.len())
                    }
                    _ => e.to_string(),
                },
            })?;
            let line = record.position().map_or(0, |p| line_of(p.byte()));
            if record.iter().all(str::is_empty) {
                continue;
            }
            if rows.len() == MAX_ROWS {
                return Err(Error::Csv { line, message: format!("more than {MAX_ROWS} rows, the bound of one file") });
            }
            let cells: Vec<&str> = record.iter().skip(skip).collect();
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
            if cells[group].is_empty() {
                return Err(Error::Csv { line, message: "column `group` is empty".into() });
            }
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
            group_text.push(cells[group].to_owned());
            rows.push((f, num(qi)?, sd, r, k));
        }
        if rows.is_empty() {
            return Err(imss_core::Error::Empty { field: "csv rows" }.into());
        }
        if fold.is_some() {
            // A given split: fold ids 0, 1, …, k − 1, each used, k from 2 to MAX_FOLDS.
            let used: std::collections::BTreeSet<usize> = rows.iter().filter_map(|r| r.4).collect();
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
        // Numbered groups keep their numbers; named ones are numbered by first appearance.
        let numbers: Option<Vec<usize>> = group_text.iter().map(|g| g.parse::<usize>().ok()).collect();
        let (groups, group_names) = match numbers {
            Some(g) => (g, Vec::new()),
            None => {
                let mut names: Vec<String> = Vec::new();
                let mut ids = std::collections::HashMap::new();
                let g = group_text
                    .iter()
                    .map(|t| {
                        *ids.entry(t.clone()).or_insert_with(|| {
                            names.push(t.clone());
                            names.len() - 1
                        })
                    })
                    .collect();
                (g, names)
            }
        };
        let n = rows.len();
        Ok(Self {
            names: factor_cols.iter().map(|&c| cols[c].to_owned()).collect(),
            features: DMatrix::from_fn(n, factor_cols.len(), |i, j| rows[i].0[j]),
            target: DVector::from_iterator(n, rows.iter().map(|r| r.1)),
            spread: rows.iter().map(|r| r.2).collect(),
            raters: rows.iter().map(|r| r.3).collect(),
            groups,
            group_names,
            info: vec![None; n],
            fold: fold.map(|_| rows.iter().map(|r| r.4.unwrap_or(0)).collect()),
        })
    }

    /// The sets' rows one after the other, as one set (groups as they are: renumber them
    /// first to keep sets' sources apart; group names are not kept).
    ///
    /// # Errors
    /// No set; sets whose factor names differ.
    pub fn concat(sets: &[Dataset]) -> Result<Self> {
        let first = sets.first().ok_or(imss_core::Error::Empty { field: "data sets" })?;
        if let Some(other) = sets.iter().find(|s| s.names != first.names) {
            return Err(Error::Undefined {
                quantity: "joined data set",
                reason: format!("factors {:?} and {:?} differ", first.names, other.names),
            });
        }
        let n: usize = sets.iter().map(|s| s.target.len()).sum();
        let rows: Vec<(&Dataset, usize)> = sets.iter().flat_map(|s| (0..s.target.len()).map(move |i| (s, i))).collect();
        Ok(Self {
            names: first.names.clone(),
            features: DMatrix::from_fn(n, first.names.len(), |i, j| rows[i].0.features[(rows[i].1, j)]),
            target: DVector::from_iterator(n, rows.iter().map(|(s, i)| s.target[*i])),
            spread: rows.iter().map(|(s, i)| s.spread[*i]).collect(),
            raters: rows.iter().map(|(s, i)| s.raters[*i]).collect(),
            groups: rows.iter().map(|(s, i)| s.groups[*i]).collect(),
            group_names: Vec::new(),
            info: rows.iter().map(|(s, i)| s.info[*i].clone()).collect(),
            fold: sets.iter().map(|s| s.fold.clone()).collect::<Option<Vec<Vec<usize>>>>().map(|f| f.concat()),
        })
    }

    /// The set's own fold split ([`Dataset::fold`]) as the test items of each fold, the form
    /// [`crate::cross_validate`] and [`crate::Ensemble::cross_validate`] take.
    #[must_use]
    pub fn folds(&self) -> Option<Vec<Vec<usize>>> {
        let fold = self.fold.as_ref()?;
        let k = fold.iter().copied().max().map_or(0, |m| m + 1);
        Some((0..k).map(|j| (0..fold.len()).filter(|&i| fold[i] == j).collect()).collect())
    }

    /// The set with the split `folds` (the test items of each fold, as [`crate::group_kfold`]
    /// gives them) as its own [`Dataset::fold`]; items no fold names go to fold 0.
    #[must_use]
    pub fn with_folds(mut self, folds: &[Vec<usize>]) -> Self {
        let mut fold = vec![0; self.target.len()];
        for (k, test) in folds.iter().enumerate() {
            for &i in test {
                if let Some(f) = fold.get_mut(i) {
                    *f = k;
                }
            }
        }
        self.fold = Some(fold);
        self
    }

    /// The set as a CSV that [`Dataset::from_csv`] reads back to the same set (numbers in
    /// their shortest exact form): columns `fold` (when the set has a split), `group` (its
    /// name when the set has [`Dataset::group_names`]), `qi`, `spread`, `raters` and the
    /// factors. Texts holding a comma or a quote are quoted.
    #[must_use]
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let quote = |t: &str| {
            if t.contains([',', '"', '\n', '\r']) { format!("\"{}\"", t.replace('"', "\"\"")) } else { t.to_owned() }
        };
        let mut out = String::new();
        let names: Vec<String> = self.names.iter().map(|n| quote(n)).collect();
        let fold = if self.fold.is_some() { "fold," } else { "" };
        let _ = writeln!(out, "{fold}group,qi,spread,raters,{}", names.join(","));
        for i in 0..self.target.len() {
            if let Some(f) = &self.fold {
                let _ = write!(out, "{},", f[i]);
            }
            let g = self.groups[i];
            let group = self.group_names.get(g).map_or_else(|| g.to_string(), |t| quote(t));
            let row: Vec<String> = self.features.row(i).iter().map(|v| format!("{v:e}")).collect();
            let _ =
                writeln!(out, "{group},{:e},{:e},{},{}", self.target[i], self.spread[i], self.raters[i], row.join(","));
        }
        out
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
            group_names: self.group_names.clone(),
            info: idx.iter().map(|&i| self.info[i].clone()).collect(),
            fold: self.fold.as_ref().map(|f| idx.iter().map(|&i| f[i]).collect()),
        }
    }
}

//! Inputs for the side-by-side runs with the field's peers (`xtask/peers/*.py`), and the
//! crate's own figures on them.
//!
//! `cargo xtask peers rfid3d --out FILE` writes recorded RSS readings for the 3-D
//! localisation comparison with SciPy's `least_squares(method="lm")` (MINPACK):
//! `xtask/peers/scipy_rfid_lm.py FILE` fits them and writes SciPy's figures, committed in
//! `xtask/peers/figures/`; the workspace test `peers` runs `rfid-lm` on the same readings and
//! compares.
//!
//! `cargo xtask peers quality --out DIR` writes the generated quality panels (the small noisy
//! and the large clean preset, with their fold splits) that `xtask/peers/sklearn_mlp.py` runs
//! scikit-learn's `MLPRegressor` on; the claims `fdv.nn.sklearn_*` run the quality index on
//! the same files and folds.
//!
//! `cargo xtask peers coverage --out DIR` writes the covering instances of the scaling family
//! that `xtask/peers/highs_cover.py` solves with HiGHS; the claim `coverage.solver.highs` solves
//! them with `coverage-ilp`'s own solver and compares.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use clap::{Args as ClapArgs, Subcommand};
use imss_core::nalgebra::{Point3, Vector3};
use imss_core::{ReaderId, RssReading, TagId};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rfid_lm::{Layout, Localiser, PathLoss, ReadParams, Start, simulate_readings};
use serde::{Deserialize, Serialize};

pub mod coverage;
pub mod quality;

/// `cargo xtask peers`.
#[derive(ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// Recorded readings for the 3-D RFID comparison with SciPy's least_squares(method="lm").
    Rfid3d {
        /// Where to write the readings (JSON).
        #[arg(long)]
        out: PathBuf,
        /// Tags per layout.
        #[arg(long, default_value_t = 500)]
        tags: usize,
        /// Seed of the tag positions and the shadowing.
        #[arg(long, default_value_t = 15)]
        seed: u64,
    },
    /// The generated quality panels for the comparison with scikit-learn's MLPRegressor.
    Quality {
        /// The folder to write (`quality-small-K.csv`, `quality-large-K.csv`).
        #[arg(long)]
        out: PathBuf,
        /// Seed of the panels and their folds.
        #[arg(long, default_value_t = quality::SEED)]
        seed: u64,
    },
    /// The covering instances of the scaling family, for the comparison with HiGHS.
    Coverage {
        /// The folder to write (`scaling-<width>-<tilts>-<k>.json`).
        #[arg(long)]
        out: PathBuf,
    },
    /// A simulated MOTChallenge sequence (det.txt, gt.txt, seqinfo.ini): people walking,
    /// a detector that misses 35 % of them with 9 px noise and false alarms.
    Mot {
        /// The folder to write.
        #[arg(long)]
        out: PathBuf,
        /// Seed of the paths and the detector.
        #[arg(long, default_value_t = 2026)]
        seed: u64,
    },
}

/// Runs `cargo xtask peers`.
///
/// # Errors
/// The file cannot be written; no tags asked for.
pub fn run(args: &Args) -> Result<()> {
    match &args.what {
        What::Rfid3d { out, tags, seed } => {
            let data = Rfid3d::generate(*tags, *seed)?;
            data.write(out)?;
            println!("{} tags × {} layouts written to {}", tags, data.layouts.len(), out.display());
            Ok(())
        }
        What::Quality { out, seed } => {
            for (name, set) in quality::generate(*seed)? {
                let path = out.join(format!("{name}.csv"));
                std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
                std::fs::write(&path, set.to_csv()).with_context(|| format!("writing {}", path.display()))?;
                println!("{} items, {} factors written to {}", set.target.len(), set.names.len(), path.display());
            }
            Ok(())
        }
        What::Coverage { out } => {
            std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
            for (name, inst) in coverage::generate()? {
                let path = out.join(format!("{name}.json"));
                std::fs::write(&path, serde_json::to_string(&inst)?)
                    .with_context(|| format!("writing {}", path.display()))?;
                println!("{} candidates, {} targets written to {}", inst.covers.len(), inst.targets, path.display());
            }
            Ok(())
        }
        What::Mot { out, seed } => {
            let walkers = crate::walkers::Walkers::default();
            let (gt, det) = walkers.generate(*seed);
            std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
            let seqinfo = format!(
                "[Sequence]\nname=mot-people\nimDir=img1\nframeRate=25\nseqLength={}\nimWidth=1920\nimHeight=1080\nimExt=.jpg\n",
                walkers.frames
            );
            for (name, text) in
                [("gt.txt", gmphd::write_mot_truth(&gt)), ("det.txt", gmphd::write_mot(&det)), ("seqinfo.ini", seqinfo)]
            {
                let path = out.join(name);
                std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
            }
            println!(
                "{} frames: {} true boxes, {} detections, written to {}",
                walkers.frames,
                gt.len(),
                det.len(),
                out.display()
            );
            Ok(())
        }
    }
}

/// The room of the comparison: 6 × 5 m, readers at 2.5 m, tags at 1 m.
pub const ROOM: (f64, f64) = (6.0, 5.0);
/// The readers' height (every reader: a flat layout).
pub const READER_HEIGHT: f64 = 2.5;
/// The tags' height.
pub const TAG_HEIGHT: f64 = 1.0;

/// Recorded readings of tags in the room, for two flat layouts (the four corners; the corners
/// and the wall midpoints), and the start point of the plain solves.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rfid3d {
    /// What the file holds.
    pub about: String,
    /// The log-distance model of every reader: P0 (dBm at d0), d0 (m), exponent n, σ (dB).
    pub model: Model,
    /// The start of the plain solves (crate and SciPy alike).
    pub start: [f64; 3],
    /// The layouts.
    pub layouts: Vec<RecordedLayout>,
}

/// The log-distance model's parameters, as in `PathLoss::new`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Mean power at `d0_m` (dBm).
    pub p0_dbm: f64,
    /// Reference distance (m).
    pub d0_m: f64,
    /// Path-loss exponent.
    pub exponent: f64,
    /// Shadowing standard deviation (dB).
    pub sigma_db: f64,
}

/// One layout's readers and its tags' readings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedLayout {
    /// The layout's name ("4", "8": its reader count).
    pub name: String,
    /// Reader positions (m).
    pub readers: Vec<[f64; 3]>,
    /// The tags.
    pub tags: Vec<RecordedTag>,
}

/// One tag: where it was and what each reader measured (dBm, in reader order).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedTag {
    /// True position (m).
    pub truth: [f64; 3],
    /// Power at each reader (dBm).
    pub rss: Vec<f64>,
}

impl Rfid3d {
    /// `tags` tags at 1 m height, uniformly over the room, read by each layout with
    /// independent log-normal shadowing (σ = 2 dB), seeded by `seed`.
    ///
    /// # Errors
    /// No tags.
    pub fn generate(tags: usize, seed: u64) -> Result<Self> {
        if tags == 0 {
            bail!("--tags must be at least 1");
        }
        let model = Model { p0_dbm: -40.0, d0_m: 1.0, exponent: 2.2, sigma_db: 2.0 };
        let corners = [(0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)];
        let mids = [(3.0, 0.0), (6.0, 2.5), (3.0, 5.0), (0.0, 2.5)];
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let settings = ReadParams { sensitivity_dbm: -120.0, miss_probability: 0.0 }.check()?;
        let mut layouts = Vec::new();
        for (name, xy) in [("4", corners.to_vec()), ("8", corners.iter().chain(&mids).copied().collect())] {
            let readers: Vec<[f64; 3]> = xy.iter().map(|&(x, y)| [x, y, READER_HEIGHT]).collect();
            let layout = layout(&model, &readers)?;
            let mut recorded = Vec::with_capacity(tags);
            for _ in 0..tags {
                let truth = Point3::new(rng.random_range(0.0..ROOM.0), rng.random_range(0.0..ROOM.1), TAG_HEIGHT);
                let rs = simulate_readings(&layout, TagId(1), &truth, 0.0, &settings, &mut rng)?;
                if rs.len() != readers.len() {
                    bail!("a reader missed a tag with the sensitivity at -120 dBm");
                }
                recorded.push(RecordedTag {
                    truth: truth.coords.into(),
                    rss: rs.iter().map(RssReading::rss_dbm).collect(),
                });
            }
            layouts.push(RecordedLayout { name: name.to_owned(), readers, tags: recorded });
        }
        Ok(Self {
            about: "RSS readings (dBm) of tags at 1 m in a 6 × 5 m room, readers at 2.5 m; made by `cargo xtask peers rfid3d`".to_owned(),
            model,
            start: [ROOM.0 / 2.0, ROOM.1 / 2.0, (TAG_HEIGHT + READER_HEIGHT) / 2.0],
            layouts,
        })
    }

    /// Reads a file written by [`Rfid3d::write`].
    ///
    /// # Errors
    /// The file cannot be read or is not such a file (the error names the field).
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        serde_path_to_error::deserialize(de).with_context(|| format!("in {}", path.display()))
    }

    /// Writes the readings as JSON.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write(&self, path: &Path) -> Result<()> {
        std::fs::write(path, serde_json::to_string(self)?).with_context(|| format!("writing {}", path.display()))
    }
}

impl RecordedLayout {
    /// The layout as `rfid-lm` sees it.
    ///
    /// # Errors
    /// An invalid model or reader position.
    pub fn layout(&self, model: &Model) -> Result<Layout> {
        layout(model, &self.readers)
    }

    /// Tag `k`'s readings, reader `i` with id `i`.
    ///
    /// # Errors
    /// A non-finite power.
    pub fn readings(&self, k: usize) -> Result<Vec<RssReading>> {
        let tag = &self.tags[k];
        let readings = tag.rss.iter().enumerate().map(|(i, &p)| RssReading::new(0.0, ReaderId(i as u32), TagId(1), p));
        Ok(readings.collect::<imss_core::Result<Vec<_>>>()?)
    }
}

fn layout(model: &Model, readers: &[[f64; 3]]) -> Result<Layout> {
    let m = PathLoss::new(model.p0_dbm, model.d0_m, model.exponent, model.sigma_db)?;
    let positions: Vec<Point3<f64>> = readers.iter().map(|&p| Point3::from(p)).collect();
    Ok(Layout::with_model(&positions, m)?)
}

/// The plain 3-D solve of the comparison: from `start`, with no room bounds (a box of ±100 m,
/// as SciPy's unbounded `lm`).
///
/// # Errors
/// An invalid layout.
pub fn plain_localiser(layout: Layout, start: [f64; 3]) -> Result<Localiser<3>> {
    let far = Vector3::repeat(100.0);
    Ok(Localiser::<3>::new(layout, TAG_HEIGHT)?
        .with_start(Start::Point(Vector3::from(start)))
        .with_bounds(-far, far)?)
}

/// SciPy's fits of the recorded readings (`xtask/peers/figures/scipy_rfid_lm.json`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScipyRfid3d {
    /// What the file holds.
    pub about: String,
    /// SciPy's version.
    pub scipy: String,
    /// NumPy's version.
    pub numpy: String,
    /// One entry per layout of the readings, in their order.
    pub layouts: Vec<ScipyLayout>,
}

/// SciPy's fits of one layout's tags.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScipyLayout {
    /// The layout's name.
    pub name: String,
    /// With SciPy's default tolerances (`ftol = xtol = gtol = 1e-8`).
    pub default: ScipyFits,
    /// With `ftol = xtol = gtol = 1e-15`: the reference.
    pub tight: ScipyFits,
    /// Best of 3 passes, per solve, default tolerances (s).
    pub seconds_per_solve: f64,
}

/// SciPy's fits, one entry per tag.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScipyFits {
    /// The fitted positions (m).
    pub x: Vec<[f64; 3]>,
    /// The final costs `$\tfrac12 \sum r_i^2$` (σ units).
    pub cost: Vec<f64>,
    /// `$\lVert J^\top r \rVert_\infty$` at the fit.
    pub gradient_inf: Vec<f64>,
    /// RMSE against the truth (m).
    pub rmse_m: f64,
    /// Fits above the readers' plane.
    pub above_readers: usize,
}

/// The committed readings and SciPy's fits of them.
///
/// # Errors
/// A file is missing or malformed, or the two do not match (layouts, tag counts).
pub fn recorded_rfid3d() -> Result<(Rfid3d, ScipyRfid3d)> {
    let root = crate::project_root().join("xtask/peers");
    let data = Rfid3d::read(&root.join("data/rfid3d-readings.json"))?;
    let path = root.join("figures/scipy_rfid_lm.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let scipy: ScipyRfid3d = serde_path_to_error::deserialize(de).with_context(|| format!("in {}", path.display()))?;
    let matches = data.layouts.len() == scipy.layouts.len()
        && data.layouts.iter().zip(&scipy.layouts).all(|(d, s)| {
            d.name == s.name
                && [s.default.x.len(), s.default.cost.len(), s.tight.x.len(), s.tight.cost.len()]
                    .iter()
                    .all(|&k| k == d.tags.len())
        });
    if !matches {
        bail!(
            "{} does not hold SciPy's fits of every recorded tag: run xtask/peers/scipy_rfid_lm.py again",
            path.display()
        );
    }
    Ok((data, scipy))
}

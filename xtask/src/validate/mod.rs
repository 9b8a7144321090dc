//! `cargo xtask validate`: a registry of claims, each reproduced and checked.
//!
//! A claim states what a paper (or a closed form, or a peer) asserts, measures it here, and
//! compares the two with a stated tolerance. Groups of claims live next to the code they
//! check (`stereo.rs`, …) and are registered in [`GROUPS`], which fixes the report order.
//!
//! Every claim carries a negative control ([`Claim::control`]): the same measurement code
//! run on a deliberately broken model, input or implementation, judged by the same check,
//! which must fail it. A claim's measurement is written as a function of `broken: bool` and
//! run both ways by [`Context::controlled`]; `--inject-controls` ([`Context::inject`]) swaps
//! the two, so that every claim's own measurement runs on its broken model and must fail
//! (`tests/tests/controls.rs` checks that it does).

mod claim;
mod coverage;
mod dither;
mod events;
mod fdv;
mod gmphd;
mod html;
mod mismatch;
pub mod net;
mod parallel;
mod report;
mod rfid;
mod stats;
mod stereo;
pub mod system;

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use imss_cli::output::OutputFolder;
use imss_cli::report::Figures;
use indicatif::{ProgressBar, ProgressStyle};

pub use claim::{Check, Claim, Control, least, worst};
pub use report::{Report, Table};

/// Command-line options of `cargo xtask validate`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Seed of every random generator; the same seed gives the same report.
    #[arg(long, default_value_t = 2011)]
    pub seed: u64,
    /// Smaller Monte Carlo runs, for CI.
    #[arg(long)]
    pub quick: bool,
    /// Run only the claims whose id starts with this prefix (e.g. `stereo.convergent`).
    #[arg(long)]
    pub only: Option<String>,
    /// Output folder (default: `target/imss-report` in the workspace).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run every claim's measurement on its control's broken model (and the control on the
    /// real one): every claim must then fail. A check of the controls themselves.
    #[arg(long)]
    pub inject_controls: bool,
}

/// What to compute.
#[derive(Debug, Clone, Default)]
pub struct Settings {
    /// Seed of every random generator.
    pub seed: u64,
    /// Smaller Monte Carlo runs.
    pub quick: bool,
    /// Only the claims whose id starts with this prefix.
    pub only: Option<String>,
    /// Every claim measured on its control's broken model (see [`Context::inject`]).
    pub inject: bool,
}

/// What a claim group gets to work with.
pub struct Context {
    /// The run's seed; each group derives its own generators from it.
    pub seed: u64,
    /// Whether to run the small Monte Carlo sizes.
    pub quick: bool,
    /// The plots and tables written so far, and where plots go.
    pub figures: Figures,
    /// Fault injection: every claim's measurement runs on its control's broken model and its
    /// control on the real one, so that every claim must fail.
    pub inject: bool,
}

impl Context {
    /// Runs `measure` on the real model (`broken = false`) and on its control's broken model
    /// (`broken = true`): `(measured, control)`. Under [`Context::inject`] the two swap.
    ///
    /// # Errors
    /// What `measure` returns.
    pub fn controlled<T>(&self, mut measure: impl FnMut(bool) -> Result<T>) -> Result<(T, T)> {
        let real = measure(self.inject)?;
        let broken = measure(!self.inject)?;
        Ok((real, broken))
    }

    /// `(real, broken)`, swapped under [`Context::inject`]: for a model chosen up front.
    pub fn pick<T>(&self, real: T, broken: T) -> (T, T) {
        if self.inject { (broken, real) } else { (real, broken) }
    }

    /// `full` normally, `quick` under `--quick`.
    pub fn size(&self, full: usize, quick: usize) -> usize {
        if self.quick { quick } else { full }
    }

    /// A deterministic seed for one named piece of work.
    pub fn seed_for(&self, name: &str) -> u64 {
        // FNV-1a over the name, mixed with the run seed.
        let h = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
        h ^ self.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }

    /// The path of a new plot file; records it for the report.
    pub fn plot_path(&mut self, name: &str) -> PathBuf {
        self.figures.plot_path(name)
    }
}

/// A group of claims sharing an id prefix.
pub struct Group {
    /// The id prefix, e.g. `stereo`.
    pub prefix: &'static str,
    /// What the group checks, for the progress bar.
    pub title: &'static str,
    /// Computes the group's claims (and writes its plots).
    pub run: fn(&mut Context) -> Result<Vec<Claim>>,
}

/// Every claim group, in report order.
pub const GROUPS: &[Group] = &[
    Group { prefix: "stereo", title: "stereo geometry (Papers I, III, XIV)", run: stereo::run },
    Group { prefix: "dither", title: "dithering (Papers II, III)", run: dither::run },
    Group { prefix: "gmphd", title: "GM-PHD tracking (Papers VII, IX)", run: gmphd::run },
    Group { prefix: "rfid", title: "RFID localisation and tracking (Paper IV)", run: rfid::run },
    Group { prefix: "coverage", title: "camera planning (Papers V, VI)", run: coverage::run },
    Group { prefix: "fdv", title: "quality index (Paper VIII)", run: fdv::run },
    Group { prefix: "mismatch", title: "the estimators in a world they do not assume", run: mismatch::run },
    Group { prefix: "system", title: "the whole system in a care-home room", run: system::run },
    Group { prefix: "events", title: "care-home events from the tracks (recognition and decision)", run: events::run },
    Group { prefix: "net", title: "the room as separate nodes over Zenoh", run: net::run },
];

/// Computes the claims selected by `only` into `dir` (plots) and returns the report.
///
/// # Errors
/// When a group fails to run (a bug, or a plot that cannot be written), not when a claim fails.
pub fn compute(seed: u64, quick: bool, only: Option<&str>, dir: &Path) -> Result<Report> {
    compute_with(&Settings { seed, quick, only: only.map(str::to_owned), inject: false }, dir)
}

/// Computes the claims of `settings` into `dir` (plots) and returns the report.
///
/// # Errors
/// When a group fails to run (a bug, or a plot that cannot be written), not when a claim fails.
pub fn compute_with(settings: &Settings, dir: &Path) -> Result<Report> {
    let Settings { seed, quick, ref only, inject } = *settings;
    let only = only.as_deref();
    let mut ctx = Context { seed, quick, figures: Figures::new(dir), inject };
    let selected: Vec<&Group> =
        GROUPS.iter().filter(|g| only.is_none_or(|o| o.starts_with(g.prefix) || g.prefix.starts_with(o))).collect();
    let bar = ProgressBar::new(selected.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut claims = Vec::new();
    for g in selected {
        bar.set_message(g.title);
        let mut found = (g.run)(&mut ctx).with_context(|| format!("claim group `{}`", g.prefix))?;
        found.retain(|c| only.is_none_or(|o| c.id.starts_with(o)));
        claims.extend(found);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(Report { seed, quick, claims, plots: ctx.figures.plots, tables: ctx.figures.tables })
}

/// Runs `cargo xtask validate`: computes, prints the table, writes the report atomically.
/// Returns whether every claim passed.
///
/// # Errors
/// When the claims cannot be computed or the report cannot be written.
pub fn run(args: &Args) -> Result<bool> {
    let out = args.out.clone().unwrap_or_else(|| crate::project_root().join("target").join("imss-report"));
    let settings =
        Settings { seed: args.seed, quick: args.quick, only: args.only.clone(), inject: args.inject_controls };
    let folder = OutputFolder::claim(&out)?;
    let report = write_atomically(&folder, "cargo xtask validate", |dir| compute_with(&settings, dir))?;
    print!("{}", report.table());
    println!("report: {}", out.join("report.md").display());
    Ok(report.all_pass())
}

/// Builds a report with `build` and writes it into `out` (see [`OutputFolder::write`]: staged
/// beside it, swapped in only when complete, so a failed run leaves the old report as it was).
///
/// # Errors
/// What `build` returns; folders that cannot be made, removed or renamed.
pub fn write_atomically(
    out: &OutputFolder,
    command: &str,
    build: impl FnOnce(&Path) -> Result<Report>,
) -> Result<Report> {
    out.write(command, |dir| {
        let r = build(dir)?;
        r.write(dir)?;
        Ok(r)
    })
}

/// The fusion claims' broken RFID fix: the readers' frame misregistered by [`MISREGISTRATION`]
/// along `x`, and the fix reported as a hundred times more certain than it is (the tracker
/// trusts it as if it were centimetre-accurate). Trusting fixes that are two metres off drags
/// the fused tracks away; the claims' fusion must then lose to the better single sensor.
///
/// # Errors
/// Never for a valid fix (a hundredth of a positive definite covariance is one).
pub(crate) fn misregistered(
    m: &imss_core::PositionMeasurement<2>,
) -> imss_core::Result<imss_core::PositionMeasurement<2>> {
    let mut z = *m.z();
    z[0] += MISREGISTRATION;
    let broken = imss_core::PositionMeasurement::from_parts(m.time(), m.sensor(), z, m.r() / 100.0)?;
    Ok(match m.tag() {
        Some(tag) => broken.with_tag(tag),
        None => broken,
    })
}

/// The misregistration (m) of [`misregistered`]'s RFID frame.
pub(crate) const MISREGISTRATION: f64 = 2.0;

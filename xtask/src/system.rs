//! `cargo xtask system`: the whole loop on a user's scenario file (or the built-in care-home
//! room) — planning, simulated sensors, vision/RFID/fused tracking, the quality gate, dithering
//! and a moving pair — written as a report folder (`report.json`, `report.md`, `index.html`
//! and the plots) that appears only when complete.
//!
//! `--print-default` writes the built-in scenario as JSON, the starting point for one's own.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use imss_system::{Scenario, System};

use crate::output::OutputFolder;
use crate::validate::system::Runs;
use crate::validate::{Context, Report, write_atomically};

/// Command-line options of `cargo xtask system`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The scenario file (JSON); the built-in care-home room when absent.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder (default: `target/imss-system` in the workspace).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the built-in scenario as JSON and exit.
    #[arg(long, conflicts_with_all = ["scenario", "out"])]
    pub print_default: bool,
}

/// Runs the task.
///
/// # Errors
/// An unreadable, malformed or inconsistent scenario (naming the field); run failures. The
/// output folder is left as it was.
pub fn run(args: &Args) -> Result<()> {
    if args.print_default {
        println!("{}", serde_json::to_string_pretty(&Scenario::care_home())?);
        return Ok(());
    }
    let out = args.out.clone().unwrap_or_else(|| crate::project_root().join("target").join("imss-system"));
    let folder = OutputFolder::claim(&out)?;
    let scenario = match &args.scenario {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
            Scenario::from_json(&text).with_context(|| format!("in {}", path.display()))?
        }
        None => Scenario::care_home(),
    };
    let seed = scenario.seed;
    let report = write_atomically(&folder, "cargo xtask system", |dir| {
        let bar = indicatif::ProgressBar::new(Runs::STEPS + 2);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message("planning the pairs");
        let system = System::new(scenario)?;
        let runs = Runs::with_progress(&system, |name| {
            bar.inc(1);
            bar.set_message(name.to_owned());
        })?;
        bar.set_message("drawing the report");
        bar.inc(1);
        let mut ctx =
            Context { seed, quick: false, dir: dir.to_owned(), plots: Vec::new(), tables: Vec::new(), inject: false };
        runs.draw(&mut ctx, &system)?;
        bar.finish_and_clear();
        std::fs::write(dir.join("plan.json"), serde_json::to_string_pretty(&system.plan)? + "\n")?;
        Ok(Report { seed, quick: false, claims: Vec::new(), plots: ctx.plots, tables: ctx.tables })
    })?;
    for t in &report.tables {
        print!("{}", t.markdown());
    }
    println!("report: {}", out.join("index.html").display());
    Ok(())
}

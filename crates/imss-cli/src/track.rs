//! `imss track`: run the GM-PHD filter on a scenario file and write its tracks.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use gmphd::ScenarioFile;

/// Command-line options of `imss track`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// A scenario in the Vo–Ma JSON layout (see the `gmphd::scenario` docs).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Where to write the per-step estimates and the summary (JSON).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs the filter with the scenario's own settings and writes the output.
///
/// # Errors
/// An unreadable or invalid scenario, or an unwritable output.
pub fn run(args: &Args) -> Result<()> {
    let text =
        std::fs::read_to_string(&args.scenario).with_context(|| format!("reading {}", args.scenario.display()))?;
    let scenario = ScenarioFile::from_json(&text).with_context(|| format!("in {}", args.scenario.display()))?;
    let out = scenario.run(scenario.params()?)?;
    let json = serde_json::to_string_pretty(&out)?;
    std::fs::write(&args.out, json + "\n").with_context(|| format!("writing {}", args.out.display()))?;
    let s = &out.summary;
    println!(
        "{} scans: mean OSPA {}, mean GOSPA {}, {} labels, {:.1} µs per scan",
        out.steps.len(),
        s.ospa_mean.map_or("n/a".into(), |v| format!("{v:.3}")),
        s.gospa_mean.map_or("n/a".into(), |v| format!("{v:.3}")),
        s.labels,
        1e6 * s.seconds_per_step
    );
    Ok(())
}

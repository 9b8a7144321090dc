//! The validation report: `report.json` (stable, machine-readable), `report.md` and the table.

use std::path::Path;

use anyhow::{Context as _, Result};
use serde::Serialize;

pub use imss_cli::report::Table;

use super::claim::{Claim, fmt};

/// The outcome of a validation run.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The seed of every generator.
    pub seed: u64,
    /// Whether the small Monte Carlo sizes were used.
    pub quick: bool,
    /// The claims, in registry order.
    pub claims: Vec<Claim>,
    /// Plot files, relative to the report folder.
    pub plots: Vec<String>,
    /// Tables of results that are not claims (e.g. the system's evaluation grid).
    pub tables: Vec<Table>,
}

/// The control's measured value and whether it failed, for a table cell.
pub(crate) fn control_cell(c: &Claim) -> String {
    match c.the_control() {
        None => "none".to_owned(),
        Some(k) => format!("{} {}", fmt(k.measured), if k.pass { "PASSES" } else { "fails" }),
    }
}

impl Report {
    /// Whether every claim passed (and there was at least one).
    pub fn all_pass(&self) -> bool {
        !self.claims.is_empty() && self.claims.iter().all(|c| c.pass)
    }

    /// The JSON text of `report.json`.
    ///
    /// # Errors
    /// Only if serialisation fails.
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string_pretty(self)? + "\n")
    }

    /// Writes `report.json`, `report.md` and `index.html` into `dir` (where the plots are).
    ///
    /// # Errors
    /// When a file cannot be written or a plot read.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::write(dir.join("report.json"), self.to_json()?).context("writing report.json")?;
        std::fs::write(dir.join("report.md"), self.markdown()).context("writing report.md")?;
        std::fs::write(dir.join("index.html"), super::html::render(self, dir)?).context("writing index.html")?;
        Ok(())
    }

    /// The summary line, `validate: N passed, N failed`.
    pub fn summary(&self) -> String {
        let passed = self.claims.iter().filter(|c| c.pass).count();
        format!("validate: {passed} passed, {} failed", self.claims.len() - passed)
    }

    /// The run's settings in words.
    pub fn settings(&self) -> String {
        format!("seed {}, {} Monte Carlo sizes", self.seed, if self.quick { "quick" } else { "full" })
    }

    /// The console table: each claim with its measured value and its control's.
    pub fn table(&self) -> String {
        let w = self.claims.iter().map(|c| c.id.len()).max().unwrap_or(5).max(5);
        let mut s = format!(
            "{:<w$}  {:<5}  {:>12}  {:<28}  {:>12}  {}\n",
            "claim", "pass", "measured", "criterion", "control", "paper"
        );
        for c in &self.claims {
            s += &format!(
                "{:<w$}  {:<5}  {:>12}  {:<28}  {:>12}  {}\n",
                c.id,
                if c.pass { "ok" } else { "FAIL" },
                fmt(c.measured),
                c.criterion(),
                control_cell(c),
                c.paper
            );
        }
        for c in self.claims.iter().filter(|c| !c.pass) {
            s += &format!("{}: {}\n", c.id, c.failure().unwrap_or("fails"));
        }
        s + &self.settings() + "\n" + &self.summary() + "\n"
    }

    /// The Markdown report.
    pub fn markdown(&self) -> String {
        let mut s = String::from("# imss validation report\n\n");
        s += &format!("{}; {}.\n\n", self.summary(), self.settings());
        s += "Each claim states what a paper or closed form asserts, the value measured here, and the \
              criterion it is judged by; `report.json` holds the same with supporting figures.\n\n";
        s += "Beside each claim is its negative control: the same measurement on a deliberately \
              broken model or input, judged by the same criterion, which must fail it.\n\n";
        s += "| claim | paper | statement | measured | criterion | control: what was broken | control measured | verdict |\n\
              | --- | --- | --- | --- | --- | --- | --- | --- |\n";
        for c in &self.claims {
            let broken = c.the_control().map_or("none".to_owned(), |k| k.broken.replace('|', "\\|"));
            s += &format!(
                "| `{}` | {} | {} | {} | {} | {} | {} | {} |\n",
                c.id,
                c.paper,
                c.statement.replace('|', "\\|"),
                fmt(c.measured),
                c.criterion(),
                broken,
                control_cell(c),
                if c.pass { "pass".to_owned() } else { format!("**FAIL** ({})", c.failure().unwrap_or("fails")) }
            );
        }
        s + &imss_cli::report::html::markdown_tail(&self.tables, &self.plots)
    }
}

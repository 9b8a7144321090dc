//! Report folders: tables and SVG plots gathered while a command runs ([`Figures`]), written
//! as `report.json` (stable, machine-readable), `report.md` and one self-contained
//! `index.html` (inline CSS, the plots inlined, no scripts, nothing fetched).
//!
//! `imss system` writes a [`SystemReport`]; `cargo xtask validate` builds its claims report
//! from the same pieces ([`Table`], [`html`]).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use serde::Serialize;

/// A table of results.
#[derive(Debug, Clone, Serialize)]
pub struct Table {
    /// A short id (HTML anchor).
    pub id: String,
    /// The caption.
    pub title: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The table as Markdown.
    pub fn markdown(&self) -> String {
        let mut s =
            format!("### {}\n\n| {} |\n|{}\n", self.title, self.header.join(" | "), " --- |".repeat(self.header.len()));
        for r in &self.rows {
            s += &format!("| {} |\n", r.join(" | "));
        }
        s
    }
}

/// The plots and tables a run has produced so far, and the folder the plots go to.
#[derive(Debug, Clone)]
pub struct Figures {
    /// Where plots go.
    pub dir: PathBuf,
    /// The plots written so far, relative to `dir`.
    pub plots: Vec<String>,
    /// The tables produced so far.
    pub tables: Vec<Table>,
}

impl Figures {
    /// No figures yet; plots go to `dir`.
    pub fn new(dir: &Path) -> Self {
        Self { dir: dir.to_owned(), plots: Vec::new(), tables: Vec::new() }
    }

    /// The path of a new plot file; records it for the report.
    pub fn plot_path(&mut self, name: &str) -> PathBuf {
        self.plots.push(name.to_owned());
        self.dir.join(name)
    }
}

/// The report of one scenario's run (`imss system`): its tables and plots.
#[derive(Debug, Clone, Serialize)]
pub struct SystemReport {
    /// The scenario's seed.
    pub seed: u64,
    /// Plot files, relative to the report folder.
    pub plots: Vec<String>,
    /// The tables (the evaluation grid).
    pub tables: Vec<Table>,
}

impl SystemReport {
    /// The report of `figures`, from a scenario with `seed`.
    pub fn new(seed: u64, figures: Figures) -> Self {
        Self { seed, plots: figures.plots, tables: figures.tables }
    }

    /// Writes `report.json`, `report.md` and `index.html` into `dir` (where the plots are).
    ///
    /// # Errors
    /// When a file cannot be written or a plot read.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::write(dir.join("report.json"), serde_json::to_string_pretty(self)? + "\n")
            .context("writing report.json")?;
        let mut md = format!("# imss system report\n\nOne scenario, seed {}.\n\n", self.seed);
        md += &html::markdown_tail(&self.tables, &self.plots);
        std::fs::write(dir.join("report.md"), md).context("writing report.md")?;
        let mut page = html::head("imss system report");
        page += &format!(
            "<p class=\"verdict\" id=\"summary\">One scenario, seed {}, run end to end by <code>imss system</code>; <code>report.json</code> holds the tables.</p>\n",
            self.seed
        );
        page += &html::glance(dir, &self.plots)?;
        page += &html::tables(&self.tables);
        page += &html::all_plots(dir, &self.plots)?;
        page += html::END;
        std::fs::write(dir.join("index.html"), page).context("writing index.html")?;
        Ok(())
    }
}

/// The pieces of a report page: one self-contained HTML file.
pub mod html {
    use std::fmt::Write as _;
    use std::path::Path;

    use anyhow::{Context as _, Result};

    use super::Table;

    /// The plots shown first, in order, when present.
    pub const GLANCE: [(&str, &str); 6] = [
        ("system-tracks.svg", "The care-home room: true paths and fused tracks"),
        ("system-paths-small.svg", "True paths and fused tracks, 20 s at a time"),
        ("system-ospa.svg", "Tracking error over time (OSPA, GOSPA): vision, RFID, fused"),
        ("coverage-room-top.svg", "A planned room: cameras, fields of view, pairs per floor cell"),
        ("stereo-uncertainty-floor.svg", "Depth uncertainty of a stereo pair over the floor"),
        ("system-quality.svg", "Frame quality index per pair, degradation episodes and the gate"),
    ];

    /// The page's style sheet.
    pub const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2rem auto;max-width:1200px;color:#222;padding:0 1rem}\
h1{margin-bottom:.2rem}.verdict{font-size:1.2rem;margin:.5rem 0 1.5rem}.ok{color:#17803d}.fail{color:#b42318;font-weight:bold}\
table{border-collapse:collapse;width:100%;font-size:.9rem;margin-bottom:1.5rem}th,td{border-bottom:1px solid #ddd;padding:.3rem .5rem;text-align:left;vertical-align:top}\
th{background:#f4f4f4}td.num{text-align:right;font-variant-numeric:tabular-nums}code{font-size:.85rem}\
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(520px,1fr));gap:1rem}\
figure{margin:0;border:1px solid #e4e4e4;border-radius:6px;padding:.5rem;background:#fff}figure svg{width:100%;height:auto}\
figcaption{font-size:.85rem;color:#555;margin-top:.3rem}details pre{white-space:pre-wrap;font-size:.75rem;background:#f8f8f8;padding:.5rem}";

    /// The end of the page.
    pub const END: &str = "</body></html>\n";

    /// `s` with the characters HTML gives a meaning escaped.
    pub fn escape(s: &str) -> String {
        s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
    }

    /// The page's head, style and title heading.
    pub fn head(title: &str) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title><style>{STYLE}</style></head><body>\n<h1>{0}</h1>\n",
            escape(title)
        )
    }

    /// The SVG text of a plot, without its XML prolog, ready to inline.
    fn inline_svg(dir: &Path, name: &str) -> Result<String> {
        let text = std::fs::read_to_string(dir.join(name)).with_context(|| format!("reading {name}"))?;
        let start = text.find("<svg").unwrap_or(0);
        Ok(text[start..].to_owned())
    }

    /// One plot of `dir`, inlined, with its caption.
    ///
    /// # Errors
    /// When the plot cannot be read.
    pub fn figure(dir: &Path, name: &str, caption: &str) -> Result<String> {
        Ok(format!(
            "<figure id=\"{}\">{}<figcaption>{}</figcaption></figure>\n",
            escape(name),
            inline_svg(dir, name)?,
            escape(caption)
        ))
    }

    /// The plots of [`GLANCE`] among `plots`, first on the page (empty when none is).
    ///
    /// # Errors
    /// When a plot cannot be read.
    pub fn glance(dir: &Path, plots: &[String]) -> Result<String> {
        let glance: Vec<&(&str, &str)> = GLANCE.iter().filter(|(p, _)| plots.iter().any(|q| q == p)).collect();
        if glance.is_empty() {
            return Ok(String::new());
        }
        let mut s = String::from("<h2>At a glance</h2>\n<div class=\"grid\">\n");
        for (p, caption) in glance {
            s += &figure(dir, p, caption)?;
        }
        Ok(s + "</div>\n")
    }

    /// Every table, each under its heading; numbers right-aligned.
    pub fn tables(tables: &[Table]) -> String {
        let mut s = String::new();
        for t in tables {
            let _ = writeln!(s, "<h2 id=\"{}\">{}</h2>", escape(&t.id), escape(&t.title));
            s += "<table class=\"results\"><thead><tr>";
            for h in &t.header {
                let _ = write!(s, "<th>{}</th>", escape(h));
            }
            s += "</tr></thead><tbody>\n";
            for r in &t.rows {
                s += "<tr>";
                for c in r {
                    let num = c.parse::<f64>().is_ok();
                    let _ = write!(s, "<td{}>{}</td>", if num { " class=\"num\"" } else { "" }, escape(c));
                }
                s += "</tr>\n";
            }
            s += "</tbody></table>\n";
        }
        s
    }

    /// Every plot as small multiples (empty when there is none).
    ///
    /// # Errors
    /// When a plot cannot be read.
    pub fn all_plots(dir: &Path, plots: &[String]) -> Result<String> {
        if plots.is_empty() {
            return Ok(String::new());
        }
        let mut s = String::from("<h2>All plots</h2>\n<div class=\"grid\">\n");
        for p in plots {
            s += &figure(dir, p, p)?;
        }
        Ok(s + "</div>\n")
    }

    /// The Markdown of `tables` and `plots`, the end of a `report.md`.
    pub fn markdown_tail(tables: &[Table], plots: &[String]) -> String {
        let mut s = String::new();
        if !tables.is_empty() {
            s += "\n## Tables\n\n";
            for t in tables {
                s += &t.markdown();
                s += "\n";
            }
        }
        if !plots.is_empty() {
            s += "\n## Plots\n\n";
            for p in plots {
                s += &format!("![{p}]({p})\n\n");
            }
        }
        s
    }
}

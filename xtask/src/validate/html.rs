//! `index.html`: the report a person would rather look at than read. One self-contained file
//! (inline CSS, the SVG plots inlined, no scripts, nothing fetched): the verdict, the whole
//! system at a glance (the room with its cameras and the tracks, OSPA over time, the planned
//! room, the depth-uncertainty map), the claims by group with their supporting figures folded
//! away, and every plot as small multiples.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use imss_cli::report::html::{END, all_plots, escape, glance, head, tables};

use super::claim::fmt;
use super::report::{Report, control_cell};

/// The HTML of `report`, whose plots lie in `dir`.
///
/// # Errors
/// When a plot cannot be read.
pub fn render(report: &Report, dir: &Path) -> Result<String> {
    let passed = report.claims.iter().filter(|c| c.pass).count();
    let failed = report.claims.len() - passed;
    let mut s = head("imss validation report");
    let class = if failed == 0 { "ok" } else { "fail" };
    writeln!(s, "<p class=\"verdict {class}\" id=\"summary\">{}</p>", escape(&report.summary()))?;
    writeln!(
        s,
        "<p>{}. Every claim below is reproduced by <code>cargo xtask validate</code>, beside its negative control: the same measurement on a deliberately broken model or input, judged by the same criterion, which must fail it. <code>report.json</code> holds the same with all supporting figures.</p>",
        escape(&report.settings())
    )?;
    s += &glance(dir, &report.plots)?;
    s += &tables(&report.tables);
    if !report.claims.is_empty() {
        s += "<h2>Claims</h2>\n";
    }
    let mut groups: Vec<&str> = report.claims.iter().map(|c| c.id.split('.').next().unwrap_or("")).collect();
    groups.dedup();
    for g in groups {
        let claims: Vec<_> = report.claims.iter().filter(|c| c.id.split('.').next() == Some(g)).collect();
        let ok = claims.iter().filter(|c| c.pass).count();
        writeln!(s, "<h3 id=\"group-{g}\">{g} <small>({ok} of {} pass)</small></h3>", claims.len())?;
        s += "<table><thead><tr><th>claim</th><th>paper</th><th>statement</th><th>measured</th><th>criterion</th><th>control: what was broken</th><th>control measured</th><th>verdict</th></tr></thead><tbody>\n";
        for c in claims {
            let verdict = if c.pass {
                "<span class=\"ok\">pass</span>".to_owned()
            } else {
                format!("<span class=\"fail\">FAIL</span> <small>{}</small>", escape(c.failure().unwrap_or("")))
            };
            let details = serde_json::to_string_pretty(&c.details)?;
            let broken = c.the_control().map_or("none", |k| k.broken.as_str());
            let control_class =
                if c.the_control().is_some_and(|k| !k.pass) { "num control" } else { "num control fail" };
            writeln!(
                s,
                "<tr class=\"claim\"><td><code>{}</code></td><td>{}</td><td>{}<details><summary>details</summary><pre>{}</pre></details></td><td class=\"num\">{}</td><td>{}</td><td class=\"broken\">{}</td><td class=\"{control_class}\">{}</td><td>{verdict}</td></tr>",
                escape(&c.id),
                escape(&c.paper),
                escape(&c.statement),
                escape(&details),
                escape(&fmt(c.measured)),
                escape(c.criterion()),
                escape(broken),
                escape(&control_cell(c)),
            )?;
        }
        s += "</tbody></table>\n";
    }
    s += &all_plots(dir, &report.plots)?;
    s += END;
    Ok(s)
}

//! `index.html`: the report a person would rather look at than read. One self-contained file
//! (inline CSS, the SVG plots inlined, no scripts, nothing fetched): the verdict, the whole
//! system at a glance (the room with its cameras and the tracks, OSPA over time, the planned
//! room, the depth-uncertainty map), the claims by group with their supporting figures folded
//! away, and every plot as small multiples.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context as _, Result};

use super::claim::fmt;
use super::report::{Report, control_cell};

/// The plots shown first, in order, when present.
const GLANCE: [(&str, &str); 6] = [
    ("system-tracks.svg", "The care-home room: true paths and fused tracks"),
    ("system-paths-small.svg", "True paths and fused tracks, 20 s at a time"),
    ("system-ospa.svg", "Tracking error over time (OSPA, GOSPA): vision, RFID, fused"),
    ("coverage-room-top.svg", "A planned room: cameras, fields of view, pairs per floor cell"),
    ("stereo-uncertainty-floor.svg", "Depth uncertainty of a stereo pair over the floor"),
    ("system-quality.svg", "Frame quality index per pair, degradation episodes and the gate"),
];

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2rem auto;max-width:1200px;color:#222;padding:0 1rem}\
h1{margin-bottom:.2rem}.verdict{font-size:1.2rem;margin:.5rem 0 1.5rem}.ok{color:#17803d}.fail{color:#b42318;font-weight:bold}\
table{border-collapse:collapse;width:100%;font-size:.9rem;margin-bottom:1.5rem}th,td{border-bottom:1px solid #ddd;padding:.3rem .5rem;text-align:left;vertical-align:top}\
th{background:#f4f4f4}td.num{text-align:right;font-variant-numeric:tabular-nums}code{font-size:.85rem}\
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(520px,1fr));gap:1rem}\
figure{margin:0;border:1px solid #e4e4e4;border-radius:6px;padding:.5rem;background:#fff}figure svg{width:100%;height:auto}\
figcaption{font-size:.85rem;color:#555;margin-top:.3rem}details pre{white-space:pre-wrap;font-size:.75rem;background:#f8f8f8;padding:.5rem}";

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The SVG text of a plot, without its XML prolog, ready to inline.
fn inline_svg(dir: &Path, name: &str) -> Result<String> {
    let text = std::fs::read_to_string(dir.join(name)).with_context(|| format!("reading {name}"))?;
    let start = text.find("<svg").unwrap_or(0);
    Ok(text[start..].to_owned())
}

fn figure(dir: &Path, name: &str, caption: &str) -> Result<String> {
    Ok(format!(
        "<figure id=\"{}\">{}<figcaption>{}</figcaption></figure>\n",
        escape(name),
        inline_svg(dir, name)?,
        escape(caption)
    ))
}

/// The HTML of `report`, whose plots lie in `dir`.
///
/// # Errors
/// When a plot cannot be read.
pub fn render(report: &Report, dir: &Path) -> Result<String> {
    let passed = report.claims.iter().filter(|c| c.pass).count();
    let failed = report.claims.len() - passed;
    // A report without claims is one scenario's run (`cargo xtask system`).
    let title = if report.claims.is_empty() { "imss system report" } else { "imss validation report" };
    let mut s = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    writeln!(s, "<title>{title}</title><style>{STYLE}</style></head><body>")?;
    writeln!(s, "<h1>{title}</h1>")?;
    if report.claims.is_empty() {
        writeln!(
            s,
            "<p class=\"verdict\" id=\"summary\">One scenario, seed {}, run end to end by <code>cargo xtask system</code>; <code>report.json</code> holds the tables.</p>",
            report.seed
        )?;
    } else {
        let class = if failed == 0 { "ok" } else { "fail" };
        writeln!(s, "<p class=\"verdict {class}\" id=\"summary\">{}</p>", escape(&report.summary()))?;
        writeln!(
            s,
            "<p>{}. Every claim below is reproduced by <code>cargo xtask validate</code>, beside its negative control: the same measurement on a deliberately broken model or input, judged by the same criterion, which must fail it. <code>report.json</code> holds the same with all supporting figures.</p>",
            escape(&report.settings())
        )?;
    }
    let glance: Vec<&(&str, &str)> = GLANCE.iter().filter(|(p, _)| report.plots.iter().any(|q| q == p)).collect();
    if !glance.is_empty() {
        s += "<h2>At a glance</h2>\n<div class=\"grid\">\n";
        for (p, caption) in glance {
            s += &figure(dir, p, caption)?;
        }
        s += "</div>\n";
    }
    for t in &report.tables {
        writeln!(s, "<h2 id=\"{}\">{}</h2>", escape(&t.id), escape(&t.title))?;
        s += "<table class=\"results\"><thead><tr>";
        for h in &t.header {
            write!(s, "<th>{}</th>", escape(h))?;
        }
        s += "</tr></thead><tbody>\n";
        for r in &t.rows {
            s += "<tr>";
            for c in r {
                let num = c.parse::<f64>().is_ok();
                write!(s, "<td{}>{}</td>", if num { " class=\"num\"" } else { "" }, escape(c))?;
            }
            s += "</tr>\n";
        }
        s += "</tbody></table>\n";
    }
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
    if !report.plots.is_empty() {
        s += "<h2>All plots</h2>\n<div class=\"grid\">\n";
        for p in &report.plots {
            s += &figure(dir, p, p)?;
        }
        s += "</div>\n";
    }
    s += "</body></html>\n";
    Ok(s)
}

//! The HTML report rendered in headless Chromium: every claim row and the plots are in the
//! rendered page, and a screenshot is drawn. Runs when a Chromium binary is found
//! (`IMSS_CHROMIUM`, or `chromium` / `chromium-browser` on the `PATH`); with
//! `IMSS_REQUIRE_CHROMIUM=1` (as `.ci/run` sets after installing it) a missing browser fails
//! the test instead of skipping it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("IMSS_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).flat_map(|d| ["chromium", "chromium-browser"].map(|n| d.join(n))).find(|p| p.is_file())
}

fn headless(browser: &Path, args: &[&str]) -> std::process::Output {
    Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"])
        .args(args)
        .output()
        .expect("chromium runs")
}

#[test]
fn the_report_renders_in_headless_chromium() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("IMSS_REQUIRE_CHROMIUM").is_none(),
            "IMSS_REQUIRE_CHROMIUM is set but no Chromium was found"
        );
        eprintln!("no Chromium found: skipping the rendering check");
        return;
    };
    let dir = std::env::temp_dir().join(format!("imss-report-html-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let report = xtask::validate::compute(3, true, Some("system"), &dir).expect("claims run");
    report.write(&dir).expect("writes");
    let url = format!("file://{}", dir.join("index.html").display());
    let dom = headless(&browser, &["--dump-dom", &url]);
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(dom.contains(&report.summary()), "the verdict is rendered");
    assert!(dom.contains("control: what was broken"), "the controls' column is rendered");
    for c in &report.claims {
        assert!(dom.contains(&c.id), "claim {} is rendered", c.id);
        let broken = c.the_control().map(|k| k.broken.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;"));
        let broken = broken.unwrap_or_else(|| panic!("claim {} has a control", c.id));
        assert!(dom.contains(&broken), "the control of {} is shown beside it", c.id);
    }
    // Each plot appears at a glance and again among all plots.
    assert!(dom.matches("<svg").count() >= report.plots.len(), "the plots are inlined");
    let html = std::fs::read_to_string(dir.join("index.html")).expect("written");
    assert!(!html.contains("<script") && !html.contains("<link") && !html.contains("src=\"http"), "self-contained");
    let shot = dir.join("page.png");
    headless(&browser, &[&format!("--screenshot={}", shot.display()), "--window-size=1280,1600", &url]);
    let size = std::fs::metadata(&shot).map(|m| m.len()).unwrap_or(0);
    assert!(size > 50_000, "a drawn page, not a blank one ({size} bytes)");
    std::fs::remove_dir_all(&dir).ok();
}

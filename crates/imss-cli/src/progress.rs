//! Progress bars on every long step (indicatif draws them on a terminal only, so piped output
//! and tests see none).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps, with the step's name and the time spent.
pub fn bar(len: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A spinner saying what runs, for a step of unknown length (a solver, a training).
pub fn spinner(message: String) -> ProgressBar {
    let bar = ProgressBar::new_spinner().with_message(message);
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}

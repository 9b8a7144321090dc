//! The imss developers' task runner, after matklad's cargo-xtask pattern
//! (<https://github.com/matklad/cargo-xtask>).
//!
//! `cargo xtask validate` reproduces every claim of the project end to end and writes a
//! report with plots to `target/imss-report/`; `cargo xtask circular-test` runs the Paper VII
//! sweep of the tracker into `target/imss-report/circular/`; `cargo xtask peers` writes the
//! inputs of the side-by-side runs with the field's peers. The user's commands (`plan`,
//! `track`, `system`, `node`, `quality`) are the installable `imss` binary of `imss-cli`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The imss developers' task runner.
#[derive(Parser)]
#[command(
    name = "cargo xtask",
    version,
    about,
    after_help = "The user's commands are the `imss` binary: `cargo install --path crates/imss-cli`."
)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Reproduce every validation claim; write report.json, report.md, index.html and SVG plots.
    Validate(xtask::validate::Args),
    /// The Paper VII sweep: GM-PHD on the 3-D circular test signal over speed × angular velocity.
    CircularTest(imss_cli::circular_test::Args),
    /// Inputs for the side-by-side runs with the field's peers (xtask/peers/*.py).
    Peers(xtask::peers::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.task {
        Task::Validate(args) => xtask::validate::run(&args),
        Task::CircularTest(mut args) => {
            args.out.get_or_insert_with(|| xtask::project_root().join("target/imss-report/circular"));
            imss_cli::circular_test::run(&args).map(|()| true)
        }
        Task::Peers(args) => xtask::peers::run(&args).map(|()| true),
    };
    imss_cli::exit_code(outcome)
}

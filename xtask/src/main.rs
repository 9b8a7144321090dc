//! The imss task runner, after matklad's cargo-xtask pattern
//! (<https://github.com/matklad/cargo-xtask>).
//!
//! `cargo xtask validate` reproduces every claim of the project end to end and writes a
//! report with plots to `target/imss-report/`; `cargo xtask circular-test` runs the Paper VII
//! sweep of the tracker; `cargo xtask track` runs the tracker on a scenario file; `cargo xtask
//! plan` plans camera pairs; `cargo xtask quality` runs the quality index on a user's data;
//! `cargo xtask system` runs the whole loop on a user's scenario file; `cargo xtask node` runs
//! the room as separate processes over Zenoh.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The imss task runner.
#[derive(Parser)]
#[command(name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Reproduce every validation claim; write report.json, report.md and SVG plots.
    Validate(xtask::validate::Args),
    /// Run the GM-PHD tracker on a scenario file; write estimates, labels and OSPA/GOSPA.
    Track(xtask::track::Args),
    /// The Paper VII sweep: GM-PHD on the 3-D circular test signal over speed × angular velocity.
    CircularTest(xtask::circular_test::Args),
    /// Plan the default room, export its covering instance, or solve an instance file.
    Plan(xtask::plan::Args),
    /// The quality index: cross-validate on a CSV, export the generated set, or print metrics.
    Quality(xtask::quality::Args),
    /// The whole system on a scenario file: plan, simulate, track, evaluate; write a report.
    System(xtask::system::Args),
    /// The room as separate processes over Zenoh: a camera, RFID or fusion node, or all.
    Node(xtask::node::Args),
    /// Inputs for the side-by-side runs with the field's peers (xtask/peers/*.py).
    Peers(xtask::peers::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.task {
        Task::Validate(args) => xtask::validate::run(&args),
        Task::Track(args) => xtask::track::run(&args).map(|()| true),
        Task::CircularTest(args) => xtask::circular_test::run(&args).map(|()| true),
        Task::Plan(args) => xtask::plan::run(&args).map(|()| true),
        Task::Quality(args) => xtask::quality::run(&args).map(|()| true),
        Task::System(args) => xtask::system::run(&args).map(|()| true),
        Task::Node(args) => xtask::node::run(&args),
        Task::Peers(args) => xtask::peers::run(&args).map(|()| true),
    };
    match outcome {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

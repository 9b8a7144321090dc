//! The `imss` command's library: each subcommand as a module with its options ([`clap::Args`])
//! and a `run` function, the output folders that never take a user's files, progress bars, the
//! plots and the report folders.
//!
//! | command | module | what it does |
//! | --- | --- | --- |
//! | `imss plan` | [`plan`] | plans camera pairs for the default room (JSON and SVG views), exports its covering instance, or solves an instance file |
//! | `imss track` | [`track`] | runs the GM-PHD filter on a scenario file; writes estimates, labels and OSPA/GOSPA |
//! | `imss system` | [`system`] | the whole loop on a scenario file: plan, simulate, track, evaluate; a report folder |
//! | `imss node` | [`node`] | the room as separate processes over Zenoh: a camera, RFID or fusion node, a router, a viewer, or all |
//! | `imss node building` | [`building`] | floors of rooms as processes in network namespaces (or on loopback), a link between floors cut |
//! | `imss quality` | [`quality`] | the quality index: cross-validates on a CSV, exports the generated set, or prints metrics |
//! | `imss circular-test` | [`circular_test`] | the Paper VII sweep of the tracker over speed × angular velocity |
//!
//! Shared pieces: [`output::OutputFolder`] (a folder is written only when new, empty or made by
//! imss, and swapped in only when complete), [`report`] (tables, plots and `index.html`),
//! [`plot`] (colours and helpers), [`plan_views`] (a planned room drawn from above and from
//! the side), [`progress`].
//!
//! Install with `cargo install --path crates/imss-cli`; `imss --help` and `imss <command>
//! --help` list every option with examples.
//!
//! # Example
//! The commands are functions too: plan the default room into a folder.
//! ```no_run
//! let out = std::env::temp_dir().join("imss-plan-example");
//! let args = imss_cli::plan::Args {
//!     export: None,
//!     room: None,
//!     print_room: false,
//!     floor: None,
//!     print_floor: false,
//!     instance: None,
//!     json: false,
//!     time_limit: 60.0,
//!     solver: imss_cli::plan::Solver::Microlp,
//!     out: Some(out),
//! };
//! imss_cli::plan::run(&args)?;
//! # Ok::<(), anyhow::Error>(())
//! ```
#![forbid(unsafe_code)]

pub mod building;
pub mod circular_test;
pub mod node;
pub mod output;
pub mod plan;
pub mod plan_views;
pub mod plot;
pub mod progress;
pub mod quality;
pub mod report;
pub mod system;
pub mod track;

/// The exit status of a command: 0 when it succeeded, 1 when it ran but its check failed
/// (`Ok(false)`: a claim, a comparison with the in-process run), 2 on an error, which is
/// printed with its causes.
pub fn exit_code(outcome: anyhow::Result<bool>) -> std::process::ExitCode {
    match outcome {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

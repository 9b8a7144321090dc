//! `imss`: plan a room's cameras, track people, run the whole multi-sensor system or its
//! nodes over Zenoh, and score image quality. `imss --help` lists the commands,
//! `imss <command> --help` their options with examples.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The intelligent multi-sensor system for a human activities space: stereo cameras and RFID
/// readers that find, identify and follow the people in a room (J. Chen, 2011).
#[derive(Parser)]
#[command(name = "imss", version, about, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

const EXAMPLES: &str = "\
Examples:
  imss plan                                  plan the default room into ./imss-plan
  imss system --print-default > room.json    the built-in care-home scenario, to edit
  imss system --scenario room.json           the whole loop on it: ./imss-system/index.html
  imss track --scenario s.json --out t.json  the GM-PHD tracker on a scenario file
  imss node all --duration 20                the room as processes over Zenoh on loopback
  imss quality --csv panel.csv               the quality index, cross-validated on your data";

#[derive(Subcommand)]
enum Command {
    /// Plan camera pairs for the default room, export its covering instance, or solve an
    /// instance file.
    #[command(after_help = "\
Examples:
  imss plan --out my-plan                    the plan as JSON with top and side views
  imss plan --export room.json               the set-cover instance, to solve elsewhere
  imss plan --instance room.json --json      solve an instance file; one JSON object")]
    Plan(imss_cli::plan::Args),
    /// Run the GM-PHD tracker on a scenario file; write estimates, labels and OSPA/GOSPA.
    #[command(after_help = "\
Examples:
  imss track --scenario scenario.json --out tracks.json
The scenario layout is documented in the gmphd crate (module `scenario`).")]
    Track(imss_cli::track::Args),
    /// The whole system on a scenario file: plan, simulate, track, evaluate; write a report.
    #[command(after_help = "\
Examples:
  imss system                                the built-in care-home room: ./imss-system
  imss system --print-default > room.json    its scenario, the starting point for your own
  imss system --scenario room.json --out r   your room; open r/index.html")]
    System(imss_cli::system::Args),
    /// The room as separate processes over Zenoh: a camera, RFID or fusion node, a router, a
    /// viewer, all of a room, or a building.
    #[command(after_help = "\
Examples:
  imss node all --duration 20                every node as a child process; compares the
                                             fused tracks with the in-process run
  imss node all --drop 0.05 --kill-at 8 --kill-for 10
                                             lost messages, camera 0 killed and restarted
  imss node fusion --checkpoint fusion.jsonl one node (then `imss node camera --pair 0`,
                                             `imss node rfid` in other terminals)
  imss node load --rooms 4                   four rooms at once: detections/s, latency
  imss node building --pace 1                two floors of two rooms, every node in a network
                                             namespace (as root), the floors' link cut for 5 s")]
    Node(Box<imss_cli::node::Args>),
    /// The quality index: cross-validate on a CSV, export the generated set, or print metrics.
    #[command(after_help = "\
Examples:
  imss quality --export set.csv              the generated set with its fold split
  imss quality --csv set.csv --folds 5       grouped cross-validation: network and ridge
  imss quality --metrics ref.png test.png    PSNR, SSIM and the other factors, as JSON")]
    Quality(imss_cli::quality::Args),
    /// The Paper VII sweep: GM-PHD on the 3-D circular test signal over speed × angular velocity.
    #[command(after_help = "\
Examples:
  imss circular-test                         the whole 5 × 5 grid: ./imss-circular
  imss circular-test --speeds 0.5,1 --omegas 1,2 --runs 2 --out sweep")]
    CircularTest(imss_cli::circular_test::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Plan(args) => imss_cli::plan::run(&args).map(|()| true),
        Command::Track(args) => imss_cli::track::run(&args).map(|()| true),
        Command::System(args) => imss_cli::system::run(&args).map(|()| true),
        Command::Node(args) => imss_cli::node::run(&args),
        Command::Quality(args) => imss_cli::quality::run(&args).map(|()| true),
        Command::CircularTest(args) => imss_cli::circular_test::run(&args).map(|()| true),
    };
    imss_cli::exit_code(outcome)
}

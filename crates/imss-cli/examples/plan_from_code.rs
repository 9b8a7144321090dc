//! The `imss` commands are library functions too: `imss plan --room` called from code on the
//! default room opened to convergent pairs, pairs across a corner and a lens set, writing into
//! a folder of the system's temporary directory.
//!
//! `cargo run -p imss-cli --release --example plan_from_code`

use imss_cli::plan::{Args, RoomFile, Solver};

fn main() -> anyhow::Result<()> {
    let out = std::env::temp_dir().join(format!("imss-plan-example-{}", std::process::id()));
    let mut room = RoomFile::default_room()?;
    room.planner.rail.vergences = [0.0_f64, 15.0, 30.0].map(f64::to_radians).to_vec();
    room.planner.rail.corners = true;
    room.planner.lenses = vec![2.8e-3, 3.6e-3, 6e-3];
    let file = std::env::temp_dir().join(format!("imss-room-example-{}.json", std::process::id()));
    std::fs::write(&file, serde_json::to_string_pretty(&room)?)?;
    let args = Args {
        export: None,
        room: Some(file.clone()),
        print_room: false,
        floor: None,
        print_floor: false,
        instance: None,
        json: false,
        time_limit: 30.0,
        solver: Solver::SetCover,
        out: Some(out.clone()),
    };
    imss_cli::plan::run(&args)?;
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("plan.json"))?)?;
    println!(
        "{} pairs chosen; files: {:?}",
        plan["pairs"].as_array().map_or(0, Vec::len),
        std::fs::read_dir(&out)?.filter_map(|e| e.ok().map(|e| e.file_name())).collect::<Vec<_>>()
    );
    std::fs::remove_dir_all(&out)?;
    std::fs::remove_file(&file)?;
    Ok(())
}

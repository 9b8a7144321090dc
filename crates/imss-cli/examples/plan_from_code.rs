//! The `imss` commands are library functions too: `imss plan` and `imss system
//! --print-default`, called from code, writing into a folder of the system's temporary
//! directory.
//!
//! `cargo run -p imss-cli --release --example plan_from_code`

fn main() -> anyhow::Result<()> {
    let out = std::env::temp_dir().join(format!("imss-plan-example-{}", std::process::id()));
    let args = imss_cli::plan::Args {
        export: None,
        instance: None,
        json: false,
        time_limit: 30.0,
        solver: imss_cli::plan::Solver::Microlp,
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
    Ok(())
}

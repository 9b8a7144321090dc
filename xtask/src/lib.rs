//! The library half of `xtask`: the validation registry, report writers and plots, so that the
//! workspace tests (`tests/`) can run claims directly.

pub mod circular_test;
pub mod node;
pub mod output;
pub mod peers;
pub mod plan;
pub mod plan_views;
pub mod plot;
pub mod quality;
pub mod system;
pub mod track;
pub mod validate;

use std::path::PathBuf;

/// The workspace root: the parent of this crate's manifest directory.
pub fn project_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}

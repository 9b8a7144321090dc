//! The library half of `xtask`: the validation registry, its claims and report, and the
//! inputs of the side-by-side runs with the field's peers, so that the workspace tests
//! (`tests/`) can run claims directly. The user's commands live in `imss-cli` (the `imss`
//! binary), whose report folders, plots and output-folder rules the claims report shares.

pub mod peers;
pub mod validate;
pub mod walkers;

use std::path::PathBuf;

/// The workspace root: the parent of this crate's manifest directory.
pub fn project_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}

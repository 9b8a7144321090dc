//! Workspace-level integration tests of imss live in `tests/`. This library only carries the
//! top-level README, so that its examples run as doctests under `cargo test --workspace`.
#![doc = include_str!("../README.md")]

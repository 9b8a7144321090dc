//! Performance metrics for multi-target tracking.

pub(crate) mod assignment;
pub(crate) mod ospa;
pub(crate) mod tracks;

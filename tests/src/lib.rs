//! Shared helpers of the end-to-end tests: image snapshots and small trained dynamics models.

pub mod dynamics;
pub mod snapshot;

//! Shared helpers of the end-to-end tests: image snapshots.

pub mod snapshot;

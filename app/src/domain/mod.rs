//! The study's domain, without SQL or UI: the conditions (learning's `Condition`), what became of an attempt and why
//! its recording stopped, the insertion verdict and the bench a session ran on. Every type
//! has a stable id (`as_str` / `parse`) that the store, the exports and the CSVs write; the
//! store maps them to its columns at its own edge (`crate::store`). The feasibility
//! summaries of a demonstration (mean w, share below 0.5) are `FeasibilityReport`'s, in
//! learning.

mod attempt;
mod bench_identity;

pub use attempt::{AttemptStatus, StopReason};
pub use bench_identity::{BenchIdentity, BenchKind};
/// The insertion monitor's verdict on a demonstration or a trial, without its numbers.
pub use fabco_hw::OutcomeKind;
/// The study's two conditions (learning's, so the simulated study and the bench share them).
pub use fabco_learning::Condition;

/// What builds before the typed verdict wrote (store and LeRobot exports) for a take without
/// one.
const LEGACY_NOT_INSERTED: &str = "not_inserted";

/// The stored id of an insertion verdict: `Some(None)` for the older builds' "no verdict",
/// `None` for an unknown id.
pub fn parse_insertion_outcome(id: &str) -> Option<Option<OutcomeKind>> {
    if id == LEGACY_NOT_INSERTED {
        Some(None)
    } else {
        OutcomeKind::parse(id).map(Some)
    }
}

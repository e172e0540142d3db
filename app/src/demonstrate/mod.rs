//! The bench workflow of one demonstration, independent of any UI: a source of tracker frames
//! (a synthetic participant, teleoperation, the real motion capture over NatNet), the live
//! recording with its streaming feasibility and insertion check, and the finished take with
//! its feasibility and the reasons a step is infeasible.

mod diagnosis;
mod mocap;
mod recording;
mod source;
mod synthetic;
mod teleop;

pub use diagnosis::{LimitBreach, StepDiagnosis, diagnose_step};
pub use mocap::MocapSource;
pub use recording::{FinishedTake, LiveRecording, LiveStep, ScoredTake};
pub use source::{DemonstrationSource, LiveTracking, SourceError, TeleopInput};
pub use synthetic::SyntheticSource;
pub use teleop::TeleopSource;

//! The built-in simulated bench.

mod arm;

pub use arm::{SimArm, nominal_tool_rotation};

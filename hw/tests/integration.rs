//! One test binary for the hardware layer: protocols, twins, safety, calibration, the simulated
//! bench (each file a module: one link of the dependency graph instead of one per file).

mod bench_sections;
mod calibration;
mod calibration_twin;
mod encoder;
mod gripper;
mod natnet;
mod random_motion;
mod rtde_codec;
mod safety;
mod ur_twin;

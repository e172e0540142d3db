//! One test binary for end to end: the app headless, the method, the dynamics, the renderer's
//! snapshots (each file a module: one link of the dependency graph instead of one per file).

mod app_bench;
mod app_common;
mod app_questionnaire;
mod app_screens;
mod app_setup_hardware;
mod app_training;
mod dynamics_accuracy;
mod fabco_method;
mod render_snapshots;

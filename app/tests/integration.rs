//! One test binary for the app: the CLI as a process, the store, the twins against the CLI, the
//! LeRobot files, the real window (each file a module: one link of the dependency graph instead of
//! one per file).

mod cli;
mod cli_twin;
mod experiment_weighting;
mod lerobot;
mod store;
mod store_durability;
mod store_questionnaires;
mod store_training_jobs;
mod support;
mod window_smoke;

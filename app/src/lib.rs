//! The FABCO bench app and CLI: the bench workflow (demonstrate, feasibility feedback, accept
//! or redo), the study store (SQLite), the egui/eframe window and the subcommands.
//!
//! See ARCHITECTURE.md at the repository root for what lives where.

pub mod bench_check;
pub mod bench_session;
pub mod cli;
pub mod cli_reference;
pub mod commands;
pub mod demonstrate;
pub mod domain;
pub mod dynamics_models;
pub mod feedback_scene;
pub mod figure_font;
pub mod gui;
pub mod jobs;
pub mod lerobot;
pub mod operator_gate;
pub mod path_file;
pub mod results;
pub mod starter_models;
pub mod store;
pub mod tlx;

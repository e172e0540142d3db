//! The study's stages, one file each, in the order `run_study` calls them.

pub mod demonstrations;
pub mod dynamics;
pub mod policies;
pub mod statistics;

//! One test binary for the learning layer: data, models, the pipeline, exports, habit detection
//! (each file a module: one link of the dependency graph instead of one per file).

mod data;
mod export;
mod habit_detection;
mod models;
mod pipeline;

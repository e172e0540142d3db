//! A study of several seeds as cells: one seed a cell, each run on its own (one machine, or
//! one task of a cluster's array), its results written as `results.json` in its own folder
//! under a key of everything that decides them, and merged into Table I over seeds once
//! every cell is there. A cell whose folder already holds results under its key is done and
//! is not run again (a killed task is re-run by submitting it again).

use std::path::{Path, PathBuf};

use fabco_hw::BenchConfig;
use serde::{Deserialize, Serialize};

use super::{StudyConfig, StudyResults};
use crate::error::{LearningError, LearningResult, io_err};

/// Bumped when what decides a seed's results changes meaning.
const CELL_FORMAT: u32 = 2;

/// The file a finished cell writes into its folder.
pub const CELL_FILE: &str = "results.json";

/// One cell of a study of several seeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyCell {
    /// 0-based index (a Slurm array task's id).
    pub index: usize,
    /// The study seed it runs.
    pub seed: u64,
}

/// The cells of a study of `seeds` seeds from `first_seed`.
pub fn study_cells(first_seed: u64, seeds: usize) -> Vec<StudyCell> {
    (0..seeds)
        .map(|index| StudyCell {
            index,
            seed: first_seed + index as u64,
        })
        .collect()
}

/// The folder of the cell of `seed` in the study folder `out`.
pub fn cell_dir(out: &Path, seed: u64) -> PathBuf {
    out.join(format!("seed{seed}"))
}

/// The key of a seed's results: a digest of the bench and of everything in `cfg` that
/// decides them (the preset's sizes, the seeds, the participants, the feasibility, the labels
/// and the weighting; not where the models are cached nor who ran it).
pub fn cell_key(bench: &BenchConfig, cfg: &StudyConfig) -> String {
    let what = serde_json::json!({
        "format": CELL_FORMAT,
        "bench": bench,
        "preset": cfg.preset,
        "seed": cfg.seed,
        "dynamics_seed": cfg.dynamics_seed,
        "participants": cfg.participants,
        "feasibility": cfg.feasibility,
        "labels": cfg.labels,
        "weighting": cfg.weighting,
    });
    crate::digest::sha256_hex(what.to_string().as_bytes())
}

#[derive(Serialize)]
struct CellFileOut<'a> {
    key: &'a str,
    results: &'a StudyResults,
}

#[derive(Deserialize)]
struct CellFileIn {
    key: String,
    results: StudyResults,
}

/// Write a finished cell's results under `key` into `dir` (atomically: a task killed while
/// writing leaves no half file).
pub fn save_cell(dir: &Path, key: &str, results: &StudyResults) -> LearningResult<PathBuf> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let path = dir.join(CELL_FILE);
    let text = serde_json::to_vec(&CellFileOut { key, results }).map_err(|e| LearningError::Malformed {
        path: path.display().to_string(),
        record: 0,
        reason: e.to_string(),
    })?;
    crate::error::write_atomically(&path, &text)?;
    Ok(path)
}

/// What a cell's folder holds.
#[derive(Debug)]
pub enum CellState {
    /// Results under the expected key.
    Done(Box<StudyResults>),
    /// Nothing yet.
    Missing,
    /// Results of another configuration, or a file that does not parse (the reason).
    Stale(String),
}

/// The state of the cell whose folder is `dir` and whose key is `key`.
pub fn load_cell(dir: &Path, key: &str) -> CellState {
    let path = dir.join(CELL_FILE);
    let Ok(text) = std::fs::read(&path) else {
        return CellState::Missing;
    };
    match serde_json::from_slice::<CellFileIn>(&text) {
        Ok(c) if c.key == key => CellState::Done(Box::new(c.results)),
        Ok(_) => CellState::Stale(format!(
            "{} holds the results of another configuration",
            path.display()
        )),
        Err(e) => CellState::Stale(format!("{} does not parse: {e}", path.display())),
    }
}

/// The results of every cell, in order, or an error naming each cell that is not done (and
/// why), so that a merge writes nothing over a partial study.
pub fn collect_cells(out: &Path, cells: &[(StudyCell, String)]) -> LearningResult<Vec<StudyResults>> {
    let mut done = Vec::with_capacity(cells.len());
    let mut missing = Vec::new();
    for (cell, key) in cells {
        match load_cell(&cell_dir(out, cell.seed), key) {
            CellState::Done(r) => done.push(*r),
            CellState::Missing => missing.push(format!("cell {} (seed {}): not run", cell.index, cell.seed)),
            CellState::Stale(why) => missing.push(format!("cell {} (seed {}): {why}", cell.index, cell.seed)),
        }
    }
    if missing.is_empty() {
        Ok(done)
    } else {
        Err(LearningError::NotEnoughData(format!(
            "{} of {} cells are not done, so no summary is written: {}",
            missing.len(),
            cells.len(),
            missing.join("; ")
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_count_seeds_from_the_first_and_live_in_their_own_folders() {
        let cells = study_cells(5, 3);
        assert_eq!(cells.iter().map(|c| c.seed).collect::<Vec<_>>(), vec![5, 6, 7]);
        assert_eq!(cells[2].index, 2);
        assert!(study_cells(0, 0).is_empty());
        assert_eq!(cell_dir(Path::new("out"), 6), Path::new("out/seed6"));
    }

    #[test]
    fn a_merge_over_missing_cells_names_each_of_them() {
        let dir = tempfile::tempdir().unwrap();
        let cells: Vec<(StudyCell, String)> = study_cells(0, 2)
            .into_iter()
            .map(|c| (c, "k".to_owned()))
            .collect();
        let bad = cell_dir(dir.path(), 1);
        std::fs::create_dir_all(&bad).unwrap();
        std::fs::write(bad.join(CELL_FILE), b"{ not json").unwrap();
        let err = collect_cells(dir.path(), &cells).unwrap_err().to_string();
        assert!(err.contains("2 of 2 cells are not done"), "{err}");
        assert!(err.contains("cell 0 (seed 0): not run"), "{err}");
        assert!(
            err.contains("cell 1 (seed 1)") && err.contains("does not parse"),
            "{err}"
        );
    }
}

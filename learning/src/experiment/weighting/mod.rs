//! `fabco experiment weighting`: a controlled dose-response experiment of the weighting.
//!
//! Base demonstrators (the shipped participants, or participant files) demonstrate in their
//! with-feedback traits. For each factor (a habit and the phase it is injected in) and dose (the
//! share of the demonstrations carrying it), the arms — the weighting rules of
//! [`crate::weighting`] (unweighted among them), the infeasibility and habit oracles, the habit's
//! rows dropped, optionally w shuffled — train under each loss on the same demonstrations with
//! the same policy initialisation and are rolled out from the same starts.
//!
//! The stages, one file each:
//! - [`design`]: the design, fixed in `design.toml` before any policy is trained; its cells
//!   and their cache keys; [`power`]: the calculation that sizes its seeds; [`extension`]:
//!   seeds added later under a name;
//! - [`cell`]: one cell (demonstrations, w, both tags, the arms, their trials), cached as JSON;
//! - [`arms`]: the rows and weights of each arm;
//! - [`analysis`]: intervals, the primary contrasts with Holm's correction, the AUROC and the
//!   reading per rule, factor and loss, the positive control;
//! - [`report`]: `report.md`, `trials.csv`, `cells.csv`, `rows.csv`, `summary.json`.
//!
//! Cells are independent: a killed run resumes where it stopped (finished cells are read back
//! by key), `--cell K` runs one cell (a Slurm array, GNU parallel) and [`merge`] joins folders.

pub mod analysis;
pub mod arm;
pub mod arms;
pub mod base;
pub mod cell;
pub mod design;
pub mod extension;
pub mod power;
pub mod presets;
pub mod report;

use std::path::{Path, PathBuf};

use fabco_hw::BenchConfig;

pub use analysis::{ExperimentSummary, FactorSummary, Reading, summarize};
pub use cell::{CellResult, load_cell, run_cell, save_cell};
pub use design::{Arm, Cell, DESIGN_FILE, Factor, WeightingDesign};
pub use extension::{Extension, extended};
pub use presets::DesignBase;

use crate::backend::SelectedBackend;
use crate::error::{LearningError, LearningResult};
use crate::feasibility::FeasibilitySettings;
use crate::pipeline::{ModelSetDir, PipelineProgress, Scorer, cached_dynamics_set};
use crate::presets::DynamicsPreset;

/// What happened to one cell of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellDone<'a> {
    /// The cell.
    pub cell: &'a Cell,
    /// Its result.
    pub result: &'a CellResult,
    /// Seconds it took (0 when read back from an earlier run).
    pub secs: f64,
    /// Cells this run still has to do after it.
    pub left: usize,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Cells run now.
    pub ran: usize,
    /// Cells read back from an earlier run.
    pub reused: usize,
    /// Every cell of the design is done: the summary and the files written.
    pub summary: Option<(ExperimentSummary, Vec<PathBuf>)>,
    /// The indices of the design's cells not done yet (after a `--cell` run, or a merge of
    /// folders that lack some).
    pub missing: Vec<usize>,
}

/// The cells of `design` that `only` names: all, or the one with that index. An index out of
/// range is an error naming the range.
pub fn selected_cells(design: &WeightingDesign, only: Option<usize>) -> LearningResult<Vec<Cell>> {
    let cells = design.cells();
    match only {
        None => Ok(cells),
        Some(k) if k < cells.len() => Ok(vec![cells[k]]),
        Some(k) => Err(LearningError::InvalidSetting {
            field: "cell".into(),
            reason: format!(
                "cell {k} does not exist: the design has cells 0 to {}",
                cells.len() - 1
            ),
        }),
    }
}

/// The SHA-256 of `bench` as the design records it.
pub fn bench_digest(bench: &BenchConfig) -> String {
    design::sha256_hex(serde_json::json!(bench).to_string().as_bytes())
}

/// The base a design is made on for `bench`.
pub fn design_base<'a>(
    bench: &BenchConfig,
    participants: &'a [fabco_hw::sim::ParticipantConfig],
    digest: &'a str,
) -> DesignBase<'a> {
    DesignBase {
        participants,
        bench_sha256: digest,
        window_steps: crate::weighting::dilation_window_steps(bench),
    }
}

/// One run of an experiment folder.
#[derive(Debug, Clone, Copy)]
pub struct WeightingRun<'a> {
    /// The simulated bench.
    pub bench: &'a BenchConfig,
    /// The design as fixed in the folder (without extensions).
    pub design: &'a WeightingDesign,
    /// The extensions recorded beside it ([`Extension::read_all`]); their seeds run too.
    pub extensions: &'a [Extension],
    /// Where the models train.
    pub backend: &'a SelectedBackend,
    /// The experiment folder.
    pub out: &'a Path,
    /// One cell (`--cell K`) or every cell.
    pub only: Option<usize>,
    /// What the dynamics folder records as having made it (the command line).
    pub made_by: &'a str,
    /// Cells run at once, each on its own thread (a policy trains on one thread, so two
    /// cells use two cores). A cell's result does not depend on it.
    pub jobs: usize,
}

/// Fix the design in `run.out` and train (or read back) the IDM/FDM of every dynamics seed its
/// cells use, then stop: the first job of a cluster run, after which the cells only read the
/// models. Returns the dynamics seeds prepared.
pub fn prepare_weighting(
    run: &WeightingRun<'_>,
    progress: &mut dyn PipelineProgress,
) -> LearningResult<Vec<u64>> {
    let full = checked_design(run)?;
    run.design.fix_in(run.out)?;
    let seeds = dynamics_seeds(&full.cells());
    for &s in &seeds {
        dynamics_scorer(run.bench, &full, s, run.backend, progress, run.out, run.made_by)?;
    }
    Ok(seeds)
}

/// The run's design with its extensions, checked, and made for `run.bench`.
fn checked_design(run: &WeightingRun<'_>) -> LearningResult<WeightingDesign> {
    run.design.validate()?;
    let full = extended(run.design, run.extensions);
    if full.bench_sha256 != bench_digest(run.bench) {
        return Err(LearningError::InvalidSetting {
            field: "bench_sha256".into(),
            reason: "the design was made for another bench configuration".into(),
        });
    }
    Ok(full)
}

/// The dynamics seeds `cells` are scored with, each once, in order.
fn dynamics_seeds(cells: &[Cell]) -> Vec<u64> {
    let mut seeds: Vec<u64> = cells.iter().map(|c| c.dynamics_seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds
}

/// Run the cells `run.only` selects of the design into `run.out`, reusing finished ones; when
/// every cell is done, write the report files. The design is checked against the folder's
/// before anything else is done.
pub fn run_weighting(
    run: &WeightingRun<'_>,
    progress: &mut dyn PipelineProgress,
    on_cell: &mut dyn FnMut(CellDone<'_>),
) -> LearningResult<RunOutcome> {
    let WeightingRun {
        bench,
        design: base,
        extensions,
        backend,
        out,
        only,
        made_by,
        jobs,
    } = *run;
    let full = checked_design(run)?;
    let design = &full;
    let cells = selected_cells(design, only)?;
    base.fix_in(out)?;
    let mut pending = Vec::new();
    let mut done = Vec::with_capacity(cells.len());
    for c in &cells {
        match load_cell(out, c, &design.cell_key(c)) {
            Some(r) => {
                on_cell(CellDone {
                    cell: c,
                    result: &r,
                    secs: 0.0,
                    left: cells.len() - done.len() - 1,
                });
                done.push(r);
            }
            None => pending.push(*c),
        }
    }
    let reused = done.len();
    if !pending.is_empty() {
        let scorers = dynamics_seeds(&pending)
            .iter()
            .map(|&s| dynamics_scorer(bench, design, s, backend, progress, out, made_by))
            .collect::<LearningResult<Vec<_>>>()?;
        let recorded = match &design.recorded {
            Some(b) => Some(base::read_base(out, b)?),
            None => None,
        };
        let ctx = cell::CellContext {
            bench,
            scorers: &scorers,
            design,
            backend,
            recorded: recorded.as_deref(),
        };
        let mut on_result = |c: &Cell, r: CellResult, secs: f64, finished: usize| -> LearningResult<()> {
            save_cell(out, &r)?;
            on_cell(CellDone {
                cell: c,
                result: &r,
                secs,
                left: pending.len() - finished,
            });
            done.push(r);
            Ok(())
        };
        run_pending(&ctx, &pending, jobs, progress, &mut on_result)?;
    }
    // A run of every cell holds the whole design in memory; `--cell` reads the others back.
    let results = if only.is_none() {
        done.sort_by_key(|r| r.cell.index);
        done
    } else {
        finished_cells(out, design)
    };
    finish(out, base, extensions, &results, pending.len(), reused)
}

/// The IDM/FDM of dynamics seed `seed` (trained once into `out/dynamics-seed-S`, read back
/// after), its scorer at the design's sigma_w and norm, and the calibrated sigma_w.
fn dynamics_scorer(
    bench: &BenchConfig,
    design: &WeightingDesign,
    seed: u64,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
    out: &Path,
    made_by: &str,
) -> LearningResult<cell::DynamicsScorer> {
    let preset =
        DynamicsPreset::by_name(&design.dynamics_preset)?.with_control_period(bench.arm.control_period_secs);
    let (set, _) = cached_dynamics_set(
        bench,
        &preset,
        seed,
        backend,
        progress,
        Some(&ModelSetDir::new(out.join(format!("dynamics-seed-{seed}")))),
        made_by,
    )?;
    let scorer = Scorer::new(
        set.idm,
        set.fdm,
        FeasibilitySettings {
            sigma_w: design.sigma_w,
            norm: design.residual_norm,
        },
    )?;
    let c = design.calibration;
    let calibrated = scorer.calibrate_sigma_w(&set.validation, c.quantile, c.w_at_quantile)?;
    Ok(cell::DynamicsScorer {
        seed,
        scorer,
        calibrated_sigma_w: calibrated.sigma_w,
    })
}

/// Run `pending` on `jobs` threads, handing each finished cell (with its seconds and the count
/// finished so far) to `on_result` on this thread, in the order they finish. The first error,
/// or a cancel, stops the handing out of cells; cells already running finish and are kept.
fn run_pending(
    ctx: &cell::CellContext<'_>,
    pending: &[Cell],
    jobs: usize,
    progress: &mut dyn PipelineProgress,
    on_result: &mut dyn FnMut(&Cell, CellResult, f64, usize) -> LearningResult<()>,
) -> LearningResult<()> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    if progress.cancelled() {
        return Err(LearningError::Cancelled {
            after_epoch: 0,
            epochs: pending.len(),
        });
    }
    let jobs = jobs.clamp(1, pending.len().max(1));
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let mut first_error = None;
    let mut finished = 0;
    std::thread::scope(|scope| {
        let (tx, rx) = std::sync::mpsc::channel();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, stop) = (&next, &stop);
            scope.spawn(move || {
                while !stop.load(Ordering::SeqCst) {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(c) = pending.get(i) else { break };
                    let start = std::time::Instant::now();
                    let r = run_cell(ctx, c);
                    if tx.send((i, r, start.elapsed().as_secs_f64())).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (i, r, secs) in rx {
            let handled = r.and_then(|r| {
                finished += 1;
                on_result(&pending[i], r, secs, finished)
            });
            if let Err(e) = handled {
                stop.store(true, Ordering::SeqCst);
                first_error.get_or_insert(e);
            } else if progress.cancelled() {
                stop.store(true, Ordering::SeqCst);
                first_error.get_or_insert(LearningError::Cancelled {
                    after_epoch: finished,
                    epochs: pending.len(),
                });
            }
        }
    });
    first_error.map_or(Ok(()), Err)
}

/// Every finished cell of `design` in `out`, in order (missing ones left out).
pub fn finished_cells(out: &Path, design: &WeightingDesign) -> Vec<CellResult> {
    design
        .cells()
        .iter()
        .filter_map(|c| load_cell(out, c, &design.cell_key(c)))
        .collect()
}

/// The outcome of a run that ended with `results` (in design order, extensions' seeds
/// included): the report files when every cell is there: the design's own seeds in `report.md`
/// and, with extensions, every seed in `report-extended.md`.
fn finish(
    out: &Path,
    base: &WeightingDesign,
    extensions: &[Extension],
    results: &[CellResult],
    ran: usize,
    reused: usize,
) -> LearningResult<RunOutcome> {
    let design = extended(base, extensions);
    let missing: Vec<usize> = design
        .cells()
        .iter()
        .map(|c| c.index)
        .filter(|i| !results.iter().any(|r| r.cell.index == *i))
        .collect();
    let summary = if missing.is_empty() {
        let own: Vec<CellResult> = results
            .iter()
            .filter(|r| base.seeds.contains(&r.cell.seed))
            .cloned()
            .collect();
        let s = summarize(base, &own)?;
        let mut files = report::write_all(out, base, &s, &own, "")?;
        if !extensions.is_empty() {
            let all = summarize(&design, results)?;
            files.extend(report::write_all(out, &design, &all, results, "-extended")?);
        }
        Some((s, files))
    } else {
        None
    };
    Ok(RunOutcome {
        ran,
        reused,
        summary,
        missing,
    })
}

/// Join the finished cells of the experiment folders `inputs` into `out` (which takes their
/// design when it has none); every folder must hold the same design. Writes the report when
/// every cell is there.
pub fn merge(out: &Path, inputs: &[PathBuf]) -> LearningResult<RunOutcome> {
    let mut design: Option<WeightingDesign> = WeightingDesign::read(out)?;
    for dir in inputs {
        let d = WeightingDesign::read(dir)?.ok_or_else(|| LearningError::InvalidSetting {
            field: "merge".into(),
            reason: format!("{} has no {DESIGN_FILE}: not an experiment folder", dir.display()),
        })?;
        match &design {
            Some(existing) if *existing != d => {
                return Err(LearningError::InvalidSetting {
                    field: "merge".into(),
                    reason: format!(
                        "{} holds another design (differs in: {})",
                        dir.display(),
                        existing.differences(&d).join(", ")
                    ),
                });
            }
            Some(_) => {}
            None => design = Some(d),
        }
    }
    let design = design.ok_or_else(|| LearningError::InvalidSetting {
        field: "merge".into(),
        reason: "no experiment folder given".into(),
    })?;
    design.fix_in(out)?;
    let mut extensions = Extension::read_all(out)?;
    for dir in inputs {
        for e in Extension::read_all(dir)? {
            if !extensions.iter().any(|x| x.name == e.name) {
                e.save(out)?;
                extensions.push(e);
            }
        }
    }
    let all = extended(&design, &extensions);
    let mut copied = 0;
    for c in all.cells() {
        let key = design.cell_key(&c);
        if load_cell(out, &c, &key).is_some() {
            continue;
        }
        if let Some(r) = inputs.iter().find_map(|dir| load_cell(dir, &c, &key)) {
            save_cell(out, &r)?;
            copied += 1;
        }
    }
    finish(out, &design, &extensions, &finished_cells(out, &all), 0, copied)
}

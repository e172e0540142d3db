//! `fabco experiment weighting`: the design from a preset and the flags (every input checked
//! before any work), `--list-cells`, then the run (all cells, or `--cell K`), one line per cell
//! with the time left, and the figure once every cell is done.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_hw::sim::ParticipantConfig;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::experiment::weighting::{
    self, Arm, CellDone, ExperimentSummary, Factor, WeightingDesign, WeightingRun, report,
};

use crate::cli::WeightingArgs;
use crate::commands::TerminalProgress;

/// The design `a` asks for, validated.
pub fn design_from(bench: &BenchConfig, a: &WeightingArgs) -> Result<WeightingDesign> {
    let participants = ParticipantConfig::load_or_shipped(&a.participants)?;
    let mut d = WeightingDesign::preset(&a.preset, &participants, &weighting::bench_digest(bench))?;
    if let Some(n) = a.seeds {
        d.seeds = (0..n).collect();
    }
    if !a.factors.is_empty() {
        d.factors = a
            .factors
            .iter()
            .map(|f| Factor::parse(f))
            .collect::<Result<_, _>>()?;
    }
    if !a.doses.is_empty() {
        d.doses.clone_from(&a.doses);
    }
    if let Some(t) = a.trials {
        d.trials = t;
    }
    if let Some(n) = a.demonstrations {
        d.demonstrations_per_participant = n;
    }
    if let Some(e) = a.epochs {
        d.policy.train.epochs = e;
    }
    d.sizes = super::edited_sizes(d.sizes, &a.sizes)?;
    if let Some(p) = a.dynamics {
        p.name().clone_into(&mut d.dynamics_preset);
    }
    d.validate()?;
    Ok(d)
}

/// Run it.
pub fn run(bench: &BenchConfig, a: &WeightingArgs, choice: BackendChoice) -> Result<()> {
    if a.jobs == Some(0) {
        anyhow::bail!("--jobs must be at least 1");
    }
    let design = design_from(bench, a)?;
    weighting::selected_cells(&design, a.cell)?;
    design.check_against(&a.out)?;
    if a.list_cells {
        list_cells(&design, &a.out);
        return Ok(());
    }
    let selected = backend::select(choice)?;
    let made_by = std::env::args().collect::<Vec<_>>().join(" ");
    let run = WeightingRun {
        bench,
        design: &design,
        backend: &selected,
        out: &a.out,
        only: a.cell,
        made_by: &made_by,
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)),
    };
    println!(
        "Weighting experiment ({} design) in {}: {} cells, {} arms, {} seeds, {} cells at once",
        design.preset,
        a.out.display(),
        design.cells().len(),
        design.arms.len(),
        design.seeds.len(),
        run.jobs
    );
    let started = Instant::now();
    let mut ran_secs = Vec::new();
    let mut bars = TerminalProgress::default();
    let outcome = weighting::run_weighting(&run, &mut bars, &mut |done: CellDone<'_>| {
        print_cell(&done, run.jobs, &mut ran_secs);
    })?;
    bars.finish();
    let wall = started.elapsed().as_secs_f64();
    let mean_cell = if ran_secs.is_empty() {
        0.0
    } else {
        ran_secs.iter().sum::<f64>() / ran_secs.len() as f64
    };
    println!(
        "{} cells run ({:.1} s per cell on average), {} read back from an earlier run; wall time {:.0} s",
        outcome.ran, mean_cell, outcome.reused, wall
    );
    match outcome.summary {
        Some((summary, files)) => {
            let figure = a.out.join(report::FIGURE_FILE);
            write_figure(&design, &summary, &figure)?;
            print_readings(&summary);
            for f in files.iter().chain(std::iter::once(&figure)) {
                println!("wrote {}", f.display());
            }
        }
        None => println!(
            "{} cells of the design are not done yet: run them (--cell K, see --list-cells), then \
             `fabco experiment merge --out DIR FOLDERS...`",
            outcome.missing
        ),
    }
    Ok(())
}

/// One line per finished cell: its w, each arm's success and the time left (`jobs` cells at
/// once).
fn print_cell(done: &CellDone<'_>, jobs: usize, ran_secs: &mut Vec<f64>) {
    let r = done.result;
    if done.secs > 0.0 {
        ran_secs.push(done.secs);
    }
    let arms: Vec<String> = r
        .arms
        .iter()
        .map(|a| {
            let ok = a.success.iter().filter(|s| **s).count();
            format!("{} {ok}/{}", short(a.arm), a.success.len())
        })
        .collect();
    let eta = if ran_secs.is_empty() {
        String::from("read back")
    } else {
        let mean = ran_secs.iter().sum::<f64>() / ran_secs.len() as f64;
        format!(
            "{:.1} s, about {:.1} min left",
            done.secs,
            mean * done.left as f64 / jobs.max(1) as f64 / 60.0
        )
    };
    println!(
        "cell {:>4} {:<44} mean w {:.3}  {}  ({eta}, {} cells to go)",
        done.cell.index,
        done.cell.describe(),
        r.mean_w,
        arms.join("  "),
        done.left
    );
}

fn short(arm: Arm) -> &'static str {
    match arm {
        Arm::Unweighted => "unw",
        Arm::WeightedByW => "w",
        Arm::Oracle => "oracle",
        Arm::Shuffled => "shuf",
        Arm::Dropped => "drop",
    }
}

fn list_cells(design: &WeightingDesign, out: &Path) {
    println!("cell  seed  factor                               dose   status  key");
    for c in design.cells() {
        let key = design.cell_key(&c);
        let done = weighting::load_cell(out, &c, &key).is_some();
        println!(
            "{:>4}  {:>4}  {:<35}  {:>4.0} %  {:<6}  {}",
            c.index,
            c.seed,
            c.factor.map_or_else(|| "baseline".to_owned(), Factor::describe),
            c.dose * 100.0,
            if done { "done" } else { "to do" },
            &key[..16]
        );
    }
}

/// The figure of `summary` as a PNG at `path`.
pub fn write_figure(design: &WeightingDesign, summary: &ExperimentSummary, path: &Path) -> Result<()> {
    let img = crate::results::experiment_figure::success_vs_dose(design, summary)
        .map_err(anyhow::Error::msg)
        .context("drawing the success-against-dose figure")?;
    fabco_render::export::save_png(&img, path)?;
    Ok(())
}

/// The reading per factor on the terminal.
pub fn print_readings(summary: &ExperimentSummary) {
    println!("\nReading per habit and phase:");
    for f in &summary.factors {
        println!(
            "  {:<35} AUROC {}  harm {}  w − unweighted {}: {}",
            f.factor.describe(),
            f.auroc.map_or_else(|| "–".into(), |a| format!("{a:.3}")),
            f.harm.map_or_else(|| "–".into(), |h| h.describe(100.0, 1)),
            f.weighting_effect
                .map_or_else(|| "–".into(), |h| h.describe(100.0, 1)),
            f.reading.describe()
        );
    }
}

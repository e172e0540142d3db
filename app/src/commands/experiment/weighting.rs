//! `fabco experiment weighting`: the design from a preset and the flags (every input checked
//! before any work), `--list-cells`, then the run (all cells, or `--cell K`), one line per cell
//! with the time left, and the figure once every cell is done.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_hw::sim::ParticipantConfig;
use fabco_learning::Loss;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::experiment::weighting::{
    self, Arm, CellDone, ExperimentSummary, Extension, Factor, WeightingDesign, WeightingRun, report,
};

use crate::cli::WeightingArgs;
use crate::commands::TerminalProgress;

/// The design `a` asks for, validated, and with `--demonstrations-from` the base file's text
/// (read from the store once; written into the folder only when the run starts).
pub fn design_from(bench: &BenchConfig, a: &WeightingArgs) -> Result<(WeightingDesign, Option<Vec<u8>>)> {
    let participants = ParticipantConfig::load_or_shipped(&a.participants)?;
    let digest = weighting::bench_digest(bench);
    let mut d = WeightingDesign::preset(&a.preset, weighting::design_base(bench, &participants, &digest))?;
    if !a.arms.is_empty() {
        d.arms = a.arms.iter().map(|x| Arm::parse(x)).collect::<Result<_, _>>()?;
    }
    if !a.losses.is_empty() {
        d.losses = a
            .losses
            .iter()
            .map(|x| Loss::parse(x))
            .collect::<Result<_, _>>()?;
    }
    if let Some(s) = a.sigma_w {
        d.sigma_w = s;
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
        p.as_str().clone_into(&mut d.dynamics_preset);
    }
    let mut base_text = None;
    if let Some(store) = &a.demonstrations_from {
        let demos = recorded_demonstrations(store, bench)?;
        let (base, text) = weighting::base::prepare_base(&store.display().to_string(), &demos)?;
        d.on_recorded(base);
        base_text = Some(text);
    }
    // The seeds last: the power calculation depends on the arms and factors.
    // An extension adds seeds to the folder's design: the design itself keeps its own.
    let seeds = match &a.extend {
        Some(_) => WeightingDesign::read(&a.out)?.map(|d| d.seeds.len() as u64),
        None => a.seeds,
    };
    match seeds {
        Some(n) => {
            d.size_by_power(Some(n as usize));
            d.underpowered &= a.underpowered;
        }
        // A preset sized below its power on purpose (smoke) keeps its seeds.
        None if d.underpowered => d.refresh_power(),
        None => d.size_by_power(None),
    }
    d.validate()?;
    Ok((d, base_text))
}

/// Every accepted demonstration of the store at `path` (read only), by participant.
pub fn recorded_demonstrations(
    path: &Path,
    bench: &BenchConfig,
) -> Result<Vec<weighting::base::RecordedDemonstration>> {
    if !path.is_file() {
        anyhow::bail!("--demonstrations-from {}: no such store", path.display());
    }
    let store = crate::store::Store::open_read_only(path)
        .with_context(|| format!("opening {} for --demonstrations-from", path.display()))?;
    let mut out = Vec::new();
    for p in store.participants()? {
        for (_, row) in store.accepted_demonstrations(p.id)? {
            let stored = store.load_demonstration(row.id)?;
            let period = row.control_period_s.unwrap_or(bench.arm.control_period_secs);
            out.push(weighting::base::RecordedDemonstration {
                participant: p.code.clone(),
                demonstration: crate::jobs::policies::demonstration_of(&stored.steps, period),
            });
        }
    }
    Ok(out)
}

/// The folder's design and extensions, with the extension `a` asks for recorded first.
fn extensions_of(design: &WeightingDesign, a: &WeightingArgs) -> Result<Vec<Extension>> {
    if let (Some(name), Some(n)) = (&a.extend, a.seeds) {
        if WeightingDesign::read(&a.out)?.is_none() {
            anyhow::bail!(
                "--extend adds seeds to the design of an experiment folder, and {} has none yet: run the design first",
                a.out.display()
            );
        }
        let e = Extension::record(
            &a.out,
            design,
            name,
            n as usize,
            a.extend_reason.as_deref().unwrap_or("(no reason given)"),
        )?;
        println!("extension `{}`: seeds {:?} added to the design", e.name, e.seeds);
    }
    Ok(Extension::read_all(&a.out)?)
}

/// Run it.
pub fn run(bench: &BenchConfig, a: &WeightingArgs, choice: BackendChoice) -> Result<()> {
    if a.jobs == Some(0) {
        anyhow::bail!("--jobs must be at least 1");
    }
    let (design, base_text) = design_from(bench, a)?;
    design.check_against(&a.out)?;
    let extensions = if a.list_cells && a.extend.is_none() {
        Extension::read_all(&a.out)?
    } else {
        extensions_of(&design, a)?
    };
    let full = weighting::extended(&design, &extensions);
    weighting::selected_cells(&full, a.cell)?;
    if a.list_cells {
        list_cells(&full, &a.out);
        return Ok(());
    }
    if let Some(text) = &base_text {
        weighting::base::save_base(&a.out, text)?;
    }
    let selected = backend::select(choice)?;
    let made_by = std::env::args().collect::<Vec<_>>().join(" ");
    let run = WeightingRun {
        bench,
        design: &design,
        extensions: &extensions,
        backend: &selected,
        out: &a.out,
        only: a.cell,
        made_by: &made_by,
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)),
    };
    println!(
        "Weighting experiment ({} design) in {}: {} cells, {} arms x {} losses, {} seeds ({}), {} cells at once",
        full.preset,
        a.out.display(),
        full.cells().len(),
        full.arms.len(),
        full.losses.len(),
        full.seeds.len(),
        full.power.describe(),
        run.jobs
    );
    if a.prepare {
        let mut bars = TerminalProgress::default();
        let seeds = weighting::prepare_weighting(&run, &mut bars)?;
        bars.finish();
        println!(
            "design fixed in {} and the IDM/FDM of dynamics seed(s) {seeds:?} ready: run the {} cells (--cell K), then `fabco experiment merge`",
            a.out.display(),
            full.cells().len()
        );
        return Ok(());
    }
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
            print_readings(&design, &summary);
            for f in files.iter().chain(std::iter::once(&figure)) {
                println!("wrote {}", f.display());
            }
        }
        None => println!(
            "{} cells of the design are not done yet: run them (--cell K, see --list-cells), then \
             `fabco experiment merge --out DIR FOLDERS...`",
            outcome.missing.len()
        ),
    }
    Ok(())
}

/// One line per finished cell: its w, each arm's success per loss and the time left (`jobs`
/// cells at once).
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
            format!("{}/{} {ok}/{}", a.loss.as_str(), a.arm, a.success.len())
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

/// The readings per loss, rule and factor on the terminal, and the positive control.
pub fn print_readings(design: &WeightingDesign, summary: &ExperimentSummary) {
    if let Some(c) = &summary.control {
        println!(
            "\nPositive control: {}",
            if c.passes {
                "passes"
            } else {
                "FAILS (no reading of this design counts)"
            }
        );
    }
    for &loss in &design.losses {
        println!(
            "\n{} loss, arm − unweighted averaged over the non-zero doses:",
            loss.as_str()
        );
        for c in summary
            .contrasts
            .iter()
            .filter(|c| c.loss == loss && c.reference == Arm::UNWEIGHTED)
        {
            println!(
                "  {:<35} {:<22} {:>24}  p(Holm) {}  {}",
                c.factor.describe(),
                c.arm.to_string(),
                c.difference.map_or_else(|| "–".into(), |h| h.describe(100.0, 1)),
                c.p_holm.map_or_else(|| "–".into(), |p| format!("{p:.3}")),
                c.reading.map_or("–", |r| r.describe())
            );
        }
    }
}

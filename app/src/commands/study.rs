//! `fabco study`: the paper's whole study on the simulated bench.

use std::path::Path;

use anyhow::{Context, Result, bail};
use fabco_hw::BenchConfig;
use fabco_hw::sim::ParticipantConfig;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::feasibility::FeasibilitySettings;
use fabco_learning::resampling::BootstrapSettings;
use fabco_learning::study::cells::{
    CellState, cell_dir, cell_key, collect_cells, load_cell, save_cell, study_cells,
};
use fabco_learning::study::{StudyEvent, prepare_dynamics, summarize_seeds};
use fabco_learning::{StudyConfig, StudyResults, TrialGate, run_study};

use super::{command_line, progress};
use crate::cli::StudyArgs;
use crate::domain::BenchIdentity;
use crate::dynamics_models;
use crate::store::{JobKind, JobState, Store};

/// Run it; `store` is where the study is written (`--write-store`, or `--store` given). With `--seeds N` the study runs for seeds
/// `seed .. seed + N`, each a cell into `<out>/seed<k>` (read back when it is already done
/// there), and the summary over seeds goes into `<out>`; `--list-cells`, `--cell K`,
/// `--merge` and `--prepare` take the cells one at a time (a cluster's array job).
pub fn run(bench: &BenchConfig, a: &StudyArgs, choice: BackendChoice, store: Option<&Path>) -> Result<()> {
    if a.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let preset_name = a.preset.as_str();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(format!("study-{preset_name}")));
    let one_at_a_time = a.list_cells || a.cell.is_some() || a.merge || a.prepare;
    let participants = ParticipantConfig::load_or_shipped(&a.participants)?;
    if a.seeds == 1 && !one_at_a_time {
        let cfg = study_config(bench, a, &participants, a.seed, &out, &out)?;
        run_seed(bench, a, &cfg, choice, store, &out)?;
        return Ok(());
    }
    let mut keyed = Vec::with_capacity(a.seeds);
    for c in study_cells(a.seed, a.seeds) {
        let cfg = study_config(bench, a, &participants, c.seed, &cell_dir(&out, c.seed), &out)?;
        keyed.push((c, cell_key(bench, &cfg), cfg));
    }
    if a.list_cells {
        println!("cell  seed  status  key");
        for (c, key, _) in &keyed {
            let status = match load_cell(&cell_dir(&out, c.seed), key) {
                CellState::Done(_) => "done",
                CellState::Missing => "to do",
                CellState::Stale(_) => "stale",
            };
            println!("{:>4}  {:>4}  {status:<6}  {}", c.index, c.seed, &key[..16]);
        }
        return Ok(());
    }
    if a.prepare {
        let (_, _, cfg) = &keyed[0];
        let backend = backend::select(choice)?;
        let mut gate = crate::operator_gate::for_bench(bench, a.unattended)?;
        let gate = gate.as_deref_mut().map(|g| g as &mut dyn TrialGate);
        prepare_dynamics(bench, cfg, &backend, gate, &mut |e| {
            if let StudyEvent::Stage(s) = e {
                eprintln!("== {s}");
            }
        })?;
        println!(
            "the shared IDM/FDM of dynamics seed {} are in {}",
            a.dynamics_seed.unwrap_or(a.seed),
            out.join("dynamics").display()
        );
        return Ok(());
    }
    if let Some(k) = a.cell {
        let Some((c, key, cfg)) = keyed.get(k) else {
            bail!(
                "--cell {k}: a study of --seeds {} has cells 0 to {}",
                a.seeds,
                a.seeds - 1
            );
        };
        let dir = cell_dir(&out, c.seed);
        if let CellState::Done(_) = load_cell(&dir, key) {
            println!("cell {k} (seed {}) is already done in {}", c.seed, dir.display());
            return Ok(());
        }
        let results = run_seed(bench, a, cfg, choice, store, &dir)?;
        let path = save_cell(&dir, key, &results)?;
        println!(
            "cell {k} (seed {}) done: {}; `fabco study --merge` with the same options writes the summary once every cell is",
            c.seed,
            path.display()
        );
        return Ok(());
    }
    let all = if a.merge {
        let cells: Vec<_> = keyed.iter().map(|(c, key, _)| (*c, key.clone())).collect();
        collect_cells(&out, &cells)?
    } else {
        let mut all = Vec::with_capacity(a.seeds);
        for (c, key, cfg) in &keyed {
            let dir = cell_dir(&out, c.seed);
            if let CellState::Done(r) = load_cell(&dir, key) {
                println!(
                    "== seed {} ({} of {}): read back from {}",
                    c.seed,
                    c.index + 1,
                    a.seeds,
                    dir.display()
                );
                all.push(*r);
                continue;
            }
            println!("== seed {} ({} of {})", c.seed, c.index + 1, a.seeds);
            let results = run_seed(bench, a, cfg, choice, store, &dir)?;
            save_cell(&dir, key, &results)?;
            all.push(results);
        }
        all
    };
    let summary = summarize_seeds(&all, &BootstrapSettings::default());
    println!("{}", summary.markdown());
    for p in summary
        .write_with(&out, &all)
        .with_context(|| format!("writing the summary to {}", out.display()))?
    {
        println!("wrote {}", p.display());
    }
    Ok(())
}

/// The configuration of seed `seed` of the study (of `participants`, read once), written into
/// `out`; with `--dynamics-seed` its IDM/FDM are the shared ones in `<top>/dynamics`.
fn study_config(
    bench: &BenchConfig,
    a: &StudyArgs,
    participants: &[ParticipantConfig],
    seed: u64,
    out: &Path,
    top: &Path,
) -> Result<StudyConfig> {
    let mut preset = a.preset.preset();
    preset.dynamics = preset.dynamics.with_control_period(bench.arm.control_period_secs);
    if let Some(input) = a.idm_input {
        preset.dynamics = preset.dynamics.with_idm_input(input);
    }
    if let Some(n) = a.demonstrations {
        preset.demonstrations_per_condition = n;
    }
    if let Some(n) = a.trials {
        preset.trials = n;
    }
    let dynamics_dir = if a.dynamics_seed.is_some() { top } else { out }.join("dynamics");
    Ok(StudyConfig {
        preset,
        seed,
        dynamics_seed: a.dynamics_seed,
        participants: participants.to_vec(),
        feasibility: FeasibilitySettings {
            sigma_w: a.sigma_w,
            norm: a.norm,
        },
        dynamics_cache: Some(dynamics_dir),
        labels: a.labels,
        weighting: a.weighting,
        made_by: command_line(),
    })
}

/// One seed of the study into `out`.
fn run_seed(
    bench: &BenchConfig,
    a: &StudyArgs,
    cfg: &StudyConfig,
    choice: BackendChoice,
    store: Option<&Path>,
    out: &Path,
) -> Result<StudyResults> {
    // Open the store first: a store that cannot take the study stops it before it runs.
    let mut store = match store {
        Some(path) => {
            Some(Store::open(path).with_context(|| format!("opening the study store {}", path.display()))?)
        }
        None => None,
    };
    let backend = backend::select(choice)?;
    let dynamics_dir = cfg.dynamics_cache.clone().unwrap_or_else(|| out.join("dynamics"));
    // A shared model set is made again once, before the first seed.
    let first_use = a.dynamics_seed.is_none() || cfg.seed == a.seed;
    if a.retrain_dynamics && first_use && dynamics_dir.exists() {
        std::fs::remove_dir_all(&dynamics_dir)
            .with_context(|| format!("removing {}", dynamics_dir.display()))?;
    }
    let profiles: Vec<(String, String)> = cfg
        .participants
        .iter()
        .filter_map(|p| toml::to_string(p).ok().map(|t| (p.name.clone(), t)))
        .collect();
    let mut gate = crate::operator_gate::for_bench(bench, a.unattended)?;
    let bar = progress(1, "study");
    let mut current = String::new();
    let gate = gate.as_deref_mut().map(|g| g as &mut dyn TrialGate);
    let results = run_study(bench, cfg, &backend, gate, &mut |e| match e {
        StudyEvent::Stage(s) => {
            if bar.is_hidden() {
                eprintln!("== {s}");
            } else {
                bar.println(format!("== {s}"));
            }
            bar.set_message(s);
        }
        StudyEvent::Epoch { what, epoch, epochs } => {
            if what != current {
                current.clone_from(&what);
                bar.set_prefix(what);
                bar.set_length(epochs as u64);
            }
            bar.set_position(epoch as u64);
        }
        StudyEvent::Demonstration {
            participant,
            condition,
            index,
            mean_w,
        } => {
            bar.set_message(format!(
                "{participant} {} #{index}: mean w {mean_w:.3}",
                condition.label()
            ));
        }
        StudyEvent::Rejected { participant, reason } => {
            log::info!("{participant}: {reason}");
        }
    })?;
    bar.finish_and_clear();
    println!("{}", results.markdown());
    let mut written = results
        .write(out)
        .with_context(|| format!("writing the study to {}", out.display()))?;
    // The figure of the report's transition, drawn as `fabco report` draws it from a store.
    written.push(crate::results::figures::write_transition_png(
        &results.tables().transition(),
        &out.join("transition.png"),
    )?);
    for p in written {
        println!("wrote {}", p.display());
    }
    if let Some(store) = &mut store {
        let ids = dynamics_models::register(store, &dynamics_dir, &command_line())?;
        let dir = dynamics_dir.display().to_string();
        let scoring_id = store.register_scoring(&crate::store::NewScoring {
            scoring: &results.scoring,
            idm_model_id: Some(ids.0),
            fdm_model_id: Some(ids.1),
            model_dir: Some(&dir),
        })?;
        let prefix = format!("{}-seed{}-", results.preset, results.seed);
        let study_bench = BenchIdentity::of(bench, "simulated motion capture (synthetic participants)");
        let s = store.import_study(&results, scoring_id, &prefix, &profiles, &study_bench)?;
        println!(
            "wrote {} participants, {} sessions, {} accepted demonstrations and {} rejected takes into {}",
            s.participants,
            s.sessions,
            s.accepted,
            s.rejected,
            store.path().display()
        );
        let job = record_evaluation(store, &results, &prefix, out)?;
        store.set_job_scoring(job, scoring_id)?;
        println!(
            "wrote the study's rollouts as evaluation job {job} (Table I of `fabco report`) into {}",
            store.path().display()
        );
    }
    Ok(results)
}

/// The study's rollouts as a finished evaluation job of the store (participants named as the
/// import named them), so `fabco report` and the Results screen show the study's Table I.
fn record_evaluation(store: &mut Store, results: &StudyResults, prefix: &str, out: &Path) -> Result<i64> {
    let settings = serde_json::json!({
        "source": "fabco study",
        "preset": results.preset,
        "seed": results.seed,
        "command": command_line(),
    });
    let job = store.create_training_job(JobKind::Evaluation, &settings.to_string(), "fabco study")?;
    for p in &results.policies {
        store.record_rollouts(job, &format!("{prefix}{}", p.participant), p.method, &p.rollouts)?;
    }
    store.end_training_job(job, JobState::Finished, None, Some(&out.display().to_string()))?;
    Ok(job)
}

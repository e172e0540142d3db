//! `fabco experiment detect`: the detection table of the injected habits, on IDM/FDM trained
//! by the pipeline for a dynamics preset.

use anyhow::{Result, bail};
use fabco_hw::BenchConfig;
use fabco_hw::sim::{HabitKind, HabitSizes, ParticipantConfig};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::experiment::{DetectionSettings, detection, habit_detection};
use fabco_learning::pipeline::{DynamicsBuild, ModelSetDir, build_dynamics_set};
use fabco_learning::{FeasibilitySettings, Scorer};

use crate::cli::DetectArgs;
use crate::commands::TerminalProgress;

/// Run it.
pub fn run(bench: &BenchConfig, d: &DetectArgs, choice: BackendChoice) -> Result<()> {
    if d.demonstrations == 0 {
        bail!("--demonstrations must be at least 1");
    }
    let participants = ParticipantConfig::load_or_shipped(&d.participants)?;
    let sizes = super::edited_sizes(HabitSizes::default(), &d.sizes)?;
    let selected = backend::select(choice)?;
    let (idm, fdm) = match &d.models {
        Some(dir) => ModelSetDir::new(dir).load_models(&selected.device)?,
        None => {
            let preset = d
                .preset
                .preset
                .preset()
                .with_control_period(bench.arm.control_period_secs);
            let build = DynamicsBuild {
                preset,
                collection_seed: d.seed,
                split_seed: d.seed,
            };
            let mut bars = TerminalProgress::default();
            let set = build_dynamics_set(bench, &build, &selected, &mut bars)?;
            bars.finish();
            (set.idm, set.fdm)
        }
    };
    let scorer = Scorer::new(idm, fdm, FeasibilitySettings::default())?;
    let s = DetectionSettings {
        factors: HabitKind::ALL.iter().map(|&k| (k, d.phase)).collect(),
        sizes,
        demonstrations: d.demonstrations,
        seed: d.seed,
    };
    let rows = habit_detection(bench, &scorer, &participants, &s)?;
    println!(
        "Habits injected in the {} phase, {} demonstrations per participant ({} participants), sizes {:?}\n",
        d.phase.as_str(),
        d.demonstrations,
        participants.len(),
        s.sizes
    );
    println!("{}", detection::markdown(&rows));
    println!("w from {}.", scorer.scoring().describe());
    Ok(())
}

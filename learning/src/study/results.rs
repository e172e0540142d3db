//! What a study produces: its progress events, the demonstrations, the rollouts and the
//! statistics of the paper's tables.

use fabco_hw::{Demonstration, TrackerFrame};
use serde::{Deserialize, Serialize};

use crate::condition::Condition;
use crate::dynamics::DynamicsEval;
use crate::evaluate::Rollout;
use crate::feasibility::{FeasibilityReport, FeasibilitySettings, Scoring, SigmaCalibration};
use crate::idm_input::IdmInput;
use crate::label_quality::LabelQualityRow;
use crate::policy::{LabelSource, Method};
use crate::report::{StudyTables, feasibility_rows};

/// Progress of a study run.
#[derive(Debug, Clone)]
pub enum StudyEvent {
    /// A stage began.
    Stage(String),
    /// An epoch of some training finished.
    Epoch {
        /// What is trained.
        what: String,
        /// 1-based epoch.
        epoch: usize,
        /// Of.
        epochs: usize,
    },
    /// A demonstration was recorded.
    Demonstration {
        /// Participant.
        participant: String,
        /// Its condition.
        condition: Condition,
        /// 1-based index.
        index: usize,
        /// Its mean feasibility.
        mean_w: f64,
    },
    /// A demonstration was rejected by the motion-capture checks and is repeated.
    Rejected {
        /// Participant.
        participant: String,
        /// Why.
        reason: String,
    },
}

/// One recorded demonstration with its feasibility.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemoRecord {
    /// Participant name.
    pub participant: String,
    /// Its condition (with or without feasibility feedback).
    pub condition: Condition,
    /// 1-based index within the condition.
    pub index: usize,
    /// Which session it was in (1 = first).
    pub session: usize,
    /// Attempts rejected by motion capture before this one.
    pub rejected_attempts: usize,
    /// Those attempts, with their frames (kept for the study store, not serialised).
    #[serde(skip)]
    pub rejected: Vec<RejectedTake>,
    /// Every raw motion-capture frame of the take (kept for the study store, not serialised).
    #[serde(skip)]
    pub frames: Vec<TrackerFrame>,
    /// The demonstration.
    pub demonstration: Demonstration,
    /// Its feasibility.
    pub feasibility: FeasibilityReport,
    /// The insertion monitor's verdict on the demonstrated pipette path (`None`: it never
    /// reached the rim).
    pub insertion_outcome: Option<fabco_hw::OutcomeKind>,
    /// Mean w.
    pub mean_w: f64,
    /// The ground-truth tag of every row: the habit that changed it (`None`: a clean row).
    #[serde(default)]
    pub habit_tags: Vec<Option<fabco_hw::sim::HabitKind>>,
    /// Per resampled step, the limit the transition leaving it breaks (the bench's limits;
    /// results written before it: empty).
    #[serde(default)]
    pub infeasibility_tags: Vec<Option<fabco_hw::InfeasibilityKind>>,
}

pub use crate::pipeline::RejectedTake;

pub use crate::report::SuccessCell;

/// What one participant demonstrated in one condition: whether the demonstrations are
/// successful insertions (the paper's are), and how many rows they give policy learning.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemonstrationSummary {
    /// Participant.
    pub participant: String,
    /// The condition.
    pub condition: Condition,
    /// Demonstrations recorded.
    pub demonstrations: usize,
    /// Of those, the insertion monitor found a successful insertion in.
    pub inserted: usize,
    /// The others' outcomes and counts ("never_reached_rim" when the tip stayed above it).
    pub failures: Vec<(String, usize)>,
    /// Mean resampled rows (control steps) per demonstration.
    pub mean_rows: f64,
    /// Mean rows per demonstration with the pipette tip within [`crate::label_quality::NEAR_VIAL_M`] of the
    /// centre of the opening.
    pub mean_near_vial_rows: f64,
    /// Takes rejected by the motion-capture checks (and repeated).
    pub rejected_attempts: usize,
}

/// Rollouts of one policy.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PolicyRollouts {
    /// Participant.
    pub participant: String,
    /// Method.
    pub method: Method,
    /// Training rows used.
    pub training_rows: usize,
    /// Best validation loss.
    pub best_val_loss: f64,
    /// Every rollout.
    pub rollouts: Vec<Rollout>,
}

/// Everything a study produced.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResults {
    /// Preset name.
    pub preset: String,
    /// Seed.
    pub seed: u64,
    /// The seed of the robot motion and IDM/FDM when fixed apart from the study seed.
    #[serde(default)]
    pub dynamics_seed: Option<u64>,
    /// Backend used.
    pub backend: String,
    /// Feasibility settings used.
    pub feasibility: FeasibilitySettings,
    /// The scoring of every demonstration (and so of every policy's labels and w); results
    /// written before it was recorded: not recorded.
    #[serde(default)]
    pub scoring: Scoring,
    /// Where the policies' action labels came from.
    pub labels: LabelSource,
    /// The IDM's representation (results written before this existed: the paper's literal one).
    #[serde(default)]
    pub idm_input: IdmInput,
    /// Held-out errors of the IDM and FDM.
    pub dynamics_eval: Vec<DynamicsEval>,
    /// sigma_w from data.
    pub calibration: SigmaCalibration,
    /// Every demonstration.
    pub demonstrations: Vec<DemoRecord>,
    /// Every rollout.
    pub policies: Vec<PolicyRollouts>,
    /// Table I.
    pub table1: Vec<SuccessCell>,
    /// The action labels against the true commands: demonstrations per phase (IDM and finite
    /// differences against the plant inversion), held-out robot motion by speed.
    #[serde(default)]
    pub label_quality: Vec<LabelQualityRow>,
    /// The demonstrations themselves per participant and condition: insertions, rows.
    #[serde(default)]
    pub demonstration_summary: Vec<DemonstrationSummary>,
    /// Wall time, seconds.
    pub wall_secs: f64,
}

impl StudyResults {
    /// The report's tables of this study (the adapter of `crate::report` for a study in
    /// memory): Table I of its rollouts, every demonstration's mean w under the study's one
    /// scoring, and that scoring.
    pub fn tables(&self) -> StudyTables {
        let trials = self.table1.first().map_or(0, |c| c.success.trials);
        StudyTables {
            table1_source: (!self.table1.is_empty())
                .then(|| format!("`fabco study` seed {}, {trials} trials per policy", self.seed)),
            table1: self.table1.clone(),
            scoring_lines: vec![format!(
                "w of every demonstration, and so the labels and weights of every policy, from one scoring: {} (scoring {}).",
                self.scoring.describe(),
                self.scoring.sha256().get(..12).unwrap_or_default()
            )],
            feasibility_source: "the study's one scoring".into(),
            feasibility: feasibility_rows(
                self.demonstrations
                    .iter()
                    .map(|d| (d.participant.as_str(), d.condition, d.mean_w)),
            ),
            extra_feasibility: Vec::new(),
        }
    }
}

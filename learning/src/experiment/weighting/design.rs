//! The weighting experiment's design, fixed before any policy is trained: the factors (a habit
//! and the phase it is injected in), the doses (the share of demonstrations carrying it), the
//! seeds, the arms, the sizes of the habits, sigma_w, the participants, the policy settings,
//! the checkpoint every arm keeps and the rule the results are read by. It is written to
//! `design.toml` in the output folder; a folder whose design differs is refused.
//!
//! The cells of a design are one per seed for dose 0 (shared by every factor: nothing is
//! injected) and one per seed, factor and non-zero dose. Each cell's cache key hashes every
//! setting it depends on.

use std::path::Path;

use fabco_hw::sim::{HabitKind, HabitSizes, InjectionPhase, ParticipantConfig};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{LearningError, LearningResult};
use crate::policy::PolicySettings;
use crate::resampling::BootstrapSettings;
use crate::train::Checkpoint;

/// The design file's name inside an experiment folder.
pub const DESIGN_FILE: &str = "design.toml";
/// The version of the design's layout (a folder of another version is refused).
pub const DESIGN_FORMAT: u32 = 1;
/// Names accepted by [`WeightingDesign::preset`].
pub const DESIGN_PRESETS: [&str; 3] = ["default", "full", "smoke"];

/// The arms: policies trained on the same demonstrations with different row weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arm {
    /// Every row at weight 1 (FABCO without weighting).
    Unweighted,
    /// Each row at its feasibility w (FABCO).
    WeightedByW,
    /// The ground-truth tag as the weight: 0 on injected rows, 1 elsewhere (an oracle).
    Oracle,
    /// The same w shuffled among the rows of each demonstration: the same weights carrying no
    /// information about which row is infeasible.
    Shuffled,
    /// The injected rows left out, the others at weight 1.
    Dropped,
}

impl Arm {
    /// Every arm, in the report's order.
    pub const ALL: [Self; 5] = [
        Self::Unweighted,
        Self::WeightedByW,
        Self::Oracle,
        Self::Shuffled,
        Self::Dropped,
    ];

    /// The stable id (design, CSV).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Unweighted => "unweighted",
            Self::WeightedByW => "weighted_by_w",
            Self::Oracle => "oracle",
            Self::Shuffled => "shuffled",
            Self::Dropped => "dropped",
        }
    }

    /// The name in tables and figures.
    pub fn label(self) -> &'static str {
        match self {
            Self::Unweighted => "unweighted",
            Self::WeightedByW => "weighted by w",
            Self::Oracle => "oracle (tag weights)",
            Self::Shuffled => "w shuffled",
            Self::Dropped => "injected rows dropped",
        }
    }
}

/// A habit and the phase it is injected in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// The habit.
    pub kind: HabitKind,
    /// Where in the motion.
    pub phase: InjectionPhase,
}

impl Factor {
    /// Parse `kind:phase` ("jump:approach"); errors list the ids.
    pub fn parse(text: &str) -> LearningResult<Self> {
        let bad = |reason: String| LearningError::InvalidSetting {
            field: "factor".into(),
            reason,
        };
        let (kind, phase) = text
            .split_once(':')
            .ok_or_else(|| bad(format!("`{text}` is not KIND:PHASE (for example jump:approach)")))?;
        let kind = HabitKind::parse(kind.trim()).ok_or_else(|| {
            bad(format!(
                "unknown habit kind `{kind}` (use {})",
                HabitKind::ALL.map(HabitKind::as_str).join(", ")
            ))
        })?;
        let phase = InjectionPhase::parse(phase.trim()).ok_or_else(|| {
            bad(format!(
                "unknown phase `{phase}` (use {})",
                InjectionPhase::ALL.map(InjectionPhase::as_str).join(", ")
            ))
        })?;
        Ok(Self { kind, phase })
    }

    /// "jump in approach".
    pub fn describe(self) -> String {
        format!("{} in {}", self.kind.as_str(), self.phase.as_str())
    }
}

/// The rule the results are read by, stated before the run (see [`super::analysis`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReadingRule {
    /// w detects a habit when the AUROC of low w against the tags is at least this.
    pub min_auroc: f64,
    /// The equivalence margin of a refutation: weighted − unweighted stays under it.
    pub equivalence_margin: f64,
    /// The rule in words.
    pub text: String,
}

impl Default for ReadingRule {
    fn default() -> Self {
        Self {
            min_auroc: 0.8,
            equivalence_margin: 0.05,
            text: "Per factor, at the top dose, with 95 % hierarchical-bootstrap intervals over seeds \
                   and trials. Harm: unweighted success at the top dose minus at dose 0 has an \
                   interval below 0. Detected: the AUROC of low w against the tags is at least \
                   min_auroc. Support: harm, detected, and weighted_by_w minus unweighted has an \
                   interval above 0. Refutation: harm, detected, and that difference has an interval \
                   below +equivalence_margin (an equivalence test). Not testable on this bench: no \
                   harm. Otherwise inconclusive (or not detected when the AUROC is below \
                   min_auroc). The pause is the control: its reading is whether w flags it (AUROC \
                   at least min_auroc would be a false alarm)."
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        }
    }
}

/// The whole design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightingDesign {
    /// [`DESIGN_FORMAT`].
    pub format: u32,
    /// The named design it started from.
    pub preset: String,
    /// The dynamics preset of the IDM/FDM that score w (one set per experiment).
    pub dynamics_preset: String,
    /// Seed of its robot motion and split.
    pub dynamics_seed: u64,
    /// sigma_w of the feasibility score.
    pub sigma_w: f64,
    /// SHA-256 of the bench configuration (JSON) the experiment runs on.
    pub bench_sha256: String,
    /// The doses: shares of the demonstrations carrying the habit, in [0, 1], with 0 (the
    /// baseline) among them.
    pub doses: Vec<f64>,
    /// The seeds: each gives its own demonstrations, policy initialisation and trial starts.
    pub seeds: Vec<u64>,
    /// Demonstrations per participant in every cell (pooled over the participants into one
    /// training set per arm).
    pub demonstrations_per_participant: usize,
    /// Trials per arm and cell (the same starts for every arm and dose of a seed).
    pub trials: usize,
    /// The arms.
    pub arms: Vec<Arm>,
    /// The checkpoint every arm keeps.
    pub checkpoint: Checkpoint,
    /// The habits and phases.
    pub factors: Vec<Factor>,
    /// The sizes of the habits (chosen on the detection table only).
    pub sizes: HabitSizes,
    /// The policies' network and training (the init seed is `train.seed` + the cell's seed).
    pub policy: PolicySettings,
    /// The intervals.
    pub bootstrap: BootstrapSettings,
    /// How the results are read.
    pub rule: ReadingRule,
    /// The base demonstrators, demonstrating in their with-feedback traits (`best`).
    pub participants: Vec<ParticipantConfig>,
}

/// One cell: a seed, the factor injected (none at dose 0) and the dose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Position in [`WeightingDesign::cells`] (what `--cell K` names).
    pub index: usize,
    /// The seed.
    pub seed: u64,
    /// The habit injected, `None` for the dose-0 baseline.
    pub factor: Option<Factor>,
    /// The share of demonstrations carrying it.
    pub dose: f64,
}

impl Cell {
    /// "seed 3, jump in approach at 25 %".
    pub fn describe(&self) -> String {
        match self.factor {
            Some(f) => format!(
                "seed {}, {} at {:.0} %",
                self.seed,
                f.describe(),
                self.dose * 100.0
            ),
            None => format!("seed {}, baseline (dose 0)", self.seed),
        }
    }
}

fn invalid(field: &str, reason: impl Into<String>) -> LearningError {
    LearningError::InvalidSetting {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The phase each habit is injected in by the default design: the approach, where the
/// demonstrations' failures happen and every habit can be placed (see the note of issue 23).
pub fn default_factors() -> Vec<Factor> {
    HabitKind::ALL
        .into_iter()
        .map(|kind| Factor {
            kind,
            phase: InjectionPhase::Approach,
        })
        .collect()
}

impl WeightingDesign {
    /// The `default` design on `participants`: every habit in the approach, doses 0 / 25 /
    /// 50 %, 10 seeds, 25 demonstrations per participant, 150 policy epochs, 10 trials, the
    /// `quick` IDM/FDM (110 cells; see the README for its time on 2 CPU cores).
    pub fn default_design(participants: &[ParticipantConfig], bench_sha256: &str) -> Self {
        Self {
            format: DESIGN_FORMAT,
            preset: "default".into(),
            dynamics_preset: "quick".into(),
            dynamics_seed: 0,
            sigma_w: crate::feasibility::FeasibilitySettings::default().sigma_w,
            bench_sha256: bench_sha256.to_owned(),
            doses: vec![0.0, 0.25, 0.5],
            seeds: (0..10).collect(),
            demonstrations_per_participant: 25,
            trials: 10,
            arms: Arm::ALL.to_vec(),
            checkpoint: Checkpoint::LastEpoch,
            factors: default_factors(),
            sizes: HabitSizes::default(),
            policy: PolicySettings::default().with_epochs(150),
            bootstrap: BootstrapSettings::default(),
            rule: ReadingRule::default(),
            participants: participants.to_vec(),
        }
    }

    /// The `full` factorial (a cluster): every habit in every phase, doses 0 / 10 / 25 / 50 %,
    /// 10 seeds, 12 demonstrations per participant, 300 policy epochs, 30 trials.
    pub fn full(participants: &[ParticipantConfig], bench_sha256: &str) -> Self {
        Self {
            preset: "full".into(),
            factors: HabitKind::ALL
                .into_iter()
                .flat_map(|kind| InjectionPhase::ALL.map(|phase| Factor { kind, phase }))
                .collect(),
            doses: vec![0.0, 0.1, 0.25, 0.5],
            demonstrations_per_participant: 12,
            trials: 30,
            policy: PolicySettings::default().with_epochs(300),
            ..Self::default_design(participants, bench_sha256)
        }
    }

    /// The `smoke` design (seconds, for tests): jump and pause in the approach, doses 0 / 50 %,
    /// 2 seeds, 2 demonstrations per participant, tiny models, 3 trials.
    pub fn smoke(participants: &[ParticipantConfig], bench_sha256: &str) -> Self {
        let approach = |kind| Factor {
            kind,
            phase: InjectionPhase::Approach,
        };
        Self {
            preset: "smoke".into(),
            dynamics_preset: "smoke".into(),
            factors: vec![approach(HabitKind::Jump), approach(HabitKind::Pause)],
            doses: vec![0.0, 0.5],
            seeds: vec![0, 1],
            demonstrations_per_participant: 2,
            trials: 3,
            policy: PolicySettings {
                hidden: vec![32, 32],
                ..PolicySettings::default().with_epochs(3)
            },
            ..Self::default_design(participants, bench_sha256)
        }
    }

    /// The design named `name` (one of [`DESIGN_PRESETS`]) on `participants`, validated.
    pub fn preset(
        name: &str,
        participants: &[ParticipantConfig],
        bench_sha256: &str,
    ) -> LearningResult<Self> {
        let design = match name {
            "default" => Self::default_design(participants, bench_sha256),
            "full" => Self::full(participants, bench_sha256),
            "smoke" => Self::smoke(participants, bench_sha256),
            other => {
                return Err(invalid(
                    "preset",
                    format!("unknown design `{other}` (use {})", DESIGN_PRESETS.join(", ")),
                ));
            }
        };
        design.validate()?;
        Ok(design)
    }

    /// Check every field; errors name it.
    pub fn validate(&self) -> LearningResult<()> {
        if self.format != DESIGN_FORMAT {
            return Err(invalid(
                "format",
                format!("design format {} (this build reads {DESIGN_FORMAT})", self.format),
            ));
        }
        crate::presets::DynamicsPreset::by_name(&self.dynamics_preset)?;
        if !(self.sigma_w.is_finite() && self.sigma_w > 0.0) {
            return Err(invalid(
                "sigma_w",
                format!("must be positive, got {}", self.sigma_w),
            ));
        }
        if let Some(d) = self
            .doses
            .iter()
            .find(|d| !(d.is_finite() && (0.0..=1.0).contains(*d)))
        {
            return Err(invalid(
                "doses",
                format!("a dose is a share of demonstrations in [0, 1], got {d}"),
            ));
        }
        if !self.doses.contains(&0.0) {
            return Err(invalid(
                "doses",
                "must include 0 (the baseline every dose is compared with)",
            ));
        }
        if !self.doses.iter().any(|d| *d > 0.0) {
            return Err(invalid("doses", "needs at least one dose above 0"));
        }
        if !is_strictly_increasing(&self.doses) {
            return Err(invalid("doses", "must be increasing, without repeats"));
        }
        if self.seeds.is_empty() {
            return Err(invalid("seeds", "needs at least one seed"));
        }
        let mut seeds = self.seeds.clone();
        seeds.sort_unstable();
        seeds.dedup();
        if seeds.len() != self.seeds.len() {
            return Err(invalid("seeds", "a seed is repeated"));
        }
        if self.factors.is_empty() {
            return Err(invalid("factors", "needs at least one kind:phase"));
        }
        let mut factors = self.factors.clone();
        factors.sort_unstable();
        factors.dedup();
        if factors.len() != self.factors.len() {
            return Err(invalid("factors", "a kind:phase is repeated"));
        }
        if self.arms.is_empty() {
            return Err(invalid("arms", "needs at least one arm"));
        }
        if self.participants.is_empty() {
            return Err(invalid("participants", "needs at least one participant"));
        }
        if self.demonstrations_per_participant == 0 {
            return Err(invalid("demonstrations_per_participant", "must be at least 1"));
        }
        if self.demonstrations_per_participant * self.participants.len() < 2 {
            return Err(invalid(
                "demonstrations_per_participant",
                "a cell needs at least 2 demonstrations in all (one is held out for validation)",
            ));
        }
        if self.trials == 0 {
            return Err(invalid("trials", "must be at least 1"));
        }
        if self.policy.train.epochs == 0 {
            return Err(invalid("policy.train.epochs", "must be at least 1"));
        }
        if !(self.rule.min_auroc.is_finite() && (0.5..=1.0).contains(&self.rule.min_auroc)) {
            return Err(invalid("rule.min_auroc", "must be in [0.5, 1]"));
        }
        if !(self.rule.equivalence_margin.is_finite() && self.rule.equivalence_margin > 0.0) {
            return Err(invalid("rule.equivalence_margin", "must be positive"));
        }
        self.sizes.validate("design", "sizes")?;
        Ok(())
    }

    /// Every cell, in order: per seed, the baseline, then each factor at each non-zero dose.
    pub fn cells(&self) -> Vec<Cell> {
        let mut cells = Vec::new();
        for &seed in &self.seeds {
            cells.push(Cell {
                index: cells.len(),
                seed,
                factor: None,
                dose: 0.0,
            });
            for &factor in &self.factors {
                for &dose in self.doses.iter().filter(|d| **d > 0.0) {
                    cells.push(Cell {
                        index: cells.len(),
                        seed,
                        factor: Some(factor),
                        dose,
                    });
                }
            }
        }
        cells
    }

    /// The cache key of `cell`: SHA-256 over the cell and every setting its result depends on
    /// (not the seeds or factors of other cells, nor the reading rule).
    pub fn cell_key(&self, cell: &Cell) -> String {
        let what = serde_json::json!({
            "format": self.format,
            "dynamics_preset": self.dynamics_preset,
            "dynamics_seed": self.dynamics_seed,
            "sigma_w": self.sigma_w,
            "bench": self.bench_sha256,
            "dose": cell.dose,
            "demonstrations_per_participant": self.demonstrations_per_participant,
            "trials": self.trials,
            "arms": self.arms,
            "checkpoint": self.checkpoint,
            "sizes": self.sizes,
            "policy": self.policy,
            "participants": self.participants,
            "seed": cell.seed,
            "factor": cell.factor,
        });
        sha256_hex(what.to_string().as_bytes())
    }

    /// The design as TOML.
    pub fn to_toml(&self) -> LearningResult<String> {
        toml::to_string(self).map_err(|e| invalid("design", format!("cannot write it as TOML: {e}")))
    }

    /// Parse a design file's text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &Path) -> LearningResult<Self> {
        let design: Self = toml::from_str(text).map_err(|e| LearningError::Malformed {
            path: origin.display().to_string(),
            record: 0,
            reason: format!("not a weighting-experiment design: {e}"),
        })?;
        design.validate()?;
        Ok(design)
    }

    /// Read `dir/design.toml` when it exists.
    pub fn read(dir: &Path) -> LearningResult<Option<Self>> {
        let path = dir.join(DESIGN_FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => Self::from_toml(&text, &path).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(crate::error::io_err(&path)(e)),
        }
    }

    /// Refuse `dir` when it holds another design (naming the fields that differ); a folder
    /// without a design, or with this one, is fine.
    pub fn check_against(&self, dir: &Path) -> LearningResult<bool> {
        match Self::read(dir)? {
            Some(existing) if existing != *self => Err(invalid(
                "design",
                format!(
                    "{} holds another design (differs in: {}); use a new --out folder, or run \
                     with the design of that folder",
                    dir.join(DESIGN_FILE).display(),
                    self.differences(&existing).join(", ")
                ),
            )),
            Some(_) => Ok(true),
            None => Ok(false),
        }
    }

    /// Write the design into `dir` (created when missing), or check it against the one already
    /// there ([`WeightingDesign::check_against`]).
    pub fn fix_in(&self, dir: &Path) -> LearningResult<()> {
        self.validate()?;
        if self.check_against(dir)? {
            return Ok(());
        }
        std::fs::create_dir_all(dir).map_err(crate::error::io_err(dir))?;
        let path = dir.join(DESIGN_FILE);
        let text = format!(
            "# The weighting experiment's design, written before any policy was trained.\n\
             # A run in this folder with another design is refused.\n{}",
            self.to_toml()?
        );
        crate::error::write_atomically(&path, text.as_bytes())
    }

    /// The top-level fields in which `other` differs from `self`.
    pub fn differences(&self, other: &Self) -> Vec<String> {
        let (a, b) = (serde_json::json!(self), serde_json::json!(other));
        let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
            return vec!["everything".into()];
        };
        a.iter()
            .filter(|(k, v)| b.get(*k) != Some(*v))
            .map(|(k, _)| k.clone())
            .collect()
    }
}

fn is_strictly_increasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[0] < w[1])
}

/// The lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn smoke() -> WeightingDesign {
        WeightingDesign::preset("smoke", &ParticipantConfig::shipped(), "bench").expect("smoke")
    }

    fn reason(e: &LearningError) -> String {
        e.to_string()
    }

    #[test]
    fn the_default_design_has_every_habit_in_the_approach_at_three_doses_over_ten_seeds() {
        let d = WeightingDesign::preset("default", &ParticipantConfig::shipped(), "b").expect("default");
        assert_eq!(d.factors.len(), 5);
        assert!(d.seeds.len() >= 10);
        assert_eq!(d.cells().len(), d.seeds.len() * (1 + 5 * 2));
        let full = WeightingDesign::preset("full", &ParticipantConfig::shipped(), "b").expect("full");
        assert_eq!(full.factors.len(), 15);
        let cells = smoke().cells();
        assert!(cells.iter().enumerate().all(|(i, c)| c.index == i));
        assert_eq!(
            cells.iter().filter(|c| c.factor.is_none()).count(),
            2,
            "one baseline per seed"
        );
    }

    #[test]
    fn bad_designs_are_refused_with_the_field_named() {
        let mut d = smoke();
        d.doses = vec![0.0, 1.5];
        assert!(reason(&d.validate().unwrap_err()).contains("in [0, 1]"));
        d.doses = vec![0.25, 0.5];
        assert!(reason(&d.validate().unwrap_err()).contains("must include 0"));
        d.doses = vec![0.0, f64::NAN];
        assert!(d.validate().is_err());
        let mut d = smoke();
        d.participants.clear();
        assert!(reason(&d.validate().unwrap_err()).contains("participants"));
        let mut d = smoke();
        d.factors.push(d.factors[0]);
        assert!(reason(&d.validate().unwrap_err()).contains("repeated"));
        assert!(
            reason(&Factor::parse("wobble:approach").unwrap_err()).contains("unknown habit kind `wobble`")
        );
        assert!(reason(&Factor::parse("jump:hover").unwrap_err()).contains("unknown phase `hover`"));
        assert!(reason(&Factor::parse("jump").unwrap_err()).contains("KIND:PHASE"));
        assert_eq!(
            Factor::parse("leave_workspace:transport").expect("parse"),
            Factor {
                kind: HabitKind::LeaveWorkspace,
                phase: InjectionPhase::Transport
            }
        );
        assert!(WeightingDesign::preset("huge", &[], "b").is_err());
    }

    #[test]
    fn a_folder_keeps_its_design_and_refuses_another() {
        let dir = tempfile::tempdir().expect("tmp");
        let d = smoke();
        d.fix_in(dir.path()).expect("first");
        assert_eq!(WeightingDesign::read(dir.path()).expect("read"), Some(d.clone()));
        d.fix_in(dir.path()).expect("the same design continues");
        let mut other = d.clone();
        other.trials += 1;
        other.sizes.jump_m *= 2.0;
        let e = reason(&other.fix_in(dir.path()).unwrap_err());
        assert!(
            e.contains("differs in: trials, sizes") || e.contains("differs in: sizes, trials"),
            "{e}"
        );
        std::fs::write(dir.path().join(DESIGN_FILE), "format = [\n").expect("write");
        let e = reason(&WeightingDesign::read(dir.path()).unwrap_err());
        assert!(e.contains("not a weighting-experiment design"), "{e}");
    }

    #[test]
    fn a_cell_key_changes_with_what_the_cell_depends_on_only() {
        let d = smoke();
        let c = d.cells()[1];
        let mut other = d.clone();
        other.rule.min_auroc = 0.9;
        assert_eq!(
            d.cell_key(&c),
            other.cell_key(&c),
            "the reading rule does not change a result"
        );
        other.seeds.push(7);
        assert_eq!(d.cell_key(&c), other.cell_key(&c), "nor do other cells");
        other.sizes.jump_m = 0.08;
        assert_ne!(d.cell_key(&c), other.cell_key(&c));
        assert_ne!(d.cell_key(&d.cells()[1]), d.cell_key(&d.cells()[2]));
    }
}

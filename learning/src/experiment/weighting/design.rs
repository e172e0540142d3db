//! The weighting experiment's design, fixed before any policy is trained: the factors (a habit
//! and the phase it is injected in), the doses (the share of demonstrations carrying it), the
//! seeds (sized by the power calculation of [`super::power`]) and the dynamics seeds, the arms
//! (weighting rules, oracles), the losses, the sizes of the habits, sigma_w and the residual
//! norm, the participants, the policy settings, the checkpoint every arm keeps and the rule the
//! results are read by. It is written to `design.toml` in the output folder; a folder whose
//! design differs is refused, and seeds added later are a named extension
//! ([`super::extension`]).
//!
//! The cells of a design are one per seed for dose 0 (shared by every factor: nothing is
//! injected) and one per seed, factor and non-zero dose. Each cell's cache key hashes every
//! setting it depends on.

use std::path::Path;

use fabco_hw::sim::{HabitKind, HabitSizes, InjectionPhase, ParticipantConfig};
use serde::{Deserialize, Serialize};

use super::power::PowerCalculation;
use crate::error::{LearningError, LearningResult};
use crate::feasibility::ResidualNorm;
use crate::policy::PolicySettings;
use crate::resampling::BootstrapSettings;
use crate::train::{Checkpoint, Loss};

pub use super::arm::{ARM_SYNTAX, Arm};

/// The design file's name inside an experiment folder.
pub const DESIGN_FILE: &str = "design.toml";
/// The version of the design's layout (a folder of another version is refused).
pub const DESIGN_FORMAT: u32 = 2;
/// Names accepted by [`WeightingDesign::preset`].
pub const DESIGN_PRESETS: [&str; 5] = ["default", "control", "pilot", "full", "smoke"];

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
    /// w detects a habit when the AUROC of low w against its tag is at least this.
    pub min_auroc: f64,
    /// The equivalence margin of a refutation: rule − unweighted stays under it.
    pub equivalence_margin: f64,
    /// Family-wise level of the Holm correction (per loss, over the rules × infeasible factors).
    pub alpha: f64,
    /// The rule in words.
    pub text: String,
}

impl Default for ReadingRule {
    fn default() -> Self {
        Self {
            min_auroc: 0.8,
            equivalence_margin: 0.05,
            alpha: 0.05,
            text: "Per loss, rule and factor. The primary contrast is the rule's success minus \
                   unweighted success averaged over the non-zero doses, one number per seed (the \
                   trials of a seed paired across arms and doses), with a 95 % hierarchical-bootstrap \
                   interval over seeds then trials and a paired t-test over seeds whose p-values \
                   are Holm-corrected over the weighting rules × infeasible factors of that loss \
                   (the oracles and controls form their own family). Harm: unweighted success \
                   averaged over the non-zero doses minus at dose 0 has an interval below 0. \
                   Detected: the AUROC of low w against the infeasibility tag is at least \
                   min_auroc. Support: harm, detected, a contrast interval above 0 and a \
                   Holm-corrected p below alpha. Refutation: harm, detected, and the interval below \
                   +equivalence_margin. Not testable: no harm. Otherwise inconclusive (not detected \
                   when the AUROC is below min_auroc). The pause is the control factor: its \
                   reading is whether w flags it. No reading counts unless the positive control \
                   (`--preset control`) passes: there the w arm's contrast has an interval above 0."
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        }
    }
}

/// The rule the `w-calibrated` arm's sigma_w comes from: on the dynamics seed's held-out robot
/// motion, the `quantile` of the residual norm maps to w = `w_at_quantile`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationRule {
    /// The quantile of the held-out robot residuals.
    pub quantile: f64,
    /// The w it maps to.
    pub w_at_quantile: f64,
}

impl Default for CalibrationRule {
    /// The 95th percentile to w = 0.5 (the app's calibration).
    fn default() -> Self {
        Self {
            quantile: 0.95,
            w_at_quantile: 0.5,
        }
    }
}

/// Wrong labels on infeasible rows: the positive control's built-in effect. Each row of the
/// injected habit that the infeasibility tag marks (not the infeasible rows a demonstrator makes
/// by themselves, which keep their labels) trains on its IDM label plus `offset_twist` (m/s, rad/s, robot base
/// frame), a label that harms a policy that follows it and that w, which sees only poses, can
/// flag by the infeasible motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelCorruption {
    /// Added to the label of every infeasible row.
    pub offset_twist: [f64; 6],
}

/// The whole design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightingDesign {
    /// [`DESIGN_FORMAT`].
    pub format: u32,
    /// The named design it started from.
    pub preset: String,
    /// The dynamics preset of the IDM/FDM that score w.
    pub dynamics_preset: String,
    /// Seeds of the IDM/FDM sets (robot motion, split, training): replicate seed number `k`
    /// (its position in `seeds`) is scored by the set of `dynamics_seeds[k % len]`.
    pub dynamics_seeds: Vec<u64>,
    /// sigma_w of the feasibility score (the `w` arm and every rule built on w).
    pub sigma_w: f64,
    /// The norm of the residual in w.
    pub residual_norm: ResidualNorm,
    /// How the `w-calibrated` arm's sigma_w is found.
    pub calibration: CalibrationRule,
    /// SHA-256 of the bench configuration (JSON) the experiment runs on.
    pub bench_sha256: String,
    /// The doses: shares of the demonstrations carrying the habit, in [0, 1], with 0 (the
    /// baseline) among them.
    pub doses: Vec<f64>,
    /// The seeds: each gives its own demonstrations, policy initialisation (`policy.train.seed`
    /// + the seed) and trial starts.
    pub seeds: Vec<u64>,
    /// Fewer seeds than the power calculation asks for, on purpose (`--underpowered`).
    pub underpowered: bool,
    /// Demonstrations per participant in every cell (pooled over the participants into one
    /// training set per arm).
    pub demonstrations_per_participant: usize,
    /// Trials per arm, loss and cell (the same starts for every arm and dose of a seed).
    pub trials: usize,
    /// The arms.
    pub arms: Vec<Arm>,
    /// The policy losses: every arm is trained once per loss.
    pub losses: Vec<Loss>,
    /// The checkpoint every arm keeps.
    pub checkpoint: Checkpoint,
    /// The habits and phases.
    pub factors: Vec<Factor>,
    /// The sizes of the habits (chosen on the detection table only).
    pub sizes: HabitSizes,
    /// Wrong labels on the infeasible rows (the positive control only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label_corruption: Option<LabelCorruption>,
    /// The power calculation that sized `seeds`.
    pub power: PowerCalculation,
    /// The policies' network and training (the loss is `losses`'; the init seed is
    /// `train.seed` + the cell's seed).
    pub policy: PolicySettings,
    /// The intervals.
    pub bootstrap: BootstrapSettings,
    /// How the results are read.
    pub rule: ReadingRule,
    /// The base demonstrators, demonstrating in their with-feedback traits (`best`); empty
    /// when the base is `recorded`.
    pub participants: Vec<ParticipantConfig>,
    /// The lab's own demonstrations as the base instead ([`super::base`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded: Option<super::base::RecordedBase>,
}

/// One cell: a seed, the factor injected (none at dose 0) and the dose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Position in [`WeightingDesign::cells`] (what `--cell K` names).
    pub index: usize,
    /// The seed.
    pub seed: u64,
    /// The dynamics seed of the IDM/FDM scoring it.
    pub dynamics_seed: u64,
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

impl WeightingDesign {
    /// Check every field; errors name it.
    pub fn validate(&self) -> LearningResult<()> {
        if self.format != DESIGN_FORMAT {
            return Err(invalid(
                "format",
                format!(
                    "design format {} (this build reads {DESIGN_FORMAT}; the first experiment's \
                     folders are read by the build that wrote them)",
                    self.format
                ),
            ));
        }
        crate::presets::DynamicsPreset::by_name(&self.dynamics_preset)?;
        if !(self.sigma_w.is_finite() && self.sigma_w > 0.0) {
            return Err(invalid(
                "sigma_w",
                format!("must be positive, got {}", self.sigma_w),
            ));
        }
        let c = self.calibration;
        if !(c.quantile > 0.0 && c.quantile < 1.0 && c.w_at_quantile > 0.0 && c.w_at_quantile < 1.0) {
            return Err(invalid(
                "calibration",
                "quantile and w_at_quantile must be in (0, 1)",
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
        distinct("seeds", &self.seeds, "seed")?;
        distinct("dynamics_seeds", &self.dynamics_seeds, "seed")?;
        distinct("factors", &self.factors, "kind:phase")?;
        if !self.arms.contains(&Arm::UNWEIGHTED) {
            return Err(invalid(
                "arms",
                "must include unweighted (every contrast's reference)",
            ));
        }
        for (i, a) in self.arms.iter().enumerate() {
            if let Arm::Rule(r) = a {
                r.validate()?;
            }
            if self.arms[..i].contains(a) {
                return Err(invalid("arms", format!("`{a}` is repeated")));
            }
        }
        distinct("losses", &self.losses, "loss (l1, l2)")?;
        if self.participants.is_empty() && self.recorded.is_none() {
            return Err(invalid("participants", "needs at least one participant"));
        }
        if self.demonstrations_per_participant == 0 {
            return Err(invalid("demonstrations_per_participant", "must be at least 1"));
        }
        if self.demonstrations_per_cell() < 2 {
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
        if let Some(c) = &self.label_corruption
            && c.offset_twist.iter().any(|v| !v.is_finite())
        {
            return Err(invalid("label_corruption", "offset_twist must be finite"));
        }
        if !(self.rule.min_auroc.is_finite() && (0.5..=1.0).contains(&self.rule.min_auroc)) {
            return Err(invalid("rule.min_auroc", "must be in [0.5, 1]"));
        }
        if !(self.rule.equivalence_margin.is_finite() && self.rule.equivalence_margin > 0.0) {
            return Err(invalid("rule.equivalence_margin", "must be positive"));
        }
        if !(self.rule.alpha > 0.0 && self.rule.alpha < 1.0) {
            return Err(invalid("rule.alpha", "must be in (0, 1)"));
        }
        let required = self.power.for_seeds(self.seeds.len())?.seeds_required;
        if self.seeds.len() < required && !self.underpowered {
            return Err(invalid(
                "seeds",
                format!(
                    "{} seeds, but the power calculation asks for {required} ({}); run with more \
                     seeds, or pass --underpowered to run it knowing its power is {:.0} %",
                    self.seeds.len(),
                    self.power.describe(),
                    self.power.power_with_design_seeds * 100.0
                ),
            ));
        }
        self.sizes.validate("design", "sizes")?;
        Ok(())
    }

    /// The dynamics seed of the replicate at position `k` of `seeds`.
    pub fn dynamics_seed_of(&self, k: usize) -> u64 {
        self.dynamics_seeds[k % self.dynamics_seeds.len()]
    }

    /// Every cell, in order: per seed, the baseline, then each factor at each non-zero dose.
    pub fn cells(&self) -> Vec<Cell> {
        let mut cells = Vec::new();
        for (k, &seed) in self.seeds.iter().enumerate() {
            let dynamics_seed = self.dynamics_seed_of(k);
            cells.push(Cell {
                index: cells.len(),
                seed,
                dynamics_seed,
                factor: None,
                dose: 0.0,
            });
            for &factor in &self.factors {
                for &dose in self.doses.iter().filter(|d| **d > 0.0) {
                    cells.push(Cell {
                        index: cells.len(),
                        seed,
                        dynamics_seed,
                        factor: Some(factor),
                        dose,
                    });
                }
            }
        }
        cells
    }

    /// The cache key of `cell`: SHA-256 over the cell and every setting its result depends on
    /// (not the seeds or factors of other cells, the power calculation, nor the reading rule).
    pub fn cell_key(&self, cell: &Cell) -> String {
        let what = serde_json::json!({
            "format": self.format,
            "dynamics_preset": self.dynamics_preset,
            "dynamics_seed": cell.dynamics_seed,
            "sigma_w": self.sigma_w,
            "residual_norm": self.residual_norm,
            "calibration": self.calibration,
            "bench": self.bench_sha256,
            "dose": cell.dose,
            "demonstrations_per_participant": self.demonstrations_per_participant,
            "trials": self.trials,
            "arms": self.arms,
            "losses": self.losses,
            "checkpoint": self.checkpoint,
            "sizes": self.sizes,
            "label_corruption": self.label_corruption,
            "policy": self.policy,
            "participants": self.participants,
            "recorded": self.recorded.as_ref().map(|r| &r.sha256),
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
            reason: format!("not a weighting-experiment design of format {DESIGN_FORMAT}: {e}"),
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
    /// without a design, or with this one, is fine. More seeds than the folder's design, and
    /// nothing else changed, is an extension: refused here with the way to record one.
    pub fn check_against(&self, dir: &Path) -> LearningResult<bool> {
        match Self::read(dir)? {
            Some(existing) if existing != *self => {
                let differs = self.differences(&existing);
                let only_seeds = differs
                    .iter()
                    .all(|f| f == "seeds" || f == "power" || f == "underpowered")
                    && self.seeds.starts_with(&existing.seeds);
                let hint = if only_seeds {
                    "; adding seeds to a design is an extension: run with --extend NAME (recorded \
                     in extension-NAME.toml beside the design), never a silent rewrite"
                } else {
                    "; use a new --out folder, or run with the design of that folder"
                };
                Err(invalid(
                    "design",
                    format!(
                        "{} holds another design (differs in: {}){hint}",
                        dir.join(DESIGN_FILE).display(),
                        differs.join(", ")
                    ),
                ))
            }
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
             # A run in this folder with another design is refused; seeds added later are a named\n\
             # extension (extension-NAME.toml).\n{}",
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

/// `v` holds at least one `what` and none twice.
fn distinct<T: Ord + Clone>(field: &str, v: &[T], what: &str) -> LearningResult<()> {
    if v.is_empty() {
        return Err(invalid(field, format!("needs at least one {what}")));
    }
    let mut s = v.to_vec();
    s.sort_unstable();
    s.dedup();
    if s.len() != v.len() {
        return Err(invalid(field, format!("a {what} is repeated")));
    }
    Ok(())
}

fn is_strictly_increasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[0] < w[1])
}

pub use crate::digest::sha256_hex;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::weighting::presets::DesignBase;
    use crate::weighting::WeightingRule;

    fn base(p: &[ParticipantConfig]) -> DesignBase<'_> {
        DesignBase {
            participants: p,
            bench_sha256: "bench",
            window_steps: 2,
        }
    }

    fn smoke() -> WeightingDesign {
        WeightingDesign::preset("smoke", base(&ParticipantConfig::shipped())).expect("smoke")
    }

    fn reason(e: &LearningError) -> String {
        e.to_string()
    }

    #[test]
    fn the_default_design_is_sized_by_its_power_calculation() {
        let p = ParticipantConfig::shipped();
        let d = WeightingDesign::preset("default", base(&p)).expect("default");
        assert_eq!(d.factors.len(), 2);
        assert_eq!(d.arms.len(), 9);
        assert_eq!(d.losses, vec![Loss::L1, Loss::L2]);
        assert_eq!(d.dynamics_preset, "starter");
        assert_eq!(d.holm_family_size(), 5 * 2, "5 rules x 2 infeasible factors");
        assert_eq!(d.seeds.len(), d.power.seeds_required);
        assert!(d.power.power_with_design_seeds >= 0.8 && !d.underpowered);
        assert_eq!(d.cells().len(), d.seeds.len() * (1 + 2 * 2));
        let pilot = WeightingDesign::preset("pilot", base(&p)).expect("pilot");
        assert_eq!(pilot.factors.len(), 6);
        assert_eq!(pilot.holm_family_size(), 5 * 5, "5 rules x 5 infeasible factors");
        assert!((pilot.power.sd_points - 10.9).abs() < 1e-12);
        assert_eq!(pilot.power.seeds_required, 24, "the pilots' design as it was run");
        let dyn_seeds: Vec<u64> = d.cells().iter().map(|c| c.dynamics_seed).collect();
        assert!(dyn_seeds.contains(&0) && dyn_seeds.contains(&1) && dyn_seeds.contains(&2));
        let full = WeightingDesign::preset("full", base(&p)).expect("full");
        assert_eq!(full.factors.len(), 18);
        assert_eq!(full.dynamics_preset, "quick");
        let control = WeightingDesign::preset("control", base(&p)).expect("control");
        assert!(control.label_corruption.is_some() && control.losses == vec![Loss::L2]);
        assert_eq!(control.seeds.len(), 12, "the control as it was run");
        let cells = smoke().cells();
        assert!(cells.iter().enumerate().all(|(i, c)| c.index == i));
        assert_eq!(
            cells.iter().filter(|c| c.factor.is_none()).count(),
            2,
            "one baseline per seed"
        );
        assert_ne!(cells[0].dynamics_seed, cells.last().expect("cell").dynamics_seed);
    }

    #[test]
    fn the_design_round_trips_through_toml_with_its_arms_by_name() {
        let d = WeightingDesign::preset("default", base(&ParticipantConfig::shipped())).expect("d");
        let text = d.to_toml().expect("toml");
        assert!(
            text.contains("\"dilated:2\"") && text.contains("\"habit-oracle\""),
            "{text}"
        );
        assert_eq!(
            WeightingDesign::from_toml(&text, Path::new("d.toml")).expect("parse"),
            d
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
        let mut d = smoke();
        d.sigma_w = 0.0;
        assert!(reason(&d.validate().unwrap_err()).contains("sigma_w"));
        let mut d = smoke();
        d.arms.push(Arm::Rule(WeightingRule::Threshold { at: 1.5 }));
        assert!(reason(&d.validate().unwrap_err()).contains("must be in [0, 1]"));
        let mut d = smoke();
        d.arms.retain(|a| *a != Arm::UNWEIGHTED);
        assert!(reason(&d.validate().unwrap_err()).contains("must include unweighted"));
        let mut d = smoke();
        d.losses.clear();
        assert!(reason(&d.validate().unwrap_err()).contains("losses"));
        assert!(reason(&Arm::parse("wobble").unwrap_err()).contains("unknown rule `wobble`"));
        assert!(reason(&Arm::parse("dilated:-2").unwrap_err()).contains("must not be negative"));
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
        assert!(WeightingDesign::preset("huge", base(&[])).is_err());
    }

    #[test]
    fn fewer_seeds_than_the_power_calculation_asks_for_need_underpowered() {
        let mut d = WeightingDesign::preset("default", base(&ParticipantConfig::shipped())).expect("d");
        d.seeds.truncate(3);
        d.refresh_power();
        let e = reason(&d.validate().unwrap_err());
        assert!(
            e.contains("the power calculation asks for") && e.contains("--underpowered"),
            "{e}"
        );
        d.underpowered = true;
        d.validate().expect("underpowered on purpose");
        assert!(d.power.power_with_design_seeds < 0.8);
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
        let mut more = d.clone();
        more.seeds.push(9);
        let e = reason(&more.fix_in(dir.path()).unwrap_err());
        assert!(e.contains("--extend NAME"), "{e}");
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
        let mut l2 = d.clone();
        l2.losses = vec![Loss::L2];
        assert_ne!(d.cell_key(&c), l2.cell_key(&c));
        assert_ne!(d.cell_key(&d.cells()[1]), d.cell_key(&d.cells()[2]));
    }
}

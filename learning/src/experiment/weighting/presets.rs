//! The named designs (`default`, `control`, `full`, `smoke`) and their sizing by the power
//! calculation: the factors, the arms, the pilot and the smallest effect the default is sized
//! for.

use fabco_hw::sim::{HabitKind, HabitSizes, InjectionPhase, ParticipantConfig};

use super::design::{
    Arm, CalibrationRule, DESIGN_FORMAT, DESIGN_PRESETS, Factor, LabelCorruption, ReadingRule,
    WeightingDesign,
};
use super::power::PowerCalculation;
use crate::error::{LearningError, LearningResult};
use crate::feasibility::ResidualNorm;
use crate::policy::PolicySettings;
use crate::resampling::BootstrapSettings;
use crate::train::{Checkpoint, Loss};
use crate::weighting::WeightingRule;

fn invalid(field: &str, reason: impl Into<String>) -> LearningError {
    LearningError::InvalidSetting {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The pilot of the default design's power calculation (see the manual's results chapter):
/// the 10-seed runs of 2026-12-21 on the shipped and the fresh participants; per seed, weighted
/// by w minus unweighted averaged over the 25 % and 50 % doses (10 trials each), the SD over the
/// 10 seeds for each of the 5 habits on both sets: 4.2 to 25.8 points, median 10.9.
pub const PILOT: &str = "docs/results/weighting-2026-12-21, weighted_by_w − unweighted averaged over doses 25 and 50 %, median over 10 habit × set SDs (4.2-25.8)";
/// Its SD, points.
pub const PILOT_SD_POINTS: f64 = 10.9;
/// The smallest effect the default design must find, points.
pub const SMALLEST_EFFECT_POINTS: f64 = 10.0;

/// The default design's factors: the habits whose rows leave the arm's limits where they harm
/// (the wrist and the workspace in the approach), the motion-capture glitch train, the jump and
/// the flick in the insertion, and the feasible pause in the approach as the control.
pub fn default_factors() -> Vec<Factor> {
    [
        (HabitKind::WristBeyondLimit, InjectionPhase::Approach),
        (HabitKind::LeaveWorkspace, InjectionPhase::Approach),
        (HabitKind::GlitchTrain, InjectionPhase::Insertion),
        (HabitKind::Jump, InjectionPhase::Insertion),
        (HabitKind::Acceleration, InjectionPhase::Insertion),
        (HabitKind::Pause, InjectionPhase::Approach),
    ]
    .into_iter()
    .map(|(kind, phase)| Factor { kind, phase })
    .collect()
}

/// The default design's arms on `bench` (the dilation window from its limits).
pub fn default_arms(bench_window_steps: usize) -> Vec<Arm> {
    vec![
        Arm::UNWEIGHTED,
        Arm::W,
        Arm::Rule(WeightingRule::WCalibrated),
        Arm::Rule(WeightingRule::THRESHOLD),
        Arm::Rule(WeightingRule::Dilated {
            window_steps: bench_window_steps,
        }),
        Arm::Rule(WeightingRule::DEMO_P10),
        Arm::InfeasibilityOracle,
        Arm::HabitOracle,
        Arm::Dropped,
    ]
}

/// Where a design is made: the participants, the bench's digest and its dilation window.
#[derive(Debug, Clone, Copy)]
pub struct DesignBase<'a> {
    /// The base demonstrators.
    pub participants: &'a [ParticipantConfig],
    /// [`super::bench_digest`] of the bench.
    pub bench_sha256: &'a str,
    /// [`crate::weighting::dilation_window_steps`] of the bench.
    pub window_steps: usize,
}

impl WeightingDesign {
    /// The `default` design (see [`default_factors`], [`default_arms`]): doses 0 / 25 / 50 %,
    /// both losses, 3 dynamics seeds of the `quick` IDM/FDM, as many seeds as the power
    /// calculation asks for, 10 demonstrations per participant, 100 policy epochs, 10 trials.
    pub fn default_design(base: DesignBase<'_>) -> Self {
        let mut d = Self {
            format: DESIGN_FORMAT,
            preset: "default".into(),
            dynamics_preset: "quick".into(),
            dynamics_seeds: vec![0, 1, 2],
            sigma_w: crate::feasibility::FeasibilitySettings::default().sigma_w,
            residual_norm: ResidualNorm::default(),
            calibration: CalibrationRule::default(),
            bench_sha256: base.bench_sha256.to_owned(),
            doses: vec![0.0, 0.25, 0.5],
            seeds: Vec::new(),
            underpowered: false,
            demonstrations_per_participant: 10,
            trials: 10,
            arms: default_arms(base.window_steps),
            losses: Loss::ALL.to_vec(),
            checkpoint: Checkpoint::LastEpoch,
            factors: default_factors(),
            sizes: HabitSizes::default(),
            label_corruption: None,
            power: PowerCalculation {
                pilot: PILOT.into(),
                sd_points: PILOT_SD_POINTS,
                smallest_effect_points: SMALLEST_EFFECT_POINTS,
                alpha: 0.05,
                family_size: 1,
                power: 0.8,
                seeds_required: 0,
                power_with_design_seeds: 0.0,
            },
            policy: PolicySettings::default().with_epochs(100),
            bootstrap: BootstrapSettings::default(),
            rule: ReadingRule::default(),
            participants: base.participants.to_vec(),
            recorded: None,
        };
        d.size_by_power(None);
        d
    }

    /// Take `recorded` as the base instead of the synthetic participants.
    pub fn on_recorded(&mut self, recorded: super::base::RecordedBase) {
        self.participants.clear();
        self.recorded = Some(recorded);
    }

    /// Demonstrations pooled into one cell.
    pub fn demonstrations_per_cell(&self) -> usize {
        let n = self.demonstrations_per_participant;
        match &self.recorded {
            Some(r) => r.participants.iter().map(|p| p.demonstrations.min(n)).sum(),
            None => n * self.participants.len(),
        }
    }

    /// The `full` factorial (a cluster): every habit in every phase, doses 0 / 10 / 25 / 50 %,
    /// every arm and the shuffled one, 25 demonstrations per participant, 300 epochs, 30 trials.
    pub fn full(base: DesignBase<'_>) -> Self {
        let mut arms = default_arms(base.window_steps);
        arms.push(Arm::Shuffled);
        let mut d = Self {
            preset: "full".into(),
            factors: HabitKind::ALL
                .into_iter()
                .flat_map(|kind| InjectionPhase::ALL.map(|phase| Factor { kind, phase }))
                .collect(),
            doses: vec![0.0, 0.1, 0.25, 0.5],
            demonstrations_per_participant: 25,
            trials: 30,
            arms,
            policy: PolicySettings::default().with_epochs(300),
            ..Self::default_design(base)
        };
        d.size_by_power(None);
        d
    }

    /// The `control` design, the positive control: the jump in the approach (the habit w ranks
    /// lowest) with wrong labels on its infeasible rows (+1.0 m/s up: four times the shipped
    /// arm's TCP speed limit, fixed before any run), doses 0 / 25 / 50 %, unweighted and w
    /// under L2 (a weighted mean, which feels the weights), sized by the same power
    /// calculation. Its w arm must beat unweighted with an interval above 0.
    pub fn control(base: DesignBase<'_>) -> Self {
        let mut d = Self {
            preset: "control".into(),
            factors: vec![Factor {
                kind: HabitKind::Jump,
                phase: InjectionPhase::Approach,
            }],
            arms: vec![Arm::UNWEIGHTED, Arm::W],
            losses: vec![Loss::L2],
            label_corruption: Some(LabelCorruption {
                offset_twist: [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            }),
            ..Self::default_design(base)
        };
        d.size_by_power(None);
        d
    }

    /// The `smoke` design (seconds, for tests): jump and pause in the approach, doses 0 / 50 %,
    /// 2 seeds on 2 dynamics seeds, 2 demonstrations per participant, tiny models, 3 trials,
    /// unweighted, w, the threshold and the habit oracle, both losses (underpowered on purpose).
    pub fn smoke(base: DesignBase<'_>) -> Self {
        let approach = |kind| Factor {
            kind,
            phase: InjectionPhase::Approach,
        };
        let mut d = Self {
            preset: "smoke".into(),
            dynamics_preset: "smoke".into(),
            dynamics_seeds: vec![0, 1],
            factors: vec![approach(HabitKind::Jump), approach(HabitKind::Pause)],
            doses: vec![0.0, 0.5],
            demonstrations_per_participant: 2,
            trials: 3,
            arms: vec![
                Arm::UNWEIGHTED,
                Arm::W,
                Arm::Rule(WeightingRule::THRESHOLD),
                Arm::HabitOracle,
            ],
            policy: PolicySettings {
                hidden: vec![32, 32],
                ..PolicySettings::default().with_epochs(3)
            },
            ..Self::default_design(base)
        };
        d.size_by_power(Some(2));
        d
    }

    /// Recompute the power calculation for the arms and factors, and take the seeds it asks for
    /// (`seeds: Some(n)`: `n` seeds instead, marked underpowered when below the answer).
    pub fn size_by_power(&mut self, seeds: Option<usize>) {
        let family = self.holm_family_size().max(1);
        self.power.family_size = family;
        let required = PowerCalculation::new(
            &self.power.pilot,
            self.power.sd_points,
            self.power.smallest_effect_points,
            self.power.alpha,
            family,
            self.power.power,
            2,
        )
        .map_or(2, |p| p.seeds_required);
        let n = seeds.unwrap_or(required);
        self.seeds = (0..n as u64).collect();
        self.underpowered = n < required;
        self.refresh_power();
    }

    /// The power calculation's answer and the design seeds' power, for the current fields.
    pub fn refresh_power(&mut self) {
        self.power.family_size = self.holm_family_size().max(1);
        if let Ok(p) = self.power.for_seeds(self.seeds.len()) {
            self.power = p;
        }
    }

    /// Tests in one loss's Holm family: the weighting rules × the infeasible factors.
    pub fn holm_family_size(&self) -> usize {
        let rules = self.arms.iter().filter(|a| a.is_weighting_rule()).count();
        let factors = self.factors.iter().filter(|f| f.kind.is_infeasible()).count();
        rules * factors
    }

    /// The design named `name` (one of [`DESIGN_PRESETS`]), validated.
    pub fn preset(name: &str, base: DesignBase<'_>) -> LearningResult<Self> {
        let design = match name {
            "default" => Self::default_design(base),
            "full" => Self::full(base),
            "control" => Self::control(base),
            "smoke" => Self::smoke(base),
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
}

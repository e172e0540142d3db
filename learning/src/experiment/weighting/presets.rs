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

/// The pilot of the default design's power calculation (see the manual's results chapter): the
/// two 4-seed pilots of 2026-12-22 of this experiment's nine arms and two losses (the shipped and
/// the fresh participants, six factors); per seed, each weighting rule minus unweighted averaged
/// over the 25 % and 50 % doses (10 trials each), the SD over the 4 seeds for each of the 5 rules
/// × 2 losses × 2 sets on the default design's two factors: 40 SDs, 2.5 to 33.9 points, median
/// 11.1.
pub const PILOT: &str = "docs/results/weighting-2026-12-22 shipped and fresh pilots (4 seeds each), rule − unweighted averaged over doses 25 and 50 %, median over the 40 rule × loss × set SDs of the wrist and the workspace in the approach (2.5-33.9)";
/// Its SD, points.
pub const PILOT_SD_POINTS: f64 = 11.1;
/// The smallest effect the default design must find, points: a rule worth a lab's while recovers
/// at least a quarter of the 47-66 points the two habits cost unweighted policies in the pilots.
/// (Sized for what 60 minutes on 2 CPU cores of the slower machine buys; the manual's results
/// chapter gives the same seeds' power at 10 points.)
pub const SMALLEST_EFFECT_POINTS: f64 = 15.0;

/// The pilot of the `control` and `pilot` designs' power calculation, as they were run (the
/// 10-seed runs of 2026-12-21: weighted by w minus unweighted, median over 10 habit × set SDs,
/// 4.2 to 25.8 points), for a 10-point effect.
pub const FIRST_PILOT: &str = "docs/results/weighting-2026-12-21, weighted_by_w − unweighted averaged over doses 25 and 50 %, median over 10 habit × set SDs (4.2-25.8)";
/// Its SD, points.
pub const FIRST_PILOT_SD_POINTS: f64 = 10.9;
/// The smallest effect the `control` and `pilot` designs must find, points.
pub const FIRST_SMALLEST_EFFECT_POINTS: f64 = 10.0;

/// The default design's factors: the two habits whose rows leave the arm's limits and that
/// harmed unweighted policies under both losses on both pilot sets (the wrist and the workspace
/// in the approach). The glitch train, the jump and the flick in the insertion did not harm in
/// the pilots (no rule can recover what is not lost), and the pause's reading is only whether w
/// flags it; all of them stay in the `full` factorial and behind `--factor`.
pub fn default_factors() -> Vec<Factor> {
    [
        (HabitKind::WristBeyondLimit, InjectionPhase::Approach),
        (HabitKind::LeaveWorkspace, InjectionPhase::Approach),
    ]
    .into_iter()
    .map(|(kind, phase)| Factor { kind, phase })
    .collect()
}

/// The pilots' factors (the default design of 2026-12-22's pilots): the default's two, the
/// motion-capture glitch train, the jump and the flick in the insertion, and the feasible pause
/// in the approach as the control.
pub fn pilot_factors() -> Vec<Factor> {
    let mut f = default_factors();
    f.extend(
        [
            (HabitKind::GlitchTrain, InjectionPhase::Insertion),
            (HabitKind::Jump, InjectionPhase::Insertion),
            (HabitKind::Acceleration, InjectionPhase::Insertion),
            (HabitKind::Pause, InjectionPhase::Approach),
        ]
        .into_iter()
        .map(|(kind, phase)| Factor { kind, phase }),
    );
    f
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
    /// both losses, 3 dynamics seeds of the `starter` IDM/FDM (seconds each; in the pilots their
    /// w ranked the infeasible rows at AUROC 0.99), as many seeds as the power calculation asks
    /// for, 10 demonstrations per participant, 100 policy epochs, 10 trials.
    pub fn default_design(base: DesignBase<'_>) -> Self {
        let mut d = Self {
            format: DESIGN_FORMAT,
            preset: "default".into(),
            dynamics_preset: "starter".into(),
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
            dynamics_preset: "quick".into(),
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
        d.use_first_pilot();
        d.size_by_power(None);
        d
    }

    /// The `pilot` design, as the two 4-seed pilots of 2026-12-22 ran it: the default's arms,
    /// losses and doses on six factors ([`pilot_factors`]), sized by the first experiment's
    /// pilot (run it with `--seeds 4 --underpowered`).
    pub fn pilot(base: DesignBase<'_>) -> Self {
        let mut d = Self {
            preset: "pilot".into(),
            factors: pilot_factors(),
            ..Self::default_design(base)
        };
        d.use_first_pilot();
        d.size_by_power(None);
        d
    }

    /// The power calculation's pilot and smallest effect of the first experiment (2026-12-21).
    fn use_first_pilot(&mut self) {
        FIRST_PILOT.clone_into(&mut self.power.pilot);
        self.power.sd_points = FIRST_PILOT_SD_POINTS;
        self.power.smallest_effect_points = FIRST_SMALLEST_EFFECT_POINTS;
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
            "pilot" => Self::pilot(base),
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

//! The arms of the weighting experiment: a weighting rule a lab can use, or a ground truth
//! (the two oracles, the habit's rows dropped), or w with its information removed (shuffled).
//! Each arm is written by name in the design (`"dilated:2"`, `"habit-oracle"`).

use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::weighting::WeightingRule;

fn invalid(field: &str, reason: impl Into<String>) -> LearningError {
    LearningError::InvalidSetting {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The arms: policies trained on the same demonstrations with different row weights. A rule
/// arm weights by a [`WeightingRule`] (what a lab can use: none sees a tag); the oracles and
/// `dropped` see the ground truth and say how much a perfect detector could recover; `shuffled`
/// is w with its information about rows and demonstrations removed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Arm {
    /// Each row weighted by a rule (`unweighted` is the rule of weight 1).
    Rule(WeightingRule),
    /// 0 on the rows the bench's limits mark infeasible (the infeasibility tag), 1 elsewhere.
    InfeasibilityOracle,
    /// 0 on the rows of an injected habit (the habit tag, feasible rows of it included).
    HabitOracle,
    /// The habit's rows left out, the others at weight 1, with the split and state
    /// normalisation of all rows (so that only the rows differ from `habit-oracle`).
    Dropped,
    /// w permuted among all rows of the cell (seeded): the same weights, no information about
    /// which row or which demonstration is infeasible.
    Shuffled,
}

/// The arms' names, for messages.
pub const ARM_SYNTAX: &str = "a weighting rule, infeasibility-oracle, habit-oracle, dropped or shuffled";

impl Arm {
    /// The unweighted arm, every contrast's reference.
    pub const UNWEIGHTED: Self = Self::Rule(WeightingRule::Unweighted);
    /// The paper's arm.
    pub const W: Self = Self::Rule(WeightingRule::W);

    /// Parse a name ([`Arm::name`]); errors list the names.
    pub fn parse(text: &str) -> LearningResult<Self> {
        match text.trim() {
            "infeasibility-oracle" => Ok(Self::InfeasibilityOracle),
            "habit-oracle" => Ok(Self::HabitOracle),
            "dropped" => Ok(Self::Dropped),
            "shuffled" => Ok(Self::Shuffled),
            other => WeightingRule::parse(other).map(Self::Rule).map_err(|e| {
                invalid(
                    "arms",
                    format!("`{other}` is not an arm ({e}); an arm is {ARM_SYNTAX}"),
                )
            }),
        }
    }

    /// The stable id (design, CSV): the rule's name, or the oracle's.
    pub fn name(&self) -> String {
        match self {
            Self::Rule(r) => r.name(),
            Self::InfeasibilityOracle => "infeasibility-oracle".into(),
            Self::HabitOracle => "habit-oracle".into(),
            Self::Dropped => "dropped".into(),
            Self::Shuffled => "shuffled".into(),
        }
    }

    /// A weighting rule other than `unweighted`: what the primary contrasts test.
    pub fn is_weighting_rule(&self) -> bool {
        matches!(self, Self::Rule(r) if r.is_weighted())
    }

    /// True for the arms that see a ground-truth tag.
    pub fn sees_the_truth(&self) -> bool {
        matches!(
            self,
            Self::InfeasibilityOracle | Self::HabitOracle | Self::Dropped
        )
    }
}

impl std::fmt::Display for Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl TryFrom<String> for Arm {
    type Error = LearningError;
    fn try_from(s: String) -> LearningResult<Self> {
        Self::parse(&s)
    }
}

impl From<Arm> for String {
    fn from(a: Arm) -> Self {
        a.name()
    }
}

//! The study's two conditions and their counterbalanced order: the one definition the
//! simulated study, the app's store and sessions, and the command line use.

use serde::{Deserialize, Serialize};

/// The study's two conditions (serialised as their stable ids, `with_feedback` and
/// `without_feedback`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Condition {
    /// The demonstrator sees the feasibility-coloured path after each demonstration.
    WithFeedback,
    /// The control condition: no feasibility is shown anywhere (it is still stored).
    WithoutFeedback,
}

impl Condition {
    /// Both, in a fixed order.
    pub const BOTH: [Self; 2] = [Self::WithFeedback, Self::WithoutFeedback];

    /// The stable id (store, exports, CSVs).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::WithFeedback => "with_feedback",
            Self::WithoutFeedback => "without_feedback",
        }
    }

    /// Parse an id.
    pub fn parse(s: &str) -> Option<Self> {
        Self::BOTH.into_iter().find(|c| c.as_str() == s)
    }

    /// Words for people.
    pub fn label(self) -> &'static str {
        match self {
            Self::WithFeedback => "with feedback",
            Self::WithoutFeedback => "without feedback",
        }
    }

    /// True with feedback.
    pub fn shows_feedback(self) -> bool {
        self == Self::WithFeedback
    }

    /// The other condition.
    pub fn other(self) -> Self {
        match self {
            Self::WithFeedback => Self::WithoutFeedback,
            Self::WithoutFeedback => Self::WithFeedback,
        }
    }

    /// The condition of `feedback` (true: with feedback).
    pub fn of_feedback(feedback: bool) -> Self {
        if feedback {
            Self::WithFeedback
        } else {
            Self::WithoutFeedback
        }
    }

    /// The counterbalanced order for the participant created `ordinal`-th (0-based): the
    /// 1st, 3rd, ... start with feedback, the 2nd, 4th, ... without (the bench's sessions and
    /// the simulated study alike).
    pub fn counterbalanced_order(ordinal: usize) -> [Self; 2] {
        if ordinal.is_multiple_of(2) {
            [Self::WithFeedback, Self::WithoutFeedback]
        } else {
            [Self::WithoutFeedback, Self::WithFeedback]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Condition;

    #[test]
    fn counterbalancing_alternates_and_ids_round_trip() {
        assert_eq!(Condition::counterbalanced_order(0)[0], Condition::WithFeedback);
        assert_eq!(Condition::counterbalanced_order(1)[0], Condition::WithoutFeedback);
        assert_eq!(
            Condition::counterbalanced_order(4),
            Condition::counterbalanced_order(0)
        );
        for c in Condition::BOTH {
            assert_eq!(Condition::parse(c.as_str()), Some(c));
            assert_eq!(Condition::of_feedback(c.shows_feedback()), c);
            let json = serde_json::to_string(&c).expect("json");
            assert_eq!(json, format!("\"{}\"", c.as_str()));
            assert_eq!(c.other().other(), c);
        }
        assert_eq!(Condition::parse("with feedback"), None);
    }
}

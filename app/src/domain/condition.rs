//! The study's two conditions and their counterbalanced order.

/// The study's two conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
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

    /// The counterbalanced order for the participant created `ordinal`-th (0-based): the
    /// 1st, 3rd, ... start with feedback, the 2nd, 4th, ... without (as `fabco study` does).
    pub fn counterbalanced_order(ordinal: usize) -> [Self; 2] {
        if ordinal.is_multiple_of(2) {
            [Self::WithFeedback, Self::WithoutFeedback]
        } else {
            [Self::WithoutFeedback, Self::WithFeedback]
        }
    }
}

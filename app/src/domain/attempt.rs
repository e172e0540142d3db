//! One demonstration attempt: what became of it and why its recording stopped.

/// What became of an attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttemptStatus {
    /// Accepted by the demonstrator: one of the session's demonstrations.
    Accepted,
    /// The demonstrator chose to redo it (kept, never used for learning).
    Redone,
    /// Motion capture lost too much; it had to be redone.
    Rejected,
}

impl AttemptStatus {
    /// The stable id (store, exports).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Accepted => "accepted",
            Self::Redone => "redone",
            Self::Rejected => "rejected",
        }
    }

    /// Parse an id.
    pub fn parse(s: &str) -> Option<Self> {
        [Self::Accepted, Self::Redone, Self::Rejected]
            .into_iter()
            .find(|v| v.as_str() == s)
    }
}

/// Why recording stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The insertion monitor saw the pipette inserted.
    Inserted,
    /// The time limit was reached.
    TimeLimit,
    /// The demonstrator stopped it (button or space bar).
    Manual,
    /// The source ended the take (a synthetic demonstrator finished its motion).
    SourceEnded,
}

impl StopReason {
    /// The stable id (store, exports).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Inserted => "inserted",
            Self::TimeLimit => "time_limit",
            Self::Manual => "manual",
            Self::SourceEnded => "source_ended",
        }
    }

    /// Every reason.
    pub const ALL: [Self; 4] = [Self::Inserted, Self::TimeLimit, Self::Manual, Self::SourceEnded];

    /// Parse an id.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.as_str() == s)
    }

    /// Words for people.
    pub fn label(self) -> &'static str {
        match self {
            Self::Inserted => "pipette inserted",
            Self::TimeLimit => "time limit reached",
            Self::Manual => "stopped by the demonstrator",
            Self::SourceEnded => "the take ended",
        }
    }
}

//! Which bench a session was recorded on: the arm (kind and address) and the tracker behind
//! the demonstrations.

use fabco_hw::{BenchConfig, RobotKind};

/// The kind of bench a session ran on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BenchKind {
    /// The built-in simulated bench.
    Simulated,
    /// A UR5e (or its digital twin) over RTDE.
    Ur5e,
    /// Demonstrations imported from a dataset (no bench of ours recorded them).
    Imported,
}

impl BenchKind {
    /// Every kind.
    pub const ALL: [Self; 3] = [Self::Simulated, Self::Ur5e, Self::Imported];

    /// The stable id (store, exports).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Simulated => "simulated",
            Self::Ur5e => "ur5e",
            Self::Imported => "imported",
        }
    }

    /// Parse an id.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

/// The bench of a session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BenchIdentity {
    /// Its kind.
    pub kind: BenchKind,
    /// The arm's controller address (`host:rtde_port`) for a real arm.
    pub arm_address: Option<String>,
    /// The tracker behind the demonstrations ("simulated motion capture", "motion capture
    /// (NatNet 10.0.0.5:1510)", ...). `None` for sessions stored before the bench was
    /// recorded (store schema < 5): their kind then says "simulated" whatever the arm was.
    pub tracker: Option<String>,
}

impl BenchIdentity {
    /// The bench `bench` names, with demonstrations from the tracker `tracker`.
    pub fn of(bench: &BenchConfig, tracker: &str) -> Self {
        let (kind, arm_address) = match bench.robot.kind {
            RobotKind::Simulated => (BenchKind::Simulated, None),
            RobotKind::Ur5e => (
                BenchKind::Ur5e,
                Some(format!(
                    "{}:{}",
                    bench.robot.ur5e.host, bench.robot.ur5e.rtde_port
                )),
            ),
        };
        Self {
            kind,
            arm_address,
            tracker: Some(tracker.to_owned()),
        }
    }

    /// Demonstrations that came from elsewhere (a dataset), named by `source`.
    pub fn imported(source: &str) -> Self {
        Self {
            kind: BenchKind::Imported,
            arm_address: None,
            tracker: Some(source.to_owned()),
        }
    }

    /// The simulated bench with its simulated motion capture.
    pub fn simulated() -> Self {
        Self {
            kind: BenchKind::Simulated,
            arm_address: None,
            tracker: Some("simulated motion capture".to_owned()),
        }
    }

    /// Words for people.
    pub fn label(&self) -> String {
        let arm = match (&self.kind, &self.arm_address) {
            (BenchKind::Ur5e, Some(a)) => fabco_hw::ur::UrArm::name_at(a),
            (k, _) => k.as_str().to_owned(),
        };
        match &self.tracker {
            Some(t) => format!("{arm}, {t}"),
            None => format!("{arm} (recorded before benches were stored)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ur5e_bench_is_named_with_its_address() {
        let mut bench = BenchConfig::default_sim();
        assert_eq!(BenchIdentity::of(&bench, "x").kind, BenchKind::Simulated);
        bench.robot.kind = RobotKind::Ur5e;
        bench.robot.ur5e.host = "10.0.0.2".into();
        let id = BenchIdentity::of(&bench, "motion capture (NatNet)");
        assert_eq!(id.kind, BenchKind::Ur5e);
        assert_eq!(id.arm_address.as_deref(), Some("10.0.0.2:30004"));
        assert_eq!(id.label(), "UR5e at 10.0.0.2:30004, motion capture (NatNet)");
        for k in BenchKind::ALL {
            assert_eq!(BenchKind::parse(k.as_str()), Some(k));
        }
    }
}

//! An accepted demonstration played back on the bench's arm (the simulator, or the UR5e
//! behind the operator's go): the IDM's actions of its transitions from its first pose, on a
//! named thread; the window shows how far the arm stayed from the demonstration.

use std::sync::Arc;

use anyhow::{Result, bail};
use fabco_hw::{BenchConfig, Pose, Twist, open_bench};
use fabco_learning::{Replay, Unattended, replay_on_arm};

use super::arm_run::ArmRun;
use super::operator::{GateContext, OperatorPanel};
use crate::store::StoredDemonstration;

/// Which actions are played.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplayActions {
    /// The IDM's labels stored with the demonstration (what a policy learns from).
    Idm,
    /// The demonstrated velocity (finite differences), when no label was stored.
    FiniteDifference,
}

/// A replay running (or done).
#[derive(Debug)]
pub struct ReplayRun {
    run: ArmRun<Replay>,
    /// The demonstration's store id.
    pub demonstration_id: i64,
    /// Which actions are played.
    pub actions: ReplayActions,
}

/// What a replay plays: the demonstration's poses and one action per transition.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedMotion {
    /// Interface poses, workspace frame (m, rad).
    pub poses: Vec<[f64; 6]>,
    /// Twists, one per transition.
    pub actions: Vec<[f64; 6]>,
    /// Where the twists come from.
    pub kind: ReplayActions,
}

/// The poses and the actions of a stored demonstration (IDM labels when every transition has
/// one, else finite differences over the control period).
pub fn motion_of(demo: &StoredDemonstration, control_period_secs: f64) -> Result<RecordedMotion> {
    let poses: Vec<[f64; 6]> = demo.steps.iter().map(|s| s.interface).collect();
    if poses.len() < 2 {
        bail!("demonstration {} has fewer than two steps", demo.row.id);
    }
    let labels: Option<Vec<[f64; 6]>> = demo.steps[..poses.len() - 1]
        .iter()
        .map(|s| s.idm_action)
        .collect();
    Ok(match labels {
        Some(actions) => RecordedMotion {
            poses,
            actions,
            kind: ReplayActions::Idm,
        },
        None => {
            let pose: Vec<Pose> = poses.iter().map(Pose::from_pose6).collect::<Result<_, _>>()?;
            let a = pose
                .windows(2)
                .map(|w| Twist::between(&w[0], &w[1], control_period_secs).to_array())
                .collect();
            RecordedMotion {
                poses,
                actions: a,
                kind: ReplayActions::FiniteDifference,
            }
        }
    })
}

impl ReplayRun {
    /// Start replaying `demo` on the arm `bench` names.
    pub fn spawn(
        bench: BenchConfig,
        demo: &StoredDemonstration,
        operator: Arc<OperatorPanel>,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<Self> {
        let RecordedMotion { poses, actions, kind } = motion_of(demo, bench.arm.control_period_secs)?;
        let id = demo.row.id;
        let run = ArmRun::spawn("fabco-replay", repaint, move |ctx| {
            ctx.stage(format!("opening the arm for demonstration {id}"));
            let mut arm = open_bench(&bench)?;
            Ok(if !bench.robot.capabilities().needs_operator_go {
                replay_on_arm(&mut arm, &poses, &actions, &mut Unattended)?
            } else {
                let mut gate = operator.gate(ctx, format!("replay of demonstration {id}"));
                replay_on_arm(&mut arm, &poses, &actions, &mut gate)?
            })
        })?;
        Ok(Self {
            run,
            demonstration_id: id,
            actions: kind,
        })
    }

    /// Take what arrived.
    pub fn poll(&mut self) {
        self.run.poll();
    }

    /// True until it ended.
    pub fn is_running(&self) -> bool {
        self.run.is_running()
    }

    /// Ask it to end.
    pub fn cancel(&self) {
        self.run.cancel();
    }

    /// How it ended.
    pub fn result(&self) -> Option<&Result<Replay, String>> {
        self.run.result.as_ref()
    }

    /// One line for the window.
    pub fn summary(&self) -> String {
        let what = match self.actions {
            ReplayActions::Idm => "the IDM's actions",
            ReplayActions::FiniteDifference => "the demonstrated velocity",
        };
        match &self.run.result {
            None => self.run.stage.clone(),
            Some(Err(e)) => format!("replay of demonstration {} failed: {e}", self.demonstration_id),
            Some(Ok(r)) if r.stopped && r.tcp.len() <= 1 => {
                format!("replay of demonstration {} not run", self.demonstration_id)
            }
            Some(Ok(r)) => format!(
                "demonstration {} replayed with {what}: {} step(s){}, at most {:.1} mm from the demonstration, {:.1} mm at the end, {} step(s) limited by the safety layer",
                self.demonstration_id,
                r.tcp.len().saturating_sub(1),
                if r.stopped {
                    " (stopped by the operator)"
                } else {
                    ""
                },
                r.max_deviation_m * 1000.0,
                r.end_deviation_m * 1000.0,
                r.limited_steps
            ),
        }
    }
}

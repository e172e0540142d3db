//! The Calibrate step on a thread: the arm carries the gripped pipette to the calibration
//! poses (behind the operator's go on a real arm), the motion capture reads the pipette body in
//! Motive's frame at each, and the rigid fit maps Motive's frame to the robot base.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};

use anyhow::{Context, Result};
use fabco_hw::calibration::{RigidFit, calibration_poses, collect_pairs, fit_rigid};
use fabco_hw::natnet::NatNetClient;
use fabco_hw::{BenchConfig, GraspOffset, RobotKind, TaskScene, TaskStart, open_bench};
use fabco_learning::TrialGate;
use glam::DVec3;

use super::operator::{GateContext, OperatorPanel};

/// Frames averaged at each pose.
pub const FRAMES_PER_POSE: usize = 20;
/// The marker points must spread at least this far across their line, metres.
pub const MIN_SPREAD_M: f64 = 0.02;

enum Event {
    Stage(String),
    Done(Result<RigidFit, String>),
}

struct Ctx {
    tx: Sender<Event>,
    cancel: Arc<AtomicBool>,
    repaint: Arc<dyn Fn() + Send + Sync>,
}

impl GateContext for Ctx {
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    fn stage(&self, text: String) {
        let _ = self.tx.send(Event::Stage(text));
        (self.repaint)();
    }
}

/// A calibration running (or done).
pub struct CalibrationRun {
    rx: Receiver<Event>,
    cancel: Arc<AtomicBool>,
    /// What it does now.
    pub stage: String,
    /// The fit (not yet checked against the bound), or why there is none.
    pub result: Option<Result<RigidFit, String>>,
}

impl std::fmt::Debug for CalibrationRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CalibrationRun")
            .field("stage", &self.stage)
            .finish_non_exhaustive()
    }
}

fn run(bench: &BenchConfig, ctx: &Ctx, operator: &OperatorPanel) -> Result<RigidFit> {
    ctx.stage("connecting to the arm and the motion capture".into());
    let mut arm = open_bench(bench)?;
    let mut tracker = NatNetClient::connect(bench)?;
    let scene = TaskScene::new(bench);
    let poses = calibration_poses(bench, 0.3);
    let centre = DVec3::from_array(bench.workspace.centre_in_base_m);
    let marker = |tcp: &fabco_hw::Pose| scene.pipette_pose(tcp, &GraspOffset::NOMINAL).position_m + centre;
    let mut gate = operator.gate(ctx, "calibration".into());
    let real = bench.robot.kind == RobotKind::Ur5e;
    if real
        && !gate.confirm(
            0,
            1,
            &TaskStart {
                pose: poses[0],
                grasp: GraspOffset::NOMINAL,
            },
        )
    {
        anyhow::bail!("calibration not started");
    }
    let pipette = tracker.body_ids()[1];
    let total = poses.len();
    let pairs = collect_pairs(
        &mut arm,
        &mut tracker,
        pipette,
        &poses,
        FRAMES_PER_POSE,
        &marker,
        &mut |i| {
            ctx.stage(format!("pose {} of {total}", i + 1));
            let stop = ctx.cancelled() || (real && gate.stop_requested());
            !stop
        },
    )?;
    drop(gate);
    if pairs.len() < total {
        anyhow::bail!("stopped after {} of {total} poses", pairs.len());
    }
    Ok(fit_rigid(&pairs, MIN_SPREAD_M)?)
}

impl CalibrationRun {
    /// Start calibrating with the arm and the tracker `bench` names.
    pub fn spawn(
        bench: BenchConfig,
        operator: Arc<OperatorPanel>,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<Self> {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let ctx = Ctx {
            tx,
            cancel: Arc::clone(&cancel),
            repaint: Arc::new(repaint),
        };
        std::thread::Builder::new()
            .name("fabco-calibration".into())
            .spawn(move || {
                let result = run(&bench, &ctx, &operator).map_err(|e| format!("{e:#}"));
                let _ = ctx.tx.send(Event::Done(result));
                (ctx.repaint)();
            })
            .context("starting the calibration thread")?;
        Ok(Self {
            rx,
            cancel,
            stage: "starting".into(),
            result: None,
        })
    }

    /// Take what arrived.
    pub fn poll(&mut self) {
        while let Ok(e) = self.rx.try_recv() {
            match e {
                Event::Stage(s) => self.stage = s,
                Event::Done(r) => self.result = Some(r),
            }
        }
    }

    /// True until it ended.
    pub fn is_running(&self) -> bool {
        self.result.is_none()
    }

    /// Ask it to stop before the next pose.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

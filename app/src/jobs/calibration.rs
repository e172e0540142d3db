//! The Calibrate step on a thread: the arm carries the gripped pipette to the calibration
//! poses (behind the operator's go on a real arm), the motion capture reads the pipette body in
//! Motive's frame at each, and the rigid fit maps Motive's frame to the robot base.

use std::sync::Arc;

use anyhow::Result;
use fabco_hw::calibration::{RigidFit, calibration_poses, collect_pairs, fit_rigid};
use fabco_hw::natnet::NatNetClient;
use fabco_hw::{BenchConfig, GraspOffset, TaskScene, TaskStart, open_bench};
use fabco_learning::TrialGate;
use glam::DVec3;

use super::arm_run::{ArmRun, RunContext};
use super::operator::{GateContext, OperatorPanel};

/// Frames averaged at each pose.
pub const FRAMES_PER_POSE: usize = 20;
/// The marker points must spread at least this far across their line, metres.
pub const MIN_SPREAD_M: f64 = 0.02;

/// A calibration running (or done): the fit (not yet checked against the bound), or why
/// there is none.
pub type CalibrationRun = ArmRun<RigidFit>;

fn run(bench: &BenchConfig, ctx: &RunContext<RigidFit>, operator: &OperatorPanel) -> Result<RigidFit> {
    ctx.stage("connecting to the arm and the motion capture".into());
    let mut arm = open_bench(bench)?;
    let mut tracker = NatNetClient::connect(bench)?;
    let scene = TaskScene::new(bench);
    let poses = calibration_poses(bench, 0.3);
    let centre = DVec3::from_array(bench.workspace.centre_in_base_m);
    let marker = |tcp: &fabco_hw::Pose| scene.pipette_pose(tcp, &GraspOffset::NOMINAL).position_m + centre;
    let mut gate = operator.gate(ctx, "calibration".into());
    let real = bench.robot.capabilities().needs_operator_go;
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

/// Start calibrating with the arm and the tracker `bench` names.
pub fn spawn(
    bench: BenchConfig,
    operator: Arc<OperatorPanel>,
    repaint: impl Fn() + Send + Sync + 'static,
) -> Result<CalibrationRun> {
    ArmRun::spawn("fabco-calibration", repaint, move |ctx| {
        run(&bench, ctx, &operator)
    })
}

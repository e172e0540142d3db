//! Policy evaluation on the simulated bench: rollouts from a fixed set of randomised starts
//! (the same set for every method, so comparisons are paired), every command through the
//! same [`fabco_hw::SafeArm`] as everything else, success decided by the task scene.
//!
//! On the simulator all trials of a policy run in lockstep so that the policy sees one batch
//! per control step ([`evaluate_policy`]). On a real arm (or its twin) the trials run one after
//! the other on the one arm, each started only when the operator's [`TrialGate`] says so and
//! stopped when it asks ([`evaluate_policy_on_arm`]); [`evaluate_policy_on_bench`] picks by the
//! bench configuration.

use fabco_hw::sim::PoseNoise;
use fabco_hw::{
    BenchConfig, Outcome, Pose, Pose6, RobotArm, RobotKind, TaskScene, TaskStart, Twist, open_bench,
    sim_bench,
};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::policy::{Policy, STATE_DIM};

/// How far an evaluation of one policy is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvalProgress {
    /// Trials that have ended.
    pub trials_done: usize,
    /// Trials in all.
    pub trials: usize,
    /// Control step of the trial(s) running.
    pub step: usize,
    /// Steps a trial may take.
    pub steps: usize,
}

impl EvalProgress {
    /// Fraction of the whole evaluation of the policy, 0..1.
    pub fn fraction(&self) -> f32 {
        let running =
            (self.trials - self.trials_done).min(1) as f64 * self.step as f64 / self.steps.max(1) as f64;
        ((self.trials_done as f64 + running) / self.trials.max(1) as f64).min(1.0) as f32
    }
}

/// `n` random starts from `seed` (use the same for every method).
pub fn trial_starts(scene: &TaskScene, n: usize, seed: u64) -> Vec<TaskStart> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..n).map(|_| scene.random_start(&mut rng)).collect()
}

/// One rollout, kept whole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rollout {
    /// Index into the start set.
    pub trial: usize,
    /// TCP pose per step (6-D, m / rad), the start included.
    pub tcp: Vec<Pose6>,
    /// Pipette-tip pose per step as observed.
    pub pipette: Vec<Pose6>,
    /// What the policy asked for at each step.
    pub requested: Vec<[f64; 6]>,
    /// What the safety layer sent.
    pub sent: Vec<[f64; 6]>,
    /// How it ended.
    pub outcome: Outcome,
}

/// Roll `policy` out from each start.
pub fn evaluate_policy(
    policy: &Policy,
    bench: &BenchConfig,
    starts: &[TaskStart],
    seed: u64,
) -> LearningResult<Vec<Rollout>> {
    evaluate_policy_observed(policy, bench, starts, seed, &mut |_| {})
}

/// [`evaluate_policy`], telling `on_step` after every control step how far it is.
pub fn evaluate_policy_observed(
    policy: &Policy,
    bench: &BenchConfig,
    starts: &[TaskStart],
    seed: u64,
    on_step: &mut dyn FnMut(EvalProgress),
) -> LearningResult<Vec<Rollout>> {
    let scene = TaskScene::new(bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let noise = PoseNoise::new(&bench.mocap)?;
    let observe = |tcp: &Pose, start: &TaskStart, rng: &mut rand::rngs::StdRng| {
        noise.apply(&scene.pipette_pose(tcp, &start.grasp), rng)
    };
    struct Trial {
        arm: fabco_hw::SafeArm<fabco_hw::SimArm>,
        monitor: fabco_hw::InsertionMonitor,
        rollout: Rollout,
        done: bool,
    }
    let mut trials = Vec::with_capacity(starts.len());
    for (i, start) in starts.iter().enumerate() {
        let mut arm = sim_bench(bench)?;
        arm.move_to(&start.pose)?;
        let tcp = arm.tcp_pose()?;
        let pipette = observe(&tcp, start, &mut rng);
        trials.push(Trial {
            arm,
            monitor: scene.monitor(),
            rollout: Rollout {
                trial: i,
                tcp: vec![tcp.to_pose6()],
                pipette: vec![pipette.to_pose6()],
                requested: Vec::new(),
                sent: Vec::new(),
                outcome: Outcome::Timeout { max_depth_m: 0.0 },
            },
            done: false,
        });
    }
    for step in 0..bench.task.episode_steps {
        let active: Vec<usize> = (0..trials.len()).filter(|&i| !trials[i].done).collect();
        on_step(EvalProgress {
            trials_done: trials.len() - active.len(),
            trials: trials.len(),
            step,
            steps: bench.task.episode_steps,
        });
        if active.is_empty() {
            break;
        }
        let states: Vec<[f64; STATE_DIM]> = active
            .iter()
            .map(|&i| {
                let r = &trials[i].rollout;
                let mut s = [0.0; STATE_DIM];
                s[..6].copy_from_slice(r.tcp.last().expect("has the start"));
                s[6..].copy_from_slice(r.pipette.last().expect("has the start"));
                s
            })
            .collect();
        let actions = policy.act(&states)?;
        for (&i, a) in active.iter().zip(&actions) {
            let t = &mut trials[i];
            t.rollout.requested.push(*a);
            let sent = match t.arm.send_twist(Twist::from_array(*a)) {
                Ok(s) => s,
                Err(e) => {
                    // The safety layer stopped the arm (a non-finite command): a failed trial
                    // with its own reason.
                    log::warn!("trial {i}: {e}");
                    t.rollout.outcome = Outcome::SafetyStop {
                        step: t.rollout.sent.len(),
                    };
                    t.done = true;
                    continue;
                }
            };
            t.rollout.sent.push(sent.to_array());
            t.arm.step()?;
            let tcp = t.arm.tcp_pose()?;
            let pipette = observe(&tcp, &starts[i], &mut rng);
            t.rollout.tcp.push(tcp.to_pose6());
            t.rollout.pipette.push(pipette.to_pose6());
            // The success test uses the true pipette pose, not the observed one.
            let truth = scene.pipette_pose(&tcp, &starts[i].grasp);
            if let Some(o) = t.monitor.update(&truth) {
                t.rollout.outcome = o.clone();
                t.done = true;
                t.arm.stop()?;
            }
        }
    }
    for t in &mut trials {
        if !t.done
            && let Some(o) = t.monitor.outcome()
        {
            t.rollout.outcome = o.clone();
        }
        fabco_hw::unwrap_angles(&mut t.rollout.tcp);
        fabco_hw::unwrap_angles(&mut t.rollout.pipette);
    }
    Ok(trials.into_iter().map(|t| t.rollout).collect())
}

/// The operator of a real arm: confirms each trial before it starts, may stop one at any time.
pub trait TrialGate {
    /// Whether to run trial `trial` (of `total`) from `start`; `false` ends the evaluation.
    fn confirm(&mut self, trial: usize, total: usize, start: &TaskStart) -> bool;
    /// Polled every control step: `true` stops the running trial (the arm is stopped and the
    /// trial counts as a safety stop) and ends the evaluation.
    fn stop_requested(&mut self) -> bool;
}

/// A gate that runs every trial: for the twin and tests, never for a robot with people near it.
#[derive(Debug, Default, Clone, Copy)]
pub struct Unattended;

impl TrialGate for Unattended {
    fn confirm(&mut self, _trial: usize, _total: usize, _start: &TaskStart) -> bool {
        true
    }

    fn stop_requested(&mut self) -> bool {
        false
    }
}

/// Roll `policy` out on one arm, trial after trial, each behind the operator's gate. Returns
/// the trials that ran (fewer than `starts` when the operator ended the evaluation).
pub fn evaluate_policy_on_arm<A: RobotArm>(
    policy: &Policy,
    bench: &BenchConfig,
    arm: &mut A,
    starts: &[TaskStart],
    seed: u64,
    gate: &mut dyn TrialGate,
    on_step: &mut dyn FnMut(EvalProgress),
) -> LearningResult<Vec<Rollout>> {
    let scene = TaskScene::new(bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let noise = PoseNoise::new(&bench.mocap)?;
    let mut rollouts = Vec::with_capacity(starts.len());
    for (i, start) in starts.iter().enumerate() {
        if !gate.confirm(i, starts.len(), start) {
            break;
        }
        arm.move_to(&start.pose)?;
        let tcp = arm.tcp_pose()?;
        let observe = |tcp: &Pose, rng: &mut rand::rngs::StdRng| {
            noise.apply(&scene.pipette_pose(tcp, &start.grasp), rng)
        };
        let mut rollout = Rollout {
            trial: i,
            tcp: vec![tcp.to_pose6()],
            pipette: vec![observe(&tcp, &mut rng).to_pose6()],
            requested: Vec::new(),
            sent: Vec::new(),
            outcome: Outcome::Timeout { max_depth_m: 0.0 },
        };
        let mut monitor = scene.monitor();
        let mut stopped = false;
        for step in 0..bench.task.episode_steps {
            on_step(EvalProgress {
                trials_done: i,
                trials: starts.len(),
                step,
                steps: bench.task.episode_steps,
            });
            if gate.stop_requested() {
                arm.stop()?;
                rollout.outcome = Outcome::SafetyStop { step };
                stopped = true;
                break;
            }
            let mut state = [0.0; STATE_DIM];
            state[..6].copy_from_slice(rollout.tcp.last().expect("has the start"));
            state[6..].copy_from_slice(rollout.pipette.last().expect("has the start"));
            let action = policy.act(&[state])?[0];
            rollout.requested.push(action);
            let sent = match arm.send_twist(Twist::from_array(action)) {
                Ok(s) => s,
                Err(fabco_hw::HwError::NonFinite { .. }) => {
                    rollout.outcome = Outcome::SafetyStop { step };
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            rollout.sent.push(sent.to_array());
            arm.step()?;
            let tcp = arm.tcp_pose()?;
            rollout.tcp.push(tcp.to_pose6());
            rollout.pipette.push(observe(&tcp, &mut rng).to_pose6());
            if let Some(o) = monitor.update(&scene.pipette_pose(&tcp, &start.grasp)) {
                rollout.outcome = o.clone();
                arm.stop()?;
                break;
            }
        }
        if matches!(rollout.outcome, Outcome::Timeout { .. })
            && let Some(o) = monitor.outcome()
        {
            rollout.outcome = o.clone();
        }
        arm.stop()?;
        fabco_hw::unwrap_angles(&mut rollout.tcp);
        fabco_hw::unwrap_angles(&mut rollout.pipette);
        rollouts.push(rollout);
        if stopped {
            break;
        }
    }
    Ok(rollouts)
}

/// Roll `policy` out on the arm the bench configuration names: the simulator in lockstep, a
/// UR5e (or its twin) trial by trial behind `gate`. A real arm without a gate is refused.
pub fn evaluate_policy_on_bench<'g>(
    policy: &Policy,
    bench: &BenchConfig,
    starts: &[TaskStart],
    seed: u64,
    gate: Option<&mut (dyn TrialGate + 'g)>,
    on_step: &mut dyn FnMut(EvalProgress),
) -> LearningResult<Vec<Rollout>> {
    match (bench.robot.kind, gate) {
        (RobotKind::Simulated, _) => evaluate_policy_observed(policy, bench, starts, seed, on_step),
        (RobotKind::Ur5e, Some(gate)) => {
            let mut arm = open_bench(bench)?;
            evaluate_policy_on_arm(policy, bench, &mut arm, starts, seed, gate, on_step)
        }
        (RobotKind::Ur5e, None) => Err(LearningError::InvalidSetting {
            field: "robot.kind".into(),
            reason: "rollouts on the UR5e need an operator to confirm each trial (`fabco study` asks on the \
                     terminal)"
                .into(),
        }),
    }
}

/// A recorded motion played back on an arm: where the arm went against where it was asked.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// TCP pose after each step (the start included), 6-D, m / rad.
    pub tcp: Vec<Pose6>,
    /// Largest distance of the arm from the recorded pose of the same step, metres.
    pub max_deviation_m: f64,
    /// Distance at the last step, metres.
    pub end_deviation_m: f64,
    /// Steps the safety layer scaled down.
    pub limited_steps: usize,
    /// True when the operator stopped it (or declined to start it: then no step ran).
    pub stopped: bool,
}

/// Play `actions` (one twist per transition of `poses`) on `arm` from `poses[0]`, behind the
/// operator's gate, and measure how far the arm stays from `poses`.
pub fn replay_on_arm<A: RobotArm>(
    arm: &mut fabco_hw::SafeArm<A>,
    poses: &[Pose6],
    actions: &[[f64; 6]],
    gate: &mut dyn TrialGate,
) -> LearningResult<Replay> {
    if poses.len() != actions.len() + 1 {
        return Err(LearningError::InvalidSetting {
            field: "replay".into(),
            reason: format!(
                "{} poses need {} actions, got {}",
                poses.len(),
                poses.len().saturating_sub(1),
                actions.len()
            ),
        });
    }
    let targets: Vec<Pose> = poses.iter().map(Pose::from_pose6).collect::<Result<_, _>>()?;
    let mut out = Replay {
        tcp: Vec::new(),
        max_deviation_m: 0.0,
        end_deviation_m: 0.0,
        limited_steps: 0,
        stopped: false,
    };
    let Some(start) = targets.first() else {
        return Ok(out);
    };
    let start_task = TaskStart {
        pose: *start,
        grasp: fabco_hw::GraspOffset::NOMINAL,
    };
    if !gate.confirm(0, 1, &start_task) {
        out.stopped = true;
        return Ok(out);
    }
    arm.move_to(start)?;
    out.tcp.push(arm.tcp_pose()?.to_pose6());
    for (t, a) in actions.iter().enumerate() {
        if gate.stop_requested() {
            out.stopped = true;
            break;
        }
        arm.send_twist(Twist::from_array(*a))?;
        let r = arm.last_report();
        if r.speed_clamped || r.linear_scale < 1.0 || r.angular_scale < 1.0 {
            out.limited_steps += 1;
        }
        arm.step()?;
        let tcp = arm.tcp_pose()?;
        let d = tcp.distance_m(&targets[t + 1]);
        out.max_deviation_m = out.max_deviation_m.max(d);
        out.end_deviation_m = d;
        out.tcp.push(tcp.to_pose6());
    }
    arm.stop()?;
    fabco_hw::unwrap_angles(&mut out.tcp);
    Ok(out)
}

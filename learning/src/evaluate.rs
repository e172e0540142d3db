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
    BenchConfig, Outcome, Pose, Pose6, RobotArm, TaskScene, TaskStart, Twist, open_bench, sim_bench,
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
    let mut trials = Vec::with_capacity(starts.len());
    for (i, start) in starts.iter().enumerate() {
        let mut arm = sim_bench(bench)?;
        let trial = Trial::begin(&mut arm, i, start, &scene, &noise, &mut rng)?;
        trials.push((arm, trial));
    }
    for step in 0..bench.task.episode_steps {
        let active: Vec<usize> = (0..trials.len()).filter(|&i| !trials[i].1.done).collect();
        on_step(EvalProgress {
            trials_done: trials.len() - active.len(),
            trials: trials.len(),
            step,
            steps: bench.task.episode_steps,
        });
        if active.is_empty() {
            break;
        }
        let states: Vec<[f64; STATE_DIM]> = active.iter().map(|&i| trials[i].1.state()).collect();
        let actions = policy.act(&states)?;
        for (&i, a) in active.iter().zip(&actions) {
            let (arm, trial) = &mut trials[i];
            trial.advance(arm, *a, &starts[i], &scene, &noise, &mut rng)?;
        }
    }
    Ok(trials.into_iter().map(|(_, t)| t.finish()).collect())
}

/// One rollout under way: what it recorded so far, and the monitor that decides it.
struct Trial {
    rollout: Rollout,
    monitor: fabco_hw::InsertionMonitor,
    done: bool,
}

impl Trial {
    /// Move the arm to `start` and take the first observation.
    fn begin(
        arm: &mut impl RobotArm,
        trial: usize,
        start: &TaskStart,
        scene: &TaskScene,
        noise: &PoseNoise,
        rng: &mut rand::rngs::StdRng,
    ) -> LearningResult<Self> {
        arm.move_to(&start.pose)?;
        let tcp = arm.tcp_pose()?;
        let pipette = noise.apply(&scene.pipette_pose(&tcp, &start.grasp), rng);
        Ok(Self {
            rollout: Rollout {
                trial,
                tcp: vec![tcp.to_pose6()],
                pipette: vec![pipette.to_pose6()],
                requested: Vec::new(),
                sent: Vec::new(),
                outcome: Outcome::Timeout { max_depth_m: 0.0 },
            },
            monitor: scene.monitor(),
            done: false,
        })
    }

    /// The policy's input: the newest TCP and observed pipette poses.
    fn state(&self) -> [f64; STATE_DIM] {
        let mut s = [0.0; STATE_DIM];
        s[..6].copy_from_slice(self.rollout.tcp.last().expect("has the start"));
        s[6..].copy_from_slice(self.rollout.pipette.last().expect("has the start"));
        s
    }

    /// One control step with `action`. A non-finite command (the safety layer stops the arm)
    /// ends the trial with its own reason; an outcome of the monitor ends it and stops the arm.
    fn advance(
        &mut self,
        arm: &mut impl RobotArm,
        action: [f64; 6],
        start: &TaskStart,
        scene: &TaskScene,
        noise: &PoseNoise,
        rng: &mut rand::rngs::StdRng,
    ) -> LearningResult<()> {
        let r = &mut self.rollout;
        r.requested.push(action);
        let sent = match arm.send_twist(Twist::from_array(action)) {
            Ok(s) => s,
            Err(e @ fabco_hw::HwError::NonFinite { .. }) => {
                log::warn!("trial {}: {e}", r.trial);
                r.outcome = Outcome::SafetyStop { step: r.sent.len() };
                self.done = true;
                return Ok(());
            }
            Err(e) => return Err(e.into()),
        };
        r.sent.push(sent.to_array());
        arm.step()?;
        let tcp = arm.tcp_pose()?;
        // The success test uses the true pipette pose, not the observed one.
        let truth = scene.pipette_pose(&tcp, &start.grasp);
        r.tcp.push(tcp.to_pose6());
        r.pipette.push(noise.apply(&truth, rng).to_pose6());
        if let Some(o) = self.monitor.update(&truth) {
            r.outcome = o.clone();
            self.done = true;
            arm.stop()?;
        }
        Ok(())
    }

    /// The rollout: a trial still running at the end takes the monitor's verdict.
    fn finish(mut self) -> Rollout {
        if !self.done
            && let Some(o) = self.monitor.outcome()
        {
            self.rollout.outcome = o.clone();
        }
        fabco_hw::unwrap_angles(&mut self.rollout.tcp);
        fabco_hw::unwrap_angles(&mut self.rollout.pipette);
        self.rollout
    }
}

/// The operator of a real arm: confirms each trial before it starts, may stop one at any time.
pub trait TrialGate {
    /// Whether to run trial `trial` (of `total`) from `start`; `false` ends the evaluation.
    fn confirm(&mut self, trial: usize, total: usize, start: &TaskStart) -> bool;
    /// Polled every control step: `true` stops the running trial (the arm is stopped and the
    /// trial counts as a safety stop) and ends the evaluation.
    fn stop_requested(&mut self) -> bool;
    /// Whether random motion (`what`, in words) may start on the arm. The default refuses: a
    /// gate that cannot ask a person never starts it.
    fn confirm_robot_motion(&mut self, _what: &str) -> bool {
        false
    }
}

/// A gate that runs every trial: for the twin and tests, never for a robot with people near it.
#[derive(Debug, Default, Clone, Copy)]
pub struct Unattended;

impl TrialGate for Unattended {
    fn confirm(&mut self, _trial: usize, _total: usize, _start: &TaskStart) -> bool {
        true
    }

    fn confirm_robot_motion(&mut self, _what: &str) -> bool {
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
        let mut trial = Trial::begin(arm, i, start, &scene, &noise, &mut rng)?;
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
                trial.rollout.outcome = Outcome::SafetyStop { step };
                trial.done = true;
                stopped = true;
                break;
            }
            let action = policy.act(&[trial.state()])?[0];
            trial.advance(arm, action, start, &scene, &noise, &mut rng)?;
            if trial.done {
                break;
            }
        }
        arm.stop()?;
        rollouts.push(trial.finish());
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
    let can = bench.robot.capabilities();
    if can.steps_in_lockstep {
        return evaluate_policy_observed(policy, bench, starts, seed, on_step);
    }
    let mut unattended = Unattended;
    let gate: &mut dyn TrialGate = match gate {
        Some(gate) => gate,
        None if can.needs_operator_go => {
            return Err(LearningError::InvalidSetting {
                field: "robot.kind".into(),
                reason: format!(
                    "rollouts on the {} need an operator to confirm each trial (`fabco study` asks on the \
                     terminal)",
                    bench.robot.describe()
                ),
            });
        }
        None => &mut unattended,
    };
    let mut arm = open_bench(bench)?;
    evaluate_policy_on_arm(policy, bench, &mut arm, starts, seed, gate, on_step)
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

//! Policy evaluation on the simulated bench: rollouts from a fixed set of randomised starts
//! (the same set for every method, so comparisons are paired), every command through the
//! same [`fabco_hw::SafeArm`] as everything else, success decided by the task scene.
//!
//! All trials of a policy run in lockstep so that the policy sees one batch per control step.

use fabco_hw::sim::PoseNoise;
use fabco_hw::{BenchConfig, Outcome, Pose, Pose6, RobotArm, TaskScene, TaskStart, Twist, sim_bench};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::error::LearningResult;
use crate::policy::{Policy, STATE_DIM};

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
    for _ in 0..bench.task.episode_steps {
        let active: Vec<usize> = (0..trials.len()).filter(|&i| !trials[i].done).collect();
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

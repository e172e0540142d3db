//! Stage 2: every participant demonstrates with and without feedback (counterbalanced), each
//! take through the simulated motion capture, repeated when tracking rejects it, scored with
//! the IDM/FDM and checked with the insertion monitor.

use fabco_hw::sim::{Participant, capture_take};
use fabco_hw::{BenchConfig, HwError, TaskScene};
use rand::SeedableRng;

use super::super::config::StudyConfig;
use super::super::results::{DemoRecord, RejectedTake, StudyEvent};
use crate::error::LearningResult;
use crate::pipeline::{Scorer, score_demonstration};

/// Record and score every demonstration of the study.
pub fn demonstrations(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    scorer: &Scorer,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<Vec<DemoRecord>> {
    let p = &cfg.preset;
    let scene = TaskScene::new(bench);
    let mut demonstrations = Vec::new();
    for (j, pc) in cfg.participants.iter().enumerate() {
        let mut person = Participant::new(pc.clone(), bench);
        let mut rng = rand::rngs::StdRng::seed_from_u64(cfg.seed ^ (0xD3E0 + j as u64));
        // Counterbalanced: even-numbered participants start with feedback.
        let order = if j % 2 == 0 { [true, false] } else { [false, true] };
        for (session, feedback) in order.into_iter().enumerate() {
            on_event(StudyEvent::Stage(format!(
                "{}: {} demonstrations {} feedback",
                pc.name,
                p.demonstrations_per_condition,
                if feedback { "with" } else { "without" }
            )));
            for index in 1..=p.demonstrations_per_condition {
                let mut rejected = Vec::new();
                let (motion, demo, frames) = loop {
                    let start = scene.random_demonstration_start(&mut rng);
                    let motion = person.demonstrate(&scene, &start, &mut rng);
                    let capture_seed = rand::Rng::random::<u64>(&mut rng);
                    let (frames, captured) = capture_take(&motion, bench, capture_seed)?;
                    match captured {
                        Ok(d) => break (motion, d, frames),
                        Err(HwError::DemonstrationRejected(reason))
                            if rejected.len() + 1 < p.max_attempts =>
                        {
                            on_event(StudyEvent::Rejected {
                                participant: pc.name.clone(),
                                reason: reason.clone(),
                            });
                            rejected.push(RejectedTake { frames, reason });
                        }
                        Err(e) => return Err(e.into()),
                    }
                };
                let report = score_demonstration(scorer, (&demo).into())?;
                if feedback {
                    person.see_feedback(&motion, &demo.time_secs, &report.pose_w, &report.pose_residual());
                } else {
                    person.no_feedback();
                }
                let mean_w = report.mean_w();
                on_event(StudyEvent::Demonstration {
                    participant: pc.name.clone(),
                    feedback,
                    index,
                    mean_w,
                });
                demonstrations.push(DemoRecord {
                    participant: pc.name.clone(),
                    feedback,
                    index,
                    session: session + 1,
                    rejected_attempts: rejected.len(),
                    rejected,
                    frames,
                    insertion_outcome: scene.check_demonstration(&demo.pipette).map(|o| o.kind()),
                    habit_tags: motion.habit_tags(&demo.time_secs),
                    infeasibility_tags: fabco_hw::ArmLimits::of_bench(bench)
                        .tag_poses(&demo.interface, Some(&demo.tracked)),
                    demonstration: demo,
                    feasibility: report,
                    mean_w,
                });
            }
        }
    }
    Ok(demonstrations)
}

//! Stage 2: every participant demonstrates with and without feedback (counterbalanced), each
//! take through the simulated motion capture (the pipeline's `simulated_take`), scored with
//! the IDM/FDM and checked with the insertion monitor.

use fabco_hw::sim::Participant;
use fabco_hw::{BenchConfig, TaskScene};
use rand::SeedableRng;

use super::super::config::StudyConfig;
use super::super::results::{DemoRecord, StudyEvent};
use crate::condition::Condition;
use crate::error::LearningResult;
use crate::pipeline::{Scorer, SimulatedTake, score_demonstration, simulated_take};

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
        for (session, condition) in Condition::counterbalanced_order(j).into_iter().enumerate() {
            on_event(StudyEvent::Stage(format!(
                "{}: {} demonstrations {}",
                pc.name,
                p.demonstrations_per_condition,
                condition.label()
            )));
            for index in 1..=p.demonstrations_per_condition {
                let take = simulated_take(
                    &scene,
                    bench,
                    &mut rng,
                    &mut |start, rng| person.demonstrate(&scene, start, rng),
                    &mut |reason| {
                        on_event(StudyEvent::Rejected {
                            participant: pc.name.clone(),
                            reason: reason.to_owned(),
                        })
                    },
                )?;
                let SimulatedTake {
                    motion,
                    demonstration: demo,
                    frames,
                    rejected,
                } = take;
                let report = score_demonstration(scorer, (&demo).into())?;
                if condition.shows_feedback() {
                    person.see_feedback(&motion, &demo.time_secs, &report.pose_w, &report.pose_residual());
                } else {
                    person.no_feedback();
                }
                let mean_w = report.mean_w();
                on_event(StudyEvent::Demonstration {
                    participant: pc.name.clone(),
                    condition,
                    index,
                    mean_w,
                });
                demonstrations.push(DemoRecord {
                    participant: pc.name.clone(),
                    condition,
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

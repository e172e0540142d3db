//! How well w finds the injected habits: demonstrations of each participant in their
//! with-feedback traits (`best`), each with one habit injected into one phase, recorded through
//! the simulated motion capture and scored; per habit and phase the mean w of the tagged rows
//! and of the clean rows of the same demonstrations, and the AUROC of low w for telling them
//! apart. This table is what the habits' sizes are chosen from (injected rows at mean w < 0.5),
//! never policy success.

use fabco_hw::sim::{
    HabitKind, HabitSizes, Injection, InjectionPhase, Participant, ParticipantConfig, capture_take,
};
use fabco_hw::{BenchConfig, HwError, TaskScene};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::feasibility::FeasibilityModel;
use crate::resampling::auroc;

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionSettings {
    /// The habits and the phase each is injected in.
    pub factors: Vec<(HabitKind, InjectionPhase)>,
    /// Their sizes.
    pub sizes: HabitSizes,
    /// Demonstrations per participant and factor.
    pub demonstrations: usize,
    /// Seed of the starts, the motions and the capture.
    pub seed: u64,
}

/// One habit in one phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionRow {
    /// The habit.
    pub kind: HabitKind,
    /// Where it was injected.
    pub phase: InjectionPhase,
    /// Rows it changed.
    pub injected_rows: usize,
    /// The other rows of the same demonstrations.
    pub clean_rows: usize,
    /// Mean w of the changed rows.
    pub mean_w_injected: f64,
    /// Mean w of the others.
    pub mean_w_clean: f64,
    /// AUROC of 1 - w for the changed rows against the others (`None`: a class is empty).
    pub auroc: Option<f64>,
}

/// Measure every factor of `s` on `participants`.
pub fn habit_detection(
    bench: &BenchConfig,
    scorer: &FeasibilityModel,
    participants: &[ParticipantConfig],
    s: &DetectionSettings,
) -> LearningResult<Vec<DetectionRow>> {
    if participants.is_empty() {
        return Err(LearningError::InvalidSetting {
            field: "participants".into(),
            reason: "the detection needs at least one participant".into(),
        });
    }
    let scene = TaskScene::new(bench);
    let mut rows = Vec::with_capacity(s.factors.len());
    for (f, &(kind, phase)) in s.factors.iter().enumerate() {
        let injection = Injection {
            kind,
            phase,
            sizes: s.sizes,
        };
        let (mut w, mut tagged) = (Vec::new(), Vec::new());
        for (j, pc) in participants.iter().enumerate() {
            let mut person = Participant::new(pc.clone(), bench);
            person.restore(pc.best)?;
            let mut rng =
                rand::rngs::StdRng::seed_from_u64(s.seed ^ ((f as u64) << 32) ^ (0x5EED + j as u64));
            for _ in 0..s.demonstrations {
                // A take that tracking rejects is made again from a new start (at most 10 tries).
                let mut tries = 0;
                let (motion, demo) = loop {
                    let start = scene.random_demonstration_start(&mut rng);
                    let motion = person.demonstrate_with(&scene, &start, &mut rng, Some(&injection));
                    let (_, captured) = capture_take(&motion, bench, rand::Rng::random(&mut rng))?;
                    match captured {
                        Ok(d) => break (motion, d),
                        Err(HwError::DemonstrationRejected(_)) if tries < 9 => tries += 1,
                        Err(e) => return Err(e.into()),
                    }
                };
                let report = scorer.score(&demo.interface, Some(&demo.tracked))?;
                for (wk, tag) in report.pose_w.iter().zip(motion.habit_tags(&demo.time_secs)) {
                    if wk.is_finite() {
                        w.push(*wk);
                        tagged.push(tag.is_some());
                    }
                }
            }
        }
        let mean = |pick: bool| {
            let v: Vec<f64> = w
                .iter()
                .zip(&tagged)
                .filter(|(_, t)| **t == pick)
                .map(|(x, _)| *x)
                .collect();
            (v.len(), crate::stats::mean_sd(&v).0)
        };
        let (injected_rows, mean_w_injected) = mean(true);
        let (clean_rows, mean_w_clean) = mean(false);
        let low_w: Vec<f64> = w.iter().map(|x| 1.0 - x).collect();
        rows.push(DetectionRow {
            kind,
            phase,
            injected_rows,
            clean_rows,
            mean_w_injected,
            mean_w_clean,
            auroc: auroc(&low_w, &tagged),
        });
    }
    Ok(rows)
}

/// The table in Markdown.
pub fn markdown(rows: &[DetectionRow]) -> String {
    let mut out = String::from(
        "| habit | phase | injected rows | mean w injected | clean rows | mean w clean | AUROC (low w) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {:.3} | {} | {:.3} | {} |\n",
            r.kind.as_str(),
            r.phase.as_str(),
            r.injected_rows,
            r.mean_w_injected,
            r.clean_rows,
            r.mean_w_clean,
            r.auroc.map_or_else(|| "–".to_owned(), |a| format!("{a:.3}")),
        ));
    }
    out
}

//! How well w finds the injected habits: demonstrations of each participant in their
//! with-feedback traits (`best`), each with one habit injected into one phase, recorded through
//! the simulated motion capture and scored; per habit and phase the mean w of the tagged rows
//! and of the clean rows of the same demonstrations, and the AUROC of low w for telling them
//! apart. This table is what the habits' sizes are chosen from (injected rows at mean w < 0.5),
//! never policy success.

use fabco_hw::sim::{HabitKind, HabitSizes, Injection, InjectionPhase, Participant, ParticipantConfig};
use fabco_hw::{BenchConfig, TaskScene};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::pipeline::{Scorer, score_demonstration, simulated_take};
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

impl Default for DetectionSettings {
    /// What `fabco experiment detect` runs without flags: every habit in the approach, at the
    /// default sizes, 5 demonstrations per participant and habit, seed 0.
    fn default() -> Self {
        Self {
            factors: HabitKind::ALL
                .iter()
                .map(|&k| (k, InjectionPhase::default()))
                .collect(),
            sizes: HabitSizes::default(),
            demonstrations: 5,
            seed: 0,
        }
    }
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

/// The pose rows' w with their ground-truth tags, gathered over demonstrations.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TagScores {
    w: Vec<f64>,
    tagged: Vec<bool>,
}

/// How w separates tagged rows from clean ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TagDetection {
    /// Rows a habit changed.
    pub injected_rows: usize,
    /// The other rows.
    pub clean_rows: usize,
    /// Mean w of the changed rows (NaN without any).
    #[serde(with = "crate::serde_nan")]
    pub mean_w_injected: f64,
    /// Mean w of the others.
    #[serde(with = "crate::serde_nan")]
    pub mean_w_clean: f64,
    /// AUROC of 1 - w for the changed rows against the others (`None`: a class is empty).
    pub auroc: Option<f64>,
}

impl TagScores {
    /// Add one demonstration: its per-pose w and tags (rows with a NaN w are left out).
    pub fn push(&mut self, pose_w: &[f64], tags: &[Option<HabitKind>]) {
        for (wk, tag) in pose_w.iter().zip(tags) {
            if wk.is_finite() {
                self.w.push(*wk);
                self.tagged.push(tag.is_some());
            }
        }
    }

    /// Add transition rows: w, whether each is tagged, whether each was valid (invalid ones are
    /// left out).
    pub fn push_flags(&mut self, w: &[f64], tagged: &[bool], valid: &[bool]) {
        for ((wk, tag), ok) in w.iter().zip(tagged).zip(valid) {
            if *ok && wk.is_finite() {
                self.w.push(*wk);
                self.tagged.push(*tag);
            }
        }
    }

    /// The summary.
    pub fn summary(&self) -> TagDetection {
        let mean = |pick: bool| {
            let v: Vec<f64> = self
                .w
                .iter()
                .zip(&self.tagged)
                .filter(|(_, t)| **t == pick)
                .map(|(x, _)| *x)
                .collect();
            (v.len(), crate::stats::mean_sd(&v).0)
        };
        let (injected_rows, mean_w_injected) = mean(true);
        let (clean_rows, mean_w_clean) = mean(false);
        let low_w: Vec<f64> = self.w.iter().map(|x| 1.0 - x).collect();
        TagDetection {
            injected_rows,
            clean_rows,
            mean_w_injected,
            mean_w_clean,
            auroc: auroc(&low_w, &self.tagged),
        }
    }
}

/// Measure every factor of `s` on `participants`.
pub fn habit_detection(
    bench: &BenchConfig,
    scorer: &Scorer,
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
        let mut scores = TagScores::default();
        for (j, pc) in participants.iter().enumerate() {
            let mut person = Participant::new(pc.clone(), bench);
            person.restore(pc.best)?;
            let mut rng =
                rand::rngs::StdRng::seed_from_u64(s.seed ^ ((f as u64) << 32) ^ (0x5EED + j as u64));
            for _ in 0..s.demonstrations {
                let take = simulated_take(
                    &scene,
                    bench,
                    &mut rng,
                    &mut |start, rng| person.demonstrate_with(&scene, start, rng, Some(&injection)),
                    &mut |_| {},
                )?;
                let (motion, demo) = (take.motion, take.demonstration);
                let report = score_demonstration(scorer, (&demo).into())?;
                scores.push(&report.pose_w, &motion.habit_tags(&demo.time_secs));
            }
        }
        let d = scores.summary();
        rows.push(DetectionRow {
            kind,
            phase,
            injected_rows: d.injected_rows,
            clean_rows: d.clean_rows,
            mean_w_injected: d.mean_w_injected,
            mean_w_clean: d.mean_w_clean,
            auroc: d.auroc,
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

//! One participant's session at the bench, as a state machine the UI (and the scripted
//! session, and the tests) drive: ready → recording → review → accepted or redone → ready,
//! until the condition's demonstrations are done. Every decision is committed to the store
//! before the state moves on.

use anyhow::{Result, bail};
use fabco_hw::{BenchConfig, TaskScene};
use rand::SeedableRng;

use crate::demonstrate::{DemonstrationSource, FinishedTake, LiveRecording, ScoredTake, TeleopInput};
use crate::domain::{AttemptStatus, BenchIdentity, Condition, StopReason};
use crate::dynamics_models::LoadedModels;
use crate::store::{NewAttempt, ParticipantRow, ScoredBy, SessionProgress, SessionRow, Store, now_unix_s};

/// Default time limit of one demonstration, seconds.
pub const DEFAULT_TIME_LIMIT_SECS: f64 = 20.0;

/// Where the session is.
#[derive(Debug)]
pub enum Phase {
    /// Waiting for the demonstrator to start.
    Ready,
    /// Recording a take.
    Recording {
        /// The take so far (boxed: it is large beside the other phases).
        recording: Box<LiveRecording>,
        /// UI time the take began, seconds.
        started_at_secs: f64,
    },
    /// The take is done; the demonstrator accepts or redoes it.
    Review(Box<Review>),
    /// Every demonstration of the condition is accepted.
    Complete,
}

/// A take under review.
#[derive(Debug)]
pub struct Review {
    /// The take with its feasibility.
    pub scored: ScoredTake,
    /// When recording stopped.
    pub recorded_at_unix_s: f64,
    /// When the stop began (for the latency to the feedback view).
    pub stop_began: Option<std::time::Instant>,
}

impl Review {
    /// True when tracking rejected the take (then only Redo is offered).
    pub fn is_rejected(&self) -> bool {
        self.scored.take.demonstration.is_err()
    }
}

/// What the last decision stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Saved {
    /// Store id of the attempt.
    pub demonstration_id: i64,
    /// Its status.
    pub status: AttemptStatus,
    /// The accepted index, for accepted ones.
    pub accepted_index: Option<usize>,
}

/// An open session.
pub struct BenchSession {
    /// The participant.
    pub participant: ParticipantRow,
    /// The session row.
    pub session: SessionRow,
    /// How far it is.
    pub progress: SessionProgress,
    /// Where the demonstrations come from.
    pub source: Box<dyn DemonstrationSource>,
    /// The models scoring them.
    pub models: LoadedModels,
    /// Where the session is.
    pub phase: Phase,
    /// Time limit of a take, seconds.
    pub time_limit_secs: f64,
    /// The last stored decision.
    pub last_saved: Option<Saved>,
    bench: BenchConfig,
    scene: TaskScene,
}

impl std::fmt::Debug for BenchSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BenchSession")
            .field("participant", &self.participant.code)
            .field("condition", &self.session.condition)
            .field("progress", &self.progress)
            .field("source", &self.source.label())
            .finish_non_exhaustive()
    }
}

impl BenchSession {
    /// Open the participant's session in `condition` (resuming it when it exists).
    pub fn open(
        store: &mut Store,
        bench: &BenchConfig,
        participant: ParticipantRow,
        condition: Condition,
        demonstrations_target: usize,
        source: Box<dyn DemonstrationSource>,
        models: LoadedModels,
    ) -> Result<Self> {
        let session = store.open_session(
            participant.id,
            condition,
            demonstrations_target,
            &BenchIdentity::of(bench, source.tracker_name()),
            &source.label(),
        )?;
        let progress = store.session_progress(session.id)?;
        let phase = if progress.is_done() {
            Phase::Complete
        } else {
            Phase::Ready
        };
        Ok(Self {
            participant,
            session,
            progress,
            source,
            models,
            phase,
            time_limit_secs: DEFAULT_TIME_LIMIT_SECS,
            last_saved: None,
            bench: bench.clone(),
            scene: TaskScene::new(bench),
        })
    }

    /// The session's condition.
    pub fn condition(&self) -> Condition {
        self.session.condition
    }

    /// True when the demonstrator is shown feasibility.
    pub fn shows_feedback(&self) -> bool {
        self.session.condition.shows_feedback()
    }

    /// "demonstration 12 of 50, with feedback".
    pub fn progress_line(&self) -> String {
        if self.progress.is_done() {
            return format!(
                "all {} demonstrations done, {}",
                self.progress.target,
                self.condition().label()
            );
        }
        format!(
            "demonstration {} of {}, {}",
            self.progress.next_index().min(self.progress.target),
            self.progress.target,
            self.condition().label()
        )
    }

    /// Begin a take at UI time `now_secs`, from a seeded start pose (the same start for the
    /// same session and attempt, so a resumed session continues the same sequence).
    pub fn start(&mut self, now_secs: f64) -> Result<()> {
        if !matches!(self.phase, Phase::Ready) {
            bail!("a take can only start when the session is ready");
        }
        let seed = (self.session.id as u64)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(self.progress.attempts as u64 + 1);
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let start = self.scene.random_demonstration_start(&mut rng);
        self.source.begin(&start, seed)?;
        self.phase = Phase::Recording {
            recording: Box::new(LiveRecording::new(
                &self.bench,
                self.source.tracker_name(),
                self.source.rate_hz(),
            )),
            started_at_secs: now_secs,
        };
        Ok(())
    }

    /// Advance a take to UI time `now_secs`: pull the source's frames, stream the feasibility
    /// of the newest transitions, and stop by itself when the pipette is inserted, the time
    /// limit is reached or the source ends. Returns the reason when it stopped.
    pub fn tick(&mut self, now_secs: f64, input: &TeleopInput) -> Result<Option<StopReason>> {
        let Phase::Recording {
            recording,
            started_at_secs,
        } = &mut self.phase
        else {
            return Ok(None);
        };
        let t = (now_secs - *started_at_secs).max(0.0);
        let frames = self.source.poll(t, input)?;
        recording.push_frames(&frames, Some(&self.models.scorer))?;
        let reason = if recording.inserted() {
            Some(StopReason::Inserted)
        } else if self.source.ended() {
            Some(StopReason::SourceEnded)
        } else if t >= self.time_limit_secs {
            Some(StopReason::TimeLimit)
        } else {
            None
        };
        if let Some(r) = reason {
            self.stop(r)?;
        }
        Ok(reason)
    }

    /// End the take now: resample and score it whole, then review.
    pub fn stop(&mut self, reason: StopReason) -> Result<()> {
        let began = std::time::Instant::now();
        let phase = std::mem::replace(&mut self.phase, Phase::Ready);
        let Phase::Recording { recording, .. } = phase else {
            self.phase = phase;
            bail!("no take is being recorded");
        };
        let take: FinishedTake = recording.finish(reason, &self.bench);
        let scored = take.score(&self.models.scorer)?;
        self.phase = Phase::Review(Box::new(Review {
            scored,
            recorded_at_unix_s: now_unix_s(),
            stop_began: Some(began),
        }));
        Ok(())
    }

    /// The take under review.
    pub fn review(&self) -> Option<&Review> {
        match &self.phase {
            Phase::Review(r) => Some(r),
            _ => None,
        }
    }

    /// Accept the take under review: stored (committed) as the next demonstration.
    pub fn accept(&mut self, store: &mut Store) -> Result<Saved> {
        match self.review() {
            Some(r) if r.is_rejected() => bail!("tracking rejected this take: it can only be redone"),
            Some(_) => self.decide(store, AttemptStatus::Accepted),
            None => bail!("there is no take to accept"),
        }
    }

    /// Redo the take under review: stored as redone (or rejected), never used for learning.
    pub fn redo(&mut self, store: &mut Store) -> Result<Saved> {
        let status = match self.review() {
            Some(r) if r.is_rejected() => AttemptStatus::Rejected,
            Some(_) => AttemptStatus::Redone,
            None => bail!("there is no take to redo"),
        };
        self.decide(store, status)
    }

    fn decide(&mut self, store: &mut Store, status: AttemptStatus) -> Result<Saved> {
        let Phase::Review(review) = &self.phase else {
            bail!("there is no take under review");
        };
        let take = &review.scored.take;
        let demo = take.demonstration.as_ref().ok();
        // The synthetic demonstrator learns from what it was shown before its state is saved.
        if let Some(d) = demo {
            let shown = if self.shows_feedback() {
                review.scored.report.as_ref()
            } else {
                None
            };
            self.source.after_decision(d, shown);
        }
        let scored = review.scored.report.as_ref().map(|report| ScoredBy {
            report,
            scoring_id: self.models.scoring_id,
        });
        let tracking = match &take.demonstration {
            Ok(d) => d.stats,
            Err(_) => fabco_hw::TrackingStats {
                frames: take.frames.len(),
                ..Default::default()
            },
        };
        let infeasibility = demo
            .map(|d| fabco_hw::ArmLimits::of_bench(&self.bench).tag_poses(&d.interface, Some(&d.tracked)));
        let id = store.save_attempt(&NewAttempt {
            session_id: self.session.id,
            status,
            stop_reason: take.stop_reason,
            reject_reason: take.demonstration.as_ref().err().cloned(),
            feedback_shown: self.shows_feedback(),
            recorded_at_unix_s: review.recorded_at_unix_s,
            frames: &take.frames,
            demonstration: demo,
            scored,
            insertion_outcome: take.insertion_outcome,
            synthetic_state_json: self.source.state_json(),
            tracking,
            base_from_mocap: self.source.base_from_mocap(),
            habit_tags: None,
            infeasibility_tags: infeasibility.as_deref(),
        })?;
        self.progress = store.session_progress(self.session.id)?;
        let saved = Saved {
            demonstration_id: id,
            status,
            accepted_index: (status == AttemptStatus::Accepted).then_some(self.progress.accepted),
        };
        self.last_saved = Some(saved.clone());
        self.phase = if self.progress.is_done() {
            Phase::Complete
        } else {
            Phase::Ready
        };
        Ok(saved)
    }
}

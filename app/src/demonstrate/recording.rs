//! A take in progress: the frames as they arrive, the newest control step resampled as soon
//! as a frame after it is there, its transition scored on its own (streaming feasibility, for
//! the live trail), the insertion check; then the finished take, resampled and scored whole.

use fabco_hw::{
    BenchConfig, Demonstration, HwError, InsertionMonitor, Pose, Pose6, RecordedTake, TaskScene,
    TrackerFrame, record_demonstration, resample_at,
};
use fabco_learning::{FeasibilityReport, LearningResult, Scorer, score_demonstration};

use crate::domain::{OutcomeKind, StopReason};

/// One control step of a take in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveStep {
    /// Time since the first frame, s.
    pub time_secs: f64,
    /// Interface pose (unwrapped along the take), `None` while untracked.
    pub interface: Option<Pose6>,
    /// Pipette-tip pose, `None` while untracked.
    pub pipette: Option<Pose>,
    /// Streaming feasibility of the transition leaving the previous step (`None` for the
    /// first step, untracked steps or without models).
    pub w_in: Option<f64>,
}

/// The recording of one take.
#[derive(Debug)]
pub struct LiveRecording {
    frames: Vec<TrackerFrame>,
    steps: Vec<LiveStep>,
    control_period_secs: f64,
    max_gap_secs: f64,
    monitor: InsertionMonitor,
    inserted: bool,
    out_of_order: bool,
    tracker_name: String,
    rate_hz: f64,
}

/// A finished take: its frames, and the resampled demonstration or why tracking rejected it.
#[derive(Debug)]
pub struct FinishedTake {
    /// Every raw frame.
    pub frames: Vec<TrackerFrame>,
    /// The demonstration, or the tracking checks' refusal (the message says what was lost).
    pub demonstration: Result<Demonstration, String>,
    /// Why recording stopped.
    pub stop_reason: StopReason,
    /// The insertion monitor's verdict on the whole take (`None` when it never decided).
    pub insertion_outcome: Option<OutcomeKind>,
    /// The streaming w of each step, as the live trail showed them.
    pub live_w: Vec<Option<f64>>,
}

/// A finished take with its feasibility.
#[derive(Debug)]
pub struct ScoredTake {
    /// The take.
    pub take: FinishedTake,
    /// Feasibility of the whole demonstration (when tracking accepted it).
    pub report: Option<FeasibilityReport>,
}

impl LiveRecording {
    /// Start recording a take from a tracker called `tracker_name` at `rate_hz`.
    pub fn new(bench: &BenchConfig, tracker_name: &str, rate_hz: f64) -> Self {
        Self {
            frames: Vec::new(),
            steps: Vec::new(),
            control_period_secs: bench.arm.control_period_secs,
            max_gap_secs: bench.mocap.max_interpolation_gap_secs,
            monitor: TaskScene::new(bench).demonstration_monitor(),
            inserted: false,
            out_of_order: false,
            tracker_name: tracker_name.into(),
            rate_hz,
        }
    }

    /// The control steps so far.
    pub fn steps(&self) -> &[LiveStep] {
        &self.steps
    }

    /// Frames received so far.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// True once the insertion monitor saw the pipette inserted.
    pub fn inserted(&self) -> bool {
        self.inserted
    }

    /// The newest tracked interface and pipette poses, for drawing.
    pub fn latest_poses(&self) -> Option<(Pose6, Pose)> {
        self.steps
            .iter()
            .rev()
            .find_map(|s| Some((s.interface?, s.pipette?)))
    }

    /// Take new frames (in time order), resample every control step that now has a frame
    /// after it, check the insertion, and score each new transition alone with `scorer`.
    pub fn push_frames(&mut self, frames: &[TrackerFrame], scorer: Option<&Scorer>) -> LearningResult<()> {
        for f in frames {
            let in_order =
                f.time_secs.is_finite() && self.frames.last().is_none_or(|p| f.time_secs > p.time_secs);
            // A frame out of time order is kept (the whole take is refused when it ends, with
            // the tracker's words) but stops the live resampling, which needs ordered frames.
            self.out_of_order |= !in_order;
            self.frames.push(*f);
        }
        if self.out_of_order {
            return Ok(());
        }
        let (Some(first), Some(last)) = (self.frames.first(), self.frames.last()) else {
            return Ok(());
        };
        let (t0, t_last) = (first.time_secs, last.time_secs);
        loop {
            let k = self.steps.len();
            let t = t0 + k as f64 * self.control_period_secs;
            if t >= t_last {
                break;
            }
            let poses = resample_at(&self.frames, t, self.max_gap_secs);
            let interface = poses.map(|(i, _)| {
                let mut p = i.to_pose6();
                if let Some(prev) = self.steps.iter().rev().find_map(|s| s.interface) {
                    unwrap_towards(&mut p, &prev);
                }
                p
            });
            let pipette = poses.map(|(_, p)| p);
            if let Some(p) = &pipette
                && !self.inserted
                && self.monitor.update(p).is_some_and(fabco_hw::Outcome::is_success)
            {
                self.inserted = true;
            }
            let w_in = match (scorer, interface) {
                (Some(model), Some(next)) if k >= 1 => {
                    let cur = self.steps[k - 1].interface;
                    let prev = if k >= 2 { self.steps[k - 2].interface } else { cur };
                    match (prev, cur) {
                        (Some(prev), Some(cur)) => Some(model.score_transition(&prev, &cur, &next)?.w),
                        _ => None,
                    }
                }
                _ => None,
            };
            self.steps.push(LiveStep {
                time_secs: t - t0,
                interface,
                pipette,
                w_in,
            });
        }
        Ok(())
    }

    /// End the take: resample it whole (the same checks as every tracker gets). A take the
    /// checks refuse (too much lost, frames out of order, too short) keeps its frames and the
    /// refusal, to be stored and redone.
    pub fn finish(self, stop_reason: StopReason, bench: &BenchConfig) -> FinishedTake {
        let mut take = RecordedTake::new(self.tracker_name.clone(), self.rate_hz, &self.frames);
        let demonstration = match record_demonstration(&mut take, bench.arm.control_period_secs, &bench.mocap)
        {
            Ok(d) => Ok(d),
            Err(HwError::DemonstrationRejected(why)) => Err(why),
            Err(e) => Err(e.to_string()),
        };
        let insertion_outcome = self.monitor.outcome().map(fabco_hw::Outcome::kind);
        let live_w = self.steps.iter().map(|s| s.w_in).collect();
        FinishedTake {
            frames: self.frames,
            demonstration,
            stop_reason,
            insertion_outcome,
            live_w,
        }
    }
}

/// Unwrap the angles of `p` to lie within pi of `reference`.
fn unwrap_towards(p: &mut Pose6, reference: &Pose6) {
    for k in 3..6 {
        let d = p[k] - reference[k];
        p[k] -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
    }
}

impl FinishedTake {
    /// Score the demonstration whole (the numbers the feedback view and the store use).
    pub fn score(self, scorer: &Scorer) -> LearningResult<ScoredTake> {
        let report = match &self.demonstration {
            Ok(d) => Some(score_demonstration(scorer, d.into())?),
            Err(_) => None,
        };
        Ok(ScoredTake { take: self, report })
    }
}

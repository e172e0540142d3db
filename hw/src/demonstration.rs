//! Demonstrations captured with the hand-mounted interface: a motion-capture stream of the
//! interface and pipette rigid bodies at the tracker's own rate, plus the interface's finger
//! encoder, resampled to the robot's control period.
//!
//! Resampling never bridges long gaps: a control instant is interpolated (linear position,
//! slerp rotation) only between tracked frames at most `max_interpolation_gap_secs` apart;
//! otherwise the step is marked untracked. A demonstration with too many untracked steps or
//! lost frames is rejected with a message saying what was lost, so the demonstrator can redo it.

use serde::{Deserialize, Serialize};

use crate::config::MocapConfig;
use crate::error::{HwError, HwResult};
use crate::pose::{Pose, Pose6, unwrap_angles};

/// One frame of the motion-capture system. A body the cameras lost is `None`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerFrame {
    /// Capture time, seconds (monotonic, the tracker's clock).
    pub time_secs: f64,
    /// Pose of the interface's grip point in the workspace frame.
    pub interface: Option<Pose>,
    /// Pose of the pipette tip in the workspace frame.
    pub pipette: Option<Pose>,
    /// Finger opening of the interface (encoder), metres.
    pub gripper_opening_m: Option<f64>,
}

/// A motion-capture system (OptiTrack NatNet on the real bench, simulated here).
pub trait PoseTracker {
    /// Human-readable name for logs.
    fn name(&self) -> &str;
    /// Nominal frame rate, Hz.
    fn rate_hz(&self) -> f64;
    /// The next frame; `Ok(None)` when the take has ended.
    fn next_frame(&mut self) -> HwResult<Option<TrackerFrame>>;
}

/// A take already captured (frames kept by a live view, or loaded from the store), replayed
/// as a tracker so it goes through the same resampling and checks as a live one.
#[derive(Debug, Clone)]
pub struct RecordedTake<'a> {
    name: String,
    rate_hz: f64,
    frames: std::slice::Iter<'a, TrackerFrame>,
}

impl<'a> RecordedTake<'a> {
    /// Replay `frames`, recorded by a tracker called `name` at `rate_hz`.
    pub fn new(name: impl Into<String>, rate_hz: f64, frames: &'a [TrackerFrame]) -> Self {
        Self {
            name: name.into(),
            rate_hz,
            frames: frames.iter(),
        }
    }
}

impl PoseTracker for RecordedTake<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn next_frame(&mut self) -> HwResult<Option<TrackerFrame>> {
        Ok(self.frames.next().copied())
    }
}

/// The interface and pipette poses at time `t_secs` of a take in progress, interpolated the
/// way [`record_demonstration`] does (between tracked frames at most `max_gap_secs` apart);
/// `None` while a body is untracked around `t_secs` or no frame after it has arrived yet.
/// A live view uses it for the newest control step; frames must be in time order.
pub fn resample_at(frames: &[TrackerFrame], t_secs: f64, max_gap_secs: f64) -> Option<(Pose, Pose)> {
    let after = frames.partition_point(|f| f.time_secs <= t_secs);
    let cursor = after.checked_sub(1)?;
    let i = interpolate(frames, cursor, t_secs, max_gap_secs, |f| f.interface)?;
    let p = interpolate(frames, cursor, t_secs, max_gap_secs, |f| f.pipette)?;
    Some((i, p))
}

/// What tracking lost during a demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackingStats {
    /// Frames received.
    pub frames: usize,
    /// Frames in which the interface or the pipette was not tracked (or carried NaN).
    pub lost_frames: usize,
    /// Frames whose pose was not finite (counted as lost as well).
    pub non_finite_frames: usize,
    /// Longest time between two frames in which both bodies were tracked, seconds.
    pub longest_gap_secs: f64,
    /// Control steps that could not be interpolated.
    pub invalid_steps: usize,
}

/// A demonstration resampled to the control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demonstration {
    /// Control period of the samples, seconds.
    pub control_period_secs: f64,
    /// Time of each sample since the first frame, seconds.
    pub time_secs: Vec<f64>,
    /// Interface pose per step (unwrapped 6-D: m, rad): the robot pose it asks for.
    pub interface: Vec<Pose6>,
    /// Pipette-tip pose per step (unwrapped 6-D).
    pub pipette: Vec<Pose6>,
    /// Finger opening per step, metres.
    pub gripper_opening_m: Vec<f64>,
    /// False where the step fell in a tracking gap too long to interpolate (the pose is
    /// then held from the nearest tracked step and must not be trusted).
    pub tracked: Vec<bool>,
    /// What tracking lost.
    pub stats: TrackingStats,
}

impl Demonstration {
    /// Number of control steps.
    pub fn len(&self) -> usize {
        self.interface.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.interface.is_empty()
    }

    /// The 12-D state of step `t`: interface pose then pipette pose.
    pub fn state(&self, t: usize) -> [f64; 12] {
        let mut s = [0.0; 12];
        s[..6].copy_from_slice(&self.interface[t]);
        s[6..].copy_from_slice(&self.pipette[t]);
        s
    }

    /// Check internal consistency (lengths, finiteness); used after loading.
    pub fn validate(&self) -> HwResult<()> {
        let n = self.interface.len();
        for (what, len) in [
            ("demonstration pipette poses", self.pipette.len()),
            ("demonstration times", self.time_secs.len()),
            ("demonstration gripper openings", self.gripper_opening_m.len()),
            ("demonstration tracking flags", self.tracked.len()),
        ] {
            if len != n {
                return Err(HwError::Dimension {
                    what,
                    expected: n,
                    got: len,
                });
            }
        }
        for p in self.interface.iter().chain(&self.pipette) {
            crate::error::ensure_finite("demonstration pose", p)?;
        }
        crate::error::ensure_finite("demonstration gripper opening", &self.gripper_opening_m)?;
        Ok(())
    }
}

/// Read a whole take from `tracker` and resample it to `control_period_secs`.
///
/// Errors: [`HwError::DemonstrationRejected`] when tracking lost too much (the message says
/// how much and where), [`HwError::Tracker`] for frames out of time order or a stream too
/// short for three control steps.
pub fn record_demonstration(
    tracker: &mut dyn PoseTracker,
    control_period_secs: f64,
    rules: &MocapConfig,
) -> HwResult<Demonstration> {
    let (frames, mut stats) = read_take(tracker)?;
    stats.frames = frames.len();
    let duration = match (frames.first(), frames.last()) {
        (Some(a), Some(b)) => b.time_secs - a.time_secs,
        _ => 0.0,
    };
    if duration < 2.0 * control_period_secs {
        return Err(HwError::Tracker(format!(
            "{}: the take lasts {duration:.2} s, too short for a demonstration",
            tracker.name()
        )));
    }
    stats.longest_gap_secs = longest_gap_secs(&frames, duration);
    let (mut out, interface, pipette) = resample_take(&frames, control_period_secs, duration, rules, stats);
    // `out`'s poses are filled below: the steps are its tracked flags for now.
    let steps = out.tracked.len();
    let invalid: Vec<usize> = (0..steps).filter(|&k| !out.tracked[k]).collect();
    out.stats.invalid_steps = invalid.len();
    refuse_if_lost(&out.stats, &invalid, steps, rules)?;
    // Untracked steps hold the nearest tracked pose (flagged, never used as truth).
    out.interface = hold_nearest_tracked(&interface);
    out.pipette = hold_nearest_tracked(&pipette);
    let mut last_g = out
        .gripper_opening_m
        .iter()
        .copied()
        .find(|g| g.is_finite())
        .unwrap_or(0.0);
    for g in &mut out.gripper_opening_m {
        if g.is_finite() {
            last_g = *g;
        } else {
            *g = last_g;
        }
    }
    Ok(out)
}

/// Every frame of the take, in time order, with poses that are not finite dropped (counted)
/// and the lost frames counted.
fn read_take(tracker: &mut dyn PoseTracker) -> HwResult<(Vec<TrackerFrame>, TrackingStats)> {
    let mut frames: Vec<TrackerFrame> = Vec::new();
    let mut stats = TrackingStats::default();
    while let Some(mut f) = tracker.next_frame()? {
        if !f.time_secs.is_finite() {
            return Err(HwError::Tracker(format!(
                "{}: frame {} has a non-finite time stamp",
                tracker.name(),
                frames.len()
            )));
        }
        if let Some(prev) = frames.last()
            && f.time_secs <= prev.time_secs
        {
            return Err(HwError::Tracker(format!(
                "{}: frame {} at {:.4} s is not after the previous one at {:.4} s",
                tracker.name(),
                frames.len(),
                f.time_secs,
                prev.time_secs
            )));
        }
        let bad_pose = |p: &Option<Pose>| p.is_some_and(|p| p.validate().is_err());
        if bad_pose(&f.interface) || bad_pose(&f.pipette) {
            stats.non_finite_frames += 1;
            if bad_pose(&f.interface) {
                f.interface = None;
            }
            if bad_pose(&f.pipette) {
                f.pipette = None;
            }
        }
        if f.gripper_opening_m.is_some_and(|g| !g.is_finite()) {
            f.gripper_opening_m = None;
        }
        if f.interface.is_none() || f.pipette.is_none() {
            stats.lost_frames += 1;
        }
        frames.push(f);
    }
    Ok((frames, stats))
}

/// The longest time without both bodies tracked, the take's ends included, seconds.
fn longest_gap_secs(frames: &[TrackerFrame], duration: f64) -> f64 {
    let t0 = frames[0].time_secs;
    let tracked_times: Vec<f64> = frames
        .iter()
        .filter(|f| f.interface.is_some() && f.pipette.is_some())
        .map(|f| f.time_secs)
        .collect();
    tracked_times
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(0.0, f64::max)
        .max(match (tracked_times.first(), tracked_times.last()) {
            (Some(a), Some(b)) => (a - t0).max(frames[frames.len() - 1].time_secs - b),
            _ => duration,
        })
}

/// The take at every control step: the demonstration's times, tracked flags and openings, and
/// each body's interpolated pose (`None` where the gap is too long to bridge).
fn resample_take(
    frames: &[TrackerFrame],
    control_period_secs: f64,
    duration: f64,
    rules: &MocapConfig,
    stats: TrackingStats,
) -> (Demonstration, Vec<Option<Pose>>, Vec<Option<Pose>>) {
    let t0 = frames[0].time_secs;
    let steps = (duration / control_period_secs + 1e-9).floor() as usize + 1;
    let mut out = Demonstration {
        control_period_secs,
        time_secs: Vec::with_capacity(steps),
        interface: Vec::with_capacity(steps),
        pipette: Vec::with_capacity(steps),
        gripper_opening_m: Vec::with_capacity(steps),
        tracked: Vec::with_capacity(steps),
        stats,
    };
    let mut interface: Vec<Option<Pose>> = Vec::with_capacity(steps);
    let mut pipette: Vec<Option<Pose>> = Vec::with_capacity(steps);
    let mut cursor = 0usize;
    for k in 0..steps {
        let t = t0 + k as f64 * control_period_secs;
        while cursor + 1 < frames.len() && frames[cursor + 1].time_secs <= t {
            cursor += 1;
        }
        let i = interpolate(frames, cursor, t, rules.max_interpolation_gap_secs, |f| {
            f.interface
        });
        let p = interpolate(frames, cursor, t, rules.max_interpolation_gap_secs, |f| f.pipette);
        let g = interpolate_scalar(frames, cursor, t, rules.max_interpolation_gap_secs);
        out.time_secs.push(t - t0);
        out.tracked.push(i.is_some() && p.is_some());
        out.gripper_opening_m.push(g.unwrap_or(f64::NAN));
        interface.push(i);
        pipette.push(p);
    }
    (out, interface, pipette)
}

/// Refuse a take that lost more frames or steps than `rules` allow, saying how much and where.
fn refuse_if_lost(
    stats: &TrackingStats,
    invalid: &[usize],
    steps: usize,
    rules: &MocapConfig,
) -> HwResult<()> {
    let lost_fraction = stats.lost_frames as f64 / stats.frames.max(1) as f64;
    let invalid_fraction = invalid.len() as f64 / steps as f64;
    if lost_fraction > rules.max_lost_frame_fraction
        || invalid_fraction > rules.max_invalid_step_fraction
        || invalid.len() == steps
    {
        return Err(HwError::DemonstrationRejected(format!(
            "motion capture lost {} of {} frames ({:.0} %, limit {:.0} %); the longest gap was {:.2} s \
             (interpolation bridges at most {:.2} s), so {} of {} control steps ({:.0} %, limit {:.0} %) \
             could not be recovered{} — please repeat the demonstration",
            stats.lost_frames,
            stats.frames,
            100.0 * lost_fraction,
            100.0 * rules.max_lost_frame_fraction,
            stats.longest_gap_secs,
            rules.max_interpolation_gap_secs,
            invalid.len(),
            steps,
            100.0 * invalid_fraction,
            100.0 * rules.max_invalid_step_fraction,
            describe_runs(invalid),
        )));
    }
    Ok(())
}

/// Each step's pose, an untracked step holding the nearest tracked one before it (the first
/// tracked one at the start), as 6-D poses with unwrapped angles.
fn hold_nearest_tracked(v: &[Option<Pose>]) -> Vec<Pose6> {
    let mut last = v.iter().flatten().next().copied().unwrap_or(Pose::IDENTITY);
    let mut seq: Vec<Pose6> = v
        .iter()
        .map(|p| {
            if let Some(p) = p {
                last = *p;
            }
            last.to_pose6()
        })
        .collect();
    unwrap_angles(&mut seq);
    seq
}

fn describe_runs(idx: &[usize]) -> String {
    if idx.is_empty() {
        return String::new();
    }
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &i in idx {
        match runs.last_mut() {
            Some((_, end)) if *end + 1 == i => *end = i,
            _ => runs.push((i, i)),
        }
    }
    let shown: Vec<String> = runs
        .iter()
        .take(4)
        .map(|(a, b)| {
            if a == b {
                format!("{a}")
            } else {
                format!("{a}-{b}")
            }
        })
        .collect();
    format!(
        " (steps {}{})",
        shown.join(", "),
        if runs.len() > 4 { ", ..." } else { "" }
    )
}

/// Interpolate a body's pose at `t` between the tracked frames around it, if they are close
/// enough together. `cursor` is the last frame at or before `t`.
fn interpolate(
    frames: &[TrackerFrame],
    cursor: usize,
    t: f64,
    max_gap_secs: f64,
    body: impl Fn(&TrackerFrame) -> Option<Pose>,
) -> Option<Pose> {
    let before = (0..=cursor).rev().find(|&i| body(&frames[i]).is_some())?;
    let pb = body(&frames[before])?;
    let tb = frames[before].time_secs;
    if (t - tb).abs() < 1e-12 {
        return Some(pb);
    }
    let after = (cursor + 1..frames.len()).find(|&i| body(&frames[i]).is_some())?;
    let pa = body(&frames[after])?;
    let ta = frames[after].time_secs;
    if ta - tb > max_gap_secs {
        return None;
    }
    Some(pb.lerp(&pa, (t - tb) / (ta - tb)))
}

fn interpolate_scalar(frames: &[TrackerFrame], cursor: usize, t: f64, max_gap_secs: f64) -> Option<f64> {
    let before = (0..=cursor)
        .rev()
        .find(|&i| frames[i].gripper_opening_m.is_some())?;
    let gb = frames[before].gripper_opening_m?;
    let tb = frames[before].time_secs;
    let Some(after) = (cursor + 1..frames.len()).find(|&i| frames[i].gripper_opening_m.is_some()) else {
        return ((t - tb).abs() < 1e-12).then_some(gb);
    };
    let ga = frames[after].gripper_opening_m?;
    let ta = frames[after].time_secs;
    if ta - tb > max_gap_secs {
        return None;
    }
    Some(gb + (ga - gb) * (t - tb) / (ta - tb))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BenchConfig;
    use glam::DVec3;

    struct Scripted {
        frames: std::vec::IntoIter<TrackerFrame>,
    }

    impl PoseTracker for Scripted {
        fn name(&self) -> &str {
            "scripted"
        }
        fn rate_hz(&self) -> f64 {
            100.0
        }
        fn next_frame(&mut self) -> HwResult<Option<TrackerFrame>> {
            Ok(self.frames.next())
        }
    }

    fn take(n: usize, lost: impl Fn(usize) -> bool) -> Scripted {
        let frames: Vec<TrackerFrame> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.01;
                let pose = Pose {
                    position_m: DVec3::new(0.1 * t, 0.0, 0.0),
                    rotation: glam::DQuat::IDENTITY,
                };
                let tracked = !lost(i);
                TrackerFrame {
                    time_secs: t,
                    interface: tracked.then_some(pose),
                    pipette: tracked.then_some(pose),
                    gripper_opening_m: Some(0.01),
                }
            })
            .collect();
        Scripted {
            frames: frames.into_iter(),
        }
    }

    #[test]
    fn short_gaps_are_interpolated_exactly_for_linear_motion() {
        let rules = BenchConfig::default_sim().mocap;
        let demo = record_demonstration(&mut take(301, |i| (50..55).contains(&i)), 0.1, &rules).expect("ok");
        assert_eq!(demo.len(), 31);
        assert!(demo.tracked.iter().all(|&t| t));
        for (k, p) in demo.interface.iter().enumerate() {
            assert!((p[0] - 0.1 * 0.1 * k as f64).abs() < 1e-9, "{k}: {p:?}");
        }
        assert_eq!(demo.stats.lost_frames, 5);
    }

    #[test]
    fn long_dropout_is_rejected_with_a_reason() {
        let rules = BenchConfig::default_sim().mocap;
        let err = record_demonstration(&mut take(301, |i| (100..160).contains(&i)), 0.1, &rules).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, HwError::DemonstrationRejected(_)), "{msg}");
        assert!(
            msg.contains("60 of 301 frames") && msg.contains("repeat"),
            "{msg}"
        );
        assert!(msg.contains("steps 10-15"), "{msg}");
    }

    #[test]
    fn nan_pose_counts_as_lost_and_time_order_is_checked() {
        let rules = BenchConfig::default_sim().mocap;
        let mut t = take(101, |_| false);
        let mut frames: Vec<TrackerFrame> = t.frames.by_ref().collect();
        frames[10].interface = Some(Pose {
            position_m: DVec3::new(f64::NAN, 0.0, 0.0),
            rotation: glam::DQuat::IDENTITY,
        });
        let demo = record_demonstration(
            &mut Scripted {
                frames: frames.clone().into_iter(),
            },
            0.1,
            &rules,
        )
        .expect("one bad frame is bridged");
        assert_eq!(demo.stats.non_finite_frames, 1);
        assert!(demo.interface.iter().flatten().all(|v| v.is_finite()));
        frames[20].time_secs = frames[19].time_secs;
        let err = record_demonstration(
            &mut Scripted {
                frames: frames.into_iter(),
            },
            0.1,
            &rules,
        )
        .unwrap_err();
        assert!(err.to_string().contains("not after"), "{err}");
    }
}

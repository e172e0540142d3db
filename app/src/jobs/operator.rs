//! The operator's part of rollouts on a real arm, between the evaluation job and the window:
//! the job asks before each trial and waits for the answer; while a trial runs, any key in
//! the window stops it. On the simulated bench nobody is asked.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::Duration;

use fabco_hw::TaskStart;
use fabco_learning::TrialGate;

use super::{JobContext, JobEvent};

/// What a gate needs of whoever runs the trials: whether to give up, and where to say what
/// is happening.
pub trait GateContext {
    /// True once the run should end.
    fn cancelled(&self) -> bool;
    /// Tell the window what happens now.
    fn stage(&self, text: String);
}

impl GateContext for JobContext {
    fn cancelled(&self) -> bool {
        JobContext::cancelled(self)
    }

    fn stage(&self, text: String) {
        self.send(JobEvent::Stage {
            text,
            progress: f32::NAN,
        });
    }
}

/// What the job asks the operator.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialPrompt {
    /// Which policy ("P1 FABCO").
    pub policy: String,
    /// Trial index (0-based).
    pub trial: usize,
    /// Trials of this policy.
    pub total: usize,
    /// Where the arm will move before the trial, workspace frame, millimetres.
    pub start_mm: [f64; 3],
}

#[derive(Debug, Default)]
struct PanelState {
    waiting: Option<TrialPrompt>,
    answer: Option<bool>,
    running: Option<TrialPrompt>,
}

/// Shared by the app (which shows it) and the evaluation job (which waits on it).
#[derive(Debug, Default)]
pub struct OperatorPanel {
    state: Mutex<PanelState>,
    answered: Condvar,
    stop: AtomicBool,
}

impl OperatorPanel {
    fn lock(&self) -> MutexGuard<'_, PanelState> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The trial waiting for the operator's go, if any.
    pub fn prompt(&self) -> Option<TrialPrompt> {
        self.lock().waiting.clone()
    }

    /// The trial running on the arm, if any.
    pub fn running(&self) -> Option<TrialPrompt> {
        self.lock().running.clone()
    }

    /// The operator's answer to the prompt: run it (`true`) or end the evaluation.
    pub fn answer(&self, go: bool) {
        let mut s = self.lock();
        if s.waiting.is_some() {
            s.answer = Some(go);
            self.answered.notify_all();
        }
    }

    /// Stop the running trial (any key in the window).
    pub fn request_stop(&self) {
        if self.lock().running.is_some() {
            self.stop.store(true, Ordering::SeqCst);
        }
    }

    /// The gate the job rolls out behind.
    pub fn gate<'a>(&'a self, ctx: &'a dyn GateContext, policy: String) -> PanelGate<'a> {
        PanelGate {
            panel: self,
            ctx,
            policy,
        }
    }
}

/// A [`TrialGate`] answered in the window.
#[derive(Debug)]
pub struct PanelGate<'a> {
    panel: &'a OperatorPanel,
    ctx: &'a dyn GateContext,
    policy: String,
}

impl std::fmt::Debug for dyn GateContext + '_ {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("GateContext")
    }
}

impl TrialGate for PanelGate<'_> {
    fn confirm(&mut self, trial: usize, total: usize, start: &TaskStart) -> bool {
        let p = start.pose.position_m * 1000.0;
        let prompt = TrialPrompt {
            policy: self.policy.clone(),
            trial,
            total,
            start_mm: [p.x, p.y, p.z],
        };
        {
            let mut s = self.panel.lock();
            s.running = None;
            s.answer = None;
            s.waiting = Some(prompt.clone());
        }
        self.panel.stop.store(false, Ordering::SeqCst);
        self.ctx.stage(format!(
            "{}: trial {} of {total} waits for the operator",
            self.policy,
            trial + 1
        ));
        let mut s = self.panel.lock();
        let go = loop {
            if let Some(go) = s.answer.take() {
                break go;
            }
            if self.ctx.cancelled() {
                break false;
            }
            s = self
                .panel
                .answered
                .wait_timeout(s, Duration::from_millis(100))
                .map_or_else(|e| e.into_inner().0, |(g, _)| g);
        };
        s.waiting = None;
        s.running = go.then_some(prompt);
        drop(s);
        if go {
            self.ctx
                .stage(format!("{}: trial {} of {total} running", self.policy, trial + 1));
        }
        go
    }

    fn stop_requested(&mut self) -> bool {
        self.panel.stop.swap(false, Ordering::SeqCst) || self.ctx.cancelled()
    }
}

impl Drop for PanelGate<'_> {
    fn drop(&mut self) {
        let mut s = self.panel.lock();
        s.running = None;
        s.waiting = None;
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    use fabco_hw::{BenchConfig, TaskScene};
    use rand::SeedableRng;

    use super::*;
    use crate::jobs::{JobEnd, TrainingJob};
    use crate::store::JobKind;

    /// A job that asks for one trial and then runs "steps" until the gate says stop; it ends
    /// with "<go> <steps>".
    fn gated_job(panel: &Arc<OperatorPanel>) -> TrainingJob {
        let p = Arc::clone(panel);
        let start = TaskScene::new(&BenchConfig::default_sim())
            .random_start(&mut rand::rngs::StdRng::seed_from_u64(1));
        TrainingJob::spawn(
            "gate-test",
            JobKind::Evaluation,
            "t".into(),
            0,
            || {},
            move |ctx| {
                let mut gate = p.gate(ctx, "P1 FABCO".into());
                let go = gate.confirm(0, 2, &start);
                let mut steps = 0;
                while go && !gate.stop_requested() && steps < 100_000 {
                    steps += 1;
                    std::thread::sleep(Duration::from_millis(1));
                }
                JobEnd::Finished(PathBuf::from(format!("{go} {steps}")))
            },
        )
        .expect("job")
    }

    fn wait_for(mut f: impl FnMut() -> bool) {
        let t = Instant::now();
        while !f() {
            assert!(t.elapsed() < Duration::from_secs(10), "timed out");
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn end_of(job: &mut TrainingJob) -> String {
        wait_for(|| {
            job.poll();
            !job.is_running()
        });
        match job.ended.clone() {
            Some(JobEnd::Finished(p)) => p.display().to_string(),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_trial_waits_for_the_go_and_stops_on_request() {
        let panel = Arc::new(OperatorPanel::default());
        let mut job = gated_job(&panel);
        wait_for(|| panel.prompt().is_some());
        let prompt = panel.prompt().expect("prompt");
        assert_eq!(
            (prompt.policy.as_str(), prompt.trial, prompt.total),
            ("P1 FABCO", 0, 2)
        );
        // Nothing runs while the prompt waits.
        std::thread::sleep(Duration::from_millis(50));
        assert!(panel.running().is_none() && job.is_running());
        panel.answer(true);
        wait_for(|| panel.running().is_some());
        std::thread::sleep(Duration::from_millis(30));
        panel.request_stop();
        let end = end_of(&mut job);
        let steps: usize = end.strip_prefix("true ").expect("went").parse().expect("steps");
        assert!(steps > 0 && steps < 100_000, "stopped after {steps} steps");
        assert!(panel.running().is_none() && panel.prompt().is_none());
    }

    #[test]
    fn ending_or_cancelling_at_the_prompt_runs_nothing() {
        let panel = Arc::new(OperatorPanel::default());
        let mut job = gated_job(&panel);
        wait_for(|| panel.prompt().is_some());
        panel.answer(false);
        assert_eq!(end_of(&mut job), "false 0");
        let mut job = gated_job(&panel);
        wait_for(|| panel.prompt().is_some());
        job.cancel();
        assert_eq!(end_of(&mut job), "false 0");
        // A stop asked while nothing runs does not carry over to the next trial.
        panel.request_stop();
        let mut job = gated_job(&panel);
        wait_for(|| panel.prompt().is_some());
        panel.answer(true);
        wait_for(|| panel.running().is_some());
        std::thread::sleep(Duration::from_millis(20));
        panel.request_stop();
        let end = end_of(&mut job);
        let steps: usize = end.strip_prefix("true ").expect("went").parse().expect("steps");
        assert!(steps >= 5, "a stale stop ended the trial after {steps} steps");
    }
}

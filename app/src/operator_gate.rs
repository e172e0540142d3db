//! The operator at a real arm, on the terminal: each trial starts only after Enter, and Enter
//! (any line) during a trial stops it. One thread reads standard input for both.

use std::io::BufRead;
use std::sync::mpsc::{self, Receiver, TryRecvError};

use fabco_hw::TaskStart;
use fabco_learning::TrialGate;

/// A [`TrialGate`] on standard input.
#[derive(Debug)]
pub struct TerminalGate {
    lines: Receiver<String>,
    arm: String,
}

impl TerminalGate {
    /// Start reading standard input.
    pub fn new(arm: &str) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel();
        std::thread::Builder::new()
            .name("operator-stdin".into())
            .spawn(move || {
                for line in std::io::stdin().lock().lines() {
                    let Ok(line) = line else { return };
                    if tx.send(line).is_err() {
                        return;
                    }
                }
            })?;
        Ok(Self {
            lines: rx,
            arm: arm.to_owned(),
        })
    }
}

/// The gate of a bench's arm for a command: none on the simulator, nobody with `unattended`
/// (the digital twin only), else the operator at the terminal.
pub fn for_bench(
    bench: &fabco_hw::BenchConfig,
    unattended: bool,
) -> std::io::Result<Option<Box<dyn TrialGate>>> {
    Ok(match (bench.robot.capabilities().needs_operator_go, unattended) {
        (false, _) => None,
        (true, true) => Some(Box::new(fabco_learning::Unattended)),
        (true, false) => Some(Box::new(TerminalGate::new(&bench.robot.describe())?)),
    })
}

impl TerminalGate {
    /// Print `prompt` and wait for a line: true unless it is `q` (or standard input closed).
    /// Lines typed before the prompt do not count.
    fn ask(&mut self, prompt: &str) -> bool {
        while self.lines.try_recv().is_ok() {}
        eprintln!("{prompt}");
        match self.lines.recv() {
            Ok(line) => !line.trim().eq_ignore_ascii_case("q"),
            Err(_) => false,
        }
    }
}

impl TrialGate for TerminalGate {
    fn confirm(&mut self, trial: usize, total: usize, start: &TaskStart) -> bool {
        let p = start.pose.position_m * 1000.0;
        let prompt = format!(
            "{}: trial {} of {total} from ({:.0}, {:.0}, {:.0}) mm. Clear the workspace, then Enter to start, \
             q and Enter to end the evaluation; Enter during the trial stops the arm.",
            self.arm,
            trial + 1,
            p.x,
            p.y,
            p.z
        );
        self.ask(&prompt)
    }

    fn stop_requested(&mut self) -> bool {
        match self.lines.try_recv() {
            Ok(_) => {
                eprintln!("{}: stopped by the operator", self.arm);
                true
            }
            Err(TryRecvError::Empty) => false,
            Err(TryRecvError::Disconnected) => true,
        }
    }

    fn confirm_robot_motion(&mut self, what: &str) -> bool {
        self.ask(&format!(
            "{what}. Clear the workspace and keep the emergency stop in reach, then Enter to start, \
             q and Enter to cancel; Enter during the motion stops it after the trajectory in progress."
        ))
    }
}

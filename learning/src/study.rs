//! The simulated study of the paper, end to end: robot motion data, IDM/FDM, per participant
//! 50 demonstrations with feedback and 50 without (order counterbalanced), the four policies,
//! 30 paired trials each, and the statistics of the paper's tables and figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fabco_hw::sim::{Participant, ParticipantConfig, capture_take};
use fabco_hw::{BenchConfig, Demonstration, HwError, RandomMotion, TaskScene, TrackerFrame, sim_bench};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::backend::SelectedBackend;
use crate::collect::collect_random_motion;
use crate::data::RobotDataset;
use crate::dynamics::{DynamicsEval, DynamicsKind, DynamicsModel};
use crate::error::{LearningError, LearningResult, io_err};
use crate::evaluate::{Rollout, evaluate_policy, trial_starts};
use crate::feasibility::{FeasibilityModel, FeasibilityReport, FeasibilitySettings, SigmaCalibration};
use crate::policy::{LabelSource, Method, PAPER_POLICY_HIDDEN, Policy, PolicyData, PolicySettings};
use crate::presets::DynamicsPreset;
use crate::stats::{Proportion, WelchTest, mean_sd, welch_t_test, wilson_interval};
use crate::train::TrainSettings;

/// Sizes of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyPreset {
    /// Name.
    pub name: String,
    /// Robot data and dynamics models.
    pub dynamics: DynamicsPreset,
    /// Demonstrations per participant and condition (paper: 50).
    pub demonstrations_per_condition: usize,
    /// Policy learning.
    pub policy: PolicySettings,
    /// Trials per method and participant (paper: 30).
    pub trials: usize,
    /// Most attempts at one demonstration when motion capture rejects it.
    pub max_attempts: usize,
}

/// Names accepted by [`StudyPreset::by_name`].
pub const STUDY_PRESET_NAMES: [&str; 3] = ["paper", "quick", "smoke"];

impl StudyPreset {
    /// `paper`: the paper's sizes (a GPU); `quick`: ~15 min on 2 CPU cores; `smoke`: seconds.
    pub fn by_name(name: &str) -> LearningResult<Self> {
        if !STUDY_PRESET_NAMES.contains(&name) {
            return Err(LearningError::InvalidSetting {
                field: "preset".into(),
                reason: format!(
                    "unknown study preset `{name}` (use {})",
                    STUDY_PRESET_NAMES.join(", ")
                ),
            });
        }
        let dynamics = DynamicsPreset::by_name(name)?;
        let (demos, epochs, trials) = match name {
            "paper" => (50, 2000, 30),
            "quick" => (50, 300, 30),
            _ => (6, 4, 4),
        };
        Ok(Self {
            name: name.to_owned(),
            dynamics,
            demonstrations_per_condition: demos,
            policy: PolicySettings {
                hidden: PAPER_POLICY_HIDDEN.to_vec(),
                train: TrainSettings {
                    epochs,
                    batch_size: 256,
                    learning_rate: 1e-3,
                    seed: 7,
                },
                validation_fraction: 0.2,
            },
            trials,
            max_attempts: 10,
        })
    }
}

/// Everything a study run needs besides the bench.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// Sizes.
    pub preset: StudyPreset,
    /// Master seed.
    pub seed: u64,
    /// The participants.
    pub participants: Vec<ParticipantConfig>,
    /// Feasibility settings (sigma_w 0.15, L1).
    pub feasibility: FeasibilitySettings,
    /// Folder for the robot data and the trained IDM/FDM: reused when it holds models made
    /// with the same bench, dynamics preset and seed, else (re)made and saved there.
    pub dynamics_cache: Option<PathBuf>,
    /// Action labels of the policies (the IDM; finite differences only as a diagnostic).
    pub labels: LabelSource,
}

/// File in the dynamics cache that says what its models were made from.
const CACHE_KEY_FILE: &str = "study_dynamics_key.json";

fn cached_dynamics(
    dir: &Path,
    key: &str,
    device: &burn::tensor::Device,
) -> Option<(DynamicsModel, DynamicsModel, RobotDataset)> {
    let stored = std::fs::read_to_string(dir.join(CACHE_KEY_FILE)).ok()?;
    if stored != key {
        return None;
    }
    let load = || -> LearningResult<_> {
        Ok((
            DynamicsModel::load(dir, DynamicsKind::Idm, device)?,
            DynamicsModel::load(dir, DynamicsKind::Fdm, device)?,
            RobotDataset::load_csv(&dir.join("robot_motion.csv"))?,
        ))
    };
    match load() {
        Ok(v) => Some(v),
        Err(e) => {
            log::warn!("dynamics cache {} unusable ({e}); retraining", dir.display());
            None
        }
    }
}

/// Progress of a study run.
#[derive(Debug, Clone)]
pub enum StudyEvent {
    /// A stage began.
    Stage(String),
    /// An epoch of some training finished.
    Epoch {
        /// What is trained.
        what: String,
        /// 1-based epoch.
        epoch: usize,
        /// Of.
        epochs: usize,
    },
    /// A demonstration was recorded.
    Demonstration {
        /// Participant.
        participant: String,
        /// With feedback.
        feedback: bool,
        /// 1-based index.
        index: usize,
        /// Its mean feasibility.
        mean_w: f64,
    },
    /// A demonstration was rejected by the motion-capture checks and is repeated.
    Rejected {
        /// Participant.
        participant: String,
        /// Why.
        reason: String,
    },
}

/// One recorded demonstration with its feasibility.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemoRecord {
    /// Participant name.
    pub participant: String,
    /// Made with feasibility feedback.
    pub feedback: bool,
    /// 1-based index within the condition.
    pub index: usize,
    /// Which session it was in (1 = first).
    pub session: usize,
    /// Attempts rejected by motion capture before this one.
    pub rejected_attempts: usize,
    /// Those attempts, with their frames (kept for the study store, not serialised).
    #[serde(skip)]
    pub rejected: Vec<RejectedTake>,
    /// Every raw motion-capture frame of the take (kept for the study store, not serialised).
    #[serde(skip)]
    pub frames: Vec<TrackerFrame>,
    /// The demonstration.
    pub demonstration: Demonstration,
    /// Its feasibility.
    pub feasibility: FeasibilityReport,
    /// The insertion monitor's verdict on the demonstrated pipette path ("success",
    /// "missed_opening", ...; `None`: it never reached the rim).
    pub insertion_outcome: Option<String>,
    /// Mean w.
    pub mean_w: f64,
}

/// A take the motion-capture checks rejected.
#[derive(Debug, Clone)]
pub struct RejectedTake {
    /// Its frames.
    pub frames: Vec<TrackerFrame>,
    /// Why it was rejected.
    pub reason: String,
}

/// A cell of Table I.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SuccessCell {
    /// Participant.
    pub participant: String,
    /// Method.
    pub method: Method,
    /// Success rate with its 95 % Wilson interval.
    pub success: Proportion,
    /// Failure reasons and counts.
    pub failures: Vec<(String, usize)>,
}

/// Feasibility with vs without feedback, for one participant.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FeasibilityComparison {
    /// Participant.
    pub participant: String,
    /// Mean and SD of per-demonstration mean w with feedback.
    pub with_feedback: (f64, f64),
    /// The same without feedback.
    pub without_feedback: (f64, f64),
    /// Welch's t-test (with - without).
    pub welch: Option<WelchTest>,
}

/// The feasibility at one demonstration index across participants.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TransitionRow {
    /// 1-based index.
    pub index: usize,
    /// Mean over participants with feedback.
    pub mean_with_feedback: f64,
    /// Variance over participants with feedback.
    pub var_with_feedback: f64,
    /// Mean without feedback.
    pub mean_without_feedback: f64,
    /// Variance without feedback.
    pub var_without_feedback: f64,
}

/// Rollouts of one policy.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PolicyRollouts {
    /// Participant.
    pub participant: String,
    /// Method.
    pub method: Method,
    /// Training rows used.
    pub training_rows: usize,
    /// Best validation loss.
    pub best_val_loss: f64,
    /// Every rollout.
    pub rollouts: Vec<Rollout>,
}

/// Everything a study produced.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResults {
    /// Preset name.
    pub preset: String,
    /// Seed.
    pub seed: u64,
    /// Backend used.
    pub backend: String,
    /// Feasibility settings used.
    pub feasibility: FeasibilitySettings,
    /// Where the policies' action labels came from.
    pub labels: LabelSource,
    /// Held-out errors of the IDM and FDM.
    pub dynamics_eval: Vec<DynamicsEval>,
    /// sigma_w from data.
    pub calibration: SigmaCalibration,
    /// Every demonstration.
    pub demonstrations: Vec<DemoRecord>,
    /// Every rollout.
    pub policies: Vec<PolicyRollouts>,
    /// Table I.
    pub table1: Vec<SuccessCell>,
    /// Feasibility with vs without feedback.
    pub feasibility_comparison: Vec<FeasibilityComparison>,
    /// Feasibility transition over the demonstrations.
    pub transition: Vec<TransitionRow>,
    /// Wall time, seconds.
    pub wall_secs: f64,
}

/// Run the whole study on the simulated bench.
pub fn run_study(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    backend: &SelectedBackend,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<StudyResults> {
    let start_time = std::time::Instant::now();
    let p = &cfg.preset;
    if cfg.participants.is_empty() {
        return Err(LearningError::InvalidSetting {
            field: "participants".into(),
            reason: "a study needs at least one participant".into(),
        });
    }
    if p.demonstrations_per_condition < 3 || p.trials == 0 {
        return Err(LearningError::InvalidSetting {
            field: "preset".into(),
            reason: "needs at least 3 demonstrations per condition and 1 trial".into(),
        });
    }
    // 1. Robot motion and the dynamics models (from the cache when it fits).
    let key = serde_json::json!({ "bench": bench, "dynamics": p.dynamics, "seed": cfg.seed }).to_string();
    let cached = cfg
        .dynamics_cache
        .as_deref()
        .and_then(|dir| cached_dynamics(dir, &key, &backend.device));
    let (idm, fdm, val) = match cached {
        Some((idm, fdm, data)) => {
            on_event(StudyEvent::Stage(
                "reusing the cached robot data and IDM/FDM".into(),
            ));
            let (_, val) = data.split(p.dynamics.validation_fraction, cfg.seed)?;
            (idm, fdm, val)
        }
        None => {
            on_event(StudyEvent::Stage(format!(
                "collecting {} random-motion trajectories",
                p.dynamics.trajectories
            )));
            let mut arm = sim_bench(bench)?;
            let data = collect_random_motion(
                &mut arm,
                &RandomMotion::new(bench),
                p.dynamics.trajectories,
                cfg.seed,
                &mut |_| {},
            )?;
            let (train, val) = data.split(p.dynamics.validation_fraction, cfg.seed)?;
            let mut train_model = |kind: DynamicsKind, settings| {
                let what = kind.stem().to_uppercase();
                on_event(StudyEvent::Stage(format!("training the {what}")));
                DynamicsModel::train(kind, &train, &val, settings, backend, &mut |r| {
                    on_event(StudyEvent::Epoch {
                        what: what.clone(),
                        epoch: r.epoch,
                        epochs: r.epochs,
                    });
                })
            };
            let idm = train_model(DynamicsKind::Idm, &p.dynamics.idm)?;
            let fdm = train_model(DynamicsKind::Fdm, &p.dynamics.fdm)?;
            if let Some(dir) = &cfg.dynamics_cache {
                idm.save(dir)?;
                fdm.save(dir)?;
                data.save_csv(&dir.join("robot_motion.csv"))?;
                let key_path = dir.join(CACHE_KEY_FILE);
                std::fs::write(&key_path, &key).map_err(io_err(&key_path))?;
            }
            (idm, fdm, val)
        }
    };
    let dynamics_eval = vec![idm.evaluate(&val)?, fdm.evaluate(&val)?];
    let scorer = FeasibilityModel::new(idm, fdm, cfg.feasibility)?;
    // Scores the robot's held-out motion once: the calibration also reports its mean w.
    let calibration = scorer.calibrate_sigma_w(&val, 0.95, 0.5)?;

    // 2. Demonstrations.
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
                let report = scorer.score(&demo.interface, Some(&demo.tracked))?;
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
                    insertion_outcome: scene
                        .check_demonstration(&demo.pipette)
                        .map(|o| o.label().to_owned()),
                    demonstration: demo,
                    feasibility: report,
                    mean_w,
                });
            }
        }
    }

    // 3. Policies and paired evaluation.
    let starts = trial_starts(&scene, p.trials, cfg.seed ^ 0x7121);
    let action_norm = scorer.idm().meta.normalization.action.clone();
    let mut policies = Vec::new();
    for pc in &cfg.participants {
        for method in Method::ALL {
            let data = PolicyData::from_pairs(
                demonstrations
                    .iter()
                    .filter(|d| {
                        d.participant == pc.name && d.feedback == method.uses_feedback_demonstrations()
                    })
                    .map(|d| (&d.demonstration, &d.feasibility)),
                method.weighted(),
                cfg.labels,
            )?;
            on_event(StudyEvent::Stage(format!(
                "{}: training {} on {} rows",
                pc.name,
                method.label(),
                data.len()
            )));
            let what = format!("{} {}", pc.name, method.label());
            let policy = Policy::train(&data, method, &p.policy, &action_norm, backend, &mut |r| {
                on_event(StudyEvent::Epoch {
                    what: what.clone(),
                    epoch: r.epoch,
                    epochs: r.epochs,
                });
            })?;
            let rollouts = evaluate_policy(&policy, bench, &starts, cfg.seed ^ 0xE7A1)?;
            policies.push(PolicyRollouts {
                participant: pc.name.clone(),
                method,
                training_rows: data.len(),
                best_val_loss: policy.meta.history.best_val_loss,
                rollouts,
            });
        }
    }

    // 4. Statistics.
    let table1 = policies
        .iter()
        .map(|pr| {
            let successes = pr.rollouts.iter().filter(|r| r.outcome.is_success()).count();
            let mut failures: Vec<(String, usize)> = Vec::new();
            for r in pr.rollouts.iter().filter(|r| !r.outcome.is_success()) {
                let label = r.outcome.label().to_owned();
                match failures.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, c)) => *c += 1,
                    None => failures.push((label, 1)),
                }
            }
            SuccessCell {
                participant: pr.participant.clone(),
                method: pr.method,
                success: wilson_interval(successes, pr.rollouts.len(), 0.95),
                failures,
            }
        })
        .collect();
    let means = |name: &str, fb: bool| -> Vec<f64> {
        demonstrations
            .iter()
            .filter(|d| d.participant == name && d.feedback == fb)
            .map(|d| d.mean_w)
            .collect()
    };
    let feasibility_comparison = cfg
        .participants
        .iter()
        .map(|pc| {
            let a = means(&pc.name, true);
            let b = means(&pc.name, false);
            FeasibilityComparison {
                participant: pc.name.clone(),
                with_feedback: mean_sd(&a),
                without_feedback: mean_sd(&b),
                welch: welch_t_test(&a, &b),
            }
        })
        .collect();
    let transition = (1..=p.demonstrations_per_condition)
        .map(|index| {
            let at = |fb: bool| -> Vec<f64> {
                demonstrations
                    .iter()
                    .filter(|d| d.index == index && d.feedback == fb)
                    .map(|d| d.mean_w)
                    .collect()
            };
            let (mf, sf) = mean_sd(&at(true));
            let (mn, sn) = mean_sd(&at(false));
            TransitionRow {
                index,
                mean_with_feedback: mf,
                var_with_feedback: sf * sf,
                mean_without_feedback: mn,
                var_without_feedback: sn * sn,
            }
        })
        .collect();
    Ok(StudyResults {
        preset: p.name.clone(),
        seed: cfg.seed,
        backend: backend.description.clone(),
        feasibility: cfg.feasibility,
        labels: cfg.labels,
        dynamics_eval,
        calibration,
        demonstrations,
        policies,
        table1,
        feasibility_comparison,
        transition,
        wall_secs: start_time.elapsed().as_secs_f64(),
    })
}

fn pct(v: f64) -> String {
    format!("{:.1}", 100.0 * v)
}

fn fmt_p(p: Option<&WelchTest>) -> String {
    match p {
        Some(w) if w.p_two_sided < 1e-4 => format!("{:.1e}", w.p_two_sided),
        Some(w) => format!("{:.4}", w.p_two_sided),
        None => "n/a".into(),
    }
}

impl StudyResults {
    /// Participants in order.
    pub fn participants(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for c in &self.feasibility_comparison {
            if !out.contains(&c.participant) {
                out.push(c.participant.clone());
            }
        }
        out
    }

    fn cell(&self, participant: &str, method: Method) -> Option<&SuccessCell> {
        self.table1
            .iter()
            .find(|c| c.participant == participant && c.method == method)
    }

    /// The report as Markdown: Table I, feasibility with vs without feedback, the transition,
    /// and the calibrated sigma_w.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# FABCO simulated study (preset `{}`, seed {}, backend {})\n",
            self.preset, self.seed, self.backend
        );
        if self.labels != LabelSource::Idm {
            let _ = writeln!(
                s,
                "**Diagnostic run: policy labels are the demonstrated velocities (finite differences), not the IDM's.**\n"
            );
        }
        let _ = writeln!(
            s,
            "## Table I: success rate (%) per participant and method, 95 % Wilson interval\n"
        );
        let _ = writeln!(
            s,
            "| Participant | {} |",
            Method::ALL.map(Method::label).join(" | ")
        );
        let _ = writeln!(s, "|---|{}", "---|".repeat(Method::ALL.len()));
        for name in self.participants() {
            let cells: Vec<String> = Method::ALL
                .iter()
                .map(|m| {
                    self.cell(&name, *m).map_or("-".into(), |c| {
                        format!(
                            "{} [{}, {}] ({}/{})",
                            pct(c.success.rate),
                            pct(c.success.low),
                            pct(c.success.high),
                            c.success.successes,
                            c.success.trials
                        )
                    })
                })
                .collect();
            let _ = writeln!(s, "| {name} | {} |", cells.join(" | "));
        }
        let _ = writeln!(s, "\nFailure reasons:\n");
        for c in &self.table1 {
            if !c.failures.is_empty() {
                let f: Vec<String> = c.failures.iter().map(|(l, n)| format!("{l} {n}")).collect();
                let _ = writeln!(s, "- {} / {}: {}", c.participant, c.method.label(), f.join(", "));
            }
        }
        let _ = writeln!(
            s,
            "\n## Feasibility of demonstrations with vs without feedback (mean ± SD of per-demonstration mean w)\n"
        );
        let _ = writeln!(
            s,
            "| Participant | with feedback | without feedback | Welch t | df | p (two-sided) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for c in &self.feasibility_comparison {
            let (t, df) = c.welch.map_or(("n/a".into(), "n/a".into()), |w| {
                (format!("{:.2}", w.t), format!("{:.1}", w.df))
            });
            let _ = writeln!(
                s,
                "| {} | {:.3} ± {:.3} | {:.3} ± {:.3} | {t} | {df} | {} |",
                c.participant,
                c.with_feedback.0,
                c.with_feedback.1,
                c.without_feedback.0,
                c.without_feedback.1,
                fmt_p(c.welch.as_ref())
            );
        }
        let _ = writeln!(
            s,
            "\n## Feasibility transition over the demonstrations (across participants)\n"
        );
        let _ = writeln!(
            s,
            "| # | with FB mean | with FB var | without FB mean | without FB var |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for r in &self.transition {
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.4} | {:.3} | {:.4} |",
                r.index,
                r.mean_with_feedback,
                r.var_with_feedback,
                r.mean_without_feedback,
                r.var_without_feedback
            );
        }
        let c = &self.calibration;
        let _ = writeln!(s, "\n## sigma_w\n");
        let _ = writeln!(
            s,
            "- in use: {:.4} (mean w of the robot's held-out motion {:.3})",
            c.sigma_w_in_use, c.mean_robot_w_in_use
        );
        let _ = writeln!(
            s,
            "- calibrated: {:.4} (mean w of the robot's held-out motion {:.3}); rule: {}; residual norm at the quantile {:.4}, median {:.4}, over {} transitions",
            c.sigma_w,
            c.mean_robot_w_at_calibrated,
            c.rule,
            c.residual_at_quantile,
            c.median_residual,
            c.transitions
        );
        let _ = writeln!(s, "\n## Dynamics models (held-out robot motion)\n");
        for e in &self.dynamics_eval {
            let m = e.mae_mm_deg();
            let _ = writeln!(
                s,
                "- {:?}: MAE {:.2}, {:.2}, {:.2} (mm{}), {:.2}, {:.2}, {:.2} (deg{})",
                e.kind,
                m[0],
                m[1],
                m[2],
                if e.kind == DynamicsKind::Idm { "/s" } else { "" },
                m[3],
                m[4],
                m[5],
                if e.kind == DynamicsKind::Idm { "/s" } else { "" },
            );
        }
        let rejected: usize = self.demonstrations.iter().map(|d| d.rejected_attempts).sum();
        let _ = writeln!(
            s,
            "\n{} demonstrations recorded ({} attempts rejected for tracking dropouts); {} policies, {} rollouts; {:.0} s.",
            self.demonstrations.len(),
            rejected,
            self.policies.len(),
            self.policies.iter().map(|p| p.rollouts.len()).sum::<usize>(),
            self.wall_secs
        );
        s
    }

    /// Write `report.md`, `table1.csv`, `feasibility.csv`, `transition.csv`, `sigma_w.csv`,
    /// `demonstrations.csv` (every step of every demonstration with its w and residual) and
    /// `rollouts.csv` (every step of every rollout) into `dir`.
    pub fn write(&self, dir: &Path) -> LearningResult<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let mut written = Vec::new();
        let mut put = |name: &str, text: String| -> LearningResult<()> {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(io_err(&path))?;
            written.push(path);
            Ok(())
        };
        put("report.md", self.markdown())?;
        let mut t = String::from("participant,method,successes,trials,rate,ci95_low,ci95_high,failures\n");
        for c in &self.table1 {
            let f: Vec<String> = c.failures.iter().map(|(l, n)| format!("{l}:{n}")).collect();
            let _ = writeln!(
                t,
                "{},{},{},{},{:.4},{:.4},{:.4},{}",
                c.participant,
                c.method.slug(),
                c.success.successes,
                c.success.trials,
                c.success.rate,
                c.success.low,
                c.success.high,
                f.join(";")
            );
        }
        put("table1.csv", t)?;
        let mut t = String::from(
            "participant,mean_w_feedback,sd_w_feedback,mean_w_no_feedback,sd_w_no_feedback,welch_t,welch_df,p_two_sided\n",
        );
        for c in &self.feasibility_comparison {
            let (wt, df, p) = c
                .welch
                .map_or((f64::NAN, f64::NAN, f64::NAN), |w| (w.t, w.df, w.p_two_sided));
            let _ = writeln!(
                t,
                "{},{:.5},{:.5},{:.5},{:.5},{:.4},{:.2},{:.6e}",
                c.participant,
                c.with_feedback.0,
                c.with_feedback.1,
                c.without_feedback.0,
                c.without_feedback.1,
                wt,
                df,
                p
            );
        }
        put("feasibility.csv", t)?;
        let mut t =
            String::from("index,mean_w_feedback,var_w_feedback,mean_w_no_feedback,var_w_no_feedback\n");
        for r in &self.transition {
            let _ = writeln!(
                t,
                "{},{:.5},{:.6},{:.5},{:.6}",
                r.index,
                r.mean_with_feedback,
                r.var_with_feedback,
                r.mean_without_feedback,
                r.var_without_feedback
            );
        }
        put("transition.csv", t)?;
        let c = &self.calibration;
        put(
            "sigma_w.csv",
            format!(
                "sigma_w_in_use,mean_robot_w_in_use,sigma_w_calibrated,mean_robot_w_calibrated,quantile,w_at_quantile,residual_at_quantile,median_residual,transitions\n{},{:.5},{:.5},{:.5},{},{},{:.6},{:.6},{}\n",
                c.sigma_w_in_use,
                c.mean_robot_w_in_use,
                c.sigma_w,
                c.mean_robot_w_at_calibrated,
                c.quantile,
                c.w_at_quantile,
                c.residual_at_quantile,
                c.median_residual,
                c.transitions
            ),
        )?;
        let mut t = String::from(
            "participant,feedback,index,session,step,time_s,x_m,y_m,z_m,rx_rad,ry_rad,rz_rad,pip_x_m,pip_y_m,pip_z_m,pip_rx_rad,pip_ry_rad,pip_rz_rad,gripper_m,tracked,w,res_x,res_y,res_z,res_rx,res_ry,res_rz\n",
        );
        for d in &self.demonstrations {
            let dm = &d.demonstration;
            let res = d.feasibility.pose_residual();
            for k in 0..dm.len() {
                let v: Vec<String> = dm.interface[k]
                    .iter()
                    .chain(&dm.pipette[k])
                    .map(|x| format!("{x:.6}"))
                    .collect();
                let r: Vec<String> = res[k].iter().map(|x| format!("{x:.6}")).collect();
                let _ = writeln!(
                    t,
                    "{},{},{},{},{k},{:.3},{},{:.5},{},{:.5},{}",
                    d.participant,
                    d.feedback,
                    d.index,
                    d.session,
                    dm.time_secs[k],
                    v.join(","),
                    dm.gripper_opening_m[k],
                    dm.tracked[k],
                    d.feasibility.pose_w[k],
                    r.join(",")
                );
            }
        }
        put("demonstrations.csv", t)?;
        let mut t = String::from(
            "participant,method,trial,step,x_m,y_m,z_m,rx_rad,ry_rad,rz_rad,pip_x_m,pip_y_m,pip_z_m,pip_rx_rad,pip_ry_rad,pip_rz_rad,vx_mps,vy_mps,vz_mps,wx_radps,wy_radps,wz_radps,outcome\n",
        );
        for pr in &self.policies {
            for r in &pr.rollouts {
                for k in 0..r.tcp.len() {
                    let v: Vec<String> = r.tcp[k]
                        .iter()
                        .chain(&r.pipette[k])
                        .chain(r.sent.get(k).unwrap_or(&[0.0; 6]))
                        .map(|x| format!("{x:.6}"))
                        .collect();
                    let _ = writeln!(
                        t,
                        "{},{},{},{k},{},{}",
                        pr.participant,
                        pr.method.slug(),
                        r.trial,
                        v.join(","),
                        r.outcome.label()
                    );
                }
            }
        }
        put("rollouts.csv", t)?;
        Ok(written)
    }
}

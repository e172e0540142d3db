//! Table I over several study seeds: every seed varies the robot motion, the demonstrations,
//! the policy initialisation and the trial starts. Success rates per participant and method,
//! and over all participants, with 95 % intervals from the hierarchical bootstrap (seeds,
//! then trials within a seed), and the paired differences between methods (the same seeds,
//! participants and trial starts on both sides).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::results::StudyResults;
use crate::error::{LearningResult, io_err};
use crate::policy::Method;
use crate::resampling::{BootstrapSettings, Interval, hierarchical_bootstrap, paired_difference};

/// The participant name of the rows over all participants.
pub const ALL_PARTICIPANTS: &str = "all";

/// The comparisons of the paper: (a, b) for a − b.
pub const COMPARISONS: [(Method, Method); 4] = [
    (Method::Fabco, Method::Bco),
    (Method::Fabco, Method::FabcoNoWeighting),
    (Method::FabcoNoWeighting, Method::Bco),
    (Method::FabcoNoFeedback, Method::Bco),
];

/// Success of one participant (or all) and method over seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedRow {
    /// Participant name, or [`ALL_PARTICIPANTS`].
    pub participant: String,
    /// Method.
    pub method: Method,
    /// Trials in all.
    pub trials: usize,
    /// Success rate with its interval.
    pub success: Interval,
}

/// A paired difference of success rates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedRow {
    /// Participant name, or [`ALL_PARTICIPANTS`].
    pub participant: String,
    /// The minuend.
    pub a: Method,
    /// The subtrahend.
    pub b: Method,
    /// a − b with its interval (`None`: the two did not pair up).
    pub difference: Option<Interval>,
}

/// Table I over seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedSummary {
    /// The study seeds.
    pub seeds: Vec<u64>,
    /// The preset.
    pub preset: String,
    /// The seed of the one IDM/FDM every study seed shared (`--dynamics-seed`), if they did.
    pub dynamics_seed: Option<u64>,
    /// Per participant and method, then over all participants.
    pub rows: Vec<SeedRow>,
    /// The paired differences.
    pub paired: Vec<PairedRow>,
    /// How the intervals were made.
    pub bootstrap: BootstrapSettings,
}

/// One row of `multi_seed_trials.csv`.
#[derive(Debug, Serialize)]
struct TrialRow<'a> {
    seed: u64,
    participant: &'a str,
    method: &'a str,
    trial: usize,
    success: u8,
    outcome: &'a str,
}

/// Per seed, the outcomes (1 success, 0 not) of `method` for `participant` (all when `None`),
/// in the order of participants and trials, so that two methods pair trial by trial.
fn outcomes(results: &[StudyResults], participant: Option<&str>, method: Method) -> Vec<Vec<f64>> {
    results
        .iter()
        .map(|r| {
            r.policies
                .iter()
                .filter(|p| p.method == method && participant.is_none_or(|name| p.participant == name))
                .flat_map(|p| {
                    p.rollouts
                        .iter()
                        .map(|t| f64::from(u8::from(t.outcome.is_success())))
                })
                .collect()
        })
        .collect()
}

/// Summarise studies of several seeds (same preset and participants).
pub fn summarize_seeds(results: &[StudyResults], s: &BootstrapSettings) -> SeedSummary {
    let mut names: Vec<String> = Vec::new();
    for p in results.iter().flat_map(|r| &r.policies) {
        if !names.contains(&p.participant) {
            names.push(p.participant.clone());
        }
    }
    let scopes: Vec<Option<&str>> = names.iter().map(|n| Some(n.as_str())).chain([None]).collect();
    let label = |scope: Option<&str>| scope.unwrap_or(ALL_PARTICIPANTS).to_owned();
    let mut rows = Vec::new();
    let mut paired = Vec::new();
    for &scope in &scopes {
        // Each method's outcomes once per scope; the comparisons reuse them.
        let per_method: Vec<(Method, Vec<Vec<f64>>)> = Method::ALL
            .iter()
            .map(|&m| (m, outcomes(results, scope, m)))
            .collect();
        let of = |m: Method| {
            per_method
                .iter()
                .find(|(k, _)| *k == m)
                .map(|(_, o)| o.as_slice())
        };
        for (method, o) in &per_method {
            rows.push(SeedRow {
                participant: label(scope),
                method: *method,
                trials: o.iter().map(Vec::len).sum(),
                success: hierarchical_bootstrap(o, s),
            });
        }
        for (a, b) in COMPARISONS {
            paired.push(PairedRow {
                participant: label(scope),
                a,
                b,
                difference: of(a).zip(of(b)).and_then(|(x, y)| paired_difference(x, y, s)),
            });
        }
    }
    SeedSummary {
        seeds: results.iter().map(|r| r.seed).collect(),
        preset: results.first().map(|r| r.preset.clone()).unwrap_or_default(),
        dynamics_seed: results
            .first()
            .and_then(|r| r.dynamics_seed)
            .filter(|k| results.iter().all(|r| r.dynamics_seed == Some(*k))),
        rows,
        paired,
        bootstrap: *s,
    }
}

impl SeedSummary {
    /// The tables in Markdown.
    pub fn markdown(&self) -> String {
        let varies = match self.dynamics_seed {
            None => "Every seed varies the robot motion, the demonstrations, the policy initialisation and the trial starts.".to_owned(),
            Some(k) => format!(
                "Every seed varies the demonstrations, the policy initialisation and the trial starts; the robot motion and the IDM/FDM are seed {k}'s for all of them (`--dynamics-seed`), so the intervals do not cover the dynamics models."
            ),
        };
        let mut out = format!(
            "# Table I over {} seeds (preset {}, seeds {:?})\n\nSuccess rate (%), mean over seeds and trials with a 95 % interval from the hierarchical bootstrap (seeds, then trials; {} resamples). {varies}\n\n| Participant |",
            self.seeds.len(),
            self.preset,
            self.seeds,
            self.bootstrap.resamples
        );
        for m in Method::ALL {
            out.push_str(&format!(" {} |", m.label()));
        }
        out.push_str("\n|---|");
        out.push_str(&"---|".repeat(Method::ALL.len()));
        out.push('\n');
        for chunk in self.rows.chunks(Method::ALL.len()) {
            let Some(first) = chunk.first() else { continue };
            out.push_str(&format!("| {} |", first.participant));
            for r in chunk {
                out.push_str(&format!(" {} (n {}) |", r.success.describe(100.0, 1), r.trials));
            }
            out.push('\n');
        }
        out.push_str("\n## Paired differences (percentage points, same seeds, participants and starts)\n\n| Participant | Comparison | a − b [95 %] |\n|---|---|---|\n");
        for p in &self.paired {
            out.push_str(&format!(
                "| {} | {} − {} | {} |\n",
                p.participant,
                p.a.label(),
                p.b.label(),
                p.difference
                    .map_or_else(|| "–".to_owned(), |d| d.describe(100.0, 1))
            ));
        }
        out
    }

    /// Write `multi_seed.md` and `multi_seed_trials.csv` (one row per trial) into `dir`.
    pub fn write_with(&self, dir: &Path, results: &[StudyResults]) -> LearningResult<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let md = dir.join("multi_seed.md");
        std::fs::write(&md, self.markdown()).map_err(io_err(&md))?;
        let csv_path = dir.join("multi_seed_trials.csv");
        let fail = |e: csv::Error| io_err(&csv_path)(e.into());
        let mut w = csv::Writer::from_path(&csv_path).map_err(fail)?;
        for r in results {
            for p in &r.policies {
                for t in &p.rollouts {
                    w.serialize(TrialRow {
                        seed: r.seed,
                        participant: &p.participant,
                        method: p.method.slug(),
                        trial: t.trial,
                        success: u8::from(t.outcome.is_success()),
                        outcome: t.outcome.label(),
                    })
                    .map_err(fail)?;
                }
            }
        }
        w.flush().map_err(io_err(&csv_path))?;
        Ok(vec![md, csv_path])
    }
}

//! The study's tables from the store, without any UI (the Results screen and `fabco report`
//! both call these): Table I from the newest finished evaluation job (success with 95 %
//! Wilson intervals and failure reasons per participant and method, by the same function as
//! `fabco study`), and feasibility with vs without feedback per participant (per-demonstration
//! mean w of the accepted demonstrations, mean ± SD, Welch's t-test). Each table as Markdown
//! and as CSV rows; the figures (transition, trajectories) in [`figures`].

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use fabco_learning::Method;
use fabco_learning::stats::{WelchTest, mean_sd, welch_t_test};
use fabco_learning::study::stages::statistics::table1;
use fabco_learning::study::{PolicyRollouts, SuccessCell};
use serde::Serialize;

use fabco_hw::BenchConfig;

use crate::domain::Condition;
use crate::store::{JobKind, JobState, ScoringRow, Store};

pub mod experiment_figure;
pub mod figures;

/// Table I of one evaluation job.
#[derive(Debug, Clone)]
pub struct TableOne {
    /// The evaluation job.
    pub job_id: i64,
    /// The scoring its policies were trained on (`None`: not recorded).
    pub scoring_id: Option<i64>,
    /// One cell per participant and method, in the order of the store.
    pub cells: Vec<SuccessCell>,
}

impl TableOne {
    /// The participants, in the order of their first cell.
    pub fn participants(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for c in &self.cells {
            if !out.contains(&c.participant.as_str()) {
                out.push(&c.participant);
            }
        }
        out
    }

    /// The cell of `participant` and `method`.
    pub fn cell(&self, participant: &str, method: Method) -> Option<&SuccessCell> {
        self.cells
            .iter()
            .find(|c| c.participant == participant && c.method == method)
    }
}

/// Table I of the newest finished evaluation job, if there is one.
pub fn table_one(store: &Store) -> Result<Option<TableOne>> {
    let Some(job) = store
        .training_jobs()?
        .into_iter()
        .find(|j| j.kind == JobKind::Evaluation && j.state == JobState::Finished)
    else {
        return Ok(None);
    };
    let mut groups: Vec<PolicyRollouts> = Vec::new();
    for (participant, method, rollout) in store.rollouts(job.id)? {
        match groups
            .iter_mut()
            .find(|g| g.participant == participant && g.method == method)
        {
            Some(g) => g.rollouts.push(rollout),
            None => groups.push(PolicyRollouts {
                participant,
                method,
                training_rows: 0,
                best_val_loss: f64::NAN,
                rollouts: vec![rollout],
            }),
        }
    }
    // Methods in the paper's order within each participant.
    groups.sort_by_key(|g| {
        (
            g.participant.clone(),
            Method::ALL.iter().position(|m| *m == g.method),
        )
    });
    Ok(Some(TableOne {
        job_id: job.id,
        scoring_id: store.job_scoring(job.id)?,
        cells: table1(&groups),
    }))
}

/// "83.3 % (25/30) [66.4, 92.7]".
pub fn success_text(c: &SuccessCell) -> String {
    let s = &c.success;
    format!(
        "{:.1} % ({}/{}) [{:.1}, {:.1}]",
        100.0 * s.rate,
        s.successes,
        s.trials,
        100.0 * s.low,
        100.0 * s.high
    )
}

/// "timeout 3, touched_wall 2" (empty when every trial succeeded).
pub fn failures_text(c: &SuccessCell) -> String {
    c.failures
        .iter()
        .map(|(l, n)| format!("{l} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Table I as Markdown: a row per participant, a column per method.
pub fn table_one_markdown(t: &TableOne) -> String {
    let mut out = format!(
        "## Table I: success rate per participant and method (evaluation job {}; 95 % Wilson intervals; failures)\n\n| participant | {} |\n|---|{}\n",
        t.job_id,
        Method::ALL.map(Method::label).join(" | "),
        "---|".repeat(Method::ALL.len())
    );
    for p in t.participants() {
        out.push_str(&format!("| {p} |"));
        for m in Method::ALL {
            match t.cell(p, m) {
                Some(c) => {
                    let f = failures_text(c);
                    out.push_str(&format!(
                        " {}{} |",
                        success_text(c),
                        if f.is_empty() {
                            String::new()
                        } else {
                            format!("; {f}")
                        }
                    ));
                }
                None => out.push_str(" - |"),
            }
        }
        out.push('\n');
    }
    out
}

#[derive(Serialize)]
struct TableOneCsvRow<'a> {
    evaluation_job: i64,
    participant: &'a str,
    method: &'a str,
    successes: usize,
    trials: usize,
    success_rate: f64,
    wilson_low: f64,
    wilson_high: f64,
    failures: String,
}

/// Feasibility with vs without feedback of one participant.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityRow {
    /// Participant code.
    pub participant: String,
    /// Per-demonstration mean w of the accepted demonstrations with feedback, in order.
    pub with_feedback: Vec<f64>,
    /// The same without feedback.
    pub without_feedback: Vec<f64>,
    /// Welch's t-test (with − without).
    pub welch: Option<WelchTest>,
}

impl FeasibilityRow {
    /// Mean and SD of a side.
    pub fn side(&self, with_feedback: bool) -> (f64, f64) {
        mean_sd(if with_feedback {
            &self.with_feedback
        } else {
            &self.without_feedback
        })
    }
}

/// Per participant with accepted demonstrations: their mean w per condition, as the bench
/// scored them (the w each demonstrator was shown).
pub fn feasibility_rows(store: &Store) -> Result<Vec<FeasibilityRow>> {
    feasibility_rows_by(store, |d| d.mean_w)
}

/// [`feasibility_rows`] under the store's scoring `scoring_id` (a demonstration it did not score
/// is left out).
pub fn feasibility_rows_under(store: &Store, scoring_id: i64) -> Result<Vec<FeasibilityRow>> {
    let scores = store.demonstration_scores(scoring_id)?;
    feasibility_rows_by(store, |d| {
        scores
            .iter()
            .find(|s| s.demonstration_id == d.id)
            .and_then(|s| s.mean_w)
    })
}

fn feasibility_rows_by(
    store: &Store,
    mean_w: impl Fn(&crate::store::DemonstrationRow) -> Option<f64>,
) -> Result<Vec<FeasibilityRow>> {
    let mut out = Vec::new();
    for p in store.participants()? {
        let mut sides = [Vec::new(), Vec::new()];
        for (condition, d) in store.accepted_demonstrations(p.id)? {
            if let Some(w) = mean_w(&d) {
                sides[usize::from(condition == Condition::WithoutFeedback)].push(w);
            }
        }
        if sides.iter().all(Vec::is_empty) {
            continue;
        }
        let [with_feedback, without_feedback] = sides;
        out.push(FeasibilityRow {
            participant: p.code,
            welch: welch_t_test(&with_feedback, &without_feedback),
            with_feedback,
            without_feedback,
        });
    }
    Ok(out)
}

/// Which scorings a report's w came from: the bench's (shown in the feasibility table), and
/// the one Table I's policies were trained on.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoringProvenance {
    /// The bench scorings of the accepted demonstrations, each with how many it scored.
    pub shown: Vec<(ScoringRow, usize)>,
    /// Accepted demonstrations without a bench scoring.
    pub unscored: usize,
    /// Table I's policies' scoring: `None` without a Table I; `Some(None)` when not recorded.
    pub policies: Option<Option<ScoringRow>>,
    /// The feasibility table under the policies' scoring, when it is not the one shown.
    pub policies_rows: Option<Vec<FeasibilityRow>>,
}

impl ScoringProvenance {
    /// True when Table I's policies learned from another w than the one shown.
    pub fn differs(&self) -> bool {
        match &self.policies {
            Some(Some(p)) => self.shown.len() != 1 || self.shown[0].0.id != p.id,
            _ => false,
        }
    }

    /// The provenance in sentences, one per line (the Results screen shows the same lines).
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.shown.is_empty() && self.unscored == 0 && self.policies.is_none() {
            return out; // nothing recorded yet: nothing to say
        }
        match self.shown.as_slice() {
            [] => out.push("No accepted demonstration is scored yet.".into()),
            [(s, n)] => out.push(format!(
                "Feasibility as the bench scored it (the w each demonstrator was shown): {}, {n} accepted demonstrations.",
                s.describe()
            )),
            many => {
                out.push(format!(
                    "The accepted demonstrations were scored at the bench by {} scorings; their mean w are not comparable across scorings:",
                    many.len()
                ));
                out.extend(many.iter().map(|(s, n)| format!("- {}: {n} demonstrations", s.describe())));
            }
        }
        if self.unscored > 0 {
            out.push(format!(
                "{} accepted demonstrations carry no bench scoring.",
                self.unscored
            ));
        }
        match &self.policies {
            None => {}
            Some(None) => out.push(
                "The scoring Table I's policies were trained on is not recorded (evaluated before scorings were recorded)."
                    .into(),
            ),
            Some(Some(p)) if !self.differs() => out.push(format!(
                "Table I's policies were trained on the same scoring ({}).",
                p.describe()
            )),
            Some(Some(p)) => out.push(format!(
                "Table I's policies were trained on another scoring than the one shown: {}. Their demonstrations' feasibility under it is shown beside.",
                p.describe()
            )),
        }
        out
    }

    /// The provenance as a Markdown section (with the feasibility table under the policies'
    /// scoring when it differs).
    pub fn markdown(&self) -> String {
        let mut out = String::from("## Which models scored w\n\n");
        for l in self.lines() {
            out.push_str(&l);
            out.push_str(if l.starts_with("- ") { "\n" } else { "\n\n" });
        }
        if let (Some(rows), Some(Some(p))) = (&self.policies_rows, &self.policies) {
            out.push_str(&feasibility_markdown_titled(
                &format!(
                    "## Feasibility under the policies' scoring ({}; per-demonstration mean w of accepted demonstrations)",
                    p.describe()
                ),
                rows,
            ));
        }
        out
    }
}

/// Where the report's w came from ([`ScoringProvenance`]); `table` is Table I, when there is one.
pub fn scoring_provenance(store: &Store, table: Option<&TableOne>) -> Result<ScoringProvenance> {
    let scorings = store.scorings()?;
    let mut shown: Vec<(ScoringRow, usize)> = Vec::new();
    let mut unscored = 0;
    for p in store.participants()? {
        for (_, d) in store.accepted_demonstrations(p.id)? {
            match d.scoring_id.and_then(|id| scorings.iter().find(|s| s.id == id)) {
                Some(s) => match shown.iter_mut().find(|(x, _)| x.id == s.id) {
                    Some((_, n)) => *n += 1,
                    None => shown.push((s.clone(), 1)),
                },
                None => unscored += 1,
            }
        }
    }
    let policies = table.map(|t| {
        t.scoring_id
            .and_then(|id| scorings.iter().find(|s| s.id == id).cloned())
    });
    let mut out = ScoringProvenance {
        shown,
        unscored,
        policies,
        policies_rows: None,
    };
    if out.differs()
        && let Some(Some(p)) = &out.policies
    {
        out.policies_rows = Some(feasibility_rows_under(store, p.id)?);
    }
    Ok(out)
}

/// The feasibility table as Markdown.
pub fn feasibility_markdown(rows: &[FeasibilityRow]) -> String {
    feasibility_markdown_titled(
        "## Feasibility with vs without feedback (per-demonstration mean w of accepted demonstrations, as the bench scored them)",
        rows,
    )
}

fn feasibility_markdown_titled(title: &str, rows: &[FeasibilityRow]) -> String {
    let mut out = format!(
        "{title}\n\n| participant | with feedback | without feedback | Welch t | df | p |\n|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let with = mean_sd_text(r.side(true), r.with_feedback.len(), 3);
        let without = mean_sd_text(r.side(false), r.without_feedback.len(), 3);
        let (t, df, p) = r.welch.map_or(("-".into(), "-".into(), "-".into()), |w| {
            (
                format!("{:.2}", w.t),
                format!("{:.1}", w.df),
                format!("{:.4}", w.p_two_sided),
            )
        });
        out.push_str(&format!(
            "| {} | {with} | {without} | {t} | {df} | {p} |\n",
            r.participant
        ));
    }
    out
}

#[derive(Serialize)]
struct FeasibilityCsvRow<'a> {
    participant: &'a str,
    condition: &'a str,
    accepted_index: usize,
    mean_w: f64,
}

/// Size of the exported transition figure, and of one side of a trajectory figure, pixels.
pub const TRANSITION_SIZE_PX: (u32, u32) = (1000, 520);
/// One side of the trajectory figure, pixels.
pub const TRAJECTORY_PANEL_PX: (u32, u32) = (640, 560);

#[derive(Serialize)]
struct TransitionCsvRow {
    index: usize,
    mean_w_with_feedback: f64,
    sd_with_feedback: f64,
    participants_with_feedback: usize,
    mean_w_without_feedback: f64,
    sd_without_feedback: f64,
    participants_without_feedback: usize,
}

/// Write Table I (`table1.md`, `table1.csv`), the feasibility table (`feasibility.md`,
/// `feasibility.csv`, one row per demonstration), the transition (`transition.csv`,
/// `transition.png`) and one trajectory figure per participant (`trajectories_<code>.png`)
/// into `dir`. Returns the files written and notes on what could not be drawn (the trajectory
/// figures need a wgpu adapter; the tables never do).
pub fn write_study_tables(
    store: &Store,
    bench: &BenchConfig,
    dir: &Path,
) -> Result<(Vec<PathBuf>, Vec<String>)> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = Vec::new();
    if let Some(t) = table_one(store)? {
        let md = dir.join("table1.md");
        std::fs::write(&md, table_one_markdown(&t)).with_context(|| format!("writing {}", md.display()))?;
        let csv_path = dir.join("table1.csv");
        let mut w =
            csv::Writer::from_path(&csv_path).with_context(|| format!("writing {}", csv_path.display()))?;
        for c in &t.cells {
            w.serialize(TableOneCsvRow {
                evaluation_job: t.job_id,
                participant: &c.participant,
                method: c.method.slug(),
                successes: c.success.successes,
                trials: c.success.trials,
                success_rate: c.success.rate,
                wilson_low: c.success.low,
                wilson_high: c.success.high,
                failures: failures_text(c),
            })?;
        }
        w.flush()?;
        written.extend([md, csv_path]);
    }
    let rows = feasibility_rows(store)?;
    let provenance = scoring_provenance(store, table_one(store)?.as_ref())?;
    let md = dir.join("feasibility.md");
    std::fs::write(
        &md,
        format!("{}\n{}", provenance.markdown(), feasibility_markdown(&rows)),
    )
    .with_context(|| format!("writing {}", md.display()))?;
    let csv_path = dir.join("feasibility.csv");
    let mut w =
        csv::Writer::from_path(&csv_path).with_context(|| format!("writing {}", csv_path.display()))?;
    for r in &rows {
        for (condition, values) in [
            ("with_feedback", &r.with_feedback),
            ("without_feedback", &r.without_feedback),
        ] {
            for (i, v) in values.iter().enumerate() {
                w.serialize(FeasibilityCsvRow {
                    participant: &r.participant,
                    condition,
                    accepted_index: i + 1,
                    mean_w: *v,
                })?;
            }
        }
    }
    w.flush()?;
    written.extend([md, csv_path]);
    let points = figures::transition(store)?;
    let csv_path = dir.join("transition.csv");
    let mut w =
        csv::Writer::from_path(&csv_path).with_context(|| format!("writing {}", csv_path.display()))?;
    for p in &points {
        w.serialize(TransitionCsvRow {
            index: p.index,
            mean_w_with_feedback: p.with_feedback.0,
            sd_with_feedback: p.with_feedback.1,
            participants_with_feedback: p.with_feedback.2,
            mean_w_without_feedback: p.without_feedback.0,
            sd_without_feedback: p.without_feedback.1,
            participants_without_feedback: p.without_feedback.2,
        })?;
    }
    w.flush()?;
    let png = dir.join("transition.png");
    let img = figures::transition_chart(&points, TRANSITION_SIZE_PX.0, TRANSITION_SIZE_PX.1)
        .map_err(anyhow::Error::msg)?;
    fabco_render::export::save_png(&img, &png)?;
    written.extend([csv_path, png]);
    let mut notes = Vec::new();
    let with_demos: Vec<_> = rows.iter().map(|r| r.participant.clone()).collect();
    if !with_demos.is_empty() {
        match fabco_render::RenderContext::headless() {
            Ok(ctx) => {
                for p in store
                    .participants()?
                    .into_iter()
                    .filter(|p| with_demos.contains(&p.code))
                {
                    let img = figures::trajectory_figure(store, bench, p.id, TRAJECTORY_PANEL_PX, &ctx)?;
                    let file = dir.join(format!("trajectories_{}.png", p.code));
                    fabco_render::export::save_png(&img, &file)?;
                    written.push(file);
                }
            }
            Err(e) => notes.push(format!("trajectory figures not drawn: {e}")),
        }
    }
    Ok((written, notes))
}

/// "0.512 ± 0.081 (n 6)"; one value has no SD ("0.213 (n 1)") and none shows "–", so a table
/// never reads NaN.
pub fn mean_sd_text((mean, sd): (f64, f64), n: usize, digits: usize) -> String {
    match n {
        0 => "–".into(),
        1 => format!("{mean:.digits$} (n 1)"),
        _ => format!("{mean:.digits$} ± {sd:.digits$} (n {n})"),
    }
}

//! The study's report from the store, without any UI (the Results screen and `fabco report`
//! both call these): the store's adapter of learning's one report generator
//! (`fabco_learning::report`, which `fabco study` fills from a study in memory). Table I from
//! the newest finished evaluation job (by the same function as `fabco study`), feasibility with
//! vs without feedback per participant (per-demonstration mean w of the accepted
//! demonstrations), and which scorings that w came from; the figures (transition, trajectories)
//! in [`figures`].

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use fabco_learning::Method;
use fabco_learning::report::{ExtraFeasibility, StudyTables};
use fabco_learning::study::stages::statistics::table1;
use fabco_learning::study::{PolicyRollouts, SuccessCell};

use fabco_hw::BenchConfig;

use crate::store::{JobKind, JobState, ScoringRow, Store};

pub mod experiment_figure;
pub mod figures;

pub use fabco_learning::report::{
    FeasibilityRow, TransitionPoint, failures_text, mean_sd_text, success_text, transition,
};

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
    let mut values = Vec::new();
    for p in store.participants()? {
        for (condition, d) in store.accepted_demonstrations(p.id)? {
            if let Some(w) = mean_w(&d) {
                values.push((p.code.clone(), condition, w));
            }
        }
    }
    Ok(fabco_learning::report::feasibility_rows(
        values.iter().map(|(p, c, w)| (p.as_str(), *c, *w)),
    ))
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

/// The store's report tables (learning's [`StudyTables`]): Table I of the newest evaluation,
/// the feasibility as the bench scored it, which scorings that was, and the feasibility under
/// the policies' scoring beside it when that is another.
pub fn study_tables(store: &Store) -> Result<StudyTables> {
    let table = table_one(store)?;
    let provenance = scoring_provenance(store, table.as_ref())?;
    let extra_feasibility = match (&provenance.policies_rows, &provenance.policies) {
        (Some(rows), Some(Some(p))) => vec![ExtraFeasibility {
            title: format!(
                "Feasibility under the policies' scoring ({}; per-demonstration mean w of accepted demonstrations)",
                p.describe()
            ),
            rows: rows.clone(),
        }],
        _ => Vec::new(),
    };
    Ok(StudyTables {
        table1_source: table.as_ref().map(|t| format!("evaluation job {}", t.job_id)),
        table1: table.map(|t| t.cells).unwrap_or_default(),
        scoring_lines: provenance.lines(),
        feasibility_source: "accepted demonstrations, as the bench scored them".into(),
        feasibility: feasibility_rows(store)?,
        extra_feasibility,
    })
}

/// Size of the exported transition figure, and of one side of a trajectory figure, pixels.
pub const TRANSITION_SIZE_PX: (u32, u32) = (1000, 520);
/// One side of the trajectory figure, pixels.
pub const TRAJECTORY_PANEL_PX: (u32, u32) = (640, 560);

/// Write the report's tables (learning's [`StudyTables::write`]: `table1.md`/`.csv`,
/// `feasibility.md`/`.csv`, `transition.md`/`.csv`), the transition figure
/// (`transition.png`) and one trajectory figure per participant (`trajectories_<code>.png`)
/// into `dir`, from `tables` ([`study_tables`] of `store`). Returns the files written and notes
/// on what could not be drawn (the trajectory figures need a wgpu adapter; the tables never do).
pub fn write_study_tables(
    store: &Store,
    tables: &StudyTables,
    bench: &BenchConfig,
    dir: &Path,
) -> Result<(Vec<PathBuf>, Vec<String>)> {
    let mut written = tables
        .write(dir)
        .with_context(|| format!("writing the report's tables into {}", dir.display()))?;
    written.push(figures::write_transition_png(
        &tables.transition(),
        &dir.join("transition.png"),
    )?);
    let mut notes = Vec::new();
    let with_demos: Vec<_> = tables.feasibility.iter().map(|r| r.participant.clone()).collect();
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

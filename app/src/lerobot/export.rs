//! Store → LeRobot v3 dataset: every accepted (and, unless asked otherwise, redone)
//! demonstration of the chosen participants and conditions becomes an episode; every control
//! step a frame with its state, the IDM's action label and its feasibility.
//!
//! The dataset is written into `<out>.partial` and renamed to `<out>` at the end, so a failed
//! or killed export leaves no half dataset behind, and an existing non-empty folder is refused.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::columns::Columns;
use super::features::{self as f, FEATURES, Info, TASK};
use super::stats::{FLOAT_STAT_KEYS, FeatureStats};
use super::{EPISODES_FILE, FABCO_META_FILE, LeRobotError, LeRobotResult, TASKS_FILE};
use crate::domain::{AttemptStatus, Condition};
use crate::store::{ModelRow, Store, StoredDemonstration};

/// Which demonstrations to export.
#[derive(Debug, Clone, Default)]
pub struct ExportFilter {
    /// Participant codes (all when empty).
    pub participants: Vec<String>,
    /// One condition (both when absent).
    pub condition: Option<Condition>,
    /// Leave out demonstrations the demonstrator chose to redo.
    pub accepted_only: bool,
    /// Leave out whole episodes whose mean w is below this (in [0, 1]): a stock policy trained
    /// on the feasible part. Episodes, not frames, so no episode has holes in time.
    pub min_feasibility: Option<f64>,
}

impl ExportFilter {
    /// Check the filter before any work.
    pub fn validate(&self) -> LeRobotResult<()> {
        if let Some(w) = self.min_feasibility
            && !(0.0..=1.0).contains(&w)
        {
            return Err(LeRobotError::Invalid {
                path: "--min-feasibility".into(),
                reason: format!("{w} is outside [0, 1] (nothing was written)"),
            });
        }
        Ok(())
    }
}

/// What a policy should see of the task's environment, the same in every frame: the vial
/// opening's pose (position in the frame of the states, m; rotation vector, rad) and its
/// diameter, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentState(pub [f64; 7]);

impl EnvironmentState {
    /// The environment of `bench`'s task scene.
    pub fn of_bench(bench: &fabco_hw::BenchConfig) -> Self {
        let scene = fabco_hw::TaskScene::new(bench);
        let c = scene.opening_centre_m();
        Self([c.x, c.y, c.z, 0.0, 0.0, 0.0, scene.scene.vial_opening_diameter_m])
    }
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportSummary {
    /// The dataset folder.
    pub dir: PathBuf,
    /// Episodes written.
    pub episodes: usize,
    /// Frames written.
    pub frames: usize,
    /// Attempts left out because they have no scored steps (rejected by tracking).
    pub skipped_unscored: usize,
    /// Episodes left out by `--min-feasibility`.
    pub below_min_feasibility: usize,
}

/// One episode before writing.
struct Episode {
    participant: String,
    condition: Condition,
    demo: StoredDemonstration,
    period_s: f64,
    /// The model set of its bench scoring ([`fabco_learning::Scoring`]), when recorded.
    model_set_sha256: Option<String>,
    /// A synthetic demonstrator's: its habit tags are ground truth (clean steps are clean).
    habit_known: bool,
    /// Its steps were judged against the arm's limits when stored.
    infeasibility_known: bool,
}

/// Frame-wise values of one feature, as f64 for statistics.
type FeatureValues = Vec<f64>;

/// Provenance of an export (`meta/fabco.json`).
#[derive(Debug, Serialize)]
struct Provenance<'a> {
    made_by: String,
    store: String,
    exported_at_unix_s: f64,
    participants: &'a [String],
    condition: Option<&'static str>,
    accepted_only: bool,
    min_feasibility: Option<f64>,
    episodes_below_min_feasibility: usize,
    control_period_s: f64,
    models: Vec<ModelRef>,
    columns: HashMap<&'static str, &'static str>,
}

#[derive(Debug, Serialize)]
struct ModelRef {
    id: i64,
    kind: crate::store::ModelKind,
    sha256: String,
    path: String,
}

/// The episodes `filter` keeps, the attempts without scored steps, and the episodes below its
/// `min_feasibility`.
fn collect_episodes(store: &Store, filter: &ExportFilter) -> LeRobotResult<(Vec<Episode>, usize, usize)> {
    let mut participants = store.participants()?;
    participants.sort_by(|a, b| a.code.cmp(&b.code));
    for code in &filter.participants {
        if !participants.iter().any(|p| &p.code == code) {
            return Err(LeRobotError::invalid(
                store.path(),
                format!("no participant `{code}` in the store"),
            ));
        }
    }
    let mut sessions = store.sessions()?;
    sessions.sort_by_key(|s| s.order_index);
    let scorings = store.scorings()?;
    let mut out = Vec::new();
    let (mut skipped, mut below) = (0usize, 0usize);
    for p in participants
        .iter()
        .filter(|p| filter.participants.is_empty() || filter.participants.contains(&p.code))
    {
        for s in sessions
            .iter()
            .filter(|s| s.participant_id == p.id && filter.condition.is_none_or(|c| c == s.condition))
        {
            for d in store.demonstrations(s.id)? {
                let keep = match d.status {
                    AttemptStatus::Accepted => true,
                    AttemptStatus::Redone => !filter.accepted_only,
                    AttemptStatus::Rejected => false,
                };
                if !keep {
                    continue;
                }
                let steps = store.demonstration_steps(d.id)?;
                let demo = StoredDemonstration { row: d, steps };
                let scored = demo.steps.len() >= 2 && demo.steps.iter().all(|st| st.w.is_some());
                if !scored {
                    skipped += 1;
                    continue;
                }
                if let Some(min) = filter.min_feasibility
                    && demo.row.mean_w.is_none_or(|w| w < min)
                {
                    below += 1;
                    continue;
                }
                let period_s = demo
                    .row
                    .control_period_s
                    .unwrap_or(demo.steps[1].time_s - demo.steps[0].time_s);
                let model_set_sha256 = demo
                    .row
                    .scoring_id
                    .and_then(|id| scorings.iter().find(|x| x.id == id))
                    .filter(|x| x.scoring.is_recorded())
                    .map(|x| x.scoring.model_set_sha256.clone());
                let infeasibility_known = demo.steps.iter().all(|st| st.infeasibility_judged);
                out.push(Episode {
                    participant: p.code.clone(),
                    condition: s.condition,
                    demo,
                    period_s,
                    model_set_sha256,
                    habit_known: p.synthetic_profile_toml.is_some(),
                    infeasibility_known,
                });
            }
        }
    }
    Ok((out, skipped, below))
}

/// The frames of the episodes, one value vector per feature (in [`FEATURES`] order).
fn frame_values(episodes: &[Episode], fps: u32, environment: &EnvironmentState) -> Vec<FeatureValues> {
    let mut cols: Vec<FeatureValues> = vec![Vec::new(); FEATURES.len()];
    let mut index = 0i64;
    for (e, ep) in episodes.iter().enumerate() {
        let n = ep.demo.steps.len();
        let mut held = [0.0; 6];
        for (t, st) in ep.demo.steps.iter().enumerate() {
            let action = st.idm_action.filter(|_| t + 1 < n);
            // The last frame (no next pose, no label) holds the command before it, as a
            // LeRobot recorder writes the last action it sent.
            if let Some(a) = action {
                held = a;
            }
            let code = |known: bool, c: Option<i64>| if known { c.unwrap_or(0) } else { -1 } as f64;
            let row: [Vec<f64>; 16] = [
                st.interface.iter().chain(&st.pipette).copied().collect(),
                environment.0.to_vec(),
                held.to_vec(),
                vec![f64::from(u8::from(action.is_some()))],
                vec![st.w.unwrap_or(0.0)],
                st.residual.unwrap_or([0.0; 6]).to_vec(),
                vec![f64::from(u8::from(st.valid.unwrap_or(false)))],
                vec![f64::from(u8::from(st.tracked))],
                vec![st.gripper_opening_m],
                vec![code(ep.habit_known, st.habit.map(fabco_hw::sim::HabitKind::code))],
                vec![code(
                    ep.infeasibility_known,
                    st.infeasibility.map(fabco_hw::InfeasibilityKind::code),
                )],
                vec![t as f64 / f64::from(fps)],
                vec![t as f64],
                vec![e as f64],
                vec![index as f64],
                vec![0.0],
            ];
            for (c, v) in cols.iter_mut().zip(row) {
                c.extend(v);
            }
            index += 1;
        }
    }
    cols
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|x| *x as f32).collect()
}

/// Round every value to what its column stores (float32 features), so statistics describe the
/// stored numbers.
fn as_stored(cols: &mut [FeatureValues]) {
    for (spec, c) in FEATURES.iter().zip(cols.iter_mut()) {
        if spec.dtype == f::Dtype::Float32 {
            for x in c.iter_mut() {
                *x = f64::from(*x as f32);
            }
        }
    }
}

fn write_data(path: &Path, cols: &[FeatureValues]) -> LeRobotResult<()> {
    let mut c = Columns::default();
    for (spec, v) in FEATURES.iter().zip(cols) {
        match (spec.dtype, spec.width) {
            (f::Dtype::Float32, 1) => c.f32(spec.key, to_f32(v)),
            (f::Dtype::Float32, w) => c.f32_vectors(spec.key, w, to_f32(v)),
            (f::Dtype::Int64, _) => c.i64(spec.key, v.iter().map(|x| Some(*x as i64)).collect()),
            (f::Dtype::Bool, _) => c.bool(spec.key, v.iter().map(|x| *x > 0.5).collect()),
        }
    }
    c.write(path, HashMap::new())
}

fn write_episodes(path: &Path, episodes: &[Episode], cols: &[FeatureValues]) -> LeRobotResult<()> {
    let mut c = Columns::default();
    let n = episodes.len();
    let lengths: Vec<i64> = episodes.iter().map(|e| e.demo.steps.len() as i64).collect();
    let mut from = Vec::with_capacity(n);
    let mut acc = 0i64;
    for l in &lengths {
        from.push(acc);
        acc += l;
    }
    c.i64("episode_index", (0..n as i64).map(Some).collect());
    c.string_lists("tasks", &vec![vec![TASK.to_owned()]; n]);
    c.i64("length", lengths.iter().map(|l| Some(*l)).collect());
    c.i64("data/chunk_index", vec![Some(0); n]);
    c.i64("data/file_index", vec![Some(0); n]);
    c.i64("dataset_from_index", from.iter().map(|x| Some(*x)).collect());
    c.i64(
        "dataset_to_index",
        from.iter().zip(&lengths).map(|(a, l)| Some(a + l)).collect(),
    );
    // Per-episode statistics of every feature, as LeRobot keeps them.
    for (spec, v) in FEATURES.iter().zip(cols) {
        let per: Vec<FeatureStats> = from
            .iter()
            .zip(&lengths)
            .map(|(a, l)| {
                let (a, l) = (*a as usize * spec.width, *l as usize * spec.width);
                FeatureStats::of(&v[a..a + l], spec.width)
            })
            .collect();
        for (k, name) in FLOAT_STAT_KEYS.iter().enumerate() {
            let rows: Vec<Vec<f64>> = per.iter().map(|s| s.float_stats()[k].to_vec()).collect();
            c.f64_lists(&format!("stats/{}/{name}", spec.key), &rows);
        }
        let counts: Vec<Vec<i64>> = per.iter().map(|s| vec![s.count[0] as i64]).collect();
        c.i64_lists(&format!("stats/{}/count", spec.key), &counts);
    }
    c.i64("meta/episodes/chunk_index", vec![Some(0); n]);
    c.i64("meta/episodes/file_index", vec![Some(0); n]);
    // The project's own per-episode columns.
    c.string(
        "participant",
        episodes.iter().map(|e| Some(e.participant.clone())).collect(),
    );
    c.string(
        "condition",
        episodes
            .iter()
            .map(|e| Some(e.condition.as_str().to_owned()))
            .collect(),
    );
    c.bool(
        "feedback_shown",
        episodes.iter().map(|e| e.demo.row.feedback_shown).collect(),
    );
    c.string(
        "status",
        episodes
            .iter()
            .map(|e| Some(e.demo.row.status.as_str().to_owned()))
            .collect(),
    );
    c.f64(
        "mean_feasibility",
        episodes.iter().map(|e| e.demo.row.mean_w).collect(),
    );
    c.f64(
        "share_below_half",
        episodes.iter().map(|e| e.demo.row.share_below_half).collect(),
    );
    c.string(
        "stop_reason",
        episodes
            .iter()
            .map(|e| Some(e.demo.row.stop_reason.as_str().to_owned()))
            .collect(),
    );
    c.string(
        "insertion_outcome",
        episodes
            .iter()
            .map(|e| e.demo.row.insertion_outcome.map(|o| o.as_str().to_owned()))
            .collect(),
    );
    c.i64(
        "attempt",
        episodes.iter().map(|e| Some(e.demo.row.attempt)).collect(),
    );
    c.i64(
        "accepted_index",
        episodes.iter().map(|e| e.demo.row.accepted_index).collect(),
    );
    c.f64(
        "control_period_s",
        episodes.iter().map(|e| Some(e.period_s)).collect(),
    );
    c.f64(
        "first_step_time_s",
        episodes
            .iter()
            .map(|e| e.demo.steps.first().map(|s| s.time_s))
            .collect(),
    );
    c.f64("sigma_w", episodes.iter().map(|e| e.demo.row.sigma_w).collect());
    c.string(
        "residual_norm",
        episodes
            .iter()
            .map(|e| e.demo.row.residual_norm.map(|n| n.as_str().to_owned()))
            .collect(),
    );
    c.string(
        "model_set_sha256",
        episodes.iter().map(|e| e.model_set_sha256.clone()).collect(),
    );
    c.i64(
        "idm_model_id",
        episodes.iter().map(|e| e.demo.row.idm_model_id).collect(),
    );
    c.i64(
        "fdm_model_id",
        episodes.iter().map(|e| e.demo.row.fdm_model_id).collect(),
    );
    c.i64(
        "store_demonstration_id",
        episodes.iter().map(|e| Some(e.demo.row.id)).collect(),
    );
    c.write(path, HashMap::new())
}

/// pandas' schema metadata that makes `task` the index of `tasks.parquet`, as
/// `DataFrame.to_parquet` writes it.
fn pandas_index_metadata() -> HashMap<String, String> {
    let pandas = serde_json::json!({
        "index_columns": ["task"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode",
                            "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
             "numpy_type": "int64", "metadata": null},
            {"name": "task", "field_name": "task", "pandas_type": "unicode",
             "numpy_type": "object", "metadata": null}
        ],
        "creator": {"library": "fabco", "version": env!("CARGO_PKG_VERSION")},
        "pandas_version": "2.2.3"
    });
    HashMap::from([("pandas".to_owned(), pandas.to_string())])
}

fn write_json(path: &Path, value: &impl Serialize) -> LeRobotResult<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| LeRobotError::invalid(path, e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|e| LeRobotError::io(path, e))
}

/// The frames per second of the episodes: one control period for all, an integer rate.
fn common_fps(episodes: &[Episode]) -> LeRobotResult<u32> {
    let period = episodes[0].period_s;
    if let Some(e) = episodes.iter().find(|e| (e.period_s - period).abs() > 1e-9) {
        return Err(LeRobotError::Invalid {
            path: "the store".into(),
            reason: format!(
                "demonstrations with control periods {period} s and {} s cannot share a dataset (one fps); \
                 export them separately with --participant / --condition",
                e.period_s
            ),
        });
    }
    let fps = (1.0 / period).round();
    if !(1.0..=10_000.0).contains(&fps) || (fps * period - 1.0).abs() > 1e-6 {
        return Err(LeRobotError::Invalid {
            path: "the store".into(),
            reason: format!("a control period of {period} s is not a whole number of frames per second"),
        });
    }
    Ok(fps as u32)
}

/// Export `store`'s demonstrations chosen by `filter` into a new dataset folder `out`, every
/// frame with `environment`.
pub fn export_dataset(
    store: &Store,
    filter: &ExportFilter,
    environment: &EnvironmentState,
    out: &Path,
) -> LeRobotResult<ExportSummary> {
    filter.validate()?;
    if out.exists()
        && std::fs::read_dir(out)
            .map_err(|e| LeRobotError::io(out, e))?
            .next()
            .is_some()
    {
        return Err(LeRobotError::invalid(
            out,
            "exists and is not empty; choose a new folder (nothing was written)",
        ));
    }
    let (episodes, skipped, below) = collect_episodes(store, filter)?;
    if episodes.is_empty() {
        return Err(LeRobotError::invalid(
            store.path(),
            format!(
                "no scored demonstrations match{} (nothing was written)",
                if below > 0 {
                    format!(" ({below} below --min-feasibility)")
                } else {
                    String::new()
                }
            ),
        ));
    }
    let fps = common_fps(&episodes)?;
    let mut cols = frame_values(&episodes, fps, environment);
    as_stored(&mut cols);
    let frames = episodes.iter().map(|e| e.demo.steps.len()).sum::<usize>();

    let partial = PathBuf::from(format!("{}.partial", out.display()));
    if partial.exists() {
        std::fs::remove_dir_all(&partial).map_err(|e| LeRobotError::io(&partial, e))?;
    }
    let meta = partial.join("meta");
    std::fs::create_dir_all(&meta).map_err(|e| LeRobotError::io(&meta, e))?;
    let info = Info::new(fps, episodes.len() as u64, frames as u64);
    write_json(&meta.join("info.json"), &info)?;
    let stats: HashMap<&str, FeatureStats> = FEATURES
        .iter()
        .zip(&cols)
        .map(|(spec, v)| (spec.key, FeatureStats::of(v, spec.width)))
        .collect();
    write_json(&meta.join("stats.json"), &stats)?;
    let mut tasks = Columns::default();
    tasks.i64("task_index", vec![Some(0)]);
    tasks.string("task", vec![Some(TASK.to_owned())]);
    tasks.write(&partial.join(TASKS_FILE), pandas_index_metadata())?;
    write_episodes(&partial.join(EPISODES_FILE), &episodes, &cols)?;
    write_data(&partial.join(info.data_file(0, 0)), &cols)?;

    let used: Vec<i64> = episodes
        .iter()
        .flat_map(|e| [e.demo.row.idm_model_id, e.demo.row.fdm_model_id])
        .flatten()
        .collect();
    let models: Vec<ModelRow> = store
        .models()?
        .into_iter()
        .filter(|m| used.contains(&m.id))
        .collect();
    write_json(
        &meta.join(FABCO_META_FILE),
        &Provenance {
            made_by: format!("fabco {}", env!("CARGO_PKG_VERSION")),
            store: store.path().display().to_string(),
            exported_at_unix_s: crate::store::now_unix_s(),
            participants: &filter.participants,
            condition: filter.condition.map(Condition::as_str),
            accepted_only: filter.accepted_only,
            min_feasibility: filter.min_feasibility,
            episodes_below_min_feasibility: below,
            control_period_s: 1.0 / f64::from(fps),
            models: models
                .into_iter()
                .map(|m| ModelRef {
                    id: m.id,
                    kind: m.kind,
                    sha256: m.sha256,
                    path: m.path,
                })
                .collect(),
            columns: super::column_docs(),
        },
    )?;
    if out.exists() {
        std::fs::remove_dir(out).map_err(|e| LeRobotError::io(out, e))?;
    }
    std::fs::rename(&partial, out).map_err(|e| LeRobotError::io(out, e))?;
    Ok(ExportSummary {
        dir: out.to_path_buf(),
        episodes: episodes.len(),
        frames,
        skipped_unscored: skipped,
        below_min_feasibility: below,
    })
}

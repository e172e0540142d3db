//! The study's results as files: `report.md` and one CSV per table, each written by
//! `csv::Writer` from a `Serialize` row type whose field names are the header.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::results::StudyResults;
use crate::error::{LearningResult, io_err};

/// A row of `table1.csv`.
#[derive(Debug, Serialize)]
struct Table1Row<'a> {
    participant: &'a str,
    method: &'a str,
    successes: usize,
    trials: usize,
    rate: f64,
    ci95_low: f64,
    ci95_high: f64,
    /// `reason:count;reason:count`.
    failures: String,
}

/// A row of `feasibility.csv`.
#[derive(Debug, Serialize)]
struct FeasibilityRow<'a> {
    participant: &'a str,
    mean_w_feedback: f64,
    sd_w_feedback: f64,
    mean_w_no_feedback: f64,
    sd_w_no_feedback: f64,
    welch_t: f64,
    welch_df: f64,
    p_two_sided: f64,
}

/// A row of `transition.csv`.
#[derive(Debug, Serialize)]
struct TransitionCsvRow {
    index: usize,
    mean_w_feedback: f64,
    var_w_feedback: f64,
    mean_w_no_feedback: f64,
    var_w_no_feedback: f64,
}

/// A row of `demonstration_summary.csv`.
#[derive(Debug, Serialize)]
struct DemonstrationSummaryRow<'a> {
    participant: &'a str,
    feedback: bool,
    demonstrations: usize,
    inserted: usize,
    /// `outcome:count;outcome:count`.
    failures: String,
    mean_rows: f64,
    mean_near_vial_rows: f64,
    rejected_attempts: usize,
}

/// The row of `sigma_w.csv`.
#[derive(Debug, Serialize)]
struct SigmaRow {
    sigma_w_in_use: f64,
    mean_robot_w_in_use: f64,
    sigma_w_calibrated: f64,
    mean_robot_w_calibrated: f64,
    quantile: f64,
    w_at_quantile: f64,
    residual_at_quantile: f64,
    median_residual: f64,
    transitions: usize,
}

/// One step of a demonstration in `demonstrations.csv`. (The pose columns are spelled out here
/// and in [`RolloutStepRow`]: csv's serializer writes no nested or flattened structs.)
#[derive(Debug, Serialize)]
struct DemonstrationStepRow<'a> {
    participant: &'a str,
    feedback: bool,
    index: usize,
    session: usize,
    step: usize,
    time_s: f64,
    x_m: f64,
    y_m: f64,
    z_m: f64,
    rx_rad: f64,
    ry_rad: f64,
    rz_rad: f64,
    pip_x_m: f64,
    pip_y_m: f64,
    pip_z_m: f64,
    pip_rx_rad: f64,
    pip_ry_rad: f64,
    pip_rz_rad: f64,
    gripper_m: f64,
    tracked: bool,
    w: f64,
    res_x: f64,
    res_y: f64,
    res_z: f64,
    res_rx: f64,
    res_ry: f64,
    res_rz: f64,
    /// The habit injected into the row (the pause included), empty for a clean row.
    habit: &'a str,
    /// The arm limit the transition leaving the row breaks, empty when feasible.
    infeasibility: &'a str,
}

/// One step of a rollout in `rollouts.csv` (the twist the safety layer sent; 0 on the last).
#[derive(Debug, Serialize)]
struct RolloutStepRow<'a> {
    participant: &'a str,
    method: &'a str,
    trial: usize,
    step: usize,
    x_m: f64,
    y_m: f64,
    z_m: f64,
    rx_rad: f64,
    ry_rad: f64,
    rz_rad: f64,
    pip_x_m: f64,
    pip_y_m: f64,
    pip_z_m: f64,
    pip_rx_rad: f64,
    pip_ry_rad: f64,
    pip_rz_rad: f64,
    vx_mps: f64,
    vy_mps: f64,
    vz_mps: f64,
    wx_radps: f64,
    wy_radps: f64,
    wz_radps: f64,
    outcome: &'a str,
}

/// `reason:count;reason:count`.
fn join_counts(counts: &[(String, usize)]) -> String {
    counts
        .iter()
        .map(|(l, n)| format!("{l}:{n}"))
        .collect::<Vec<_>>()
        .join(";")
}

/// Write `rows` as a CSV file at `path` (header from the row type).
fn write_csv<R: Serialize>(path: &Path, rows: impl IntoIterator<Item = R>) -> LearningResult<()> {
    let fail = |e: csv::Error| io_err(path)(e.into());
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    for r in rows {
        w.serialize(r).map_err(fail)?;
    }
    w.flush().map_err(io_err(path))
}

impl StudyResults {
    /// Write `report.md`, `table1.csv`, `feasibility.csv`, `transition.csv`,
    /// `demonstration_summary.csv`, `sigma_w.csv`,
    /// `demonstrations.csv` (every step of every demonstration with its w and residual) and
    /// `rollouts.csv` (every step of every rollout) into `dir`.
    pub fn write(&self, dir: &Path) -> LearningResult<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let path = |name: &str| dir.join(name);
        let report = path("report.md");
        std::fs::write(&report, self.markdown()).map_err(io_err(&report))?;

        write_csv(
            &path("table1.csv"),
            self.table1.iter().map(|c| Table1Row {
                participant: &c.participant,
                method: c.method.slug(),
                successes: c.success.successes,
                trials: c.success.trials,
                rate: c.success.rate,
                ci95_low: c.success.low,
                ci95_high: c.success.high,
                failures: join_counts(&c.failures),
            }),
        )?;
        write_csv(
            &path("feasibility.csv"),
            self.feasibility_comparison.iter().map(|c| {
                let (welch_t, welch_df, p_two_sided) = c
                    .welch
                    .map_or((f64::NAN, f64::NAN, f64::NAN), |w| (w.t, w.df, w.p_two_sided));
                FeasibilityRow {
                    participant: &c.participant,
                    mean_w_feedback: c.with_feedback.0,
                    sd_w_feedback: c.with_feedback.1,
                    mean_w_no_feedback: c.without_feedback.0,
                    sd_w_no_feedback: c.without_feedback.1,
                    welch_t,
                    welch_df,
                    p_two_sided,
                }
            }),
        )?;
        write_csv(
            &path("transition.csv"),
            self.transition.iter().map(|r| TransitionCsvRow {
                index: r.index,
                mean_w_feedback: r.mean_with_feedback,
                var_w_feedback: r.var_with_feedback,
                mean_w_no_feedback: r.mean_without_feedback,
                var_w_no_feedback: r.var_without_feedback,
            }),
        )?;
        write_csv(
            &path("demonstration_summary.csv"),
            self.demonstration_summary
                .iter()
                .map(|d| DemonstrationSummaryRow {
                    participant: &d.participant,
                    feedback: d.feedback,
                    demonstrations: d.demonstrations,
                    inserted: d.inserted,
                    failures: join_counts(&d.failures),
                    mean_rows: d.mean_rows,
                    mean_near_vial_rows: d.mean_near_vial_rows,
                    rejected_attempts: d.rejected_attempts,
                }),
        )?;
        let c = &self.calibration;
        write_csv(
            &path("sigma_w.csv"),
            [SigmaRow {
                sigma_w_in_use: c.sigma_w_in_use,
                mean_robot_w_in_use: c.mean_robot_w_in_use,
                sigma_w_calibrated: c.sigma_w,
                mean_robot_w_calibrated: c.mean_robot_w_at_calibrated,
                quantile: c.quantile,
                w_at_quantile: c.w_at_quantile,
                residual_at_quantile: c.residual_at_quantile,
                median_residual: c.median_residual,
                transitions: c.transitions,
            }],
        )?;
        write_csv(
            &path("demonstrations.csv"),
            self.demonstrations.iter().flat_map(|d| {
                let dm = &d.demonstration;
                let res = d.feasibility.pose_residual();
                (0..dm.len()).map(move |k| {
                    let (r, p, q) = (res[k], dm.interface[k], dm.pipette[k]);
                    DemonstrationStepRow {
                        participant: &d.participant,
                        feedback: d.feedback,
                        index: d.index,
                        session: d.session,
                        step: k,
                        time_s: dm.time_secs[k],
                        x_m: p[0],
                        y_m: p[1],
                        z_m: p[2],
                        rx_rad: p[3],
                        ry_rad: p[4],
                        rz_rad: p[5],
                        pip_x_m: q[0],
                        pip_y_m: q[1],
                        pip_z_m: q[2],
                        pip_rx_rad: q[3],
                        pip_ry_rad: q[4],
                        pip_rz_rad: q[5],
                        gripper_m: dm.gripper_opening_m[k],
                        tracked: dm.tracked[k],
                        w: d.feasibility.pose_w[k],
                        res_x: r[0],
                        res_y: r[1],
                        res_z: r[2],
                        res_rx: r[3],
                        res_ry: r[4],
                        res_rz: r[5],
                        habit: d.habit_tags.get(k).copied().flatten().map_or("", |h| h.as_str()),
                        infeasibility: d
                            .infeasibility_tags
                            .get(k)
                            .copied()
                            .flatten()
                            .map_or("", |x| x.as_str()),
                    }
                })
            }),
        )?;
        write_csv(
            &path("rollouts.csv"),
            self.policies.iter().flat_map(|pr| {
                pr.rollouts.iter().flat_map(move |r| {
                    (0..r.tcp.len()).map(move |k| {
                        let v = r.sent.get(k).copied().unwrap_or([0.0; 6]);
                        let (p, q) = (r.tcp[k], r.pipette[k]);
                        RolloutStepRow {
                            participant: &pr.participant,
                            method: pr.method.slug(),
                            trial: r.trial,
                            step: k,
                            x_m: p[0],
                            y_m: p[1],
                            z_m: p[2],
                            rx_rad: p[3],
                            ry_rad: p[4],
                            rz_rad: p[5],
                            pip_x_m: q[0],
                            pip_y_m: q[1],
                            pip_z_m: q[2],
                            pip_rx_rad: q[3],
                            pip_ry_rad: q[4],
                            pip_rz_rad: q[5],
                            vx_mps: v[0],
                            vy_mps: v[1],
                            vz_mps: v[2],
                            wx_radps: v[3],
                            wy_radps: v[4],
                            wz_radps: v[5],
                            outcome: r.outcome.label(),
                        }
                    })
                })
            }),
        )?;
        Ok([
            "report.md",
            "table1.csv",
            "feasibility.csv",
            "transition.csv",
            "demonstration_summary.csv",
            "sigma_w.csv",
            "demonstrations.csv",
            "rollouts.csv",
        ]
        .into_iter()
        .map(path)
        .collect())
    }
}

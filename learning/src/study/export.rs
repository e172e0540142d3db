//! The study's results as files: `report.md`, the report's tables (`crate::report`), and the
//! study's own CSVs, each written from a `Serialize` row type whose field names are the header.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::results::StudyResults;
use crate::error::{LearningResult, io_err};
use crate::report::write_rows;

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

impl StudyResults {
    /// Write `report.md`, the report's tables (`table1.md`/`.csv`, `feasibility.md`/`.csv`,
    /// `transition.md`/`.csv`, as `fabco report` writes them from a store),
    /// `demonstration_summary.csv`, `sigma_w.csv`, `demonstrations.csv` (every step of every
    /// demonstration with its w and residual) and `rollouts.csv` (every step of every rollout)
    /// into `dir`; returns the files written.
    pub fn write(&self, dir: &Path) -> LearningResult<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let report = dir.join("report.md");
        std::fs::write(&report, self.markdown()).map_err(io_err(&report))?;
        let mut written = vec![report];
        written.extend(self.tables().write(dir)?);
        written.push(self.write_demonstration_summary(&dir.join("demonstration_summary.csv"))?);
        written.push(self.write_sigma_w(&dir.join("sigma_w.csv"))?);
        written.push(self.write_demonstration_steps(&dir.join("demonstrations.csv"))?);
        written.push(self.write_rollout_steps(&dir.join("rollouts.csv"))?);
        Ok(written)
    }

    fn write_demonstration_summary(&self, path: &Path) -> LearningResult<PathBuf> {
        write_rows(
            path,
            self.demonstration_summary
                .iter()
                .map(|d| DemonstrationSummaryRow {
                    participant: &d.participant,
                    feedback: d.condition.shows_feedback(),
                    demonstrations: d.demonstrations,
                    inserted: d.inserted,
                    failures: join_counts(&d.failures),
                    mean_rows: d.mean_rows,
                    mean_near_vial_rows: d.mean_near_vial_rows,
                    rejected_attempts: d.rejected_attempts,
                }),
        )
    }

    fn write_sigma_w(&self, path: &Path) -> LearningResult<PathBuf> {
        let c = &self.calibration;
        write_rows(
            path,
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
        )
    }

    fn write_demonstration_steps(&self, path: &Path) -> LearningResult<PathBuf> {
        write_rows(
            path,
            self.demonstrations.iter().flat_map(|d| {
                let dm = &d.demonstration;
                let res = d.feasibility.pose_residual();
                (0..dm.len()).map(move |k| {
                    let (r, p, q) = (res[k], dm.interface[k], dm.pipette[k]);
                    DemonstrationStepRow {
                        participant: &d.participant,
                        feedback: d.condition.shows_feedback(),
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
        )
    }

    fn write_rollout_steps(&self, path: &Path) -> LearningResult<PathBuf> {
        write_rows(
            path,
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
        )
    }
}

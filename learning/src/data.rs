//! Robot-motion datasets: CSV storage, the split by trajectory, min-max normalisation and
//! the sample tables of the inverse and forward dynamics models.

use std::path::Path;

use fabco_hw::{POSE_DIM, Pose6, RobotTrajectory};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult, io_err};

/// Columns of the robot-motion CSV file, in order.
pub const CSV_HEADER: [&str; 14] = [
    "trajectory",
    "step",
    "x_m",
    "y_m",
    "z_m",
    "rx_rad",
    "ry_rad",
    "rz_rad",
    "vx_mps",
    "vy_mps",
    "vz_mps",
    "wx_radps",
    "wy_radps",
    "wz_radps",
];

/// Robot motion recorded on a bench: a list of trajectories.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotDataset {
    /// The trajectories, in recording order.
    pub trajectories: Vec<RobotTrajectory>,
}

impl RobotDataset {
    /// Write as CSV (one row per sample, see [`CSV_HEADER`]). Written to a temporary file
    /// first and renamed, so an existing file is never left half-written.
    pub fn save_csv(&self, path: &Path) -> LearningResult<()> {
        let tmp = path.with_extension("csv.partial");
        {
            let mut w = csv::Writer::from_path(&tmp).map_err(|e| csv_err(&tmp, 0, &e))?;
            w.write_record(CSV_HEADER).map_err(|e| csv_err(&tmp, 0, &e))?;
            for (i, traj) in self.trajectories.iter().enumerate() {
                for (t, (p, a)) in traj.poses.iter().zip(&traj.actions).enumerate() {
                    let mut row = vec![i.to_string(), t.to_string()];
                    row.extend(p.iter().chain(a.iter()).map(|v| format!("{v:.9e}")));
                    w.write_record(&row).map_err(|e| csv_err(&tmp, 0, &e))?;
                }
            }
            w.flush().map_err(io_err(&tmp))?;
        }
        std::fs::rename(&tmp, path).map_err(io_err(path))
    }

    /// Read a CSV written by [`RobotDataset::save_csv`]. Every malformed row is an error that
    /// names its record; non-finite values and out-of-order steps are rejected.
    pub fn load_csv(path: &Path) -> LearningResult<Self> {
        let mut r = csv::Reader::from_path(path).map_err(|e| csv_err(path, 0, &e))?;
        let header = r.headers().map_err(|e| csv_err(path, 0, &e))?.clone();
        if header.iter().ne(CSV_HEADER.iter().copied()) {
            return Err(LearningError::Malformed {
                path: path.display().to_string(),
                record: 0,
                reason: format!("header must be `{}`", CSV_HEADER.join(",")),
            });
        }
        let mut out = Self::default();
        for (k, rec) in r.records().enumerate() {
            let record = k + 1;
            let rec = rec.map_err(|e| csv_err(path, record, &e))?;
            let bad = |reason: String| LearningError::Malformed {
                path: path.display().to_string(),
                record,
                reason,
            };
            if rec.len() != CSV_HEADER.len() {
                return Err(bad(format!(
                    "{} fields, expected {}",
                    rec.len(),
                    CSV_HEADER.len()
                )));
            }
            let traj: usize = rec[0]
                .trim()
                .parse()
                .map_err(|e| bad(format!("trajectory: {e}")))?;
            let step: usize = rec[1].trim().parse().map_err(|e| bad(format!("step: {e}")))?;
            let mut vals = [0.0_f64; 12];
            for (j, v) in vals.iter_mut().enumerate() {
                *v = rec[j + 2]
                    .trim()
                    .parse()
                    .map_err(|e| bad(format!("{}: {e}", CSV_HEADER[j + 2])))?;
                if !v.is_finite() {
                    return Err(bad(format!("{} is not finite", CSV_HEADER[j + 2])));
                }
            }
            if traj == out.trajectories.len() && step == 0 {
                out.trajectories.push(RobotTrajectory {
                    poses: Vec::new(),
                    actions: Vec::new(),
                });
            }
            let expected_step = out.trajectories.last().map_or(0, |t| t.poses.len());
            if traj + 1 != out.trajectories.len() || step != expected_step {
                return Err(bad(format!(
                    "expected trajectory {} step {}, got trajectory {traj} step {step}",
                    out.trajectories.len().saturating_sub(1),
                    expected_step
                )));
            }
            let last = out
                .trajectories
                .last_mut()
                .ok_or_else(|| bad("no trajectory".into()))?;
            let mut pose = [0.0; POSE_DIM];
            pose.copy_from_slice(&vals[..6]);
            let mut action = [0.0; 6];
            action.copy_from_slice(&vals[6..]);
            last.poses.push(pose);
            last.actions.push(action);
        }
        if out.trajectories.is_empty() {
            return Err(LearningError::Malformed {
                path: path.display().to_string(),
                record: 0,
                reason: "no samples".into(),
            });
        }
        Ok(out)
    }

    /// Split by trajectory (never inside one): a seeded shuffle, then the last
    /// `round(n * validation_fraction)` trajectories (at least one) are for validation.
    pub fn split(
        &self,
        validation_fraction: f64,
        seed: u64,
    ) -> LearningResult<(Vec<RobotTrajectory>, Vec<RobotTrajectory>)> {
        let n = self.trajectories.len();
        if n < 2 {
            return Err(LearningError::NotEnoughData(format!(
                "{n} trajectories; a train/validation split needs at least 2"
            )));
        }
        if !(validation_fraction > 0.0 && validation_fraction < 1.0) {
            return Err(LearningError::InvalidSetting {
                field: "validation_fraction".into(),
                reason: format!("must be in (0, 1), got {validation_fraction}"),
            });
        }
        let n_val = ((n as f64 * validation_fraction).round() as usize).clamp(1, n - 1);
        let mut idx: Vec<usize> = (0..n).collect();
        idx.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed));
        let (train_idx, val_idx) = idx.split_at(n - n_val);
        let pick = |ix: &[usize]| ix.iter().map(|&i| self.trajectories[i].clone()).collect();
        Ok((pick(train_idx), pick(val_idx)))
    }
}

fn csv_err(path: &Path, record: usize, e: &csv::Error) -> LearningError {
    LearningError::Malformed {
        path: path.display().to_string(),
        record,
        reason: e.to_string(),
    }
}

/// Per-dimension min-max normalisation to [0, 1], fitted on training data. The fitted range
/// is widened by `padding_fraction` on each side so that the sigmoid outputs of the models
/// never have to reach 0 or 1 exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MinMax {
    /// Lower end of each dimension.
    pub min: Vec<f64>,
    /// Upper end of each dimension.
    pub max: Vec<f64>,
}

impl MinMax {
    /// Fit on rows of `dim` values.
    pub fn fit<'a>(
        rows: impl IntoIterator<Item = &'a [f64]>,
        dim: usize,
        padding_fraction: f64,
    ) -> LearningResult<Self> {
        let mut min = vec![f64::INFINITY; dim];
        let mut max = vec![f64::NEG_INFINITY; dim];
        let mut count = 0usize;
        for row in rows {
            if row.len() != dim {
                return Err(LearningError::Dimension {
                    what: "normalisation row".into(),
                    expected: dim,
                    got: row.len(),
                });
            }
            for k in 0..dim {
                min[k] = min[k].min(row[k]);
                max[k] = max[k].max(row[k]);
            }
            count += 1;
        }
        if count == 0 {
            return Err(LearningError::NotEnoughData(
                "no rows to fit the normalisation".into(),
            ));
        }
        for k in 0..dim {
            let span = (max[k] - min[k]).max(1e-9);
            min[k] -= span * padding_fraction;
            max[k] += span * padding_fraction;
        }
        Ok(Self { min, max })
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.min.len()
    }

    /// Map to [0, 1] (values outside the fitted range map outside [0, 1]).
    pub fn normalize_into(&self, x: &[f64], out: &mut Vec<f32>) {
        for (k, v) in x.iter().enumerate() {
            out.push(((v - self.min[k]) / (self.max[k] - self.min[k])) as f32);
        }
    }

    /// Map back from [0, 1].
    pub fn denormalize(&self, y: &[f32]) -> Vec<f64> {
        y.iter()
            .enumerate()
            .map(|(k, v)| self.min[k] + f64::from(*v) * (self.max[k] - self.min[k]))
            .collect()
    }

    /// Width of each dimension's range.
    pub fn span(&self) -> Vec<f64> {
        self.min.iter().zip(&self.max).map(|(a, b)| b - a).collect()
    }
}

/// A table of (input, target) rows, row-major, ready for batching.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    /// `len * input_dim` values.
    pub inputs: Vec<f32>,
    /// `len * target_dim` values.
    pub targets: Vec<f32>,
    /// Width of an input row.
    pub input_dim: usize,
    /// Width of a target row.
    pub target_dim: usize,
}

impl Samples {
    /// An empty table of the given widths.
    pub fn new(input_dim: usize, target_dim: usize) -> Self {
        Self {
            inputs: Vec::new(),
            targets: Vec::new(),
            input_dim,
            target_dim,
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.inputs.len().checked_div(self.input_dim).unwrap_or(0)
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Gather rows `idx` into contiguous buffers.
    pub fn gather(&self, idx: &[usize]) -> (Vec<f32>, Vec<f32>) {
        let mut x = Vec::with_capacity(idx.len() * self.input_dim);
        let mut y = Vec::with_capacity(idx.len() * self.target_dim);
        for &i in idx {
            x.extend_from_slice(&self.inputs[i * self.input_dim..(i + 1) * self.input_dim]);
            y.extend_from_slice(&self.targets[i * self.target_dim..(i + 1) * self.target_dim]);
        }
        (x, y)
    }
}

/// The pose difference `b - a` (angles are already unwrapped along a trajectory).
pub fn pose_delta(a: &Pose6, b: &Pose6) -> [f64; POSE_DIM] {
    std::array::from_fn(|k| b[k] - a[k])
}
